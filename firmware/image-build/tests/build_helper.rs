//! The build helper on good and bad input, as the images' build scripts call it.

use std::process::Command;

use pfsm_image_build::{machine_source, parse_runs, runs_source, RunsError, ScenarioName};
use pfsm_shared::ConfigErrorKind;

const CANONICAL: &str = "--nstates 2 --s0 0 --rwm0 5 --n0 1 --n0x0 0 --c0x0 0 --p0x0 0.54 --s1 2 --n1 1 --n1x0 0 --c1x0 2 --p1x0 0.12";

#[test]
fn a_valid_machine_becomes_a_constant_and_its_hash() {
    let source = machine_source("MACHINE", CANONICAL).expect("valid");
    assert!(
        source.contains(
            "pub const MACHINE: ::pfsm_shared::Machine = ::pfsm_shared::Machine::from_validated(["
        ),
        "{source}"
    );
    assert!(
        source.contains("::pfsm_shared::Behaviour::Exploration { rwm: 5.0_f64 }"),
        "{source}"
    );
    assert!(
        source.contains("::pfsm_shared::Transition { destination: 1, condition: ::pfsm_shared::Condition::BlackFloor { beta: 0.54_f64 } }"),
        "{source}"
    );
    let hash = pfsm_image_build::short_hash(&pfsm_shared::parse(CANONICAL).unwrap());
    assert!(
        source.contains(&format!("pub const MACHINE_HASH: u32 = {hash:#010x};")),
        "{source}"
    );
}

#[test]
fn the_hash_is_the_machines_not_the_strings() {
    let spaced = CANONICAL.replace(' ', "  ").replace("0.54", "0.540");
    let a = pfsm_shared::parse(CANONICAL).unwrap();
    let b = pfsm_shared::parse(&spaced).unwrap();
    assert_eq!(
        pfsm_image_build::short_hash(&a),
        pfsm_image_build::short_hash(&b)
    );
    let other = pfsm_shared::parse(&CANONICAL.replace("0.54", "0.55")).unwrap();
    assert_ne!(
        pfsm_image_build::short_hash(&a),
        pfsm_image_build::short_hash(&other)
    );
}

#[test]
fn a_malformed_machine_is_refused_with_the_token_and_its_position() {
    let bad = CANONICAL.replace("--p0x0 0.54", "--p0x0 zero");
    let error = machine_source("MACHINE", &bad).expect_err("malformed");
    assert_eq!(error.kind, ConfigErrorKind::NotANumber);
    let at = error.at.clone().expect("a token");
    assert_eq!(at.text.as_str(), "zero");
    assert_eq!(at.offset, bad.find("zero").unwrap());
    assert_eq!(
        error.to_string(),
        format!(
            "expected a number (token {} `zero` at byte {})",
            at.index + 1,
            at.offset
        )
    );
    let out_of_range = CANONICAL.replace("--p0x0 0.54", "--p0x0 1.5");
    let error = machine_source("MACHINE", &out_of_range).expect_err("out of range");
    assert!(
        error
            .to_string()
            .contains("parameter 0.0.p = 1.5 is outside 0..=1"),
        "{error}"
    );
}

#[test]
fn runs_parse_with_their_scenario_and_line() {
    let text = format!("# comment\n\n17 400 {CANONICAL}\n3 10 drill {CANONICAL}\n");
    let runs = parse_runs(&text).expect("valid");
    assert_eq!(runs.len(), 2);
    assert_eq!(
        (runs[0].line, runs[0].seed, runs[0].steps, runs[0].scenario),
        (3, 17, 400, ScenarioName::Healthy)
    );
    assert_eq!(
        (runs[1].line, runs[1].scenario),
        (4, ScenarioName::FaultDrill)
    );
    let source = runs_source(&text).expect("valid");
    assert!(source.starts_with("const RUNS: [Run; 2] = ["), "{source}");
    assert!(
        source.contains("scenario: ::pfsm_firmware::script::Scenario::FAULT_DRILL"),
        "{source}"
    );
}

#[test]
fn bad_runs_name_their_line() {
    let cases = [
        (
            format!("x 400 {CANONICAL}"),
            "line 1: seed `x` is not a non-negative integer",
        ),
        (
            format!("1 -4 {CANONICAL}"),
            "line 1: steps `-4` is not a non-negative integer",
        ),
        (
            "\n1 400".to_string(),
            "line 2: expected <seed> <steps> [healthy|drill] <configuration string>",
        ),
        (
            format!("1 4 stormy {CANONICAL}"),
            "line 1: `stormy` is not a scenario (healthy or drill)",
        ),
        (
            "# nothing\n".to_string(),
            "no runs (every line is blank or a # comment)",
        ),
    ];
    for (text, message) in cases {
        assert_eq!(
            parse_runs(&text).unwrap_err().to_string(),
            message,
            "{text:?}"
        );
    }
    let bad = format!("1 4 {}", CANONICAL.replace("--nstates 2", "--nstates 9"));
    match parse_runs(&bad).unwrap_err() {
        RunsError::Machine { line: 1, error } => {
            assert!(
                error.to_string().contains("9 states, at most 6 allowed"),
                "{error}"
            )
        }
        other => panic!("{other:?}"),
    }
}

/// The e-puck2 image's build script itself, run as cargo runs it, on a malformed `PFSM_FSM`: it
/// must stop the build (non-zero exit) with the parser's message. Compiled here from its source
/// against this crate, so the test needs no cross target.
#[test]
fn the_epuck2_build_script_fails_on_a_malformed_machine() {
    let dir = std::path::Path::new(env!("CARGO_TARGET_TMPDIR")).join("epuck2-build-script");
    std::fs::create_dir_all(&dir).unwrap();
    let script = build_script(&dir, "epuck2");
    let run = |fsm: &str| {
        Command::new(&script)
            .current_dir(concat!(env!("CARGO_MANIFEST_DIR"), "/../images/epuck2"))
            .env("OUT_DIR", &dir)
            .env("PFSM_FSM", fsm)
            .env_remove("PFSM_ROBOT_ID")
            .output()
            .expect("the build script runs")
    };
    let bad = CANONICAL.replace("--c0x0 0", "--c0x0 7");
    let output = run(&bad);
    let stderr = String::from_utf8_lossy(&output.stderr);
    assert!(!output.status.success(), "accepted a malformed machine");
    let parser = pfsm_shared::parse(&bad).unwrap_err();
    let at = parser.at.clone().expect("the parser names the token");
    assert_eq!(
        (at.text.as_str(), at.offset),
        ("7", bad.find("--c0x0 7").unwrap() + 7)
    );
    assert!(
        stderr.contains(&format!("error: PFSM_FSM: {parser}")),
        "{stderr}"
    );
    let output = run(CANONICAL);
    assert!(
        output.status.success(),
        "{}",
        String::from_utf8_lossy(&output.stderr)
    );
    let settings = std::fs::read_to_string(dir.join("settings.rs")).unwrap();
    assert!(
        settings.contains("pub const MACHINE: ::pfsm_shared::Machine"),
        "{settings}"
    );
    assert!(
        settings.contains("pub const ROBOT_ID: Option<u16> = None;"),
        "{settings}"
    );
}

/// Compiles `firmware/images/<image>/build.rs` into `dir` with rustc, linked against this crate.
fn build_script(dir: &std::path::Path, image: &str) -> std::path::PathBuf {
    let source = format!("{}/../images/{image}/build.rs", env!("CARGO_MANIFEST_DIR"));
    let out = dir.join("build-script");
    // The test binary's own deps directory holds this crate's rlib and its dependencies'.
    let exe = std::env::current_exe().unwrap();
    let deps = exe.parent().unwrap();
    let rlib = std::fs::read_dir(deps)
        .unwrap()
        .filter_map(|e| e.ok().map(|e| e.path()))
        .filter(|p| {
            p.file_name()
                .and_then(|n| n.to_str())
                .is_some_and(|n| n.starts_with("libpfsm_image_build-") && n.ends_with(".rlib"))
        })
        .max_by_key(|p| std::fs::metadata(p).and_then(|m| m.modified()).ok())
        .expect("the helper's rlib sits beside the test binary");
    let status = Command::new(std::env::var("RUSTC").unwrap_or_else(|_| "rustc".into()))
        .args(["--edition", "2021", "--crate-type", "bin", "-o"])
        .arg(&out)
        .arg("--extern")
        .arg(format!("pfsm_image_build={}", rlib.display()))
        .arg("-L")
        .arg(deps)
        .arg(&source)
        .status()
        .expect("rustc runs");
    assert!(status.success(), "cannot compile {source}");
    out
}
