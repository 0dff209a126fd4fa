//! `pfsm decode` and `pfsm run assemble` on dumps written with the shared trace writer.

#[path = "cli_common/mod.rs"]
mod cli_common;
use cli_common::pfsm;

use std::path::{Path, PathBuf};

use pfsm_shared::trace::{End, Header, Step, TraceWriter, FORMAT_VERSION, MAX_FRAME};
use pfsm_shared::{parse, Ground, Observation};

const FORAGING: &str = "--nstates 2 --s0 0 --rwm0 5 --n0 1 --n0x0 0 --c0x0 0 --p0x0 0.54 --s1 2 --n1 1 --n1x0 0 --c1x0 2 --p1x0 0.12";

fn scratch(name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("pfsm-decode-{}-{name}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

/// A robot's dump: header, `steps` steps (a firing every 10 steps), end.
fn robot_dump(robot: u16, run: u32, steps: u32) -> Vec<u8> {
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
        control_period_ms: 100,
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

#[test]
fn assemble_then_decode_gives_every_record_and_the_score() {
    let dir = scratch("assemble");
    let a = write(&dir, "robot0.bin", &robot_dump(0, 4, 300));
    let b = write(&dir, "robot1.bin", &robot_dump(1, 4, 300));
    let run = dir.join("run.bin");
    let (code, _, err) = pfsm(&[
        "run",
        "assemble",
        "--score",
        "37",
        "-o",
        run.to_str().unwrap(),
        &a,
        &b,
    ]);
    assert_eq!(code, 0, "{err}");
    assert!(
        err.contains("run 4 with 2 robots, 300 steps, score 37 (foraging)"),
        "{err}"
    );

    let (code, out, err) = pfsm(&["decode", run.to_str().unwrap()]);
    assert_eq!(code, 0);
    assert!(err.contains("no damage"), "{err}");
    let records: Vec<serde_json::Value> = out
        .lines()
        .map(|l| serde_json::from_str(l).unwrap())
        .collect();
    let kind = |k: &str| records.iter().filter(|r| r["kind"] == k).count();
    assert_eq!(kind("header"), 2);
    assert_eq!(kind("step"), 600);
    assert_eq!(kind("end"), 2);
    assert_eq!(kind("run"), 1);
    assert_eq!(kind("mission"), 1);
    let run_record = records.iter().find(|r| r["kind"] == "run").unwrap();
    assert_eq!(run_record["score"], 37.0);
    assert_eq!(run_record["robots"], 2);
    let header = &records[0];
    assert_eq!(header["machine"], FORAGING);
    // The tenth step of robot 0 fired transition 0 and the next one enters state 1.
    let steps: Vec<&serde_json::Value> = records
        .iter()
        .filter(|r| r["kind"] == "step" && r["robot"] == 0)
        .collect();
    assert_eq!(steps[9]["fired"], 0);
    assert_eq!(steps[10]["state"], 1);
    assert_eq!(steps[10]["entering"], true);

    let (code, csv, _) = pfsm(&["decode", "--format", "csv", run.to_str().unwrap()]);
    assert_eq!(code, 0);
    assert!(csv.starts_with("kind,robot,index,state,entering,ground,neighbours,fired,detail\n"));
    assert!(
        csv.contains("\nstep,0,9,0,0,black,0,0,\n"),
        "{}",
        &csv[..400]
    );
}

/// `--mission` records the run's mission; the estimators then refuse to mix it with another
/// mission's runs.
#[test]
fn assemble_records_the_mission_and_mixed_missions_are_refused() {
    let dir = scratch("missions");
    let mut runs = Vec::new();
    for (run, mission) in [(1u32, "foraging"), (2, "aggregation")] {
        let a = write(&dir, &format!("r{run}a.bin"), &robot_dump(0, run, 200));
        let b = write(&dir, &format!("r{run}b.bin"), &robot_dump(1, run, 200));
        let out = dir.join(format!("run{run}.bin"));
        let (code, _, err) = pfsm(&[
            "run",
            "assemble",
            "--score",
            "12",
            "--mission",
            mission,
            "-o",
            out.to_str().unwrap(),
            &a,
            &b,
        ]);
        assert_eq!(code, 0, "{err}");
        assert!(err.contains(&format!("({mission})")), "{err}");
        let (code, decoded, _) = pfsm(&["decode", out.to_str().unwrap()]);
        assert_eq!(code, 0);
        let record: serde_json::Value = decoded
            .lines()
            .map(|l| serde_json::from_str::<serde_json::Value>(l).unwrap())
            .find(|r| r["kind"] == "mission")
            .expect("a mission record");
        assert_eq!(record["mission"], mission);
        runs.push(out.to_str().unwrap().to_owned());
    }
    let (code, _, err) = pfsm(&["values", &runs[0], &runs[1]]);
    assert_ne!(code, 0);
    assert!(
        err.contains("aggregation") && err.contains("foraging"),
        "{err}"
    );
}

#[test]
fn assemble_refuses_dumps_of_different_runs_and_run_dumps() {
    let dir = scratch("mismatch");
    let a = write(&dir, "a.bin", &robot_dump(0, 1, 50));
    let b = write(&dir, "b.bin", &robot_dump(1, 2, 50));
    let out = dir.join("run.bin");
    let (code, _, err) = pfsm(&[
        "run",
        "assemble",
        "--score",
        "1",
        "-o",
        out.to_str().unwrap(),
        &a,
        &b,
    ]);
    assert_eq!(code, 2);
    assert!(
        err.contains("is from run 2") && err.contains("--run"),
        "{err}"
    );
    let (code, _, err) = pfsm(&[
        "run",
        "assemble",
        "--score",
        "1",
        "--run",
        "9",
        "-o",
        out.to_str().unwrap(),
        &a,
        &b,
    ]);
    assert_eq!(code, 0, "{err}");
    let (code, _, err) = pfsm(&[
        "run",
        "assemble",
        "--score",
        "1",
        "-o",
        dir.join("x.bin").to_str().unwrap(),
        out.to_str().unwrap(),
    ]);
    assert_eq!(code, 2);
    assert!(err.contains("already holds a run record"), "{err}");
}

#[test]
fn decode_reports_damage_and_keeps_the_undamaged_frames() {
    let dir = scratch("damage");
    let mut bytes = robot_dump(3, 0, 640);
    let clean_steps = 640;
    // Flip a byte in the middle of the dump: one frame of at most 64 steps is lost.
    let mid = bytes.len() / 2;
    bytes[mid] ^= 0x5a;
    let p = write(&dir, "damaged.bin", &bytes);
    let (code, out, err) = pfsm(&["decode", &p]);
    assert_eq!(code, 0);
    assert!(err.contains("damaged:"), "{err}");
    let steps = out
        .lines()
        .filter(|l| l.contains("\"kind\":\"step\""))
        .count();
    assert!(
        steps < clean_steps && steps >= clean_steps - 64,
        "{steps} steps survived"
    );
    let (code, _, _) = pfsm(&["decode", "--strict", &p]);
    assert_eq!(code, 1);
    let (code, _, err) = pfsm(&["decode", dir.join("missing.bin").to_str().unwrap()]);
    assert_eq!(code, 2);
    assert!(err.contains("cannot read dump"), "{err}");
}

/// A reader that stops early (`pfsm decode dump | head -1`) ends the decode quietly, in both
/// text formats, instead of an error or a panic.
#[test]
fn a_reader_that_stops_early_is_not_an_error() {
    use std::io::{BufRead, BufReader};
    use std::process::{Command, Stdio};

    let dir = scratch("closed-pipe");
    let dump = write(&dir, "robot.bin", &robot_dump(0, 0, 20_000));
    for args in [
        vec!["decode", dump.as_str()],
        vec!["decode", dump.as_str(), "--format", "csv"],
    ] {
        let mut child = Command::new(env!("CARGO_BIN_EXE_pfsm"))
            .args(&args)
            .stdout(Stdio::piped())
            .stderr(Stdio::piped())
            .spawn()
            .unwrap();
        let mut first = String::new();
        BufReader::new(child.stdout.take().unwrap())
            .read_line(&mut first)
            .unwrap();
        assert!(!first.is_empty(), "{args:?}");
        // The reader is dropped here: later writes meet a closed pipe.
        let out = child.wait_with_output().unwrap();
        let stderr = String::from_utf8_lossy(&out.stderr);
        assert_eq!(out.status.code(), Some(0), "{args:?}: {stderr}");
        assert!(!stderr.contains("panicked"), "{stderr}");
        assert!(!stderr.contains("error"), "{stderr}");
    }
}
