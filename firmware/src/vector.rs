//! Plane vectors: nalgebra's `Vector2<f32>`, the one vector type of the firmware (the robot frame:
//! x forward, y left) and of the simulator (the arena plane, metres).
//!
//! nalgebra is built without `std` and with `libm`, so its norm is `libm::sqrtf` on the host and on
//! the MCU alike (correctly rounded, as `f32::sqrt`): the two compute bit-identical results. This
//! module adds what nalgebra does not have: constants, the polar constructor and the angle, with
//! `libm`'s trigonometry for the same reason.

/// A plane vector.
pub type Vector2 = nalgebra::Vector2<f32>;

/// Constants and polar coordinates for [`Vector2`].
pub trait Plane {
    /// The zero vector.
    const ZERO: Self;
    /// Straight ahead (+x), length 1: what a behaviour follows when its own vector is too short.
    const FORWARD: Self;

    /// The vector of `length` at `angle` (radians, counter-clockwise from +x).
    fn from_polar(length: f32, angle: f32) -> Self;

    /// Signed angle from +x in (−π, π] (nalgebra's `angle` is the angle between two vectors); 0 for
    /// the zero vector (as ARGoS's `CVector2::Angle`).
    fn polar_angle(&self) -> f32;

    /// The vector rotated by the angle whose cosine and sine are `c`, `s`.
    fn rotate(&self, c: f32, s: f32) -> Self;
}

impl Plane for Vector2 {
    const ZERO: Vector2 = Vector2::new(0.0, 0.0);
    const FORWARD: Vector2 = Vector2::new(1.0, 0.0);

    #[inline]
    fn from_polar(length: f32, angle: f32) -> Vector2 {
        let (sin, cos) = libm::sincosf(angle);
        Vector2::new(length * cos, length * sin)
    }

    #[inline]
    fn polar_angle(&self) -> f32 {
        libm::atan2f(self.y, self.x)
    }

    #[inline]
    fn rotate(&self, c: f32, s: f32) -> Vector2 {
        Vector2::new(c * self.x - s * self.y, s * self.x + c * self.y)
    }
}
