//! Machines as Rust source: a firmware image's build script parses and validates its machine with
//! [`crate::parse`] and compiles in the expression written here, so that a malformed machine fails
//! the build and the image carries neither the parser nor float formatting.
//!
//! Also the machine's short hash, which the images print at boot and a host computes from the same
//! string: CRC-32 (ISO-HDLC, as the trace frames) of the machine's canonical string.

use core::fmt::{self, Write};

use crc::{Crc, CRC_32_ISO_HDLC};

use crate::machine::Machine;
use crate::module::{Behaviour, Condition};

/// CRC-32 of the machine's canonical AutoMoDe string (its `Display`): equal machines, equal hash,
/// however their strings were written.
pub fn short_hash(machine: &Machine) -> u32 {
    /// Feeds formatted text into the CRC without a buffer.
    struct Digest<'a>(crc::Digest<'a, u32>);
    impl Write for Digest<'_> {
        fn write_str(&mut self, s: &str) -> fmt::Result {
            self.0.update(s.as_bytes());
            Ok(())
        }
    }
    const CRC: Crc<u32> = Crc::<u32>::new(&CRC_32_ISO_HDLC);
    let mut digest = Digest(CRC.digest());
    // Writing into the digest cannot fail.
    let _ = write!(digest, "{machine}");
    digest.0.finalize()
}

/// Writes a constant expression of type `pfsm_shared::Machine` equal to `machine` (floats printed
/// so that they read back bit for bit). The caller's crate must depend on `pfsm-shared`.
pub fn write_machine_expr(machine: &Machine, out: &mut impl Write) -> fmt::Result {
    out.write_str("::pfsm_shared::Machine::from_validated([\n")?;
    for state in machine.states() {
        out.write_str("    ::pfsm_shared::State::new(")?;
        write_behaviour(&state.behaviour, out)?;
        out.write_str(", [")?;
        for (j, t) in state.transitions.iter().enumerate() {
            if j > 0 {
                out.write_str(", ")?;
            }
            write!(
                out,
                "::pfsm_shared::Transition {{ destination: {}, condition: ",
                t.destination
            )?;
            write_condition(&t.condition, out)?;
            out.write_str(" }")?;
        }
        out.write_str("]),\n")?;
    }
    out.write_str("])")
}

/// `{:?}` of an f64 is the shortest text that reads back to the same value, and always a valid
/// Rust float literal for a finite value (validated machines hold only finite ones).
fn write_f64(value: f64, out: &mut impl Write) -> fmt::Result {
    write!(out, "{value:?}_f64")
}

fn write_behaviour(b: &Behaviour, out: &mut impl Write) -> fmt::Result {
    let path = "::pfsm_shared::Behaviour::";
    let (name, field) = match *b {
        Behaviour::Exploration { rwm } => ("Exploration", Some(("rwm", rwm))),
        Behaviour::Stop => ("Stop", None),
        Behaviour::Phototaxis => ("Phototaxis", None),
        Behaviour::AntiPhototaxis => ("AntiPhototaxis", None),
        Behaviour::Attraction { att } => ("Attraction", Some(("att", att))),
        Behaviour::Repulsion { rep } => ("Repulsion", Some(("rep", rep))),
    };
    write!(out, "{path}{name}")?;
    if let Some((field, value)) = field {
        write!(out, " {{ {field}: ")?;
        write_f64(value, out)?;
        out.write_str(" }")?;
    }
    Ok(())
}

fn write_condition(c: &Condition, out: &mut impl Write) -> fmt::Result {
    let path = "::pfsm_shared::Condition::";
    let (name, first, second) = match *c {
        Condition::BlackFloor { beta } => ("BlackFloor", ("beta", beta), None),
        Condition::GrayFloor { beta } => ("GrayFloor", ("beta", beta), None),
        Condition::WhiteFloor { beta } => ("WhiteFloor", ("beta", beta), None),
        Condition::NeighborsCount { xi, eta } => ("NeighborsCount", ("xi", xi), Some(("eta", eta))),
        Condition::InvertedNeighborsCount { xi, eta } => {
            ("InvertedNeighborsCount", ("xi", xi), Some(("eta", eta)))
        }
        Condition::FixedProbability { beta } => ("FixedProbability", ("beta", beta), None),
    };
    write!(out, "{path}{name} {{ {}: ", first.0)?;
    write_f64(first.1, out)?;
    if let Some((field, value)) = second {
        write!(out, ", {field}: ")?;
        write_f64(value, out)?;
    }
    out.write_str(" }")
}
