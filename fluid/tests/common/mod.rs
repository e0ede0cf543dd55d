//! Hand-built networks and minimal scenes for the fluid tests.
#![allow(dead_code)]

use fdem_fluid::FluidSolver;
use fdem_scene::network::EdgeKind;
use fdem_scene::Network;

/// A network of preset-fracture edges between the given nodes.
pub fn network(nodes: &[[f64; 2]], edges: &[[u32; 2]]) -> Network {
    let n = nodes.len();
    Network {
        node_vertex: (0..n as u32).collect(),
        node_xy: nodes.to_vec(),
        node_hole: vec![None; n],
        edge_nodes: edges.to_vec(),
        edge_kind: (0..edges.len() as u32)
            .map(|joint| EdgeKind::Joint {
                joint,
                preset: true,
            })
            .collect(),
        edge_length: edges
            .iter()
            .map(|e| {
                let (a, b) = (nodes[e[0] as usize], nodes[e[1] as usize]);
                (a[0] - b[0]).hypot(a[1] - b[1])
            })
            .collect(),
    }
}

/// A straight chain of `n` edges from `a` to `b`.
pub fn chain(a: [f64; 2], b: [f64; 2], n: usize) -> Network {
    let nodes: Vec<[f64; 2]> = (0..=n)
        .map(|i| {
            [
                a[0] + (b[0] - a[0]) * i as f64 / n as f64,
                a[1] + (b[1] - a[1]) * i as f64 / n as f64,
            ]
        })
        .collect();
    let edges: Vec<[u32; 2]> = (0..n as u32).map(|i| [i, i + 1]).collect();
    network(&nodes, &edges)
}

/// A scene with a 20 m × 20 m domain centred on the origin, the given `[fluid]` body (after
/// the standard water properties) and extra TOML (injections).
pub fn scene(fluid_extra: &str, extra: &str) -> fdem_scene::Scene {
    let text = format!(
        "[domain]\norigin = [-10.0, -10.0]\nwidth = 20.0\nheight = 20.0\n\n[fluid]\nbulk_modulus = 2.0e9\nviscosity = 1.0e-3\ninitial_aperture = 1.0e-5\n{fluid_extra}\n{extra}\n"
    );
    fdem_scene::parse("test.toml", text)
        .expect("test scene parses")
        .scene
}

/// Sets the same aperture on both ends of every edge (lengths from the network, all broken).
pub fn set_uniform(solver: &mut FluidSolver, apertures: &[f64]) {
    let len = solver.network().edge_length.clone();
    let n = len.len();
    solver
        .set_apertures(apertures, apertures, &len, &vec![true; n])
        .expect("valid apertures");
}

/// Permeability factor δ³/(12 μ l) for equal end apertures (μ = 1e-3 Pa·s), computed directly.
pub fn k(delta: f64, l: f64) -> f64 {
    delta.powi(3) / (12.0 * 1.0e-3 * l)
}

/// Advances in `windows` equal windows up to `t_end`.
pub fn run(solver: &mut FluidSolver, t_end: f64, windows: usize) {
    let t0 = solver.time();
    for w in 0..windows {
        let a = t0 + (t_end - t0) * w as f64 / windows as f64;
        let b = t0 + (t_end - t0) * (w + 1) as f64 / windows as f64;
        solver.advance(a, b).expect("advance");
    }
}
