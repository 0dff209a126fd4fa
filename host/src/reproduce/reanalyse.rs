//! `pfsm reproduce --reanalyse DIR`: the estimators of today on the runs of an earlier
//! reproduction.
//!
//! The expensive part of a reproduction is simulation: designs, screening and truth runs. The
//! estimates are cheap. A reanalysis reads the earlier `results.json`, loads each studied
//! machine's behaviour dumps again, regenerates the same modified machines (same seed, same
//! rules), estimates them with the current estimators and keeps the earlier screening and truth,
//! so a change to an estimator is measured on exactly the same cases in minutes.

use std::path::{Path, PathBuf};

use serde::Deserialize;

use super::experiment::Screening;
use super::modifications::Kind;
use super::results::{self, Report};
use super::subjects::Subject;
use super::{Progress, ReproduceError, Settings};
use crate::campaign::Summary;
use crate::estimate::ModelResampling;

/// What a reanalysis needs from an earlier `results.json`.
#[derive(Debug, Deserialize)]
struct Earlier {
    seed: u64,
    quick: bool,
    source: String,
    robots: usize,
    steps: u32,
    truth_runs: u32,
    screening_runs: u32,
    alpha: f64,
    /// Absent before missions were recorded: foraging.
    #[serde(default)]
    mission: pfsm_shared::trace::MissionKind,
    subjects: Vec<EarlierSubject>,
    subject_truths: Vec<Summary>,
    cases: Vec<EarlierCase>,
}

#[derive(Debug, Deserialize)]
struct EarlierSubject {
    index: usize,
    machine: String,
    origin: String,
    dumps: Vec<PathBuf>,
    scores: Vec<f64>,
    time_share: Vec<f64>,
    active_states: usize,
}

#[derive(Debug, Deserialize)]
struct EarlierCase {
    subject: usize,
    label: String,
    machine: String,
    screening: Option<Screening>,
    truth: Option<Summary>,
}

/// Re-estimates every case of the reproduction in `earlier` and writes the outputs into `out`
/// (which may be `earlier` itself; the designs and dumps are not copied).
pub fn reanalyse(
    earlier: &Path,
    out: &Path,
    model: ModelResampling,
    world: crate::estimate::world::WorldSource,
    structural_error: Option<(crate::estimate::StructuralError, String)>,
    progress: &dyn Progress,
) -> Result<Report, ReproduceError> {
    let start = std::time::Instant::now();
    let path = earlier.join("results.json");
    let text = std::fs::read_to_string(&path).map_err(|source| ReproduceError::Read {
        path: path.clone(),
        source,
    })?;
    let old: Earlier =
        serde_json::from_str(&text).map_err(|source| ReproduceError::NotResults {
            path: path.clone(),
            source,
        })?;
    let fail = |what: String| ReproduceError::Reanalyse {
        path: path.clone(),
        what,
    };
    if old.subject_truths.len() != old.subjects.len() {
        return Err(fail(format!(
            "{} studied machines but {} fresh-run truths",
            old.subjects.len(),
            old.subject_truths.len()
        )));
    }
    let mut settings = if old.quick {
        Settings::quick(out.to_path_buf(), old.seed)
    } else {
        Settings::full(out.to_path_buf(), old.seed)
    };
    settings.mission = old.mission;
    settings.model_resampling = model;
    settings.world = world;
    settings.structural_error = structural_error;
    let resolution = settings.run_config().mission.score.resolution();
    let subjects: Vec<Subject> = old
        .subjects
        .into_iter()
        .enumerate()
        .map(|(i, s)| {
            if s.index != i {
                return Err(fail(format!("studied machine {i} has index {}", s.index)));
            }
            let machine = s
                .machine
                .parse()
                .map_err(|e| fail(format!("studied machine {i}: {e}")))?;
            Ok(Subject {
                index: s.index,
                machine,
                origin: s.origin,
                dumps: s.dumps,
                scores: s.scores,
                time_share: s.time_share,
                active_states: s.active_states,
            })
        })
        .collect::<Result<_, ReproduceError>>()?;

    let mut cases = super::estimate_cases(&subjects, &settings, "re-estimating", progress)?;
    if cases.len() != old.cases.len() {
        return Err(fail(format!(
            "{} cases, but the reproduction's rules generate {} from its machines",
            old.cases.len(),
            cases.len()
        )));
    }
    for (case, before) in cases.iter_mut().zip(old.cases) {
        let m = &case.modified;
        if before.subject != m.subject
            || before.label != m.label
            || before.machine != m.machine.to_string()
        {
            return Err(fail(format!(
                "case of machine {} `{}` does not match the regenerated `{}` of machine {}: \
                 the file comes from another version of the modification rules",
                before.subject, before.label, m.label, m.subject
            )));
        }
        case.screening = before.screening;
        if let Some(truth) = before.truth {
            case.set_truth_summary(truth, resolution);
        }
    }
    std::fs::create_dir_all(out).map_err(|source| ReproduceError::CreateDir {
        path: out.to_path_buf(),
        source,
    })?;
    let experiments = [Kind::Pruning, Kind::Variation]
        .into_iter()
        .map(|k| results::experiment(k, &cases, resolution))
        .collect();
    let source = format!(
        "{}; reanalysed from {}",
        old.source.split("; reanalysed from").next().unwrap_or(""),
        earlier.display()
    );
    let structural = settings.structural(&mut cases, &source);
    let report = Report {
        seed: old.seed,
        quick: old.quick,
        source,
        robots: old.robots,
        steps: old.steps,
        truth_runs: old.truth_runs,
        screening_runs: old.screening_runs,
        alpha: old.alpha,
        model_bootstrap: settings.model_resampling.name(),
        world: settings.world.name(),
        mission: old.mission,
        subjects,
        subject_truths: old.subject_truths,
        cases,
        experiments,
        structural,
        seconds: start.elapsed().as_secs_f64(),
    };
    report.write(out)?;
    Ok(report)
}
