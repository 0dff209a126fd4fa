//! Frames read where they lie in the dump decode exactly as frames copied out of it.
//!
//! The decoder reads a frame of one COBS block in place when the dump holds the bytes the step
//! decoder may read past its payload, and copies it out otherwise. A chunk decoded on its own
//! (with its delimiter, nothing after it) is always copied out, so decoding a dump chunk by chunk
//! must give the same records and the same damage counts as decoding it whole: over real and
//! arbitrary step traces, intact and damaged.

mod trace_support;

use pfsm_shared::trace::{decode_all, DamageReport, Record, TraceWriter, MAX_FRAME};
use trace_support::{arbitrary_steps, random_machine, swarm_dump, Rng};

/// The counters a dump's chunks add up to (sequence tracking spans chunks, so it is left out).
fn additive(r: &DamageReport) -> [u64; 11] {
    [
        r.bytes,
        r.frames,
        r.cobs_errors,
        r.oversized,
        r.bad_crc,
        r.malformed,
        r.unknown_tags,
        r.resynchronised,
        r.damaged_bytes,
        r.truncated_tail,
        r.newer_versions,
    ]
}

fn decode(bytes: &[u8]) -> (Vec<Record>, DamageReport) {
    let mut records = Vec::new();
    let report = decode_all(bytes, |r| records.push(r));
    (records, report)
}

/// Checks that `bytes` decodes whole as it does chunk by chunk.
fn agrees(bytes: &[u8], what: &str) {
    let (whole, report) = decode(bytes);
    let mut pieces = Vec::new();
    let mut sums = [0u64; 11];
    for piece in bytes.split_inclusive(|&b| b == 0) {
        let (records, r) = decode(piece);
        pieces.extend(records);
        for (s, v) in sums.iter_mut().zip(additive(&r)) {
            *s += v;
        }
    }
    assert_eq!(whole, pieces, "{what}: records");
    assert_eq!(additive(&report), sums, "{what}: damage counts");
}

/// Flips, drops or inserts a few bytes, or cuts the dump short.
fn damaged(rng: &mut Rng, bytes: &[u8]) -> Vec<u8> {
    let mut out = bytes.to_vec();
    for _ in 0..1 + rng.below(4) {
        let at = rng.below(out.len());
        match rng.below(4) {
            0 => out[at] ^= 1 + rng.below(255) as u8,
            1 => {
                out.remove(at);
            }
            2 => out.insert(at, rng.below(256) as u8),
            _ => out.truncate(at.max(1)),
        }
    }
    out
}

#[test]
fn frames_read_in_place_decode_as_frames_copied_out() {
    let mut rng = Rng::new(41);
    for case in 0..60 {
        let machine = random_machine(&mut rng);
        let per_frame = 2 + rng.below(100);
        let dump = swarm_dump(&mut rng, &machine, 4, 300, per_frame, case % 2 == 0);
        agrees(&dump.bytes, &format!("case {case}"));
        for trial in 0..20 {
            let bytes = damaged(&mut rng, &dump.bytes);
            agrees(&bytes, &format!("case {case}, damage {trial}"));
        }
    }
    // Steps of every shape the step code has (firings, ground changes, large counts, restarts).
    let mut out = [0u8; 2 * MAX_FRAME];
    for case in 0..40 {
        let mut bytes = Vec::new();
        let mut w = TraceWriter::with_steps_per_frame(case as u16, 2 + rng.below(254)).unwrap();
        for s in arbitrary_steps(&mut rng, 2000) {
            if let Some(n) = w.step(&s, &mut out).unwrap() {
                bytes.extend_from_slice(&out[..n]);
            }
        }
        let n = w.flush(&mut out).unwrap();
        bytes.extend_from_slice(&out[..n]);
        agrees(&bytes, &format!("arbitrary case {case}"));
        for trial in 0..20 {
            let damaged = damaged(&mut rng, &bytes);
            agrees(&damaged, &format!("arbitrary case {case}, damage {trial}"));
        }
    }
}
