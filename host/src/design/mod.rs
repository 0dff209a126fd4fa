//! Automatic design of Chocolate-6S machines by iterated F-Race, as AutoMoDe does it with irace.
//!
//! - [`space`]: the search space (AutoMoDe's irace grammar) and configurations ↔ machines;
//! - [`model`]: irace's sampling model (uniform, then around the elites);
//! - [`race`]: one F-Race with irace's elitist rules, and its statistics;
//! - [`irace`]: the iterated race, its budget arithmetic and its logs;
//! - [`evaluate`]: the evaluator a design runs machines with, serially or in parallel;
//! - [`simulated`]: the arena simulator as an evaluator (one swarm run per evaluation);
//! - [`output`]: a design's output folder (result files, dumps filed by machine).
//!
//! The design is written against [`Evaluator`] so it can run on any scoring of machines: the
//! arena simulator for real designs, synthetic objectives for tests. Scores are maximised.
//! `docs/design.md` lists every choice the literature leaves open.

pub mod evaluate;
pub mod irace;
pub mod model;
pub mod output;
pub mod race;
mod random;
pub mod simulated;
pub mod space;

pub use evaluate::{Evaluator, StepTime};
pub use irace::{
    design, Candidate, DesignError, DesignResult, DesignSettings, DesignStop, Elite,
    EvaluationRecord, Instances, IterationLog, Progress, SettingsError,
};
pub use simulated::{Simulator, SimulatorError};
pub use space::{Configuration, Domain, ParamId, Space, SpaceConfig, SpaceError};
