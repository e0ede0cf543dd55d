//! fdem-scene: the scene file, the built-in mesher and Gmsh import, the FDEM discretisation,
//! the hydraulic network, VTU output and the verification report shape. Both solvers and the
//! coupler stand on this crate; it depends on neither.

pub mod discretisation;
pub mod error;
pub mod exchange;
pub mod geometry;
pub mod load;
pub mod mesh;
pub mod model;
pub mod network;
pub mod report;
pub mod resources;
pub mod scene;
pub mod vtu;

pub use discretisation::Discretisation;
pub use error::{Error, Result};
pub use load::{load, parse, LoadedScene};
pub use mesh::{Mesh, Quality};
pub use model::Model;
pub use network::Network;
pub use scene::Scene;
