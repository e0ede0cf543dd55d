//! The FDEM solid solver: explicit central differences with mass-proportional damping
//! (paper eqs. 1–2): v ← v + Δt (f/m − ξ v), x ← x + Δt v, with f = internal (triangles,
//! joints) + external (boundary, fluid) nodal forces.
//!
//! One step is three passes, each parallel over fixed-size chunks (rayon): (1) every triangle
//! and every joint writes its nodal forces into its own slots; (2) every node gathers its slots
//! in a fixed order, adds its external load and is integrated. No floating-point value is ever
//! accumulated by two threads, and every reduction (kinetic energy, residual) sums fixed chunks
//! in a fixed order, so results are bit-identical for any thread count. A step allocates nothing.
//!
//! Files: this one holds the state and the inputs (pressures, loading, time step); `build.rs`
//! the construction from a scene, `step.rs` the time stepping and its kernels, `fields.rs`
//! the outputs (apertures, stresses, positions, energies, checkpoints).

mod build;
mod fields;
mod step;
#[cfg(test)]
mod tests;

use crate::boundary::Boundary;
pub use crate::boundary::FIX_XY;
pub use crate::boundary::{FIX_X, FIX_Y};
use crate::gather::Gather;
use crate::joint::{end_separation, frame, JointLaw};
use crate::joint_element::{insitu_offset, joint_forces, JointElements, JointState};
use crate::material::Elastic;
use crate::timestep::{critical_step, CriticalStep};
use crate::triangle::{self, TriangleLaw, Triangles};
use fdem_scene::network::EdgeKind;
use fdem_scene::scene::{ContactMode, InSituInit, TimeStep};
use fdem_scene::{Error, Model, Result};
use rayon::prelude::*;

const TRI_CHUNK: usize = 1024;
const JOINT_CHUNK: usize = 1024;
const NODE_CHUNK: usize = 2048;
/// Below this many elements (triangles + joints) a step runs on the calling thread: the work is
/// too small to pay for a parallel split. The arithmetic is the same either way.
const SERIAL_BELOW: usize = 4096;

/// Apertures and lengths of every hydraulic edge: the solid → fluid half of the coupling
/// interface (DESIGN §7). Index = network edge id.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Apertures {
    /// Mechanical aperture max(opening, 0) at the edge's first / second node, m (0 for unbroken
    /// joints; the well's aperture for well edges).
    pub start: Vec<f64>,
    pub end: Vec<f64>,
    /// Length, m: the current joint midline length of broken joints, the initial length of
    /// intact joints and of well edges.
    pub length: Vec<f64>,
    /// Broken (flowing) edge: broken joints and all well edges.
    pub broken: Vec<bool>,
    /// Joint edges the last [`SolidSolver::apertures_into`] wrote as open: the next call
    /// rewrites only those and the joints open then (most joints of a large mesh stay intact).
    open: Vec<u32>,
}

/// A copy of the evolving state, for checkpoints of implicit coupling and FMU states
/// (serialisable with serde; use an exact float format such as serde_json with
/// `float_roundtrip`).
#[derive(Debug, Clone, serde::Serialize, serde::Deserialize)]
pub struct Snapshot {
    x: Vec<[f64; 2]>,
    v: Vec<[f64; 2]>,
    broken: Vec<bool>,
    damage: Vec<[f64; 3]>,
    slip_pl: Vec<[f64; 3]>,
    /// Only with mechanical dilation, its one reader; empty otherwise (and in snapshots written
    /// before it existed), restored as the preset value.
    #[serde(default)]
    slip_break: Vec<[f64; 3]>,
    /// Contact mode "full": detector, friction state and taking-part lists (`None` in the
    /// other modes).
    #[serde(default)]
    contact: Option<Box<crate::contact::ContactSnapshot>>,
    time: f64,
    steps: u64,
    /// Sums of the last step (kinetic energy, residual) and the divergence monitor: a run
    /// restarted from the snapshot reports and checks exactly as the uninterrupted one.
    #[serde(default)]
    last: Partial,
    #[serde(default)]
    monitor: Monitor,
}

/// Per-chunk sums of the node pass: [kinetic energy, |residual|² on free dofs, force scale²
/// (|f_ext|² + Σ |element slot force|²), non-finite flag].
type Partial = [f64; 4];

/// One chunk of the node pass: (chunk index, ((positions, velocities), partial sums)).
type NodeChunk<'a> = (
    usize,
    ((&'a mut [[f64; 2]], &'a mut [[f64; 2]]), &'a mut Partial),
);

/// The solid solver of one scene.
pub struct SolidSolver {
    pub material: Elastic,
    pub triangle_law: TriangleLaw,
    pub joint_law: JointLaw,
    pub(crate) triangles: Triangles,
    /// Joint elements in internal order (see [`Self::joint_order`]).
    pub(crate) joints: JointElements,
    /// Current node positions, m (internal node order, see [`crate::ordering`]; the public
    /// accessors use the model's ids).
    pub(crate) x: Vec<[f64; 2]>,
    /// Node velocities (at the half step), m/s.
    pub(crate) v: Vec<[f64; 2]>,
    /// Reference positions of the displacement output (initial, or after in-situ relaxation), m.
    pub(crate) x_ref: Vec<[f64; 2]>,
    /// Lumped masses, kg per unit thickness.
    pub(crate) mass: Vec<f64>,
    pub(crate) boundary: Boundary,
    /// Velocity of the fixed components, m/s (0 unless prescribed with [`Self::prescribe_velocity`]).
    pub(crate) fixed_velocity: Vec<[f64; 2]>,
    /// External load per node: dead loads plus the follower loads of the current step, N.
    ext: Vec<[f64; 2]>,
    /// The nodes that can carry an external load (dead or follower), ascending, and where each
    /// node chunk's entries start in it: the node pass reads `ext` only there.
    loaded: Vec<u32>,
    loaded_start: Vec<u32>,
    /// 1/m per node.
    inv_mass: Vec<f64>,
    slot_force: Vec<[f64; 2]>,
    gather: Gather,
    tri_flags: Vec<u8>,
    partials: Vec<Partial>,
    /// Fluid pressure at each network node, Pa.
    pressure: Vec<f64>,
    /// Network node of each joint end (v0, v1).
    joint_net: Vec<[u32; 2]>,
    /// The joint ends (2 k + end) at each network node (the inverse of `joint_net`).
    net_joint_ends: Gather,
    /// Largest 1/m of the FDEM nodes at each network node (0 where none), for the coupled
    /// critical step.
    net_inv_mass: Vec<f64>,
    /// Network node of each FDEM node (u32::MAX: none).
    node_net: Vec<u32>,
    /// Element viscous damping ratio ζ at ω_max.
    zeta: f64,
    /// Internal joint k → discretisation joint id, and the inverse.
    joint_order: Vec<u32>,
    /// Internal node and triangle numbering ↔ the model's (see [`crate::ordering`]).
    perm: crate::ordering::Permutation,
    joint_index: Vec<u32>,
    /// Aperture of each well edge (network edges after the joints), m.
    well_aperture: Vec<f64>,
    well_length: Vec<f64>,
    /// Mass-proportional damping ξ, 1/s.
    pub damping: f64,
    dt: f64,
    critical: CriticalStep,
    time: f64,
    steps: u64,
    last: Partial,
    monitor: Monitor,
    pool: Option<rayon::ThreadPool>,
    serial: bool,
    /// Non-fatal notes about the scene (printed by the executable).
    pub warnings: Vec<String>,
    /// Contact mode "full" (None in every other mode: those scenes pay nothing for it).
    pub(crate) contact: Option<Box<crate::contact::FullContact>>,
}

/// Divergence detection: kinetic energy growing by more than 10× per check window, five windows
/// in a row, is an instability (a physical transient grows polynomially, not exponentially).
#[derive(Debug, Clone, Default, serde::Serialize, serde::Deserialize)]
struct Monitor {
    last_ke: f64,
    growth_windows: u32,
}

const MONITOR_EVERY: u64 = 200;

impl SolidSolver {
    /// Runs the steps inside a local pool of `threads` threads (0 = the global rayon pool).
    pub fn set_threads(&mut self, threads: usize) -> Result<()> {
        self.pool = if threads == 0 {
            None
        } else {
            Some(
                rayon::ThreadPoolBuilder::new()
                    .num_threads(threads)
                    .build()
                    .map_err(|e| {
                        Error::Other(format!("cannot start {threads} solver threads: {e}"))
                    })?,
            )
        };
        Ok(())
    }

    /// Time step Δt, s.
    pub fn dt(&self) -> f64 {
        self.dt
    }
    /// The critical-step estimate.
    pub fn critical_step(&self) -> CriticalStep {
        self.critical
    }
    /// The critical step when extra normal springs act between the fracture faces at the
    /// hydraulic nodes: `k[i]` (N/m per unit thickness, ≥ 0) at network node i, e.g. the fluid
    /// stiffness k_f ≈ K_w l/δ of a saturated node (DESIGN §7). Bound (Weyl + Gershgorin): a
    /// spring between two faces adds at most 2 k_i / m to the row of each FDEM node at node i, so
    /// ω² ≤ ω²_solid + maxᵢ 2 k_i / m. Returns Δt_crit, s (the viscous factor included).
    pub fn critical_step_with(&self, k: &[f64]) -> Result<f64> {
        if k.len() != self.pressure.len() {
            return Err(Error::Other(format!(
                "stiffness array has {} values but the network has {} nodes",
                k.len(),
                self.pressure.len()
            )));
        }
        if let Some(i) = k.iter().position(|v| !(v.is_finite() && *v >= 0.0)) {
            return Err(Error::Other(format!(
                "stiffness at network node {i} must be finite and ≥ 0, got {}",
                k[i]
            )));
        }
        // Per network node rather than per FDEM node: (2k)·x rounds monotonically in x, so
        // the maximum is the same, bit for bit, at a fraction of the cost (every sync window).
        let mut extra = 0.0f64;
        for (&ki, &im) in k.iter().zip(&self.net_inv_mass) {
            extra = extra.max(2.0 * ki * im);
        }
        let omega = (self.critical.omega_max.powi(2) + extra).sqrt();
        Ok(2.0 / omega * ((1.0 + self.zeta * self.zeta).sqrt() - self.zeta))
    }

    /// The critical step with the pressurised fluid's stiffening of the fracture faces bounded
    /// FDEM node by FDEM node (DESIGN §7). A saturated network node i raises its pressure by
    /// K_w ΔV_i / V_i when the faces move, V_i = Σ ¼ (w_start + w_end) l over its wet edges; the
    /// face loads of eqs. 16–18 put p_i l/3 on the nodes of an edge at i, p_i l/6 on those at
    /// its other end and the shear p_i δ/4 on all four. Gershgorin's row sum of that stiffness
    /// (|∂V_i/∂x| sums to G_i, the length of i's wet joint edges) at FDEM node j is
    /// Σ_e [l_e (c_near/3 + c_far/6) + (c_0 + c_1) δ_e/4] over j's wet edges, with
    /// `c[i]` = K_w G_i / V_i (Pa/m) at each network node; divided by m_j it bounds the fluid's
    /// part of ω² (Weyl adds it to the solid's). `wet` lists the saturated joint edges as
    /// (network edge, current length l m, mean opening δ m). Where one FDEM node carries both
    /// edges of a vertex this is the vertex bound of [`Self::critical_step_with`] (2 k_i / m);
    /// on a straight fracture, where each face node carries one edge, half of it.
    /// Returns Δt_crit, s (the viscous factor included).
    pub fn critical_step_faces(&self, c: &[f64], wet: &[(u32, f64, f64)]) -> Result<f64> {
        if c.len() != self.pressure.len() {
            return Err(Error::Other(format!(
                "face stiffness array has {} values but the network has {} nodes",
                c.len(),
                self.pressure.len()
            )));
        }
        let mut rows: Vec<(u32, f64)> = Vec::with_capacity(4 * wet.len());
        for &(j, l, delta) in wet {
            let Some(&k) = self.joint_index.get(j as usize) else {
                return Err(Error::Other(format!(
                    "face stiffness: edge {j} is not a joint edge ({} joints)",
                    self.joint_index.len()
                )));
            };
            let [v0, v1] = self.joint_net[k as usize];
            if v0 == u32::MAX || v1 == u32::MAX {
                continue;
            }
            let (c0, c1) = (c[v0 as usize], c[v1 as usize]);
            let ok = |v: f64| v.is_finite() && v >= 0.0;
            if !(ok(c0) && ok(c1) && ok(l) && ok(delta)) {
                return Err(Error::Other(format!(
                    "face stiffness of edge {j}: the stiffness at its ends, its length and its opening must be finite and ≥ 0, got {c0}, {c1}, {l} m, {delta} m"
                )));
            }
            let shear = 0.25 * (c0 + c1) * delta;
            let end0 = l * (c0 / 3.0 + c1 / 6.0) + shear;
            let end1 = l * (c0 / 6.0 + c1 / 3.0) + shear;
            let [a0, a1, b0, b1] = self.joints.nodes[k as usize];
            rows.extend([(a0, end0), (b0, end0), (a1, end1), (b1, end1)]);
        }
        // Stable sort: each node's entries are summed in the order given (deterministic).
        rows.sort_by_key(|r| r.0);
        let mut extra = 0.0f64;
        for run in rows.chunk_by(|a, b| a.0 == b.0) {
            let sum: f64 = run.iter().map(|r| r.1).sum();
            extra = extra.max(sum * self.inv_mass[run[0].0 as usize]);
        }
        let omega = (self.critical.omega_max.powi(2) + extra).sqrt();
        Ok(2.0 / omega * ((1.0 + self.zeta * self.zeta).sqrt() - self.zeta))
    }

    /// Selective mass scaling (`[solid] mass_scaling`): the FDEM nodes of every network node i
    /// with an extra face stiffness `k[i]` > 0 (N/m, e.g. the fluid's k_f) get the mass
    /// max(m, 2 kᵢ / ((1/f² − 1) ω²)), ω the solid's highest frequency, so that
    /// [`Self::critical_step_with`] stays at least `f` × the solid's own critical step (the
    /// masses are sized by the vertex bound; [`Self::critical_step_faces`] may come out a few
    /// per cent below that on a continuum mesh, where it is ≈ the vertex bound); every
    /// other node has its own mass again. Only the inertia (and the damping force ξ m v) of
    /// those nodes changes; the kinetic energy reported stays that of the true masses. `f` in
    /// (0, 1).
    pub fn scale_face_masses(&mut self, k: &[f64], f: f64) -> Result<()> {
        if k.len() != self.net_inv_mass.len() {
            return Err(Error::Other(format!(
                "stiffness array has {} values but the network has {} nodes",
                k.len(),
                self.net_inv_mass.len()
            )));
        }
        if !(f > 0.0 && f < 1.0) {
            return Err(Error::Other(format!(
                "solid.mass_scaling must lie in (0, 1), got {f}"
            )));
        }
        let room = (1.0 / (f * f) - 1.0) * self.critical.omega_max.powi(2);
        self.net_inv_mass.fill(0.0);
        for (i, &net) in self.node_net.iter().enumerate() {
            if net == u32::MAX {
                continue;
            }
            let ki = k[net as usize];
            let m = if ki > 0.0 && ki.is_finite() {
                self.mass[i].max(2.0 * ki / room)
            } else {
                self.mass[i]
            };
            self.inv_mass[i] = 1.0 / m;
            let im = &mut self.net_inv_mass[net as usize];
            *im = im.max(self.inv_mass[i]);
        }
        Ok(())
    }

    /// Changes the time step, s; it must not exceed the solid's critical step (for a coupled
    /// step including fluid stiffness use [`Self::critical_step_with`] or
    /// [`Self::critical_step_faces`]).
    pub fn set_dt(&mut self, dt: f64) -> Result<()> {
        if !(dt > 0.0 && dt <= self.critical.dt) {
            return Err(Error::Other(format!(
                "time step {dt:e} s must be positive and at most the critical step {:e} s",
                self.critical.dt
            )));
        }
        if self.damping * dt >= 1.0 {
            return Err(Error::Other(format!(
                "ξ·Δt = {} ≥ 1: lower solid.damping or the step",
                self.damping * dt
            )));
        }
        self.dt = dt;
        Ok(())
    }

    /// Simulated time, s.
    pub fn time(&self) -> f64 {
        self.time
    }
    /// Steps taken.
    pub fn steps(&self) -> u64 {
        self.steps
    }
    pub fn n_nodes(&self) -> usize {
        self.x.len()
    }
    pub fn n_triangles(&self) -> usize {
        self.triangles.len()
    }
    pub fn n_joints(&self) -> usize {
        self.joints.len()
    }

    /// Sets the fluid pressure at every hydraulic node (network order), Pa. It loads the faces of
    /// broken joints (paper eqs. 16–18) and pressurised hole walls from the next step on.
    pub fn set_pressure(&mut self, p: &[f64]) -> Result<()> {
        check_pressure(p, self.pressure.len())?;
        self.apply_pressure(p);
        Ok(())
    }

    /// [`Self::set_pressure`] of a checked array.
    fn apply_pressure(&mut self, p: &[f64]) {
        // Only the joint ends at network nodes whose pressure changed are rewritten (this runs
        // every sync window and most joints of a large mesh stay dry): the same arrays, bit
        // for bit, as rewriting every joint.
        for (i, &pi) in p.iter().enumerate() {
            if pi.to_bits() == self.pressure[i].to_bits() {
                continue;
            }
            self.pressure[i] = pi;
            for &end in self.net_joint_ends.of(i) {
                self.joints.pressure[(end / 2) as usize][(end % 2) as usize] = pi;
            }
        }
    }

    /// Pressure at every network node, Pa.
    pub fn pressure(&self) -> &[f64] {
        &self.pressure
    }

    /// Sets a uniform pressure on every preset-fracture joint end (solid-only runs), Pa.
    pub fn set_fracture_pressure(&mut self, model: &Model, p: f64) -> Result<()> {
        let mut q = self.pressure.clone();
        for (j, f) in model.disc.joints.fracture.iter().enumerate() {
            if f.is_some() {
                for &k in &self.joint_net[self.joint_index[j] as usize] {
                    q[k as usize] = p;
                }
            }
        }
        self.set_pressure(&q)
    }

    /// Fixes the components `mask` ([`FIX_X`] | [`FIX_Y`]) of `nodes` (the model's FDEM node
    /// ids) and moves them at velocity `vel` (m/s): displacement-controlled loading.
    pub fn prescribe_velocity(&mut self, nodes: &[u32], mask: u8, vel: [f64; 2]) {
        for &n in nodes {
            let n = self.perm.node_index[n as usize] as usize;
            self.boundary.fixed[n] |= mask;
            for k in 0..2 {
                if mask & (1 << k) != 0 {
                    self.fixed_velocity[n][k] = vel[k];
                }
            }
        }
    }
}

/// A pressure input: one finite value per network node.
fn check_pressure(p: &[f64], n: usize) -> Result<()> {
    if p.len() != n {
        return Err(Error::Other(format!(
            "pressure array has {} values but the network has {n} nodes",
            p.len()
        )));
    }
    if let Some(i) = p.iter().position(|v| !v.is_finite()) {
        return Err(Error::Other(format!(
            "pressure at network node {i} is not finite ({})",
            p[i]
        )));
    }
    Ok(())
}
