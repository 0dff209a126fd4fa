//! The step code: a batch of consecutive steps as a bit string, most significant bit first.
//!
//! A steps frame says where its batch starts (step index, state, entering flag, ground class), so
//! it decodes without any other frame. Then, per step:
//!
//! 1. if the previous step of the batch fired a transition: 3 bits, the state entered (entering is
//!    then true); otherwise the state carries over and entering is false;
//! 2. events, at most one of each: `11111 0 gg` the ground class becomes `gg`; `11111 1 kk`
//!    transition `kk` fired at this step;
//! 3. the neighbour count, which ends the step: `0` → 0, `10` → 1, `110` → 2, `1110` → 3,
//!    `11110 xxxx` → 4 + x for x < 15, `11110 1111 yyyyyyyy` → y.
//!
//! The code is padded with 1 bits to a whole byte. No step code shorter than 8 bits is all ones,
//! so the batch ends where fewer than 8 bits are left and all of them are ones: the frame needs no
//! step count.
//!
//! Why this code: the neighbour count is what changes from step to step, and with 85 % of
//! range-and-bearing packets lost it is mostly 0 or 1, so a unary code costs 1–2 bits a step;
//! ground changes and firings are rare events, and the destination of a firing is written rather
//! than looked up in the machine so that a frame decodes even when the header frame was lost.

use crate::machine::{MAX_STATES, MAX_TRANSITIONS};
use crate::observation::{Ground, Observation};
use crate::trace::Step;

/// Most steps one frame may hold (what a reader's step buffer holds).
pub const MAX_STEPS_PER_FRAME: usize = 255;
/// Steps per frame unless the writer is told otherwise: a robot that dies loses at most this many.
pub const DEFAULT_STEPS_PER_FRAME: usize = 64;
/// Room for the step code in a steps frame, chosen so a steps frame never exceeds
/// [`super::frame::MAX_STEPS_FRAME`]: prefix ≤ 16 bytes, + 232 code bytes + CRC 4 = 252 bytes,
/// + 1 COBS code byte + 1 delimiter = 254.
pub const STEP_CODE_BYTES: usize = 232;
const STEP_CODE_BITS: usize = STEP_CODE_BYTES * 8;

const _: () =
    assert!(super::frame::encoded_len_bound(16 + STEP_CODE_BYTES) <= super::frame::MAX_STEPS_FRAME);

/// Packs the first step of a batch: bits 0–2 state, bit 3 entering, bits 4–5 ground, 6–7 zero.
pub(crate) fn first_byte(step: &Step) -> u8 {
    step.state | (step.entering as u8) << 3 | (step.observation.ground as u8) << 4
}

/// Bits the neighbour code of `n` takes.
fn neighbours_bits(n: u8) -> usize {
    match n {
        0..=3 => n as usize + 1,
        4..=18 => 9,
        _ => 17,
    }
}

/// A batch of steps being encoded.
#[derive(Clone, Debug)]
pub(crate) struct StepBatch {
    pub count: u8,
    pub start: u32,
    pub first: u8,
    state: u8,
    ground: Ground,
    fired_last: bool,
    code: [u8; STEP_CODE_BYTES],
    bytes: usize,
    acc: u64,
    acc_bits: u32,
}

impl StepBatch {
    pub const fn new() -> StepBatch {
        StepBatch {
            count: 0,
            start: 0,
            first: 0,
            state: 0,
            ground: Ground::Black,
            fired_last: false,
            code: [0; STEP_CODE_BYTES],
            bytes: 0,
            acc: 0,
            acc_bits: 0,
        }
    }

    pub fn is_empty(&self) -> bool {
        self.count == 0
    }

    pub fn clear(&mut self) {
        self.count = 0;
        self.bytes = 0;
        self.acc = 0;
        self.acc_bits = 0;
    }

    /// True if `step` can follow the batch's last step (the batch is not empty): after a firing
    /// the next step must be entering; otherwise it must stay in the state, not entering.
    pub fn continues(&self, step: &Step) -> bool {
        if self.fired_last {
            step.entering
        } else {
            step.state == self.state && !step.entering
        }
    }

    /// Bits `step` adds to a non-empty batch it continues (or, with `first`, to an empty one).
    pub fn bits_for(&self, step: &Step, first: bool) -> usize {
        let mut bits = neighbours_bits(step.observation.neighbours);
        if step.fired.is_some() {
            bits += 8;
        }
        if !first {
            if self.fired_last {
                bits += 3;
            }
            if step.observation.ground != self.ground {
                bits += 8;
            }
        }
        bits
    }

    /// True if `step` still fits the code budget.
    pub fn fits(&self, step: &Step) -> bool {
        let used = self.bytes * 8 + self.acc_bits as usize;
        used + self.bits_for(step, self.is_empty()) <= STEP_CODE_BITS
    }

    /// Appends `step` (validated by the caller: state < MAX_STATES, fired < MAX_TRANSITIONS;
    /// continuity and room checked with [`Self::continues`] and [`Self::fits`]).
    pub fn push(&mut self, index: u32, step: &Step) {
        if self.is_empty() {
            self.start = index;
            self.first = first_byte(step);
        } else {
            if self.fired_last {
                self.put(step.state as u64, 3);
            }
            if step.observation.ground != self.ground {
                self.put(0b1111_1000 | step.observation.ground as u64, 8);
            }
        }
        if let Some(k) = step.fired {
            self.put(0b1111_1100 | k as u64, 8);
        }
        let n = step.observation.neighbours;
        match n {
            0..=3 => self.put((1u64 << (n + 1)) - 2, n as u32 + 1),
            4..=18 => self.put(0b1_1110_0000 | (n - 4) as u64, 9),
            _ => self.put(0b1_1110_1111_0000_0000 | n as u64, 17),
        }
        self.state = step.state;
        self.ground = step.observation.ground;
        self.fired_last = step.fired.is_some();
        self.count += 1;
    }

    fn put(&mut self, value: u64, bits: u32) {
        self.acc = self.acc << bits | value;
        self.acc_bits += bits;
        while self.acc_bits >= 8 {
            self.acc_bits -= 8;
            if let Some(slot) = self.code.get_mut(self.bytes) {
                *slot = (self.acc >> self.acc_bits) as u8;
            }
            self.bytes += 1;
        }
        self.acc &= (1u64 << self.acc_bits) - 1;
    }

    /// Writes the code (padded with one bits to a byte) into `out`; returns its length.
    pub fn write_code(&self, out: &mut [u8]) -> usize {
        let tail = usize::from(self.acc_bits > 0);
        let len = self.bytes + tail;
        if let (Some(dst), Some(src)) = (out.get_mut(..self.bytes), self.code.get(..self.bytes)) {
            dst.copy_from_slice(src);
        }
        if tail == 1 {
            if let Some(slot) = out.get_mut(self.bytes) {
                let pad = 8 - self.acc_bits;
                *slot = (self.acc << pad | ((1u64 << pad) - 1)) as u8;
            }
        }
        len
    }
}

/// Why a step code does not decode.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(crate) struct BadSteps;

/// Readable bytes a code handed to [`decode_steps`] must be followed by (any content), so that
/// every read of 8 bytes at a position inside the code stays in bounds.
pub(crate) const CODE_PADDING: usize = 8;

/// Slots of a [`StepBuffer`]: a whole batch, plus room for one plain-run store past its end.
const BUFFER_SLOTS: usize = MAX_STEPS_PER_FRAME + RUN_SLOTS;
/// [`StepBuffer`]'s `fired` value for a step where no transition fired.
const NOT_FIRED: u8 = 0xFF;
/// The fields of a step context (a [`StepBuffer`] byte, laid out as the first-step byte).
const STATE: u8 = 0x07;
const ENTERING: u8 = 0x08;
const GROUND: u8 = 0x30;

/// The steps of one decoded batch, field by field. Between two events the steps of a batch differ
/// only in their neighbour count, so the decoder fills a run of such steps with a few wide stores.
#[derive(Clone, Debug)]
pub(crate) struct StepBuffer {
    /// Per step: state (bits 0–2), entering (bit 3), ground (bits 4–5), as in the first-step byte.
    context: [u8; BUFFER_SLOTS],
    /// Per step: the transition that fired, or [`NOT_FIRED`].
    fired: [u8; BUFFER_SLOTS],
    neighbours: [u8; BUFFER_SLOTS],
}

impl StepBuffer {
    pub const fn new() -> StepBuffer {
        StepBuffer {
            context: [0; BUFFER_SLOTS],
            fired: [NOT_FIRED; BUFFER_SLOTS],
            neighbours: [0; BUFFER_SLOTS],
        }
    }

    /// Step `i` of the batch last decoded (`i` below the count [`decode_steps`] returned).
    #[inline]
    pub fn get(&self, i: usize) -> Step {
        step_from(self.context[i], self.fired[i], self.neighbours[i])
    }

    /// The first `len` steps of the batch last decoded (`len` at most the count
    /// [`decode_steps`] returned), read along the three arrays without a bounds check per step.
    #[inline]
    pub fn steps(&self, len: usize) -> impl Iterator<Item = Step> + '_ {
        let len = len.min(MAX_STEPS_PER_FRAME);
        self.context[..len]
            .iter()
            .zip(&self.fired[..len])
            .zip(&self.neighbours[..len])
            .map(|((&c, &f), &n)| step_from(c, f, n))
    }

    /// Writes one step into slot `i` (below `MAX_STEPS_PER_FRAME`, checked by the caller).
    fn set(&mut self, i: usize, context: u8, fired: u8, neighbours: u8) {
        self.context[i] = context;
        self.fired[i] = fired;
        self.neighbours[i] = neighbours;
    }
}

/// A step from its [`StepBuffer`] fields.
#[inline(always)]
fn step_from(context: u8, fired: u8, neighbours: u8) -> Step {
    Step {
        state: context & 7,
        entering: context & 8 != 0,
        observation: Observation {
            ground: match (context >> 4) & 3 {
                0 => Ground::Black,
                1 => Ground::Gray,
                _ => Ground::White,
            },
            neighbours,
        },
        fired: (fired != NOT_FIRED).then_some(fired),
    }
}

/// Bits of the code one table lookup decodes steps from.
const LOOKUP_BITS: u32 = 12;
/// Slots one run is stored into: at least the most steps one lookup yields (each takes at least
/// one bit).
const RUN_SLOTS: usize = 16;
const _: () = assert!(LOOKUP_BITS as usize <= RUN_SLOTS);

/// What the top [`LOOKUP_BITS`] bits of the code give when they start with whole steps of the
/// common shapes: neighbour counts of 0–3 (codes `0`, `10`, `110`, `1110`), the first step possibly
/// changing the ground class (`11111 0 gg`, gg ≠ 3) and the last possibly firing (`11111 1 kk`).
/// Events are rare but frequent enough (one every dozen steps) that leaving the table loop for
/// each of them would cost more than decoding them here.
static STEP_RUNS: [Run; 1 << LOOKUP_BITS] = step_runs();

/// One [`STEP_RUNS`] entry: the neighbour counts of its steps, one byte each, so that they are
/// stored with one copy, then four bytes saying what else the steps are (see the accessors).
#[derive(Clone, Copy)]
struct Run([u8; RUN_SLOTS]);

/// Where a [`Run`] keeps what is not a neighbour count, past the counts of the most steps.
const STEPS_AND_SKIP: usize = LOOKUP_BITS as usize;
const BITS_AND_FIRES: usize = STEPS_AND_SKIP + 1;
const FIRED: usize = STEPS_AND_SKIP + 2;
const NEW_GROUND: usize = STEPS_AND_SKIP + 3;
const _: () = assert!(NEW_GROUND < RUN_SLOTS);

impl Run {
    /// Steps decoded (0: none, the bits start with a shape the table leaves to the grammar).
    #[inline(always)]
    fn steps(&self) -> usize {
        (self.0[STEPS_AND_SKIP] & 0xF) as usize
    }

    /// Bits to skip: those of the steps, then the state bits after a firing.
    #[inline(always)]
    fn skip(&self) -> u32 {
        (self.0[STEPS_AND_SKIP] >> 4) as u32
    }

    /// Bits the steps take.
    #[inline(always)]
    fn bits(&self) -> u32 {
        (self.0[BITS_AND_FIRES] & 0xF) as u32
    }

    /// 15 if the last step fired (the next three bits are the state it enters), else 0: a mask
    /// that selects the context after the run without a branch.
    #[inline(always)]
    fn fires(&self) -> u8 {
        self.0[BITS_AND_FIRES] >> 4
    }

    /// The last step's `fired` value ([`NOT_FIRED`] or the transition).
    #[inline(always)]
    fn fired(&self) -> u8 {
        self.0[FIRED]
    }

    /// 0 if the ground class stays, else `0xC0 | class << 4` (the class where a step context
    /// holds it, the top bits saying it changes).
    #[inline(always)]
    fn ground(&self) -> u8 {
        self.0[NEW_GROUND]
    }
}

const fn step_runs() -> [Run; 1 << LOOKUP_BITS] {
    let mut table = [Run([0; RUN_SLOTS]); 1 << LOOKUP_BITS];
    let mut top = 0u32;
    while top < 1 << LOOKUP_BITS {
        let run = &mut table[top as usize].0;
        let (mut at, mut steps) = (0u32, 0usize);
        let (mut fired, mut ground) = (NOT_FIRED, 0u8);
        while fired == NOT_FIRED {
            // The step starting at bit `at` (from the top): an event first, if it has one.
            let bits = (top << (32 - LOOKUP_BITS)) << at;
            let mut event = 0u32;
            let mut rest = bits;
            if at + 8 <= LOOKUP_BITS && bits >> 27 == 0b11111 {
                let payload = (bits >> 24 & 3) as u8;
                if bits >> 26 & 1 == 1 {
                    fired = payload;
                } else if steps == 0 && payload != 3 {
                    ground = 0xC0 | payload << 4;
                } else {
                    break;
                }
                event = 8;
                rest = bits << 8;
            }
            // Its neighbour count: leading ones, if a 0 ends them.
            let ones = (!rest).leading_zeros();
            if ones >= 4 || at + event + ones + 1 > LOOKUP_BITS {
                // The step does not fit: drop its event.
                if event == 8 {
                    if fired != NOT_FIRED {
                        fired = NOT_FIRED;
                    } else {
                        ground = 0;
                    }
                }
                break;
            }
            run[steps] = ones as u8;
            steps += 1;
            at += event + ones + 1;
        }
        let fires = fired != NOT_FIRED;
        let skip = at + if fires { 3 } else { 0 };
        run[STEPS_AND_SKIP] = steps as u8 | (skip as u8) << 4;
        run[BITS_AND_FIRES] = at as u8 | if fires { 0xF0 } else { 0 };
        run[FIRED] = fired;
        run[NEW_GROUND] = ground;
        top += 1;
    }
    table
}

/// Stores the run `run` (`steps` not 0) at slot `count`, the first step in `context`, the others
/// in `context` without the entering flag; returns the new step count.
#[inline(always)]
fn store_run(
    out: &mut StepBuffer,
    count: usize,
    context: u8,
    run: &Run,
) -> Result<usize, BadSteps> {
    let slots = count..count + RUN_SLOTS;
    let (Some(c), Some(f), Some(n)) = (
        out.context.get_mut(slots.clone()),
        out.fired.get_mut(slots.clone()),
        out.neighbours.get_mut(slots),
    ) else {
        return Err(BadSteps);
    };
    let steps = run.steps();
    c.copy_from_slice(&[context & !ENTERING; RUN_SLOTS]);
    c[0] = context;
    f.copy_from_slice(&[NOT_FIRED; RUN_SLOTS]);
    // `steps` is 1..=LOOKUP_BITS: the last step's slot is in the run.
    f[(steps - 1) % RUN_SLOTS] = run.fired();
    // The bytes past the counts land in slots past the run, which the next run overwrites.
    n.copy_from_slice(&run.0);
    let count = count + steps;
    if count > MAX_STEPS_PER_FRAME {
        return Err(BadSteps);
    }
    Ok(count)
}

/// Decodes the steps of a batch starting as `first` says from `code` (which is followed by
/// [`CODE_PADDING`] readable bytes in `padded`) into `out`; returns how many there were.
///
/// The code is read through a 64-bit window whose bits past the end of the code are set to one.
/// Steps of the common shapes are decoded up to twelve at a time from [`STEP_RUNS`]: each ends
/// with a 0 bit, so lies inside the code. The rest (counts above 3, two events in a step, the
/// end of the code, malformed bits) is decoded one step at a time by the grammar.
pub(crate) fn decode_steps(
    first: u8,
    padded: &[u8],
    out: &mut StepBuffer,
) -> Result<usize, BadSteps> {
    /// Bits the longest step takes: state, two events and an escaped count.
    const LONGEST_STEP: u32 = 3 + 8 + 8 + 17;
    /// Bits a table lookup may use: its index, then the state a firing leads to.
    const LOOKUP_STEP: u32 = LOOKUP_BITS + 3;
    let code_len = padded.len().checked_sub(CODE_PADDING).ok_or(BadSteps)?;
    if first & 0xC0 != 0 || code_len == 0 {
        return Err(BadSteps);
    }
    // The next step's state, entering flag and ground class, packed as in `first`.
    let mut context = first;
    if (context & STATE) as usize >= MAX_STATES || context & GROUND == GROUND {
        return Err(BadSteps);
    }
    let total_bits = code_len * 8;
    let mut pos = 0usize;
    let mut w = window(padded, pos, total_bits);
    // Bits of `w` from the top that are code (or the ones past its end).
    let mut valid = 64u32;
    let mut fired_last = false;
    let mut count = 0usize;
    loop {
        // Runs from the table, unless the previous step fired (the table reads the state bits
        // after a firing along with it); two runs per check of the window, which holds both.
        if !fired_last {
            'runs: loop {
                if valid < 2 * LOOKUP_STEP {
                    w = window(padded, pos, total_bits);
                    valid = 64 - (pos & 7) as u32;
                }
                for _ in 0..2 {
                    let run = &STEP_RUNS[(w >> (64 - LOOKUP_BITS)) as usize];
                    let fires = run.fires();
                    // The state a firing leads to (0 if nothing fired): past the end of the code
                    // it is 7, and the grammar ends the batch there.
                    let next = ((w << run.bits()) >> 61) as u8 & fires;
                    let ground = run.ground();
                    let keep = !(ground >> 2 & GROUND);
                    // A "change" to the current ground class is malformed: the grammar says so.
                    let same_ground = ((context ^ ground) | keep) & GROUND == 0;
                    if run.steps() == 0 || same_ground || next as usize >= MAX_STATES {
                        break 'runs;
                    }
                    let first_context = context & keep | ground & GROUND;
                    count = store_run(out, count, first_context, run)?;
                    context = first_context & !fires & (GROUND | STATE) | (next | ENTERING) & fires;
                    let skip = run.skip();
                    w <<= skip;
                    pos += skip as usize;
                    valid -= skip;
                }
            }
        }
        // One step by the grammar. Past the first step, an entering context here means the
        // table loop read this step's state bits with the firing before it: the batch cannot
        // end here.
        if pos > total_bits {
            return Err(BadSteps);
        }
        if valid < LONGEST_STEP {
            w = window(padded, pos, total_bits);
            valid = 64 - (pos & 7) as u32;
        }
        let step_start = context & ENTERING == 0 || count == 0;
        if step_start && w >> 56 == 0xFF && total_bits - pos < 8 {
            break;
        }
        if count >= MAX_STEPS_PER_FRAME {
            return Err(BadSteps);
        }
        let mut used = 0u32;
        if fired_last {
            let state = (w >> 61) as u8;
            if state as usize >= MAX_STATES {
                return Err(BadSteps);
            }
            context = context & GROUND | state | ENTERING;
            w <<= 3;
            used += 3;
        }
        let mut fired = NOT_FIRED;
        let mut ground_changed = false;
        while w >= 0b11111 << 59 {
            let payload = ((w >> 56) & 3) as u8;
            if (w >> 58) & 1 == 0 {
                if ground_changed || payload == 3 || payload << 4 == context & GROUND {
                    return Err(BadSteps);
                }
                context = context & !GROUND | payload << 4;
                ground_changed = true;
            } else {
                if fired != NOT_FIRED || payload as usize >= MAX_TRANSITIONS {
                    return Err(BadSteps);
                }
                fired = payload;
            }
            w <<= 8;
            used += 8;
        }
        let ones = (!w).leading_zeros();
        let (neighbours, bits) = if ones < 4 {
            (ones as u8, ones + 1)
        } else {
            let x = ((w >> 55) & 0xF) as u8;
            if x < 15 {
                (4 + x, 9)
            } else {
                ((w >> 47) as u8, 17)
            }
        };
        w <<= bits;
        used += bits;
        pos += used as usize;
        valid -= used;
        if pos > total_bits {
            return Err(BadSteps);
        }
        out.set(count, context, fired, neighbours);
        count += 1;
        fired_last = fired != NOT_FIRED;
        context &= !ENTERING;
    }
    Ok(count)
}

/// The 64 bits of the code from bit `pos` on, bits past the code set to one; the top
/// `64 - pos % 8` bits are valid. `pos` is inside the code, at its end or (after a state field
/// running past the end, which is malformed) two bits past it, so the read stays inside the
/// padding (a read out of bounds gives zeros rather than a panic).
#[inline(always)]
fn window(padded: &[u8], pos: usize, total_bits: usize) -> u64 {
    let word = match padded
        .get(pos >> 3..)
        .and_then(|rest| rest.first_chunk::<8>())
    {
        Some(chunk) => u64::from_be_bytes(*chunk),
        None => 0,
    };
    let w = word << (pos & 7);
    let left = total_bits.saturating_sub(pos);
    if left < 64 {
        w | u64::MAX >> left
    } else {
        w
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn step(state: u8, entering: bool, ground: Ground, n: u8, fired: Option<u8>) -> Step {
        Step {
            state,
            entering,
            observation: Observation {
                ground,
                neighbours: n,
            },
            fired,
        }
    }

    #[test]
    fn every_neighbour_count_and_event_round_trips() {
        let mut batch = StepBatch::new();
        let mut steps = [step(0, true, Ground::Gray, 0, None); 40];
        let grounds = [Ground::Gray, Ground::White, Ground::Black];
        let mut state = 0;
        let mut entering = true;
        for (i, s) in steps.iter_mut().enumerate() {
            let n = [0u8, 1, 2, 3, 4, 17, 18, 19, 200, 255][i % 10];
            let fired = (i % 7 == 3).then_some((i % 4) as u8);
            *s = step(state, entering, grounds[(i / 5) % 3], n, fired);
            entering = fired.is_some();
            if entering {
                state = (state + 1) % MAX_STATES as u8;
            }
        }
        for (i, s) in steps.iter().enumerate() {
            assert!(batch.is_empty() || batch.continues(s));
            assert!(batch.fits(s));
            batch.push(i as u32, s);
        }
        let mut code = [0u8; STEP_CODE_BYTES + CODE_PADDING];
        let len = batch.write_code(&mut code);
        let mut out = StepBuffer::new();
        let n = decode_steps(batch.first, &code[..len + CODE_PADDING], &mut out).unwrap();
        assert_eq!(n, 40);
        for (i, s) in steps.iter().enumerate() {
            assert_eq!(out.get(i), *s, "step {i}");
        }
        // A missing byte is malformed; a zero byte more decodes as more steps.
        assert!(decode_steps(batch.first, &code[..len - 1 + CODE_PADDING], &mut out).is_err());
        let n = decode_steps(batch.first, &code[..len + 1 + CODE_PADDING], &mut out);
        assert_ne!(n, Ok(40));
    }

    /// A batch may end after a firing, but not inside the state bits that follow it, even when
    /// they are a valid state.
    #[test]
    fn a_batch_ends_only_between_steps() {
        let mut out = StepBuffer::new();
        let mut padded = [0xFFu8; 2 + CODE_PADDING];
        // Fired transition 1 with no neighbour (`11111 1 01`, `0`), then padding.
        padded[..2].copy_from_slice(&[0b1111_1101, 0b0111_1111]);
        assert_eq!(
            decode_steps(0x10, &padded[..2 + CODE_PADDING], &mut out),
            Ok(1)
        );
        // The same, then state 0 and nothing more.
        padded[1] = 0b0000_1111;
        assert_eq!(
            decode_steps(0x10, &padded[..2 + CODE_PADDING], &mut out),
            Err(BadSteps)
        );
    }

    /// The step code read bit by bit, straight from the format's grammar.
    fn reference(first: u8, code: &[u8], out: &mut [Step; 256]) -> Result<usize, BadSteps> {
        const GROUNDS: [Ground; 3] = [Ground::Black, Ground::Gray, Ground::White];
        let total = code.len() * 8;
        let bit = |i: usize| (code[i / 8] >> (7 - i % 8)) & 1;
        let mut pos = 0;
        let mut read = |n: u32| -> Result<u8, BadSteps> {
            let mut v = 0u8;
            for _ in 0..n {
                if pos >= total {
                    return Err(BadSteps);
                }
                v = v << 1 | bit(pos);
                pos += 1;
            }
            Ok(v)
        };
        let (mut state, mut entering, mut ground) = (first & 7, first & 8 != 0, (first >> 4) & 3);
        if code.is_empty() || first & 0xC0 != 0 || state >= 6 || ground == 3 {
            return Err(BadSteps);
        }
        let mut fired_last = false;
        let mut count = 0;
        let mut at = 0;
        loop {
            if total - at < 8 && (at..total).all(|i| bit(i) == 1) {
                return Ok(count);
            }
            if count == MAX_STEPS_PER_FRAME {
                return Err(BadSteps);
            }
            let mut used = 0;
            let mut next = |n: u32| {
                used += n as usize;
                read(n)
            };
            if fired_last {
                state = next(3)?;
                if state >= 6 {
                    return Err(BadSteps);
                }
                entering = true;
            }
            let (mut fired, mut ground_changed) = (None, false);
            let neighbours = loop {
                let mut ones = 0;
                while ones < 5 && next(1)? == 1 {
                    ones += 1;
                }
                match ones {
                    5 => {
                        let (kind, payload) = (next(1)?, next(2)?);
                        if kind == 0 {
                            if ground_changed || payload == 3 || payload == ground {
                                return Err(BadSteps);
                            }
                            ground = payload;
                            ground_changed = true;
                        } else {
                            if fired.is_some() {
                                return Err(BadSteps);
                            }
                            fired = Some(payload);
                        }
                    }
                    4 => match next(4)? {
                        15 => break next(8)?,
                        x => break 4 + x,
                    },
                    n => break n,
                }
            };
            at += used;
            out[count] = step(state, entering, GROUNDS[ground as usize], neighbours, fired);
            count += 1;
            fired_last = fired.is_some();
            entering = false;
        }
    }

    /// Tiny deterministic generator (splitmix64) for the comparison below.
    struct Mix(u64);

    impl Mix {
        fn next(&mut self) -> u64 {
            self.0 = self.0.wrapping_add(0x9E37_79B9_7F4A_7C15);
            let mut z = self.0;
            z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
            z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
            z ^ (z >> 31)
        }
    }

    /// Checks that the table-driven decoder agrees with the grammar on `code`, whatever bytes
    /// follow it.
    fn agrees(first: u8, code: &[u8], rng: &mut Mix, out: &mut StepBuffer) {
        let mut padded = [0u8; 300 + CODE_PADDING];
        for b in padded.iter_mut() {
            *b = rng.next() as u8;
        }
        padded[..code.len()].copy_from_slice(code);
        let got = decode_steps(first, &padded[..code.len() + CODE_PADDING], out);
        let mut want = [step(0, false, Ground::Black, 0, None); 256];
        match (got, reference(first, code, &mut want)) {
            (Ok(n), Ok(m)) => {
                assert_eq!(n, m, "first {first:#x} code {code:02x?}");
                for (i, w) in want[..m].iter().enumerate() {
                    assert_eq!(
                        out.get(i),
                        *w,
                        "step {i}, first {first:#x} code {code:02x?}"
                    );
                }
            }
            (Err(_), Err(_)) => {}
            (got, want) => panic!("{got:?} vs {want:?}: first {first:#x} code {code:02x?}"),
        }
    }

    #[test]
    fn the_fast_decoder_agrees_with_the_grammar() {
        let mut rng = Mix(7);
        let mut out = StepBuffer::new();
        let mut code = [0u8; 300];
        let firsts = [0x00u8, 0x18, 0x05, 0x2D, 0x10, 0x06, 0x30, 0x40];
        for case in 0..60_000 {
            let first = firsts[case % firsts.len()];
            let len = 1 + (rng.next() % 48) as usize;
            // Sparse zeros make long runs of ones (events, big counts); dense ones make plain
            // steps; uniform bytes make everything.
            let density = case % 3;
            for b in code[..len].iter_mut() {
                let (x, y) = (rng.next() as u8, rng.next() as u8);
                *b = match density {
                    0 => x | y,
                    1 => x & y,
                    _ => x,
                };
            }
            agrees(first, &code[..len], &mut rng, &mut out);
        }
        // Real batches, whole and with every single bit flipped.
        for seed in 0..200u64 {
            let mut rng = Mix(seed);
            let mut batch = StepBatch::new();
            let grounds = [Ground::Black, Ground::Gray, Ground::White];
            let (mut state, mut entering, mut ground) = (0u8, seed % 2 == 0, Ground::Gray);
            for i in 0..255u32 {
                if rng.next() % 20 == 0 {
                    ground = grounds[(rng.next() % 3) as usize];
                }
                let n = match rng.next() % 40 {
                    0 => (rng.next() % 256) as u8,
                    1..=3 => 4 + (rng.next() % 15) as u8,
                    r => (r % 4) as u8,
                };
                let fired = (rng.next() % 15 == 0).then(|| (rng.next() % 4) as u8);
                let s = step(state, entering, ground, n, fired);
                if !(batch.is_empty() || batch.continues(&s)) || !batch.fits(&s) {
                    break;
                }
                batch.push(i, &s);
                entering = fired.is_some();
                if entering {
                    state = (rng.next() % MAX_STATES as u64) as u8;
                }
            }
            let mut buf = [0u8; STEP_CODE_BYTES + CODE_PADDING];
            let len = batch.write_code(&mut buf);
            let code = &mut buf[..len];
            agrees(batch.first, code, &mut rng, &mut out);
            for bit in 0..len * 8 {
                code[bit / 8] ^= 0x80 >> (bit % 8);
                agrees(batch.first, code, &mut rng, &mut out);
                code[bit / 8] ^= 0x80 >> (bit % 8);
            }
            agrees(batch.first, &code[..len - 1], &mut rng, &mut out);
        }
    }
}
