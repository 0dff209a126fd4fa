//! Reading a dump: split on 0x00, undo COBS, check the CRC, parse, expand steps.
//!
//! Damage never stops the reader: a chunk that is not a frame is counted and skipped, and its tail
//! is searched for a frame whose delimiter survived (a lost or flipped delimiter glues a frame to
//! its damaged predecessor). Everything found is counted in a [`DamageReport`].

use heapless::Vec;

use crate::trace::frame::{decode_frame, single_block_payload, tag, FrameError, MAX_FRAME};
use crate::trace::header::parse_header_body;
use crate::trace::steps::{decode_steps, StepBuffer, CODE_PADDING};
use crate::trace::{
    Device, End, Fault, FaultKind, MissionKind, MissionRecord, Overflow, Record, RunRecord,
    FORMAT_VERSION, SWARM,
};

/// Robots whose sequence numbers a report tracks one by one.
pub const MAX_TRACKED_ROBOTS: usize = 128;

/// Sequence-number bookkeeping for one robot.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct RobotReport {
    pub robot: u16,
    /// Frames read from this robot (any tag).
    pub frames: u64,
    /// Places where the sequence number jumped forward.
    pub gaps: u64,
    /// Frames those jumps skipped (a robot's first frame is 0, so a lost header counts).
    pub missing_frames: u64,
    /// Frames whose sequence number did not exceed the previous one (duplicate, reordered or the
    /// robot restarted).
    pub regressions: u64,
    /// Sequence number of the robot's last frame read.
    pub last_seq: u32,
}

/// What a reader met in a dump besides good frames.
#[derive(Clone, Debug, Default, PartialEq, Eq)]
pub struct DamageReport {
    /// Bytes read.
    pub bytes: u64,
    /// Frames whose CRC matched.
    pub frames: u64,
    /// Chunks whose COBS block is broken.
    pub cobs_errors: u64,
    /// Chunks longer than any frame.
    pub oversized: u64,
    /// Chunks too short for a CRC or whose CRC does not match.
    pub bad_crc: u64,
    /// Frames with a good CRC whose payload does not parse (bad field, trailing bytes...).
    pub malformed: u64,
    /// Frames with a tag this version does not know (written by a newer writer).
    pub unknown_tags: u64,
    /// Frames recovered from the tail of a damaged chunk.
    pub resynchronised: u64,
    /// Bytes in chunks (or chunk heads) that yielded no frame.
    pub damaged_bytes: u64,
    /// Bytes after the last delimiter (a dump cut short).
    pub truncated_tail: u64,
    /// Headers with a format version above [`FORMAT_VERSION`].
    pub newer_versions: u64,
    /// Sum over robots of [`RobotReport::gaps`].
    pub sequence_gaps: u64,
    /// Sum over robots of [`RobotReport::missing_frames`].
    pub missing_frames: u64,
    /// Sum over robots of [`RobotReport::regressions`].
    pub sequence_regressions: u64,
    /// Per robot, in order of first appearance (the first [`MAX_TRACKED_ROBOTS`] robots).
    pub robots: Vec<RobotReport, MAX_TRACKED_ROBOTS>,
    /// Frames from robots beyond [`MAX_TRACKED_ROBOTS`], whose gaps are not tracked.
    pub untracked_frames: u64,
}

impl DamageReport {
    /// True if nothing was damaged, lost or unreadable.
    pub fn is_clean(&self) -> bool {
        self.cobs_errors == 0
            && self.oversized == 0
            && self.bad_crc == 0
            && self.malformed == 0
            && self.unknown_tags == 0
            && self.damaged_bytes == 0
            && self.truncated_tail == 0
            && self.sequence_gaps == 0
            && self.sequence_regressions == 0
    }

    /// The bookkeeping for `robot`, if it was tracked.
    pub fn robot(&self, robot: u16) -> Option<&RobotReport> {
        self.robots.iter().find(|r| r.robot == robot)
    }

    fn count(&mut self, e: FrameError) {
        match e {
            FrameError::Cobs => self.cobs_errors += 1,
            FrameError::Oversized => self.oversized += 1,
            FrameError::BadCrc => self.bad_crc += 1,
        }
    }

    /// Counts a frame from `robot` with sequence number `seq`. `slots` remembers, per low byte
    /// of a robot id, the slot of the last robot seen with it: frames of a swarm's robots come
    /// interleaved, so a single last-robot hint would miss almost every time.
    fn track(&mut self, robot: u16, seq: u32, slots: &mut RobotSlots) {
        let key = robot as u8 as usize;
        let hint = slots[key] as usize;
        let slot = match self.robots.get(hint) {
            Some(r) if r.robot == robot => Some(hint),
            _ => self.robots.iter().position(|r| r.robot == robot),
        };
        let slot = match slot {
            Some(i) => i,
            None => {
                let fresh = RobotReport {
                    robot,
                    ..RobotReport::default()
                };
                if self.robots.push(fresh).is_err() {
                    self.untracked_frames += 1;
                    return;
                }
                self.robots.len() - 1
            }
        };
        // `slot` < MAX_TRACKED_ROBOTS = 128, so it fits the map's u8.
        slots[key] = slot as u8;
        let r = &mut self.robots[slot];
        let expected = if r.frames == 0 {
            0
        } else {
            r.last_seq.wrapping_add(1)
        };
        if seq > expected {
            r.gaps += 1;
            r.missing_frames += (seq - expected) as u64;
            self.sequence_gaps += 1;
            self.missing_frames += (seq - expected) as u64;
        } else if seq < expected {
            r.regressions += 1;
            self.sequence_regressions += 1;
        }
        r.frames += 1;
        r.last_seq = seq;
    }
}

/// Per low byte of a robot id, the [`DamageReport::robots`] slot last used by such a robot.
type RobotSlots = [u8; 256];

const _: () = assert!(MAX_TRACKED_ROBOTS <= 256);

/// A payload that parsed but is not a valid record.
struct Malformed;

/// What one chunk of the dump gave.
///
/// Kept to a byte: a record (whose header variant holds a whole machine) waits in
/// [`Decoder::record`] instead, so that the steps frames making up most of a dump do not move a
/// record-sized value around.
enum Chunk {
    /// Nothing to hand out (damaged, unknown or malformed).
    Nothing,
    /// A steps frame, expanded into the decoder's step buffer.
    Steps,
    /// A record, waiting in [`Decoder::record`].
    Record,
}

/// Where the payload of a frame whose CRC matched lies.
#[derive(Clone, Copy)]
enum Payload {
    /// In the dump, `len` bytes from `start` (a frame of one COBS block).
    Dump { start: usize, len: usize },
    /// In [`Decoder::scratch`], its first `len` bytes (COBS undone).
    Scratch { len: usize },
}

/// Iterates over the records of a dump, in dump order, expanding steps frames into steps.
/// [`Decoder::report`] says what was damaged so far; it is complete once the iterator is done.
pub struct Decoder<'a> {
    input: &'a [u8],
    pos: usize,
    scratch: [u8; MAX_FRAME + CODE_PADDING],
    steps: StepBuffer,
    steps_robot: u16,
    steps_start: u32,
    steps_len: usize,
    steps_next: usize,
    robot_slots: RobotSlots,
    /// The record of the last chunk, when it was [`Chunk::Record`].
    record: Option<Record>,
    report: DamageReport,
}

impl<'a> Decoder<'a> {
    pub fn new(input: &'a [u8]) -> Decoder<'a> {
        Decoder {
            input,
            pos: 0,
            scratch: [0; MAX_FRAME + CODE_PADDING],
            steps: StepBuffer::new(),
            steps_robot: 0,
            steps_start: 0,
            steps_len: 0,
            steps_next: 0,
            robot_slots: [0; 256],
            record: None,
            report: DamageReport {
                bytes: input.len() as u64,
                ..DamageReport::default()
            },
        }
    }

    /// What was met so far.
    pub fn report(&self) -> &DamageReport {
        &self.report
    }

    /// The report, once the records are no longer wanted (the rest of the dump is still read).
    pub fn finish(mut self) -> DamageReport {
        while self.next_chunk().is_some() {}
        self.report
    }

    /// Reads the next chunk; `None` at the end of the dump.
    fn next_chunk(&mut self) -> Option<Chunk> {
        let rest = self.input.get(self.pos..)?;
        if rest.is_empty() {
            return None;
        }
        let Some(len) = find_delimiter(rest) else {
            self.report.truncated_tail += rest.len() as u64;
            self.pos = self.input.len();
            return None;
        };
        let at = self.pos;
        self.pos += len + 1;
        if len == 0 {
            return Some(Chunk::Nothing);
        }
        Some(self.chunk(at, len))
    }

    /// Reads the chunk of `len` bytes at `at` in the dump.
    fn chunk(&mut self, at: usize, len: usize) -> Chunk {
        let input = self.input;
        let chunk = &input[at..at + len];
        // Most frames are one COBS block, read where it lies when the dump holds the padding the
        // step decoder may read past the payload (its CRC, the delimiter and three bytes more).
        if let Some(payload) = single_block_payload(chunk) {
            if at + 1 + payload.len() + CODE_PADDING <= input.len() {
                return self.frame(Payload::Dump {
                    start: at + 1,
                    len: payload.len(),
                });
            }
        }
        let e = match decode_frame(chunk, &mut self.scratch) {
            Ok(payload) => {
                let len = payload.len();
                return self.frame(Payload::Scratch { len });
            }
            Err(e) => e,
        };
        self.report.count(e);
        // The longest tail of the chunk that is a whole frame, if any.
        let first = chunk.len().saturating_sub(MAX_FRAME - 1).max(1);
        for start in first..chunk.len() {
            let tail = &chunk[start..];
            if !cobs_chain_fits(tail) {
                continue;
            }
            if let Ok(payload) = decode_frame(tail, &mut self.scratch) {
                let len = payload.len();
                self.report.resynchronised += 1;
                self.report.damaged_bytes += start as u64;
                return self.frame(Payload::Scratch { len });
            }
        }
        self.report.damaged_bytes += chunk.len() as u64;
        Chunk::Nothing
    }

    /// Parses the payload at `at` (its CRC matched).
    fn frame(&mut self, at: Payload) -> Chunk {
        self.report.frames += 1;
        // The payload is `buf[start..end]`, followed by at least `CODE_PADDING` bytes of `buf`.
        let (buf, start, end) = match at {
            Payload::Dump { start, len } => (self.input, start, start + len),
            Payload::Scratch { len } => (&self.scratch[..], 0, len),
        };
        let payload = &buf[start..end];
        let Some(((kind, robot, seq), body)) = parse_prefix(payload) else {
            self.report.malformed += 1;
            return Chunk::Nothing;
        };
        self.report.track(robot, seq, &mut self.robot_slots);
        let parsed = match kind {
            tag::HEADER => parse_header_body(robot, body)
                .map(Record::Header)
                .map_err(|_| Malformed),
            tag::STEPS => {
                let parsed = match varint_u32(body) {
                    Some((start, &[first, ref code @ ..])) => {
                        let padded = &buf[end - code.len()..end + CODE_PADDING];
                        decode_steps(first, padded, &mut self.steps)
                            .map(|count| (start, count))
                            .map_err(|_| Malformed)
                    }
                    _ => Err(Malformed),
                };
                match parsed {
                    Ok((start, count)) if robot != SWARM => {
                        self.steps_robot = robot;
                        self.steps_start = start;
                        self.steps_len = count;
                        self.steps_next = 0;
                        return Chunk::Steps;
                    }
                    _ => Err(Malformed),
                }
            }
            tag::FAULT => parse_fault(body).map(|fault| Record::Fault { robot, fault }),
            tag::OVERFLOW => {
                parse_overflow(body).map(|overflow| Record::Overflow { robot, overflow })
            }
            tag::END => parse_end(body).map(|end| Record::End { robot, end }),
            tag::RUN => parse_run(body).map(Record::Run),
            tag::MISSION => parse_mission(body).map(Record::Mission),
            _ => {
                self.report.unknown_tags += 1;
                return Chunk::Nothing;
            }
        };
        match parsed {
            Ok(record)
                if (record.robot() == SWARM) == (kind == tag::RUN || kind == tag::MISSION) =>
            {
                if let Record::Header(h) = &record {
                    if h.version > FORMAT_VERSION {
                        self.report.newer_versions += 1;
                    }
                }
                self.record = Some(record);
                Chunk::Record
            }
            _ => {
                self.report.malformed += 1;
                Chunk::Nothing
            }
        }
    }

    /// Hands every record to `f`, then returns the report.
    fn drain(mut self, f: &mut impl FnMut(Record)) -> DamageReport {
        while let Some(chunk) = self.next_chunk() {
            match chunk {
                Chunk::Nothing => {}
                Chunk::Record => {
                    if let Some(r) = self.record.take() {
                        f(r);
                    }
                }
                Chunk::Steps => {
                    let (robot, start) = (self.steps_robot, self.steps_start);
                    let mut index = start;
                    for step in self.steps.steps(self.steps_len) {
                        f(Record::Step { robot, index, step });
                        index = index.wrapping_add(1);
                    }
                    self.steps_len = 0;
                }
            }
        }
        self.report
    }
}

impl Iterator for Decoder<'_> {
    type Item = Record;

    /// Inlined into the caller: most records are steps already decoded into the step buffer.
    #[inline]
    fn next(&mut self) -> Option<Record> {
        if self.steps_next < self.steps_len {
            let i = self.steps_next;
            self.steps_next += 1;
            return Some(Record::Step {
                robot: self.steps_robot,
                index: self.steps_start.wrapping_add(i as u32),
                step: self.steps.get(i),
            });
        }
        self.next_frame_record()
    }
}

impl Decoder<'_> {
    /// The first record of the next frame that has any (the step buffer is used up).
    fn next_frame_record(&mut self) -> Option<Record> {
        loop {
            match self.next_chunk()? {
                Chunk::Nothing => {}
                Chunk::Steps if self.steps_len == 0 => {}
                Chunk::Steps => {
                    self.steps_next = 1;
                    return Some(Record::Step {
                        robot: self.steps_robot,
                        index: self.steps_start,
                        step: self.steps.get(0),
                    });
                }
                Chunk::Record => {
                    if let Some(r) = self.record.take() {
                        return Some(r);
                    }
                }
            }
        }
    }
}

/// Decodes a whole dump, handing each record to `f` in dump order; returns what was damaged.
pub fn decode_all(input: &[u8], mut f: impl FnMut(Record)) -> DamageReport {
    Decoder::new(input).drain(&mut f)
}

/// Index of the first 0x00 in `bytes`, eight bytes at a time.
fn find_delimiter(bytes: &[u8]) -> Option<usize> {
    const ONES: u64 = 0x0101_0101_0101_0101;
    const HIGHS: u64 = 0x8080_8080_8080_8080;
    let mut words = bytes.chunks_exact(8);
    let mut at = 0;
    for word in &mut words {
        let w = u64::from_le_bytes([
            word[0], word[1], word[2], word[3], word[4], word[5], word[6], word[7],
        ]);
        // The lowest flagged byte is the first zero byte (flags above it may be false).
        let zeros = w.wrapping_sub(ONES) & !w & HIGHS;
        if zeros != 0 {
            return Some(at + zeros.trailing_zeros() as usize / 8);
        }
        at += 8;
    }
    words
        .remainder()
        .iter()
        .position(|&b| b == 0)
        .map(|i| at + i)
}

/// True if the COBS length codes starting at `tail[0]` end exactly at the end of `tail`: the cheap
/// test a frame candidate must pass before its CRC is computed.
fn cobs_chain_fits(tail: &[u8]) -> bool {
    let mut i = 0usize;
    while let Some(&code) = tail.get(i) {
        if code == 0 {
            return false;
        }
        i += code as usize;
    }
    i == tail.len()
}

/// Tag, robot and sequence number: the prefix of every payload.
type Prefix = (u8, u16, u32);

/// The prefix every payload starts with, `(tag u8, robot varint u16, seq varint u32)`, and the
/// body after it. Parsed by hand rather than through postcard because every frame pays for it;
/// the varints are postcard's (LEB128, low group first, the last byte of a full-width varint
/// limited to the type's remaining bits).
#[inline]
fn parse_prefix(payload: &[u8]) -> Option<(Prefix, &[u8])> {
    let (&kind, rest) = payload.split_first()?;
    let (robot, rest) = varint_u16(rest)?;
    let (seq, rest) = varint_u32(rest)?;
    Some(((kind, robot, seq), rest))
}

/// A postcard varint u16 at the start of `bytes` (at most 3 bytes, the third at most 0b11).
#[inline]
fn varint_u16(bytes: &[u8]) -> Option<(u16, &[u8])> {
    let (value, rest) = varint::<3>(bytes, 0b11)?;
    Some((value as u16, rest))
}

/// A postcard varint u32 at the start of `bytes` (at most 5 bytes, the fifth at most 0b1111).
#[inline]
fn varint_u32(bytes: &[u8]) -> Option<(u32, &[u8])> {
    varint::<5>(bytes, 0b1111)
}

/// A LEB128 varint of at most `MAX` bytes whose `MAX`th byte is at most `last_max`.
#[inline(always)]
fn varint<const MAX: usize>(bytes: &[u8], last_max: u8) -> Option<(u32, &[u8])> {
    let mut value = 0u32;
    for i in 0..MAX {
        let b = *bytes.get(i)?;
        value |= ((b & 0x7F) as u32) << (7 * i);
        if b & 0x80 == 0 {
            if i == MAX - 1 && b > last_max {
                return None;
            }
            return Some((value, &bytes[i + 1..]));
        }
    }
    None
}

/// The whole `body` as one postcard value, with nothing left over.
fn exact<'de, T: serde::Deserialize<'de>>(body: &'de [u8]) -> Result<T, Malformed> {
    match postcard::take_from_bytes::<T>(body) {
        Ok((value, [])) => Ok(value),
        _ => Err(Malformed),
    }
}

fn parse_fault(body: &[u8]) -> Result<Fault, Malformed> {
    let (step, device, kind) = exact::<(u32, u8, u8)>(body)?;
    Ok(Fault {
        step,
        device: Device::from_code(device),
        kind: FaultKind::from_code(kind),
    })
}

fn parse_overflow(body: &[u8]) -> Result<Overflow, Malformed> {
    let (step, dropped) = exact::<(u32, u32)>(body)?;
    Ok(Overflow { step, dropped })
}

fn parse_end(body: &[u8]) -> Result<End, Malformed> {
    Ok(End {
        steps: exact::<u32>(body)?,
    })
}

fn parse_run(body: &[u8]) -> Result<RunRecord, Malformed> {
    let (run, score, robots, steps) = exact::<(u32, f64, u16, u32)>(body)?;
    Ok(RunRecord {
        run,
        score,
        robots,
        steps,
    })
}

/// A mission record; an unknown mission code or a non-finite or negative setting is malformed.
fn parse_mission(body: &[u8]) -> Result<MissionRecord, Malformed> {
    let (code, rab_range, light_intensity, wheel, proximity, light, ground, loss) =
        exact::<(u8, f32, f32, f32, f32, f32, f32, f32)>(body)?;
    let mission = MissionKind::from_code(code).ok_or(Malformed)?;
    let settings = [
        rab_range,
        light_intensity,
        wheel,
        proximity,
        light,
        ground,
        loss,
    ];
    if !settings.iter().all(|v| v.is_finite() && *v >= 0.0) || loss > 1.0 {
        return Err(Malformed);
    }
    Ok(MissionRecord {
        mission,
        rab_range,
        light_intensity,
        wheel_noise: wheel,
        proximity_noise: proximity,
        light_noise: light,
        ground_noise: ground,
        packet_loss: loss,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The hand-written prefix parser accepts exactly what postcard accepts, with the same values
    /// and the same remainder.
    #[test]
    fn the_prefix_parser_agrees_with_postcard() {
        let mut state = 0x2545_F491_4F6C_DD1Du64;
        let mut buf = [0u8; 12];
        for case in 0..200_000u32 {
            for b in buf.iter_mut() {
                state ^= state << 13;
                state ^= state >> 7;
                state ^= state << 17;
                // Mostly continuation bytes, so that long and overlong varints are common.
                *b = if case % 2 == 0 {
                    state as u8 | 0x80
                } else {
                    state as u8
                };
                if state >> 60 == 0 {
                    *b &= 0x7F;
                }
            }
            let len = case as usize % (buf.len() + 1);
            let bytes = &buf[..len];
            let ours = parse_prefix(bytes);
            let theirs = postcard::take_from_bytes::<(u8, u16, u32)>(bytes).ok();
            assert_eq!(ours, theirs, "{bytes:02x?}");
            let ours = varint_u32(bytes);
            let theirs = postcard::take_from_bytes::<u32>(bytes).ok();
            assert_eq!(ours, theirs, "{bytes:02x?}");
        }
        assert_eq!(varint_u16(&[0xff, 0xff, 0x03]), Some((0xffff, &[][..])));
        assert_eq!(varint_u16(&[0xff, 0xff, 0x04]), None);
        assert_eq!(
            varint_u32(&[0xff, 0xff, 0xff, 0xff, 0x0f, 9]),
            Some((u32::MAX, &[9][..]))
        );
        assert_eq!(varint_u32(&[0xff, 0xff, 0xff, 0xff, 0x10]), None);
        assert_eq!(varint_u32(&[0x80, 0x00]), Some((0, &[][..])));
    }
}
