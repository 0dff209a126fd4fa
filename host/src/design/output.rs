//! A design's output folder: its result as files, and the run dumps filed by machine.
//!
//! ```text
//! OUT/design.json               mission, budget, seed, stop, final elites
//! OUT/elites.txt                the final elites as AutoMoDe strings, best first
//! OUT/iterations.jsonl          one line per iteration: budget, evaluations, elites and means
//! OUT/candidates.csv            every candidate: iteration, parent, runs, mean score, machine
//! OUT/convergence.svg           the best elite's mean score per iteration
//! OUT/evaluations.csv           every run: evaluation, candidate, iteration, seed, score, file
//! OUT/machines/c000123/machine.txt         candidate 123's machine
//! OUT/machines/c000123/run-000456.bin      the dump of evaluation 456 (a run of candidate 123)
//! ```
//!
//! Every file is a function of the design result alone (no times, no thread count), so the same
//! seed gives the same bytes. The dumps, written to `OUT/runs/` while the design runs
//! ([`super::simulated`]), are moved into their candidate's folder here.

use std::fmt::{self, Write as _};
use std::fs;
use std::io;
use std::path::{Path, PathBuf};

use serde::Serialize;
use sim_hal::{Mode, RunConfig};

use super::irace::{DesignResult, DesignSettings, DesignStop, IterationLog};
use super::simulated::{run_file, RUNS_DIR};

pub const DESIGN_JSON: &str = "design.json";
pub const ELITES: &str = "elites.txt";
pub const ITERATIONS: &str = "iterations.jsonl";
pub const CANDIDATES: &str = "candidates.csv";
/// The best elite's mean score per iteration, drawn.
pub const CONVERGENCE: &str = "convergence.svg";
pub const EVALUATIONS: &str = "evaluations.csv";
pub const MACHINES_DIR: &str = "machines";
pub const MACHINE_FILE: &str = "machine.txt";

/// Folder of candidate `candidate`, relative to the output folder.
pub fn candidate_dir(candidate: usize) -> String {
    format!("{MACHINES_DIR}/c{candidate:06}")
}

/// Path of evaluation `evaluation`'s dump (a run of `candidate`), relative to the output folder.
pub fn dump_path(candidate: usize, evaluation: u64) -> String {
    format!("{}/{}", candidate_dir(candidate), run_file(evaluation))
}

/// Why the output folder could not be prepared or written.
#[derive(Debug)]
pub enum OutputError {
    /// The folder already holds files: a design never mixes its files with others'.
    NotEmpty {
        path: PathBuf,
    },
    Io {
        path: PathBuf,
        source: io::Error,
    },
}

impl fmt::Display for OutputError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            OutputError::NotEmpty { path } => write!(
                f,
                "output folder {} is not empty (choose a new or empty folder)",
                path.display()
            ),
            OutputError::Io { path, source } => write!(f, "{}: {source}", path.display()),
        }
    }
}

impl std::error::Error for OutputError {
    fn source(&self) -> Option<&(dyn std::error::Error + 'static)> {
        match self {
            OutputError::Io { source, .. } => Some(source),
            OutputError::NotEmpty { .. } => None,
        }
    }
}

fn io_error(path: &Path) -> impl FnOnce(io::Error) -> OutputError + '_ {
    move |source| OutputError::Io {
        path: path.to_path_buf(),
        source,
    }
}

/// Creates `dir` if needed; fails if it exists and is not empty.
pub fn prepare(dir: &Path) -> Result<(), OutputError> {
    fs::create_dir_all(dir).map_err(io_error(dir))?;
    let mut entries = fs::read_dir(dir).map_err(io_error(dir))?;
    if entries.next().is_some() {
        return Err(OutputError::NotEmpty {
            path: dir.to_path_buf(),
        });
    }
    Ok(())
}

/// What the design was run on, for `design.json`.
#[derive(Clone, Debug)]
pub struct DesignInfo<'a> {
    /// Mission name (e.g. `foraging`).
    pub mission: &'a str,
    /// Search space name (e.g. `chocolate-6s`).
    pub space: &'a str,
    pub config: &'a RunConfig,
    pub settings: &'a DesignSettings,
    /// True if the runs' dumps were written (to `OUT/runs/`).
    pub dumps: bool,
}

/// An elite as the files list it.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct EliteEntry {
    pub candidate: usize,
    /// Its AutoMoDe string.
    pub machine: String,
    /// Mean score over its runs so far.
    pub mean_score: f64,
    pub runs: usize,
}

/// One line of `iterations.jsonl`: the iteration's log, its elites spelt out (machine, mean
/// score and runs so far) and the evaluations spent so far. Fields in alphabetical order, the
/// order the files have always had.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct IterationEntry {
    /// B_j.
    pub budget: u64,
    /// N_j, the elites included.
    pub candidates: usize,
    /// The elites after the race, best first.
    pub elites: Vec<EliteEntry>,
    /// Evaluations the race spent.
    pub evaluations: u64,
    /// Evaluations spent by the end of this iteration.
    pub evaluations_used: u64,
    pub iteration: usize,
    pub new_candidates: usize,
    /// `min-survivors`, `budget`, `no-elimination` or `instances-exhausted`.
    pub race_stop: &'static str,
    pub soft_restart: bool,
}

fn iteration_entry(result: &DesignResult, log: &IterationLog, used: u64) -> IterationEntry {
    let elites = log
        .elites
        .iter()
        .zip(&log.mean_scores)
        .map(|(&c, &mean_score)| EliteEntry {
            candidate: c,
            machine: result.candidates[c].machine.to_string(),
            mean_score,
            runs: result
                .runs_of(c)
                .filter(|r| r.iteration <= log.iteration)
                .count(),
        })
        .collect();
    IterationEntry {
        budget: log.budget,
        candidates: log.candidates,
        elites,
        evaluations: log.evaluations,
        evaluations_used: used,
        iteration: log.iteration,
        new_candidates: log.new_candidates,
        race_stop: log.race_stop.name(),
        soft_restart: log.soft_restart,
    }
}

/// The entries of `iterations.jsonl`, one per iteration.
pub fn iteration_log(result: &DesignResult) -> Vec<IterationEntry> {
    let mut used = 0;
    result
        .iterations
        .iter()
        .map(|log| {
            used += log.evaluations;
            iteration_entry(result, log, used)
        })
        .collect()
}

/// `design.json`: what the design ran on and its final elites. Fields in alphabetical order,
/// the order the file has always had.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct DesignSummary {
    pub budget: u64,
    /// Candidates sampled over the design, the first iteration's included.
    pub candidates: usize,
    pub control_period_ms: u16,
    /// True if every run's dump was kept.
    pub dumps: bool,
    /// The final elites, best first.
    pub elites: Vec<EliteEntry>,
    pub evaluations_used: u64,
    pub iterations: usize,
    pub mission: String,
    /// `firmware` or `direct`.
    pub mode: &'static str,
    /// The mutation rate of the sampling, if not irace's (absent: irace's sampling).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub mutation: Option<f64>,
    pub robots: usize,
    /// How a run's seeds follow from its evaluation, in words.
    pub run_rule: &'static str,
    pub seed: u64,
    pub space: String,
    pub steps: u32,
    pub stop: DesignStop,
}

/// `design.json`.
pub fn summary(result: &DesignResult, info: &DesignInfo<'_>) -> DesignSummary {
    let c = info.config;
    let elites = result
        .elites
        .iter()
        .map(|e| EliteEntry {
            candidate: e.candidate,
            machine: e.machine.to_string(),
            mean_score: e.mean_score,
            runs: e.evaluations,
        })
        .collect();
    DesignSummary {
        budget: info.settings.budget,
        candidates: result.candidates.len(),
        control_period_ms: pfsm_shared::robot::CONTROL_PERIOD_MS,
        dumps: info.dumps,
        elites,
        evaluations_used: result.evaluations_used,
        iterations: result.iterations.len(),
        mission: info.mission.to_owned(),
        mode: match c.mode {
            Mode::Firmware => "firmware",
            Mode::Direct => "direct",
        },
        mutation: info.settings.mutation,
        robots: c.mission.robots,
        run_rule: "evaluation e is run number e, seeded with its instance's seed; robot r's controller seed = sim_hal::swarm::robot_seed(seed, r)",
        seed: info.settings.seed,
        space: info.space.to_owned(),
        steps: c.mission.steps,
        stop: result.stop,
    }
}

fn write_file(path: &Path, text: &str) -> Result<(), OutputError> {
    write_bytes(path, text.as_bytes())
}

fn write_bytes(path: &Path, bytes: &[u8]) -> Result<(), OutputError> {
    fs::write(path, bytes).map_err(io_error(path))
}

/// Columns of `candidates.csv`.
pub const CANDIDATES_HEADER: [&str; 7] = [
    "candidate",
    "iteration",
    "parent",
    "runs",
    "mean_score",
    "elite_rank",
    "machine",
];

/// Columns of `evaluations.csv`.
pub const EVALUATIONS_HEADER: [&str; 6] = [
    "evaluation",
    "candidate",
    "iteration",
    "seed",
    "score",
    "file",
];

/// A CSV table (RFC 4180: a field holding a comma, a quote or a line break is quoted, its
/// quotes doubled), so any field reads back as written.
pub fn csv_table(
    header: &[&str],
    rows: impl IntoIterator<Item = Vec<String>>,
) -> Result<Vec<u8>, io::Error> {
    let mut writer = csv::Writer::from_writer(Vec::new());
    writer.write_record(header).map_err(io::Error::other)?;
    for row in rows {
        writer.write_record(&row).map_err(io::Error::other)?;
    }
    writer
        .into_inner()
        .map_err(|e| io::Error::other(e.to_string()))
}

/// Writes the design's files into `dir` and, if dumps were written, files them by candidate.
pub fn write(dir: &Path, result: &DesignResult, info: &DesignInfo<'_>) -> Result<(), OutputError> {
    let mut text =
        serde_json::to_string_pretty(&summary(result, info)).expect("the summary is plain data");
    text.push('\n');
    write_file(&dir.join(DESIGN_JSON), &text)?;

    let mut elites = String::new();
    for e in &result.elites {
        let _ = writeln!(elites, "{}", e.machine);
    }
    write_file(&dir.join(ELITES), &elites)?;

    let mut lines = String::new();
    for entry in iteration_log(result) {
        let line = serde_json::to_string(&entry).expect("iteration entries are plain data");
        let _ = writeln!(lines, "{line}");
    }
    write_file(&dir.join(ITERATIONS), &lines)?;

    // The best elite's mean score after each iteration.
    let points: Vec<(u32, f64)> = result
        .iterations
        .iter()
        .enumerate()
        .filter_map(|(i, it)| {
            let best = it
                .mean_scores
                .iter()
                .copied()
                .fold(f64::NEG_INFINITY, f64::max);
            best.is_finite().then_some((i as u32 + 1, best))
        })
        .collect();
    let svg = crate::report::convergence_plot(&points)
        .to_svg()
        .map_err(|e| OutputError::Io {
            path: dir.join(CONVERGENCE),
            source: io::Error::other(e.to_string()),
        })?;
    write_file(&dir.join(CONVERGENCE), &svg)?;

    // One pass over the runs: each candidate's count and sum (a scan per candidate would be
    // quadratic in the budget).
    let mut runs = vec![(0usize, 0.0f64); result.candidates.len()];
    for r in &result.evaluations {
        runs[r.candidate].0 += 1;
        runs[r.candidate].1 += r.score;
    }
    let candidates = result.candidates.iter().enumerate().map(|(i, c)| {
        let (count, sum) = runs[i];
        let mean = if count == 0 {
            String::new()
        } else {
            (sum / count as f64).to_string()
        };
        let rank = result
            .elites
            .iter()
            .position(|e| e.candidate == i)
            .map_or(String::new(), |r| (r + 1).to_string());
        vec![
            i.to_string(),
            c.iteration.to_string(),
            c.parent.map_or(String::new(), |p| p.to_string()),
            count.to_string(),
            mean,
            rank,
            c.machine.to_string(),
        ]
    });
    let path = dir.join(CANDIDATES);
    let text = csv_table(&CANDIDATES_HEADER, candidates).map_err(io_error(&path))?;
    write_bytes(&path, &text)?;

    let evaluations = result.evaluations.iter().map(|r| {
        let file = if info.dumps {
            dump_path(r.candidate, r.evaluation)
        } else {
            String::new()
        };
        vec![
            r.evaluation.to_string(),
            r.candidate.to_string(),
            r.iteration.to_string(),
            r.instance.to_string(),
            r.score.to_string(),
            file,
        ]
    });
    let path = dir.join(EVALUATIONS);
    let text = csv_table(&EVALUATIONS_HEADER, evaluations).map_err(io_error(&path))?;
    write_bytes(&path, &text)?;

    for (i, c) in result.candidates.iter().enumerate() {
        let folder = dir.join(candidate_dir(i));
        fs::create_dir_all(&folder).map_err(io_error(&folder))?;
        write_file(&folder.join(MACHINE_FILE), &format!("{}\n", c.machine))?;
    }
    if info.dumps {
        let runs = dir.join(RUNS_DIR);
        for r in &result.evaluations {
            let from = runs.join(run_file(r.evaluation));
            fs::rename(&from, dir.join(dump_path(r.candidate, r.evaluation)))
                .map_err(io_error(&from))?;
        }
        // Empty now: every dump belonged to a recorded evaluation.
        fs::remove_dir(&runs).map_err(io_error(&runs))?;
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn csv_fields_with_quotes_commas_and_line_breaks_read_back_as_written() {
        let rows = vec![
            vec!["plain".to_string(), "1.5".to_string(), String::new()],
            vec![
                "a, b".to_string(),
                "say \"hi\"".to_string(),
                "two\nlines\r\nthree".to_string(),
            ],
            vec![
                "--nstates 1 --s0 1".to_string(),
                "\"".to_string(),
                ",".to_string(),
            ],
        ];
        let bytes = csv_table(&["x", "y", "z"], rows.clone()).unwrap();
        let text = String::from_utf8(bytes.clone()).unwrap();
        assert!(
            text.starts_with("x,y,z\nplain,1.5,\n\"a, b\",\"say \"\"hi\"\"\","),
            "{text}"
        );
        let mut reader = csv::Reader::from_reader(bytes.as_slice());
        assert_eq!(reader.headers().unwrap(), vec!["x", "y", "z"]);
        let back: Vec<Vec<String>> = reader
            .records()
            .map(|r| r.unwrap().iter().map(str::to_string).collect())
            .collect();
        assert_eq!(back, rows);
    }
}
