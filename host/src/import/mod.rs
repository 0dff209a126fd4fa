//! Traces from other tools, turned into the project's run dumps and manifest so that every
//! command reads them unchanged.
//!
//! An import is all or nothing: every file is parsed and checked first, the dumps are written
//! under temporary names and renamed only when all were written, so a refused file leaves the
//! output directory as it was.

pub mod automode;

use std::fs;
use std::path::{Path, PathBuf};

use pfsm_shared::trace::{
    encode_run, End, Header, RunRecord, Step, TraceWriter, FORMAT_VERSION, MAX_FRAME,
};
use pfsm_shared::Machine;

use crate::campaign::{dump_name, summarise, MANIFEST};
use crate::manifest::{FiringsOnly, MachineEntry, Manifest, RunEntry, Source};

/// The manifest's `firings` value for imports whose firings name the destination only: the likelihood of a firing
/// is then the probability of reaching its destination (a sum over the state's transitions that
/// lead there).
pub const DESTINATION_FIRINGS: &str = "destination";

/// Why an import could not be written: what failed, on which run or file.
#[derive(Debug, thiserror::Error)]
pub enum ImportError {
    #[error("nothing to import: no run")]
    NoRun,
    #[error("{} already holds dumps or a manifest: import into an empty directory", dir.display())]
    Occupied { dir: PathBuf },
    #[error("cannot list {}", dir.display())]
    List {
        dir: PathBuf,
        #[source]
        source: std::io::Error,
    },
    #[error("cannot create {}", dir.display())]
    Create {
        dir: PathBuf,
        #[source]
        source: std::io::Error,
    },
    #[error("cannot write {}", path.display())]
    Write {
        path: PathBuf,
        #[source]
        source: std::io::Error,
    },
    #[error("cannot rename into {}", path.display())]
    Rename {
        path: PathBuf,
        #[source]
        source: std::io::Error,
    },
    /// Run `run` does not fit the trace format (its message says which field).
    #[error("cannot encode run {run}: {error}")]
    Encode {
        run: u32,
        error: pfsm_shared::trace::EncodeError,
    },
    #[error(transparent)]
    Manifest(#[from] serde_json::Error),
}

/// One imported run, ready to write.
#[derive(Clone, Debug, PartialEq)]
pub struct ImportedRun {
    /// The file it came from.
    pub source: PathBuf,
    pub score: f64,
    pub seed: Option<u64>,
    /// Per robot, its steps.
    pub robots: Vec<Vec<Step>>,
}

/// How an import was made, for the manifest.
#[derive(Clone, Debug)]
pub struct Provenance {
    /// The format's name, e.g. `automode`.
    pub format: &'static str,
    pub mission: String,
    pub control_period_ms: u16,
}

/// The bytes of one run dump: each robot's header, steps and end frames, then the run record.
pub fn run_dump(
    machine: &Machine,
    run: u32,
    imported: &ImportedRun,
    period_ms: u16,
) -> Result<Vec<u8>, ImportError> {
    let steps = imported.robots.first().map_or(0, Vec::len);
    let mut out = Vec::new();
    let mut frame = vec![0u8; 2 * MAX_FRAME];
    let encode = |error: pfsm_shared::trace::EncodeError| ImportError::Encode { run, error };
    for (robot, robot_steps) in imported.robots.iter().enumerate() {
        let robot = robot as u16;
        let mut writer = TraceWriter::new(robot).map_err(encode)?;
        let header = Header {
            version: FORMAT_VERSION,
            robot,
            run,
            seed: imported.seed.unwrap_or(0),
            machine: machine.clone(),
            control_period_ms: period_ms,
        };
        let n = writer.header(&header, &mut frame).map_err(encode)?;
        out.extend_from_slice(&frame[..n]);
        for step in robot_steps {
            if let Some(n) = writer.step(step, &mut frame).map_err(encode)? {
                out.extend_from_slice(&frame[..n]);
            }
        }
        let end = End {
            steps: robot_steps.len() as u32,
        };
        let n = writer.end(&end, &mut frame).map_err(encode)?;
        out.extend_from_slice(&frame[..n]);
    }
    let record = RunRecord {
        run,
        score: imported.score,
        robots: imported.robots.len() as u16,
        steps: steps as u32,
    };
    let n = encode_run(&record, 0, &mut frame).map_err(encode)?;
    out.extend_from_slice(&frame[..n]);
    Ok(out)
}

/// The manifest of an import, in the shape `pfsm simulate` writes (one machine, its runs), plus
/// where the runs came from and how firings are recorded.
pub fn manifest(machine: &Machine, runs: &[ImportedRun], how: &Provenance) -> Manifest {
    let scores: Vec<f64> = runs.iter().map(|r| r.score).collect();
    let robots = runs.first().map_or(0, |r| r.robots.len());
    let steps = runs
        .first()
        .and_then(|r| r.robots.first())
        .map_or(0, Vec::len);
    let mut sources: Vec<Source> = Vec::new();
    for r in runs {
        let file = r.source.display().to_string();
        match sources.last_mut() {
            Some(s) if s.file == file => s.runs += 1,
            _ => sources.push(Source { file, runs: 1 }),
        }
    }
    Manifest {
        mission: how.mission.clone(),
        rab_range_m: None,
        light_intensity: None,
        robots,
        steps: u32::try_from(steps).unwrap_or(u32::MAX),
        control_period_ms: how.control_period_ms,
        mode: format!("import-{}", how.format),
        faults: None,
        seed: None,
        runs_per_machine: runs.len(),
        seed_rule: "each run's own seed as its source printed it (null when not printed); headers carry it, 0 when unknown".to_owned(),
        firings: Some(DESTINATION_FIRINGS.to_owned()),
        sources,
        machines: vec![MachineEntry {
            index: 0,
            machine: machine.to_string(),
            summary: (!scores.is_empty()).then(|| summarise(&scores)),
        }],
        runs: runs
            .iter()
            .enumerate()
            .map(|(i, r)| RunEntry {
                run: i as u32,
                machine: 0,
                seed: r.seed,
                score: r.score,
                faulted_steps: 0,
                dropped_frames: 0,
                file: Some(dump_name(i as u32)),
            })
            .collect(),
    }
}

/// Writes the runs as `run-NNNNNN.bin` dumps (numbered from 0 in the given order) and the
/// manifest into `dir`, which must not hold dumps or a manifest already. Everything is encoded
/// first, then written under temporary names and renamed.
pub fn write(
    dir: &Path,
    machine: &Machine,
    runs: &[ImportedRun],
    how: &Provenance,
) -> Result<Vec<PathBuf>, ImportError> {
    if runs.is_empty() {
        return Err(ImportError::NoRun);
    }
    if dir.exists() {
        let occupied = fs::read_dir(dir)
            .map_err(|source| ImportError::List {
                dir: dir.to_owned(),
                source,
            })?
            .filter_map(|e| e.ok())
            .any(|e| {
                let name = e.file_name();
                let name = name.to_string_lossy();
                name == MANIFEST || name.ends_with(".bin")
            });
        if occupied {
            return Err(ImportError::Occupied {
                dir: dir.to_owned(),
            });
        }
    }
    let mut files: Vec<(PathBuf, Vec<u8>)> = Vec::with_capacity(runs.len() + 1);
    for (i, r) in runs.iter().enumerate() {
        let bytes = run_dump(machine, i as u32, r, how.control_period_ms)?;
        files.push((dir.join(dump_name(i as u32)), bytes));
    }
    let mut text = serde_json::to_string_pretty(&manifest(machine, runs, how))?;
    text.push('\n');
    files.push((dir.join(MANIFEST), text.into_bytes()));
    fs::create_dir_all(dir).map_err(|source| ImportError::Create {
        dir: dir.to_owned(),
        source,
    })?;
    let temporary = |p: &Path| {
        let mut name = std::ffi::OsString::from(".");
        name.push(p.file_name().unwrap_or_default());
        name.push(".partial");
        p.with_file_name(name)
    };
    let mut written: Vec<PathBuf> = Vec::new();
    let result = files.iter().try_for_each(|(path, bytes)| {
        let tmp = temporary(path);
        written.push(tmp.clone());
        fs::write(&tmp, bytes).map_err(|source| ImportError::Write { path: tmp, source })
    });
    if let Err(e) = result {
        for tmp in &written {
            let _ = fs::remove_file(tmp);
        }
        return Err(e);
    }
    for (path, _) in &files {
        fs::rename(temporary(path), path).map_err(|source| ImportError::Rename {
            path: path.clone(),
            source,
        })?;
    }
    Ok(files.into_iter().map(|(p, _)| p).collect())
}

/// Whether the dumps in `dir` were imported with destination-only firings (its manifest says
/// so).
pub fn destination_firings(dir: &Path) -> bool {
    let Ok(text) = fs::read_to_string(dir.join(MANIFEST)) else {
        return false;
    };
    serde_json::from_str::<FiringsOnly>(&text)
        .is_ok_and(|m| m.firings.as_deref() == Some(DESTINATION_FIRINGS))
}
