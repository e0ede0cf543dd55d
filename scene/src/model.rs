//! A scene brought to the point where solvers can start: mesh, discretisation, network.

use crate::discretisation::Discretisation;
use crate::error::Result;
use crate::load::LoadedScene;
use crate::mesh::{mesh_scene, Mesh};
use crate::network::Network;

/// Everything both solvers derive from a scene. Building it is deterministic, so the solid and
/// the fluid (in one process or in two FMUs) agree on every index.
#[derive(Debug, Clone)]
pub struct Model {
    pub scene: LoadedScene,
    pub mesh: Mesh,
    pub disc: Discretisation,
    pub network: Network,
}

impl Model {
    pub fn build(scene: LoadedScene) -> Result<Model> {
        let mesh = mesh_scene(&scene)?;
        let disc = Discretisation::build(&mesh, &scene.scene);
        let network = Network::build(&mesh, &disc, &scene.scene);
        Ok(Model {
            scene,
            mesh,
            disc,
            network,
        })
    }

    /// Loads a scene file and builds its model.
    pub fn load(path: impl AsRef<std::path::Path>) -> Result<Model> {
        Model::build(crate::load::load(path)?)
    }
}
