//! Aperture arrays from a coupling partner that contain 0, negative values or NaN: zeros and
//! negatives are raised to the floor δ₀ = fluid.initial_aperture (documented) and give exactly
//! the pressures of δ₀; NaN, ∞, wrong lengths and non-positive lengths are errors naming the
//! array and the edge, leave the solver usable, and never produce NaN pressures.
mod common;
use common::*;
use fdem_fluid::FluidSolver;

const D0: f64 = 1.0e-5;

fn solver() -> FluidSolver {
    let sc = scene(
        "initial_saturation = 1.0\nscheme = \"explicit\"",
        "[[injection]]\npoint = [0.0, 0.0]\npressure = 1.0e6\n",
    );
    FluidSolver::with_network(&sc, chain([0.0, 0.0], [1.0, 0.0], 5)).unwrap()
}

fn pressures_after(start: &[f64], end: &[f64]) -> Vec<f64> {
    let mut s = solver();
    let len = s.network().edge_length.clone();
    s.set_apertures(start, end, &len, &[true; 5]).unwrap();
    run(&mut s, 1e-2, 4);
    s.pressure().to_vec()
}

#[test]
fn zero_and_negative_apertures_are_floored() {
    let floor = pressures_after(&[D0; 5], &[D0; 5]);
    let bad = pressures_after(&[0.0, -1e-3, D0, 0.0, -0.0], &[-5e-6, 0.0, D0, -1.0, 0.0]);
    assert!(floor.iter().all(|p| p.is_finite()));
    assert!(floor[1] > 0.0, "pressure must have spread");
    assert_eq!(bad, floor, "floored apertures must act exactly as δ0");
}

#[test]
fn nan_inf_and_wrong_sizes_are_clear_errors() {
    let mut s = solver();
    let len = s.network().edge_length.clone();
    let ok = [2e-5; 5];
    s.set_apertures(&ok, &ok, &len, &[true; 5]).unwrap();
    run(&mut s, 1e-3, 2);
    let before = s.pressure().to_vec();
    let cases: Vec<(Vec<f64>, Vec<f64>, Vec<f64>, usize, &str)> = vec![
        (
            vec![2e-5, 2e-5, 2e-5, f64::NAN, 2e-5],
            ok.to_vec(),
            len.clone(),
            5,
            "aperture_start[3]",
        ),
        (
            ok.to_vec(),
            vec![2e-5, f64::INFINITY, 2e-5, 2e-5, 2e-5],
            len.clone(),
            5,
            "aperture_end[1]",
        ),
        (
            ok.to_vec(),
            ok[..3].to_vec(),
            len.clone(),
            5,
            "aperture_end: has 3 values",
        ),
        (
            ok.to_vec(),
            ok.to_vec(),
            vec![0.2, 0.0, 0.2, 0.2, 0.2],
            5,
            "edge_length[1]",
        ),
        (
            ok.to_vec(),
            ok.to_vec(),
            vec![0.2, 0.2, 0.2, 0.2, f64::NAN],
            5,
            "edge_length[4]",
        ),
        (
            ok.to_vec(),
            ok.to_vec(),
            len.clone(),
            4,
            "broken: has 4 values",
        ),
    ];
    for (a, b, l, nb, what) in cases {
        let err = s
            .set_apertures(&a, &b, &l, &vec![true; nb])
            .unwrap_err()
            .to_string();
        assert!(err.contains(what), "error '{err}' does not name '{what}'");
    }
    // The rejected arrays left the previous geometry in place: the run continues, finite.
    assert_eq!(s.pressure(), &before[..]);
    run(&mut s, 2e-3, 2);
    assert!(s.pressure().iter().all(|p| p.is_finite() && *p >= 0.0));
}

#[test]
fn inconsistent_network_is_an_error() {
    let sc = scene("", "[[injection]]\npoint = [0.0, 0.0]\npressure = 1.0e6\n");
    let mut net = chain([0.0, 0.0], [1.0, 0.0], 3);
    net.edge_nodes[2] = [2, 9];
    let err = FluidSolver::with_network(&sc, net)
        .err()
        .expect("must fail")
        .to_string();
    assert!(err.contains("edge 2 refers to node"), "{err}");
}

/// The window-start arrays of `blend_conductance` (coupling.interpolation = "linear") are
/// checked against the edges open at the start: an edge that opened during the window has no
/// length there and is accepted; a NaN start aperture is still an error naming the array.
#[test]
fn window_start_arrays_may_have_edges_that_opened_during_the_window() {
    let mut s = solver();
    let len = s.network().edge_length.clone();
    s.set_apertures(&[2e-5; 5], &[2e-5; 5], &len, &[true; 5])
        .unwrap();
    let mut start_len = len.clone();
    start_len[4] = 0.0;
    let start_broken = [true, true, true, true, false];
    s.blend_conductance(&[1e-5; 5], &[1e-5; 5], &start_len, &start_broken)
        .expect("an edge intact at the window start");
    let mut bad = [1e-5; 5];
    bad[2] = f64::NAN;
    let err = s
        .blend_conductance(&bad, &[1e-5; 5], &start_len, &start_broken)
        .unwrap_err()
        .to_string();
    assert!(err.contains("aperture_start[2]"), "{err}");
    run(&mut s, 1e-2, 2);
    assert!(s.pressure().iter().all(|p| p.is_finite() && *p >= 0.0));
}
