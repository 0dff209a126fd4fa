//! One robot's I²C bus with the extension boards on it, and seeded fault injection.
//!
//! Faults are drawn per transaction, in this order, each only if its chance is above zero (so a
//! fault-free run draws nothing): the addressed device does not acknowledge (NACK of the address,
//! the device is untouched); the transaction is lost to a bus error (the device is untouched);
//! then, per byte written or read, the byte has one random bit flipped. An absent ground module
//! never acknowledges. Every draw comes from the robot's own fault stream, so a run is the same
//! for a seed whatever else happens in the swarm.

use core::cell::RefCell;
use core::fmt;
use std::rc::Rc;

use embedded_hal::i2c::{ErrorKind, ErrorType, I2c, NoAcknowledgeSource, Operation};

use super::ground::{self, GroundBoard};
use super::rab::{self, RabBoard};
use crate::rng::SplitMix64;

/// Fault probabilities of one bus.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct BusFaults {
    /// Chance that a transaction's address is not acknowledged.
    pub nack_chance: f64,
    /// Chance that a transaction is lost to a bus error.
    pub drop_chance: f64,
    /// Chance that a byte on the bus has one bit flipped.
    pub corrupt_chance: f64,
}

impl BusFaults {
    pub const NONE: BusFaults = BusFaults {
        nack_chance: 0.0,
        drop_chance: 0.0,
        corrupt_chance: 0.0,
    };

    /// Checks that every chance is a probability; names the first that is not.
    pub fn validate(&self) -> Result<(), &'static str> {
        for (name, p) in [
            ("NACK chance", self.nack_chance),
            ("drop chance", self.drop_chance),
            ("corrupt chance", self.corrupt_chance),
        ] {
            if !(0.0..=1.0).contains(&p) {
                return Err(name);
            }
        }
        Ok(())
    }

    pub fn is_none(&self) -> bool {
        *self == BusFaults::NONE
    }
}

/// What the bus saw, for reports and tests.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct BusStats {
    pub transactions: u64,
    pub nacks: u64,
    pub drops: u64,
    pub corrupted_bytes: u64,
}

/// The error a transaction ends with.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum BusError {
    /// Nobody acknowledged the address.
    Nack,
    /// The transaction was lost (bus error).
    Lost,
}

impl fmt::Display for BusError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            BusError::Nack => write!(f, "address not acknowledged"),
            BusError::Lost => write!(f, "transaction lost to a bus error"),
        }
    }
}

impl std::error::Error for BusError {}

impl embedded_hal::i2c::Error for BusError {
    fn kind(&self) -> ErrorKind {
        match self {
            BusError::Nack => ErrorKind::NoAcknowledge(NoAcknowledgeSource::Address),
            BusError::Lost => ErrorKind::Bus,
        }
    }
}

/// The fault stream (SplitMix64, seeded per robot).
#[derive(Clone, Debug)]
struct FaultStream(SplitMix64);

impl FaultStream {
    /// True with probability `p` (no draw when p is 0).
    fn chance(&mut self, p: f64) -> bool {
        p > 0.0 && ((self.0.next_u64() >> 11) as f64 * (1.0 / (1u64 << 53) as f64)) < p
    }
}

/// The bus and the boards on it.
#[derive(Clone, Debug)]
pub struct Bus {
    /// The ground module, `None` if not fitted.
    pub ground: Option<GroundBoard>,
    pub rab: RabBoard,
    faults: BusFaults,
    /// Some fault chance is above zero (a fault-free bus skips every draw at one test).
    faulty: bool,
    stream: FaultStream,
    pub stats: BusStats,
}

impl Bus {
    /// A bus with both boards (the ground module only if `ground_fitted`) whose faults are drawn
    /// from a stream seeded by `fault_seed`.
    pub fn new(ground_fitted: bool, faults: BusFaults, fault_seed: u64) -> Bus {
        Bus {
            ground: ground_fitted.then(GroundBoard::default),
            rab: RabBoard::default(),
            faults,
            faulty: !faults.is_none(),
            stream: FaultStream(SplitMix64(fault_seed)),
            stats: BusStats::default(),
        }
    }

    /// Flips one bit of `byte` with the corruption chance.
    fn corrupt(&mut self, byte: &mut u8) {
        if self.stream.chance(self.faults.corrupt_chance) {
            *byte ^= 1 << (self.stream.0.next_u64() >> 61);
            self.stats.corrupted_bytes += 1;
        }
    }

    #[inline]
    fn write_to(&mut self, address: u8, bytes: &[u8]) {
        match address {
            ground::ADDRESS => {
                if let Some(g) = self.ground.as_mut() {
                    g.write(bytes);
                }
            }
            _ => self.rab.write(bytes),
        }
    }

    /// A write whose bytes may be corrupted on the way (the boards take at most two bytes per
    /// write; a longer one is cut at 32).
    #[cold]
    fn write_corrupted(&mut self, address: u8, bytes: &[u8]) {
        let mut copy = [0u8; 32];
        let n = bytes.len().min(copy.len());
        copy[..n].copy_from_slice(&bytes[..n]);
        for b in &mut copy[..n] {
            self.corrupt(b);
        }
        self.write_to(address, &copy[..n]);
    }

    /// Counts a transaction to `address` and draws whether it is acknowledged and whether it
    /// survives the bus; the boards are untouched unless it does.
    #[inline]
    fn admit(&mut self, address: u8) -> Result<(), BusError> {
        self.stats.transactions += 1;
        let present = match address {
            ground::ADDRESS => self.ground.is_some(),
            rab::ADDRESS => true,
            _ => false,
        };
        if !present || (self.faulty && self.stream.chance(self.faults.nack_chance)) {
            self.stats.nacks += 1;
            return Err(BusError::Nack);
        }
        if self.faulty && self.stream.chance(self.faults.drop_chance) {
            self.stats.drops += 1;
            return Err(BusError::Lost);
        }
        Ok(())
    }

    #[inline]
    fn read_from(&mut self, address: u8, buf: &mut [u8]) {
        match address {
            ground::ADDRESS => {
                if let Some(g) = self.ground.as_mut() {
                    g.read(buf);
                }
            }
            _ => self.rab.read(buf),
        }
    }

    /// The operations of an admitted transaction.
    fn perform(&mut self, address: u8, operations: &mut [Operation<'_>]) {
        let corrupting = self.faults.corrupt_chance > 0.0;
        for op in operations.iter_mut() {
            match op {
                Operation::Write(bytes) if corrupting => self.write_corrupted(address, bytes),
                Operation::Write(bytes) => self.write_to(address, bytes),
                Operation::Read(buf) => {
                    self.read_from(address, buf);
                    if corrupting {
                        for b in buf.iter_mut() {
                            self.corrupt(b);
                        }
                    }
                }
            }
        }
    }

    /// One transaction to `address`, as `embedded_hal::i2c::I2c::transaction` defines it.
    pub fn transaction(
        &mut self,
        address: u8,
        operations: &mut [Operation<'_>],
    ) -> Result<(), BusError> {
        self.admit(address)?;
        self.perform(address, operations);
        Ok(())
    }

    /// A write then a read in one transaction (the drivers' register read): the same as
    /// [`Bus::transaction`] with those two operations, without building them when no byte can be
    /// corrupted — the simulation's most frequent bus call.
    ///
    /// On a fault-free bus a board that is there takes a short path that can be inlined into the
    /// driver (nothing to draw): the range-and-bearing board's register reads (ten per message) and
    /// the ground module's block read.
    #[inline]
    pub fn write_read(
        &mut self,
        address: u8,
        write: &[u8],
        read: &mut [u8],
    ) -> Result<(), BusError> {
        if !self.faulty {
            match (address, self.ground.as_mut()) {
                (rab::ADDRESS, _) => {
                    self.stats.transactions += 1;
                    self.rab.write(write);
                    self.rab.read(read);
                    return Ok(());
                }
                (ground::ADDRESS, Some(g)) => {
                    self.stats.transactions += 1;
                    g.write(write);
                    g.read(read);
                    return Ok(());
                }
                _ => {}
            }
        }
        self.write_read_admitted(address, write, read)
    }

    /// [`Bus::write_read`] through [`Bus::admit`]: faults drawn, any address.
    #[inline(never)]
    fn write_read_admitted(
        &mut self,
        address: u8,
        write: &[u8],
        read: &mut [u8],
    ) -> Result<(), BusError> {
        self.admit(address)?;
        if self.faulty && self.faults.corrupt_chance > 0.0 {
            self.perform(
                address,
                &mut [Operation::Write(write), Operation::Read(read)],
            );
        } else {
            self.write_to(address, write);
            self.read_from(address, read);
        }
        Ok(())
    }

    /// A write-only transaction; the same as [`Bus::transaction`] with that one operation (the
    /// range-and-bearing board's register writes on a fault-free bus take a short path).
    #[inline]
    pub fn write(&mut self, address: u8, write: &[u8]) -> Result<(), BusError> {
        if !self.faulty && address == rab::ADDRESS {
            self.stats.transactions += 1;
            self.rab.write(write);
            return Ok(());
        }
        self.write_admitted(address, write)
    }

    /// [`Bus::write`] through [`Bus::admit`]: faults drawn, any address.
    #[inline(never)]
    fn write_admitted(&mut self, address: u8, write: &[u8]) -> Result<(), BusError> {
        self.admit(address)?;
        if self.faulty && self.faults.corrupt_chance > 0.0 {
            self.write_corrupted(address, write);
        } else {
            self.write_to(address, write);
        }
        Ok(())
    }
}

/// A handle on a robot's bus; the ground and range-and-bearing drivers each own one, the
/// simulation keeps another to latch new readings into the boards.
#[derive(Clone, Debug)]
pub struct SimI2c(pub Rc<RefCell<Bus>>);

impl ErrorType for SimI2c {
    type Error = BusError;
}

impl I2c for SimI2c {
    fn transaction(
        &mut self,
        address: u8,
        operations: &mut [Operation<'_>],
    ) -> Result<(), BusError> {
        self.0.borrow_mut().transaction(address, operations)
    }

    #[inline]
    fn write_read(&mut self, address: u8, write: &[u8], read: &mut [u8]) -> Result<(), BusError> {
        self.0.borrow_mut().write_read(address, write, read)
    }

    #[inline]
    fn write(&mut self, address: u8, write: &[u8]) -> Result<(), BusError> {
        self.0.borrow_mut().write(address, write)
    }
}
