//! How a design is run (irace's settings and defaults) and why it can fail.

use std::fmt;

use pfsm_shared::Machine;

use crate::design::race::Ranking;
use crate::design::space::SpaceError;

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
    /// How each race orders its survivors (irace's `overall_ranks` by default).
    pub ranking: Ranking,
    /// `Some(rate)`: later candidates are mutants of their parent (each parameter the parent
    /// has is drawn from its model with probability `rate`, kept otherwise, and a child equal
    /// to its parent is drawn again); `None`: irace's sampling, every parameter drawn.
    pub mutation: Option<f64>,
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
            ranking: Ranking::Irace,
            mutation: None,
        }
    }

    pub(super) fn check(&self) -> Result<(), SettingsError> {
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
        if self.mutation.is_some_and(|r| !(r > 0.0 && r <= 1.0)) {
            return bad("mutation", "must be in (0, 1]");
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
