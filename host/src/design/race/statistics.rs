//! The statistics a race eliminates candidates with: within-instance ranks, the Friedman test with
//! Conover's post-hoc comparison, the Wilcoxon signed-rank test for two candidates, and the χ²,
//! Student-t and normal distributions they need.
//!
//! The distributions come from [`crate::stats::special`] (regularized incomplete gamma and beta
//! functions); the tests below pin the values a race relies on against tabulated ones.
//!
//! Everything here works on costs (lower is better), as irace does.

use crate::stats::rank::mid_ranks;
use crate::stats::special::{chi_squared_sf as chi_square_sf, normal_cdf, student_t_quantile};

/// Ranks of `values` (1 = lowest), ties sharing the average of their ranks.
pub(crate) fn ranks(values: &[f64]) -> Vec<f64> {
    mid_ranks(values).0
}

/// Friedman rank sums of the columns of `rows` (one row per instance, one column per
/// candidate, every entry present).
pub(crate) fn rank_sums(rows: &[Vec<f64>]) -> Vec<f64> {
    let k = rows.first().map_or(0, Vec::len);
    let mut sums = vec![0.0; k];
    for row in rows {
        for (s, r) in sums.iter_mut().zip(ranks(row)) {
            *s += r;
        }
    }
    sums
}

/// The result of an elimination test among k candidates.
#[derive(Clone, Debug, PartialEq)]
pub(crate) struct TestOutcome {
    /// Which of the k candidates survive.
    pub survivors: Vec<bool>,
    /// The test's p-value (NaN when it could not be computed, e.g. every row tied).
    pub p_value: f64,
}

/// irace's Friedman step for k ≥ 3 candidates: the Friedman test (with the ties correction of R's
/// `friedman.test`); if significant at `alpha`, Conover's (1999, pp. 369–371) comparison with the
/// best rank sum keeps the candidates whose rank sum differs from the best by at most
/// t_{1−α/2, (n−1)(k−1)} · √(2 (n·A − ΣR²) / ((n−1)(k−1))), A being the sum of squared ranks.
pub(crate) fn friedman(rows: &[Vec<f64>], alpha: f64) -> TestOutcome {
    let n = rows.len() as f64;
    let k = rows.first().map_or(0, Vec::len);
    let kf = k as f64;
    let (ranked, ties): (Vec<Vec<f64>>, Vec<f64>) = rows.iter().map(|r| mid_ranks(r)).unzip();
    let ties: f64 = ties.iter().sum();
    let mut sums = vec![0.0; k];
    for row in &ranked {
        sums.iter_mut().zip(row).for_each(|(s, r)| *s += r);
    }
    let centre = n * (kf + 1.0) / 2.0;
    let spread: f64 = sums.iter().map(|r| (r - centre) * (r - centre)).sum();
    let statistic = 12.0 * spread / (n * kf * (kf + 1.0) - ties / (kf - 1.0));
    let p_value = chi_square_sf(statistic, kf - 1.0);
    let mut survivors = vec![true; k];
    if p_value.is_finite() && p_value < alpha && n > 1.0 {
        let a: f64 = ranked.iter().flatten().map(|r| r * r).sum();
        let sum_r2: f64 = sums.iter().map(|r| r * r).sum();
        let df = (n - 1.0) * (kf - 1.0);
        let t = student_t_quantile(1.0 - alpha / 2.0, df)
            * (2.0 * (n * a - sum_r2).max(0.0) / df).sqrt();
        let mut order: Vec<usize> = (0..k).collect();
        order.sort_by(|&x, &y| sums[x].total_cmp(&sums[y]));
        let best = sums[order[0]];
        // Sorted by rank sum: the first candidate too far from the best ends the survivors.
        let cut = order
            .iter()
            .position(|&j| (sums[j] - best).abs() > t)
            .unwrap_or(k);
        survivors.iter_mut().for_each(|s| *s = false);
        for &j in &order[..cut] {
            survivors[j] = true;
        }
    }
    TestOutcome { survivors, p_value }
}

/// The Hodges–Lehmann estimate of the median of `d`: the median of the Walsh averages.
fn pseudo_median(d: &[f64]) -> f64 {
    let mut walsh = Vec::with_capacity(d.len() * (d.len() + 1) / 2);
    for i in 0..d.len() {
        for j in i..d.len() {
            walsh.push((d[i] + d[j]) / 2.0);
        }
    }
    walsh.sort_by(f64::total_cmp);
    let m = walsh.len();
    if m == 0 {
        0.0
    } else if m % 2 == 1 {
        walsh[m / 2]
    } else {
        (walsh[m / 2 - 1] + walsh[m / 2]) / 2.0
    }
}

/// Two-sided p-value of the Wilcoxon signed-rank statistic `v` (sum of positive ranks) for `n`
/// untied non-zero differences, from its exact distribution.
fn signed_rank_exact(v: f64, n: usize) -> f64 {
    let max = n * (n + 1) / 2;
    // counts[s] = number of sign assignments with positive-rank sum s.
    let mut counts = vec![0f64; max + 1];
    counts[0] = 1.0;
    for r in 1..=n {
        for s in (r..=max).rev() {
            counts[s] += counts[s - r];
        }
    }
    let total = 2f64.powi(n as i32);
    let v = v.round() as usize;
    let below: f64 = counts[..=v].iter().sum::<f64>() / total;
    let above: f64 = counts[v..].iter().sum::<f64>() / total;
    (2.0 * below.min(above)).min(1.0)
}

/// irace's test for exactly two candidates: if one is never worse it wins outright; otherwise
/// the paired Wilcoxon signed-rank test (exact below 50 pairs without ties or zeros, else the
/// normal approximation with continuity and ties corrections, as R's `wilcox.test`), the loser
/// being the one the Hodges–Lehmann estimate of the difference points at.
pub(crate) fn wilcoxon(first: &[f64], second: &[f64], alpha: f64) -> TestOutcome {
    if first.iter().zip(second).all(|(a, b)| a <= b) {
        return TestOutcome {
            survivors: vec![true, false],
            p_value: 0.0,
        };
    }
    if first.iter().zip(second).all(|(a, b)| b <= a) {
        return TestOutcome {
            survivors: vec![false, true],
            p_value: 0.0,
        };
    }
    let d: Vec<f64> = first
        .iter()
        .zip(second)
        .map(|(a, b)| a - b)
        .filter(|x| *x != 0.0)
        .collect();
    let zeros = first.len() != d.len();
    let n = d.len();
    let abs: Vec<f64> = d.iter().map(|x| x.abs()).collect();
    let r = ranks(&abs);
    let v: f64 = d
        .iter()
        .zip(&r)
        .filter(|(x, _)| **x > 0.0)
        .map(|(_, r)| r)
        .sum();
    let mut sorted = abs.clone();
    sorted.sort_by(f64::total_cmp);
    let tied = sorted.windows(2).any(|w| w[0] == w[1]);
    let p_value = if n < 50 && !tied && !zeros {
        signed_rank_exact(v, n)
    } else {
        let nf = n as f64;
        let mut ties = 0.0;
        let mut i = 0;
        while i < sorted.len() {
            let mut j = i;
            while j + 1 < sorted.len() && sorted[j + 1] == sorted[i] {
                j += 1;
            }
            let t = (j - i + 1) as f64;
            ties += t * t * t - t;
            i = j + 1;
        }
        let z = v - nf * (nf + 1.0) / 4.0;
        let sigma = (nf * (nf + 1.0) * (2.0 * nf + 1.0) / 24.0 - ties / 48.0).sqrt();
        let z = (z - 0.5 * z.signum()) / sigma;
        2.0 * normal_cdf(-z.abs())
    };
    let first_is_worse = pseudo_median(&d) > 0.0;
    let survivors = if p_value < alpha {
        vec![!first_is_worse, first_is_worse]
    } else {
        vec![true, true]
    };
    TestOutcome { survivors, p_value }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn distributions_match_tables() {
        // χ² critical values at 0.05: df 1 → 3.841459, df 2 → 5.991465, df 10 → 18.307038,
        // df 100 → 124.342113.
        for (x, df) in [
            (3.841_458_820_694_124, 1.0),
            (5.991_464_547_107_979, 2.0),
            (18.307_038_053_275_146, 10.0),
            (124.342_113_404_284_6, 100.0),
        ] {
            assert!((chi_square_sf(x, df) - 0.05).abs() < 1e-10, "df {df}");
        }
        // t quantiles at 0.975: df 1 → 12.706205, df 10 → 2.228139, df 1000 → 1.962339.
        for (q, df) in [
            (12.706_204_736_174_7, 1.0),
            (2.228_138_851_986_273, 10.0),
            (1.962_339_080_8, 1000.0),
        ] {
            assert!((student_t_quantile(0.975, df) - q).abs() < 1e-8, "df {df}");
        }
        assert!((normal_cdf(1.959_963_984_540_054) - 0.975).abs() < 1e-12);
        assert!((normal_cdf(-1.0) - 0.158_655_253_931_457).abs() < 1e-12);
    }

    #[test]
    fn ranks_average_ties() {
        assert_eq!(ranks(&[3.0, 1.0, 3.0, 2.0]), vec![3.5, 1.0, 3.5, 2.0]);
    }

    #[test]
    fn friedman_matches_r() {
        // Rank sums 7, 9, 14 over 5 instances: χ² = 12·26 / (5·3·4) = 5.2, df 2, p = e^-2.6.
        let rows = vec![
            vec![1.0, 2.0, 3.0],
            vec![2.0, 1.0, 3.0],
            vec![1.0, 3.0, 2.0],
            vec![1.0, 2.0, 3.0],
            vec![2.0, 1.0, 3.0],
        ];
        let out = friedman(&rows, 0.05);
        assert!((out.p_value - (-2.6f64).exp()).abs() < 1e-12);
        assert_eq!(out.survivors, vec![true, true, true]);
    }

    #[test]
    fn friedman_drops_the_clearly_worst() {
        // Candidates 0 and 1 alternate as best, candidate 2 is always worst.
        let rows: Vec<Vec<f64>> = (0..8)
            .map(|i| match i % 2 {
                0 => vec![0.0, 0.05, 10.0],
                _ => vec![0.05, 0.0, 10.0],
            })
            .collect();
        let out = friedman(&rows, 0.05);
        assert!(out.p_value < 0.05);
        assert_eq!(out.survivors, vec![true, true, false]);
    }

    #[test]
    // The data (Hollander & Wolfe's depression scores) contain a measurement of 3.14.
    #[allow(clippy::approx_constant)]
    fn wilcoxon_exact_matches_r() {
        // R: wilcox.test(c(1.83,0.50,1.62,2.48,1.68,1.88,1.55,3.06,1.30),
        //                c(0.878,0.647,0.598,2.05,1.06,1.29,1.06,3.14,1.29), paired = TRUE)
        // V = 40, p-value = 0.03906.
        let x = [1.83, 0.50, 1.62, 2.48, 1.68, 1.88, 1.55, 3.06, 1.30];
        let y = [0.878, 0.647, 0.598, 2.05, 1.06, 1.29, 1.06, 3.14, 1.29];
        let out = wilcoxon(&x, &y, 0.05);
        assert!((out.p_value - 0.039_062_5).abs() < 1e-12, "{}", out.p_value);
        // x costs more: x is dropped.
        assert_eq!(out.survivors, vec![false, true]);
    }
}
