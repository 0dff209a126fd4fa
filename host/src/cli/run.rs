//! `pfsm run ...`: make run dumps from the dumps of real robots.

use std::path::PathBuf;

use anyhow::{bail, Context, Result};
use clap::{Args as ClapArgs, Subcommand};
use pfsm_shared::trace::RunRecord;

use crate::cli::mission::MissionArg;
use crate::dump;

#[derive(Debug, ClapArgs)]
pub struct Args {
    #[command(subcommand)]
    pub command: RunCommand,
}

#[derive(Debug, Subcommand)]
pub enum RunCommand {
    /// Join the dumps of one run's robots and the swarm's measured score into one run dump.
    Assemble {
        /// The swarm's score, as measured (e.g. objects delivered).
        #[arg(long)]
        score: f64,
        /// Run id to record (default: the run id in the robots' headers, which must agree).
        #[arg(long)]
        run: Option<u32>,
        /// The mission the run was measured on, recorded after the run record with the
        /// mission's arena settings, so that `estimate`, `values` and `prune` read the run as
        /// that mission's and refuse to mix it with another's.
        #[arg(long, value_enum, default_value_t = MissionArg::Foraging)]
        mission: MissionArg,
        /// The run dump to write.
        #[arg(long, short)]
        out: PathBuf,
        /// The robots' dumps.
        #[arg(required = true)]
        dumps: Vec<PathBuf>,
    },
}

pub fn run(args: Args) -> Result<i32> {
    match args.command {
        RunCommand::Assemble {
            score,
            run,
            mission,
            out,
            dumps,
        } => {
            if !score.is_finite() {
                bail!("--score must be a finite number");
            }
            let dumps: Vec<(PathBuf, Vec<u8>)> = dumps
                .into_iter()
                .map(|p| dump::read(&p).map(|b| (p, b)))
                .collect::<Result<_, _>>()?;
            let facts = dump::run_facts(&dumps, run)?;
            for warning in &facts.warnings {
                eprintln!("pfsm: warning: {warning}");
            }
            let record = RunRecord {
                run: facts.run,
                score,
                robots: facts.robots,
                steps: facts.steps,
            };
            let bytes = dump::assemble(&dumps, &record, &mission.mission().record())?;
            std::fs::write(&out, &bytes)
                .with_context(|| format!("cannot write {}", out.display()))?;
            eprintln!(
                "{}: run {} with {} robots, {} steps, score {score} ({})",
                out.display(),
                facts.run,
                facts.robots,
                facts.steps,
                mission.kind()
            );
            Ok(0)
        }
    }
}
