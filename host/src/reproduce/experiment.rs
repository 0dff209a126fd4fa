//! Truth, estimates and errors of the modified machines.

use serde::Serialize;

use super::modifications::Modified;
use super::{Progress, Settings};
use crate::campaign::Campaign;
use crate::estimate::{evaluate, intervals, Evidence, IntervalSettings, Likelihood, Target};
pub use crate::estimator::Estimator;
use crate::stats::mann_whitney;

/// One estimator's estimate of one modified machine's swarm score.
#[derive(Clone, Debug, Serialize)]
pub struct Estimated {
    pub estimator: Estimator,
    /// The estimate, or why there is none.
    pub score: Result<f64, String>,
    /// Kish effective sample size of the weakest weights behind it.
    pub effective_sample_size: Option<f64>,
    /// Percentile bootstrap interval over the behaviour runs, where there is one.
    pub interval: Option<(f64, f64)>,
}

/// Every estimator on one modified machine, with bootstrap intervals over the behaviour runs
/// when `interval` is given.
pub fn estimates(
    evidence: &Evidence,
    history: &crate::analyzer::History,
    modified: &Modified,
    interval: Option<IntervalSettings>,
) -> Vec<Estimated> {
    let target = match Target::new(&evidence.behaviour, &modified.modification) {
        Ok(t) => t,
        Err(e) => {
            let why = format!("no target: {e}");
            return Estimator::COMPARED
                .iter()
                .map(|&estimator| Estimated {
                    estimator,
                    score: Err(why.clone()),
                    effective_sample_size: None,
                    interval: None,
                })
                .collect();
        }
    };
    let exact = evaluate(evidence, &target, Likelihood::Exact);
    let analyzer = crate::analyzer::estimate_history(
        history,
        &evidence.behaviour,
        &target.machine,
        target.removed,
    );
    let bounds = interval.and_then(|settings| intervals(evidence, &target, &exact, &settings).ok());
    Estimator::COMPARED
        .iter()
        .map(|&estimator| {
            let (method, likelihood) = estimator.evaluated();
            if likelihood == Some(Likelihood::Analyzer) {
                let score = match &analyzer {
                    Ok((_, e)) if method == Estimator::Wis => Ok(e.wis),
                    Ok((_, e)) => Ok(e.pwis),
                    Err(why) => Err(why.to_string()),
                };
                return Estimated {
                    estimator,
                    score: score.and_then(|v| {
                        v.is_finite()
                            .then_some(v)
                            .ok_or_else(|| format!("the analyzer gives {v}"))
                    }),
                    effective_sample_size: None,
                    interval: None,
                };
            }
            let e = exact.get(method);
            let interval = bounds
                .as_ref()
                .and_then(|b| b.iter().find(|i| i.method == method))
                .and_then(|i| i.interval.as_ref().ok())
                .map(|b| (b.percentile.lower, b.percentile.upper));
            Estimated {
                estimator,
                score: e.score.map_err(|why| why.to_string()),
                effective_sample_size: e.diagnostics.map(|d| d.effective_sample_size),
                interval,
            }
        })
        .collect()
}

/// Scores of `runs` runs of each machine, seeded from `seed` (common random numbers: run i of
/// every machine meets the same arena).
pub fn simulate(
    machines: Vec<pfsm_shared::Machine>,
    runs: u32,
    seed: u64,
    settings: &Settings,
    stage: &str,
    progress: &dyn Progress,
) -> Result<Vec<Vec<f64>>, crate::campaign::CampaignError> {
    if machines.is_empty() {
        return Ok(Vec::new());
    }
    let count = machines.len();
    let campaign = Campaign {
        machines,
        runs,
        seed,
        config: settings.run_config(),
    };
    progress.stage(stage, count as u64 * runs as u64);
    let results = campaign.run(settings.jobs, None, &|| progress.tick())?;
    let mut scores = vec![Vec::with_capacity(runs as usize); count];
    for r in results {
        scores[r.machine].push(r.score);
    }
    Ok(scores)
}

/// Whether a variation's score changed: its screening runs against the behaviour runs.
#[derive(Clone, Debug, Serialize, serde::Deserialize)]
pub struct Screening {
    pub scores: Vec<f64>,
    /// Two-sided Mann–Whitney U p-value (`None`: every score equal, no test possible).
    pub p_value: Option<f64>,
    pub kept: bool,
}

pub fn screen(behaviour: &[f64], scores: Vec<f64>, alpha: f64) -> Screening {
    let p_value = mann_whitney(&scores, behaviour).ok().map(|t| t.p_value);
    Screening {
        kept: p_value.is_some_and(|p| p < alpha),
        p_value,
        scores,
    }
}

/// The paper's eq. 7, (π − P)² / π, with π replaced by |π| floored at the score's resolution
/// (one object in foraging, one robot-step in aggregation, 0.01 in grid exploration): a
/// modification that stops foraging has π = 0, where the ratio is undefined, and grid
/// exploration's scores are negative.
pub fn normalized_squared_error(truth: f64, estimate: f64, resolution: f64) -> f64 {
    (truth - estimate).powi(2) / truth.abs().max(resolution)
}
