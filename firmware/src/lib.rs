#![no_std]
//! The e-puck2 controller of a Chocolate-6S probabilistic finite-state machine, without heap.
//!
//! - [`hal`]: the hardware traits the controller is generic over;
//! - [`drivers`]: the e-puck2 devices behind those traits;
//! - [`vector`]: plane vectors (nalgebra's `Vector2<f32>`), shared with the simulator;
//! - [`reference_model`]: what the behaviours and conditions see of the raw sensors (RM 1.2);
//! - [`behaviour`]: the six Chocolate behaviours;
//! - [`random`]: the robot's seeded generator and the order of its draws;
//! - [`executor`]: AutoMoDe's step semantics for a machine;
//! - [`controller`]: one control step, fault handling included;
//! - [`logger`]: the bounded trace frame queue with overflow accounting;
//! - [`script`]: a deterministic scripted robot, shared by host tests and the emulator image.

#[macro_use]
mod fmt;

pub mod behaviour;
pub mod controller;
pub mod drivers;
pub mod executor;
pub mod hal;
pub mod logger;
pub mod random;
pub mod reference_model;
pub mod script;
pub mod vector;

pub use behaviour::WheelSpeeds;
pub use controller::{Controller, Robot, StepOutcome};
pub use executor::Executor;
pub use logger::{Entry, FrameEncoder, LogError, Logger, TraceQueue};
pub use random::RobotRng;
pub use reference_model::ReferenceModel;
