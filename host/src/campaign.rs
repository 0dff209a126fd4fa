//! Simulation campaigns: many swarm runs of one or more machines, in parallel, each written as a
//! dump in the trace frame format, with a manifest listing machines, seeds, scores and files.
//!
//! Run `i` (0-based) of machine `m` is run number `m · runs + i`, seeded `seed + i` (wrapping): every
//! machine meets the same arenas, placements and noise (common random numbers). A run depends on
//! nothing but its machine, configuration, number and seed, so the results and files are the same
//! whatever the number of threads.

use std::fs;
use std::io::Write as _;
use std::path::{Path, PathBuf};

use pfsm_shared::Machine;
use rayon::prelude::*;
use serde::Serialize;

use crate::manifest::{FaultRates, MachineEntry, Manifest, RunEntry};
use sim_hal::{Mode, RunConfig};

/// Why a campaign could not run or write its files.
#[derive(Debug, thiserror::Error)]
pub enum CampaignError {
    #[error("no machine to simulate")]
    NoMachine,
    #[error("--runs must be at least 1")]
    NoRuns,
    #[error("{total} runs: at most {} fit the run numbers", u32::MAX)]
    TooManyRuns { total: u64 },
    #[error("cannot create output directory {}", dir.display())]
    CreateDir {
        dir: PathBuf,
        #[source]
        source: std::io::Error,
    },
    #[error("cannot start the worker threads")]
    Threads(#[source] rayon::ThreadPoolBuildError),
    /// The simulator refused run `run`.
    #[error("run {run} (machine {machine}, seed {seed})")]
    Run {
        run: u32,
        machine: usize,
        seed: u64,
        #[source]
        source: sim_hal::RunError,
    },
    #[error("cannot write {}", path.display())]
    Write {
        path: PathBuf,
        #[source]
        source: std::io::Error,
    },
    #[error("cannot encode the manifest")]
    Encode(#[source] serde_json::Error),
}

/// A campaign to run.
#[derive(Clone, Debug)]
pub struct Campaign {
    pub machines: Vec<Machine>,
    /// Runs per machine.
    pub runs: u32,
    /// Seed of each machine's first run.
    pub seed: u64,
    pub config: RunConfig,
}

/// One run's result.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct RunResult {
    pub run: u32,
    pub machine: usize,
    pub seed: u64,
    pub score: f64,
    /// Robot-steps on which some device failed.
    pub faulted_steps: u64,
    /// Trace frames lost to full queues.
    pub dropped_frames: u64,
    /// The dump's file name inside the output directory, if one was written.
    pub file: Option<String>,
}

/// Score statistics of one machine.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, serde::Deserialize)]
pub struct Summary {
    pub runs: usize,
    pub mean: f64,
    /// Sample standard deviation (0 for a single run).
    pub sd: f64,
    pub min: f64,
    pub median: f64,
    pub max: f64,
}

/// Statistics of `scores` (at least one).
pub fn summarise(scores: &[f64]) -> Summary {
    let n = scores.len();
    let mean = scores.iter().sum::<f64>() / n as f64;
    let sd = if n > 1 {
        (scores.iter().map(|s| (s - mean) * (s - mean)).sum::<f64>() / (n - 1) as f64).sqrt()
    } else {
        0.0
    };
    let mut sorted = scores.to_vec();
    sorted.sort_by(f64::total_cmp);
    let median = if n % 2 == 1 {
        sorted[n / 2]
    } else {
        0.5 * (sorted[n / 2 - 1] + sorted[n / 2])
    };
    Summary {
        runs: n,
        mean,
        sd,
        min: sorted[0],
        median,
        max: sorted[n - 1],
    }
}

/// The dump file name of run number `run`.
pub fn dump_name(run: u32) -> String {
    format!("run-{run:06}.bin")
}

/// Name of the manifest inside the output directory.
pub const MANIFEST: &str = "manifest.json";

impl Campaign {
    /// Run number and seed of run `i` of machine `m`.
    pub fn run_id(&self, m: usize, i: u32) -> (u32, u64) {
        (m as u32 * self.runs + i, self.seed.wrapping_add(i as u64))
    }

    /// Runs every run on `jobs` threads (0 = one per core); writes the dumps and the manifest
    /// into `out` if given; calls `progress` after each run. Results are in run-number order.
    pub fn run(
        &self,
        jobs: usize,
        out: Option<&Path>,
        progress: &(dyn Fn() + Sync),
    ) -> Result<Vec<RunResult>, CampaignError> {
        if self.machines.is_empty() {
            return Err(CampaignError::NoMachine);
        }
        if self.runs == 0 {
            return Err(CampaignError::NoRuns);
        }
        let total = self.machines.len() as u64 * self.runs as u64;
        if total > u32::MAX as u64 {
            return Err(CampaignError::TooManyRuns { total });
        }
        if let Some(dir) = out {
            fs::create_dir_all(dir).map_err(|source| CampaignError::CreateDir {
                dir: dir.to_owned(),
                source,
            })?;
        }
        let work: Vec<(usize, u32)> = (0..self.machines.len())
            .flat_map(|m| (0..self.runs).map(move |i| (m, i)))
            .collect();
        let pool = rayon::ThreadPoolBuilder::new()
            .num_threads(jobs)
            .build()
            .map_err(CampaignError::Threads)?;
        let results: Result<Vec<RunResult>, CampaignError> = pool.install(|| {
            work.par_iter()
                .map(|&(m, i)| {
                    let r = self.one(m, i, out);
                    progress();
                    r
                })
                .collect()
        });
        let results = results?;
        if let Some(dir) = out {
            self.write_manifest(dir, &results)?;
        }
        Ok(results)
    }

    fn one(&self, m: usize, i: u32, out: Option<&Path>) -> Result<RunResult, CampaignError> {
        let (run, seed) = self.run_id(m, i);
        let outcome =
            sim_hal::run(&self.machines[m], &self.config, run, seed).map_err(|source| {
                CampaignError::Run {
                    run,
                    machine: m,
                    seed,
                    source,
                }
            })?;
        let file = match out {
            Some(dir) => {
                let name = dump_name(run);
                let path = dir.join(&name);
                fs::write(&path, outcome.dump())
                    .map_err(|source| CampaignError::Write { path, source })?;
                Some(name)
            }
            None => None,
        };
        Ok(RunResult {
            run,
            machine: m,
            seed,
            score: outcome.score(),
            faulted_steps: outcome.robots.iter().map(|r| r.faulted_steps as u64).sum(),
            dropped_frames: outcome.robots.iter().map(|r| r.dropped_frames as u64).sum(),
            file,
        })
    }

    /// Per machine, the statistics of its scores.
    pub fn summaries(&self, results: &[RunResult]) -> Vec<Summary> {
        (0..self.machines.len())
            .map(|m| {
                let scores: Vec<f64> = results
                    .iter()
                    .filter(|r| r.machine == m)
                    .map(|r| r.score)
                    .collect();
                summarise(&scores)
            })
            .collect()
    }

    /// The manifest of the campaign's folder.
    pub fn manifest(&self, results: &[RunResult]) -> Manifest {
        let c = &self.config;
        let machines = self
            .machines
            .iter()
            .zip(self.summaries(results))
            .enumerate()
            .map(|(index, (machine, summary))| MachineEntry {
                index,
                machine: machine.to_string(),
                summary: Some(summary),
            })
            .collect();
        Manifest {
            mission: c.mission.kind.name().to_owned(),
            rab_range_m: Some(c.mission.rab_range),
            light_intensity: Some(c.mission.light.map_or(0.0, |l| l.intensity)),
            robots: c.mission.robots,
            steps: c.mission.steps,
            control_period_ms: pfsm_shared::robot::CONTROL_PERIOD_MS,
            mode: match c.mode {
                Mode::Firmware => "firmware",
                Mode::Direct => "direct",
            }
            .to_owned(),
            faults: Some(FaultRates {
                nack_chance: c.faults.bus.nack_chance,
                drop_chance: c.faults.bus.drop_chance,
                corrupt_chance: c.faults.bus.corrupt_chance,
                absent_ground: c.faults.absent_ground.clone(),
            }),
            seed: Some(self.seed),
            runs_per_machine: self.runs as usize,
            seed_rule: "run i of machine m: run number m*runs+i, seed = seed+i; robot r's controller seed = sim_hal::swarm::robot_seed(seed, r)".to_owned(),
            firings: None,
            sources: Vec::new(),
            machines,
            runs: results.iter().map(RunEntry::from).collect(),
        }
    }

    fn write_manifest(&self, dir: &Path, results: &[RunResult]) -> Result<PathBuf, CampaignError> {
        let path = dir.join(MANIFEST);
        let mut text =
            serde_json::to_string_pretty(&self.manifest(results)).map_err(CampaignError::Encode)?;
        text.push('\n');
        let written = fs::File::create(&path).and_then(|mut f| f.write_all(text.as_bytes()));
        written.map_err(|source| CampaignError::Write {
            path: path.clone(),
            source,
        })?;
        Ok(path)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn statistics() {
        let s = summarise(&[3.0, 1.0, 2.0, 10.0]);
        assert_eq!((s.runs, s.min, s.median, s.max), (4, 1.0, 2.5, 10.0));
        assert_eq!(s.mean, 4.0);
        assert!((s.sd - (50.0f64 / 3.0).sqrt()).abs() < 1e-12);
        let one = summarise(&[7.0]);
        assert_eq!((one.sd, one.median), (0.0, 7.0));
    }
}
