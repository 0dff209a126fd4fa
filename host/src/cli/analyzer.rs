//! The analyzer port's rows in `pfsm estimate` (text and JSON), kept apart from the project's
//! estimators: its numbers are the original script's, with its model and quirks.

use std::fmt::Write as _;

use serde_json::{json, Value};

use crate::analyzer::{estimate_target, AnalyzerError, AnalyzerEstimate, Mode};
use crate::episode::Dataset;
use crate::estimate::Target;

/// The analyzer's estimate of the target.
pub fn estimate(
    data: &Dataset,
    target: &Target,
) -> Result<(Mode, AnalyzerEstimate), AnalyzerError> {
    estimate_target(data, &target.machine, target.removed)
}

/// The analyzer's block of the text report.
pub fn write(out: &mut String, result: &Result<(Mode, AnalyzerEstimate), AnalyzerError>) {
    let _ = writeln!(
        out,
        "\nanalyzer (Fed984/AutoMoDeFSMAnalysis, its model and quirks)"
    );
    match result {
        Ok((mode, e)) => {
            let _ = writeln!(
                out,
                "  {mode}; {} of {} episodes contribute; original {:.3}",
                e.useful, e.episodes, e.original
            );
            for (name, v) in e.named() {
                let _ = writeln!(out, "{name:<15} {v:>12.4}");
            }
        }
        Err(why) => {
            let _ = writeln!(out, "  no estimate: {why}");
        }
    }
}

/// Adds the analyzer's rows to the JSON report's `estimates` (same shape as the others) and its
/// details under `analyzer`.
pub fn add_json(report: &mut Value, result: &Result<(Mode, AnalyzerEstimate), AnalyzerError>) {
    let rows: Vec<Value> = match result {
        Ok((_, e)) => e
            .named()
            .iter()
            .map(|(name, v)| json!({ "estimator": name, "score": v, "diagnostics": null, "weakest_state": null }))
            .collect(),
        Err(why) => ["analyzer-wis", "analyzer-ois", "analyzer-pwis", "analyzer-pois"]
            .iter()
            .map(|name| json!({ "estimator": name, "score": { "undefined": why.to_string(), "unsupported": false }, "diagnostics": null, "weakest_state": null }))
            .collect(),
    };
    match report.get_mut("estimates").and_then(Value::as_array_mut) {
        Some(estimates) => estimates.extend(rows),
        None => report["estimates"] = Value::Array(rows),
    }
    report["analyzer"] = match result {
        Ok((mode, e)) => json!({
            "mode": mode.to_string(),
            "original": e.original,
            "useful_episodes": e.useful,
            "episodes": e.episodes,
            "state_values": e.values,
            "proportional_state_values": e.proportional_values,
            "wis_states": e.wis_states,
            "ois_states": e.ois_states,
            "pwis_states": e.pwis_states,
            "pois_states": e.pois_states,
        }),
        Err(why) => json!({ "undefined": why.to_string() }),
    };
}
