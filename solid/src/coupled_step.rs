//! The solid's time step in a coupled run (DESIGN §7): the explicit critical step including the
//! stiffness the pressurised fluid adds to the fracture faces, computed from the exchanged
//! arrays alone (so a replayed solid, the in-process participant and the solid FMU take the same
//! steps).

use crate::SolidSolver;
use fdem_scene::network::EdgeKind;
use fdem_scene::scene::{FluidBound, Scene, TimeStep};
use fdem_scene::{Error, Network, Result};

/// The exchanged arrays the step depends on (DESIGN §7; edge arrays in network edge order,
/// `pressure` in network node order).
#[derive(Debug, Clone, Copy)]
pub struct ExchangeView<'a> {
    pub aperture_start: &'a [f64],
    pub aperture_end: &'a [f64],
    pub edge_length: &'a [f64],
    pub broken: &'a [bool],
    pub pressure: &'a [f64],
}

/// The pressurised fluid's stiffening of the fracture faces, from the exchanged arrays.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct FaceStiffening {
    /// k_f = K_w L²/V at each network node, N/m (the vertex bound and selective mass scaling).
    pub k: Vec<f64>,
    /// K_w G/V at each network node, Pa/m, G the length of its saturated joint edges (the
    /// per-FDEM-node bound, [`SolidSolver::critical_step_faces`]).
    pub c: Vec<f64>,
    /// The saturated joint edges: (network edge, length m, mean opening m).
    pub wet: Vec<(u32, f64, f64)>,
    /// Per network node [L, G, V] (m, m, m²), and the nodes the last fill reached (cleared
    /// before the next; may repeat a node whose edges have no volume).
    sums: Vec<[f64; 3]>,
    touched: Vec<u32>,
}

/// The step rule of a scene: `[solid] dt` (fixed or automatic with `dt_safety`) and the fluid's
/// K_w and δ₀.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct StepRule {
    /// `[solid] dt`: `None` = automatic (safety × coupled critical step).
    pub fixed_dt: Option<f64>,
    pub safety: f64,
    /// K_w and δ₀ of the scene's fluid (the pressure stiffening of the faces), if any.
    pub fluid: Option<(f64, f64)>,
    /// `[solid] mass_scaling`: the fraction of the solid's critical step the coupled step
    /// keeps by selective mass scaling (0 = off).
    pub mass_scaling: f64,
    /// `[solid] fluid_bound`: how the fluid's stiffening of the faces enters the critical step.
    pub bound: FluidBound,
}

impl StepRule {
    pub fn from_scene(scene: &Scene) -> StepRule {
        let solid = scene.solid.as_ref();
        StepRule {
            fixed_dt: match solid.map(|s| s.dt) {
                Some(TimeStep::Fixed(dt)) => Some(dt),
                _ => None,
            },
            safety: solid.map(|s| s.dt_safety).unwrap_or(0.9),
            fluid: scene
                .fluid
                .as_ref()
                .map(|f| (f.bulk_modulus, f.initial_aperture)),
            mass_scaling: solid.map(|s| s.mass_scaling).unwrap_or(0.0),
            bound: solid.map(|s| s.fluid_bound).unwrap_or_default(),
        }
    }

    /// The normal stiffness the pressurised fluid adds at each hydraulic node, N/m (DESIGN §7):
    /// k_f = K_w L² / V with L half the length of the node's broken edges whose two ends carry
    /// pressure (saturated) and V their half volume (mean aperture, floored at δ₀, × length).
    pub fn fluid_stiffness(&self, network: &Network, ex: &ExchangeView) -> Vec<f64> {
        self.face_stiffening(network, ex).k
    }

    /// [`Self::fluid_stiffness`] together with what the per-FDEM-node bound
    /// ([`SolidSolver::critical_step_faces`]) needs.
    pub fn face_stiffening(&self, network: &Network, ex: &ExchangeView) -> FaceStiffening {
        let mut out = FaceStiffening::default();
        self.face_stiffening_into(network, ex, &mut out);
        out
    }

    /// [`Self::face_stiffening`] into `out`, an empty one or one last filled for this network:
    /// this runs every sync window, so only the nodes of the last saturated edges are cleared.
    pub fn face_stiffening_into(
        &self,
        network: &Network,
        ex: &ExchangeView,
        out: &mut FaceStiffening,
    ) {
        let n = network.n_nodes();
        if out.k.len() != n {
            *out = FaceStiffening {
                k: vec![0.0; n],
                c: vec![0.0; n],
                ..Default::default()
            };
            out.sums = vec![[0.0; 3]; n];
        }
        for &i in &out.touched {
            out.k[i as usize] = 0.0;
            out.c[i as usize] = 0.0;
            out.sums[i as usize] = [0.0; 3];
        }
        out.touched.clear();
        out.wet.clear();
        let Some((kw, d0)) = self.fluid else {
            return;
        };
        // Per node [L (half the wet length), G (the wet joint edges' length), V (half volume)].
        for e in (0..network.n_edges()).filter(|&e| ex.broken[e]) {
            let [a, b] = network.edge_nodes[e];
            if ex.pressure[a as usize] <= 0.0 || ex.pressure[b as usize] <= 0.0 {
                continue;
            }
            let l = ex.edge_length[e];
            let v = 0.5 * (ex.aperture_start[e].max(d0) + ex.aperture_end[e].max(d0)) * l;
            let joint = matches!(network.edge_kind[e], EdgeKind::Joint { .. });
            for i in [a, b] {
                let sum = &mut out.sums[i as usize];
                if sum[2] == 0.0 {
                    out.touched.push(i);
                }
                sum[0] += 0.5 * l;
                sum[2] += 0.5 * v;
                if joint {
                    sum[1] += l;
                }
            }
            if joint {
                // The solid sends openings ≥ 0; a foreign participant might not, and the
                // Gershgorin row needs |δ|.
                let delta = (0.5 * (ex.aperture_start[e] + ex.aperture_end[e])).max(0.0);
                out.wet.push((e as u32, l, delta));
            }
        }
        for &i in &out.touched {
            let [len, joint_len, vol] = out.sums[i as usize];
            if vol > 0.0 {
                out.k[i as usize] = kw * len * len / vol;
                out.c[i as usize] = kw * joint_len / vol;
            }
        }
    }

    /// The step for the next window, s: the fixed `[solid] dt` (refused above the coupled
    /// critical step) or safety × the coupled critical step, after the selective mass scaling
    /// of `[solid] mass_scaling` (if any) for this window's fluid stiffness.
    /// `faces` keeps the fluid's stiffening between windows ([`Self::face_stiffening_into`]).
    pub fn step(
        &self,
        solver: &mut SolidSolver,
        network: &Network,
        ex: &ExchangeView,
        faces: &mut FaceStiffening,
    ) -> Result<f64> {
        self.checked_stiffness(network, ex, faces)?;
        if self.mass_scaling > 0.0 {
            solver.scale_face_masses(&faces.k, self.mass_scaling)?;
        }
        self.step_for(solver, faces)
    }

    fn checked_stiffness(
        &self,
        network: &Network,
        ex: &ExchangeView,
        faces: &mut FaceStiffening,
    ) -> Result<()> {
        for (name, n, want) in [
            ("aperture_start", ex.aperture_start.len(), network.n_edges()),
            ("aperture_end", ex.aperture_end.len(), network.n_edges()),
            ("edge_length", ex.edge_length.len(), network.n_edges()),
            ("broken", ex.broken.len(), network.n_edges()),
            ("pressure", ex.pressure.len(), network.n_nodes()),
        ] {
            if n != want {
                return Err(Error::Other(format!(
                    "time step: {name} has {n} values, the network needs {want}"
                )));
            }
        }
        self.face_stiffening_into(network, ex, faces);
        Ok(())
    }

    fn step_for(&self, solver: &SolidSolver, f: &FaceStiffening) -> Result<f64> {
        let critical = match self.bound {
            FluidBound::Vertex => solver.critical_step_with(&f.k)?,
            FluidBound::Faces => solver.critical_step_faces(&f.c, &f.wet)?,
        };
        match self.fixed_dt {
            Some(dt) if dt > critical => Err(Error::Other(format!(
                "solid.dt = {dt:e} s exceeds the coupled critical step {critical:e} s: the pressurised fluid stiffens the fracture faces (k_f = K_w L²/V, DESIGN §7; solid.fluid_bound = \"{}\") and the explicit solid would diverge. Cure: solid.dt = \"auto\" or a smaller fixed dt",
                self.bound.name()
            ))),
            Some(dt) => Ok(dt),
            None => Ok(self.safety * critical),
        }
    }
}
