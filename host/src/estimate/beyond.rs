//! The estimators beyond the paper, on per-robot, per-step rewards: PDIS and CWPDIS, the model
//! estimate, and the doubly robust DR and WDR (the paper's future work: Jiang & Li 2016, Thomas
//! & Brunskill 2016).
//!
//! Two choices make them agree with "nothing changes" when nothing changes (the identity
//! property: the target equal to the behaviour gives the naive estimate exactly):
//! - **Model**, calibrated: the model's expected deliveries of the target relative to its
//!   expected deliveries of the behaviour, times the behaviour's measured score:
//!   F̂(π) = F̄ · v̂(π) / v̂(b). The model's systematic error largely cancels in the ratio.
//!   Where v̂(b) = 0 (the model sees no delivery for the behaviour), v̂(π) is scaled by the
//!   measured score per detected event instead.
//! - **DR and WDR**, centred: F̄ + n̄ · (DR(π) − DR(b)). DR(b) − F̄/n̄ has expectation 0 under the
//!   behaviour whatever the model, so the centred form is unbiased wherever DR is, and the noise
//!   of the behaviour's own actions, which DR(π) and DR(b) share, cancels.

use super::decisions::{ControlVariates, DecisionEstimates, DecisionSums};
use super::evidence::{Evidence, KeyProbabilities};
use super::model::{ModelError, ObservationCounts, ObservationModel, Plan, Resolution, Values};
use super::target::Target;

/// What the model and DR compute for the behaviour machine itself (the reference of the
/// calibrated and centred forms), at one resolution.
#[derive(Clone, Debug)]
pub struct BehaviourTerms {
    pub model: ObservationModel,
    /// v̂(b): the model's expected reward events per robot.
    pub events: f64,
    /// Reward units per model event (the calibration).
    pub scale: f64,
    /// The per-decision sums of the behaviour, with its own control variates.
    pub sums: DecisionSums,
    /// The behaviour as the model follows it (the same for every refit: a plan depends on the
    /// model's resolution and neighbour counts, which a resample does not change).
    pub plan: Plan,
    /// Episodes of each run.
    pub episodes: Vec<f64>,
    /// Whether every episode lasts the whole horizon (then a refit needs only V^horizon).
    pub uniform: bool,
}

impl PartialEq for BehaviourTerms {
    fn eq(&self, other: &Self) -> bool {
        self.events == other.events && self.scale == other.scale && self.sums == other.sums
    }
}

/// The per-decision, model and doubly robust estimates of one target, as swarm scores.
#[derive(Clone, Debug)]
pub struct Beyond {
    pub pdis: Result<f64, BeyondError>,
    pub cwpdis: Result<f64, BeyondError>,
    pub model: Result<f64, BeyondError>,
    pub dr: Result<f64, BeyondError>,
    pub wdr: Result<f64, BeyondError>,
    /// What the bootstrap needs to recompute them on resamples of the runs.
    pub(crate) parts: Option<Parts>,
}

/// What a resample recomputes.
#[derive(Clone, Debug)]
pub(crate) struct Parts {
    pub resolution: Resolution,
    pub target_sums: DecisionSums,
    /// The target's plan, when the model can follow it.
    pub plan: Option<Plan>,
    /// The counts the target's chain is fitted from, when they are not the data's alone: the
    /// data's joined by the behaviours run alone for the states the target stretches
    /// ([`super::world`]).
    pub target_counts: Option<ObservationCounts>,
}

/// Why one of these estimators gives no number.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum BeyondError {
    Model(ModelError),
    /// Weights beyond the floating-point range, or no weight anywhere.
    Numeric,
}

impl std::fmt::Display for BeyondError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            BeyondError::Model(e) => write!(f, "{e}"),
            BeyondError::Numeric => write!(
                f,
                "the importance weights leave the floating-point range (or none is left)"
            ),
        }
    }
}

/// Per run, Σ V^{L_e}(x₀ᵉ) over its episodes, x₀ the target's initial state entering.
fn initial_values(
    evidence: &Evidence,
    model: &ObservationModel,
    plan: &Plan,
    values: &Values,
) -> Vec<f64> {
    let d = &evidence.decisions;
    let mut per_run = vec![0.0; d.runs];
    for (i, e) in d.episodes.iter().enumerate() {
        let Some(step) = d.first_step(i) else {
            continue;
        };
        let o = model.resolution.index(step.observation);
        let x = plan.index(plan.initial(), true, o, plan.context(step.age, step.memory));
        let tau = e.len.min(values.horizon);
        per_run[e.run] += values.at(tau).get(x);
    }
    per_run
}

fn episodes_per_run(evidence: &Evidence) -> Vec<f64> {
    let mut per_run = vec![0.0; evidence.decisions.runs];
    for e in &evidence.decisions.episodes {
        per_run[e.run] += 1.0;
    }
    per_run
}

fn uniform_lengths(evidence: &Evidence) -> bool {
    let d = &evidence.decisions;
    d.episodes.iter().all(|e| e.len == d.horizon)
}

/// The behaviour's terms at `resolution` (computed once per evidence and resolution).
pub(crate) fn behaviour_terms(
    evidence: &Evidence,
    resolution: Resolution,
) -> Option<&BehaviourTerms> {
    let slot = usize::from(resolution.reads_neighbours);
    evidence.behaviour_terms[slot]
        .get_or_init(|| {
            let all: Vec<usize> = (0..evidence.decisions.runs).collect();
            let model = evidence.observations.fit(&all, resolution);
            let identity = Target::identity(&evidence.behaviour);
            let plan = Plan::for_behaviour(&identity, &model);
            let values = model.values(&plan, evidence.decisions.horizon, true);
            let episodes = episodes_per_run(evidence);
            let n: f64 = episodes.iter().sum();
            if n == 0.0 {
                return None;
            }
            let events = initial_values(evidence, &model, &plan, &values)
                .iter()
                .sum::<f64>()
                / n;
            let scale = calibration(evidence, events);
            let zero = vec![0.0; evidence.keys_len()];
            let control = ControlVariates {
                model: &model,
                plan: &plan,
                values: &values,
                machine: &identity.machine,
                scale,
            };
            let sums = evidence.decisions.sums(&identity, &zero, Some(&control));
            Some(BehaviourTerms {
                model,
                events,
                scale,
                sums,
                plan,
                episodes,
                uniform: uniform_lengths(evidence),
            })
        })
        .as_ref()
}

/// Reward units per model event: the measured per-robot score over the model's events for
/// the behaviour, else the measured score per detected event (1 without any).
fn calibration(evidence: &Evidence, events: f64) -> f64 {
    let per_robot = evidence.mean_score / evidence.mean_robots;
    if events > 0.0 {
        per_robot / events
    } else {
        let detected: f64 = evidence.rewards.runs.iter().map(|r| r.events).sum();
        let score: f64 = evidence.rewards.runs.iter().map(|r| r.score).sum();
        if detected > 0.0 {
            score / detected
        } else {
            1.0
        }
    }
}

/// Every estimate beyond the paper for `target`.
pub fn beyond(evidence: &Evidence, target: &Target, p: &KeyProbabilities) -> Beyond {
    let n_bar = evidence.mean_robots;
    let naive = evidence.mean_score;
    let resolution = Resolution::for_machines(&evidence.behaviour, &target.machine);
    let Some(reference) = behaviour_terms(evidence, resolution) else {
        let why = Err(BeyondError::Numeric);
        return Beyond {
            pdis: why,
            cwpdis: why,
            model: why,
            dr: why,
            wdr: why,
            parts: None,
        };
    };
    if !evidence.rewards.detector.observable() {
        let sums = evidence.decisions.sums(target, p.log_ratios(), None);
        let e = sums.estimates(&(0..sums.runs()).collect::<Vec<_>>());
        let why = Err(BeyondError::Model(ModelError::Unobservable));
        return Beyond {
            pdis: e.pdis.map(|v| v * n_bar).ok_or(BeyondError::Numeric),
            cwpdis: e.cwpdis.map(|v| v * n_bar).ok_or(BeyondError::Numeric),
            model: why,
            dr: why,
            wdr: why,
            parts: None,
        };
    }
    // With a world of behaviours run alone, the states the target stretches follow a chain
    // that joins those runs ([`super::world`]); the behaviour's reference keeps the data's.
    let all: Vec<usize> = (0..evidence.decisions.runs).collect();
    let stretches = evidence
        .world
        .as_ref()
        .map(|_| super::stretch::visit_stretch(evidence, target));
    let mut target_counts = evidence
        .world
        .as_ref()
        .zip(stretches.as_ref())
        .and_then(|(world, stretches)| world.join(&evidence.observations, stretches));
    let mut joined = target_counts.as_ref().map(|c| c.fit(&all, resolution));
    let mut plan = Plan::new(
        target,
        joined.as_ref().unwrap_or(&reference.model),
        &evidence.observations.executed,
    );
    // A target that reaches a state the data never ran: the world's alone runs of it stand in.
    if let (Err(ModelError::NeverExecuted { .. }), Some(world), Some(stretches)) =
        (&plan, &evidence.world, &stretches)
    {
        if let Some(counts) = world.join_unexecuted(&evidence.observations, stretches) {
            let model = counts.fit(&all, resolution);
            plan = Plan::new(target, &model, &counts.executed);
            joined = Some(model);
            target_counts = Some(counts);
        }
    }
    let model = joined.as_ref().unwrap_or(&reference.model);
    let n: f64 = reference.episodes.iter().sum();
    let (sums, model_estimate, plan) = match plan {
        Ok(plan) => {
            let values = model.values(&plan, evidence.decisions.horizon, true);
            let events = initial_values(evidence, model, &plan, &values)
                .iter()
                .sum::<f64>()
                / n;
            let control = ControlVariates {
                model,
                plan: &plan,
                values: &values,
                machine: &target.machine,
                scale: reference.scale,
            };
            let sums = evidence
                .decisions
                .sums(target, p.log_ratios(), Some(&control));
            (
                sums,
                Ok(calibrated(naive, n_bar, reference, events)),
                Some(plan),
            )
        }
        Err(e) => (
            evidence.decisions.sums(target, p.log_ratios(), None),
            Err(BeyondError::Model(e)),
            None,
        ),
    };
    let e = sums.estimates(&all);
    let b = reference.sums.estimates(&all);
    let (dr, wdr) = match &model_estimate {
        Ok(_) => (
            centred(naive, n_bar, e.dr, b.dr),
            centred(naive, n_bar, e.wdr, b.wdr),
        ),
        Err(why) => (Err(*why), Err(*why)),
    };
    Beyond {
        pdis: e.pdis.map(|v| v * n_bar).ok_or(BeyondError::Numeric),
        cwpdis: e.cwpdis.map(|v| v * n_bar).ok_or(BeyondError::Numeric),
        model: model_estimate,
        dr,
        wdr,
        parts: Some(Parts {
            resolution,
            target_sums: sums,
            plan,
            target_counts,
        }),
    }
}

fn calibrated(naive: f64, n_bar: f64, reference: &BehaviourTerms, events: f64) -> f64 {
    model_score(naive, n_bar, events, reference.events, reference.scale)
}

/// The calibrated model estimate F̄ · v̂_π / v̂_b from the target's and the behaviour's expected
/// events per robot; where the behaviour's vanish, v̂_π in reward units (`scale` per event).
fn model_score(naive: f64, n_bar: f64, target: f64, behaviour: f64, scale: f64) -> f64 {
    if behaviour > 0.0 {
        naive * target / behaviour
    } else {
        n_bar * scale * target
    }
}

/// Each run's expected events Σ V^{L_e}(x₀ᵉ) under `model`, for the target's `plan` and the
/// behaviour's own.
fn per_run_events(
    evidence: &Evidence,
    models: (&ObservationModel, &ObservationModel),
    plan: &Plan,
    reference: &BehaviourTerms,
) -> (Vec<f64>, Vec<f64>) {
    let (target_model, model) = models;
    let keep = !reference.uniform;
    let horizon = evidence.decisions.horizon;
    let values_t = target_model.values(plan, horizon, keep);
    let values_b = model.values(&reference.plan, horizon, keep);
    (
        initial_values(evidence, target_model, plan, &values_t),
        initial_values(evidence, model, &reference.plan, &values_b),
    )
}

/// The behaviour's chain and the target's, fitted with run weights `weights` (the same chain
/// unless the target's counts are joined).
fn refit(
    evidence: &Evidence,
    parts: &Parts,
    weights: impl Iterator<Item = (usize, f64)> + Clone,
) -> (ObservationModel, Option<ObservationModel>) {
    let model = evidence
        .observations
        .fit_weighted(weights.clone(), parts.resolution);
    let target = parts
        .target_counts
        .as_ref()
        .map(|c| c.fit_weighted(weights, parts.resolution));
    (model, target)
}

fn centred(
    naive: f64,
    n_bar: f64,
    target: Option<f64>,
    behaviour: Option<f64>,
) -> Result<f64, BeyondError> {
    match (target, behaviour) {
        (Some(t), Some(b)) => Ok(naive + n_bar * (t - b)),
        _ => Err(BeyondError::Numeric),
    }
}

/// The same estimates on a resample of the runs (`runs`, with repetition): naive from the
/// resample's scores, the per-decision sums of the resample, the model refitted on it.
///
/// With `influence`, the model is not refitted: its resample value is the first-order
/// expansion in the runs' multiplicities ([`ModelInfluence`]).
pub(crate) fn resampled(
    evidence: &Evidence,
    parts: &Parts,
    runs: &[usize],
    influence: Option<&ModelInfluence>,
) -> DecisionResample {
    let scores: f64 = runs.iter().map(|&r| evidence.run_scores[r].0).sum();
    let robots: f64 = runs
        .iter()
        .map(|&r| f64::from(evidence.run_scores[r].1))
        .sum();
    let k = runs.len() as f64;
    let naive = scores / k;
    let n_bar = robots / k;
    let Some(reference) = behaviour_terms(evidence, parts.resolution) else {
        return DecisionResample::default();
    };
    let e: DecisionEstimates = parts.target_sums.estimates(runs);
    let b = reference.sums.estimates(runs);
    let mut out = DecisionResample {
        pdis: e.pdis.map(|v| v * n_bar),
        cwpdis: e.cwpdis.map(|v| v * n_bar),
        dr: centred(naive, n_bar, e.dr, b.dr).ok(),
        wdr: centred(naive, n_bar, e.wdr, b.wdr).ok(),
        model: None,
    };
    if let Some(influence) = influence {
        out.model = influence.at(runs);
    } else if let Some(plan) = &parts.plan {
        let (model, target_model) = refit(evidence, parts, runs.iter().map(|&r| (r, 1.0)));
        let models = (target_model.as_ref().unwrap_or(&model), &model);
        let (per_run_t, per_run_b) = per_run_events(evidence, models, plan, reference);
        let vt: f64 = runs.iter().map(|&r| per_run_t[r]).sum();
        let vb: f64 = runs.iter().map(|&r| per_run_b[r]).sum();
        let n: f64 = runs.iter().map(|&r| reference.episodes[r]).sum();
        if n > 0.0 {
            out.model = Some(model_score(naive, n_bar, vt / n, vb / n, reference.scale));
        }
    }
    out
}

/// The estimates of one resample (`None`: undefined there).
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub(crate) struct DecisionResample {
    pub pdis: Option<f64>,
    pub cwpdis: Option<f64>,
    pub model: Option<f64>,
    pub dr: Option<f64>,
    pub wdr: Option<f64>,
}

/// The model estimate on a resample without refitting the model, for the linearised bootstrap.
///
/// A resample that takes run r m_r times is the data with weights m_r. The estimate is
/// F̄(m) · v̂_π(m) / v̂_b(m) with v̂(m) = Σ_r m_r V_r(m) / Σ_r m_r E_r: run r's expected events
/// V_r under the model fitted with weights m, over its episodes E_r. Everything but V_r(m) is
/// a plain weighted sum and is computed exactly; V_r(m), a smooth function of the fit's
/// weighted counts, is expanded to first order, V_r(m) ≈ V_r + Σ_q (m_q − 1) ∂V_r/∂w_q, with
/// each derivative a forward difference of one refit (the infinitesimal jackknife, Efron 1982;
/// Davison & Hinkley 1997, §2.7.4): `runs` refits in all instead of one per resample, and a
/// resample costs O(runs²).
#[derive(Clone, Debug, PartialEq)]
pub(crate) struct ModelInfluence {
    /// Per run: score, robots, episodes.
    runs: Vec<(f64, f64, f64)>,
    /// V_r for the target and the behaviour, at unit weights.
    target: Vec<f64>,
    behaviour: Vec<f64>,
    /// ∂V_r/∂w_q, [q][r], for the target and the behaviour.
    target_slope: Vec<Vec<f64>>,
    behaviour_slope: Vec<Vec<f64>>,
    /// Reward units per model event (where the behaviour's events vanish).
    scale: f64,
}

/// The relative step of the forward differences: small against a run's weight of 1, large
/// against the induction's settling tolerance (1e-10 of a value).
const WEIGHT_STEP: f64 = 1e-4;

impl ModelInfluence {
    /// The estimate at the resample that lists `runs` (with repetition).
    pub(crate) fn at(&self, runs: &[usize]) -> Option<f64> {
        let mut m = vec![0.0; self.runs.len()];
        for &r in runs {
            m[r] += 1.0;
        }
        let expanded = |base: &[f64], slope: &[Vec<f64>]| -> f64 {
            let mut total = 0.0;
            for (r, &mr) in m.iter().enumerate().filter(|(_, &mr)| mr > 0.0) {
                let mut v = base[r];
                for (q, &mq) in m.iter().enumerate() {
                    v += (mq - 1.0) * slope[q][r];
                }
                total += mr * v;
            }
            total
        };
        let (mut w, mut score, mut robots, mut n) = (0.0, 0.0, 0.0, 0.0);
        for (&mr, &(f, k, e)) in m.iter().zip(&self.runs) {
            w += mr;
            score += mr * f;
            robots += mr * k;
            n += mr * e;
        }
        if n <= 0.0 {
            return None;
        }
        let vt = expanded(&self.target, &self.target_slope) / n;
        let vb = expanded(&self.behaviour, &self.behaviour_slope) / n;
        let v = model_score(score / w, robots / w, vt, vb, self.scale);
        Some(v).filter(|v| v.is_finite())
    }
}

/// The model estimate's expansion in the runs' weights; `None` where the model gives no
/// estimate (no plan).
pub(crate) fn model_influence(evidence: &Evidence, parts: &Parts) -> Option<ModelInfluence> {
    use rayon::prelude::*;
    let plan = parts.plan.as_ref()?;
    let reference = behaviour_terms(evidence, parts.resolution)?;
    let runs = evidence.decisions.runs;
    let (target, behaviour) = run_values(evidence, parts, plan, reference, None);
    let slopes: Vec<(Vec<f64>, Vec<f64>)> = (0..runs)
        .into_par_iter()
        .map(|q| {
            let (t, b) = run_values(evidence, parts, plan, reference, Some(q));
            let slope = |moved: Vec<f64>, base: &[f64]| -> Vec<f64> {
                moved
                    .iter()
                    .zip(base)
                    .map(|(m, v)| (m - v) / WEIGHT_STEP)
                    .collect()
            };
            (slope(t, &target), slope(b, &behaviour))
        })
        .collect();
    let (target_slope, behaviour_slope) = slopes.into_iter().unzip();
    Some(ModelInfluence {
        runs: (0..runs)
            .map(|r| {
                let (f, k) = evidence.run_scores[r];
                (f, f64::from(k), reference.episodes[r])
            })
            .collect(),
        target,
        behaviour,
        target_slope,
        behaviour_slope,
        scale: reference.scale,
    })
}

/// Each run's expected events V_r for the target and the behaviour, under the model fitted
/// with every run at weight 1, or run `moved` at 1 + [`WEIGHT_STEP`].
fn run_values(
    evidence: &Evidence,
    parts: &Parts,
    plan: &Plan,
    reference: &BehaviourTerms,
    moved: Option<usize>,
) -> (Vec<f64>, Vec<f64>) {
    let weight = |r: usize| {
        if Some(r) == moved {
            1.0 + WEIGHT_STEP
        } else {
            1.0
        }
    };
    let runs = evidence.decisions.runs;
    let (model, target_model) = refit(evidence, parts, (0..runs).map(|r| (r, weight(r))));
    let models = (target_model.as_ref().unwrap_or(&model), &model);
    per_run_events(evidence, models, plan, reference)
}
