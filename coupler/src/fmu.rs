//! FMU participants: a solid or a fluid behind the FMI 3.0 co-simulation interface
//! (`fdem run --solid-fmu A --fluid-fmu B`). Any FMU with the variables of DESIGN §7 can take
//! a side; ours (`fdem fmu SCENE`) give results bit-identical to the in-process participants.
//!
//! Solid FMU: input `pressure` (n_nodes), outputs `aperture_start`, `aperture_end`,
//! `edge_length` (Float64, n_edges), `broken` (Boolean, n_edges), `dt` (s); optional input
//! `dt_in` (the window's step, so that implicit re-runs keep it), optional outputs
//! `kinetic_energy`, `n_broken`; optional input `keep_broken` (set for implicit coupling:
//! joints broken in one iteration of a window stay broken in its re-runs). Fluid FMU: the apertures, lengths and broken flags in,
//! `pressure` out; optional `injection_pressure`, `injected_volume`, `wetted_length`.
//! An FMU with a String parameter `scene` is given the run's scene file, so both sides see the
//! same scene whatever the FMU embeds. Implicit coupling saves and restores the FMU state
//! (fmi3GetFMUState / fmi3SetFMUState).

use crate::participant::{Diagnostics, Exchange, Participant, Role, Window};
use fdem_fmu_host::{Fmu, Instance};
use fdem_scene::{Error, Result};
use std::path::Path;
use std::sync::Arc;

/// Value references of the variables one side uses (`None` = optional and absent).
struct Refs {
    /// Float64 edge arrays of the solid's outputs / the fluid's inputs, in the order
    /// aperture_start, aperture_end, edge_length.
    edge_f64: [u32; 3],
    broken: u32,
    pressure: u32,
    dt: Option<u32>,
    dt_in: Option<u32>,
    keep_broken: Option<u32>,
    scalars: Vec<(Scalar, u32)>,
}

/// Optional scalar diagnostics.
#[derive(Clone, Copy)]
enum Scalar {
    KineticEnergy,
    NBroken,
    InjectionPressure,
    InjectedVolume,
    WettedLength,
}

/// A participant running an FMU instance.
pub struct FmuParticipant {
    role: Role,
    inst: Instance,
    refs: Refs,
    /// The inputs last set, re-applied after a state restore (an FMU state holds the inputs
    /// it was saved with); kept only once a state was saved (implicit coupling).
    inputs: Option<Box<Exchange>>,
    /// (n_edges, n_nodes) of the network.
    sizes: (usize, usize),
    dt: f64,
    /// The window whose start state is saved in the instance.
    saved: Option<u64>,
    diag: Diagnostics,
}

impl FmuParticipant {
    /// Opens `path` (.fmu or unpacked directory) as the `role` side of a run of `scene` with
    /// `sizes` = (n_edges, n_nodes) of its network.
    pub fn open(
        path: &Path,
        role: Role,
        scene: &Path,
        sizes: (usize, usize),
    ) -> Result<FmuParticipant> {
        let err = |e: String| Error::Other(format!("{} FMU: {e}", role.name()));
        let fmu = Arc::new(Fmu::open(path).map_err(err)?);
        let md = &fmu.description;
        let vr = |name: &str, kind: &str, causality: &str| {
            md.variable(name, kind, causality)
                .map(|v| v.value_reference)
                .map_err(err)
        };
        let opt = |name: &str, kind: &str, causality: &str| {
            md.variables
                .get(name)
                .filter(|v| v.kind == kind && v.causality == causality)
                .map(|v| v.value_reference)
        };
        let (edge, node) = match role {
            Role::Solid => ("output", "input"),
            Role::Fluid => ("input", "output"),
        };
        let mut scalars = vec![];
        let names: &[(&str, &str, Scalar)] = match role {
            Role::Solid => &[
                ("kinetic_energy", "Float64", Scalar::KineticEnergy),
                ("n_broken", "UInt64", Scalar::NBroken),
            ],
            Role::Fluid => &[
                ("injection_pressure", "Float64", Scalar::InjectionPressure),
                ("injected_volume", "Float64", Scalar::InjectedVolume),
                ("wetted_length", "Float64", Scalar::WettedLength),
            ],
        };
        for &(name, kind, s) in names {
            if let Some(r) = opt(name, kind, "output") {
                scalars.push((s, r));
            }
        }
        let refs = Refs {
            edge_f64: [
                vr("aperture_start", "Float64", edge)?,
                vr("aperture_end", "Float64", edge)?,
                vr("edge_length", "Float64", edge)?,
            ],
            broken: vr("broken", "Boolean", edge)?,
            pressure: vr("pressure", "Float64", node)?,
            dt: match role {
                Role::Solid => Some(vr("dt", "Float64", "output")?),
                Role::Fluid => None,
            },
            dt_in: opt("dt_in", "Float64", "input"),
            keep_broken: opt("keep_broken", "Boolean", "input"),
            scalars,
        };
        let scene_param = opt("scene", "String", "parameter");
        let structural = [
            opt("n_edges", "UInt64", "structuralParameter"),
            opt("n_nodes", "UInt64", "structuralParameter"),
        ];
        let mut inst = Instance::new(fmu, role.name()).map_err(err)?;
        if let Some(r) = scene_param {
            let abs = std::fs::canonicalize(scene).unwrap_or_else(|_| scene.to_path_buf());
            inst.set_string(r, &abs.to_string_lossy()).map_err(err)?;
        }
        inst.initialise(0.0).map_err(err)?;
        for (r, (what, n)) in structural
            .iter()
            .zip([("n_edges", sizes.0), ("n_nodes", sizes.1)])
        {
            if let Some(r) = r {
                let mut v = [0u64];
                inst.get_u64(*r, &mut v).map_err(err)?;
                if v[0] != n as u64 {
                    return Err(err(format!(
                        "{} has {what} = {}, but the scene's network has {n} (was it built for another scene? rebuild it with `fdem fmu SCENE`)",
                        path.display(),
                        v[0]
                    )));
                }
            }
        }
        let mut p = FmuParticipant {
            role,
            inst,
            refs,
            inputs: None,
            sizes,
            dt: 0.0,
            saved: None,
            diag: Diagnostics::default(),
        };
        p.read_scalars()?;
        Ok(p)
    }

    fn err(&self, e: String) -> Error {
        Error::Other(format!("{} FMU: {e}", self.role.name()))
    }

    /// Hands the inputs of this side from `ex` to the instance.
    fn push_inputs(&mut self, ex: &Exchange) -> Result<()> {
        let r = match self.role {
            Role::Solid => {
                let mut r = self.inst.set_f64(self.refs.pressure, &ex.pressure);
                if let (Ok(()), Some(v)) = (&r, self.refs.dt_in) {
                    r = self.inst.set_f64(v, &[self.dt]);
                }
                r
            }
            Role::Fluid => {
                let arrays = [&ex.aperture_start, &ex.aperture_end, &ex.edge_length];
                let mut r = Ok(());
                for (v, a) in self.refs.edge_f64.iter().zip(arrays) {
                    r = r.and_then(|_| self.inst.set_f64(*v, a));
                }
                r.and_then(|_| self.inst.set_bool(self.refs.broken, &ex.broken))
            }
        };
        r.map_err(|e| self.err(e))
    }

    /// The inputs in force, read back from the instance (FMI 3.0 allows getting inputs).
    fn current_inputs(&mut self) -> Result<Exchange> {
        let mut ex = Exchange::default();
        let r = match self.role {
            Role::Solid => {
                ex.pressure = vec![0.0; self.sizes.1];
                self.inst.get_f64(self.refs.pressure, &mut ex.pressure)
            }
            Role::Fluid => {
                ex = Exchange::sized(self.sizes.0, 0);
                self.get_edge_arrays(&mut ex)
            }
        };
        r.map_err(|e| self.err(e))?;
        Ok(ex)
    }

    /// The edge arrays (the solid's outputs, the fluid's inputs) into `ex`.
    fn get_edge_arrays(&mut self, ex: &mut Exchange) -> std::result::Result<(), String> {
        let [a, b, l] = self.refs.edge_f64;
        self.inst.get_f64(a, &mut ex.aperture_start)?;
        self.inst.get_f64(b, &mut ex.aperture_end)?;
        self.inst.get_f64(l, &mut ex.edge_length)?;
        self.inst.get_bool(self.refs.broken, &mut ex.broken)
    }

    fn read_scalars(&mut self) -> Result<()> {
        for &(s, r) in &self.refs.scalars {
            let mut f = [0.0];
            let mut u = [0u64];
            let res = match s {
                Scalar::NBroken => self.inst.get_u64(r, &mut u),
                _ => self.inst.get_f64(r, &mut f),
            };
            res.map_err(|e| Error::Other(format!("{} FMU: {e}", self.role.name())))?;
            match s {
                Scalar::KineticEnergy => self.diag.kinetic_energy = Some(f[0]),
                Scalar::NBroken => self.diag.broken = Some(u[0]),
                Scalar::InjectionPressure => self.diag.injection_pressure = Some(f[0]),
                Scalar::InjectedVolume => self.diag.injected_volume = Some(f[0]),
                Scalar::WettedLength => self.diag.wetted_length = Some(f[0]),
            }
        }
        Ok(())
    }
}

impl Participant for FmuParticipant {
    fn can_rerun(&self) -> bool {
        self.inst.fmu().description.can_get_and_set_fmu_state
    }

    fn role(&self) -> Role {
        self.role
    }

    fn label(&self) -> String {
        format!(
            "{} FMU {} ({})",
            self.role.name(),
            self.inst.fmu().origin.display(),
            self.inst.fmu().description.model_name
        )
    }

    /// The rule's step for the current state and pressure, read from the FMU's `dt` output
    /// (the pressure is set first: it stiffens the fracture faces).
    fn step(&mut self, ex: &Exchange) -> Result<Option<f64>> {
        let Some(vr) = self.refs.dt else {
            return Ok(None);
        };
        self.dt = 0.0;
        self.push_inputs(ex)?;
        let mut dt = [0.0f64];
        self.inst.get_f64(vr, &mut dt).map_err(|e| self.err(e))?;
        if !(dt[0] > 0.0 && dt[0].is_finite()) {
            return Err(self.err(format!("output dt = {} s is not a positive step", dt[0])));
        }
        self.dt = dt[0];
        Ok(Some(dt[0]))
    }

    fn set_inputs(&mut self, ex: &Exchange) -> Result<()> {
        if let Some(kept) = self.inputs.as_mut() {
            match self.role {
                Role::Solid => kept.pressure.clone_from(&ex.pressure),
                Role::Fluid => {
                    kept.aperture_start.clone_from(&ex.aperture_start);
                    kept.aperture_end.clone_from(&ex.aperture_end);
                    kept.edge_length.clone_from(&ex.edge_length);
                    kept.broken.clone_from(&ex.broken);
                }
            }
        }
        self.push_inputs(ex)
    }

    fn advance(&mut self, w: &Window) -> Result<()> {
        if let (Some(v), true) = (self.refs.keep_broken, w.rerun) {
            // As the in-process solid: damage is irreversible across implicit re-runs, and a
            // window run again shorter (adaptive windows) restores every joint on its first
            // pass. The solid FMU reads it when fmi3SetFMUState is called.
            self.inst
                .set_bool(v, &[w.keep_breaks])
                .map_err(|e| self.err(e))?;
        }
        if w.iteration == 0 {
            if w.rerun {
                self.inst.save_state().map_err(|e| self.err(e))?;
                self.saved = Some(w.index);
                if self.inputs.is_none() {
                    // This window's inputs are in force: the next re-run needs them.
                    self.inputs = Some(Box::new(self.current_inputs()?));
                }
            }
        } else {
            if self.saved != Some(w.index) {
                return Err(self.err(format!(
                    "iteration {} of window {} without its iteration 0",
                    w.iteration, w.index
                )));
            }
            self.inst.restore_state().map_err(|e| self.err(e))?;
            let kept = self
                .inputs
                .take()
                .ok_or_else(|| self.err("no inputs kept".into()))?;
            let r = self.push_inputs(&kept);
            self.inputs = Some(kept);
            r?;
        }
        self.inst
            .do_step(w.t0, w.t1 - w.t0)
            .map_err(|e| self.err(e))?;
        self.read_scalars()
    }

    fn get_outputs(&mut self, ex: &mut Exchange) -> Result<()> {
        let r = match self.role {
            Role::Solid => self.get_edge_arrays(ex),
            Role::Fluid => self.inst.get_f64(self.refs.pressure, &mut ex.pressure),
        };
        r.map_err(|e| self.err(e))
    }

    fn diagnostics(&self) -> Diagnostics {
        self.diag
    }
}
