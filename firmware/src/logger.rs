//! The trace logger: records become frames in a bounded queue between the control loop (producer)
//! and the transmit path (consumer, e.g. a serial interrupt or the idle loop).
//!
//! The queue is a byte ring of length-prefixed entries (the bytes one record encoded to: no frame,
//! one frame, or a flushed steps frame plus the record's own) inside a `critical_section::Mutex`,
//! so a small frame costs a few bytes while a header with a 6-state machine still fits. Neither side
//! ever blocks: when an entry does not fit, the logger counts its frames as dropped and, as soon as
//! space returns, first writes an [`Overflow`] record saying how many frames were lost before the
//! current step. (The frames' sequence numbers let the reader see the same loss.)

use core::cell::RefCell;

use critical_section::Mutex;
use heapless::Deque;
use pfsm_shared::trace::frame::DELIMITER;
use pfsm_shared::trace::{
    EncodeError, End, Fault, Header, Overflow, Step, TraceWriter, MAX_FRAME, MAX_STEPS_FRAME,
};

use crate::hal::TraceSink;

/// Most bytes one entry may encode to: a record that flushes a pending steps frame writes that
/// frame and its own, and the widest record (a header with a 6-state machine) takes
/// [`MAX_FRAME`].
pub const MAX_ENTRY_BYTES: usize = MAX_STEPS_FRAME + MAX_FRAME;
/// Bytes of the length prefix stored before each frame.
const PREFIX: usize = 2;

/// One logical record to be logged.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Entry<'a> {
    Header(&'a Header),
    Step(&'a Step),
    Fault(&'a Fault),
    Overflow(&'a Overflow),
    End(&'a End),
}

/// Turns records into frames (the trace frame format lives in `pfsm_shared::trace`).
pub trait FrameEncoder {
    type Error;

    /// Writes the frame(s) of `record` into `out`, returning the bytes written: 0 when the record
    /// waits in a batch, more than one frame when a record flushes a batch before its own frame.
    fn encode(&mut self, record: Entry<'_>, out: &mut [u8]) -> Result<usize, Self::Error>;

    /// How many frames `bytes` (one `encode` output) holds, for the overflow count.
    fn frames_in(&self, bytes: &[u8]) -> u32 {
        let _ = bytes;
        1
    }
}

/// The trace frame format of `pfsm_shared::trace`: steps are batched into compressed frames, every
/// other record is a frame of its own (after the pending steps), frames end with a 0 delimiter.
impl FrameEncoder for TraceWriter {
    type Error = EncodeError;

    fn encode(&mut self, record: Entry<'_>, out: &mut [u8]) -> Result<usize, EncodeError> {
        match record {
            Entry::Header(h) => self.header(h, out),
            Entry::Step(s) => Ok(self.step(s, out)?.unwrap_or(0)),
            Entry::Fault(f) => self.fault(f, out),
            Entry::Overflow(o) => self.overflow(o, out),
            Entry::End(e) => self.end(e, out),
        }
    }

    fn frames_in(&self, bytes: &[u8]) -> u32 {
        bytes.iter().filter(|&&b| b == DELIMITER).count() as u32
    }
}

/// Why a record did not make it into the queue.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum LogError<E> {
    /// The queue was full: the frame was dropped and will be reported by an [`Overflow`] record.
    Dropped,
    /// The record could not be encoded (in [`MAX_ENTRY_BYTES`] bytes).
    Encode(E),
}

/// The bounded frame queue, `BYTES` bytes of ring, shareable as a `static`.
pub struct TraceQueue<const BYTES: usize> {
    ring: Mutex<RefCell<Deque<u8, BYTES>>>,
}

impl<const BYTES: usize> Default for TraceQueue<BYTES> {
    fn default() -> Self {
        Self::new()
    }
}

impl<const BYTES: usize> TraceQueue<BYTES> {
    pub const fn new() -> Self {
        TraceQueue {
            ring: Mutex::new(RefCell::new(Deque::new())),
        }
    }

    /// Appends one entry if it fits entirely; false (and nothing written) otherwise.
    pub fn push(&self, frame: &[u8]) -> bool {
        if frame.len() > MAX_ENTRY_BYTES {
            return false;
        }
        critical_section::with(|cs| {
            let mut ring = self.ring.borrow_ref_mut(cs);
            if BYTES - ring.len() < frame.len() + PREFIX {
                return false;
            }
            let len = (frame.len() as u16).to_le_bytes();
            for &b in len.iter().chain(frame) {
                // Cannot fail: the free space was checked above.
                let _ = ring.push_back(b);
            }
            true
        })
    }

    /// Copies the oldest entry into `out`, returning its length, without removing it.
    fn peek(&self, out: &mut [u8; MAX_ENTRY_BYTES]) -> Option<usize> {
        critical_section::with(|cs| {
            let ring = self.ring.borrow_ref_mut(cs);
            let mut bytes = ring.iter().copied();
            let len = u16::from_le_bytes([bytes.next()?, bytes.next()?]) as usize;
            for (o, b) in out.get_mut(..len)?.iter_mut().zip(bytes) {
                *o = b;
            }
            Some(len)
        })
    }

    /// Removes the oldest entry.
    fn pop(&self, len: usize) {
        critical_section::with(|cs| {
            let mut ring = self.ring.borrow_ref_mut(cs);
            for _ in 0..len + PREFIX {
                ring.pop_front();
            }
        })
    }

    /// Hands queued entries to `sink`, oldest first, until the queue is empty or the sink refuses
    /// one (which stays queued). Returns the number of entries sent. Only one transmit path may
    /// call this (single consumer).
    pub fn transmit<S: TraceSink + ?Sized>(&self, sink: &mut S) -> usize {
        let mut frame = [0u8; MAX_ENTRY_BYTES];
        let mut sent = 0;
        while let Some(len) = self.peek(&mut frame) {
            if !sink.send(&frame[..len]) {
                break;
            }
            self.pop(len);
            sent += 1;
        }
        sent
    }

    /// True if nothing is waiting.
    pub fn is_empty(&self) -> bool {
        critical_section::with(|cs| self.ring.borrow_ref(cs).is_empty())
    }

    /// Bytes in use (entries and their length prefixes).
    pub fn used(&self) -> usize {
        critical_section::with(|cs| self.ring.borrow_ref(cs).len())
    }
}

/// The producer side: encodes records and queues their frames, accounting for drops.
pub struct Logger<'q, E, const BYTES: usize> {
    queue: &'q TraceQueue<BYTES>,
    encoder: E,
    /// Frames lost since the last Overflow record made it into the queue.
    dropped: u32,
    /// Frames lost over the whole run.
    dropped_total: u32,
    scratch: [u8; MAX_ENTRY_BYTES],
}

impl<'q, E: FrameEncoder, const BYTES: usize> Logger<'q, E, BYTES> {
    pub fn new(queue: &'q TraceQueue<BYTES>, encoder: E) -> Self {
        Logger {
            queue,
            encoder,
            dropped: 0,
            dropped_total: 0,
            scratch: [0; MAX_ENTRY_BYTES],
        }
    }

    /// Frames lost so far and not yet reported by an Overflow record.
    pub fn pending_drops(&self) -> u32 {
        self.dropped
    }

    /// Frames lost over the whole run.
    pub fn dropped_total(&self) -> u32 {
        self.dropped_total
    }

    /// Queues `record`, logged during control step `step`. Never blocks.
    pub fn log(&mut self, step: u32, record: Entry<'_>) -> Result<(), LogError<E::Error>> {
        if self.dropped > 0 {
            let overflow = Overflow {
                step,
                dropped: self.dropped,
            };
            if !self.push(Entry::Overflow(&overflow))? {
                return Err(LogError::Dropped);
            }
            info!(
                "trace queue: {=u32} dropped frames reported at step {=u32}",
                overflow.dropped, step
            );
            self.dropped = 0;
        }
        let before = self.dropped;
        if self.push(record)? {
            Ok(())
        } else {
            // Once per burst: the first entry that did not fit.
            if before == 0 {
                warn!("trace queue full at step {=u32}: dropping frames", step);
            }
            Err(LogError::Dropped)
        }
    }

    /// Encodes `record` and queues its bytes; false if they did not fit (and were counted).
    fn push(&mut self, record: Entry<'_>) -> Result<bool, LogError<E::Error>> {
        let len = self
            .encoder
            .encode(record, &mut self.scratch)
            .map_err(LogError::Encode)?;
        let bytes = &self.scratch[..len];
        // An encoder that batches records (steps) writes nothing until its batch is full.
        if len == 0 || self.queue.push(bytes) {
            return Ok(true);
        }
        let frames = self.encoder.frames_in(bytes);
        self.dropped = self.dropped.saturating_add(frames);
        self.dropped_total = self.dropped_total.saturating_add(frames);
        Ok(false)
    }
}
