//! `pfsm import automode`: the ten canonical ARGoS runs in, every command on them, and each kind
//! of damaged or inconsistent file refused with its file, line and reason, writing nothing.

mod cli_common;

use std::io::Write as _;
use std::path::{Path, PathBuf};

use cli_common::pfsm;

const CANONICAL: &str = "--nstates 2 --s0 0 --rwm0 5 --n0 1 --n0x0 0 --c0x0 0 --p0x0 0.54 --s1 2 --n1 1 --n1x0 0 --c1x0 2 --p1x0 0.12";

fn shared_traces() -> Vec<String> {
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("../data/automode-traces");
    (1..=10)
        .map(|s| {
            dir.join(format!("canonical_seed{s}.txt.gz"))
                .display()
                .to_string()
        })
        .collect()
}

/// A fresh scratch directory for one test.
fn scratch(name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("pfsm-import-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

/// A small run of the canonical machine: two robots, five ticks; robot 0 goes to state 1 at
/// tick 2 on black floor and back at tick 4 on white.
const RUN: &str = "\
[INFO] Using random seed = 7
Score 3
--t 0 --s0 0 --n 0 --f 0.5 
--t 1 --s0 0 --n 0 --f 0 
--t 2 --s1 2 --c0 0 1 0.54 --a 1 --n 0 --f 0 
--t 3 --s1 2 --n 1 --f 1 
--t 4 --s0 0 --c0 0 1 0.12 --a 1 --n 0 --f 1 
--t 0 --s0 0 --n 0 --f 1 
--t 1 --s0 0 --n 0 --f 1 
--t 2 --s0 0 --n 0 --f 0.5 
--t 3 --s0 0 --n 2 --f 0.5 
--t 4 --s0 0 --n 0 --f 1 
";

fn write(dir: &Path, name: &str, text: &str) -> String {
    let path = dir.join(name);
    std::fs::write(&path, text).unwrap();
    path.display().to_string()
}

fn import(out: &Path, fsm: Option<&str>, files: &[String]) -> (i32, String, String) {
    let out = out.display().to_string();
    let mut args = vec!["import", "automode", "--out", out.as_str()];
    if let Some(m) = fsm {
        args.extend(["--fsm", m]);
    }
    args.extend(files.iter().map(String::as_str));
    pfsm(&args)
}

/// The smallest |estimate − truth| among the analyzer's rows, or among the project's
/// estimators (the naive estimate excluded).
fn closest(report: &serde_json::Value, analyzer: bool, truth: f64) -> f64 {
    report["estimates"]
        .as_array()
        .unwrap()
        .iter()
        .filter(|e| {
            let name = e["estimator"].as_str().unwrap();
            name != "naive" && name.starts_with("analyzer-") == analyzer
        })
        .filter_map(|e| e["score"].as_f64())
        .map(|v| (v - truth).abs())
        .fold(f64::INFINITY, f64::min)
}

#[test]
fn the_canonical_runs_import_and_every_command_reads_them() {
    let dir = scratch("canonical");
    let out = dir.join("dumps");
    let (code, stdout, stderr) = import(&out, Some(CANONICAL), &shared_traces());
    assert_eq!(code, 0, "{stderr}");
    assert!(
        stdout.contains("10 runs, 200 episodes, mean score 25.3000"),
        "{stdout}"
    );
    assert!(
        stdout.contains("state 0   218877 ticks (91.2 %), 262 firings"),
        "{stdout}"
    );
    assert!(stdout.contains("(8.8 %), 247 firings"), "{stdout}");
    let manifest: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("manifest.json")).unwrap()).unwrap();
    assert_eq!(manifest["machines"][0]["machine"], CANONICAL);
    assert_eq!(manifest["runs"].as_array().unwrap().len(), 10);
    assert_eq!(manifest["runs"][0]["score"], 29.0);
    assert_eq!(manifest["runs"][9]["seed"], 10);
    assert_eq!(manifest["robots"], 20);
    assert_eq!(manifest["steps"], 1200);
    assert_eq!(manifest["firings"], "destination");
    assert_eq!(manifest["machines"][0]["summary"]["mean"], 25.3);
    let o = out.display().to_string();

    let (code, stdout, stderr) = pfsm(&["estimate", &o, "--set", "0.0.p=0.74", "--json"]);
    assert_eq!(code, 0, "{stderr}");
    let report: serde_json::Value = serde_json::from_str(&stdout).unwrap();
    assert_eq!(report["episodes"], 200);
    let score = |name: &str| {
        report["estimates"]
            .as_array()
            .unwrap()
            .iter()
            .find(|e| e["estimator"] == name)
            .unwrap_or_else(|| panic!("no {name}"))["score"]
            .as_f64()
            .unwrap()
    };
    let printed = |name: &str| format!("{:.3}", score(name));
    assert_eq!(printed("analyzer-wis"), "26.347");
    assert_eq!(printed("analyzer-ois"), "41.329");
    assert_eq!(printed("analyzer-pwis"), "25.380");
    assert_eq!(printed("analyzer-pois"), "39.812");
    // ARGoS measures 25.57 for this machine and 12.47 without state 1 (30 runs each): in both
    // cases the project's best estimator is closer than the analyzer's best.
    assert!(closest(&report, false, 25.57) < closest(&report, true, 25.57));

    let (code, stdout, _) = pfsm(&["estimate", &o, "--remove-state", "1"]);
    assert!(code == 0 || code == 1);
    assert!(stdout.contains("analyzer-wis         25.9778"), "{stdout}");
    assert!(stdout.contains("analyzer-ois       9247.6565"), "{stdout}");
    assert!(stdout.contains("analyzer-pwis        21.0248"), "{stdout}");
    assert!(stdout.contains("analyzer-pois      7484.4733"), "{stdout}");
    let (_, stdout, _) = pfsm(&["estimate", &o, "--remove-state", "1", "--json"]);
    let report: serde_json::Value = serde_json::from_str(&stdout).unwrap();
    assert!(closest(&report, false, 12.47) < closest(&report, true, 12.47));

    for args in [
        vec!["prune", o.as_str()],
        vec!["values", o.as_str()],
        vec!["estimate", o.as_str(), "--remove-state", "0"],
    ] {
        let (code, _, stderr) = pfsm(&args);
        assert!(code == 0 || code == 1, "{args:?}: {stderr}");
    }
    let first = out.join("run-000000.bin").display().to_string();
    let (code, stdout, stderr) = pfsm(&["decode", &first]);
    assert_eq!(code, 0, "{stderr}");
    assert!(stdout.lines().count() > 20 * 1200 / 64);
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn a_log_file_with_its_machine_and_several_runs_gzipped() {
    let dir = scratch("log");
    let text = format!(
        "--fsm-config 3 {CANONICAL}\n{RUN}[INFO] Loaded library \"x\"\n[INFO] Using random seed = 8\n{}",
        RUN.replace("Score 3", "Score 5").replace("[INFO] Using random seed = 7\n", "")
    );
    let path = dir.join("log.txt.gz");
    let mut gz = flate2::write::GzEncoder::new(Vec::new(), flate2::Compression::default());
    gz.write_all(text.as_bytes()).unwrap();
    std::fs::write(&path, gz.finish().unwrap()).unwrap();
    let out = dir.join("dumps");
    let (code, stdout, stderr) = import(&out, None, &[path.display().to_string()]);
    assert_eq!(code, 0, "{stderr}");
    assert!(
        stdout.contains("2 runs, 4 episodes, mean score 4.0000"),
        "{stdout}"
    );
    let manifest: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("manifest.json")).unwrap()).unwrap();
    assert_eq!(manifest["runs"][0]["seed"], 7);
    assert_eq!(manifest["runs"][1]["seed"], 8);
    let (code, stdout, stderr) =
        pfsm(&["decode", &out.join("run-000000.bin").display().to_string()]);
    assert_eq!(code, 0, "{stderr}");
    // Robot 0: step 2 is evaluated in state 0 and fires transition 0; step 3 enters state 1.
    let steps: Vec<serde_json::Value> = stdout
        .lines()
        .filter_map(|l| serde_json::from_str::<serde_json::Value>(l).ok())
        .filter(|v| v["kind"] == "step" && v["robot"] == 0)
        .collect();
    assert_eq!(steps.len(), 5, "{stdout}");
    assert_eq!(steps[2]["state"], 0);
    assert_eq!(steps[2]["fired"], 0);
    assert_eq!(steps[3]["state"], 1);
    assert_eq!(steps[3]["entering"], true);
    assert_eq!(steps[4]["fired"], 0);
    let _ = std::fs::remove_dir_all(&dir);
}

/// Each damaged or inconsistent file: refused, naming the file and line, and nothing written.
#[test]
fn damaged_and_inconsistent_files_are_refused_and_nothing_is_written() {
    let dir = scratch("refused");
    let line = |n: usize| RUN.lines().nth(n - 1).unwrap().to_string();
    let cases: Vec<(&str, String, &str)> = vec![
        (
            "malformed line",
            RUN.replace("--t 3 --s1 2 --n 1 --f 1", "--t 3 --s1 2 --n one --f 1"),
            ":6: malformed trace line (neighbour count `one` is not a whole number)",
        ),
        (
            "missing Score line",
            RUN.replace("Score 3\n", ""),
            ":2: trace line outside a run: no `Score` line",
        ),
        (
            "blocks of unequal length",
            RUN.replace("--t 4 --s0 0 --n 0 --f 1 \n", ""),
            ":8: robot block 1 of this run has 4 ticks, block 0 has 5",
        ),
        (
            "ticks out of order",
            RUN.replace("--t 3 --s0 0 --n 2", "--t 4 --s0 0 --n 2"),
            ":11: tick 4 follows tick 2",
        ),
        (
            "state the machine lacks",
            RUN.replace("--t 3 --s1 2 --n 1", "--t 3 --s2 2 --n 1"),
            ":6: state 2 does not exist",
        ),
        (
            "behaviour id that disagrees",
            RUN.replace("--t 3 --s1 2 --n 1", "--t 3 --s1 3 --n 1"),
            ":6: state 1 is printed with behaviour 3, but the machine's state 1 is 2",
        ),
        (
            "ground value outside 0, 0.5, 1",
            RUN.replace("--t 1 --s0 0 --n 0 --f 0 ", "--t 1 --s0 0 --n 0 --f 0.3 "),
            ":4: malformed trace line (ground value 0.3 is not one of 0, 0.5, 1",
        ),
        (
            "a state change no transition allows",
            RUN.replace(&line(7), "--t 4 --s0 0 --n 0 --f 1 "),
            ":7: the state changes from 1 to 0 without a transition",
        ),
        (
            "a firing on the entering tick",
            RUN.replace(&line(6), "--t 3 --s0 0 --c0 0 1 0.12 --a 1 --n 0 --f 1 "),
            ":6: a transition fires on the tick state 1 was entered",
        ),
        (
            "a firing the logged floor forbids",
            RUN.replace(
                "--t 2 --s1 2 --c0 0 1 0.54 --a 1 --n 0 --f 0 ",
                "--t 2 --s1 2 --c0 0 1 0.54 --a 1 --n 0 --f 1 ",
            ),
            ":5: state 0 cannot reach state 1 on white floor",
        ),
        (
            "a run without trace lines",
            format!("{RUN}Score 4\n[INFO] done\n"),
            ":13: this run has no trace lines",
        ),
        (
            "no run at all",
            "[INFO] nothing\n".to_string(),
            ": no run in this file",
        ),
        (
            "an unrecognised line",
            RUN.replace("Score 3\n", "Score 3\nhello\n"),
            ":3: unrecognised line `hello`",
        ),
    ];
    for (what, text, expected) in &cases {
        let good = write(&dir, "good.txt", RUN);
        let bad = write(&dir, "bad.txt", text);
        let out = dir.join("out");
        let (code, _, stderr) = import(&out, Some(CANONICAL), &[good, bad.clone()]);
        assert_eq!(code, 2, "{what}: {stderr}");
        assert!(
            stderr.contains(&format!("{bad}{expected}")),
            "{what}: expected `{bad}{expected}` in: {stderr}"
        );
        assert!(!out.exists(), "{what}: the output directory was written");
    }

    // Not gzip after all: a corrupt compressed file.
    let bad = dir.join("bad.txt.gz");
    std::fs::write(&bad, [0x1f, 0x8b, 8, 0, 1, 2, 3]).unwrap();
    let out = dir.join("out");
    let (code, _, stderr) = import(&out, Some(CANONICAL), &[bad.display().to_string()]);
    assert_eq!(code, 2);
    assert!(
        stderr.contains("gzip content cannot be decompressed"),
        "{stderr}"
    );
    assert!(!out.exists());

    // The machine given twice, differently; and not at all.
    let log = write(
        &dir,
        "log.txt",
        &format!("--fsm-config 0 {CANONICAL}\n{RUN}"),
    );
    let other = CANONICAL.replace("0.54", "0.5");
    let (code, _, stderr) = import(&out, Some(&other), &[log]);
    assert_eq!(code, 2);
    assert!(
        stderr.contains("differs from the one given by --fsm"),
        "{stderr}"
    );
    let plain = write(&dir, "plain.txt", RUN);
    let (code, _, stderr) = import(&out, None, std::slice::from_ref(&plain));
    assert_eq!(code, 2);
    assert!(stderr.contains("no machine"), "{stderr}");
    assert!(!out.exists());

    // An output directory that already holds dumps is not mixed into.
    std::fs::create_dir_all(&out).unwrap();
    std::fs::write(out.join("run-000000.bin"), b"x").unwrap();
    let (code, _, stderr) = import(&out, Some(CANONICAL), &[plain]);
    assert_eq!(code, 2);
    assert!(stderr.contains("already holds dumps"), "{stderr}");
    let _ = std::fs::remove_dir_all(&dir);
}

/// Two transitions of state 0 lead to state 1; with `--a 2` the printed one need not be the one
/// taken. The step records the lowest transition to the destination that can fire, and the
/// likelihood sums over both.
#[test]
fn firings_name_their_destination_and_the_likelihood_sums_over_it() {
    let machine = "--nstates 2 --s0 0 --rwm0 5 --n0 2 --n0x0 0 --c0x0 0 --p0x0 0.5 --n0x1 0 --c0x1 5 --p0x1 0.2 --s1 1 --n1 1 --n1x0 0 --c1x0 5 --p1x0 0.3";
    let text = "\
Score 6
--t 0 --s0 0 --n 0 --f 0.5 
--t 1 --s1 1 --c1 1 1 0.2 --a 1 --n 0 --f 0.5 
--t 2 --s1 1 --n 0 --f 0.5 
--t 3 --s0 0 --c0 0 1 0.3 --a 1 --n 0 --f 1 
--t 4 --s0 0 --n 0 --f 0 
--t 5 --s1 1 --c1 1 1 0.2 --a 2 --n 0 --f 0 
--t 6 --s1 1 --n 0 --f 0 
";
    let dir = scratch("destination");
    let file = write(&dir, "run.txt", text);
    let out = dir.join("dumps");
    let (code, _, stderr) = import(&out, Some(machine), &[file]);
    assert_eq!(code, 0, "{stderr}");
    let o = out.display().to_string();
    let (code, stdout, stderr) =
        pfsm(&["decode", &out.join("run-000000.bin").display().to_string()]);
    assert_eq!(code, 0, "{stderr}");
    let fired: Vec<serde_json::Value> = stdout
        .lines()
        .filter_map(|l| serde_json::from_str::<serde_json::Value>(l).ok())
        .filter(|v| v["kind"] == "step")
        .map(|v| v["fired"].clone())
        .collect();
    // Tick 1 (grey): only the fixed-probability transition 1 can fire. Tick 5 (black): both
    // were true and 1 is printed, but the lowest that can fire, 0, is recorded.
    assert_eq!(fired[1], 1);
    assert_eq!(fired[5], 0);

    // Target: p0x1 0.2 → 0.4. Weight = (0.4 / 0.2) at tick 1 (grey: only transition 1), times
    // P(reach 1) on black = 1 − (1 − 0.5)(1 − q1): 0.7 / 0.6 at tick 5; G = 6.
    let (code, stdout, stderr) = pfsm(&["estimate", &o, "--set", "0.1.p=0.4", "--json"]);
    assert_eq!(code, 0, "{stderr}");
    let report: serde_json::Value = serde_json::from_str(&stdout).unwrap();
    let ois = report["estimates"]
        .as_array()
        .unwrap()
        .iter()
        .find(|e| e["estimator"] == "episode-ois")
        .unwrap()["score"]
        .as_f64()
        .unwrap();
    let expected = 6.0 * (0.4 / 0.2) * (0.7 / 0.6);
    assert!((ois - expected).abs() < 1e-9, "{ois} vs {expected}");
    let _ = std::fs::remove_dir_all(&dir);
}
