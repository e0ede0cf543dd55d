//! `fdem replay`: drives one participant with the other's logged outputs, window by window, and
//! compares what it produces with what the log recorded (DESIGN §9).
//!
//! Which logged window feeds which input follows the scheme of the run (`docs/coupling.md`):
//! the solid of window w always received the pressure of window w − 1; the fluid received the
//! apertures of window w (Gauss–Seidel) or w − 1 (Jacobi). The replayed solid takes its own
//! steps (they depend only on its inputs), and the replay checks that its window ends at the
//! logged time bit for bit.

use crate::log::{LogReader, Topic, Window as LogWindow};
use crate::participant::{Exchange, Participant, Role, Window};
use fdem_scene::scene::{CouplingScheme, Interpolation};
use fdem_scene::{Error, Model, Result};
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

/// What to replay.
#[derive(Debug, Clone)]
pub struct ReplayOptions {
    pub log: PathBuf,
    pub role: Role,
    /// Scene to build the participant from (default: the scene path recorded in the log).
    pub scene: Option<PathBuf>,
    /// In-process (default), an external process or an FMU.
    pub backend: crate::backend::Backend,
    /// Tolerance on |replayed − logged| / max(|logged|, tiny) (0 = bit-identical).
    pub tol: f64,
    pub threads: usize,
}

/// Largest differences of one variable over the replay.
#[derive(Debug, Clone, Default, serde::Serialize)]
pub struct VarDiff {
    pub max_abs: f64,
    pub max_rel: f64,
    /// Entries that differ at all (bitwise).
    pub differing: u64,
}

/// The first place where the replay departed from the log.
#[derive(Debug, Clone, serde::Serialize)]
pub struct Mismatch {
    pub window: u64,
    pub variable: String,
    pub index: usize,
    pub logged: f64,
    pub replayed: f64,
}

/// The JSON report of a replay.
#[derive(Debug, Clone, serde::Serialize)]
pub struct ReplayReport {
    pub log: PathBuf,
    pub participant: Role,
    pub label: String,
    pub scheme: String,
    pub windows: u64,
    pub tol: f64,
    pub ok: bool,
    pub first_mismatch: Option<Mismatch>,
    pub variables: BTreeMap<String, VarDiff>,
    /// The replay stopped early (participant error), with the message.
    pub error: Option<String>,
}

pub fn replay(opts: &ReplayOptions) -> Result<ReplayReport> {
    let reader = LogReader::open(&opts.log)?;
    let meta = reader.metadata();
    let scheme = match meta.get("scheme").map(String::as_str) {
        Some("Jacobi") => CouplingScheme::Jacobi,
        Some("GaussSeidel") | None => CouplingScheme::GaussSeidel,
        Some("Implicit") => CouplingScheme::Implicit,
        Some(other) => {
            return Err(Error::Other(format!(
                "{}: coupling scheme {other:?} cannot be replayed",
                opts.log.display()
            )))
        }
    };
    let scene = match (&opts.scene, meta.get("scene")) {
        (Some(s), _) => s.clone(),
        (None, Some(s)) => PathBuf::from(s),
        (None, None) => {
            return Err(Error::Other(format!(
                "{}: the log does not name its scene; pass --scene",
                opts.log.display()
            )))
        }
    };
    let model = Model::load(&scene).map_err(|e| {
        Error::Other(format!(
            "{e} (replaying {}: pass --scene if the scene moved)",
            opts.log.display()
        ))
    })?;
    let windows: Vec<LogWindow> = reader
        .windows()
        .into_iter()
        .filter(|w| w.complete)
        .collect();
    let first = windows.first().ok_or_else(|| {
        Error::Other(format!(
            "{}: the log holds no complete window",
            opts.log.display()
        ))
    })?;
    check_sizes(&opts.log, first, &model)?;
    let mut p = participant(opts, &model, &scene)?;
    let linear = model.scene.scene.coupling.interpolation == Interpolation::Linear;
    let mut report = ReplayReport {
        log: opts.log.clone(),
        participant: opts.role,
        label: p.label(),
        scheme: format!("{scheme:?}"),
        windows: 0,
        tol: opts.tol,
        ok: true,
        first_mismatch: None,
        variables: BTreeMap::new(),
        error: None,
    };
    let mut ex = Exchange::sized(model.network.n_edges(), model.network.n_nodes());
    let mut mine = ex.clone();
    // Window 0: the initial outputs.
    p.get_outputs(&mut mine)?;
    compare(&mut report, opts.role, 0, first, &mine, opts.tol);
    'windows: for k in 1..windows.len() {
        let (prev, cur) = (&windows[k - 1], &windows[k]);
        if scheme == CouplingScheme::Implicit {
            // Every iteration: the solid gets the logged guess, the fluid the logged apertures
            // of the same iteration; each is compared with its logged outputs.
            let mut dt = 0.0;
            for it in 0..cur.iterations.max(1) {
                let logged = iteration_window(&reader, cur, it);
                let step = logged.and_then(|lw| {
                    replay_iteration(
                        opts.role,
                        p.as_mut(),
                        prev,
                        &lw,
                        it,
                        linear,
                        &mut dt,
                        &mut ex,
                        &mut mine,
                    )
                    .map(|_| lw)
                });
                match step {
                    Ok(lw) => compare(&mut report, opts.role, cur.index, &lw, &mine, opts.tol),
                    Err(e) => {
                        report.error = Some(format!("window {} iteration {it}: {e}", cur.index));
                        report.ok = false;
                        break 'windows;
                    }
                }
            }
        } else {
            let step = replay_window(opts.role, scheme, p.as_mut(), prev, cur, &mut ex, &mut mine);
            if let Err(e) = step {
                report.error = Some(format!("window {}: {e}", cur.index));
                report.ok = false;
                break;
            }
            compare(&mut report, opts.role, cur.index, cur, &mine, opts.tol);
        }
        report.windows = cur.index;
    }
    p.finish()?;
    Ok(report)
}

/// One window: feed the logged inputs, advance, read the outputs into `mine`.
fn replay_window(
    role: Role,
    scheme: CouplingScheme,
    p: &mut dyn Participant,
    prev: &LogWindow,
    cur: &LogWindow,
    ex: &mut Exchange,
    mine: &mut Exchange,
) -> Result<()> {
    let mut w = Window {
        index: cur.index,
        iteration: 0,
        t0: cur.t0,
        t1: cur.t1,
        steps: 0,
        dt: 0.0,
        rerun: false,
        keep_breaks: false,
    };
    match role {
        Role::Solid => {
            let dt = solid_step(p, prev, ex)?;
            w.dt = dt;
            w.steps = steps_of(cur, dt);
            let t = Window::end(cur.t0, dt, w.steps);
            if t != cur.t1 {
                return Err(Error::Other(format!(
                    "the replayed solid's window ends at t = {t:e} s, the log's at {:e} s (its time step differs)",
                    cur.t1
                )));
            }
        }
        Role::Fluid => {
            let src = if scheme == CouplingScheme::Jacobi {
                prev
            } else {
                cur
            };
            fill_solid(ex, src)?;
        }
    }
    p.set_inputs(ex)?;
    p.advance(&w)?;
    p.get_outputs(mine)
}

/// Window `cur` with the arrays of iteration `it` in place of the last iteration's.
fn iteration_window(reader: &LogReader, cur: &LogWindow, it: u32) -> Result<LogWindow> {
    let mut w = cur.clone();
    for topic in Topic::ALL {
        match reader.field(topic, cur.index, it) {
            Some(v) => {
                w.fields.insert(topic, v);
            }
            None => {
                w.fields.remove(&topic);
            }
        }
    }
    Ok(w)
}

/// One implicit iteration. The solid's step is chosen at iteration 0 (from the previous
/// window's arrays, as in the run) and kept for the re-runs; with `linear` the inputs ramp
/// from the previous window's arrays (`coupling.interpolation`).
#[allow(clippy::too_many_arguments)]
fn replay_iteration(
    role: Role,
    p: &mut dyn Participant,
    prev: &LogWindow,
    cur: &LogWindow,
    it: u32,
    linear: bool,
    dt: &mut f64,
    ex: &mut Exchange,
    mine: &mut Exchange,
) -> Result<()> {
    let mut w = Window {
        index: cur.index,
        iteration: it,
        t0: cur.t0,
        t1: cur.t1,
        steps: 0,
        dt: 0.0,
        rerun: true,
        keep_breaks: true,
    };
    match role {
        Role::Solid => {
            if it == 0 {
                *dt = solid_step(p, prev, ex)?;
            }
            w.dt = *dt;
            w.steps = steps_of(cur, *dt);
            ex.pressure = field(cur, Topic::PressureIn)?;
        }
        Role::Fluid => fill_solid(ex, cur)?,
    }
    p.set_inputs(ex)?;
    if linear {
        let mut start = ex.clone();
        fill_solid(&mut start, prev)?;
        start.pressure = field(prev, Topic::Pressure)?;
        p.set_inputs_start(&start)?;
    }
    p.advance(&w)?;
    p.get_outputs(mine)
}

/// The replayed solid's step for the window after `prev`, chosen from `prev`'s arrays as in
/// the run (the solid-only run logs no pressure: the solid ran unloaded by fluid).
fn solid_step(p: &mut dyn Participant, prev: &LogWindow, ex: &mut Exchange) -> Result<f64> {
    fill_solid(ex, prev)?;
    ex.pressure = field(prev, Topic::Pressure).unwrap_or_else(|_| vec![0.0; ex.pressure.len()]);
    Ok(p.step(ex)?.unwrap_or(0.0))
}

/// Steps of `dt` in a logged window.
fn steps_of(w: &LogWindow, dt: f64) -> u64 {
    ((w.t1 - w.t0) / dt).round().max(1.0) as u64
}

fn fill_solid(ex: &mut Exchange, w: &LogWindow) -> Result<()> {
    ex.aperture_start = field(w, Topic::ApertureStart)?;
    ex.aperture_end = field(w, Topic::ApertureEnd)?;
    ex.edge_length = field(w, Topic::EdgeLength)?;
    ex.broken = field(w, Topic::Broken)?.iter().map(|&b| b != 0.0).collect();
    Ok(())
}

/// The dense array of `topic` in a logged window (a log without a fluid has no pressure: 0).
fn field(w: &LogWindow, topic: Topic) -> Result<Vec<f64>> {
    match w.fields.get(&topic) {
        Some(v) => Ok(v.clone()),
        None => Err(Error::Other(format!(
            "window {}: the log has no {} array",
            w.index,
            topic.name()
        ))),
    }
}

fn participant(opts: &ReplayOptions, model: &Model, scene: &Path) -> Result<Box<dyn Participant>> {
    // External processes read the network from a file.
    let dir = std::env::temp_dir().join(format!("fdem-replay-{}", std::process::id()));
    let net = dir.join("network.json");
    if matches!(opts.backend, crate::backend::Backend::Exec(_)) {
        std::fs::create_dir_all(&dir).map_err(|e| Error::io(&dir, e))?;
        let text = serde_json::to_string(&model.network.to_json())
            .map_err(|e| Error::Other(e.to_string()))?;
        std::fs::write(&net, text).map_err(|e| Error::io(&net, e))?;
    }
    let files = crate::backend::Files {
        scene,
        network: &net,
    };
    crate::backend::participant(opts.role, &opts.backend, model, &files, opts.threads)
}

fn check_sizes(log: &Path, w: &LogWindow, model: &Model) -> Result<()> {
    let (ne, nn) = (model.network.n_edges(), model.network.n_nodes());
    let ae = field(w, Topic::ApertureStart)?.len();
    let pn = field(w, Topic::Pressure).map_or(nn, |v| v.len());
    if ae != ne || pn != nn {
        return Err(Error::Other(format!(
            "{}: the log's arrays have {ae} edges and {pn} nodes, the scene's network {ne} and {nn}: not the same scene or mesh",
            log.display()
        )));
    }
    Ok(())
}

/// Compares the participant's outputs with the logged ones of window `w`.
fn compare(r: &mut ReplayReport, role: Role, index: u64, w: &LogWindow, mine: &Exchange, tol: f64) {
    let broken: Vec<f64> = mine.broken.iter().map(|&b| b as u8 as f64).collect();
    let vars: Vec<(Topic, &[f64])> = match role {
        Role::Solid => vec![
            (Topic::ApertureStart, &mine.aperture_start),
            (Topic::ApertureEnd, &mine.aperture_end),
            (Topic::EdgeLength, &mine.edge_length),
            (Topic::Broken, &broken),
        ],
        Role::Fluid => vec![(Topic::Pressure, &mine.pressure)],
    };
    for (topic, got) in vars {
        let name = topic.name().to_string();
        let d = r.variables.entry(name.clone()).or_default();
        let logged = match field(w, topic) {
            Ok(v) => v,
            Err(e) => {
                r.ok = false;
                r.error.get_or_insert(e.to_string());
                continue;
            }
        };
        for (i, (&a, &b)) in logged.iter().zip(got).enumerate() {
            if a.to_bits() == b.to_bits() {
                continue;
            }
            d.differing += 1;
            let abs = (a - b).abs();
            let rel = abs / a.abs().max(f64::MIN_POSITIVE);
            d.max_abs = d.max_abs.max(abs);
            d.max_rel = d.max_rel.max(rel);
            let within = tol > 0.0 && rel <= tol;
            if !within {
                r.ok = false;
                if r.first_mismatch.is_none() {
                    r.first_mismatch = Some(Mismatch {
                        window: index,
                        variable: name.clone(),
                        index: i,
                        logged: a,
                        replayed: b,
                    });
                }
            }
        }
        if logged.len() != got.len() {
            r.ok = false;
        }
    }
}
