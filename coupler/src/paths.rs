//! Fracture paths grown from the preset fractures' tips, measured from the exchanged arrays
//! (which joints are open), so they work whatever the solid participant is.
//!
//! A *tip* is an end of a scene `[[fractures]]` entry that lies neither on a hole wall nor on
//! the domain edge. Its *path* is traced through the joints that opened since: the connected set
//! of open, non-preset joint edges reached from the tip node, ended at the node of that set
//! farthest from the tip, following the shortest route (Dijkstra over reference lengths); the
//! path runs through nodes ahead of the tip only (it may curve by up to 90°). The
//! *deviation* of a path point is its signed distance from the straight continuation of the
//! preset fracture (positive to the left of the growth direction). The sample is *cut* when the
//! open joints split the mesh into pieces and the second largest holds at least
//! [`CUT_FRACTION`] of the area (a fragment of a few elements does not count).

use crate::participant::Exchange;
use fdem_scene::network::EdgeKind;
use fdem_scene::Model;
use serde::{Deserialize, Serialize};
use std::collections::{BTreeMap, BinaryHeap};

/// Area fraction of the second largest piece from which the sample counts as cut.
pub const CUT_FRACTION: f64 = 0.05;

/// When something first happened: the solid step count and simulated time at the end of the
/// sync window in which it was seen.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Event {
    pub step: u64,
    pub time: f64,
}

/// One tip's grown path.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct TipPath {
    /// Index of the scene fracture the tip belongs to.
    pub fracture: usize,
    /// The tip (reference coordinates, m) and the unit direction of the preset fracture there.
    pub tip: [f64; 2],
    pub direction: [f64; 2],
    /// First window in which the path had grown (an open joint at the tip).
    pub start: Option<Event>,
    /// First window in which the path's end lay on the domain's outer edge.
    pub boundary: Option<Event>,
    /// Arc length of the path, m.
    pub length: f64,
    /// Signed deviation of the path's end from the straight continuation, m, and its largest
    /// magnitude along the path (signed), m.
    pub end_deviation: f64,
    pub max_deviation: f64,
    /// Angle of the chord tip → end from the preset direction, degrees (positive = left).
    pub chord_angle_deg: f64,
    /// The path as a polyline from the tip, m, with arc length and deviation at every point.
    pub points: Vec<[f64; 2]>,
    pub s: Vec<f64>,
    pub deviation: Vec<f64>,
    /// `[time s, arc length m]` at the end of every window in which the path's length changed
    /// (the length against time; [`fastest_growth`] takes the tip speed from it).
    #[serde(default)]
    pub growth: Vec<[f64; 2]>,
}

/// The fracture measurements of a run (`summary.json` → `fractures`).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct FractureReport {
    pub tips: Vec<TipPath>,
    /// First growth from any tip.
    pub propagation_start: Option<Event>,
    /// First window in which the sample was cut (see the module docs).
    pub cut: Option<Event>,
    /// Area fractions of the pieces at the end, largest first (one entry = not cut).
    pub pieces: Vec<f64>,
}

/// Traces the paths every window; cheap when nothing opened since the last call.
pub struct PathTracker {
    tips: Vec<(usize, u32, [f64; 2], [f64; 2])>,
    /// Hash of the open-edge set at the last evaluation (re-evaluate only when it changes).
    last_open: u64,
    /// Per network node: on the domain's outer edge.
    on_edge: Vec<bool>,
    /// Triangle pairs sharing a mesh edge, with the network edge on it (`u32::MAX`: none).
    pairs: Vec<(u32, u32, u32)>,
    area: Vec<f64>,
    pub report: FractureReport,
}

impl PathTracker {
    pub fn new(model: &Model) -> PathTracker {
        let net = &model.network;
        let mesh = &model.mesh;
        let scene = &model.scene.scene;
        let mut on_edge_vertex = vec![false; mesh.points.len()];
        for e in mesh.boundaries.values().flatten() {
            on_edge_vertex[e[0] as usize] = true;
            on_edge_vertex[e[1] as usize] = true;
        }
        let on_edge = net
            .node_vertex
            .iter()
            .map(|&v| on_edge_vertex[v as usize])
            .collect();
        let mut tips = vec![];
        for (i, f) in scene.fractures.iter().enumerate() {
            for (end, other) in [(f.to, f.from), (f.from, f.to)] {
                let Some((n, d)) = nearest_node(net, end) else {
                    continue;
                };
                let scale = dist(f.from, f.to);
                let v = net.node_vertex[n] as usize;
                if d > 1e-6 * scale || net.node_hole[n].is_some() || on_edge_vertex[v] {
                    continue;
                }
                let on_wall = scene
                    .domain
                    .holes
                    .iter()
                    .any(|h| (dist(end, h.center) - h.radius).abs() < 1e-6 * h.radius);
                if on_wall {
                    continue;
                }
                let dir = [(end[0] - other[0]) / scale, (end[1] - other[1]) / scale];
                tips.push((i, n as u32, net.node_xy[n], dir));
            }
        }
        // Interior mesh edges: the two triangles and the joint edge lying on it.
        let mut joint_on: BTreeMap<(u32, u32), u32> = BTreeMap::new();
        for (e, kind) in net.edge_kind.iter().enumerate() {
            if matches!(kind, EdgeKind::Joint { .. }) {
                let [a, b] = net.edge_nodes[e].map(|n| net.node_vertex[n as usize]);
                joint_on.insert((a.min(b), a.max(b)), e as u32);
            }
        }
        let mut first: BTreeMap<(u32, u32), u32> = BTreeMap::new();
        let mut pairs = vec![];
        for (t, tri) in mesh.triangles.iter().enumerate() {
            for k in 0..3 {
                let (a, b) = (tri[k], tri[(k + 1) % 3]);
                let key = (a.min(b), a.max(b));
                if let Some(t0) = first.remove(&key) {
                    let e = joint_on.get(&key).copied().unwrap_or(u32::MAX);
                    pairs.push((t0, t as u32, e));
                } else {
                    first.insert(key, t as u32);
                }
            }
        }
        let area = mesh
            .triangles
            .iter()
            .map(|t| {
                let [a, b, c] = t.map(|v| mesh.points[v as usize]);
                0.5 * ((b[0] - a[0]) * (c[1] - a[1]) - (c[0] - a[0]) * (b[1] - a[1])).abs()
            })
            .collect();
        let report = FractureReport {
            tips: tips
                .iter()
                .map(|&(fracture, _, tip, direction)| TipPath {
                    fracture,
                    tip,
                    direction,
                    start: None,
                    boundary: None,
                    length: 0.0,
                    end_deviation: 0.0,
                    max_deviation: 0.0,
                    chord_angle_deg: 0.0,
                    points: vec![tip],
                    s: vec![0.0],
                    deviation: vec![0.0],
                    growth: vec![],
                })
                .collect(),
            propagation_start: None,
            cut: None,
            pieces: vec![1.0],
        };
        PathTracker {
            tips,
            last_open: 0,
            on_edge,
            pairs,
            area,
            report,
        }
    }

    /// Re-traces the paths if joints opened or closed since the last call.
    pub fn update(&mut self, model: &Model, ex: &Exchange, step: u64, time: f64) {
        let open = open_set_hash(&ex.broken);
        if open == self.last_open {
            return;
        }
        self.last_open = open;
        let now = Event { step, time };
        let net = &model.network;
        let grown = |e: usize| {
            ex.broken.get(e) == Some(&true)
                && matches!(net.edge_kind[e], EdgeKind::Joint { preset: false, .. })
        };
        let mut adjacency: Vec<Vec<(u32, f64)>> = vec![vec![]; net.n_nodes()];
        for e in (0..net.n_edges()).filter(|&e| grown(e)) {
            let [a, b] = net.edge_nodes[e];
            adjacency[a as usize].push((b, net.edge_length[e]));
            adjacency[b as usize].push((a, net.edge_length[e]));
        }
        for (k, &(_, node, tip, dir)) in self.tips.iter().enumerate() {
            let path = trace(&adjacency, net, node, dir);
            let r = &mut self.report.tips[k];
            r.points = path.iter().map(|&n| net.node_xy[n as usize]).collect();
            r.s = arc_lengths(&r.points);
            r.deviation = r
                .points
                .iter()
                .map(|p| dir[0] * (p[1] - tip[1]) - dir[1] * (p[0] - tip[0]))
                .collect();
            let length = *r.s.last().unwrap_or(&0.0);
            if length != r.length {
                r.growth.push([time, length]);
            }
            r.length = length;
            r.end_deviation = *r.deviation.last().unwrap_or(&0.0);
            r.max_deviation =
                r.deviation
                    .iter()
                    .copied()
                    .fold(0.0, |m: f64, d| if d.abs() > m.abs() { d } else { m });
            let end = *r.points.last().unwrap_or(&tip);
            let (along, across) = (
                dir[0] * (end[0] - tip[0]) + dir[1] * (end[1] - tip[1]),
                r.end_deviation,
            );
            r.chord_angle_deg = if r.length > 0.0 {
                across.atan2(along).to_degrees()
            } else {
                0.0
            };
            if r.length > 0.0 && r.start.is_none() {
                r.start = Some(now);
            }
            let end_node = *path.last().unwrap_or(&node) as usize;
            if r.boundary.is_none() && r.length > 0.0 && self.on_edge[end_node] {
                r.boundary = Some(now);
            }
        }
        if self.report.propagation_start.is_none()
            && self.report.tips.iter().any(|t| t.start.is_some())
        {
            self.report.propagation_start = Some(now);
        }
        // Counting pieces is a union-find over every triangle pair: done only until the cut
        // (and once more by `finish`), not at every change of a fragmenting zone.
        if self.report.cut.is_none() {
            self.report.pieces = self.pieces(ex);
            if self
                .report
                .pieces
                .get(1)
                .is_some_and(|&f| f >= CUT_FRACTION)
            {
                self.report.cut = Some(now);
            }
        }
    }

    /// Counts the pieces at the end of a run (`update` stops counting once the sample is cut).
    pub fn finish(&mut self, ex: &Exchange) {
        self.report.pieces = self.pieces(ex);
    }

    /// The tracker's state for a restart file.
    pub fn save_state(&self) -> serde_json::Value {
        serde_json::json!({"report": self.report, "last_open": self.last_open})
    }

    /// Continues from [`Self::save_state`]; a state it cannot read re-traces from scratch at the
    /// next window (only the first-event records would be lost, and a checkpoint of this build
    /// always has them).
    pub fn load_state(&mut self, state: serde_json::Value) {
        if let Ok(r) = serde_json::from_value::<FractureReport>(state["report"].clone()) {
            if r.tips.len() == self.report.tips.len() {
                self.report = r;
                self.last_open = state["last_open"].as_u64().unwrap_or(0);
            }
        }
    }

    /// Area fractions of the pieces the open joints cut the mesh into, largest first.
    fn pieces(&self, ex: &Exchange) -> Vec<f64> {
        let mut parent: Vec<u32> = (0..self.area.len() as u32).collect();
        fn root(p: &mut [u32], mut i: u32) -> u32 {
            while p[i as usize] != i {
                p[i as usize] = p[p[i as usize] as usize];
                i = p[i as usize];
            }
            i
        }
        for &(a, b, e) in &self.pairs {
            if e != u32::MAX && ex.broken.get(e as usize) == Some(&true) {
                continue;
            }
            let (ra, rb) = (root(&mut parent, a), root(&mut parent, b));
            if ra != rb {
                parent[ra.max(rb) as usize] = ra.min(rb);
            }
        }
        let mut sums: BTreeMap<u32, f64> = BTreeMap::new();
        for t in 0..self.area.len() as u32 {
            *sums.entry(root(&mut parent, t)).or_default() += self.area[t as usize];
        }
        let total: f64 = self.area.iter().sum();
        let mut f: Vec<f64> = sums.values().map(|a| a / total).collect();
        f.sort_by(|a, b| b.total_cmp(a));
        f
    }
}

/// The fastest growth of any path: its arc length's rate of change, m/s, averaged over at
/// least `averaging` s of simulated time and at least [`SPEED_SEGMENTS`] of the path's
/// segments (a joint breaks in one step, so the rate between two windows, or over one joint,
/// says nothing), with the tip and the time at the end of that interval.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct TipSpeed {
    /// Index into [`FractureReport::tips`].
    pub tip: usize,
    /// m/s; more than the rock's Rayleigh speed means the path jumped (it was re-traced
    /// through a zone that broke at once), not that a tip ran that fast.
    pub speed: f64,
    /// End of the interval, s.
    pub time: f64,
    pub averaging: f64,
    /// The rock's Rayleigh-wave speed, m/s, and `speed` as a fraction of it. A hydraulic
    /// fracture is quasi-static only far below 1; a time-scaled scene multiplies it by its α.
    pub rayleigh_speed: f64,
    pub fraction: f64,
}

/// The least growth, in mean segment lengths of the path, that a [`TipSpeed`] averages over.
pub const SPEED_SEGMENTS: f64 = 4.0;

/// [`TipSpeed`] over the paths' `growth` records, `None` if no path grew for `averaging` s and
/// [`SPEED_SEGMENTS`] segments.
pub fn fastest_growth(tips: &[TipPath], averaging: f64, rayleigh_speed: f64) -> Option<TipSpeed> {
    let mut best: Option<TipSpeed> = None;
    for (k, tip) in tips.iter().enumerate() {
        let g = &tip.growth;
        let segments = tip.points.len().saturating_sub(1).max(1) as f64;
        let least = SPEED_SEGMENTS * tip.length / segments;
        let enough =
            |i: usize, j: usize| g[j][0] - g[i][0] >= averaging && g[j][1] - g[i][1] >= least;
        let mut i = 0;
        for j in 1..g.len() {
            // The latest record far enough before record j in time and in length (the pointer
            // only moves forward: a path that shortened is measured from an earlier record).
            while i + 1 < j && enough(i + 1, j) {
                i += 1;
            }
            let dt = g[j][0] - g[i][0];
            if !enough(i, j) || dt <= 0.0 {
                continue;
            }
            let speed = (g[j][1] - g[i][1]) / dt;
            if best.is_none_or(|b| speed > b.speed) {
                best = Some(TipSpeed {
                    tip: k,
                    speed,
                    time: g[j][0],
                    averaging,
                    rayleigh_speed,
                    fraction: speed / rayleigh_speed,
                });
            }
        }
    }
    best
}

/// FNV-1a over the indices of the open edges (0 is never produced for a non-empty set in
/// practice, and an empty set gives the offset basis, not 0), so the first call always traces.
fn open_set_hash(open: &[bool]) -> u64 {
    let mut h: u64 = 0xcbf2_9ce4_8422_2325;
    for (i, _) in open.iter().enumerate().filter(|(_, &b)| b) {
        for byte in (i as u64).to_le_bytes() {
            h ^= byte as u64;
            h = h.wrapping_mul(0x0100_0000_01b3);
        }
    }
    h
}

/// A PNG of every tip's deviation from its straight continuation against the arc length of
/// its path.
pub fn deviation_png(
    model: &Model,
    report: &FractureReport,
    path: &std::path::Path,
) -> fdem_scene::Result<()> {
    let series = tip_series(report, "", fdem_plot::Style::Line);
    save_deviation_plot(
        format!("{}: deviation of the grown paths", model.scene.name()),
        series,
        path,
        (900, 600),
    )
}

/// One line per tip of `report` (colour = tip index), labels prefixed by `prefix`.
fn tip_series(
    report: &FractureReport,
    prefix: &str,
    style: fdem_plot::Style,
) -> Vec<fdem_plot::Series> {
    report
        .tips
        .iter()
        .enumerate()
        .map(|(k, t)| {
            fdem_plot::Series::new(
                format!(
                    "{prefix}fracture {} tip ({:.3}, {:.3})",
                    t.fracture, t.tip[0], t.tip[1]
                ),
                t.s.iter()
                    .copied()
                    .zip(t.deviation.iter().copied())
                    .collect(),
                style,
                k,
            )
        })
        .collect()
}

fn save_deviation_plot(
    title: String,
    series: Vec<fdem_plot::Series>,
    path: &std::path::Path,
    size: (u32, u32),
) -> fdem_scene::Result<()> {
    let plot = fdem_plot::Plot {
        title,
        x_label: "arc length from the preset tip, m".into(),
        y_label: "deviation (left of the growth direction +), m".into(),
        series,
        ..Default::default()
    };
    fdem_plot::save_png(&plot, path, size).map_err(fdem_scene::Error::Other)
}

/// The fracture report of a finished run: `dir/summary.json` → `fractures`.
pub fn read_report(dir: &std::path::Path) -> fdem_scene::Result<FractureReport> {
    let path = dir.join("summary.json");
    let text = std::fs::read_to_string(&path).map_err(|source| fdem_scene::Error::Io {
        path: path.clone(),
        source,
    })?;
    let bad = |m: String| fdem_scene::Error::Other(format!("{}: {m}", path.display()));
    let v: serde_json::Value =
        serde_json::from_str(&text).map_err(|e| bad(format!("not JSON: {e}")))?;
    let f = v
        .get("fractures")
        .filter(|f| !f.is_null())
        .ok_or_else(|| bad("field `fractures`: missing (a run of this build writes it)".into()))?;
    serde_json::from_value(f.clone()).map_err(|e| bad(format!("field `fractures`: {e}")))
}

/// One PNG comparing the tip paths of several runs (deviation against arc length): one colour
/// per tip, one line style per run (line, line with markers, markers; repeating from the
/// fourth run), so the same tip of two runs (the same scene with another stress, mesh or
/// coupling) sits side by side.
pub fn compare_png(
    runs: &[(String, FractureReport)],
    path: &std::path::Path,
) -> fdem_scene::Result<()> {
    let styles = [
        fdem_plot::Style::Line,
        fdem_plot::Style::LinePoints,
        fdem_plot::Style::Points,
    ];
    let series = runs
        .iter()
        .enumerate()
        .flat_map(|(r, (name, report))| {
            tip_series(report, &format!("{name}: "), styles[r % styles.len()])
        })
        .collect();
    save_deviation_plot(
        "deviation of the grown paths".into(),
        series,
        path,
        (1000, 700),
    )
}

/// The network node nearest to `p` and its distance, m.
fn nearest_node(net: &fdem_scene::Network, p: [f64; 2]) -> Option<(usize, f64)> {
    net.node_xy
        .iter()
        .enumerate()
        .map(|(i, q)| (i, dist(*q, p)))
        .min_by(|a, b| a.1.total_cmp(&b.1).then(a.0.cmp(&b.0)))
}

/// Nodes from `start` to the reachable node farthest (straight line) from it, along the
/// shortest route through nodes ahead of the tip (a non-negative component along `dir`, so
/// the path cannot wander back to the other wing of its fracture along a parallel crack);
/// `[start]` when nothing is reachable.
fn trace(
    adjacency: &[Vec<(u32, f64)>],
    net: &fdem_scene::Network,
    start: u32,
    dir: [f64; 2],
) -> Vec<u32> {
    let origin = net.node_xy[start as usize];
    let ahead = |n: u32| {
        let p = net.node_xy[n as usize];
        dir[0] * (p[0] - origin[0]) + dir[1] * (p[1] - origin[1]) >= 0.0
    };
    #[derive(PartialEq)]
    struct Item(f64, u32);
    impl Eq for Item {}
    impl PartialOrd for Item {
        fn partial_cmp(&self, o: &Self) -> Option<std::cmp::Ordering> {
            Some(self.cmp(o))
        }
    }
    impl Ord for Item {
        // Min-heap on distance, ties by node id (deterministic).
        fn cmp(&self, o: &Self) -> std::cmp::Ordering {
            o.0.total_cmp(&self.0).then(o.1.cmp(&self.1))
        }
    }
    let mut best: BTreeMap<u32, (f64, u32)> = BTreeMap::new();
    best.insert(start, (0.0, start));
    let mut heap = BinaryHeap::from([Item(0.0, start)]);
    while let Some(Item(d, n)) = heap.pop() {
        if best.get(&n).is_some_and(|b| b.0 < d) {
            continue;
        }
        for &(m, l) in adjacency[n as usize].iter().filter(|(m, _)| ahead(*m)) {
            let dm = d + l;
            if best.get(&m).is_none_or(|b| dm < b.0) {
                best.insert(m, (dm, n));
                heap.push(Item(dm, m));
            }
        }
    }
    let far = best
        .keys()
        .copied()
        .max_by(|&a, &b| {
            let (da, db) = (
                dist(net.node_xy[a as usize], origin),
                dist(net.node_xy[b as usize], origin),
            );
            da.total_cmp(&db).then(b.cmp(&a))
        })
        .unwrap_or(start);
    let mut path = vec![far];
    while let Some(&n) = path.last() {
        if n == start {
            break;
        }
        path.push(best[&n].1);
    }
    path.reverse();
    path
}

fn arc_lengths(points: &[[f64; 2]]) -> Vec<f64> {
    let mut s = Vec::with_capacity(points.len());
    let mut acc = 0.0;
    for (k, p) in points.iter().enumerate() {
        if k > 0 {
            acc += dist(points[k - 1], *p);
        }
        s.push(acc);
    }
    s
}

fn dist(a: [f64; 2], b: [f64; 2]) -> f64 {
    (a[0] - b[0]).hypot(a[1] - b[1])
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A path of `segments` segments that grew as `growth` says.
    fn tip_growing(growth: Vec<[f64; 2]>, segments: usize) -> TipPath {
        TipPath {
            fracture: 0,
            tip: [0.0, 0.0],
            direction: [0.0, 1.0],
            start: None,
            boundary: None,
            length: growth.last().map_or(0.0, |g| g[1]),
            end_deviation: 0.0,
            max_deviation: 0.0,
            chord_angle_deg: 0.0,
            points: vec![[0.0; 2]; segments + 1],
            s: vec![],
            deviation: vec![],
            growth,
        }
    }

    #[test]
    fn the_fastest_growth_is_averaged_over_the_given_time() {
        // Tip 0 grows 0.01 m every 1e-4 s (100 m/s) in single-window jumps; tip 1 grows at
        // 10 m/s, then jumps 1 m at t = 5e-3 s.
        let steady = (1..=100)
            .map(|i| [i as f64 * 1e-4, i as f64 * 0.01])
            .collect();
        let mut burst: Vec<[f64; 2]> = (1..=40)
            .map(|i| [i as f64 * 1e-4, i as f64 * 1e-3])
            .collect();
        burst.push([5e-3, 1.04]);
        let tips = [tip_growing(steady, 100), tip_growing(burst, 41)];
        let slow = fastest_growth(&tips[..1], 1e-3, 1000.0).unwrap();
        assert_eq!(slow.tip, 0);
        assert!((slow.speed - 100.0).abs() < 1e-9, "{}", slow.speed);
        assert!((slow.fraction - 0.1).abs() < 1e-12);
        // The jump: 1 m over the 1e-3 s (from the record at 4e-3 s) before t = 5e-3 s.
        let fast = fastest_growth(&tips, 1e-3, 1000.0).unwrap();
        assert_eq!((fast.tip, fast.time), (1, 5e-3));
        assert!(
            (fast.speed - (1.04 - 0.04) / 1e-3).abs() < 1e-6,
            "{}",
            fast.speed
        );
        // A path that grew for less than the averaging time has no speed yet.
        assert_eq!(fastest_growth(&tips, 0.1, 1000.0), None);
        assert_eq!(
            fastest_growth(&[tip_growing(vec![], 0)], 1e-3, 1000.0),
            None
        );
        // Nor one that grew by less than four of its segments (0.04 m: one segment of 0.01 m).
        let crawl = (1..=100)
            .map(|i| [i as f64 * 1e-4, i as f64 * 1e-4])
            .collect();
        assert_eq!(fastest_growth(&[tip_growing(crawl, 1)], 1e-3, 1000.0), None);
    }
}
