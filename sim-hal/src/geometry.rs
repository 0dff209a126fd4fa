//! Plane geometry the arena, the floor and the sensors share: vectors, rays against discs and boxes.
//!
//! Ray queries follow the ARGoS 2-D engine (Chipmunk): a ray reports the point where it *enters* a
//! shape; a ray that starts inside a shape does not see it.

pub use pfsm_firmware::vector::{Plane, Vector2};

/// A point or displacement in the arena plane, metres: the firmware's vector type (nalgebra's
/// `Vector2<f32>`), so that the simulator and the controller share one.
pub type Vec2 = Vector2;

/// What the arena needs beyond [`Plane`]. With nalgebra's own operations (`+`, `-`, `* k`, `dot`,
/// `perp`, `norm`, `norm_squared`) in place of the hand-written vector, 4 firmware-in-the-loop
/// runs of the swarm bench count 2.9% more instructions (378.2 M → 389.3 M, callgrind), within the
/// 3% allowed; the hand kernels below (`sin_cos`, `atan2`, `bearings`) stay, as nalgebra has no
/// counterpart as cheap (see `docs/simulator.md`).
pub trait ArenaVector {
    /// Unit vector at `angle` radians counter-clockwise from +x, with std's `sin_cos` (the
    /// simulator's placement and headings, not the firmware's libm trigonometry).
    fn from_angle(angle: f32) -> Self;

    /// Both components finite.
    fn is_finite(&self) -> bool;
}

impl ArenaVector for Vec2 {
    #[inline]
    fn from_angle(angle: f32) -> Vec2 {
        let (s, c) = angle.sin_cos();
        Vec2::new(c, s)
    }

    #[inline]
    fn is_finite(&self) -> bool {
        self.x.is_finite() && self.y.is_finite()
    }
}

/// Wraps an angle into (−π, π].
pub fn normalize_angle(angle: f32) -> f32 {
    use core::f32::consts::PI;
    // Sums of two normalised angles need one or two corrections; anything else takes the remainder.
    let mut a = if angle.abs() <= 3.0 * PI {
        angle
    } else {
        angle % (2.0 * PI)
    };
    while a <= -PI {
        a += 2.0 * PI;
    }
    while a > PI {
        a -= 2.0 * PI;
    }
    a
}

/// `(sin x, cos x)`; for |x| ≤ 1 (a robot's turn in one step) by their Taylor series to x¹¹ (exact
/// to 2·10⁻⁹, no call into the C library), beyond by `f32::sin_cos`.
#[inline]
pub fn sin_cos(x: f32) -> (f32, f32) {
    if x.abs() > 1.0 {
        return x.sin_cos();
    }
    // Taylor coefficients: (−1)ᵏ/(2k+1)! and (−1)ᵏ/(2k)!.
    const S: [f32; 5] = [
        -1.0 / 6.0,
        1.0 / 120.0,
        -1.0 / 5040.0,
        1.0 / 362_880.0,
        -1.0 / 39_916_800.0,
    ];
    const C: [f32; 5] = [
        -1.0 / 2.0,
        1.0 / 24.0,
        -1.0 / 720.0,
        1.0 / 40_320.0,
        -1.0 / 3_628_800.0,
    ];
    let x2 = x * x;
    let horner =
        |k: &[f32; 5]| 1.0 + x2 * (k[0] + x2 * (k[1] + x2 * (k[2] + x2 * (k[3] + x2 * k[4]))));
    let (sin, cos) = (x * horner(&S), horner(&C));
    (sin, cos)
}

/// The angle of `(x, y)` in (−π, π], as `f32::atan2` but within 3·10⁻⁷ rad and without a call into
/// the C library or a data-dependent branch: the sensors take one per robot and message each step,
/// and which octant a bearing falls in is a coin flip for the branch predictor. `(0, 0)` gives 0.
///
/// atan t = t·P(t²) on [0, 1], P the degree-9 Chebyshev fit of atan(√s)/√s on [0, 1] (error
/// 1.5·10⁻⁹, computed for this function); the octant is restored by selects.
#[inline]
pub fn atan2(y: f32, x: f32) -> f32 {
    use core::f32::consts::{FRAC_PI_2, PI};
    // The fit's coefficients rounded to f32 (highest power first).
    const P: [f32; 10] = [
        -0.001_701_170_1,
        0.010_487_65,
        -0.030_351_864,
        0.057_089_556,
        -0.083_497_25,
        0.109_323_41,
        -0.142_600_16,
        0.199_980_75,
        -0.333_332_78,
        1.0,
    ];
    let (ax, ay) = (x.abs(), y.abs());
    let (small, large) = (ax.min(ay), ax.max(ay));
    let t = small / large;
    let s = t * t;
    let mut angle = t * P.iter().fold(0.0, |acc, &c| acc * s + c);
    angle = if ay > ax { FRAC_PI_2 - angle } else { angle };
    angle = if x < 0.0 { PI - angle } else { angle };
    angle *= if y < 0.0 { -1.0 } else { 1.0 };
    // (0, 0) made 0/0 above; a select, not an early return, so that loops over many vectors
    // vectorise.
    if large == 0.0 {
        0.0
    } else {
        angle
    }
}

/// `normalize_angle(atan2(y, x) − heading)` for a heading in (−π, π]: the bearing of `(x, y)` seen
/// from a robot with that heading. The difference lies in [−2π, 2π], where one exact correction
/// (Sterbenz) gives the same number as [`normalize_angle`], without its loops.
#[inline]
pub fn bearing(y: f32, x: f32, heading: f32) -> f32 {
    use core::f32::consts::{PI, TAU};
    let a = atan2(y, x) - heading;
    let a = if a <= -PI { a + TAU } else { a };
    if a > PI {
        a - TAU
    } else {
        a
    }
}

/// [`bearing`] of many vectors at once: `out[i] = bearing(ys[i], xs[i], headings[i])`. Written
/// as a plain loop over slices so that it vectorises (the same operations per element, so the same
/// numbers).
pub fn bearings(ys: &[f32], xs: &[f32], headings: &[f32], out: &mut [f32]) {
    let n = out.len().min(ys.len()).min(xs.len()).min(headings.len());
    let (ys, xs, headings, out) = (&ys[..n], &xs[..n], &headings[..n], &mut out[..n]);
    for i in 0..n {
        out[i] = bearing(ys[i], xs[i], headings[i]);
    }
}

/// Fraction `t ∈ [0, 1]` of the segment `start → start + delta` where it enters the disc, if it does.
pub fn segment_enters_disc(start: Vec2, delta: Vec2, centre: Vec2, radius: f32) -> Option<f32> {
    let f = start - centre;
    let c = f.norm_squared() - radius * radius;
    if c < 0.0 {
        return None; // starts inside: the engine does not report the shape
    }
    let a = delta.norm_squared();
    let b = f.dot(&delta);
    if b >= 0.0 || a == 0.0 {
        return None; // pointing away
    }
    let disc = b * b - a * c;
    if disc < 0.0 {
        return None;
    }
    let t = (-b - disc.sqrt()) / a;
    (t <= 1.0).then_some(t.max(0.0))
}

/// A rectangle of the plane, as ARGoS builds a wall from a box: centre, unit axis `normal` (the
/// thickness direction) and half extents along `normal` and along its left perpendicular.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Rect {
    pub centre: Vec2,
    pub normal: Vec2,
    pub half_thickness: f32,
    pub half_length: f32,
}

impl Rect {
    fn tangent(&self) -> Vec2 {
        Vec2::new(-self.normal.y, self.normal.x)
    }

    fn local(&self, p: Vec2) -> Vec2 {
        let d = p - self.centre;
        Vec2::new(d.dot(&self.normal), d.dot(&self.tangent()))
    }

    /// Closest point of the rectangle (boundary or inside) to `p`.
    pub fn closest_point(&self, p: Vec2) -> Vec2 {
        let l = self.local(p);
        let u = l.x.clamp(-self.half_thickness, self.half_thickness);
        let v = l.y.clamp(-self.half_length, self.half_length);
        self.centre + self.normal * u + self.tangent() * v
    }

    /// Distance from `p` to the rectangle (0 inside).
    pub fn distance(&self, p: Vec2) -> f32 {
        (p - self.closest_point(p)).norm()
    }

    /// Fraction `t ∈ [0, 1]` of the segment `start → start + delta` where it enters the rectangle.
    pub fn segment_enters(&self, start: Vec2, delta: Vec2) -> Option<f32> {
        let o = self.local(start);
        let d = Vec2::new(delta.dot(&self.normal), delta.dot(&self.tangent()));
        let mut t_in = f32::NEG_INFINITY;
        let mut t_out = f32::INFINITY;
        for (o, d, h) in [
            (o.x, d.x, self.half_thickness),
            (o.y, d.y, self.half_length),
        ] {
            if d == 0.0 {
                if o < -h || o > h {
                    return None;
                }
            } else {
                let inv = 1.0 / d;
                let (a, b) = ((-h - o) * inv, (h - o) * inv);
                let (lo, hi) = if a < b { (a, b) } else { (b, a) };
                t_in = t_in.max(lo);
                t_out = t_out.min(hi);
            }
        }
        (t_in <= t_out && (0.0..=1.0).contains(&t_in)).then_some(t_in)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn disc_entry_and_misses() {
        let c = Vec2::new(1.0, 0.0);
        let t = segment_enters_disc(Vec2::new(0.0, 0.0), Vec2::new(2.0, 0.0), c, 0.5).unwrap();
        assert!((t - 0.25).abs() < 1e-6);
        assert!(segment_enters_disc(Vec2::new(0.0, 0.0), Vec2::new(0.4, 0.0), c, 0.5).is_none());
        assert!(segment_enters_disc(Vec2::new(0.0, 0.0), Vec2::new(-2.0, 0.0), c, 0.5).is_none());
        assert!(segment_enters_disc(Vec2::new(0.0, 1.0), Vec2::new(2.0, 0.0), c, 0.5).is_none());
        // Starting inside: not seen.
        assert!(segment_enters_disc(c, Vec2::new(2.0, 0.0), c, 0.5).is_none());
    }

    #[test]
    fn rect_entry_distance_and_inside_start() {
        let r = Rect {
            centre: Vec2::new(1.0, 0.0),
            normal: Vec2::new(1.0, 0.0),
            half_thickness: 0.005,
            half_length: 0.33,
        };
        let t = r
            .segment_enters(Vec2::new(0.9, 0.1), Vec2::new(0.2, 0.0))
            .unwrap();
        assert!((t - 0.475).abs() < 1e-5, "{t}");
        assert!(r
            .segment_enters(Vec2::new(0.9, 0.5), Vec2::new(0.2, 0.0))
            .is_none());
        assert!(r
            .segment_enters(Vec2::new(1.0, 0.0), Vec2::new(0.2, 0.0))
            .is_none());
        assert!((r.distance(Vec2::new(0.9, 0.0)) - 0.095).abs() < 1e-6);
        assert!((r.distance(Vec2::new(1.0, 0.43)) - 0.1).abs() < 1e-6);
    }

    #[test]
    fn sin_cos_matches_the_library() {
        for i in -3000..=3000 {
            let x = i as f32 * 1e-3;
            let (s, c) = sin_cos(x);
            let (es, ec) = (x as f64).sin_cos();
            assert!(
                (s as f64 - es).abs() < 2e-7 && (c as f64 - ec).abs() < 2e-7,
                "{x}"
            );
        }
    }

    #[test]
    fn atan2_is_within_three_tenths_of_a_microradian() {
        let mut worst = 0.0f64;
        for i in 0..2000 {
            for r in [1e-3f32, 0.07, 0.5, 2.4] {
                let a = i as f64 * core::f64::consts::TAU / 2000.0 + 1e-4;
                let (x, y) = ((a.cos() as f32) * r, (a.sin() as f32) * r);
                let exact = (y as f64).atan2(x as f64);
                let got = atan2(y, x) as f64;
                worst = worst.max((got - exact).abs());
            }
        }
        assert!(worst < 3e-7, "{worst}");
        for (y, x) in [
            (0.0, 1.0),
            (1.0, 0.0),
            (0.0, -1.0),
            (-1.0, 0.0),
            (1.0, 1.0),
            (-1.0, -1.0),
        ] {
            assert!((atan2(y, x) - y.atan2(x)).abs() < 3e-7, "({y}, {x})");
        }
        assert_eq!(atan2(0.0, 0.0), 0.0);
    }

    #[test]
    fn bearings_equal_the_wrapped_difference_bit_for_bit() {
        use core::f32::consts::PI;
        let mut ys = Vec::new();
        let mut xs = Vec::new();
        let mut hs = Vec::new();
        for i in 0..4001 {
            let a = i as f32 * (2.0 * PI / 4000.0) - PI;
            for (k, r) in [0.0f32, 1e-3, 0.3, 2.0].into_iter().enumerate() {
                ys.push(a.sin() * r);
                xs.push(a.cos() * r);
                // Headings over (−π, π], the ends included.
                let h = normalize_angle(-(i as f32) * (2.0 * PI / 4000.0) + k as f32 * 0.77);
                hs.push(if i == 0 { PI } else { h });
            }
        }
        let mut out = vec![0.0; ys.len()];
        bearings(&ys, &xs, &hs, &mut out);
        for i in 0..ys.len() {
            let expected = normalize_angle(atan2(ys[i], xs[i]) - hs[i]);
            assert_eq!(out[i].to_bits(), expected.to_bits(), "{i}");
            assert!(out[i] > -PI && out[i] <= PI);
        }
    }

    #[test]
    fn angles_wrap_into_half_open_interval() {
        use core::f32::consts::PI;
        assert!((normalize_angle(3.0 * PI / 2.0) + PI / 2.0).abs() < 1e-6);
        assert!((normalize_angle(-PI) - PI).abs() < 1e-6);
        assert!((normalize_angle(0.5) - 0.5).abs() < 1e-7);
    }
}
