//! Iterated racing (López-Ibáñez et al. 2016, irace 3.x defaults, elitist): sample candidates,
//! race them, keep the elites, sample around them, race again, until the budget is spent.
//!
//! Per iteration j, with B the budget, B_used what has been spent and N_iter the planned number
//! of iterations (⌊2 + log2 N_param⌋ unless given):
//! - B_j = ⌊(B − B_used) / (N_iter − j + 1)⌋; past N_iter, N_iter grows to j (irace keeps
//!   iterating while the budget allows);
//! - N_j = min(⌊(B_j + N_elite·T_old) / max(μ + T_each·min(5, j), ⌈T_old + T_new⌉_{T_each})⌋,
//!   1024), T_old being the instances seen so far and T_new the new instances of an elitist race
//!   (both 0 in the first iteration): irace's `computeNbConfigurations`, which credits the
//!   elites' known results to the budget; the paper's ⌊B_j / (μ + T_each·min(5, j))⌋ is its
//!   first-iteration case. μ = max(mu, first_test);
//! - the design stops when N_j ≤ N_min, when N_j ≤ N_elite (no room for new candidates), or when
//!   the new candidates cannot all reach the first test: (N_j − N_elite)·μ + N_elite·min(T_new, μ)
//!   > B_j;
//! - N_elite = min(survivors, N_min) best survivors of each race (a survivor identical to a
//!   better one is skipped, as irace's `extractElites` does); a new candidate's parent is
//!   drawn with probability (N_elite − rank + 1) / (N_elite (N_elite + 1) / 2).
//!
//! Instances are run seeds: a seed stream drawn once from the design seed (instance k always has
//! the same seed), or a given finite list. A later race uses T_new new instances, then the seen
//! ones in a random order (irace's `sampleInstances`), then fresh ones.
//!
//! Reproducibility: every random choice (sampling, parent choice, instance order) is made by the
//! master generator (PCG64 seeded from the seed) in a fixed order, and evaluations are numbered
//! in the order the races ask for them; `jobs` only changes which thread runs a simulation.

use std::collections::BTreeMap;
use std::fmt;

use pfsm_shared::Machine;
use rand_core::{RngCore, SeedableRng};
use rand_pcg::Pcg64;
use serde::Serialize;

use super::evaluate::{Evaluator, Job, Runner};
use super::model::{sample_near, sample_uniform, similar, Model};
use super::race::{race, RaceSettings, RaceStop};
use super::random;
use super::space::{Configuration, Space, SpaceError};

/// Where the run seeds come from.
#[derive(Clone, Debug, PartialEq, Eq)]
pub enum Instances {
    /// An unbounded stream of seeds drawn from the design seed.
    Generated,
    /// These seeds, in this order; races stop when they run out.
    List(Vec<u64>),
}

/// How a design is run. [`DesignSettings::new`] gives irace's defaults.
#[derive(Clone, Debug, PartialEq)]
pub struct DesignSettings {
    /// Evaluations (simulations) the design may spend; never exceeded.
    pub budget: u64,
    /// Seed of every random choice of the design.
    pub seed: u64,
    /// Simulations run at once (1: serial). Does not change the result.
    pub jobs: usize,
    /// irace `firstTest` (5).
    pub first_test: usize,
    /// irace `eachTest` (1).
    pub each_test: usize,
    /// irace `mu` (5).
    pub mu: usize,
    /// irace `confidence` (0.95).
    pub confidence: f64,
    /// irace `elitistNewInstances` (1).
    pub elitist_new_instances: usize,
    /// irace `elitistLimit` (2; 0 for no limit).
    pub elitist_limit: usize,
    /// irace `softRestart` (on).
    pub soft_restart: bool,
    /// irace `softRestartThreshold` (`None`: 10^−digits).
    pub soft_restart_threshold: Option<f64>,
    /// irace `nbIterations` (`None`: ⌊2 + log2 N_param⌋, extended while budget remains).
    pub iterations: Option<usize>,
    /// irace `minNbSurvival` (`None`: ⌊2 + log2 N_param⌋).
    pub min_survival: Option<usize>,
    /// Most candidates per race (irace's 1024).
    pub max_candidates: usize,
    /// Replay seen instances in a random order (irace `sampleInstances`, on).
    pub sample_instances: bool,
    /// The run seeds.
    pub instances: Instances,
    /// Machines raced in the first iteration besides the uniform samples (irace's initial
    /// configurations); at most N_1 of them are used.
    pub initial: Vec<Machine>,
}

impl DesignSettings {
    /// irace's defaults with this budget and seed, serial.
    pub fn new(budget: u64, seed: u64) -> Self {
        DesignSettings {
            budget,
            seed,
            jobs: 1,
            first_test: 5,
            each_test: 1,
            mu: 5,
            confidence: 0.95,
            elitist_new_instances: 1,
            elitist_limit: 2,
            soft_restart: true,
            soft_restart_threshold: None,
            iterations: None,
            min_survival: None,
            max_candidates: 1024,
            sample_instances: true,
            instances: Instances::Generated,
            initial: Vec::new(),
        }
    }

    fn check(&self) -> Result<(), SettingsError> {
        let bad =
            |setting: &'static str, reason: &'static str| Err(SettingsError { setting, reason });
        if self.jobs == 0 {
            return bad("jobs", "must be at least 1");
        }
        if self.each_test == 0 {
            return bad("each_test", "must be at least 1");
        }
        if self.first_test == 0 || self.first_test % self.each_test != 0 {
            return bad("first_test", "must be a positive multiple of each_test");
        }
        if !(self.confidence > 0.0 && self.confidence < 1.0) {
            return bad("confidence", "must be strictly between 0 and 1");
        }
        if self.iterations == Some(0) {
            return bad("iterations", "must be at least 1");
        }
        if self.min_survival == Some(0) {
            return bad("min_survival", "must be at least 1");
        }
        if self.max_candidates < 2 {
            return bad("max_candidates", "must be at least 2");
        }
        if self
            .soft_restart_threshold
            .is_some_and(|t| !(t >= 0.0 && t.is_finite()))
        {
            return bad(
                "soft_restart_threshold",
                "must be a finite non-negative number",
            );
        }
        if matches!(&self.instances, Instances::List(l) if l.is_empty()) {
            return bad("instances", "the list of seeds is empty");
        }
        Ok(())
    }
}

/// A setting with an unusable value.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct SettingsError {
    pub setting: &'static str,
    pub reason: &'static str,
}

impl fmt::Display for SettingsError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "setting `{}` {}", self.setting, self.reason)
    }
}

impl std::error::Error for SettingsError {}

/// Why a design could not be completed.
#[derive(Debug)]
pub enum DesignError<E> {
    /// A setting is unusable.
    Settings(SettingsError),
    /// An initial machine does not fit the search space.
    InitialMachine { index: usize, source: SpaceError },
    /// The budget is below irace's minimum for these settings.
    InsufficientBudget { budget: u64, minimum: u64 },
    /// The evaluator failed.
    Evaluation {
        evaluation: u64,
        candidate: usize,
        instance: u64,
        source: E,
    },
    /// The evaluator returned NaN or an infinity.
    NonFiniteScore {
        evaluation: u64,
        candidate: usize,
        instance: u64,
        score: f64,
    },
}

impl<E: fmt::Display> fmt::Display for DesignError<E> {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            DesignError::Settings(e) => write!(f, "{e}"),
            DesignError::InitialMachine { index, source } => {
                write!(f, "initial machine {index}: {source}")
            }
            DesignError::InsufficientBudget { budget, minimum } => write!(
                f,
                "a budget of {budget} evaluations is too small: these settings need at least {minimum}"
            ),
            DesignError::Evaluation {
                evaluation,
                candidate,
                instance,
                source,
            } => write!(
                f,
                "evaluation {evaluation} (candidate {candidate}, seed {instance}) failed: {source}"
            ),
            DesignError::NonFiniteScore {
                evaluation,
                candidate,
                instance,
                score,
            } => write!(
                f,
                "evaluation {evaluation} (candidate {candidate}, seed {instance}) scored {score}"
            ),
        }
    }
}

impl<E: std::error::Error + 'static> std::error::Error for DesignError<E> {
    fn source(&self) -> Option<&(dyn std::error::Error + 'static)> {
        match self {
            DesignError::Settings(e) => Some(e),
            DesignError::InitialMachine { source, .. } => Some(source),
            DesignError::Evaluation { source, .. } => Some(source),
            _ => None,
        }
    }
}

/// A machine the design sampled.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Candidate {
    pub machine: Machine,
    /// Its irace configuration.
    #[serde(serialize_with = "serialize_configuration")]
    pub configuration: Configuration,
    /// The elite it was sampled around (`None`: sampled uniformly or given).
    pub parent: Option<usize>,
    /// Iteration it was sampled in (1-based).
    pub iteration: usize,
}

fn serialize_configuration<S: serde::Serializer>(
    c: &Configuration,
    s: S,
) -> Result<S::Ok, S::Error> {
    c.values().serialize(s)
}

/// One run of the design.
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct EvaluationRecord {
    /// Global index (0, 1, ...), as passed to the evaluator.
    pub evaluation: u64,
    /// Index into [`DesignResult::candidates`].
    pub candidate: usize,
    /// The run's seed.
    pub instance: u64,
    /// Position of the seed in the instance stream.
    pub instance_index: usize,
    pub iteration: usize,
    pub score: f64,
}

/// What one iteration did.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct IterationLog {
    pub iteration: usize,
    /// B_j.
    pub budget: u64,
    /// N_j, the elites included.
    pub candidates: usize,
    /// Candidates sampled in this iteration.
    pub new_candidates: usize,
    /// True if the sampling model was soft-restarted.
    pub soft_restart: bool,
    #[serde(serialize_with = "serialize_race_stop")]
    pub race_stop: RaceStop,
    /// Evaluations the race spent.
    pub evaluations: u64,
    /// The elites after the race (candidate indices), best first.
    pub elites: Vec<usize>,
    /// Their mean scores over every instance they were run on.
    pub mean_scores: Vec<f64>,
}

fn serialize_race_stop<S: serde::Serializer>(r: &RaceStop, s: S) -> Result<S::Ok, S::Error> {
    s.serialize_str(match r {
        RaceStop::MinSurvivors => "min-survivors",
        RaceStop::Budget => "budget",
        RaceStop::NoElimination => "no-elimination",
        RaceStop::InstancesExhausted => "instances-exhausted",
    })
}

/// Why the design ended.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize)]
pub enum DesignStop {
    /// The whole budget was spent.
    BudgetExhausted,
    /// The remaining budget allows no more than N_min candidates.
    TooFewCandidates,
    /// The remaining budget allows no candidate beyond the elites.
    NoNewCandidates,
    /// The new candidates could not all reach the first test.
    FirstTestUnaffordable,
    /// The given number of iterations is done.
    IterationLimit,
}

/// A final elite.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Elite {
    /// Index into [`DesignResult::candidates`].
    pub candidate: usize,
    pub machine: Machine,
    /// Mean score over every instance it was run on.
    pub mean_score: f64,
    /// Runs of it.
    pub evaluations: usize,
}

/// The outcome of a design.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct DesignResult {
    /// Every candidate sampled, in sampling order.
    pub candidates: Vec<Candidate>,
    /// The elites of the last iteration, best first.
    pub elites: Vec<Elite>,
    pub iterations: Vec<IterationLog>,
    /// Every run, in evaluation order.
    pub evaluations: Vec<EvaluationRecord>,
    pub evaluations_used: u64,
    pub stop: DesignStop,
}

impl DesignResult {
    /// The runs of one candidate, in evaluation order.
    pub fn runs_of(&self, candidate: usize) -> impl Iterator<Item = &EvaluationRecord> {
        self.evaluations
            .iter()
            .filter(move |r| r.candidate == candidate)
    }
}

/// What the design reports while it runs.
#[derive(Debug)]
pub enum Progress<'a> {
    /// An iteration starts: its budget and candidates.
    IterationStarted {
        iteration: usize,
        budget: u64,
        candidates: usize,
        new_candidates: usize,
    },
    /// A race step ran `runs` simulations on one instance.
    Evaluated {
        iteration: usize,
        task: usize,
        runs: usize,
        evaluations_used: u64,
    },
    /// An iteration ended.
    IterationFinished(&'a IterationLog),
}

/// ⌊2 + log2 n⌋, irace's default for both N_iter and N_min.
fn two_plus_log2(n: usize) -> usize {
    (2.0 + (n as f64).log2()).floor() as usize
}

/// irace's `computeMinimumBudget` for elitist racing: enough for N_min + 1 candidates to reach
/// the first test in every planned iteration.
fn minimum_budget(mu: usize, each: usize, new: usize, survival: usize, iterations: usize) -> u64 {
    let per_candidate = if iterations > 5 {
        mu + each + (iterations - 5) * new + 5 * each.max(new)
    } else {
        mu + each + (iterations - 1) * each.max(new)
    };
    ((survival + 1) * iterations * per_candidate) as u64
}

/// The run seeds, drawn on demand in order so that instance k always has the same seed.
struct Seeds {
    list: Vec<u64>,
    generator: Option<Pcg64>,
}

impl Seeds {
    fn new(instances: &Instances, seed: u64) -> Self {
        match instances {
            Instances::List(list) => Seeds {
                list: list.clone(),
                generator: None,
            },
            // Its own stream, so the seeds do not depend on how many draws sampling made.
            Instances::Generated => Seeds {
                list: Vec::new(),
                generator: Some(Pcg64::new(
                    ((seed as u128) << 64) | 0x5eed_5eed,
                    0x001e_5a11_ce0f_5eed,
                )),
            },
        }
    }

    /// Number of instances, `None` if unbounded.
    fn len(&self) -> Option<usize> {
        self.generator.is_none().then_some(self.list.len())
    }

    fn get(&mut self, index: usize) -> u64 {
        if let Some(g) = &mut self.generator {
            while self.list.len() <= index {
                self.list.push(g.next_u64());
            }
        }
        self.list[index]
    }
}

/// The race's instance order: `new` new instances from `seen`, the seen ones (`past`, in
/// replay order), then the rest in stream order.
struct RaceInstances {
    seen: usize,
    new: usize,
    past: Vec<usize>,
}

impl RaceInstances {
    fn instance(&self, task: usize) -> usize {
        if task < self.new {
            self.seen + task
        } else if task < self.new + self.seen {
            self.past[task - self.new]
        } else {
            task
        }
    }
}

/// Everything the design has learnt so far.
struct State {
    candidates: Vec<Candidate>,
    /// scores[candidate][instance index].
    scores: Vec<Vec<Option<f64>>>,
    evaluations: Vec<EvaluationRecord>,
}

impl State {
    fn score(&self, candidate: usize, instance: usize) -> Option<f64> {
        self.scores[candidate].get(instance).copied().flatten()
    }

    fn record(&mut self, r: EvaluationRecord) {
        let row = &mut self.scores[r.candidate];
        if row.len() <= r.instance_index {
            row.resize(r.instance_index + 1, None);
        }
        row[r.instance_index] = Some(r.score);
        self.evaluations.push(r);
    }

    fn mean(&self, candidate: usize) -> (f64, usize) {
        let runs: Vec<f64> = self.scores[candidate].iter().flatten().copied().collect();
        let mean = runs.iter().sum::<f64>() / runs.len().max(1) as f64;
        (mean, runs.len())
    }

    fn instances_seen(&self) -> usize {
        self.scores.iter().map(Vec::len).max().unwrap_or(0)
    }

    fn add(
        &mut self,
        space: &Space,
        configuration: Configuration,
        parent: Option<usize>,
        iteration: usize,
    ) -> usize {
        let machine = space
            .machine(&configuration)
            .expect("the sampler only produces valid configurations");
        self.candidates.push(Candidate {
            machine,
            configuration,
            parent,
            iteration,
        });
        self.scores.push(Vec::new());
        self.candidates.len() - 1
    }
}

/// Designs a machine by iterated F-Race: see the module documentation for the algorithm.
pub fn design<E: Evaluator>(
    space: &Space,
    evaluator: &E,
    settings: &DesignSettings,
    mut progress: impl FnMut(Progress<'_>),
) -> Result<DesignResult, DesignError<E::Error>> {
    settings.check().map_err(DesignError::Settings)?;
    let initial: Vec<Configuration> = settings
        .initial
        .iter()
        .enumerate()
        .map(|(index, m)| {
            space
                .configuration(m)
                .map_err(|source| DesignError::InitialMachine { index, source })
        })
        .collect::<Result<_, _>>()?;
    let n_param = space.len();
    let auto_iterations = settings.iterations.is_none();
    let mut n_iterations = settings.iterations.unwrap_or(two_plus_log2(n_param));
    let min_survival = settings.min_survival.unwrap_or(two_plus_log2(n_param));
    let mu = settings.mu.max(settings.first_test);
    let each = settings.each_test;
    let minimum = minimum_budget(
        mu,
        each,
        settings.elitist_new_instances,
        min_survival,
        n_iterations,
    );
    if settings.budget < minimum {
        return Err(DesignError::InsufficientBudget {
            budget: settings.budget,
            minimum,
        });
    }
    let threshold = settings
        .soft_restart_threshold
        .unwrap_or(10f64.powi(-(space.config().digits as i32)));
    let race_settings = |max_experiments| RaceSettings {
        first_test: settings.first_test,
        each_test: each,
        confidence: settings.confidence,
        min_survival,
        elitist_limit: settings.elitist_limit,
        max_experiments,
    };

    let runner = Runner::new(settings.jobs);
    let mut rng = Pcg64::seed_from_u64(settings.seed);
    let mut seeds = Seeds::new(&settings.instances, settings.seed);
    let mut state = State {
        candidates: Vec::new(),
        scores: Vec::new(),
        evaluations: Vec::new(),
    };
    let mut elites: Vec<usize> = Vec::new();
    let mut models: BTreeMap<usize, Model> = BTreeMap::new();
    let mut iterations = Vec::new();
    let mut remaining = settings.budget;
    let mut used = 0u64;
    let mut j = 1usize;
    let stop = loop {
        let first = j == 1;
        if remaining == 0 {
            break DesignStop::BudgetExhausted;
        }
        if j > n_iterations {
            if !auto_iterations {
                break DesignStop::IterationLimit;
            }
            n_iterations = j;
        }
        let budget_j = remaining / (n_iterations - j + 1) as u64;
        let seen = state.instances_seen();
        let (n_elites, t_old, t_new) = if first {
            (0, 0, 0)
        } else {
            let available = seeds.len().map_or(usize::MAX, |n| n.saturating_sub(seen));
            (
                elites.len(),
                seen,
                settings.elitist_new_instances.min(available),
            )
        };
        let per_candidate = (mu + each * j.min(5)).max((t_old + t_new).div_ceil(each) * each);
        let saved = (n_elites * t_old) as u64;
        let n_j =
            (((budget_j + saved) / per_candidate as u64) as usize).min(settings.max_candidates);
        if n_j <= min_survival {
            break DesignStop::TooFewCandidates;
        }
        if !first && n_j <= n_elites {
            break DesignStop::NoNewCandidates;
        }
        if ((n_j - n_elites) * mu + n_elites * t_new.min(mu)) as u64 > budget_j {
            break DesignStop::FirstTestUnaffordable;
        }

        // Sample the candidates of this race: the elites first, then the new ones.
        let mut soft_restart = false;
        let new_ids: Vec<usize> = if first {
            let mut ids = Vec::with_capacity(n_j);
            for c in initial.iter().take(n_j) {
                ids.push(state.add(space, c.clone(), None, j));
            }
            while ids.len() < n_j {
                let c = sample_uniform(space, &mut rng);
                ids.push(state.add(space, c, None, j));
            }
            ids
        } else {
            let n_new = n_j - n_elites;
            let mut updated = BTreeMap::new();
            for &e in &elites {
                let mut model = match models.get(&e) {
                    Some(m) => m.clone(),
                    None => {
                        let parent = state.candidates[e].parent.expect("new elites have parents");
                        models[&parent].inherit(&state.candidates[e].configuration)
                    }
                };
                model.update(
                    &state.candidates[e].configuration,
                    j,
                    n_iterations,
                    n_new,
                    true,
                );
                updated.insert(e, model);
            }
            models = updated;
            let weights: Vec<f64> = (0..n_elites).map(|r| (n_elites - r) as f64).collect();
            let mut sampled =
                sample_around(space, &state, &elites, &weights, &models, n_new, &mut rng);
            if settings.soft_restart {
                let restart = converged(space, &state, &elites, &sampled, threshold);
                if !restart.is_empty() {
                    soft_restart = true;
                    for id in restart {
                        if let Some(m) = models.get_mut(&id) {
                            m.restart(space, n_new);
                        }
                    }
                    sampled =
                        sample_around(space, &state, &elites, &weights, &models, n_new, &mut rng);
                }
            }
            sampled
                .into_iter()
                .map(|(c, parent)| state.add(space, c, Some(parent), j))
                .collect()
        };
        let racing: Vec<usize> = elites
            .iter()
            .copied()
            .chain(new_ids.iter().copied())
            .collect();
        progress(Progress::IterationStarted {
            iteration: j,
            budget: budget_j,
            candidates: racing.len(),
            new_candidates: new_ids.len(),
        });

        // The instance order and the elites' known results.
        let order = if first {
            RaceInstances {
                seen: 0,
                new: 0,
                past: Vec::new(),
            }
        } else {
            let mut past: Vec<usize> = (0..seen).collect();
            if settings.sample_instances {
                for i in (1..past.len()).rev() {
                    let k = random::below(&mut rng, i as u64 + 1) as usize;
                    past.swap(i, k);
                }
            }
            RaceInstances {
                seen,
                new: t_new,
                past,
            }
        };
        let prior: Vec<Vec<Option<f64>>> = if first || elites.is_empty() {
            Vec::new()
        } else {
            (0..t_new + seen)
                .map(|task| {
                    let instance = order.instance(task);
                    racing.iter().map(|&c| state.score(c, instance)).collect()
                })
                .collect()
        };

        let outcome = race(
            &race_settings(budget_j),
            racing.len(),
            prior,
            seeds.len(),
            |task, which| {
                let instance_index = order.instance(task);
                let instance = seeds.get(instance_index);
                let jobs: Vec<Job<'_>> = which
                    .iter()
                    .enumerate()
                    .map(|(k, &w)| Job {
                        machine: &state.candidates[racing[w]].machine,
                        instance,
                        evaluation: used + k as u64,
                    })
                    .collect();
                let results = runner.run_all(evaluator, &jobs);
                let mut scores = Vec::with_capacity(which.len());
                for (k, (&w, result)) in which.iter().zip(results).enumerate() {
                    let candidate = racing[w];
                    let evaluation = used + k as u64;
                    let score = result.map_err(|source| DesignError::Evaluation {
                        evaluation,
                        candidate,
                        instance,
                        source,
                    })?;
                    if !score.is_finite() {
                        return Err(DesignError::NonFiniteScore {
                            evaluation,
                            candidate,
                            instance,
                            score,
                        });
                    }
                    scores.push((candidate, evaluation, score));
                }
                used += scores.len() as u64;
                for &(candidate, evaluation, score) in &scores {
                    state.record(EvaluationRecord {
                        evaluation,
                        candidate,
                        instance,
                        instance_index,
                        iteration: j,
                        score,
                    });
                }
                progress(Progress::Evaluated {
                    iteration: j,
                    task,
                    runs: scores.len(),
                    evaluations_used: used,
                });
                Ok(scores.into_iter().map(|(_, _, s)| s).collect())
            },
        )?;
        remaining -= outcome.evaluations;

        // irace's `extractElites`: the best survivors, duplicates of a better one left out.
        elites.clear();
        for &w in &outcome.ranking {
            let c = racing[w];
            let configuration = &state.candidates[c].configuration;
            if elites.len() == min_survival {
                break;
            }
            if elites
                .iter()
                .all(|&e| state.candidates[e].configuration != *configuration)
            {
                elites.push(c);
            }
        }
        if first {
            models = elites
                .iter()
                .map(|&e| (e, Model::initial(space, &state.candidates[e].configuration)))
                .collect();
        }
        let log = IterationLog {
            iteration: j,
            budget: budget_j,
            candidates: racing.len(),
            new_candidates: new_ids.len(),
            soft_restart,
            race_stop: outcome.stop,
            evaluations: outcome.evaluations,
            elites: elites.clone(),
            mean_scores: elites.iter().map(|&e| state.mean(e).0).collect(),
        };
        progress(Progress::IterationFinished(&log));
        iterations.push(log);
        j += 1;
    };

    let elites = elites
        .iter()
        .map(|&e| {
            let (mean_score, evaluations) = state.mean(e);
            Elite {
                candidate: e,
                machine: state.candidates[e].machine.clone(),
                mean_score,
                evaluations,
            }
        })
        .collect();
    Ok(DesignResult {
        candidates: state.candidates,
        elites,
        iterations,
        evaluations: state.evaluations,
        evaluations_used: used,
        stop,
    })
}

/// Samples `n` configurations, each around a parent elite drawn with `weights`.
fn sample_around(
    space: &Space,
    state: &State,
    elites: &[usize],
    weights: &[f64],
    models: &BTreeMap<usize, Model>,
    n: usize,
    rng: &mut Pcg64,
) -> Vec<(Configuration, usize)> {
    (0..n)
        .map(|_| {
            let parent = elites[random::weighted(rng, weights)];
            let c = sample_near(
                space,
                &state.candidates[parent].configuration,
                &models[&parent],
                rng,
            );
            (c, parent)
        })
        .collect()
}

/// irace's soft-restart trigger: the elites whose models must be restarted because some pair of
/// this race's candidates (elites and new ones) is nearly identical; a new candidate stands for
/// its parent, which owns its model.
fn converged(
    space: &Space,
    state: &State,
    elites: &[usize],
    sampled: &[(Configuration, usize)],
    threshold: f64,
) -> Vec<usize> {
    let all: Vec<(&Configuration, usize)> = elites
        .iter()
        .map(|&e| (&state.candidates[e].configuration, e))
        .chain(sampled.iter().map(|(c, p)| (c, *p)))
        .collect();
    let mut owners = Vec::new();
    for a in 0..all.len() {
        for b in a + 1..all.len() {
            if similar(space, all[a].0, all[b].0, threshold) {
                owners.push(all[a].1);
                owners.push(all[b].1);
            }
        }
    }
    owners.sort_unstable();
    owners.dedup();
    owners
}
