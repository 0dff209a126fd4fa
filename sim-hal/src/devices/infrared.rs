//! The infrared array the MCU samples with its ADC: each sensor's ambient (emitter off) and
//! reflected (emitter on) counts, in GCtronic's IR order, read as the firmware's own
//! [`InfraredCalibration`] and [`from_gctronic_order`] would read them.
//!
//! A simulated sensor must never saturate (a real one does under strong light and a close
//! obstacle, when reflected would go below 0), so the simulated ambient swing is placed above the
//! proximity delta range: ambient 4000 (dark) .. 3000 (brightest), delta 0 .. 3000 (touching).

use core::convert::Infallible;

use pfsm_firmware::hal::{InfraredCalibration, InfraredReading, ProximityArray, GCTRONIC_INDEX};
use pfsm_shared::robot::PROXIMITY_SENSORS;

use super::counts_of;

/// The calibration the simulated array is read with.
pub const SIM_INFRARED_CALIBRATION: InfraredCalibration = InfraredCalibration {
    delta_min: 0,
    delta_max: 3000,
    ambient_dark: 4000,
    ambient_bright: 3000,
};

/// ADC counts of the proximity delta at contact (`SIM_INFRARED_CALIBRATION.delta_max`).
const DELTA_SWING: u16 = 3000;
/// ADC counts the ambient sample drops from dark to brightest.
const AMBIENT_SWING: u16 = 1000;

/// The quantised (delta, light counts) of one sensor: what the ADC's samples carry.
#[inline]
fn counts(proximity: f32, light: f32) -> (u16, u16) {
    (
        counts_of(proximity, DELTA_SWING),
        counts_of(light, AMBIENT_SWING),
    )
}

/// The raw (ambient, reflected) samples of one sensor for a proximity and a light reading in
/// [0, 1].
#[inline]
pub fn samples(proximity: f32, light: f32) -> (u16, u16) {
    let (delta, light) = counts(proximity, light);
    samples_of(delta, light)
}

/// The (ambient, reflected) samples that carry a delta and a light count.
#[inline]
fn samples_of(delta: u16, light: u16) -> (u16, u16) {
    let ambient = SIM_INFRARED_CALIBRATION.ambient_dark - light;
    (ambient, ambient - delta)
}

/// The array with this step's samples latched, kept as the counts they carry in the reference
/// model's order: reading them is then a conversion per sensor, with the same numbers as
/// [`SIM_INFRARED_CALIBRATION`]`.reading` of the samples (`delta / 3000` and `light / 1000`,
/// exactly; a test compares every count) without reordering twice. A run reads the array 24,000
/// times, and the round trip through the samples cost 6% of a design's instructions.
#[derive(Clone, Copy, Debug, Default)]
pub struct SimInfrared {
    /// Proximity delta (ambient − reflected) per sensor, reference order.
    delta: [u16; PROXIMITY_SENSORS],
    /// Light counts (dark ambient − ambient) per sensor, reference order.
    light: [u16; PROXIMITY_SENSORS],
}

impl SimInfrared {
    /// Latches the samples for readings in the reference model's order.
    #[inline]
    pub fn load(&mut self, proximity: &[f32; PROXIMITY_SENSORS], light: &[f32; PROXIMITY_SENSORS]) {
        for i in 0..PROXIMITY_SENSORS {
            (self.delta[i], self.light[i]) = counts(proximity[i], light[i]);
        }
    }

    /// The latched (ambient, reflected) samples, in GCtronic's IR order (IR0 front right,
    /// clockwise), as the MCU's ADC holds them.
    pub fn raw(&self) -> [(u16, u16); PROXIMITY_SENSORS] {
        let mut raw = [(0, 0); PROXIMITY_SENSORS];
        for (i, &g) in GCTRONIC_INDEX.iter().enumerate() {
            raw[g] = samples_of(self.delta[i], self.light[i]);
        }
        raw
    }
}

impl ProximityArray for SimInfrared {
    type Error = Infallible;

    #[inline]
    fn read(&mut self) -> Result<InfraredReading, Infallible> {
        Ok(InfraredReading {
            proximity: self.delta.map(|d| d as f32 / DELTA_SWING as f32),
            light: self.light.map(|l| l as f32 / AMBIENT_SWING as f32),
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Every count the ADC can carry reads as the firmware's calibration reads its samples.
    #[test]
    fn reading_the_counts_is_the_firmware_calibration_of_the_samples() {
        let mut ir = SimInfrared::default();
        for step in 0..=DELTA_SWING as u32 {
            // Sensor i sees delta step − i·7 and light (step + i·13) mod 1001, in range.
            let mut proximity = [0.0; PROXIMITY_SENSORS];
            let mut light = [0.0; PROXIMITY_SENSORS];
            for i in 0..PROXIMITY_SENSORS {
                let d = step.saturating_sub(7 * i as u32);
                let l = (step + 13 * i as u32) % (AMBIENT_SWING as u32 + 1);
                proximity[i] = d as f32 / DELTA_SWING as f32;
                light[i] = l as f32 / AMBIENT_SWING as f32;
            }
            ir.load(&proximity, &light);
            let raw = ir.raw();
            for (i, &g) in GCTRONIC_INDEX.iter().enumerate() {
                assert_eq!(
                    raw[g],
                    samples(proximity[i], light[i]),
                    "step {step}, sensor {i}"
                );
            }
            let read = ir.read().unwrap();
            let calibrated = SIM_INFRARED_CALIBRATION.reading(&raw);
            assert_eq!(
                read.proximity.map(f32::to_bits),
                calibrated.proximity.map(f32::to_bits)
            );
            assert_eq!(
                read.light.map(f32::to_bits),
                calibrated.light.map(f32::to_bits)
            );
        }
    }

    /// Out-of-range and non-finite readings latch as the clamped cast of the samples did.
    #[test]
    fn out_of_range_readings_are_clamped() {
        let odd = [
            -0.5,
            1.5,
            f32::NAN,
            f32::INFINITY,
            f32::NEG_INFINITY,
            -0.0,
            0.99999,
            1e-9,
        ];
        for (k, &p) in odd.iter().enumerate() {
            let l = odd[(k + 3) % odd.len()];
            let expected = {
                let c = SIM_INFRARED_CALIBRATION;
                let ambient = c.ambient_dark - (l.clamp(0.0, 1.0) * 1000.0 + 0.5) as u16;
                (ambient, ambient - (p.clamp(0.0, 1.0) * 3000.0 + 0.5) as u16)
            };
            assert_eq!(samples(p, l), expected, "{p} {l}");
        }
    }
}
