//! The loop's output folder and its JSON report.
//!
//! ```text
//! OUT/improve.json              the report (`pfsm improve --json` prints the same object)
//! OUT/best.txt                  the final machine as an AutoMoDe string
//! OUT/path.csv                  the accepted machines, start first
//! OUT/neighbours.csv            every neighbour screened: estimate, interval, simulated, score
//! OUT/machines/m000/machine.txt a simulated machine (m000 is the start when it was simulated)
//! OUT/machines/m000/run-000000.bin   its runs' dumps, named by run number
//! ```
//!
//! Every file is a function of the outcome alone (no times, no thread count).

use std::fs;
use std::path::Path;

use serde_json::{json, Value};

use super::search::Outcome;
use super::ImproveError;
use crate::csv_text::CsvText;

pub const REPORT: &str = "improve.json";
pub const BEST: &str = "best.txt";
pub const PATH: &str = "path.csv";
pub const NEIGHBOURS: &str = "neighbours.csv";

/// A number for the CSV files, empty when absent.
fn num(x: Option<f64>) -> String {
    x.map_or(String::new(), |v| format!("{v}"))
}

/// The report: `best`, `best_mean`, `simulations`, `history` and the settings.
pub fn report(o: &Outcome) -> Value {
    let s = &o.settings;
    let best = o.best();
    json!({
        "best": best.machine.to_string(),
        "best_mean": best.mean,
        "simulations": o.simulations,
        "budget": s.budget,
        "screen": s.screen.name(),
        "seed": s.seed,
        "runs_per_machine": s.runs,
        "top_runs": s.top_runs(),
        "k": s.k,
        "beyond_promising": s.beyond_promising,
        "reference_runs": s.reference_runs,
        "alpha": s.alpha,
        "robots": s.config.mission.robots,
        "steps": s.config.mission.steps,
        "stop": o.stop.name(),
        "start": o.history[0].machine.to_string(),
        "start_mean": o.history[0].mean,
        "simulated_machines": o.simulated.len(),
        "screened_neighbours": o.neighbours.len(),
        "history": o.history.iter().map(|h| json!({
            "iteration": h.iteration,
            "change": h.change.map(|c| c.to_string()),
            "kind": h.change.map(|c| c.kind()),
            "machine": h.machine.to_string(),
            "mean": h.mean,
            "runs": h.runs,
            "simulations": h.simulations,
            "p_value": h.p_value,
        })).collect::<Vec<_>>(),
    })
}

/// Writes the report, the final machine, the path and the neighbours into `dir` (the dumps are
/// written by the loop as it simulates).
pub fn write(dir: &Path, o: &Outcome) -> Result<(), ImproveError> {
    let put = |name: &str, text: String| {
        let path = dir.join(name);
        fs::write(&path, text).map_err(|why| ImproveError::Write { path, why })
    };
    fs::create_dir_all(dir).map_err(|why| ImproveError::Write {
        path: dir.to_path_buf(),
        why,
    })?;
    let mut text = serde_json::to_string_pretty(&report(o)).expect("JSON of plain values");
    text.push('\n');
    put(REPORT, text)?;
    put(BEST, format!("{}\n", o.best().machine))?;

    let mut path = CsvText::new([
        "iteration",
        "change",
        "mean",
        "runs",
        "simulations",
        "p_value",
        "machine",
    ]);
    for h in &o.history {
        path.row([
            h.iteration.to_string(),
            h.change.map_or(String::new(), |c| c.to_string()),
            format!("{}", h.mean),
            h.runs.to_string(),
            h.simulations.to_string(),
            num(h.p_value),
            h.machine.to_string(),
        ]);
    }
    put(PATH, path.into_string())?;

    let mut table = CsvText::new([
        "iteration",
        "neighbour",
        "kind",
        "change",
        "estimate",
        "no_estimate",
        "gain",
        "interval_lower",
        "interval_upper",
        "rank",
        "simulated",
        "mean",
        "p_value",
        "accepted",
        "machine",
    ]);
    for n in &o.neighbours {
        let (estimate, why) = match &n.estimate {
            Some(Ok(v)) => (format!("{v}"), String::new()),
            Some(Err(why)) => (String::new(), why.clone()),
            None => (String::new(), String::new()),
        };
        table.row([
            n.iteration.to_string(),
            n.neighbour.to_string(),
            n.change.kind().to_string(),
            n.change.to_string(),
            estimate,
            why,
            num(n.gain),
            num(n.interval.map(|i| i.0)),
            num(n.interval.map(|i| i.1)),
            n.rank.map_or(String::new(), |r| r.to_string()),
            n.simulated
                .map_or(String::new(), |i| o.simulated[i].dir.clone()),
            num(n.mean),
            num(n.p_value),
            n.accepted.to_string(),
            n.machine.to_string(),
        ]);
    }
    put(NEIGHBOURS, table.into_string())
}
