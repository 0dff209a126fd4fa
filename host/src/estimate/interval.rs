//! Bootstrap intervals for every estimator, over runs.
//!
//! The robots of one run share an arena and each other, so they are not independent samples:
//! whole runs are resampled with replacement and every estimator is recomputed on each
//! resample — the naive score, the paper's per-state values, the whole-episode and per-step
//! estimators from per-run sums of their weighted terms, the model estimate from its expansion
//! in the runs' weights or refitted on the resample's runs ([`ModelResampling`]). The doubly
//! robust estimators keep the model's values fitted on all runs as their control variates:
//! their interval reflects the resampling of the weighted terms, not of Q̂.
//! Percentile and BCa intervals (Efron 1987), 95% by default, seeded.

use super::beyond::resampled;
use super::evidence::Evidence;
use super::paper::Estimation;
use super::target::Target;
use super::values::proportional_return;
use super::Likelihood;
use crate::estimator::Estimator;
use crate::stats::{bootstrap_many, Bootstrap, BootstrapError, BootstrapIntervals};

/// How the intervals are computed.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct IntervalSettings {
    pub resamples: usize,
    pub level: f64,
    pub seed: u64,
    /// How the model estimate is recomputed on a resample.
    pub model: ModelResampling,
}

impl Default for IntervalSettings {
    fn default() -> Self {
        IntervalSettings {
            resamples: 1000,
            level: 0.95,
            seed: 1,
            model: ModelResampling::Linear,
        }
    }
}

/// How a resample's model estimate is obtained.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum ModelResampling {
    /// Refit the observation model on the resample's runs and redo both inductions: exact,
    /// one fit per resample (about a second for 1,000 resamples of ten runs).
    Refit,
    /// The estimate's expansion in the runs' weights, from one refit per run (the
    /// infinitesimal jackknife): resamples cost a sum, the fit's curvature is dropped. On the
    /// 107 removals and 19 variations of the seed-1 reproduction the model's intervals held
    /// the truth in 51 and 7 cases (refitting: 54 and 7) with median widths 1.5% narrower; on
    /// the canonical machine's removal of phototaxis (ten runs), a skewed case, the interval
    /// is 18% narrower than the refitted one.
    Linear,
}

impl ModelResampling {
    pub fn name(self) -> &'static str {
        match self {
            ModelResampling::Refit => "refit",
            ModelResampling::Linear => "linear",
        }
    }
}

/// One estimator's interval, or why it has none.
#[derive(Clone, Debug, PartialEq)]
pub struct EstimateInterval {
    pub method: Estimator,
    pub interval: Result<BootstrapIntervals, String>,
}

/// Per run, the sums of one target state's terms (weights relative to the state's largest).
#[derive(Clone, Debug)]
struct StateSums {
    /// Episodes visiting, Σ G over them, Σ w G, Σ w, Σ w GP, Σ W of non-visitors.
    per_run: Vec<[f64; 6]>,
    /// e^{max ln w}.
    scale: f64,
}

/// Intervals of every estimator of `estimation` (the estimates of `target`); fails with fewer
/// than two runs.
pub fn intervals(
    evidence: &Evidence,
    target: &Target,
    estimation: &Estimation,
    settings: &IntervalSettings,
) -> Result<Vec<EstimateInterval>, BootstrapError> {
    let runs = evidence.run_scores.len();
    let p = evidence.key_probabilities(target, estimation.likelihood);
    let weights = evidence.weights(&p);

    // Per-state sums, for the states the point estimate used.
    let mut states = Vec::new();
    for s in &estimation.states {
        let b = s.behaviour_state as usize;
        let mut max = f64::NEG_INFINITY;
        for w in &weights {
            let lw = w.from_visit[b]
                .or(w.from_visit[0])
                .unwrap_or(f64::NEG_INFINITY);
            max = max.max(lw);
        }
        let shift = if max.is_finite() { max } else { 0.0 };
        let mut per_run = vec![[0.0; 6]; runs];
        for ((e, w), &r) in evidence.episodes.iter().zip(&weights).zip(&evidence.run_of) {
            let sums = &mut per_run[r];
            match w.from_visit[b] {
                Some(lw) => {
                    let w = (lw - shift).exp();
                    let gp = proportional_return(e.reward, e.time_in[b], e.steps);
                    sums[0] += 1.0;
                    sums[1] += e.reward;
                    sums[2] += w * e.reward;
                    sums[3] += w;
                    sums[4] += w * gp;
                }
                None => {
                    let lw = w.from_visit[0].unwrap_or(f64::NEG_INFINITY);
                    sums[5] += (lw - shift).exp();
                }
            }
        }
        states.push(StateSums {
            per_run,
            scale: shift.exp(),
        });
    }
    // Whole-episode sums: Σ W G, Σ W, episodes.
    let mut max = f64::NEG_INFINITY;
    for w in &weights {
        max = max.max(w.from_visit[0].unwrap_or(f64::NEG_INFINITY));
    }
    let shift = if max.is_finite() { max } else { 0.0 };
    let mut episode_sums = vec![[0.0; 3]; runs];
    for ((e, w), &r) in evidence.episodes.iter().zip(&weights).zip(&evidence.run_of) {
        let lw = w.from_visit[0].unwrap_or(f64::NEG_INFINITY);
        let w = (lw - shift).exp();
        episode_sums[r][0] += w * e.reward;
        episode_sums[r][1] += w;
        episode_sums[r][2] += 1.0;
    }
    let episode_scale = shift.exp();
    let uniform = evidence
        .decisions
        .episodes
        .iter()
        .all(|e| e.len == evidence.decisions.horizon);
    let exact = if estimation.likelihood == Likelihood::Exact {
        p.clone()
    } else {
        evidence.key_probabilities(target, Likelihood::Exact)
    };
    let more = super::beyond::beyond(evidence, target, &exact);
    let supported = estimation.support.is_ok();
    let influence = match settings.model {
        ModelResampling::Linear => more
            .parts
            .as_ref()
            .and_then(|parts| super::beyond::model_influence(evidence, parts)),
        ModelResampling::Refit => None,
    };

    let statistic = |sample: &[usize], out: &mut [Option<f64>]| {
        let k = sample.len() as f64;
        let naive = sample
            .iter()
            .map(|&r| evidence.run_scores[r].0)
            .sum::<f64>()
            / k;
        let n_bar = sample
            .iter()
            .map(|&r| f64::from(evidence.run_scores[r].1))
            .sum::<f64>()
            / k;
        let g_bar = sample
            .iter()
            .map(|&r| {
                let (f, n) = evidence.run_scores[r];
                f / f64::from(n)
            })
            .sum::<f64>()
            / k;
        let mut per_state = [Some(0.0); 4]; // ois, wis, pwis, pwis-paper sums
        let mut used = 0usize;
        for st in &states {
            let mut t = [0.0; 6];
            for &r in sample {
                for (a, b) in t.iter_mut().zip(st.per_run[r]) {
                    *a += b;
                }
            }
            let [visitors, g, wg, w, wgp, w_non] = t;
            if visitors == 0.0 {
                continue;
            }
            used += 1;
            let vb = g / visitors;
            let ratio = |v: f64| (vb != 0.0).then_some(v / vb);
            let ois = ratio(st.scale * wg / visitors);
            let wis = (w > 0.0).then(|| wg / w).and_then(ratio);
            let pwis = (w + w_non > 0.0).then(|| wgp / (w + w_non));
            let paper = (w > 0.0).then(|| wgp / w);
            for (acc, v) in per_state.iter_mut().zip([ois, wis, pwis, paper]) {
                *acc = match (*acc, v) {
                    (Some(a), Some(v)) => Some(a + v),
                    _ => None,
                };
            }
        }
        let mean_over_states = |v: Option<f64>| {
            v.filter(|_| used > 0)
                .map(|v| v / used as f64 * g_bar * n_bar)
        };
        let sum_over_states = |v: Option<f64>| v.filter(|_| used > 0).map(|v| v * n_bar);
        let mut e = [0.0; 3];
        for &r in sample {
            for (a, b) in e.iter_mut().zip(episode_sums[r]) {
                *a += b;
            }
        }
        let episode_ois = (e[2] > 0.0).then(|| episode_scale * e[0] / e[2] * n_bar);
        let episode_wis = (e[1] > 0.0).then(|| e[0] / e[1] * n_bar);
        let beyond = more
            .parts
            .as_ref()
            .map(|parts| resampled(evidence, parts, sample, influence.as_ref()))
            .unwrap_or_default();
        for (slot, method) in out.iter_mut().zip(Estimator::EVALUATED) {
            *slot = match method {
                Estimator::Naive => Some(naive),
                Estimator::Ois => mean_over_states(per_state[0]),
                Estimator::Wis => mean_over_states(per_state[1]),
                Estimator::Pwis => sum_over_states(per_state[2]),
                Estimator::PwisPaper => sum_over_states(per_state[3]),
                Estimator::EpisodeOis | Estimator::EpisodePdis => episode_ois,
                Estimator::EpisodeWis => episode_wis,
                Estimator::EpisodeCwpdis => episode_wis.filter(|_| uniform),
                Estimator::Pdis => beyond.pdis,
                Estimator::Cwpdis => beyond.cwpdis,
                Estimator::Model => beyond.model,
                Estimator::Dr => beyond.dr,
                Estimator::Wdr => beyond.wdr,
                Estimator::WisAnalyzer | Estimator::PwisAnalyzer => None,
            };
            let needs_support = !matches!(method, Estimator::Naive | Estimator::Model);
            if needs_support && !supported {
                *slot = None;
            }
        }
    };
    let config = Bootstrap {
        resamples: settings.resamples,
        level: settings.level,
        seed: settings.seed,
    };
    let results = bootstrap_many(runs, Estimator::EVALUATED.len(), statistic, &config)?;
    Ok(Estimator::EVALUATED
        .iter()
        .zip(results)
        .map(|(&method, result)| {
            let point = estimation.get(method).score;
            EstimateInterval {
                method,
                interval: match (point, result) {
                    (Err(why), _) => Err(format!("no estimate: {why}")),
                    (Ok(_), Ok(b)) => Ok(b),
                    (Ok(_), Err(e)) => Err(e.to_string()),
                },
            }
        })
        .collect())
}
