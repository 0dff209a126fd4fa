//! Screening: which neighbours to simulate, in which order.
//!
//! `Ope` estimates every neighbour from the current machine's traces with the reproduction's
//! best estimator ([`Estimator::BEST`], the model) and ranks them by the estimated gain over the
//! current machine's own estimate by the same estimator (its bias cancels in the difference).
//! A neighbour is promising when its estimated gain is positive; the loop simulates the promising
//! ones best first, at most k per current machine, and with `beyond_promising` goes on down the
//! ranking (then the neighbours without an estimate) once they are exhausted, so that a budget
//! the estimate would leave unused is spent on the next best guesses. `Random` shuffles the
//! whole neighbourhood (seeded) and estimates nothing.
//!
//! Intervals cost far more than point estimates (a bootstrap over runs), and no decision depends
//! on them: they are computed only for the neighbours that are simulated ([`interval`]).

use rand_core::{RngCore, SeedableRng};
use rand_pcg::Pcg64;
use rayon::prelude::*;

use super::neighbourhood::Neighbour;
use crate::estimate::{
    evaluate, intervals, Estimation, Evidence, IntervalSettings, Likelihood, Target,
};
use crate::estimator::Estimator;

/// How candidates are chosen.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Screen {
    /// Ranked by off-policy estimate from the current machine's traces.
    Ope,
    /// Chosen at random.
    Random,
}

impl Screen {
    pub fn name(self) -> &'static str {
        match self {
            Screen::Ope => "ope",
            Screen::Random => "random",
        }
    }
}

/// What screening says about one neighbour.
#[derive(Clone, Debug, PartialEq)]
pub struct Screened {
    /// The estimated swarm score, or why there is none (`None` without estimation).
    pub estimate: Option<Result<f64, String>>,
    /// Estimate minus the current machine's own estimate.
    pub gain: Option<f64>,
    /// Position among the candidates (0 = simulated first), if a candidate.
    pub rank: Option<usize>,
    /// The estimation behind `estimate`, for the interval.
    pub estimation: Option<Estimation>,
}

/// The screening of one neighbourhood.
#[derive(Clone, Debug, PartialEq)]
pub struct Screening {
    /// The current machine's own estimate (the gains' reference), under `Ope`.
    pub baseline: Option<f64>,
    /// One per neighbour, in neighbourhood order.
    pub screened: Vec<Screened>,
    /// Candidates (indices into the neighbourhood) in the order they are to be simulated.
    pub order: Vec<usize>,
}

/// The estimator used by `Ope` screening.
pub const METHOD: Estimator = Estimator::BEST;

/// Screens `neighbours` of the machine behind `evidence`: at most `k` candidates; under `Ope`
/// only the promising ones unless `beyond_promising`. Runs on the current rayon pool; the result
/// does not depend on its size.
pub fn screen(
    evidence: &Evidence,
    neighbours: &[Neighbour],
    screen: Screen,
    k: usize,
    beyond_promising: bool,
    seed: u64,
) -> Screening {
    match screen {
        Screen::Random => {
            let mut order: Vec<usize> = (0..neighbours.len()).collect();
            let mut rng = Pcg64::seed_from_u64(seed);
            for i in (1..order.len()).rev() {
                let j = (rng.next_u64() % (i as u64 + 1)) as usize;
                order.swap(i, j);
            }
            order.truncate(k);
            let mut screened = vec![
                Screened {
                    estimate: None,
                    gain: None,
                    rank: None,
                    estimation: None,
                };
                neighbours.len()
            ];
            for (rank, &i) in order.iter().enumerate() {
                screened[i].rank = Some(rank);
            }
            Screening {
                baseline: None,
                screened,
                order,
            }
        }
        Screen::Ope => {
            let own = evaluate(
                evidence,
                &Target::identity(&evidence.behaviour),
                Likelihood::Exact,
            );
            // Without its own estimate the reference is the measured mean (naive).
            let baseline = own.get(METHOD).score.unwrap_or(evidence.mean_score);
            let mut screened: Vec<Screened> = neighbours
                .par_iter()
                .map(|n| {
                    let e = evaluate(evidence, &n.target, Likelihood::Exact);
                    let score = e.get(METHOD).score.map_err(|why| why.to_string());
                    Screened {
                        gain: score.as_ref().ok().map(|s| s - baseline),
                        estimate: Some(score),
                        rank: None,
                        estimation: Some(e),
                    }
                })
                .collect();
            let mut order: Vec<usize> = (0..neighbours.len())
                .filter(|&i| beyond_promising || screened[i].gain.is_some_and(|g| g > 0.0))
                .collect();
            // Best gain first, those without an estimate last; equal gains in neighbourhood order
            // (the sort is stable).
            order.sort_by(|&a, &b| {
                let g = |i: usize| screened[i].gain.unwrap_or(f64::NEG_INFINITY);
                g(b).total_cmp(&g(a))
            });
            order.truncate(k);
            for (rank, &i) in order.iter().enumerate() {
                screened[i].rank = Some(rank);
            }
            Screening {
                baseline: Some(baseline),
                screened,
                order,
            }
        }
    }
}

/// The estimator's bootstrap percentile interval for a screened neighbour, if it has one.
pub fn interval(
    evidence: &Evidence,
    neighbour: &Neighbour,
    screened: &Screened,
    settings: &IntervalSettings,
) -> Option<(f64, f64)> {
    let estimation = screened.estimation.as_ref()?;
    estimation.get(METHOD).score.ok()?;
    let all = intervals(evidence, &neighbour.target, estimation, settings).ok()?;
    let mine = all.into_iter().find(|i| i.method == METHOD)?;
    let b = mine.interval.ok()?;
    Some((b.percentile.lower, b.percentile.upper))
}
