//! Hard cases of DESIGN §11 driven through the coupling interface: a fracture that closes and
//! reopens over many windows (fluid is squeezed out through the inlet and drawn back in; no error,
//! never NaN or negative; back to the inlet pressure at the end), and a closed fracture that
//! snaps shut in one window on trapped fluid (a clear diagnosis instead of garbage).
mod common;
use common::*;
use fdem_fluid::FluidSolver;

const P0: f64 = 1.0e6;

fn set(s: &mut FluidSolver, delta: f64) {
    let n = s.network().n_edges();
    set_uniform(s, &vec![delta; n]);
}

#[test]
fn fracture_closes_and_reopens() {
    for scheme in ["explicit", "implicit"] {
        let sc = scene(
            &format!("initial_saturation = 1.0\nscheme = \"{scheme}\"\ndt = 1e-4"),
            &format!("[[injection]]\npoint = [0.0, 0.0]\npressure = {P0}\n"),
        );
        let mut s = FluidSolver::with_network(&sc, chain([0.0, 0.0], [1.0, 0.0], 10)).unwrap();
        set(&mut s, 1e-4);
        run(&mut s, 0.05, 5);
        let full = s.stored_volume();
        let inj_open = s.injected_volume();
        // Close to the floor (0 → δ0 = 1e-5 m) over 10 windows, then reopen over 10.
        let mut t = s.time();
        let ramp: Vec<f64> = (1..=10)
            .map(|k| 1e-4 * (1.0 - k as f64 / 10.0))
            .chain((1..=10).map(|k| 1e-4 * k as f64 / 10.0))
            .collect();
        let mut min_injected = f64::INFINITY;
        for (w, &d) in ramp.iter().enumerate() {
            set(&mut s, d);
            s.advance(t, t + 0.01)
                .unwrap_or_else(|e| panic!("{scheme} window {w}: {e}"));
            t += 0.01;
            assert!(
                s.pressure().iter().all(|p| p.is_finite() && *p >= 0.0),
                "{scheme} window {w}: {:?}",
                s.pressure()
            );
            min_injected = min_injected.min(s.injected_volume());
        }
        // Closing squeezed fluid out through the inlet (negative net injection) ...
        assert!(
            min_injected < inj_open - 0.5 * full,
            "{scheme}: injected went from {inj_open} to {min_injected}"
        );
        // ... and after reopening and relaxing the fracture is full at the inlet pressure.
        // (Reopening by 10× outruns the inflow: the far part desaturates and refills, which
        // takes ~0.6 s by the sharp-front estimate x_f² = δ² p0 t / (6 μ).)
        run(&mut s, t + 2.0, 20);
        assert!(
            s.saturation().iter().all(|&x| x == 1.0),
            "{scheme}: {:?}",
            s.saturation()
        );
        assert!(
            s.pressure().iter().all(|&p| (p - P0).abs() <= 1e-6 * P0),
            "{scheme}: {:?}",
            s.pressure()
        );
    }
}

#[test]
fn snapping_shut_on_trapped_fluid_is_diagnosed() {
    // A rate of 0 makes the fracture wet but closed: the fluid cannot leave.
    let sc = scene(
        "initial_saturation = 1.0\nscheme = \"implicit\"",
        "[[injection]]\npoint = [0.0, 0.0]\nrate = 0.0\n",
    );
    let mut s = FluidSolver::with_network(&sc, chain([0.0, 0.0], [1.0, 0.0], 10)).unwrap();
    set(&mut s, 1e-4);
    s.advance(0.0, 1e-3).unwrap();
    set(&mut s, 0.0);
    let err = s.advance(1e-3, 2e-3).unwrap_err().to_string();
    assert!(
        err.contains("closing fracture") && err.contains("bulk modulus"),
        "{err}"
    );
    assert!(s.pressure().iter().all(|p| p.is_finite()));
}
