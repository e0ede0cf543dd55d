//! Checkpoint / restore (implicit coupling, FMU state) and the fluid-stiffness estimate.
//! - A run checkpointed, serialised to JSON, perturbed, restored and continued gives
//!   bit-identical pressures to the uninterrupted run (both schemes).
//! - fluid_stiffness reproduces DESIGN §7's one-node figure: K_w = 2.2 GPa, l = 0.2 m,
//!   δ = 5e-5 m → 8.8e12 N/m at an interior node (1e-12 relative).
mod common;
use common::*;
use fdem_fluid::{FluidSolver, FluidState};

fn solver(scheme: &str, bulk: f64) -> FluidSolver {
    let mut sc = scene(
        &format!("initial_saturation = 1.0\nscheme = \"{scheme}\"\ndt = 1e-4"),
        "[[injection]]\npoint = [0.0, 0.0]\npressure = 1.0e6\n",
    );
    sc.fluid.as_mut().unwrap().bulk_modulus = bulk;
    FluidSolver::with_network(&sc, chain([0.0, 0.0], [1.0, 0.0], 5)).unwrap()
}

#[test]
fn restore_continues_bit_identically() {
    for scheme in ["explicit", "implicit"] {
        let aps = [5e-5, 4e-5, 6e-5, 3e-5, 5e-5];
        let aps2 = [6e-5, 5e-5, 5e-5, 4e-5, 7e-5];
        let mut a = solver(scheme, 2e9);
        set_uniform(&mut a, &aps);
        a.advance(0.0, 1e-3).unwrap();
        let snap = serde_json::to_string(&a.checkpoint()).unwrap();
        set_uniform(&mut a, &aps2);
        a.advance(1e-3, 2e-3).unwrap();
        let reference = a.pressure().to_vec();
        // Same start, then a window with other apertures; go back (as an implicit coupling
        // iteration does: restore first, then the new apertures) and redo the window.
        let mut b = solver(scheme, 2e9);
        set_uniform(&mut b, &aps);
        b.advance(0.0, 1e-3).unwrap();
        set_uniform(&mut b, &[1e-4; 5]);
        b.advance(1e-3, 2e-3).unwrap();
        let state: FluidState = serde_json::from_str(&snap).unwrap();
        b.restore(&state).unwrap();
        set_uniform(&mut b, &aps2);
        b.advance(1e-3, 2e-3).unwrap();
        assert_eq!(b.pressure(), &reference[..], "{scheme}");
    }
}

#[test]
fn fluid_stiffness_matches_design_example() {
    let mut s = solver("explicit", 2.2e9);
    set_uniform(&mut s, &[5e-5; 5]);
    s.advance(0.0, 1e-6).unwrap();
    let k = s.fluid_stiffness();
    assert_eq!(k[0], 0.0, "a prescribed-pressure node adds no stiffness");
    for i in 1..5 {
        assert!(
            (k[i] - 8.8e12).abs() <= 1e-12 * 8.8e12,
            "node {i}: {}",
            k[i]
        );
    }
    // The closed end has half the wet length and half the volume: K L² / V halves.
    assert!((k[5] - 4.4e12).abs() <= 1e-12 * 4.4e12, "{}", k[5]);
}
