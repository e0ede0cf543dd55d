//! Boundary-condition targets on meshed scenes: a rate into a hole (all hole nodes share one
//! pressure; the borehole stores fluid, so volume is conserved including it) and a pressure at
//! a point of a well (the nearest well node holds it; the highly conductive well carries it
//! along).
use fdem_fluid::{rigid_apertures, FluidSolver};
use fdem_scene::{parse, Model};

fn model(text: &str) -> Model {
    Model::build(parse("bc.toml", text.to_string()).unwrap()).unwrap()
}

#[test]
fn rate_into_a_hole_is_one_reservoir() {
    let m = model(
        r#"
[domain]
width = 1.0
height = 1.0
holes = [{ center = [0.5, 0.5], radius = 0.1 }]
[mesh]
size = 0.1
[[fractures]]
from = [0.6, 0.5]
to = [0.9, 0.5]
aperture = 1e-4
[fluid]
bulk_modulus = 2.0e9
viscosity = 1.0e-3
initial_aperture = 1e-5
initial_saturation = 1.0
scheme = "implicit"
dt = 1e-3
[[injection]]
hole = 0
rate = 1e-5
"#,
    );
    let mut s = FluidSolver::new(&m).unwrap();
    let ap = rigid_apertures(&m);
    s.set_apertures(&ap.start, &ap.end, &ap.length, &ap.broken)
        .unwrap();
    let stored0 = s.stored_volume();
    // The hole's area (π r² = 0.0314 m²) is part of the storage.
    assert!(stored0 > std::f64::consts::PI * 0.01 * 0.99);
    for w in 0..10 {
        s.advance(w as f64 * 0.01, (w + 1) as f64 * 0.01).unwrap();
    }
    let net = s.network();
    let hole_p: Vec<f64> = (0..net.n_nodes())
        .filter(|&i| net.node_hole[i] == Some(0))
        .map(|i| s.pressure()[i])
        .collect();
    assert!(hole_p.len() >= 12, "hole nodes: {}", hole_p.len());
    assert!(
        hole_p.iter().all(|&p| p == hole_p[0] && p > 0.0),
        "{hole_p:?}"
    );
    let inj = s.injected_volume();
    assert!((inj - 1e-5 * 0.1).abs() <= 1e-12 * inj);
    assert!(
        (s.stored_volume() - stored0 - inj).abs() <= 1e-9 * inj,
        "stored change {} vs {inj}",
        s.stored_volume() - stored0
    );
    // The fracture tip far from the hole is pressurised too (the fracture is wet).
    let tip = net.nearest_node([0.9, 0.5]).unwrap().0 as usize;
    assert!(s.pressure()[tip] > 0.0);
}

#[test]
fn pressure_at_a_well_point() {
    let m = model(
        r#"
[domain]
width = 1.0
height = 1.0
[mesh]
size = 0.1
[[wells]]
points = [[0.1, 0.3], [0.9, 0.3]]
aperture = 1e-3
[fluid]
bulk_modulus = 2.0e9
viscosity = 1.0e-3
initial_aperture = 1e-5
initial_saturation = 1.0
scheme = "implicit"
dt = 1e-3
[[injection]]
well = 0
point = [0.52, 0.3]
pressure = 1.0e6
"#,
    );
    let mut s = FluidSolver::new(&m).unwrap();
    let ap = rigid_apertures(&m);
    s.set_apertures(&ap.start, &ap.end, &ap.length, &ap.broken)
        .unwrap();
    s.advance(0.0, 0.1).unwrap();
    let net = s.network();
    let bc = net.nearest_node([0.52, 0.3]).unwrap().0 as usize;
    assert_eq!(s.pressure()[bc], 1.0e6);
    // A closed well fills to the prescribed pressure at every node.
    assert!(
        s.pressure()
            .iter()
            .all(|&p| (p - 1.0e6).abs() <= 1e-6 * 1.0e6),
        "{:?}",
        s.pressure()
    );
}

/// A well pressure step (`start` > 0): nothing flows before it, the window containing it is cut
/// there, and afterwards the well fills to the step pressure. (Implicit: the 1 mm well's
/// explicit critical step is 3e-8 s, and the explicit scheme refuses the 5.3 million
/// sub-steps it would need.)
#[test]
fn well_pressure_step() {
    let m = model(
        r#"
[domain]
width = 1.0
height = 1.0
[mesh]
size = 0.1
[[wells]]
points = [[0.1, 0.3], [0.9, 0.3]]
aperture = 1e-3
[fluid]
bulk_modulus = 2.0e9
viscosity = 1.0e-3
initial_aperture = 1e-5
initial_saturation = 1.0
scheme = "implicit"
dt = 1e-3
[[injection]]
well = 0
point = [0.1, 0.3]
pressure = 2.0e6
start = 0.0125
"#,
    );
    let mut s = FluidSolver::new(&m).unwrap();
    let ap = rigid_apertures(&m);
    s.set_apertures(&ap.start, &ap.end, &ap.length, &ap.broken)
        .unwrap();
    s.advance(0.0, 0.01).unwrap();
    assert!(
        s.pressure().iter().all(|&p| p == 0.0),
        "before the step: {:?}",
        s.pressure()
    );
    s.advance(0.01, 0.02).unwrap(); // contains the step at 0.0125 s
    s.advance(0.02, 0.1).unwrap();
    assert!(
        s.pressure()
            .iter()
            .all(|&p| (p - 2.0e6).abs() <= 1e-6 * 2.0e6),
        "{:?}",
        s.pressure()
    );
}
