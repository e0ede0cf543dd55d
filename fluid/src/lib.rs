//! fdem-fluid: fracture-network flow (paper §3, DESIGN §6) — the cubic law on hydraulic edges
//! with the equivalent aperture of eq. 19, saturation (eqs. 12–13), pressure (eq. 14), gravity
//! (eq. 10), an explicit scheme with the critical step of eq. 15 and sub-cycling, and an
//! implicit backward-Euler scheme with a sparse solve per step.
//!
//! The coupler drives a [`FluidSolver`] through the coupling interface of DESIGN §7:
//! [`FluidSolver::set_apertures`] (solid → fluid), [`FluidSolver::advance`] for one sync window,
//! [`FluidSolver::pressure`] (fluid → solid). See `docs/fluid.md`.

pub mod analytic;
pub mod bc;
pub mod bench;
mod explicit;
pub mod flux;
mod implicit;
pub mod network_state;
pub mod options;
pub mod output;
pub mod physics;
pub mod rigid;
pub mod run;
pub mod serve;
pub mod solver;
pub mod sparse;
pub mod topology;
pub mod verify;

pub use physics::Params;
pub use rigid::{rigid_apertures, Apertures};
pub use solver::{FluidSolver, FluidState, Options, WindowStats};

use fdem_scene::report::Case;

/// Verification cases of this crate for `fdem verify`.
pub fn verify_cases() -> Vec<Case> {
    vec![Case { name: "flow1d", about: "paper §5.1: unsteady flow in one rigid fracture vs the series solution, h = 0.1/0.05/0.02, explicit and implicit", run: verify::flow1d }]
}

/// Benchmark cases of this crate for `fdem bench`.
pub fn bench_cases() -> Vec<Case> {
    vec![Case {
        name: "fluid",
        about:
            "node-updates/s, explicit vs implicit, on lattice and chain networks of 1k, 10k and 100k edges",
        run: bench::fluid,
    }]
}
