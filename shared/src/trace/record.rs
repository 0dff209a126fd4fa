//! Logical trace records, independent of their byte layout.

use serde::{Deserialize, Serialize};

use crate::machine::Machine;
use crate::observation::Observation;

/// Version of the trace format written by this crate.
pub const FORMAT_VERSION: u8 = 1;

/// Written once per robot and run, before any step: who, which run, which machine.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Header {
    pub version: u8,
    pub robot: u16,
    pub run: u32,
    /// Seed of the robot's random generator (same seed, same run).
    pub seed: u64,
    pub machine: Machine,
    pub control_period_ms: u16,
}

/// One control step as the estimator needs it.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub struct Step {
    /// State the machine was in during this step (its behaviour set the wheels).
    pub state: u8,
    /// True on the first step in a state, when no condition is evaluated.
    pub entering: bool,
    pub observation: Observation,
    /// Index (in the state's written order) of the transition that fired, if any; it takes effect
    /// at the next step.
    pub fired: Option<u8>,
}

/// A device the controller talks to.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub enum Device {
    GroundSensor,
    RangeAndBearing,
    Proximity,
    Wheels,
    /// A device id this version does not know.
    Unknown(u8),
}

impl Device {
    /// The device's one-byte code on the wire.
    pub const fn code(self) -> u8 {
        match self {
            Device::GroundSensor => 0,
            Device::RangeAndBearing => 1,
            Device::Proximity => 2,
            Device::Wheels => 3,
            Device::Unknown(code) => code,
        }
    }

    /// The device with wire code `code`; codes this version does not know stay readable.
    pub const fn from_code(code: u8) -> Device {
        match code {
            0 => Device::GroundSensor,
            1 => Device::RangeAndBearing,
            2 => Device::Proximity,
            3 => Device::Wheels,
            other => Device::Unknown(other),
        }
    }
}

/// What went wrong with a device.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub enum FaultKind {
    /// The device did not acknowledge its address.
    Nack,
    /// Any other bus error (arbitration loss, overrun, ...).
    Bus,
    /// The device answered with data that fails its own checks.
    BadData,
    /// The device is not fitted (e.g. no ground module answered at start-up).
    Absent,
    /// The device answers again after a fault.
    Recovered,
    /// A fault kind this version does not know.
    Unknown(u8),
}

impl FaultKind {
    /// The fault kind's one-byte code on the wire.
    pub const fn code(self) -> u8 {
        match self {
            FaultKind::Nack => 0,
            FaultKind::Bus => 1,
            FaultKind::BadData => 2,
            FaultKind::Absent => 3,
            FaultKind::Recovered => 4,
            FaultKind::Unknown(code) => code,
        }
    }

    /// The fault kind with wire code `code`; codes this version does not know stay readable.
    pub const fn from_code(code: u8) -> FaultKind {
        match code {
            0 => FaultKind::Nack,
            1 => FaultKind::Bus,
            2 => FaultKind::BadData,
            3 => FaultKind::Absent,
            4 => FaultKind::Recovered,
            other => FaultKind::Unknown(other),
        }
    }
}

/// A device fault seen at `step`; the robot stopped its wheels for that step.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub struct Fault {
    pub step: u32,
    pub device: Device,
    pub kind: FaultKind,
}

/// The logger's queue was full: `dropped` frames were lost before `step`.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub struct Overflow {
    pub step: u32,
    pub dropped: u32,
}

/// The robot's trace ends after `steps` control steps.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub struct End {
    pub steps: u32,
}

/// The outcome of a run of the whole swarm, written by whoever measured it (the simulator, or a
/// person for real robots).
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct RunRecord {
    pub run: u32,
    /// The swarm's score (e.g. objects delivered in foraging).
    pub score: f64,
    pub robots: u16,
    pub steps: u32,
}

/// Which mission a run was measured on. Its code is what a [`MissionRecord`] stores; a run dump
/// without one is a foraging run (the only mission before the record existed).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum MissionKind {
    /// AutoMoDe's two-source foraging: objects delivered to the nest.
    #[default]
    Foraging,
    /// Aggregation with ambient cues: robot-steps on the black disc.
    Aggregation,
    /// Grid exploration: minus the mean age of 100 cells, summed over the run.
    GridExploration,
}

impl MissionKind {
    /// Every mission, in code order.
    pub const ALL: [MissionKind; 3] = [
        MissionKind::Foraging,
        MissionKind::Aggregation,
        MissionKind::GridExploration,
    ];

    /// The byte a mission record stores.
    pub const fn code(self) -> u8 {
        match self {
            MissionKind::Foraging => 0,
            MissionKind::Aggregation => 1,
            MissionKind::GridExploration => 2,
        }
    }

    pub const fn from_code(code: u8) -> Option<MissionKind> {
        match code {
            0 => Some(MissionKind::Foraging),
            1 => Some(MissionKind::Aggregation),
            2 => Some(MissionKind::GridExploration),
            _ => None,
        }
    }

    /// The name the command line and the reports use.
    pub const fn name(self) -> &'static str {
        match self {
            MissionKind::Foraging => "foraging",
            MissionKind::Aggregation => "aggregation",
            MissionKind::GridExploration => "grid-exploration",
        }
    }

    pub fn from_name(name: &str) -> Option<MissionKind> {
        MissionKind::ALL.into_iter().find(|m| m.name() == name)
    }
}

impl core::fmt::Display for MissionKind {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        f.write_str(self.name())
    }
}

/// The mission and sensor settings a run was simulated with, written after its run record so
/// that a dump says by itself how it may be read (tools refuse to mix missions).
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct MissionRecord {
    pub mission: MissionKind,
    /// Range-and-bearing range between robot centres, metres.
    pub rab_range: f32,
    /// The light's intensity; 0 when the mission has no light.
    pub light_intensity: f32,
    /// Relative wheel-speed noise (standard deviation).
    pub wheel_noise: f32,
    /// Half-widths of the uniform noise on proximity, light and ground readings.
    pub proximity_noise: f32,
    pub light_noise: f32,
    pub ground_noise: f32,
    /// Chance that a range-and-bearing message is lost.
    pub packet_loss: f32,
}

/// The robot id that run records are written under: no robot writes them, the swarm's measurer
/// does. Robot ids are 0..=65534.
pub const SWARM: u16 = u16::MAX;

/// One decoded record, in the order it appears in a dump, tagged with the robot that wrote it.
///
/// The header holds a whole machine, so the enum is large; without an allocator it cannot be boxed,
/// and decoders build records in place rather than moving them.
#[allow(clippy::large_enum_variant)]
#[derive(Clone, Debug, PartialEq)]
pub enum Record {
    Header(Header),
    /// Step number `index` (0 = the robot's first step) of robot `robot`.
    Step {
        robot: u16,
        index: u32,
        step: Step,
    },
    Fault {
        robot: u16,
        fault: Fault,
    },
    Overflow {
        robot: u16,
        overflow: Overflow,
    },
    End {
        robot: u16,
        end: End,
    },
    Run(RunRecord),
    /// Written by [`SWARM`], like the run record.
    Mission(MissionRecord),
}

impl Record {
    /// The robot that wrote the record ([`SWARM`] for run records).
    pub fn robot(&self) -> u16 {
        match self {
            Record::Header(h) => h.robot,
            Record::Step { robot, .. }
            | Record::Fault { robot, .. }
            | Record::Overflow { robot, .. }
            | Record::End { robot, .. } => *robot,
            Record::Run(_) | Record::Mission(_) => SWARM,
        }
    }
}
