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

use serde::Serialize;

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

/// The report (`improve.json`, `pfsm improve --json`): the final machine, the budget used, the
/// settings and the path of accepted machines. Fields in alphabetical order, the order the file
/// has always had.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Report {
    pub alpha: f64,
    /// Whether screening went on down the estimate ranking past the promising neighbours.
    pub beyond_promising: bool,
    /// The final machine's AutoMoDe string.
    pub best: String,
    /// Its mean score over its own runs.
    pub best_mean: f64,
    pub budget: u64,
    /// The accepted machines, start first.
    pub history: Vec<HistoryEntry>,
    pub k: usize,
    /// Runs added to an accepted machine's own.
    pub reference_runs: u32,
    pub robots: usize,
    pub runs_per_machine: u32,
    pub screen: &'static str,
    pub screened_neighbours: usize,
    pub seed: u64,
    pub simulated_machines: usize,
    /// Simulations used, every one counted.
    pub simulations: u64,
    pub start: String,
    pub start_mean: f64,
    pub steps: u32,
    /// Why the loop ended.
    pub stop: &'static str,
    /// Runs of each screening's first candidate.
    pub top_runs: u32,
}

/// One accepted machine of the path.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct HistoryEntry {
    /// The change from the previous machine (`null` for the start).
    pub change: Option<String>,
    pub iteration: usize,
    /// The change's kind (`null` for the start).
    pub kind: Option<&'static str>,
    pub machine: String,
    pub mean: f64,
    /// The acceptance test's p-value (`null` for the start).
    pub p_value: Option<f64>,
    pub runs: usize,
    /// Simulations spent when it became current.
    pub simulations: u64,
}

/// The report of an outcome.
pub fn report(o: &Outcome) -> Report {
    let s = &o.settings;
    let best = o.best();
    Report {
        alpha: s.alpha,
        beyond_promising: s.beyond_promising,
        best: best.machine.to_string(),
        best_mean: best.mean,
        budget: s.budget,
        history: o
            .history
            .iter()
            .map(|h| HistoryEntry {
                change: h.change.map(|c| c.to_string()),
                iteration: h.iteration,
                kind: h.change.map(|c| c.kind()),
                machine: h.machine.to_string(),
                mean: h.mean,
                p_value: h.p_value,
                runs: h.runs,
                simulations: h.simulations,
            })
            .collect(),
        k: s.k,
        reference_runs: s.reference_runs,
        robots: s.config.mission.robots,
        runs_per_machine: s.runs,
        screen: s.screen.name(),
        screened_neighbours: o.neighbours.len(),
        seed: s.seed,
        simulated_machines: o.simulated.len(),
        simulations: o.simulations,
        start: o.history[0].machine.to_string(),
        start_mean: o.history[0].mean,
        steps: s.config.mission.steps,
        stop: o.stop.name(),
        top_runs: s.top_runs(),
    }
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
