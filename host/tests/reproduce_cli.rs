//! `pfsm reproduce --quick`: every stage runs and every output is written and sane.

use std::path::PathBuf;
use std::process::Command;

use serde_json::Value;

fn run_quick(out: &PathBuf) -> (i32, String, String) {
    run_quick_on("foraging", out)
}

fn run_quick_on(mission: &str, out: &PathBuf) -> (i32, String, String) {
    let o = Command::new(env!("CARGO_BIN_EXE_pfsm"))
        .args([
            "reproduce",
            "--quick",
            "--mission",
            mission,
            "--seed",
            "3",
            "--jobs",
            "2",
            "--out",
        ])
        .arg(out)
        .output()
        .unwrap();
    (
        o.status.code().unwrap_or(-1),
        String::from_utf8(o.stdout).unwrap(),
        String::from_utf8(o.stderr).unwrap(),
    )
}

#[test]
fn quick_reproduction_writes_sane_outputs() {
    let out = std::env::temp_dir().join(format!("pfsm-reproduce-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&out);
    let (code, stdout, stderr) = run_quick(&out);
    assert_eq!(code, 0, "{stderr}");
    assert!(
        stdout.contains("### Experiment 1: State pruning"),
        "{stdout}"
    );
    assert!(
        stdout.contains("### Experiment 2: Parameter variation"),
        "{stdout}"
    );
    assert!(stdout.contains("Total runtime"), "{stdout}");

    for f in [
        "results.json",
        "cases.csv",
        "machines.csv",
        "tables.md",
        "summary.txt",
        "figure.svg",
        "figure.png",
        "structural-error.json",
    ] {
        let p = out.join(f);
        assert!(
            p.is_file() && std::fs::metadata(&p).unwrap().len() > 0,
            "{f} missing"
        );
    }
    let png = std::fs::read(out.join("figure.png")).unwrap();
    assert_eq!(&png[..8], b"\x89PNG\r\n\x1a\n");
    assert!(std::fs::read_to_string(out.join("figure.svg"))
        .unwrap()
        .starts_with("<svg"));

    let r: Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("results.json")).unwrap()).unwrap();
    let subjects = r["subjects"].as_array().unwrap();
    assert!(!subjects.is_empty());
    for s in subjects {
        assert!(s["active_states"].as_u64().unwrap() >= 3);
        assert!(!s["dumps"].as_array().unwrap().is_empty());
    }
    let cases = r["cases"].as_array().unwrap();
    assert!(!cases.is_empty());
    for c in cases {
        let truth = &c["truth"];
        if !truth.is_null() {
            assert!(truth["mean"].as_f64().unwrap().is_finite());
            assert!(truth["runs"].as_u64().unwrap() > 0);
        }
        assert_eq!(c["estimates"].as_array().unwrap().len(), 10);
        for e in c["estimates"].as_array().unwrap() {
            // Either a finite number or a reason: never NaN, never silently missing.
            match (&e["score"]["Ok"], &e["score"]["Err"]) {
                (Value::Number(n), Value::Null) => assert!(n.as_f64().unwrap().is_finite()),
                (Value::Null, Value::String(why)) => assert!(!why.is_empty()),
                other => panic!("bad estimate {other:?}"),
            }
        }
        if c["kind"] == "variation" {
            assert!(!c["screening"].is_null());
        }
    }
    // The structural error: fitted on the cases with a model interval and a truth; a widened
    // interval holds the bootstrap one (cut at 0, the least foraging score).
    let model = 7;
    for x in r["structural"]["experiments"].as_array().unwrap() {
        let of_kind: Vec<&Value> = cases
            .iter()
            .filter(|c| c["kind"] == x["kind"] && !c["truth"].is_null())
            .filter(|c| c["estimates"][model]["interval"].is_array())
            .collect();
        assert_eq!(x["cases"].as_u64().unwrap() as usize, of_kind.len(), "{x}");
        assert!(x["widened"].as_u64().unwrap() <= x["cases"].as_u64().unwrap());
        for c in of_kind {
            assert_eq!(c["estimates"][model]["estimator"], "Model");
            if let Value::Array(w) = &c["structural_interval"] {
                let b = c["estimates"][model]["interval"].as_array().unwrap();
                let lo = b[0].as_f64().unwrap().max(0.0);
                assert!(w[0].as_f64().unwrap() <= lo + 1e-12, "{c}");
                assert!(w[1].as_f64().unwrap() >= b[1].as_f64().unwrap(), "{c}");
            }
        }
    }
    let fitted: Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("structural-error.json")).unwrap())
            .unwrap();
    assert_eq!(fitted["level"], 0.95);
    assert_eq!(fitted, r["structural"]["fitted"]);
    // Friedman runs on exactly the right blocks: the studied cases every estimator estimated
    // (strict), and all studied cases (fallback).
    for e in r["experiments"].as_array().unwrap() {
        let kind = e["kind"].as_str().unwrap();
        let studied: Vec<&Value> = cases
            .iter()
            .filter(|c| c["kind"] == kind && !c["truth"].is_null())
            .collect();
        let complete = studied
            .iter()
            .filter(|c| {
                c["errors"]
                    .as_array()
                    .unwrap()
                    .iter()
                    .all(|x| x.is_number())
            })
            .count();
        assert_eq!(
            e["studied"].as_u64().unwrap() as usize,
            studied.len(),
            "{kind}"
        );
        for (view, blocks) in [
            ("strict", complete),
            ("fallback", studied.len()),
            ("paper", studied.len()),
        ] {
            let c = &e[view];
            assert_eq!(
                c["blocks"].as_u64().unwrap() as usize,
                blocks,
                "{kind} {view}"
            );
            match &c["friedman"] {
                Value::Null => assert!(
                    blocks < 2,
                    "{kind} {view}: no Friedman test with {blocks} blocks"
                ),
                f => {
                    assert_eq!(f["blocks"].as_u64().unwrap() as usize, blocks);
                    assert_eq!(f["df"].as_u64().unwrap(), 9);
                    let p = f["p_value"].as_f64().unwrap();
                    assert!((0.0..=1.0).contains(&p));
                    let ranks: f64 = c["rows"]
                        .as_array()
                        .unwrap()
                        .iter()
                        .map(|r| r["mean_rank"].as_f64().unwrap())
                        .sum();
                    assert!(
                        (ranks - 55.0).abs() < 1e-9,
                        "mean ranks of 10 treatments sum to 55"
                    );
                }
            }
        }
    }
    let pruning = &r["experiments"][0];
    let expected: usize = subjects
        .iter()
        .map(|s| {
            s["machine"]
                .as_str()
                .unwrap()
                .split_whitespace()
                .nth(1)
                .unwrap()
                .parse::<usize>()
                .unwrap()
        })
        .sum();
    assert_eq!(
        pruning["generated"].as_u64().unwrap() as usize,
        expected,
        "one removal per state"
    );

    // Same seed, same results (the runtime aside).
    let again = out.with_extension("again");
    let _ = std::fs::remove_dir_all(&again);
    let (code, _, stderr) = run_quick(&again);
    assert_eq!(code, 0, "{stderr}");
    for f in ["cases.csv", "machines.csv", "figure.svg", "figure.png"] {
        assert_eq!(
            std::fs::read(out.join(f)).unwrap(),
            std::fs::read(again.join(f)).unwrap(),
            "{f} differs"
        );
    }

    // A reanalysis with the same estimators estimates every case again, from the dumps, and
    // keeps the truths: the same cases, the same estimates, nothing simulated.
    let re = out.with_extension("reanalysed");
    let _ = std::fs::remove_dir_all(&re);
    let o = Command::new(env!("CARGO_BIN_EXE_pfsm"))
        .args(["reproduce", "--reanalyse"])
        .arg(&out)
        .arg("--out")
        .arg(&re)
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    assert_eq!(
        std::fs::read(out.join("cases.csv")).unwrap(),
        std::fs::read(re.join("cases.csv")).unwrap(),
        "a reanalysis with the same estimators changed cases.csv"
    );
    assert!(
        !re.join("design-0").exists(),
        "a reanalysis simulates nothing"
    );
    // Not a reproduction's folder: a clear error naming the file.
    let o = Command::new(env!("CARGO_BIN_EXE_pfsm"))
        .args(["reproduce", "--reanalyse"])
        .arg(re.join("design-0"))
        .arg("--out")
        .arg(&re)
        .output()
        .unwrap();
    let stderr = String::from_utf8_lossy(&o.stderr);
    assert!(!o.status.success(), "{stderr}");
    assert!(stderr.contains("results.json"), "{stderr}");
    let _ = std::fs::remove_dir_all(&out);
    let _ = std::fs::remove_dir_all(&again);
    let _ = std::fs::remove_dir_all(&re);
}

/// Grid exploration: the designs, behaviour data and truths are that mission's (negative
/// scores), the errors divide by |truth| so none is negative, and the report names the mission.
#[test]
fn quick_reproduction_of_grid_exploration_runs_on_negative_scores() {
    let out = std::env::temp_dir().join(format!("pfsm-reproduce-grid-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&out);
    let (code, stdout, stderr) = run_quick_on("grid-exploration", &out);
    assert_eq!(code, 0, "{stderr}");
    assert!(stdout.contains("on grid-exploration"), "{stdout}");
    let r: Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("results.json")).unwrap()).unwrap();
    assert_eq!(r["mission"], "grid-exploration");
    for s in r["subjects"].as_array().unwrap() {
        assert!(s["scores"]
            .as_array()
            .unwrap()
            .iter()
            .all(|x| x.as_f64().unwrap() < 0.0));
    }
    let mut truths = 0;
    for c in r["cases"].as_array().unwrap() {
        if c["truth"].is_null() {
            continue;
        }
        truths += 1;
        assert!(c["truth"]["mean"].as_f64().unwrap() < 0.0);
        for e in c["errors"].as_array().unwrap() {
            if let Some(e) = e.as_f64() {
                assert!(e >= 0.0 && e.is_finite(), "{e}");
            }
        }
    }
    assert!(truths > 0);
    let design: Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("design-0/design.json")).unwrap())
            .unwrap();
    assert_eq!(design["mission"], "grid-exploration", "{design}");
    let _ = std::fs::remove_dir_all(&out);
}
