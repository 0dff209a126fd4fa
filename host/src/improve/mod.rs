//! Iterative improvement of a machine, simulating only the neighbours its traces say are
//! promising: the application Pagnozzi & Birattari (2021) give off-policy evaluation, "to
//! prioritize the exploration of the neighborhood of the current solution within an iterative
//! improvement algorithm".
//!
//! - [`neighbourhood`]: every single change of a machine in the Chocolate-6S space;
//! - [`screening`]: which neighbours to simulate, by estimate (`ope`) or at random;
//! - [`acceptance`]: whether a simulated neighbour beats the current machine;
//! - [`search`]: the loop, its budget and its records;
//! - [`output`]: the output folder and the JSON report.
//!
//! `docs/improve.md` describes the loop and the measured comparison of the two screens.

pub mod acceptance;
pub mod neighbourhood;
pub mod output;
pub mod screening;
pub mod search;

use std::path::PathBuf;

pub use neighbourhood::{neighbourhood, Change, Neighbour};
pub use screening::Screen;
pub use search::{
    improve, run_seed, NeighbourRecord, Outcome, Progress, Settings, Simulated, Step, Stop,
};

use crate::design::SpaceError;
use crate::episode::LoadError;

/// Why the loop cannot run or stopped on an error.
#[derive(Debug, thiserror::Error)]
pub enum ImproveError {
    /// A setting out of range.
    #[error("{0}")]
    Settings(String),
    #[error("the machine is outside the Chocolate-6S space: {0}")]
    OutsideSpace(SpaceError),
    #[error("the dumps are runs of another machine than --fsm: the dumps ran `{dumps}`, --fsm is `{fsm}`")]
    OtherMachine { fsm: String, dumps: String },
    #[error("the dumps hold {runs} scored runs; the acceptance test needs at least 2")]
    TooFewDumpRuns { runs: usize },
    #[error("budget {budget} is too small to run anything: {what} need {needed} simulated runs")]
    BudgetTooSmall {
        budget: u64,
        needed: u64,
        /// What the runs are for.
        what: String,
    },
    /// (The underlying errors are in the messages and not chained as sources, so that a
    /// printed chain does not repeat them.)
    #[error("run {run} of `{machine}`: {why}")]
    Run {
        run: u32,
        machine: String,
        why: sim_hal::RunError,
    },
    #[error("the runs just simulated cannot be read back: {0}")]
    Load(LoadError),
    #[error("cannot write {}: {why}", path.display())]
    Write { path: PathBuf, why: std::io::Error },
    #[error("cannot start the worker threads: {0}")]
    Threads(String),
}
