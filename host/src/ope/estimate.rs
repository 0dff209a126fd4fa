//! Importance-sampling estimators of a target policy's value, computed in log space.
//!
//! Per-step ratio ρ_t = π(A_t|S_t)/b(A_t|S_t), cumulative weight w_{0:t} = Π_{k≤t} ρ_k, episode
//! weight W = w_{0:L−1}, return G = Σ_t R_t (γ = 1):
//! - OIS = (1/n) Σ_i W_i G_i, WIS = Σ W G / Σ W;
//! - PDIS = (1/n) Σ_i Σ_t w^i_{0:t} R^i_t, CWPDIS = Σ_t [Σ_i w^i_{0:t} R^i_t / Σ_i w^i_{0:t}].
//!
//! For CWPDIS an episode shorter than the longest one is continued by an absorbing state with
//! ratio 1 and reward 0, so its final weight stays in the later denominators (with equal lengths
//! and a terminal reward CWPDIS is WIS). Weights are summed as e^(ln w − max ln w) so 1200-step
//! products neither underflow nor overflow.
//!
//! Support: an estimate is [`Undefined`] when no episode has non-zero weight W (for every
//! estimator alike: with all W zero, CWPDIS and WIS are 0/0, and OIS and PDIS would print a 0
//! that says nothing about the target).

use std::fmt;

use super::episode::{sum, EpisodeRef, Episodes, Reward};

/// How the importance weights of the episodes combine into an estimate: the four estimators of
/// [`crate::estimator::Estimator::WEIGHTED`] on generic episodes (the core's own view of them,
/// named as those estimators are).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum Weighting {
    /// Ordinary importance sampling.
    Ois,
    /// Weighted importance sampling.
    Wis,
    /// Per-decision importance sampling.
    Pdis,
    /// Consistent weighted per-decision importance sampling.
    Cwpdis,
}

impl Weighting {
    pub const ALL: [Weighting; 4] = [Self::Ois, Self::Wis, Self::Pdis, Self::Cwpdis];

    /// Lower-case name, as on the command line.
    pub fn name(self) -> &'static str {
        match self {
            Self::Ois => "ois",
            Self::Wis => "wis",
            Self::Pdis => "pdis",
            Self::Cwpdis => "cwpdis",
        }
    }
}

impl fmt::Display for Weighting {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(&self.name().to_uppercase())
    }
}

/// Where the episodes' values are taken from.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Start {
    /// From the start of every episode: the value of the start state.
    Initial,
    /// From each episode's first visit of the state to its end, over the episodes that visit
    /// it (the ratio from the first visit on, as ρ_τ(s) of Pagnozzi & Birattari 2021).
    FirstVisit(u32),
}

/// An episode reduced to what OIS and WIS need.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct WeightedReturn {
    /// ln W = Σ_t (ln π − ln b); −∞ for weight 0.
    pub log_weight: f64,
    /// The return G.
    pub ret: f64,
}

/// Why an estimate does not exist.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Undefined {
    /// There are no episodes.
    NoEpisodes,
    /// No episode visits the state.
    NoVisits,
    /// Every episode has weight zero under the target policy.
    ZeroWeights,
    /// The estimate exceeds the range of f64.
    Overflow,
    /// A given log weight is NaN or +∞, or a return is not finite.
    InvalidInput,
}

impl fmt::Display for Undefined {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(match self {
            Self::NoEpisodes => "there are no episodes",
            Self::NoVisits => "no episode visits the state",
            Self::ZeroWeights => "every episode has weight zero under the target policy",
            Self::Overflow => "the estimate exceeds the range of f64",
            Self::InvalidInput => "a log weight is NaN or +inf, or a return is not finite",
        })
    }
}

/// An estimated value, or why there is none.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Estimate {
    Value(f64),
    Undefined { reason: Undefined },
}

impl Estimate {
    pub fn value(self) -> Option<f64> {
        match self {
            Self::Value(v) => Some(v),
            Self::Undefined { .. } => None,
        }
    }
}

/// How much the weights concentrate: few effective episodes make any estimate unreliable.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Diagnostics {
    /// Episodes used (for a first-visit value: those visiting the state).
    pub episodes: usize,
    /// Episodes with non-zero weight W.
    pub nonzero: usize,
    /// Kish effective sample size (Σ W)² / Σ W²; 0 when every weight is 0.
    pub effective_sample_size: f64,
    /// Largest W / Σ W; `None` when every weight is 0.
    pub max_weight_share: Option<f64>,
}

/// An estimate with the diagnostics of the weights behind it.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Evaluation {
    pub weighting: Weighting,
    pub estimate: Estimate,
    pub diagnostics: Diagnostics,
}

/// All four estimates from one pass over the episodes.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Evaluations {
    pub ois: Evaluation,
    pub wis: Evaluation,
    pub pdis: Evaluation,
    pub cwpdis: Evaluation,
}

impl Evaluations {
    pub fn get(&self, weighting: Weighting) -> &Evaluation {
        match weighting {
            Weighting::Ois => &self.ois,
            Weighting::Wis => &self.wis,
            Weighting::Pdis => &self.pdis,
            Weighting::Cwpdis => &self.cwpdis,
        }
    }

    fn undefined(reason: Undefined, diagnostics: Diagnostics) -> Self {
        let each = |weighting| Evaluation {
            weighting,
            estimate: Estimate::Undefined { reason },
            diagnostics,
        };
        Self {
            ois: each(Weighting::Ois),
            wis: each(Weighting::Wis),
            pdis: each(Weighting::Pdis),
            cwpdis: each(Weighting::Cwpdis),
        }
    }
}

/// Ordinary importance sampling from per-episode log weights and returns.
pub fn ois(samples: &[WeightedReturn]) -> Evaluation {
    weighted(samples, Weighting::Ois)
}

/// Weighted importance sampling from per-episode log weights and returns.
pub fn wis(samples: &[WeightedReturn]) -> Evaluation {
    weighted(samples, Weighting::Wis)
}

fn weighted(samples: &[WeightedReturn], weighting: Weighting) -> Evaluation {
    let mut whole = Sums::EMPTY;
    for sample in samples {
        if sample.log_weight.is_nan()
            || sample.log_weight == f64::INFINITY
            || !sample.ret.is_finite()
        {
            return Evaluation {
                weighting,
                estimate: Estimate::Undefined {
                    reason: Undefined::InvalidInput,
                },
                diagnostics: Diagnostics::of(&Sums::EMPTY, samples.len()),
            };
        }
        whole.add(sample.log_weight, sample.ret);
    }
    let diagnostics = Diagnostics::of(&whole, samples.len());
    let estimate = if samples.is_empty() {
        Estimate::Undefined {
            reason: Undefined::NoEpisodes,
        }
    } else if whole.w == 0.0 {
        Estimate::Undefined {
            reason: Undefined::ZeroWeights,
        }
    } else if weighting == Weighting::Ois {
        scaled_mean(&whole, samples.len())
    } else {
        Estimate::Value(whole.wr / whole.w)
    };
    Evaluation {
        weighting,
        estimate,
        diagnostics,
    }
}

impl Episodes {
    /// The four estimates of the value from `start`, over all episodes.
    pub fn evaluate(&self, start: Start) -> Evaluations {
        evaluate_segments(&self.segments(self.iter(), start), start)
    }

    /// The four estimates over the episodes at `selection` (repeats count again, as in a
    /// bootstrap resample; indices past the end are ignored).
    pub fn evaluate_selection(&self, selection: &[usize], start: Start) -> Evaluations {
        let episodes = selection.iter().filter_map(|&i| self.episode(i));
        evaluate_segments(&self.segments(episodes, start), start)
    }

    /// Per-episode log weight and return from `start` (episodes not visiting the state are
    /// left out), for callers combining episodes themselves.
    pub fn weighted_returns(&self, start: Start) -> Vec<WeightedReturn> {
        self.segments(self.iter(), start)
            .iter()
            .map(|s| WeightedReturn {
                log_weight: sum(s.log_ratio),
                ret: s.rewards.iter().map(|r| r.value).sum(),
            })
            .collect()
    }

    fn segments<'a>(
        &self,
        episodes: impl Iterator<Item = EpisodeRef<'a>>,
        start: Start,
    ) -> Vec<Segment<'a>> {
        episodes
            .filter_map(|episode| {
                let origin = match start {
                    Start::Initial => 0,
                    Start::FirstVisit(state) => episode.first_visit(state)?,
                };
                let rewards = episode.reward_slice();
                let first = rewards.partition_point(|r| r.step < origin);
                Some(Segment {
                    log_ratio: &episode.log_ratios()[origin..],
                    rewards: &rewards[first..],
                    origin,
                })
            })
            .collect()
    }
}

/// The part of an episode an estimate uses: steps from `origin` on, rewards at or after it.
struct Segment<'a> {
    log_ratio: &'a [f64],
    rewards: &'a [Reward],
    origin: usize,
}

/// Running sums of weights kept relative to the largest log weight seen:
/// Σ W = e^max · w, Σ W² = e^(2 max) · w2, Σ W R = e^max · wr.
#[derive(Debug, Clone, Copy)]
struct Sums {
    max: f64,
    w: f64,
    w2: f64,
    wr: f64,
    nonzero: usize,
}

impl Sums {
    const EMPTY: Sums = Sums {
        max: f64::NEG_INFINITY,
        w: 0.0,
        w2: 0.0,
        wr: 0.0,
        nonzero: 0,
    };

    /// Adds weight e^`log_w` with value `r`: one exp per call.
    #[inline]
    fn add(&mut self, log_w: f64, r: f64) {
        if log_w == f64::NEG_INFINITY {
            return;
        }
        self.nonzero += 1;
        if log_w > self.max {
            let scale = (self.max - log_w).exp();
            self.w = self.w * scale + 1.0;
            self.w2 = self.w2 * scale * scale + 1.0;
            self.wr = self.wr * scale + r;
            self.max = log_w;
        } else {
            let e = (log_w - self.max).exp();
            self.w += e;
            self.w2 += e * e;
            self.wr += e * r;
        }
    }

    /// Σ W R / (Σ W of self + Σ W of other): one term of CWPDIS, `other` adding weight only.
    fn ratio_with(&self, other: &Sums) -> Option<f64> {
        let max = self.max.max(other.max);
        let own = if self.w > 0.0 {
            (self.max - max).exp()
        } else {
            0.0
        };
        let extra = if other.w > 0.0 {
            (other.max - max).exp()
        } else {
            0.0
        };
        let denominator = self.w * own + other.w * extra;
        (denominator > 0.0).then(|| self.wr * own / denominator)
    }

    fn merge(&mut self, other: &Sums) {
        if other.w == 0.0 {
            return;
        }
        if self.w == 0.0 {
            *self = *other;
            return;
        }
        let max = self.max.max(other.max);
        let (a, b) = ((self.max - max).exp(), (other.max - max).exp());
        self.w = self.w * a + other.w * b;
        self.w2 = self.w2 * a * a + other.w2 * b * b;
        self.wr = self.wr * a + other.wr * b;
        self.max = max;
        self.nonzero += other.nonzero;
    }
}

impl Diagnostics {
    fn of(whole: &Sums, episodes: usize) -> Self {
        let defined = whole.w > 0.0;
        Self {
            episodes,
            nonzero: whole.nonzero,
            effective_sample_size: if defined {
                whole.w * whole.w / whole.w2
            } else {
                0.0
            },
            // The largest weight is the one the sums are scaled to: it counts 1.
            max_weight_share: defined.then(|| 1.0 / whole.w),
        }
    }
}

/// (1/n) Σ W R from scaled sums, without forming e^max on its own (it may overflow while the
/// mean does not).
fn scaled_mean(sums: &Sums, n: usize) -> Estimate {
    if sums.wr == 0.0 {
        return Estimate::Value(0.0);
    }
    let value = sums.wr.signum() * ((sums.wr.abs() / n as f64).ln() + sums.max).exp();
    if value.is_finite() {
        Estimate::Value(value)
    } else {
        Estimate::Undefined {
            reason: Undefined::Overflow,
        }
    }
}

/// All four estimators in one pass: per segment, the log ratios are summed between the steps
/// that carry a reward in any segment, with one exp per such step.
fn evaluate_segments(segments: &[Segment], start: Start) -> Evaluations {
    let n = segments.len();
    if n == 0 {
        let reason = match start {
            Start::Initial => Undefined::NoEpisodes,
            Start::FirstVisit(_) => Undefined::NoVisits,
        };
        return Evaluations::undefined(reason, Diagnostics::of(&Sums::EMPTY, 0));
    }

    // Steps (since the origin) at which some segment has a reward: CWPDIS needs every
    // segment's cumulative weight there.
    let horizon = segments
        .iter()
        .map(|s| s.log_ratio.len())
        .max()
        .unwrap_or(0);
    let mut rewarded = vec![false; horizon];
    for segment in segments {
        for reward in segment.rewards {
            rewarded[reward.step - segment.origin] = true;
        }
    }
    let times: Vec<usize> = (0..horizon).filter(|&t| rewarded[t]).collect();

    let mut whole = Sums::EMPTY;
    let mut per_decision = Sums::EMPTY;
    // at_time[k]: cumulative weights and rewards at step times[k] of segments still running;
    // ended_before[k]: final weights of segments that ended just before times[k].
    let mut at_time = vec![Sums::EMPTY; times.len()];
    let mut ended_before = vec![Sums::EMPTY; times.len()];

    for segment in segments {
        let len = segment.log_ratio.len();
        let mut log_w = 0.0;
        let mut summed = 0;
        let mut rewards = segment.rewards.iter().peekable();
        let mut ret = 0.0;
        let mut k = 0;
        while k < times.len() && times[k] < len {
            let t = times[k];
            log_w += sum(&segment.log_ratio[summed..=t]);
            summed = t + 1;
            let reward = rewards
                .next_if(|r| r.step - segment.origin == t)
                .map_or(0.0, |r| r.value);
            at_time[k].add(log_w, reward);
            if reward != 0.0 {
                per_decision.add(log_w, reward);
                ret += reward;
            }
            k += 1;
        }
        log_w += sum(&segment.log_ratio[summed..]);
        if k < times.len() {
            ended_before[k].add(log_w, 0.0);
        }
        whole.add(log_w, ret);
    }

    let diagnostics = Diagnostics::of(&whole, n);
    if whole.w == 0.0 {
        return Evaluations::undefined(Undefined::ZeroWeights, diagnostics);
    }

    let mut ended = Sums::EMPTY;
    let mut cwpdis = 0.0;
    let mut cwpdis_defined = true;
    for (now, just_ended) in at_time.iter().zip(&ended_before) {
        ended.merge(just_ended);
        match now.ratio_with(&ended) {
            Some(term) => cwpdis += term,
            None => cwpdis_defined = false,
        }
    }

    let evaluation = |weighting, estimate| Evaluation {
        weighting,
        estimate,
        diagnostics,
    };
    Evaluations {
        ois: evaluation(Weighting::Ois, scaled_mean(&whole, n)),
        wis: evaluation(Weighting::Wis, Estimate::Value(whole.wr / whole.w)),
        pdis: evaluation(Weighting::Pdis, scaled_mean(&per_decision, n)),
        cwpdis: evaluation(
            Weighting::Cwpdis,
            if cwpdis_defined {
                Estimate::Value(cwpdis)
            } else {
                Estimate::Undefined {
                    reason: Undefined::ZeroWeights,
                }
            },
        ),
    }
}
