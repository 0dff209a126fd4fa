//! Host-side arena simulator of the ARGoS e-puck: missions as data, kinematic physics with contact
//! resolution, and the ARGoS sensor models, stepped at the controller's 10 Hz.
//!
//! The physical world ([`World`]) knows nothing of controllers: a runner reads
//! [`SensorReadings`] with [`World::sense`], hands them to a controller (directly or through
//! simulated devices) and commands wheels with [`World::set_wheels`] before [`World::step`].

mod arena;
pub mod devices;
mod floor;
mod geometry;
mod grid;
mod mission;
mod model;
mod neighbourhood;
mod physics;
mod reward;
mod rng;
mod sensing;
mod sensors;
pub mod swarm;
mod world;

pub use arena::{Arena, Wall};
pub use floor::{Floor, Patch, Shape, BLACK, GREY, WHITE};
pub use geometry::{normalize_angle, ArenaVector, Rect, Vec2};
pub use mission::{
    Light, Mission, MissionError, Noise, Placement, ScoreRule, FORAGING_STEPS, MAX_WALLS,
};
pub use model::{
    ProximityRays, BODY_HEIGHT, PROXIMITY_RANGE, PROXIMITY_RING_RADIUS, RAB_ELEVATION,
};
pub use physics::drive;
pub use reward::RewardDetector;
pub use sensors::{light_angle_factor, light_response, proximity_response, Packet, SensorReadings};
pub use swarm::{
    record, replay, run, run_score, senses_read_by, Faults, Mode, Recording, RunConfig, RunError,
    RunOutcome,
};
pub use world::{Pose, Senses, SimError, World};
