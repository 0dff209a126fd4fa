//! Sample quantiles, as R's default (type 7) computes them: the bootstrap's percentile intervals
//! and the box plots' quartiles agree with R.

/// Quantile `p` ∈ [0, 1] (clamped) of a non-empty ascending sample, by linear interpolation
/// between order statistics (R's type 7).
pub fn quantile(sorted: &[f64], p: f64) -> f64 {
    let position = p.clamp(0.0, 1.0) * (sorted.len() - 1) as f64;
    let low = position.floor() as usize;
    let high = (low + 1).min(sorted.len() - 1);
    let fraction = position - low as f64;
    sorted[low] + fraction * (sorted[high] - sorted[low])
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn interpolates_like_r_type_7() {
        // R: quantile(c(1, 2, 4, 8), c(0, 0.25, 0.5, 0.9, 1)) = 1, 1.75, 3, 6.8, 8.
        let v = [1.0, 2.0, 4.0, 8.0];
        assert_eq!(quantile(&v, 0.0), 1.0);
        assert_eq!(quantile(&v, 0.25), 1.75);
        assert_eq!(quantile(&v, 0.5), 3.0);
        assert!((quantile(&v, 0.9) - 6.8).abs() < 1e-12);
        assert_eq!(quantile(&v, 1.0), 8.0);
        assert_eq!(quantile(&v, 1.5), 8.0);
        assert_eq!(quantile(&[5.0], 0.3), 5.0);
    }
}
