//! Benchmark `fluid` (DESIGN §11): node-updates per second of the explicit and the implicit
//! scheme on networks of about 1k, 10k and 100k edges. Timing is reported, never asserted.
//!
//! Networks: a square lattice of fractures (loops everywhere: the hard case for the MIC(0)
//! preconditioner) and a single straight chain (a tree: the incomplete factor is exact). Spacing
//! 0.1 m, apertures 5e-5 m × (1 ± 0.5) varying deterministically per edge, water, saturated,
//! 10 MPa at one corner / end. Explicit: 200 sub-steps at the automatic step (safety × eq. 15).
//! Implicit: 20 steps of 100× the explicit critical step. A node-update is one cell advanced by
//! one (sub-)step; `sim_per_wall` is the simulated time per wall second, the figure that decides
//! which scheme is faster for a given physical interval.

use crate::solver::FluidSolver;
use fdem_scene::network::EdgeKind;
use fdem_scene::report::{timed, CaseOptions, Report, Row};
use fdem_scene::scene::FluidScheme;
use fdem_scene::{Network, Result};

/// Fresh runs per case; the fastest is reported.
pub const REPEATS: usize = 3;

/// Network shapes of the benchmark.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Shape {
    Lattice,
    Chain,
}

/// A network of about `edges` edges of the given shape; returns it with the size of the
/// square it spans, m.
pub fn network(shape: Shape, edges: usize) -> (Network, f64) {
    let h = 0.1;
    let mut nodes: Vec<[f64; 2]> = vec![];
    let mut ends: Vec<[u32; 2]> = vec![];
    match shape {
        Shape::Lattice => {
            // 2 n (n − 1) edges on n × n nodes.
            let n = ((1.0 + (1.0 + 2.0 * edges as f64).sqrt()) / 2.0).round() as u32;
            for j in 0..n {
                for i in 0..n {
                    nodes.push([i as f64 * h, j as f64 * h]);
                }
            }
            for j in 0..n {
                for i in 0..n {
                    let v = j * n + i;
                    if i + 1 < n {
                        ends.push([v, v + 1]);
                    }
                    if j + 1 < n {
                        ends.push([v, v + n]);
                    }
                }
            }
        }
        Shape::Chain => {
            for i in 0..=edges as u32 {
                nodes.push([i as f64 * h, 0.0]);
            }
            ends.extend((0..edges as u32).map(|i| [i, i + 1]));
        }
    }
    let extent = nodes.iter().map(|p| p[0].max(p[1])).fold(0.0, f64::max);
    let n = nodes.len();
    let net = Network {
        node_vertex: (0..n as u32).collect(),
        node_xy: nodes,
        node_hole: vec![None; n],
        edge_kind: (0..ends.len() as u32)
            .map(|joint| EdgeKind::Joint {
                joint,
                preset: true,
            })
            .collect(),
        edge_length: vec![h; ends.len()],
        edge_nodes: ends,
    };
    (net, extent)
}

/// Apertures 5e-5 m × (1 + 0.5 sin(0.7 e)) per edge.
pub fn apertures(n_edges: usize) -> Vec<f64> {
    (0..n_edges)
        .map(|e| 5e-5 * (1.0 + 0.5 * (0.7 * e as f64).sin()))
        .collect()
}

fn solver(shape: Shape, edges: usize, scheme: FluidScheme) -> Result<FluidSolver> {
    let (net, extent) = network(shape, edges);
    let text = format!(
        "[domain]\nwidth = {w}\nheight = {w}\n[fluid]\nbulk_modulus = 2.0e9\nviscosity = 1.0e-3\ninitial_aperture = 1.0e-5\ninitial_saturation = 1.0\nscheme = \"{s}\"\n[[injection]]\npoint = [0.0, 0.0]\npressure = 1.0e7\n",
        w = extent.max(0.1) * 1.01 + 0.01,
        s = if scheme == FluidScheme::Explicit { "explicit" } else { "implicit" }
    );
    let scene = fdem_scene::parse("bench-fluid.toml", text)?.scene;
    let mut s = FluidSolver::with_network(&scene, net)?;
    let ap = apertures(s.network().n_edges());
    let len = s.network().edge_length.clone();
    let broken = vec![true; ap.len()];
    s.set_apertures(&ap, &ap, &len, &broken)?;
    Ok(s)
}

/// `fdem bench fluid`.
pub fn fluid(_opts: &CaseOptions) -> Result<Report> {
    let mut rows = vec![];
    for shape in [Shape::Lattice, Shape::Chain] {
        for edges in [1_000usize, 10_000, 100_000] {
            for scheme in [FluidScheme::Explicit, FluidScheme::Implicit] {
                // Best of REPEATS fresh runs (the results are bit-identical; only timing varies).
                let mut best = None;
                for _ in 0..REPEATS {
                    let mut s = solver(shape, edges, scheme)?;
                    let crit = s.critical_step();
                    let span = match scheme {
                        FluidScheme::Explicit => 200.0 * s.options().safety * crit,
                        FluidScheme::Implicit => {
                            s.options_mut().dt = 100.0 * crit;
                            20.0 * 100.0 * crit
                        }
                    };
                    let (r, wall) = timed(|| s.advance(0.0, span));
                    let st = r?;
                    if best.as_ref().is_none_or(|b: &(f64, _, _, _, _)| wall < b.0) {
                        best = Some((wall, st, span, crit, s));
                    }
                }
                let Some((wall, st, span, crit, s)) = best else {
                    continue;
                };
                let label = if scheme == FluidScheme::Explicit {
                    "explicit"
                } else {
                    "implicit"
                };
                let cells = s.network().n_nodes() as f64;
                let mut row = Row::new()
                    .param(
                        "network",
                        if shape == Shape::Lattice {
                            "lattice"
                        } else {
                            "chain"
                        },
                    )
                    .param("edges", s.network().n_edges())
                    .param("nodes", s.network().n_nodes())
                    .param("scheme", label)
                    .metric("steps", st.steps as f64)
                    .metric("node_updates_per_s", cells * st.steps as f64 / wall)
                    .metric("sim_per_wall", span / wall)
                    .metric("dt_over_critical", st.dt / crit)
                    .wall(wall);
                if scheme == FluidScheme::Implicit {
                    row = row.metric(
                        "pcg_iterations_per_solve",
                        st.iterations as f64 / st.solves.max(1) as f64,
                    );
                }
                rows.push(row);
            }
        }
    }
    Ok(Report::new("fluid", rows, true))
}
