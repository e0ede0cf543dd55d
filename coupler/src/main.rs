//! `fdem`: the command-line front end. Logs go to stderr, results to files or stdout.

use clap::{Parser, Subcommand};
use fdem_coupler::cli;
use std::path::PathBuf;
use std::process::ExitCode;

#[derive(Parser)]
#[command(
    name = "fdem",
    version,
    about = "Hydro-mechanical fracture simulator (FDEM solid + fracture-network flow)"
)]
struct Args {
    #[command(subcommand)]
    command: Command,
    /// Refuse, before meshing, a scene whose estimated memory exceeds this many GB (the memory
    /// available on the machine is always a limit).
    #[arg(long, global = true, value_name = "GB")]
    max_memory: Option<f64>,
}

#[derive(Subcommand)]
enum Command {
    /// Mesh a scene and write the mesh (VTU) with quality statistics (JSON).
    Mesh {
        scene: PathBuf,
        /// Output directory.
        #[arg(long, default_value = "out/mesh")]
        out: PathBuf,
    },
    /// Export the hydraulic network topology of a scene as JSON (format fdem.network.v1).
    Network {
        scene: PathBuf,
        /// Output file.
        #[arg(long)]
        out: PathBuf,
    },
    /// Validate a scene and its mesh without running anything.
    Check { scene: PathBuf },
    /// Compare the fracture paths of finished runs (their summary.json): a table, and a PNG of
    /// deviation against arc length with --out.
    Paths {
        /// Output folders of `fdem run`.
        #[arg(required = true)]
        runs: Vec<PathBuf>,
        /// PNG to write.
        #[arg(long)]
        out: Option<PathBuf>,
    },
    /// Build solid.fmu, fluid.fmu and lumped.fmu (FMI 3.0 co-simulation) with the scene embedded.
    Fmu {
        scene: PathBuf,
        /// Output directory.
        #[arg(long)]
        out: PathBuf,
    },
    /// Run verification cases against analytical solutions.
    Verify(CaseCommand),
    /// Run benchmarks (release builds; timing is reported, never asserted).
    Bench(CaseCommand),
    /// Run a scene: the coupled solid and fluid, with VTU fields, PNG snapshots, the coupling
    /// log (MCAP) and summary.json.
    Run(RunArgs),
    /// Drive one participant with the other's logged outputs and report where it differs.
    Replay(ReplayArgs),
    /// Inspect, check or repair a coupling log.
    Log {
        #[command(subcommand)]
        command: LogCommand,
    },
}

#[derive(clap::Args)]
struct RunArgs {
    /// Scene file (TOML).
    #[arg(required_unless_present = "resume")]
    scene: Option<PathBuf>,
    /// Output folder (default: `[output] dir`, else out/<scene name>).
    #[arg(long)]
    out: Option<PathBuf>,
    /// Stop after this many solid steps.
    #[arg(long)]
    max_steps: Option<u64>,
    /// Solid steps per sync window (overrides `[coupling] sync_steps`).
    #[arg(long)]
    sync_steps: Option<u64>,
    /// Field output every N solid steps (overrides `[output] interval`).
    #[arg(long)]
    output_every: Option<u64>,
    /// Run the fluid as an external process (a shell command speaking docs/external.md).
    #[arg(long, value_name = "CMD")]
    fluid_exec: Option<String>,
    /// Run the solid as an FMI 3.0 co-simulation FMU (.fmu or unpacked folder; `fdem fmu`).
    #[arg(long, value_name = "FMU")]
    solid_fmu: Option<PathBuf>,
    /// Run the fluid as an FMI 3.0 co-simulation FMU (.fmu or unpacked folder).
    #[arg(long, value_name = "FMU")]
    fluid_fmu: Option<PathBuf>,
    /// Solver threads (0 = all cores).
    #[arg(long, default_value_t = 0)]
    threads: usize,
    /// Write no coupling log.
    #[arg(long)]
    no_log: bool,
    /// Leave wall-clock timing out of the log, so identical runs give byte-identical logs.
    #[arg(long)]
    no_timing: bool,
    /// No progress bar.
    #[arg(long)]
    quiet: bool,
    /// Write a restart file (DIR/checkpoint.json, replaced atomically) every N sync windows, so
    /// `--resume DIR` can continue the run after a crash (default: none). Only with the
    /// in-process participants (not --fluid-exec, --solid-fmu, --fluid-fmu).
    #[arg(long, value_name = "N")]
    checkpoint_every: Option<u64>,
    /// Continue the run of output folder DIR from its checkpoint: same scene (refused if the
    /// file changed) and settings; the results and the log (without timing) are bit-identical
    /// to an uninterrupted run. Only --threads and --quiet may be given with it.
    #[arg(long, value_name = "DIR", conflicts_with_all = ["scene", "out", "max_steps", "sync_steps", "output_every", "fluid_exec", "solid_fmu", "fluid_fmu", "no_log", "no_timing", "checkpoint_every"])]
    resume: Option<PathBuf>,
}

#[derive(clap::Args)]
struct ReplayArgs {
    /// Coupling log (MCAP) of a run.
    log: PathBuf,
    /// The participant to replay.
    #[arg(long, value_enum)]
    participant: ReplayRole,
    /// Build the participant from this scene instead of the one recorded in the log.
    #[arg(long)]
    scene: Option<PathBuf>,
    /// Run the participant as an external process (docs/external.md).
    #[arg(long, value_name = "CMD")]
    exec: Option<String>,
    /// Run the participant as an FMI 3.0 co-simulation FMU.
    #[arg(long, value_name = "FMU")]
    fmu: Option<PathBuf>,
    /// Relative tolerance (0 = outputs must be bit-identical).
    #[arg(long, default_value_t = 0.0)]
    tol: f64,
    /// Solver threads (0 = all cores).
    #[arg(long, default_value_t = 0)]
    threads: usize,
}

#[derive(Clone, Copy, clap::ValueEnum)]
enum ReplayRole {
    Solid,
    Fluid,
}

#[derive(Subcommand)]
enum LogCommand {
    /// Topics, message counts, windows, attachments and metadata as JSON.
    Info { log: PathBuf },
    /// Check a log (structure, CRCs, decoding, complete windows); exits 1 if it is damaged.
    Doctor { log: PathBuf },
    /// Rewrite a truncated or damaged log into a valid one keeping every complete window.
    Recover {
        log: PathBuf,
        #[arg(long)]
        out: PathBuf,
    },
}

#[derive(clap::Args)]
struct CaseCommand {
    /// Case name, or `all`.
    case: Option<String>,
    /// List the cases.
    #[arg(long)]
    list: bool,
    /// Print the result as one JSON object on stdout.
    #[arg(long)]
    json: bool,
    #[command(flatten)]
    opts: cli::CaseArgs,
}

fn main() -> ExitCode {
    let args = Args::parse();
    if let Some(gb) = args.max_memory {
        if !(gb.is_finite() && gb > 0.0) {
            eprintln!("error: --max-memory: must be a positive number of GB, got {gb}");
            return ExitCode::from(2);
        }
        fdem_scene::resources::set_memory_limit(Some((gb * 1e9) as u64));
    }
    let result = match args.command {
        Command::Mesh { scene, out } => cli::mesh(&scene, &out),
        Command::Network { scene, out } => cli::network(&scene, &out),
        Command::Check { scene } => cli::check(&scene),
        Command::Paths { runs, out } => cli::paths(&runs, out.as_deref()),
        Command::Fmu { scene, out } => cli::fmu(&scene, &out),
        Command::Verify(c) => cli::run_cases(
            &fdem_coupler::cases::verify(),
            c.case,
            c.list,
            c.json,
            &c.opts,
        ),
        Command::Bench(c) => cli::run_cases(
            &fdem_coupler::cases::bench(),
            c.case,
            c.list,
            c.json,
            &c.opts,
        ),
        Command::Run(a) => run(a),
        Command::Replay(a) => replay(a),
        Command::Log { command } => match command {
            LogCommand::Info { log } => cli::log_info(&log),
            LogCommand::Doctor { log } => cli::log_doctor(&log),
            LogCommand::Recover { log, out } => cli::log_recover(&log, &out),
        },
    };
    match result {
        Ok(code) => code,
        Err(e) => {
            eprintln!("error: {e}");
            ExitCode::from(2)
        }
    }
}

fn run(a: RunArgs) -> fdem_scene::Result<ExitCode> {
    use fdem_coupler::backend::Backend;
    use fdem_coupler::participant::Role;
    cli::run(&fdem_coupler::run::RunOptions {
        scene: a.scene.unwrap_or_default(),
        out: a.out,
        max_steps: a.max_steps,
        threads: a.threads,
        quiet: a.quiet,
        no_log: a.no_log,
        no_timing: a.no_timing,
        output_every: a.output_every,
        solid: Backend::from_options(None, a.solid_fmu, Role::Solid)?,
        fluid: Backend::from_options(a.fluid_exec, a.fluid_fmu, Role::Fluid)?,
        sync_steps: a.sync_steps,
        checkpoint_every: a.checkpoint_every,
        resume: a.resume,
        interrupt: Some(interrupt_flag()),
    })
}

/// A flag set by the first Ctrl-C (SIGINT), SIGTERM or SIGHUP: the run then ends after its
/// current window with its outputs, checkpoint and summary.json. A second signal quits at once.
fn interrupt_flag() -> std::sync::Arc<std::sync::atomic::AtomicBool> {
    use std::sync::atomic::{AtomicBool, Ordering};
    let flag = std::sync::Arc::new(AtomicBool::new(false));
    let f = flag.clone();
    let set = ctrlc::set_handler(move || {
        if f.swap(true, Ordering::SeqCst) {
            eprintln!("fdem: interrupted again: quitting without the last outputs");
            std::process::exit(130);
        }
        eprintln!("fdem: interrupted: ending after this window with the outputs, a checkpoint (with --checkpoint-every) and summary.json; interrupt again to quit at once");
    });
    if let Err(e) = set {
        eprintln!("fdem: warning: no Ctrl-C handler ({e}): an interrupt kills the run without its summary");
    }
    flag
}

fn replay(a: ReplayArgs) -> fdem_scene::Result<ExitCode> {
    use fdem_coupler::participant::Role;
    let role = match a.participant {
        ReplayRole::Solid => Role::Solid,
        ReplayRole::Fluid => Role::Fluid,
    };
    cli::replay(&fdem_coupler::replay::ReplayOptions {
        log: a.log,
        role,
        scene: a.scene,
        backend: fdem_coupler::backend::Backend::from_options(a.exec, a.fmu, role)?,
        tol: a.tol,
        threads: a.threads,
    })
}
