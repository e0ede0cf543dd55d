//! The built-in mesher: constrained Delaunay triangulation with graded refinement (spade).
//!
//! Steps: (1) the domain sides, hole polygons, fractures and wells become line pieces, split at
//! their mutual crossings so that no two constraints cross; (2) each piece is divided following
//! the size field; (3) one layer of points is placed over every piece, then faces larger than
//! the local size get their circumcentre inserted until none is (spade's `refine` has no size
//! field), every new point keeping a minimum distance from all vertices (`SPACING`) and out of
//! the constraint pieces' diametral circles; (4) `refine` enforces the minimum angle; (5) faces
//! inside holes are dropped, vertices renumbered in insertion order, and the tagged edges
//! recovered geometrically (refinement splits constraint edges and drops their tags).
//! Every step runs in a fixed order, so the same scene gives the same mesh, node for node.

use super::Mesh;
use crate::error::Result;
use crate::load::LoadedScene;
use spade::{
    handles::FixedVertexHandle, AngleLimit, ConstrainedDelaunayTriangulation, Point2,
    RefinementParameters, Triangulation,
};
use std::collections::BTreeMap;

type Cdt = ConstrainedDelaunayTriangulation<Point2<f64>>;

/// A face is refined while its circumradius exceeds this fraction of the local size h (at its
/// centroid): 1/√3, the circumradius of the equilateral triangle of edge h, so no face is
/// larger than the triangle the size field asks for. The finished faces lie between that and
/// about half of it (mean edge ≈ 0.75 h).
const MAX_RADIUS: f64 = 0.577_350_269_189_625_8;

/// No point is inserted closer than this fraction of h (at the point) to an existing vertex,
/// which bounds the smallest edge from below. Without it the centroids of neighbouring faces
/// landed almost on top of each other and the angle refinement filled those spots with edges
/// 10–30 times shorter than h (the explicit solid's step is set by the shortest edge). Kept
/// below `MAX_RADIUS`: a circumcentre is at least the circumradius from every vertex it sees,
/// so the rule only rejects points crowding each other within a pass or across a wall.
const SPACING: f64 = 0.55;

/// Passes of the size refinement before it stops (each pass roughly halves the faces it
/// refines; the shipped scenes need 7–12).
const MAX_PASSES: usize = 100;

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

    // Hole polygons: the points where features end on the wall are polygon vertices, and each
    // arc between two of them is divided evenly (a uniform polygon that merely skipped the
    // points next to a feature end would leave a short wall edge there).
    let mut hole_polys: Vec<Vec<[f64; 2]>> = vec![];
    for (h, hole) in s.domain.holes.iter().enumerate() {
        let c = hole.center;
        let tau = 2.0 * std::f64::consts::PI;
        let n = if hole.segments > 0 {
            hole.segments
        } else {
            let h_wall = field.at([c[0] + hole.radius, c[1]]);
            ((tau * hole.radius / h_wall).ceil() as usize).max(12)
        };
        let mut fixed: Vec<(f64, [f64; 2])> = vec![];
        for l in &lines[4..n_features] {
            for p in [l.a, l.b] {
                if (dist(p, c) - hole.radius).abs() < 1e-6 * hole.radius {
                    fixed.push(((p[1] - c[1]).atan2(p[0] - c[0]).rem_euclid(tau), p));
                }
            }
        }
        fixed.sort_by(|a, b| a.0.total_cmp(&b.0));
        fixed.dedup_by(|a, b| dist(a.1, b.1) < tol);
        let on_wall = |a: f64| [c[0] + hole.radius * a.cos(), c[1] + hole.radius * a.sin()];
        let mut poly: Vec<[f64; 2]> = vec![];
        if fixed.is_empty() {
            poly.extend((0..n).map(|k| on_wall(k as f64 * tau / n as f64)));
        }
        for (k, &(a, p)) in fixed.iter().enumerate() {
            let b = fixed.get(k + 1).map_or(fixed[0].0 + tau, |f| f.0);
            let m = ((b - a) / tau * n as f64).round().max(1.0) as usize;
            poly.push(p);
            poly.extend((1..m).map(|j| on_wall(a + (b - a) * j as f64 / m as f64)));
        }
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

    // Every point inserted from here on keeps a distance from all vertices and stays out of the
    // diametral circles of the constraint pieces (see `SPACING` and `Pieces`).
    let pieces = Pieces::new(&lines, &chains);
    let mut spacing = Spacing::new(
        0.5 * field.size_near.min(field.size),
        field.size.max(field.zone_size),
    );
    for p in chains.iter().flatten() {
        spacing.insert(*p);
    }
    let inside = |p: [f64; 2]| p[0] > x0 && p[0] < x1 && p[1] > y0 && p[1] < y1 && !in_hole(p);

    // One layer of points at the apex of the equilateral triangle over every constraint piece,
    // on both sides: triangles along fractures and walls start well shaped, so the angle
    // refinement rarely needs to split a constraint edge (which would break the even spacing).
    for chain in &chains {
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
                if inside(p) && !pieces.encroached(p) && !spacing.any_within(p, SPACING * len) {
                    spacing.insert(p);
                    cdt.insert(Point2::new(p[0], p[1]))
                        .map_err(|e| insert_error(scene, e))?;
                }
            }
        }
    }

    // Graded size (spade's `refine` has no size field): a face whose circumradius exceeds
    // `MAX_RADIUS` h gets a point at its circumcentre (or, where that is unusable, its
    // centroid), pass after pass until none does. The candidates of a pass are taken largest
    // first and each must keep `SPACING` h from every vertex, the pass's earlier ones
    // included: two neighbouring faces would otherwise put their points almost on top of each
    // other, and the angle refinement would then fill that spot with tiny triangles.
    for _pass in 0..MAX_PASSES {
        // (ratio, point, a vertex of the face as the insertion's search hint)
        let mut candidates: Vec<(f64, [f64; 2], FixedVertexHandle)> = vec![];
        for f in cdt.inner_faces() {
            let v = f.positions().map(|q| [q.x, q.y]);
            let c = [
                (v[0][0] + v[1][0] + v[2][0]) / 3.0,
                (v[0][1] + v[1][1] + v[2][1]) / 3.0,
            ];
            if in_hole(c) {
                continue;
            }
            let (cc, r2) = f.circumcircle();
            let ratio = r2.sqrt() / field.at(c);
            if ratio <= MAX_RADIUS {
                continue;
            }
            let cc = [cc.x, cc.y];
            let usable = |p: [f64; 2]| inside(p) && !pieces.encroached(p);
            let hint = f.vertices()[0].fix();
            if usable(cc) && !pieces.crosses(c, cc) {
                candidates.push((ratio, cc, hint));
            } else if usable(c) {
                candidates.push((ratio, c, hint));
            }
        }
        // Accept the largest faces first (a stable sort: equal ratios keep spade's face order,
        // so the result is deterministic), then insert in face order, which keeps consecutive
        // insertions close together.
        let mut order: Vec<usize> = (0..candidates.len()).collect();
        order.sort_by(|&a, &b| candidates[b].0.total_cmp(&candidates[a].0));
        let mut accepted = vec![false; candidates.len()];
        for k in order {
            let p = candidates[k].1;
            if !spacing.any_within(p, SPACING * field.at(p)) {
                spacing.insert(p);
                accepted[k] = true;
            }
        }
        let n_accepted = accepted.iter().filter(|a| **a).count();
        if n_accepted == 0 {
            break;
        }
        if 2 * (cdt.num_vertices() + n_accepted) > max_tris {
            return Err(too_many(scene, max_tris));
        }
        for (k, (_, p, hint)) in candidates.into_iter().enumerate() {
            if accepted[k] {
                cdt.insert_with_hint(Point2::new(p[0], p[1]), hint)
                    .map_err(|e| insert_error(scene, e))?;
            }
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

fn insert_error(scene: &LoadedScene, e: spade::InsertionError) -> crate::error::Error {
    scene.error(
        "mesh",
        format!("the mesher could not insert a point: {e:?}"),
    )
}

fn too_many(scene: &LoadedScene, max: usize) -> crate::error::Error {
    scene.error(
        "mesh.size",
        format!("the mesh would exceed mesh.max_triangles = {max}; increase mesh.size / mesh.size_near or raise the limit"),
    )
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

/// Vertex positions bucketed on square grids of cell c, 2c, 4c, …, for "is any vertex closer
/// than r to p" with r anywhere between c and the coarsest mesh size: a query reads the 3 × 3
/// cells of the finest level whose cell is at least r, so its cost does not grow with r / c.
/// Buckets are only looked up, never iterated, so the answer does not depend on map order.
struct Spacing {
    /// Cell of the finest level, m.
    cell: f64,
    levels: Vec<Buckets>,
}

/// Points by grid cell (column, row).
type Buckets = BTreeMap<(i64, i64), Vec<[f64; 2]>>;

impl Spacing {
    /// Levels from `cell` up to the first one at least `r_max` (both m).
    fn new(cell: f64, r_max: f64) -> Self {
        let n = (r_max / cell).log2().ceil().max(0.0) as usize + 1;
        Spacing {
            cell,
            levels: vec![BTreeMap::new(); n],
        }
    }
    fn key(p: [f64; 2], cell: f64) -> (i64, i64) {
        ((p[0] / cell).floor() as i64, (p[1] / cell).floor() as i64)
    }
    fn insert(&mut self, p: [f64; 2]) {
        let mut cell = self.cell;
        for level in &mut self.levels {
            level.entry(Self::key(p, cell)).or_default().push(p);
            cell *= 2.0;
        }
    }
    /// Is a stored point closer than `r` (m) to `p`?
    fn any_within(&self, p: [f64; 2], r: f64) -> bool {
        let k = ((r / self.cell).log2().ceil().max(0.0) as usize).min(self.levels.len() - 1);
        let cell = self.cell * 2f64.powi(k as i32);
        let (i, j) = Self::key(p, cell);
        let reach = (r / cell).ceil() as i64;
        (i - reach..=i + reach).any(|a| {
            (j - reach..=j + reach).any(|b| {
                self.levels[k]
                    .get(&(a, b))
                    .is_some_and(|v| v.iter().any(|q| dist(*q, p) < r))
            })
        })
    }
}

/// The constraint pieces (each line divided by the size field), for the two questions asked of
/// every inserted point: does it encroach a piece — lie inside the piece's diametral circle,
/// which makes spade's angle refinement split that piece and break the even spacing along
/// fractures, wells and walls — and does the segment from a face to its circumcentre cross a
/// constraint (a circumcentre behind a wall is no point of that face).
struct Pieces<'a> {
    lines: &'a [Line],
    /// Per line, its division points in order (the same index as `lines`).
    chains: &'a [Vec<[f64; 2]>],
    /// Per line, half its longest piece, m: no point farther than this from the line encroaches.
    reach: Vec<f64>,
}

impl<'a> Pieces<'a> {
    fn new(lines: &'a [Line], chains: &'a [Vec<[f64; 2]>]) -> Self {
        let reach = chains
            .iter()
            .map(|c| {
                c.windows(2)
                    .map(|w| 0.5 * dist(w[0], w[1]))
                    .fold(0.0, f64::max)
            })
            .collect();
        Pieces {
            lines,
            chains,
            reach,
        }
    }
    fn encroached(&self, p: [f64; 2]) -> bool {
        self.lines.iter().enumerate().any(|(k, l)| {
            dist_to_segment(p, l.a, l.b) < self.reach[k]
                && self.chains[k]
                    .windows(2)
                    .any(|w| dist(p, lerp(w[0], w[1], 0.5)) < 0.5 * dist(w[0], w[1]))
        })
    }
    fn crosses(&self, p: [f64; 2], q: [f64; 2]) -> bool {
        self.lines
            .iter()
            .any(|l| crossing(p, q, l.a, l.b).is_some())
    }
}
