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
    /// Run verification cases against analytical solutions.
    Verify(CaseCommand),
    /// Run benchmarks (release builds; timing is reported, never asserted).
    Bench(CaseCommand),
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
    let result = match args.command {
        Command::Mesh { scene, out } => cli::mesh(&scene, &out),
        Command::Network { scene, out } => cli::network(&scene, &out),
        Command::Check { scene } => cli::check(&scene),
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
    };
    match result {
        Ok(code) => code,
        Err(e) => {
            eprintln!("error: {e}");
            ExitCode::from(2)
        }
    }
}
