//! The emulator image against the host: the same controller driven by the same scripted robot
//! through the same runs (`firmware/images/qemu/runs.txt`) must write the same trace, byte for byte;
//! and the image's defmt log, decoded with the ecosystem's decoder, must say what it ran.
//!
//! The image is built for `thumbv7em-none-eabihf` and run in `qemu-system-arm` by
//! `scripts/qemu-run.sh` (once for all tests here); a missing tool fails the test with the command
//! that installs it.

use std::collections::BTreeSet;
use std::path::{Path, PathBuf};
use std::process::Command;
use std::sync::OnceLock;

use defmt_decoder::{DecodeError, Table};
use pfsm_firmware::hal::TraceSink;
use pfsm_firmware::script::{run_script, Scenario};
use pfsm_image_build::{parse_runs, short_hash, Run, ScenarioName};
use pfsm_shared::trace::{Decoder, Record};
use pfsm_shared::Machine;

const TARGET: &str = "thumbv7em-none-eabihf";

fn root() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .parent()
        .expect("tests/ sits in the workspace root")
        .to_path_buf()
}

/// The runs of runs.txt, read by the parser the image's build script uses.
fn runs() -> Vec<Run> {
    let path = root().join("firmware/images/qemu/runs.txt");
    let text = std::fs::read_to_string(&path)
        .unwrap_or_else(|e| panic!("cannot read {}: {e}", path.display()));
    parse_runs(&text).unwrap_or_else(|e| panic!("{}: {e}", path.display()))
}

fn scenario(name: ScenarioName) -> Scenario {
    match name {
        ScenarioName::Healthy => Scenario::HEALTHY,
        ScenarioName::FaultDrill => Scenario::FAULT_DRILL,
    }
}

/// Collects every frame byte it is given.
#[derive(Default)]
struct Bytes(Vec<u8>);

impl TraceSink for Bytes {
    fn send(&mut self, frame: &[u8]) -> bool {
        self.0.extend_from_slice(frame);
        true
    }
}

/// The trace of each run, computed on the host.
fn host_traces(runs: &[Run]) -> Vec<Vec<u8>> {
    let mut traces = Vec::new();
    for (i, run) in runs.iter().enumerate() {
        let mut sink = Bytes::default();
        let report = run_script(
            run.machine.clone(),
            run.seed,
            run.steps,
            scenario(run.scenario),
            &mut sink,
        )
        .unwrap_or_else(|e| panic!("host run {i}: {e}"));
        assert_eq!(
            (report.dropped, report.encode_errors),
            (0, 0),
            "host run {i} lost frames"
        );
        traces.push(sink.0);
    }
    traces
}

/// Fails with the install command if QEMU or the cross target is missing.
fn require_tools() {
    let qemu = Command::new("qemu-system-arm").arg("--version").output();
    assert!(
        qemu.is_ok_and(|o| o.status.success()),
        "qemu-system-arm is not installed; install it with: apt-get install qemu-system-arm"
    );
    let sysroot = Command::new("rustc")
        .args(["--print", "sysroot"])
        .output()
        .expect("rustc runs");
    let sysroot = String::from_utf8(sysroot.stdout).expect("sysroot path is UTF-8");
    let target_lib = Path::new(sysroot.trim()).join("lib/rustlib").join(TARGET);
    assert!(
        target_lib.is_dir(),
        "Rust target {TARGET} is not installed; install it with: rustup target add {TARGET}"
    );
}

/// What the image wrote in QEMU: the trace of all runs (hex lines decoded back to bytes) and the
/// defmt log's lines as `(level, message)`.
struct Emulator {
    trace: Vec<u8>,
    log: Vec<(String, String)>,
}

/// Runs the image once for every test of this file.
fn emulator() -> &'static Emulator {
    static EMULATOR: OnceLock<Emulator> = OnceLock::new();
    EMULATOR.get_or_init(run_emulator)
}

fn run_emulator() -> Emulator {
    require_tools();
    let dir = Path::new(env!("CARGO_TARGET_TMPDIR"));
    let (frames, log) = (dir.join("qemu-frames.hex"), dir.join("qemu-defmt.bin"));
    let output = Command::new("bash")
        .arg(root().join("scripts/qemu-run.sh"))
        .arg(&frames)
        .arg(&log)
        .output()
        .expect("bash runs");
    let stderr = String::from_utf8_lossy(&output.stderr);
    assert!(
        output.status.success(),
        "scripts/qemu-run.sh failed ({}):\n{stderr}",
        output.status
    );
    let text = std::fs::read_to_string(&frames).expect("the script wrote the frames file");
    let mut trace = Vec::new();
    for (i, line) in text.lines().enumerate() {
        assert!(line.len() % 2 == 0, "frames line {}: odd hex length", i + 1);
        for pair in line.as_bytes().chunks(2) {
            let hex = std::str::from_utf8(pair).expect("ASCII hex");
            let byte = u8::from_str_radix(hex, 16)
                .unwrap_or_else(|_| panic!("frames line {}: {hex:?} is not hex", i + 1));
            trace.push(byte);
        }
    }
    let elf = root().join(format!(
        "firmware/images/qemu/target/{TARGET}/release/pfsm-qemu"
    ));
    let log = decode_log(
        &std::fs::read(&elf).expect("the script built the image"),
        &std::fs::read(&log).expect("the script wrote the log file"),
    );
    Emulator { trace, log }
}

/// The defmt frames of `bytes`, decoded with the table in `elf`; fails on a malformed or cut frame.
fn decode_log(elf: &[u8], bytes: &[u8]) -> Vec<(String, String)> {
    let table = Table::parse(elf)
        .expect("the image's ELF parses")
        .expect("the image has a defmt table");
    let mut stream = table.new_stream_decoder();
    stream.received(bytes);
    let mut lines = Vec::new();
    loop {
        match stream.decode() {
            Ok(frame) => lines.push((
                frame
                    .level()
                    .map_or("print".to_string(), |l| l.as_str().to_string()),
                frame.display_message().to_string(),
            )),
            Err(DecodeError::UnexpectedEof) => break,
            Err(DecodeError::Malformed) => panic!(
                "malformed defmt frame after {} lines: {lines:?}",
                lines.len()
            ),
        }
    }
    lines
}

#[test]
fn emulator_trace_matches_the_host_byte_for_byte() {
    let runs = runs();
    let host = host_traces(&runs).concat();
    let emulator = emulator().trace.as_slice();
    if let Some(at) = host.iter().zip(emulator).position(|(h, e)| h != e) {
        panic!(
            "traces differ at byte {at}: host {:02x?}, emulator {:02x?}",
            &host[at..(at + 16).min(host.len())],
            &emulator[at..(at + 16).min(emulator.len())]
        );
    }
    assert_eq!(
        host.len(),
        emulator.len(),
        "one trace is a prefix of the other"
    );
}

/// States reachable from the initial state 0 (AutoMoDe machines may hold unreachable ones).
fn reachable(machine: &Machine) -> BTreeSet<u8> {
    let mut seen = BTreeSet::from([0u8]);
    let mut todo = vec![0u8];
    while let Some(s) = todo.pop() {
        for t in &machine.states()[s as usize].transitions {
            if seen.insert(t.destination) {
                todo.push(t.destination);
            }
        }
    }
    seen
}

/// The runs are worth comparing: each run's trace decodes without damage into one header and one
/// step per control step, every reachable state is visited, transitions fire, and all six
/// behaviours run.
#[test]
fn runs_cover_every_behaviour_and_fire_transitions() {
    let runs = runs();
    let mut behaviours = BTreeSet::new();
    let mut faulted = false;
    for (r, (spec, trace)) in runs.iter().zip(host_traces(&runs)).enumerate() {
        let mut decoder = Decoder::new(&trace);
        let (mut headers, mut steps, mut fired, mut faults) = (0, 0, 0, 0);
        let mut visited = BTreeSet::new();
        for record in decoder.by_ref() {
            match record {
                Record::Header(_) => headers += 1,
                Record::Step { step, .. } => {
                    steps += 1;
                    visited.insert(step.state);
                    fired += u32::from(step.fired.is_some());
                }
                Record::Fault { .. } => faults += 1,
                _ => {}
            }
        }
        assert!(
            decoder.report().is_clean(),
            "run {r}: {:?}",
            decoder.report()
        );
        assert_eq!((headers, steps), (1, spec.steps), "run {r}");
        let reachable = reachable(&spec.machine);
        assert_eq!(visited, reachable, "run {r}: visited vs reachable states");
        faulted |= faults > 0;
        assert!(fired >= 3, "run {r}: only {fired} transitions fired");
        for &state in &visited {
            behaviours.insert(spec.machine.states()[state as usize].behaviour.id());
        }
    }
    assert_eq!(behaviours.len(), 6, "behaviours run: {behaviours:?}");
    assert!(faulted, "no run logs a device fault");
}

/// The image's defmt log: the boot line, one line per run naming its line in runs.txt and its
/// machine's short hash, and the controller's fault and recovery lines of the drill run, at their
/// levels; nothing at error level.
#[test]
fn emulator_log_has_the_boot_run_and_fault_lines() {
    let runs = runs();
    let log = &emulator().log;
    let has = |level: &str, message: &str| log.iter().any(|(l, m)| l == level && m == message);
    assert_eq!(
        log.first(),
        Some(&(
            "info".to_string(),
            format!("pfsm-qemu boot: {} runs", runs.len())
        )),
        "{log:#?}"
    );
    for (i, run) in runs.iter().enumerate() {
        let faults = scenario(run.scenario).faults.len();
        let line = format!(
            "run {i} (runs.txt:{}): machine {:08x}, seed {}, {} steps, {faults} scripted faults",
            run.line,
            short_hash(&run.machine),
            run.seed,
            run.steps
        );
        assert!(has("info", &line), "missing {line:?} in {log:#?}");
    }
    for (level, line) in [
        ("warn", "ground sensor fault at step 50: no acknowledge"),
        ("info", "ground sensor recovered at step 60"),
        ("warn", "range-and-bearing fault at step 120: bad data"),
        ("info", "range-and-bearing recovered at step 125"),
        ("warn", "range-and-bearing fault at step 200: bus error"),
    ] {
        assert!(has(level, line), "missing {level} {line:?} in {log:#?}");
    }
    assert!(
        log.iter().all(|(l, _)| l != "error"),
        "error lines in {log:#?}"
    );
}
