//! `fdem-fluid`: runs a fluid-only scene (rigid fractures, no solid solver) and writes pressure
//! profiles (CSV, JSON) and the network as VTU. Logs and progress go to stderr.
//!
//! `fdem-fluid --serve` instead speaks the external-process protocol on stdin/stdout
//! (`docs/external.md`): the coupler sends the scene in `init` and drives the solver window by
//! window.

use clap::Parser;
use fdem_fluid::run::{run_rigid, RunOptions};
use fdem_fluid::serve::ServeOptions;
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
    #[arg(required_unless_present = "serve")]
    scene: Option<PathBuf>,
    /// Serve the external-process protocol on stdin/stdout (docs/external.md) instead of a
    /// fluid-only run: the scene comes in the `init` message. --scheme and --dt apply.
    #[arg(long, conflicts_with_all = ["scene", "out", "windows", "quiet"])]
    serve: bool,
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
    let result = if args.serve { serve(&args) } else { run(&args) };
    match result {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("error: {e}");
            ExitCode::from(2)
        }
    }
}

/// The --scheme and --dt overrides.
fn overrides(args: &Args) -> fdem_scene::Result<ServeOptions> {
    if let Some(dt) = args.dt {
        if !(dt.is_finite() && dt >= 0.0) {
            return Err(fdem_scene::Error::Other(format!(
                "--dt {dt}: must be ≥ 0 s"
            )));
        }
    }
    Ok(ServeOptions {
        scheme: args.scheme.as_deref().map(|s| {
            if s == "implicit" {
                FluidScheme::Implicit
            } else {
                FluidScheme::Explicit
            }
        }),
        dt: args.dt,
    })
}

fn serve(args: &Args) -> fdem_scene::Result<()> {
    let opts = overrides(args)?;
    let mut input = std::io::stdin().lock();
    let mut output = std::io::BufWriter::new(std::io::stdout().lock());
    fdem_fluid::serve::serve(&mut input, &mut output, &opts)
}

fn run(args: &Args) -> fdem_scene::Result<()> {
    let scene = args.scene.clone().unwrap_or_default();
    let model = Model::load(&scene)?;
    let mut solver = FluidSolver::new(&model)?;
    let o = overrides(args)?;
    if let Some(s) = o.scheme {
        solver.options_mut().scheme = s;
    }
    if let Some(dt) = o.dt {
        solver.options_mut().dt = dt;
    }
    let out = args
        .out
        .clone()
        .unwrap_or_else(|| PathBuf::from("out").join(format!("{}-fluid", model.scene.name())));
    eprintln!(
        "{}: {} hydraulic nodes, {} edges, scheme {:?}",
        scene.display(),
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
