//! The in-process participants: our solid and fluid libraries called directly (the default; no
//! FMU or process boundary).

use crate::participant::{Diagnostics, Exchange, Participant, Role, Window};
use fdem_fluid::FluidSolver;
use fdem_scene::scene::TimeStep;
use fdem_scene::{Error, Model, Network, Result};
use fdem_solid::{Apertures, SolidSolver};
use std::path::{Path, PathBuf};

/// The FDEM solid solver as a participant.
pub struct SolidParticipant {
    pub solver: SolidSolver,
    network: Network,
    /// `[solid] dt`: `None` = automatic (safety × coupled critical step).
    fixed_dt: Option<f64>,
    safety: f64,
    /// K_w and δ₀ of the scene's fluid (the pressure stiffening of the faces), if any.
    fluid: Option<(f64, f64)>,
    apertures: Apertures,
    writer: Option<fdem_solid::output::Writer>,
}

impl SolidParticipant {
    pub fn new(model: &Model, threads: usize) -> Result<SolidParticipant> {
        let mut solver = SolidSolver::new(model)?;
        solver.set_threads(threads)?;
        let scene = &model.scene.scene;
        let solid = scene.solid.as_ref();
        Ok(SolidParticipant {
            solver,
            network: model.network.clone(),
            fixed_dt: match solid.map(|s| s.dt) {
                Some(TimeStep::Fixed(dt)) => Some(dt),
                _ => None,
            },
            safety: solid.map(|s| s.dt_safety).unwrap_or(0.9),
            fluid: scene
                .fluid
                .as_ref()
                .map(|f| (f.bulk_modulus, f.initial_aperture)),
            apertures: Apertures::default(),
            writer: None,
        })
    }

    /// The normal stiffness the pressurised fluid adds at each hydraulic node, N/m (DESIGN §7):
    /// k_f = K_w L² / V with L half the length of the node's broken edges whose two ends carry
    /// pressure (saturated) and V their half volume (mean aperture, floored at δ₀, × length).
    /// It bounds the coupled explicit step from the exchanged arrays alone, so a replay of the
    /// solid takes the same steps.
    fn fluid_stiffness(&self, ex: &Exchange) -> Vec<f64> {
        let n = self.network.n_nodes();
        let Some((kw, d0)) = self.fluid else {
            return vec![0.0; n];
        };
        let (mut len, mut vol) = (vec![0.0; n], vec![0.0; n]);
        for (e, &[a, b]) in self.network.edge_nodes.iter().enumerate() {
            let (a, b) = (a as usize, b as usize);
            if !ex.broken[e] || ex.pressure[a] <= 0.0 || ex.pressure[b] <= 0.0 {
                continue;
            }
            let l = ex.edge_length[e];
            let v = 0.5 * (ex.aperture_start[e].max(d0) + ex.aperture_end[e].max(d0)) * l;
            for i in [a, b] {
                len[i] += 0.5 * l;
                vol[i] += 0.5 * v;
            }
        }
        len.iter()
            .zip(&vol)
            .map(|(&l, &v)| if v > 0.0 { kw * l * l / v } else { 0.0 })
            .collect()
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
        let critical = self.solver.critical_step_with(&self.fluid_stiffness(ex))?;
        let dt = match self.fixed_dt {
            Some(dt) if dt > critical => {
                return Err(Error::Other(format!(
                    "solid.dt = {dt:e} s exceeds the coupled critical step {critical:e} s: the pressurised fluid stiffens the fracture faces (k_f = K_w L²/V, DESIGN §7) and the explicit solid would diverge. Cure: solid.dt = \"auto\", a smaller fixed dt, or implicit coupling"
                )))
            }
            Some(dt) => dt,
            None => self.safety * critical,
        };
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

    fn advance(&mut self, w: &Window) -> Result<()> {
        self.solver.advance(w.steps)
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

    fn write_fields(&mut self, dir: &Path) -> Result<Vec<PathBuf>> {
        if self.writer.is_none() {
            self.writer = Some(fdem_solid::output::Writer::new(dir)?);
        }
        match &mut self.writer {
            Some(w) => w.write(&self.solver),
            None => Ok(vec![]),
        }
    }
}

/// The fracture-network flow solver as a participant.
pub struct FluidParticipant {
    pub solver: FluidSolver,
}

impl FluidParticipant {
    pub fn new(model: &Model) -> Result<FluidParticipant> {
        Ok(FluidParticipant {
            solver: FluidSolver::new(model)?,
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
    fn advance(&mut self, w: &Window) -> Result<()> {
        self.solver.advance(w.t0, w.t1).map(|_| ())
    }
    fn get_outputs(&mut self, ex: &mut Exchange) -> Result<()> {
        ex.pressure.clone_from_slice(self.solver.pressure());
        Ok(())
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
