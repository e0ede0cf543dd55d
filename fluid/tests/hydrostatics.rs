//! Gravity (paper eq. 10): a vertical fracture open to p = 0 at its top. At rest with
//! p = ρ g depth it stays there (both schemes); started at p = 0 it settles to p = ρ g depth
//! (implicit, large steps). Tolerances: 1e-9 (at rest) and 1e-6 (settled) of ρ g H.
mod common;
use common::*;
use fdem_fluid::FluidSolver;
use fdem_scene::scene::FluidScheme;

const RHO_G: f64 = 1000.0 * 9.81;
const H: f64 = 2.0;

fn solver(scheme: &str) -> FluidSolver {
    let sc = scene(
        &format!("density = 1000.0\ngravity = 9.81\ninitial_saturation = 1.0\nscheme = \"{scheme}\"\ndt = 0.01"),
        "[[injection]]\npoint = [0.0, 2.0]\npressure = 0.0\n",
    );
    let mut s = FluidSolver::with_network(&sc, chain([0.0, 0.0], [0.0, H], 20)).unwrap();
    set_uniform(&mut s, &[5e-5; 20]);
    s
}

fn max_dev(s: &FluidSolver) -> f64 {
    let net = s.network();
    (0..net.n_nodes())
        .map(|i| (s.pressure()[i] - RHO_G * (H - net.node_xy[i][1])).abs())
        .fold(0.0, f64::max)
}

#[test]
fn fracture_at_rest_keeps_hydrostatic_pressure() {
    for scheme in ["explicit", "implicit"] {
        let mut s = solver(scheme);
        let p0: Vec<f64> = s
            .network()
            .node_xy
            .iter()
            .map(|q| RHO_G * (H - q[1]))
            .collect();
        s.set_pressure(&p0).unwrap();
        run(&mut s, 0.1, 10);
        let dev = max_dev(&s);
        assert!(dev <= 1e-9 * RHO_G * H, "{scheme}: deviation {dev} Pa");
    }
}

#[test]
fn fracture_settles_to_hydrostatic_pressure() {
    let mut s = solver("implicit");
    assert_eq!(s.options().scheme, FluidScheme::Implicit);
    // Starts saturated at p = 0: the column drains from the top, compresses at the bottom and
    // refills from the open top; the pressures must end hydrostatic.
    run(&mut s, 5.0, 50);
    let dev = max_dev(&s);
    assert!(dev <= 1e-6 * RHO_G * H, "deviation {dev} Pa");
    assert!(s.saturation().iter().all(|&x| x == 1.0));
}
