//! `fdem-fluid`: runs a fluid-only scene (rigid fractures, no solid solver) and writes pressure
//! profiles (CSV, JSON) and the network as VTU. Logs and progress go to stderr.

use clap::Parser;
use fdem_fluid::run::{run_rigid, RunOptions};
use fdem_fluid::FluidSolver;
use fdem_scene::scene::FluidScheme;
use fdem_scene::Model;
use std::path::PathBuf;
use std::process::ExitCode;

#[derive(Parser)]
#[command(
    name = "fdem-fluid",
    version,
    about = "Fracture-network flow on rigid fractures (fluid-only scenes)"
)]
struct Args {
    /// Scene file (TOML).
    scene: PathBuf,
    /// Output folder; default out/<scene name>-fluid.
    #[arg(long)]
    out: Option<PathBuf>,
    /// Sync windows over the run (outputs and progress happen at window ends).
    #[arg(long, default_value_t = 100)]
    windows: u64,
    /// Override fluid.scheme.
    #[arg(long, value_parser = ["explicit", "implicit"])]
    scheme: Option<String>,
    /// Override fluid.dt, s.
    #[arg(long)]
    dt: Option<f64>,
    /// No progress bar.
    #[arg(long)]
    quiet: bool,
}

fn main() -> ExitCode {
    let args = Args::parse();
    match run(&args) {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("error: {e}");
            ExitCode::from(2)
        }
    }
}

fn run(args: &Args) -> fdem_scene::Result<()> {
    let model = Model::load(&args.scene)?;
    let mut solver = FluidSolver::new(&model)?;
    if let Some(s) = &args.scheme {
        solver.options_mut().scheme = if s == "implicit" {
            FluidScheme::Implicit
        } else {
            FluidScheme::Explicit
        };
    }
    if let Some(dt) = args.dt {
        if !(dt.is_finite() && dt >= 0.0) {
            return Err(fdem_scene::Error::Other(format!(
                "--dt {dt}: must be ≥ 0 s"
            )));
        }
        solver.options_mut().dt = dt;
    }
    let out = args
        .out
        .clone()
        .unwrap_or_else(|| PathBuf::from("out").join(format!("{}-fluid", model.scene.name())));
    eprintln!(
        "{}: {} hydraulic nodes, {} edges, scheme {:?}",
        args.scene.display(),
        model.network.n_nodes(),
        model.network.n_edges(),
        solver.options().scheme
    );
    let summary = run_rigid(
        &model,
        &mut solver,
        &RunOptions {
            windows: args.windows,
            out_dir: out,
            progress: !args.quiet,
        },
    )?;
    eprintln!(
        "done: {} steps in {:.3} s; injected {:.6e} m², stored {:.6e} m²",
        summary.steps,
        summary.wall_s,
        solver.injected_volume(),
        solver.stored_volume()
    );
    for f in &summary.files {
        eprintln!("wrote {}", f.display());
    }
    Ok(())
}
