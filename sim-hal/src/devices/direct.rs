//! The direct path: the boards' register values handed to the controller without bus
//! transactions and drivers, decoded with the drivers' public calibrations and conventions.
//!
//! It is what the controller would see over a perfect bus, and twice as fast; the
//! firmware-in-the-loop path must give the same trace (`sim-hal/tests/swarm.rs` checks it).

use core::convert::Infallible;
use core::f32::consts::{PI, TAU};

use heapless::Vec;
use pfsm_firmware::drivers::ground::Calibration;
use pfsm_firmware::drivers::rab::{RangeAndBearing, RangeCalibration};
use pfsm_firmware::hal::{GroundSensor, Packet, RabReceiver, MAX_PACKETS};
use pfsm_shared::robot::GROUND_SENSORS;

use super::bus::SimI2c;
use super::ground;
use super::rab::{Inbox, BEARING_UNIT};

/// The ground readings at the module's resolution.
#[derive(Clone, Copy, Debug, Default)]
pub struct DirectGround {
    pub delta: [u16; GROUND_SENSORS],
}

impl DirectGround {
    pub fn load(&mut self, readings: [f32; GROUND_SENSORS]) {
        self.delta = readings.map(ground::delta);
    }
}

impl GroundSensor for DirectGround {
    type Error = Infallible;

    fn read(&mut self) -> Result<[f32; GROUND_SENSORS], Infallible> {
        Ok(Calibration::default().normalise(self.delta))
    }
}

/// The board's queue read without the bus, as many messages per call as the driver reads.
#[derive(Clone, Debug, Default)]
pub struct DirectRab {
    pub inbox: Inbox,
    pub broadcasting: Option<u16>,
}

/// The driver's bearing convention: u16 × 0.0001 rad in [0, 2π), reported in (−π, π].
fn bearing(raw: u16) -> f32 {
    let b = raw as f32 * BEARING_UNIT;
    if b > PI {
        b - TAU
    } else {
        b
    }
}

impl RabReceiver for DirectRab {
    type Error = Infallible;

    fn receive(&mut self, out: &mut Vec<Packet, MAX_PACKETS>) -> Result<(), Infallible> {
        let calibration = &RangeCalibration::DEFAULT;
        for _ in 0..RangeAndBearing::<SimI2c>::DEFAULT_MAX_PER_RECEIVE {
            if out.is_full() {
                break;
            }
            let Some(m) = self.inbox.pop() else {
                break;
            };
            // Cannot fail: fullness was checked above.
            let _ = out.push(Packet {
                sender: m.data,
                range_cm: calibration.range_cm(m.range),
                bearing: bearing(m.bearing),
            });
        }
        Ok(())
    }

    fn broadcast(&mut self, id: u16) -> Result<(), Infallible> {
        self.broadcasting = Some(id);
        Ok(())
    }
}
