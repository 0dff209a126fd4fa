//! A double with an unbounded exponent: the analyzer keeps its parameter-change weights in
//! gmpy2 `mpfr` numbers at the default 53-bit precision, so products of a thousand ratios
//! neither overflow nor underflow, yet every operation rounds as a double does.

/// `mantissa · 2^exponent`, the mantissa 0, non-finite, or in [0.5, 1) in magnitude.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Wide {
    mantissa: f64,
    exponent: i64,
}

/// `x = m · 2^e` with 0.5 ≤ |m| < 1 (x finite and non-zero).
fn split(x: f64) -> (f64, i64) {
    if x == 0.0 || !x.is_finite() {
        return (x, 0);
    }
    let (x, bias) = if x.abs() < f64::MIN_POSITIVE {
        (x * 2f64.powi(64), -64)
    } else {
        (x, 0)
    };
    let bits = x.to_bits();
    let biased = ((bits >> 52) & 0x7ff) as i64;
    let m = f64::from_bits((bits & !(0x7ff << 52)) | (1022 << 52));
    (m, biased - 1022 + bias)
}

/// `x · 2^k`, exact unless the result leaves the double range.
fn scale(mut x: f64, mut k: i64) -> f64 {
    while k != 0 && x != 0.0 && x.is_finite() {
        let step = k.clamp(-1000, 1000);
        x *= f64::from_bits(((step + 1023) as u64) << 52);
        k -= step;
    }
    x
}

impl Wide {
    pub const ZERO: Wide = Wide {
        mantissa: 0.0,
        exponent: 0,
    };

    fn normal(mantissa: f64, exponent: i64) -> Wide {
        let (m, e) = split(mantissa);
        Wide {
            mantissa: m,
            exponent: if m == 0.0 || !m.is_finite() {
                0
            } else {
                exponent + e
            },
        }
    }

    pub fn from_f64(x: f64) -> Wide {
        Wide::normal(x, 0)
    }

    /// The nearest double (±∞ or 0 beyond its range).
    pub fn to_f64(self) -> f64 {
        scale(self.mantissa, self.exponent)
    }

    fn times(self, other: Wide) -> Wide {
        Wide::normal(
            self.mantissa * other.mantissa,
            self.exponent + other.exponent,
        )
    }

    fn over(self, other: Wide) -> Wide {
        Wide::normal(
            self.mantissa / other.mantissa,
            self.exponent - other.exponent,
        )
    }

    /// The correctly rounded sum: the smaller operand, aligned to the larger, is exact unless it
    /// lies far below half an ulp of the larger, where it cannot change the result.
    fn plus(self, other: Wide) -> Wide {
        if self.mantissa == 0.0 {
            return other;
        }
        if other.mantissa == 0.0 {
            return self;
        }
        if !self.mantissa.is_finite() || !other.mantissa.is_finite() {
            return Wide::from_f64(self.mantissa + other.mantissa);
        }
        let (big, small) = if self.exponent >= other.exponent {
            (self, other)
        } else {
            (other, self)
        };
        let d = (small.exponent - big.exponent).max(-1100);
        Wide::normal(big.mantissa + scale(small.mantissa, d), big.exponent)
    }

    pub fn is_zero(self) -> bool {
        self.mantissa == 0.0
    }
}

impl std::ops::Mul for Wide {
    type Output = Wide;
    fn mul(self, other: Wide) -> Wide {
        self.times(other)
    }
}

impl std::ops::Div for Wide {
    type Output = Wide;
    fn div(self, other: Wide) -> Wide {
        self.over(other)
    }
}

impl std::ops::Add for Wide {
    type Output = Wide;
    fn add(self, other: Wide) -> Wide {
        self.plus(other)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn rounds_as_doubles_do_within_their_range() {
        let xs = [0.54, 0.74, 1.0 / 3.0, 7.25e-3, 123.456, 1e-310, 3e300];
        for &a in &xs {
            for &b in &xs {
                let (wa, wb) = (Wide::from_f64(a), Wide::from_f64(b));
                for (w, x) in [(wa * wb, a * b), (wa / wb, a / b), (wa + wb, a + b)] {
                    if x.is_finite() && x.abs() >= f64::MIN_POSITIVE {
                        assert_eq!(w.to_f64(), x, "{a} {b}");
                    }
                }
            }
        }
    }

    #[test]
    fn keeps_what_a_double_loses() {
        let mut w = Wide::from_f64(1.0);
        for _ in 0..2000 {
            w = w * Wide::from_f64(1e10);
        }
        for _ in 0..2000 {
            w = w / Wide::from_f64(1e10);
        }
        assert!((w.to_f64() - 1.0).abs() < 1e-9);
        assert_eq!(
            (Wide::from_f64(1e300) * Wide::from_f64(1e300)).to_f64(),
            f64::INFINITY
        );
    }
}
