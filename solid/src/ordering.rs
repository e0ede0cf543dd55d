//! Spatial renumbering for memory locality. The solver works on a copy of the discretisation
//! whose triangles are sorted along a Morton (Z-order) curve of their centroids and whose nodes
//! are numbered in order of first appearance over those triangles, so that the nodes an element
//! reads and the force slots a node gathers lie close together in memory. Joint ids (= hydraulic
//! edge ids) are unchanged. The public API of the solver speaks the original ids.

use fdem_scene::discretisation::{Discretisation, Face, Joints};

/// The renumbering: `*_order[internal] = original`, `*_index[original] = internal`.
#[derive(Debug, Clone, Default)]
pub struct Permutation {
    pub node_order: Vec<u32>,
    pub node_index: Vec<u32>,
    pub tri_order: Vec<u32>,
    pub tri_index: Vec<u32>,
}

/// Interleaves the low 16 bits of x and y.
fn morton(x: u32, y: u32) -> u32 {
    fn spread(mut v: u32) -> u32 {
        v &= 0xffff;
        v = (v | (v << 8)) & 0x00ff_00ff;
        v = (v | (v << 4)) & 0x0f0f_0f0f;
        v = (v | (v << 2)) & 0x3333_3333;
        v = (v | (v << 1)) & 0x5555_5555;
        v
    }
    spread(x) | (spread(y) << 1)
}

/// The renumbered copy of `d` and the permutation.
pub fn renumber(d: &Discretisation) -> (Discretisation, Permutation) {
    let nt = d.triangles.len();
    let cent: Vec<[f64; 2]> = d
        .triangles
        .iter()
        .map(|t| {
            let p = t.map(|k| d.nodes[k as usize]);
            [
                (p[0][0] + p[1][0] + p[2][0]) / 3.0,
                (p[0][1] + p[1][1] + p[2][1]) / 3.0,
            ]
        })
        .collect();
    let (mut lo, mut hi) = ([f64::INFINITY; 2], [f64::NEG_INFINITY; 2]);
    for c in &cent {
        for k in 0..2 {
            lo[k] = lo[k].min(c[k]);
            hi[k] = hi[k].max(c[k]);
        }
    }
    let span = (hi[0] - lo[0]).max(hi[1] - lo[1]).max(f64::MIN_POSITIVE);
    let q = |v: f64, k: usize| (((v - lo[k]) / span) * 65535.0).clamp(0.0, 65535.0) as u32;
    let mut tri_order: Vec<u32> = (0..nt as u32).collect();
    tri_order.sort_by_key(|&t| {
        (
            morton(q(cent[t as usize][0], 0), q(cent[t as usize][1], 1)),
            t,
        )
    });
    let mut tri_index = vec![0u32; nt];
    for (i, &t) in tri_order.iter().enumerate() {
        tri_index[t as usize] = i as u32;
    }
    let nn = d.nodes.len();
    let mut node_index = vec![u32::MAX; nn];
    let mut node_order = Vec::with_capacity(nn);
    for &t in &tri_order {
        for &k in &d.triangles[t as usize] {
            if node_index[k as usize] == u32::MAX {
                node_index[k as usize] = node_order.len() as u32;
                node_order.push(k);
            }
        }
    }
    // Nodes no triangle uses (none in a valid discretisation) keep a place at the end.
    for k in 0..nn as u32 {
        if node_index[k as usize] == u32::MAX {
            node_index[k as usize] = node_order.len() as u32;
            node_order.push(k);
        }
    }
    let ni = |k: u32| node_index[k as usize];
    let mut out = Discretisation {
        nodes: node_order.iter().map(|&k| d.nodes[k as usize]).collect(),
        node_vertex: node_order
            .iter()
            .map(|&k| d.node_vertex[k as usize])
            .collect(),
        triangles: tri_order
            .iter()
            .map(|&t| d.triangles[t as usize].map(ni))
            .collect(),
        in_zone: tri_order
            .iter()
            .map(|&t| d.in_zone.get(t as usize).copied().unwrap_or(false))
            .collect(),
        joints: Joints {
            vertices: d.joints.vertices.clone(),
            triangles: d
                .joints
                .triangles
                .iter()
                .map(|t| t.map(|k| tri_index[k as usize]))
                .collect(),
            nodes: d.joints.nodes.iter().map(|n| n.map(ni)).collect(),
            fracture: d.joints.fracture.clone(),
        },
        faces: d
            .faces
            .iter()
            .map(|(name, faces)| {
                let f = faces
                    .iter()
                    .map(|f| Face {
                        triangle: tri_index[f.triangle as usize],
                        nodes: f.nodes.map(ni),
                        vertices: f.vertices,
                    })
                    .collect();
                (name.clone(), f)
            })
            .collect(),
        vertex_offsets: d.vertex_offsets.clone(),
        vertex_nodes: vec![],
    };
    let n_vertices = d.vertex_offsets.len().saturating_sub(1);
    for v in 0..n_vertices as u32 {
        let mut ids: Vec<u32> = d.nodes_of_vertex(v).iter().map(|&k| ni(k)).collect();
        ids.sort_unstable();
        out.vertex_nodes.extend(ids);
    }
    (
        out,
        Permutation {
            node_order,
            node_index,
            tri_order,
            tri_index,
        },
    )
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn renumbering_is_a_permutation_that_keeps_the_geometry() {
        let model = crate::bench::jointed_square(0.1).unwrap();
        let (d, p) = renumber(&model.disc);
        for (i, &k) in p.node_order.iter().enumerate() {
            assert_eq!(p.node_index[k as usize] as usize, i);
            assert_eq!(d.nodes[i], model.disc.nodes[k as usize]);
        }
        for (t, &o) in p.tri_order.iter().enumerate() {
            let a = d.triangles[t].map(|k| d.nodes[k as usize]);
            let b = model.disc.triangles[o as usize].map(|k| model.disc.nodes[k as usize]);
            assert_eq!(a, b);
        }
        for j in 0..d.joints.len() {
            let a = d.joints.nodes[j].map(|k| d.nodes[k as usize]);
            let b = model.disc.joints.nodes[j].map(|k| model.disc.nodes[k as usize]);
            assert_eq!(a, b);
        }
    }
}
