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
    read_gmsh_bytes(path, &bytes, scene)
}

/// Largest N accepted in a `hole:N` / `fracture:N` / `well:N` group name.
const MAX_GROUP_INDEX: usize = 100_000;

/// Reads a Gmsh 4.1 mesh for `scene` from its bytes; `path` names the file in messages.
pub fn read_gmsh_bytes(path: &Path, bytes: &[u8], scene: &LoadedScene) -> Result<Mesh> {
    let bad = |message: String| Error::Mesh {
        path: path.to_path_buf(),
        message,
    };
    if bytes.iter().all(|b| b.is_ascii_whitespace()) {
        return Err(bad("the file is empty".into()));
    }
    match mesh_format(bytes) {
        None => {
            return Err(bad(
                "not a Gmsh file: no $MeshFormat section at its start".into(),
            ))
        }
        Some(v) if v != "4.1" => {
            return Err(bad(format!(
                "$MeshFormat: version {v:?} is not supported; export the mesh as Gmsh 4.1 (ASCII or binary)"
            )))
        }
        Some(_) => {}
    }
    // The declared sizes, before anything is allocated for them.
    let (_, n_elements) = crate::resources::gmsh_counts(path, bytes)?;
    let est = crate::resources::Estimate::from_triangles(n_elements as f64);
    crate::resources::check_triangles(
        est.triangles,
        scene.scene.mesh.max_triangles,
        "$Elements header",
        &bad,
    )?;
    crate::resources::check_memory(est, "$Elements header", &bad)?;
    // mshio is third-party code: a panic inside it (an arithmetic overflow on a crafted header)
    // becomes an error like any other unreadable file.
    let parsed = std::panic::catch_unwind(|| {
        mshio::parse_msh_bytes(bytes).map_err(|e| describe_mshio_error(bytes, &e))
    });
    let msh = match parsed {
        Ok(Ok(m)) => m,
        Ok(Err(e)) => return Err(bad(format!("not a readable Gmsh 4.1 file: {e}"))),
        Err(_) => {
            return Err(bad(
                "not a readable Gmsh 4.1 file: the reader failed on a malformed section".into(),
            ))
        }
    };
    let names = physical_names(bytes);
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
    // Every directed edge of the counter-clockwise triangles is used once at most: twice means
    // two triangles lie on the same side of it (a folded / inverted triangle or a duplicate).
    let mut directed: HashMap<(u32, u32), usize> = HashMap::new();
    for (k, (t, z)) in tris_tags.iter().enumerate() {
        let mut tri = t.map(|tag| index[&tag]);
        if tri[0] == tri[1] || tri[1] == tri[2] || tri[0] == tri[2] {
            return Err(bad(format!(
                "$Elements: triangle {} uses node {} twice (nodes {t:?}): zero area",
                k + 1,
                if t[0] == t[1] || t[0] == t[2] {
                    t[0]
                } else {
                    t[1]
                }
            )));
        }
        let [a, b, c] = tri.map(|v| mesh.points[v as usize]);
        let area2 = (b[0] - a[0]) * (c[1] - a[1]) - (c[0] - a[0]) * (b[1] - a[1]);
        let longest2 = [(a, b), (b, c), (c, a)]
            .iter()
            .map(|(p, q)| (q[0] - p[0]).powi(2) + (q[1] - p[1]).powi(2))
            .fold(0.0, f64::max);
        if !(area2.abs() > 1e-10 * longest2) {
            return Err(bad(format!(
                "$Elements: triangle {} (nodes {t:?}) has zero area (its nodes are collinear or coincide)",
                k + 1
            )));
        }
        if area2 < 0.0 {
            tri.swap(1, 2);
        }
        for e in 0..3 {
            let key = (tri[e], tri[(e + 1) % 3]);
            if let Some(other) = directed.insert(key, k) {
                let tags = |t: usize| tris_tags[t].0;
                return Err(bad(format!(
                    "$Elements: triangles {} (nodes {:?}) and {} (nodes {:?}) overlap across their common edge: an inverted (folded) or duplicate triangle",
                    other + 1,
                    tags(other),
                    k + 1,
                    t
                )));
            }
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
        let n_of = [numbered("hole"), numbered("fracture"), numbered("well")];
        if let Some(n) = n_of.iter().flatten().find(|&&n| n >= MAX_GROUP_INDEX) {
            return Err(bad(format!(
                "$PhysicalNames: group '{name}': index {n} is too large (at most {})",
                MAX_GROUP_INDEX - 1
            )));
        }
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

/// `line N: in <section> > <part>: <what>` from mshio's backtrace (innermost location).
fn describe_mshio_error(bytes: &[u8], e: &mshio::MshParserError<&[u8]>) -> String {
    let trace = e.filtered_backtrace();
    let Some((at, kind)) = trace.first() else {
        return "unknown error".into();
    };
    let offset = bytes.len().saturating_sub(at.len());
    let line = bytes[..offset].iter().filter(|&&c| c == b'\n').count() + 1;
    let contexts: Vec<String> = trace[1..]
        .iter()
        .rev()
        .map(|(_, k)| k.context().map(str::to_string).unwrap_or(k.to_string()))
        .collect();
    let what = kind
        .context()
        .map(str::to_string)
        .unwrap_or(kind.to_string());
    let mut msg = format!("line {line}: ");
    if !contexts.is_empty() {
        msg += &format!("in {}: ", contexts.join(" > "));
    }
    msg += what.trim_end_matches('.');
    if kind.context().is_some() {
        msg += " is missing or malformed";
    }
    msg.chars().take(400).collect()
}

/// The version in `$MeshFormat` (`"4.1"`), if the file starts with that section.
fn mesh_format(bytes: &[u8]) -> Option<String> {
    let text = String::from_utf8_lossy(&bytes[..bytes.len().min(256)]).into_owned();
    let rest = text.trim_start().strip_prefix("$MeshFormat")?;
    rest.split_whitespace().next().map(str::to_string)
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
