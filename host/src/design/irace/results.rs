//! What a design produces: every candidate and run, the log of each iteration, the final elites,
//! and the progress it reports while it runs.

use pfsm_shared::Machine;
use serde::Serialize;

use crate::design::evaluate::StepTime;
use crate::design::race::RaceStop;
use crate::design::space::Configuration;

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
    s.serialize_str(r.name())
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
        /// The core time the step's runs took and the time the runner held its threads: the
        /// difference is the waiting for the step's last runs (timing only; the design does
        /// not depend on it).
        time: StepTime,
    },
    /// An iteration ended.
    IterationFinished(&'a IterationLog),
}
