//! `fdem run`: the product's main job. Builds the participants of a scene, couples them over
//! sync windows, writes VTU/PVD fields and PNG snapshots at the output times, the coupling log
//! (MCAP, DESIGN §9) and `summary.json`.

use crate::backend::{participant, Backend, Files};
use crate::checkpoint::{self, Checkpoint};
use crate::kgd::closed_form::rayleigh_speed;
use crate::log::{
    Diagnostics as LogDiagnostics, Event, EventKind, LogWriter, Residual, Timing, Topic,
    WriterOptions,
};
use crate::participant::{Exchange, Role, Window};
use crate::paths::{fastest_growth, FractureReport, PathTracker, TipPath, TipSpeed};
use crate::scheme::Coupler;
use crate::stress_map::stress_png;
use crate::tips::{fracture_tips, snapshot_png};
use fdem_scene::scene::{CouplingScheme, Interpolation};
use fdem_scene::{Error, Model, Result};
use std::path::PathBuf;
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::Arc;
use std::time::Instant;

/// What `fdem run` was asked to do.
#[derive(Debug, Clone, Default)]
pub struct RunOptions {
    pub scene: PathBuf,
    /// Output folder (default: `[output] dir`, else `out/<scene name>`).
    pub out: Option<PathBuf>,
    /// Stop after this many solid steps (a quick look; CI).
    pub max_steps: Option<u64>,
    /// Solver threads (0 = all cores).
    pub threads: usize,
    /// No progress bar.
    pub quiet: bool,
    /// No coupling log.
    pub no_log: bool,
    /// Leave the non-deterministic `/timing` topic out of the log (byte-identical logs).
    pub no_timing: bool,
    /// Field output every N solid steps (overrides `[output] interval`).
    pub output_every: Option<u64>,
    /// The implementations of the two sides (in-process, external process, FMU).
    pub solid: Backend,
    pub fluid: Backend,
    /// Overrides `[coupling] sync_steps`.
    pub sync_steps: Option<u64>,
    /// Write a restart file (`checkpoint.json`) every N sync windows (`None`: never).
    pub checkpoint_every: Option<u64>,
    /// Continue the run of this output folder from its checkpoint (the scene and settings come
    /// from the checkpoint; `threads` and `quiet` from these options).
    pub resume: Option<PathBuf>,
    /// Set (by another thread: `fdem run`'s Ctrl-C / SIGTERM handler) to end the run after its
    /// current window as if that were the end: the last field output, a checkpoint (with
    /// `checkpoint_every`, so `resume` continues it), the fracture paths and `summary.json`,
    /// with `stopped_by_interrupt`.
    pub interrupt: Option<Arc<AtomicBool>>,
}

/// What a run produced (also written to `summary.json`).
#[derive(Debug, Clone, serde::Serialize)]
pub struct RunSummary {
    pub scene: PathBuf,
    pub out: PathBuf,
    pub settings: serde_json::Value,
    pub mesh: serde_json::Value,
    pub windows: u64,
    pub steps: u64,
    pub time: f64,
    pub stopped_by_max_steps: bool,
    /// Ended early by [`RunOptions::interrupt`] (Ctrl-C or SIGTERM): `time` is where.
    pub stopped_by_interrupt: bool,
    pub wall_s: f64,
    pub wall_split: crate::scheme::WallTimes,
    pub log: Option<serde_json::Value>,
    pub broken_joints: Option<u64>,
    pub injection_pressure: Option<f64>,
    pub injected_volume: Option<f64>,
    pub wetted_length: Option<f64>,
    pub kinetic_energy: Option<f64>,
    pub fracture_tips: Vec<[f64; 2]>,
    /// Paths grown from the preset fractures' tips, when propagation started, when the sample
    /// was cut (`coupler/src/paths.rs`).
    pub fractures: FractureReport,
    /// The fastest growth of a fracture path, averaged over 1 % of the run's simulated time,
    /// and its fraction of the rock's Rayleigh speed (`None` without a solid or growth).
    pub tip_speed: Option<TipSpeed>,
    /// Implicit coupling: iterations over the run and per window (`None` for explicit schemes).
    pub coupling_iterations: Option<u64>,
    pub iterations_per_window: Option<f64>,
    /// Implicit coupling with IQN-ILS: restarts of its quasi-Newton model over the run
    /// (`coupler/src/accelerate.rs`).
    pub iqn_restarts: Option<u64>,
    /// Largest median over 100 recorded windows of the exchanged pressure's relative change per
    /// window, |p_w − p_{w−1}|₂ / |p_w|₂ (an explicit scheme's interface residual plus the
    /// physical change per window; docs/coupling.md). `None` without a fluid or before 100
    /// windows with pressure.
    pub exchange_change: Option<f64>,
    /// Explicit coupling: the window checks' record (`None` for implicit runs and runs without
    /// a fluid; `coupler/src/window_check.rs`).
    pub window_check: Option<crate::window_check::WindowCheck>,
    /// Adaptive windows (`coupling.window_change` > 0): the target, windows, mean, shortest and
    /// longest solid steps per window (`coupler/src/window_control.rs`).
    pub window_control: Option<serde_json::Value>,
    pub outputs: Vec<serde_json::Value>,
}

/// Runs a scene, or resumes a run from its checkpoint.
pub fn run(opts: &RunOptions) -> Result<RunSummary> {
    let Some(dir) = &opts.resume else {
        return run_from(opts, None);
    };
    let cp = checkpoint::read(dir)?;
    let s = &cp.settings;
    let resumed = RunOptions {
        scene: s.scene.clone(),
        out: Some(dir.clone()),
        max_steps: s.max_steps,
        threads: opts.threads,
        quiet: opts.quiet,
        no_log: s.no_log,
        no_timing: s.no_timing,
        output_every: s.output_every,
        solid: Backend::InProcess,
        fluid: Backend::InProcess,
        sync_steps: s.sync_steps,
        checkpoint_every: Some(s.checkpoint_every),
        resume: None,
        interrupt: opts.interrupt.clone(),
    };
    run_from(&resumed, Some(cp))
}

/// Refuses `--checkpoint-every` for runs whose state a restart file cannot hold, before the
/// run starts.
fn check_checkpointable(opts: &RunOptions) -> Result<()> {
    if opts.checkpoint_every == Some(0) {
        return Err(Error::Other(
            "--checkpoint-every must be at least 1 (windows between checkpoints)".into(),
        ));
    }
    if opts.solid != Backend::InProcess || opts.fluid != Backend::InProcess {
        return Err(Error::Other(
            "--checkpoint-every saves the states of the in-process participants only: not of an external process (--fluid-exec) or an FMU (--solid-fmu, --fluid-fmu); run in-process, or without checkpoints".into(),
        ));
    }
    Ok(())
}

/// Runs a scene from its start (`resume` = None) or from a checkpoint of it.
fn run_from(opts: &RunOptions, resume: Option<Checkpoint>) -> Result<RunSummary> {
    let wall0 = Instant::now();
    let wall_before = resume.as_ref().map_or(0.0, |cp| cp.wall_s);
    let scene_path = match &resume {
        Some(cp) => cp.settings.scene_path.clone(),
        None => opts.scene.clone(),
    };
    let model = Model::load(&scene_path)?;
    if let (Some(cp), Some(dir)) = (&resume, &opts.out) {
        checkpoint::check_scene(cp, dir, model.scene.text.as_bytes())?;
    }
    if opts.checkpoint_every.is_some() {
        check_checkpointable(opts)?;
    }
    let scene = &model.scene.scene;
    let out = opts.out.clone().unwrap_or_else(|| {
        if scene.output.dir.is_empty() {
            PathBuf::from("out").join(model.scene.name())
        } else {
            PathBuf::from(&scene.output.dir)
        }
    });
    std::fs::create_dir_all(&out).map_err(|e| Error::io(&out, e))?;
    // Compact: on a large mesh the topology is tens of MB, and MCAP attachments are stored
    // uncompressed.
    let network_json =
        serde_json::to_string(&model.network.to_json()).map_err(|e| Error::Other(e.to_string()))?;
    let network_path = out.join("network.json");
    std::fs::write(&network_path, &network_json).map_err(|e| Error::io(&network_path, e))?;

    let files = Files {
        scene: &opts.scene,
        network: &network_path,
    };
    let sync_steps = opts.sync_steps.unwrap_or(scene.coupling.sync_steps);
    // Before any participant (process, FMU) is started: `--sync-steps` may rule out the bound.
    if let (Some(so), Some(_)) = (&scene.solid, &scene.fluid) {
        if let Some(why) = so.fluid_bound.refusal(&scene.coupling, sync_steps) {
            return Err(model.scene.error("solid.fluid_bound", why));
        }
    }
    let solid = participant(Role::Solid, &opts.solid, &model, &files, opts.threads)?;
    let fluid = match (&scene.fluid, &opts.fluid) {
        (None, Backend::InProcess) => None,
        (None, _) => {
            return Err(model.scene.error(
                "fluid",
                "--fluid-exec / --fluid-fmu need a [fluid] section (the network and its boundary conditions come from it)",
            ))
        }
        (Some(_), b) => Some(participant(Role::Fluid, b, &model, &files, opts.threads)?),
    };
    let coupling = &scene.coupling;
    let kw = scene.fluid.as_ref().map(|f| f.bulk_modulus).unwrap_or(0.0);
    let sizes = (model.network.n_edges(), model.network.n_nodes());
    let mut c = Coupler::new(solid, fluid, coupling.scheme, sync_steps, sizes, kw)?;
    c.configure(coupling);
    c.implicit.record = !opts.no_log;
    let checked = c.check.every > 0 && coupling.scheme != CouplingScheme::Implicit;
    if let Some(label) = c.lacking(|p| p.can_rerun()).map(|p| p.label()) {
        if checked {
            // The run is what it was before the check existed; the summary says it was
            // unchecked.
            if !opts.quiet {
                eprintln!(
                    "warning: no explicit window checks: {label} cannot re-run a window (no fmi3GetFMUState)"
                );
            }
            c.check.every = 0;
        }
    }
    if c.control.active() && coupling.scheme != CouplingScheme::Implicit {
        if let Some(label) = c.lacking(|p| p.can_rerun()).map(|p| p.label()) {
            if !opts.quiet {
                eprintln!(
                    "warning: adaptive windows are not run again when they changed too much: {label} cannot re-run a window (no fmi3GetFMUState); they only shorten the next"
                );
            }
            c.control.reject = false;
        }
    }
    if coupling.interpolation == Interpolation::Linear {
        if let Some(p) = c.lacking(|p| p.interpolates_inputs()) {
            return Err(model.scene.error(
                "coupling.interpolation",
                format!(
                    "\"linear\" needs participants that ramp their inputs across a window; {} cannot (use the in-process participants or \"constant\")",
                    p.label()
                ),
            ));
        }
    }
    if let Some(cp) = &resume {
        let e =
            |err: Error| Error::Other(format!("{}: {err}", out.join(checkpoint::FILE).display()));
        c.load_state(cp.coupler.clone()).map_err(e)?;
        c.solid.load_state(cp.solid.clone()).map_err(e)?;
        match (c.fluid.as_mut(), &cp.fluid) {
            (Some(f), Some(state)) => f.load_state(state.clone()).map_err(e)?,
            (None, None) => {}
            _ => {
                return Err(e(Error::Other(
                    "the checkpoint and the scene disagree on whether there is a fluid".into(),
                )))
            }
        }
    }

    let log_path = out.join(if scene.output.log.is_empty() {
        "coupling.mcap"
    } else {
        scene.output.log.as_str()
    });
    let settings = serde_json::json!({
        "scheme": coupling.scheme,
        "sync_steps": sync_steps,
        "threads": opts.threads,
        "max_steps": opts.max_steps,
        "solid": c.solid.label(),
        "fluid": c.fluid.as_ref().map(|f| f.label()),
        "fluid_scheme": scene.fluid.as_ref().map(|f| f.scheme),
        "end_time": scene.time.end,
        "end_steps": scene.time.steps,
    });
    let mut log = if opts.no_log {
        None
    } else if let Some(cp) = &resume {
        Some(LogWriter::resume(&log_path, cp.window + 1)?)
    } else {
        let metadata = vec![
            ("scene".to_string(), opts.scene.display().to_string()),
            ("scheme".to_string(), format!("{:?}", coupling.scheme)),
            ("sync_steps".to_string(), sync_steps.to_string()),
            ("n_nodes".to_string(), sizes.1.to_string()),
            ("n_edges".to_string(), sizes.0.to_string()),
            // Without the thread count and the participants' labels: results (and so logs)
            // depend on neither (an FMU or a process gives the in-process run's log).
            ("settings".to_string(), {
                let mut s = settings.clone();
                if let Some(o) = s.as_object_mut() {
                    for k in ["threads", "solid", "fluid"] {
                        o.remove(k);
                    }
                }
                s.to_string()
            }),
        ];
        let mut w = LogWriter::create(
            &log_path,
            WriterOptions {
                timing: !opts.no_timing,
                metadata,
                ..Default::default()
            },
            model.scene.text.as_bytes(),
            network_json.as_bytes(),
        )?;
        log_window(&mut w, &c, &Window::initial())?;
        w.end_window()?;
        Some(w)
    };

    // Run length.
    let end_time = (scene.time.end > 0.0).then_some(scene.time.end);
    let mut step_budget = match (end_time, scene.time.steps) {
        (Some(_), _) => u64::MAX,
        (None, n) if n > 0 => n,
        _ => {
            return Err(model.scene.error(
                "time",
                "give [time] end (s) or steps: the run has no length",
            ))
        }
    };
    let mut stopped = false;
    if let Some(m) = opts.max_steps {
        if m < step_budget {
            step_budget = m;
            stopped = true;
        }
    }

    let context = crate::tips::context_lines(&model);
    let mut paths = PathTracker::new(&model);
    if let Some(state) = resume.as_ref().and_then(|cp| cp.fractures.clone()) {
        paths.load_state(state);
    }
    paths.update(&model, &c.ex, c.steps, c.time);
    let write_output = |c: &mut Coupler,
                        paths: &PathTracker,
                        k: usize|
     -> Result<serde_json::Value> {
        let t = Instant::now();
        let files = c.solid.write_fields(&out)?;
        let png = out.join(format!("network_{k:05}.png"));
        if let Err(e) = snapshot_png(&model, &context, &c.ex, c.time, &png) {
            eprintln!("fdem: warning: {e}");
        }
        let mut entry = serde_json::json!({"t": c.time, "window": c.window, "steps": c.steps, "files": files, "png": png,
            "tip_lengths": paths.report.tips.iter().map(|p| p.length).collect::<Vec<_>>(),
            "tip_deviations": paths.report.tips.iter().map(|p| p.end_deviation).collect::<Vec<_>>()});
        if scene.output.stress_png {
            if let Some(stress) = c.solid.element_stress() {
                let png = out.join(format!("stress_{k:05}.png"));
                match stress_png(&model, &context, &stress, &c.ex, c.time, &png) {
                    Ok(()) => entry["stress_png"] = serde_json::json!(png),
                    Err(e) => eprintln!("fdem: warning: {e}"),
                }
            }
        }
        c.wall.output_s += t.elapsed().as_secs_f64();
        Ok(entry)
    };
    let interval = scene.output.interval;
    let (mut outputs, mut next_output) = match &resume {
        Some(cp) => (cp.outputs.clone(), cp.next_output),
        None => (vec![write_output(&mut c, &paths, 0)?], interval),
    };
    let checkpoint_settings = opts.checkpoint_every.map(|every| checkpoint::Settings {
        scene: opts.scene.clone(),
        scene_path: std::fs::canonicalize(&scene_path).unwrap_or_else(|_| scene_path.clone()),
        max_steps: opts.max_steps,
        sync_steps: opts.sync_steps,
        output_every: opts.output_every,
        no_log: opts.no_log,
        no_timing: opts.no_timing,
        checkpoint_every: every,
    });
    let scene_sha256 = checkpoint::sha256(model.scene.text.as_bytes());

    let bar = progress(opts.quiet, end_time.is_some(), step_budget);
    let mut stopped_by_interrupt = false;
    // Position: ‰ of the end time, or steps; a resumed run starts where its checkpoint was.
    let position = |c: &Coupler| match end_time {
        Some(e) => (1000.0 * c.time / e).min(1000.0) as u64,
        None => c.steps,
    };
    bar.set_position(position(&c));
    // The ETA from the rate of this session only (not the jump to the resumed position).
    bar.reset_eta();
    let t_loop = Instant::now();
    let steps0 = c.steps;
    loop {
        let remaining = step_budget - c.steps;
        if remaining == 0 || end_time.is_some_and(|e| c.time >= e) {
            break;
        }
        let mut w = match end_time {
            Some(e) => c.next_window_until(e, remaining)?,
            None => c.next_window(remaining)?,
        };
        if let Err(err) = c.advance(&mut w) {
            // The log stays a valid record of the run up to the failure, which it names.
            if let Some(mut l) = log.take() {
                // An implicit window that did not converge: its iterations show how.
                let _ = log_iterations(&mut l, &c, &w, false);
                let _ = l.event(&event(&w, EventKind::Diverged, err.to_string()));
                let _ = l.end_window();
                let _ = l.finish();
            }
            bar.abandon();
            let _ = c.finish();
            return Err(err);
        }
        let interrupted = opts
            .interrupt
            .as_ref()
            .is_some_and(|f| f.load(Ordering::SeqCst));
        let last = interrupted || c.steps >= step_budget || end_time.is_some_and(|e| c.time >= e);
        paths.update(&model, &c.ex, c.steps, c.time);
        if let Some(l) = log.as_mut() {
            let t = Instant::now();
            log_window(l, &c, &w)?;
            // An interrupted run is not ended: `--resume` continues its log after this window.
            if last && !interrupted {
                l.event(&event(&w, EventKind::End, String::new()))?;
            }
            if !opts.no_timing {
                l.timing(&Timing {
                    window: w.index,
                    solid_s: c.wall.solid_s,
                    fluid_s: c.wall.fluid_s,
                    exchange_s: c.wall.exchange_s,
                    logging_s: c.wall.logging_s,
                })?;
            }
            l.end_window()?;
            c.wall.logging_s += t.elapsed().as_secs_f64();
        }
        // Every N solid steps (at the first window end at or past each multiple), or every
        // `interval` seconds of simulated time.
        let due = match opts.output_every {
            Some(n) => c.steps / n.max(1) > (c.steps - w.steps) / n.max(1),
            None => interval > 0.0 && c.time >= next_output,
        };
        if due {
            while interval > 0.0 && next_output <= c.time {
                next_output += interval;
            }
            outputs.push(write_output(&mut c, &paths, outputs.len())?);
        }
        if let Some(settings) = checkpoint_settings
            .as_ref()
            .filter(|s| interrupted || c.window % s.checkpoint_every == 0)
        {
            // The log must hold every window the checkpoint counts on, also after a crash.
            if let Some(l) = &log {
                l.sync()?;
            }
            checkpoint::write(
                &out,
                &Checkpoint {
                    fdem_version: env!("CARGO_PKG_VERSION").to_string(),
                    scene_sha256: scene_sha256.clone(),
                    settings: settings.clone(),
                    window: c.window,
                    coupler: c.save_state(),
                    solid: c.solid.save_state()?,
                    fluid: c.fluid.as_ref().map(|f| f.save_state()).transpose()?,
                    outputs: outputs.clone(),
                    next_output,
                    fractures: Some(paths.save_state()),
                    wall_s: wall_before + wall0.elapsed().as_secs_f64(),
                },
            )?;
        }
        let d = c.diagnostics();
        bar.set_position(position(&c));
        bar.set_message(format!(
            "t = {:.4e} s, {:.0} steps/s, broken {}, p_inj = {:.3e} Pa",
            c.time,
            (c.steps - steps0) as f64 / t_loop.elapsed().as_secs_f64().max(1e-9),
            d.broken.unwrap_or(0),
            d.injection_pressure.unwrap_or(0.0),
        ));
        if interrupted {
            stopped_by_interrupt = true;
            break;
        }
    }
    bar.finish_and_clear();
    paths.finish(&c.ex);
    if outputs.last().and_then(|o| o["window"].as_u64()) != Some(c.window) {
        outputs.push(write_output(&mut c, &paths, outputs.len())?);
    }
    if !paths.report.tips.is_empty() {
        let png = out.join("paths.png");
        if let Err(e) = crate::paths::deviation_png(&model, &paths.report, &png) {
            eprintln!("fdem: warning: {e}");
        }
    }
    let log_info = match log {
        Some(l) => {
            let bytes = l.bytes_written();
            l.finish()?;
            Some(serde_json::json!({
                "file": log_path,
                "bytes": bytes,
                "bytes_per_window": bytes as f64 / (c.window + 1) as f64,
            }))
        }
        None => None,
    };
    c.finish()?;
    let tip_speed = scene.solid.as_ref().and_then(|so| {
        let averaging = 0.01 * end_time.unwrap_or(c.time);
        let rayleigh = rayleigh_speed(so.young, so.poisson, so.density);
        fastest_growth(&paths.report.tips, averaging, rayleigh)
    });
    if let Some(w) = tip_speed
        .as_ref()
        .and_then(|v| tip_speed_warning(v, &paths.report.tips))
    {
        eprintln!("fdem: warning: {w}");
    }
    let d = c.diagnostics();
    let implicit = c.scheme == CouplingScheme::Implicit && c.fluid.is_some();
    let summary = RunSummary {
        scene: opts.scene.clone(),
        out: out.clone(),
        settings,
        mesh: serde_json::json!({
            "triangles": model.mesh.triangles.len(),
            "vertices": model.mesh.points.len(),
            "fdem_nodes": model.disc.n_nodes(),
            "joints": model.disc.joints.len(),
            "network_nodes": sizes.1,
            "network_edges": sizes.0,
        }),
        windows: c.window,
        steps: c.steps,
        time: c.time,
        stopped_by_max_steps: stopped && c.steps >= step_budget,
        stopped_by_interrupt,
        wall_s: wall_before + wall0.elapsed().as_secs_f64(),
        wall_split: c.wall,
        log: log_info,
        broken_joints: d.broken,
        injection_pressure: d.injection_pressure,
        injected_volume: d.injected_volume,
        wetted_length: d.wetted_length,
        kinetic_energy: d.kinetic_energy,
        fracture_tips: fracture_tips(&model.network, &c.ex.broken),
        fractures: paths.report,
        tip_speed,
        coupling_iterations: implicit.then_some(c.implicit.total),
        iterations_per_window: implicit.then(|| c.implicit.total as f64 / c.window.max(1) as f64),
        iqn_restarts: (implicit
            && c.implicit.acc.kind() == fdem_scene::scene::Acceleration::IqnIls)
            .then_some(c.implicit.acc.resets),
        exchange_change: c.exchange_change_max(),
        window_check: (!implicit && c.fluid.is_some() && c.check.every > 0)
            .then(|| c.check.clone()),
        window_control: c.control.report(),
        outputs,
    };
    let path = out.join("summary.json");
    let text = serde_json::to_string_pretty(&summary).map_err(|e| Error::Other(e.to_string()))?;
    std::fs::write(&path, text + "\n").map_err(|e| Error::io(&path, e))?;
    Ok(summary)
}

/// Fraction of the Rayleigh speed above which a run is warned that inertia shapes its
/// fractures: the §6.2 scene's tips branch into fans of dry cracks from ≈ 0.2 c_R
/// (docs/paper-cases.md), where a quasi-static hydraulic fracture runs at a fraction of 1 %.
pub const TIP_SPEED_WARNING: f64 = 0.2;

/// What a run's fastest path growth means, if it is fast enough to matter.
pub fn tip_speed_warning(v: &TipSpeed, tips: &[TipPath]) -> Option<String> {
    let [x, y] = tips.get(v.tip).map_or([f64::NAN; 2], |t| t.tip);
    let head = format!(
        "the path from the tip at ({x}, {y}) m grew at {:.0} m/s ({:.2} of the Rayleigh speed {:.0} m/s) over the {:.2e} s to t = {:.4e} s",
        v.speed, v.fraction, v.rayleigh_speed, v.averaging, v.time
    );
    if v.fraction > 1.0 {
        Some(format!("{head}: faster than any crack, so the path jumped through a zone that broke at once (fragmentation; see the maps); the paths from then on are not fracture paths"))
    } else if v.fraction > TIP_SPEED_WARNING {
        Some(format!("{head}: inertia shapes the fractures at this speed (tip branching, dry side cracks). If the scene scales time (a lower viscosity with a higher rate), scale less; else inject more slowly"))
    } else {
        None
    }
}

/// Records a window's exchanged arrays and diagnostics.
fn log_window(l: &mut LogWriter, c: &Coupler, w: &Window) -> Result<()> {
    let (i, t1) = (w.index, w.t1);
    let fluid = c.fluid.is_some();
    // Implicit windows: every iteration's outputs and residual, then the accepted one (the
    // last iteration, whose outputs are the exchange's).
    if !log_iterations(l, c, w, true)? {
        l.event(&event(w, EventKind::Accept, c.check.note(w.index)))?;
        log_arrays(l, w, &c.ex, fluid)?;
        if c.scheme == CouplingScheme::Implicit && fluid {
            // Window 0 of an implicit log: the first guess of window 1.
            l.field(Topic::PressureIn, i, 0, w.t0, t1, &c.ex.pressure)?;
        }
    }
    let d = c.diagnostics();
    l.diagnostics(&LogDiagnostics {
        window: i,
        t1,
        broken: d.broken,
        injection_pressure: d.injection_pressure,
        injected_volume: d.injected_volume,
        wetted_length: d.wetted_length,
        kinetic_energy: d.kinetic_energy,
    })
}

/// Logs the iterations of an implicit window (the last one as accepted if `accepted`).
/// Returns false when the window has none (explicit schemes, window 0).
fn log_iterations(l: &mut LogWriter, c: &Coupler, w: &Window, accepted: bool) -> Result<bool> {
    let its = &c.implicit.iterations;
    let fluid = c.fluid.is_some();
    if !(c.scheme == CouplingScheme::Implicit && fluid && w.index > 0 && !its.is_empty()) {
        return Ok(false);
    }
    for it in its {
        let wi = Window {
            iteration: it.index,
            ..*w
        };
        let last = it.index + 1 == its.len() as u32;
        log_arrays(l, &wi, &it.outputs, fluid)?;
        l.field(
            Topic::PressureIn,
            w.index,
            it.index,
            w.t0,
            w.t1,
            &it.pressure_in,
        )?;
        l.residual(&Residual {
            window: w.index,
            iteration: it.index,
            pressure_rel: it.residual,
            aperture_rel: f64::NAN,
        })?;
        let kind = if last && accepted {
            EventKind::Accept
        } else {
            EventKind::Iteration
        };
        l.event(&event(&wi, kind, String::new()))?;
    }
    Ok(true)
}

fn log_arrays(l: &mut LogWriter, w: &Window, ex: &Exchange, fluid: bool) -> Result<()> {
    let (i, it, t0, t1) = (w.index, w.iteration, w.t0, w.t1);
    l.field(Topic::ApertureStart, i, it, t0, t1, &ex.aperture_start)?;
    l.field(Topic::ApertureEnd, i, it, t0, t1, &ex.aperture_end)?;
    l.field(Topic::EdgeLength, i, it, t0, t1, &ex.edge_length)?;
    l.broken(i, it, t0, t1, &ex.broken)?;
    if fluid {
        l.field(Topic::Pressure, i, it, t0, t1, &ex.pressure)?;
    }
    Ok(())
}

fn event(w: &Window, kind: EventKind, detail: String) -> Event {
    Event {
        window: w.index,
        iteration: w.iteration,
        t0: w.t0,
        t1: w.t1,
        kind,
        detail,
    }
}

fn progress(quiet: bool, by_time: bool, steps: u64) -> indicatif::ProgressBar {
    if quiet {
        return indicatif::ProgressBar::hidden();
    }
    let (len, unit) = if by_time {
        (1000, "‰ of end time")
    } else {
        (steps, "steps")
    };
    let bar = indicatif::ProgressBar::new(len);
    bar.set_style(
        indicatif::ProgressStyle::with_template(&format!(
            "{{bar:30}} {{pos}}/{{len}} {unit} [{{elapsed_precise}} < {{eta_precise}}] {{msg}}"
        ))
        .unwrap_or_else(|_| indicatif::ProgressStyle::default_bar()),
    );
    bar
}

impl Window {
    /// Window 0: the initial state.
    pub fn initial() -> Window {
        Window {
            index: 0,
            iteration: 0,
            t0: 0.0,
            t1: 0.0,
            steps: 0,
            dt: 0.0,
            rerun: false,
            keep_breaks: false,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_fast_tip_is_warned_about_and_a_faster_than_sound_one_called_a_jump() {
        let at = |fraction: f64| TipSpeed {
            tip: 0,
            speed: fraction * 2000.0,
            time: 0.02,
            averaging: 3e-4,
            rayleigh_speed: 2000.0,
            fraction,
        };
        assert_eq!(tip_speed_warning(&at(0.1), &[]), None);
        let fast = tip_speed_warning(&at(0.3), &[]).unwrap();
        assert!(fast.contains("0.30 of the Rayleigh speed") && fast.contains("scale less"));
        let jump = tip_speed_warning(&at(1.5), &[]).unwrap();
        assert!(jump.contains("jumped"), "{jump}");
    }
}
