//! `fdem bench coupling-curve` (issue 10): the speed-versus-error curve of the coupling.
//!
//! For a scene: the k = 1 Gauss–Seidel reference over `steps` solid steps (or to the scene's
//! `[time] end` if that comes first), then every scheme
//! ([`Variant::ALL`]: Gauss–Seidel, Jacobi, implicit with constant relaxation, Aitken and
//! IQN-ILS, and Gauss–Seidel with adaptive windows of at most k steps) at each sync window k of
//! the sweep, each run to the reference's simulated time.
//! A scheme's sweep stops at the first k whose run stops (a divergence or a window that does
//! not converge, with its diagnosis) or whose error exceeds [`STOP_ERROR`].
//!
//! Measured per run: the wall time of the coupling loop (windows, the solid's step choice, the
//! exchange and the divergence checks; the model is built once per scene and the participants
//! before the clock starts, the sampling below is subtracted), the scene's quantities at every
//! window end, and for implicit runs the mean iterations per window. The quantities:
//! - a KGD scene (an injection rate at a point, no well): the half-length L, inlet aperture w₀
//!   and inlet net pressure p₀ that the KGD verification measures ([`Problem::fracture`]), on
//!   the verification's coarsest mesh ([`KGD_H`]);
//! - any other scene: the run summary's injection pressure, injected volume, wetted length
//!   and broken joints.
//!
//! Errors against the reference, per quantity q: the **history error**
//! Σ_w |q(t_w) − q_ref(t_w)| / Σ_w |q_ref(t_w)| over the run's window ends t_w (q_ref at the
//! reference step nearest to t_w), and the **end error** |q(T) − q_ref(T)| / |q_ref(T)| at the
//! common end time T. The history error is the one the curve, the stop rule and the stable
//! window use: a fracture grows one joint at a time and the pressure saw-tooths between breaks,
//! so at one instant a run a fraction of a break ahead of the reference shows a p₀ error of
//! tens of per cent that says little about the coupling (the end error is reported beside it).
//! The error of a run is the largest over its quantities.
//!
//! The **largest stable window** of a scheme is the largest k of the sweep such that the runs
//! at k and at every smaller k of the sweep finished without a stop and with an error ≤
//! [`STABLE_ERROR`].
//!
//! A scene with wells whose network starts dry is started saturated
//! (`fluid.initial_saturation = 1`): on the §6.1 scene filling the 0.01 m² well at
//! Q = 0.53 m²/s takes 0.019 s, ≈ 7 600 solid steps in which the pressure stays 0 and the
//! coupling has nothing to do; saturated, the pressure builds from the first step.
//!
//! Writes `coupling_curve_<scene>.png` (error against wall time, log–log, one line per
//! scheme), `.md` (the tables of docs/coupling.md) and `.json` (rows and the per-scheme
//! summary) to the output folder.

use crate::inprocess::{FluidParticipant, SolidParticipant};
use crate::kgd::{self, Problem};
use crate::scheme::Coupler;
use fdem_plot::{save_png, Plot, Series, Style};
use fdem_scene::report::{CaseOptions, Report, Row};
use fdem_scene::scene::{Acceleration, CouplingScheme, FluidBound};
use fdem_scene::{Error, Model, Result};
use std::fmt::Write as _;
use std::path::{Path, PathBuf};
use std::time::Instant;

pub const CASE: &str = "coupling-curve";

/// The scenes of the case when `--scene` is not given, with their reference lengths in solid
/// steps (`--steps` overrides them).
pub const SCENES: [(&str, u64); 2] = [
    ("kgd_toughness.toml", 12_000),
    ("simulfrac_one_well_iso.toml", 600),
];

/// The reference's length for a scene given with `--scene` that is not one of [`SCENES`].
pub const DEFAULT_STEPS: u64 = 1000;

/// The sync windows swept (solid steps), up to the reference's length.
pub const WINDOWS: [u64; 14] = [
    1, 2, 5, 10, 20, 50, 100, 200, 500, 1000, 2000, 5000, 10_000, 20_000,
];

/// A scheme's sweep stops after a run whose error exceeds this (relative, a fraction).
pub const STOP_ERROR: f64 = 0.5;

/// The error bound of a stable window (relative, a fraction).
pub const STABLE_ERROR: f64 = 0.05;

/// Implicit runs iterate a window at most this often (or the scene's `max_iterations` if
/// larger): constant relaxation with ω = 0.5 gains a factor 2 per iteration, so from a cold
/// start (the first window's guess is 0) it needs ≈ 20 iterations for a residual of 1e-6, the
/// scene default's whole budget. The other settings (tolerance, ω, IQN-ILS reuse) are the
/// scene's.
pub const MAX_ITERATIONS: u32 = 50;

/// Element size along the fracture of a KGD scene (the verification's coarsest toughness
/// mesh), m.
pub const KGD_H: f64 = 1.0 / 32.0;

/// A coupling scheme with, for the implicit one, its acceleration.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Variant {
    GaussSeidel,
    Jacobi,
    Implicit(Acceleration),
    /// Gauss–Seidel with adaptive windows of at most k steps (`coupling.window_change` =
    /// [`ADAPTIVE_CHANGE`]).
    Adaptive,
}

/// The target change of the adaptive variant (docs/coupling.md, "Adaptive windows").
pub const ADAPTIVE_CHANGE: f64 = 0.01;

impl Variant {
    pub const ALL: [Variant; 6] = [
        Variant::GaussSeidel,
        Variant::Jacobi,
        Variant::Implicit(Acceleration::Constant),
        Variant::Implicit(Acceleration::Aitken),
        Variant::Implicit(Acceleration::IqnIls),
        Variant::Adaptive,
    ];

    pub fn name(self) -> &'static str {
        match self {
            Variant::GaussSeidel => "gauss-seidel",
            Variant::Jacobi => "jacobi",
            Variant::Implicit(Acceleration::Constant) => "implicit+constant",
            Variant::Implicit(Acceleration::Aitken) => "implicit+aitken",
            Variant::Implicit(Acceleration::IqnIls) => "implicit+iqn-ils",
            Variant::Adaptive => "gauss-seidel+adaptive",
        }
    }

    fn scheme(self) -> CouplingScheme {
        match self {
            Variant::GaussSeidel | Variant::Adaptive => CouplingScheme::GaussSeidel,
            Variant::Jacobi => CouplingScheme::Jacobi,
            Variant::Implicit(_) => CouplingScheme::Implicit,
        }
    }
}

/// What a scene is measured by.
enum Kind {
    Kgd(Problem),
    Summary,
}

impl Kind {
    fn quantities(&self) -> &'static [&'static str] {
        match self {
            Kind::Kgd(_) => &["L", "w0", "p0"],
            Kind::Summary => &[
                "injection_pressure",
                "injected_volume",
                "wetted_length",
                "broken_joints",
            ],
        }
    }

    /// The quantities of the coupler's current state.
    fn measure(&self, model: &Model, c: &Coupler) -> Vec<f64> {
        match self {
            Kind::Kgd(p) => {
                let f = p.fracture(&model.network, &c.ex);
                vec![f.l, f.w0, f.p0]
            }
            Kind::Summary => {
                let d = c.diagnostics();
                vec![
                    d.injection_pressure.unwrap_or(f64::NAN),
                    d.injected_volume.unwrap_or(f64::NAN),
                    d.wetted_length.unwrap_or(f64::NAN),
                    d.broken.map_or(f64::NAN, |b| b as f64),
                ]
            }
        }
    }
}

/// A scene ready to be run: the model (built once) and how it is measured.
struct Setup {
    name: String,
    model: Model,
    kind: Kind,
    notes: Vec<String>,
}

fn setup(path: &Path) -> Result<Setup> {
    let mut loaded = fdem_scene::load(path)?;
    let name = loaded.name();
    let mut notes = vec![];
    let s = &loaded.scene;
    let kgd = s.wells.is_empty()
        && s.injection
            .first()
            .is_some_and(|i| i.rate.is_some() && i.point.is_some());
    if kgd {
        kgd::set_size(&mut loaded, KGD_H);
        notes.push(format!(
            "{name}: KGD scene on the verification's coarsest mesh (mesh.size_near = h = {KGD_H} m along the fracture, joints on y = 0 only); quantities L, w0, p0 (net) as the KGD verification measures them"
        ));
    }
    let wells = !loaded.scene.wells.is_empty();
    if let Some(f) = loaded
        .scene
        .fluid
        .as_mut()
        .filter(|f| wells && f.initial_saturation == 0.0)
    {
        f.initial_saturation = 1.0;
        notes.push(format!(
            "{name}: started saturated (fluid.initial_saturation = 1): from dry, the wells fill first ({}), the pressure stays 0 and the coupling has nothing to do",
            fill_time(&loaded.scene)
        ));
    }
    // One step rule for every variant of the curve: the per-FDEM-node bound holds only at
    // Gauss–Seidel k = 1 (docs/coupling.md), and the variants are compared at equal steps.
    if let Some(so) = loaded
        .scene
        .solid
        .as_mut()
        .filter(|so| so.fluid_bound != FluidBound::Vertex)
    {
        so.fluid_bound = FluidBound::Vertex;
        notes.push(format!(
            "{name}: solid.fluid_bound = \"vertex\" for every variant (the scene's \"faces\" bound holds only at Gauss–Seidel k = 1)"
        ));
    }
    let model = Model::build(loaded)?;
    let kind = if kgd {
        Kind::Kgd(Problem::of(&model)?)
    } else {
        Kind::Summary
    };
    Ok(Setup {
        name,
        model,
        kind,
        notes,
    })
}

/// The wells' volume over the injection rate, as text.
fn fill_time(s: &fdem_scene::Scene) -> String {
    let v: f64 = s
        .wells
        .iter()
        .map(|w| {
            w.points
                .windows(2)
                .map(|p| (p[1][0] - p[0][0]).hypot(p[1][1] - p[0][1]))
                .sum::<f64>()
                * w.aperture
        })
        .sum();
    let q: f64 = s.injection.iter().filter_map(|i| i.rate).sum();
    if q > 0.0 {
        format!(
            "volume {v:.3e} m², rate {q:.3e} m²/s: {:.3} s",
            v / q.max(f64::MIN_POSITIVE)
        )
    } else {
        format!("volume {v:.3e} m²")
    }
}

/// How long a run goes.
#[derive(Clone, Copy)]
enum Horizon {
    Steps(u64),
    /// Until the first step at or past this time, s.
    Time(f64),
}

/// One run of the sweep.
#[derive(Debug, Clone)]
struct Outcome {
    variant: Variant,
    k: u64,
    /// Coupling loop without the sampling, s.
    wall_s: f64,
    time: f64,
    steps: u64,
    windows: u64,
    /// Implicit runs: iterations over the run (also of a window that did not converge).
    iterations: Option<u64>,
    /// The kind's quantities at every window end (t, values), window 0 excluded.
    history: Vec<(f64, Vec<f64>)>,
    /// The diagnosis of a run that stopped.
    stopped: Option<String>,
}

impl Outcome {
    fn iterations_per_window(&self) -> Option<f64> {
        self.iterations
            .map(|n| n as f64 / self.windows.max(1) as f64)
    }
    /// The quantities at the end (NaN when the run stopped).
    fn end(&self, n: usize) -> Vec<f64> {
        match (&self.stopped, self.history.last()) {
            (None, Some((_, v))) => v.clone(),
            _ => vec![f64::NAN; n],
        }
    }
}

fn drive(
    setup: &Setup,
    variant: Variant,
    k: u64,
    horizon: Horizon,
    threads: usize,
) -> Result<Outcome> {
    let model = &setup.model;
    let s = &model.scene.scene;
    let solid = SolidParticipant::new(model, threads)?;
    let fluid = FluidParticipant::new(model)?;
    let sizes = (model.network.n_edges(), model.network.n_nodes());
    let kw = s.fluid.as_ref().map(|f| f.bulk_modulus).unwrap_or(0.0);
    let mut c = Coupler::new(
        Box::new(solid),
        Some(Box::new(fluid)),
        variant.scheme(),
        k,
        sizes,
        kw,
    )?;
    let mut coupling = s.coupling.clone();
    if let Variant::Implicit(a) = variant {
        coupling.acceleration = a;
    }
    coupling.max_iterations = coupling.max_iterations.max(MAX_ITERATIONS);
    // k is the window of the fixed variants, the longest window of the adaptive one.
    coupling.window_change = if variant == Variant::Adaptive {
        ADAPTIVE_CHANGE
    } else {
        0.0
    };
    c.configure(&coupling);
    let start = Instant::now();
    let mut sampling = 0.0;
    let mut history = vec![];
    let mut stopped = None;
    // The scene's own end caps a reference longer than the scene.
    let end = if s.time.end > 0.0 {
        s.time.end
    } else {
        f64::INFINITY
    };
    loop {
        let w = match horizon {
            Horizon::Steps(n) if c.steps < n && c.time < end => {
                c.next_window_until(end, n - c.steps)
            }
            Horizon::Time(t) if c.time < t => c.next_window_until(t, u64::MAX),
            _ => break,
        };
        if let Err(e) = w.and_then(|mut w| c.advance(&mut w)) {
            stopped = Some(e.to_string());
            break;
        }
        let t = Instant::now();
        history.push((c.time, setup.kind.measure(model, &c)));
        sampling += t.elapsed().as_secs_f64();
    }
    let wall_s = start.elapsed().as_secs_f64() - sampling;
    let _ = c.finish();
    Ok(Outcome {
        variant,
        k,
        wall_s,
        time: c.time,
        steps: c.steps,
        windows: c.window,
        iterations: (c.scheme == CouplingScheme::Implicit).then_some(c.implicit.total),
        history,
        stopped,
    })
}

/// |x − r| / |r| (0 when both are 0).
fn rel(x: f64, r: f64) -> f64 {
    if x == r {
        0.0
    } else {
        (x - r).abs() / r.abs()
    }
}

/// The reference's values at the step nearest to `t`.
fn nearest(reference: &[(f64, Vec<f64>)], t: f64) -> &[f64] {
    let i = reference.partition_point(|(s, _)| *s < t);
    let j = match (i.checked_sub(1), reference.get(i)) {
        (Some(a), Some((tb, _))) if (t - reference[a].0) <= (tb - t) => a,
        (Some(a), None) => a,
        _ => i,
    };
    &reference[j].1
}

/// History errors (see the module documentation) of `run` against `reference`, per quantity.
fn history_errors(run: &Outcome, reference: &Outcome, n: usize) -> Vec<f64> {
    if run.stopped.is_some() || run.history.is_empty() {
        return vec![f64::NAN; n];
    }
    let (mut num, mut den) = (vec![0.0; n], vec![0.0; n]);
    for (t, x) in &run.history {
        let r = nearest(&reference.history, *t);
        for q in 0..n {
            num[q] += (x[q] - r[q]).abs();
            den[q] += r[q].abs();
        }
    }
    (0..n)
        .map(|q| if num[q] == 0.0 { 0.0 } else { num[q] / den[q] })
        .collect()
}

/// The largest of `errors` (NaN if any is NaN).
fn max_error(errors: &[f64]) -> f64 {
    if errors.iter().any(|e| e.is_nan()) {
        return f64::NAN;
    }
    errors.iter().fold(0.0f64, |m, &e| m.max(e))
}

/// A measured row: the outcome, its errors and their maxima.
struct Measured {
    o: Outcome,
    /// History errors per quantity.
    errors: Vec<f64>,
    error: f64,
    /// End errors per quantity.
    end_errors: Vec<f64>,
    end_error: f64,
}

impl Measured {
    fn finished(&self) -> bool {
        self.o.stopped.is_none()
    }
    fn stable(&self) -> bool {
        self.finished() && self.error <= STABLE_ERROR
    }
}

/// What the sweep of one scheme gave.
struct SchemeSummary {
    variant: Variant,
    /// The largest stable window (see the module documentation).
    largest_stable: Option<u64>,
    /// Mean iterations per window over the runs that finished (implicit schemes).
    mean_iterations: Option<f64>,
    /// Why the sweep ended: the first run that stopped or exceeded the bound.
    ended: String,
}

/// One scene's curve.
struct Curve {
    setup_notes: Vec<String>,
    name: String,
    quantities: &'static [&'static str],
    reference: Outcome,
    rows: Vec<Measured>,
    summaries: Vec<SchemeSummary>,
}

impl Curve {
    /// The quantities whose histories are plotted: the pressure and the fracture length.
    fn history_quantities(&self) -> Vec<usize> {
        ["p0", "L", "injection_pressure", "wetted_length"]
            .iter()
            .filter_map(|n| self.quantities.iter().position(|q| q == n))
            .collect()
    }

    /// The wall time speed-ups are relative to: the Gauss–Seidel k = 1 row (the reference's
    /// second run, made in the same conditions as the other rows), else the reference.
    fn base_wall(&self) -> f64 {
        self.rows
            .iter()
            .find(|m| m.o.variant == Variant::GaussSeidel && m.o.k == 1 && m.finished())
            .map_or(self.reference.wall_s, |m| m.o.wall_s)
    }
}

fn sweep(
    setup: &Setup,
    steps: u64,
    windows: &[u64],
    variants: &[Variant],
    threads: usize,
) -> Result<Curve> {
    eprintln!(
        "  {}: reference gauss-seidel k = 1, {steps} steps",
        setup.name
    );
    let reference = drive(
        setup,
        Variant::GaussSeidel,
        1,
        Horizon::Steps(steps),
        threads,
    )?;
    if let Some(why) = &reference.stopped {
        return Err(Error::Other(format!(
            "{}: the k = 1 Gauss–Seidel reference stopped, so there is nothing to compare with: {why}",
            setup.name
        )));
    }
    let t_end = reference.time;
    let mut ks: Vec<u64> = windows.iter().copied().filter(|&k| k <= steps).collect();
    ks.push(1);
    ks.sort_unstable();
    ks.dedup();
    let mut rows = vec![];
    let mut summaries = vec![];
    for &v in variants {
        let mut ended = format!(
            "every window of the sweep ran (up to k = {})",
            ks[ks.len() - 1]
        );
        for &k in &ks {
            let o = drive(setup, v, k, Horizon::Time(t_end), threads)?;
            let n = setup.kind.quantities().len();
            let errors = history_errors(&o, &reference, n);
            let end = o.end(n);
            let r_end = reference.end(n);
            let end_errors: Vec<f64> = (0..n).map(|q| rel(end[q], r_end[q])).collect();
            let m = Measured {
                error: max_error(&errors),
                errors,
                end_error: max_error(&end_errors),
                end_errors,
                o,
            };
            eprintln!(
                "  {} {} k = {k}: wall {:.2} s, t = {:.4e} s, error {:.3e} (end {:.3e}){}{}",
                setup.name,
                v.name(),
                m.o.wall_s,
                m.o.time,
                m.error,
                m.end_error,
                m.o.iterations_per_window()
                    .map(|n| format!(", {n:.2} iterations/window"))
                    .unwrap_or_default(),
                m.o.stopped
                    .as_ref()
                    .map(|s| format!(", stopped: {}", short(s)))
                    .unwrap_or_default()
            );
            let stop = if let Some(why) = &m.o.stopped {
                Some(format!("k = {k} stopped: {}", short(why)))
            } else if m.error.is_nan() || m.error > STOP_ERROR {
                Some(format!(
                    "k = {k}: error {:.1} % > {:.0} %",
                    100.0 * m.error,
                    100.0 * STOP_ERROR
                ))
            } else {
                None
            };
            rows.push(m);
            if let Some(s) = stop {
                ended = s;
                break;
            }
        }
        let mine: Vec<&Measured> = rows.iter().filter(|m| m.o.variant == v).collect();
        let largest_stable = mine.iter().take_while(|m| m.stable()).last().map(|m| m.o.k);
        let its: Vec<f64> = mine
            .iter()
            .filter(|m| m.finished())
            .filter_map(|m| m.o.iterations_per_window())
            .collect();
        summaries.push(SchemeSummary {
            variant: v,
            largest_stable,
            mean_iterations: (!its.is_empty()).then(|| its.iter().sum::<f64>() / its.len() as f64),
            ended,
        });
    }
    Ok(Curve {
        setup_notes: setup.notes.clone(),
        name: setup.name.clone(),
        quantities: setup.kind.quantities(),
        reference,
        rows,
        summaries,
    })
}

/// A diagnosis without its cure (the full text is in the report's notes).
fn short(msg: &str) -> String {
    let mut s = msg;
    for cut in [" Cure:", " (coupled run:", " (implicit coupling:"] {
        if let Some(i) = s.find(cut) {
            s = &s[..i];
        }
    }
    s.trim_end_matches('.').to_string()
}

/// `fdem bench coupling-curve`.
pub fn run_case(opts: &CaseOptions) -> Result<Report> {
    let scenes: Vec<(PathBuf, u64)> = match &opts.scene {
        Some(s) => {
            let own = SCENES
                .iter()
                .find(|(n, _)| s.file_name().is_some_and(|f| f == *n))
                .map_or(DEFAULT_STEPS, |&(_, n)| n);
            vec![(s.clone(), opts.steps.unwrap_or(own))]
        }
        None => SCENES
            .iter()
            .map(|&(s, n)| (opts.scenes_dir.join(s), opts.steps.unwrap_or(n)))
            .collect(),
    };
    let windows = opts.windows.clone().unwrap_or_else(|| WINDOWS.to_vec());
    let variants: Vec<Variant> = match &opts.schemes {
        None => Variant::ALL.to_vec(),
        Some(names) => names
            .iter()
            .map(|n| {
                Variant::ALL
                    .into_iter()
                    .find(|v| v.name() == n.trim())
                    .ok_or_else(|| {
                        let known: Vec<&str> = Variant::ALL.iter().map(|v| v.name()).collect();
                        Error::Other(format!(
                            "--schemes: unknown scheme '{n}'; known: {}",
                            known.join(", ")
                        ))
                    })
            })
            .collect::<Result<_>>()?,
    };
    if windows.contains(&0) {
        return Err(Error::Other(
            "--windows: a sync window is at least 1 solid step".into(),
        ));
    }
    let mut rows = vec![];
    let mut notes = vec![];
    let mut files = vec![];
    let mut deterministic = true;
    std::fs::create_dir_all(&opts.out_dir).map_err(|e| Error::io(&opts.out_dir, e))?;
    for (path, steps) in scenes {
        if steps == 0 {
            return Err(Error::Other("--steps must be at least 1".into()));
        }
        let setup = setup(&path)?;
        let curve = sweep(&setup, steps, &windows, &variants, opts.threads)?;
        let gs1 = curve
            .rows
            .iter()
            .find(|m| m.o.variant == Variant::GaussSeidel && m.o.k == 1);
        if variants.contains(&Variant::GaussSeidel) {
            deterministic &= gs1.is_some_and(|m| m.error == 0.0);
        }
        rows.extend(report_rows(&curve, steps, opts.threads));
        notes.extend(curve_notes(&curve, steps));
        let base = opts.out_dir.join(format!("coupling_curve_{}", curve.name));
        let mut plots = vec![(plot(&curve), base.with_extension("png"))];
        for q in curve.history_quantities() {
            plots.push((
                history_plot(&curve, q),
                opts.out_dir.join(format!(
                    "coupling_curve_{}_{}.png",
                    curve.name, curve.quantities[q]
                )),
            ));
        }
        for (p, png) in plots {
            // A plot that cannot be drawn (nothing finite to draw) must not stop the bench.
            match save_png(&p, &png, (900, 560)) {
                Ok(()) => files.push(png.display().to_string()),
                Err(e) => eprintln!("fdem: warning: {e}"),
            }
        }
        let md = base.with_extension("md");
        std::fs::write(&md, markdown(&curve, steps)).map_err(|e| Error::io(&md, e))?;
        let json = base.with_extension("json");
        let text = serde_json::to_string_pretty(&curve_json(&curve, steps))
            .map_err(|e| Error::Other(e.to_string()))?;
        std::fs::write(&json, text + "\n").map_err(|e| Error::io(&json, e))?;
        files.extend([md, json].map(|p| p.display().to_string()));
    }
    notes.push(format!(
        "the Gauss–Seidel k = 1 row is a second run of the reference; its error is 0 when runs are deterministic: {deterministic}"
    ));
    let mut r = Report::new(CASE, rows, deterministic);
    r.notes = notes;
    r.files = files;
    Ok(r)
}

fn report_rows(c: &Curve, steps: u64, threads: usize) -> Vec<Row> {
    c.rows
        .iter()
        .map(|m| {
            let o = &m.o;
            let mut r = Row::new()
                .param("scene", c.name.as_str())
                .param("scheme", m.o.variant.name())
                .param("k", o.k)
                .param("reference_steps", steps)
                .param("t", c.reference.time)
                .param("threads", threads as u64)
                .metric("wall_s", o.wall_s)
                .metric("t_end", o.time)
                .metric("steps", o.steps as f64)
                .metric("windows", o.windows as f64)
                .metric("stopped", o.stopped.is_some() as u8 as f64)
                .metric("error", m.error)
                .metric("end_error", m.end_error);
            if o.stopped.is_none() {
                r = r.metric("speedup", c.base_wall() / o.wall_s);
            }
            let end = o.end(c.quantities.len());
            for (i, q) in c.quantities.iter().enumerate() {
                r = r
                    .metric(&format!("{q}_rel"), m.errors[i])
                    .metric(&format!("{q}_end_rel"), m.end_errors[i])
                    .metric(q, end[i]);
            }
            if let Some(n) = o.iterations_per_window() {
                r = r.metric("iterations_per_window", n);
            }
            r.wall(o.wall_s)
        })
        .collect()
}

fn stable_text(k: Option<u64>) -> String {
    k.map(|k| k.to_string())
        .unwrap_or_else(|| "none".to_string())
}

/// The reference's end quantities, `name = value` with `digits` after the point (exponent form).
fn reference_end(c: &Curve, digits: usize) -> String {
    c.quantities
        .iter()
        .zip(c.reference.end(c.quantities.len()))
        .map(|(q, v)| format!("{q} = {v:.digits$e}"))
        .collect::<Vec<_>>()
        .join(", ")
}

fn curve_notes(c: &Curve, steps: u64) -> Vec<String> {
    let mut n = c.setup_notes.clone();
    let r = &c.reference;
    n.push(format!(
        "{}: reference gauss-seidel k = 1, {steps} solid steps to t = {:.6e} s in {:.2} s; {}",
        c.name,
        r.time,
        r.wall_s,
        reference_end(c, 6)
    ));
    for m in &c.rows {
        if let Some(why) = &m.o.stopped {
            n.push(format!(
                "{}: {} k = {} stopped at t = {:.6e} s: {why}",
                c.name,
                m.o.variant.name(),
                m.o.k,
                m.o.time
            ));
        }
    }
    for s in &c.summaries {
        n.push(format!(
            "{}: {}: largest stable window {} (finished, error <= {:.0} % at it and every smaller window); sweep ended: {}",
            c.name,
            s.variant.name(),
            stable_text(s.largest_stable),
            100.0 * STABLE_ERROR,
            s.ended
        ));
    }
    n
}

fn curve_json(c: &Curve, steps: u64) -> serde_json::Value {
    let rows: Vec<serde_json::Value> = c
        .rows
        .iter()
        .map(|m| {
            let o = &m.o;
            serde_json::json!({
                "scheme": o.variant.name(),
                "k": o.k,
                "wall_s": o.wall_s,
                "t_end": o.time,
                "steps": o.steps,
                "windows": o.windows,
                "values": by_quantity(c.quantities, &o.end(c.quantities.len())),
                "errors": by_quantity(c.quantities, &m.errors),
                "error": num(m.error),
                "end_errors": by_quantity(c.quantities, &m.end_errors),
                "end_error": num(m.end_error),
                "iterations_per_window": o.iterations_per_window(),
                "stopped": o.stopped,
            })
        })
        .collect();
    let schemes: Vec<serde_json::Value> = c
        .summaries
        .iter()
        .map(|s| {
            serde_json::json!({
                "scheme": s.variant.name(),
                "largest_stable_k": s.largest_stable,
                "mean_iterations_per_window": s.mean_iterations,
                "sweep_ended": s.ended,
            })
        })
        .collect();
    serde_json::json!({
        "scene": c.name,
        "reference_steps": steps,
        "t": c.reference.time,
        "reference_wall_s": c.reference.wall_s,
        "stable_error": STABLE_ERROR,
        "stop_error": STOP_ERROR,
        "notes": c.setup_notes,
        "rows": rows,
        "schemes": schemes,
    })
}

fn by_quantity(q: &[&str], v: &[f64]) -> serde_json::Map<String, serde_json::Value> {
    q.iter()
        .zip(v)
        .map(|(q, &v)| (q.to_string(), num(v)))
        .collect()
}

fn num(v: f64) -> serde_json::Value {
    serde_json::Number::from_f64(v)
        .map(serde_json::Value::Number)
        .unwrap_or(serde_json::Value::Null)
}

fn pct(e: f64) -> String {
    if e.is_nan() {
        "–".into()
    } else if e == 0.0 {
        "0".into()
    } else {
        format!("{:.3} %", 100.0 * e)
    }
}

fn markdown(c: &Curve, steps: u64) -> String {
    let mut s = String::new();
    let r = &c.reference;
    let _ = writeln!(
        s,
        "{}: reference Gauss–Seidel k = 1, {steps} solid steps to t = {:.4e} s, coupling loop {:.2} s ({}). Errors: history errors against the reference (relative, at every window end), the largest of them (error), the largest relative error at the end time (end error); speed-up: the wall time of the Gauss–Seidel k = 1 row over the row's.\n",
        c.name,
        r.time,
        r.wall_s,
        reference_end(c, 4)
    );
    let q = c.quantities;
    let _ = writeln!(
        s,
        "| scheme | k | wall, s | speed-up | {} | error | end error | iterations / window | outcome |",
        q.iter()
            .map(|q| format!("{q} err"))
            .collect::<Vec<_>>()
            .join(" | ")
    );
    let _ = writeln!(
        s,
        "|---|---|---|---|{}---|---|---|---|",
        "---|".repeat(q.len())
    );
    for m in &c.rows {
        let o = &m.o;
        let _ = writeln!(
            s,
            "| {} | {} | {:.2} | {} | {} | {} | {} | {} | {} |",
            o.variant.name(),
            o.k,
            o.wall_s,
            if o.stopped.is_none() {
                format!("{:.2}", c.base_wall() / o.wall_s)
            } else {
                "–".into()
            },
            m.errors
                .iter()
                .map(|&e| pct(e))
                .collect::<Vec<_>>()
                .join(" | "),
            pct(m.error),
            pct(m.end_error),
            o.iterations_per_window()
                .map(|n| format!("{n:.2}"))
                .unwrap_or_else(|| "–".into()),
            match &o.stopped {
                Some(why) => format!("stopped at t = {:.3e} s: {}", o.time, short(why)),
                None => "finished".into(),
            }
        );
    }
    let _ = writeln!(
        s,
        "\n| scheme | largest stable k | wall there, s | speed-up there | error there | mean iterations / window | sweep ended |"
    );
    let _ = writeln!(s, "|---|---|---|---|---|---|---|");
    for sm in &c.summaries {
        let at = sm.largest_stable.and_then(|k| {
            c.rows
                .iter()
                .find(|m| m.o.variant == sm.variant && m.o.k == k)
        });
        let _ = writeln!(
            s,
            "| {} | {} | {} | {} | {} | {} | {} |",
            sm.variant.name(),
            stable_text(sm.largest_stable),
            at.map(|m| format!("{:.2}", m.o.wall_s))
                .unwrap_or_else(|| "–".into()),
            at.map(|m| format!("{:.2}", c.base_wall() / m.o.wall_s))
                .unwrap_or_else(|| "–".into()),
            at.map(|m| pct(m.error)).unwrap_or_else(|| "–".into()),
            sm.mean_iterations
                .map(|n| format!("{n:.2}"))
                .unwrap_or_else(|| "–".into()),
            sm.ended
        );
    }
    s
}

/// A scheme's colour in the plots (the same whichever schemes were swept).
fn colour(v: Variant) -> usize {
    Variant::ALL.iter().position(|&x| x == v).unwrap_or(0)
}

/// At most this many points of a history are drawn.
const HISTORY_POINTS: usize = 1500;

/// Quantity `q` against time: the reference, and per scheme the run at its largest stable
/// window and the first finished run past it (the one whose error ended the sweep).
fn history_plot(c: &Curve, q: usize) -> Plot {
    let line = |o: &Outcome| -> Vec<(f64, f64)> {
        let every = o.history.len().div_ceil(HISTORY_POINTS).max(1);
        o.history
            .iter()
            .enumerate()
            .filter(|(i, _)| i % every == 0 || i + 1 == o.history.len())
            .map(|(_, (t, v))| (*t, v[q]))
            .collect()
    };
    let mut series = vec![Series::new(
        "reference (gauss-seidel k = 1)",
        line(&c.reference),
        Style::Line,
        7,
    )];
    for sm in &c.summaries {
        let i = colour(sm.variant);
        let mine: Vec<&Measured> = c
            .rows
            .iter()
            .filter(|m| m.o.variant == sm.variant && m.finished())
            .collect();
        let stable = mine
            .iter()
            .position(|m| Some(m.o.k) == sm.largest_stable && m.o.k > 1);
        let past = mine
            .iter()
            .position(|m| sm.largest_stable.is_none_or(|k| m.o.k > k));
        for j in [stable, past].into_iter().flatten() {
            let m = mine[j];
            series.push(Series::new(
                format!(
                    "{} k = {} (error {})",
                    sm.variant.name(),
                    m.o.k,
                    pct(m.error)
                ),
                line(&m.o),
                Style::Line,
                i,
            ));
        }
    }
    Plot {
        title: format!(
            "{}: {} over time, reference and each scheme's largest stable window and the next",
            c.name, c.quantities[q]
        ),
        x_label: "t, s".into(),
        y_label: c.quantities[q].to_string(),
        series,
        ..Default::default()
    }
}

fn plot(c: &Curve) -> Plot {
    let series = c
        .summaries
        .iter()
        .map(|sm| {
            let v = sm.variant;
            let i = colour(v);
            let pts = c
                .rows
                .iter()
                .filter(|m| m.o.variant == v && m.finished() && m.error > 0.0)
                .map(|m| (m.o.wall_s, 100.0 * m.error))
                .collect();
            Series::new(v.name(), pts, Style::LinePoints, i)
        })
        .collect();
    Plot {
        title: format!(
            "{}: coupling error vs wall time (points: k = 1, 2, 5, …; finished runs)",
            c.name
        ),
        x_label: "coupling loop wall time, s (reference k = 1: error 0, not drawn)".into(),
        y_label: "history error vs k = 1, % (max over quantities)".into(),
        log_x: true,
        log_y: true,
        series,
    }
}
