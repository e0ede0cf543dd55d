//! [`FluidSolver`]: the fluid participant of the coupling (DESIGN §6–7).
//!
//! Per sync window the coupler calls [`FluidSolver::set_apertures`] with the solid's arrays and
//! then [`FluidSolver::advance`]; it reads [`FluidSolver::pressure`] (one value per hydraulic
//! node, Pa, gauge, ≥ 0) back. Inside a window the permeabilities are those of the new
//! apertures; the volume change since the last window enters through the −ΔV/V_m terms of paper
//! eqs. 13–14, spread evenly over the window's steps.
//!
//! State: one fill value `m` per cell (see [`crate::physics::split_fill`]): m = s for an
//! unsaturated cell, m = 1 + p/K_w for a saturated one. Cells that join the wet network start at
//! `fluid.initial_saturation` with p = 0. The initial condition (initial saturation, or
//! [`FluidSolver::set_pressure`]) refers to the geometry in force when the first window starts.

use crate::bc::Bcs;
use crate::implicit::ImplicitCache;
use crate::network_state::{ApertureInput, NetworkState};
pub use crate::options::{FluidState, Options, WindowStats};
use crate::physics::{saturation_factor, split_fill, Params};
use crate::topology::Topology;
use fdem_scene::network::EdgeKind;
use fdem_scene::scene::{FluidScheme, Scene};
use fdem_scene::{Error, Model, Network, Result};

/// The fracture-network flow solver.
pub struct FluidSolver {
    pub(crate) params: Params,
    pub(crate) options: Options,
    pub(crate) network: Network,
    pub(crate) topo: Topology,
    pub(crate) bcs: Bcs,
    pub(crate) geom: NetworkState,
    pub(crate) state: FluidState,
    /// Reservoir area of each hole cell, m².
    hole_area: Vec<f64>,
    bc_cells: Vec<u32>,
    /// Earliest start of a prescribed pressure on each cell, s (∞ = none).
    pressure_start: Vec<f64>,
    /// Wet cells, ascending.
    pub(crate) wet_cells: Vec<u32>,
    geometry_changed: bool,
    // Per-cell work arrays (no allocation inside windows).
    pub(crate) p: Vec<f64>,
    pub(crate) fs: Vec<f64>,
    pub(crate) q: Vec<f64>,
    pub(crate) fixed: Vec<f64>,
    pub(crate) source: Vec<f64>,
    pub(crate) implicit: ImplicitCache,
    /// Fill change still to apply from the last geometry change (−ΔV/V_m), per cell.
    pending_dm: Vec<f64>,
    /// Rate at which the current window applies it, 1/s, per cell.
    pub(crate) dm_rate: Vec<f64>,
    node_p: Vec<f64>,
    node_s: Vec<f64>,
    last: WindowStats,
}

impl FluidSolver {
    /// A solver for a model's network and `[fluid]` / `[[injection]]` sections. Apertures start
    /// at the floor δ₀ everywhere, with nothing broken (fluid-only runs set them with
    /// [`FluidSolver::set_apertures`], e.g. from [`crate::rigid::rigid_apertures`]).
    pub fn new(model: &Model) -> Result<FluidSolver> {
        if model.scene.scene.fluid.is_none() {
            return Err(model.scene.error(
                "fluid",
                "the scene has no [fluid] section: there is nothing for the fluid solver to do",
            ));
        }
        FluidSolver::with_network(&model.scene.scene, model.network.clone())
    }

    /// A solver on a given network (tests and benchmarks build networks by hand).
    pub fn with_network(scene: &Scene, network: Network) -> Result<FluidSolver> {
        let fluid = scene
            .fluid
            .as_ref()
            .ok_or_else(|| Error::Other("fluid: the scene has no [fluid] section".into()))?;
        let params = Params::from_scene(fluid);
        check_network(&network)?;
        let topo = Topology::build(&network);
        let bcs = Bcs::resolve(&scene.injection, &network, &topo)?;
        let mut hole_area = vec![0.0; topo.n_cells];
        for (c, h) in topo.cell_hole.iter().enumerate() {
            if let Some(hole) = h.and_then(|h| scene.domain.holes.get(h as usize)) {
                hole_area[c] = std::f64::consts::PI * hole.radius * hole.radius;
            }
        }
        let mut pressure_start = vec![f64::INFINITY; topo.n_cells];
        for b in &bcs.list {
            if let crate::bc::BcKind::Pressure(_) = b.kind {
                let ps = &mut pressure_start[b.cell as usize];
                *ps = ps.min(b.start);
            }
        }
        let mut bc_cells: Vec<u32> = bcs.cells().collect();
        bc_cells.sort_unstable();
        bc_cells.dedup();
        let n = topo.n_cells;
        let mut s = FluidSolver {
            params,
            options: Options::from_scene(scene),
            topo,
            bcs,
            geom: NetworkState::new(&network.edge_kind, &hole_area),
            state: FluidState {
                time: 0.0,
                m: vec![params.initial_saturation; n],
                v_ref: vec![0.0; n],
                injected: 0.0,
                started: false,
            },
            hole_area,
            bc_cells,
            pressure_start,
            wet_cells: vec![],
            geometry_changed: true,
            p: vec![0.0; n],
            fs: vec![0.0; n],
            q: vec![0.0; n],
            fixed: vec![f64::NAN; n],
            source: vec![0.0; n],
            implicit: ImplicitCache::default(),
            pending_dm: vec![0.0; n],
            dm_rate: vec![0.0; n],
            node_p: vec![0.0; network.n_nodes()],
            node_s: vec![0.0; network.n_nodes()],
            network,
            last: WindowStats::default(),
        };
        let ne = s.network.n_edges();
        let length = s.network.edge_length.clone();
        s.set_apertures(&vec![0.0; ne], &vec![0.0; ne], &length, &vec![false; ne])?;
        s.apply_volume_change();
        s.refresh_outputs();
        Ok(s)
    }

    pub fn options(&self) -> &Options {
        &self.options
    }
    pub fn options_mut(&mut self) -> &mut Options {
        &mut self.options
    }
    pub fn params(&self) -> &Params {
        &self.params
    }
    pub fn network(&self) -> &Network {
        &self.network
    }

    /// Hands over the solid's geometry for the next window (coupling interface, DESIGN §7):
    /// per hydraulic edge the apertures at its two ends (m; ≤ 0 is raised to δ₀), its current
    /// length (m; > 0 on broken edges and wells, not read on intact joints) and whether it is
    /// broken. An error names the array and the edge at fault;
    /// the solver state is unchanged then.
    pub fn set_apertures(
        &mut self,
        aperture_start: &[f64],
        aperture_end: &[f64],
        edge_length: &[f64],
        broken: &[bool],
    ) -> Result<()> {
        let input = ApertureInput {
            aperture_start,
            aperture_end,
            edge_length,
            broken,
        };
        self.geom.update(
            &input,
            &self.topo,
            &self.params,
            &self.bc_cells,
            &self.hole_area,
            &self.network.edge_length,
        )?;
        self.wet_cells.clone_from(&self.geom.wet_cells);
        self.geometry_changed = true;
        Ok(())
    }

    /// For the window after the last [`Self::set_apertures`]: the flow conductances become the
    /// mean of those at the window's start apertures and at the set ones (waveform coupling,
    /// `coupling.interpolation = "linear"`; the volume change is already spread over the
    /// window). Same arrays as `set_apertures`, at the window's start.
    pub fn blend_conductance(
        &mut self,
        aperture_start: &[f64],
        aperture_end: &[f64],
        edge_length: &[f64],
        broken: &[bool],
    ) -> Result<()> {
        let start = ApertureInput {
            aperture_start,
            aperture_end,
            edge_length,
            broken,
        };
        self.geom.blend_conductance(&start, &self.params)
    }

    /// The fill update for the geometry change since the last window (paper eqs. 13–14, the
    /// −ΔV/V_m term), and initial fill for cells that just became wet.
    fn apply_volume_change(&mut self) {
        if !self.geometry_changed {
            return;
        }
        self.geometry_changed = false;
        for c in 0..self.topo.n_cells {
            let v = self.geom.volume[c];
            let v0 = self.state.v_ref[c];
            if !self.geom.cell_wet[c] {
                self.state.v_ref[c] = 0.0;
                continue;
            }
            if v0 > 0.0 && self.state.started {
                self.pending_dm[c] -= (v - v0) / (0.5 * (v + v0));
            } else if v0 > 0.0 {
                // Before the first window: the initial fill refers to the current geometry.
            } else {
                self.state.m[c] = self.params.initial_saturation;
            }
            self.state.v_ref[c] = v;
        }
        self.update_cell_fields();
    }

    /// p and f(s) of every wet cell from its fill.
    pub(crate) fn update_cell_fields(&mut self) {
        let k = self.params.bulk_modulus;
        for &c in &self.wet_cells {
            let (s, p) = split_fill(self.state.m[c as usize], k);
            // A prescribed pressure holds (exactly, not through the round trip of its fill) and
            // its cell is saturated from the moment the condition is in force.
            let fixed = self.fixed[c as usize];
            let (s, p) = if fixed.is_nan() { (s, p) } else { (1.0, fixed) };
            self.p[c as usize] = p;
            self.fs[c as usize] = saturation_factor(s);
        }
    }

    /// Explicit critical step of paper eq. 15, Δt_f = min_i V_i / (K_w Σ_j k_ij), over the wet
    /// cells without a prescribed pressure in force at the current time, s (∞ when nothing
    /// flows).
    pub fn critical_step(&self) -> f64 {
        self.critical_step_at(self.state.time)
    }

    fn critical_step_at(&self, t: f64) -> f64 {
        let mut dt = f64::INFINITY;
        for &c in &self.wet_cells {
            if self.pressure_start[c as usize] <= t {
                continue;
            }
            let mut sum_k = 0.0;
            for &e in self.topo.edges_of(c as usize) {
                if self.geom.wet[e as usize] {
                    sum_k += self.geom.k[e as usize];
                }
            }
            if sum_k > 0.0 {
                dt = dt.min(self.geom.volume[c as usize] / (self.params.bulk_modulus * sum_k));
            }
        }
        dt
    }

    /// Advances the flow over the sync window [t0, t1], s. The window is cut at boundary-condition
    /// start times inside it; each piece runs the scene's scheme.
    pub fn advance(&mut self, t0: f64, t1: f64) -> Result<WindowStats> {
        if !(t0.is_finite() && t1.is_finite() && t1 >= t0) {
            return Err(Error::Other(format!(
                "fluid window [{t0}, {t1}] s: need finite t0 ≤ t1"
            )));
        }
        let o = &self.options;
        if !(o.safety.is_finite() && o.safety > 0.0 && o.dt.is_finite() && o.dt >= 0.0) {
            return Err(Error::Other(format!(
                "fluid options: need safety > 0 and dt ≥ 0 s, got safety = {}, dt = {}",
                o.safety, o.dt
            )));
        }
        self.apply_volume_change();
        self.state.started = true;
        // The geometry change is spread evenly over the window (the apertures move from the
        // old to the new values during it), so flow can relieve a closing fracture.
        let span = t1 - t0;
        for c in 0..self.topo.n_cells {
            let dm = std::mem::take(&mut self.pending_dm[c]);
            if span > 0.0 {
                self.dm_rate[c] = dm / span;
            } else {
                self.dm_rate[c] = 0.0;
                self.state.m[c] = (self.state.m[c] + dm).max(0.0);
            }
        }
        self.update_cell_fields();
        let mut stats = WindowStats {
            critical_dt: self.critical_step_at(t0),
            ..Default::default()
        };
        let mut cuts: Vec<f64> = self
            .bcs
            .list
            .iter()
            .map(|b| b.start)
            .filter(|&s| s > t0 && s < t1)
            .collect();
        cuts.sort_by(f64::total_cmp);
        cuts.dedup();
        cuts.push(t1);
        let mut a = t0;
        for b in cuts {
            if b > a {
                self.bcs.apply(a, &mut self.fixed, &mut self.source);
                self.update_cell_fields();
                let s = match self.options.scheme {
                    FluidScheme::Explicit => self.explicit_window(a, b, stats.critical_dt)?,
                    FluidScheme::Implicit => self.implicit_window(a, b)?,
                };
                stats.steps += s.steps;
                stats.solves += s.solves;
                stats.iterations += s.iterations;
                stats.dt = s.dt;
            }
            a = b;
        }
        self.state.time = t1;
        self.refresh_outputs();
        self.last = stats;
        Ok(stats)
    }

    /// Checks the fill of a cell after a step; a NaN or a pressure above K_w (the fluid
    /// compressed by more than 100 %) means the step is unstable.
    #[inline]
    pub(crate) fn check_fill(&self, c: u32, m: f64, t: f64) -> Result<()> {
        if m.is_finite() && m <= 2.0 {
            return Ok(());
        }
        let p = self.params.bulk_modulus * (m - 1.0);
        let xy = self.network.node_xy[self
            .topo
            .cell_of_node
            .iter()
            .position(|&x| x == c)
            .unwrap_or(0)];
        let cure = match self.options.scheme {
            FluidScheme::Explicit => "use fluid.scheme = \"implicit\" or a smaller fluid.safety / fluid.dt",
            FluidScheme::Implicit => "use a smaller fluid.dt, or check that every injection reaches an open fracture or well",
        };
        Err(Error::Other(format!(
            "fluid diverged at t = {t:.6e} s: pressure {p:.3e} Pa at node near ({:.4}, {:.4}) m exceeds the bulk modulus K_w = {:.3e} Pa (fluid compressed by more than 100 %: an unstable step, or fluid trapped in a closing fracture); {cure}",
            xy[0], xy[1], self.params.bulk_modulus
        )))
    }

    /// Adds the boundary supply of prescribed-pressure cells to the injected volume and pins
    /// their fill: the volume the condition delivers is V (m_new − m) − Δt Q.
    pub(crate) fn pin_fixed_cells(&mut self, dt: f64) {
        let k = self.params.bulk_modulus;
        let mut supply = 0.0;
        // Only boundary cells supply anything (they are always wet).
        for &c in &self.bc_cells {
            let c = c as usize;
            let pf = self.fixed[c];
            if pf.is_nan() {
                supply += dt * self.source[c];
                continue;
            }
            let m_new = 1.0 + pf / k;
            supply += self.geom.volume[c] * (m_new - self.state.m[c]) - dt * self.q[c];
            self.state.m[c] = m_new;
            self.p[c] = pf;
            self.fs[c] = 1.0;
        }
        self.state.injected += supply;
    }

    /// Sets the fill of a free cell and its pressure and saturation factor.
    #[inline]
    pub(crate) fn set_fill(&mut self, c: usize, m: f64) {
        let (s, p) = split_fill(m, self.params.bulk_modulus);
        self.state.m[c] = m;
        self.p[c] = p;
        self.fs[c] = saturation_factor(s);
    }

    fn refresh_outputs(&mut self) {
        let k = self.params.bulk_modulus;
        for (i, &c) in self.topo.cell_of_node.iter().enumerate() {
            let (s, p) = if self.geom.cell_wet[c as usize] {
                (
                    split_fill(self.state.m[c as usize], k).0,
                    self.p[c as usize],
                )
            } else {
                (0.0, 0.0)
            };
            self.node_p[i] = p;
            self.node_s[i] = s;
        }
    }

    /// Pressure at each hydraulic node, Pa (gauge, ≥ 0; 0 off the wet network).
    pub fn pressure(&self) -> &[f64] {
        &self.node_p
    }
    /// Saturation at each hydraulic node, in [0, 1] (0 off the wet network).
    pub fn saturation(&self) -> &[f64] {
        &self.node_s
    }
    /// Edge e carries flow in this window.
    pub fn edge_wet(&self) -> &[bool] {
        &self.geom.wet
    }
    /// Simulated time reached, s.
    pub fn time(&self) -> f64 {
        self.state.time
    }
    /// Counters of the last window.
    pub fn last_stats(&self) -> WindowStats {
        self.last
    }

    /// Fluid volume stored in the wet network, Σ V m, m² per unit thickness, measured at zero
    /// pressure (a saturated cell at pressure p holds V (1 + p/K_w)).
    pub fn stored_volume(&self) -> f64 {
        self.wet_cells
            .iter()
            .map(|&c| self.geom.volume[c as usize] * self.state.m[c as usize])
            .sum()
    }
    /// Estimated normal stiffness the saturated fluid adds at each hydraulic node, N/m per unit
    /// thickness (DESIGN §7: a saturated node acts on the fracture faces as a spring): moving a
    /// face by dx changes the node volume by L dx (L = half the wet edge length at the node), the
    /// pressure by K_w L dx / V, the face force by L dp, so k_f = K_w L² / V. 0 where the node is
    /// dry, unsaturated or has a prescribed pressure. For the solid's stable time step.
    pub fn fluid_stiffness(&self) -> Vec<f64> {
        let mut half_len = vec![0.0; self.topo.n_cells];
        for &e in &self.geom.wet_edges {
            let [a, b] = self.topo.edge_cells[e as usize];
            half_len[a as usize] += 0.5 * self.geom.length[e as usize];
            half_len[b as usize] += 0.5 * self.geom.length[e as usize];
        }
        self.topo
            .cell_of_node
            .iter()
            .map(|&c| {
                let c = c as usize;
                let saturated =
                    self.geom.cell_wet[c] && self.state.m[c] >= 1.0 && self.fixed[c].is_nan();
                if saturated && self.geom.volume[c] > 0.0 {
                    self.params.bulk_modulus * half_len[c] * half_len[c] / self.geom.volume[c]
                } else {
                    0.0
                }
            })
            .collect()
    }

    /// Total length of the wet edges, m (a scalar diagnostic of DESIGN §7).
    pub fn wetted_length(&self) -> f64 {
        self.geom
            .wet_edges
            .iter()
            .map(|&e| self.geom.length[e as usize])
            .sum()
    }
    /// Pressure at the cell of the first `[[injection]]`, Pa (0 without injections).
    pub fn injection_pressure(&self) -> f64 {
        self.bcs
            .list
            .first()
            .map(|b| {
                if self.geom.cell_wet[b.cell as usize] {
                    self.p[b.cell as usize]
                } else {
                    0.0
                }
            })
            .unwrap_or(0.0)
    }
    /// Volume delivered by all boundary conditions since the start, m² per unit thickness.
    pub fn injected_volume(&self) -> f64 {
        self.state.injected
    }

    /// Sets the pressure of every wet node (an initial condition), Pa; saturated where p ≥ 0.
    /// Nodes of one hole cell take the value of the hole's first node.
    pub fn set_pressure(&mut self, pressure: &[f64]) -> Result<()> {
        if pressure.len() != self.network.n_nodes() {
            return Err(Error::Other(format!(
                "pressure: has {} values, the network has {} nodes",
                pressure.len(),
                self.network.n_nodes()
            )));
        }
        if let Some(i) = pressure.iter().position(|p| !(p.is_finite() && *p >= 0.0)) {
            return Err(Error::Other(format!(
                "pressure[{i}] = {}: must be finite and ≥ 0 Pa",
                pressure[i]
            )));
        }
        self.apply_volume_change();
        let mut done = vec![false; self.topo.n_cells];
        for (i, &c) in self.topo.cell_of_node.iter().enumerate() {
            if !done[c as usize] {
                done[c as usize] = true;
                self.state.m[c as usize] = 1.0 + pressure[i] / self.params.bulk_modulus;
                self.pending_dm[c as usize] = 0.0;
            }
        }
        self.update_cell_fields();
        self.refresh_outputs();
        Ok(())
    }

    /// A snapshot of the evolving state.
    pub fn checkpoint(&self) -> FluidState {
        self.state.clone()
    }
    /// Returns to a snapshot taken by [`FluidSolver::checkpoint`] on this solver. Apertures may be
    /// set before or after; the next advance continues exactly as the run that took the snapshot
    /// would have with the same apertures.
    pub fn restore(&mut self, s: &FluidState) -> Result<()> {
        if s.m.len() != self.topo.n_cells || s.v_ref.len() != self.topo.n_cells {
            return Err(Error::Other(
                "fluid state: snapshot of a different network".into(),
            ));
        }
        self.state = s.clone();
        self.pending_dm.fill(0.0);
        // The change from the snapshot's geometry to the one in force at the next advance is
        // applied by that advance, exactly as in an uninterrupted run.
        self.geometry_changed = true;
        self.update_cell_fields();
        self.refresh_outputs();
        Ok(())
    }

    /// Is edge e a well?
    pub fn is_well(&self, e: usize) -> bool {
        matches!(self.network.edge_kind[e], EdgeKind::Well { .. })
    }
}

/// A hand-built or external network must be consistent before it is indexed.
fn check_network(net: &Network) -> Result<()> {
    let (n, m) = (net.node_xy.len(), net.edge_nodes.len());
    let bad = |what: String| Err(Error::Other(format!("network: {what}")));
    if net.node_vertex.len() != n || net.node_hole.len() != n {
        return bad(format!(
            "node arrays differ in length ({} vertices, {n} coordinates, {} hole tags)",
            net.node_vertex.len(),
            net.node_hole.len()
        ));
    }
    if net.edge_kind.len() != m || net.edge_length.len() != m {
        return bad(format!(
            "edge arrays differ in length ({m} edges, {} kinds, {} lengths)",
            net.edge_kind.len(),
            net.edge_length.len()
        ));
    }
    if let Some(e) = net
        .edge_nodes
        .iter()
        .position(|e| e[0] as usize >= n || e[1] as usize >= n)
    {
        return bad(format!(
            "edge {e} refers to node {:?}, but there are {n} nodes",
            net.edge_nodes[e]
        ));
    }
    if let Some(i) = net
        .node_xy
        .iter()
        .position(|p| !(p[0].is_finite() && p[1].is_finite()))
    {
        return bad(format!("node {i} has coordinates {:?}", net.node_xy[i]));
    }
    Ok(())
}

// The coupler may run the fluid on its own thread (Jacobi coupling): keep the solver `Send`.
const _: () = {
    const fn assert_send<T: Send>() {}
    assert_send::<FluidSolver>();
};
