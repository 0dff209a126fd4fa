//! The controller's view of the robot's hardware.
//!
//! embedded-hal 1.0 covers the I²C bus but has no traits for an ADC-sampled sensor array, for
//! stepper wheels or for "a device that yields ground readings". These traits are the seam between
//! the controller and whatever sits below it: the e-puck2 drivers (`crate::drivers`), the host
//! simulator, or the scripted robot of [`crate::script`].
//!
//! Every trait reports device errors through an associated `Error` type that classifies itself
//! into the trace's [`FaultKind`] ([`DeviceError`]), so the controller can log a fault without
//! knowing the driver.

use heapless::Vec;
use pfsm_shared::robot::{GROUND_SENSORS, PROXIMITY_SENSORS};
use pfsm_shared::trace::FaultKind;

/// Most range-and-bearing packets the controller takes in one control step.
///
/// The board queues messages at a few hundred hertz; a swarm of 20 robots rarely exceeds a couple
/// of messages per neighbour per 100 ms step. Packets beyond this limit in one step are left for the
/// next call.
pub const MAX_PACKETS: usize = 32;

/// A driver error that knows which trace fault it stands for.
pub trait DeviceError {
    /// The fault kind written to the trace for this error. Must not be [`FaultKind::Recovered`].
    fn fault_kind(&self) -> FaultKind;
}

/// One reading of the 8 infrared sensors, in the reference model's order.
///
/// Index i is the sensor at [`pfsm_shared::robot::SENSOR_ANGLES`]`[i]`: counter-clockwise from the
/// front (≈ 17°, 50°, 90°, 150°, 210°, 270°, 310°, 343°). Both arrays are calibrated to [0, 1]:
/// proximity 0 = nothing seen, 1 = touching; light 0 = dark, 1 = brightest.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct InfraredReading {
    pub proximity: [f32; PROXIMITY_SENSORS],
    pub light: [f32; PROXIMITY_SENSORS],
}

/// The 8 infrared sensors sampled by the MCU's ADC: each gives an ambient value (emitter off) and a
/// reflected value (emitter on), hence both proximity and ambient light.
pub trait ProximityArray {
    type Error: DeviceError;

    /// The latest calibrated reading, in the reference model's order (see [`InfraredReading`]).
    fn read(&mut self) -> Result<InfraredReading, Self::Error>;
}

/// GCtronic's sensor index (IR0 front-right, numbered clockwise) for each reference-model index
/// (counter-clockwise from the front-left sensor at ≈ 17°).
///
/// GCtronic: IR0 ≈ −17° (front right), IR1 ≈ −50°, IR2 −90°, IR3 −150°, IR4 150°, IR5 90°,
/// IR6 50°, IR7 17°. The reference model's sensor i sits at +17°, +50°, +90°, +150°, +210° (= −150°),
/// +270° (= −90°), +310° (= −50°), +343° (= −17°), so its sensor i is GCtronic's IR(7 − i).
pub const GCTRONIC_INDEX: [usize; PROXIMITY_SENSORS] = [7, 6, 5, 4, 3, 2, 1, 0];

/// Reorders an array indexed by GCtronic's IR numbers into the reference model's order.
pub fn from_gctronic_order<T: Copy>(gctronic: [T; PROXIMITY_SENSORS]) -> [T; PROXIMITY_SENSORS] {
    let mut out = gctronic;
    for (i, &g) in GCTRONIC_INDEX.iter().enumerate() {
        out[i] = gctronic[g];
    }
    out
}

/// Turns raw ADC samples of one infrared sensor into calibrated [0, 1] values.
///
/// Proximity: delta = ambient − reflected (clamped at 0; larger = closer), mapped linearly from
/// `delta_min..delta_max` to 0..1. Light: the raw ambient value drops as light rises, so light =
/// (ambient_dark − ambient) / (ambient_dark − ambient_bright), clamped to [0, 1].
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct InfraredCalibration {
    /// Delta read with nothing in front of the sensor.
    pub delta_min: u16,
    /// Delta read with an obstacle touching the sensor.
    pub delta_max: u16,
    /// Ambient value in darkness.
    pub ambient_dark: u16,
    /// Ambient value facing the arena's light.
    pub ambient_bright: u16,
}

impl InfraredCalibration {
    /// GCtronic's 12-bit ADC: no reflection gives a delta near 0, contact ≈ 3000 (e-puck2 firmware's
    /// proximity range); ambient ≈ 4000 in the dark, ≈ 0 under strong light.
    pub const DEFAULT: InfraredCalibration = InfraredCalibration {
        delta_min: 0,
        delta_max: 3000,
        ambient_dark: 4000,
        ambient_bright: 0,
    };

    /// Calibrated proximity in [0, 1] from one sensor's ambient and reflected samples.
    pub fn proximity(&self, ambient: u16, reflected: u16) -> f32 {
        let delta = ambient.saturating_sub(reflected);
        normalise(delta as f32, self.delta_min as f32, self.delta_max as f32)
    }

    /// The calibrated reading of the whole array from each sensor's (ambient, reflected) samples
    /// in GCtronic's IR order: [`InfraredCalibration::proximity`] and
    /// [`InfraredCalibration::light`] of every sensor, in the reference model's order.
    pub fn reading(&self, samples: &[(u16, u16); PROXIMITY_SENSORS]) -> InfraredReading {
        let ordered = from_gctronic_order(*samples);
        InfraredReading {
            proximity: ordered.map(|(ambient, reflected)| self.proximity(ambient, reflected)),
            light: ordered.map(|(ambient, _)| self.light(ambient)),
        }
    }

    /// Calibrated light in [0, 1] from one sensor's ambient sample.
    pub fn light(&self, ambient: u16) -> f32 {
        // Inverted scale: a brighter scene gives a lower ambient value.
        normalise(
            self.ambient_dark as f32 - ambient as f32,
            0.0,
            self.ambient_dark as f32 - self.ambient_bright as f32,
        )
    }
}

/// Linear map of `value` from `min..max` to 0..1, clamped; 0 when the span is empty.
pub fn normalise(value: f32, min: f32, max: f32) -> f32 {
    let span = max - min;
    if span <= 0.0 {
        return 0.0;
    }
    let x = (value - min) / span;
    x.clamp(0.0, 1.0)
}

/// The ground-sensor extension: three downward sensors (left, centre, right).
pub trait GroundSensor {
    type Error: DeviceError;

    /// The three readings normalised to [0, 1] (0 black, 1 white).
    fn read(&mut self) -> Result<[f32; GROUND_SENSORS], Self::Error>;
}

/// One message heard over range-and-bearing.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Packet {
    /// The sender's robot id (the payload AutoMoDe broadcasts).
    pub sender: u16,
    /// Distance between the two robots' bodies in cm (centre distance × 100 − 7).
    pub range_cm: f32,
    /// Direction of the sender in the robot frame, radians, counter-clockwise from the front.
    pub bearing: f32,
}

/// The range-and-bearing board: hears other robots and announces this one.
pub trait RabReceiver {
    type Error: DeviceError;

    /// Appends the packets received since the last call to `out` (stopping when `out` is full).
    fn receive(&mut self, out: &mut Vec<Packet, MAX_PACKETS>) -> Result<(), Self::Error>;

    /// Makes the board broadcast this robot's `id`.
    fn broadcast(&mut self, id: u16) -> Result<(), Self::Error>;
}

/// The two wheels, driven in cm/s (positive = forward).
pub trait Wheels {
    type Error: DeviceError;

    /// Sets both wheel speeds; values beyond the robot's limit are clamped by the implementation.
    fn set_speed(&mut self, left_cm_s: f32, right_cm_s: f32) -> Result<(), Self::Error>;

    /// Stops both wheels.
    fn stop(&mut self) -> Result<(), Self::Error> {
        self.set_speed(0.0, 0.0)
    }
}

/// Where finished trace frames go (a serial port, a semihosting file, a host buffer).
pub trait TraceSink {
    /// Offers one finished frame. Never blocks: returns false if the frame cannot be taken now, in
    /// which case the caller keeps it and tries again later.
    fn send(&mut self, frame: &[u8]) -> bool;
}

/// Devices that cannot fail (simulated or scripted parts) use `core::convert::Infallible`.
impl DeviceError for core::convert::Infallible {
    fn fault_kind(&self) -> FaultKind {
        match *self {}
    }
}

/// The trace fault for an embedded-hal I²C error: a NACK of the address or of data is
/// [`FaultKind::Nack`], anything else (arbitration loss, bus error, overrun) is [`FaultKind::Bus`].
pub fn i2c_fault_kind<E: embedded_hal::i2c::Error>(error: &E) -> FaultKind {
    match error.kind() {
        embedded_hal::i2c::ErrorKind::NoAcknowledge(_) => FaultKind::Nack,
        _ => FaultKind::Bus,
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use core::f32::consts::PI;
    use pfsm_shared::robot::SENSOR_ANGLES;

    /// GCtronic's sensor directions (e-puck2 documentation), degrees, clockwise positive from the
    /// front: IR0 front-right at 17° right of the heading.
    const GCTRONIC_CLOCKWISE_DEG: [f32; 8] = [17.0, 50.0, 90.0, 150.0, 210.0, 270.0, 310.0, 343.0];

    #[test]
    fn gctronic_mapping_matches_sensor_angles() {
        for (i, &g) in GCTRONIC_INDEX.iter().enumerate() {
            // Clockwise angle a is counter-clockwise angle 360° − a.
            let ccw = (360.0 - GCTRONIC_CLOCKWISE_DEG[g]).to_radians();
            let reference = SENSOR_ANGLES[i];
            let diff = (ccw - reference).rem_euclid(2.0 * PI);
            let diff = diff.min(2.0 * PI - diff);
            assert!(diff < 1.0f32.to_radians(), "reference {i} vs IR{g}: {diff}");
        }
    }

    #[test]
    fn reorder_puts_front_left_first() {
        let gctronic = [0u8, 1, 2, 3, 4, 5, 6, 7];
        assert_eq!(from_gctronic_order(gctronic), [7, 6, 5, 4, 3, 2, 1, 0]);
    }

    #[test]
    fn calibration_maps_to_unit_interval() {
        let c = InfraredCalibration::DEFAULT;
        assert_eq!(
            c.proximity(100, 200),
            0.0,
            "reflected above ambient clamps at 0"
        );
        assert_eq!(c.proximity(3500, 500), 1.0);
        assert!((c.proximity(2000, 500) - 0.5).abs() < 1e-6);
        assert_eq!(c.light(4000), 0.0);
        assert_eq!(c.light(0), 1.0);
        assert!((c.light(1000) - 0.75).abs() < 1e-6);
        assert_eq!(normalise(5.0, 3.0, 3.0), 0.0, "empty span");
    }

    #[test]
    fn the_array_reading_is_each_sensor_s_in_reference_order() {
        let c = InfraredCalibration::DEFAULT;
        // GCtronic IRk: ambient 3000 + 100k, reflected 2900 − 250k.
        let samples: [(u16, u16); PROXIMITY_SENSORS] =
            core::array::from_fn(|k| (3000 + 100 * k as u16, 2900 - 250 * k as u16));
        let reading = c.reading(&samples);
        for (i, &g) in GCTRONIC_INDEX.iter().enumerate() {
            let (ambient, reflected) = samples[g];
            assert_eq!(reading.proximity[i], c.proximity(ambient, reflected), "{i}");
            assert_eq!(reading.light[i], c.light(ambient), "{i}");
        }
        assert!(
            reading.proximity[0] > reading.proximity[7],
            "IR7 reads closest"
        );
    }
}
