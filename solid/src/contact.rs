//! Contact mode "full" in the solid: which triangles take part, which pairs are excluded, the
//! contact contribution to the critical step, and the per-step force evaluation (the kernels
//! are in `fdem-contact`). Built only when a scene asks for it.
//!
//! Taking part: triangles with a free edge (a boundary or hole face) or an edge on a broken
//! joint. Excluded pairs: triangles that share a node (a continuum) and the two triangles of an
//! intact joint (bonded). Both are refreshed whenever the number of broken joints changes,
//! which also forces a re-detection, so the faces of a joint that has just broken are candidates
//! from the next step on.

use crate::joint_element::JointElements;
use fdem_contact::{
    contact_forces, ContactLaw, ContactStats, Detector, DetectorState, FrictionState,
};
use fdem_scene::Discretisation;

/// State of full contact for one solver (internal node and triangle numbering).
#[derive(Debug, Clone)]
pub struct FullContact {
    pub law: ContactLaw,
    pub detector: Detector,
    pub friction: FrictionState,
    /// Contact force per node of the current step, N per unit thickness.
    pub force: Vec<[f64; 2]>,
    /// Nodes of triangles that can take part (their external load is refreshed every step).
    pub nodes: Vec<u32>,
    /// Triangles taking part, sorted.
    active: Vec<u32>,
    /// Triangle pairs of intact joints, sorted (excluded from contact).
    bonded: Vec<[u32; 2]>,
    free_edge: Vec<bool>,
    /// Triangles of each joint (internal ids, in the solver's joint order).
    joint_tris: Vec<[u32; 2]>,
    n_broken: usize,
    pub last: ContactStats,
}

/// The evolving state of full contact, for solver checkpoints: the detector (candidate pairs,
/// positions at the last detection, detection count), the friction mobilisation of every
/// candidate pair, and the taking-part lists as of the last refresh (they lag the joints'
/// broken flags by up to one step, and the refresh also forces a re-detection, so they are
/// saved as they are rather than recomputed).
#[derive(Debug, Clone, serde::Serialize, serde::Deserialize)]
pub struct ContactSnapshot {
    detector: DetectorState,
    friction: FrictionState,
    nodes: Vec<u32>,
    active: Vec<u32>,
    bonded: Vec<[u32; 2]>,
    n_broken: usize,
    last: ContactStats,
}

impl FullContact {
    /// A copy of the evolving state.
    pub fn snapshot(&self) -> ContactSnapshot {
        ContactSnapshot {
            detector: self.detector.state(),
            friction: self.friction.clone(),
            nodes: self.nodes.clone(),
            active: self.active.clone(),
            bonded: self.bonded.clone(),
            n_broken: self.n_broken,
            last: self.last,
        }
    }

    /// Restores a state saved by [`Self::snapshot`] of the same solver's contact.
    pub fn restore(&mut self, s: &ContactSnapshot) {
        self.detector.set_state(&s.detector);
        self.friction.clone_from(&s.friction);
        self.nodes.clone_from(&s.nodes);
        self.active.clone_from(&s.active);
        self.bonded.clone_from(&s.bonded);
        self.n_broken = s.n_broken;
        self.last = s.last;
    }

    /// `disc`: the solver's (renumbered) discretisation; `joint_order[k]` = its joint id of the
    /// solver's joint k; `penalty` p_n (Pa), `friction` tan φ, `shear` k_t (N/m), `buffer` (m,
    /// 0 = 0.2 × the smallest edge).
    pub fn new(
        disc: &Discretisation,
        joint_order: &[u32],
        law: ContactLaw,
        buffer: f64,
    ) -> FullContact {
        let mut free_edge = vec![false; disc.triangles.len()];
        for faces in disc.faces.values() {
            for f in faces {
                free_edge[f.triangle as usize] = true;
            }
        }
        let joint_tris: Vec<[u32; 2]> = joint_order
            .iter()
            .map(|&j| disc.joints.triangles[j as usize])
            .collect();
        let buffer = if buffer > 0.0 {
            buffer
        } else {
            0.2 * smallest_edge(disc)
        };
        FullContact {
            law,
            detector: Detector::new(buffer),
            friction: FrictionState::default(),
            force: vec![[0.0; 2]; disc.nodes.len()],
            nodes: vec![],
            active: vec![],
            bonded: vec![],
            free_edge,
            joint_tris,
            n_broken: usize::MAX,
            last: ContactStats::default(),
        }
    }

    /// Recomputes the taking-part triangles, their nodes and the bonded pairs from the joints'
    /// broken flags. Returns true when something changed.
    pub fn refresh(&mut self, joints: &JointElements, triangles: &[[u32; 3]]) -> bool {
        let n_broken = joints.broken.iter().filter(|&&b| b).count();
        if n_broken == self.n_broken {
            return false;
        }
        self.n_broken = n_broken;
        let mut part = self.free_edge.clone();
        self.bonded.clear();
        for (k, t) in self.joint_tris.iter().enumerate() {
            if joints.broken[k] {
                part[t[0] as usize] = true;
                part[t[1] as usize] = true;
            } else {
                self.bonded.push([t[0].min(t[1]), t[0].max(t[1])]);
            }
        }
        self.bonded.sort_unstable();
        self.active = (0..part.len() as u32)
            .filter(|&t| part[t as usize])
            .collect();
        self.nodes = self
            .active
            .iter()
            .flat_map(|&t| triangles[t as usize])
            .collect();
        self.nodes.sort_unstable();
        self.nodes.dedup();
        true
    }

    /// Contact forces of the current positions into `self.force` (zeroed first, only on the
    /// taking-part nodes). `v`: half-step velocities for the friction slip over `dt`.
    pub fn evaluate(
        &mut self,
        x: &[[f64; 2]],
        v: &[[f64; 2]],
        dt: f64,
        triangles: &[[u32; 3]],
        joints: &JointElements,
    ) {
        let changed = self.refresh(joints, triangles);
        if changed {
            self.detector.detections = 0; // force a re-detection with the new lists
        }
        let bonded = &self.bonded;
        let exclude = |a: u32, b: u32| {
            let (ta, tb) = (triangles[a as usize], triangles[b as usize]);
            ta.iter().any(|n| tb.contains(n)) || bonded.binary_search(&[a.min(b), a.max(b)]).is_ok()
        };
        if self.detector.update(x, triangles, &self.active, exclude) {
            self.friction.realign(&self.detector.pairs);
        }
        for &n in &self.nodes {
            self.force[n as usize] = [0.0; 2];
        }
        self.last = contact_forces(
            x,
            v,
            dt,
            triangles,
            &self.detector,
            &mut self.friction,
            &self.law,
            &mut self.force,
        );
    }

    /// ω² bound of the contact springs: max over nodes of 2 k_i / m_i, with k_i = p Σ 3L²/(2A)
    /// over the free edges at node i (the stiffness of a flat overlap, docs/contact.md). The
    /// critical step with contact is 2/√(ω²_elements + ω²_contact) (λ_max(K₁+K₂) ≤ λ₁ + λ₂).
    pub fn omega2(&self, disc: &Discretisation, mass: &[f64]) -> f64 {
        let mut k = vec![0.0; mass.len()];
        for tri in &disc.triangles {
            let p = tri.map(|n| disc.nodes[n as usize]);
            let area = fdem_scene::geometry::signed_area(&p);
            if area <= 0.0 {
                continue;
            }
            // Every edge counts: joints may break anywhere in a joint zone.
            for e in 0..3 {
                let (a, b) = (p[e], p[(e + 1) % 3]);
                let l2 = (a[0] - b[0]).powi(2) + (a[1] - b[1]).powi(2);
                let ke = self.law.penalty * 3.0 * l2 / (2.0 * area);
                k[tri[e] as usize] += ke;
                k[tri[(e + 1) % 3] as usize] += ke;
            }
        }
        k.iter()
            .zip(mass)
            .map(|(k, m)| 2.0 * k / m)
            .fold(0.0, f64::max)
    }
}

/// The smallest edge of any triangle, m.
pub(crate) fn smallest_edge(disc: &Discretisation) -> f64 {
    let mut h = f64::INFINITY;
    for t in &disc.triangles {
        let p = t.map(|n| disc.nodes[n as usize]);
        for e in 0..3 {
            let (a, b) = (p[e], p[(e + 1) % 3]);
            h = h.min((a[0] - b[0]).hypot(a[1] - b[1]));
        }
    }
    h
}

#[cfg(test)]
mod tests {
    use crate::SolidSolver;
    use fdem_scene::Model;

    /// The sliding block of `scenes/contact_slide.toml`, undamped (it vibrates, so pairs touch
    /// and separate and friction reverses) and with a tiny detection buffer (so pairs are
    /// re-detected every few steps).
    fn chattering_slide() -> Model {
        let path =
            std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../scenes/contact_slide.toml");
        let mut scene = Model::load(path).unwrap().scene;
        scene.scene.solid.as_mut().unwrap().damping = 0.0;
        scene.scene.contact.buffer = 1e-8;
        Model::build(scene).unwrap()
    }

    #[test]
    fn the_critical_step_with_contact_keeps_the_viscous_factor() {
        let path =
            std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../scenes/contact_impact.toml");
        let mut scene = Model::load(path).unwrap().scene;
        let zeta = 0.5;
        scene.scene.solid.as_mut().unwrap().viscous = zeta;
        let s = SolidSolver::new(&Model::build(scene).unwrap()).unwrap();
        let c = s.critical_step();
        let bound = 2.0 / c.omega_max * ((1.0f64 + zeta * zeta).sqrt() - zeta);
        assert!(c.dt <= bound * (1.0 + 1e-12), "{} > {bound}", c.dt);
    }

    fn bits(s: &SolidSolver) -> Vec<u64> {
        s.x.iter()
            .chain(&s.v)
            .flat_map(|p| [p[0].to_bits(), p[1].to_bits()])
            .collect()
    }

    #[test]
    fn restoring_a_snapshot_continues_bit_identically_with_full_contact() {
        let model = chattering_slide();
        let (n, m) = (3000, 3000);
        let mut s = SolidSolver::new(&model).unwrap();
        s.advance(n).unwrap();
        let snap = s.snapshot();
        let c = s.contact.as_ref().unwrap();
        let detections_at_snapshot = c.detector.detections;
        assert!(
            c.friction.slip.iter().any(|m| m[0] != 0.0),
            "the friction state must matter"
        );
        s.advance(m).unwrap();
        let a = bits(&s);
        let c = s.contact.as_ref().unwrap();
        assert!(
            c.detector.detections > detections_at_snapshot + 10,
            "pairs must be re-detected after the snapshot: {} → {}",
            detections_at_snapshot,
            c.detector.detections
        );
        let (pairs_a, slip_a) = (c.detector.pairs.clone(), c.friction.slip.clone());

        // The same solver, restored.
        s.restore(&snap);
        s.advance(m).unwrap();
        assert!(bits(&s) == a, "restore into the same solver");
        let c = s.contact.as_ref().unwrap();
        assert_eq!((&c.detector.pairs, &c.friction.slip), (&pairs_a, &slip_a));

        // A fresh solver of the same model, restored (its detector and friction start empty).
        let mut fresh = SolidSolver::new(&model).unwrap();
        fresh.restore(&snap);
        fresh.advance(m).unwrap();
        assert!(bits(&fresh) == a, "restore into a fresh solver");
        assert_eq!(fresh.steps(), n + m);
    }
}
