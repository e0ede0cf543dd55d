//! Contact detection by binning, in the spirit of Munjiza's NBS (No Binary Search).
//!
//! Each candidate triangle is mapped to the square cell holding the centre of its bounding box.
//! Cells are as large as the largest triangle's bounding box plus the buffer, so two triangles
//! that can touch before the next detection are in the same or in neighbouring cells. Cells are
//! filled by a counting sort (linked lists laid out contiguously), and each cell is compared with
//! itself and four neighbours (E, NE, N, NW), so every neighbouring pair is visited once. Time
//! and memory are O(N) while the occupied region is not much sparser than the triangles (the
//! grid spans the candidates' bounding box; when it would have more than 4N cells it is
//! coarsened, which keeps memory O(N) and only lengthens the lists).
//!
//! Re-detection happens only when a node has moved more than half the buffer since the last
//! detection: two triangles approaching each other then cannot have closed the buffer unseen.

use rayon::prelude::*;

/// Persistent detector: the candidate pairs and the positions they were found at.
#[derive(Debug, Clone, Default)]
pub struct Detector {
    /// Extra distance kept around each bounding box, m.
    pub buffer: f64,
    /// Candidate pairs `[a, b]` (indices into the triangle list, a < b), sorted.
    pub pairs: Vec<[u32; 2]>,
    /// How many detections have run.
    pub detections: u64,
    x_ref: Vec<[f64; 2]>,
    cell_start: Vec<u32>,
    cell_items: Vec<u32>,
}

/// The evolving part of a [`Detector`]: what a checkpoint must keep so that the detections
/// after a restore happen at the same steps and find the same pairs (the cell lists are
/// scratch, rebuilt by every detection).
#[derive(Debug, Clone, Default, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct DetectorState {
    pub pairs: Vec<[u32; 2]>,
    pub detections: u64,
    /// Node positions at the last detection, m.
    pub x_ref: Vec<[f64; 2]>,
}

impl Detector {
    pub fn new(buffer: f64) -> Self {
        Detector {
            buffer,
            ..Default::default()
        }
    }

    /// A copy of the evolving state.
    pub fn state(&self) -> DetectorState {
        DetectorState {
            pairs: self.pairs.clone(),
            detections: self.detections,
            x_ref: self.x_ref.clone(),
        }
    }

    /// Restores a state saved by [`Self::state`] (of a detector with the same buffer).
    pub fn set_state(&mut self, s: &DetectorState) {
        self.pairs.clone_from(&s.pairs);
        self.detections = s.detections;
        self.x_ref.clone_from(&s.x_ref);
    }

    /// Re-detects if needed (first call, or a node moved more than buffer/2). `active` lists the
    /// triangles that take part (those with a free or broken edge); `exclude(a, b)` removes
    /// pairs that must not interact (sharing a node, bonded by an intact joint). Returns true when
    /// it re-detected.
    pub fn update(
        &mut self,
        x: &[[f64; 2]],
        triangles: &[[u32; 3]],
        active: &[u32],
        exclude: impl Fn(u32, u32) -> bool + Sync,
    ) -> bool {
        let half = 0.5 * self.buffer;
        let moved = self.x_ref.len() != x.len()
            || x.par_iter()
                .zip(&self.x_ref)
                .any(|(p, q)| (p[0] - q[0]).powi(2) + (p[1] - q[1]).powi(2) > half * half);
        if !moved && self.detections > 0 {
            return false;
        }
        self.detect(x, triangles, active, exclude);
        self.x_ref.clear();
        self.x_ref.extend_from_slice(x);
        self.detections += 1;
        true
    }

    fn detect(
        &mut self,
        x: &[[f64; 2]],
        triangles: &[[u32; 3]],
        active: &[u32],
        exclude: impl Fn(u32, u32) -> bool + Sync,
    ) {
        self.pairs.clear();
        if active.len() < 2 {
            return;
        }
        let bbox = |t: u32| {
            let p = triangles[t as usize].map(|v| x[v as usize]);
            let lo = [
                p[0][0].min(p[1][0]).min(p[2][0]),
                p[0][1].min(p[1][1]).min(p[2][1]),
            ];
            let hi = [
                p[0][0].max(p[1][0]).max(p[2][0]),
                p[0][1].max(p[1][1]).max(p[2][1]),
            ];
            (lo, hi)
        };
        let boxes: Vec<([f64; 2], [f64; 2])> = active.par_iter().map(|&t| bbox(t)).collect();
        let (mut lo, mut hi, mut size) = ([f64::INFINITY; 2], [f64::NEG_INFINITY; 2], 0.0f64);
        for (l, h) in &boxes {
            for k in 0..2 {
                lo[k] = lo[k].min(l[k]);
                hi[k] = hi[k].max(h[k]);
            }
            size = size.max(h[0] - l[0]).max(h[1] - l[1]);
        }
        let n = active.len();
        let mut cell = size + self.buffer;
        let extent = [(hi[0] - lo[0]).max(cell), (hi[1] - lo[1]).max(cell)];
        if (extent[0] / cell) * (extent[1] / cell) > 4.0 * n as f64 {
            cell = (extent[0] * extent[1] / (4.0 * n as f64)).sqrt();
        }
        let nx = ((extent[0] / cell).floor() as usize + 1).max(1);
        let ny = ((extent[1] / cell).floor() as usize + 1).max(1);
        let key = |b: &([f64; 2], [f64; 2])| {
            let cx = 0.5 * (b.0[0] + b.1[0]);
            let cy = 0.5 * (b.0[1] + b.1[1]);
            let ix = (((cx - lo[0]) / cell) as usize).min(nx - 1);
            let iy = (((cy - lo[1]) / cell) as usize).min(ny - 1);
            iy * nx + ix
        };
        // Counting sort of the candidates into cells (items stay in `active` order).
        let keys: Vec<usize> = boxes.par_iter().map(key).collect();
        self.cell_start.clear();
        self.cell_start.resize(nx * ny + 1, 0);
        for &k in &keys {
            self.cell_start[k + 1] += 1;
        }
        for c in 0..nx * ny {
            self.cell_start[c + 1] += self.cell_start[c];
        }
        self.cell_items.clear();
        self.cell_items.resize(n, 0);
        let mut fill = self.cell_start.clone();
        for (i, &k) in keys.iter().enumerate() {
            self.cell_items[fill[k] as usize] = i as u32;
            fill[k] += 1;
        }
        let (starts, items) = (&self.cell_start, &self.cell_items);
        let buffer = self.buffer;
        let touch = |i: u32, j: u32| {
            let (a, b) = (&boxes[i as usize], &boxes[j as usize]);
            a.0[0] <= b.1[0] + buffer
                && b.0[0] <= a.1[0] + buffer
                && a.0[1] <= b.1[1] + buffer
                && b.0[1] <= a.1[1] + buffer
        };
        // One row of cells per task; rows are concatenated in order, then sorted.
        let rows: Vec<Vec<[u32; 2]>> = (0..ny)
            .into_par_iter()
            .map(|iy| {
                let mut out = vec![];
                let cell_of = |ix: isize, iy: isize| -> &[u32] {
                    if ix < 0 || iy < 0 || ix as usize >= nx || iy as usize >= ny {
                        return &[];
                    }
                    let c = iy as usize * nx + ix as usize;
                    &items[starts[c] as usize..starts[c + 1] as usize]
                };
                for ix in 0..nx {
                    let (ix, iy) = (ix as isize, iy as isize);
                    let here = cell_of(ix, iy);
                    for (k, &i) in here.iter().enumerate() {
                        let mut consider = |j: u32| {
                            let (a, b) = (active[i as usize], active[j as usize]);
                            if touch(i, j) && !exclude(a, b) {
                                out.push([a.min(b), a.max(b)]);
                            }
                        };
                        for &j in &here[k + 1..] {
                            consider(j);
                        }
                        for (dx, dy) in [(1, 0), (1, 1), (0, 1), (-1, 1)] {
                            for &j in cell_of(ix + dx, iy + dy) {
                                consider(j);
                            }
                        }
                    }
                }
                out
            })
            .collect();
        for r in rows {
            self.pairs.extend(r);
        }
        self.pairs.par_sort_unstable();
        self.pairs.dedup();
    }
}

/// All pairs whose bounding boxes (grown by `buffer`) overlap, by brute force: the reference
/// the tests compare the binning with.
pub fn brute_force_pairs(
    x: &[[f64; 2]],
    triangles: &[[u32; 3]],
    active: &[u32],
    buffer: f64,
    exclude: impl Fn(u32, u32) -> bool,
) -> Vec<[u32; 2]> {
    let bbox = |t: u32| {
        let p = triangles[t as usize].map(|v| x[v as usize]);
        (
            [
                p[0][0].min(p[1][0]).min(p[2][0]),
                p[0][1].min(p[1][1]).min(p[2][1]),
            ],
            [
                p[0][0].max(p[1][0]).max(p[2][0]),
                p[0][1].max(p[1][1]).max(p[2][1]),
            ],
        )
    };
    let mut out = vec![];
    for (k, &a) in active.iter().enumerate() {
        let ba = bbox(a);
        for &b in &active[k + 1..] {
            let bb = bbox(b);
            let touch = ba.0[0] <= bb.1[0] + buffer
                && bb.0[0] <= ba.1[0] + buffer
                && ba.0[1] <= bb.1[1] + buffer
                && bb.0[1] <= ba.1[1] + buffer;
            if touch && !exclude(a, b) {
                out.push([a.min(b), a.max(b)]);
            }
        }
    }
    out.sort_unstable();
    out
}
