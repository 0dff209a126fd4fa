//! `pfsm fsm check` and the firmware images' build (`pfsm-image-build`, which refuses to compile an
//! image around a malformed machine) accept the same machines and give the same reasons.

use std::process::Command;

use serde_json::Value;

const CANONICAL: &str = "--nstates 2 --s0 0 --rwm0 5 --n0 1 --n0x0 0 --c0x0 0 --p0x0 0.54 --s1 2 --n1 1 --n1x0 0 --c1x0 2 --p1x0 0.12";

#[test]
fn fsm_check_and_the_image_build_agree_line_by_line() {
    let data = concat!(env!("CARGO_MANIFEST_DIR"), "/../data/automode-fsms");
    let mut lines: Vec<String> = Vec::new();
    for entry in std::fs::read_dir(data).unwrap() {
        let path = entry.unwrap().path();
        if path.extension().is_some_and(|e| e == "txt") {
            let text = std::fs::read_to_string(&path).unwrap();
            lines.extend(
                text.lines()
                    .filter(|l| !l.trim().is_empty())
                    .map(String::from),
            );
        }
    }
    let valid_from_data = lines.len();
    for (from, to) in [
        ("--p0x0 0.54", "--p0x0 zero"),
        ("--p0x0 0.54", "--p0x0 1.5"),
        ("--p0x0 0.54", "--p0x0 NaN"),
        ("--c0x0 0", "--c0x0 9"),
        ("--nstates 2", "--nstates 7"),
        ("--nstates 2", "--nstates 3"),
        ("--n0x0 0", "--n0x0 4"),
        ("--rwm0 5", "--rwm0"),
        ("--nstates 2 ", ""),
        (" --c1x0 2", ""),
    ] {
        assert!(CANONICAL.contains(from));
        lines.push(CANONICAL.replacen(from, to, 1));
    }
    let file = std::path::Path::new(env!("CARGO_TARGET_TMPDIR")).join("check-vs-build.txt");
    std::fs::write(&file, lines.join("\n") + "\n").unwrap();
    let output = Command::new(env!("CARGO_BIN_EXE_pfsm"))
        .args(["fsm", "check", "--json"])
        .arg(&file)
        .output()
        .expect("pfsm runs");
    let reports: Vec<Value> = String::from_utf8(output.stdout)
        .unwrap()
        .lines()
        .map(|l| serde_json::from_str(l).expect("one JSON object per line"))
        .collect();
    assert_eq!(reports.len(), lines.len());
    let mut refused = 0;
    for (report, line) in reports.iter().zip(&lines) {
        let build = pfsm_image_build::machine_source("MACHINE", line);
        assert_eq!(
            report["valid"].as_bool(),
            Some(build.is_ok()),
            "line {}: {line}",
            report["line"]
        );
        if let Err(e) = build {
            refused += 1;
            assert_eq!(
                report["error"].as_str(),
                Some(e.to_string().as_str()),
                "{line}"
            );
        }
    }
    assert_eq!(
        refused,
        lines.len() - valid_from_data,
        "every altered line is malformed"
    );
    assert_eq!(
        output.status.code(),
        Some(1),
        "check exits 1 on invalid lines"
    );
}
