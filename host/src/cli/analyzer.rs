//! The analyzer port's rows in `pfsm estimate`'s text (its JSON rows: `super::json`), kept apart from the project's
//! estimators: its numbers are the original script's, with its model and quirks.

use std::fmt::Write as _;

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
