//! The ground-sensor extension (I²C address 0x60): three downward infrared sensors under the front
//! of the robot and two cliff sensors.
//!
//! The module answers one transaction — register pointer 0, then 21 bytes of big-endian words — so a
//! whole reading is taken at once and the three ground values always belong to the same instant.

use core::fmt;

use embedded_hal::i2c::{Error as _, ErrorKind, I2c};
use pfsm_shared::robot::GROUND_SENSORS;
use pfsm_shared::trace::FaultKind;

use crate::hal::{i2c_fault_kind, normalise, DeviceError, GroundSensor};

/// 7-bit I²C address of the ground-sensor module.
pub const ADDRESS: u8 = 0x60;

mod register {
    /// Register pointer written before reading the block.
    pub const READINGS: u8 = 0;
    /// Length of the block: 6 words of ground data, the revision byte, 4 words of cliff data.
    pub const READINGS_LEN: usize = 21;
    /// Offsets into the block.
    pub const GROUND_DELTA: usize = 0;
    pub const GROUND_AMBIENT: usize = 6;
    pub const REVISION: usize = 12;
    pub const CLIFF_DELTA: usize = 13;
    pub const CLIFF_AMBIENT: usize = 17;
}

/// What can go wrong when reading the module.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Error<E> {
    /// The bus reported an error after the module had answered at least once.
    I2c(E),
    /// The module never acknowledged its address: it is not fitted.
    Absent,
}

impl<E: fmt::Debug> fmt::Display for Error<E> {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Error::I2c(e) => write!(f, "ground sensor at 0x{ADDRESS:02x}: I2C error {e:?}"),
            Error::Absent => write!(f, "ground sensor at 0x{ADDRESS:02x}: no module answered"),
        }
    }
}

impl<E: fmt::Debug> core::error::Error for Error<E> {}

impl<E: embedded_hal::i2c::Error> DeviceError for Error<E> {
    fn fault_kind(&self) -> FaultKind {
        match self {
            Error::I2c(e) => i2c_fault_kind(e),
            Error::Absent => FaultKind::Absent,
        }
    }
}

/// One raw block as the module sends it.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct RawReading {
    /// Ground delta (reflected − ambient), left, centre, right; larger = more reflective.
    pub delta: [u16; GROUND_SENSORS],
    /// Ground ambient, left, centre, right.
    pub ambient: [u16; GROUND_SENSORS],
    /// Firmware revision of the module.
    pub revision: u8,
    /// Cliff delta, right then left.
    pub cliff_delta: [u16; 2],
    /// Cliff ambient, right then left.
    pub cliff_ambient: [u16; 2],
}

impl RawReading {
    /// Decodes the module's 21-byte block.
    #[inline]
    pub fn from_bytes(block: &[u8; register::READINGS_LEN]) -> Self {
        let word = |offset: usize| u16::from_be_bytes([block[offset], block[offset + 1]]);
        let words = |offset: usize| -> [u16; GROUND_SENSORS] {
            [word(offset), word(offset + 2), word(offset + 4)]
        };
        RawReading {
            delta: words(register::GROUND_DELTA),
            ambient: words(register::GROUND_AMBIENT),
            revision: block[register::REVISION],
            cliff_delta: [word(register::CLIFF_DELTA), word(register::CLIFF_DELTA + 2)],
            cliff_ambient: [
                word(register::CLIFF_AMBIENT),
                word(register::CLIFF_AMBIENT + 2),
            ],
        }
    }
}

/// Delta values read over black (`min`) and over white (`max`), per sensor.
///
/// A reading is mapped linearly from `min..max` to 0..1 and clamped, as ARGoS's real e-puck ground
/// sensor does with its calibration range.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Calibration {
    pub min: [u16; GROUND_SENSORS],
    pub max: [u16; GROUND_SENSORS],
}

impl Default for Calibration {
    /// ARGoS's default range, 0..1000, for every sensor.
    fn default() -> Self {
        Calibration {
            min: [0; GROUND_SENSORS],
            max: [1000; GROUND_SENSORS],
        }
    }
}

impl Calibration {
    /// The three deltas normalised to [0, 1] (0 black, 1 white).
    #[inline]
    pub fn normalise(&self, delta: [u16; GROUND_SENSORS]) -> [f32; GROUND_SENSORS] {
        core::array::from_fn(|i| normalise(delta[i] as f32, self.min[i] as f32, self.max[i] as f32))
    }
}

/// Driver for the ground-sensor module.
#[derive(Debug)]
pub struct GroundModule<I2C> {
    i2c: I2C,
    calibration: Calibration,
    /// Whether the module has answered once; until then a NACK means "not fitted".
    answered: bool,
}

impl<I2C: I2c> GroundModule<I2C> {
    /// Takes the bus; no traffic until the first read.
    pub fn new(i2c: I2C, calibration: Calibration) -> Self {
        GroundModule {
            i2c,
            calibration,
            answered: false,
        }
    }

    /// Gives the bus back.
    pub fn destroy(self) -> I2C {
        self.i2c
    }

    /// Reads the whole block.
    ///
    /// A NACK before the module has ever answered is [`Error::Absent`]; after that, a NACK is a
    /// transient [`Error::I2c`] fault.
    pub fn read_raw(&mut self) -> Result<RawReading, Error<I2C::Error>> {
        let mut block = [0u8; register::READINGS_LEN];
        match self
            .i2c
            .write_read(ADDRESS, &[register::READINGS], &mut block)
        {
            Ok(()) => {
                self.answered = true;
                Ok(RawReading::from_bytes(&block))
            }
            Err(e) if !self.answered && matches!(e.kind(), ErrorKind::NoAcknowledge(_)) => {
                Err(Error::Absent)
            }
            Err(e) => Err(Error::I2c(e)),
        }
    }
}

impl<I2C: I2c> GroundSensor for GroundModule<I2C> {
    type Error = Error<I2C::Error>;

    fn read(&mut self) -> Result<[f32; GROUND_SENSORS], Self::Error> {
        let raw = self.read_raw()?;
        Ok(self.calibration.normalise(raw.delta))
    }
}
