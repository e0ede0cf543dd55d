//! The fluid FMU's model: the fracture-network flow solver with the fluid half of the coupling
//! interface (DESIGN §7). Inputs `aperture_start`, `aperture_end`, `edge_length`, `broken`
//! (n_edges); outputs `pressure` (n_nodes), `injection_pressure`, `injected_volume`,
//! `wetted_length`. fmi3DoStep(t, h) hands the inputs over and advances the flow over
//! [t, t + h].

use crate::vars::{var, Causality, Dim, Kind, Var};
use crate::{Inputs, Model};
use fdem_fluid::{FluidSolver, FluidState};

pub const VR_APERTURE_START: u32 = 10;
pub const VR_APERTURE_END: u32 = 11;
pub const VR_EDGE_LENGTH: u32 = 12;
pub const VR_BROKEN: u32 = 13;
pub const VR_PRESSURE: u32 = 20;
pub const VR_INJECTION_PRESSURE: u32 = 30;
pub const VR_INJECTED_VOLUME: u32 = 31;
pub const VR_WETTED_LENGTH: u32 = 32;

/// The fluid side of DESIGN §7 (shared with the lumped model, [`crate::lumped`]).
pub(crate) static VARS: &[Var] = &[
    var(
        "aperture_start",
        VR_APERTURE_START,
        Kind::Float64,
        Causality::Input,
        Dim::Edges,
        Some("m"),
        "Aperture at each edge's first node (0 on intact joints)",
    ),
    var(
        "aperture_end",
        VR_APERTURE_END,
        Kind::Float64,
        Causality::Input,
        Dim::Edges,
        Some("m"),
        "Aperture at each edge's second node (0 on intact joints)",
    ),
    var(
        "edge_length",
        VR_EDGE_LENGTH,
        Kind::Float64,
        Causality::Input,
        Dim::Edges,
        Some("m"),
        "Current length of broken edges and wells; 0 on intact joints",
    ),
    var(
        "broken",
        VR_BROKEN,
        Kind::Boolean,
        Causality::Input,
        Dim::Edges,
        None,
        "Edge open to flow",
    ),
    var(
        "pressure",
        VR_PRESSURE,
        Kind::Float64,
        Causality::Output,
        Dim::Nodes,
        Some("Pa"),
        "Fluid pressure at each hydraulic node (gauge)",
    ),
    var(
        "injection_pressure",
        VR_INJECTION_PRESSURE,
        Kind::Float64,
        Causality::Output,
        Dim::Scalar,
        Some("Pa"),
        "Pressure at the first injection",
    ),
    var(
        "injected_volume",
        VR_INJECTED_VOLUME,
        Kind::Float64,
        Causality::Output,
        Dim::Scalar,
        Some("m2"),
        "Volume injected since the start, per unit thickness",
    ),
    var(
        "wetted_length",
        VR_WETTED_LENGTH,
        Kind::Float64,
        Causality::Output,
        Dim::Scalar,
        Some("m"),
        "Total length of the wet edges",
    ),
];

pub struct FluidModel {
    solver: FluidSolver,
}

impl FluidModel {
    fn hand_over(&mut self, inputs: &Inputs) -> Result<(), String> {
        self.solver
            .set_apertures(
                inputs.f64(VR_APERTURE_START),
                inputs.f64(VR_APERTURE_END),
                inputs.f64(VR_EDGE_LENGTH),
                inputs.bool(VR_BROKEN),
            )
            .map_err(|e| format!("aperture input: {e}"))
    }
}

impl Model for FluidModel {
    const ID: &'static str = "fluid";
    const TOKEN: &'static str = "{fdem-fluid-fmu-3.0-v1}";
    const DESCRIPTION: &'static str =
        "fdem fracture-network flow (cubic law): apertures in, pressure out (DESIGN 7)";
    type State = FluidState;

    fn variables() -> &'static [Var] {
        VARS
    }

    fn build(scene: &std::path::Path) -> Result<Self, String> {
        let model = fdem_scene::Model::load(scene).map_err(|e| e.to_string())?;
        if model.scene.scene.fluid.is_none() {
            return Err(format!(
                "{}: the scene has no [fluid] section",
                scene.display()
            ));
        }
        Ok(FluidModel {
            solver: FluidSolver::new(&model).map_err(|e| e.to_string())?,
        })
    }

    fn sizes(&self) -> (u64, u64) {
        let n = self.solver.network();
        (n.n_edges() as u64, n.n_nodes() as u64)
    }

    fn do_step(&mut self, inputs: &Inputs, t: f64, h: f64) -> Result<(), String> {
        self.hand_over(inputs)?;
        self.solver
            .advance(t, t + h)
            .map(|_| ())
            .map_err(|e| e.to_string())
    }

    fn get_f64(&mut self, vr: u32, _inputs: &Inputs, out: &mut [f64]) -> Result<(), String> {
        match vr {
            VR_PRESSURE => out.copy_from_slice(self.solver.pressure()),
            VR_INJECTION_PRESSURE => out[0] = self.solver.injection_pressure(),
            VR_INJECTED_VOLUME => out[0] = self.solver.injected_volume(),
            VR_WETTED_LENGTH => out[0] = self.solver.wetted_length(),
            _ => return Err(format!("no Float64 output {vr}")),
        }
        Ok(())
    }

    fn state(&self) -> FluidState {
        self.solver.checkpoint()
    }

    fn set_state(
        &mut self,
        s: &FluidState,
        inputs: &Inputs,
        _before: &Inputs,
    ) -> Result<(), String> {
        // The geometry in force when the state was saved is that of its inputs; hand them over
        // first so the restored outputs are the saved instance's (a state saved before any
        // input was set keeps the geometry of the start).
        let _ = self.hand_over(inputs);
        self.solver.restore(s).map_err(|e| e.to_string())
    }
}
