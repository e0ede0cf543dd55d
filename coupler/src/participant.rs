//! The participant trait: what the coupler needs from a solid or a fluid model, whatever runs
//! it (in-process library, FMU, external process). The arrays are those of the coupling
//! interface (DESIGN §7, `docs/coupling.md`); sizes come from the scene's hydraulic network.

use fdem_scene::{Error, Result};

/// Which half of the coupling a participant is.
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize)]
#[serde(rename_all = "lowercase")]
pub enum Role {
    /// Reads `pressure`, writes `aperture_start`, `aperture_end`, `edge_length`, `broken`.
    Solid,
    /// Reads the apertures, lengths and broken flags, writes `pressure`.
    Fluid,
}

impl Role {
    pub fn name(self) -> &'static str {
        match self {
            Role::Solid => "solid",
            Role::Fluid => "fluid",
        }
    }
}

/// One sync window: the participants advance from `t0` to `t1` (s); the solid takes `steps`
/// steps of `dt` (s). Window 0 is the initial state (t0 = t1 = 0, no steps); windows 1.. are
/// advanced. `iteration` counts the passes of a window: 0 for its first; > 0 for a re-run from
/// its start (implicit iterations; the window check's passes 1 and 2; from 3 on, or after an
/// implicit attempt's iterations, a window rejected by adaptive windows and run again shorter,
/// with a smaller `t1` and `steps` than its first pass).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Window {
    pub index: u64,
    pub iteration: u32,
    pub t0: f64,
    pub t1: f64,
    pub steps: u64,
    pub dt: f64,
    /// The window may be re-run (implicit coupling, the explicit window check, adaptive windows
    /// that may reject it): participants keep its start state.
    pub rerun: bool,
    /// A re-run keeps the joints an earlier pass of the window broke (implicit coupling:
    /// damage is irreversible across iterations); false for the explicit window check, whose
    /// last pass must reproduce its first bit for bit.
    pub keep_breaks: bool,
}

impl Window {
    /// The end of `steps` solid steps of `dt` from `t0`, s, accumulated step by step like the
    /// solid's own clock, so every side agrees on it bit for bit.
    pub fn end(t0: f64, dt: f64, steps: u64) -> f64 {
        let mut t = t0;
        for _ in 0..steps {
            t += dt;
        }
        t
    }
}

/// The exchanged arrays (DESIGN §7). Edge arrays have `n_edges` entries in network edge order,
/// `pressure` has `n_nodes` in network node order.
#[derive(Debug, Clone, Default, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct Exchange {
    /// Aperture at each edge's first / second node, m (0 on intact joints).
    pub aperture_start: Vec<f64>,
    pub aperture_end: Vec<f64>,
    /// Current length of broken edges and wells, m; 0 on intact joints (the fluid reads lengths
    /// only where fluid can flow, and zeros keep the log sparse).
    pub edge_length: Vec<f64>,
    /// Edge open to flow (broken joints, preset fractures once broken, wells).
    pub broken: Vec<bool>,
    /// Fluid pressure at each hydraulic node, Pa (gauge, ≥ 0).
    pub pressure: Vec<f64>,
}

impl Exchange {
    /// Zero arrays of the network's sizes (lengths still to be filled by the solid).
    pub fn sized(n_edges: usize, n_nodes: usize) -> Exchange {
        Exchange {
            aperture_start: vec![0.0; n_edges],
            aperture_end: vec![0.0; n_edges],
            edge_length: vec![0.0; n_edges],
            broken: vec![false; n_edges],
            pressure: vec![0.0; n_nodes],
        }
    }
}

/// Scalar diagnostics a participant may report after a window (DESIGN §7); `None` = not known.
#[derive(Debug, Clone, Copy, Default, PartialEq, serde::Serialize)]
pub struct Diagnostics {
    /// Broken joints (solid).
    pub broken: Option<u64>,
    /// Kinetic energy, J per unit thickness (solid).
    pub kinetic_energy: Option<f64>,
    /// Pressure at the first injection, Pa (fluid).
    pub injection_pressure: Option<f64>,
    /// Volume injected since the start, m² per unit thickness (fluid).
    pub injected_volume: Option<f64>,
    /// Total length of the wet edges, m (fluid).
    pub wetted_length: Option<f64>,
}

impl Diagnostics {
    /// Fields of `other` fill the ones this one lacks.
    pub fn merge(self, other: Diagnostics) -> Diagnostics {
        Diagnostics {
            broken: self.broken.or(other.broken),
            kinetic_energy: self.kinetic_energy.or(other.kinetic_energy),
            injection_pressure: self.injection_pressure.or(other.injection_pressure),
            injected_volume: self.injected_volume.or(other.injected_volume),
            wetted_length: self.wetted_length.or(other.wetted_length),
        }
    }
}

/// A coupling participant. The coupler calls, per window: (solid only) [`Participant::step`],
/// then [`Participant::set_inputs`], [`Participant::advance`], [`Participant::get_outputs`].
/// Every call may fail with a message naming the participant and the problem; the coupler
/// stops the run then.
pub trait Participant: Send {
    fn role(&self) -> Role;
    /// Human-readable description ("in-process fluid (implicit)", "external: python3 lumped.py").
    fn label(&self) -> String;
    /// The solid's step for the next window, s, given the current exchange (the fluid pressure
    /// stiffens the fracture faces, DESIGN §7). Fluids return `None`.
    fn step(&mut self, _ex: &Exchange) -> Result<Option<f64>> {
        Ok(None)
    }
    /// Reads this participant's inputs from `ex`.
    fn set_inputs(&mut self, ex: &Exchange) -> Result<()>;
    /// Whether a window can be re-run from its start (`Window::rerun`): implicit coupling and
    /// the explicit window check need it (an FMU without fmi3GetFMUState cannot).
    fn can_rerun(&self) -> bool {
        true
    }
    /// Whether, after an [`Participant::advance`] that failed, the participant can still return
    /// to the window's start (adaptive windows run a failed window again, shorter). An FMU that
    /// returned fmi3Error, or an external process that answered an error, cannot.
    fn recovers(&self) -> bool {
        false
    }
    /// Whether [`Participant::set_inputs_start`] is supported.
    fn interpolates_inputs(&self) -> bool {
        false
    }
    /// For the next [`Participant::advance`] only: the inputs at the window's start `t0`
    /// (`start`), from which they ramp linearly to those of the last `set_inputs` at `t1`
    /// (`coupling.interpolation = "linear"`, implicit windows): the solid ramps the pressure
    /// on the faces, the fluid takes the mean of the start and end conductances.
    fn set_inputs_start(&mut self, _start: &Exchange) -> Result<()> {
        Err(Error::Other(format!(
            "{}: cannot interpolate its inputs across a window (coupling.interpolation = \"linear\" needs the in-process participants)",
            self.label()
        )))
    }
    /// Advances over the window. Iteration 0 of a window starts from the current state (and
    /// the participant keeps that state); iteration k > 0 first returns to the state the
    /// window started from (implicit coupling re-runs a window until it converges) and advances
    /// to this pass's `t1`, which adaptive windows may set earlier than the first pass's. The
    /// same rule holds for external processes (docs/external.md) and FMUs (get/set FMU state).
    fn advance(&mut self, w: &Window) -> Result<()>;
    /// Writes this participant's outputs into `ex` (the other half is left alone).
    fn get_outputs(&mut self, ex: &mut Exchange) -> Result<()>;
    /// Scalar diagnostics of the current state.
    fn diagnostics(&self) -> Diagnostics {
        Diagnostics::default()
    }
    /// Writes field output (VTU) for the current state into `dir`, if it can. Returns the files.
    fn write_fields(&mut self, _dir: &std::path::Path) -> Result<Vec<std::path::PathBuf>> {
        Ok(vec![])
    }
    /// Cauchy stress [σxx, σyy, σxy] of every triangle in the model's order, Pa (tension
    /// positive), if this participant can tell (the in-process solid).
    fn element_stress(&self) -> Option<Vec<[f64; 3]>> {
        None
    }
    /// The participant's state after a window, for a restart file (`fdem run
    /// --checkpoint-every`, `coupler/src/checkpoint.rs`). Participants that cannot save theirs
    /// say so.
    fn save_state(&self) -> Result<serde_json::Value> {
        Err(Error::Other(format!(
            "{}: this participant cannot save its state in a restart file",
            self.label()
        )))
    }
    /// Returns to a state from [`Participant::save_state`] of the same participant and scene.
    fn load_state(&mut self, _state: serde_json::Value) -> Result<()> {
        Err(Error::Other(format!(
            "{}: this participant cannot be restarted from a restart file",
            self.label()
        )))
    }
    /// Ends the participant (closes processes, frees FMU instances).
    fn finish(&mut self) -> Result<()> {
        Ok(())
    }
}
