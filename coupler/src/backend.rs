//! Which implementation takes each side of a run: the in-process library (default), an
//! external process (`--fluid-exec`, docs/external.md) or an FMU (`--solid-fmu`,
//! `--fluid-fmu`). `fdem run` and `fdem replay` build their participants here.

use crate::external::ExternalParticipant;
use crate::fmu::FmuParticipant;
use crate::inprocess::{FluidParticipant, SolidParticipant};
use crate::participant::{Participant, Role};
use fdem_scene::{Error, Model, Result};
use std::path::{Path, PathBuf};

/// The implementation behind one side.
#[derive(Debug, Clone, Default, PartialEq)]
pub enum Backend {
    #[default]
    InProcess,
    /// A shell command speaking the `fdem_external` protocol.
    Exec(String),
    /// An FMI 3.0 co-simulation FMU (.fmu or unpacked directory).
    Fmu(PathBuf),
}

impl Backend {
    /// `--fluid-exec` / `--solid-fmu` / `--fluid-fmu` style options; at most one may be given.
    pub fn from_options(exec: Option<String>, fmu: Option<PathBuf>, role: Role) -> Result<Backend> {
        match (exec, fmu) {
            (Some(_), Some(_)) => Err(Error::Other(format!(
                "the {} is either an external process or an FMU, not both",
                role.name()
            ))),
            (Some(c), None) => Ok(Backend::Exec(c)),
            (None, Some(p)) => Ok(Backend::Fmu(p)),
            (None, None) => Ok(Backend::InProcess),
        }
    }
}

/// Where the participants of `model` find their scene and network files.
pub struct Files<'a> {
    /// The scene file (made absolute for processes and FMUs).
    pub scene: &'a Path,
    /// `network.json` of the run (for external processes).
    pub network: &'a Path,
}

/// Builds the `role` side of `model` with `backend`. The in-process solid prints the solver's
/// warnings.
pub fn participant(
    role: Role,
    backend: &Backend,
    model: &Model,
    files: &Files,
    threads: usize,
) -> Result<Box<dyn Participant>> {
    let sizes = (model.network.n_edges(), model.network.n_nodes());
    Ok(match backend {
        Backend::InProcess => match role {
            Role::Solid => {
                let s = SolidParticipant::new(model, threads)?;
                for w in &s.solver.warnings {
                    eprintln!("fdem: warning: {w}");
                }
                Box::new(s)
            }
            Role::Fluid => Box::new(FluidParticipant::new(model)?),
        },
        Backend::Exec(cmd) => Box::new(ExternalParticipant::spawn(
            cmd,
            role,
            &absolute(files.scene)?,
            &absolute(files.network)?,
            sizes.1,
            sizes.0,
        )?),
        Backend::Fmu(path) => {
            if threads > 0 && std::env::var_os("RAYON_NUM_THREADS").is_none() {
                // An FMU has no thread-count parameter in FMI; ours run rayon's global pool,
                // which reads this variable when the FMU first computes (after this).
                std::env::set_var("RAYON_NUM_THREADS", threads.to_string());
            }
            Box::new(FmuParticipant::open(path, role, files.scene, sizes)?)
        }
    })
}

fn absolute(p: &Path) -> Result<PathBuf> {
    std::fs::canonicalize(p).map_err(|e| Error::io(p, e))
}
