//! The range-and-bearing extension board (I²C address 0x20): twelve infrared transceivers around the
//! robot that hear other robots' 16-bit messages with the direction and strength they came from.
//!
//! The board's register auto-increment is undocumented, so every register is its own transaction:
//! a read is `write_read([reg], 1 byte)` with a repeated start, a write is `write([reg, value])`.

use core::f32::consts::PI;
use core::fmt;

use embedded_hal::i2c::I2c;
use heapless::Vec;
use pfsm_shared::trace::FaultKind;

use crate::hal::{i2c_fault_kind, DeviceError, Packet, RabReceiver, MAX_PACKETS};

/// 7-bit I²C address of the range-and-bearing board.
pub const ADDRESS: u8 = 0x20;

/// Number of receiving sensors on the board.
pub const SENSORS: u8 = 12;

/// Transmission power GCtronic's firmware uses (0 = longest range, 255 = shortest).
pub const DEFAULT_TX_POWER: u8 = 150;

mod register {
    pub const MESSAGE_AVAILABLE: u8 = 0;
    pub const DATA_MSB: u8 = 1;
    pub const DATA_LSB: u8 = 2;
    pub const BEARING_MSB: u8 = 3;
    pub const BEARING_LSB: u8 = 4;
    pub const RANGE_MSB: u8 = 5;
    pub const RANGE_LSB: u8 = 6;
    pub const PEAK_MSB: u8 = 7;
    pub const PEAK_LSB: u8 = 8;
    pub const SENSOR: u8 = 9;
    pub const TX_POWER: u8 = 12;
    pub const TX_DATA_MSB: u8 = 13;
    /// Writing the LSB sends (MSB << 8) | LSB.
    pub const TX_DATA_LSB: u8 = 14;
    /// Writing 0 stores the current light conditions as the reception offset.
    pub const STORE_LIGHT: u8 = 16;
    /// Writing 0 makes the board compute range and bearing itself.
    pub const CALCULATION: u8 = 17;
    pub const ON_BOARD: u8 = 0;
    pub const STORE: u8 = 0;
}

/// Bearing register unit: u16 × 0.0001 = radians.
const BEARING_RAD_PER_UNIT: f32 = 0.0001;

/// What can go wrong when talking to the board.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Error<E> {
    /// The bus reported an error.
    I2c(E),
    /// The board reported a receiving sensor outside 0..12.
    BadSensor(u8),
    /// The board reported a bearing above 2π (raw register value).
    BadBearing(u16),
}

impl<E: fmt::Debug> fmt::Display for Error<E> {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Error::I2c(e) => write!(f, "range-and-bearing at 0x{ADDRESS:02x}: I2C error {e:?}"),
            Error::BadSensor(s) => write!(
                f,
                "range-and-bearing at 0x{ADDRESS:02x}: sensor index {s} outside 0..{SENSORS}"
            ),
            Error::BadBearing(b) => write!(
                f,
                "range-and-bearing at 0x{ADDRESS:02x}: bearing register {b} above 2π"
            ),
        }
    }
}

impl<E: fmt::Debug> core::error::Error for Error<E> {}

impl<E: embedded_hal::i2c::Error> DeviceError for Error<E> {
    fn fault_kind(&self) -> FaultKind {
        match self {
            Error::I2c(e) => i2c_fault_kind(e),
            Error::BadSensor(_) | Error::BadBearing(_) => FaultKind::BadData,
        }
    }
}

/// Why a range calibration table was refused.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum CalibrationError {
    /// Fewer than two points, or more than [`RangeCalibration::MAX_POINTS`].
    PointCount(usize),
    /// Raw values must strictly increase; the point at this index does not.
    NotIncreasing(usize),
    /// The range at this index is negative or not finite.
    BadRange(usize),
}

impl fmt::Display for CalibrationError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            CalibrationError::PointCount(n) => write!(
                f,
                "range calibration needs 2..={} points, got {n}",
                RangeCalibration::MAX_POINTS
            ),
            CalibrationError::NotIncreasing(i) => {
                write!(
                    f,
                    "range calibration point {i}: raw value does not increase"
                )
            }
            CalibrationError::BadRange(i) => {
                write!(
                    f,
                    "range calibration point {i}: range is negative or not finite"
                )
            }
        }
    }
}

impl core::error::Error for CalibrationError {}

/// Maps the board's raw range register to the reference model's range: the distance between the two
/// robots' bodies in cm (centre distance × 100 − 7).
///
/// The raw value is a reception-strength measure whose relation to distance depends on the board,
/// its TX power and the light; a real robot is calibrated by measuring raw values at known distances
/// and passing them as a table. Between table points the range is interpolated linearly; outside the
/// table it is clamped to the end points.
///
/// The default is `range_cm = raw / 10` (raw = range_cm × 10, 0.1 cm resolution), which is the
/// convention of the simulated board; it is *not* a calibration of a real board.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct RangeCalibration {
    points: [(u16, f32); Self::MAX_POINTS],
    len: usize,
}

impl RangeCalibration {
    /// Most points a table may hold.
    pub const MAX_POINTS: usize = 8;

    /// `range_cm = raw / 10` over the whole register (the simulated board's convention): a
    /// constant, so that a reader of every control step does not build the table each time.
    pub const DEFAULT: RangeCalibration = RangeCalibration {
        points: {
            let mut p = [(0, 0.0); Self::MAX_POINTS];
            p[1] = (u16::MAX, u16::MAX as f32 / 10.0);
            p
        },
        len: 2,
    };

    /// A table of `(raw, range_cm)` points with strictly increasing raw values (range may rise or
    /// fall with raw).
    pub fn new(points: &[(u16, f32)]) -> Result<Self, CalibrationError> {
        if points.len() < 2 || points.len() > Self::MAX_POINTS {
            return Err(CalibrationError::PointCount(points.len()));
        }
        for (i, &(raw, cm)) in points.iter().enumerate() {
            if !cm.is_finite() || cm < 0.0 {
                return Err(CalibrationError::BadRange(i));
            }
            if i > 0 && raw <= points[i - 1].0 {
                return Err(CalibrationError::NotIncreasing(i));
            }
        }
        let mut table = [(0, 0.0); Self::MAX_POINTS];
        table[..points.len()].copy_from_slice(points);
        Ok(RangeCalibration {
            points: table,
            len: points.len(),
        })
    }

    /// The range in cm for a raw register value.
    pub fn range_cm(&self, raw: u16) -> f32 {
        let points = &self.points[..self.len];
        let (first, last) = (points[0], points[self.len - 1]);
        if raw <= first.0 {
            return first.1;
        }
        if raw >= last.0 {
            return last.1;
        }
        // Table has at least two points and raw lies strictly inside it.
        let upper = points
            .iter()
            .position(|&(r, _)| r >= raw)
            .unwrap_or(self.len - 1);
        let (r0, c0) = points[upper - 1];
        let (r1, c1) = points[upper];
        c0 + (c1 - c0) * (raw - r0) as f32 / (r1 - r0) as f32
    }
}

impl Default for RangeCalibration {
    fn default() -> Self {
        Self::DEFAULT
    }
}

/// One message as the board reports it.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Message {
    /// The 16-bit payload (AutoMoDe robots send their id).
    pub data: u16,
    /// Direction of the sender in radians, counter-clockwise from the front, in (−π, π].
    pub bearing: f32,
    /// Calibrated range in cm (see [`RangeCalibration`]).
    pub range_cm: f32,
    /// The raw range register.
    pub range_raw: u16,
    /// Largest reception peak.
    pub max_peak: u16,
    /// Which of the 12 sensors received it.
    pub sensor: u8,
}

/// Driver for the range-and-bearing board.
#[derive(Debug)]
pub struct RangeAndBearing<I2C> {
    i2c: I2C,
    calibration: RangeCalibration,
    max_per_receive: usize,
}

impl<I2C: I2c> RangeAndBearing<I2C> {
    /// Default bound on the messages one [`RabReceiver::receive`] call takes: each costs ten
    /// one-register transactions (≈ 2 ms at 200 kHz), so 16 keep the bus under a third of a
    /// 100 ms control step. Further messages stay queued on the board for the next step.
    pub const DEFAULT_MAX_PER_RECEIVE: usize = 16;

    /// Takes the bus; no traffic until [`RangeAndBearing::init`].
    pub fn new(i2c: I2C, calibration: RangeCalibration) -> Self {
        RangeAndBearing {
            i2c,
            calibration,
            max_per_receive: Self::DEFAULT_MAX_PER_RECEIVE,
        }
    }

    /// Changes how many messages one `receive` call reads at most (at least one).
    pub fn set_max_per_receive(&mut self, max: usize) {
        self.max_per_receive = max.max(1);
    }

    /// Gives the bus back.
    pub fn destroy(self) -> I2C {
        self.i2c
    }

    /// Sets the board up as GCtronic's firmware does: TX power, on-board range and bearing
    /// computation, then the current light conditions stored as the reception offset (so call it
    /// with the robot in the arena's light).
    pub fn init(&mut self, tx_power: u8) -> Result<(), Error<I2C::Error>> {
        self.write(register::TX_POWER, tx_power)?;
        self.write(register::CALCULATION, register::ON_BOARD)?;
        self.write(register::STORE_LIGHT, register::STORE)
    }

    /// Sends one 16-bit message.
    pub fn send(&mut self, data: u16) -> Result<(), Error<I2C::Error>> {
        let [msb, lsb] = data.to_be_bytes();
        self.write(register::TX_DATA_MSB, msb)?;
        self.write(register::TX_DATA_LSB, lsb)
    }

    /// Takes the oldest pending message off the board, if any.
    pub fn read_message(&mut self) -> Result<Option<Message>, Error<I2C::Error>> {
        if self.read(register::MESSAGE_AVAILABLE)? == 0 {
            return Ok(None);
        }
        let data = self.read_word(register::DATA_MSB, register::DATA_LSB)?;
        let bearing_raw = self.read_word(register::BEARING_MSB, register::BEARING_LSB)?;
        let range_raw = self.read_word(register::RANGE_MSB, register::RANGE_LSB)?;
        let max_peak = self.read_word(register::PEAK_MSB, register::PEAK_LSB)?;
        let sensor = self.read(register::SENSOR)?;
        if sensor >= SENSORS {
            return Err(Error::BadSensor(sensor));
        }
        let bearing = bearing_raw as f32 * BEARING_RAD_PER_UNIT;
        if bearing > 2.0 * PI + BEARING_RAD_PER_UNIT {
            return Err(Error::BadBearing(bearing_raw));
        }
        Ok(Some(Message {
            data,
            bearing: if bearing > PI {
                bearing - 2.0 * PI
            } else {
                bearing
            },
            range_cm: self.calibration.range_cm(range_raw),
            range_raw,
            max_peak,
            sensor,
        }))
    }

    fn read_word(&mut self, msb: u8, lsb: u8) -> Result<u16, Error<I2C::Error>> {
        let high = self.read(msb)?;
        let low = self.read(lsb)?;
        Ok(u16::from_be_bytes([high, low]))
    }

    fn read(&mut self, reg: u8) -> Result<u8, Error<I2C::Error>> {
        let mut value = [0u8];
        self.i2c
            .write_read(ADDRESS, &[reg], &mut value)
            .map_err(Error::I2c)?;
        Ok(value[0])
    }

    fn write(&mut self, reg: u8, value: u8) -> Result<(), Error<I2C::Error>> {
        self.i2c.write(ADDRESS, &[reg, value]).map_err(Error::I2c)
    }
}

impl<I2C: I2c> RabReceiver for RangeAndBearing<I2C> {
    type Error = Error<I2C::Error>;

    /// Reads pending messages until the board has none, `out` is full, or this call's bound is
    /// reached. Messages read before an error stay in `out`.
    fn receive(&mut self, out: &mut Vec<Packet, MAX_PACKETS>) -> Result<(), Self::Error> {
        for _ in 0..self.max_per_receive {
            if out.is_full() {
                break;
            }
            let Some(message) = self.read_message()? else {
                break;
            };
            // Cannot fail: fullness was checked above.
            let _ = out.push(Packet {
                sender: message.data,
                range_cm: message.range_cm,
                bearing: message.bearing,
            });
        }
        Ok(())
    }

    fn broadcast(&mut self, id: u16) -> Result<(), Self::Error> {
        self.send(id)
    }
}
