//! Estimating the swarm score of a modified machine from the behaviour machine's traces.
//!
//! [`Evidence`] condenses a data set once; [`estimate`] then evaluates a [`Target`] with every
//! estimator: the paper's (Pagnozzi & Birattari 2021, eqs. 5 and 6, with first-visit ratios per
//! state) and the generic whole-episode estimators of [`crate::ope`], all scaled to a swarm
//! score by the mean swarm size.
//!
//! Choices the paper leaves open, made here:
//! - Ḡ_T is the mean of F / n over the runs (a run whose traces are all excluded still has a
//!   measured score), and scores are F_e · n̄ (n̄ the mean swarm size), so with constant n the WIS
//!   estimate of the unmodified machine is exactly the naive one. PWIS is not: Σ_j V_bp(j)
//!   averages each state over its own visiting episodes.
//! - The OIS estimate is eq. 5 with ordinary importance-sampling state values
//!   v_t(j) = Σ ρ G / |E_j| in place of the WIS ones.
//! - A state of the target that no behaviour episode visits has no V_b: eqs. 5 and 6 sum over
//!   the visited states only (its proportional value, being a time share never observed, would
//!   be 0 in eq. 6; in eq. 5 it has no ratio to average) and the estimate lists it as skipped.
//! - A visited state whose episodes all have weight 0 (e.g. every one re-enters the removed
//!   state), or whose V_b is 0 in eq. 5, makes the estimate undefined, naming the state: the
//!   data say nothing about the target there, and printing a number would hide it.
//! - Under a removal, a step in the removed state has π = 0. Such a step after the first visit
//!   of s can only follow a transition into the removed state (itself π = 0), so ρ(s) is 0
//!   exactly for the episodes that return to the removed state after t_s; the steps before t_s,
//!   including a removed initial state, do not count, as in the paper.

mod beyond;
mod decisions;
mod evidence;
mod interval;
mod likelihood;
pub mod model;
mod paper;
mod prune;
pub mod rewards;
pub mod stretch;
pub mod structural;
mod target;
mod values;
pub mod world;

pub use crate::estimator::Estimator;
pub use beyond::{Beyond, BeyondError};
pub use decisions::{
    ControlVariates, DecisionData, DecisionEpisode, DecisionEstimates, DecisionStep, DecisionSums,
    EpisodeSteps, StepOrder,
};
pub use evidence::{EpisodeSummary, EpisodeWeights, Evidence, KeyProbabilities};
pub use interval::{intervals, EstimateInterval, IntervalSettings, ModelResampling};
pub use likelihood::{Context, Likelihood, UnknownLikelihood, Unsupported};
pub use paper::{estimate, evaluate, Estimation, NoEstimate, ScoreEstimate, StateEstimate};
pub use prune::{prune, Removal};
pub use rewards::{Calibration, Rewards, RunRewards};
pub use stretch::{visit_stretch, VisitStretch};
pub use structural::{Change, StructuralError};
pub use target::{Modification, Setting, Target, TargetError, Unobservable};
pub use values::{behaviour_values, proportional_return, StateValues};
