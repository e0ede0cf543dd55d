//! The wet network on a meshed scene with joints everywhere: intact joints carry nothing; a
//! broken joint becomes wet only when it connects to the wet network through active edges.
use fdem_fluid::{rigid_apertures, FluidSolver};
use fdem_scene::network::EdgeKind;
use fdem_scene::{parse, Model};

fn model() -> Model {
    let text = r#"
[domain]
width = 1.0
height = 1.0
[mesh]
size = 0.25
[solid]
density = 2500.0
young = 1.0e10
poisson = 0.25
[joints]
tensile_strength = 1.0e6
cohesion = 2.0e6
friction_angle = 30.0
GI = 10.0
GII = 50.0
[[fractures]]
from = [0.0, 0.5]
to = [0.5, 0.5]
aperture = 1e-4
[fluid]
bulk_modulus = 2.0e9
viscosity = 1.0e-3
initial_aperture = 1e-5
initial_saturation = 1.0
[[injection]]
point = [0.0, 0.5]
pressure = 1.0e6
"#;
    Model::build(parse("wet.toml", text.to_string()).unwrap()).unwrap()
}

#[test]
fn broken_joints_join_only_when_connected() {
    let m = model();
    let net = &m.network;
    let mut s = FluidSolver::new(&m).unwrap();
    let ap = rigid_apertures(&m);
    s.set_apertures(&ap.start, &ap.end, &ap.length, &ap.broken)
        .unwrap();
    let preset: Vec<bool> = net
        .edge_kind
        .iter()
        .map(|k| matches!(k, EdgeKind::Joint { preset: true, .. }))
        .collect();
    assert!(preset.iter().filter(|&&p| p).count() >= 2);
    assert!(
        net.n_edges() > 3 * preset.iter().filter(|&&p| p).count(),
        "joints everywhere expected"
    );
    // Initially exactly the preset fracture is wet.
    assert_eq!(s.edge_wet(), &preset[..]);
    // Nodes of the wet network.
    let mut wet_node = vec![false; net.n_nodes()];
    for (e, ends) in net.edge_nodes.iter().enumerate() {
        if preset[e] {
            wet_node[ends[0] as usize] = true;
            wet_node[ends[1] as usize] = true;
        }
    }
    // One intact joint touching the fracture and one far from it (both ends dry, at x > 0.75).
    let touching = (0..net.n_edges())
        .find(|&e| !preset[e] && net.edge_nodes[e].iter().any(|&n| wet_node[n as usize]))
        .unwrap();
    let far = (0..net.n_edges())
        .find(|&e| {
            !preset[e]
                && net.edge_nodes[e]
                    .iter()
                    .all(|&n| !wet_node[n as usize] && net.node_xy[n as usize][0] > 0.75)
        })
        .unwrap();
    let mut broken = ap.broken.clone();
    let (mut a0, mut a1) = (ap.start.clone(), ap.end.clone());
    for e in [touching, far] {
        broken[e] = true;
        a0[e] = 5e-5;
        a1[e] = 5e-5;
    }
    s.set_apertures(&a0, &a1, &ap.length, &broken).unwrap();
    assert!(
        s.edge_wet()[touching],
        "a broken joint at the wet fracture must be wet"
    );
    assert!(!s.edge_wet()[far], "an isolated broken joint must stay dry");
    s.advance(0.0, 0.05).unwrap();
    // The far joint's nodes carry no pressure; the touching joint's far node does.
    for &n in &net.edge_nodes[far] {
        assert_eq!(s.pressure()[n as usize], 0.0);
    }
    let other = net.edge_nodes[touching]
        .iter()
        .copied()
        .find(|&n| !wet_node[n as usize]);
    if let Some(n) = other {
        assert!(
            s.pressure()[n as usize] > 0.0,
            "pressure must reach the newly wet node"
        );
    }
}

/// The geometry update works over the edges and cells that are or were active or wet
/// (network_state.rs): after a sequence of apertures — joints breaking, then fewer broken, as
/// when a window is run again from its start — a solver holds, bit for bit, what a fresh one
/// given only the last apertures holds, and its next window gives the same pressures.
#[test]
fn geometry_after_other_apertures_is_that_of_a_fresh_solver() {
    let m = model();
    let ap = rigid_apertures(&m);
    let joint = |e: usize| matches!(m.network.edge_kind[e], EdgeKind::Joint { .. });
    let set = |every: usize, open: f64| {
        let n = m.network.n_edges();
        let broken: Vec<bool> = (0..n)
            .map(|e| ap.broken[e] || (joint(e) && e % every == 0))
            .collect();
        let a: Vec<f64> = (0..n)
            .map(|e| {
                if broken[e] {
                    open * (1.0 + (e % 5) as f64)
                } else {
                    0.0
                }
            })
            .collect();
        (a.clone(), a, broken)
    };
    let mut again = FluidSolver::new(&m).unwrap();
    for (every, open) in [(2, 2e-5), (3, 1e-5), (5, 3e-5)] {
        let (a0, a1, b) = set(every, open);
        again.set_apertures(&a0, &a1, &ap.length, &b).unwrap();
    }
    let (a0, a1, b) = set(5, 3e-5);
    let mut fresh = FluidSolver::new(&m).unwrap();
    fresh.set_apertures(&a0, &a1, &ap.length, &b).unwrap();
    let wet = fresh.edge_wet().iter().filter(|&&w| w).count();
    let preset = ap.broken.iter().filter(|&&w| w).count();
    assert!(wet > preset, "{wet} wet edges: the broken joints must join");
    assert_eq!(again.edge_wet(), fresh.edge_wet());
    let bits = |v: Vec<f64>| v.into_iter().map(f64::to_bits).collect::<Vec<_>>();
    assert_eq!(bits(again.fluid_stiffness()), bits(fresh.fluid_stiffness()));
    for s in [&mut again, &mut fresh] {
        s.advance(0.0, 0.01).unwrap();
    }
    assert_eq!(
        bits(again.pressure().to_vec()),
        bits(fresh.pressure().to_vec())
    );
    assert_eq!(
        again.stored_volume().to_bits(),
        fresh.stored_volume().to_bits()
    );
    assert_eq!(
        again.wetted_length().to_bits(),
        fresh.wetted_length().to_bits()
    );
    assert!(fresh.pressure().iter().filter(|&&p| p > 0.0).count() > 2);
}
