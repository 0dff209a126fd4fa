//! The trace: what a robot logs so that the host can recompute, at every step, the probability of
//! what happened under the machine that ran and under any modified machine.
//!
//! - [`record`]: the logical records;
//! - [`frame`]: the envelope, `COBS(payload ‖ CRC-32) ‖ 0x00`;
//! - [`header`]: the header frame's body, with the machine in compact form;
//! - [`steps`]: the compressed step code inside steps frames;
//! - [`encode`]: [`TraceWriter`], one per robot, writing frames into the caller's buffers;
//! - [`decode`]: [`Decoder`] and [`decode_all`], reading a dump whatever its damage.
//!
//! The byte layout is specified, with golden vectors, in `docs/trace-format.md`.

pub mod decode;
pub mod encode;
pub mod frame;
pub mod header;
pub mod record;
pub mod steps;

pub use decode::{decode_all, DamageReport, Decoder, RobotReport, MAX_TRACKED_ROBOTS};
pub use encode::{encode_mission, encode_run, EncodeError, TraceWriter};
pub use frame::{MAX_FRAME, MAX_STEPS_FRAME};
pub use record::*;
pub use steps::{DEFAULT_STEPS_PER_FRAME, MAX_STEPS_PER_FRAME};
