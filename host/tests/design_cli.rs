//! `pfsm design` end to end on a tiny swarm: files, JSON report, determinism with and without
//! dumps, and usage errors.

#[path = "cli_common/mod.rs"]
mod cli_common;
use cli_common::pfsm;

use std::path::PathBuf;

use pfsm_shared::parse;

fn scratch(name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("pfsm-design-cli-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    dir
}

/// irace's minimum budget for Chocolate-6S, on two robots for 3 s.
fn tiny(out: &str, jobs: &str) -> Vec<String> {
    [
        "design",
        "--mission",
        "foraging",
        "--budget",
        "1350",
        "--seed",
        "5",
        "--robots",
        "2",
        "--length",
        "3s",
        "--jobs",
        jobs,
        "--out",
        out,
    ]
    .iter()
    .map(|s| s.to_string())
    .collect()
}

fn run(args: &[String]) -> (i32, String, String) {
    pfsm(&args.iter().map(String::as_str).collect::<Vec<_>>())
}

#[test]
fn design_writes_its_result_and_dumps() {
    let dir = scratch("json");
    let out = dir.to_str().unwrap();
    let mut args = tiny(out, "2");
    args.push("--json".into());
    let (code, stdout, stderr) = run(&args);
    assert_eq!(code, 0, "{stderr}");
    let doc: serde_json::Value = serde_json::from_str(&stdout).unwrap();
    let used = doc["evaluations_used"].as_u64().unwrap();
    assert!(used <= 1350 && used > 1000, "{used}");
    assert_eq!(doc["robots"], 2);
    assert_eq!(doc["steps"], 30);
    // Mutants by default, their rate recorded; irace's sampling on request.
    assert_eq!(doc["mutation"], 0.1);
    // elites.txt: the JSON's elites, best first, as AutoMoDe strings.
    let elites = std::fs::read_to_string(dir.join("elites.txt")).unwrap();
    let listed: Vec<&str> = elites.lines().collect();
    let reported: Vec<&str> = doc["elites"]
        .as_array()
        .unwrap()
        .iter()
        .map(|e| e["machine"].as_str().unwrap())
        .collect();
    assert_eq!(listed, reported);
    assert!(!listed.is_empty());
    for l in &listed {
        parse(l).unwrap();
    }
    let means: Vec<f64> = doc["elites"]
        .as_array()
        .unwrap()
        .iter()
        .map(|e| e["mean_score"].as_f64().unwrap())
        .collect();
    assert!(means.iter().all(|m| m.is_finite() && *m >= 0.0));
    // The iteration log: one line per iteration, elites spelt out.
    let log = std::fs::read_to_string(dir.join("iterations.jsonl")).unwrap();
    let lines: Vec<serde_json::Value> = log
        .lines()
        .map(|l| serde_json::from_str(l).unwrap())
        .collect();
    assert_eq!(lines.len() as u64, doc["iterations"].as_u64().unwrap());
    assert_eq!(doc["iterations_log"].as_array().unwrap().len(), lines.len());
    let total: u64 = lines
        .iter()
        .map(|l| l["evaluations"].as_u64().unwrap())
        .sum();
    assert_eq!(total, used);
    for l in &lines {
        for e in l["elites"].as_array().unwrap() {
            parse(e["machine"].as_str().unwrap()).unwrap();
        }
    }
    // One dump per evaluation.
    let mut dumps = 0;
    for c in std::fs::read_dir(dir.join("machines")).unwrap() {
        for f in std::fs::read_dir(c.unwrap().path()).unwrap() {
            dumps += f.unwrap().path().extension().is_some_and(|e| e == "bin") as u64;
        }
    }
    assert_eq!(dumps, used);
    // The disk the dumps take, as the report states it.
    let mut bytes = 0;
    for c in std::fs::read_dir(dir.join("machines")).unwrap() {
        for f in std::fs::read_dir(c.unwrap().path()).unwrap() {
            let f = f.unwrap().path();
            if f.extension().is_some_and(|e| e == "bin") {
                bytes += std::fs::metadata(f).unwrap().len();
            }
        }
    }
    assert_eq!(doc["dump_bytes"].as_u64(), Some(bytes));

    // Serial and without dumps: the same design.
    let quiet = scratch("quiet");
    let mut args = tiny(quiet.to_str().unwrap(), "1");
    args.push("--no-dumps".into());
    let (code, stdout, stderr) = run(&args);
    assert_eq!(code, 0, "{stderr}");
    assert!(stdout.contains("final elites, best first"), "{stdout}");
    assert!(stdout.contains(listed[0]), "{stdout}");
    assert!(stdout.contains("(no dumps; "), "{stdout}");
    // Where the cores' time went: the runs, the waiting at the end of race steps, the rest.
    assert!(
        stdout
            .lines()
            .any(|l| l.starts_with("cores: ")
                && l.contains(" core-s waiting for a step's last runs")),
        "{stdout}"
    );
    // Progress on stderr (not a terminal): a line per iteration with the time left.
    assert!(
        stderr
            .lines()
            .any(|l| l.starts_with("iteration 1:") && l.contains("eta")),
        "{stderr}"
    );
    for f in ["elites.txt", "iterations.jsonl", "candidates.csv"] {
        assert_eq!(
            std::fs::read(dir.join(f)).unwrap(),
            std::fs::read(quiet.join(f)).unwrap(),
            "{f}"
        );
    }
    let csv = std::fs::read_to_string(quiet.join("evaluations.csv")).unwrap();
    assert_eq!(csv.lines().count() as u64, used + 1);
    assert!(csv.lines().skip(1).all(|l| l.ends_with(',')), "no files");
    // irace's sampling: another design from the same seed, without a mutation rate.
    let irace = scratch("irace");
    let mut args = tiny(irace.to_str().unwrap(), "2");
    args.extend([
        "--no-dumps".into(),
        "--json".into(),
        "--sampler".into(),
        "irace".into(),
    ]);
    let (code, stdout, stderr) = run(&args);
    assert_eq!(code, 0, "{stderr}");
    let other: serde_json::Value = serde_json::from_str(&stdout).unwrap();
    assert!(other.get("mutation").is_none(), "{other}");
    // Without dumps, runs that execute as one already made on the same seed are not made again
    // (and the design without dumps above decided as the one with dumps, which made every run).
    let reused = other["reused_runs"].as_u64().unwrap();
    assert!(reused > 0 && reused < 1350, "{reused}");
    assert_eq!(doc["reused_runs"], 0);
    // The runs' core time is at most what the race steps held the threads for.
    let runs = other["run_seconds"].as_f64().unwrap();
    let held = other["held_seconds"].as_f64().unwrap();
    assert!(runs > 0.0 && runs <= held, "{runs} {held}");
    assert_ne!(
        std::fs::read(dir.join("candidates.csv")).unwrap(),
        std::fs::read(irace.join("candidates.csv")).unwrap()
    );
    for d in [dir, quiet, irace] {
        std::fs::remove_dir_all(d).unwrap();
    }
}

#[test]
fn usage_errors() {
    let dir = scratch("errors");
    let out = dir.to_str().unwrap();
    // Below irace's minimum.
    let mut args = tiny(out, "1");
    args[4] = "100".into();
    let (code, _, stderr) = run(&args);
    assert_eq!(code, 2);
    assert!(stderr.contains("at least 1350"), "{stderr}");
    // A folder holding other files.
    std::fs::create_dir_all(&dir).unwrap();
    std::fs::write(dir.join("notes.txt"), "keep me").unwrap();
    let (code, _, stderr) = run(&tiny(out, "1"));
    assert_eq!(code, 2);
    assert!(stderr.contains("not empty"), "{stderr}");
    assert_eq!(
        std::fs::read_to_string(dir.join("notes.txt")).unwrap(),
        "keep me"
    );
    // No output folder, a bad length, an unknown mission.
    let (code, _, stderr) = pfsm(&["design", "--budget", "2000"]);
    assert_eq!(code, 2);
    assert!(stderr.contains("required"), "{stderr}");
    let mut args = tiny(out, "1");
    args[10] = "0.05s".into();
    let (code, _, stderr) = run(&args);
    assert_eq!(code, 2);
    assert!(stderr.contains("--length"), "{stderr}");
    let mut args = tiny(out, "1");
    args[8] = "0".into();
    let (code, _, stderr) = run(&args);
    assert_eq!(code, 2);
    assert!(stderr.contains("no robots"), "{stderr}");
    assert_eq!(
        stderr.matches("no robots").count(),
        1,
        "said once: {stderr}"
    );
    let mut args = tiny(out, "1");
    args.extend(["--mutation-rate".into(), "0".into()]);
    let (code, _, stderr) = run(&args);
    assert_eq!(code, 2);
    assert!(stderr.contains("not a rate in (0, 1]"), "{stderr}");
    let mut args = tiny(out, "1");
    args[2] = "flocking".into();
    let (code, _, stderr) = run(&args);
    assert_eq!(code, 2);
    assert!(
        stderr.contains("invalid value 'flocking'") && stderr.contains("--mission"),
        "{stderr}"
    );
    std::fs::remove_dir_all(dir).unwrap();
}
