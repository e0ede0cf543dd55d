//! Gmsh 4.1 `.msh` import (ASCII or binary) with physical groups mapped to meaning.
//!
//! Physical group names (case-sensitive):
//! - curves named `hole:N` → hole N's boundary; `fracture:N` (or `fracture`, = `fracture:0`)
//!   → preset fracture N; `well:N` → well N; any other curve name → a boundary edge group of
//!   that name (so `[[boundary]] edge = "left"` works when a curve group is called `left`);
//! - a surface group named `joints` marks the joint zone (without it the scene's `[joints]`
//!   zones decide);
//! - unnamed physical groups are called `physical:TAG`.
//!
//! mshio ignores `$PhysicalNames`, so that section is read here. When node tags are contiguous
//! mshio does not keep them; they are then taken to run from the smallest tag in block order,
//! which is how Gmsh writes them.

use super::Mesh;
use crate::error::{Error, Result};
use crate::load::LoadedScene;
use mshio::mshfile::ElementType;
use std::collections::{BTreeMap, HashMap};
use std::path::Path;

/// Reads a Gmsh 4.1 mesh for `scene`.
pub fn read_gmsh(path: &Path, scene: &LoadedScene) -> Result<Mesh> {
    let bytes = std::fs::read(path).map_err(|e| Error::io(path, e))?;
    let bad = |message: String| Error::Mesh {
        path: path.to_path_buf(),
        message,
    };
    let msh = mshio::parse_msh_bytes(&bytes).map_err(|e| {
        bad(format!(
            "not a readable Gmsh 4.1 file: {}",
            first_line(&format!("{e:?}"))
        ))
    })?;
    let names = physical_names(&bytes);
    let name_of = |dim: i32, tag: i32| {
        names
            .get(&(dim, tag))
            .cloned()
            .unwrap_or(format!("physical:{tag}"))
    };

    let entities = msh
        .data
        .entities
        .as_ref()
        .ok_or_else(|| bad("the file has no $Entities section".into()))?;
    let curve_groups: HashMap<i32, Vec<String>> = entities
        .curves
        .iter()
        .map(|c| {
            (
                c.tag,
                c.physical_tags
                    .iter()
                    .map(|&t| name_of(1, t.abs()))
                    .collect(),
            )
        })
        .collect();
    let surface_groups: HashMap<i32, Vec<String>> = entities
        .surfaces
        .iter()
        .map(|c| {
            (
                c.tag,
                c.physical_tags
                    .iter()
                    .map(|&t| name_of(2, t.abs()))
                    .collect(),
            )
        })
        .collect();

    // Nodes: tag → coordinates.
    let nodes = msh
        .data
        .nodes
        .as_ref()
        .ok_or_else(|| bad("the file has no $Nodes section".into()))?;
    let mut coords: BTreeMap<u64, [f64; 2]> = BTreeMap::new();
    let mut next_tag = nodes.min_node_tag;
    for block in &nodes.node_blocks {
        match &block.node_tags {
            Some(map) => {
                for (&tag, &i) in map {
                    coords.insert(tag, [block.nodes[i].x, block.nodes[i].y]);
                }
            }
            None => {
                for n in &block.nodes {
                    coords.insert(next_tag, [n.x, n.y]);
                    next_tag += 1;
                }
            }
        }
    }
    for (tag, p) in &coords {
        if !(p[0].is_finite() && p[1].is_finite()) {
            return Err(bad(format!("node {tag} has non-finite coordinates")));
        }
    }

    let elements = msh
        .data
        .elements
        .as_ref()
        .ok_or_else(|| bad("the file has no $Elements section".into()))?;
    let mut tris_tags: Vec<([u64; 3], bool)> = vec![];
    let mut lines: Vec<([u64; 2], String)> = vec![];
    for block in &elements.element_blocks {
        match block.element_type {
            ElementType::Tri3 => {
                let in_zone = surface_groups.get(&block.entity_tag).is_some_and(|g| g.iter().any(|n| n == "joints"));
                for e in &block.elements {
                    tris_tags.push(([e.nodes[0], e.nodes[1], e.nodes[2]], in_zone));
                }
            }
            ElementType::Lin2 => {
                for name in curve_groups.get(&block.entity_tag).into_iter().flatten() {
                    for e in &block.elements {
                        lines.push(([e.nodes[0], e.nodes[1]], name.clone()));
                    }
                }
            }
            ElementType::Pnt => {}
            other => {
                return Err(bad(format!(
                    "element type {other:?} is not supported: mesh with 3-node triangles (Mesh.ElementOrder = 1, no recombination)"
                )))
            }
        }
    }
    if tris_tags.is_empty() {
        return Err(bad("the file has no 3-node triangles".into()));
    }

    // Renumber the nodes the triangles use, in tag order.
    let mut index: BTreeMap<u64, u32> = BTreeMap::new();
    for (t, _) in &tris_tags {
        for tag in t {
            if !coords.contains_key(tag) {
                return Err(bad(format!(
                    "a triangle refers to node {tag}, which is not defined"
                )));
            }
            index.insert(*tag, 0);
        }
    }
    let mut mesh = Mesh::default();
    for (k, (tag, i)) in index.iter_mut().enumerate() {
        *i = k as u32;
        mesh.points.push(coords[tag]);
    }
    let mut zone = vec![];
    for (t, z) in &tris_tags {
        let mut tri = t.map(|tag| index[&tag]);
        let [a, b, c] = tri.map(|v| mesh.points[v as usize]);
        let area2 = (b[0] - a[0]) * (c[1] - a[1]) - (c[0] - a[0]) * (b[1] - a[1]);
        if area2 == 0.0 {
            return Err(bad(format!("triangle with nodes {t:?} has zero area")));
        }
        if area2 < 0.0 {
            tri.swap(1, 2);
        }
        mesh.triangles.push(tri);
        zone.push(*z);
    }
    if zone.iter().any(|&z| z) {
        mesh.joint_zone = Some(zone);
    }

    // Tagged lines.
    let indexed = |n: u64| index.get(&n).copied();
    for (l, name) in lines {
        let (Some(a), Some(b)) = (indexed(l[0]), indexed(l[1])) else {
            return Err(bad(format!(
                "line element on '{name}' uses a node that no triangle uses"
            )));
        };
        let numbered = |prefix: &str| -> Option<usize> {
            if name == prefix {
                Some(0)
            } else {
                name.strip_prefix(prefix)?.strip_prefix(':')?.parse().ok()
            }
        };
        let grow = |v: &mut Vec<Vec<[u32; 2]>>, n: usize| {
            if v.len() <= n {
                v.resize(n + 1, vec![]);
            }
        };
        if let Some(n) = numbered("hole") {
            grow(&mut mesh.holes, n);
            mesh.holes[n].push([a, b]);
        } else if let Some(n) = numbered("fracture") {
            grow(&mut mesh.fractures, n);
            mesh.fractures[n].push([a, b]);
        } else if let Some(n) = numbered("well") {
            grow(&mut mesh.wells, n);
            mesh.wells[n].push([a, b]);
        } else {
            mesh.boundaries.entry(name).or_default().push([a, b]);
        }
    }
    let s = &scene.scene;
    if !s.fractures.is_empty() {
        return Err(scene.error(
            "fractures",
            "with mesh.file the preset fractures come from the mesh's physical lines fracture:N; remove [[fractures]]",
        ));
    }
    if mesh.holes.len() != s.domain.holes.len() {
        return Err(scene.error(
            "domain.holes",
            format!(
                "the mesh has {} hole group(s) (hole:N) but the scene lists {}",
                mesh.holes.len(),
                s.domain.holes.len()
            ),
        ));
    }
    if mesh.wells.len() > s.wells.len() {
        return Err(scene.error(
            "wells",
            format!(
                "the mesh has {} well group(s) (well:N) but the scene lists {}",
                mesh.wells.len(),
                s.wells.len()
            ),
        ));
    }
    let well_starts: Vec<[f64; 2]> = s.wells.iter().map(|w| w.points[0]).collect();
    super::finish(&mut mesh, &[], &well_starts);
    Ok(mesh)
}

fn first_line(s: &str) -> String {
    s.lines().next().unwrap_or("").chars().take(200).collect()
}

/// `$PhysicalNames`: (dimension, tag) → name. The section is text even in binary files.
fn physical_names(bytes: &[u8]) -> HashMap<(i32, i32), String> {
    let mut out = HashMap::new();
    let text = String::from_utf8_lossy(bytes);
    let Some(start) = text.find("$PhysicalNames") else {
        return out;
    };
    let Some(end) = text[start..].find("$EndPhysicalNames") else {
        return out;
    };
    for line in text[start..start + end].lines().skip(2) {
        let mut parts = line.splitn(3, char::is_whitespace);
        let (Some(d), Some(t), Some(n)) = (parts.next(), parts.next(), parts.next()) else {
            continue;
        };
        if let (Ok(d), Ok(t)) = (d.parse(), t.parse()) {
            out.insert((d, t), n.trim().trim_matches('"').to_string());
        }
    }
    out
}
