//! The solid FMU's model: the FDEM solver with the solid half of the coupling interface
//! (DESIGN §7). Input `pressure` (n_nodes); outputs `aperture_start`, `aperture_end`,
//! `edge_length` (0 on intact joints), `broken` (n_edges), `dt` (the step the solid will take
//! in the next doStep, from the same rule as the in-process participant:
//! [`fdem_solid::coupled_step::StepRule`]), `kinetic_energy`, `n_broken`, `steps`.
//! Optional input `dt_in` (s, default 0): a master that fixes the step of a window (implicit
//! coupling re-runs a window with other pressures, which may change `dt`) sets it; 0 means
//! the rule's `dt`. It must not exceed the solid's critical step (refused otherwise).
//! With `[solid] mass_scaling`, computing the rule's `dt` (reading the output, or a doStep with
//! `dt_in` = 0) also scales the fluid-loaded face masses for the window, as the in-process
//! solid does when the coupler asks for its step; a re-run given `dt_in` keeps them.
//! Optional input `keep_broken` (Boolean, default false): when true, fmi3SetFMUState keeps
//! the joints broken now broken (damage is irreversible across the re-runs of an implicit
//! window; [`fdem_solid::SolidSolver::restore_keeping_breaks`]) — what the in-process solid
//! does in implicit coupling.
//!
//! fmi3DoStep(t, h) takes round(h / dt) steps of `dt`; h must be a whole number of steps (the
//! coupler's window of k steps is h = k·dt, accumulated step by step).

use crate::vars::{var, Causality, Dim, Kind, Var};
use crate::{Inputs, Model};
use fdem_scene::scene::FluidBound;
use fdem_scene::Network;
use fdem_solid::coupled_step::{ExchangeView, FaceStiffening, StepRule};
use fdem_solid::{Apertures, Snapshot, SolidSolver};

pub const VR_PRESSURE: u32 = 10;
pub const VR_DT_IN: u32 = 11;
pub const VR_KEEP_BROKEN: u32 = 12;
pub const VR_APERTURE_START: u32 = 20;
pub const VR_APERTURE_END: u32 = 21;
pub const VR_EDGE_LENGTH: u32 = 22;
pub const VR_BROKEN: u32 = 23;
pub const VR_DT: u32 = 30;
pub const VR_KINETIC_ENERGY: u32 = 31;
pub const VR_N_BROKEN: u32 = 32;
pub const VR_STEPS: u32 = 33;

static VARS: &[Var] = &[
    var(
        "pressure",
        VR_PRESSURE,
        Kind::Float64,
        Causality::Input,
        Dim::Nodes,
        Some("Pa"),
        "Fluid pressure at each hydraulic node (gauge)",
    ),
    var(
        "dt_in",
        VR_DT_IN,
        Kind::Float64,
        Causality::Input,
        Dim::Scalar,
        Some("s"),
        "Solid step for the next doStep; 0 = the output dt (the coupled critical step rule)",
    ),
    var(
        "keep_broken",
        VR_KEEP_BROKEN,
        Kind::Boolean,
        Causality::Input,
        Dim::Scalar,
        None,
        "fmi3SetFMUState keeps the joints broken now broken (implicit coupling re-runs)",
    ),
    var(
        "aperture_start",
        VR_APERTURE_START,
        Kind::Float64,
        Causality::Output,
        Dim::Edges,
        Some("m"),
        "Aperture at each edge's first node (0 on intact joints)",
    ),
    var(
        "aperture_end",
        VR_APERTURE_END,
        Kind::Float64,
        Causality::Output,
        Dim::Edges,
        Some("m"),
        "Aperture at each edge's second node (0 on intact joints)",
    ),
    var(
        "edge_length",
        VR_EDGE_LENGTH,
        Kind::Float64,
        Causality::Output,
        Dim::Edges,
        Some("m"),
        "Current length of broken edges and wells; 0 on intact joints",
    ),
    var(
        "broken",
        VR_BROKEN,
        Kind::Boolean,
        Causality::Output,
        Dim::Edges,
        None,
        "Edge open to flow",
    ),
    var(
        "dt",
        VR_DT,
        Kind::Float64,
        Causality::Output,
        Dim::Scalar,
        Some("s"),
        "Solid step of the next doStep (coupled critical step rule, DESIGN 7)",
    ),
    var(
        "kinetic_energy",
        VR_KINETIC_ENERGY,
        Kind::Float64,
        Causality::Output,
        Dim::Scalar,
        Some("J"),
        "Kinetic energy per unit thickness",
    ),
    var(
        "n_broken",
        VR_N_BROKEN,
        Kind::UInt64,
        Causality::Output,
        Dim::Scalar,
        None,
        "Broken joints",
    ),
    var(
        "steps",
        VR_STEPS,
        Kind::UInt64,
        Causality::Output,
        Dim::Scalar,
        None,
        "Solid steps taken",
    ),
];

/// The solid FMU's state: the solver's snapshot.
pub type SolidState = Snapshot;

pub struct SolidModel {
    solver: SolidSolver,
    network: Network,
    rule: StepRule,
    /// The fluid's stiffening of the faces, kept between windows.
    faces: FaceStiffening,
    apertures: Apertures,
    /// `edge_length` as exchanged (0 on intact joints).
    length: Vec<f64>,
}

impl SolidModel {
    fn refresh(&mut self) {
        self.solver.apertures_into(&mut self.apertures);
        let a = &self.apertures;
        self.length.clear();
        self.length.extend(
            a.length
                .iter()
                .zip(&a.broken)
                .map(|(&l, &b)| if b { l } else { 0.0 }),
        );
    }

    /// The rule's step for the current inputs; with `solid.mass_scaling` it also scales the
    /// face masses for the window (as the in-process solid does when the coupler asks for the
    /// step: reading `dt` once per window keeps implicit re-runs, given `dt_in`, on them).
    fn step(&mut self, inputs: &Inputs) -> Result<f64, String> {
        let view = ExchangeView {
            aperture_start: &self.apertures.start,
            aperture_end: &self.apertures.end,
            edge_length: &self.length,
            broken: &self.apertures.broken,
            pressure: inputs.f64(VR_PRESSURE),
        };
        self.rule
            .step(&mut self.solver, &self.network, &view, &mut self.faces)
            .map_err(|e| e.to_string())
    }
}

impl Model for SolidModel {
    const ID: &'static str = "solid";
    const TOKEN: &'static str = "{fdem-solid-fmu-3.0-v1}";
    const DESCRIPTION: &'static str =
        "fdem FDEM solid (plane strain): pressure in, fracture apertures out (DESIGN 7)";
    type State = SolidState;

    fn variables() -> &'static [Var] {
        VARS
    }

    fn build(scene: &std::path::Path) -> Result<Self, String> {
        let model = fdem_scene::Model::load(scene).map_err(|e| e.to_string())?;
        let solver = SolidSolver::new(&model).map_err(|e| e.to_string())?;
        let scene = &model.scene.scene;
        let mut m = SolidModel {
            solver,
            rule: StepRule::from_scene(scene),
            faces: FaceStiffening::default(),
            network: model.network,
            apertures: Apertures::default(),
            length: vec![],
        };
        m.refresh();
        Ok(m)
    }

    fn sizes(&self) -> (u64, u64) {
        (self.network.n_edges() as u64, self.network.n_nodes() as u64)
    }

    fn do_step(&mut self, inputs: &Inputs, _t: f64, h: f64) -> Result<(), String> {
        let dt = match inputs.f64(VR_DT_IN).first().copied().unwrap_or(0.0) {
            d if d > 0.0 => d,
            d if d == 0.0 => self.step(inputs)?,
            d => return Err(format!("dt_in = {d:e} s: must be ≥ 0 (0 = the rule's dt)")),
        };
        let n = (h / dt).round();
        if !(n >= 1.0 && (n * dt - h).abs() <= 1e-6 * h) {
            return Err(format!(
                "communicationStepSize {h:e} s is not a whole number of solid steps dt = {dt:e} s (read the output dt before each doStep and step k·dt)"
            ));
        }
        if n > 1.0 && self.rule.fluid.is_some() && self.rule.bound == FluidBound::Faces {
            return Err(format!(
                "communicationStepSize {h:e} s spans {n} solid steps, but the scene's solid.fluid_bound = \"faces\" holds only where the pressure follows every solid step (docs/coupling.md). Cure: one solid step per doStep (communicationStepSize = dt), or fluid_bound = \"vertex\" in the scene"
            ));
        }
        if dt != self.solver.dt() {
            self.solver.set_dt(dt).map_err(|e| e.to_string())?;
        }
        self.solver
            .set_pressure(inputs.f64(VR_PRESSURE))
            .map_err(|e| format!("pressure input: {e}"))?;
        self.solver.advance(n as u64).map_err(|e| e.to_string())?;
        self.refresh();
        Ok(())
    }

    fn get_f64(&mut self, vr: u32, inputs: &Inputs, out: &mut [f64]) -> Result<(), String> {
        match vr {
            VR_APERTURE_START => out.copy_from_slice(&self.apertures.start),
            VR_APERTURE_END => out.copy_from_slice(&self.apertures.end),
            VR_EDGE_LENGTH => out.copy_from_slice(&self.length),
            VR_DT => out[0] = self.step(inputs)?,
            VR_KINETIC_ENERGY => out[0] = self.solver.kinetic_energy(),
            _ => return Err(format!("no Float64 output {vr}")),
        }
        Ok(())
    }

    fn get_u64(&mut self, vr: u32, out: &mut [u64]) -> Result<(), String> {
        match vr {
            VR_N_BROKEN => out[0] = self.solver.n_broken() as u64,
            VR_STEPS => out[0] = self.solver.steps(),
            _ => return Err(format!("no UInt64 output {vr}")),
        }
        Ok(())
    }

    fn get_bool(&mut self, vr: u32, out: &mut [bool]) -> Result<(), String> {
        match vr {
            VR_BROKEN => out.copy_from_slice(&self.apertures.broken),
            _ => return Err(format!("no Boolean output {vr}")),
        }
        Ok(())
    }

    fn state(&self) -> SolidState {
        self.solver.snapshot()
    }

    fn set_state(
        &mut self,
        s: &SolidState,
        _inputs: &Inputs,
        before: &Inputs,
    ) -> Result<(), String> {
        self.solver.check_snapshot(s).map_err(|e| e.to_string())?;
        // keep_broken as set when fmi3SetFMUState is called ("the joints broken now"), not as
        // saved: a window run again shorter restores every joint, its iterations keep theirs.
        if before.bool(VR_KEEP_BROKEN).first() == Some(&true) {
            self.solver.restore_keeping_breaks(s);
        } else {
            self.solver.restore(s);
        }
        self.refresh();
        Ok(())
    }
}
