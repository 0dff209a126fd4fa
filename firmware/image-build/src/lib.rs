//! What the firmware images' `build.rs` do, in one place: put the image's `memory.x` on the linker's
//! search path, and turn the machines the image runs into Rust constants, checked here with the same
//! parser `pfsm fsm check` uses. A malformed machine fails the build with the parser's message
//! (what is wrong, the token and its byte offset), so no image carries a machine that could halt the
//! robot at boot, nor the parser and float formatting that checking at boot would need.
//!
//! - [`machine_source`]: one machine (the e-puck2 image's `PFSM_FSM`);
//! - [`parse_runs`] and [`runs_source`]: the emulator image's `runs.txt`, one run per line;
//! - [`link_memory_x`], [`write_out`], [`fail`]: cargo's side of a build script.

use std::fmt::{self, Write as _};
use std::path::PathBuf;

pub use pfsm_shared::codegen::short_hash;
use pfsm_shared::codegen::write_machine_expr;
use pfsm_shared::{ConfigError, Machine};

/// Rust source defining `pub const {name}: Machine` and `pub const {name}_HASH: u32` (the
/// machine's short hash, [`short_hash`]) for the configuration string `text`.
pub fn machine_source(name: &str, text: &str) -> Result<String, ConfigError> {
    let machine = pfsm_shared::parse(text)?;
    let mut out = String::new();
    // Writing into a String cannot fail.
    let _ = writeln!(out, "/// `{}`", text.trim());
    let _ = write!(out, "pub const {name}: ::pfsm_shared::Machine = ");
    let _ = write_machine_expr(&machine, &mut out);
    let _ = writeln!(out, ";");
    let _ = writeln!(
        out,
        "/// CRC-32 of `{name}`'s canonical string.\npub const {name}_HASH: u32 = {:#010x};",
        short_hash(&machine)
    );
    Ok(out)
}

/// The scripted devices' faults in a run (`pfsm_firmware::script::Scenario`'s constants).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum ScenarioName {
    /// `Scenario::HEALTHY`, the default.
    Healthy,
    /// `Scenario::FAULT_DRILL`, written `drill`.
    FaultDrill,
}

impl ScenarioName {
    /// The word `runs.txt` names it by.
    pub fn from_word(word: &str) -> Option<ScenarioName> {
        match word {
            "healthy" => Some(ScenarioName::Healthy),
            "drill" => Some(ScenarioName::FaultDrill),
            _ => None,
        }
    }

    /// The constant's path, for emitted source.
    pub fn path(self) -> &'static str {
        match self {
            ScenarioName::Healthy => "::pfsm_firmware::script::Scenario::HEALTHY",
            ScenarioName::FaultDrill => "::pfsm_firmware::script::Scenario::FAULT_DRILL",
        }
    }
}

/// One run of the emulator image: `<seed> <steps> [healthy|drill] <configuration string>`.
#[derive(Clone, Debug, PartialEq)]
pub struct Run {
    /// 1-based line of `runs.txt`.
    pub line: usize,
    pub seed: u64,
    pub steps: u32,
    pub scenario: ScenarioName,
    pub machine: Machine,
}

/// Why a line of `runs.txt` is not a run.
#[derive(Clone, Debug, PartialEq)]
pub enum RunsError {
    /// Fewer than three fields.
    MissingField { line: usize },
    /// The word before the configuration string names no scenario.
    UnknownScenario { line: usize, word: String },
    /// The seed or the step count is not a non-negative integer of its width.
    NotAnInteger {
        line: usize,
        field: &'static str,
        text: String,
    },
    /// The configuration string is malformed.
    Machine { line: usize, error: ConfigError },
    /// No run at all.
    Empty,
}

impl fmt::Display for RunsError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            RunsError::MissingField { line } => {
                write!(
                    f,
                    "line {line}: expected <seed> <steps> [healthy|drill] <configuration string>"
                )
            }
            RunsError::UnknownScenario { line, word } => {
                write!(
                    f,
                    "line {line}: `{word}` is not a scenario (healthy or drill)"
                )
            }
            RunsError::NotAnInteger { line, field, text } => {
                write!(
                    f,
                    "line {line}: {field} `{text}` is not a non-negative integer"
                )
            }
            RunsError::Machine { line, error } => write!(f, "line {line}: {error}"),
            RunsError::Empty => write!(f, "no runs (every line is blank or a # comment)"),
        }
    }
}

impl std::error::Error for RunsError {}

/// The runs of a `runs.txt`: one per line, blank lines and lines starting with `#` skipped; fields
/// separated by single spaces, the configuration string (which starts with `--`) being the rest of
/// the line, optionally after a scenario word.
pub fn parse_runs(text: &str) -> Result<Vec<Run>, RunsError> {
    let mut runs = Vec::new();
    for (index, raw) in text.lines().enumerate() {
        let line = index + 1;
        let trimmed = raw.trim();
        if trimmed.is_empty() || trimmed.starts_with('#') {
            continue;
        }
        let mut fields = trimmed.splitn(3, ' ');
        let (Some(seed), Some(steps), Some(config)) = (fields.next(), fields.next(), fields.next())
        else {
            return Err(RunsError::MissingField { line });
        };
        let integer = |field: &'static str, text: &str| RunsError::NotAnInteger {
            line,
            field,
            text: text.to_string(),
        };
        let seed = seed.parse().map_err(|_| integer("seed", seed))?;
        let steps = steps.parse().map_err(|_| integer("steps", steps))?;
        let (scenario, config) = if config.starts_with("--") {
            (ScenarioName::Healthy, config)
        } else {
            let (word, rest) = config.split_once(' ').unwrap_or((config, ""));
            let scenario =
                ScenarioName::from_word(word).ok_or_else(|| RunsError::UnknownScenario {
                    line,
                    word: word.to_string(),
                })?;
            (scenario, rest)
        };
        let machine =
            pfsm_shared::parse(config).map_err(|error| RunsError::Machine { line, error })?;
        runs.push(Run {
            line,
            seed,
            steps,
            scenario,
            machine,
        });
    }
    if runs.is_empty() {
        return Err(RunsError::Empty);
    }
    Ok(runs)
}

/// Rust source defining `const RUNS: [Run; N]` for the runs of `text`, where the including
/// crate defines `Run { line: u32, seed: u64, steps: u32, scenario: Scenario, hash: u32,
/// machine: Machine }` and depends on `pfsm-firmware` and `pfsm-shared`.
pub fn runs_source(text: &str) -> Result<String, RunsError> {
    let runs = parse_runs(text)?;
    let mut out = String::new();
    let _ = writeln!(out, "const RUNS: [Run; {}] = [", runs.len());
    for run in &runs {
        let _ = write!(
            out,
            "Run {{ line: {}, seed: {}, steps: {}, scenario: {}, hash: {:#010x}, machine: ",
            run.line,
            run.seed,
            run.steps,
            run.scenario.path(),
            short_hash(&run.machine)
        );
        let _ = write_machine_expr(&run.machine, &mut out);
        let _ = writeln!(out, " }},");
    }
    let _ = writeln!(out, "];");
    Ok(out)
}

fn out_dir() -> PathBuf {
    match std::env::var_os("OUT_DIR") {
        Some(dir) => PathBuf::from(dir),
        None => fail("OUT_DIR is not set: run this from a cargo build script"),
    }
}

/// Writes `contents` to `OUT_DIR/name`, for `include!(concat!(env!("OUT_DIR"), "/name"))`.
pub fn write_out(name: &str, contents: &str) {
    let path = out_dir().join(name);
    if let Err(e) = std::fs::write(&path, contents) {
        fail(&format!("cannot write {}: {e}", path.display()));
    }
}

/// Puts the image's `memory.x` (its bytes) where cortex-m-rt's `link.x` finds it.
pub fn link_memory_x(memory_x: &[u8]) {
    let dir = out_dir();
    if let Err(e) = std::fs::write(dir.join("memory.x"), memory_x) {
        fail(&format!("cannot write memory.x: {e}"));
    }
    println!("cargo:rustc-link-search={}", dir.display());
    println!("cargo:rerun-if-changed=memory.x");
    println!("cargo:rerun-if-changed=build.rs");
}

/// Stops the build with `message` (cargo shows a failed build script's stderr).
pub fn fail(message: &str) -> ! {
    eprintln!("error: {message}");
    std::process::exit(1)
}

/// Rust source defining `pub const {const_name}: Option<{rust_type}>` from the environment
/// variable `var` (`None` if unset); fails the build if it is set but not a `T`.
pub fn setting_source<T: std::str::FromStr + fmt::Display>(
    var: &str,
    const_name: &str,
    rust_type: &str,
) -> String {
    println!("cargo:rerun-if-env-changed={var}");
    let value = match std::env::var(var) {
        Err(std::env::VarError::NotPresent) => None,
        Err(std::env::VarError::NotUnicode(_)) => fail(&format!("{var} is not UTF-8")),
        Ok(text) => match text.trim().parse::<T>() {
            Ok(v) => Some(v),
            Err(_) => fail(&format!("{var} = `{text}` is not a {rust_type}")),
        },
    };
    match value {
        None => format!("pub const {const_name}: Option<{rust_type}> = None;\n"),
        Some(v) => format!("pub const {const_name}: Option<{rust_type}> = Some({v});\n"),
    }
}
