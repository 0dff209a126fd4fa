//! `pfsm prune`: every machine obtained by removing one state, ranked by estimated score.

use std::fmt::Write as _;

use anyhow::Result;
use serde::Serialize;

use super::estimate::{load, score_line, write_data, DataArgs};
use super::json::{DataReport, ScoreReport, UnsupportedReport};
use super::named;
use crate::estimate::{prune, Likelihood};
use crate::estimator::Estimator;

/// `pfsm prune --json`: the data read and every removal, best first.
#[derive(Debug, Serialize)]
pub struct PruneReport {
    #[serde(flatten)]
    pub data: DataReport,
    /// The estimator that ranks the removals.
    pub estimator: &'static str,
    /// The likelihood the estimates use (`analyzer` for the analyzer's forms).
    pub likelihood: &'static str,
    pub removals: Vec<RemovalReport>,
}

/// One single-state removal.
#[derive(Debug, Serialize)]
pub struct RemovalReport {
    /// 1 for the best estimated score.
    pub rank: usize,
    /// The behaviour state removed.
    pub removed_state: u8,
    /// The machine without it (AutoMoDe string).
    pub target: String,
    pub supported: bool,
    /// Absent when supported.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub unsupported: Option<UnsupportedReport>,
    /// Every estimator's score of the removal.
    pub estimates: Vec<ScoreReport>,
}

/// Rank every single-state removal of the machine that ran by its estimated swarm score.
#[derive(Debug, clap::Args)]
pub struct PruneArgs {
    #[command(flatten)]
    pub data: DataArgs,
    /// The estimator that ranks the removals (default: the one the reproduction found right
    /// most often, see docs/estimators.md). The analyzer's forms (`wis-analyzer`,
    /// `pwis-analyzer`) imply `--likelihood analyzer`.
    #[arg(long, value_parser = named::<Estimator>(&Estimator::NAMES), default_value_t = Estimator::BEST)]
    pub estimator: Estimator,
    /// How the probability of a logged action is computed.
    #[arg(long, value_parser = named::<Likelihood>(&Likelihood::NAMES), default_value_t = Likelihood::Exact)]
    pub likelihood: Likelihood,
}

/// Runs `pfsm prune`.
pub fn run(args: PruneArgs) -> Result<i32> {
    let data = load(&args.data)?;
    let evidence = crate::cli::estimate::evidence(&args.data, &data)?;
    let removals = prune(&evidence, args.likelihood, args.estimator);
    if args.data.json {
        let report = PruneReport {
            data: DataReport::new(&data),
            estimator: args.estimator.name(),
            likelihood: args
                .estimator
                .evaluated()
                .1
                .unwrap_or(args.likelihood)
                .name(),
            removals: removals
                .iter()
                .enumerate()
                .map(|(rank, r)| RemovalReport {
                    rank: rank + 1,
                    removed_state: r.state,
                    target: r.target.machine.to_string(),
                    supported: r.estimation.support.is_ok(),
                    unsupported: r
                        .estimation
                        .support
                        .as_ref()
                        .err()
                        .map(UnsupportedReport::new),
                    estimates: r
                        .estimation
                        .estimates
                        .iter()
                        .map(ScoreReport::new)
                        .collect(),
                })
                .collect(),
        };
        println!("{}", serde_json::to_string_pretty(&report)?);
        return Ok(0);
    }
    let mut out = String::new();
    write_data(&mut out, &data);
    let _ = writeln!(
        out,
        "likelihood {}; ranked by {}; naive (unmodified) {:.4}\n",
        args.likelihood, args.estimator, evidence.mean_score
    );
    if removals.is_empty() {
        let _ = writeln!(out, "a one-state machine has no state to remove");
    }
    let _ = writeln!(
        out,
        "{:<5} {:<8} {:<15} {:>12} {:>9} {:>8} {:>10}",
        "rank", "removed", "estimator", "score", "ESS", "nonzero", "max share"
    );
    for (rank, r) in removals.iter().enumerate() {
        let s = r.estimation.get(args.estimator);
        let _ = writeln!(out, "{:<5} S{:<7} {}", rank + 1, r.state, score_line(s));
        if let Err(why) = s.score {
            let _ = writeln!(out, "{:14} undefined: {why}", "");
        }
    }
    print!("{out}");
    Ok(0)
}
