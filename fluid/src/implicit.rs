//! The implicit scheme: backward Euler on the wet network, one sparse solve per step.
//!
//! For every free wet cell i (no prescribed pressure) the step solves, with the fill
//! m = 1 + p/K_w of a saturated cell (paper eq. 14 taken at the new time):
//!
//!   (V_i / K_w) p_iⁿ⁺¹ − Δt Σ_j c_ij (p_jⁿ⁺¹ − p_iⁿ⁺¹ + ρ g (y_j − y_i)) = V_i (m_iⁿ − 1) + Δt Q_src,i,
//!
//! c_ij = ½ (f(s_i) + f(s_j)) k_ij with the saturations of the start of the step (lagged, so the
//! system is linear, symmetric and an M-matrix: diagonally dominant with a positive diagonal, so
//! it is solved by [`crate::sparse`] and is stable at any Δt).
//!
//! **Saturation and p ≥ 0.** Pressure is p = K_w max(m − 1, 0) (a complementarity condition):
//! an unsaturated cell has p = 0 and enters the system as a known pressure; its saturation then
//! follows from the fluxes. The step is an active-set iteration: solve with the current guess of
//! which cells are saturated, update the fills from the resulting fluxes, move unsaturated cells
//! that overfill (m > 1) into the saturated set and saturated cells whose pressure would fall
//! below zero (m < 1) out of it, and solve again — usually zero extra passes, at most
//! `max_active_set_passes` (then the last fills are kept; a remaining overfill becomes pressure).
//!
//! **Conservation.** The new fills are computed from the fluxes of the solved pressures,
//! m_iⁿ⁺¹ = m_iⁿ + Δt (Q_i + Q_src,i)/V_i, not from p directly, so fluid volume is conserved to
//! round-off whatever the solver tolerance (fluxes are antisymmetric).

use crate::flux::net_inflow;
use crate::solver::{FluidSolver, WindowStats};
use crate::sparse::SparseSpd;
use fdem_scene::{Error, Result};

const KNOWN: u32 = u32::MAX;
/// Fill tolerance of the active-set decisions (a relative volume).
const EPS: f64 = 1e-9;

/// Work arrays and the cached sparsity pattern of the implicit scheme.
#[derive(Debug, Clone, Default)]
pub struct ImplicitCache {
    /// Unknown index of each cell, or KNOWN.
    unknown_of_cell: Vec<u32>,
    /// Cells of the unknowns the pattern was built for.
    key: Vec<u32>,
    /// Wet edges the pattern was built for.
    key_edges: Vec<u32>,
    sparse: SparseSpd,
    /// Entry of each wet edge (by position in `wet_edges`), or KNOWN.
    edge_entry: Vec<u32>,
    rhs: Vec<f64>,
    x: Vec<f64>,
    /// Pressure used for the fluxes of the pass, per cell.
    p_new: Vec<f64>,
    /// Fill after the pass, per cell.
    m_new: Vec<f64>,
    /// Active set: the cell is solved for (saturated).
    saturated: Vec<bool>,
    unknowns: Vec<u32>,
    /// Residual → pressure weights K_w / V of the unknowns.
    weight: Vec<f64>,
}

impl FluidSolver {
    pub(crate) fn implicit_window(&mut self, t0: f64, t1: f64) -> Result<WindowStats> {
        let span = t1 - t0;
        let n = if self.options.dt > 0.0 {
            (span / self.options.dt).ceil().max(1.0) as u64
        } else {
            1
        };
        let dt = span / n as f64;
        let mut stats = WindowStats {
            steps: n,
            dt,
            ..Default::default()
        };
        for k in 0..n {
            let (solves, iters) = self.implicit_step(dt, t0 + k as f64 * dt)?;
            stats.solves += solves;
            stats.iterations += iters;
        }
        Ok(stats)
    }

    /// One backward-Euler step; returns (solves, PCG iterations).
    fn implicit_step(&mut self, dt: f64, t: f64) -> Result<(u64, u64)> {
        let n_cells = self.topo.n_cells;
        let mut w = std::mem::take(&mut self.implicit);
        w.unknown_of_cell.resize(n_cells, KNOWN);
        w.p_new.resize(n_cells, 0.0);
        w.m_new.resize(n_cells, 0.0);
        w.saturated.resize(n_cells, false);
        for &c in &self.wet_cells {
            let c = c as usize;
            w.saturated[c] = self.fixed[c].is_nan() && self.state.m[c] >= 1.0 - EPS;
        }
        let result = self.implicit_passes(&mut w, dt, t);
        self.implicit = w;
        let counts = result?;
        // Commit the fills of the last pass.
        for i in 0..self.wet_cells.len() {
            let c = self.wet_cells[i] as usize;
            if self.fixed[c].is_nan() {
                let m = self.implicit.m_new[c];
                self.check_fill(c as u32, m, t + dt)?;
                self.set_fill(c, m.max(0.0));
            }
        }
        self.pin_fixed_cells(dt);
        Ok(counts)
    }

    fn implicit_passes(&mut self, w: &mut ImplicitCache, dt: f64, t: f64) -> Result<(u64, u64)> {
        let bulk = self.params.bulk_modulus;
        let (mut solves, mut iters) = (0u64, 0u64);
        for _pass in 0..self.options.max_active_set_passes.max(1) {
            // Unknowns and known pressures.
            w.unknowns.clear();
            for &c in &self.wet_cells {
                let c = c as usize;
                if w.saturated[c] {
                    w.unknown_of_cell[c] = w.unknowns.len() as u32;
                    w.unknowns.push(c as u32);
                } else {
                    w.unknown_of_cell[c] = KNOWN;
                    w.p_new[c] = if self.fixed[c].is_nan() {
                        0.0
                    } else {
                        self.fixed[c]
                    };
                }
            }
            if w.unknowns != w.key || self.geom.wet_edges != w.key_edges {
                self.build_pattern(w);
            }
            // Assemble.
            let nu = w.unknowns.len();
            w.sparse.clear();
            w.rhs.clear();
            w.rhs.resize(nu, 0.0);
            w.x.clear();
            w.weight.resize(nu, 0.0);
            for (u, &c) in w.unknowns.iter().enumerate() {
                let c = c as usize;
                let v = self.geom.volume[c];
                w.sparse.add_diag(u as u32, v / bulk);
                w.rhs[u] = v * (self.state.m[c] - 1.0 + dt * self.dm_rate[c]) + dt * self.source[c];
                w.x.push(self.p[c]);
            }
            for (pos, &e) in self.geom.wet_edges.iter().enumerate() {
                let e = e as usize;
                let [a, b] = self.topo.edge_cells[e];
                let (a, b) = (a as usize, b as usize);
                let cw = dt * 0.5 * (self.fs[a] + self.fs[b]) * self.geom.k[e];
                let h = self.geom.head[e];
                let (ua, ub) = (w.unknown_of_cell[a], w.unknown_of_cell[b]);
                if ua != KNOWN {
                    w.sparse.add_diag(ua, cw);
                    w.rhs[ua as usize] += cw * h;
                    if ub == KNOWN {
                        w.rhs[ua as usize] += cw * w.p_new[b];
                    }
                }
                if ub != KNOWN {
                    w.sparse.add_diag(ub, cw);
                    w.rhs[ub as usize] -= cw * h;
                    if ua == KNOWN {
                        w.rhs[ub as usize] += cw * w.p_new[a];
                    }
                }
                if ua != KNOWN && ub != KNOWN {
                    w.sparse.add_off(w.edge_entry[pos], -cw);
                }
            }
            w.sparse.factor();
            let max_iter = 200 + 2 * nu;
            // Stop when every residual, read as the pressure error it causes through the
            // flux-based fill update (K_w r_i / V_i, Pa), is below tolerance × pressure scale.
            let mut scale = 1.0f64;
            for (u, &c) in w.unknowns.iter().enumerate() {
                w.weight[u] = bulk / self.geom.volume[c as usize];
                scale = scale.max(self.p[c as usize].abs());
            }
            // Known pressures only: an unknown's p_new is the last solve's, which after a state
            // restore belongs to another run of the window (the stop must not depend on it).
            for &c in &self.wet_cells {
                if w.unknown_of_cell[c as usize] == KNOWN {
                    scale = scale.max(w.p_new[c as usize].abs());
                }
            }
            let target = self.options.solver_tolerance * scale;
            let it = w
                .sparse
                .solve(&w.rhs, &mut w.x, &w.weight, target, max_iter)
                .map_err(|m| {
                    Error::Other(format!(
                        "fluid at t = {t:.6e} s: {m}; use a smaller fluid.dt"
                    ))
                })?;
            solves += 1;
            iters += it as u64;
            for (u, &c) in w.unknowns.iter().enumerate() {
                w.p_new[c as usize] = w.x[u];
            }
            // Fills from the fluxes of the solved pressures (lagged saturation factors).
            net_inflow(
                &mut self.q,
                &self.geom.wet_edges,
                &self.topo.edge_cells,
                &self.geom.k,
                &self.geom.head,
                &self.fs,
                &w.p_new,
            );
            let mut changed = false;
            for &c in &self.wet_cells {
                let c = c as usize;
                if !self.fixed[c].is_nan() {
                    continue;
                }
                let m = self.state.m[c]
                    + dt * ((self.q[c] + self.source[c]) / self.geom.volume[c] + self.dm_rate[c]);
                w.m_new[c] = m;
                if w.saturated[c] && m < 1.0 - EPS {
                    w.saturated[c] = false;
                    changed = true;
                } else if !w.saturated[c] && m > 1.0 + EPS {
                    w.saturated[c] = true;
                    changed = true;
                }
            }
            if !changed {
                break;
            }
        }
        Ok((solves, iters))
    }

    fn build_pattern(&self, w: &mut ImplicitCache) {
        let mut pairs: Vec<[u32; 2]> = vec![];
        let mut pair_pos: Vec<usize> = vec![];
        w.edge_entry.clear();
        w.edge_entry.resize(self.geom.wet_edges.len(), KNOWN);
        for (pos, &e) in self.geom.wet_edges.iter().enumerate() {
            let [a, b] = self.topo.edge_cells[e as usize];
            let (ua, ub) = (w.unknown_of_cell[a as usize], w.unknown_of_cell[b as usize]);
            if ua != KNOWN && ub != KNOWN {
                pairs.push([ua, ub]);
                pair_pos.push(pos);
            }
        }
        let (sparse, entries) = SparseSpd::new(w.unknowns.len(), &pairs);
        for (k, pos) in pair_pos.into_iter().enumerate() {
            w.edge_entry[pos] = entries[k];
        }
        w.sparse = sparse;
        w.key.clone_from(&w.unknowns);
        w.key_edges.clone_from(&self.geom.wet_edges);
    }
}
