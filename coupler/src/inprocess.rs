//! The in-process participants: our solid and fluid libraries called directly (the default; no
//! FMU or process boundary).

use crate::participant::{Diagnostics, Exchange, Participant, Role, Window};
use fdem_fluid::FluidSolver;
use fdem_scene::{Error, Model, Network, Result};
use fdem_solid::coupled_step::{ExchangeView, FaceStiffening, StepRule};
use fdem_solid::output::Progress;
use fdem_solid::{Apertures, SolidSolver};
use std::path::{Path, PathBuf};

/// The FDEM solid solver as a participant.
pub struct SolidParticipant {
    pub solver: SolidSolver,
    network: Network,
    /// `[solid] dt` and the fluid's pressure stiffening (DESIGN §7).
    rule: StepRule,
    /// The fluid's stiffening of the faces, kept between windows.
    faces: FaceStiffening,
    apertures: Apertures,
    writer: Option<fdem_solid::output::Writer>,
    /// Field outputs of the run before a restart, continued by the first [`Self::write_fields`].
    resumed_output: Option<Progress>,
    /// State at the start of the current window, for its re-runs (implicit coupling).
    start: Option<(u64, fdem_solid::Snapshot)>,
    /// The pressure at the start of the next window, when it is ramped across the window.
    ramp_from: Option<Vec<f64>>,
}

impl SolidParticipant {
    pub fn new(model: &Model, threads: usize) -> Result<SolidParticipant> {
        let mut solver = SolidSolver::new(model)?;
        solver.set_threads(threads)?;
        let scene = &model.scene.scene;
        Ok(SolidParticipant {
            solver,
            network: model.network.clone(),
            rule: StepRule::from_scene(scene),
            faces: FaceStiffening::default(),
            apertures: Apertures::default(),
            writer: None,
            resumed_output: None,
            start: None,
            ramp_from: None,
        })
    }
}

impl Participant for SolidParticipant {
    fn role(&self) -> Role {
        Role::Solid
    }
    fn label(&self) -> String {
        format!(
            "in-process solid ({} triangles, {} joints)",
            self.solver.n_triangles(),
            self.solver.n_joints()
        )
    }

    fn step(&mut self, ex: &Exchange) -> Result<Option<f64>> {
        let view = ExchangeView {
            aperture_start: &ex.aperture_start,
            aperture_end: &ex.aperture_end,
            edge_length: &ex.edge_length,
            broken: &ex.broken,
            pressure: &ex.pressure,
        };
        let dt = self
            .rule
            .step(&mut self.solver, &self.network, &view, &mut self.faces)?;
        if dt != self.solver.dt() {
            self.solver.set_dt(dt)?;
        }
        Ok(Some(dt))
    }

    fn set_inputs(&mut self, ex: &Exchange) -> Result<()> {
        self.solver
            .set_pressure(&ex.pressure)
            .map_err(|e| Error::Other(format!("solid: pressure input: {e}")))
    }

    fn interpolates_inputs(&self) -> bool {
        true
    }

    fn recovers(&self) -> bool {
        // A failed advance leaves a state the window's snapshot fully replaces.
        true
    }

    fn set_inputs_start(&mut self, start: &Exchange) -> Result<()> {
        self.ramp_from = Some(start.pressure.clone());
        Ok(())
    }

    fn advance(&mut self, w: &Window) -> Result<()> {
        if w.iteration == 0 {
            self.start = w.rerun.then(|| (w.index, self.solver.snapshot()));
        } else if w.keep_breaks {
            self.solver
                .restore_keeping_breaks(start_of(&self.start, w)?);
        } else {
            self.solver.restore(start_of(&self.start, w)?);
        }
        match self.ramp_from.take() {
            Some(from) => self.solver.advance_ramp(w.steps, &from),
            None => self.solver.advance(w.steps),
        }
    }

    fn get_outputs(&mut self, ex: &mut Exchange) -> Result<()> {
        self.solver.apertures_into(&mut self.apertures);
        let a = &self.apertures;
        ex.aperture_start.clone_from(&a.start);
        ex.aperture_end.clone_from(&a.end);
        ex.broken.clone_from(&a.broken);
        ex.edge_length.clear();
        ex.edge_length.extend(
            a.length
                .iter()
                .zip(&a.broken)
                .map(|(&l, &b)| if b { l } else { 0.0 }),
        );
        Ok(())
    }

    fn diagnostics(&self) -> Diagnostics {
        Diagnostics {
            broken: Some(self.solver.n_broken() as u64),
            kinetic_energy: Some(self.solver.kinetic_energy()),
            ..Default::default()
        }
    }

    fn element_stress(&self) -> Option<Vec<[f64; 3]>> {
        Some(self.solver.element_stress())
    }

    fn write_fields(&mut self, dir: &Path) -> Result<Vec<PathBuf>> {
        if self.writer.is_none() {
            self.writer = Some(match self.resumed_output.take() {
                Some(p) => fdem_solid::output::Writer::resume(dir, p)?,
                None => fdem_solid::output::Writer::new(dir)?,
            });
        }
        match &mut self.writer {
            Some(w) => w.write(&self.solver),
            None => Ok(vec![]),
        }
    }

    fn save_state(&self) -> Result<serde_json::Value> {
        let snapshot = self.solver.snapshot();
        let output = match (&self.writer, &self.resumed_output) {
            (Some(w), _) => Some(w.progress()),
            (None, p) => p.clone(),
        };
        to_json(&SolidRestart { snapshot, output })
    }

    fn load_state(&mut self, state: serde_json::Value) -> Result<()> {
        let r: SolidRestart = from_json(state, "solid")?;
        self.solver.check_snapshot(&r.snapshot)?;
        self.solver.restore(&r.snapshot);
        self.writer = None;
        self.resumed_output = r.output;
        Ok(())
    }
}

/// The solid's part of a restart file.
#[derive(serde::Serialize, serde::Deserialize)]
struct SolidRestart {
    snapshot: fdem_solid::Snapshot,
    /// The VTU files written so far (none before the first output).
    output: Option<Progress>,
}

fn to_json<T: serde::Serialize>(v: &T) -> Result<serde_json::Value> {
    serde_json::to_value(v).map_err(|e| Error::Other(format!("saving a state: {e}")))
}

fn from_json<T: serde::de::DeserializeOwned>(v: serde_json::Value, who: &str) -> Result<T> {
    serde_json::from_value(v).map_err(|e| Error::Other(format!("{who} state: {e}")))
}

/// The fracture-network flow solver as a participant.
pub struct FluidParticipant {
    pub solver: FluidSolver,
    start: Option<(u64, fdem_fluid::FluidState)>,
    /// The solid's outputs at the start of the next window, when its apertures are ramped.
    ramp_from: Option<Exchange>,
}

impl FluidParticipant {
    pub fn new(model: &Model) -> Result<FluidParticipant> {
        Ok(FluidParticipant {
            solver: FluidSolver::new(model)?,
            start: None,
            ramp_from: None,
        })
    }
}

impl Participant for FluidParticipant {
    fn role(&self) -> Role {
        Role::Fluid
    }
    fn label(&self) -> String {
        format!("in-process fluid ({:?})", self.solver.options().scheme).to_lowercase()
    }
    fn set_inputs(&mut self, ex: &Exchange) -> Result<()> {
        self.solver
            .set_apertures(
                &ex.aperture_start,
                &ex.aperture_end,
                &ex.edge_length,
                &ex.broken,
            )
            .map_err(|e| Error::Other(format!("fluid: aperture input: {e}")))
    }
    fn interpolates_inputs(&self) -> bool {
        true
    }

    fn recovers(&self) -> bool {
        // A failed advance leaves a state the window's snapshot fully replaces.
        true
    }
    fn set_inputs_start(&mut self, start: &Exchange) -> Result<()> {
        self.ramp_from = Some(start.clone());
        Ok(())
    }
    fn advance(&mut self, w: &Window) -> Result<()> {
        if w.iteration == 0 {
            self.start = w.rerun.then(|| (w.index, self.solver.checkpoint()));
        } else {
            self.solver.restore(start_of(&self.start, w)?)?;
        }
        if let Some(s) = self.ramp_from.take() {
            self.solver
                .blend_conductance(
                    &s.aperture_start,
                    &s.aperture_end,
                    &s.edge_length,
                    &s.broken,
                )
                .map_err(|e| Error::Other(format!("fluid: window-start aperture input: {e}")))?;
        }
        self.solver.advance(w.t0, w.t1).map(|_| ())
    }
    fn get_outputs(&mut self, ex: &mut Exchange) -> Result<()> {
        ex.pressure.clone_from_slice(self.solver.pressure());
        Ok(())
    }
    fn save_state(&self) -> Result<serde_json::Value> {
        to_json(&self.solver.checkpoint())
    }
    fn load_state(&mut self, state: serde_json::Value) -> Result<()> {
        self.solver.restore(&from_json(state, "fluid")?)
    }
    fn diagnostics(&self) -> Diagnostics {
        Diagnostics {
            injection_pressure: Some(self.solver.injection_pressure()),
            injected_volume: Some(self.solver.injected_volume()),
            wetted_length: Some(self.solver.wetted_length()),
            ..Default::default()
        }
    }
}

/// The window contract of the trait: iteration 0 of a window keeps the state it starts from;
/// iteration k > 0 returns to that state first (an implicit re-run of the window).
fn start_of<'a, S>(start: &'a Option<(u64, S)>, w: &Window) -> Result<&'a S> {
    match start {
        Some((index, s)) if *index == w.index => Ok(s),
        _ => Err(Error::Other(format!(
            "iteration {} of window {} without its iteration 0",
            w.iteration, w.index
        ))),
    }
}
