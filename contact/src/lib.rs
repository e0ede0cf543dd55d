//! fdem-contact: contact between triangles for contact mode "full" (DESIGN §5, paper §2.3).
//!
//! - [`nbs`]: binning detection in the spirit of Munjiza's No Binary Search: cells sized to the
//!   largest triangle plus a buffer, linked lists per cell, re-detection only when some node has
//!   moved more than half the buffer since the last detection; O(N) time and memory.
//! - [`potential`]: the potential-function contact force between two triangles (paper eqs. 3–4):
//!   a distributed penalty over their overlap, written as a boundary integral of each triangle's
//!   potential along the other's edges, so it depends only on the current positions.
//! - [`friction`]: Coulomb friction on the accumulated tangential slip of each contacting pair.
//!
//! Everything is deterministic: pairs come out in a fixed order, per-pair forces are computed in
//! parallel into their own slots and scattered to nodes in pair order.

pub mod bench;
pub mod forces;
pub mod friction;
pub mod nbs;
pub mod potential;

pub use bench::bench_cases;
pub use forces::{contact_forces, ContactStats};
pub use friction::{FrictionState, PairSlip};
pub use nbs::{Detector, DetectorState};
pub use potential::{pair_force, PairForce};

/// Contact law parameters.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ContactLaw {
    /// Normal penalty p_n, Pa (force per unit overlap area per unit thickness, per unit of potential).
    pub penalty: f64,
    /// Coulomb friction coefficient tan φ, –.
    pub friction: f64,
    /// Tangential stiffness of the slip spring, N/m per unit thickness.
    pub shear_stiffness: f64,
}
