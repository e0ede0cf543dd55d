//! The explicit scheme of the paper (eqs. 12–15) with automatic sub-cycling.
//!
//! Each sub-step: the flow of every wet edge from the current pressures and saturations
//! (q = f̄ k (p_j − p_i + ρ g (y_j − y_i)), eqs. 10–12), summed per cell into Q, then the fill of
//! every free cell m += Q Δt / V (eqs. 13–14 through [`crate::physics::split_fill`]). The sub-step
//! is Δt = (t1 − t0)/n with n = ⌈(t1 − t0) / (safety · Δt_f)⌉, Δt_f the critical step of eq. 15
//! computed at the start of every window (the geometry is fixed within a window). Eq. 15 is the
//! exact forward-Euler limit of a uniform chain (its checkerboard mode), so `safety` (default 0.5)
//! keeps a margin for non-uniform meshes and for the saturation factor's nonlinearity.

use crate::solver::{FluidSolver, WindowStats};
use fdem_scene::{Error, Result};

impl FluidSolver {
    pub(crate) fn explicit_window(
        &mut self,
        t0: f64,
        t1: f64,
        critical: f64,
    ) -> Result<WindowStats> {
        let span = t1 - t0;
        let mut dt_max = self.options.safety * critical;
        if self.options.dt > 0.0 {
            dt_max = dt_max.min(self.options.dt);
        }
        let n = if dt_max.is_finite() {
            (span / dt_max).ceil().max(1.0)
        } else {
            1.0
        };
        if n > self.options.max_substeps as f64 {
            return Err(Error::Other(format!(
                "explicit fluid step: the window of {span:.3e} s needs {n:.0} sub-steps of the critical step {critical:.3e} s (paper eq. 15), more than the limit of {}; the fluid is too stiff for the explicit scheme: use fluid.scheme = \"implicit\"",
                self.options.max_substeps
            )));
        }
        let n = n as u64;
        let dt = span / n as f64;
        for k in 0..n {
            self.explicit_substep(dt, t0 + k as f64 * dt)?;
        }
        Ok(WindowStats {
            steps: n,
            dt,
            critical_dt: critical,
            ..Default::default()
        })
    }

    fn explicit_substep(&mut self, dt: f64, t: f64) -> Result<()> {
        crate::flux::net_inflow(
            &mut self.q,
            &self.geom.wet_edges,
            &self.topo.edge_cells,
            &self.geom.k,
            &self.geom.head,
            &self.fs,
            &self.p,
        );
        for i in 0..self.wet_cells.len() {
            let c = self.wet_cells[i] as usize;
            if !self.fixed[c].is_nan() {
                continue;
            }
            let m = self.state.m[c]
                + dt * ((self.q[c] + self.source[c]) / self.geom.volume[c] + self.dm_rate[c]);
            if !(m.is_finite() && m <= 2.0) {
                return self.check_fill(c as u32, m, t + dt);
            }
            // A cell drained below empty (possible only through the saturation average of
            // eq. 12 with gravity) is clamped at s = 0.
            self.set_fill(c, m.max(0.0));
        }
        self.pin_fixed_cells(dt);
        Ok(())
    }
}
