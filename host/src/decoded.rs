//! Decoded trace records as typed, serialisable rows: the JSON lines of `pfsm decode`, with the
//! device and fault names that its CSV and MCAP outputs share.

use pfsm_shared::trace::{Device, FaultKind, Record};
use serde::Serialize;

/// One JSON line of `pfsm decode`; `kind` says which record it is.
#[derive(Debug, Clone, PartialEq, Serialize)]
#[serde(tag = "kind", rename_all = "lowercase")]
pub enum DecodedRecord {
    /// A robot's header.
    Header {
        robot: u16,
        /// Trace format version.
        version: u8,
        run: u32,
        seed: u64,
        /// The machine that ran, as an AutoMoDe string.
        machine: String,
        control_period_ms: u16,
    },
    /// One control step.
    Step {
        robot: u16,
        /// Step number, 0 = the robot's first step.
        index: u32,
        state: u8,
        /// Whether the state was entered at this step.
        entering: bool,
        /// `black`, `gray` or `white`.
        ground: &'static str,
        neighbours: u8,
        /// The transition fired at the end of the step (null when none).
        fired: Option<u8>,
    },
    /// A device fault at step `index`.
    Fault {
        robot: u16,
        index: u32,
        /// See [`device_name`].
        device: String,
        /// See [`fault_name`].
        fault: String,
    },
    /// Records dropped at step `index` because the robot's buffer was full.
    Overflow {
        robot: u16,
        index: u32,
        dropped: u32,
    },
    /// The end of a robot's trace after `steps` steps.
    End { robot: u16, steps: u32 },
    /// A run record: the swarm's score.
    Run {
        run: u32,
        score: f64,
        robots: u16,
        steps: u32,
    },
    /// The mission record: which mission the run was measured on, with its sensor settings.
    Mission {
        mission: &'static str,
        rab_range: f32,
        light_intensity: f32,
        wheel_noise: f32,
        proximity_noise: f32,
        light_noise: f32,
        ground_noise: f32,
        packet_loss: f32,
    },
}

impl From<&Record> for DecodedRecord {
    fn from(record: &Record) -> Self {
        match record {
            Record::Header(h) => Self::Header {
                robot: h.robot,
                version: h.version,
                run: h.run,
                seed: h.seed,
                machine: h.machine.to_string(),
                control_period_ms: h.control_period_ms,
            },
            Record::Step { robot, index, step } => Self::Step {
                robot: *robot,
                index: *index,
                state: step.state,
                entering: step.entering,
                ground: step.observation.ground.name(),
                neighbours: step.observation.neighbours,
                fired: step.fired,
            },
            Record::Fault { robot, fault } => Self::Fault {
                robot: *robot,
                index: fault.step,
                device: device_name(fault.device),
                fault: fault_name(fault.kind),
            },
            Record::Overflow { robot, overflow } => Self::Overflow {
                robot: *robot,
                index: overflow.step,
                dropped: overflow.dropped,
            },
            Record::End { robot, end } => Self::End {
                robot: *robot,
                steps: end.steps,
            },
            Record::Run(r) => Self::Run {
                run: r.run,
                score: r.score,
                robots: r.robots,
                steps: r.steps,
            },
            Record::Mission(m) => Self::Mission {
                mission: m.mission.name(),
                rab_range: m.rab_range,
                light_intensity: m.light_intensity,
                wheel_noise: m.wheel_noise,
                proximity_noise: m.proximity_noise,
                light_noise: m.light_noise,
                ground_noise: m.ground_noise,
                packet_loss: m.packet_loss,
            },
        }
    }
}

/// A mission record's settings as `key=value` words.
pub fn mission_settings(m: &pfsm_shared::trace::MissionRecord) -> String {
    format!(
        "mission={} rab_range={} light_intensity={} wheel_noise={} proximity_noise={} \
         light_noise={} ground_noise={} packet_loss={}",
        m.mission,
        m.rab_range,
        m.light_intensity,
        m.wheel_noise,
        m.proximity_noise,
        m.light_noise,
        m.ground_noise,
        m.packet_loss
    )
}

/// Name of a device: `ground`, `range-and-bearing`, `proximity`, `wheels` or `unknown-N`.
pub fn device_name(d: Device) -> String {
    match d {
        Device::GroundSensor => "ground".into(),
        Device::RangeAndBearing => "range-and-bearing".into(),
        Device::Proximity => "proximity".into(),
        Device::Wheels => "wheels".into(),
        Device::Unknown(c) => format!("unknown-{c}"),
    }
}

/// Name of a fault: `nack`, `bus`, `bad-data`, `absent`, `recovered` or `unknown-N`.
pub fn fault_name(k: FaultKind) -> String {
    match k {
        FaultKind::Nack => "nack".into(),
        FaultKind::Bus => "bus".into(),
        FaultKind::BadData => "bad-data".into(),
        FaultKind::Absent => "absent".into(),
        FaultKind::Recovered => "recovered".into(),
        FaultKind::Unknown(c) => format!("unknown-{c}"),
    }
}
