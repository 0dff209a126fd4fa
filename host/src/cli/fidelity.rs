//! `pfsm fidelity`: this simulator's scores of the machines in an ARGoS3 reference table, side
//! by side with ARGoS's, with Pearson's r and the distances in ARGoS standard deviations.

use std::path::PathBuf;

use anyhow::{bail, Result};
use clap::Args;
use sim_hal::RunConfig;

use crate::campaign::Campaign;
use crate::cli::mission::MissionChoice;
use crate::fidelity::{compare, read_references};

#[derive(Debug, Args)]
pub struct FidelityArgs {
    /// Reference table (tab-separated: name, argos_mean, argos_sd, fsm, optional mission), e.g.
    /// data/argos-reference/missions-120s.tsv.
    pub reference: PathBuf,
    /// The mission compared (rows of other missions are skipped; rows without a mission column
    /// are this mission's).
    #[command(flatten)]
    pub mission: MissionChoice,
    /// Runs per machine (ARGoS's reference used 30).
    #[arg(long, default_value_t = 30)]
    pub runs: u32,
    /// Seed of each machine's first run.
    #[arg(long, default_value_t = 1)]
    pub seed: u64,
    /// Worker threads (0 = one per core).
    #[arg(long, default_value_t = 0)]
    pub jobs: usize,
    /// Machine-readable result (JSON).
    #[arg(long)]
    pub json: bool,
}

pub fn run(args: FidelityArgs) -> Result<i32> {
    let kind = args.mission.mission.kind();
    let references: Vec<_> = read_references(&args.reference, kind)?
        .into_iter()
        .filter(|r| r.mission == kind)
        .collect();
    if references.is_empty() {
        bail!(
            "{}: no machine of the {kind} mission",
            args.reference.display()
        );
    }
    let campaign = Campaign {
        machines: references.iter().map(|r| r.machine.clone()).collect(),
        runs: args.runs,
        seed: args.seed,
        config: RunConfig::new(args.mission.mission.mission()),
    };
    let results = campaign.run(args.jobs, None, &|| ())?;
    let mut scores = vec![Vec::new(); references.len()];
    for r in results {
        scores[r.machine].push(r.score);
    }
    let fidelity = compare(kind, &references, &scores);
    if args.json {
        println!("{}", serde_json::to_string_pretty(&fidelity)?);
    } else {
        print!("{fidelity}");
    }
    Ok(0)
}
