//! An empty fracture (s = 0) filled from a pressurised end (paper eqs. 12–13): the wet front
//! advances monotonically, ahead of it the fracture stays dry with p = 0, behind it the nodes
//! are saturated; volume is conserved; explicit and implicit agree on the front; in the end the
//! fracture is full at the inlet pressure. The front follows the sharp-front estimate
//! x_f = √(δ² p0 t / (6 μ)) within two nodes.
mod common;
use common::*;
use fdem_fluid::FluidSolver;

const P0: f64 = 1.0e6;
const N: usize = 10;

fn solver(scheme: &str) -> FluidSolver {
    let sc = scene(
        &format!("initial_saturation = 0.0\nscheme = \"{scheme}\"\ndt = 2e-3"),
        &format!("[[injection]]\npoint = [0.0, 0.0]\npressure = {P0}\n"),
    );
    let mut s = FluidSolver::with_network(&sc, chain([0.0, 0.0], [1.0, 0.0], N)).unwrap();
    set_uniform(&mut s, &[5e-5; N]);
    s
}

/// Index of the first node that is not saturated (N + 1 when all are).
fn front(s: &FluidSolver) -> usize {
    s.saturation()
        .iter()
        .position(|&x| x < 1.0)
        .unwrap_or(N + 1)
}

fn check_shape(s: &FluidSolver, label: &str) {
    let (sat, p) = (s.saturation(), s.pressure());
    for i in 0..=N {
        assert!(
            (0.0..=1.0).contains(&sat[i]),
            "{label}: s[{i}] = {}",
            sat[i]
        );
        assert!(
            p[i] >= 0.0 && p[i] <= P0 * (1.0 + 1e-9),
            "{label}: p[{i}] = {}",
            p[i]
        );
        if sat[i] < 1.0 {
            assert_eq!(p[i], 0.0, "{label}: unsaturated node {i} has pressure");
        }
        if i > 0 {
            assert!(
                sat[i] <= sat[i - 1] + 1e-12 && p[i] <= p[i - 1] + 1e-6,
                "{label}: not monotone at {i}"
            );
        }
    }
}

#[test]
fn empty_fracture_fills_from_the_inlet() {
    let mut fronts = vec![];
    for scheme in ["explicit", "implicit"] {
        let mut s = solver(scheme);
        let stored0 = s.stored_volume();
        assert_eq!(stored0, 0.0);
        let mut last = 0;
        let mut seen = vec![];
        for k in 1..=10 {
            run(&mut s, 0.05 * k as f64, 5);
            check_shape(&s, &format!("{scheme} t={}", s.time()));
            let f = front(&s);
            assert!(f >= last, "{scheme}: front went back from {last} to {f}");
            last = f;
            seen.push(f);
            // Sharp-front (Green–Ampt) estimate for an incompressible fill behind the front:
            // δ dx_f/dt = δ³ p0 / (12 μ x_f)  →  x_f = √(δ² p0 t / (6 μ)). Within 2 nodes.
            let x_ga = (5e-5f64.powi(2) * P0 * s.time() / (6.0 * 1e-3)).sqrt();
            let nodes_ga = x_ga * N as f64;
            assert!(
                (f as f64 - nodes_ga).abs() <= 2.0,
                "{scheme} t={}: front node {f}, sharp-front estimate {nodes_ga:.2}",
                s.time()
            );
            // Conservation (1e-9 of the injected volume).
            let inj = s.injected_volume();
            assert!(
                (s.stored_volume() - inj).abs() <= 1e-9 * inj,
                "{scheme}: stored {} vs injected {inj}",
                s.stored_volume()
            );
        }
        // After 0.5 s the front is inside the fracture: it moved, it has not arrived, and the
        // far end is still completely dry.
        assert!(last > 2 && last < N, "{scheme}: front at node {last}");
        assert_eq!(s.saturation()[N], 0.0);
        fronts.push(seen);
        // Long run: the fracture fills and reaches the inlet pressure everywhere.
        run(&mut s, 4.0, 20);
        assert!(
            s.saturation().iter().all(|&x| x == 1.0),
            "{scheme}: not full"
        );
        assert!(
            s.pressure().iter().all(|&p| (p - P0).abs() <= 1e-6 * P0),
            "{scheme}: {:?}",
            s.pressure()
        );
    }
    // The schemes agree on the front position within one node at every output time.
    for (a, b) in fronts[0].iter().zip(&fronts[1]) {
        assert!(
            a.abs_diff(*b) <= 1,
            "fronts differ: explicit {:?} implicit {:?}",
            fronts[0],
            fronts[1]
        );
    }
}
