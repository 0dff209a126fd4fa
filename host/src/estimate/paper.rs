//! Every estimator of a target's swarm score, from the condensed traces.

use std::fmt;

use pfsm_shared::MAX_STATES;

use super::beyond::{beyond, BeyondError};
use super::evidence::{EpisodeWeights, Evidence};
use super::likelihood::{Likelihood, Unsupported};
use super::target::{Target, Unobservable};
use super::values::{behaviour_values, proportional_return, StateValues};
use crate::estimator::Estimator;
use crate::ope::{self, Diagnostics, Estimate, Evaluation, WeightedReturn};

/// Why an estimator gives no number.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum NoEstimate {
    /// The target takes an action the behaviour never takes.
    Unsupported(Unsupported),
    /// A visited target state has no value estimate.
    State { state: u8, reason: ope::Undefined },
    /// A visited target state has V_b = 0, so v_t / v_b in eq. 5 is undefined.
    ZeroBehaviourValue { state: u8 },
    /// No target state is visited in the behaviour data.
    NoVisitedState,
    /// The whole-episode estimate is undefined.
    Episodes(ope::Undefined),
    /// A per-step, model or doubly robust estimate is undefined.
    Beyond(BeyondError),
}

impl fmt::Display for NoEstimate {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            NoEstimate::Unsupported(u) => write!(f, "not supported by the data: {u}"),
            NoEstimate::State { state, reason } => write!(f, "target state {state}: {reason}"),
            NoEstimate::ZeroBehaviourValue { state } => write!(
                f,
                "target state {state}: its behaviour value is 0, so the ratio v_t / v_b is undefined"
            ),
            NoEstimate::NoVisitedState => {
                write!(f, "no target state is visited in the behaviour data")
            }
            NoEstimate::Episodes(reason) => write!(f, "{reason}"),
            NoEstimate::Beyond(why) => write!(f, "{why}"),
        }
    }
}

/// One estimator's swarm score.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ScoreEstimate {
    pub method: Estimator,
    pub score: Result<f64, NoEstimate>,
    /// The weights behind it (`None` for naive). For the per-state estimators: those of the
    /// target state with the smallest effective sample size, named in `weakest_state`.
    pub diagnostics: Option<Diagnostics>,
    pub weakest_state: Option<u8>,
}

/// The per-state values of one target state.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct StateEstimate {
    /// The state in the target's numbering.
    pub state: u8,
    pub behaviour_state: u8,
    /// Behaviour episodes visiting it.
    pub episodes: usize,
    /// V_b and V_bp of the behaviour state.
    pub behaviour_value: Option<f64>,
    pub behaviour_proportional: Option<f64>,
    /// OIS and WIS first-visit values, and WIS of the proportional return (normalised over
    /// every episode, and over the visitors only as in the paper).
    pub ois: Evaluation,
    pub wis: Evaluation,
    pub pwis: Evaluation,
    pub pwis_paper: Evaluation,
}

/// Every estimate of one target.
#[derive(Clone, Debug, PartialEq)]
pub struct Estimation {
    pub likelihood: Likelihood,
    /// Whether the data support the target: the importance-sampling estimators need it (they
    /// are undefined without), the model does not.
    pub support: Result<(), Unsupported>,
    /// The behaviour state removed, if any.
    pub removed: Option<u8>,
    /// Changes the likelihood cannot see.
    pub unobservable: Vec<Unobservable>,
    /// Episodes used.
    pub episodes: usize,
    pub states: Vec<StateEstimate>,
    /// Target states never visited in the behaviour data (left out of eqs. 5 and 6).
    pub skipped_states: Vec<u8>,
    /// One per [`Estimator`], in [`Estimator::EVALUATED`] order.
    pub estimates: Vec<ScoreEstimate>,
}

impl Estimation {
    /// The estimate of `estimator`. The analyzer's forms ([`Estimator::evaluated`]) give the
    /// estimate of the estimator they are a form of, under this estimation's likelihood.
    pub fn get(&self, estimator: Estimator) -> &ScoreEstimate {
        let computed = estimator.evaluated().0;
        &self.estimates[Estimator::EVALUATED
            .iter()
            .position(|&m| m == computed)
            .unwrap_or_default()]
    }
}

/// Estimates `target` with every method. Fails when the target is not supported by the data.
pub fn estimate(
    evidence: &Evidence,
    target: &Target,
    likelihood: Likelihood,
) -> Result<Estimation, Unsupported> {
    let e = evaluate(evidence, target, likelihood);
    e.support?;
    Ok(e)
}

/// Estimates `target` with every method, whether or not the data support it: without
/// support, the importance-sampling estimates are [`NoEstimate::Unsupported`] and the model's
/// stands. The per-step, model and doubly robust estimators always use the exact likelihood.
pub fn evaluate(evidence: &Evidence, target: &Target, likelihood: Likelihood) -> Estimation {
    let support = evidence.check_support(target);
    let behaviour = behaviour_values(evidence);
    let p = evidence.key_probabilities(target, likelihood);
    let weights = evidence.weights(&p);
    let states = state_estimates(evidence, target, &behaviour, &weights);
    let skipped_states: Vec<u8> = (0..target.machine.len() as u8)
        .filter(|&j| !states.iter().any(|s| s.state == j))
        .collect();

    let scale = evidence.mean_robots;
    let mut estimates = vec![ScoreEstimate {
        method: Estimator::Naive,
        score: Ok(evidence.mean_score),
        diagnostics: None,
        weakest_state: None,
    }];
    for method in [
        Estimator::Ois,
        Estimator::Wis,
        Estimator::Pwis,
        Estimator::PwisPaper,
    ] {
        estimates.push(per_state(method, &states, evidence.mean_reward, scale));
    }
    let episodes = episode_evaluations(evidence, &weights);
    for (method, evaluation) in [
        (Estimator::EpisodeOis, &episodes.ois),
        (Estimator::EpisodeWis, &episodes.wis),
        (Estimator::EpisodePdis, &episodes.pdis),
        (Estimator::EpisodeCwpdis, &episodes.cwpdis),
    ] {
        estimates.push(ScoreEstimate {
            method,
            score: match evaluation.estimate {
                Estimate::Value(v) => Ok(v * scale),
                Estimate::Undefined { reason } => Err(NoEstimate::Episodes(reason)),
            },
            diagnostics: Some(evaluation.diagnostics),
            weakest_state: None,
        });
    }
    let exact = if likelihood == Likelihood::Exact {
        p
    } else {
        evidence.key_probabilities(target, Likelihood::Exact)
    };
    let more = beyond(evidence, target, &exact);
    for (method, score) in [
        (Estimator::Pdis, more.pdis),
        (Estimator::Cwpdis, more.cwpdis),
        (Estimator::Model, more.model),
        (Estimator::Dr, more.dr),
        (Estimator::Wdr, more.wdr),
    ] {
        estimates.push(ScoreEstimate {
            method,
            score: score.map_err(NoEstimate::Beyond),
            diagnostics: None,
            weakest_state: None,
        });
    }
    if let Err(u) = support {
        for e in &mut estimates {
            if !matches!(e.method, Estimator::Naive | Estimator::Model) {
                e.score = Err(NoEstimate::Unsupported(u));
            }
        }
    }
    Estimation {
        likelihood,
        support,
        removed: target.removed,
        unobservable: target.unobservable.clone(),
        episodes: evidence.episodes.len(),
        states,
        skipped_states,
        estimates,
    }
}

/// First-visit OIS, WIS and proportional WIS values of every visited target state.
fn state_estimates(
    evidence: &Evidence,
    target: &Target,
    behaviour: &[StateValues],
    weights: &[EpisodeWeights],
) -> Vec<StateEstimate> {
    let mut out = Vec::new();
    let mut first = Vec::with_capacity(evidence.episodes.len());
    let mut proportional = Vec::with_capacity(evidence.episodes.len());
    let mut everyone = Vec::with_capacity(evidence.episodes.len());
    for j in 0..target.machine.len().min(MAX_STATES) as u8 {
        let Some(s) = target.behaviour_state_of(j) else {
            continue;
        };
        first.clear();
        proportional.clear();
        everyone.clear();
        for (e, w) in evidence.episodes.iter().zip(weights) {
            let Some(log_weight) = w.from_visit[s as usize] else {
                // A non-visitor: its whole-episode weight, and no share of time in s.
                everyone.push(WeightedReturn {
                    log_weight: w.from_visit[0].unwrap_or(f64::NEG_INFINITY),
                    ret: 0.0,
                });
                continue;
            };
            first.push(WeightedReturn {
                log_weight,
                ret: e.reward,
            });
            proportional.push(WeightedReturn {
                log_weight,
                ret: proportional_return(e.reward, e.time_in[s as usize], e.steps),
            });
            everyone.push(*proportional.last().expect("just pushed"));
        }
        if first.is_empty() {
            continue;
        }
        let values = &behaviour[s as usize];
        out.push(StateEstimate {
            state: j,
            behaviour_state: s,
            episodes: first.len(),
            behaviour_value: values.value,
            behaviour_proportional: values.proportional,
            ois: ope::ois(&first),
            wis: ope::wis(&first),
            pwis: ope::wis(&everyone),
            pwis_paper: ope::wis(&proportional),
        });
    }
    out
}

/// Eq. 5 (OIS, WIS) or eq. 6 (PWIS) over the visited target states, as a swarm score.
fn per_state(
    method: Estimator,
    states: &[StateEstimate],
    mean_reward: f64,
    scale: f64,
) -> ScoreEstimate {
    let evaluation = |s: &StateEstimate| match method {
        Estimator::Ois => s.ois,
        Estimator::Pwis => s.pwis,
        Estimator::PwisPaper => s.pwis_paper,
        _ => s.wis,
    };
    let proportional = matches!(method, Estimator::Pwis | Estimator::PwisPaper);
    let weakest = states.iter().min_by(|a, b| {
        let ess = |s: &StateEstimate| evaluation(s).diagnostics.effective_sample_size;
        ess(a).total_cmp(&ess(b))
    });
    let mut result = ScoreEstimate {
        method,
        score: Err(NoEstimate::NoVisitedState),
        diagnostics: weakest.map(|s| evaluation(s).diagnostics),
        weakest_state: weakest.map(|s| s.state),
    };
    if states.is_empty() {
        return result;
    }
    let mut sum = 0.0;
    for s in states {
        let value = match evaluation(s).estimate {
            Estimate::Value(v) => v,
            Estimate::Undefined { reason } => {
                result.score = Err(NoEstimate::State {
                    state: s.state,
                    reason,
                });
                return result;
            }
        };
        if proportional {
            sum += value;
        } else {
            let vb = s.behaviour_value.unwrap_or(0.0);
            if vb == 0.0 {
                result.score = Err(NoEstimate::ZeroBehaviourValue { state: s.state });
                return result;
            }
            sum += value / vb;
        }
    }
    let per_robot = if proportional {
        sum
    } else {
        sum / states.len() as f64 * mean_reward
    };
    result.score = Ok(per_robot * scale);
    result
}

/// The generic estimators on whole episodes: each episode becomes one macro step per interval
/// between consecutive episode lengths (so step indices line up across episodes for CWPDIS),
/// with the per-robot reward at its last.
fn episode_evaluations(evidence: &Evidence, weights: &[EpisodeWeights]) -> ope::Evaluations {
    let mut episodes = ope::Episodes::with_capacity(weights.len(), weights.len());
    for (e, w) in evidence.episodes.iter().zip(weights) {
        let last = w.intervals.len().saturating_sub(1);
        let steps = w
            .intervals
            .iter()
            .enumerate()
            .map(|(i, &(ln_pi, ln_b))| ope::Step {
                state: 0,
                action: 0,
                ln_b,
                ln_pi,
                reward: if i == last { e.reward } else { 0.0 },
            });
        // Cannot fail: log-probabilities are sums of logs of probabilities, b > 0 on every
        // logged step (checked when loading), and episodes have steps.
        let pushed = episodes.push_episode(steps);
        debug_assert!(pushed.is_ok(), "{pushed:?}");
    }
    episodes.evaluate(ope::Start::Initial)
}
