//! fdem-fmu: the FMI 3.0 co-simulation layer shared by `solid.fmu` and `fluid.fmu` (DESIGN §8).
//!
//! The C ABI is written by hand: [`export_fmi3!`] expands, in each FMU's cdylib (`fmu/solid`,
//! `fmu/fluid`), to every fmi3* symbol; the bodies call [`abi`], which catches panics, checks
//! the lifecycle state, the value references and nValues, and logs through the importer's
//! callback. One variable table per model ([`vars`]) drives both the get/set dispatch and
//! `modelDescription.xml` ([`vars::model_description`]); [`package`] writes the `.fmu` zips
//! (`fdem fmu SCENE --out DIR`).

pub mod abi;
mod exports;
pub mod fluid;
pub mod header_check;
pub mod lumped;
pub mod package;
pub mod solid;
pub mod types;
pub mod vars;

pub use vars::{Causality, Dim, Kind, Var};

/// Input values held by the FMU layer (part of the FMU state): Float64 and Boolean input
/// arrays by value reference.
#[derive(Debug, Clone, Default, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct Inputs {
    pub f64: std::collections::BTreeMap<u32, Vec<f64>>,
    pub bool: std::collections::BTreeMap<u32, Vec<bool>>,
}

impl Inputs {
    pub fn f64(&self, vr: u32) -> &[f64] {
        self.f64.get(&vr).map(|v| v.as_slice()).unwrap_or(&[])
    }
    pub fn bool(&self, vr: u32) -> &[bool] {
        self.bool.get(&vr).map(|v| v.as_slice()).unwrap_or(&[])
    }
}

/// One model behind an FMU.
pub trait Model: Sized + 'static {
    /// modelIdentifier = the library's name (`<id>.so`).
    const ID: &'static str;
    const TOKEN: &'static str;
    const DESCRIPTION: &'static str;
    /// The evolving state (FMU state; serialised with serde_json, exact floats).
    type State: Clone + serde::Serialize + serde::de::DeserializeOwned;
    /// The model's variables (value references ≥ 10; 0–3 are the layer's: time, n_edges,
    /// n_nodes, scene).
    fn variables() -> &'static [Var];
    /// Builds the model from a scene file.
    fn build(scene: &std::path::Path) -> Result<Self, String>;
    /// (n_edges, n_nodes) of the scene's hydraulic network.
    fn sizes(&self) -> (u64, u64);
    /// Advances from `t` by `h`, s, with the inputs.
    fn do_step(&mut self, inputs: &Inputs, t: f64, h: f64) -> Result<(), String>;
    /// Output values of a Float64 / UInt64 / Boolean variable (`out` has its element count).
    fn get_f64(&mut self, vr: u32, inputs: &Inputs, out: &mut [f64]) -> Result<(), String>;
    /// UInt64 / Boolean outputs (none by default).
    fn get_u64(&mut self, vr: u32, _out: &mut [u64]) -> Result<(), String> {
        Err(format!("no UInt64 output {vr}"))
    }
    fn get_bool(&mut self, vr: u32, _out: &mut [bool]) -> Result<(), String> {
        Err(format!("no Boolean output {vr}"))
    }
    fn state(&self) -> Self::State;
    /// Restores a state; `inputs` are the inputs saved with it (already in force), `before` the
    /// inputs in force before the restore (for flags that say how to restore, set just before
    /// fmi3SetFMUState).
    fn set_state(
        &mut self,
        s: &Self::State,
        inputs: &Inputs,
        before: &Inputs,
    ) -> Result<(), String>;
    /// Whether [`Model::State`] can be serialised faithfully (else an error naming why).
    fn serializable(&self) -> Result<(), String> {
        Ok(())
    }
}
