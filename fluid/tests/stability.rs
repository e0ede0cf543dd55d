//! Divergence detection and determinism.
//! - The explicit scheme above its critical step (safety 2.5 > 1, which the scene forbids but
//!   the API allows for this test) must stop with an error naming the cure, not return NaN.
//! - A stiff case that would need more sub-steps than allowed stops with advice to go implicit.
//! - The implicit scheme at 1000× the critical step stays within [0, p0].
//! - Same input → bit-identical pressures.
mod common;
use common::*;
use fdem_fluid::FluidSolver;

fn solver(scheme: &str) -> FluidSolver {
    let sc = scene(
        &format!("initial_saturation = 1.0\nscheme = \"{scheme}\""),
        "[[injection]]\npoint = [0.0, 0.0]\npressure = 1.0e6\n",
    );
    let mut s = FluidSolver::with_network(&sc, chain([0.0, 0.0], [1.0, 0.0], 40)).unwrap();
    set_uniform(&mut s, &[3e-5; 40]);
    s
}

#[test]
fn explicit_above_critical_step_is_reported() {
    let mut s = solver("explicit");
    s.options_mut().safety = 2.5;
    let dtc = s.critical_step();
    let mut err = None;
    for w in 0..200 {
        if let Err(e) = s.advance(w as f64 * 100.0 * dtc, (w + 1) as f64 * 100.0 * dtc) {
            err = Some(e.to_string());
            break;
        }
        assert!(
            s.pressure().iter().all(|p| p.is_finite()),
            "NaN pressure returned"
        );
    }
    let err = err.expect("an unstable explicit run must be detected");
    assert!(
        err.contains("diverged") && err.contains("implicit"),
        "{err}"
    );
}

#[test]
fn too_many_substeps_advise_implicit() {
    let mut s = solver("explicit");
    s.options_mut().max_substeps = 1000;
    let dtc = s.critical_step();
    let err = s.advance(0.0, 1e4 * dtc).unwrap_err().to_string();
    assert!(
        err.contains("sub-steps") && err.contains("implicit"),
        "{err}"
    );
}

#[test]
fn implicit_is_stable_far_above_the_critical_step() {
    let mut s = solver("implicit");
    let dtc = s.critical_step();
    s.options_mut().dt = 1000.0 * dtc;
    run(&mut s, 20_000.0 * dtc, 4);
    assert!(
        s.pressure()
            .iter()
            .all(|&p| (0.0..=1.0e6 * (1.0 + 1e-12)).contains(&p)),
        "{:?}",
        s.pressure()
    );
}

#[test]
fn runs_are_bit_identical() {
    for scheme in ["explicit", "implicit"] {
        let go = || {
            let mut s = solver(scheme);
            s.options_mut().dt = 5.0 * s.critical_step();
            run(&mut s, 1e-3, 7);
            s.pressure()
                .iter()
                .map(|p| p.to_bits())
                .collect::<Vec<u64>>()
        };
        assert_eq!(go(), go(), "{scheme}");
    }
}

/// An empty fracture filled by the implicit scheme with one step per 0.05 s window (about
/// 4000× the critical step): pressures stay in [0, p0], saturations in [0, 1], volume is
/// conserved (1e-9) and the front advances every few windows.
#[test]
fn implicit_front_with_huge_steps() {
    let sc = scene(
        "initial_saturation = 0.0\nscheme = \"implicit\"",
        "[[injection]]\npoint = [0.0, 0.0]\npressure = 1.0e6\n",
    );
    let mut s = FluidSolver::with_network(&sc, chain([0.0, 0.0], [1.0, 0.0], 10)).unwrap();
    set_uniform(&mut s, &[5e-5; 10]);
    let mut wet_nodes = vec![];
    for w in 0..10 {
        s.advance(w as f64 * 0.05, (w + 1) as f64 * 0.05).unwrap();
        assert!(
            s.pressure().iter().all(|&p| (0.0..=1.0e6).contains(&p)),
            "{:?}",
            s.pressure()
        );
        assert!(s.saturation().iter().all(|&x| (0.0..=1.0).contains(&x)));
        let inj = s.injected_volume();
        assert!((s.stored_volume() - inj).abs() <= 1e-9 * inj);
        wet_nodes.push(s.saturation().iter().filter(|&&x| x > 0.0).count());
    }
    assert!(
        wet_nodes.windows(2).all(|w| w[1] >= w[0]) && wet_nodes[9] >= wet_nodes[0] + 3,
        "{wet_nodes:?}"
    );
}
