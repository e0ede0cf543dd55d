//! The scene file: one TOML file describes a run (DESIGN §3).
//!
//! Units are SI (m, Pa, s, kg). The model is 2D plane strain per unit thickness, so an injection
//! rate is in m²/s. Stresses are tension-positive; compressive in-situ stresses are negative.
//! Every field is documented in `docs/scene.md` with its unit and default; unknown keys are
//! rejected.

use serde::{Deserialize, Serialize};

/// A whole scene. Sections that are absent switch their physics off (`[fluid]`, `[joints]`,
/// `[contact]`), or take documented defaults.
#[derive(Debug, Clone, Serialize, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct Scene {
    /// Free-text title shown in outputs.
    #[serde(default)]
    pub title: String,
    pub domain: Domain,
    #[serde(default)]
    pub mesh: MeshSettings,
    #[serde(default)]
    pub solid: Option<Solid>,
    #[serde(default)]
    pub joints: Option<Joints>,
    #[serde(default)]
    pub fractures: Vec<Fracture>,
    #[serde(default)]
    pub insitu: Option<InSitu>,
    #[serde(default)]
    pub boundary: Vec<Boundary>,
    #[serde(default)]
    pub contact: Contact,
    #[serde(default)]
    pub fluid: Option<Fluid>,
    #[serde(default)]
    pub wells: Vec<Well>,
    #[serde(default)]
    pub injection: Vec<Injection>,
    #[serde(default)]
    pub time: Time,
    #[serde(default)]
    pub coupling: Coupling,
    #[serde(default)]
    pub output: Output,
}

/// `[domain]`: an axis-aligned rectangle with optional circular holes.
#[derive(Debug, Clone, Serialize, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct Domain {
    /// Lower-left corner, m.
    #[serde(default)]
    pub origin: [f64; 2],
    /// Extent in x, m.
    pub width: f64,
    /// Extent in y, m.
    pub height: f64,
    #[serde(default)]
    pub holes: Vec<Hole>,
}

/// `[[domain.holes]]`: a circular hole (a borehole), referenced as `hole:N` in file order.
#[derive(Debug, Clone, Serialize, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct Hole {
    /// Centre, m.
    pub center: [f64; 2],
    /// Radius, m.
    pub radius: f64,
    /// Polygon segments on the circle; 0 = from the mesh size near the hole (at least 12).
    #[serde(default)]
    pub segments: usize,
}

/// `[mesh]`: built-in mesher settings, or a Gmsh file.
#[derive(Debug, Clone, Serialize, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct MeshSettings {
    /// Target element edge length far from features, m. 0 = width/20.
    #[serde(default)]
    pub size: f64,
    /// Target edge length at fractures, wells and holes, m. 0 = `size`.
    #[serde(default)]
    pub size_near: f64,
    /// Growth of the target size with distance from the nearest feature (m per m).
    #[serde(default = "default_grading")]
    pub grading: f64,
    /// Upper bound on the size inside the `[joints]` zones, m (0 = no bound): fractures that
    /// grow through the zone meet an evenly fine mesh.
    #[serde(default)]
    pub zone_size: f64,
    /// Minimum interior angle the refinement enforces, degrees (≤ 33).
    #[serde(default = "default_min_angle")]
    pub min_angle: f64,
    /// Upper bound on triangles, a guard against a size typed in the wrong unit.
    #[serde(default = "default_max_triangles")]
    pub max_triangles: usize,
    /// Gmsh 4.1 `.msh` file (relative to the scene file); replaces the built-in mesher.
    #[serde(default)]
    pub file: Option<String>,
    /// Constraint lines of the built-in mesher, m (`[[x0, y0], [x1, y1]]` each): the mesh has
    /// edges along them, spaced at `size_near`, and nothing else (no joint, no fluid). A
    /// fracture expected to run along a known straight path (KGD) grows along them.
    #[serde(default)]
    pub lines: Vec<[[f64; 2]; 2]>,
}

fn default_grading() -> f64 {
    0.3
}
fn default_min_angle() -> f64 {
    25.0
}
fn default_max_triangles() -> usize {
    3_000_000
}

impl Default for MeshSettings {
    fn default() -> Self {
        MeshSettings {
            size: 0.0,
            size_near: 0.0,
            grading: default_grading(),
            zone_size: 0.0,
            min_angle: default_min_angle(),
            max_triangles: default_max_triangles(),
            file: None,
            lines: vec![],
        }
    }
}

/// Time step of the solid: a number in s or `"auto"`.
#[derive(Debug, Clone, Copy, Serialize, Deserialize, PartialEq)]
#[serde(untagged)]
pub enum TimeStep {
    Fixed(f64),
    Auto(AutoTag),
}

#[derive(Debug, Clone, Copy, Serialize, Deserialize, PartialEq)]
#[serde(rename_all = "lowercase")]
pub enum AutoTag {
    Auto,
}

impl Default for TimeStep {
    fn default() -> Self {
        TimeStep::Auto(AutoTag::Auto)
    }
}

/// `[solid] fluid_bound`: the bound on the fluid's stiffening of the fracture faces that the
/// coupled critical step includes (DESIGN §7; docs/coupling.md, "The fluid's stiffening of the
/// faces").
#[derive(Debug, Clone, Copy, Default, Serialize, Deserialize, PartialEq, Eq)]
#[serde(rename_all = "lowercase")]
pub enum FluidBound {
    /// 2 k_f / m at each network node, k_f = K_w L²/V and m its lightest FDEM node: as if one
    /// node carried both edges of a fracture vertex. Its margin is what keeps held pressures
    /// (windows of several steps, Jacobi, adaptive windows) and implicit iterations stable.
    #[default]
    Vertex,
    /// Per FDEM node (Gershgorin's row of the face loads of eqs. 16–18 times K_w/V): about half
    /// the vertex bound on a mesh jointed everywhere, whose face nodes carry one edge each. Only
    /// where the pressure follows every solid step — Gauss–Seidel with `sync_steps = 1` and
    /// fixed windows — as the explicit solid's own forces do.
    Faces,
}

impl FluidBound {
    /// The bound's name in a scene file.
    pub fn name(self) -> &'static str {
        match self {
            FluidBound::Vertex => "vertex",
            FluidBound::Faces => "faces",
        }
    }

    /// Why this bound cannot set the step of a run with this coupling and `sync_steps` solid
    /// steps per window (the scene's or the command line's), if it cannot.
    pub fn refusal(self, coupling: &Coupling, sync_steps: u64) -> Option<String> {
        let held = coupling.scheme != CouplingScheme::GaussSeidel
            || sync_steps != 1
            || coupling.window_change > 0.0;
        (self == FluidBound::Faces && held).then(|| {
            format!(
                "\"faces\" holds only where the pressure follows every solid step (Gauss–Seidel, sync_steps = 1, window_change = 0); this run has scheme = \"{}\", sync_steps = {sync_steps}, window_change = {}, whose held pressures or iterations need the vertex bound's margin (docs/coupling.md). Cure: fluid_bound = \"vertex\" (the default) or that coupling",
                coupling.scheme.name(),
                coupling.window_change
            )
        })
    }
}

/// `[solid]`: the rock (linear elastic triangles).
#[derive(Debug, Clone, Serialize, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct Solid {
    /// Density, kg/m³.
    pub density: f64,
    /// Young's modulus, Pa.
    pub young: f64,
    /// Poisson's ratio (plane strain), –.
    pub poisson: f64,
    /// Mass-proportional damping ξ (paper eq. 2, C = ξ M), 1/s.
    #[serde(default)]
    pub damping: f64,
    /// Element viscous stress coefficient as a fraction of the critical one, –.
    #[serde(default)]
    pub viscous: f64,
    /// Time step, s, or `"auto"` (safety × critical step).
    #[serde(default)]
    pub dt: TimeStep,
    /// Fraction of the critical step used by `dt = "auto"`.
    #[serde(default = "default_dt_safety")]
    pub dt_safety: f64,
    /// Selective mass scaling, –: in a coupled run, mass is added to the fracture-face nodes the
    /// pressurised fluid stiffens (k_f = K_w L²/V, DESIGN §7) so that the coupled critical step
    /// stays at least this fraction of the solid's own; 0 = off, else in (0, 1).
    #[serde(default)]
    pub mass_scaling: f64,
    /// How the coupled critical step bounds the stiffness the pressurised fluid adds to the
    /// fracture faces (DESIGN §7): it sets `dt = "auto"` and refuses a larger fixed `dt`.
    #[serde(default)]
    pub fluid_bound: FluidBound,
    /// Gravitational acceleration [g_x, g_y] acting on the rock, m/s² (e.g. [0, -9.81]).
    #[serde(default)]
    pub gravity: [f64; 2],
    /// Initial velocities of the nodes inside polygons (later entries win).
    #[serde(default)]
    pub initial_velocity: Vec<InitialVelocity>,
}

/// `[[solid.initial_velocity]]`: the nodes of the triangles whose centroid lies in `region`
/// start with `velocity`.
#[derive(Debug, Clone, Serialize, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct InitialVelocity {
    /// Polygon [[x, y], ...], m.
    pub region: Vec<[f64; 2]>,
    /// Velocity [v_x, v_y], m/s.
    pub velocity: [f64; 2],
}

fn default_dt_safety() -> f64 {
    0.5
}

/// `[joints]`: where cohesive joints are inserted and their properties (paper §2.4).
#[derive(Debug, Clone, Serialize, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct Joints {
    /// Fracture-zone polygons ([[x, y], ...], m); empty = joints everywhere.
    #[serde(default)]
    pub zones: Vec<Vec<[f64; 2]>>,
    /// Tensile strength f_t, Pa.
    pub tensile_strength: f64,
    /// Cohesion c, Pa.
    pub cohesion: f64,
    /// Intrinsic friction angle φ, degrees.
    pub friction_angle: f64,
    /// Residual friction angle φ_r, degrees; default = `friction_angle`.
    #[serde(default)]
    pub residual_friction_angle: Option<f64>,
    /// Mode I fracture energy G_I, J/m².
    #[serde(rename = "GI")]
    pub gi: f64,
    /// Mode II fracture energy G_II, J/m².
    #[serde(rename = "GII")]
    pub gii: f64,
    /// Normal penalty p = factor × E, –.
    #[serde(default = "default_penalty")]
    pub normal_penalty: f64,
    /// Tangential penalty p_t = factor × E, –.
    #[serde(default = "default_penalty")]
    pub shear_penalty: f64,
    /// Which joints are open to the fluid (and loaded by its pressure).
    #[serde(default)]
    pub flow: JointFlow,
    /// Shear dilation angle ψ, degrees; 0 = no dilation. What it acts on is `dilation_mode`.
    #[serde(default)]
    pub dilation_angle: f64,
    /// Largest dilation tan ψ |slip|, m; none = no limit.
    #[serde(default)]
    pub dilation_limit: Option<f64>,
    /// What the shear dilation acts on.
    #[serde(default)]
    pub dilation_mode: DilationMode,
}

/// `[joints] dilation_mode`: what the shear dilation tan ψ |slip| acts on.
#[derive(Debug, Clone, Copy, Serialize, Deserialize, PartialEq, Eq, Default)]
#[serde(rename_all = "lowercase")]
pub enum DilationMode {
    /// The aperture alone: a joint open to the fluid passes it through max(opening, 0) +
    /// tan ψ |slip| at each end (slip measured from the initial mesh); the faces are not
    /// pushed apart.
    #[default]
    Hydraulic,
    /// The joint's mechanics: a broken joint's faces touch only once their opening falls
    /// below tan ψ |plastic slip since the break|, so sliding under compression pushes them
    /// apart (or raises the normal stress where they are held), and the fluid sees the
    /// opening itself.
    Mechanical,
}

/// `[joints] flow`: where the fluid may enter.
#[derive(Debug, Clone, Copy, Serialize, Deserialize, PartialEq, Eq, Default)]
#[serde(rename_all = "lowercase")]
pub enum JointFlow {
    /// Broken joints only: the cohesive zone ahead of a fracture stays dry (a fluid lag of its
    /// length).
    #[default]
    Broken,
    /// Also joints softening past their peak (D > 0 at 2 of their 3 points, the rule of the
    /// break with D ≥ 1): the process zone is permeable, so the fluid reaches the cohesive tip.
    Softening,
}

fn default_penalty() -> f64 {
    10.0
}

/// `[[fractures]]`: a preset fracture, a straight segment of pre-broken joints.
#[derive(Debug, Clone, Serialize, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct Fracture {
    /// First end point, m.
    pub from: [f64; 2],
    /// Second end point, m.
    pub to: [f64; 2],
    /// Aperture used when the fracture is rigid (fluid-only scenes), m; 0 = `fluid.initial_aperture`.
    #[serde(default)]
    pub aperture: f64,
    /// Fluid pressure on the fracture faces in solid-only runs (scenes without `[fluid]`), Pa;
    /// loads the faces like a fluid would (paper eqs. 16–18). Ignored when `[fluid]` is present.
    #[serde(default)]
    pub pressure: f64,
}

/// How the in-situ stress is brought into the model before injection starts.
#[derive(Debug, Clone, Copy, Serialize, Deserialize, PartialEq, Default)]
#[serde(rename_all = "lowercase")]
pub enum InSituInit {
    /// Elements start with the in-situ stress as prestress, in equilibrium with the boundary tractions.
    #[default]
    Prestress,
    /// Dynamic relaxation from zero stress under the boundary tractions.
    Relax,
}

/// `[insitu]`: far-field stress, Pa, tension positive.
#[derive(Debug, Clone, Serialize, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct InSitu {
    #[serde(default)]
    pub sxx: f64,
    #[serde(default)]
    pub syy: f64,
    #[serde(default)]
    pub sxy: f64,
    #[serde(default)]
    pub init: InSituInit,
}

/// `[[boundary]]`: conditions on a named boundary edge group.
#[derive(Debug, Clone, Serialize, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct Boundary {
    /// `left`, `right`, `top`, `bottom`, `hole:N`, or a Gmsh physical line name.
    pub edge: String,
    /// Fix the x displacement.
    #[serde(default)]
    pub fix_x: bool,
    /// Fix the y displacement.
    #[serde(default)]
    pub fix_y: bool,
    /// Traction [tx, ty], Pa (force per unit boundary length and thickness).
    #[serde(default)]
    pub traction: Option<[f64; 2]>,
    /// Normal pressure, Pa (positive pushes on the surface).
    #[serde(default)]
    pub pressure: Option<f64>,
}

/// Contact treatment between broken or free surfaces.
#[derive(Debug, Clone, Copy, Serialize, Deserialize, PartialEq, Default)]
#[serde(rename_all = "lowercase")]
pub enum ContactMode {
    /// No contact forces at all.
    None,
    /// Broken joints keep their compressive penalty and residual friction.
    #[default]
    Joints,
    /// NBS detection and potential contact forces between free/broken surfaces.
    Full,
}

/// `[contact]`.
#[derive(Debug, Clone, Serialize, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct Contact {
    #[serde(default)]
    pub mode: ContactMode,
    /// Contact penalty = factor × E, –.
    #[serde(default = "default_penalty")]
    pub penalty: f64,
    /// Coulomb friction angle of contacts, degrees.
    #[serde(default)]
    pub friction_angle: f64,
    /// Tangential (slip-spring) stiffness = factor × E, N/m per unit thickness, –.
    #[serde(default = "default_penalty")]
    pub shear_penalty: f64,
    /// Detection buffer, m (0 = 0.2 × the smallest mesh edge).
    #[serde(default)]
    pub buffer: f64,
}

impl Default for Contact {
    fn default() -> Self {
        Contact {
            mode: ContactMode::Joints,
            penalty: default_penalty(),
            friction_angle: 0.0,
            shear_penalty: default_penalty(),
            buffer: 0.0,
        }
    }
}

/// Time scheme of the fluid solver.
#[derive(Debug, Clone, Copy, Serialize, Deserialize, PartialEq, Eq, Default)]
#[serde(rename_all = "lowercase")]
pub enum FluidScheme {
    /// Paper eq. 14 with the critical step of eq. 15 and sub-cycling.
    #[default]
    Explicit,
    /// Backward Euler with a sparse solve per step.
    Implicit,
}

/// `[fluid]`: the fracture-network flow (paper §3). Absent = no fluid solver.
#[derive(Debug, Clone, Serialize, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct Fluid {
    /// Bulk modulus K_w, Pa.
    pub bulk_modulus: f64,
    /// Dynamic viscosity μ, Pa·s.
    pub viscosity: f64,
    /// Density ρ, kg/m³.
    #[serde(default = "default_fluid_density")]
    pub density: f64,
    /// Gravitational acceleration acting in −y, m/s²; 0 = no gravity term.
    #[serde(default)]
    pub gravity: f64,
    /// Initial aperture δ₀ (the floor of every aperture), m.
    pub initial_aperture: f64,
    #[serde(default)]
    pub scheme: FluidScheme,
    /// Fraction of the explicit critical step (eq. 15) used when sub-cycling.
    #[serde(default = "default_fluid_safety")]
    pub safety: f64,
    /// Fluid step, s; 0 = the sync window (implicit) or safety × critical (explicit).
    #[serde(default)]
    pub dt: f64,
    /// Initial saturation of the network nodes (0 = dry, 1 = saturated).
    #[serde(default)]
    pub initial_saturation: f64,
}

fn default_fluid_density() -> f64 {
    1000.0
}
fn default_fluid_safety() -> f64 {
    0.5
}

/// `[[wells]]`: a fluid-only conduit along a polyline (a horizontal well in plan view).
#[derive(Debug, Clone, Serialize, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct Well {
    /// Polyline vertices, m (at least two).
    pub points: Vec<[f64; 2]>,
    /// Hydraulic aperture of the conduit, m.
    #[serde(default = "default_well_aperture")]
    pub aperture: f64,
    /// The rock is continuous across the well's line, as around a cased and cemented well: its
    /// mesh edges carry no joints, so the solid cannot split along the well. Without it (the
    /// default) a well inside the joint zone lies on a line of intact joints like any other
    /// edge there, and those can break and open into a pressurised slit along the well.
    #[serde(default)]
    pub cased: bool,
}

fn default_well_aperture() -> f64 {
    0.01
}

/// `[[injection]]`: a hydraulic boundary condition. Exactly one of `hole`, `well`, `point`, and
/// exactly one of `rate`, `pressure`.
#[derive(Debug, Clone, Serialize, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct Injection {
    /// Index of the hole (in `[[domain.holes]]` order).
    #[serde(default)]
    pub hole: Option<usize>,
    /// Index of the well (in `[[wells]]` order); with `point`, the injection point on it.
    #[serde(default)]
    pub well: Option<usize>,
    /// A point, m: the nearest hydraulic node receives the condition.
    #[serde(default)]
    pub point: Option<[f64; 2]>,
    /// Injection rate, m²/s (per unit thickness).
    #[serde(default)]
    pub rate: Option<f64>,
    /// Prescribed pressure, Pa.
    #[serde(default)]
    pub pressure: Option<f64>,
    /// Time the condition starts, s.
    #[serde(default)]
    pub start: f64,
}

/// `[time]`.
#[derive(Debug, Clone, Serialize, Deserialize, PartialEq, Default)]
#[serde(deny_unknown_fields)]
pub struct Time {
    /// Simulated end time, s (0 = use `steps`).
    #[serde(default)]
    pub end: f64,
    /// Number of solid steps (used when `end` is 0).
    #[serde(default)]
    pub steps: u64,
}

/// Coupling scheme between the solid and the fluid.
#[derive(Debug, Clone, Copy, Serialize, Deserialize, PartialEq, Eq, Default)]
#[serde(rename_all = "kebab-case")]
pub enum CouplingScheme {
    #[default]
    GaussSeidel,
    Jacobi,
    Implicit,
}

impl CouplingScheme {
    /// The scheme's name in a scene file.
    pub fn name(self) -> &'static str {
        match self {
            CouplingScheme::GaussSeidel => "gauss-seidel",
            CouplingScheme::Jacobi => "jacobi",
            CouplingScheme::Implicit => "implicit",
        }
    }
}

/// `[coupling]`.
#[derive(Debug, Clone, Serialize, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct Coupling {
    #[serde(default)]
    pub scheme: CouplingScheme,
    /// Solid steps per sync window.
    #[serde(default = "default_sync")]
    pub sync_steps: u64,
    /// Maximum iterations per window (implicit scheme).
    #[serde(default = "default_max_iterations")]
    pub max_iterations: u32,
    /// Relative pressure residual for convergence (implicit scheme).
    #[serde(default = "default_tolerance")]
    pub tolerance: f64,
    /// Acceleration of the implicit iterations.
    #[serde(default)]
    pub acceleration: Acceleration,
    /// Relaxation factor ω: constant relaxation, and the first step of Aitken and IQN-ILS.
    #[serde(default = "default_relaxation")]
    pub relaxation: f64,
    /// IQN-ILS: past windows whose secant information is reused.
    #[serde(default = "default_reuse")]
    pub reuse: usize,
    /// How the solid sees the pressure across an implicit window.
    #[serde(default)]
    pub interpolation: Interpolation,
    /// Explicit schemes: solid steps between window checks (0 = none; the window completing
    /// each multiple is checked). A checked window is re-run once with its own end pressure,
    /// and the relative change of the fluid's answer — the residual an implicit iteration
    /// would start from — is its defect; the window is then run again as it first ran, so a
    /// check never changes the results.
    #[serde(default = "default_check_every")]
    pub check_every: u64,
    /// The defect above which a check counts against the run; [`CHECK_STRIKES`] such checks in
    /// a row stop it (the staggering is bounded but wrong).
    #[serde(default = "default_check_tolerance")]
    pub check_tolerance: f64,
    /// Adaptive windows: the target relative change of the exchange over one window, the larger
    /// of the pressure's and the apertures' |x_w − x_{w−1}|₂ / max(|x_w|₂, |x_{w−1}|₂), each
    /// against at least 1 % of its largest norm so far (dimensionless; 0 = every window has
    /// `sync_steps` solid steps; ignored without `[fluid]`). When positive, windows start at one
    /// solid step and follow the change, between 1 and `sync_steps` steps; a window that changed
    /// by more than twice the target is run again shorter (`coupler/src/window_control.rs`).
    #[serde(default)]
    pub window_change: f64,
}

/// Consecutive window checks above `coupling.check_tolerance` that stop an explicit run.
pub const CHECK_STRIKES: u32 = 3;

/// The pressure the solid sees inside a sync window (DESIGN §7).
#[derive(Debug, Clone, Copy, Serialize, Deserialize, PartialEq, Eq, Default)]
#[serde(rename_all = "kebab-case")]
pub enum Interpolation {
    /// The exchanged pressure held over the window's steps (first order in the window).
    #[default]
    Constant,
    /// Implicit scheme only: the pressure ramped linearly in time from the window's start value
    /// to the iterate at its end (second order in the window; waveform coupling).
    Linear,
}

/// Acceleration of the implicit coupling iterations.
#[derive(Debug, Clone, Copy, Serialize, Deserialize, PartialEq, Eq, Default)]
#[serde(rename_all = "kebab-case")]
pub enum Acceleration {
    /// Constant under-relaxation by `relaxation`.
    Constant,
    /// Aitken's dynamic relaxation.
    #[default]
    Aitken,
    /// Interface quasi-Newton with inverse Jacobian from a least-squares model.
    IqnIls,
}

fn default_relaxation() -> f64 {
    0.5
}
fn default_reuse() -> usize {
    4
}

fn default_check_every() -> u64 {
    100
}
fn default_check_tolerance() -> f64 {
    0.1
}

fn default_sync() -> u64 {
    10
}
fn default_max_iterations() -> u32 {
    20
}
fn default_tolerance() -> f64 {
    1e-6
}

impl Default for Coupling {
    fn default() -> Self {
        Coupling {
            scheme: CouplingScheme::default(),
            sync_steps: default_sync(),
            max_iterations: default_max_iterations(),
            tolerance: default_tolerance(),
            acceleration: Acceleration::default(),
            relaxation: default_relaxation(),
            reuse: default_reuse(),
            interpolation: Interpolation::default(),
            check_every: default_check_every(),
            check_tolerance: default_check_tolerance(),
            window_change: 0.0,
        }
    }
}

/// `[output]`.
#[derive(Debug, Clone, Serialize, Deserialize, PartialEq, Default)]
#[serde(deny_unknown_fields)]
pub struct Output {
    /// Simulated time between field outputs, s (0 = first and last only).
    #[serde(default)]
    pub interval: f64,
    /// Output directory (relative to the working directory); empty = `out/<scene name>`.
    #[serde(default)]
    pub dir: String,
    /// Coupling log file name inside the output directory; empty = `coupling.mcap`.
    #[serde(default)]
    pub log: String,
    /// Region `[[x0, y0], [x1, y1]]` (m) the PNG maps show; `None` = the whole domain.
    #[serde(default)]
    pub view: Option<[[f64; 2]; 2]>,
    /// Also write a map of the most compressive principal stress at every output
    /// (`stress_NNNNN.png`, in-process solid only).
    #[serde(default)]
    pub stress_png: bool,
    /// Draw the direction of the most compressive principal stress on those maps.
    #[serde(default)]
    pub stress_directions: bool,
}
