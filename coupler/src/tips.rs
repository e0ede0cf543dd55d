//! Fracture geometry from the exchanged arrays: tips of the broken network and PNG snapshots of
//! the fractures coloured by pressure.

use crate::participant::Exchange;
use fdem_plot::Segment;
use fdem_scene::network::EdgeKind;
use fdem_scene::{Model, Network, Result};
use std::path::Path;

/// Fracture tips: hydraulic nodes where exactly one broken joint edge ends, off the holes
/// (reference coordinates, m), sorted by x then y.
pub fn fracture_tips(net: &Network, broken: &[bool]) -> Vec<[f64; 2]> {
    let mut degree = vec![0u32; net.n_nodes()];
    for (e, nodes) in net.edge_nodes.iter().enumerate() {
        if broken.get(e) == Some(&true) && matches!(net.edge_kind[e], EdgeKind::Joint { .. }) {
            for &n in nodes {
                degree[n as usize] += 1;
            }
        }
    }
    let mut tips: Vec<[f64; 2]> = (0..net.n_nodes())
        .filter(|&i| degree[i] == 1 && net.node_hole[i].is_none())
        .map(|i| net.node_xy[i])
        .collect();
    tips.sort_by(|a, b| a[0].total_cmp(&b[0]).then(a[1].total_cmp(&b[1])));
    tips
}

/// The domain outline, holes and wells as grey context lines.
pub fn context_lines(model: &Model) -> Vec<([f64; 2], [f64; 2])> {
    let m = &model.mesh;
    let p = |v: u32| m.points[v as usize];
    m.boundaries
        .values()
        .chain(m.holes.iter())
        .chain(m.wells.iter())
        .flatten()
        .map(|e| (p(e[0]), p(e[1])))
        .collect()
}

/// A PNG of the broken edges and wells coloured by the mean pressure of their two nodes.
pub fn snapshot_png(
    model: &Model,
    context: &[([f64; 2], [f64; 2])],
    ex: &Exchange,
    t: f64,
    path: &Path,
) -> Result<()> {
    let net = &model.network;
    let segments: Vec<Segment> = net
        .edge_nodes
        .iter()
        .enumerate()
        .filter(|&(e, _)| ex.broken[e])
        .map(|(_, &[a, b])| Segment {
            a: net.node_xy[a as usize],
            b: net.node_xy[b as usize],
            value: 0.5
                * (ex.pressure.get(a as usize).copied().unwrap_or(0.0)
                    + ex.pressure.get(b as usize).copied().unwrap_or(0.0)),
        })
        .collect();
    let title = format!(
        "{} — t = {t:.4e} s, {} broken edges",
        model.scene.name(),
        segments.len()
    );
    let view = model.scene.scene.output.view;
    fdem_plot::save_segments_png(
        context,
        &segments,
        None,
        view,
        &title,
        "pressure, Pa",
        path,
        1000,
    )
    .map_err(fdem_scene::Error::Other)
}
