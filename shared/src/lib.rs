#![no_std]
//! What the e-puck firmware and the host agree on.
//!
//! - [`module`]: the Chocolate behaviours and conditions with their parameters;
//! - [`machine`]: the Chocolate-6S probabilistic finite-state machine and its rules;
//! - [`config`]: AutoMoDe configuration strings, parsed and printed;
//! - `codegen` (feature `codegen`): a machine as Rust source, for the firmware images' build scripts;
//! - [`observation`]: what a condition sees and how likely it fires (q);
//! - [`distribution`]: the exact distribution of a state's next action;
//! - [`robot`]: the e-puck constants shared by firmware and simulator;
//! - [`trace`]: the trace records and their frame format.

#[cfg(feature = "codegen")]
pub mod codegen;
pub mod config;
pub mod distribution;
pub mod machine;
pub mod module;
pub mod observation;
pub mod robot;
pub mod trace;

pub use config::{parse, ConfigError, ConfigErrorKind};
pub use distribution::{Action, TransitionDistribution};
pub use machine::{
    Machine, MachineError, ParamSite, State, Transition, MAX_STATES, MAX_TRANSITIONS,
};
pub use module::{Behaviour, Condition, ModuleKind, Param};
pub use observation::{firing_probability, Ground, Observation};
