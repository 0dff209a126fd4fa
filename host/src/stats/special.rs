//! The distributions behind the p-values and quantiles, on statrs: the normal, Student t, χ² and
//! F distributions as the tests need them (survival functions, two-sided p-values, quantiles).
//!
//! statrs lacks the studentized range that Nemenyi's critical difference needs; its infinite-df
//! case (the range of k standard normals) is computed here, by numerical integration.

use statrs::distribution::{ChiSquared, ContinuousCDF, FisherSnedecor, Normal, StudentsT};
use statrs::function::gamma::gamma_ur;

/// The standard normal distribution.
fn standard_normal() -> Normal {
    Normal::standard()
}

/// Student's t with `df` degrees of freedom; `None` unless df > 0.
fn students_t(df: f64) -> Option<StudentsT> {
    StudentsT::new(0.0, 1.0, df).ok()
}

/// Standard normal distribution function Φ(z).
///
/// statrs' `Normal::cdf` goes through its `erfc`, accurate to about 1e-11 only; Φ is taken from
/// its regularized incomplete gamma instead: Φ(z) = erfc(−z/√2)/2 and erfc(y) = Q(1/2, y²), y ≥ 0.
pub fn normal_cdf(z: f64) -> f64 {
    if z.is_nan() {
        return f64::NAN;
    }
    if z.is_infinite() {
        return if z > 0.0 { 1.0 } else { 0.0 };
    }
    let y = z / std::f64::consts::SQRT_2;
    if y * y == 0.0 {
        return 0.5;
    }
    let tail = 0.5 * gamma_ur(0.5, y * y);
    if y < 0.0 {
        tail
    } else {
        1.0 - tail
    }
}

/// Standard normal density φ(z).
pub fn normal_pdf(z: f64) -> f64 {
    (-0.5 * z * z).exp() / (2.0 * std::f64::consts::PI).sqrt()
}

/// Standard normal quantile Φ⁻¹(p) for 0 < p < 1 (±∞ at the ends).
pub fn normal_quantile(p: f64) -> f64 {
    if p <= 0.0 {
        return f64::NEG_INFINITY;
    }
    if p >= 1.0 {
        return f64::INFINITY;
    }
    // statrs' inverse, refined by one Halley step on the accurate Φ to full double precision.
    let x = standard_normal().inverse_cdf(p);
    if !x.is_finite() {
        return x;
    }
    let e = normal_cdf(x) - p;
    let u = e * (2.0 * std::f64::consts::PI).sqrt() * (0.5 * x * x).exp();
    x - u / (1.0 + 0.5 * x * u)
}

/// Student t distribution function with `df` degrees of freedom (NaN unless df > 0).
pub fn student_t_cdf(t: f64, df: f64) -> f64 {
    students_t(df).map_or(f64::NAN, |d| d.cdf(t))
}

/// Two-sided p-value of a Student t statistic: P(|T| ≥ |t|).
pub fn student_t_two_sided_p(t: f64, df: f64) -> f64 {
    // 2·P(T ≥ |t|) from the survival function, accurate in the far tail.
    students_t(df).map_or(f64::NAN, |d| (2.0 * d.sf(t.abs())).min(1.0))
}

/// Student t quantile: the t with P(T ≤ t) = p, for 0 < p < 1 and df > 0.
pub fn student_t_quantile(p: f64, df: f64) -> f64 {
    if p <= 0.0 {
        return f64::NEG_INFINITY;
    }
    if p >= 1.0 {
        return f64::INFINITY;
    }
    let Some(d) = students_t(df) else {
        return f64::NAN;
    };
    if p < 0.5 {
        return -student_t_quantile(1.0 - p, df);
    }
    // statrs inverts the incomplete beta to a few ulps short of full precision; Newton steps on
    // the distribution function take the quantile to the last bits tabulated values have.
    let mut t = d.inverse_cdf(p);
    for _ in 0..4 {
        let density = statrs::distribution::Continuous::pdf(&d, t);
        if !(t.is_finite() && density > 0.0) {
            break;
        }
        let step = (d.cdf(t) - p) / density;
        t -= step;
        if step.abs() <= f64::EPSILON * t.abs() {
            break;
        }
    }
    t
}

/// Survival function of the χ² distribution: P(X ≥ x) with `df` degrees of freedom.
pub fn chi_squared_sf(x: f64, df: f64) -> f64 {
    if x <= 0.0 {
        return 1.0;
    }
    if x == f64::INFINITY {
        return 0.0;
    }
    ChiSquared::new(df).map_or(f64::NAN, |d| d.sf(x))
}

/// Survival function of the F distribution: P(X ≥ f) with (d1, d2) degrees of freedom.
pub fn f_sf(f: f64, d1: f64, d2: f64) -> f64 {
    if f <= 0.0 {
        return 1.0;
    }
    if f == f64::INFINITY {
        return 0.0;
    }
    FisherSnedecor::new(d1, d2).map_or(f64::NAN, |d| d.sf(f))
}

/// Distribution function of the range of `k` independent standard normal variables (the
/// studentized range with infinite degrees of freedom):
/// P(R ≤ q) = k ∫ φ(z) [Φ(z) − Φ(z − q)]^(k−1) dz.
pub fn normal_range_cdf(q: f64, k: usize) -> f64 {
    if q <= 0.0 {
        return 0.0;
    }
    // Composite Simpson over the z where the integrand is not negligible (φ(±9) < 1e-17).
    const INTERVALS: usize = 2_000;
    let (low, high) = (-9.0, 9.0 + q);
    let step = (high - low) / INTERVALS as f64;
    let power = (k - 1) as i32;
    let integrand = |z: f64| normal_pdf(z) * (normal_cdf(z) - normal_cdf(z - q)).powi(power);
    let mut sum = integrand(low) + integrand(high);
    for i in 1..INTERVALS {
        let weight = if i % 2 == 1 { 4.0 } else { 2.0 };
        sum += weight * integrand(low + i as f64 * step);
    }
    (k as f64 * sum * step / 3.0).min(1.0)
}

/// Upper-α quantile of the range of `k ≥ 2` standard normal variables, by bisection on
/// [`normal_range_cdf`]; meaningful for α well above the integration error (~1e-12).
pub fn normal_range_quantile(alpha: f64, k: usize) -> f64 {
    let target = 1.0 - alpha;
    let (mut low, mut high) = (0.0, 1.0);
    // The range of k normals exceeds 64 with probability far below any usable α.
    while high < 64.0 && normal_range_cdf(high, k) < target {
        high *= 2.0;
    }
    for _ in 0..50 {
        let mid = 0.5 * (low + high);
        if normal_range_cdf(mid, k) < target {
            low = mid;
        } else {
            high = mid;
        }
    }
    0.5 * (low + high)
}

#[cfg(test)]
mod tests {
    use std::f64::consts::{PI, SQRT_2};

    use statrs::function::beta::beta_reg as beta_inc;
    use statrs::function::gamma::{gamma_lr as gamma_p, gamma_ur as gamma_q, ln_gamma};

    use super::*;

    fn close(a: f64, b: f64, tolerance: f64) -> bool {
        (a - b).abs() <= tolerance * b.abs().max(1e-300)
    }

    #[test]
    fn ln_gamma_matches_factorials() {
        let mut factorial = 1.0_f64;
        for n in 1..30 {
            let (got, want) = (ln_gamma(n as f64), factorial.ln());
            assert!(
                (got - want).abs() <= 1e-13 * want.max(1.0),
                "n = {n}: {got} vs {want}"
            );
            factorial *= n as f64;
        }
        assert!(close(ln_gamma(0.5), PI.sqrt().ln(), 1e-14));
    }

    #[test]
    fn incomplete_gamma_matches_poisson_sums() {
        // Q(n, x) = e^(−x) Σ_{k<n} x^k / k! for integer n.
        for &x in &[0.1_f64, 1.0, 3.5, 10.0, 40.0, 100.0] {
            for n in 1..20 {
                let mut term = (-x).exp();
                let mut sum = 0.0;
                for k in 0..n {
                    if k > 0 {
                        term *= x / k as f64;
                    }
                    sum += term;
                }
                let q = gamma_q(n as f64, x);
                assert!(
                    (q - sum).abs() < 1e-13 || close(q, sum, 1e-11),
                    "Q({n}, {x}) = {q}, expected {sum}"
                );
                assert!(((gamma_p(n as f64, x) + q) - 1.0).abs() < 1e-14);
            }
        }
    }

    #[test]
    fn chi_squared_two_degrees_is_exponential() {
        for &x in &[0.0, 0.5, 2.0, 11.142_857, 50.0, 600.0] {
            assert!(
                close(chi_squared_sf(x, 2.0), (-x / 2.0).exp(), 1e-12),
                "x = {x}"
            );
        }
    }

    #[test]
    fn incomplete_beta_matches_closed_forms() {
        for &x in &[0.01, 0.2, 0.5, 0.77, 0.999] {
            for &a in &[0.5, 1.0, 2.5, 7.0] {
                assert!(close(beta_inc(a, 1.0, x), x.powf(a), 1e-12));
                assert!(close(beta_inc(1.0, a, x), 1.0 - (1.0 - x).powf(a), 1e-12));
            }
            // I_x(2, 2) = 3x² − 2x³.
            assert!(close(
                beta_inc(2.0, 2.0, x),
                3.0 * x * x - 2.0 * x * x * x,
                1e-12
            ));
        }
    }

    #[test]
    fn student_t_matches_cauchy_and_two_degrees() {
        for &t in &[-30.0_f64, -2.0, -0.3, 0.0, 0.7, 4.0, 100.0] {
            let cauchy = 0.5 + t.atan() / PI;
            assert!(close(student_t_cdf(t, 1.0), cauchy, 1e-12), "t = {t}");
            let two = 0.5 + t / (2.0 * (2.0 + t * t).sqrt());
            assert!(close(student_t_cdf(t, 2.0), two, 1e-12), "t = {t}");
        }
        for &p in &[0.6, 0.9, 0.975, 0.999] {
            assert!(close(
                student_t_quantile(p, 1.0),
                (PI * (p - 0.5)).tan(),
                1e-12
            ));
        }
        // Tabulated: t(0.975; 10) = 2.228138851986, t(0.995; 4) = 4.604094871.
        assert!(close(
            student_t_quantile(0.975, 10.0),
            2.228_138_851_986,
            1e-11
        ));
        assert!(close(
            student_t_quantile(0.995, 4.0),
            4.604_094_871_415_897,
            1e-10
        ));
        assert!(close(
            student_t_quantile(0.025, 10.0),
            -2.228_138_851_986,
            1e-11
        ));
    }

    #[test]
    fn normal_quantile_inverts_cdf() {
        assert!(close(normal_quantile(0.975), 1.959_963_984_540_054, 1e-14));
        assert!(close(normal_quantile(0.5).abs() + 1.0, 1.0, 1e-15));
        for &p in &[1e-12, 1e-5, 0.01, 0.3, 0.7, 0.99, 1.0 - 1e-9] {
            assert!(close(normal_cdf(normal_quantile(p)), p, 1e-10), "p = {p}");
        }
        assert!(close(normal_cdf(-1.0), 0.158_655_253_931_457_05, 1e-13));
    }

    #[test]
    fn f_survival_matches_t_squared() {
        // F(1, d) = T(d)²: P(F ≥ t²) = P(|T| ≥ t).
        for &t in &[0.5, 1.5, 3.0] {
            for &d in &[3.0, 12.0, 40.0] {
                assert!(close(
                    f_sf(t * t, 1.0, d),
                    student_t_two_sided_p(t, d),
                    1e-12
                ));
            }
        }
    }

    #[test]
    fn tails_and_edges_do_not_panic() {
        assert_eq!(normal_cdf(0.0), 0.5);
        assert_eq!(normal_cdf(1e-200), 0.5);
        assert_eq!(
            (normal_cdf(f64::INFINITY), normal_cdf(f64::NEG_INFINITY)),
            (1.0, 0.0)
        );
        assert_eq!(chi_squared_sf(f64::INFINITY, 3.0), 0.0);
        assert_eq!(f_sf(f64::INFINITY, 2.0, 5.0), 0.0);
        assert!(student_t_cdf(1.0, 0.0).is_nan());
        assert!(normal_cdf(f64::NAN).is_nan());
    }

    #[test]
    fn range_quantiles_match_demsars_nemenyi_table() {
        // Demšar (2006), Table 5(a): q_0.05 / √2 for k = 2..10 classifiers.
        let table = [
            1.960, 2.343, 2.569, 2.728, 2.850, 2.949, 3.031, 3.102, 3.164,
        ];
        for (k, want) in (2..).zip(table) {
            let got = normal_range_quantile(0.05, k) / SQRT_2;
            assert!((got - want).abs() < 1e-3, "k = {k}: {got} vs {want}");
        }
    }

    #[test]
    fn range_of_two_normals_is_a_scaled_normal() {
        // R = |X1 − X2| ~ √2 |N(0,1)|: its 5% quantile is √2 · 1.959964.
        let q = normal_range_quantile(0.05, 2);
        assert!(close(q, SQRT_2 * 1.959_963_984_540_054, 1e-9), "q = {q}");
    }
}
