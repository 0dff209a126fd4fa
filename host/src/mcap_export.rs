//! A trace dump as an MCAP file, for Foxglove and the `mcap` tools.
//!
//! Layout (every message JSON-encoded, with a JSON Schema):
//! - channel `/robot/<id>` (schema `pfsm.Step`): one message per control step with the state, whether
//!   it was just entered, the ground class, the neighbour count and the transition fired;
//! - channel `/robot/<id>/events` (schema `pfsm.Event`): the robot's device faults, buffer overflows
//!   and end-of-trace record;
//! - channel `/run` (schema `pfsm.Run`): the run record of a run dump — the swarm's score F and the
//!   per-robot reward F / n, the only reward the trace format records (robots log no reward events);
//! - one metadata record `robot <id>` per robot header (format version, run, seed, machine, control
//!   period), and `run` for the run record.
//!
//! Log and publish times are the step index times the robot's control period (from its header;
//! [`CONTROL_PERIOD_MS`] when the header was lost), so a 120 s run spans 120 s in Foxglove. Records
//! without a step (the run record) are stamped at the run's end. Messages are written in decoding
//! order; the file is unchunked and uncompressed, so the same dump always gives the same bytes.

use std::collections::BTreeMap;
use std::io::{Seek, Write};

use pfsm_shared::robot::CONTROL_PERIOD_MS;
use pfsm_shared::trace::{Header, Record};
use serde::Serialize;

use crate::decoded::{device_name, fault_name};

/// Why an MCAP file could not be written.
#[derive(Debug, thiserror::Error)]
pub enum McapExportError {
    #[error("cannot write the MCAP file: {0}")]
    Mcap(#[from] mcap::McapError),
    #[error("cannot serialise an MCAP message: {0}")]
    Json(#[from] serde_json::Error),
}

/// Topic of a robot's steps.
pub fn step_topic(robot: u16) -> String {
    format!("/robot/{robot}")
}

/// Topic of a robot's faults, overflows and end record.
pub fn event_topic(robot: u16) -> String {
    format!("/robot/{robot}/events")
}

/// Topic of the run record.
pub const RUN_TOPIC: &str = "/run";

/// Nanoseconds per millisecond: MCAP times are in nanoseconds.
const NANOS_PER_MS: u64 = 1_000_000;

/// A `pfsm.Step` message: one control step of one robot.
#[derive(Debug, Clone, PartialEq, Serialize, serde::Deserialize)]
pub struct StepMessage {
    pub robot: u16,
    /// Step number, 0 = the robot's first step.
    pub index: u32,
    /// The state the robot is in during this step.
    pub state: u8,
    /// Whether the state was entered at this step.
    pub entering: bool,
    /// Ground class under the robot: `black`, `gray` or `white`.
    pub ground: String,
    /// Robots perceived within range.
    pub neighbours: u8,
    /// Index of the transition that fired at the end of the step, if one did.
    pub fired: Option<u8>,
}

/// A `pfsm.Event` message: a fault, an overflow or the end of a robot's trace.
#[derive(Debug, Clone, PartialEq, Serialize, serde::Deserialize)]
pub struct EventMessage {
    pub robot: u16,
    /// `fault`, `overflow` or `end`.
    pub kind: String,
    /// The step the event belongs to (for `end`: the number of steps).
    pub index: u32,
    /// Faults: the device (`ground`, `range-and-bearing`, `proximity`, `wheels`, `unknown-N`).
    pub device: Option<String>,
    /// Faults: what happened (`nack`, `bus`, `bad-data`, `absent`, `recovered`, `unknown-N`).
    pub fault: Option<String>,
    /// Overflows: records dropped.
    pub dropped: Option<u32>,
}

/// A `pfsm.Run` message: the run record.
#[derive(Debug, Clone, PartialEq, Serialize, serde::Deserialize)]
pub struct RunMessage {
    pub run: u32,
    /// The swarm's score F.
    pub score: f64,
    pub robots: u16,
    pub steps: u32,
    /// The per-robot reward F / n (absent when the record claims no robots).
    pub reward: Option<f64>,
}

const STEP_SCHEMA: &str = r#"{"$schema":"https://json-schema.org/draft/2020-12/schema","title":"pfsm.Step","description":"One control step of one robot","type":"object","properties":{"robot":{"type":"integer","minimum":0},"index":{"type":"integer","minimum":0,"description":"step number, 0 = first"},"state":{"type":"integer","minimum":0},"entering":{"type":"boolean","description":"the state was entered at this step"},"ground":{"type":"string","enum":["black","gray","white"]},"neighbours":{"type":"integer","minimum":0},"fired":{"type":["integer","null"],"description":"transition fired at the end of the step"}},"required":["robot","index","state","entering","ground","neighbours","fired"]}"#;

const EVENT_SCHEMA: &str = r#"{"$schema":"https://json-schema.org/draft/2020-12/schema","title":"pfsm.Event","description":"A device fault, a buffer overflow or the end of a robot's trace","type":"object","properties":{"robot":{"type":"integer","minimum":0},"kind":{"type":"string","enum":["fault","overflow","end"]},"index":{"type":"integer","minimum":0},"device":{"type":["string","null"]},"fault":{"type":["string","null"]},"dropped":{"type":["integer","null"]}},"required":["robot","kind","index"]}"#;

const RUN_SCHEMA: &str = r#"{"$schema":"https://json-schema.org/draft/2020-12/schema","title":"pfsm.Run","description":"The run record: the swarm's score","type":"object","properties":{"run":{"type":"integer","minimum":0},"score":{"type":"number","description":"the swarm's score F"},"robots":{"type":"integer","minimum":0},"steps":{"type":"integer","minimum":0},"reward":{"type":["number","null"],"description":"per-robot reward F / n"}},"required":["run","score","robots","steps"]}"#;

/// The metadata of a robot header.
pub fn header_metadata(h: &Header) -> BTreeMap<String, String> {
    BTreeMap::from([
        ("robot".to_owned(), h.robot.to_string()),
        ("version".to_owned(), h.version.to_string()),
        ("run".to_owned(), h.run.to_string()),
        ("seed".to_owned(), h.seed.to_string()),
        ("machine".to_owned(), h.machine.to_string()),
        (
            "control_period_ms".to_owned(),
            h.control_period_ms.to_string(),
        ),
    ])
}

/// What [`write_mcap`] wrote.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct McapCounts {
    pub robots: usize,
    pub messages: u64,
    pub metadata: usize,
}

/// Channels and per-channel sequence numbers, created as robots appear.
struct Channels {
    step_schema: u16,
    event_schema: u16,
    run_schema: u16,
    /// robot → (step channel, event channel).
    robots: BTreeMap<u16, (u16, u16)>,
    run: Option<u16>,
    /// channel → next sequence number.
    sequence: BTreeMap<u16, u32>,
    /// robot → control period in ms, from its header.
    period_ms: BTreeMap<u16, u16>,
}

impl Channels {
    fn robot<W: Write + Seek>(
        &mut self,
        writer: &mut mcap::Writer<W>,
        robot: u16,
    ) -> Result<(u16, u16), McapExportError> {
        if let Some(ids) = self.robots.get(&robot) {
            return Ok(*ids);
        }
        let none = BTreeMap::new();
        let steps = writer.add_channel(self.step_schema, &step_topic(robot), "json", &none)?;
        let events = writer.add_channel(self.event_schema, &event_topic(robot), "json", &none)?;
        self.robots.insert(robot, (steps, events));
        Ok((steps, events))
    }

    fn next_sequence(&mut self, channel: u16) -> u32 {
        let next = self.sequence.entry(channel).or_insert(0);
        *next += 1;
        *next
    }

    /// Nanoseconds at step `index` of `robot`.
    fn time(&self, robot: u16, index: u32) -> u64 {
        let period = self
            .period_ms
            .get(&robot)
            .copied()
            .unwrap_or(CONTROL_PERIOD_MS);
        u64::from(index) * u64::from(period) * NANOS_PER_MS
    }
}

/// Writes `records` (a decoded dump, in decoding order) as an MCAP file into `out`.
pub fn write_mcap<W: Write + Seek>(
    records: impl IntoIterator<Item = Record>,
    out: W,
) -> Result<McapCounts, McapExportError> {
    let options = mcap::WriteOptions::new()
        .compression(None)
        .use_chunks(false)
        .profile("")
        .library(concat!("pfsm-host ", env!("CARGO_PKG_VERSION")));
    let mut writer = options.create(out)?;
    let mut channels = Channels {
        step_schema: writer.add_schema("pfsm.Step", "jsonschema", STEP_SCHEMA.as_bytes())?,
        event_schema: writer.add_schema("pfsm.Event", "jsonschema", EVENT_SCHEMA.as_bytes())?,
        run_schema: writer.add_schema("pfsm.Run", "jsonschema", RUN_SCHEMA.as_bytes())?,
        robots: BTreeMap::new(),
        run: None,
        sequence: BTreeMap::new(),
        period_ms: BTreeMap::new(),
    };
    let mut counts = McapCounts::default();
    let mut last_time = 0u64;
    for record in records {
        let (channel, time, data) = match record {
            Record::Header(h) => {
                channels.robot(&mut writer, h.robot)?;
                if h.control_period_ms > 0 {
                    channels.period_ms.insert(h.robot, h.control_period_ms);
                }
                writer.write_metadata(&mcap::records::Metadata {
                    name: format!("robot {}", h.robot),
                    metadata: header_metadata(&h),
                })?;
                counts.metadata += 1;
                continue;
            }
            Record::Step { robot, index, step } => {
                let message = StepMessage {
                    robot,
                    index,
                    state: step.state,
                    entering: step.entering,
                    ground: step.observation.ground.name().to_owned(),
                    neighbours: step.observation.neighbours,
                    fired: step.fired,
                };
                let (steps, _) = channels.robot(&mut writer, robot)?;
                (
                    steps,
                    channels.time(robot, index),
                    serde_json::to_vec(&message)?,
                )
            }
            Record::Fault { robot, fault } => {
                let message = EventMessage {
                    robot,
                    kind: "fault".into(),
                    index: fault.step,
                    device: Some(device_name(fault.device)),
                    fault: Some(fault_name(fault.kind)),
                    dropped: None,
                };
                let (_, events) = channels.robot(&mut writer, robot)?;
                let time = channels.time(robot, fault.step);
                (events, time, serde_json::to_vec(&message)?)
            }
            Record::Overflow { robot, overflow } => {
                let message = EventMessage {
                    robot,
                    kind: "overflow".into(),
                    index: overflow.step,
                    device: None,
                    fault: None,
                    dropped: Some(overflow.dropped),
                };
                let (_, events) = channels.robot(&mut writer, robot)?;
                let time = channels.time(robot, overflow.step);
                (events, time, serde_json::to_vec(&message)?)
            }
            Record::End { robot, end } => {
                let message = EventMessage {
                    robot,
                    kind: "end".into(),
                    index: end.steps,
                    device: None,
                    fault: None,
                    dropped: None,
                };
                let (_, events) = channels.robot(&mut writer, robot)?;
                let time = channels.time(robot, end.steps);
                (events, time, serde_json::to_vec(&message)?)
            }
            Record::Mission(m) => {
                let metadata = crate::decoded::mission_settings(&m)
                    .split(' ')
                    .filter_map(|w| w.split_once('='))
                    .map(|(k, v)| (k.to_owned(), v.to_owned()))
                    .collect();
                writer.write_metadata(&mcap::records::Metadata {
                    name: "mission".into(),
                    metadata,
                })?;
                counts.metadata += 1;
                continue;
            }
            Record::Run(r) => {
                let message = RunMessage {
                    run: r.run,
                    score: r.score,
                    robots: r.robots,
                    steps: r.steps,
                    reward: (r.robots > 0).then(|| r.score / f64::from(r.robots)),
                };
                let channel = match channels.run {
                    Some(id) => id,
                    None => {
                        let none = BTreeMap::new();
                        let id =
                            writer.add_channel(channels.run_schema, RUN_TOPIC, "json", &none)?;
                        channels.run = Some(id);
                        id
                    }
                };
                let mut metadata = BTreeMap::from([
                    ("run".to_owned(), r.run.to_string()),
                    ("score".to_owned(), r.score.to_string()),
                    ("robots".to_owned(), r.robots.to_string()),
                    ("steps".to_owned(), r.steps.to_string()),
                ]);
                if let Some(reward) = message.reward {
                    metadata.insert("reward".to_owned(), reward.to_string());
                }
                writer.write_metadata(&mcap::records::Metadata {
                    name: "run".into(),
                    metadata,
                })?;
                counts.metadata += 1;
                // At the run's end, with the robots' (common) control period.
                let period = channels.period_ms.values().next().copied();
                let period = u64::from(period.unwrap_or(CONTROL_PERIOD_MS));
                let time = (u64::from(r.steps) * period * NANOS_PER_MS).max(last_time);
                (channel, time, serde_json::to_vec(&message)?)
            }
        };
        last_time = last_time.max(time);
        let header = mcap::records::MessageHeader {
            channel_id: channel,
            sequence: channels.next_sequence(channel),
            log_time: time,
            publish_time: time,
        };
        writer.write_to_known_channel(&header, &data)?;
        counts.messages += 1;
    }
    counts.robots = channels.robots.len();
    writer.finish()?;
    Ok(counts)
}
