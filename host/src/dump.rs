//! Trace dumps on disk: reading them, describing their damage, and writing run dumps.
//!
//! A dump is a concatenation of trace frames (see `docs/trace-format.md`): one robot's frames as
//! downloaded from the robot, or a whole run (every robot's frames and a run record with the score).

use std::path::{Path, PathBuf};

use pfsm_shared::trace::{
    encode_mission, encode_run, DamageReport, Decoder, MissionRecord, Record, RunRecord,
};

/// What is wrong with the dumps named, or with putting them together.
#[derive(Debug, thiserror::Error)]
pub enum DumpError {
    #[error("cannot read dump {}: {source}", path.display())]
    Read {
        path: PathBuf,
        source: std::io::Error,
    },
    #[error("cannot list {}: {source}", path.display())]
    List {
        path: PathBuf,
        source: std::io::Error,
    },
    #[error("{} holds no *.bin dumps", .0.display())]
    EmptyDirectory(PathBuf),
    #[error("no such dump: {}", .0.display())]
    Missing(PathBuf),
    #[error("{} already holds a run record: it is a run dump, not a robot dump", .0.display())]
    RunDump(PathBuf),
    #[error("{} is from run {second_run} but {} is from run {first_run}; pass --run to override", second.display(), first.display())]
    MixedRuns {
        first: PathBuf,
        first_run: u32,
        second: PathBuf,
        second_run: u32,
    },
    #[error("no robot header in any dump: cannot tell which run they belong to (pass --run)")]
    NoHeader,
    #[error("cannot encode the run record: {0}")]
    Encode(String),
}

/// Reads a whole dump file.
pub fn read(path: &Path) -> Result<Vec<u8>, DumpError> {
    std::fs::read(path).map_err(|source| DumpError::Read {
        path: path.to_owned(),
        source,
    })
}

/// The dump files named on the command line: files as given, directories expanded to their `*.bin`
/// files (sorted, so that every listing gives the same order).
pub fn expand(paths: &[PathBuf]) -> Result<Vec<PathBuf>, DumpError> {
    let mut out = Vec::new();
    for p in paths {
        if p.is_dir() {
            let mut files: Vec<PathBuf> = std::fs::read_dir(p)
                .map_err(|source| DumpError::List {
                    path: p.clone(),
                    source,
                })?
                .filter_map(|e| e.ok().map(|e| e.path()))
                .filter(|f| f.is_file() && f.extension().is_some_and(|e| e == "bin"))
                .collect();
            files.sort();
            if files.is_empty() {
                return Err(DumpError::EmptyDirectory(p.clone()));
            }
            out.extend(files);
        } else if p.exists() {
            out.push(p.clone());
        } else {
            return Err(DumpError::Missing(p.clone()));
        }
    }
    Ok(out)
}

/// One line describing what was damaged, or `None` for a clean dump.
pub fn damage_summary(report: &DamageReport) -> Option<String> {
    if report.is_clean() {
        return None;
    }
    let mut parts = Vec::new();
    let mut add = |n: u64, what: &str| {
        if n > 0 {
            parts.push(format!("{n} {what}"));
        }
    };
    add(report.bad_crc, "bad CRC");
    add(report.cobs_errors, "COBS errors");
    add(report.oversized, "oversized chunks");
    add(report.malformed, "malformed frames");
    add(report.unknown_tags, "unknown tags");
    add(report.newer_versions, "headers of a newer format");
    add(report.sequence_gaps, "sequence gaps");
    add(report.missing_frames, "missing frames");
    add(report.sequence_regressions, "sequence regressions");
    add(report.resynchronised, "frames recovered after damage");
    add(report.damaged_bytes, "damaged bytes");
    add(report.truncated_tail, "bytes of truncated tail");
    Some(parts.join(", "))
}

/// What a set of robot dumps says about its run, for writing the run record.
#[derive(Debug, Clone, PartialEq)]
pub struct RunFacts {
    pub run: u32,
    pub robots: u16,
    pub steps: u32,
    /// One line per damaged robot dump: its path and [`damage_summary`], for the caller to show.
    pub warnings: Vec<String>,
}

/// Checks that robot dumps belong to one run and finds its robot count and length.
pub fn run_facts(
    dumps: &[(PathBuf, Vec<u8>)],
    run_override: Option<u32>,
) -> Result<RunFacts, DumpError> {
    // Every header's run id, with the first file that carries it.
    let mut runs: Vec<(u32, PathBuf)> = Vec::new();
    let mut robots = std::collections::BTreeSet::new();
    let mut steps = 0u32;
    let mut warnings = Vec::new();
    for (path, bytes) in dumps {
        let mut decoder = Decoder::new(bytes);
        for record in &mut decoder {
            match record {
                Record::Header(h) => {
                    robots.insert(h.robot);
                    if !runs.iter().any(|(r, _)| *r == h.run) {
                        runs.push((h.run, path.clone()));
                    }
                }
                Record::Step { index, .. } => steps = steps.max(index + 1),
                Record::End { end, .. } => steps = steps.max(end.steps),
                Record::Run(_) => return Err(DumpError::RunDump(path.clone())),
                _ => {}
            }
        }
        if let Some(s) = damage_summary(decoder.report()) {
            warnings.push(format!("{}: {s}", path.display()));
        }
    }
    if let ([(r0, p0), (r1, p1), ..], None) = (runs.as_slice(), run_override) {
        return Err(DumpError::MixedRuns {
            first: p0.clone(),
            first_run: *r0,
            second: p1.clone(),
            second_run: *r1,
        });
    }
    let run = run_override.or(runs.first().map(|(r, _)| *r));
    let run = run.ok_or(DumpError::NoHeader)?;
    Ok(RunFacts {
        run,
        robots: robots.len() as u16,
        steps,
        warnings,
    })
}

/// The bytes of a run dump: every robot dump verbatim (nothing valid is lost, damaged bytes stay
/// for later readers to judge) followed by the run record and the mission record.
pub fn assemble(
    dumps: &[(PathBuf, Vec<u8>)],
    record: &RunRecord,
    mission: &MissionRecord,
) -> Result<Vec<u8>, DumpError> {
    let mut out = Vec::new();
    for (_, bytes) in dumps {
        out.extend_from_slice(bytes);
        // A robot dump cut short must not glue its tail to the next robot's first frame.
        if bytes.last().is_some_and(|&b| b != 0) {
            out.push(0);
        }
    }
    let mut frame = [0u8; 64];
    let n = encode_run(record, 0, &mut frame).map_err(|e| DumpError::Encode(e.to_string()))?;
    out.extend_from_slice(&frame[..n]);
    let n = encode_mission(mission, 1, &mut frame).map_err(|e| DumpError::Encode(e.to_string()))?;
    out.extend_from_slice(&frame[..n]);
    Ok(out)
}
