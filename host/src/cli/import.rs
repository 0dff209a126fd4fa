//! `pfsm import`: traces written by other tools, as the project's run dumps and manifest.

use std::fmt::Write as _;
use std::path::PathBuf;

use anyhow::{bail, Result};
use clap::{Args as ClapArgs, Subcommand};
use pfsm_shared::Machine;

use crate::import::automode::{self, Activity, Log};
use crate::import::{self, ImportedRun, Provenance};

#[derive(Debug, ClapArgs)]
pub struct Args {
    #[command(subcommand)]
    pub command: ImportCommand,
}

#[derive(Debug, Subcommand)]
pub enum ImportCommand {
    /// AutoMoDe's execution traces (`automode_main -t` output, or the analyzer's log files;
    /// plain or gzip): one run dump per run, plus the manifest.
    Automode(AutomodeArgs),
}

#[derive(Debug, ClapArgs)]
pub struct AutomodeArgs {
    /// The machine that ran (default: the `--fsm-config` first line of the files).
    #[arg(long, allow_hyphen_values = true)]
    pub fsm: Option<String>,
    /// Output directory (created; must not hold dumps or a manifest).
    #[arg(long)]
    pub out: PathBuf,
    /// The mission the runs are of, recorded in the manifest.
    #[arg(long, default_value = "foraging")]
    pub mission: String,
    /// The files, in run order.
    #[arg(required = true, value_name = "FILE")]
    pub files: Vec<PathBuf>,
}

pub fn run(args: Args) -> Result<i32> {
    match args.command {
        ImportCommand::Automode(a) => automode_import(a),
    }
}

/// The machine of the import: `--fsm`, or the files' `--fsm-config` line; any two that differ
/// are an error.
fn machine_of(fsm: Option<&str>, logs: &[Log]) -> Result<Machine> {
    let mut chosen: Option<(Machine, String)> = match fsm {
        Some(text) => Some((crate::cli::fsm::parse_arg(text)?, "--fsm".to_string())),
        None => None,
    };
    for log in logs {
        let Some((m, _)) = &log.machine else { continue };
        match &chosen {
            Some((c, from)) if c != m => bail!(
                "{}: its --fsm-config machine `{m}` differs from the one given by {from} (`{c}`)",
                log.path.display()
            ),
            Some(_) => {}
            None => chosen = Some((m.clone(), log.path.display().to_string())),
        }
    }
    chosen.map(|(m, _)| m).ok_or_else(|| {
        anyhow::anyhow!(
            "no machine: pass --fsm \"<machine>\" or give a log file whose first line is \
             `--fsm-config <id> <machine>`"
        )
    })
}

fn automode_import(args: AutomodeArgs) -> Result<i32> {
    let mut logs = Vec::with_capacity(args.files.len());
    for path in &args.files {
        let text = automode::read_text(path)?;
        logs.push(automode::parse(path, &text)?);
    }
    let machine = machine_of(args.fsm.as_deref(), &logs)?;
    let mut runs = Vec::new();
    let mut activity = Activity::default();
    for log in &logs {
        for run in log.check(&machine)? {
            runs.push(ImportedRun {
                source: log.path.clone(),
                score: run.score,
                seed: run.seed,
                robots: run.robots,
            });
        }
        activity.add(log, machine.len());
    }
    let how = Provenance {
        format: "automode",
        mission: args.mission.clone(),
        control_period_ms: pfsm_shared::robot::CONTROL_PERIOD_MS,
    };
    import::write(&args.out, &machine, &runs, &how)?;
    print!("{}", summary(&machine, &runs, &activity, &args.out));
    Ok(0)
}

/// What was imported: runs, episodes, mean score, and per state its share of ticks and its
/// firings (counted as the analyzer counts them).
pub fn summary(
    machine: &Machine,
    runs: &[ImportedRun],
    activity: &Activity,
    out: &std::path::Path,
) -> String {
    let episodes: usize = runs.iter().map(|r| r.robots.len()).sum();
    let mean = runs.iter().map(|r| r.score).sum::<f64>() / runs.len() as f64;
    let mut s = String::new();
    let _ = writeln!(s, "machine   {machine}");
    let _ = writeln!(
        s,
        "imported  {} runs, {episodes} episodes, mean score {mean:.4} into {}",
        runs.len(),
        out.display()
    );
    let total: u64 = activity.ticks.iter().sum();
    for (state, (ticks, firings)) in activity.ticks.iter().zip(&activity.firings).enumerate() {
        let _ = writeln!(
            s,
            "state {state}   {ticks} ticks ({:.1} %), {firings} firings",
            100.0 * *ticks as f64 / total.max(1) as f64
        );
    }
    s
}
