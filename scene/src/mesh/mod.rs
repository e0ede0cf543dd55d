//! Triangle meshes: the built-in mesher, Gmsh import, and quality statistics.

mod builtin;
mod gmsh;
mod quality;

pub(crate) use builtin::dist_to_segment;
pub use builtin::point_in_polygon;
pub use builtin::{mesh_scene_geometry, SizeField};
pub use gmsh::{read_gmsh, read_gmsh_bytes};
pub use quality::Quality;

use crate::error::Result;
use crate::load::LoadedScene;
use std::collections::BTreeMap;

/// A 2D mesh of 3-node triangles with the edges that carry meaning tagged.
///
/// Vertex and triangle numbering is deterministic: the same scene gives the same mesh, node for
/// node. Triangles are counter-clockwise.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct Mesh {
    /// Vertex coordinates, m.
    pub points: Vec<[f64; 2]>,
    /// Vertex indices of each triangle, counter-clockwise.
    pub triangles: Vec<[u32; 3]>,
    /// Named outer boundary edge groups (`left`, `right`, `top`, `bottom`, or Gmsh physical
    /// line names), each edge oriented with the domain on its left.
    pub boundaries: BTreeMap<String, Vec<[u32; 2]>>,
    /// Edges of each hole boundary (`hole:N`), oriented with the solid on their left.
    pub holes: Vec<Vec<[u32; 2]>>,
    /// Edges of each preset fracture, ordered from its `from` end to its `to` end.
    pub fractures: Vec<Vec<[u32; 2]>>,
    /// Edges of each well, ordered along its polyline.
    pub wells: Vec<Vec<[u32; 2]>>,
    /// Per triangle: lies inside the joint zone. `None` = decided by the scene's `[joints]`.
    pub joint_zone: Option<Vec<bool>>,
}

impl Mesh {
    /// Edges of a named boundary: `left`/`right`/`top`/`bottom`/Gmsh name, or `hole:N`.
    pub fn boundary_edges(&self, name: &str) -> Option<&[[u32; 2]]> {
        if let Some(n) = name
            .strip_prefix("hole:")
            .and_then(|n| n.parse::<usize>().ok())
        {
            return self.holes.get(n).map(|v| v.as_slice());
        }
        self.boundaries.get(name).map(|v| v.as_slice())
    }

    /// SHA-256 over coordinates and connectivity: equal hashes mean identical meshes.
    pub fn hash(&self) -> String {
        use sha2::{Digest, Sha256};
        let mut h = Sha256::new();
        for p in &self.points {
            h.update(p[0].to_le_bytes());
            h.update(p[1].to_le_bytes());
        }
        for t in &self.triangles {
            for v in t {
                h.update(v.to_le_bytes());
            }
        }
        let groups = self
            .boundaries
            .values()
            .chain(&self.holes)
            .chain(&self.fractures)
            .chain(&self.wells);
        for g in groups {
            h.update((g.len() as u64).to_le_bytes());
            for e in g {
                h.update(e[0].to_le_bytes());
                h.update(e[1].to_le_bytes());
            }
        }
        h.finalize().iter().map(|b| format!("{b:02x}")).collect()
    }

    /// Signed area of triangle `t`, m² (> 0 for counter-clockwise).
    pub fn area(&self, t: usize) -> f64 {
        crate::geometry::signed_area(&self.triangles[t].map(|v| self.points[v as usize]))
    }
}

/// Meshes a scene: the Gmsh file when `mesh.file` is set, else the built-in mesher.
pub fn mesh_scene(scene: &LoadedScene) -> Result<Mesh> {
    match &scene.scene.mesh.file {
        Some(f) => read_gmsh(&scene.resolve(f), scene),
        None => {
            let est = crate::resources::Estimate::from_triangles(
                crate::resources::builtin_triangles(&scene.scene),
            );
            crate::resources::check_memory(est, "the built-in mesher", |m| {
                scene.error("mesh.size", m)
            })?;
            mesh_scene_geometry(scene)
        }
    }
}

/// Common last step of both mesh sources: boundary and hole edges are oriented so that their
/// triangle lies on their left and chained in order; fractures and wells are chained from their
/// first point.
pub(crate) fn finish(mesh: &mut Mesh, fracture_starts: &[[f64; 2]], well_starts: &[[f64; 2]]) {
    let mut owner: BTreeMap<(u32, u32), bool> = BTreeMap::new();
    for t in &mesh.triangles {
        for k in 0..3 {
            owner.insert((t[k], t[(k + 1) % 3]), true);
        }
    }
    let orient = |edges: &mut Vec<[u32; 2]>| {
        for e in edges.iter_mut() {
            if !owner.contains_key(&(e[0], e[1])) {
                e.swap(0, 1);
            }
        }
        *edges = chain(edges, true, None);
    };
    for edges in mesh.boundaries.values_mut() {
        orient(edges);
    }
    for edges in mesh.holes.iter_mut() {
        orient(edges);
    }
    let nearest = |points: &[[f64; 2]], edges: &[[u32; 2]], p: [f64; 2]| {
        edges.iter().flatten().copied().min_by(|&a, &b| {
            let (pa, pb) = (points[a as usize], points[b as usize]);
            let da = (pa[0] - p[0]).hypot(pa[1] - p[1]);
            let db = (pb[0] - p[0]).hypot(pb[1] - p[1]);
            da.total_cmp(&db).then(a.cmp(&b))
        })
    };
    for (i, edges) in mesh.fractures.iter_mut().enumerate() {
        let start = fracture_starts
            .get(i)
            .and_then(|&p| nearest(&mesh.points, edges, p));
        *edges = chain(edges, false, start);
    }
    for (i, edges) in mesh.wells.iter_mut().enumerate() {
        let start = well_starts
            .get(i)
            .and_then(|&p| nearest(&mesh.points, edges, p));
        *edges = chain(edges, false, start);
    }
}

/// Orders edges into chains. `oriented`: follow edge directions, starting where a chain has no
/// incoming edge (or at the smallest vertex of a loop). Otherwise edges are flipped as needed,
/// starting at `start`, else at the smallest vertex of degree one.
fn chain(edges: &[[u32; 2]], oriented: bool, start: Option<u32>) -> Vec<[u32; 2]> {
    let mut adj: BTreeMap<u32, Vec<(u32, usize)>> = BTreeMap::new();
    let mut indeg: BTreeMap<u32, usize> = BTreeMap::new();
    for (k, e) in edges.iter().enumerate() {
        adj.entry(e[0]).or_default().push((e[1], k));
        if !oriented {
            adj.entry(e[1]).or_default().push((e[0], k));
        }
        *indeg.entry(e[1]).or_default() += 1;
        indeg.entry(e[0]).or_default();
    }
    let mut used = vec![false; edges.len()];
    let mut out = Vec::with_capacity(edges.len());
    let mut next_start = start;
    while out.len() < edges.len() {
        let s = next_start.take().unwrap_or_else(|| {
            let free = |v: &u32| adj[v].iter().any(|&(_, k)| !used[k]);
            let pick = if oriented {
                indeg
                    .iter()
                    .find(|(v, &d)| d == 0 && adj.contains_key(v) && free(v))
                    .map(|(v, _)| *v)
            } else {
                adj.iter()
                    .find(|(v, n)| n.len() == 1 && free(v))
                    .map(|(v, _)| *v)
            };
            pick.unwrap_or_else(|| *adj.keys().find(|v| free(v)).unwrap())
        });
        let mut v = s;
        while let Some(&(w, k)) = adj.get(&v).and_then(|n| n.iter().find(|&&(_, k)| !used[k])) {
            used[k] = true;
            out.push([v, w]);
            v = w;
        }
    }
    out
}
