//! Verification `kgd-toughness` / `kgd-viscosity` (DESIGN §11): the plane-strain hydraulic
//! fracture of `scenes/kgd_toughness.toml` / `scenes/kgd_viscosity.toml`, run coupled (solid and
//! fluid in process, the scene's coupling scheme) on three meshes, against the closed forms of
//! [`closed_form`].
//!
//! Rows: params `h` (element size along the fracture, m) and `t` (s); errors `L_rel`, `w0_rel`,
//! `p0_rel` = |x − x_a| / x_a (fractions) of the half-length, the inlet aperture and the inlet
//! pressure, at the comparison times [`TIME_FRACTIONS`] × the scene's end time. Wall time of a
//! row: from the start of that mesh's run (model build included) to its time.
//!
//! Symmetry: a scene whose injection point lies on the domain's left edge is the half model
//! x ≥ 0 (that edge with `fix_x`, the symmetry plane of the fracture): its rate is half the
//! total, so Q₀ = 2 × rate, and L is the x-extent of the fracture from the edge. (A full model
//! of the toughness case grows one wing only: with a uniform pressure both tips have the same
//! K, so the first to break takes the whole growth; see docs/kgd.md.)
//!
//! Measured quantities, from the exchanged arrays (DESIGN §7): L from the x-extent of the
//! edges open to flow (broken joints, and softening ones with `[joints] flow = "softening"`:
//! the fluid-filled fracture up to the cohesive tip), w₀ = the solid's aperture at the
//! injection node (mean over its open edges), p₀ = the fluid pressure there minus the confining
//! stress −σ_yy of `[insitu]` (the closed forms' net pressure).
//!
//! Mesh overrides per `h`: `mesh.size_near = h` (the constraint `mesh.lines` along y = 0 are
//! divided at h) and the joint zone shrunk to |y| ≤ 0.35 h ([`ZONE_HALF_WIDTH`]), so joints sit on
//! the y = 0 edges only.

pub mod closed_form;

use crate::inprocess::{FluidParticipant, SolidParticipant};
use crate::participant::Exchange;
use crate::scheme::Coupler;
use closed_form::{cohesive_zone, rayleigh_speed, Fracture, Groups};
use fdem_scene::network::EdgeKind;
use fdem_scene::report::{Case, CaseOptions, Report, Row};
use fdem_scene::{Error, Model, Network, Result};
use std::path::Path;
use std::time::Instant;

/// Comparison times as fractions of the scene's end time.
pub const TIME_FRACTIONS: [f64; 3] = [0.5, 0.75, 1.0];

/// Which closed form a scene is compared with.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Regime {
    Toughness,
    Viscosity,
}

impl Regime {
    pub fn scene(self) -> &'static str {
        match self {
            Regime::Toughness => "kgd_toughness.toml",
            Regime::Viscosity => "kgd_viscosity.toml",
        }
    }
    /// Element sizes along the fracture, m (coarse to fine, ratio 2). Toughness: 2, 4 and 8
    /// elements in the scene's cohesive zone; viscosity: the cohesive zone is below h (see the
    /// scene) and the sizes resolve the viscous tip region.
    pub fn sizes(self) -> [f64; 3] {
        match self {
            Regime::Toughness => [1.0 / 32.0, 1.0 / 64.0, 1.0 / 128.0],
            Regime::Viscosity => [1.0 / 16.0, 1.0 / 32.0, 1.0 / 64.0],
        }
    }
    /// Tolerance on each relative error at the finest mesh (the targets).
    pub fn tolerance(self) -> f64 {
        match self {
            Regime::Toughness => 0.05,
            Regime::Viscosity => 0.08,
        }
    }
    /// The regime condition on K_m.
    pub fn in_regime(self, k_m: f64) -> bool {
        match self {
            Regime::Toughness => k_m >= 4.0,
            Regime::Viscosity => k_m <= 0.5,
        }
    }
    pub fn solution(self, g: &Groups, t: f64) -> Fracture {
        match self {
            Regime::Toughness => g.toughness(t),
            Regime::Viscosity => g.viscosity(t),
        }
    }
}

/// The `fdem verify` cases.
pub fn verify_cases() -> Vec<Case> {
    vec![
        Case {
            name: "kgd-toughness",
            about: "KGD hydraulic fracture, toughness regime: L, w0, p0 vs closed form (coupled)",
            run: |o| run_case(o, Regime::Toughness),
        },
        Case {
            name: "kgd-viscosity",
            about: "KGD hydraulic fracture, viscosity regime: L, w0, p0 vs closed form (coupled)",
            run: |o| run_case(o, Regime::Viscosity),
        },
    ]
}

/// The scene's KGD problem: the closed-form groups and the figures that decide whether the
/// comparison is meaningful.
#[derive(Debug, Clone, Copy)]
pub struct Problem {
    pub groups: Groups,
    pub end: f64,
    /// Cohesive-zone length E'G_I/f_t², m ([`cohesive_zone`]).
    pub cohesive_zone: f64,
    /// Distance from the injection point to the nearest outer edge (not the symmetry plane), m.
    pub half_width: f64,
    /// Fracture wings in the model: 1 for the half model (injection on the left edge), else 2.
    pub wings: u32,
    /// Confining stress normal to the fracture, −σ_yy of `[insitu]`, Pa (≥ 0 in compression):
    /// the closed forms' pressure is the net pressure p − σ₀.
    pub confining: f64,
    /// The network node nearest the injection point (where w₀ and p₀ are measured).
    pub inlet: usize,
    pub rayleigh: f64,
    /// Fluid bulk modulus K_w, Pa.
    pub bulk_modulus: f64,
}

impl Problem {
    pub fn of(model: &Model) -> Result<Problem> {
        let s = &model.scene.scene;
        let bad = |m: &str| {
            Error::Other(format!(
                "{}: not a KGD scene: {m}",
                model.scene.path.display()
            ))
        };
        let solid = s.solid.as_ref().ok_or_else(|| bad("no [solid]"))?;
        let joints = s.joints.as_ref().ok_or_else(|| bad("no [joints]"))?;
        let fluid = s.fluid.as_ref().ok_or_else(|| bad("no [fluid]"))?;
        let inj = s.injection.first().ok_or_else(|| bad("no [[injection]]"))?;
        let (q0, at) = match (inj.rate, inj.point) {
            (Some(q), Some(p)) => (q, p),
            _ => return Err(bad("the injection must be a rate at a point")),
        };
        if s.time.end <= 0.0 {
            return Err(bad("[time] end must be set"));
        }
        let d = &s.domain;
        let wings = if (at[0] - d.origin[0]).abs() <= 1e-9 * d.width {
            1
        } else {
            2
        };
        let half_width = [
            if wings == 1 {
                f64::INFINITY
            } else {
                at[0] - d.origin[0]
            },
            d.origin[0] + d.width - at[0],
            at[1] - d.origin[1],
            d.origin[1] + d.height - at[1],
        ]
        .into_iter()
        .fold(f64::INFINITY, f64::min);
        let (inlet, _) = model
            .network
            .nearest_node(at)
            .ok_or_else(|| bad("no hydraulic network"))?;
        let q0 = q0 * (3 - wings) as f64;
        let groups = Groups::new(solid.young, solid.poisson, joints.gi, fluid.viscosity, q0);
        Ok(Problem {
            groups,
            end: s.time.end,
            cohesive_zone: cohesive_zone(groups.e_prime, joints.gi, joints.tensile_strength),
            half_width,
            rayleigh: rayleigh_speed(solid.young, solid.poisson, solid.density),
            bulk_modulus: fluid.bulk_modulus,
            wings,
            confining: 0.0 - s.insitu.as_ref().map(|i| i.syy).unwrap_or(0.0),
            inlet: inlet as usize,
        })
    }

    /// The fracture of the exchanged arrays as the closed forms see it: [`measure`] at the
    /// inlet, with p₀ the net pressure against the confining stress.
    pub fn fracture(&self, net: &Network, ex: &Exchange) -> Fracture {
        let mut f = measure(net, ex, self.inlet, self.wings);
        f.p0 -= self.confining;
        f
    }
}

/// Half-width of the joint zone over the element size: the triangles on the constraint line
/// have their centroids at ≈ 0.29 h (equilateral), those of the next row at ≈ 0.58 h; at the
/// symmetry edge, where the mesher seeds no equilateral layer, irregular triangles reach down
/// to ≈ 0.45 h, and 0.35 h keeps them (and their off-axis edges) out of the zone.
pub const ZONE_HALF_WIDTH: f64 = 0.35;

/// The model of `regime`'s scene with element size `h` along the fracture.
pub fn model(scenes_dir: &Path, regime: Regime, h: f64) -> Result<Model> {
    let mut loaded = fdem_scene::load(scenes_dir.join(regime.scene()))?;
    set_size(&mut loaded, h);
    Model::build(loaded)
}

/// The mesh overrides of element size `h` along the fracture (see the module documentation)
/// applied to a loaded KGD scene.
pub fn set_size(loaded: &mut fdem_scene::LoadedScene, h: f64) {
    let s = &mut loaded.scene;
    s.mesh.size_near = h;
    if let Some(j) = s.joints.as_mut() {
        for z in &mut j.zones {
            let (x0, x1) = z
                .iter()
                .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), p| {
                    (a.min(p[0]), b.max(p[0]))
                });
            let y = ZONE_HALF_WIDTH * h;
            *z = vec![[x0, -y], [x1, -y], [x1, y], [x0, y]];
        }
    }
}

/// What one run measured at one comparison time.
#[derive(Debug, Clone, Copy)]
pub struct Sample {
    pub t: f64,
    pub measured: Fracture,
    pub exact: Fracture,
    /// Wall time from the start of the run (model build included), s.
    pub wall_s: f64,
    pub steps: u64,
}

/// Runs `regime`'s scene at element size `h` to each time of `times` (s, increasing).
pub fn run(opts: &CaseOptions, regime: Regime, h: f64, times: &[f64]) -> Result<Vec<Sample>> {
    let start = Instant::now();
    let model = model(&opts.scenes_dir, regime, h)?;
    let problem = Problem::of(&model)?;
    let s = &model.scene.scene;
    let solid = SolidParticipant::new(&model, opts.threads)?;
    let fluid = FluidParticipant::new(&model)?;
    let sizes = (model.network.n_edges(), model.network.n_nodes());
    let mut c = Coupler::new(
        Box::new(solid),
        Some(Box::new(fluid)),
        s.coupling.scheme,
        s.coupling.sync_steps,
        sizes,
        problem.bulk_modulus,
    )?;
    c.configure(&s.coupling);
    let mut out = vec![];
    for &t in times {
        while c.time < t {
            let mut w = c.next_window_until(t, u64::MAX)?;
            c.advance(&mut w)?;
        }
        out.push(Sample {
            t: c.time,
            measured: problem.fracture(&model.network, &c.ex),
            exact: regime.solution(&problem.groups, c.time),
            wall_s: start.elapsed().as_secs_f64(),
            steps: c.steps,
        });
    }
    c.finish()?;
    Ok(out)
}

/// Half-length, inlet aperture and inlet pressure from the exchanged arrays (see the module
/// documentation); `wings` = 1 for the half model, 2 for the full one.
pub fn measure(net: &Network, ex: &Exchange, inlet: usize, wings: u32) -> Fracture {
    let (mut x0, mut x1) = (f64::INFINITY, f64::NEG_INFINITY);
    let (mut w_sum, mut w_n) = (0.0, 0u32);
    for (e, &[a, b]) in net.edge_nodes.iter().enumerate() {
        if !ex.broken[e] || !matches!(net.edge_kind[e], EdgeKind::Joint { .. }) {
            continue;
        }
        for n in [a, b] {
            let x = net.node_xy[n as usize][0];
            x0 = x0.min(x);
            x1 = x1.max(x);
        }
        if a as usize == inlet {
            w_sum += ex.aperture_start[e];
            w_n += 1;
        }
        if b as usize == inlet {
            w_sum += ex.aperture_end[e];
            w_n += 1;
        }
    }
    Fracture {
        l: if x1 > x0 {
            (x1 - x0) / wings as f64
        } else {
            0.0
        },
        w0: if w_n > 0 { w_sum / w_n as f64 } else { 0.0 },
        p0: ex.pressure.get(inlet).copied().unwrap_or(0.0),
    }
}

/// The rows of one sample (errors against the closed form; the tolerance on the finest mesh).
pub fn row(regime: Regime, h: f64, s: &Sample, finest: bool) -> Row {
    let rel = |m: f64, a: f64| (m - a).abs() / a;
    let mut r = Row::new()
        .param("h", h)
        .param("t", s.t)
        .error("L_rel", rel(s.measured.l, s.exact.l))
        .error("w0_rel", rel(s.measured.w0, s.exact.w0))
        .error("p0_rel", rel(s.measured.p0, s.exact.p0))
        .wall(s.wall_s);
    if finest {
        for k in ["L_rel", "w0_rel", "p0_rel"] {
            r = r.tolerance(k, regime.tolerance());
        }
    }
    r
}

/// Figures of the setting, for the report's notes: K_m, cohesive zone, domain/L, tip speed,
/// fluid compressibility against the fracture compliance.
pub fn notes(problem: &Problem, regime: Regime, times: &[f64]) -> Vec<String> {
    let g = &problem.groups;
    let first = regime.solution(g, times[0]);
    let last = regime.solution(g, problem.end);
    // Tip speed of L ∝ t^{2/3} at the first comparison time (the fastest compared).
    let v = 2.0 / 3.0 * first.l / times[0];
    vec![
        format!(
            "K_m = K'/(E'^3 mu' Q0)^(1/4) = {:.3} ({} regime needs {}); E' = {:.4e} Pa, K_Ic = sqrt(E' G_I) = {:.4e} Pa m^0.5, mu' = {:.3e} Pa s, Q0 = {:.3e} m^2/s",
            g.k_m(),
            match regime { Regime::Toughness => "toughness", Regime::Viscosity => "viscosity" },
            match regime { Regime::Toughness => ">= 4", Regime::Viscosity => "<= 0.5" },
            g.e_prime, g.k_ic, g.mu_prime, g.q0
        ),
        format!(
            "closed form: L = {:.4} m, w0 = {:.4e} m, p0 = {:.4e} Pa at t = {:.4e} s; L = {:.4} m at t = {:.4e} s",
            last.l, last.w0, last.p0, problem.end, first.l, times[0]
        ),
        format!(
            "cohesive zone l_ch = E' G_I / f_t^2 = {:.4} m = L/{:.1} at t = {:.4e} s; {:.1} elements at the finest h = {:.5} m",
            problem.cohesive_zone,
            first.l / problem.cohesive_zone,
            times[0],
            problem.cohesive_zone / regime.sizes()[2],
            regime.sizes()[2]
        ),
        format!(
            "domain: {}; injection point to the nearest fixed edge = {:.2} m = {:.1} L(end)",
            if problem.wings == 1 { "half model x >= 0 (symmetry plane x = 0), Q0 = 2 x the scene's rate" } else { "full model" },
            problem.half_width,
            problem.half_width / last.l
        ),
        format!(
            "tip speed at t = {:.4e} s: {:.3e} m/s = {:.2} % of the Rayleigh speed {:.1} m/s",
            times[0],
            v,
            100.0 * v / problem.rayleigh,
            problem.rayleigh
        ),
        format!(
            "confining stress sigma_0 = {:.3e} Pa (p0 is the net pressure p - sigma_0); fluid compression stores (sigma_0 + p0)/K_w = {:.2} % of the fracture volume at t = {:.4e} s",
            problem.confining,
            100.0 * (problem.confining + first.p0) / problem.bulk_modulus,
            times[0]
        ),
    ]
}

/// `fdem verify kgd-*`: three meshes, three times each.
pub fn run_case(opts: &CaseOptions, regime: Regime) -> Result<Report> {
    let sizes = regime.sizes();
    let coarse = model(&opts.scenes_dir, regime, sizes[0])?;
    let problem = Problem::of(&coarse)?;
    drop(coarse);
    let times: Vec<f64> = TIME_FRACTIONS.iter().map(|f| f * problem.end).collect();
    let mut rows = vec![];
    for (i, &h) in sizes.iter().enumerate() {
        let samples = run(opts, regime, h, &times)?;
        for s in &samples {
            eprintln!(
                "  h = {h:.5} m, t = {:.4e} s ({} steps, {:.1} s): L = {:.4} m ({:.4}), w0 = {:.4e} m ({:.4e}), p0 = {:.4e} Pa ({:.4e})",
                s.t, s.steps, s.wall_s, s.measured.l, s.exact.l, s.measured.w0, s.exact.w0, s.measured.p0, s.exact.p0
            );
            rows.push(row(regime, h, s, i + 1 == sizes.len()));
        }
    }
    let n = times.len();
    let refined = falls_with_refinement(&rows[..n], &rows[rows.len() - n..]);
    let name = match regime {
        Regime::Toughness => "kgd-toughness",
        Regime::Viscosity => "kgd-viscosity",
    };
    let mut report = Report::new(
        name,
        rows,
        refined && regime.in_regime(problem.groups.k_m()),
    );
    report.notes = notes(&problem, regime, &times);
    report.notes.push(format!(
        "errors fall with refinement (mean over the times, finest <= coarsest, each error): {refined}"
    ));
    Ok(report)
}

/// Each error's mean over the comparison times is no larger on the finest mesh than on the
/// coarsest.
pub fn falls_with_refinement(coarse: &[Row], fine: &[Row]) -> bool {
    let mean = |rows: &[Row], k: &str| {
        rows.iter()
            .map(|r| {
                r.errors
                    .as_ref()
                    .and_then(|e| e.get(k))
                    .and_then(|v| v.as_f64())
                    .unwrap_or(f64::NAN)
            })
            .sum::<f64>()
            / rows.len() as f64
    };
    ["L_rel", "w0_rel", "p0_rel"]
        .iter()
        .all(|k| mean(fine, k) <= mean(coarse, k))
}
