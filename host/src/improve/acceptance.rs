//! Acceptance: a simulated neighbour replaces the current machine when its runs beat the current
//! machine's, by a one-sided Mann–Whitney test at level α (default 0.05).
//!
//! The one-sided p-value is read off the two-sided test of [`crate::stats::mann_whitney`]
//! (exact for small untied samples, normal with tie and continuity corrections otherwise): half
//! the two-sided p when the neighbour's U lies above its mean m·n/2, one minus that half below.

use crate::stats::{mann_whitney, TwoSampleError};

/// The level of the test unless told otherwise.
pub const ALPHA: f64 = 0.05;

/// The verdict on one simulated neighbour.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Verdict {
    /// One-sided p-value of "the neighbour scores higher" (`None`: the test is undefined, e.g.
    /// every run of both tied).
    pub p_value: Option<f64>,
    pub accepted: bool,
}

/// P-value of the one-sided Mann–Whitney test that `x` tends to exceed `y`.
pub fn p_greater(x: &[f64], y: &[f64]) -> Result<f64, TwoSampleError> {
    let t = mann_whitney(x, y)?;
    let centre = x.len() as f64 * y.len() as f64 / 2.0;
    Ok(if t.u > centre {
        t.p_value / 2.0
    } else {
        1.0 - t.p_value / 2.0
    })
}

/// Whether `candidate`'s scores beat `current`'s at level `alpha`.
pub fn verdict(candidate: &[f64], current: &[f64], alpha: f64) -> Verdict {
    let p = p_greater(candidate, current).ok();
    Verdict {
        p_value: p,
        accepted: p.is_some_and(|p| p < alpha),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn one_sided_from_two_sided() {
        let low = [1.0, 2.0, 3.0, 4.0, 5.0];
        let high = [6.0, 7.0, 8.0, 9.0, 10.0];
        // Exact: P(U ≥ 25) = 1 / C(10, 5) = 1/252.
        assert!((p_greater(&high, &low).unwrap() - 1.0 / 252.0).abs() < 1e-12);
        assert!((p_greater(&low, &high).unwrap() - (1.0 - 1.0 / 252.0)).abs() < 1e-12);
        assert!(verdict(&high, &low, ALPHA).accepted);
        assert!(!verdict(&low, &high, ALPHA).accepted);
        let tied = [3.0; 5];
        assert_eq!(verdict(&tied, &tied, ALPHA).p_value, None);
    }
}
