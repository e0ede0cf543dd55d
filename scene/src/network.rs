//! The hydraulic network (DESIGN §4, §7), fixed at load time.
//!
//! **Nodes**: the mesh vertices that lie on a joint edge, on a well, or on the boundary of a
//! pressurised hole (a hole with an `[[injection]]`), one per mesh vertex however many FDEM
//! nodes sit there, numbered in increasing mesh-vertex order.
//! **Edges**: first every joint edge in joint order (hydraulic edge `e < n_joints` is joint `e`,
//! its ends in the joint's `[v0, v1]` order), then the well conduit edges, well by well along each
//! polyline. A well edge that coincides with a joint edge gives two parallel edges.
//! `n_nodes` and `n_edges` size the exchange arrays of the coupling interface.

use crate::discretisation::Discretisation;
use crate::mesh::Mesh;
use crate::scene::Scene;
use serde::Serialize;

/// What a hydraulic edge is.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(tag = "kind", rename_all = "lowercase")]
pub enum EdgeKind {
    /// A joint edge (a potential or preset fracture segment).
    Joint { joint: u32, preset: bool },
    /// A well conduit edge of well `well`.
    Well { well: u32 },
}

/// The network topology. Structure of arrays; index = hydraulic node or edge id.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Network {
    /// Mesh vertex of each node.
    pub node_vertex: Vec<u32>,
    /// Coordinates of each node, m.
    pub node_xy: Vec<[f64; 2]>,
    /// The pressurised hole a node lies on, if any.
    pub node_hole: Vec<Option<u32>>,
    /// End nodes of each edge.
    pub edge_nodes: Vec<[u32; 2]>,
    pub edge_kind: Vec<EdgeKind>,
    /// Initial length of each edge, m.
    pub edge_length: Vec<f64>,
}

impl Network {
    pub fn n_nodes(&self) -> usize {
        self.node_vertex.len()
    }
    pub fn n_edges(&self) -> usize {
        self.edge_nodes.len()
    }

    /// Builds the network of a discretised mesh.
    pub fn build(mesh: &Mesh, disc: &Discretisation, scene: &Scene) -> Network {
        let mut is_node = vec![false; mesh.points.len()];
        for v in disc.joints.vertices.iter().flatten() {
            is_node[*v as usize] = true;
        }
        for e in mesh.wells.iter().flatten().flatten() {
            is_node[*e as usize] = true;
        }
        let mut hole_of = vec![None; mesh.points.len()];
        for inj in &scene.injection {
            if let Some(h) = inj.hole {
                for e in mesh.holes.get(h).into_iter().flatten().flatten() {
                    is_node[*e as usize] = true;
                    hole_of[*e as usize] = Some(h as u32);
                }
            }
        }
        let mut net = Network::default();
        let mut id = vec![u32::MAX; mesh.points.len()];
        for (v, _) in is_node.iter().enumerate().filter(|(_, &n)| n) {
            id[v] = net.node_vertex.len() as u32;
            net.node_vertex.push(v as u32);
            net.node_xy.push(mesh.points[v]);
            net.node_hole.push(hole_of[v]);
        }
        let len = |a: u32, b: u32| {
            let (p, q) = (mesh.points[a as usize], mesh.points[b as usize]);
            (p[0] - q[0]).hypot(p[1] - q[1])
        };
        for (j, v) in disc.joints.vertices.iter().enumerate() {
            net.edge_nodes.push([id[v[0] as usize], id[v[1] as usize]]);
            net.edge_kind.push(EdgeKind::Joint {
                joint: j as u32,
                preset: disc.joints.fracture[j].is_some(),
            });
            net.edge_length.push(len(v[0], v[1]));
        }
        for (w, edges) in mesh.wells.iter().enumerate() {
            for e in edges {
                net.edge_nodes.push([id[e[0] as usize], id[e[1] as usize]]);
                net.edge_kind.push(EdgeKind::Well { well: w as u32 });
                net.edge_length.push(len(e[0], e[1]));
            }
        }
        net
    }

    /// The node nearest to `p` and its distance, m (`None` for an empty network).
    pub fn nearest_node(&self, p: [f64; 2]) -> Option<(u32, f64)> {
        self.node_xy
            .iter()
            .enumerate()
            .map(|(i, q)| (i as u32, (q[0] - p[0]).hypot(q[1] - p[1])))
            .min_by(|a, b| a.1.total_cmp(&b.1).then(a.0.cmp(&b.0)))
    }

    /// The topology as the documented JSON file of `fdem network` (format `fdem.network.v1`,
    /// see `docs/network.md`).
    pub fn to_json(&self) -> serde_json::Value {
        let nodes: Vec<_> = (0..self.n_nodes())
            .map(|i| {
                serde_json::json!({
                    "id": i, "vertex": self.node_vertex[i],
                    "x": self.node_xy[i][0], "y": self.node_xy[i][1],
                    "hole": self.node_hole[i],
                })
            })
            .collect();
        let edges: Vec<_> = (0..self.n_edges())
            .map(|e| {
                let mut v = serde_json::to_value(self.edge_kind[e]).unwrap_or_default();
                v["id"] = e.into();
                v["nodes"] = serde_json::json!(self.edge_nodes[e]);
                v["length"] = self.edge_length[e].into();
                v
            })
            .collect();
        serde_json::json!({
            "format": "fdem.network.v1",
            "n_nodes": self.n_nodes(),
            "n_edges": self.n_edges(),
            "nodes": nodes,
            "edges": edges,
        })
    }
}
