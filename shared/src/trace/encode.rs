//! Writing frames: one [`TraceWriter`] per robot, into buffers the caller owns.
//!
//! The writer batches steps and hands back a complete frame whenever a batch is full, cannot
//! continue (the steps are not consecutive under AutoMoDe's semantics), or runs out of room.
//! Every other record first flushes the pending batch, so a dump lists frames in step order.

use core::fmt;

use serde::Serialize;

use crate::machine::{MAX_STATES, MAX_TRANSITIONS};
use crate::trace::frame::{encode_frame, encoded_len_bound, tag, MAX_PAYLOAD, MAX_STEPS_FRAME};
use crate::trace::header::{write_header_body, Sink};
use crate::trace::steps::{StepBatch, DEFAULT_STEPS_PER_FRAME, MAX_STEPS_PER_FRAME};
use crate::trace::{
    End, Fault, Header, MissionRecord, Overflow, RunRecord, Step, FORMAT_VERSION, SWARM,
};

/// Why a record could not be written. Nothing is written and the writer is unchanged.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum EncodeError {
    /// `out` is shorter than the frame(s) may need.
    BufferTooSmall { needed: usize, available: usize },
    /// A step names a state a Chocolate-6S machine cannot have.
    StateOutOfRange { state: u8 },
    /// A step names a transition a state cannot have.
    TransitionOutOfRange { transition: u8 },
    /// The header is for another robot than the writer.
    RobotMismatch { writer: u16, header: u16 },
    /// This writer writes format version [`FORMAT_VERSION`] only.
    UnsupportedVersion { version: u8 },
    /// Robot id [`SWARM`] is reserved for run records.
    ReservedRobot,
    /// Steps per frame must be in 2..=[`MAX_STEPS_PER_FRAME`].
    StepsPerFrame { steps: usize },
    /// postcard could not serialise a field (cannot happen with the bounded record types).
    Serialize,
}

impl fmt::Display for EncodeError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match *self {
            EncodeError::BufferTooSmall { needed, available } => write!(
                f,
                "output buffer too small: {available} bytes, the frame may need {needed}"
            ),
            EncodeError::StateOutOfRange { state } => {
                write!(
                    f,
                    "state {state} is out of range (at most {MAX_STATES} states)"
                )
            }
            EncodeError::TransitionOutOfRange { transition } => write!(
                f,
                "transition {transition} is out of range (at most {MAX_TRANSITIONS} per state)"
            ),
            EncodeError::RobotMismatch { writer, header } => write!(
                f,
                "header is for robot {header} but the writer is robot {writer}'s"
            ),
            EncodeError::UnsupportedVersion { version } => write!(
                f,
                "header says format version {version}, this writer writes version {FORMAT_VERSION}"
            ),
            EncodeError::ReservedRobot => {
                write!(f, "robot id {SWARM} is reserved for run records")
            }
            EncodeError::StepsPerFrame { steps } => write!(
                f,
                "{steps} steps per frame: must be between 2 and {MAX_STEPS_PER_FRAME}"
            ),
            EncodeError::Serialize => write!(f, "a record field could not be serialised"),
        }
    }
}

impl core::error::Error for EncodeError {}

/// A payload under construction in a stack buffer.
struct Payload {
    buf: [u8; MAX_PAYLOAD],
    len: usize,
}

impl Payload {
    fn new(tag: u8, robot: u16, seq: u32) -> Result<Payload, EncodeError> {
        let mut p = Payload {
            buf: [0; MAX_PAYLOAD],
            len: 0,
        };
        p.put(&(tag, robot, seq))?;
        Ok(p)
    }

    fn sink(&mut self) -> Sink<'_> {
        Sink {
            buf: &mut self.buf,
            len: self.len,
        }
    }

    fn put<T: Serialize + ?Sized>(&mut self, value: &T) -> Result<(), EncodeError> {
        let mut sink = self.sink();
        sink.put(value).map_err(|_| EncodeError::Serialize)?;
        self.len = sink.len;
        Ok(())
    }

    fn bytes(&self) -> &[u8] {
        &self.buf[..self.len]
    }
}

/// Writes one robot's trace as frames, keeping the robot's sequence number.
#[derive(Clone, Debug)]
pub struct TraceWriter {
    robot: u16,
    seq: u32,
    next_step: u32,
    steps_per_frame: u8,
    batch: StepBatch,
}

impl TraceWriter {
    /// A writer for `robot` with [`DEFAULT_STEPS_PER_FRAME`] steps per frame.
    pub fn new(robot: u16) -> Result<TraceWriter, EncodeError> {
        TraceWriter::with_steps_per_frame(robot, DEFAULT_STEPS_PER_FRAME)
    }

    /// A writer that emits a steps frame at least every `steps` steps (2..=255): the most a robot
    /// loses if it stops without [`TraceWriter::flush`].
    pub fn with_steps_per_frame(robot: u16, steps: usize) -> Result<TraceWriter, EncodeError> {
        if robot == SWARM {
            return Err(EncodeError::ReservedRobot);
        }
        if !(2..=MAX_STEPS_PER_FRAME).contains(&steps) {
            return Err(EncodeError::StepsPerFrame { steps });
        }
        Ok(TraceWriter {
            robot,
            seq: 0,
            next_step: 0,
            steps_per_frame: steps as u8,
            batch: StepBatch::new(),
        })
    }

    pub fn robot(&self) -> u16 {
        self.robot
    }

    /// Sequence number the next frame will carry.
    pub fn next_seq(&self) -> u32 {
        self.seq
    }

    /// Index the next step will get (steps are numbered from 0 in the order they are written).
    pub fn next_step(&self) -> u32 {
        self.next_step
    }

    /// Logs the next step. Returns the length of the frame written at the start of `out` when a
    /// batch was completed, `None` while the step waits in the batch. `out` must hold
    /// [`MAX_STEPS_FRAME`] bytes.
    pub fn step(&mut self, step: &Step, out: &mut [u8]) -> Result<Option<usize>, EncodeError> {
        if step.state as usize >= MAX_STATES {
            return Err(EncodeError::StateOutOfRange { state: step.state });
        }
        if let Some(k) = step.fired {
            if k as usize >= MAX_TRANSITIONS {
                return Err(EncodeError::TransitionOutOfRange { transition: k });
            }
        }
        if out.len() < MAX_STEPS_FRAME {
            return Err(EncodeError::BufferTooSmall {
                needed: MAX_STEPS_FRAME,
                available: out.len(),
            });
        }
        let mut written = None;
        let joins = self.batch.is_empty() || self.batch.continues(step) && self.batch.fits(step);
        if !joins {
            written = Some(self.emit_steps(out)?);
        }
        self.batch.push(self.next_step, step);
        self.next_step = self.next_step.wrapping_add(1);
        if self.batch.count >= self.steps_per_frame {
            // steps_per_frame ≥ 2, so a batch just restarted above is never full here.
            written = Some(self.emit_steps(out)?);
        }
        Ok(written)
    }

    /// Writes the pending steps (if any) as a frame; returns its length (0 if none was pending).
    /// `out` must hold [`MAX_STEPS_FRAME`] bytes when steps are pending.
    pub fn flush(&mut self, out: &mut [u8]) -> Result<usize, EncodeError> {
        if self.batch.is_empty() {
            return Ok(0);
        }
        if out.len() < MAX_STEPS_FRAME {
            return Err(EncodeError::BufferTooSmall {
                needed: MAX_STEPS_FRAME,
                available: out.len(),
            });
        }
        self.emit_steps(out)
    }

    fn emit_steps(&mut self, out: &mut [u8]) -> Result<usize, EncodeError> {
        let mut p = Payload::new(tag::STEPS, self.robot, self.seq)?;
        p.put(&(self.batch.start, self.batch.first))?;
        p.len += self.batch.write_code(&mut p.buf[p.len..]);
        let n = encode_frame(p.bytes(), out)?;
        self.seq = self.seq.wrapping_add(1);
        self.batch.clear();
        Ok(n)
    }

    /// Writes the header frame (after any pending steps); returns the bytes written.
    pub fn header(&mut self, header: &Header, out: &mut [u8]) -> Result<usize, EncodeError> {
        if header.robot != self.robot {
            return Err(EncodeError::RobotMismatch {
                writer: self.robot,
                header: header.robot,
            });
        }
        if header.version != FORMAT_VERSION {
            return Err(EncodeError::UnsupportedVersion {
                version: header.version,
            });
        }
        self.record(tag::HEADER, out, |p| {
            let mut sink = p.sink();
            write_header_body(header, &mut sink).map_err(|_| EncodeError::Serialize)?;
            p.len = sink.len;
            Ok(())
        })
    }

    /// Writes a fault frame (after any pending steps); returns the bytes written.
    pub fn fault(&mut self, fault: &Fault, out: &mut [u8]) -> Result<usize, EncodeError> {
        self.record(tag::FAULT, out, |p| {
            p.put(&(fault.step, fault.device.code(), fault.kind.code()))
        })
    }

    /// Writes an overflow frame (after any pending steps); returns the bytes written.
    pub fn overflow(&mut self, overflow: &Overflow, out: &mut [u8]) -> Result<usize, EncodeError> {
        self.record(tag::OVERFLOW, out, |p| {
            p.put(&(overflow.step, overflow.dropped))
        })
    }

    /// Writes the end frame (after any pending steps); returns the bytes written.
    pub fn end(&mut self, end: &End, out: &mut [u8]) -> Result<usize, EncodeError> {
        self.record(tag::END, out, |p| p.put(&end.steps))
    }

    /// Flushes pending steps, then writes one record frame after them, checking room first so a
    /// failure changes nothing.
    fn record(
        &mut self,
        tag: u8,
        out: &mut [u8],
        body: impl FnOnce(&mut Payload) -> Result<(), EncodeError>,
    ) -> Result<usize, EncodeError> {
        let pending = !self.batch.is_empty();
        let seq = self.seq.wrapping_add(pending as u32);
        let mut p = Payload::new(tag, self.robot, seq)?;
        body(&mut p)?;
        let needed = if pending { MAX_STEPS_FRAME } else { 0 } + encoded_len_bound(p.len);
        if out.len() < needed {
            return Err(EncodeError::BufferTooSmall {
                needed,
                available: out.len(),
            });
        }
        let mut n = 0;
        if pending {
            n = self.emit_steps(out)?;
        }
        n += encode_frame(p.bytes(), &mut out[n..])?;
        self.seq = seq.wrapping_add(1);
        Ok(n)
    }
}

/// Writes the run record frame (robot [`SWARM`], sequence number `seq`: 0 for the first run
/// record a tool appends); returns its length.
pub fn encode_run(run: &RunRecord, seq: u32, out: &mut [u8]) -> Result<usize, EncodeError> {
    let mut p = Payload::new(tag::RUN, SWARM, seq)?;
    p.put(&(run.run, run.score, run.robots, run.steps))?;
    encode_frame(p.bytes(), out)
}

/// Writes the mission record frame (robot [`SWARM`], sequence number `seq`: 1 after the run
/// record); returns its length.
pub fn encode_mission(
    mission: &MissionRecord,
    seq: u32,
    out: &mut [u8],
) -> Result<usize, EncodeError> {
    let mut p = Payload::new(tag::MISSION, SWARM, seq)?;
    p.put(&(
        mission.mission.code(),
        mission.rab_range,
        mission.light_intensity,
        mission.wheel_noise,
        mission.proximity_noise,
        mission.light_noise,
        mission.ground_noise,
        mission.packet_loss,
    ))?;
    encode_frame(p.bytes(), out)
}
