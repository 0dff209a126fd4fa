//! The range-and-bearing board (I²C 0x20) as the bus sees it: one register per transaction.
//!
//! Registers: 0 message available (reading it while a message waits takes that message off the
//! queue and latches it into 1–9), 1/2 data, 3/4 bearing (u16 × 0.0001 rad, counter-clockwise from
//! the front, in [0, 2π)), 5/6 range (raw = cm × 10, the firmware driver's default
//! [`RangeCalibration`](pfsm_firmware::drivers::rab::RangeCalibration)), 7/8 peak, 9 receiving
//! sensor; writes 12 TX power, 13 TX data MSB, 14 TX data LSB (writing it sends the message),
//! 16 store light conditions, 17 calculation mode. Reads past the register last addressed go on
//! to the next register; unknown registers read 0 and ignore writes.

use core::f32::consts::TAU;

use heapless::Deque;

use crate::sensors::Packet;

/// 7-bit address of the board.
pub const ADDRESS: u8 = 0x20;
/// Bearing register unit, radians.
pub const BEARING_UNIT: f32 = 0.0001;
/// Raw range units per cm (the driver's default calibration divides by 10).
pub const RANGE_UNITS_PER_CM: f32 = 10.0;
/// Receiving sensors around the board; sensor k covers bearings [k, k + 1) · 2π/12.
pub const SENSORS: u8 = 12;
/// Messages the board queues; further messages are lost until the controller reads some.
pub const INBOX_CAPACITY: usize = 64;

/// One message as the board's registers hold it.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct Message {
    pub data: u16,
    pub bearing: u16,
    pub range: u16,
    /// Reception strength, falling with distance (not read by the controller).
    pub peak: u16,
    pub sensor: u8,
}

impl Message {
    /// The registers for a packet heard from a robot broadcasting `data`.
    pub fn from_packet(data: u16, packet: &Packet) -> Message {
        let angle = within_one_turn(packet.bearing);
        let bearing = (angle / BEARING_UNIT + 0.5) as u16;
        let range_cm = packet.range_cm.max(0.0);
        let range = (range_cm * RANGE_UNITS_PER_CM + 0.5).min(u16::MAX as f32) as u16;
        let sensor = ((angle * SENSORS as f32 / TAU) as u8).min(SENSORS - 1);
        Message {
            data,
            bearing,
            range,
            peak: (40_950.0 / (10.0 + range_cm)) as u16,
            sensor,
        }
    }

    /// Registers 0..=9 with this message latched (register 0, message available, reads 1).
    fn registers(&self) -> [u8; 10] {
        let [dm, dl] = self.data.to_be_bytes();
        let [bm, bl] = self.bearing.to_be_bytes();
        let [rm, rl] = self.range.to_be_bytes();
        let [pm, pl] = self.peak.to_be_bytes();
        [1, dm, dl, bm, bl, rm, rl, pm, pl, self.sensor]
    }
}

/// `angle.rem_euclid(TAU)`, without the library remainder for the bearings the world hands over
/// (less than a turn from 0), whose remainder is the angle itself.
#[inline]
fn within_one_turn(angle: f32) -> f32 {
    if angle.abs() < TAU {
        if angle < 0.0 {
            angle + TAU
        } else {
            angle
        }
    } else {
        angle.rem_euclid(TAU)
    }
}

/// The board's receive queue, oldest first, bounded by [`INBOX_CAPACITY`].
#[derive(Clone, Debug, Default)]
pub struct Inbox {
    queue: Deque<Message, INBOX_CAPACITY>,
    /// Messages lost to a full queue.
    pub overrun: u64,
}

impl Inbox {
    pub fn push(&mut self, message: Message) {
        if self.queue.push_back(message).is_err() {
            self.overrun += 1;
        }
    }

    pub fn pop(&mut self) -> Option<Message> {
        self.queue.pop_front()
    }

    pub fn len(&self) -> usize {
        self.queue.len()
    }

    pub fn is_empty(&self) -> bool {
        self.queue.is_empty()
    }
}

/// The board's registers and queue.
#[derive(Clone, Debug, Default)]
pub struct RabBoard {
    pub inbox: Inbox,
    /// Registers 0..=9 of the message last taken off the queue (laid out once, read many times).
    latched: [u8; 10],
    pointer: u8,
    pub tx_power: u8,
    tx_msb: u8,
    /// The data last sent (writing register 14), which the board keeps broadcasting.
    pub broadcasting: Option<u16>,
    /// Register 16/17 writes seen (light stored, on-board calculation selected).
    pub light_stored: bool,
    pub on_board_calculation: bool,
}

impl RabBoard {
    /// A write: the first byte addresses a register, each further byte is written to it and the
    /// following registers.
    #[inline]
    pub fn write(&mut self, bytes: &[u8]) {
        let Some((&reg, values)) = bytes.split_first() else {
            return;
        };
        self.pointer = reg;
        for &v in values {
            match self.pointer {
                12 => self.tx_power = v,
                13 => self.tx_msb = v,
                14 => self.broadcasting = Some(u16::from_be_bytes([self.tx_msb, v])),
                16 => self.light_stored |= v == 0,
                17 => self.on_board_calculation = v == 0,
                _ => {}
            }
            self.pointer = self.pointer.wrapping_add(1);
        }
    }

    /// A read from the addressed register on.
    #[inline]
    pub fn read(&mut self, out: &mut [u8]) {
        for b in out.iter_mut() {
            *b = if self.pointer == 0 {
                match self.inbox.pop() {
                    Some(m) => {
                        self.latched = m.registers();
                        1
                    }
                    None => 0,
                }
            } else {
                self.latched
                    .get(self.pointer as usize)
                    .copied()
                    .unwrap_or(0)
            };
            self.pointer = self.pointer.wrapping_add(1);
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn within_one_turn_is_rem_euclid() {
        let mut special = vec![
            0.0,
            -0.0,
            TAU,
            -TAU,
            core::f32::consts::PI,
            -core::f32::consts::PI,
            f32::MIN_POSITIVE,
            -f32::MIN_POSITIVE,
            1e-45,
            -1e-45,
            100.0,
            -100.0,
            f32::INFINITY,
            f32::NEG_INFINITY,
            f32::NAN,
        ];
        special.push(TAU.next_down());
        special.push(-TAU.next_down());
        special.push(TAU.next_up());
        special.push(-TAU.next_up());
        // Floats of either sign up to 2τ in magnitude, at a stride through their bit patterns.
        for bits in (0..(2.0 * TAU).to_bits()).step_by(997) {
            special.push(f32::from_bits(bits));
            special.push(-f32::from_bits(bits));
        }
        for a in special {
            assert_eq!(
                within_one_turn(a).to_bits(),
                a.rem_euclid(TAU).to_bits(),
                "{a:e}"
            );
        }
    }
}
