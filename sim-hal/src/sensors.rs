//! What a robot perceives in one control step, and the ARGoS e-puck response curves.

use pfsm_shared::robot::{GROUND_SENSORS, PROXIMITY_SENSORS};

/// One range-and-bearing message as the receiver sees it.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Packet {
    /// Id (index) of the sending robot; AutoMoDe robots broadcast their id.
    pub sender: u16,
    /// Centre distance × 100 − 7 (ARGoS subtracts two body radii), cm.
    pub range_cm: f32,
    /// Direction of the sender in the receiver's frame, counter-clockwise from forward, (−π, π].
    pub bearing: f32,
}

/// All readings of one robot for one control step, in the ARGoS e-puck conventions.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct SensorReadings {
    /// Proximity reading i in [0, 1]; the controller attributes it to `SENSOR_ANGLES[i]`.
    pub proximity: [f32; PROXIMITY_SENSORS],
    /// Light reading i in [0, 1], at `SENSOR_ANGLES[i]`.
    pub light: [f32; PROXIMITY_SENSORS],
    /// Ground readings in [0, 1] (0 black, 1 white): left, centre, right — ARGoS stores the sensor
    /// at offset `GROUND_SENSOR_OFFSETS[k]` as reading 2 − k.
    pub ground: [f32; GROUND_SENSORS],
    /// Messages received this step, nearest sender first (ARGoS shuffles them; AutoMoDe only counts
    /// and sums them).
    pub packets: Vec<Packet>,
}

/// Noise-free proximity reading for an obstacle `distance` metres from the ray start.
pub fn proximity_response(distance: f32) -> f32 {
    if distance <= crate::model::PROXIMITY_RANGE {
        (298.701 * distance * distance - 36.8961 * distance + 1.08212).clamp(0.0, 1.0)
    } else {
        0.0
    }
}

/// Noise-free light intensity for a light `scaled_distance` = distance / intensity away, before
/// the per-sensor angle factor.
pub fn light_response(scaled_distance: f32) -> f32 {
    if scaled_distance > 2.5 {
        0.0
    } else {
        (-2.0 * scaled_distance).exp()
    }
}

/// Share of the light a sensor `angular_distance` ∈ [0, π] away from the light direction gets.
/// (Linear from 1 at the light to 0 at π/2 and beyond; written without a branch, so the eight
/// sensors are computed together.)
#[inline]
pub fn light_angle_factor(angular_distance: f32) -> f32 {
    (1.0 - angular_distance * (2.0 / core::f32::consts::PI)).max(0.0)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn proximity_curve_spans_one_to_zero() {
        assert_eq!(proximity_response(0.0), 1.0); // 1.08 clamped
        assert!((proximity_response(0.01) - (0.0298701 - 0.368961 + 1.08212)).abs() < 1e-6);
        assert_eq!(proximity_response(0.05), 0.0); // −0.016 clamped
        assert_eq!(proximity_response(0.06), 0.0);
    }

    #[test]
    fn light_curve() {
        assert!((light_response(0.3) - (-0.6f32).exp()).abs() < 1e-7);
        assert_eq!(light_response(2.6), 0.0);
        assert_eq!(light_angle_factor(0.0), 1.0);
        assert!((light_angle_factor(core::f32::consts::FRAC_PI_4) - 0.5).abs() < 1e-6);
        assert_eq!(light_angle_factor(2.0), 0.0);
    }
}
