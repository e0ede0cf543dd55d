//! The built-in mesher: constrained Delaunay triangulation with graded refinement (spade).
//!
//! Steps: (1) the domain sides, hole polygons, fractures and wells become line pieces, split at
//! their mutual crossings so that no two constraints cross; (2) each piece is divided following
//! the size field; (3) faces larger than the local size get their centroid inserted until none is
//! (spade's `refine` has no size field); (4) `refine` enforces the minimum angle; (5) faces inside
//! holes are dropped, vertices renumbered in insertion order, and the tagged edges recovered
//! geometrically (refinement splits constraint edges and drops their tags).
//! Every step runs in a fixed order, so the same scene gives the same mesh, node for node.

use super::Mesh;
use crate::error::Result;
use crate::load::LoadedScene;
use spade::{
    AngleLimit, ConstrainedDelaunayTriangulation, Point2, RefinementParameters, Triangulation,
};

type Cdt = ConstrainedDelaunayTriangulation<Point2<f64>>;

/// Target element size h(x) = min(size, size_near + grading · distance to the nearest feature).
#[derive(Debug, Clone)]
pub struct SizeField {
    pub size: f64,
    pub size_near: f64,
    pub grading: f64,
    /// Feature segments (fractures, wells), m.
    pub segments: Vec<[[f64; 2]; 2]>,
    /// Feature circles (holes): centre and radius, m.
    pub circles: Vec<([f64; 2], f64)>,
    /// Joint-zone polygons inside which the size is at most `zone_size`, m.
    pub zones: Vec<Vec<[f64; 2]>>,
    pub zone_size: f64,
}

impl SizeField {
    pub fn from_scene(scene: &LoadedScene) -> Self {
        let s = &scene.scene;
        let mut segments: Vec<[[f64; 2]; 2]> = s.fractures.iter().map(|f| [f.from, f.to]).collect();
        for w in &s.wells {
            segments.extend(w.points.windows(2).map(|p| [p[0], p[1]]));
        }
        segments.extend(s.mesh.lines.iter().copied());
        SizeField {
            size: s.mesh_size(),
            size_near: s.mesh_size_near(),
            grading: s.mesh.grading,
            segments,
            circles: s
                .domain
                .holes
                .iter()
                .map(|h| (h.center, h.radius))
                .collect(),
            zones: s
                .joints
                .as_ref()
                .map(|j| j.zones.clone())
                .unwrap_or_default(),
            zone_size: s.mesh.zone_size,
        }
    }

    /// Target edge length at `p`, m. Continuous: outside a zone the zone bound grows with the
    /// distance to it at the same rate as near features.
    pub fn at(&self, p: [f64; 2]) -> f64 {
        let mut h = self.size;
        if self.zone_size > 0.0 {
            for z in &self.zones {
                let d = if point_in_polygon(p, z) {
                    0.0
                } else {
                    (0..z.len())
                        .map(|k| dist_to_segment(p, z[k], z[(k + 1) % z.len()]))
                        .fold(f64::INFINITY, f64::min)
                };
                h = h.min(self.zone_size + self.grading * d);
            }
        }
        if self.size_near < h {
            let mut d = f64::INFINITY;
            for s in &self.segments {
                d = d.min(dist_to_segment(p, s[0], s[1]));
            }
            for (c, r) in &self.circles {
                d = d.min((dist(p, *c) - r).abs());
            }
            h = h.min(self.size_near + self.grading * d);
        }
        h
    }
}

fn dist(a: [f64; 2], b: [f64; 2]) -> f64 {
    ((a[0] - b[0]).powi(2) + (a[1] - b[1]).powi(2)).sqrt()
}

fn lerp(a: [f64; 2], b: [f64; 2], t: f64) -> [f64; 2] {
    [a[0] + t * (b[0] - a[0]), a[1] + t * (b[1] - a[1])]
}

/// Parameter of the projection of p on segment ab, clamped to [0, 1].
fn project(p: [f64; 2], a: [f64; 2], b: [f64; 2]) -> f64 {
    let (dx, dy) = (b[0] - a[0], b[1] - a[1]);
    let l2 = dx * dx + dy * dy;
    if l2 == 0.0 {
        return 0.0;
    }
    (((p[0] - a[0]) * dx + (p[1] - a[1]) * dy) / l2).clamp(0.0, 1.0)
}

pub(crate) fn dist_to_segment(p: [f64; 2], a: [f64; 2], b: [f64; 2]) -> f64 {
    dist(p, lerp(a, b, project(p, a, b)))
}

/// Proper crossing of segments ab and cd: parameters (t on ab, u on cd), both in (0, 1) or at ends.
fn crossing(a: [f64; 2], b: [f64; 2], c: [f64; 2], d: [f64; 2]) -> Option<(f64, f64)> {
    let r = [b[0] - a[0], b[1] - a[1]];
    let s = [d[0] - c[0], d[1] - c[1]];
    let den = r[0] * s[1] - r[1] * s[0];
    if den.abs() < 1e-300 {
        return None;
    }
    let q = [c[0] - a[0], c[1] - a[1]];
    let t = (q[0] * s[1] - q[1] * s[0]) / den;
    let u = (q[0] * r[1] - q[1] * r[0]) / den;
    let eps = 1e-12;
    ((-eps..=1.0 + eps).contains(&t) && (-eps..=1.0 + eps).contains(&u)).then_some((t, u))
}

/// What a constraint line is, for recovering edge tags after refinement.
#[derive(Debug, Clone, Copy, PartialEq)]
enum Tag {
    Side(usize),
    Hole(usize),
    Fracture(usize),
    Well(usize),
    /// A `mesh.lines` constraint: edges, no meaning.
    Line,
}

/// A straight constraint piece with the points where it must be split (parameter, point).
struct Line {
    a: [f64; 2],
    b: [f64; 2],
    tag: Tag,
    splits: Vec<(f64, [f64; 2])>,
}

const SIDES: [&str; 4] = ["bottom", "right", "top", "left"];

/// Meshes the scene's rectangle, holes, fractures and wells.
pub fn mesh_scene_geometry(scene: &LoadedScene) -> Result<Mesh> {
    let s = &scene.scene;
    let field = SizeField::from_scene(scene);
    let [x0, y0] = s.domain.origin;
    let (x1, y1) = (x0 + s.domain.width, y0 + s.domain.height);
    let scale = s.domain.width.max(s.domain.height);
    let tol = 1e-9 * scale;

    let corners = [[x0, y0], [x1, y0], [x1, y1], [x0, y1]];
    let mut lines: Vec<Line> = (0..4)
        .map(|k| Line {
            a: corners[k],
            b: corners[(k + 1) % 4],
            tag: Tag::Side(k),
            splits: vec![],
        })
        .collect();
    for (i, f) in s.fractures.iter().enumerate() {
        lines.push(Line {
            a: f.from,
            b: f.to,
            tag: Tag::Fracture(i),
            splits: vec![],
        });
    }
    for (i, w) in s.wells.iter().enumerate() {
        for p in w.points.windows(2) {
            lines.push(Line {
                a: p[0],
                b: p[1],
                tag: Tag::Well(i),
                splits: vec![],
            });
        }
    }
    for l in &s.mesh.lines {
        lines.push(Line {
            a: l[0],
            b: l[1],
            tag: Tag::Line,
            splits: vec![],
        });
    }
    let n_features = lines.len();

    // Crossings between features, and feature ends lying on other lines (e.g. on a side).
    for i in 4..n_features {
        for j in 0..i {
            let (li, lj) = (&lines[i], &lines[j]);
            if let Some((t, u)) = crossing(li.a, li.b, lj.a, lj.b) {
                let p = if t.abs() < 1e-9 {
                    li.a
                } else if (1.0 - t).abs() < 1e-9 {
                    li.b
                } else if u.abs() < 1e-9 {
                    lj.a
                } else if (1.0 - u).abs() < 1e-9 {
                    lj.b
                } else {
                    lerp(li.a, li.b, t)
                };
                lines[i].splits.push((t, p));
                lines[j].splits.push((u, p));
            }
        }
    }

    // Hole polygons: uniform angles plus the angles where features end on the circle.
    let mut hole_polys: Vec<Vec<[f64; 2]>> = vec![];
    for (h, hole) in s.domain.holes.iter().enumerate() {
        let c = hole.center;
        let n = if hole.segments > 0 {
            hole.segments
        } else {
            let h_wall = field.at([c[0] + hole.radius, c[1]]);
            ((2.0 * std::f64::consts::PI * hole.radius / h_wall).ceil() as usize).max(12)
        };
        let step = 2.0 * std::f64::consts::PI / n as f64;
        let mut extra: Vec<(f64, [f64; 2])> = vec![];
        for l in &lines[4..n_features] {
            for p in [l.a, l.b] {
                if (dist(p, c) - hole.radius).abs() < 1e-6 * hole.radius {
                    extra.push((
                        (p[1] - c[1])
                            .atan2(p[0] - c[0])
                            .rem_euclid(2.0 * std::f64::consts::PI),
                        p,
                    ));
                }
            }
        }
        let mut pts: Vec<(f64, [f64; 2])> = (0..n)
            .map(|k| k as f64 * step)
            .filter(|a| extra.iter().all(|(e, _)| angle_gap(*a, *e) > 0.3 * step))
            .map(|a| {
                (
                    a,
                    [c[0] + hole.radius * a.cos(), c[1] + hole.radius * a.sin()],
                )
            })
            .collect();
        pts.extend(extra);
        pts.sort_by(|a, b| a.0.total_cmp(&b.0));
        pts.dedup_by(|a, b| dist(a.1, b.1) < tol);
        let poly: Vec<[f64; 2]> = pts.into_iter().map(|(_, p)| p).collect();
        for k in 0..poly.len() {
            lines.push(Line {
                a: poly[k],
                b: poly[(k + 1) % poly.len()],
                tag: Tag::Hole(h),
                splits: vec![],
            });
        }
        hole_polys.push(poly);
    }

    // Divide every line at its splits, then each piece by the size field.
    let mut cdt = Cdt::new();
    let mut chains: Vec<Vec<[f64; 2]>> = vec![];
    for l in &mut lines {
        let mut cuts = vec![(0.0, l.a), (1.0, l.b)];
        cuts.extend(l.splits.iter().copied());
        cuts.sort_by(|a, b| a.0.total_cmp(&b.0));
        cuts.dedup_by(|a, b| dist(a.1, b.1) < tol);
        let mut chain = vec![];
        for w in cuts.windows(2) {
            divide(w[0].1, w[1].1, &field, &mut chain);
        }
        chain.push(cuts.last().unwrap().1);
        chains.push(chain);
    }
    for chain in &chains {
        let handles: Vec<_> = chain
            .iter()
            .map(|p| cdt.insert(Point2::new(p[0], p[1])))
            .collect::<std::result::Result<_, _>>()
            .map_err(|e| {
                scene.error(
                    "domain",
                    format!("the mesher could not insert a point: {e:?}"),
                )
            })?;
        for w in handles.windows(2) {
            if w[0] != w[1] {
                cdt.add_constraint_and_split(w[0], w[1], |p| p);
            }
        }
    }

    let in_hole = |p: [f64; 2]| hole_polys.iter().any(|poly| point_in_polygon(p, poly));
    let max_tris = s.mesh.max_triangles;

    // One layer of points at the apex of the equilateral triangle over every constraint piece,
    // on both sides: triangles along fractures and walls start well shaped, so the angle
    // refinement rarely needs to split a constraint edge (which would break the even spacing).
    let mut layer = Grid::new(field.size_near.min(field.size));
    for (li, chain) in chains.iter().enumerate() {
        for w in chain.windows(2) {
            let (a, b) = (w[0], w[1]);
            let len = dist(a, b);
            if len == 0.0 {
                continue;
            }
            let m = lerp(a, b, 0.5);
            let n = [(a[1] - b[1]) / len, (b[0] - a[0]) / len];
            for side in [1.0, -1.0] {
                let h = 0.5 * 3f64.sqrt() * len;
                let p = [m[0] + side * h * n[0], m[1] + side * h * n[1]];
                let clear = 0.45 * len;
                let inside = p[0] > x0 + clear
                    && p[0] < x1 - clear
                    && p[1] > y0 + clear
                    && p[1] < y1 - clear;
                if !inside || in_hole(p) {
                    continue;
                }
                let near_line = lines
                    .iter()
                    .enumerate()
                    .any(|(k, l)| k != li && dist_to_segment(p, l.a, l.b) < clear);
                if near_line || layer.any_within(p, 0.6 * len) {
                    continue;
                }
                layer.insert(p);
                cdt.insert(Point2::new(p[0], p[1])).map_err(|e| {
                    scene.error(
                        "mesh",
                        format!("the mesher could not insert a point: {e:?}"),
                    )
                })?;
            }
        }
    }

    // Graded size: insert centroids of faces longer than 1.3 × the local target size.
    for _pass in 0..60 {
        let mut new_points = vec![];
        for f in cdt.inner_faces() {
            let v = f.vertices().map(|v| {
                let p = v.position();
                [p.x, p.y]
            });
            let c = [
                (v[0][0] + v[1][0] + v[2][0]) / 3.0,
                (v[0][1] + v[1][1] + v[2][1]) / 3.0,
            ];
            let longest = dist(v[0], v[1]).max(dist(v[1], v[2])).max(dist(v[2], v[0]));
            if longest <= 1.3 * field.at(c) || in_hole(c) {
                continue;
            }
            // A point inside the diametral circle of a constraint edge would make the angle
            // refinement split that edge; leave such faces to the neighbours' insertions.
            let encroaches = f.adjacent_edges().iter().any(|e| {
                cdt.is_constraint_edge(e.as_undirected().fix()) && {
                    let [a, b] = e.vertices().map(|v| [v.position().x, v.position().y]);
                    let m = lerp(a, b, 0.5);
                    dist(c, m) < 0.5 * dist(a, b)
                }
            });
            if !encroaches {
                new_points.push(c);
            }
        }
        if new_points.is_empty() {
            break;
        }
        if 2 * (cdt.num_vertices() + new_points.len()) > max_tris {
            return Err(too_many(scene, max_tris));
        }
        for c in new_points {
            cdt.insert(Point2::new(c[0], c[1])).map_err(|e| {
                scene.error(
                    "mesh",
                    format!("the mesher could not insert a point: {e:?}"),
                )
            })?;
        }
    }

    // Angle refinement.
    let h_min = [field.size_near, field.size, field.zone_size]
        .into_iter()
        .filter(|h| *h > 0.0)
        .fold(f64::INFINITY, f64::min);
    let params = RefinementParameters::<f64>::new()
        .with_angle_limit(AngleLimit::from_deg(s.mesh.min_angle))
        .with_min_required_area(0.002 * h_min * h_min)
        .with_max_additional_vertices(max_tris);
    let result = cdt.refine(params);
    if !result.refinement_complete {
        return Err(too_many(scene, max_tris));
    }

    // Extract triangles outside holes; renumber the vertices they use in spade's order.
    let mut tris_raw: Vec<[usize; 3]> = vec![];
    for f in cdt.inner_faces() {
        let v = f.vertices();
        let p = v.map(|v| {
            let q = v.position();
            [q.x, q.y]
        });
        let c = [
            (p[0][0] + p[1][0] + p[2][0]) / 3.0,
            (p[0][1] + p[1][1] + p[2][1]) / 3.0,
        ];
        if !in_hole(c) {
            tris_raw.push(v.map(|v| v.fix().index()));
        }
    }
    if tris_raw.len() > max_tris {
        return Err(too_many(scene, max_tris));
    }
    let mut new_index = vec![u32::MAX; cdt.num_vertices()];
    for t in &tris_raw {
        for &v in t {
            new_index[v] = 0;
        }
    }
    let mut points = vec![];
    for (i, v) in cdt.vertices().enumerate() {
        debug_assert_eq!(v.fix().index(), i);
        if new_index[i] == 0 {
            new_index[i] = points.len() as u32;
            let p = v.position();
            points.push([p.x, p.y]);
        }
    }
    let triangles: Vec<[u32; 3]> = tris_raw.iter().map(|t| t.map(|v| new_index[v])).collect();

    // Recover the tags of constraint edges geometrically.
    let mut mesh = Mesh {
        points,
        triangles,
        holes: vec![vec![]; s.domain.holes.len()],
        fractures: vec![vec![]; s.fractures.len()],
        wells: vec![vec![]; s.wells.len()],
        ..Default::default()
    };
    let mut sides: [Vec<[u32; 2]>; 4] = Default::default();
    for e in cdt.undirected_edges() {
        if !cdt.is_constraint_edge(e.fix()) {
            continue;
        }
        let [a, b] = e.vertices().map(|v| v.fix().index());
        let (ia, ib) = (new_index[a], new_index[b]);
        if ia == u32::MAX || ib == u32::MAX {
            continue;
        }
        let (pa, pb) = (mesh.points[ia as usize], mesh.points[ib as usize]);
        let edge_tol = 1e-7 * scale;
        for l in &lines {
            if dist_to_segment(pa, l.a, l.b) < edge_tol && dist_to_segment(pb, l.a, l.b) < edge_tol
            {
                let group = match l.tag {
                    Tag::Side(k) => &mut sides[k],
                    Tag::Hole(h) => &mut mesh.holes[h],
                    Tag::Fracture(f) => &mut mesh.fractures[f],
                    Tag::Well(w) => &mut mesh.wells[w],
                    Tag::Line => continue,
                };
                if !group.contains(&[ia, ib]) && !group.contains(&[ib, ia]) {
                    group.push([ia, ib]);
                }
            }
        }
    }
    for (k, edges) in sides.into_iter().enumerate() {
        mesh.boundaries.insert(SIDES[k].to_string(), edges);
    }
    let starts: Vec<[f64; 2]> = s.fractures.iter().map(|f| f.from).collect();
    let well_starts: Vec<[f64; 2]> = s.wells.iter().map(|w| w.points[0]).collect();
    super::finish(&mut mesh, &starts, &well_starts);
    Ok(mesh)
}

fn too_many(scene: &LoadedScene, max: usize) -> crate::error::Error {
    scene.error(
        "mesh.size",
        format!("the mesh would exceed mesh.max_triangles = {max}; increase mesh.size / mesh.size_near or raise the limit"),
    )
}

fn angle_gap(a: f64, b: f64) -> f64 {
    let d = (a - b).rem_euclid(2.0 * std::f64::consts::PI);
    d.min(2.0 * std::f64::consts::PI - d)
}

/// Pushes the points of [a, b) spaced by the size field (the last point b is not pushed).
fn divide(a: [f64; 2], b: [f64; 2], field: &SizeField, out: &mut Vec<[f64; 2]>) {
    let len = dist(a, b);
    // March with the local size, then stretch the steps so they end exactly at b.
    let mut ts = vec![0.0];
    let mut t = 0.0;
    while t < 1.0 {
        t += field.at(lerp(a, b, t)) / len;
        ts.push(t);
    }
    let n = ts.len() - 1;
    // Drop the last partial step if it is short, then rescale to [0, 1].
    let last = ts[n];
    let scale = if n > 1 && last - 1.0 > 0.5 * (ts[n] - ts[n - 1]) {
        ts.pop();
        *ts.last().unwrap()
    } else {
        last
    };
    for &t in &ts[..ts.len() - 1] {
        out.push(lerp(a, b, t / scale));
    }
}

/// Even-odd point-in-polygon test (polygon as a vertex list, either orientation).
pub fn point_in_polygon(p: [f64; 2], poly: &[[f64; 2]]) -> bool {
    let mut inside = false;
    let n = poly.len();
    for i in 0..n {
        let (a, b) = (poly[i], poly[(i + n - 1) % n]);
        if (a[1] > p[1]) != (b[1] > p[1])
            && p[0] < (b[0] - a[0]) * (p[1] - a[1]) / (b[1] - a[1]) + a[0]
        {
            inside = !inside;
        }
    }
    inside
}

/// Points bucketed on a square grid, for "is there a point within r" queries.
struct Grid {
    cell: f64,
    buckets: std::collections::BTreeMap<(i64, i64), Vec<[f64; 2]>>,
}

impl Grid {
    fn new(cell: f64) -> Self {
        Grid {
            cell,
            buckets: Default::default(),
        }
    }
    fn key(&self, p: [f64; 2]) -> (i64, i64) {
        (
            (p[0] / self.cell).floor() as i64,
            (p[1] / self.cell).floor() as i64,
        )
    }
    fn insert(&mut self, p: [f64; 2]) {
        let k = self.key(p);
        self.buckets.entry(k).or_default().push(p);
    }
    fn any_within(&self, p: [f64; 2], r: f64) -> bool {
        let (i, j) = self.key(p);
        let reach = (r / self.cell).ceil() as i64;
        (i - reach..=i + reach).any(|a| {
            (j - reach..=j + reach).any(|b| {
                self.buckets
                    .get(&(a, b))
                    .is_some_and(|v| v.iter().any(|q| dist(*q, p) < r))
            })
        })
    }
}
