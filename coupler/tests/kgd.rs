//! The KGD verification in short (the full three-mesh run is `fdem verify kgd-toughness`, see
//! docs/verification.md): the regimes of the shipped scenes, the straight fracture path of
//! `mesh.lines`, and the coarsest toughness mesh to half the end time against the closed form
//! (≈ 7 s).

use fdem_coupler::kgd::{self, Problem, Regime};
use fdem_scene::network::EdgeKind;
use fdem_scene::report::CaseOptions;
use std::path::Path;

fn opts() -> CaseOptions {
    let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("..");
    CaseOptions {
        scenes_dir: root.join("scenes"),
        out_dir: std::env::temp_dir(),
        threads: 1,
        scene: None,
        steps: None,
        windows: None,
        schemes: None,
    }
}

#[test]
fn shipped_scenes_sit_in_their_regimes_with_a_small_cohesive_zone_and_a_far_boundary() {
    for regime in [Regime::Toughness, Regime::Viscosity] {
        let h = regime.sizes()[0];
        let model = kgd::model(&opts().scenes_dir, regime, h).unwrap();
        let p = Problem::of(&model).unwrap();
        let k_m = p.groups.k_m();
        assert!(regime.in_regime(k_m), "{regime:?}: K_m = {k_m}");
        let first = regime.solution(&p.groups, kgd::TIME_FRACTIONS[0] * p.end);
        let last = regime.solution(&p.groups, p.end);
        assert!(
            p.cohesive_zone <= 0.1 * first.l * 1.001,
            "{regime:?}: l_cz = {}",
            p.cohesive_zone
        );
        assert!(
            p.half_width >= 10.0 * last.l * 0.99,
            "{regime:?}: domain {} vs L {}",
            p.half_width,
            last.l
        );
        // Joints only on the straight path y = 0 (mesh.lines and the zone |y| ≤ h/2).
        let net = &model.network;
        let mut joints = 0;
        for (e, &[a, b]) in net.edge_nodes.iter().enumerate() {
            if matches!(net.edge_kind[e], EdgeKind::Joint { .. }) {
                joints += 1;
                assert!(
                    net.node_xy[a as usize][1].abs() < 1e-9
                        && net.node_xy[b as usize][1].abs() < 1e-9
                );
            }
        }
        // The zone runs to x = 1.5 m: a joint per element along it.
        assert!(joints as f64 >= 1.4 / h, "{regime:?}: {joints} joints");
    }
}

#[test]
fn coarse_toughness_fracture_is_near_the_closed_form() {
    let o = opts();
    let model = kgd::model(
        &o.scenes_dir,
        Regime::Toughness,
        Regime::Toughness.sizes()[0],
    )
    .unwrap();
    let end = Problem::of(&model).unwrap().end;
    drop(model);
    let t = kgd::TIME_FRACTIONS[0] * end;
    let s = kgd::run(&o, Regime::Toughness, Regime::Toughness.sizes()[0], &[t]).unwrap();
    let (m, a) = (s[0].measured, s[0].exact);
    let rel = |x: f64, y: f64| (x - y).abs() / y;
    // Coarsest mesh (h = 1/32 m, 2 elements per cohesive zone), t = end/2: measured L −5.0 %,
    // w0 +6.5 %, p0 +17 % (the finest mesh of `fdem verify kgd-toughness` is within 4 %).
    assert!(rel(m.l, a.l) < 0.10, "L = {} vs {}", m.l, a.l);
    assert!(rel(m.w0, a.w0) < 0.12, "w0 = {} vs {}", m.w0, a.w0);
    assert!(rel(m.p0, a.p0) < 0.30, "p0 = {} vs {}", m.p0, a.p0);
}
