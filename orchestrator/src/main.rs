//! The `railbridge` command line.

use clap::{Parser, Subcommand};
use railbridge::case::PlacementMode;
use railbridge_schemas::ids::RunId;
use std::path::PathBuf;
use std::process::ExitCode;

/// Arguments of `railbridge run`.
#[derive(Debug, clap::Args)]
#[command(
    long_about = "Runs a coupled case: places the nodes (spawned processes, in-process \
threads or external), iterates every HHT-α step to convergence of the coupling data and writes \
DIR/timeseries.csv (one row per step, written as the run goes) and DIR/summary.json.\n\n\
Problems ([run] problem):\n\
  vehicle-bridge       a vehicle or train crossing an FE bridge through the wheel-rail contact:\n\
                       nodes vehicle, bridge, contact; sections [vehicle], [bridge], [contact]\n\
                       (example: cases/viaduct-gust.toml, the seed paper's application)\n\
  two-mass-oscillator  the proof case of the coupling machinery (cases/two-mass-oscillator.toml)\n\n\
Coupling ([coupling]): scheme serial-implicit|parallel-implicit, max_iterations, \
absolute_tolerance / relative_tolerance (preCICE's measures on each coupling port), convergence \
all|any, acceleration { kind = none | constant | aitken | iqn-ils }, predictor constant|linear \
(the first iterate of a step: the last converged coupling data, or its linear extrapolation)."
)]
struct RunArgs {
    /// The case file (TOML), e.g. cases/viaduct-gust.toml.
    case: PathBuf,
    /// Output directory for timeseries.csv and summary.json.
    #[arg(long, default_value = "out")]
    out: PathBuf,
    /// Where the nodes run (overrides the case's [placement] mode).
    #[arg(long, value_enum)]
    placement: Option<PlacementMode>,
    /// Run id (default: a fresh one); external nodes need it.
    #[arg(long)]
    run_id: Option<RunId>,
    /// Zenoh endpoint to listen on (repeatable; overrides the case's), e.g. tcp/0.0.0.0:7447 for external nodes.
    #[arg(long)]
    listen: Vec<String>,
}

/// railbridge: dynamics of railway bridges under high-speed trains.
#[derive(Debug, Parser)]
#[command(name = "railbridge", version, about, long_about = None)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Debug, Subcommand)]
enum Command {
    /// Run a coupled case: place the nodes, iterate every step to convergence, write results.
    Run(RunArgs),
    /// Check a case file without running it (exit 2 on a bad case).
    Validate {
        /// The case file.
        case: PathBuf,
    },
    /// Serve one node of a run by hand (e.g. on another machine), for `--placement external`.
    Node(railbridge::node_cmd::Args),
    /// Benchmarks that print figures (`railbridge bench link`).
    Bench(railbridge::bench::Args),
    // Sweep, Trains, Modes, Contact and Plot take their help texts from their `Args`
    // (a doc comment here would replace the long help).
    Sweep(railbridge::cli::sweep::Args),
    Trains(railbridge::cli::trains::Args),
    Modes(railbridge::cli::modes::Args),
    Contact(railbridge::cli::contact::Args),
    Plot(railbridge::cli::plot::Args),
    /// Multibody vehicle: static equilibrium and linear modes.
    Vehicle(railbridge::cli::vehicle::Args),
}

fn main() -> ExitCode {
    tracing_subscriber::fmt()
        .with_env_filter(
            tracing_subscriber::EnvFilter::try_from_env("RAILBRIDGE_LOG").unwrap_or_else(|_| {
                // zenoh logs a harmless error when a reply arrives for a query we already answered.
                tracing_subscriber::EnvFilter::new("warn,zenoh::api::handlers=off")
            }),
        )
        .with_writer(std::io::stderr)
        .init();
    let cli = Cli::parse();
    let result = match cli.command {
        Command::Run(a) => run(a),
        Command::Validate { case } => {
            railbridge::run::validate(&case).map(|_| println!("{}: valid", case.display()))
        }
        Command::Node(a) => railbridge::node_cmd::run(a),
        Command::Bench(a) => railbridge::bench::run_bench(a),
        Command::Sweep(a) => railbridge::cli::sweep::run(a),
        Command::Trains(a) => railbridge::cli::trains::run(a),
        Command::Modes(a) => railbridge::cli::modes::run(a),
        Command::Contact(a) => railbridge::cli::contact::run(a),
        Command::Plot(a) => railbridge::cli::plot::run(a),
        Command::Vehicle(a) => railbridge::cli::vehicle::run(a),
    };
    match result {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("error: {e:#}");
            if railbridge::input::is_input_error(&e) {
                ExitCode::from(2)
            } else {
                ExitCode::from(1)
            }
        }
    }
}

fn run(a: RunArgs) -> anyhow::Result<()> {
    let opts = railbridge::run::RunOptions {
        case_path: a.case,
        out_dir: a.out.clone(),
        placement: a.placement,
        run_id: a.run_id,
        listen: if a.listen.is_empty() {
            None
        } else {
            Some(a.listen)
        },
        progress: true,
    };
    let stats = railbridge::run::run(&opts)?;
    eprintln!(
        "run {}: {} steps, {} coupling iterations in {:.3} s; results in {}",
        stats.run_id,
        stats.steps,
        stats.iterations,
        stats.total_wall_s,
        a.out.display()
    );
    Ok(())
}
