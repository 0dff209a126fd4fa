//! The machines under study and their behaviour data.
//!
//! A subject is a machine with the dumps of the runs it was observed in. The paper takes them from
//! automatic design: the runs made while irace evaluated the machine. The estimators only ever see
//! these dumps; the machine's other runs (truth) are simulated later, on fresh seeds.

use std::path::{Path, PathBuf};

use pfsm_shared::{Machine, MAX_STATES};
use serde::Serialize;

use super::{Progress, ReproduceError, Settings};
use crate::campaign::Campaign;
use crate::episode::{self, Dataset};
use crate::estimate::Evidence;

/// A machine and the runs it was observed in.
#[derive(Clone, Debug, Serialize)]
pub struct Subject {
    /// Position in the study (0-based).
    pub index: usize,
    #[serde(serialize_with = "as_string")]
    pub machine: Machine,
    /// Where the machine came from, e.g. `design 3, candidate 117` or `fsms line 4`.
    pub origin: String,
    /// Its behaviour data: one run dump per run.
    pub dumps: Vec<PathBuf>,
    /// The swarm score of each of those runs.
    pub scores: Vec<f64>,
    /// Share of all robot-steps spent in each state.
    pub time_share: Vec<f64>,
    /// States whose share reaches [`Settings::active_share`].
    pub active_states: usize,
}

pub(crate) fn as_string<S: serde::Serializer>(m: &Machine, s: S) -> Result<S::Ok, S::Error> {
    s.serialize_str(&m.to_string())
}

impl Subject {
    /// Mean score of the behaviour runs (the naive estimate of any modification).
    pub fn mean_score(&self) -> f64 {
        self.scores.iter().sum::<f64>() / self.scores.len() as f64
    }

    /// Reads the behaviour data back.
    pub fn load(&self) -> Result<Dataset, ReproduceError> {
        load(&self.dumps)
    }
}

/// Decodes run dumps into one data set ([`episode::load`], with the stage's context).
pub fn load(dumps: &[PathBuf]) -> Result<Dataset, ReproduceError> {
    episode::load(dumps).map_err(ReproduceError::Behaviour)
}

/// Share of robot-steps in each state of the machine that produced `evidence`.
pub fn time_share(evidence: &Evidence) -> Vec<f64> {
    let states = evidence.behaviour.len();
    let mut time = [0u64; MAX_STATES];
    for e in &evidence.episodes {
        for (s, t) in e.time_in.iter().enumerate() {
            time[s] += u64::from(*t);
        }
    }
    let total: u64 = time.iter().sum();
    (0..states)
        .map(|s| {
            if total == 0 {
                0.0
            } else {
                time[s] as f64 / total as f64
            }
        })
        .collect()
}

/// A candidate subject before selection: machine, origin, dumps and scores.
pub struct Candidate {
    pub machine: Machine,
    pub origin: String,
    pub dumps: Vec<PathBuf>,
    pub scores: Vec<f64>,
}

/// Measures the active states of every candidate and keeps the `settings.machines` with the most
/// (at least `settings.min_active_states`); ties keep the earlier candidate.
pub fn select(
    candidates: Vec<Candidate>,
    settings: &Settings,
    progress: &dyn Progress,
) -> Result<Vec<Subject>, ReproduceError> {
    progress.stage("measuring active states", candidates.len() as u64);
    let mut measured = Vec::new();
    for c in candidates {
        let data = load(&c.dumps)?;
        let share = time_share(&Evidence::new(&data));
        let active = share
            .iter()
            .filter(|&&x| x >= settings.active_share)
            .count();
        progress.tick();
        if active >= settings.min_active_states {
            measured.push((active, c, share));
        }
    }
    // Stable: among equals the earlier candidate stays first.
    measured.sort_by_key(|m| std::cmp::Reverse(m.0));
    Ok(measured
        .into_iter()
        .take(settings.machines)
        .enumerate()
        .map(|(index, (active_states, c, time_share))| Subject {
            index,
            machine: c.machine,
            origin: c.origin,
            dumps: c.dumps,
            scores: c.scores,
            time_share,
            active_states,
        })
        .collect())
}

/// Reads machines from a file, one AutoMoDe string per line (blank lines and `#` comments skipped).
pub fn read_machines(path: &Path) -> Result<Vec<(usize, Machine)>, ReproduceError> {
    let text = std::fs::read_to_string(path).map_err(|source| ReproduceError::Read {
        path: path.to_owned(),
        source,
    })?;
    let mut out = Vec::new();
    for (i, line) in text.lines().enumerate() {
        let line = line.trim();
        if line.is_empty() || line.starts_with('#') {
            continue;
        }
        let m = pfsm_shared::parse(line).map_err(|error| ReproduceError::Machine {
            path: path.to_owned(),
            line: i + 1,
            error: Box::new(error),
        })?;
        out.push((i + 1, m));
    }
    if out.is_empty() {
        return Err(ReproduceError::NoMachine {
            path: path.to_owned(),
        });
    }
    Ok(out)
}

/// Candidates from given machines: each run `behaviour_runs` times, dumps under `OUT/behaviour`.
pub fn from_machines(
    path: &Path,
    settings: &Settings,
    progress: &dyn Progress,
) -> Result<Vec<Candidate>, ReproduceError> {
    let machines = read_machines(path)?;
    let campaign = Campaign {
        machines: machines.iter().map(|(_, m)| m.clone()).collect(),
        runs: settings.behaviour_runs,
        seed: settings.seeds().behaviour,
        config: settings.run_config(),
    };
    let dir = settings.out.join("behaviour");
    progress.stage(
        "behaviour runs",
        machines.len() as u64 * settings.behaviour_runs as u64,
    );
    let results = campaign.run(settings.jobs, Some(&dir), &|| progress.tick())?;
    Ok(machines
        .into_iter()
        .enumerate()
        .map(|(m, (line, machine))| {
            let runs: Vec<_> = results.iter().filter(|r| r.machine == m).collect();
            Candidate {
                machine,
                origin: format!("{} line {line}", path.display()),
                dumps: runs
                    .iter()
                    .filter_map(|r| r.file.as_ref().map(|f| dir.join(f)))
                    .collect(),
                scores: runs.iter().map(|r| r.score).collect(),
            }
        })
        .collect())
}

/// Candidates from design runs, as in the paper: every machine the designs evaluated at least
/// `min_runs` times, with (the first `max_runs` of) those evaluations' dumps as behaviour data.
/// Design run d writes its whole output folder to `OUT/design-d`.
pub fn from_design(
    settings: &Settings,
    progress: &dyn Progress,
) -> Result<Vec<Candidate>, ReproduceError> {
    use crate::design::output::{self, DesignInfo};
    use crate::design::{
        design, DesignSettings, Progress as DesignProgress, Simulator, Space, SpaceConfig,
    };

    let space = Space::new(SpaceConfig::CHOCOLATE_6S).map_err(ReproduceError::Space)?;
    let config = settings.run_config();
    let mut candidates = Vec::new();
    for d in 0..settings.design_runs {
        let dir = settings.out.join(format!("design-{d}"));
        if dir.exists() {
            std::fs::remove_dir_all(&dir).map_err(|source| ReproduceError::ClearDir {
                path: dir.clone(),
                source,
            })?;
        }
        output::prepare(&dir)?;
        let simulator = Simulator::with_dumps(config.clone(), &dir)?;
        let mut design_settings = DesignSettings::new(
            settings.design_budget,
            settings.seeds().design.wrapping_add(d as u64),
        );
        design_settings.jobs = match settings.jobs {
            0 => std::thread::available_parallelism().map_or(1, usize::from),
            n => n,
        };
        progress.stage(
            &format!("design {}/{}", d + 1, settings.design_runs),
            settings.design_budget,
        );
        let mut done = 0u64;
        let result = design(&space, &simulator, &design_settings, |p| {
            if let DesignProgress::Evaluated {
                evaluations_used, ..
            } = p
            {
                for _ in done..evaluations_used {
                    progress.tick();
                }
                done = evaluations_used;
            }
        })
        .map_err(|error| ReproduceError::Design {
            design: d,
            error: Box::new(error),
        })?;
        let info = DesignInfo {
            mission: settings.mission.name(),
            space: "chocolate-6s",
            config: &config,
            settings: &design_settings,
            dumps: true,
        };
        output::write(&dir, &result, &info)?;
        if let Some(best) = result.elites.first() {
            progress.note(&format!(
                "design {d}: {} evaluations, best mean score {:.2}: {}",
                result.evaluations_used, best.mean_score, best.machine
            ));
        }
        for (c, candidate) in result.candidates.iter().enumerate() {
            let runs: Vec<_> = result.runs_of(c).take(settings.max_runs).collect();
            if runs.len() < settings.min_runs {
                continue;
            }
            candidates.push(Candidate {
                machine: candidate.machine.clone(),
                origin: format!("design {d}, candidate {c}"),
                dumps: runs
                    .iter()
                    .map(|r| dir.join(output::dump_path(c, r.evaluation)))
                    .collect(),
                scores: runs.iter().map(|r| r.score).collect(),
            });
        }
    }
    Ok(candidates)
}
