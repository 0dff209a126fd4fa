//! `pfsm reproduce`: the paper's two experiments (Pagnozzi & Birattari 2021, §3) end to end.
//!
//! 1. [`subjects`]: machines and their behaviour data — from design runs (as in the paper, the
//!    traces of the design's own evaluations) or from given machines run a few times;
//! 2. [`modifications`]: every single-state removal (experiment 1) and parameter variations of
//!    the two most-fired transitions kept when their score changed significantly (experiment 2);
//! 3. [`experiment`]: the measured truth of every modified machine and every estimator's estimate,
//!    compared by normalized squared error;
//! 4. [`results`]: tables, Friedman tests, the box-plot figure, CSV/JSON and a plain summary.
//!
//! [`reanalyse`] re-estimates an earlier reproduction's cases without simulating anything.
//!
//! Every random choice derives from one seed, so a run is reproducible byte for byte.

pub mod experiment;
pub mod modifications;
pub mod reanalyse;
pub mod results;
pub mod subjects;

use std::path::PathBuf;

use pfsm_shared::trace::MissionKind;
use sim_hal::{Mission, RunConfig};

use crate::estimate::world::WorldSource;
use crate::estimate::{IntervalSettings, ModelResampling, StructuralError};

/// The coverage the model's structural error is calibrated for: the intervals' own level.
pub const STRUCTURAL_LEVEL: f64 = 0.95;

/// What to reproduce, and at which size.
#[derive(Clone, Debug)]
pub struct Settings {
    pub out: PathBuf,
    pub seed: u64,
    /// The mission every stage simulates (designs, behaviour runs, truths).
    pub mission: MissionKind,
    /// Given machines instead of design runs (one AutoMoDe string per line).
    pub fsms: Option<PathBuf>,
    /// Runs of each given machine that make its behaviour data.
    pub behaviour_runs: u32,
    /// Design runs and the budget (simulations) of each.
    pub design_runs: u32,
    pub design_budget: u64,
    /// Machines to study: the ones with the most active states.
    pub machines: usize,
    /// A machine qualifies with at least this many active states.
    pub min_active_states: usize,
    /// A state is active when robots spend at least this share of all robot-steps in it.
    pub active_share: f64,
    /// A designed candidate qualifies with at least this many runs (its behaviour data).
    pub min_runs: usize,
    /// At most this many of a candidate's runs are used (the paper had 7–10).
    pub max_runs: usize,
    /// Runs of a parameter variation before deciding whether its score changed.
    pub screening_runs: u32,
    /// Significance level of that decision (two-sided Mann–Whitney U test).
    pub alpha: f64,
    /// Runs of every modified machine that measure its true score.
    pub truth_runs: u32,
    /// Bootstrap resamples of the behaviour runs for each estimate's interval.
    pub interval_resamples: usize,
    /// How those resamples recompute the model estimate.
    pub model_resampling: ModelResampling,
    /// Whether the model also learns long visits from behaviours run alone.
    pub world: WorldSource,
    /// A structural-error calibration for the model's intervals, and the file it came from
    /// (`None`: fitted on this reproduction's other machines).
    pub structural_error: Option<(StructuralError, String)>,
    pub robots: usize,
    /// Control steps per run (10 per second).
    pub steps: u32,
    /// Worker threads (0 = one per core).
    pub jobs: usize,
}

impl Settings {
    /// The structural-error calibration of these cases and the coverage it gives
    /// (`results::structural`), named after this reproduction.
    pub(super) fn structural(
        &self,
        cases: &mut [results::Case],
        source: &str,
    ) -> results::StructuralReport {
        results::structural(
            cases,
            self.structural_error
                .as_ref()
                .map(|(e, from)| (e, from.as_str())),
            STRUCTURAL_LEVEL,
            self.run_config().mission.score.range(),
            format!(
                "pfsm reproduce --mission {} --seed {}: {source}",
                self.mission, self.seed
            ),
        )
    }

    /// The default reproduction: about ten minutes on two cores.
    pub fn full(out: PathBuf, seed: u64) -> Settings {
        Settings {
            out,
            seed,
            mission: MissionKind::Foraging,
            fsms: None,
            behaviour_runs: 10,
            design_runs: 10,
            design_budget: 3000,
            machines: 20,
            min_active_states: 3,
            active_share: 0.01,
            min_runs: 7,
            max_runs: 10,
            screening_runs: 5,
            alpha: 0.05,
            truth_runs: 100,
            interval_resamples: 200,
            model_resampling: ModelResampling::Linear,
            world: WorldSource::Simulated,
            structural_error: None,
            robots: 20,
            steps: 1200,
            jobs: 0,
        }
    }

    /// A small version that exercises every stage in seconds: shorter runs, one small design,
    /// few machines, few truth runs. Its numbers say nothing about the estimators.
    pub fn quick(out: PathBuf, seed: u64) -> Settings {
        Settings {
            design_runs: 1,
            design_budget: 1400,
            machines: 4,
            min_runs: 5,
            truth_runs: 10,
            interval_resamples: 50,
            robots: 10,
            steps: 300,
            ..Settings::full(out, seed)
        }
    }

    /// The simulation every stage runs: the mission, firmware in the loop.
    pub fn run_config(&self) -> RunConfig {
        let mut mission = Mission::of(self.mission);
        mission.robots = self.robots;
        mission.steps = self.steps;
        RunConfig::new(mission)
    }

    /// Seeds of the stages, far apart so no two stages share an arena.
    pub fn seeds(&self) -> Seeds {
        let base = self.seed.wrapping_mul(1_000_000_007);
        Seeds {
            design: base,
            behaviour: base.wrapping_add(1 << 40),
            screening: base.wrapping_add(2 << 40),
            truth: base.wrapping_add(3 << 40),
            variation: base.wrapping_add(4 << 40),
            interval: base.wrapping_add(5 << 40),
        }
    }
}

/// The seed of each stage.
#[derive(Clone, Copy, Debug)]
pub struct Seeds {
    /// Design run d uses `design + d`.
    pub design: u64,
    /// First seed of the behaviour runs of given machines.
    pub behaviour: u64,
    /// First seed of the screening runs of parameter variations.
    pub screening: u64,
    /// First seed of the truth runs.
    pub truth: u64,
    /// Seed of the generator choosing new parameter values.
    pub variation: u64,
    /// Seed of the bootstrap of case i: `interval + i`.
    pub interval: u64,
}

/// Progress of a long stage, for a progress bar.
pub trait Progress: Sync {
    /// A new stage of `total` units begins.
    fn stage(&self, name: &str, total: u64);
    /// One unit of the current stage is done.
    fn tick(&self);
    /// A line for the log (stage results).
    fn note(&self, line: &str);
}

/// Progress that goes nowhere.
pub struct Silent;

impl Progress for Silent {
    fn stage(&self, _: &str, _: u64) {}
    fn tick(&self) {}
    fn note(&self, _: &str) {}
}

/// The modified machines of the cases at `indices`, in that order.
fn modified_machines(cases: &[results::Case], indices: &[usize]) -> Vec<pfsm_shared::Machine> {
    indices
        .iter()
        .map(|&i| cases[i].modified.machine.clone())
        .collect()
}

/// Why the reproduction stopped: what failed, and on which file, design or stage.
#[derive(Debug, thiserror::Error)]
pub enum ReproduceError {
    #[error("studied machine {subject}: {source}")]
    World {
        subject: usize,
        #[source]
        source: crate::estimate::world::WorldError,
    },
    #[error("cannot create {}", path.display())]
    CreateDir {
        path: PathBuf,
        #[source]
        source: std::io::Error,
    },
    #[error("cannot clear {}", path.display())]
    ClearDir {
        path: PathBuf,
        #[source]
        source: std::io::Error,
    },
    #[error("cannot read {}", path.display())]
    Read {
        path: PathBuf,
        #[source]
        source: std::io::Error,
    },
    #[error("cannot write {}", path.display())]
    Write {
        path: PathBuf,
        #[source]
        source: std::io::Error,
    },
    /// Line `line` of the `--fsms` file is not a machine.
    #[error("{}:{line}: {error}", path.display())]
    Machine {
        path: PathBuf,
        line: usize,
        error: Box<pfsm_shared::ConfigError>,
    },
    #[error("{} holds no machine", path.display())]
    NoMachine { path: PathBuf },
    /// No candidate has enough active states to be studied.
    #[error(
        "no machine has {states} active states (a state is active with ≥ {}% of the robot-steps)",
        share * 100.0
    )]
    NoSubject { states: usize, share: f64 },
    #[error("cannot read the behaviour data")]
    Behaviour(#[source] crate::episode::LoadError),
    #[error("search space")]
    Space(#[source] crate::design::SpaceError),
    /// Design run `design` failed (its message says why).
    #[error("design {design}: {error}")]
    Design {
        design: u32,
        error: Box<crate::design::DesignError<crate::design::SimulatorError>>,
    },
    #[error(transparent)]
    DesignOutput(#[from] crate::design::output::OutputError),
    #[error(transparent)]
    Simulator(#[from] crate::design::SimulatorError),
    #[error(transparent)]
    Campaign(#[from] crate::campaign::CampaignError),
    #[error(transparent)]
    Encode(#[from] serde_json::Error),
    #[error(transparent)]
    Figure(#[from] crate::report::FigureError),
    /// The folder given to reanalyse does not hold a reproduction's `results.json`.
    #[error("{} is not a reproduction's results.json", path.display())]
    NotResults {
        path: PathBuf,
        #[source]
        source: serde_json::Error,
    },
    /// The earlier reproduction does not match what today's rules regenerate from it.
    #[error("{}: {what}", path.display())]
    Reanalyse { path: PathBuf, what: String },
}

/// Every modified machine of every subject (removals, then variations) with every estimator's
/// estimate, one subject's evidence at a time; a reanalysis regenerates the same cases.
pub fn estimate_cases(
    subjects: &[subjects::Subject],
    settings: &Settings,
    stage: &str,
    progress: &dyn Progress,
) -> Result<Vec<results::Case>, ReproduceError> {
    use crate::estimate::Evidence;

    let seeds = settings.seeds();
    progress.stage(stage, subjects.len() as u64);
    let mut cases = Vec::new();
    for s in subjects {
        let data = s.load()?;
        let mut evidence = Evidence::new(&data);
        evidence.world =
            crate::estimate::world::World::of(&data, settings.world).map_err(|source| {
                ReproduceError::World {
                    subject: s.index,
                    source,
                }
            })?;
        let history = crate::analyzer::History::from_dataset(&data);
        let modified = modifications::prunings(s.index, &s.machine)
            .into_iter()
            .chain(modifications::variations(
                s.index,
                &evidence,
                seeds.variation,
            ));
        for m in modified {
            let estimates = experiment::estimates(
                &evidence,
                &history,
                &m,
                (settings.interval_resamples > 0).then(|| IntervalSettings {
                    resamples: settings.interval_resamples,
                    level: 0.95,
                    seed: seeds.interval.wrapping_add(cases.len() as u64),
                    model: settings.model_resampling,
                }),
            );
            let stretch = crate::estimate::Target::new(&evidence.behaviour, &m.modification)
                .ok()
                .and_then(|t| {
                    crate::estimate::stretch::longest(&crate::estimate::visit_stretch(
                        &evidence, &t,
                    ))
                });
            let mut case = results::Case::new(m, estimates);
            case.stretch = stretch;
            cases.push(case);
        }
        progress.tick();
    }
    Ok(cases)
}

/// Runs the whole reproduction and writes its outputs into `settings.out`.
pub fn run(
    settings: &Settings,
    quick: bool,
    progress: &dyn Progress,
) -> Result<results::Report, ReproduceError> {
    use modifications::Kind;

    let start = std::time::Instant::now();
    std::fs::create_dir_all(&settings.out).map_err(|source| ReproduceError::CreateDir {
        path: settings.out.clone(),
        source,
    })?;
    let seeds = settings.seeds();
    let resolution = settings.run_config().mission.score.resolution();

    // 1. Machines and behaviour data.
    let (candidates, source) = match &settings.fsms {
        Some(path) => (
            subjects::from_machines(path, settings, progress)?,
            format!(
                "given in {}, {} behaviour runs each",
                path.display(),
                settings.behaviour_runs
            ),
        ),
        None => (
            subjects::from_design(settings, progress)?,
            format!(
                "from {} design runs of {} simulations, their own evaluations as behaviour data",
                settings.design_runs, settings.design_budget
            ),
        ),
    };
    let subjects = subjects::select(candidates, settings, progress)?;
    if subjects.is_empty() {
        return Err(ReproduceError::NoSubject {
            states: settings.min_active_states,
            share: settings.active_share,
        });
    }
    progress.note(&format!("{} machines selected", subjects.len()));

    // 2–3. Modified machines and their estimates.
    let mut cases = estimate_cases(&subjects, settings, "estimating", progress)?;

    // Screening of the parameter variations.
    let variations: Vec<usize> = (0..cases.len())
        .filter(|&i| cases[i].modified.kind == Kind::Variation)
        .collect();
    let scores = experiment::simulate(
        modified_machines(&cases, &variations),
        settings.screening_runs,
        seeds.screening,
        settings,
        "screening variations",
        progress,
    )?;
    for (&i, scores) in variations.iter().zip(scores) {
        let behaviour = &subjects[cases[i].modified.subject].scores;
        cases[i].screening = Some(experiment::screen(behaviour, scores, settings.alpha));
    }

    // 4. Truth of every compared modification.
    let compared: Vec<usize> = (0..cases.len())
        .filter(|&i| cases[i].screening.as_ref().is_none_or(|s| s.kept))
        .collect();
    let truths = experiment::simulate(
        modified_machines(&cases, &compared),
        settings.truth_runs,
        seeds.truth,
        settings,
        "truth runs",
        progress,
    )?;
    for (&i, scores) in compared.iter().zip(&truths) {
        cases[i].set_truth(scores, resolution);
    }
    // The unmodified machines on fresh runs, with the truth runs' seeds.
    let subject_truths = experiment::simulate(
        subjects.iter().map(|s| s.machine.clone()).collect(),
        settings.truth_runs,
        seeds.truth,
        settings,
        "fresh runs of the studied machines",
        progress,
    )?
    .iter()
    .map(|scores| crate::campaign::summarise(scores))
    .collect();

    // 5–6. Comparison and outputs.
    let experiments = [Kind::Pruning, Kind::Variation]
        .into_iter()
        .map(|k| results::experiment(k, &cases, resolution))
        .collect();
    let structural = settings.structural(&mut cases, &source);
    let report = results::Report {
        seed: settings.seed,
        quick,
        mission: settings.mission,
        source,
        robots: settings.robots,
        steps: settings.steps,
        truth_runs: settings.truth_runs,
        screening_runs: settings.screening_runs,
        alpha: settings.alpha,
        model_bootstrap: settings.model_resampling.name(),
        world: settings.world.name(),
        subjects,
        subject_truths,
        cases,
        experiments,
        structural,
        seconds: start.elapsed().as_secs_f64(),
    };
    report.write(&settings.out)?;
    Ok(report)
}
