//! The FDEM solid solver: explicit central differences with mass-proportional damping
//! (paper eqs. 1–2): v ← v + Δt (f/m − ξ v), x ← x + Δt v, with f = internal (triangles,
//! joints) + external (boundary, fluid) nodal forces.
//!
//! One step is three passes, each parallel over fixed-size chunks (rayon): (1) every triangle
//! and every joint writes its nodal forces into its own slots; (2) every node gathers its slots
//! in a fixed order, adds its external load and is integrated. No floating-point value is ever
//! accumulated by two threads, and every reduction (kinetic energy, residual) sums fixed chunks
//! in a fixed order, so results are bit-identical for any thread count. A step allocates nothing.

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
    /// Current length, m (joint midline; initial length for well edges).
    pub length: Vec<f64>,
    /// Broken (flowing) edge: broken joints and all well edges.
    pub broken: Vec<bool>,
}

/// A copy of the evolving state, for checkpoints of implicit coupling.
#[derive(Debug, Clone)]
pub struct Snapshot {
    x: Vec<[f64; 2]>,
    v: Vec<[f64; 2]>,
    broken: Vec<bool>,
    damage: Vec<[f64; 3]>,
    slip_pl: Vec<[f64; 3]>,
    time: f64,
    steps: u64,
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
    /// Network node of each (internal) FDEM node, or `u32::MAX`.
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
}

/// Divergence detection: kinetic energy growing by more than 10× per check window, five windows
/// in a row, is an instability (a physical transient grows polynomially, not exponentially).
#[derive(Debug, Clone, Default)]
struct Monitor {
    last_ke: f64,
    growth_windows: u32,
}

const MONITOR_EVERY: u64 = 200;

impl SolidSolver {
    /// Builds the solver of a model's `[solid]`, `[joints]`, `[[boundary]]`, `[insitu]` and
    /// `[contact]` sections. In-situ relaxation (`insitu.init = "relax"`) runs here.
    pub fn new(model: &Model) -> Result<SolidSolver> {
        let scene = &model.scene.scene;
        let solid = scene.solid.as_ref().ok_or_else(|| {
            model
                .scene
                .error("solid", "the solid solver needs a [solid] section")
        })?;
        let material = Elastic::from_scene(solid);
        let (renumbered, perm) = crate::ordering::renumber(&model.disc);
        let disc = &renumbered;
        let x0 = disc.nodes.clone();
        let triangles = Triangles::new(&disc.triangles, &x0).map_err(|t| {
            Error::Other(format!(
                "{}: triangle {t} is inverted or degenerate (zero area)",
                model.scene.path.display()
            ))
        })?;
        let mut mass = vec![0.0; x0.len()];
        for (t, n) in triangles.nodes.iter().enumerate() {
            for &k in n {
                mass[k as usize] += material.density * triangles.area[t] / 3.0;
            }
        }
        let mut warnings = vec![];
        let contact = match scene.contact.mode {
            ContactMode::None => false,
            ContactMode::Joints => true,
            ContactMode::Full => {
                warnings.push(
                    "contact.mode = \"full\" is not implemented in fdem-solid yet: broken joints act as in mode \"joints\" (penalty and residual friction in compression)".into(),
                );
                true
            }
        };
        let joint_law = match &scene.joints {
            Some(j) => JointLaw::new(j, material.young, contact),
            None => JointLaw::contact_only(
                material.young,
                scene.contact.penalty.max(1e-12),
                scene.contact.friction_angle,
                contact,
            ),
        };

        let nj = disc.joints.len();
        // Joints are processed in the order of their first node (memory locality of the node
        // reads and of the force gather); `joint_order[k]` = the discretisation's joint id of
        // internal joint k. Every joint-indexed input and output uses the discretisation's ids.
        let mut joint_order: Vec<u32> = (0..nj as u32).collect();
        joint_order.sort_by_key(|&j| {
            let n = disc.joints.nodes[j as usize];
            (n[0].min(n[2]), j)
        });
        let mut joint_index = vec![0u32; nj];
        for (k, &j) in joint_order.iter().enumerate() {
            joint_index[j as usize] = k as u32;
        }
        let mut joints = JointElements {
            nodes: joint_order
                .iter()
                .map(|&j| disc.joints.nodes[j as usize])
                .collect(),
            pressure: vec![[0.0; 2]; nj],
            broken: joint_order
                .iter()
                .map(|&j| disc.joints.fracture[j as usize].is_some())
                .collect(),
            damage: vec![[0.0; 3]; nj],
            slip_pl: vec![[0.0; 3]; nj],
            ..Default::default()
        };
        for n in &joints.nodes {
            let (a, b) = (x0[n[0] as usize], x0[n[1] as usize]);
            let h = (b[0] - a[0]).hypot(b[1] - a[1]);
            joints.h0.push(h);
            joints.op.push(joint_law.peak_opening(h));
        }
        for j in 0..nj {
            if joints.broken[j] {
                joints.damage[j] = [1.0; 3];
            }
        }

        let mut net_of_vertex = vec![u32::MAX; model.mesh.points.len()];
        for (i, &v) in model.network.node_vertex.iter().enumerate() {
            net_of_vertex[v as usize] = i as u32;
        }
        let node_net: Vec<u32> = disc
            .node_vertex
            .iter()
            .map(|&v| net_of_vertex[v as usize])
            .collect();
        let joint_net: Vec<[u32; 2]> = joint_order
            .iter()
            .map(|&j| disc.joints.vertices[j as usize].map(|k| net_of_vertex[k as usize]))
            .collect();
        let mut well_aperture = vec![];
        let mut well_length = vec![];
        for (e, kind) in model.network.edge_kind.iter().enumerate() {
            if let EdgeKind::Well { well } = kind {
                well_aperture.push(scene.wells[*well as usize].aperture);
                well_length.push(model.network.edge_length[e]);
            }
        }

        let insitu = scene.insitu.as_ref().map(|s| [s.sxx, s.syy, s.sxy]);
        let mut triangles = triangles;
        if let (Some(s), Some(i)) = (insitu, scene.insitu.as_ref()) {
            if i.init == InSituInit::Prestress {
                triangles.prestress.iter_mut().for_each(|p| *p = s);
            }
        }
        joints.offset = vec![[0.0; 2]; nj];
        if let (Some(s0), Some(InSituInit::Prestress)) =
            (insitu, scene.insitu.as_ref().map(|i| i.init))
        {
            let mut over = 0;
            for j in 0..nj {
                let p = joints.nodes[j].map(|k| x0[k as usize]);
                let (e, n, _) = frame(&p);
                let (off, exceeded) =
                    insitu_offset(&joint_law, joints.h0[j], joints.broken[j], e, n, s0);
                joints.offset[j] = off;
                over += exceeded as usize;
                if joints.broken[j] {
                    // Friction carries the in-situ shear (capped at the residual strength).
                    let t = [s0[0] * n[0] + s0[2] * n[1], s0[2] * n[0] + s0[1] * n[1]];
                    let (sigma, tau) = (t[0] * n[0] + t[1] * n[1], t[0] * e[0] + t[1] * e[1]);
                    let cap = (-sigma).max(0.0) * joint_law.tan_phi_r;
                    let tau = tau.clamp(-cap, cap);
                    joints.slip_pl[j] = [-tau * joints.h0[j] / joint_law.pt; 3];
                }
            }
            joints.has_offset = joints.offset.iter().any(|o| o[0] != 0.0 || o[1] != 0.0);
            if over > 0 {
                warnings.push(format!("{over} joint(s) cannot carry the in-situ traction σ₀·n (it exceeds their strength): they start at their peak and may fail at once"));
            }
        }
        let boundary = Boundary::build(model, disc, insitu)?;

        let slot_nodes = triangles
            .nodes
            .iter()
            .flatten()
            .chain(joints.nodes.iter().flatten())
            .copied();
        let gather = Gather::new(x0.len(), slot_nodes);
        let n_slots = 3 * triangles.len() + 4 * joints.len();

        // Element viscosity: damping ratio `viscous` at the highest frequency, η = ζ·2(λ+2μ)/ω_max.
        // Joints whose penalty can act: intact ones, and broken ones when contact is on.
        let stiff: Vec<[u32; 4]> = (0..nj)
            .filter(|&j| !joints.broken[j] || joint_law.contact)
            .map(|j| joints.nodes[j])
            .collect();
        let zeta = solid.viscous;
        let critical = critical_step(
            &material,
            &triangles,
            &mass,
            &stiff,
            &x0,
            Some(&joint_law),
            zeta,
        );
        let viscosity = if zeta > 0.0 {
            zeta * 2.0 * material.p_modulus() / critical.omega_max
        } else {
            0.0
        };
        let triangle_law = TriangleLaw::new(&material, viscosity);

        let dt = match solid.dt {
            TimeStep::Auto(_) => solid.dt_safety * critical.dt,
            TimeStep::Fixed(dt) => {
                if dt > critical.dt {
                    return Err(model.scene.error(
                        "solid.dt",
                        format!(
                            "dt = {dt:e} s exceeds the critical time step {:e} s estimated from the element sizes, E = {:e} Pa, ρ = {} kg/m³ and the joint penalty (limiting node {}); the explicit scheme would diverge. Use dt = \"auto\" or dt ≤ {:e} s",
                            critical.dt, material.young, material.density, critical.node, critical.dt
                        ),
                    ));
                }
                dt
            }
        };
        if solid.damping * dt >= 1.0 {
            return Err(model.scene.error(
                "solid.damping",
                format!("ξ·Δt = {} ≥ 1: the damping is too strong for the time step {dt:e} s; lower solid.damping below {:e} 1/s", solid.damping * dt, 1.0 / dt),
            ));
        }

        let n = x0.len();
        let ext = boundary.dead.clone();
        let mut loaded: Vec<u32> = (0..n as u32)
            .filter(|&i| ext[i as usize] != [0.0; 2])
            .chain(boundary.touched.iter().copied())
            .collect();
        loaded.sort_unstable();
        loaded.dedup();
        let loaded_start: Vec<u32> = (0..n.div_ceil(NODE_CHUNK) + 1)
            .map(|c| loaded.partition_point(|&i| (i as usize) < c * NODE_CHUNK) as u32)
            .collect();
        let inv_mass: Vec<f64> = mass.iter().map(|&m| 1.0 / m).collect();
        let serial = triangles.len() + joints.len() < SERIAL_BELOW;
        let mut s = SolidSolver {
            material,
            triangle_law,
            joint_law,
            tri_flags: vec![0; triangles.len().div_ceil(TRI_CHUNK)],
            triangles,
            joints,
            v: vec![[0.0; 2]; n],
            x_ref: x0.clone(),
            x: x0,
            mass,
            boundary,
            fixed_velocity: vec![[0.0; 2]; n],
            ext,
            loaded,
            loaded_start,
            inv_mass,
            slot_force: vec![[0.0; 2]; n_slots],
            gather,
            partials: vec![[0.0; 4]; n.div_ceil(NODE_CHUNK)],
            pressure: vec![0.0; model.network.n_nodes()],
            joint_net,
            node_net,
            zeta,
            joint_order,
            joint_index,
            perm,
            well_aperture,
            well_length,
            damping: solid.damping,
            dt,
            critical,
            time: 0.0,
            steps: 0,
            last: [0.0; 4],
            monitor: Monitor::default(),
            pool: None,
            serial,
            warnings,
        };

        // Solid-only runs: the preset fractures' prescribed pressures.
        if scene.fluid.is_none() && scene.fractures.iter().any(|f| f.pressure != 0.0) {
            for (i, f) in scene.fractures.iter().enumerate() {
                if !f.pressure.is_finite() {
                    return Err(model.scene.error(
                        &format!("fractures[{i}].pressure"),
                        format!("must be finite, got {}", f.pressure),
                    ));
                }
            }
            let mut p = vec![0.0; model.network.n_nodes()];
            for (j, f) in disc.joints.fracture.iter().enumerate() {
                if let Some(f) = f {
                    for &k in &s.joint_net[s.joint_index[j] as usize] {
                        p[k as usize] = scene.fractures[*f as usize].pressure;
                    }
                }
            }
            s.set_pressure(&p)?;
        }

        if let Some(i) = scene
            .insitu
            .as_ref()
            .filter(|i| i.init == InSituInit::Relax)
        {
            let _ = i;
            let extent = scene.domain.width.max(scene.domain.height);
            let cs = (s.material.mu / s.material.density).sqrt();
            let omega1 = std::f64::consts::PI * cs / (2.0 * extent);
            let saved = s.damping;
            s.damping = (2.0 * omega1).min(0.5 / s.dt);
            let max_steps = (40.0 * extent / (cs * s.dt)).ceil() as u64;
            s.relax(1e-6, max_steps)?;
            s.damping = saved;
            s.v.iter_mut().for_each(|v| *v = [0.0; 2]);
            s.x_ref = s.x.clone();
            s.time = 0.0;
            s.steps = 0;
        }
        Ok(s)
    }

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
        let mut extra = 0.0f64;
        for (i, &net) in self.node_net.iter().enumerate() {
            if net != u32::MAX {
                extra = extra.max(2.0 * k[net as usize] * self.inv_mass[i]);
            }
        }
        let omega = (self.critical.omega_max.powi(2) + extra).sqrt();
        Ok(2.0 / omega * ((1.0 + self.zeta * self.zeta).sqrt() - self.zeta))
    }

    /// Changes the time step, s; it must not exceed the solid's critical step (for a coupled
    /// step including fluid stiffness use [`Self::critical_step_with`]).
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
        if p.len() != self.pressure.len() {
            return Err(Error::Other(format!(
                "pressure array has {} values but the network has {} nodes",
                p.len(),
                self.pressure.len()
            )));
        }
        if let Some(i) = p.iter().position(|v| !v.is_finite()) {
            return Err(Error::Other(format!(
                "pressure at network node {i} is not finite ({})",
                p[i]
            )));
        }
        self.pressure.copy_from_slice(p);
        for (j, net) in self.joint_net.iter().enumerate() {
            self.joints.pressure[j] = net.map(|k| if k == u32::MAX { 0.0 } else { p[k as usize] });
        }
        Ok(())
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

    /// One step of Δt.
    pub fn step(&mut self) -> Result<()> {
        self.advance(1)
    }

    /// `n` steps. Stops with an error naming the cure on NaN, element inversion or exponential
    /// energy growth.
    pub fn advance(&mut self, n: u64) -> Result<()> {
        let pool = self.pool.take();
        let out = match &pool {
            Some(p) => p.install(|| self.advance_inner(n)),
            None => self.advance_inner(n),
        };
        self.pool = pool;
        out
    }

    fn advance_inner(&mut self, n: u64) -> Result<()> {
        for k in 0..n {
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

    /// Apertures, lengths and broken flags of every hydraulic edge, written into `out`
    /// (resized on first use).
    pub fn apertures_into(&self, out: &mut Apertures) {
        let nj = self.joints.len();
        let ne = nj + self.well_aperture.len();
        out.start.resize(ne, 0.0);
        out.end.resize(ne, 0.0);
        out.length.resize(ne, 0.0);
        out.broken.resize(ne, false);
        for k in 0..nj {
            let j = self.joint_order[k] as usize;
            let p = self.joints.nodes[k].map(|q| self.x[q as usize]);
            let (_, _, h) = frame(&p);
            let broken = self.joints.broken[k];
            let (o, _) = end_separation(&p);
            let off = self.joints.offset[k][0];
            out.start[j] = if broken { (o[0] + off).max(0.0) } else { 0.0 };
            out.end[j] = if broken { (o[1] + off).max(0.0) } else { 0.0 };
            out.length[j] = h;
            out.broken[j] = broken;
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

    /// Saves the evolving state.
    pub fn snapshot(&self) -> Snapshot {
        Snapshot {
            x: self.x.clone(),
            v: self.v.clone(),
            broken: self.joints.broken.clone(),
            damage: self.joints.damage.clone(),
            slip_pl: self.joints.slip_pl.clone(),
            time: self.time,
            steps: self.steps,
        }
    }

    /// Restores a state saved by [`Self::snapshot`] of this solver.
    pub fn restore(&mut self, s: &Snapshot) {
        self.x.copy_from_slice(&s.x);
        self.v.copy_from_slice(&s.v);
        self.joints.broken.copy_from_slice(&s.broken);
        self.joints.damage.copy_from_slice(&s.damage);
        self.joints.slip_pl.copy_from_slice(&s.slip_pl);
        self.time = s.time;
        self.steps = s.steps;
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
        ((&'a mut [[f64; 2]], &'a mut [bool]), &'a mut [[f64; 3]]),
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
    let body = |(c, (((out, broken), damage), slip)): JointChunk| {
        for k in 0..broken.len() {
            let i = c * JOINT_CHUNK + k;
            let n = nodes[i];
            let p = n.map(|q| x[q as usize]);
            let st = JointState {
                broken: &mut broken[k],
                damage: &mut damage[k],
                slip_pl: &mut slip[k],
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
            .enumerate()
            .for_each(body);
    } else {
        out.par_chunks_mut(4 * JOINT_CHUNK)
            .zip(j.broken.par_chunks_mut(JOINT_CHUNK))
            .zip(j.damage.par_chunks_mut(JOINT_CHUNK))
            .zip(j.slip_pl.par_chunks_mut(JOINT_CHUNK))
            .enumerate()
            .for_each(body);
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Runs a fully jointed 8k-triangle plate hit by a violent velocity field (joints soften and
    /// break) on `threads` threads.
    fn run(threads: usize) -> (Vec<[f64; 2]>, Vec<bool>, usize) {
        let model = crate::bench::jointed_square((4.0f64 / 8000.0).sqrt()).unwrap();
        let mut s = SolidSolver::new(&model).unwrap();
        assert!(!s.serial, "the test must exercise the parallel path");
        s.set_threads(threads).unwrap();
        let v: Vec<[f64; 2]> = s
            .reference_positions()
            .iter()
            .map(|&[x, y]| {
                [
                    20.0 * (17.0 * y).sin() * (5.0 * x).cos(),
                    20.0 * (13.0 * x).cos(),
                ]
            })
            .collect();
        s.set_velocities(&v).unwrap();
        s.advance(800).unwrap();
        let a = s.apertures();
        (s.positions(), a.broken, s.n_broken())
    }

    #[test]
    fn results_are_bit_identical_with_1_and_2_threads() {
        let (x1, b1, n1) = run(1);
        let (x2, b2, n2) = run(2);
        assert!(
            n1 > 0,
            "no joint broke: the test does not reach the softening branch"
        );
        assert_eq!(n1, n2);
        assert_eq!(b1, b2);
        for (p, q) in x1.iter().zip(&x2) {
            assert_eq!(p[0].to_bits(), q[0].to_bits());
            assert_eq!(p[1].to_bits(), q[1].to_bits());
        }
    }

    #[test]
    fn fluid_stiffness_shortens_the_critical_step() {
        let model = crate::bench::jointed_square(0.2).unwrap();
        let mut s = SolidSolver::new(&model).unwrap();
        let n = model.network.n_nodes();
        let base = s.critical_step().dt;
        assert_eq!(s.critical_step_with(&vec![0.0; n]).unwrap(), base);
        // DESIGN §7: K_w l/δ = 2.2e9 × 0.2 / 5e-5 = 8.8e12 N/m, far stiffer than the joints.
        let stiff = s.critical_step_with(&vec![8.8e12; n]).unwrap();
        assert!(stiff < 0.5 * base, "{stiff} vs {base}");
        assert!(s.critical_step_with(&vec![-1.0; n]).is_err());
        assert!(s.set_dt(2.0 * base).is_err());
        s.set_dt(0.5 * stiff).unwrap();
        assert_eq!(s.dt(), 0.5 * stiff);
    }

    #[test]
    fn wrong_pressure_length_is_an_error_not_a_panic() {
        let model = crate::bench::jointed_square(0.2).unwrap();
        let mut s = SolidSolver::new(&model).unwrap();
        let n = model.network.n_nodes();
        assert!(s.set_pressure(&vec![0.0; n + 1]).is_err());
        assert!(s.set_pressure(&vec![f64::NAN; n]).is_err());
        let a = s.apertures();
        assert_eq!(a.start.len(), model.network.n_edges());
        assert!(
            a.start.iter().chain(&a.end).all(|&v| v == 0.0),
            "intact joints have zero aperture"
        );
    }

    const CRACK: &str = r#"
[domain]
width = 1.0
height = 1.0
[mesh]
size = 0.1
size_near = 0.02
[solid]
density = 2500.0
young = 10.0e9
poisson = 0.25
damping = 1000.0
[[fractures]]
from = [0.3, 0.5]
to = [0.7, 0.5]
PRESSURE
[[wells]]
points = [[0.1, 0.1], [0.1, 0.3]]
aperture = 0.02
"#;

    #[test]
    fn network_pressure_loads_like_the_scene_fracture_pressure_and_wells_report_their_aperture() {
        let with =
            crate::verify::inline("a", &CRACK.replace("PRESSURE", "pressure = 2.0e6")).unwrap();
        let without = crate::verify::inline("b", &CRACK.replace("PRESSURE", "")).unwrap();
        let mut a = SolidSolver::new(&with).unwrap();
        let mut b = SolidSolver::new(&without).unwrap();
        let mut p = vec![0.0; without.network.n_nodes()];
        for (j, f) in without.disc.joints.fracture.iter().enumerate() {
            if f.is_some() {
                for v in without.disc.joints.vertices[j] {
                    let node = without
                        .network
                        .node_vertex
                        .iter()
                        .position(|&w| w == v)
                        .unwrap();
                    p[node] = 2.0e6;
                }
            }
        }
        b.set_pressure(&p).unwrap();
        a.advance(300).unwrap();
        b.advance(300).unwrap();
        assert_eq!(a.positions(), b.positions());
        let ap = a.apertures();
        let nj = with.disc.joints.len();
        assert_eq!(ap.start.len(), with.network.n_edges());
        assert!(
            ap.start[..nj].iter().any(|&w| w > 0.0),
            "the pressurised crack must open"
        );
        assert!(
            ap.broken[..nj].iter().all(|&b| b),
            "preset joints are broken"
        );
        assert!(nj < ap.start.len());
        for e in nj..ap.start.len() {
            assert_eq!((ap.start[e], ap.end[e], ap.broken[e]), (0.02, 0.02, true));
        }
    }
}
