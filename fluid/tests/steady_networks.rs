//! Steady state of a T-junction and of a loop network against hand-computed pressures
//! (Kirchhoff's law with the cubic-law conductances k = δ³/(12 μ l)), both schemes.
//! Tolerance: 1e-9 of the largest prescribed pressure.
mod common;
use common::*;
use fdem_fluid::FluidSolver;
use fdem_scene::scene::FluidScheme;

fn scheme_toml(s: FluidScheme) -> &'static str {
    match s {
        FluidScheme::Explicit => "scheme = \"explicit\"\ninitial_saturation = 1.0",
        FluidScheme::Implicit => "scheme = \"implicit\"\ninitial_saturation = 1.0\ndt = 0.05",
    }
}

fn steady(solver: &mut FluidSolver, scheme: FluidScheme) {
    // Diffusion times here are ~1e-3 s; 2 s is far past steady state for both schemes.
    run(
        solver,
        2.0,
        if scheme == FluidScheme::Explicit {
            20
        } else {
            4
        },
    );
}

#[test]
fn t_junction_matches_kirchhoff() {
    // Centre c = node 0 at the origin; three arms of two 0.5 m edges each to A (−1, 0),
    // B (1, 0), C (0, 1) with different apertures.
    let nodes = [
        [0.0, 0.0],
        [-0.5, 0.0],
        [-1.0, 0.0],
        [0.5, 0.0],
        [1.0, 0.0],
        [0.0, 0.5],
        [0.0, 1.0],
    ];
    let edges = [[0, 1], [1, 2], [0, 3], [3, 4], [0, 5], [5, 6]];
    let (da, db, dc) = (1e-4, 5e-5, 2e-4);
    let aps = [da, da, db, db, dc, dc];
    let (pa, pb, pc) = (1.0e6, 0.0, 3.0e5);
    for scheme in [FluidScheme::Explicit, FluidScheme::Implicit] {
        let sc = scene(
            scheme_toml(scheme),
            &format!(
                "[[injection]]\npoint = [-1.0, 0.0]\npressure = {pa}\n[[injection]]\npoint = [1.0, 0.0]\npressure = {pb}\n[[injection]]\npoint = [0.0, 1.0]\npressure = {pc}\n"
            ),
        );
        let mut solver = FluidSolver::with_network(&sc, network(&nodes, &edges)).unwrap();
        set_uniform(&mut solver, &aps);
        steady(&mut solver, scheme);
        // Each arm: two equal edges in series, conductance k/2.
        let (ga, gb, gc) = (k(da, 0.5) / 2.0, k(db, 0.5) / 2.0, k(dc, 0.5) / 2.0);
        let p_c = (ga * pa + gb * pb + gc * pc) / (ga + gb + gc);
        let expect = [
            p_c,
            0.5 * (p_c + pa),
            pa,
            0.5 * (p_c + pb),
            pb,
            0.5 * (p_c + pc),
            pc,
        ];
        let p = solver.pressure();
        for i in 0..nodes.len() {
            assert!(
                (p[i] - expect[i]).abs() <= 1e-9 * pa,
                "{scheme:?} node {i}: {} vs {}",
                p[i],
                expect[i]
            );
        }
    }
}

#[test]
fn loop_matches_kirchhoff() {
    // Square loop 0-1-2-3 with an outlet edge 2-4; p0 = P, p4 = 0.
    let nodes = [[0.0, 0.0], [1.0, 0.0], [1.0, 1.0], [0.0, 1.0], [2.0, 1.0]];
    let edges = [[0, 1], [1, 2], [2, 3], [3, 0], [2, 4]];
    let aps = [1e-4, 6e-5, 1.5e-4, 4e-5, 8e-5];
    let big_p = 2.0e6;
    for scheme in [FluidScheme::Explicit, FluidScheme::Implicit] {
        let sc = scene(
            scheme_toml(scheme),
            &format!("[[injection]]\npoint = [0.0, 0.0]\npressure = {big_p}\n[[injection]]\npoint = [2.0, 1.0]\npressure = 0.0\n"),
        );
        let mut solver = FluidSolver::with_network(&sc, network(&nodes, &edges)).unwrap();
        set_uniform(&mut solver, &aps);
        steady(&mut solver, scheme);
        let [k01, k12, k23, k30, k24] = [0, 1, 2, 3, 4].map(|e| k(aps[e], 1.0));
        // Nodes 1 and 3 are weighted means of their neighbours; substituting them into the
        // balance of node 2 gives p2 in closed form.
        let num = k12 * k01 * big_p / (k01 + k12) + k23 * k30 * big_p / (k30 + k23);
        let den = k12 + k23 + k24 - k12 * k12 / (k01 + k12) - k23 * k23 / (k30 + k23);
        let p2 = num / den;
        let p1 = (k01 * big_p + k12 * p2) / (k01 + k12);
        let p3 = (k30 * big_p + k23 * p2) / (k30 + k23);
        let expect = [big_p, p1, p2, p3, 0.0];
        let p = solver.pressure();
        for i in 0..nodes.len() {
            assert!(
                (p[i] - expect[i]).abs() <= 1e-9 * big_p,
                "{scheme:?} node {i}: {} vs {}",
                p[i],
                expect[i]
            );
        }
    }
}
