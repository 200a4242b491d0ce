//! The `railbridge` command line.

use clap::{Parser, Subcommand};
use railbridge::run::placement::PlacementMode;
use railbridge_schemas::ids::RunId;
use std::path::PathBuf;
use std::process::ExitCode;

/// The long help of `railbridge run`: the problems come from the registry.
fn run_long_about() -> String {
    let mut s = String::from(
        "Runs a coupled case: places the nodes (spawned processes, in-process threads or external), \
iterates every HHT-α step to convergence of the coupling data and writes DIR/timeseries.csv (one \
row per step, written as the run goes) and DIR/summary.json.\n\nProblems ([run] problem):\n",
    );
    for p in railbridge::registry::PROBLEMS {
        s.push_str(&format!("  {:<20} {}\n", p.name(), p.about()));
    }
    s.push_str(
        "\nCoupling ([coupling]): scheme serial-implicit|parallel-implicit, max_iterations, \
absolute_tolerance / relative_tolerance (preCICE's measures on each coupling port), convergence \
all|any, acceleration { kind = none | constant | aitken | iqn-ils }, predictor constant|linear \
(the first iterate of a step: the last converged coupling data, or its linear extrapolation).",
    );
    s
}

/// Arguments of `railbridge run`.
#[derive(Debug, clap::Args)]
#[command(long_about = run_long_about())]
struct RunArgs {
    /// The case file (TOML), e.g. cases/viaduct-gust.toml (with --resume: the checkpoint's
    /// case, if omitted).
    #[arg(required_unless_present = "resume")]
    case: Option<PathBuf>,
    /// Output directory for timeseries.csv and summary.json [default: out]. One that holds an
    /// earlier run's results is refused (exit 2) unless --force.
    #[arg(long, conflicts_with = "resume")]
    out: Option<PathBuf>,
    /// Replace the results of an earlier run in --out: the new run writes beside them
    /// (OUT.partial-RUNID) and takes their place once it has completed; until then, and if it
    /// fails, they stay as they are.
    #[arg(long, conflicts_with = "resume")]
    force: bool,
    /// Write OUT/checkpoint.bin (every node's committed state, the coupling's history and the
    /// results' extent) after the initialization, every T seconds of simulated time (every
    /// ceil(T/time_step_s) steps) and when interrupted; a completed run removes it. Every node
    /// must keep checkpoints: one that does not is named before the first step (exit 2).
    #[arg(long, value_name = "T", value_parser = railbridge::run::checkpoint::every_seconds)]
    checkpoint_every_s: Option<f64>,
    /// Go on from DIR/checkpoint.bin (after a crash, a kill or Ctrl-C) in DIR, in any placement
    /// (--placement, --external): timeseries.csv comes out byte-identical to the uninterrupted
    /// run's. The case and the files it names must be unchanged (exit 2 otherwise); checkpoints
    /// go on at the same interval unless --checkpoint-every-s is given.
    #[arg(long, value_name = "DIR")]
    resume: Option<PathBuf>,
    /// Set a key of the case (repeatable), e.g. --set vehicle.speed_kmh=250.0 or
    /// --set vehicle.load_scale.wind-gust=1.5: a dotted key (a number selects an element of an
    /// array of tables: vehicle.car.0.offset_m) and a TOML value (a bare word is a string). The
    /// case is checked with it as if the file said so; summary.json lists the keys set, and a
    /// resumed run sets them again.
    #[arg(long, value_name = "KEY=VALUE", conflicts_with = "resume")]
    set: Vec<railbridge::run::case::Override>,
    /// Where the nodes run (overrides the case's [placement] mode).
    #[arg(long, value_enum)]
    placement: Option<PlacementMode>,
    /// Run id (default: a fresh one); external nodes need it.
    #[arg(long)]
    run_id: Option<RunId>,
    /// Zenoh endpoint to listen on (repeatable; overrides the case's), e.g. tcp/0.0.0.0:7447 for external nodes.
    #[arg(long, value_parser = railbridge_schemas::link::check_endpoint)]
    listen: Vec<String>,
    /// Connect to this zenoh router instead of listening (repeatable; overrides the case's
    /// placement.connect), e.g. one served by `railbridge router`; nodes are told to connect there.
    #[arg(long, value_parser = railbridge_schemas::link::check_endpoint)]
    connect: Vec<String>,
    /// TLS (for tls/ endpoints): the CA certificate, PEM; with --tls-cert and --tls-key
    /// (overrides the case's [placement.tls]).
    #[arg(long, value_name = "FILE", requires_all = ["tls_cert", "tls_key"])]
    tls_ca: Option<PathBuf>,
    /// TLS: the orchestrator's certificate, PEM, signed by the CA.
    #[arg(long, value_name = "FILE", requires_all = ["tls_ca", "tls_key"])]
    tls_cert: Option<PathBuf>,
    /// TLS: the orchestrator's private key, PEM.
    #[arg(long, value_name = "FILE", requires_all = ["tls_ca", "tls_cert"])]
    tls_key: Option<PathBuf>,
    /// Write every node's exchanges (requests and replies) into DIR/<node>.exchanges, for replay.
    #[arg(long, value_name = "DIR")]
    record: Option<PathBuf>,
    /// Make this node external (repeatable; with the case's placement.external): the run prints
    /// the command that starts it, one line on stdout starting with `railbridge node `, and waits
    /// placement.node_timeout_s for it. The other nodes are placed as the placement mode says.
    #[arg(long, value_name = "NODE_ID")]
    external: Vec<String>,
}

/// Arguments of `railbridge validate`.
#[derive(Debug, clap::Args)]
#[command(
    long_about = "Checks a case file without running it, and names the file, the key and what was \
expected for a bad one (exit code 2). Every kind of case file: a coupled case ([run]), a \
moving-load sweep ([bridge] with [sweep] or [single_load]), a contact case ([profiles] with \
[table], [sweep], or [patch]), a bridge file ([deck]) or a vehicle file ([[body]]).\n\n\
A coupled case is planned and every node's parameters are checked, without building anything \
expensive (fast: no eigenproblem, contact table or static equilibrium); --deep also configures \
every node in this process, as the run would."
)]
struct ValidateArgs {
    /// The case file.
    case: PathBuf,
    /// Also configure every node of a coupled case in this process (slow).
    #[arg(long)]
    deep: bool,
    /// Set a key of a coupled case (repeatable), as `railbridge run --set`.
    #[arg(long, value_name = "KEY=VALUE")]
    set: Vec<railbridge::run::case::Override>,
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
    /// Check a case file of any kind without running it (exit 2 on a bad case).
    Validate(ValidateArgs),
    /// Serve one node of a run by hand (e.g. on another machine), for `--placement external`.
    Node(railbridge::tools::node::Args),
    /// Serve a zenoh router, for nodes and an orchestrator that reach each other only through it.
    Router(railbridge::tools::router::Args),
    /// Benchmarks that print figures (`railbridge bench link`, `railbridge bench scaling`).
    Bench(railbridge::tools::bench::Args),
    // Conformance takes its help text from its `Args`.
    Conformance(railbridge::tools::conformance::Args),
    // Sweep, Trains, Modes, Contact and Plot take their help texts from their `Args`
    // (a doc comment here would replace the long help).
    Sweep(railbridge::tools::sweep::Args),
    Trains(railbridge::tools::trains::Args),
    Track(railbridge::tools::track::Args),
    Modes(railbridge::tools::modes::Args),
    Contact(railbridge::tools::contact::Args),
    Plot(railbridge::tools::plot::Args),
    Safety(railbridge::tools::safety::Args),
    Study(railbridge::tools::study::Args),
    /// Multibody vehicle: static equilibrium and linear modes.
    Vehicle(railbridge::tools::vehicle::Args),
}

/// Every option that takes a value takes a negative number too
/// (`--modes -1` is then refused for its value, not read as an unknown flag).
fn negative_numbers_as_values(cmd: clap::Command) -> clap::Command {
    cmd.mut_args(|a| {
        if a.get_action().takes_values() && !a.is_positional() {
            a.allow_negative_numbers(true)
        } else {
            a
        }
    })
    .mut_subcommands(negative_numbers_as_values)
}

/// The command line, parsed (clap's own errors exit 2 with its message).
fn parse_cli() -> Cli {
    use clap::{CommandFactory as _, FromArgMatches as _};
    let matches = negative_numbers_as_values(Cli::command()).get_matches();
    Cli::from_arg_matches(&matches).unwrap_or_else(|e| e.exit())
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
        // Colour only on a terminal (never into a log file or a pipe), and
        // never with NO_COLOR set.
        .with_ansi(
            std::io::IsTerminal::is_terminal(&std::io::stderr())
                && std::env::var_os("NO_COLOR").is_none_or(|v| v.is_empty()),
        )
        .init();
    let cli = parse_cli();
    let result = match cli.command {
        Command::Run(a) => run(a),
        Command::Validate(a) => railbridge::validate::validate(&a.case, a.deep, &a.set)
            .map(|what| println!("{}: valid ({what})", a.case.display())),
        Command::Node(a) => railbridge::tools::node::run(a),
        Command::Router(a) => railbridge::tools::router::run(a),
        Command::Bench(a) => railbridge::tools::bench::run_bench(a),
        Command::Conformance(a) => railbridge::tools::conformance::run(a),
        Command::Sweep(a) => railbridge::tools::sweep::run(a),
        Command::Study(a) => railbridge::tools::study::run(a),
        Command::Trains(a) => railbridge::tools::trains::run(a),
        Command::Track(a) => railbridge::tools::track::run(a),
        Command::Modes(a) => railbridge::tools::modes::run(a),
        Command::Contact(a) => railbridge::tools::contact::run(a),
        Command::Plot(a) => railbridge::tools::plot::run(a),
        Command::Safety(a) => railbridge::tools::safety::run(a),
        Command::Vehicle(a) => railbridge::tools::vehicle::run(a),
    };
    match result {
        Ok(()) => ExitCode::SUCCESS,
        Err(e)
            if e.downcast_ref::<railbridge::run::interrupt::Interrupted>()
                .is_some() =>
        {
            let i = e
                .downcast_ref::<railbridge::run::interrupt::Interrupted>()
                .expect("checked");
            eprintln!("railbridge: {i}");
            ExitCode::from(128 + i.signal as u8)
        }
        Err(e)
            if e.downcast_ref::<railbridge::tools::study::pool::StudyInterrupted>()
                .is_some() =>
        {
            let i = e
                .downcast_ref::<railbridge::tools::study::pool::StudyInterrupted>()
                .expect("checked");
            eprintln!("railbridge: {i}");
            ExitCode::from(128 + i.signal as u8)
        }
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
    // Ctrl-C or SIGTERM: stop after the step in progress (run::interrupt).
    railbridge::run::interrupt::install();
    let out = match (&a.resume, a.out) {
        (Some(dir), _) => dir.clone(),
        (None, out) => out.unwrap_or_else(|| PathBuf::from("out")),
    };
    let case_path = match (a.case, &a.resume) {
        (Some(case), _) => case,
        (None, Some(dir)) => railbridge::run::checkpoint::RunCheckpoint::read(dir)?.case_path,
        (None, None) => unreachable!("clap requires the case without --resume"),
    };
    let opts = railbridge::run::RunOptions {
        case_path,
        out_dir: out.clone(),
        placement: a.placement,
        run_id: a.run_id,
        listen: if a.listen.is_empty() {
            None
        } else {
            Some(a.listen)
        },
        connect: if a.connect.is_empty() {
            None
        } else {
            Some(a.connect)
        },
        tls: railbridge_schemas::link::tls_files(&a.tls_ca, &a.tls_cert, &a.tls_key),
        progress: true,
        record: a.record,
        external: a.external,
        force: a.force,
        checkpoint_every_s: a.checkpoint_every_s,
        resume: a.resume,
        set: a.set,
    };
    let stats = railbridge::run::run(&opts)?;
    eprintln!(
        "run {}: {} steps, {} coupling iterations in {:.3} s; results in {}",
        stats.run_id,
        stats.steps,
        stats.iterations,
        stats.total_wall_s,
        out.display()
    );
    Ok(())
}
