//! flow1d (paper §5.1) at h = 0.02 m against the series solution: L2 relative error ≤ 1 % at
//! t = 0.6 ms and 2.4 ms for both schemes (implicit at 10× the explicit critical step), and the
//! implicit scheme at 100× the critical step stays stable (p within [0, p0]) with L2 error ≤ 4 %.
//! (≤ 2 % held while the mesher split two fracture edges near the ends: their half length made
//! the critical step, ∝ L², 4× shorter; on the even division 100× is a 4× longer step and
//! backward Euler's first-order error grows with it, 0.93 % → 3.5 % at 0.6 ms.)
use fdem_fluid::verify::{model, run, Setting, IMPLICIT_DT_FACTOR, L2_TOL, STIFF_DT_FACTOR, TIMES};
use fdem_scene::scene::FluidScheme;

#[test]
fn flow1d_h002_both_schemes() {
    let scenes = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../scenes");
    let m = model(&scenes, 0.02).unwrap();
    for (scheme, f, tol) in [
        (FluidScheme::Explicit, 0.0, L2_TOL),
        (FluidScheme::Implicit, IMPLICIT_DT_FACTOR, L2_TOL),
        (FluidScheme::Implicit, STIFF_DT_FACTOR, 0.04),
    ] {
        let samples = run(
            &m,
            Setting {
                scheme,
                h: 0.02,
                dt_factor: f,
            },
            &TIMES,
        )
        .unwrap();
        assert_eq!(samples.len(), 2);
        for s in samples {
            assert!(
                s.l2_rel <= tol,
                "{scheme:?} dt={f}×crit t={}: l2_rel {}",
                s.t,
                s.l2_rel
            );
            assert!(
                s.p_range.0 >= 0.0 && s.p_range.1 <= 1.0e7 * (1.0 + 1e-9),
                "{scheme:?}: p range {:?}",
                s.p_range
            );
            assert!(
                s.profile.len() > 45,
                "the fracture should have ~51 nodes, got {}",
                s.profile.len()
            );
        }
    }
}
