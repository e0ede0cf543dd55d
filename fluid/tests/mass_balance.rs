//! Mass balance in a closed network: the volume injected at a rate equals the change of the
//! stored volume Σ V m to round-off, for both schemes, from a saturated and from a half-empty
//! start (the latter crosses the unsaturated/saturated switch).
mod common;
use common::*;
use fdem_fluid::FluidSolver;
use fdem_scene::scene::FluidScheme;

#[test]
fn injected_volume_equals_stored_volume_change() {
    // A small closed network with a loop and a dead end, apertures varying per edge.
    let nodes = [
        [0.0, 0.0],
        [1.0, 0.0],
        [2.0, 0.0],
        [1.0, 1.0],
        [2.0, 1.0],
        [3.0, 0.5],
    ];
    let edges = [[0, 1], [1, 2], [1, 3], [3, 4], [4, 2], [2, 5]];
    let apertures = [1e-4, 5e-5, 8e-5, 2e-4, 3e-5, 6e-5];
    // 5e-5 m² over the run: twice what fills the half-empty injection node (2.5e-5 m² of space)
    // and pressurise it, crossing the unsaturated → saturated switch.
    let rate = 1e-3; // m²/s
    for scheme in [FluidScheme::Explicit, FluidScheme::Implicit] {
        for s0 in [1.0, 0.5] {
            let sc = scene(
                &format!(
                    "initial_saturation = {s0}\nscheme = \"{}\"\ndt = 1e-4",
                    if scheme == FluidScheme::Explicit {
                        "explicit"
                    } else {
                        "implicit"
                    }
                ),
                &format!("[[injection]]\npoint = [0.0, 0.0]\nrate = {rate}\n"),
            );
            let mut solver = FluidSolver::with_network(&sc, network(&nodes, &edges)).unwrap();
            set_uniform(&mut solver, &apertures);
            let stored0 = solver.stored_volume();
            let t_end = 0.05;
            run(&mut solver, t_end, 20);
            let injected = solver.injected_volume();
            let stored = solver.stored_volume();
            // The rate BC delivers exactly rate × t (summed step by step).
            assert!(
                (injected - rate * t_end).abs() <= 1e-12 * rate * t_end,
                "{scheme:?} s0={s0}: injected {injected}"
            );
            // Conservation to round-off: 1e-9 of the injected volume (the stored volume is
            // ~1e-4 m², so this is ~1e-15 of it).
            let err = (stored - stored0 - injected).abs();
            assert!(
                err <= 1e-9 * injected,
                "{scheme:?} s0={s0}: stored change {} vs injected {injected} (err {err:e})",
                stored - stored0
            );
            assert!(solver.pressure().iter().all(|p| p.is_finite() && *p >= 0.0));
            if s0 == 0.5 {
                // The injection node filled up (crossed the switch) and is pressurised.
                assert_eq!(
                    solver.saturation()[0],
                    1.0,
                    "{scheme:?}: injection node did not fill"
                );
                assert!(solver.pressure()[0] > 0.0);
                // ... and pushed fluid into its neighbour.
                assert!(solver.saturation()[1] > 0.5);
            }
        }
    }
}
