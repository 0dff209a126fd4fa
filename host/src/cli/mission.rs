//! `--mission`: the mission a command simulates, one argument shared by every command that runs
//! the simulator (`simulate`, `design`, `reproduce`, and any later one: flatten [`MissionChoice`]).

use clap::{Args, ValueEnum};
use pfsm_shared::trace::MissionKind;
use sim_hal::Mission;

#[derive(Clone, Copy, Debug, PartialEq, Eq, ValueEnum)]
pub enum MissionArg {
    /// AutoMoDe's foraging: score = objects delivered to the nest.
    Foraging,
    /// Aggregation with ambient cues: score = robot-steps on the black disc.
    Aggregation,
    /// Grid exploration: score = minus the cells' ages summed over the run, over 100 (negative).
    #[value(name = "grid-exploration")]
    GridExploration,
}

impl MissionArg {
    pub fn kind(self) -> MissionKind {
        match self {
            MissionArg::Foraging => MissionKind::Foraging,
            MissionArg::Aggregation => MissionKind::Aggregation,
            MissionArg::GridExploration => MissionKind::GridExploration,
        }
    }

    /// The mission with its scenario's settings.
    pub fn mission(self) -> Mission {
        Mission::of(self.kind())
    }
}

/// The `--mission` argument, to flatten into a command's arguments.
#[derive(Clone, Copy, Debug, Args)]
pub struct MissionChoice {
    /// The mission to simulate (its arena, floor, light, sensors and score).
    #[arg(long, value_enum, default_value_t = MissionArg::Foraging)]
    pub mission: MissionArg,
}
