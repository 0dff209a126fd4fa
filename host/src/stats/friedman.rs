//! Friedman's rank-sum test for k treatments measured on n blocks, with the Iman–Davenport F
//! refinement and Nemenyi's critical difference for comparing mean ranks afterwards
//! (Demšar 2006). Used to decide whether estimators differ in accuracy over many machines.

use std::fmt;

use super::rank::mid_ranks;
use super::special::{chi_squared_sf, f_sf, normal_range_quantile};

/// The outcome of [`friedman`].
#[derive(Debug, Clone, PartialEq)]
pub struct Friedman {
    /// Number of blocks n (rows).
    pub blocks: usize,
    /// Number of treatments k (columns).
    pub treatments: usize,
    /// χ² statistic, corrected for ties.
    pub chi_squared: f64,
    /// Degrees of freedom k − 1.
    pub df: usize,
    /// P(χ²_df ≥ chi_squared).
    pub p_value: f64,
    /// Iman–Davenport F; `None` when every block ranks the treatments identically (χ² at its
    /// maximum n(k − 1), F infinite, p = 0).
    pub iman_davenport: Option<FTest>,
    /// Mean rank of each treatment (1 = smallest value).
    pub mean_ranks: Vec<f64>,
}

/// An F statistic with its degrees of freedom and upper-tail p-value.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize)]
pub struct FTest {
    pub f: f64,
    pub df1: f64,
    pub df2: f64,
    pub p_value: f64,
}

/// The `--json` document of `pfsm stats friedman`.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct FriedmanReport {
    /// Rows of the table (blocks, e.g. machines).
    pub blocks: usize,
    /// Columns of the table (treatments, e.g. estimators).
    pub treatments: usize,
    /// Tie-corrected Friedman statistic.
    pub chi_squared: f64,
    /// Its degrees of freedom, treatments − 1.
    pub df: usize,
    /// P(χ² ≥ chi_squared).
    pub p_value: f64,
    /// Iman–Davenport F (`f`, `df1`, `df2`, `p_value`); null when every block ranks the
    /// treatments the same way.
    pub iman_davenport: Option<FTest>,
    /// Mean rank of each treatment by column name (1 = smallest value).
    pub mean_ranks: std::collections::BTreeMap<String, f64>,
    pub nemenyi: NemenyiReport,
}

/// Nemenyi's critical difference at a significance level.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct NemenyiReport {
    pub alpha: f64,
    /// Two mean ranks further apart than this differ significantly; null with fewer than two
    /// treatments or blocks.
    pub critical_difference: Option<f64>,
}

impl FriedmanReport {
    /// The report of `test` on a table with these column names, with the Nemenyi CD at `alpha`.
    pub fn new(test: &Friedman, columns: &[String], alpha: f64) -> Self {
        Self {
            blocks: test.blocks,
            treatments: test.treatments,
            chi_squared: test.chi_squared,
            df: test.df,
            p_value: test.p_value,
            iman_davenport: test.iman_davenport,
            mean_ranks: columns
                .iter()
                .cloned()
                .zip(test.mean_ranks.iter().copied())
                .collect(),
            nemenyi: NemenyiReport {
                alpha,
                critical_difference: nemenyi_critical_difference(
                    test.treatments,
                    test.blocks,
                    alpha,
                ),
            },
        }
    }
}

/// Why a Friedman test cannot be computed.
#[derive(Debug, Clone, PartialEq)]
pub enum FriedmanError {
    /// Fewer than two treatments.
    TooFewTreatments(usize),
    /// No blocks.
    NoBlocks,
    /// A block with a different number of values than the first.
    RaggedBlock {
        block: usize,
        len: usize,
        expected: usize,
    },
    /// A NaN or infinite value.
    NotFinite { block: usize, treatment: usize },
    /// Every block ties all treatments: ranks carry no information.
    AllTied,
}

impl fmt::Display for FriedmanError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Self::TooFewTreatments(k) => {
                write!(f, "the Friedman test needs at least 2 treatments, got {k}")
            }
            Self::NoBlocks => write!(f, "the Friedman test needs at least one block"),
            Self::RaggedBlock {
                block,
                len,
                expected,
            } => write!(
                f,
                "block {} has {len} values, expected {expected}",
                block + 1
            ),
            Self::NotFinite { block, treatment } => write!(
                f,
                "block {}, treatment {}: value is not a finite number",
                block + 1,
                treatment + 1
            ),
            Self::AllTied => write!(
                f,
                "every block ties all treatments: ranks carry no information"
            ),
        }
    }
}

impl std::error::Error for FriedmanError {}

/// Friedman's test on `blocks` (each a row of k treatment values).
///
/// χ² = 12 Σ_j (R_j − n(k+1)/2)² / (n k (k+1) − Σ(t³ − t)/(k − 1)), R_j the rank sum of
/// treatment j, t the sizes of tie groups within blocks; p from the χ² survival function with
/// k − 1 degrees of freedom; Iman–Davenport F = (n − 1)χ² / (n(k − 1) − χ²) on (k − 1,
/// (k − 1)(n − 1)) degrees of freedom. Matches R's `friedman.test`.
pub fn friedman<R: AsRef<[f64]>>(blocks: &[R]) -> Result<Friedman, FriedmanError> {
    let n = blocks.len();
    let first = blocks.first().ok_or(FriedmanError::NoBlocks)?;
    let k = first.as_ref().len();
    if k < 2 {
        return Err(FriedmanError::TooFewTreatments(k));
    }
    let mut rank_sums = vec![0.0; k];
    let mut ties = 0.0;
    for (block, row) in blocks.iter().enumerate() {
        let row = row.as_ref();
        if row.len() != k {
            return Err(FriedmanError::RaggedBlock {
                block,
                len: row.len(),
                expected: k,
            });
        }
        if let Some(treatment) = row.iter().position(|v| !v.is_finite()) {
            return Err(FriedmanError::NotFinite { block, treatment });
        }
        let (ranks, block_ties) = mid_ranks(row);
        for (sum, rank) in rank_sums.iter_mut().zip(&ranks) {
            *sum += rank;
        }
        ties += block_ties;
    }
    let (nf, kf) = (n as f64, k as f64);
    let denominator = nf * kf * (kf + 1.0) - ties / (kf - 1.0);
    // Each fully tied block contributes k³ − k, so the denominator vanishes iff all are tied.
    if denominator <= 0.0 {
        return Err(FriedmanError::AllTied);
    }
    let centre = nf * (kf + 1.0) / 2.0;
    let spread: f64 = rank_sums.iter().map(|r| (r - centre).powi(2)).sum();
    let chi_squared = 12.0 * spread / denominator;
    let df = k - 1;
    let p_value = chi_squared_sf(chi_squared, df as f64);
    let id_denominator = nf * (kf - 1.0) - chi_squared;
    let iman_davenport = (id_denominator > 1e-12 * nf * kf && n > 1).then(|| {
        let f = (nf - 1.0) * chi_squared / id_denominator;
        let (df1, df2) = (kf - 1.0, (kf - 1.0) * (nf - 1.0));
        FTest {
            f,
            df1,
            df2,
            p_value: f_sf(f, df1, df2),
        }
    });
    Ok(Friedman {
        blocks: n,
        treatments: k,
        chi_squared,
        df,
        p_value,
        iman_davenport,
        mean_ranks: rank_sums.iter().map(|r| r / nf).collect(),
    })
}

/// Nemenyi's critical difference: two treatments whose mean ranks differ by at least this much
/// differ significantly at level `alpha`. CD = q_α √(k(k+1)/(6n)) with q_α the upper-α quantile
/// of the range of k standard normals divided by √2 (Demšar 2006, Table 5, which tabulates these
/// q_α for k ≤ 10; computed here for any k).
/// `None` unless k ≥ 2, n ≥ 1 and 0 < α < 1.
pub fn nemenyi_critical_difference(treatments: usize, blocks: usize, alpha: f64) -> Option<f64> {
    if blocks == 0 {
        return None;
    }
    let k = treatments as f64;
    Some(nemenyi_q(treatments, alpha)? * (k * (k + 1.0) / (6.0 * blocks as f64)).sqrt())
}

/// q_α of the Nemenyi test: the studentized range quantile (infinite degrees of freedom) / √2.
/// `None` unless k ≥ 2 and 0 < α < 1.
pub fn nemenyi_q(treatments: usize, alpha: f64) -> Option<f64> {
    (treatments >= 2 && alpha > 0.0 && alpha < 1.0)
        .then(|| normal_range_quantile(alpha, treatments) / std::f64::consts::SQRT_2)
}
