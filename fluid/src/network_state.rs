//! The geometry the solid hands over each sync window (DESIGN §7), turned into what the flow
//! needs: per-edge permeability factors and volumes, per-cell volumes, and the wet network.
//!
//! Input arrays (`aperture_start`, `aperture_end`, `edge_length`, `broken`, one entry per
//! hydraulic edge) are checked: a wrong length, a NaN or infinite aperture, or a non-finite
//! length, or one ≤ 0 on an active edge, is an error that names the array and the edge.
//! Apertures of 0 or below (closed or overlapping faces) are legal and raised to the floor δ₀
//! (`fluid.initial_aperture`). Lengths of inactive edges are never read (0 is fine there; the
//! coupler sends 0, which keeps the coupling log sparse).
//!
//! **Active** edges are well edges and joint edges that are preset fractures or flagged broken.
//! **Wet** edges are the active edges connected to a cell with a boundary condition through
//! active edges; a cell is wet when it is such a condition's cell or touches a wet edge. Only wet
//! cells and edges take part in the flow (DESIGN §3: model only what is needed).

use crate::physics::Params;
use crate::topology::Topology;
use fdem_scene::network::EdgeKind;
use fdem_scene::{Error, Result};

/// Per-edge and per-cell geometry of the current window. Structure of arrays.
#[derive(Debug, Clone, Default)]
pub struct NetworkState {
    /// Edge is a well or a broken / preset joint.
    pub active: Vec<bool>,
    /// Edge is active and connected to a boundary condition.
    pub wet: Vec<bool>,
    /// Permeability factor k = δ³/(12 μ l) (paper eqs. 11, 19), m²/(Pa·s); 0 on inactive edges.
    pub k: Vec<f64>,
    /// Gravity head ρ g (y_b − y_a) of each edge, Pa (paper eq. 10).
    pub head: Vec<f64>,
    /// Fluid volume of each active edge (mean floored aperture × length), m² per unit
    /// thickness; 0 on inactive edges.
    pub edge_volume: Vec<f64>,
    /// Current length of each active edge, m (0 on the others).
    pub length: Vec<f64>,
    /// Wet edges, ascending (the hot loops run over this list).
    pub wet_edges: Vec<u32>,
    /// Cell is part of the wet network.
    pub cell_wet: Vec<bool>,
    /// Wet cells, ascending.
    pub wet_cells: Vec<u32>,
    /// The wet cells of the update before (whose volumes are cleared).
    last_wet_cells: Vec<u32>,
    /// Active edges, ascending.
    active_edges: Vec<u32>,
    /// Edge is a well or a preset fracture (active whatever the solid says).
    fixed: Vec<bool>,
    /// Cells with a hole area.
    hole_cells: Vec<u32>,
    /// Volume of each cell, m²: half the volume of its wet edges (paper §3.3), plus the hole's
    /// area for a hole cell; a boundary cell without any wet edge gets half the volume of its
    /// incident edges at δ₀ so that an injection always has somewhere to go.
    pub volume: Vec<f64>,
}

/// Where each edge's aperture comes from.
pub struct ApertureInput<'a> {
    pub aperture_start: &'a [f64],
    pub aperture_end: &'a [f64],
    pub edge_length: &'a [f64],
    pub broken: &'a [bool],
}

impl NetworkState {
    /// An empty state for a network with these edge kinds and per-cell hole areas (m², 0 for
    /// cells that are not a hole's): which edges are active whatever the solid says and which
    /// cells hold a hole depend on the network alone.
    pub fn new(kinds: &[EdgeKind], hole_area: &[f64]) -> NetworkState {
        NetworkState {
            fixed: kinds
                .iter()
                .map(|k| match k {
                    EdgeKind::Well { .. } => true,
                    EdgeKind::Joint { preset, .. } => *preset,
                })
                .collect(),
            hole_cells: (0..hole_area.len() as u32)
                .filter(|&c| hole_area[c as usize] != 0.0)
                .collect(),
            ..Default::default()
        }
    }

    /// Checks the arrays against the network of [`Self::new`] and rebuilds the state.
    /// `bc_cells` are the roots of the wet network, `hole_area` the reservoir area of each hole
    /// cell (0 for other cells), as given to [`Self::new`].
    ///
    /// This runs every sync window on networks where most edges are intact joints: after one
    /// pass that checks the arrays and lists the active edges, the work is over the edges and
    /// cells that are or were active or wet (the arrays hold what rebuilding them whole would).
    pub fn update(
        &mut self,
        input: &ApertureInput,
        topo: &Topology,
        params: &Params,
        bc_cells: &[u32],
        hole_area: &[f64],
        rest_length: &[f64],
    ) -> Result<()> {
        let n = self.fixed.len();
        check_sizes(input, n)?;
        // Checked before anything changes: rejected arrays leave the last geometry in place.
        // Branch-free, so that the pass over all edges stays a streaming one.
        let finite = |a: &[f64]| a.iter().fold(true, |ok, v| ok & v.is_finite());
        let lengths_ok = input
            .edge_length
            .iter()
            .zip(&self.fixed)
            .zip(input.broken)
            .fold(true, |ok, ((&l, &f), &b)| {
                ok & l.is_finite() & ((l > 0.0) | ((l == 0.0) & !(f | b)))
            });
        if !(lengths_ok && finite(input.aperture_start) && finite(input.aperture_end)) {
            // The message names the first bad entry of the first bad array.
            let active: Vec<bool> = (0..n).map(|e| self.fixed[e] || input.broken[e]).collect();
            check_values(input, &active)?;
        }
        self.active.resize(n, false);
        self.k.resize(n, 0.0);
        self.edge_volume.resize(n, 0.0);
        self.length.resize(n, 0.0);
        for &e in &self.active_edges {
            let e = e as usize;
            self.active[e] = false;
            self.k[e] = 0.0;
            self.edge_volume[e] = 0.0;
            self.length[e] = 0.0;
        }
        self.active_edges.clear();
        self.active_edges
            .extend((0..n as u32).filter(|&e| self.fixed[e as usize] | input.broken[e as usize]));
        // The heads depend on the fixed node heights only: computed once.
        if self.head.len() != n {
            self.head.clear();
            self.head.extend(topo.edge_cells.iter().map(|&[ca, cb]| {
                params.gravity_head(topo.cell_y[ca as usize], topo.cell_y[cb as usize])
            }));
        }
        // Permeability, volume and length are read on wet (hence active) edges only.
        let d0 = params.initial_aperture;
        for &e in &self.active_edges {
            let e = e as usize;
            let (a, b) = (input.aperture_start[e], input.aperture_end[e]);
            let l = input.edge_length[e];
            self.active[e] = true;
            self.k[e] = params.conductance(a, b, l);
            self.edge_volume[e] = 0.5 * (a.max(d0) + b.max(d0)) * l;
            self.length[e] = l;
        }
        self.flood(topo, bc_cells);
        // Cells that were wet or are now, with the hole and boundary cells, are the only ones
        // with a volume.
        self.volume.resize(topo.n_cells, 0.0);
        for &c in self.last_wet_cells.iter().chain(&self.wet_cells) {
            self.volume[c as usize] = 0.0;
        }
        for &c in bc_cells.iter().chain(&self.hole_cells) {
            self.volume[c as usize] = 0.0;
        }
        for &e in &self.wet_edges {
            let [a, b] = topo.edge_cells[e as usize];
            let half = 0.5 * self.edge_volume[e as usize];
            self.volume[a as usize] += half;
            self.volume[b as usize] += half;
        }
        for &c in &self.hole_cells {
            self.volume[c as usize] += hole_area[c as usize];
        }
        for &c in bc_cells {
            let c = c as usize;
            if self.volume[c] <= 0.0 {
                let v: f64 = topo
                    .edges_of(c)
                    .iter()
                    .map(|&e| 0.5 * params.initial_aperture * rest_length[e as usize])
                    .sum();
                self.volume[c] = v;
            }
        }
        Ok(())
    }

    /// Replaces the conductance of every active edge that was also open at `start` by the mean
    /// of its value now and at `start` (a trapezoid over a window whose apertures move linearly
    /// from `start` to the current ones: second order in the window). Edges that opened during
    /// the window keep the current value.
    pub fn blend_conductance(&mut self, start: &ApertureInput, params: &Params) -> Result<()> {
        check_sizes(start, self.active.len())?;
        // Checked against the edges open at the start: an edge that broke during the window
        // has no length there (and keeps its current conductance).
        check_values(start, start.broken)?;
        for &e in &self.active_edges {
            let e = e as usize;
            let l = start.edge_length[e];
            if l > 0.0 {
                let k0 = params.conductance(start.aperture_start[e], start.aperture_end[e], l);
                self.k[e] = 0.5 * (self.k[e] + k0);
            }
        }
        Ok(())
    }

    /// Marks the wet network: breadth-first from the boundary cells over active edges. Only
    /// the flags of the last wet network are cleared.
    fn flood(&mut self, topo: &Topology, roots: &[u32]) {
        self.wet.resize(self.active.len(), false);
        self.cell_wet.resize(topo.n_cells, false);
        for &e in &self.wet_edges {
            self.wet[e as usize] = false;
        }
        for &c in &self.wet_cells {
            self.cell_wet[c as usize] = false;
        }
        std::mem::swap(&mut self.last_wet_cells, &mut self.wet_cells);
        self.wet_edges.clear();
        let queue = &mut self.wet_cells;
        queue.clear();
        for &c in roots {
            if !self.cell_wet[c as usize] {
                self.cell_wet[c as usize] = true;
                queue.push(c);
            }
        }
        let mut head = 0;
        while head < queue.len() {
            let c = queue[head];
            head += 1;
            for &e in topo.edges_of(c as usize) {
                if !self.active[e as usize] || self.wet[e as usize] {
                    continue;
                }
                self.wet[e as usize] = true;
                self.wet_edges.push(e);
                let o = topo.other(e as usize, c);
                if !self.cell_wet[o as usize] {
                    self.cell_wet[o as usize] = true;
                    queue.push(o);
                }
            }
        }
        // Ascending, as the hot loops and the sums over them expect.
        self.wet_edges.sort_unstable();
        self.wet_cells.sort_unstable();
    }
}

fn check_sizes(input: &ApertureInput, n: usize) -> Result<()> {
    let sizes = [
        ("aperture_start", input.aperture_start.len()),
        ("aperture_end", input.aperture_end.len()),
        ("edge_length", input.edge_length.len()),
        ("broken", input.broken.len()),
    ];
    for (name, len) in sizes {
        if len != n {
            return Err(Error::Other(format!(
                "{name}: has {len} values, the network has {n} edges"
            )));
        }
    }
    Ok(())
}

fn check_values(input: &ApertureInput, active: &[bool]) -> Result<()> {
    for (name, arr) in [
        ("aperture_start", input.aperture_start),
        ("aperture_end", input.aperture_end),
    ] {
        if let Some(e) = arr.iter().position(|v| !v.is_finite()) {
            return Err(Error::Other(format!(
                "{name}[{e}] = {}: an aperture must be a finite number of metres (0 or negative are raised to fluid.initial_aperture)",
                arr[e]
            )));
        }
    }
    let bad = |(e, &v): (usize, &f64)| {
        let ok = if active[e] { v > 0.0 } else { v >= 0.0 };
        !(v.is_finite() && ok)
    };
    if let Some((e, _)) = input.edge_length.iter().enumerate().find(|&x| bad(x)) {
        return Err(Error::Other(format!(
            "edge_length[{e}] = {}: an edge length must be a finite number of metres, > 0 on broken edges and wells (≥ 0 on intact joints, where it is not read)",
            input.edge_length[e]
        )));
    }
    Ok(())
}
