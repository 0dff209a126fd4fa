//! The image's defmt global logger: defmt frames, as the encoder writes them, to the host's stderr
//! through semihosting.
//!
//! `defmt-semihosting` writes to stdout, which carries the trace frames here; logs and traces never
//! mix, so the log takes stderr, which holds nothing else (a panic message aside, after which the
//! image exits with failure). The host decodes the stream with the image's ELF (`defmt-decoder`).

use core::cell::RefCell;

use cortex_m_semihosting::hio::{self, HostStream};
use critical_section::{CriticalSection, Mutex, RestoreState};

#[defmt::global_logger]
struct Logger;

/// The encoder and the open stream, behind the critical section `acquire` takes.
struct State {
    encoder: defmt::Encoder,
    stderr: Option<HostStream>,
}

static STATE: Mutex<RefCell<State>> = Mutex::new(RefCell::new(State {
    encoder: defmt::Encoder::new(),
    stderr: None,
}));

/// The critical section held from `acquire` to `release` (defmt frames are written in pieces).
static mut RESTORE: RestoreState = RestoreState::invalid();

fn with_state(f: impl FnOnce(&mut State)) {
    // SAFETY: only called between acquire and release, inside the critical section they hold.
    let cs = unsafe { CriticalSection::new() };
    f(&mut STATE.borrow_ref_mut(cs));
}

/// Writes encoded bytes; a failed write loses the log, never the run.
fn write(stderr: &mut Option<HostStream>, bytes: &[u8]) {
    if stderr.is_none() {
        *stderr = hio::hstderr().ok();
    }
    if let Some(stream) = stderr {
        let _ = stream.write_all(bytes);
    }
}

// SAFETY (the trait's contract): acquire and release pair up, the critical section makes the
// logger exclusive, and defmt never calls it re-entrantly from inside the critical section.
unsafe impl defmt::Logger for Logger {
    fn acquire() {
        // SAFETY: paired with the release in `release`.
        let restore = unsafe { critical_section::acquire() };
        // SAFETY: written only here, inside the critical section just taken.
        unsafe { RESTORE = restore };
        with_state(|s| {
            let State { encoder, stderr } = s;
            encoder.start_frame(|bytes| write(stderr, bytes));
        });
    }

    unsafe fn flush() {}

    unsafe fn release() {
        with_state(|s| {
            let State { encoder, stderr } = s;
            encoder.end_frame(|bytes| write(stderr, bytes));
        });
        // SAFETY: `acquire` stored the state of the critical section it entered.
        unsafe { critical_section::release(RESTORE) };
    }

    unsafe fn write(bytes: &[u8]) {
        with_state(|s| {
            let State { encoder, stderr } = s;
            encoder.write(bytes, |out| write(stderr, out));
        });
    }
}
