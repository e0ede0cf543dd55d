//! fdem-solid: the FDEM solid solver (paper §2, DESIGN §5).
//!
//! Constant-strain finite-strain triangles ([`triangle`]), lumped masses, explicit central
//! differences with mass-proportional damping ([`solver`]), Munjiza's cohesive joints with
//! Mohr–Coulomb shear, residual friction and mixed-mode failure ([`joint`],
//! [`joint_element`]), boundary conditions and pressurised holes ([`boundary`]), in-situ stress
//! (prestress or relaxation, in [`solver::SolidSolver::new`]), fluid-pressure loading of broken
//! joints (eqs. 16–18), the apertures of the coupling interface (DESIGN §7) and the critical
//! time step ([`timestep`]). Stresses are tension-positive; units SI, per unit thickness.
//!
//! ```no_run
//! let model = fdem_scene::Model::load("scenes/lame.toml")?;
//! let mut solid = fdem_solid::SolidSolver::new(&model)?;
//! solid.set_pressure(&vec![0.0; model.network.n_nodes()])?;
//! solid.advance(1000)?;
//! let a = solid.apertures();
//! assert_eq!(a.start.len(), model.network.n_edges());
//! # Ok::<(), fdem_scene::Error>(())
//! ```

pub mod bench;
pub mod boundary;
pub mod contact;
pub mod coupled_step;
pub mod gather;
pub mod joint;
pub mod joint_element;
pub mod material;
pub mod ordering;
pub mod output;
pub mod solver;
pub mod timestep;
pub mod triangle;
pub mod verify;

pub use solver::{Apertures, Snapshot, SolidSolver};

/// The `fdem verify` cases of the solid.
pub fn verify_cases() -> Vec<fdem_scene::report::Case> {
    verify::cases()
}

/// The `fdem bench` cases of the solid.
pub fn bench_cases() -> Vec<fdem_scene::report::Case> {
    bench::cases()
}
