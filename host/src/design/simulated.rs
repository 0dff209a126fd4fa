//! The arena simulator as the design's evaluator: each evaluation is one swarm run of the mission,
//! seeded with the instance, scored by the mission's score rule (objects delivered in foraging).
//!
//! A run's dump (every robot's frames, then the run record) can be kept: it is written, as the
//! run finishes, to `runs/run-EEEEEE.bin` under the dump folder, `EEEEEE` being the evaluation's
//! global index, which is also the run number inside the dump. The evaluator does not know which
//! candidate a machine is (two candidates may be the same machine), so the dumps are filed by
//! candidate once the design is done ([`super::output`]). A run depends only on its machine, seed
//! and index, so the bytes are the same whatever the number of jobs.

use std::fmt;
use std::fs;
use std::io;
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicU64, Ordering};
use std::sync::Arc;

use pfsm_shared::Machine;
use sim_hal::{RunConfig, RunError};

use super::Evaluator;

/// Folder, under a design's output folder, where dumps are written while the design runs.
pub const RUNS_DIR: &str = "runs";

/// File name of the dump of evaluation `evaluation`.
pub fn run_file(evaluation: u64) -> String {
    format!("run-{evaluation:06}.bin")
}

/// Why a simulated evaluation failed.
#[derive(Debug)]
pub enum SimulatorError {
    /// The evaluation index does not fit a run number (32 bits).
    RunNumber { evaluation: u64 },
    /// The simulator refused the run.
    Run(RunError),
    /// A dump or folder could not be written.
    Write { path: PathBuf, source: io::Error },
}

impl fmt::Display for SimulatorError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            SimulatorError::RunNumber { evaluation } => write!(
                f,
                "evaluation {evaluation} does not fit a run number (at most {})",
                u32::MAX
            ),
            SimulatorError::Run(e) => write!(f, "simulation failed: {e}"),
            SimulatorError::Write { path, source } => {
                write!(f, "cannot write {}: {source}", path.display())
            }
        }
    }
}

/// The underlying errors are part of the message (as in `sim_hal::RunError`), so no source is
/// chained: a printed chain would repeat them.
impl std::error::Error for SimulatorError {}

/// Scores machines by simulated runs of one mission.
#[derive(Clone, Debug)]
pub struct Simulator {
    config: RunConfig,
    /// Where dumps go (`<dir>/runs/`), if they are kept.
    runs: Option<PathBuf>,
    /// Bytes of dumps written so far (shared by clones, which write into the same folder).
    written: Arc<AtomicU64>,
}

impl Simulator {
    /// Runs `config`'s mission and keeps only the scores.
    pub fn new(config: RunConfig) -> Simulator {
        Simulator {
            config,
            runs: None,
            written: Arc::default(),
        }
    }

    /// Runs `config`'s mission and writes each run's dump under `dir/runs/` (created here).
    pub fn with_dumps(config: RunConfig, dir: &Path) -> Result<Simulator, SimulatorError> {
        let runs = dir.join(RUNS_DIR);
        fs::create_dir_all(&runs).map_err(|source| SimulatorError::Write {
            path: runs.clone(),
            source,
        })?;
        Ok(Simulator {
            config,
            runs: Some(runs),
            written: Arc::default(),
        })
    }

    pub fn config(&self) -> &RunConfig {
        &self.config
    }

    /// True if dumps are written.
    pub fn keeps_dumps(&self) -> bool {
        self.runs.is_some()
    }

    /// Bytes of dumps written so far: the disk a design's dumps take.
    pub fn dump_bytes(&self) -> u64 {
        self.written.load(Ordering::Relaxed)
    }
}

impl Evaluator for Simulator {
    type Error = SimulatorError;

    fn evaluate(
        &self,
        machine: &Machine,
        instance: u64,
        evaluation: u64,
    ) -> Result<f64, SimulatorError> {
        let run =
            u32::try_from(evaluation).map_err(|_| SimulatorError::RunNumber { evaluation })?;
        let outcome =
            sim_hal::run(machine, &self.config, run, instance).map_err(SimulatorError::Run)?;
        if let Some(dir) = &self.runs {
            let path = dir.join(run_file(evaluation));
            let dump = outcome.dump();
            fs::write(&path, &dump).map_err(|source| SimulatorError::Write { path, source })?;
            self.written.fetch_add(dump.len() as u64, Ordering::Relaxed);
        }
        Ok(outcome.score())
    }
}
