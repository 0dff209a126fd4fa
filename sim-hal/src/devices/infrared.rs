//! The infrared array the MCU samples with its ADC: each sensor's ambient (emitter off) and
//! reflected (emitter on) counts, in GCtronic's IR order, turned into the controller's calibrated
//! reading by the firmware's own [`InfraredCalibration`] and [`from_gctronic_order`].
//!
//! A simulated sensor must never saturate (a real one does under strong light and a close
//! obstacle, when reflected would go below 0), so the simulated ambient swing is placed above the
//! proximity delta range: ambient 4000 (dark) .. 3000 (brightest), delta 0 .. 3000 (touching).

use core::convert::Infallible;

use pfsm_firmware::hal::{InfraredCalibration, InfraredReading, ProximityArray, GCTRONIC_INDEX};
use pfsm_shared::robot::PROXIMITY_SENSORS;

/// The calibration the simulated array is read with.
pub const SIM_INFRARED_CALIBRATION: InfraredCalibration = InfraredCalibration {
    delta_min: 0,
    delta_max: 3000,
    ambient_dark: 4000,
    ambient_bright: 3000,
};

/// The raw (ambient, reflected) samples of one sensor for a proximity and a light reading in
/// [0, 1].
#[inline]
pub fn samples(proximity: f32, light: f32) -> (u16, u16) {
    let c = SIM_INFRARED_CALIBRATION;
    let swing = (c.ambient_dark - c.ambient_bright) as f32;
    let ambient = c.ambient_dark - (light.clamp(0.0, 1.0) * swing + 0.5) as u16;
    let delta = (proximity.clamp(0.0, 1.0) * c.delta_max as f32 + 0.5) as u16;
    (ambient, ambient - delta)
}

/// The array with this step's samples latched.
#[derive(Clone, Copy, Debug, Default)]
pub struct SimInfrared {
    /// (ambient, reflected) per sensor, GCtronic order (IR0 front right, clockwise).
    pub raw: [(u16, u16); PROXIMITY_SENSORS],
}

impl SimInfrared {
    /// Latches the samples for readings in the reference model's order.
    pub fn load(&mut self, proximity: &[f32; PROXIMITY_SENSORS], light: &[f32; PROXIMITY_SENSORS]) {
        for (i, &g) in GCTRONIC_INDEX.iter().enumerate() {
            self.raw[g] = samples(proximity[i], light[i]);
        }
    }
}

impl ProximityArray for SimInfrared {
    type Error = Infallible;

    fn read(&mut self) -> Result<InfraredReading, Infallible> {
        Ok(SIM_INFRARED_CALIBRATION.reading(&self.raw))
    }
}
