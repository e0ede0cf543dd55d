//! Time stepping: the element passes (triangles, joints) into force slots, the node pass
//! (gather + central differences), relaxation and divergence checks.

use super::*;

impl SolidSolver {
    /// One step of Δt.
    pub fn step(&mut self) -> Result<()> {
        self.advance(1)
    }

    /// `n` steps. Stops with an error naming the cure on NaN, element inversion or exponential
    /// energy growth.
    pub fn advance(&mut self, n: u64) -> Result<()> {
        self.advance_with(n, None)
    }

    /// `n` steps with the fluid pressure ramped linearly in time (waveform coupling, DESIGN §7):
    /// step k of n (from t₀ + k Δt) loads the faces with `from` + (k/n)(p − `from`), where
    /// `from` is the pressure at the start of the first step (network order, Pa) and p the one
    /// last given to [`Self::set_pressure`] (at the end of the n-th step), which holds again
    /// afterwards. Equal arrays give the constant-pressure steps bit for bit.
    pub fn advance_ramp(&mut self, n: u64, from: &[f64]) -> Result<()> {
        check_pressure(from, self.pressure.len())?;
        let to = self.pressure.clone();
        let out = self.advance_with(n, Some((from, &to)));
        self.apply_pressure(&to);
        out
    }

    fn advance_with(&mut self, n: u64, ramp: Option<(&[f64], &[f64])>) -> Result<()> {
        let pool = self.pool.take();
        let out = match &pool {
            Some(p) => p.install(|| self.advance_inner(n, ramp)),
            None => self.advance_inner(n, ramp),
        };
        self.pool = pool;
        out
    }

    fn advance_inner(&mut self, n: u64, ramp: Option<(&[f64], &[f64])>) -> Result<()> {
        let mut p = vec![
            0.0;
            if ramp.is_some() {
                self.pressure.len()
            } else {
                0
            }
        ];
        for k in 0..n {
            if let Some((from, to)) = ramp {
                let s = k as f64 / n as f64;
                for ((p, &a), &b) in p.iter_mut().zip(from).zip(to) {
                    *p = a + s * (b - a);
                }
                self.apply_pressure(&p);
            }
            // The sums (kinetic energy, residual, non-finite flag) are formed on the last step of
            // a call and on every monitoring step; the checks run there.
            let stats = k + 1 == n || (self.steps + 1) % MONITOR_EVERY == 0;
            self.element_pass();
            if stats {
                self.node_pass::<true>();
            } else {
                self.node_pass::<false>();
            }
            self.time += self.dt;
            self.steps += 1;
            if stats {
                self.check()?;
            }
        }
        Ok(())
    }

    /// Dynamic relaxation: steps until [`Self::residual_ratio`] is below `tol` (two checks in a
    /// row, every 50 steps) or `max_steps` is reached.
    /// Returns the steps taken and the final residual ratio.
    pub fn relax(&mut self, tol: f64, max_steps: u64) -> Result<(u64, f64)> {
        let mut taken = 0;
        let mut below = 0;
        let mut ratio = f64::INFINITY;
        while taken < max_steps {
            let k = 50.min(max_steps - taken);
            self.advance(k)?;
            taken += k;
            ratio = self.residual_ratio();
            below = if ratio < tol { below + 1 } else { 0 };
            if below >= 2 {
                break;
            }
        }
        Ok((taken, ratio))
    }

    /// |unbalanced force on free components| / force scale after the last step, where the scale
    /// is √(|f_ext|² + Σ |element nodal force|²) (the forces that must balance).
    pub fn residual_ratio(&self) -> f64 {
        let (r, e) = (self.last[1].sqrt(), self.last[2].sqrt());
        if e > 0.0 {
            r / e
        } else {
            r
        }
    }

    /// Kinetic energy ½ m v² after the last step (half-step velocities), J per unit thickness.
    pub fn kinetic_energy(&self) -> f64 {
        self.last[0]
    }

    fn check(&mut self) -> Result<()> {
        let inverted = self.tri_flags.iter().any(|&f| f != 0);
        if self.last[3] != 0.0 || inverted {
            let what = if inverted {
                "a triangle inverted (det F ≤ 0)"
            } else {
                "non-finite positions or velocities"
            };
            return Err(Error::Other(format!(
                "solid diverged at step {} (t = {:e} s): {what}. Cures: a smaller solid.dt (now {:e} s, critical estimate {:e} s), more solid.damping or solid.viscous, or a smaller load step",
                self.steps, self.time, self.dt, self.critical.dt
            )));
        }
        if self.steps % MONITOR_EVERY == 0 {
            let ke = self.last[0];
            if self.monitor.last_ke > 0.0 && ke > 10.0 * self.monitor.last_ke {
                self.monitor.growth_windows += 1;
            } else {
                self.monitor.growth_windows = 0;
            }
            self.monitor.last_ke = ke;
            if self.monitor.growth_windows >= 5 {
                return Err(Error::Other(format!(
                    "solid diverged at step {} (t = {:e} s): kinetic energy grew by more than 10× per {MONITOR_EVERY} steps for {} windows in a row ({ke:e} J). Cures: a smaller solid.dt (now {:e} s, critical estimate {:e} s) or more solid.damping",
                    self.steps, self.time, MONITOR_EVERY * 5, self.dt, self.critical.dt
                )));
            }
        }
        Ok(())
    }

    /// Evaluates the internal nodal forces (triangles + joints, including fluid-pressure loads
    /// of broken joints) at the current positions without advancing: N per unit thickness, per
    /// FDEM node of the model. Joint state is updated as in a step.
    pub fn internal_forces(&mut self) -> Vec<[f64; 2]> {
        self.element_pass();
        (0..self.n_nodes())
            .map(|d| {
                let i = self.perm.node_index[d] as usize;
                let mut f = [0.0; 2];
                for &s in self.gather.of(i) {
                    f[0] += self.slot_force[s as usize][0];
                    f[1] += self.slot_force[s as usize][1];
                }
                f
            })
            .collect()
    }

    /// Overrides the time step without the critical-step check (tests of the estimate).
    #[cfg(test)]
    pub(crate) fn force_dt(&mut self, dt: f64) {
        self.dt = dt;
    }

    /// Follower boundary loads and the element forces into their slots.
    fn element_pass(&mut self) {
        // External follower loads (pressurised boundaries): small, serial.
        for &i in &self.boundary.touched {
            self.ext[i as usize] = self.boundary.dead[i as usize];
        }
        self.boundary
            .add_pressure_loads(&self.x, &self.pressure, &mut self.ext);
        if let Some(c) = self.contact.as_mut() {
            c.evaluate(
                &self.x,
                &self.v,
                self.dt,
                &self.triangles.nodes,
                &self.joints,
            );
            for &i in &c.nodes {
                let i = i as usize;
                if self.boundary.touched.binary_search(&(i as u32)).is_err() {
                    self.ext[i] = self.boundary.dead[i];
                }
                self.ext[i][0] += c.force[i][0];
                self.ext[i][1] += c.force[i][1];
            }
        }

        let nt = self.triangles.len();
        let (tri_slots, joint_slots) = self.slot_force.split_at_mut(3 * nt);
        let x = &self.x;
        let v = &self.v;
        let tri = &self.triangles;
        let law = &self.triangle_law;
        let flags = &mut self.tri_flags;
        let joints = &mut self.joints;
        let jlaw = &self.joint_law;
        let serial = self.serial;
        let mut tri_work = move || {
            if law.viscosity > 0.0 {
                triangle_pass::<true>(tri, law, x, v, tri_slots, flags, serial)
            } else {
                triangle_pass::<false>(tri, law, x, v, tri_slots, flags, serial)
            }
        };
        if serial {
            tri_work();
            joint_pass(joints, jlaw, x, joint_slots, true);
        } else {
            rayon::join(tri_work, || joint_pass(joints, jlaw, x, joint_slots, false));
        }
    }

    fn node_pass<const STATS: bool>(&mut self) {
        let (dt, xi) = (self.dt, self.damping);
        let slots = &self.slot_force;
        let gather = &self.gather;
        let mass = &self.mass;
        let inv_mass = &self.inv_mass;
        let external = &self.ext;
        let (loaded, loaded_start) = (&self.loaded, &self.loaded_start);
        let fixed = &self.boundary.fixed;
        let fv = &self.fixed_velocity;
        let body = |(c, ((xc, vc), part)): NodeChunk| {
            let mut acc = [0.0f64; 4];
            let (mut next, end) = (loaded_start[c] as usize, loaded_start[c + 1] as usize);
            for k in 0..xc.len() {
                let i = c * NODE_CHUNK + k;
                let ext = if next < end && loaded[next] as usize == i {
                    next += 1;
                    external[i]
                } else {
                    [0.0; 2]
                };
                let mut f = ext;
                let mut scale = 0.0;
                for &s in gather.of(i) {
                    let g = slots[s as usize];
                    f[0] += g[0];
                    f[1] += g[1];
                    if STATS {
                        scale += g[0] * g[0] + g[1] * g[1];
                    }
                }
                let im = inv_mass[i];
                let fx = fixed[i];
                let mut vi = vc[k];
                for d in 0..2 {
                    if fx & (1 << d) != 0 {
                        vi[d] = fv[i][d];
                    } else {
                        vi[d] += dt * (f[d] * im - xi * vi[d]);
                        if STATS {
                            acc[1] += f[d] * f[d];
                        }
                    }
                }
                vc[k] = vi;
                xc[k][0] += dt * vi[0];
                xc[k][1] += dt * vi[1];
                if STATS {
                    acc[0] += 0.5 * mass[i] * (vi[0] * vi[0] + vi[1] * vi[1]);
                    acc[2] += ext[0] * ext[0] + ext[1] * ext[1] + scale;
                    if !(xc[k][0].is_finite() && xc[k][1].is_finite()) {
                        acc[3] = 1.0;
                    }
                }
            }
            *part = acc;
        };
        if self.serial {
            self.x
                .chunks_mut(NODE_CHUNK)
                .zip(self.v.chunks_mut(NODE_CHUNK))
                .zip(self.partials.iter_mut())
                .enumerate()
                .for_each(body);
        } else {
            self.x
                .par_chunks_mut(NODE_CHUNK)
                .zip(self.v.par_chunks_mut(NODE_CHUNK))
                .zip(self.partials.par_iter_mut())
                .enumerate()
                .for_each(body);
        }
        if STATS {
            let mut total = [0.0; 4];
            for p in &self.partials {
                for k in 0..4 {
                    total[k] += p[k];
                }
            }
            self.last = total;
        }
    }
}

fn triangle_pass<const VISCOUS: bool>(
    tri: &Triangles,
    law: &TriangleLaw,
    x: &[[f64; 2]],
    v: &[[f64; 2]],
    out: &mut [[f64; 2]],
    flags: &mut [u8],
    serial: bool,
) {
    let body = |(c, (out, flag)): (usize, (&mut [[f64; 2]], &mut u8))| {
        let mut bad = 0u8;
        for k in 0..out.len() / 3 {
            let t = c * TRI_CHUNK + k;
            let n = tri.nodes[t];
            let p = [x[n[0] as usize], x[n[1] as usize], x[n[2] as usize]];
            let vel = if VISCOUS {
                [v[n[0] as usize], v[n[1] as usize], v[n[2] as usize]]
            } else {
                [[0.0; 2]; 3]
            };
            let (f, j) = triangle::forces::<VISCOUS>(
                law,
                &tri.inv[t],
                tri.area[t],
                &tri.prestress[t],
                &p,
                &vel,
            );
            bad |= (j <= 0.0) as u8;
            out[3 * k] = f[0];
            out[3 * k + 1] = f[1];
            out[3 * k + 2] = f[2];
        }
        *flag = bad;
    };
    if serial {
        out.chunks_mut(3 * TRI_CHUNK)
            .zip(flags.iter_mut())
            .enumerate()
            .for_each(body);
    } else {
        out.par_chunks_mut(3 * TRI_CHUNK)
            .zip(flags.par_iter_mut())
            .enumerate()
            .for_each(body);
    }
}

type JointChunk<'a> = (
    usize,
    (
        (
            ((&'a mut [[f64; 2]], &'a mut [bool]), &'a mut [[f64; 3]]),
            &'a mut [[f64; 3]],
        ),
        &'a mut [[f64; 3]],
    ),
);

fn joint_pass(
    j: &mut JointElements,
    law: &JointLaw,
    x: &[[f64; 2]],
    out: &mut [[f64; 2]],
    serial: bool,
) {
    let (nodes, h0, op, pressure, offset) = (&j.nodes, &j.h0, &j.op, &j.pressure, &j.offset);
    let has_offset = j.has_offset;
    let body = |(c, ((((out, broken), damage), slip), slip_break)): JointChunk| {
        for k in 0..broken.len() {
            let i = c * JOINT_CHUNK + k;
            let n = nodes[i];
            let p = n.map(|q| x[q as usize]);
            let st = JointState {
                broken: &mut broken[k],
                damage: &mut damage[k],
                slip_pl: &mut slip[k],
                slip_break: &mut slip_break[k],
            };
            let f = joint_forces(
                law,
                h0[i],
                op[i],
                &pressure[i],
                has_offset.then(|| &offset[i]),
                &p,
                st,
            );
            out[4 * k..4 * k + 4].copy_from_slice(&f);
        }
    };
    if serial {
        out.chunks_mut(4 * JOINT_CHUNK)
            .zip(j.broken.chunks_mut(JOINT_CHUNK))
            .zip(j.damage.chunks_mut(JOINT_CHUNK))
            .zip(j.slip_pl.chunks_mut(JOINT_CHUNK))
            .zip(j.slip_break.chunks_mut(JOINT_CHUNK))
            .enumerate()
            .for_each(body);
    } else {
        out.par_chunks_mut(4 * JOINT_CHUNK)
            .zip(j.broken.par_chunks_mut(JOINT_CHUNK))
            .zip(j.damage.par_chunks_mut(JOINT_CHUNK))
            .zip(j.slip_pl.par_chunks_mut(JOINT_CHUNK))
            .zip(j.slip_break.par_chunks_mut(JOINT_CHUNK))
            .enumerate()
            .for_each(body);
    }
}
