//! The arena simulator as the design's evaluator: each evaluation is one swarm run of the mission,
//! seeded with the instance, scored by the mission's score rule (objects delivered in foraging).
//!
//! A run's dump (every robot's frames, then the run record) can be kept: it is written, as the
//! run finishes, to `runs/run-EEEEEE.bin` under the dump folder, `EEEEEE` being the evaluation's
//! global index, which is also the run number inside the dump. The evaluator does not know which
//! candidate a machine is (two candidates may be the same machine), so the dumps are filed by
//! candidate once the design is done ([`super::output`]). A run depends only on its machine, seed
//! and index, so the bytes are the same whatever the number of jobs.
//!
//! Without dumps, a run's score depends only on what the robots execute and on the seed (the run
//! number is only written in the trace): a machine that executes as one already run on that seed
//! — the same machine sampled again, or one differing only in states it never reaches or in
//! digits its behaviours truncate away — gets that run's score without running again. The
//! score is the one the run would give, so the design is the same, with fewer simulations.

use std::collections::HashMap;
use std::fmt;
use std::fs;
use std::io;
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicU64, Ordering};
use std::sync::{Arc, Mutex};

use pfsm_shared::{Behaviour, Condition, Machine};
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
    /// Scores of runs made without dumps, by execution and seed (shared by clones).
    known: Arc<Mutex<KnownScores>>,
}

/// Scores already simulated, by what the robots executed and the run's seed. Executions are
/// numbered so that a score's key is 12 bytes, not a copy of the execution per run.
#[derive(Debug, Default)]
struct KnownScores {
    /// Each distinct execution ([`execution`]) met so far, numbered in order of meeting.
    executions: HashMap<Vec<u64>, u32>,
    /// Score by (execution number, seed).
    scores: HashMap<(u32, u64), f64>,
    /// Evaluations answered from `scores`.
    reused: u64,
}

/// What the robots of a run execute, as numbers: for each state reachable from the initial one
/// (by index), its behaviour and the parameter value it runs with, then each transition's
/// destination, condition and the values it fires with. Two machines with the same execution
/// make the same runs.
fn execution(machine: &Machine) -> Vec<u64> {
    let reachable = machine.reachable();
    let mut key = Vec::new();
    for (s, state) in machine.states().iter().enumerate() {
        if !reachable[s] {
            continue;
        }
        let executed = match state.behaviour {
            Behaviour::Exploration { rwm } => Behaviour::effective_rwm(rwm) as u64,
            Behaviour::Attraction { att: gain } | Behaviour::Repulsion { rep: gain } => {
                Behaviour::effective_gain(gain).to_bits() as u64
            }
            Behaviour::Stop | Behaviour::Phototaxis | Behaviour::AntiPhototaxis => 0,
        };
        key.extend([s as u64, state.behaviour.id() as u64, executed]);
        for t in &state.transitions {
            // ξ is executed truncated; β and η as written.
            let (written, _) = t.condition.p();
            let w = t.condition.w().map(|(eta, _)| eta);
            let p = match w {
                Some(_) => Condition::effective_xi(written),
                None => written,
            };
            key.extend([
                t.destination as u64,
                t.condition.id() as u64,
                p.to_bits(),
                w.unwrap_or(0.0).to_bits(),
            ]);
        }
        key.push(u64::MAX);
    }
    key
}

impl Simulator {
    /// Runs `config`'s mission and keeps only the scores.
    pub fn new(config: RunConfig) -> Simulator {
        Simulator {
            config,
            runs: None,
            written: Arc::default(),
            known: Arc::default(),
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
            known: Arc::default(),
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

    /// Evaluations answered with the score of a run already made (without dumps only).
    pub fn reused_runs(&self) -> u64 {
        self.known.lock().map_or(0, |k| k.reused)
    }

    /// The score of a run without its dump: remembered, or simulated and remembered.
    fn score(&self, machine: &Machine, run: u32, seed: u64) -> Result<f64, SimulatorError> {
        let key = execution(machine);
        let execution = {
            let mut known = self.known.lock().unwrap_or_else(|e| e.into_inner());
            let next = known.executions.len() as u32;
            let execution = *known.executions.entry(key).or_insert(next);
            if let Some(&score) = known.scores.get(&(execution, seed)) {
                known.reused += 1;
                return Ok(score);
            }
            execution
        };
        // Two jobs may make the same run at once: both get the same score.
        let score =
            sim_hal::run_score(machine, &self.config, run, seed).map_err(SimulatorError::Run)?;
        let mut known = self.known.lock().unwrap_or_else(|e| e.into_inner());
        known.scores.insert((execution, seed), score);
        Ok(score)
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
        let Some(dir) = &self.runs else {
            return self.score(machine, run, instance);
        };
        let outcome =
            sim_hal::run(machine, &self.config, run, instance).map_err(SimulatorError::Run)?;
        let path = dir.join(run_file(evaluation));
        let dump = outcome.dump();
        fs::write(&path, &dump).map_err(|source| SimulatorError::Write { path, source })?;
        self.written.fetch_add(dump.len() as u64, Ordering::Relaxed);
        Ok(outcome.score())
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use pfsm_shared::parse;
    use sim_hal::Mission;

    const THREE: &str = "--nstates 3 --s0 0 --rwm0 5.3 --n0 1 --n0x0 0 --c0x0 0 --p0x0 0.54 \
        --s1 2 --n1 1 --n1x0 0 --c1x0 3 --p1x0 2.7 --w1x0 4.5 --s2 4 --att2 2.2 --n2 1 --n2x0 0 --c2x0 5 --p2x0 0.3";

    fn key(text: &str) -> Vec<u64> {
        execution(&parse(text).unwrap())
    }

    #[test]
    fn executions_are_equal_exactly_when_the_robots_run_the_same() {
        let base = key(THREE);
        // State 2 is never reached: what it holds does not matter.
        assert_eq!(base, key(&THREE.replace("--s2 4 --att2 2.2", "--s2 1")));
        // Digits the behaviours and conditions truncate away do not matter.
        assert_eq!(base, key(&THREE.replace("--rwm0 5.3", "--rwm0 5.9")));
        assert_eq!(base, key(&THREE.replace("--p1x0 2.7", "--p1x0 2.2")));
        // Everything executed does.
        for changed in [
            THREE.replace("--rwm0 5.3", "--rwm0 6.1"),
            THREE.replace("--p0x0 0.54", "--p0x0 0.55"),
            THREE.replace("--w1x0 4.5", "--w1x0 4.6"),
            THREE.replace("--c1x0 3", "--c1x0 4"),
            THREE.replace("--s1 2", "--s1 3"),
        ] {
            assert_ne!(base, key(&changed), "{changed}");
        }
        // Reached, state 2 counts.
        let reaching = THREE.replace("--n1 1 --n1x0 0", "--n1 1 --n1x0 1");
        assert_ne!(
            key(&reaching),
            key(&reaching.replace("--att2 2.2", "--att2 3.2"))
        );
    }

    #[test]
    fn a_remembered_score_is_the_run_s() {
        let config = RunConfig::new(Mission {
            robots: 4,
            steps: 100,
            ..Mission::foraging()
        });
        let simulator = Simulator::new(config.clone());
        let m = parse(THREE).unwrap();
        let twin = parse(&THREE.replace("--rwm0 5.3", "--rwm0 5.8")).unwrap();
        let first = simulator.evaluate(&m, 7, 0).unwrap();
        assert_eq!(simulator.reused_runs(), 0);
        assert_eq!(simulator.evaluate(&twin, 7, 1).unwrap(), first);
        assert_eq!(simulator.reused_runs(), 1);
        assert_eq!(first, sim_hal::run(&twin, &config, 1, 7).unwrap().score());
        // Another seed is another run.
        simulator.evaluate(&twin, 8, 2).unwrap();
        assert_eq!(simulator.reused_runs(), 1);
    }
}
