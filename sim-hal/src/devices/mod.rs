//! Simulated e-puck2 hardware behind the firmware's traits, so the firmware's drivers, reference
//! model and executor run unmodified on simulated readings.
//!
//! - [`bus`]: an `embedded_hal::i2c::I2c` bus hosting the extension boards, with seeded fault
//!   injection ([`BusFaults`]: NACKs, dropped transactions, corrupted bytes, an absent module);
//! - [`ground`]: the ground-sensor module at 0x60 (one 21-byte block of big-endian words);
//! - [`rab`]: the range-and-bearing board at 0x20 (one register per transaction);
//! - [`infrared`]: the MCU-sampled infrared array: the ADC counts of its ambient/reflected samples,
//!   read as the firmware's [`pfsm_firmware::hal::InfraredCalibration`] reads the samples;
//! - [`wheels`]: the two wheels, clamped to the robot's speed limit;
//! - [`direct`]: the same numbers handed to the controller without bus and drivers.
//!
//! Resolution: every board quantises as the real one does (ground delta 0..1000, bearing in
//! 0.0001 rad, range in 0.1 cm, infrared in ADC counts), and the direct path applies the same
//! quantisation and the drivers' public calibrations, so both paths give the controller the same
//! numbers when no fault is injected.

pub mod bus;
pub mod direct;
pub mod ground;
pub mod infrared;
pub mod rab;
pub mod wheels;

pub use bus::{Bus, BusError, BusFaults, BusStats, SimI2c};
pub use direct::{DirectGround, DirectRab};
pub use ground::GroundBoard;
pub use infrared::{SimInfrared, SIM_INFRARED_CALIBRATION};
pub use rab::{Inbox, Message, RabBoard};
pub use wheels::SimWheels;

/// `(x.clamp(0, 1) · full_scale + 0.5) as u16`: how a board's converter rounds a reading in
/// [0, 1] to counts (the infrared ADC, the ground module's delta).
#[inline]
pub(crate) fn counts_of(x: f32, full_scale: u16) -> u16 {
    // `max` then `min` is `clamp` on numbers and sends NaN to 0, as the saturating cast would
    // (and the unchecked cast below needs a number).
    #[allow(clippy::manual_clamp)]
    let scaled = x.max(0.0).min(1.0) * full_scale as f32 + 0.5;
    // SAFETY: `scaled` is finite and in [0.5, full_scale + 0.5], so its truncation fits an i32.
    // The unchecked cast vectorises over the infrared array: latching its 16 counts costs 42
    // instructions a control step, against 136 with saturating casts (callgrind,
    // `benches/swarm.rs` on `benches/design-mix.txt`).
    unsafe { scaled.to_int_unchecked::<i32>() as u16 }
}

#[cfg(test)]
mod tests {
    use super::counts_of;

    /// The unchecked rounding gives what the saturating cast of the clamped reading gives, on a
    /// fine sweep past both ends of [0, 1] and on the values that are not numbers in range.
    #[test]
    fn counts_are_the_saturating_cast_of_the_clamped_reading() {
        let specials = [
            f32::NAN,
            f32::INFINITY,
            f32::NEG_INFINITY,
            -0.0,
            f32::MAX,
            f32::MIN,
        ];
        let sweep = (0..=240_000).map(|k| k as f32 / 200_000.0 - 0.1);
        for full_scale in [1000u16, 3000] {
            for x in specials.into_iter().chain(sweep.clone()) {
                let expected = (x.clamp(0.0, 1.0) * full_scale as f32 + 0.5) as u16;
                assert_eq!(counts_of(x, full_scale), expected, "{x} at {full_scale}");
            }
        }
    }
}
