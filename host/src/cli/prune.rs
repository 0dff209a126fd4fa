//! `pfsm prune`: every machine obtained by removing one state, ranked by estimated score.

use std::fmt::Write as _;

use anyhow::Result;
use serde_json::{json, Value};

use super::estimate::{
    data_json, load, score_json, score_line, unsupported_json, write_data, DataArgs,
};
use crate::estimate::{prune, Evidence, Likelihood, Method};

/// Rank every single-state removal of the machine that ran by its estimated swarm score.
#[derive(Debug, clap::Args)]
pub struct PruneArgs {
    #[command(flatten)]
    pub data: DataArgs,
    /// The estimator that ranks the removals (default: the one the reproduction found right
    /// most often, see docs/estimators.md).
    #[arg(long, value_enum, default_value_t = Method::BEST)]
    pub estimator: Method,
    /// How the probability of a logged action is computed.
    #[arg(long, value_enum, default_value_t = Likelihood::Exact)]
    pub likelihood: Likelihood,
}

/// Runs `pfsm prune`.
pub fn run(args: PruneArgs) -> Result<i32> {
    let data = load(&args.data)?;
    let evidence = Evidence::new(&data);
    let removals = prune(&evidence, args.likelihood, args.estimator);
    if args.data.json {
        let mut report = data_json(&data);
        report["estimator"] = json!(args.estimator.name());
        report["likelihood"] = json!(args.likelihood.name());
        report["removals"] = Value::Array(
            removals
                .iter()
                .enumerate()
                .map(|(rank, r)| {
                    let mut v = json!({
                        "rank": rank + 1,
                        "removed_state": r.state,
                        "target": r.target.machine.to_string(),
                    });
                    let e = &r.estimation;
                    v["supported"] = json!(e.support.is_ok());
                    if let Err(u) = &e.support {
                        v["unsupported"] = unsupported_json(u);
                    }
                    v["estimates"] = Value::Array(e.estimates.iter().map(score_json).collect());
                    v
                })
                .collect(),
        );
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
