//! The `pfsm` command: a thin dispatcher over `pfsm_host::cli`.

use std::io::Write;
use std::process::ExitCode;

use clap::error::ErrorKind;
use clap::{Parser, Subcommand};
use pfsm_host::cli;

/// Predict how a change to a swarm's probabilistic finite-state machine changes its
/// performance, from execution traces.
#[derive(Debug, Parser)]
#[command(name = "pfsm", version)]
struct Cli {
    #[command(subcommand)]
    command: Commands,
}

#[derive(Debug, Subcommand)]
enum Commands {
    /// Reproduce the paper's two experiments end to end: design, modify, estimate, compare.
    Reproduce(cli::reproduce::Args),
    /// Inspect AutoMoDe machines: show, dot, check.
    Fsm(cli::fsm::FsmArgs),
    /// Simulate swarm runs of machines (firmware in the loop); write dumps and score statistics.
    Simulate(cli::simulate::SimulateArgs),
    /// Design a machine by iterated F-Race on simulated runs; write its result and every run.
    Design(cli::design::DesignArgs),
    /// Compare this simulator's scores with ARGoS3's on a reference table of machines.
    Fidelity(cli::fidelity::FidelityArgs),
    /// Decode a trace dump into JSON lines or CSV; damage is summarised on stderr.
    Decode(cli::decode::Args),
    /// Turn other tools' traces (AutoMoDe's) into run dumps and a manifest.
    Import(cli::import::Args),
    /// Make run dumps from real robots' dumps and a measured score.
    Run(cli::run::Args),
    /// Estimate a modified machine's swarm score from the run dumps of the machine that ran.
    Estimate(cli::estimate::EstimateArgs),
    /// Improve a machine over its neighbourhood, simulating the changes its traces say are
    /// promising.
    Improve(cli::improve::ImproveArgs),
    /// Rank every single-state removal by estimated swarm score.
    Prune(cli::prune::PruneArgs),
    /// Per-state visits, time share, values and transition counts of the machine that ran.
    Values(cli::values::ValuesArgs),
    /// Generic off-policy evaluation of episodes given as JSON lines.
    Ope(cli::ope::Args),
    /// Statistical tests (Friedman with post-hoc critical difference).
    Stats(cli::stats::Args),
}

/// Usage and input errors.
const EXIT_USAGE: u8 = 2;

fn main() -> ExitCode {
    let parsed = match Cli::try_parse() {
        Ok(parsed) => parsed,
        Err(e) if !e.use_stderr() => {
            // --help, --version; a closed pipe (`pfsm --help | head`) is not an error.
            let _ = write!(std::io::stdout(), "{e}");
            return ExitCode::SUCCESS;
        }
        Err(e) if e.kind() == ErrorKind::DisplayHelpOnMissingArgumentOrSubcommand => {
            eprint!("{e}");
            return ExitCode::from(EXIT_USAGE);
        }
        Err(e) => {
            let message = e.to_string();
            let first = message.lines().next().unwrap_or("invalid arguments");
            let first = first.strip_prefix("error: ").unwrap_or(first);
            eprintln!("pfsm: error: {first} (see `pfsm --help`)");
            return ExitCode::from(EXIT_USAGE);
        }
    };
    // Each subcommand returns its exit status (e.g. `fsm check` exits 1 on invalid lines).
    let result: anyhow::Result<u8> = match parsed.command {
        Commands::Reproduce(args) => cli::reproduce::run(args).map(|code| code as u8),
        Commands::Fsm(args) => cli::fsm::run(args).map(|code| code as u8),
        Commands::Simulate(args) => cli::simulate::run(args).map(|code| code as u8),
        Commands::Design(args) => cli::design::run(args).map(|code| code as u8),
        Commands::Fidelity(args) => cli::fidelity::run(args).map(|code| code as u8),
        Commands::Decode(args) => cli::decode::run(args).map(|code| code as u8),
        Commands::Import(args) => cli::import::run(args).map(|code| code as u8),
        Commands::Run(args) => cli::run::run(args).map(|code| code as u8),
        Commands::Estimate(args) => cli::estimate::run(args).map(|code| code as u8),
        Commands::Improve(args) => cli::improve::run(args).map(|code| code as u8),
        Commands::Prune(args) => cli::prune::run(args).map(|code| code as u8),
        Commands::Values(args) => cli::values::run(args).map(|code| code as u8),
        Commands::Ope(args) => cli::ope::run(args).map(|()| 0),
        Commands::Stats(args) => cli::stats::run(args).map(|()| 0),
    };
    match result {
        Ok(code) => ExitCode::from(code),
        // The reader went away (`pfsm decode dump | head`): it has what it wanted.
        Err(e) if closed_pipe(&e) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("pfsm: error: {e:#}");
            ExitCode::from(EXIT_USAGE)
        }
    }
}

/// Whether `e` is a write to a pipe whose reader has closed it.
fn closed_pipe(e: &anyhow::Error) -> bool {
    use std::io::ErrorKind::BrokenPipe;
    e.chain().any(|cause| {
        if let Some(io) = cause.downcast_ref::<std::io::Error>() {
            return io.kind() == BrokenPipe;
        }
        if let Some(json) = cause.downcast_ref::<serde_json::Error>() {
            return json.io_error_kind() == Some(BrokenPipe);
        }
        if let Some(csv) = cause.downcast_ref::<csv::Error>() {
            return matches!(csv.kind(), csv::ErrorKind::Io(io) if io.kind() == BrokenPipe);
        }
        false
    })
}
