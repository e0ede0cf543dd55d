//! Settings, the restorable state and the per-window counters of the [`crate::FluidSolver`].

use fdem_scene::scene::{FluidScheme, Scene};

/// Numerical settings (from the scene's `[fluid]`, adjustable before a run).
#[derive(Debug, Clone, PartialEq)]
pub struct Options {
    pub scheme: FluidScheme,
    /// Explicit: fraction of the critical step of eq. 15 used for sub-steps. The scene limits it
    /// to (0, 1]; values above 1 are accepted here only to exercise divergence detection.
    pub safety: f64,
    /// Fluid step, s. Explicit: an upper bound on the sub-step (0 = safety × critical).
    /// Implicit: the step (0 = one step per sync window); windows are cut into equal steps.
    pub dt: f64,
    /// Explicit: most sub-steps allowed in one window before the run stops with advice to
    /// switch to the implicit scheme.
    pub max_substeps: u64,
    /// Implicit: tolerance of the pressure solve, relative to the largest pressure: the solve
    /// stops when every residual, as the pressure error it causes (K_w r_i / V_i), is below it.
    pub solver_tolerance: f64,
    /// Implicit: most active-set passes (re-solves) per step while cells change between
    /// saturated and unsaturated.
    pub max_active_set_passes: usize,
}

impl Options {
    pub fn from_scene(scene: &Scene) -> Options {
        let f = scene.fluid.as_ref();
        Options {
            scheme: f.map(|f| f.scheme).unwrap_or_default(),
            safety: f.map(|f| f.safety).unwrap_or(0.5),
            dt: f.map(|f| f.dt).unwrap_or(0.0),
            max_substeps: 5_000_000,
            solver_tolerance: 1e-10,
            max_active_set_passes: 8,
        }
    }
}

/// A restorable snapshot of the solver's evolving state (for implicit coupling and FMU state;
/// serialisable with serde — use an exact float format, e.g. serde_json with its
/// `float_roundtrip` feature, for a bit-identical restore).
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct FluidState {
    pub time: f64,
    /// Fill per cell.
    pub m: Vec<f64>,
    /// Cell volume the fill refers to, m² (0 = not wet).
    pub v_ref: Vec<f64>,
    pub injected: f64,
    /// An advance has run. Until then the fill is the initial condition and refers to whatever
    /// geometry is set when the first window starts (no −ΔV/V_m dilution before it).
    pub started: bool,
}

/// Counters of the last [`FluidSolver::advance`] call.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct WindowStats {
    /// Explicit sub-steps or implicit steps taken.
    pub steps: u64,
    /// Sparse solves (implicit; active-set passes included).
    pub solves: u64,
    /// PCG iterations summed over the solves.
    pub iterations: u64,
    /// Explicit critical step of eq. 15 at the window's geometry, s (∞ without flow).
    pub critical_dt: f64,
    /// Step used, s.
    pub dt: f64,
}
