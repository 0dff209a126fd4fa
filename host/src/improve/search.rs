//! The improvement loop: screen the current machine's neighbourhood, simulate the candidates one
//! at a time (best first), accept the first whose runs beat the current machine's, repeat.
//!
//! Budget: every simulated run counts, the current machine's first runs too when no dumps are
//! given. A neighbour is simulated only if all its runs fit in what is left, and nothing else
//! spends simulations, so the loop never exceeds the budget. Nothing the loop decides depends
//! on the budget, only when it stops: the run with budget B is the first B simulations of the
//! run with any larger budget (the comparison bench uses this).
//!
//! The loop ends when the budget cannot pay for another neighbour, or when the current machine
//! has no candidate left: under `ope`, its k best-ranked neighbours (or, with
//! `beyond_promising` off, its promising ones) were simulated and none was accepted; under
//! `random`, k random neighbours failed. A machine already simulated (or already current) is never simulated again.
//!
//! Seeds: the loop's j-th simulated run (j = 0, 1, … over the whole loop) has run number j and
//! seed [`run_seed`]`(seed, j)`, so every run meets a different arena draw; the neighbourhood of
//! the i-th current machine is drawn from `seed` and i. Runs of one machine go to the rayon pool
//! in parallel; the results are collected in run order, so `jobs` never changes a result.

use std::fs;
use std::path::{Path, PathBuf};

use pfsm_shared::Machine;
use rayon::prelude::*;
use sim_hal::RunConfig;

use super::acceptance::{verdict, ALPHA};
use super::neighbourhood::{neighbourhood, Change};
use super::screening::{interval, screen, Screen};
use super::ImproveError;
use crate::design::{Space, SpaceConfig};
use crate::episode::{Dataset, DatasetBuilder};
use crate::estimate::{Evidence, IntervalSettings};

/// How the loop runs.
#[derive(Clone, Debug, PartialEq)]
pub struct Settings {
    /// Simulated runs the loop may spend in all.
    pub budget: u64,
    pub seed: u64,
    /// Runs per simulated machine.
    pub runs: u32,
    /// Runs of each screening's first candidate (its best guess under `ope`; `None`: `runs`):
    /// more runs give its acceptance test more power where an improvement is likeliest.
    pub top_runs: Option<u32>,
    /// Most neighbours simulated per current machine.
    pub k: usize,
    pub screen: Screen,
    /// Under `ope`, go on down the estimate ranking once the promising neighbours are
    /// exhausted (up to k), instead of stopping.
    pub beyond_promising: bool,
    /// Runs added to an accepted machine's own as soon as it is accepted: its winning runs
    /// are by selection its luckier ones, and every later test is against them; more (and
    /// unselected) runs make those tests fairer and stronger, and the estimates' data larger.
    pub reference_runs: u32,
    /// Level of the acceptance test.
    pub alpha: f64,
    pub config: RunConfig,
    /// Worker threads (0 = one per core).
    pub jobs: usize,
    /// Bootstrap intervals of the simulated neighbours' estimates (`None`: none computed).
    pub interval: Option<IntervalSettings>,
}

impl Settings {
    /// Defaults: 10 runs per machine (the first candidate too), k = 20, `ope` (beyond the
    /// promising neighbours), α = 0.05, intervals of 200 resamples.
    pub fn new(budget: u64, seed: u64, config: RunConfig) -> Settings {
        Settings {
            budget,
            seed,
            runs: 10,
            top_runs: None,
            k: 20,
            screen: Screen::Ope,
            beyond_promising: true,
            reference_runs: 0,
            alpha: ALPHA,
            config,
            jobs: 0,
            interval: Some(IntervalSettings {
                resamples: 200,
                level: 0.95,
                seed: 1,
                ..Default::default()
            }),
        }
    }
}

impl Settings {
    /// Runs of each screening's first candidate.
    pub fn top_runs(&self) -> u32 {
        self.top_runs.unwrap_or(self.runs)
    }
}

/// One simulated machine.
#[derive(Clone, Debug, PartialEq)]
pub struct Simulated {
    /// 0 for the start machine when the loop simulates it, then 1, 2, … in simulation order.
    pub index: usize,
    pub machine: Machine,
    /// Per run: run number, seed, score.
    pub runs: Vec<(u32, u64, f64)>,
    /// Its folder under the output folder (`machines/m000`), where its dumps are.
    pub dir: String,
}

impl Simulated {
    pub fn scores(&self) -> Vec<f64> {
        self.runs.iter().map(|r| r.2).collect()
    }

    pub fn mean(&self) -> f64 {
        mean(&self.scores())
    }
}

/// One neighbour as screened, and what its simulation said.
#[derive(Clone, Debug, PartialEq)]
pub struct NeighbourRecord {
    /// Which current machine (0 = the start).
    pub iteration: usize,
    /// Position in that machine's neighbourhood.
    pub neighbour: usize,
    pub change: Change,
    pub machine: Machine,
    /// The estimated score, or why there is none (`None` under random screening).
    pub estimate: Option<Result<f64, String>>,
    pub gain: Option<f64>,
    pub interval: Option<(f64, f64)>,
    /// Position among the candidates, if one.
    pub rank: Option<usize>,
    /// Index into [`Outcome::simulated`], if simulated.
    pub simulated: Option<usize>,
    pub mean: Option<f64>,
    pub p_value: Option<f64>,
    pub accepted: bool,
}

/// One machine of the accepted path.
#[derive(Clone, Debug, PartialEq)]
pub struct Step {
    pub iteration: usize,
    pub machine: Machine,
    /// The change from the previous machine (`None` for the start).
    pub change: Option<Change>,
    /// Mean score over its own runs.
    pub mean: f64,
    pub runs: usize,
    /// Simulations spent when it became current.
    pub simulations: u64,
    pub p_value: Option<f64>,
}

/// Why the loop ended.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Stop {
    /// What is left of the budget cannot pay for a neighbour's runs.
    Budget,
    /// The current machine has no candidate left.
    NoCandidate,
}

impl Stop {
    pub fn name(self) -> &'static str {
        match self {
            Stop::Budget => "budget",
            Stop::NoCandidate => "no-candidate",
        }
    }
}

/// What the loop did.
#[derive(Clone, Debug, PartialEq)]
pub struct Outcome {
    pub settings: Settings,
    /// The accepted path, start first; the last is the final machine.
    pub history: Vec<Step>,
    pub neighbours: Vec<NeighbourRecord>,
    pub simulated: Vec<Simulated>,
    pub simulations: u64,
    pub stop: Stop,
}

impl Outcome {
    /// The final machine.
    pub fn best(&self) -> &Step {
        self.history.last().expect("the history holds the start")
    }
}

/// What the loop reports as it goes.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Progress {
    /// A current machine's neighbourhood was screened.
    Screened {
        iteration: usize,
        neighbours: usize,
        candidates: usize,
    },
    /// A machine's runs were simulated.
    Simulated { simulations: u64, budget: u64 },
    /// A neighbour was accepted.
    Accepted { iteration: usize, mean: f64 },
}

/// Seed of the loop's `j`-th simulated run.
pub fn run_seed(seed: u64, j: u64) -> u64 {
    splitmix64(splitmix64(seed) ^ j)
}

fn splitmix64(x: u64) -> u64 {
    let mut z = x.wrapping_add(0x9E37_79B9_7F4A_7C15);
    z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
    z ^ (z >> 31)
}

fn mean(x: &[f64]) -> f64 {
    x.iter().sum::<f64>() / x.len() as f64
}

/// Checks everything that can be checked before a simulation: the settings, the start machine
/// (in the Chocolate-6S space), the dumps (of the start machine), the budget.
pub fn check(
    start: &Machine,
    data: Option<&Dataset>,
    settings: &Settings,
) -> Result<(), ImproveError> {
    if settings.runs < 2 {
        return Err(ImproveError::Settings(format!(
            "--runs {}: the acceptance test needs at least 2 runs per machine",
            settings.runs
        )));
    }
    if settings.top_runs() < settings.runs {
        return Err(ImproveError::Settings(format!(
            "--top-runs {}: fewer than --runs {}",
            settings.top_runs(),
            settings.runs
        )));
    }
    if settings.k == 0 {
        return Err(ImproveError::Settings(
            "--k 0: at least one neighbour must be simulated per machine".into(),
        ));
    }
    if !(settings.alpha > 0.0 && settings.alpha < 1.0) {
        return Err(ImproveError::Settings(format!(
            "--alpha {}: not between 0 and 1",
            settings.alpha
        )));
    }
    let space = Space::new(SpaceConfig::CHOCOLATE_6S).expect("the Chocolate-6S space is valid");
    space
        .configuration(start)
        .map_err(ImproveError::OutsideSpace)?;
    if let Some(d) = data {
        if d.runs.len() < 2 {
            return Err(ImproveError::TooFewDumpRuns { runs: d.runs.len() });
        }
        if d.machine != *start {
            return Err(ImproveError::OtherMachine {
                fsm: start.to_string(),
                dumps: d.machine.to_string(),
            });
        }
    }
    let runs = u64::from(settings.runs);
    // The first neighbour simulated is a screening's first candidate.
    let top = u64::from(settings.top_runs());
    let needed = if data.is_some() { top } else { runs + top };
    if settings.budget < needed {
        let what = if data.is_some() {
            format!("one neighbour's {top} runs")
        } else {
            format!("the start machine's {runs} runs and one neighbour's {top}")
        };
        return Err(ImproveError::BudgetTooSmall {
            budget: settings.budget,
            needed,
            what,
        });
    }
    Ok(())
}

/// Runs the loop from `start`, on the given dumps of it (`data`) or on runs of it simulated
/// first. Dumps of simulated machines go under `out/machines/` if `out` is given.
pub fn improve(
    start: &Machine,
    data: Option<Dataset>,
    settings: &Settings,
    out: Option<&Path>,
    progress: &(dyn Fn(Progress) + Sync),
) -> Result<Outcome, ImproveError> {
    check(start, data.as_ref(), settings)?;
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(settings.jobs)
        .build()
        .map_err(|e| ImproveError::Threads(e.to_string()))?;
    pool.install(|| Loop::new(settings, out).run(start, data, progress))
}

/// The loop's state.
struct Loop<'a> {
    settings: &'a Settings,
    out: Option<&'a Path>,
    simulations: u64,
    simulated: Vec<Simulated>,
    neighbours: Vec<NeighbourRecord>,
    /// Every machine simulated or current so far, as strings.
    seen: Vec<String>,
    /// The dumps of the machine simulated last, for [`Loop::simulate_more`].
    dumps: Vec<(PathBuf, Vec<u8>)>,
}

impl<'a> Loop<'a> {
    fn new(settings: &'a Settings, out: Option<&'a Path>) -> Self {
        Loop {
            settings,
            out,
            simulations: 0,
            simulated: Vec::new(),
            neighbours: Vec::new(),
            seen: Vec::new(),
            dumps: Vec::new(),
        }
    }

    fn run(
        mut self,
        start: &Machine,
        data: Option<Dataset>,
        progress: &(dyn Fn(Progress) + Sync),
    ) -> Result<Outcome, ImproveError> {
        let s = self.settings;
        let (mut data, mut scores) = match data {
            Some(d) => {
                let scores: Vec<f64> = d.runs.iter().map(|r| r.score).collect();
                (d, scores)
            }
            None => {
                let (d, i) = self.simulate(start, s.runs)?;
                progress(Progress::Simulated {
                    simulations: self.simulations,
                    budget: s.budget,
                });
                (d, self.simulated[i].scores())
            }
        };
        self.seen.push(start.to_string());
        let mut history = vec![Step {
            iteration: 0,
            machine: start.clone(),
            change: None,
            mean: mean(&scores),
            runs: scores.len(),
            simulations: self.simulations,
            p_value: None,
        }];
        let mut current = start.clone();
        let stop = 'outer: loop {
            let iteration = history.len() - 1;
            if self.simulations + u64::from(s.top_runs()) > s.budget {
                break Stop::Budget;
            }
            let evidence = Evidence::new(&data);
            let mut neighbours = neighbourhood(&current, splitmix64(s.seed ^ iteration as u64));
            neighbours.retain(|n| !self.seen.contains(&n.machine.to_string()));
            let screening = screen(
                &evidence,
                &neighbours,
                s.screen,
                s.k,
                s.beyond_promising,
                splitmix64(s.seed.wrapping_add(iteration as u64) ^ 0x5eed),
            );
            progress(Progress::Screened {
                iteration,
                neighbours: neighbours.len(),
                candidates: screening.order.len(),
            });
            let first = self.neighbours.len();
            for (i, (n, sc)) in neighbours.iter().zip(&screening.screened).enumerate() {
                self.neighbours.push(NeighbourRecord {
                    iteration,
                    neighbour: i,
                    change: n.change,
                    machine: n.machine.clone(),
                    estimate: sc.estimate.clone(),
                    gain: sc.gain,
                    interval: None,
                    rank: sc.rank,
                    simulated: None,
                    mean: None,
                    p_value: None,
                    accepted: false,
                });
            }
            for (rank, &i) in screening.order.iter().enumerate() {
                let runs = if rank == 0 { s.top_runs() } else { s.runs };
                if self.simulations + u64::from(runs) > s.budget {
                    break 'outer Stop::Budget;
                }
                let n = &neighbours[i];
                let bounds = s
                    .interval
                    .as_ref()
                    .and_then(|set| interval(&evidence, n, &screening.screened[i], set));
                let (d, index) = self.simulate(&n.machine, runs)?;
                progress(Progress::Simulated {
                    simulations: self.simulations,
                    budget: s.budget,
                });
                self.seen.push(n.machine.to_string());
                let candidate = self.simulated[index].scores();
                let v = verdict(&candidate, &scores, s.alpha);
                let record = &mut self.neighbours[first + i];
                record.interval = bounds;
                record.simulated = Some(index);
                record.mean = Some(mean(&candidate));
                record.p_value = v.p_value;
                record.accepted = v.accepted;
                if v.accepted {
                    history.push(Step {
                        iteration: iteration + 1,
                        machine: n.machine.clone(),
                        change: Some(n.change),
                        mean: mean(&candidate),
                        runs: candidate.len(),
                        simulations: self.simulations,
                        p_value: v.p_value,
                    });
                    progress(Progress::Accepted {
                        iteration: iteration + 1,
                        mean: mean(&candidate),
                    });
                    current = n.machine.clone();
                    data = d;
                    scores = candidate;
                    if s.reference_runs > 0 {
                        if self.simulations + u64::from(s.reference_runs) > s.budget {
                            break 'outer Stop::Budget;
                        }
                        data = self.simulate_more(s.reference_runs)?;
                        progress(Progress::Simulated {
                            simulations: self.simulations,
                            budget: s.budget,
                        });
                        scores = self.simulated[index].scores();
                        let step = history.last_mut().expect("just pushed");
                        step.mean = mean(&scores);
                        step.runs = scores.len();
                    }
                    continue 'outer;
                }
            }
            break Stop::NoCandidate;
        };
        Ok(Outcome {
            settings: s.clone(),
            history,
            neighbours: self.neighbours,
            simulated: self.simulated,
            simulations: self.simulations,
            stop,
        })
    }

    /// Simulates `runs` runs of `machine`, writing their dumps if there is an output folder;
    /// returns its data set and its index in `simulated`.
    fn simulate(&mut self, machine: &Machine, runs: u32) -> Result<(Dataset, usize), ImproveError> {
        let index = self.simulated.len();
        let dir = format!("machines/m{index:03}");
        if let Some(f) = self.out.map(|o| o.join(&dir)) {
            fs::create_dir_all(&f).map_err(|why| ImproveError::Write {
                path: f.clone(),
                why,
            })?;
            let path = f.join("machine.txt");
            fs::write(&path, format!("{machine}\n"))
                .map_err(|why| ImproveError::Write { path, why })?;
        }
        self.simulated.push(Simulated {
            index,
            machine: machine.clone(),
            runs: Vec::new(),
            dir,
        });
        self.dumps.clear();
        let data = self.simulate_more(runs)?;
        Ok((data, index))
    }

    /// Simulates `runs` more runs of the machine simulated last; returns the data set of all
    /// its runs.
    fn simulate_more(&mut self, runs: u32) -> Result<Dataset, ImproveError> {
        let s = self.settings;
        let last = self.simulated.last().expect("a machine was simulated");
        let (machine, dir) = (last.machine.clone(), last.dir.clone());
        let folder = self.out.map(|o| o.join(&dir));
        let first = self.simulations;
        // Per run: run number, seed, score, dump.
        type Done = (u32, u64, f64, Vec<u8>);
        let outcomes: Vec<Result<Done, ImproveError>> = (0..u64::from(runs))
            .into_par_iter()
            .map(|i| {
                let j = first + i;
                let run = u32::try_from(j).map_err(|_| {
                    ImproveError::Settings(format!("run {j} does not fit a run number"))
                })?;
                let seed = run_seed(s.seed, j);
                let o = sim_hal::run(&machine, &s.config, run, seed).map_err(|why| {
                    ImproveError::Run {
                        run,
                        machine: machine.to_string(),
                        why,
                    }
                })?;
                Ok((run, seed, o.score(), o.dump()))
            })
            .collect();
        for o in outcomes {
            let (run, seed, score, dump) = o?;
            let name = crate::campaign::dump_name(run);
            let path = match &folder {
                Some(f) => {
                    let path = f.join(&name);
                    fs::write(&path, &dump).map_err(|why| ImproveError::Write {
                        path: path.clone(),
                        why,
                    })?;
                    path
                }
                None => PathBuf::from(&dir).join(&name),
            };
            self.dumps.push((path, dump));
            self.simulated
                .last_mut()
                .expect("a machine was simulated")
                .runs
                .push((run, seed, score));
        }
        self.simulations += u64::from(runs);
        let mut builder = DatasetBuilder::new();
        for (path, dump) in &self.dumps {
            builder.add_bytes(path, dump).map_err(ImproveError::Load)?;
        }
        builder.finish().map_err(ImproveError::Load)
    }
}
