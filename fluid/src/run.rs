//! A fluid-only run of a scene (rigid fractures): what the `fdem-fluid` executable does.
//!
//! The run goes from t = 0 to `time.end` in `windows` equal sync windows (the explicit scheme
//! sub-cycles inside each; the implicit one takes `fluid.dt` steps, or one per window), cut
//! additionally at the output times (every `output.interval`, or only the first and last time
//! when it is 0).

use crate::output::{write_csv, write_json, write_network_vtu, Snapshot};
use crate::rigid::rigid_apertures;
use crate::solver::FluidSolver;
use fdem_scene::vtu::Pvd;
use fdem_scene::{Error, Model, Result};
use std::path::PathBuf;

#[derive(Debug, Clone)]
pub struct RunOptions {
    /// Sync windows over the run (≥ 1).
    pub windows: u64,
    /// Output folder (created).
    pub out_dir: PathBuf,
    /// Draw a progress bar on stderr.
    pub progress: bool,
}

/// What a run did.
#[derive(Debug, Clone)]
pub struct RunSummary {
    pub snapshots: Vec<Snapshot>,
    pub steps: u64,
    pub wall_s: f64,
    pub files: Vec<PathBuf>,
}

pub fn run_rigid(model: &Model, solver: &mut FluidSolver, opts: &RunOptions) -> Result<RunSummary> {
    let scene = &model.scene.scene;
    let end = scene.time.end;
    if !(end > 0.0) {
        return Err(model
            .scene
            .error("time.end", "a fluid-only run needs time.end > 0 s"));
    }
    if opts.windows == 0 {
        return Err(Error::Other(
            "windows: need at least one sync window".into(),
        ));
    }
    let start = std::time::Instant::now();
    let ap = rigid_apertures(model);
    solver.set_apertures(&ap.start, &ap.end, &ap.length, &ap.broken)?;
    let mean_ap: Vec<f64> = ap
        .start
        .iter()
        .zip(&ap.end)
        .map(|(a, b)| 0.5 * (a + b))
        .collect();
    // Window ends: the uniform grid plus the output times.
    let interval = scene.output.interval;
    let mut outputs: Vec<f64> = vec![0.0];
    if interval > 0.0 {
        let n = (end / interval).floor() as u64;
        outputs.extend(
            (1..=n)
                .map(|k| k as f64 * interval)
                .filter(|&t| t < end * (1.0 - 1e-12)),
        );
    }
    outputs.push(end);
    let mut ends: Vec<f64> = (1..=opts.windows)
        .map(|k| end * k as f64 / opts.windows as f64)
        .collect();
    ends.extend(outputs.iter().copied().filter(|&t| t > 0.0));
    ends.sort_by(f64::total_cmp);
    ends.dedup_by(|a, b| (*a - *b).abs() <= 1e-12 * end);
    std::fs::create_dir_all(&opts.out_dir).map_err(|e| Error::io(&opts.out_dir, e))?;
    let bar = if opts.progress {
        indicatif::ProgressBar::new(ends.len() as u64)
    } else {
        indicatif::ProgressBar::hidden()
    };
    bar.set_style(
        indicatif::ProgressStyle::with_template(
            "{elapsed_precise} [{bar:40}] {pos}/{len} windows {msg}",
        )
        .unwrap_or_else(|_| indicatif::ProgressStyle::default_bar()),
    );
    let mut pvd = Pvd::default();
    let mut snaps = vec![];
    let snap = |s: &FluidSolver, t: f64| Snapshot {
        t,
        pressure: s.pressure().to_vec(),
        saturation: s.saturation().to_vec(),
    };
    let first = snap(solver, 0.0);
    write_network_vtu(
        &opts.out_dir,
        0,
        &model.network,
        &first,
        &mean_ap,
        solver.edge_wet(),
        &mut pvd,
    )?;
    snaps.push(first);
    let (mut t, mut steps) = (0.0, 0u64);
    let mut next_out = 1;
    for &t1 in &ends {
        let st = solver.advance(t, t1)?;
        steps += st.steps;
        t = t1;
        bar.inc(1);
        bar.set_message(format!("t = {t:.3e} s, {} steps", steps));
        if next_out < outputs.len() && (t1 - outputs[next_out]).abs() <= 1e-12 * end {
            let s = snap(solver, t1);
            write_network_vtu(
                &opts.out_dir,
                snaps.len(),
                &model.network,
                &s,
                &mean_ap,
                solver.edge_wet(),
                &mut pvd,
            )?;
            snaps.push(s);
            next_out += 1;
        }
    }
    bar.finish_and_clear();
    let wall = start.elapsed().as_secs_f64();
    let summary = serde_json::json!({
        "scene": model.scene.path,
        "scheme": format!("{:?}", solver.options().scheme).to_lowercase(),
        "end_s": end,
        "windows": ends.len(),
        "steps": steps,
        "critical_dt_s": solver.critical_step(),
        "injected_volume_m2": solver.injected_volume(),
        "stored_volume_m2": solver.stored_volume(),
        "injection_pressure_pa": solver.injection_pressure(),
        "wetted_length_m": solver.wetted_length(),
        "wall_s": wall,
    });
    let csv = opts.out_dir.join("profiles.csv");
    let json = opts.out_dir.join("profiles.json");
    write_csv(&csv, &model.network, &snaps)?;
    write_json(&json, &model.network, &snaps, summary)?;
    Ok(RunSummary {
        snapshots: snaps,
        steps,
        wall_s: wall,
        files: vec![csv, json, opts.out_dir.join("fluid.pvd")],
    })
}
