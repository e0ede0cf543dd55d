//! Outputs of the solver: apertures (coupling interface), stresses, positions and other
//! per-node fields in the model's ids, energies, reactions, checkpoints.

use super::*;

impl SolidSolver {
    /// Apertures, lengths and broken flags of every hydraulic edge, written into `out`: an
    /// empty `Apertures` or one last written by a solver of the same model (only the joints
    /// open then or now are rewritten; this runs every sync window).
    pub fn apertures_into(&self, out: &mut Apertures) {
        let nj = self.joints.len();
        let ne = nj + self.well_aperture.len();
        // An intact joint passes no flow: zero apertures, its initial length.
        let intact = |out: &mut Apertures, j: usize, k: usize| {
            out.start[j] = 0.0;
            out.end[j] = 0.0;
            out.length[j] = self.joints.h0[k];
            out.broken[j] = false;
        };
        if out.start.len() != ne || out.open.iter().any(|&j| j as usize >= nj) {
            *out = Apertures {
                start: vec![0.0; ne],
                end: vec![0.0; ne],
                length: vec![0.0; ne],
                broken: vec![false; ne],
                open: vec![],
            };
            for k in 0..nj {
                intact(out, self.joint_order[k] as usize, k);
            }
        }
        for i in 0..out.open.len() {
            let j = out.open[i] as usize;
            intact(out, j, self.joint_index[j] as usize);
        }
        out.open.clear();
        for k in 0..nj {
            if !self
                .joint_law
                .open_to_flow(self.joints.broken[k], &self.joints.damage[k])
            {
                continue;
            }
            let j = self.joint_order[k] as usize;
            out.open.push(j as u32);
            out.broken[j] = true;
            let p = self.joints.nodes[k].map(|q| self.x[q as usize]);
            let (_, _, h) = frame(&p);
            let (o, s) = end_separation(&p);
            let off = self.joints.offset[k][0];
            out.start[j] = (o[0] + off).max(0.0);
            out.end[j] = (o[1] + off).max(0.0);
            // Skipped without dilation: the default then adds not even a +0.0, which could
            // turn a −0.0 aperture (f64::max leaves the sign of zero open) into +0.0 in the log.
            if self.joint_law.tan_psi > 0.0 {
                out.start[j] += self.joint_law.hydraulic_dilation(s[0]);
                out.end[j] += self.joint_law.hydraulic_dilation(s[1]);
            }
            out.length[j] = h;
        }
        for (w, (&a, &l)) in self.well_aperture.iter().zip(&self.well_length).enumerate() {
            out.start[nj + w] = a;
            out.end[nj + w] = a;
            out.length[nj + w] = l;
            out.broken[nj + w] = true;
        }
    }

    /// Apertures of every hydraulic edge (allocating; see [`Self::apertures_into`]).
    pub fn apertures(&self) -> Apertures {
        let mut a = Apertures::default();
        self.apertures_into(&mut a);
        a
    }

    /// Cauchy stress [σxx, σyy, σxy] of every triangle of the model (its ids), Pa (tension
    /// positive).
    pub fn element_stress(&self) -> Vec<[f64; 3]> {
        let s = self.element_stress_internal();
        self.perm.tri_index.iter().map(|&i| s[i as usize]).collect()
    }

    /// Cauchy stress of every triangle in internal order.
    pub(crate) fn element_stress_internal(&self) -> Vec<[f64; 3]> {
        let t = &self.triangles;
        (0..t.len())
            .into_par_iter()
            .map(|i| {
                let p = t.nodes[i].map(|k| self.x[k as usize]);
                let f = triangle::deformation_gradient(&t.inv[i], &p);
                triangle::cauchy(&f, &triangle::pk2(&self.triangle_law, &f, &t.prestress[i]))
            })
            .collect()
    }

    /// Reference centroid of every triangle of the model, m.
    pub fn centroids(&self) -> Vec<[f64; 2]> {
        self.perm
            .tri_index
            .iter()
            .map(|&i| {
                let p = self.triangles.nodes[i as usize].map(|k| self.x_ref[k as usize]);
                [
                    (p[0][0] + p[1][0] + p[2][0]) / 3.0,
                    (p[0][1] + p[1][1] + p[2][1]) / 3.0,
                ]
            })
            .collect()
    }

    fn by_model_node<T: Copy>(&self, a: &[T]) -> Vec<T> {
        self.perm
            .node_index
            .iter()
            .map(|&i| a[i as usize])
            .collect()
    }

    /// Current position of every FDEM node of the model, m.
    pub fn positions(&self) -> Vec<[f64; 2]> {
        self.by_model_node(&self.x)
    }

    /// Velocity of every FDEM node of the model, m/s.
    pub fn velocities(&self) -> Vec<[f64; 2]> {
        self.by_model_node(&self.v)
    }

    /// Reference position of every FDEM node (initial, or after in-situ relaxation), m.
    pub fn reference_positions(&self) -> Vec<[f64; 2]> {
        self.by_model_node(&self.x_ref)
    }

    /// Lumped mass of every FDEM node, kg per unit thickness.
    pub fn masses(&self) -> Vec<f64> {
        self.by_model_node(&self.mass)
    }

    /// Sets the positions of all FDEM nodes (model order), m.
    pub fn set_positions(&mut self, x: &[[f64; 2]]) -> Result<()> {
        self.check_len("positions", x.len())?;
        for (d, &i) in self.perm.node_index.iter().enumerate() {
            self.x[i as usize] = x[d];
        }
        Ok(())
    }

    /// Sets the velocities of all FDEM nodes (model order), m/s.
    pub fn set_velocities(&mut self, v: &[[f64; 2]]) -> Result<()> {
        self.check_len("velocities", v.len())?;
        for (d, &i) in self.perm.node_index.iter().enumerate() {
            self.v[i as usize] = v[d];
        }
        Ok(())
    }

    fn check_len(&self, what: &str, n: usize) -> Result<()> {
        if n == self.n_nodes() {
            Ok(())
        } else {
            Err(Error::Other(format!(
                "{what}: {n} values for {} FDEM nodes",
                self.n_nodes()
            )))
        }
    }

    /// Displacement of every FDEM node of the model from its reference position, m.
    pub fn displacement(&self) -> Vec<[f64; 2]> {
        self.by_model_node(&self.displacement_internal())
    }

    pub(crate) fn displacement_internal(&self) -> Vec<[f64; 2]> {
        self.x
            .iter()
            .zip(&self.x_ref)
            .map(|(x, r)| [x[0] - r[0], x[1] - r[1]])
            .collect()
    }

    /// The model's id of every internal node / triangle (for output).
    pub(crate) fn permutation(&self) -> &crate::ordering::Permutation {
        &self.perm
    }

    /// Elastic strain energy of the triangles (without the prestress part), J per unit thickness.
    pub fn strain_energy(&self) -> f64 {
        let t = &self.triangles;
        let parts: Vec<f64> = t
            .nodes
            .par_chunks(TRI_CHUNK)
            .enumerate()
            .map(|(c, ch)| {
                let mut s = 0.0;
                for (k, n) in ch.iter().enumerate() {
                    let i = c * TRI_CHUNK + k;
                    let p = n.map(|q| self.x[q as usize]);
                    s += t.area[i]
                        * triangle::energy_density(
                            &self.triangle_law,
                            &triangle::deformation_gradient(&t.inv[i], &p),
                        );
                }
                s
            })
            .collect();
        parts.iter().sum()
    }

    /// Total force of the slots acting on `nodes` (the model's FDEM node ids; internal forces:
    /// triangles + joints, from the last step), N. With
    /// the nodes fixed this is minus the reaction the supports provide.
    pub fn internal_force_on(&self, nodes: &[u32]) -> [f64; 2] {
        let mut f = [0.0; 2];
        for &n in nodes {
            for &s in self.gather.of(self.perm.node_index[n as usize] as usize) {
                f[0] += self.slot_force[s as usize][0];
                f[1] += self.slot_force[s as usize][1];
            }
        }
        f
    }

    /// Number of broken joints.
    pub fn n_broken(&self) -> usize {
        self.joints.broken.iter().filter(|&&b| b).count()
    }

    /// Saves the evolving state (with contact mode "full", also the contact detector and
    /// friction state, so that a restore continues bit-identically).
    pub fn snapshot(&self) -> Snapshot {
        Snapshot {
            x: self.x.clone(),
            v: self.v.clone(),
            broken: self.joints.broken.clone(),
            damage: self.joints.damage.clone(),
            slip_pl: self.joints.slip_pl.clone(),
            // Read only by the mechanical dilation: other scenes save none (≈ 6 % of a
            // checkpoint of the §6.1 mesh).
            slip_break: if self.joint_law.dilation_mechanical {
                self.joints.slip_break.clone()
            } else {
                Vec::new()
            },
            contact: self.contact.as_ref().map(|c| Box::new(c.snapshot())),
            time: self.time,
            steps: self.steps,
            last: self.last,
            monitor: self.monitor.clone(),
        }
    }

    /// Whether `s` has this solver's sizes (a snapshot read from a file may come from another
    /// scene; [`Self::restore`] needs matching sizes).
    pub fn check_snapshot(&self, s: &Snapshot) -> Result<()> {
        let ours = [
            self.x.len(),
            self.v.len(),
            self.joints.broken.len(),
            self.joints.damage.len(),
            self.joints.slip_pl.len(),
        ];
        let theirs = [
            s.x.len(),
            s.v.len(),
            s.broken.len(),
            s.damage.len(),
            s.slip_pl.len(),
        ];
        if ours != theirs {
            return Err(Error::Other(format!(
                "solid state of another model: (positions, velocities, broken, damage, slip) sizes {theirs:?}, this model's {ours:?}"
            )));
        }
        if !s.slip_break.is_empty() && s.slip_break.len() != s.slip_pl.len() {
            return Err(Error::Other(format!(
                "solid state with {} slips at break for {} joints",
                s.slip_break.len(),
                s.slip_pl.len()
            )));
        }
        if self.contact.is_some() != s.contact.is_some() {
            return Err(Error::Other(
                "solid state of another contact mode (\"full\" in only one of the model and the state)".into(),
            ));
        }
        Ok(())
    }

    /// Restores a state saved by [`Self::snapshot`] of this solver.
    pub fn restore(&mut self, s: &Snapshot) {
        self.x.copy_from_slice(&s.x);
        self.v.copy_from_slice(&s.v);
        self.joints.broken.copy_from_slice(&s.broken);
        self.joints.damage.copy_from_slice(&s.damage);
        self.joints.slip_pl.copy_from_slice(&s.slip_pl);
        // Empty: a snapshot of a scene without mechanical dilation (or from before
        // `slip_break` existed), which never reads it, so the preset value stands.
        if !s.slip_break.is_empty() {
            self.joints.slip_break.copy_from_slice(&s.slip_break);
        }
        if let (Some(c), Some(cs)) = (self.contact.as_mut(), s.contact.as_ref()) {
            c.restore(cs);
            // Contact loads live in `ext` at the taking-part nodes and are rewritten every step
            // only there; the restored list may be shorter, so start again from the dead loads
            // (the follower loads are rewritten every step too).
            self.ext.copy_from_slice(&self.boundary.dead);
        }
        self.time = s.time;
        self.steps = s.steps;
        self.last = s.last;
        self.monitor = s.monitor.clone();
    }

    /// Restores `s` but keeps broken the joints that are broken now (with their current
    /// damage): damage is irreversible across the re-runs of an implicit coupling window, so
    /// the broken set only grows from one iteration to the next and the window's fixed point
    /// is not cut by a joint that breaks under one pressure guess and not under the next. A
    /// joint kept this way is broken from the window start in the re-run (at most the window's
    /// k steps earlier than it broke). With `[joints] flow = "softening"` the same holds for
    /// the joints open to flow: one that passed its peak now (and was not past it at `s`)
    /// keeps its damage, so the set the fluid flows through only grows too (without it a
    /// joint that softens under a high guess and not under the next one made the KGD scene's
    /// implicit windows cycle, docs/coupling.md).
    pub fn restore_keeping_breaks(&mut self, s: &Snapshot) {
        let law = &self.joint_law;
        let now: Vec<(usize, bool, [f64; 3])> = (0..self.joints.broken.len())
            .filter(|&k| {
                let (b, d) = (self.joints.broken[k], &self.joints.damage[k]);
                (b && !s.broken[k])
                    || (law.open_to_flow(b, d) && !law.open_to_flow(s.broken[k], &s.damage[k]))
            })
            .map(|k| (k, self.joints.broken[k], self.joints.damage[k]))
            .collect();
        self.restore(s);
        for (k, broken, d) in now {
            self.joints.broken[k] |= broken;
            self.joints.damage[k] = d;
        }
    }

    /// The discretisation's joint id of each internal joint (the order of [`Self::joints`]).
    pub fn joint_order(&self) -> &[u32] {
        &self.joint_order
    }

    /// Fixed components of each FDEM node of the model ([`FIX_X`], [`FIX_Y`] bits).
    pub fn fixed(&self) -> Vec<u8> {
        self.by_model_node(&self.boundary.fixed)
    }
}
