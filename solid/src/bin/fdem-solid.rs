//! `fdem-solid`: runs a scene with the solid solver alone and writes a VTU/PVD time series.
//!
//! Fluid loads in solid-only runs come from the scene: `[[boundary]] pressure` on holes and
//! `[[fractures]] pressure` on preset fractures (or `--fracture-pressure P` for all of them).
//! The run length is `[time] end` (s) or `steps`, or `--steps`; field output every
//! `[output] interval` (s) or `--output-every` steps, plus the first and the last state.

use clap::Parser;
use fdem_scene::{Error, Model, Result};
use fdem_solid::output::Writer;
use fdem_solid::SolidSolver;
use std::path::PathBuf;
use std::process::ExitCode;

#[derive(Parser, Debug)]
#[command(
    name = "fdem-solid",
    version,
    about = "FDEM solid solver (solid-only scenes): VTU/PVD output"
)]
struct Args {
    /// Scene file (TOML).
    scene: PathBuf,
    /// Output folder (default: `[output] dir`, else out/<scene name>).
    #[arg(long)]
    out: Option<PathBuf>,
    /// Number of steps (overrides `[time]`).
    #[arg(long)]
    steps: Option<u64>,
    /// Uniform pressure on every preset fracture's faces, Pa (overrides `fractures[].pressure`).
    #[arg(long)]
    fracture_pressure: Option<f64>,
    /// Relax to static equilibrium instead of a timed run: stop when the unbalanced force is below
    /// this fraction of the force scale (or after the step budget).
    #[arg(long)]
    relax: Option<f64>,
    /// Field output every N steps (overrides `[output] interval`).
    #[arg(long)]
    output_every: Option<u64>,
    /// Solver threads (0 = all cores).
    #[arg(long, default_value_t = 0)]
    threads: usize,
    /// No progress bar.
    #[arg(long)]
    quiet: bool,
}

fn main() -> ExitCode {
    match run(Args::parse()) {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("fdem-solid: error: {e}");
            ExitCode::FAILURE
        }
    }
}

fn run(args: Args) -> Result<()> {
    let model = Model::load(&args.scene)?;
    let mut solid = SolidSolver::new(&model)?;
    solid.set_threads(args.threads)?;
    for w in &solid.warnings {
        eprintln!("fdem-solid: warning: {w}");
    }
    if let Some(p) = args.fracture_pressure {
        if !p.is_finite() {
            return Err(Error::Other(format!(
                "--fracture-pressure must be finite, got {p}"
            )));
        }
        solid.set_fracture_pressure(&model, p)?;
    }
    let scene = &model.scene.scene;
    let dt = solid.dt();
    let steps = match (args.steps, scene.time.end, scene.time.steps) {
        (Some(n), _, _) => n,
        (None, end, _) if end > 0.0 => (end / dt).ceil() as u64,
        (None, _, n) if n > 0 => n,
        _ if args.relax.is_some() => 1_000_000,
        _ => {
            return Err(model.scene.error(
                "time",
                "give [time] end or steps, or --steps N, or --relax TOL",
            ))
        }
    };
    let every = match (args.output_every, scene.output.interval) {
        (Some(n), _) => n.max(1),
        (None, i) if i > 0.0 => ((i / dt).round() as u64).max(1),
        _ => steps.max(1),
    };
    let out = args.out.clone().unwrap_or_else(|| {
        if scene.output.dir.is_empty() {
            PathBuf::from("out").join(model.scene.name())
        } else {
            PathBuf::from(&scene.output.dir)
        }
    });
    eprintln!(
        "fdem-solid: {}: {} triangles, {} FDEM nodes, {} joints ({} broken); dt = {:.3e} s (critical {:.3e} s); {} steps; output to {}",
        args.scene.display(),
        solid.n_triangles(),
        solid.n_nodes(),
        solid.n_joints(),
        solid.n_broken(),
        dt,
        solid.critical_step().dt,
        steps,
        out.display()
    );
    let mut writer = Writer::new(&out)?;
    writer.write(&solid)?;
    let bar = if args.quiet {
        indicatif::ProgressBar::hidden()
    } else {
        indicatif::ProgressBar::new(steps)
    };
    bar.set_style(
        indicatif::ProgressStyle::with_template(
            "{bar:40} {pos}/{len} steps [{elapsed_precise} < {eta_precise}] {msg}",
        )
        .unwrap_or_else(|_| indicatif::ProgressStyle::default_bar()),
    );
    let t0 = std::time::Instant::now();
    let mut done = 0;
    while done < steps {
        let n = every.min(steps - done).min(1000);
        solid.advance(n)?;
        done += n;
        bar.set_position(done);
        bar.set_message(format!(
            "t = {:.3e} s, broken {}",
            solid.time(),
            solid.n_broken()
        ));
        if let Some(tol) = args.relax {
            if solid.residual_ratio() < tol {
                break;
            }
        }
        if done % every == 0 && done < steps {
            writer.write(&solid)?;
        }
    }
    bar.finish_and_clear();
    let files = writer.write(&solid)?;
    let wall = t0.elapsed().as_secs_f64();
    let summary = serde_json::json!({
        "scene": args.scene,
        "n_triangles": solid.n_triangles(),
        "n_nodes": solid.n_nodes(),
        "n_joints": solid.n_joints(),
        "n_broken": solid.n_broken(),
        "dt": dt,
        "critical_dt": solid.critical_step().dt,
        "steps": solid.steps(),
        "time": solid.time(),
        "residual_ratio": solid.residual_ratio(),
        "kinetic_energy": solid.kinetic_energy(),
        "wall_s": wall,
        "triangle_steps_per_s": solid.n_triangles() as f64 * solid.steps() as f64 / wall.max(1e-12),
    });
    let path = out.join("summary.json");
    std::fs::write(
        &path,
        serde_json::to_string_pretty(&summary).unwrap_or_default() + "\n",
    )
    .map_err(|e| Error::io(&path, e))?;
    eprintln!(
        "fdem-solid: {} steps in {:.2} s, t = {:.4e} s, {} broken joints, residual {:.2e}; wrote {} and summary.json",
        solid.steps(),
        wall,
        solid.time(),
        solid.n_broken(),
        solid.residual_ratio(),
        files.last().map(|p| p.display().to_string()).unwrap_or_default()
    );
    Ok(())
}
