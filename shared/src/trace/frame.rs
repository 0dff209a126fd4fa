//! The frame envelope: `COBS(payload ‖ CRC-32(payload) as 4 little-endian bytes) ‖ 0x00`.
//!
//! CRC first, then COBS, so that a reader splits a dump on 0x00, undoes COBS and checks the CRC;
//! the only 0x00 bytes in a dump are frame ends, which is what lets a reader find the next frame
//! after any damage. Every payload starts with the same prefix (tag, robot, sequence number) in
//! every version, so a reader can track sequence numbers even through frames it cannot read.

use crc::{Crc, Table, CRC_32_ISO_HDLC};

/// Payload tags (the first payload byte). A tag's layout never changes once published; a new
/// layout gets a new tag, which older readers count as unknown and skip.
pub mod tag {
    pub const HEADER: u8 = 0;
    pub const STEPS: u8 = 1;
    pub const FAULT: u8 = 2;
    pub const OVERFLOW: u8 = 3;
    pub const END: u8 = 4;
    pub const RUN: u8 = 5;
    pub const MISSION: u8 = 6;
}

/// The frame delimiter.
pub const DELIMITER: u8 = 0x00;
/// Length of the CRC trailer inside the COBS block.
pub const CRC_LEN: usize = 4;

/// Longest header payload: tag 1, robot 3, seq 5 (postcard varints at their widest), then the
/// widest body.
pub const MAX_HEADER_PAYLOAD: usize = 1 + 3 + 5 + super::header::MAX_HEADER_BODY;
/// Longest payload of any record this version writes (the header is the widest).
pub const MAX_PAYLOAD: usize = MAX_HEADER_PAYLOAD;
/// Longest frame this version writes, delimiter included.
pub const MAX_FRAME: usize = encoded_len_bound(MAX_PAYLOAD);
/// Longest steps frame, delimiter included: a fixed buffer of this size always holds one.
pub const MAX_STEPS_FRAME: usize = 256;

/// Most bytes COBS can turn `payload` bytes (plus the CRC) into, with the delimiter.
pub const fn encoded_len_bound(payload: usize) -> usize {
    let n = payload + CRC_LEN;
    n + n / 254 + 1 + 1
}

/// The small-table CRC the writers use (1 KiB, fine for a robot's few frames per second).
pub(crate) static CRC_SMALL: Crc<u32, Table<1>> = Crc::<u32, Table<1>>::new(&CRC_32_ISO_HDLC);

/// CRC-32/ISO-HDLC lookup tables for slicing by 16: `CRC_TABLES[k][b]` is the CRC state of byte
/// `b` followed by `k` zero bytes. 16 KiB, for the readers, which check a CRC every few dozen
/// bytes of a dump.
static CRC_TABLES: [[u32; 256]; 16] = crc_tables();

const fn crc_tables() -> [[u32; 256]; 16] {
    // The reflected polynomial of CRC-32/ISO-HDLC.
    const POLY: u32 = 0xEDB8_8320;
    let mut t = [[0u32; 256]; 16];
    let mut b = 0;
    while b < 256 {
        let mut c = b as u32;
        let mut i = 0;
        while i < 8 {
            c = if c & 1 != 0 { c >> 1 ^ POLY } else { c >> 1 };
            i += 1;
        }
        t[0][b] = c;
        b += 1;
    }
    let mut k = 1;
    while k < 16 {
        let mut b = 0;
        while b < 256 {
            let prev = t[k - 1][b];
            t[k][b] = prev >> 8 ^ t[0][(prev & 0xFF) as usize];
            b += 1;
        }
        k += 1;
    }
    t
}

/// CRC-32/ISO-HDLC of `bytes`, 16 bytes a step, then 8 and 4, so that the tail of a short frame
/// costs at most three byte steps.
fn crc32_fast(bytes: &[u8]) -> u32 {
    let t = &CRC_TABLES;
    let mut crc = u32::MAX;
    let mut blocks = bytes.chunks_exact(16);
    for b in &mut blocks {
        let x = crc ^ u32::from_le_bytes([b[0], b[1], b[2], b[3]]);
        crc = t[15][(x & 0xFF) as usize]
            ^ t[14][(x >> 8 & 0xFF) as usize]
            ^ t[13][(x >> 16 & 0xFF) as usize]
            ^ t[12][(x >> 24) as usize]
            ^ t[11][b[4] as usize]
            ^ t[10][b[5] as usize]
            ^ t[9][b[6] as usize]
            ^ t[8][b[7] as usize]
            ^ t[7][b[8] as usize]
            ^ t[6][b[9] as usize]
            ^ t[5][b[10] as usize]
            ^ t[4][b[11] as usize]
            ^ t[3][b[12] as usize]
            ^ t[2][b[13] as usize]
            ^ t[1][b[14] as usize]
            ^ t[0][b[15] as usize];
    }
    let mut rest = blocks.remainder();
    if let Some((b, tail)) = rest.split_first_chunk::<8>() {
        let x = crc ^ u32::from_le_bytes([b[0], b[1], b[2], b[3]]);
        crc = t[7][(x & 0xFF) as usize]
            ^ t[6][(x >> 8 & 0xFF) as usize]
            ^ t[5][(x >> 16 & 0xFF) as usize]
            ^ t[4][(x >> 24) as usize]
            ^ t[3][b[4] as usize]
            ^ t[2][b[5] as usize]
            ^ t[1][b[6] as usize]
            ^ t[0][b[7] as usize];
        rest = tail;
    }
    if let Some((b, tail)) = rest.split_first_chunk::<4>() {
        let x = crc ^ u32::from_le_bytes(*b);
        crc = t[3][(x & 0xFF) as usize]
            ^ t[2][(x >> 8 & 0xFF) as usize]
            ^ t[1][(x >> 16 & 0xFF) as usize]
            ^ t[0][(x >> 24) as usize];
        rest = tail;
    }
    for &b in rest {
        crc = crc >> 8 ^ t[0][((crc ^ b as u32) & 0xFF) as usize];
    }
    !crc
}

/// Why a chunk between two delimiters is not a frame.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum FrameError {
    /// The COBS block is broken (a length code runs past the chunk).
    Cobs,
    /// The chunk is longer than any frame ([`MAX_FRAME`]).
    Oversized,
    /// Too short to hold a CRC, or the CRC does not match.
    BadCrc,
}

/// Wraps `payload` into a frame at the start of `out`; returns the frame's length.
///
/// Errors with [`super::EncodeError::BufferTooSmall`] (nothing promised about `out`'s content)
/// when `out` is shorter than [`encoded_len_bound`]`(payload.len())`.
pub fn encode_frame(payload: &[u8], out: &mut [u8]) -> Result<usize, super::EncodeError> {
    let needed = encoded_len_bound(payload.len());
    if out.len() < needed {
        return Err(super::EncodeError::BufferTooSmall {
            needed,
            available: out.len(),
        });
    }
    let crc = CRC_SMALL.checksum(payload).to_le_bytes();
    let mut cobs = CobsWriter {
        out,
        code_at: 0,
        len: 1,
        code: 1,
    };
    for &b in payload.iter().chain(crc.iter()) {
        cobs.push(b);
    }
    Ok(cobs.finish())
}

/// Incremental COBS encoder; the caller guarantees room for the bound.
struct CobsWriter<'a> {
    out: &'a mut [u8],
    code_at: usize,
    len: usize,
    code: u8,
}

impl CobsWriter<'_> {
    fn put(&mut self, at: usize, b: u8) {
        if let Some(slot) = self.out.get_mut(at) {
            *slot = b;
        }
    }

    fn push(&mut self, b: u8) {
        if b == 0 {
            self.close_block();
        } else {
            self.put(self.len, b);
            self.len += 1;
            self.code += 1;
            if self.code == 0xFF {
                self.close_block();
            }
        }
    }

    fn close_block(&mut self) {
        self.put(self.code_at, self.code);
        self.code_at = self.len;
        self.len += 1;
        self.code = 1;
    }

    fn finish(mut self) -> usize {
        self.put(self.code_at, self.code);
        self.put(self.len, DELIMITER);
        self.len + 1
    }
}

/// Undoes COBS on `chunk` (the bytes between two delimiters, none of them 0x00) into `scratch`
/// and checks the CRC; returns the payload (without the CRC).
pub fn decode_frame<'s>(chunk: &[u8], scratch: &'s mut [u8]) -> Result<&'s [u8], FrameError> {
    if chunk.len() > MAX_FRAME - 1 {
        return Err(FrameError::Oversized);
    }
    let n = cobs_decode(chunk, scratch)?;
    let Some(body) = n.checked_sub(CRC_LEN) else {
        return Err(FrameError::BadCrc);
    };
    let (payload, crc) = scratch[..n].split_at(body);
    let expected = u32::from_le_bytes([crc[0], crc[1], crc[2], crc[3]]);
    if body == 0 || crc32_fast(payload) != expected {
        return Err(FrameError::BadCrc);
    }
    Ok(&scratch[..body])
}

/// The payload of `chunk` (the bytes between two delimiters) if it is a frame made of a single
/// COBS block, as most frames are (no 0x00 in payload or CRC): the block's bytes are then the
/// payload and CRC as they are, so they are checked in place rather than copied out. `None` if
/// the chunk is not such a frame; [`decode_frame`] then says what it is.
pub(crate) fn single_block_payload(chunk: &[u8]) -> Option<&[u8]> {
    let (&code, block) = chunk.split_first()?;
    if code as usize != chunk.len() || chunk.len() > MAX_FRAME - 1 {
        return None;
    }
    let (payload, crc) = block.split_last_chunk::<CRC_LEN>()?;
    (!payload.is_empty() && crc32_fast(payload) == u32::from_le_bytes(*crc)).then_some(payload)
}

/// COBS decoding of a delimiter-free chunk into `out`; returns the decoded length.
///
/// Fast path: without 0xFF codes the decoded bytes are the chunk minus its first byte with every
/// later code byte replaced by 0, so one copy and a walk along the codes do it.
fn cobs_decode(chunk: &[u8], out: &mut [u8]) -> Result<usize, FrameError> {
    let Some((&first, rest)) = chunk.split_first() else {
        return Ok(0);
    };
    let dst = out.get_mut(..rest.len()).ok_or(FrameError::Oversized)?;
    copy_short(dst, rest);
    let mut at = first as usize;
    if first == 0xFF {
        return cobs_decode_general(chunk, out);
    }
    if first == 0 {
        return Err(FrameError::Cobs);
    }
    while at < chunk.len() {
        let code = chunk[at];
        if code == 0xFF {
            return cobs_decode_general(chunk, out);
        }
        if code == 0 {
            return Err(FrameError::Cobs);
        }
        dst[at - 1] = 0;
        at += code as usize;
    }
    if at == chunk.len() {
        Ok(rest.len())
    } else {
        Err(FrameError::Cobs)
    }
}

/// `dst.copy_from_slice(src)` for the few dozen bytes of a typical frame, in 16-byte blocks (the
/// last one overlapping its predecessor) rather than through a `memmove` call.
#[inline(always)]
fn copy_short(dst: &mut [u8], src: &[u8]) {
    const BLOCK: usize = 16;
    let len = src.len().min(dst.len());
    if len < BLOCK {
        dst[..len].copy_from_slice(&src[..len]);
        return;
    }
    let mut at = 0;
    while at + BLOCK <= len {
        dst[at..at + BLOCK].copy_from_slice(&src[at..at + BLOCK]);
        at += BLOCK;
    }
    if at < len {
        dst[len - BLOCK..len].copy_from_slice(&src[len - BLOCK..len]);
    }
}

/// COBS decoding that also handles 0xFF codes (runs of 254 non-zero bytes).
fn cobs_decode_general(chunk: &[u8], out: &mut [u8]) -> Result<usize, FrameError> {
    let mut i = 0;
    let mut o = 0;
    while i < chunk.len() {
        let code = chunk[i] as usize;
        if code == 0 {
            return Err(FrameError::Cobs);
        }
        i += 1;
        let run = code - 1;
        let (Some(src), Some(dst)) = (chunk.get(i..i + run), out.get_mut(o..o + run)) else {
            return Err(if i + run > chunk.len() {
                FrameError::Cobs
            } else {
                FrameError::Oversized
            });
        };
        dst.copy_from_slice(src);
        i += run;
        o += run;
        if code != 0xFF && i < chunk.len() {
            *out.get_mut(o).ok_or(FrameError::Oversized)? = 0;
            o += 1;
        }
    }
    Ok(o)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn round_trip(payload: &[u8]) {
        let mut out = [0u8; 2 * MAX_FRAME];
        let n = encode_frame(payload, &mut out).unwrap();
        assert!(n <= encoded_len_bound(payload.len()));
        assert_eq!(out[n - 1], 0);
        assert!(!out[..n - 1].contains(&0));
        let mut scratch = [0u8; MAX_FRAME];
        assert_eq!(decode_frame(&out[..n - 1], &mut scratch), Ok(payload));
    }

    #[test]
    fn cobs_and_crc_round_trip_around_block_boundaries() {
        let mut buf = [0u8; 520];
        for len in [
            1usize, 2, 100, 249, 250, 251, 253, 254, 255, 256, 500, 507, 508, 520,
        ] {
            for (i, b) in buf[..len].iter_mut().enumerate() {
                *b = (i % 7) as u8;
            }
            round_trip(&buf[..len]);
            buf[..len].fill(0xA5);
            round_trip(&buf[..len]);
            buf[..len].fill(0);
            round_trip(&buf[..len]);
        }
    }

    #[test]
    fn a_flipped_byte_is_rejected() {
        let mut out = [0u8; 64];
        let n = encode_frame(b"\x01\x02\x03hello", &mut out).unwrap();
        for i in 0..n - 1 {
            for bit in 0..8 {
                let mut bad = out;
                bad[i] ^= 1 << bit;
                let mut scratch = [0u8; MAX_FRAME];
                if bad[i] != 0 {
                    assert!(decode_frame(&bad[..n - 1], &mut scratch).is_err());
                }
            }
        }
    }

    /// The readers' CRC is the writers' (the `crc` crate's CRC-32/ISO-HDLC) at every length and
    /// alignment of the tail.
    #[test]
    fn the_fast_crc_agrees_with_the_reference() {
        assert_eq!(crc32_fast(b"123456789"), 0xCBF4_3926);
        let mut bytes = [0u8; 600];
        let mut x = 0x9E37_79B9u32;
        for b in bytes.iter_mut() {
            x ^= x << 13;
            x ^= x >> 17;
            x ^= x << 5;
            *b = x as u8;
        }
        for start in 0..20 {
            for end in start..bytes.len() {
                let s = &bytes[start..end];
                assert_eq!(crc32_fast(s), CRC_SMALL.checksum(s), "{start}..{end}");
            }
        }
    }

    /// A chunk read in place gives what [`decode_frame`] gives, and only for single-block frames.
    #[test]
    fn a_single_block_frame_reads_in_place_as_decoded() {
        let mut x = 0x2545_F491u32;
        let mut payload = [0u8; 300];
        let mut out = [0u8; 2 * MAX_FRAME];
        let mut scratch = [0u8; MAX_FRAME];
        let (mut single, mut several) = (0, 0);
        for case in 0..20_000usize {
            let len = 1 + case % payload.len();
            for b in payload[..len].iter_mut() {
                x ^= x << 13;
                x ^= x >> 17;
                x ^= x << 5;
                // Zero bytes in some payloads only.
                *b = if case % 3 == 0 { x as u8 } else { x as u8 | 1 };
            }
            let n = encode_frame(&payload[..len], &mut out).unwrap();
            let chunk = &mut out[..n - 1];
            // Flip a bit in some frames.
            if case % 5 == 0 {
                chunk[(x as usize) % chunk.len()] ^= 1 << (x >> 8 & 7);
            }
            let chunk = &out[..n - 1];
            let decoded = decode_frame(chunk, &mut scratch);
            match single_block_payload(chunk) {
                Some(p) => {
                    assert_eq!(decoded, Ok(p), "case {case}");
                    single += 1;
                }
                None => {
                    assert!(
                        decoded.is_err() || chunk[0] as usize != chunk.len(),
                        "case {case}"
                    );
                    several += 1;
                }
            }
        }
        assert!(single > 1000 && several > 1000, "{single} {several}");
    }

    #[test]
    fn a_small_buffer_is_an_error() {
        let mut out = [0u8; 8];
        assert!(encode_frame(&[1, 2, 3, 4], &mut out).is_err());
    }
}
