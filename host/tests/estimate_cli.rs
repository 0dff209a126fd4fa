//! `pfsm estimate|prune|values` as a user runs them, on dumps written to a directory.

#[path = "cli_common/mod.rs"]
mod cli_common;
use cli_common::pfsm;

#[path = "estimate_common/mod.rs"]
mod common;

use std::path::PathBuf;

use common::*;

/// The hand-worked data set as two dump files, plus one damaged dump.
fn dumps(name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("pfsm-estimate-cli-{name}-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let m = machine(TWO_STATES);
    let [a, b, c, d] = hand_episodes(&m);
    std::fs::write(dir.join("run1.bin"), dump(&m, 1, 4.0, &[a.clone(), b])).unwrap();
    std::fs::write(dir.join("run2.bin"), dump(&m, 2, 2.0, &[c, d])).unwrap();
    // Run 3: robot 0's steps frame is lost; its score still counts for the naive estimate.
    let mut f = frames(&m, 3, 3.0, &[a]);
    f.retain(|x| x.1 != Kind::Steps);
    std::fs::write(dir.join("run3.bin"), join(&f)).unwrap();
    dir
}

#[test]
fn estimate_prints_every_estimator_and_the_exclusions() {
    let dir = dumps("text");
    let d = dir.to_str().unwrap();
    let (code, out, err) = pfsm(&["estimate", d, "--set", "0.0.p=0.25"]);
    assert_eq!(code, 0, "{err}");
    assert!(out.contains("4 episodes used, 1 excluded"), "{out}");
    assert!(
        out.contains("run3.bin: run 3, robot 0: 1 sequence gap(s)"),
        "{out}"
    );
    for name in [
        "naive",
        "ois",
        "wis",
        "pwis",
        "episode-ois",
        "episode-wis",
        "episode-pdis",
        "episode-cwpdis",
    ] {
        assert!(out.lines().any(|l| l.starts_with(name)), "{name}: {out}");
    }
    // Naive averages all three runs' scores.
    assert!(
        out.lines()
            .any(|l| l.starts_with("naive") && l.contains("3.0000")),
        "{out}"
    );
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn estimate_json_has_numbers_or_reasons() {
    let dir = dumps("json");
    let d = dir.to_str().unwrap();
    let (code, out, err) = pfsm(&["estimate", d, "--remove-state", "0", "--json"]);
    assert_eq!(code, 0, "{err}");
    let v: serde_json::Value = serde_json::from_str(&out).unwrap();
    assert_eq!(v["supported"], true);
    assert_eq!(v["episodes"], 4);
    assert_eq!(v["removed_state"], 0);
    let estimates = v["estimates"].as_array().unwrap();
    let by = |name: &str| {
        estimates
            .iter()
            .find(|e| e["estimator"] == name)
            .unwrap()
            .clone()
    };
    // Every whole episode starts in the removed state.
    assert!(by("episode-wis")["score"]["undefined"]
        .as_str()
        .unwrap()
        .contains("weight zero"));
    assert!(by("wis")["score"].is_number());
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn an_unsupported_target_exits_1_and_says_where() {
    let dir = dumps("unsupported");
    let d = dir.to_str().unwrap();
    // A second transition out of S0 that the behaviour does not have.
    let target = "--nstates 2 --s0 0 --rwm0 5 --n0 2 --n0x0 0 --c0x0 0 --p0x0 0.5 \
                  --n0x1 0 --c0x1 5 --p0x1 0.2 --s1 2 --n1 1 --n1x0 0 --c1x0 2 --p1x0 0.25";
    let (code, out, _) = pfsm(&["estimate", d, "--target", target]);
    assert_eq!(code, 1, "{out}");
    assert!(out.contains("not supported by the data"), "{out}");
    assert!(out.contains("step 1, state 0"), "{out}");
    assert!(out.contains("transition 1"), "{out}");
    std::fs::remove_dir_all(&dir).unwrap();
}

/// `pfsm estimate DIR --remove-state 1 --resamples 0 --json EXTRA...`, which must succeed.
fn removal_json(dir: &str, extra: &[&str]) -> serde_json::Value {
    let mut args = vec![
        "estimate",
        dir,
        "--remove-state",
        "1",
        "--resamples",
        "0",
        "--json",
    ];
    args.extend_from_slice(extra);
    let (code, out, err) = pfsm(&args);
    assert_eq!(code, 0, "{err}");
    serde_json::from_str(&out).unwrap()
}

#[test]
fn estimate_says_when_the_target_stretches_visits_past_the_data() {
    let dir = dumps("stretch");
    let d = dir.to_str().unwrap();
    let (code, out, err) = pfsm(&["estimate", d, "--set", "0.0.p=0.05", "--resamples", "0"]);
    assert_eq!(code, 0, "{err}");
    assert!(
        out.contains("note: the target stays in state 0 far longer per visit"),
        "{out}"
    );
    let (code, out, err) = pfsm(&[
        "estimate",
        d,
        "--set",
        "0.0.p=0.05",
        "--resamples",
        "0",
        "--json",
    ]);
    assert_eq!(code, 0, "{err}");
    let v: serde_json::Value = serde_json::from_str(&out).unwrap();
    assert_eq!(v["extrapolation"]["state"], 0);
    assert_eq!(v["visits"][0]["extrapolates"], true);
    assert_eq!(v["visits"][1]["stretch"], 1.0);
    let stretch = v["visits"][0]["stretch"].as_f64().unwrap();
    assert!((stretch - 10.0).abs() < 1e-9, "{stretch}");
    // A mild change: no note, no extrapolation field.
    let (code, out, _) = pfsm(&["estimate", d, "--set", "0.0.p=0.25", "--resamples", "0"]);
    assert_eq!(code, 0);
    assert!(!out.contains("far longer per visit"), "{out}");
    let (_, out, _) = pfsm(&[
        "estimate",
        d,
        "--set",
        "0.0.p=0.25",
        "--resamples",
        "0",
        "--json",
    ]);
    let v: serde_json::Value = serde_json::from_str(&out).unwrap();
    assert!(v.get("extrapolation").is_none(), "{out}");
    // Removing S1 leaves S0 with no exit: the target never leaves it.
    let v = removal_json(d, &[]);
    assert_eq!(v["extrapolation"]["state"], 0);
    assert!(v["extrapolation"]["target_visit"].is_null(), "{out}");
    let (_, out, _) = pfsm(&["estimate", d, "--remove-state", "1", "--resamples", "0"]);
    assert!(
        out.contains("the target never leaves it where the data were"),
        "{out}"
    );
}

#[test]
fn the_world_is_simulated_unless_asked_for_the_traces_alone() {
    let dir = dumps("world");
    let d = dir.to_str().unwrap();
    let model = |world: &str| -> f64 {
        let v = removal_json(d, &["--world", world]);
        let e = v["estimates"].as_array().unwrap();
        let m = e.iter().find(|e| e["estimator"] == "model").unwrap();
        m["score"].as_f64().unwrap()
    };
    // S0 without its only exit: the simulated exploration alone moves the model's estimate.
    assert_ne!(model("simulated"), model("traces"));
    let (code, _, err) = pfsm(&["estimate", d, "--remove-state", "1", "--world", "dreamt"]);
    assert_eq!(code, 2);
    assert!(err.contains("invalid value 'dreamt' for '--world"), "{err}");
}

#[test]
fn a_state_the_data_never_ran_is_named_and_taken_from_the_world() {
    let dir = std::env::temp_dir().join(format!("pfsm-estimate-cli-unran-{}", std::process::id()));
    let d = dir.to_str().unwrap();
    // Exploration never leaves (β 0 on black): the data never run phototaxis.
    let never = "--nstates 2 --s0 0 --rwm0 5 --n0 1 --n0x0 0 --c0x0 0 --p0x0 0 \
                 --s1 2 --n1 1 --n1x0 0 --c1x0 2 --p1x0 0.12";
    let (code, _, err) = pfsm(&["simulate", "--fsm", never, "--runs", "2", "--out", d]);
    assert_eq!(code, 0, "{err}");
    let args = ["estimate", d, "--set", "0.0.p=0.54", "--resamples", "0"];
    // The target fires a transition the behaviour never does: unsupported (exit 1) for the
    // importance-sampling estimators, but the model still estimates.
    let (code, out, err) = pfsm(&args);
    assert_eq!(code, 1, "{err}");
    assert!(
        out.contains("note: the data never ran behaviour state(s) [1]"),
        "{out}"
    );
    let json = |extra: &[&str]| -> serde_json::Value {
        let mut a = args.to_vec();
        a.push("--json");
        a.extend_from_slice(extra);
        let (code, out, err) = pfsm(&a);
        assert_eq!(code, 1, "{err}");
        serde_json::from_str(&out).unwrap()
    };
    let model = |v: &serde_json::Value| {
        let e = v["estimates"].as_array().unwrap();
        e.iter().find(|e| e["estimator"] == "model").unwrap()["score"].clone()
    };
    let v = json(&[]);
    assert_eq!(v["unexecuted_states"], serde_json::json!([1]));
    assert!(model(&v).as_f64().is_some(), "{v}");
    // From the traces alone the model says why it has no number.
    let v = json(&["--world", "traces"]);
    let why = model(&v)["undefined"]
        .as_str()
        .unwrap_or_default()
        .to_owned();
    assert!(why.contains("never executed"), "{v}");
}

#[test]
fn bad_requests_are_clear_errors() {
    let dir = dumps("errors");
    let d = dir.to_str().unwrap();
    let (code, _, err) = pfsm(&["estimate", d, "--set", "0.0.q=1"]);
    assert_eq!(code, 2);
    assert!(err.contains("unknown parameter `q`"), "{err}");
    let (code, _, err) = pfsm(&["estimate", d, "--set", "0.3.p=0.5"]);
    assert_eq!(code, 2);
    assert!(err.contains("no parameter 0.3.p"), "{err}");
    let (code, _, err) = pfsm(&["estimate", d]);
    assert_eq!(code, 2);
    assert!(err.contains("--remove-state"), "{err}");
    let (code, _, err) = pfsm(&["estimate", "/nonexistent/dumps", "--remove-state", "1"]);
    assert_eq!(code, 2);
    assert!(err.contains("/nonexistent/dumps"), "{err}");
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn behaviour_parameter_changes_are_flagged() {
    let dir = dumps("flag");
    let d = dir.to_str().unwrap();
    let (code, out, _) = pfsm(&["estimate", d, "--set", "0.rwm=10"]);
    assert_eq!(code, 0);
    assert!(
        out.contains("note: state 0: behaviour Exploration(rwm=5) → Exploration(rwm=10)"),
        "{out}"
    );
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn prune_ranks_every_removal() {
    let dir = dumps("prune");
    let d = dir.to_str().unwrap();
    let (code, out, err) = pfsm(&["prune", d, "--json"]);
    assert_eq!(code, 0, "{err}");
    let v: serde_json::Value = serde_json::from_str(&out).unwrap();
    // The default is the estimator the reproduction found right most often.
    assert_eq!(v["estimator"], "model");
    let (code, out, err) = pfsm(&["prune", d, "--json", "--estimator", "pwis-paper"]);
    assert_eq!(code, 0, "{err}");
    let v: serde_json::Value = serde_json::from_str(&out).unwrap();
    let removals = v["removals"].as_array().unwrap();
    assert_eq!(removals.len(), 2);
    // The paper's PWIS: removing S1 → 10/3, removing S0 → (A's GP from S1 = 1 over one
    // episode) · 2 = 2.
    assert_eq!(removals[0]["removed_state"], 1);
    assert_eq!(removals[1]["removed_state"], 0);
    let (code, out, _) = pfsm(&["prune", d, "--estimator", "wis"]);
    assert_eq!(code, 0);
    assert!(out.contains("ranked by wis"), "{out}");
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn values_lists_each_state() {
    let dir = dumps("values");
    let d = dir.to_str().unwrap();
    let (code, out, err) = pfsm(&["values", d, "--json"]);
    assert_eq!(code, 0, "{err}");
    let v: serde_json::Value = serde_json::from_str(&out).unwrap();
    assert_eq!(v["states"][0]["episodes"], 4);
    assert_eq!(v["states"][0]["value"], 1.5);
    assert_eq!(v["states"][1]["proportional_value"], 0.75);
    assert_eq!(v["states"][0]["fired"][0], 2);
    assert_eq!(v["states"][0]["visits"], 5);
    assert_eq!(v["states"][0]["mean_visit"], 2.4);
    assert_eq!(v["states"][1]["mean_visit"], 2.0);
    let (code, out, _) = pfsm(&["values", d]);
    assert_eq!(code, 0);
    assert!(out.contains("0.0→S1: 2"), "{out}");
    let s0 = out
        .lines()
        .find(|l| l.starts_with("S0 "))
        .expect("a row for S0");
    assert!(s0.split_whitespace().any(|w| w == "2.4"), "{out}");
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn the_model_interval_gets_its_structural_error() {
    let dir = dumps("structural");
    let d = dir.to_str().unwrap();
    let file = dir.join("structural-error.json");
    std::fs::write(
        &file,
        r#"{"level": 0.95, "removal": {"factor": 0.5, "cases": 40}, "parameter": null,
            "pooled": {"factor": 0.25, "cases": 60}, "source": "a test calibration"}"#,
    )
    .unwrap();
    let f = file.to_str().unwrap();
    let run = |extra: &[&str]| -> serde_json::Value {
        let mut args = vec!["estimate", d, "--json"];
        args.extend_from_slice(extra);
        let (code, out, err) = pfsm(&args);
        assert_eq!(code, 0, "{err}");
        serde_json::from_str(&out).unwrap()
    };
    let check = |v: &serde_json::Value, change: &str, b: f64| {
        let model = v["estimates"]
            .as_array()
            .unwrap()
            .iter()
            .find(|e| e["estimator"] == "model")
            .unwrap();
        let m = model["score"].as_f64().unwrap();
        let (lo, hi) = (
            model["interval"][0].as_f64().unwrap(),
            model["interval"][1].as_f64().unwrap(),
        );
        let s = &v["structural"];
        assert_eq!(s["change"], change, "{s}");
        assert_eq!(s["factor"], b);
        assert_eq!(s["source"], "a test calibration");
        // Naive is 3: the term b·3 in quadrature with each side, cut at 0 (a foraging score).
        let term = b * 3.0;
        let want = [
            (m - (m - lo).hypot(term)).max(0.0),
            m + (hi - m).hypot(term),
        ];
        for (k, w) in want.iter().enumerate() {
            let got = s["interval"][k].as_f64().unwrap();
            assert!((got - w).abs() < 1e-9, "{k}: {got} vs {w}: {s}");
        }
        assert!(want[0] <= lo && hi <= want[1]);
    };
    // A parameter change takes the pooled factor (the file has none of its own), a removal
    // its own.
    check(
        &run(&["--set", "0.0.p=0.25", "--structural-error", f]),
        "parameter",
        0.25,
    );
    check(
        &run(&["--remove-state", "1", "--structural-error", f]),
        "removal",
        0.5,
    );
    // Without the option, the calibration that comes with pfsm for foraging; `none` turns it off.
    let v = run(&["--set", "0.0.p=0.25"]);
    assert!(v["structural"]["source"]
        .as_str()
        .unwrap()
        .contains("--mission foraging"));
    let v = run(&["--set", "0.0.p=0.25", "--structural-error", "none"]);
    assert!(v.get("structural").is_none(), "{v}");
    // A file that is not a calibration is a clear error naming it.
    std::fs::write(&file, "{\"level\": 2}").unwrap();
    let refused = || {
        let (code, _, err) = pfsm(&[
            "estimate",
            d,
            "--set",
            "0.0.p=0.25",
            "--structural-error",
            f,
        ]);
        assert_eq!(code, 2);
        err
    };
    let err = refused();
    assert!(err.contains("structural-error.json"), "{err}");
    std::fs::write(
        &file,
        r#"{"level": 1.5, "removal": null, "parameter": null, "pooled": null, "source": ""}"#,
    )
    .unwrap();
    let err = refused();
    assert!(err.contains("level 1.5"), "{err}");
    std::fs::remove_dir_all(&dir).unwrap();
}
