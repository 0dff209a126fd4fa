//! The ground-sensor module (I²C 0x60) as the bus sees it: a register pointer and a 21-byte block
//! of big-endian words (ground delta left/centre/right, ground ambient, revision byte, cliff delta
//! right/left, cliff ambient right/left).

use pfsm_shared::robot::GROUND_SENSORS;

/// 7-bit address of the module.
pub const ADDRESS: u8 = 0x60;
/// Bytes in the module's block.
pub const BLOCK_LEN: usize = 21;
/// Delta of a white floor: the firmware driver's default calibration maps 0..1000 to 0..1.
pub const FULL_SCALE: f32 = 1000.0;
/// Ambient level the simulated module reports (the arena's lighting under the robot; the
/// controller does not read it).
pub const AMBIENT: u16 = 80;
/// Firmware revision byte the simulated module reports.
pub const REVISION: u8 = 1;

/// The delta word for a reading in [0, 1] (0 black, 1 white): reading × 1000, rounded.
#[inline]
pub fn delta(reading: f32) -> u16 {
    super::counts_of(reading, FULL_SCALE as u16)
}

/// The module's registers.
#[derive(Clone, Debug)]
pub struct GroundBoard {
    block: [u8; BLOCK_LEN],
    pointer: u8,
}

impl Default for GroundBoard {
    fn default() -> Self {
        let mut board = GroundBoard {
            block: [0; BLOCK_LEN],
            pointer: 0,
        };
        board.load([0.0; GROUND_SENSORS]);
        board
    }
}

impl GroundBoard {
    /// Latches one sampling of the three ground sensors (left, centre, right, in [0, 1]). The
    /// cliff sensors look at the floor ahead of the robot; they report the centre reading.
    pub fn load(&mut self, readings: [f32; GROUND_SENSORS]) {
        let deltas = readings.map(delta);
        let mut words = [0u16; 10];
        words[..3].copy_from_slice(&deltas);
        words[3..6].fill(AMBIENT);
        words[6] = deltas[1];
        words[7] = deltas[1];
        words[8] = AMBIENT;
        words[9] = AMBIENT;
        for (k, w) in words.iter().enumerate() {
            // Words 0..6 start at byte 0, the cliff words after the revision byte.
            let at = if k < 6 { 2 * k } else { 13 + 2 * (k - 6) };
            self.block[at..at + 2].copy_from_slice(&w.to_be_bytes());
        }
        self.block[12] = REVISION;
    }

    /// A write: the first byte sets the register pointer; the module has no writable registers.
    #[inline]
    pub fn write(&mut self, bytes: &[u8]) {
        if let Some(&p) = bytes.first() {
            self.pointer = p;
        }
    }

    /// A read from the pointer on; bytes past the block read as 0.
    #[inline]
    pub fn read(&mut self, out: &mut [u8]) {
        // The driver's read: the whole block from the start (copied without a library call).
        if let (0, Ok(block)) = (self.pointer, <&mut [u8; BLOCK_LEN]>::try_from(&mut *out)) {
            *block = self.block;
            return;
        }
        let from = (self.pointer as usize).min(BLOCK_LEN);
        let n = out.len().min(BLOCK_LEN - from);
        out[..n].copy_from_slice(&self.block[from..from + n]);
        out[n..].fill(0);
    }
}
