//! `pfsm decode --format mcap`: the file read back with the `mcap` crate holds every decoded record
//! (steps on one channel per robot, events, the run record, headers as metadata), with timestamps
//! at the control period; and the CSV output reads back with a CSV reader.
#![cfg(feature = "mcap")]

#[path = "cli_common/mod.rs"]
mod cli_common;
use cli_common::pfsm;

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

use pfsm_host::mcap_export::{write_mcap, EventMessage, RunMessage, StepMessage};
use pfsm_shared::trace::{
    encode_run, Decoder, End, Header, Record, RunRecord, Step, TraceWriter, FORMAT_VERSION,
    MAX_FRAME,
};
use pfsm_shared::{parse, Ground, Observation};

const FORAGING: &str = "--nstates 2 --s0 0 --rwm0 5 --n0 1 --n0x0 0 --c0x0 0 --p0x0 0.54 --s1 2 --n1 1 --n1x0 0 --c1x0 2 --p1x0 0.12";

fn scratch(name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("pfsm-mcap-{}-{name}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

/// A robot's dump: header, `steps` steps (a firing every 10 steps), end.
fn robot_dump(robot: u16, run: u32, steps: u32, period_ms: u16) -> Vec<u8> {
    let machine = parse(FORAGING).unwrap();
    let mut w = TraceWriter::new(robot).unwrap();
    let mut out = Vec::new();
    let mut buf = [0u8; MAX_FRAME];
    let header = Header {
        version: FORMAT_VERSION,
        robot,
        run,
        seed: 7,
        machine,
        control_period_ms: period_ms,
    };
    let n = w.header(&header, &mut buf).unwrap();
    out.extend_from_slice(&buf[..n]);
    let mut state = 0u8;
    let mut entering = true;
    for i in 0..steps {
        let fired = (!entering && i % 10 == 9).then_some(0u8);
        let step = Step {
            state,
            entering,
            observation: Observation {
                ground: if state == 0 {
                    Ground::Black
                } else {
                    Ground::White
                },
                neighbours: (i % 3) as u8,
            },
            fired,
        };
        if let Some(n) = w.step(&step, &mut buf).unwrap() {
            out.extend_from_slice(&buf[..n]);
        }
        entering = fired.is_some();
        if fired.is_some() {
            state = 1 - state;
        }
    }
    let n = w.flush(&mut buf).unwrap();
    out.extend_from_slice(&buf[..n]);
    let n = w.end(&End { steps }, &mut buf).unwrap();
    out.extend_from_slice(&buf[..n]);
    out
}

fn write(dir: &Path, name: &str, bytes: &[u8]) -> String {
    let p = dir.join(name);
    std::fs::write(&p, bytes).unwrap();
    p.to_str().unwrap().to_owned()
}

/// A run dump: two robots of 300 steps (robot 1 with a 50 ms period) and a run record.
fn run_dump() -> Vec<u8> {
    let mut bytes = robot_dump(0, 4, 300, 100);
    bytes.extend(robot_dump(1, 4, 300, 50));
    let mut frame = [0u8; 64];
    let record = RunRecord {
        run: 4,
        score: 37.0,
        robots: 2,
        steps: 300,
    };
    let n = encode_run(&record, 0, &mut frame).unwrap();
    bytes.extend_from_slice(&frame[..n]);
    bytes
}

/// Messages per topic, in file order, as (log time, JSON).
type Topics = BTreeMap<String, Vec<(u64, serde_json::Value)>>;

fn read_back(mcap_bytes: &[u8]) -> (Topics, BTreeMap<String, String>) {
    let mut topics = Topics::new();
    for message in mcap::MessageStream::new(mcap_bytes).expect("an MCAP file") {
        let message = message.expect("an intact message");
        let schema = message.channel.schema.as_ref().expect("a schema");
        assert_eq!(schema.encoding, "jsonschema");
        assert_eq!(message.channel.message_encoding, "json");
        assert_eq!(message.log_time, message.publish_time);
        let json = serde_json::from_slice(&message.data).expect("JSON message");
        topics
            .entry(message.channel.topic.clone())
            .or_default()
            .push((message.log_time, json));
    }
    let summary = mcap::Summary::read(mcap_bytes).unwrap().expect("a summary");
    let mut metadata = BTreeMap::new();
    for index in &summary.metadata_indexes {
        let record = mcap::read::metadata(mcap_bytes, index).unwrap();
        for (key, value) in record.metadata {
            metadata.insert(format!("{}/{key}", record.name), value);
        }
    }
    (topics, metadata)
}

#[test]
fn mcap_holds_every_decoded_record() {
    let bytes = run_dump();
    let mut out = std::io::Cursor::new(Vec::new());
    let counts = write_mcap(Decoder::new(&bytes), &mut out).unwrap();
    let file = out.into_inner();
    assert_eq!(counts.robots, 2);
    assert_eq!(counts.messages, 600 + 2 + 1);
    assert_eq!(counts.metadata, 3);
    let (topics, metadata) = read_back(&file);
    let names: Vec<&str> = topics.keys().map(String::as_str).collect();
    assert_eq!(
        names,
        [
            "/robot/0",
            "/robot/0/events",
            "/robot/1",
            "/robot/1/events",
            "/run"
        ]
    );

    // Every decoded step, in order, on its robot's channel, at index × period.
    for (robot, period_ms) in [(0u16, 100u64), (1, 50)] {
        let decoded: Vec<StepMessage> = Decoder::new(&bytes)
            .filter_map(|r| match r {
                Record::Step {
                    robot: r,
                    index,
                    step,
                } if r == robot => Some(StepMessage {
                    robot,
                    index,
                    state: step.state,
                    entering: step.entering,
                    ground: step.observation.ground.name().to_owned(),
                    neighbours: step.observation.neighbours,
                    fired: step.fired,
                }),
                _ => None,
            })
            .collect();
        let read = &topics[&format!("/robot/{robot}")];
        assert_eq!(decoded.len(), 300);
        assert_eq!(read.len(), decoded.len());
        for ((time, json), step) in read.iter().zip(&decoded) {
            let message: StepMessage = serde_json::from_value(json.clone()).unwrap();
            assert_eq!(&message, step);
            assert_eq!(*time, u64::from(step.index) * period_ms * 1_000_000);
        }
        let events = &topics[&format!("/robot/{robot}/events")];
        let end: EventMessage = serde_json::from_value(events[0].1.clone()).unwrap();
        assert_eq!((end.kind.as_str(), end.index), ("end", 300));
        assert_eq!(events[0].0, 300 * period_ms * 1_000_000);
        assert_eq!(metadata[&format!("robot {robot}/machine")], FORAGING);
        assert_eq!(metadata[&format!("robot {robot}/seed")], "7");
        assert_eq!(
            metadata[&format!("robot {robot}/control_period_ms")],
            period_ms.to_string()
        );
    }
    // Robot 0 fired at step 9 and entered state 1 at step 10.
    let steps = &topics["/robot/0"];
    assert_eq!(steps[9].1["fired"], 0);
    assert_eq!(
        (
            steps[10].1["state"].as_u64(),
            steps[10].1["entering"].as_bool()
        ),
        (Some(1), Some(true))
    );
    assert!(steps[11].1["fired"].is_null());

    let run: RunMessage = serde_json::from_value(topics["/run"][0].1.clone()).unwrap();
    assert_eq!(
        (run.run, run.score, run.robots, run.steps),
        (4, 37.0, 2, 300)
    );
    assert_eq!(run.reward, Some(18.5));
    assert_eq!(metadata["run/score"], "37");

    // Same dump, same bytes.
    let mut again = std::io::Cursor::new(Vec::new());
    write_mcap(Decoder::new(&bytes), &mut again).unwrap();
    assert_eq!(again.into_inner(), file);
}

#[test]
fn decode_cli_writes_mcap_and_needs_a_file() {
    let dir = scratch("cli");
    let dump = write(&dir, "run.bin", &run_dump());
    let target = dir.join("run.mcap");
    let (code, out, err) = pfsm(&[
        "decode",
        "--format",
        "mcap",
        "-o",
        target.to_str().unwrap(),
        &dump,
    ]);
    assert_eq!(code, 0, "{err}");
    assert!(out.is_empty());
    assert!(err.contains("no damage"), "{err}");
    let (topics, _) = read_back(&std::fs::read(&target).unwrap());
    assert_eq!(topics["/robot/1"].len(), 300);

    let (code, _, err) = pfsm(&["decode", "--format", "mcap", &dump]);
    assert_eq!(code, 2, "{err}");
    assert!(err.contains("-o FILE"), "{err}");
    let missing = dir.join("no-such-dir").join("x.mcap");
    let (code, _, err) = pfsm(&[
        "decode",
        "--format",
        "mcap",
        "-o",
        missing.to_str().unwrap(),
        &dump,
    ]);
    assert_eq!(code, 2);
    assert!(err.contains("cannot create"), "{err}");
}

#[test]
fn damaged_dumps_still_export_their_intact_records() {
    let mut bytes = run_dump();
    // Cut the file in the middle of robot 1's frames: robot 0 stays whole.
    bytes.truncate(bytes.len() * 3 / 4);
    let decoded_steps = Decoder::new(&bytes)
        .filter(|r| matches!(r, Record::Step { .. }))
        .count();
    let mut out = std::io::Cursor::new(Vec::new());
    write_mcap(Decoder::new(&bytes), &mut out).unwrap();
    let (topics, _) = read_back(&out.into_inner());
    let exported: usize = topics
        .iter()
        .filter(|(t, _)| !t.ends_with("/events") && t.as_str() != "/run")
        .map(|(_, m)| m.len())
        .sum();
    assert_eq!(exported, decoded_steps);
    assert_eq!(topics["/robot/0"].len(), 300);
}

#[test]
fn csv_output_reads_back_with_a_csv_reader() {
    // Every row has the header's nine fields, the free-text detail column included.
    let dir = scratch("csv");
    let dump = write(&dir, "run.bin", &run_dump());
    let (code, text, _) = pfsm(&["decode", "--format", "csv", &dump]);
    assert_eq!(code, 0);
    let mut reader = csv::Reader::from_reader(text.as_bytes());
    let rows: Vec<csv::StringRecord> = reader.records().map(Result::unwrap).collect();
    assert_eq!(rows.len(), 2 + 600 + 2 + 1);
    assert!(rows.iter().all(|r| r.len() == 9));
    assert!(rows[0][8].ends_with(&format!("machine={FORAGING}")));
    assert_eq!(
        &rows[rows.len() - 1][8],
        "run=4 score=37 robots=2 steps=300"
    );
}
