//! The `--json` documents of `pfsm estimate`, `pfsm prune` and `pfsm values`, as typed structs:
//! each field is one key of the document (docs/estimators.md lists them). Absent keys are
//! `Option`s skipped when `None`; a `null` is an `Option` that is serialised.

use serde::Serialize;

use crate::analyzer::{AnalyzerError, AnalyzerEstimate, Mode};
use crate::episode::Dataset;
use crate::estimate::{
    Calibration, EstimateInterval, Estimation, NoEstimate, Rewards, ScoreEstimate, Unsupported,
};
use crate::ope::{Diagnostics, Estimate};

/// The behaviour data read: the keys every document starts with.
#[derive(Debug, Serialize)]
pub struct DataReport {
    /// The behaviour machine (AutoMoDe string).
    pub behaviour: String,
    /// Runs read.
    pub runs: usize,
    /// Episodes (robot runs) used.
    pub episodes: usize,
    /// Mean score of the runs (the naive estimate); `null` without runs.
    pub mean_score: f64,
    /// Episodes left out, and why.
    pub excluded: Vec<ExcludedReport>,
    /// Per dump, what was read and the damage found.
    pub dumps: Vec<DumpReport>,
}

/// An episode left out of the data.
#[derive(Debug, Serialize)]
pub struct ExcludedReport {
    pub path: String,
    /// `null` when the dump's run is unknown.
    pub run: Option<u32>,
    pub robot: u16,
    pub why: String,
}

/// One dump read.
#[derive(Debug, Serialize)]
pub struct DumpReport {
    pub path: String,
    pub run: Option<u32>,
    pub episodes: usize,
    pub excluded: usize,
    pub damaged_frames: u64,
    pub unknown_frames: u64,
    pub truncated_bytes: u64,
    pub sequence_gaps: u64,
    pub faults: usize,
    pub overflows: usize,
}

impl DataReport {
    pub fn new(data: &Dataset) -> DataReport {
        DataReport {
            behaviour: data.machine.to_string(),
            runs: data.runs.len(),
            episodes: data.episodes.len(),
            mean_score: data.mean_score(),
            excluded: data
                .excluded
                .iter()
                .map(|x| ExcludedReport {
                    path: x.path.display().to_string(),
                    run: x.run,
                    robot: x.robot,
                    why: x.why.to_string(),
                })
                .collect(),
            dumps: data
                .dumps
                .iter()
                .map(|d| DumpReport {
                    path: d.path.display().to_string(),
                    run: d.run,
                    episodes: d.episodes,
                    excluded: d.excluded,
                    damaged_frames: d.damaged_frames,
                    unknown_frames: d.unknown_frames,
                    truncated_bytes: d.truncated_bytes,
                    sequence_gaps: d.gaps,
                    faults: d.faults,
                    overflows: d.overflows,
                })
                .collect(),
        }
    }
}

/// What reward detection found in the traces.
#[derive(Debug, Serialize)]
pub struct RewardsReport {
    /// How rewards were detected (`deliveries`, ...).
    pub detector: String,
    /// Detected events per unit of score over all runs; `null` when no run scored.
    pub detection_rate: Option<f64>,
    /// Runs without events, whose score is spread as a terminal reward.
    pub terminal_fallback_runs: usize,
    /// Runs that scored 0.
    pub zero_score_runs: usize,
    pub runs: Vec<RunRewardsReport>,
}

/// Reward detection in one run.
#[derive(Debug, Serialize)]
pub struct RunRewardsReport {
    pub run: u32,
    pub score: f64,
    pub episodes: usize,
    /// Reward events detected.
    pub events: f64,
    pub detection_rate: Option<f64>,
    pub calibration: Calibration,
}

impl RewardsReport {
    pub fn new(r: &Rewards) -> RewardsReport {
        let (terminal, zero) = r.fallbacks();
        RewardsReport {
            detector: format!("{:?}", r.detector).to_lowercase(),
            detection_rate: r.detection_rate(),
            terminal_fallback_runs: terminal,
            zero_score_runs: zero,
            runs: r
                .runs
                .iter()
                .map(|run| RunRewardsReport {
                    run: run.run,
                    score: run.score,
                    episodes: run.episodes,
                    events: run.events,
                    detection_rate: run.detection_rate(),
                    calibration: run.calibration,
                })
                .collect(),
        }
    }
}

/// One estimator's result.
#[derive(Debug, Serialize)]
pub struct ScoreReport {
    /// The estimator's name (`crate::estimator::Estimator::name`, or `analyzer-*` for the
    /// analyzer port's rows).
    pub estimator: String,
    pub score: ScoreValue,
    /// The weights behind it; `null` for naive, the model and the analyzer's rows.
    pub diagnostics: Option<DiagnosticsReport>,
    /// The target state with the smallest effective sample size (per-state estimators).
    pub weakest_state: Option<u8>,
    /// `[lower, upper]` of the percentile bootstrap interval, `null` when undefined; absent
    /// when no interval was computed.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub interval: Option<Option<[f64; 2]>>,
    /// `[lower, upper]` of the BCa interval, `null` when undefined.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub bca: Option<Option<[f64; 2]>>,
    /// Bootstrap resamples on which the estimator was defined.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub resamples_defined: Option<usize>,
    /// Why the interval is undefined.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub interval_undefined: Option<String>,
}

/// A score: a number, or why there is none.
#[derive(Debug, Serialize)]
#[serde(untagged)]
pub enum ScoreValue {
    Value(f64),
    Undefined {
        undefined: String,
        /// Whether the target takes an action the behaviour never takes.
        unsupported: bool,
    },
}

/// How much the weights behind an estimate concentrate.
#[derive(Debug, Serialize)]
pub struct DiagnosticsReport {
    pub episodes: usize,
    pub nonzero: usize,
    /// Kish effective sample size.
    pub effective_sample_size: f64,
    /// Largest weight share; `null` when every weight is 0.
    pub max_weight_share: Option<f64>,
}

impl DiagnosticsReport {
    pub fn new(d: &Diagnostics) -> DiagnosticsReport {
        DiagnosticsReport {
            episodes: d.episodes,
            nonzero: d.nonzero,
            effective_sample_size: d.effective_sample_size,
            max_weight_share: d.max_weight_share,
        }
    }
}

impl ScoreReport {
    /// `s` without an interval.
    pub fn new(s: &ScoreEstimate) -> ScoreReport {
        ScoreReport {
            estimator: s.method.name().to_owned(),
            score: match &s.score {
                Ok(v) => ScoreValue::Value(*v),
                Err(why) => ScoreValue::Undefined {
                    undefined: why.to_string(),
                    unsupported: matches!(why, NoEstimate::Unsupported(_)),
                },
            },
            diagnostics: s.diagnostics.as_ref().map(DiagnosticsReport::new),
            weakest_state: s.weakest_state,
            interval: None,
            bca: None,
            resamples_defined: None,
            interval_undefined: None,
        }
    }

    /// `s` with its interval, if one was computed.
    pub fn with_interval(s: &ScoreEstimate, interval: Option<&EstimateInterval>) -> ScoreReport {
        let mut report = ScoreReport::new(s);
        match interval.map(|i| &i.interval) {
            None => {}
            Some(Ok(b)) => {
                report.interval = Some(Some([b.percentile.lower, b.percentile.upper]));
                report.bca = Some(b.bca.map(|c| [c.lower, c.upper]));
                report.resamples_defined = Some(b.defined);
            }
            Some(Err(why)) => {
                report.interval = Some(None);
                report.interval_undefined = Some(why.to_string());
            }
        }
        report
    }

    /// A row of the analyzer port: `name` with `score`, or undefined for `why`.
    fn analyzer(name: &str, score: Result<f64, &AnalyzerError>) -> ScoreReport {
        ScoreReport {
            estimator: name.to_owned(),
            score: match score {
                Ok(v) => ScoreValue::Value(v),
                Err(why) => ScoreValue::Undefined {
                    undefined: why.to_string(),
                    unsupported: false,
                },
            },
            diagnostics: None,
            weakest_state: None,
            interval: None,
            bca: None,
            resamples_defined: None,
            interval_undefined: None,
        }
    }
}

/// An estimate of a state value: a number, or why there is none.
#[derive(Debug, Serialize)]
#[serde(untagged)]
pub enum ValueReport {
    Value(f64),
    Undefined { undefined: String },
}

impl ValueReport {
    fn new(e: &Estimate) -> ValueReport {
        match e {
            Estimate::Value(v) => ValueReport::Value(*v),
            Estimate::Undefined { reason } => ValueReport::Undefined {
                undefined: reason.to_string(),
            },
        }
    }
}

/// The per-state values behind eqs. 5 and 6, for one target state.
#[derive(Debug, Serialize)]
pub struct StateReport {
    /// The state in the target's numbering.
    pub state: u8,
    /// The behaviour state it stands for.
    pub behaviour_state: u8,
    /// Behaviour episodes visiting it.
    pub episodes: usize,
    /// V_b and V_bp of the behaviour state.
    pub behaviour_value: Option<f64>,
    pub behaviour_proportional: Option<f64>,
    /// First-visit OIS, WIS and proportional WIS values.
    pub ois: ValueReport,
    pub wis: ValueReport,
    pub pwis: ValueReport,
    pub wis_diagnostics: DiagnosticsReport,
    pub pwis_diagnostics: DiagnosticsReport,
}

impl StateReport {
    pub fn all(e: &Estimation) -> Vec<StateReport> {
        e.states
            .iter()
            .map(|s| StateReport {
                state: s.state,
                behaviour_state: s.behaviour_state,
                episodes: s.episodes,
                behaviour_value: s.behaviour_value,
                behaviour_proportional: s.behaviour_proportional,
                ois: ValueReport::new(&s.ois.estimate),
                wis: ValueReport::new(&s.wis.estimate),
                pwis: ValueReport::new(&s.pwis.estimate),
                wis_diagnostics: DiagnosticsReport::new(&s.wis.diagnostics),
                pwis_diagnostics: DiagnosticsReport::new(&s.pwis.diagnostics),
            })
            .collect()
    }
}

/// A target action the behaviour never takes.
#[derive(Debug, Serialize)]
pub struct UnsupportedReport {
    /// The whole explanation, as the text output prints it.
    pub message: String,
    pub episode: usize,
    pub run: u32,
    pub robot: u16,
    pub step: usize,
    pub state: u8,
    /// `stay` or the transition taken.
    pub action: String,
    /// The target's probability of the action.
    pub probability: f64,
}

impl UnsupportedReport {
    pub fn new(u: &Unsupported) -> UnsupportedReport {
        UnsupportedReport {
            message: u.to_string(),
            episode: u.episode,
            run: u.run,
            robot: u.robot,
            step: u.step,
            state: u.state,
            action: crate::episode::action_name(u.action),
            probability: u.probability,
        }
    }
}

/// The analyzer port's details (`analyzer` key of `pfsm estimate --json`).
#[derive(Debug, Serialize)]
#[serde(untagged)]
pub enum AnalyzerReport {
    Estimate {
        /// How the analyzer reads the target (`pruned`, ...).
        mode: String,
        /// The analyzer's score of the behaviour.
        original: f64,
        /// Episodes that contribute.
        useful_episodes: usize,
        episodes: usize,
        state_values: Vec<f64>,
        proportional_state_values: Vec<f64>,
        wis_states: Vec<f64>,
        ois_states: Vec<f64>,
        pwis_states: Vec<f64>,
        pois_states: Vec<f64>,
    },
    Undefined {
        undefined: String,
    },
}

/// The analyzer's rows for `estimates` (same shape as the others) and its details.
pub fn analyzer_reports(
    result: &Result<(Mode, AnalyzerEstimate), AnalyzerError>,
) -> (Vec<ScoreReport>, AnalyzerReport) {
    match result {
        Ok((mode, e)) => (
            e.named()
                .iter()
                .map(|(name, v)| ScoreReport::analyzer(name, Ok(*v)))
                .collect(),
            AnalyzerReport::Estimate {
                mode: mode.to_string(),
                original: e.original,
                useful_episodes: e.useful,
                episodes: e.episodes,
                state_values: e.values.clone(),
                proportional_state_values: e.proportional_values.clone(),
                wis_states: e.wis_states.clone(),
                ois_states: e.ois_states.clone(),
                pwis_states: e.pwis_states.clone(),
                pois_states: e.pois_states.clone(),
            },
        ),
        Err(why) => (
            [
                "analyzer-wis",
                "analyzer-ois",
                "analyzer-pwis",
                "analyzer-pois",
            ]
            .iter()
            .map(|name| ScoreReport::analyzer(name, Err(why)))
            .collect(),
            AnalyzerReport::Undefined {
                undefined: why.to_string(),
            },
        ),
    }
}
