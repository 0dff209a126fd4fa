//! Bootstrap confidence intervals over groups: whole groups (e.g. the runs of an experiment,
//! whose robots are not independent of each other) are resampled with replacement, and the
//! statistic is recomputed on each resample. Percentile and BCa (Efron 1987) intervals; seeded,
//! so the same seed gives the same interval.

use std::fmt;

use rand_core::{RngCore, SeedableRng};
use rand_pcg::Pcg64;

use super::interval::{check_level, Interval};
use super::quantile::quantile;
use super::special::{normal_cdf, normal_quantile};

/// How to bootstrap.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Bootstrap {
    /// Number of resamples B.
    pub resamples: usize,
    /// Confidence level, e.g. 0.95.
    pub level: f64,
    /// Seed of the resampling generator (PCG64).
    pub seed: u64,
}

/// Bootstrap intervals around a statistic.
#[derive(Debug, Clone, PartialEq)]
pub struct BootstrapIntervals {
    /// The statistic on the original sample.
    pub estimate: f64,
    /// Percentile interval.
    pub percentile: Interval,
    /// Bias-corrected and accelerated interval; `None` when the bias correction is infinite
    /// (the estimate lies outside the resampled values) or the acceleration is undefined.
    pub bca: Option<Interval>,
    /// Resamples on which the statistic was defined (the intervals use only these).
    pub defined: usize,
    /// Resamples drawn.
    pub resamples: usize,
}

/// Why a bootstrap cannot be computed.
#[derive(Debug, Clone, PartialEq)]
pub enum BootstrapError {
    /// Fewer than two groups: nothing to resample.
    TooFewGroups(usize),
    /// No resamples requested.
    NoResamples,
    /// Bad confidence level.
    Level(f64),
    /// The statistic is undefined on the original sample.
    UndefinedEstimate,
    /// The statistic was undefined on every resample.
    NoDefinedResample,
}

impl fmt::Display for BootstrapError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Self::TooFewGroups(n) => write!(f, "the bootstrap needs at least 2 groups, got {n}"),
            Self::NoResamples => write!(f, "the bootstrap needs at least one resample"),
            Self::Level(level) => write!(f, "confidence level {level} is not between 0 and 1"),
            Self::UndefinedEstimate => write!(f, "the statistic is undefined on the sample"),
            Self::NoDefinedResample => write!(f, "the statistic is undefined on every resample"),
        }
    }
}

impl std::error::Error for BootstrapError {}

/// Bootstraps `statistic` over `groups` groups.
///
/// `statistic` receives the indices of the groups making up a sample — each resample draws
/// `groups` indices with replacement, the jackknife (for BCa's acceleration) leaves one out —
/// and returns `None` where the statistic is undefined on that sample.
pub fn bootstrap<F>(
    groups: usize,
    mut statistic: F,
    config: &Bootstrap,
) -> Result<BootstrapIntervals, BootstrapError>
where
    F: FnMut(&[usize]) -> Option<f64>,
{
    if groups < 2 {
        return Err(BootstrapError::TooFewGroups(groups));
    }
    if config.resamples == 0 {
        return Err(BootstrapError::NoResamples);
    }
    if check_level(config.level).is_err() {
        return Err(BootstrapError::Level(config.level));
    }
    let all: Vec<usize> = (0..groups).collect();
    let estimate = statistic(&all).ok_or(BootstrapError::UndefinedEstimate)?;

    let mut rng = Pcg64::seed_from_u64(config.seed);
    let mut sample = vec![0; groups];
    let mut values = Vec::with_capacity(config.resamples);
    for _ in 0..config.resamples {
        for slot in sample.iter_mut() {
            *slot = uniform_below(&mut rng, groups);
        }
        if let Some(value) = statistic(&sample) {
            values.push(value);
        }
    }
    if values.is_empty() {
        return Err(BootstrapError::NoDefinedResample);
    }
    values.sort_by(f64::total_cmp);

    let alpha = (1.0 - config.level) / 2.0;
    let percentile = Interval {
        lower: quantile(&values, alpha),
        upper: quantile(&values, 1.0 - alpha),
    };

    let mut jackknife = Vec::with_capacity(groups);
    let mut rest = Vec::with_capacity(groups - 1);
    for left_out in 0..groups {
        rest.clear();
        rest.extend((0..groups).filter(|&g| g != left_out));
        if let Some(value) = statistic(&rest) {
            jackknife.push(value);
        }
    }
    let bca = bca_interval(&values, estimate, &jackknife, alpha);

    Ok(BootstrapIntervals {
        estimate,
        percentile,
        bca,
        defined: values.len(),
        resamples: config.resamples,
    })
}

/// Bootstraps `k` statistics at once over `groups` groups: every statistic sees the same
/// resamples (so their intervals are comparable) and the resampling is done once. Resamples
/// are drawn in order from the seed and evaluated in parallel, so the result does not depend on
/// the number of threads.
///
/// `statistic` receives the group indices of a sample and fills `out` (length `k`) with each
/// statistic's value, `None` where it is undefined on that sample. The result holds one entry
/// per statistic; a statistic undefined on the whole sample gets
/// [`BootstrapError::UndefinedEstimate`].
pub fn bootstrap_many<F>(
    groups: usize,
    k: usize,
    statistic: F,
    config: &Bootstrap,
) -> Result<Vec<Result<BootstrapIntervals, BootstrapError>>, BootstrapError>
where
    F: Fn(&[usize], &mut [Option<f64>]) + Sync,
{
    use rayon::prelude::*;

    if groups < 2 {
        return Err(BootstrapError::TooFewGroups(groups));
    }
    if config.resamples == 0 {
        return Err(BootstrapError::NoResamples);
    }
    if check_level(config.level).is_err() {
        return Err(BootstrapError::Level(config.level));
    }
    let evaluate = |sample: &[usize]| {
        let mut out = vec![None; k];
        statistic(sample, &mut out);
        out
    };
    let all: Vec<usize> = (0..groups).collect();
    let estimates = evaluate(&all);

    let mut rng = Pcg64::seed_from_u64(config.seed);
    let samples: Vec<Vec<usize>> = (0..config.resamples)
        .map(|_| {
            (0..groups)
                .map(|_| uniform_below(&mut rng, groups))
                .collect()
        })
        .collect();
    let jackknife_samples: Vec<Vec<usize>> = (0..groups)
        .map(|left_out| (0..groups).filter(|&g| g != left_out).collect())
        .collect();
    let resampled: Vec<Vec<Option<f64>>> = samples.par_iter().map(|s| evaluate(s)).collect();
    let jackknifed: Vec<Vec<Option<f64>>> =
        jackknife_samples.par_iter().map(|s| evaluate(s)).collect();
    let column = |rows: &[Vec<Option<f64>>], i: usize| -> Vec<f64> {
        rows.iter()
            .filter_map(|row| row[i].filter(|v| v.is_finite()))
            .collect()
    };
    let alpha = (1.0 - config.level) / 2.0;
    Ok((0..k)
        .map(|i| {
            let estimate = estimates[i]
                .filter(|v| v.is_finite())
                .ok_or(BootstrapError::UndefinedEstimate)?;
            let mut values = column(&resampled, i);
            if values.is_empty() {
                return Err(BootstrapError::NoDefinedResample);
            }
            values.sort_by(f64::total_cmp);
            let percentile = Interval {
                lower: quantile(&values, alpha),
                upper: quantile(&values, 1.0 - alpha),
            };
            let jackknife = column(&jackknifed, i);
            Ok(BootstrapIntervals {
                estimate,
                percentile,
                bca: bca_interval(&values, estimate, &jackknife, alpha),
                defined: values.len(),
                resamples: config.resamples,
            })
        })
        .collect())
}

/// BCa: percentile interval at levels Φ(z₀ + (z₀ + z)/(1 − a(z₀ + z))) for z = z_α, z_{1−α},
/// with bias correction z₀ from the share of resamples below the estimate and acceleration a
/// from the jackknife skewness.
fn bca_interval(sorted: &[f64], estimate: f64, jackknife: &[f64], alpha: f64) -> Option<Interval> {
    let below = sorted.iter().filter(|&&v| v < estimate).count() as f64;
    let equal = sorted.iter().filter(|&&v| v == estimate).count() as f64;
    let share = (below + 0.5 * equal) / sorted.len() as f64;
    if share <= 0.0 || share >= 1.0 {
        return None;
    }
    let z0 = normal_quantile(share);
    let acceleration = acceleration(jackknife)?;
    let level = |z: f64| {
        let shifted = z0 + z;
        let denominator = 1.0 - acceleration * shifted;
        (denominator > 0.0).then(|| normal_cdf(z0 + shifted / denominator))
    };
    let low = level(normal_quantile(alpha))?;
    let high = level(normal_quantile(1.0 - alpha))?;
    Some(Interval {
        lower: quantile(sorted, low),
        upper: quantile(sorted, high),
    })
}

/// Jackknife acceleration a = Σ d³ / (6 (Σ d²)^{3/2}), d = mean − θ₍ᵢ₎; 0 when the jackknife
/// values do not vary, `None` with fewer than two of them.
fn acceleration(jackknife: &[f64]) -> Option<f64> {
    if jackknife.len() < 2 {
        return None;
    }
    let mean = jackknife.iter().sum::<f64>() / jackknife.len() as f64;
    let (mut squares, mut cubes) = (0.0, 0.0);
    for value in jackknife {
        let d = mean - value;
        squares += d * d;
        cubes += d * d * d;
    }
    Some(if squares > 0.0 {
        cubes / (6.0 * squares.powf(1.5))
    } else {
        0.0
    })
}

/// Uniform integer in 0..n without modulo bias (rejection of the incomplete top block).
fn uniform_below(rng: &mut Pcg64, n: usize) -> usize {
    let n = n as u64;
    let zone = u64::MAX - u64::MAX % n;
    loop {
        let x = rng.next_u64();
        if x < zone {
            return (x % n) as usize;
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn acceleration_of_a_skewed_jackknife() {
        // d = mean − θ = (1, 1, −2) for θ = (0, 0, 3): Σd³ = −6, Σd² = 6.
        let a = acceleration(&[0.0, 0.0, 3.0]).unwrap();
        assert!((a - (-6.0 / (6.0 * 6.0_f64.powf(1.5)))).abs() < 1e-15);
        assert_eq!(acceleration(&[2.0, 2.0]), Some(0.0));
        assert_eq!(acceleration(&[2.0]), None);
    }

    #[test]
    fn uniform_below_covers_its_range() {
        let mut rng = Pcg64::seed_from_u64(7);
        let mut seen = [0usize; 5];
        for _ in 0..5_000 {
            seen[uniform_below(&mut rng, 5)] += 1;
        }
        assert!(seen.iter().all(|&c| (800..1200).contains(&c)), "{seen:?}");
    }
}
