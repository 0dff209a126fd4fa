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
//! - N_elite = min(survivors, N_min) best survivors of each race (of identical survivors only
//!   the oldest is kept, at its own rank, as irace's `extractElites` does); a new candidate's parent is
//!   drawn with probability (N_elite − rank + 1) / (N_elite (N_elite + 1) / 2).
//!
//! Instances are run seeds: a seed stream drawn once from the design seed (instance k always has
//! the same seed), or a given finite list. A later race uses T_new new instances, then the seen
//! ones in a random order (irace's `sampleInstances`), then fresh ones.
//!
//! Reproducibility: every random choice (sampling, parent choice, instance order) is made by the
//! master generator (PCG64 seeded from the seed) in a fixed order, and evaluations are numbered
//! in the order the races ask for them; `jobs` only changes which thread runs a simulation.

mod results;
mod settings;

use std::collections::BTreeMap;

use rand_core::{RngCore, SeedableRng};
use rand_pcg::Pcg64;

pub use results::{
    Candidate, DesignResult, DesignStop, Elite, EvaluationRecord, IterationLog, Progress,
};
pub use settings::{DesignError, DesignSettings, Instances, SettingsError};

use super::evaluate::{Evaluator, Job, Runner, StepTime};
use super::model::{sample_mutant, sample_near, sample_uniform, similar, Model};
use super::race::{race, RaceOutcome, RaceSettings};
use super::random;
use super::space::{Configuration, Space};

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

/// The budget arithmetic of one iteration (irace's `computeComputationalBudget` and
/// `computeNbConfigurations`), decided before anything is sampled.
struct IterationPlan {
    /// B_j.
    budget: u64,
    /// N_j, the elites included.
    candidates: usize,
    /// Instances seen by earlier races (T_old).
    seen: usize,
    /// New instances this race starts with (T_new).
    new_instances: usize,
}

/// The constants of a design, derived from its settings and space once.
struct Limits {
    /// ⌊2 + log2 N_param⌋ unless given; grows while budget remains when not given.
    iterations: usize,
    auto_iterations: bool,
    /// N_min.
    min_survival: usize,
    /// μ = max(mu, first_test).
    mu: usize,
    /// Soft-restart similarity threshold.
    threshold: f64,
}

impl Limits {
    fn new<E>(space: &Space, settings: &DesignSettings) -> Result<Limits, DesignError<E>> {
        let n_param = space.len();
        let iterations = settings.iterations.unwrap_or(two_plus_log2(n_param));
        let min_survival = settings.min_survival.unwrap_or(two_plus_log2(n_param));
        let mu = settings.mu.max(settings.first_test);
        let minimum = minimum_budget(
            mu,
            settings.each_test,
            settings.elitist_new_instances,
            min_survival,
            iterations,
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
        Ok(Limits {
            iterations,
            auto_iterations: settings.iterations.is_none(),
            min_survival,
            mu,
            threshold,
        })
    }
}

/// A design in progress: what it has learnt, its elites and their models, and its generators.
struct Designer<'a, E: Evaluator> {
    space: &'a Space,
    evaluator: &'a E,
    settings: &'a DesignSettings,
    limits: Limits,
    runner: Runner,
    /// The master generator: every random choice, in a fixed order.
    rng: Pcg64,
    seeds: Seeds,
    state: State,
    /// The current elites, best first.
    elites: Vec<usize>,
    /// The model of each current elite.
    models: BTreeMap<usize, Model>,
    iterations: Vec<IterationLog>,
    remaining: u64,
    used: u64,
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
    let mut d = Designer {
        space,
        evaluator,
        settings,
        limits: Limits::new(space, settings)?,
        runner: Runner::new(settings.jobs),
        rng: Pcg64::seed_from_u64(settings.seed),
        seeds: Seeds::new(&settings.instances, settings.seed),
        state: State {
            candidates: Vec::new(),
            scores: Vec::new(),
            evaluations: Vec::new(),
        },
        elites: Vec::new(),
        models: BTreeMap::new(),
        iterations: Vec::new(),
        remaining: settings.budget,
        used: 0,
    };
    let mut j = 1usize;
    let stop = loop {
        let plan = match d.plan(j) {
            Ok(plan) => plan,
            Err(stop) => break stop,
        };
        let (new_ids, soft_restart) = if j == 1 {
            (d.sample_first(&initial, plan.candidates), false)
        } else {
            d.sample_later(j, plan.candidates)
        };
        let racing: Vec<usize> = d
            .elites
            .iter()
            .copied()
            .chain(new_ids.iter().copied())
            .collect();
        progress(Progress::IterationStarted {
            iteration: j,
            budget: plan.budget,
            candidates: racing.len(),
            new_candidates: new_ids.len(),
        });
        let outcome = d.race(j, &plan, &racing, &mut progress)?;
        d.remaining -= outcome.evaluations;
        d.extract_elites(&racing, &outcome.ranking);
        if j == 1 {
            d.initialise_models();
        }
        let log = IterationLog {
            iteration: j,
            budget: plan.budget,
            candidates: racing.len(),
            new_candidates: new_ids.len(),
            soft_restart,
            race_stop: outcome.stop,
            evaluations: outcome.evaluations,
            elites: d.elites.clone(),
            mean_scores: d.elites.iter().map(|&e| d.state.mean(e).0).collect(),
        };
        progress(Progress::IterationFinished(&log));
        d.iterations.push(log);
        j += 1;
    };
    Ok(d.finish(stop))
}

impl<E: Evaluator> Designer<'_, E> {
    /// B_j and N_j of iteration `j`, or why the design stops before it.
    fn plan(&mut self, j: usize) -> Result<IterationPlan, DesignStop> {
        let (settings, first) = (self.settings, j == 1);
        if self.remaining == 0 {
            return Err(DesignStop::BudgetExhausted);
        }
        if j > self.limits.iterations {
            if !self.limits.auto_iterations {
                return Err(DesignStop::IterationLimit);
            }
            self.limits.iterations = j;
        }
        let budget = self.remaining / (self.limits.iterations - j + 1) as u64;
        let seen = self.state.instances_seen();
        let (n_elites, t_old, t_new) = if first {
            (0, 0, 0)
        } else {
            let available = self
                .seeds
                .len()
                .map_or(usize::MAX, |n| n.saturating_sub(seen));
            (
                self.elites.len(),
                seen,
                settings.elitist_new_instances.min(available),
            )
        };
        let (mu, each) = (self.limits.mu, settings.each_test);
        let per_candidate = (mu + each * j.min(5)).max((t_old + t_new).div_ceil(each) * each);
        let saved = (n_elites * t_old) as u64;
        let n_j = (((budget + saved) / per_candidate as u64) as usize).min(settings.max_candidates);
        if n_j <= self.limits.min_survival {
            return Err(DesignStop::TooFewCandidates);
        }
        if !first && n_j <= n_elites {
            return Err(DesignStop::NoNewCandidates);
        }
        if ((n_j - n_elites) * mu + n_elites * t_new.min(mu)) as u64 > budget {
            return Err(DesignStop::FirstTestUnaffordable);
        }
        Ok(IterationPlan {
            budget,
            candidates: n_j,
            seen,
            new_instances: t_new,
        })
    }

    /// The first race's candidates: the initial machines, then uniform samples.
    fn sample_first(&mut self, initial: &[Configuration], n: usize) -> Vec<usize> {
        let mut ids = Vec::with_capacity(n);
        for c in initial.iter().take(n) {
            ids.push(self.state.add(self.space, c.clone(), None, 1));
        }
        while ids.len() < n {
            let c = sample_uniform(self.space, &mut self.rng);
            ids.push(self.state.add(self.space, c, None, 1));
        }
        ids
    }

    /// A later race's new candidates, sampled around the elites after their models' update, and
    /// sampled again after a soft restart if two of the race's candidates nearly coincide.
    fn sample_later(&mut self, j: usize, n_j: usize) -> (Vec<usize>, bool) {
        let n_new = n_j - self.elites.len();
        self.update_models(j, n_new);
        let n_elites = self.elites.len();
        let weights: Vec<f64> = (0..n_elites).map(|r| (n_elites - r) as f64).collect();
        let mut sampled = self.sample_around(&weights, n_new);
        let mut soft_restart = false;
        if self.settings.soft_restart {
            let restart = converged(
                self.space,
                &self.state,
                &self.elites,
                &sampled,
                self.limits.threshold,
            );
            if !restart.is_empty() {
                soft_restart = true;
                for id in restart {
                    if let Some(m) = self.models.get_mut(&id) {
                        m.restart(self.space, n_new);
                    }
                }
                sampled = self.sample_around(&weights, n_new);
            }
        }
        let ids = sampled
            .into_iter()
            .map(|(c, parent)| self.state.add(self.space, c, Some(parent), j))
            .collect();
        (ids, soft_restart)
    }

    /// irace's `updateModel`: every elite's model (a new elite's copied from its parent's) moved
    /// towards the elite.
    fn update_models(&mut self, j: usize, n_new: usize) {
        let mut updated = BTreeMap::new();
        for &e in &self.elites {
            let configuration = &self.state.candidates[e].configuration;
            let mut model = match self.models.get(&e) {
                Some(m) => m.clone(),
                None => {
                    let parent = self.state.candidates[e]
                        .parent
                        .expect("new elites have parents");
                    self.models[&parent].inherit(configuration)
                }
            };
            model.update(configuration, j, self.limits.iterations, n_new, true);
            updated.insert(e, model);
        }
        self.models = updated;
    }

    /// `n` configurations, each around a parent elite drawn with `weights`.
    fn sample_around(&mut self, weights: &[f64], n: usize) -> Vec<(Configuration, usize)> {
        (0..n)
            .map(|_| {
                let parent = self.elites[random::weighted(&mut self.rng, weights)];
                let from = &self.state.candidates[parent].configuration;
                let model = &self.models[&parent];
                let c = match self.settings.mutation {
                    None => sample_near(self.space, from, model, &mut self.rng),
                    Some(rate) => {
                        // A mutant may keep every value; draw again (a bounded number of
                        // times: a one-state parent without numeric parameters has few
                        // neighbours, and a copy is then raced as irace would race it).
                        let mut c = sample_mutant(self.space, from, model, rate, &mut self.rng);
                        for _ in 0..MUTANT_DRAWS {
                            if c != *from {
                                break;
                            }
                            c = sample_mutant(self.space, from, model, rate, &mut self.rng);
                        }
                        c
                    }
                };
                (c, parent)
            })
            .collect()
    }

    /// The race's instance order: new instances, then the seen ones (shuffled, irace's
    /// `sampleInstances`), then fresh ones.
    fn instance_order(&mut self, j: usize, plan: &IterationPlan) -> RaceInstances {
        if j == 1 {
            return RaceInstances {
                seen: 0,
                new: 0,
                past: Vec::new(),
            };
        }
        let mut past: Vec<usize> = (0..plan.seen).collect();
        if self.settings.sample_instances {
            for i in (1..past.len()).rev() {
                let k = random::below(&mut self.rng, i as u64 + 1) as usize;
                past.swap(i, k);
            }
        }
        RaceInstances {
            seen: plan.seen,
            new: plan.new_instances,
            past,
        }
    }

    /// Races `racing` (elites first) with the iteration's budget; the elites bring their known
    /// results on the replayed instances.
    fn race(
        &mut self,
        j: usize,
        plan: &IterationPlan,
        racing: &[usize],
        progress: &mut impl FnMut(Progress<'_>),
    ) -> Result<RaceOutcome, DesignError<E::Error>> {
        let order = self.instance_order(j, plan);
        let prior: Vec<Vec<Option<f64>>> = if j == 1 || self.elites.is_empty() {
            Vec::new()
        } else {
            (0..plan.new_instances + plan.seen)
                .map(|task| {
                    let instance = order.instance(task);
                    racing
                        .iter()
                        .map(|&c| self.state.score(c, instance))
                        .collect()
                })
                .collect()
        };
        let settings = RaceSettings {
            first_test: self.settings.first_test,
            each_test: self.settings.each_test,
            confidence: self.settings.confidence,
            min_survival: self.limits.min_survival,
            elitist_limit: self.settings.elitist_limit,
            max_experiments: plan.budget,
            ranking: self.settings.ranking,
        };
        let tasks = self.seeds.len();
        race(&settings, racing.len(), prior, tasks, |task, which| {
            let instance_index = order.instance(task);
            let (scores, time) = self.run_step(j, instance_index, racing, which)?;
            progress(Progress::Evaluated {
                iteration: j,
                task,
                runs: scores.len(),
                evaluations_used: self.used,
                time,
            });
            Ok(scores)
        })
    }

    /// One race step: the candidates `which` (positions in `racing`) run on one instance, their
    /// evaluations numbered in that order, and the results recorded; with what the step cost.
    fn run_step(
        &mut self,
        j: usize,
        instance_index: usize,
        racing: &[usize],
        which: &[usize],
    ) -> Result<(Vec<f64>, StepTime), DesignError<E::Error>> {
        let instance = self.seeds.get(instance_index);
        let used = self.used;
        let jobs: Vec<Job<'_>> = which
            .iter()
            .enumerate()
            .map(|(k, &w)| Job {
                machine: &self.state.candidates[racing[w]].machine,
                instance,
                evaluation: used + k as u64,
            })
            .collect();
        let (results, time) = self.runner.run_all(self.evaluator, &jobs);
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
            scores.push(score);
        }
        for (k, (&w, &score)) in which.iter().zip(&scores).enumerate() {
            self.state.record(EvaluationRecord {
                evaluation: used + k as u64,
                candidate: racing[w],
                instance,
                instance_index,
                iteration: j,
                score,
            });
        }
        self.used += scores.len() as u64;
        Ok((scores, time))
    }

    /// irace's `extractElites`: the best survivors, each machine once. Of identical survivors
    /// irace keeps the oldest (lowest id: `duplicated` after ordering by `.ID.`), at its own rank,
    /// whether or not a younger copy ranked better.
    fn extract_elites(&mut self, racing: &[usize], ranking: &[usize]) {
        self.elites.clear();
        let candidates = &self.state.candidates;
        let oldest_copy = |c: usize| {
            ranking
                .iter()
                .map(|&w| racing[w])
                .filter(|&o| candidates[o].configuration == candidates[c].configuration)
                .min()
                .unwrap_or(c)
        };
        for &w in ranking {
            if self.elites.len() == self.limits.min_survival {
                break;
            }
            let c = racing[w];
            if oldest_copy(c) == c {
                self.elites.push(c);
            }
        }
    }

    /// irace's `initialiseModel`, after the first race: a fresh model for every elite.
    fn initialise_models(&mut self) {
        self.models = self
            .elites
            .iter()
            .map(|&e| {
                let model = Model::initial(self.space, &self.state.candidates[e].configuration);
                (e, model)
            })
            .collect();
    }

    /// The design's result: the final elites with their mean scores, and everything it did.
    fn finish(self, stop: DesignStop) -> DesignResult {
        let elites = self
            .elites
            .iter()
            .map(|&e| {
                let (mean_score, evaluations) = self.state.mean(e);
                Elite {
                    candidate: e,
                    machine: self.state.candidates[e].machine.clone(),
                    mean_score,
                    evaluations,
                }
            })
            .collect();
        DesignResult {
            candidates: self.state.candidates,
            elites,
            iterations: self.iterations,
            evaluations: self.state.evaluations,
            evaluations_used: self.used,
            stop,
        }
    }
}

/// Draws of a mutant before a copy of its parent is accepted.
const MUTANT_DRAWS: usize = 100;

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
