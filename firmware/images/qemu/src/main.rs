//! The controller on QEMU's `mps2-an386` (Cortex-M4F with FPU), driven by the scripted robot of
//! `pfsm_firmware::script` through the runs listed in `runs.txt`, compiled in by `build.rs` (each
//! machine checked there by the parser `pfsm fsm check` uses; the image has no parser).
//!
//! Output, all through semihosting:
//! - stdout: every trace frame, in order, as one line of lowercase hex (the frame's bytes, COBS
//!   delimiter included);
//! - stderr: the defmt log (boot line, one line per run, the controller's fault and recovery lines,
//!   stack high-water and footprint), binary, decoded on the host with this ELF;
//! - exit status: success only if no frame was dropped or failed to encode.
//!
//! The host replays the same runs through the same code and compares the frames byte for byte
//! (`tests/tests/qemu.rs`), so the emulator proves the controller behaves identically on the target's
//! float unit, integer widths and `no_std` build.

#![no_std]
#![no_main]

mod defmt_stderr;
mod semihosting_sink;
mod stack;

use core::mem::size_of;
use cortex_m_semihosting::debug;
use panic_semihosting as _;

use pfsm_firmware::script::{run_script, Scenario, SCRIPT_QUEUE_BYTES};
use pfsm_firmware::{Controller, Logger, TraceQueue};
use pfsm_shared::trace::TraceWriter;
use pfsm_shared::Machine;

use crate::semihosting_sink::HexLines;

/// One line of `runs.txt`, as `build.rs` emits it.
struct Run {
    /// Line in `runs.txt`, for the log.
    line: u32,
    seed: u64,
    steps: u32,
    scenario: Scenario,
    /// The machine's short hash (CRC-32 of its canonical string).
    hash: u32,
    machine: Machine,
}

include!(concat!(env!("OUT_DIR"), "/runs.rs"));

#[cortex_m_rt::entry]
fn main() -> ! {
    let paint = stack::Paint::new();
    defmt::info!("pfsm-qemu boot: {=usize} runs", RUNS.len());
    let ok = run_all();
    match paint.high_water() {
        Some(bytes) => defmt::info!("stack high-water: {=usize} bytes", bytes),
        None => defmt::warn!("stack high-water: more than {=usize} bytes", stack::PAINTED),
    }
    defmt::info!(
        "footprint: controller {=usize} bytes, logger {=usize} bytes, queue {=usize} bytes, hex sink {=usize} bytes",
        size_of::<Controller>(),
        size_of::<Logger<'static, TraceWriter, SCRIPT_QUEUE_BYTES>>(),
        size_of::<TraceQueue<SCRIPT_QUEUE_BYTES>>(),
        size_of::<HexLines>(),
    );
    debug::exit(if ok {
        debug::EXIT_SUCCESS
    } else {
        debug::EXIT_FAILURE
    });
    // Only reached if the host ignores the exit request.
    loop {
        cortex_m::asm::wfi();
    }
}

/// Runs every run of [`RUNS`]; false if anything went wrong (already logged).
///
/// Not inlined, so its frame (queue, logger, controller) lies below the painted stack pointer.
#[inline(never)]
fn run_all() -> bool {
    let Some(mut sink) = HexLines::open() else {
        defmt::error!("semihosting stdout unavailable");
        return false;
    };
    let mut ok = true;
    for (index, run) in RUNS.into_iter().enumerate() {
        defmt::info!(
            "run {=usize} (runs.txt:{=u32}): machine {=u32:08x}, seed {=u64}, {=u32} steps, {=usize} scripted faults",
            index,
            run.line,
            run.hash,
            run.seed,
            run.steps,
            run.scenario.faults.len()
        );
        let report = match run_script(run.machine, run.seed, run.steps, run.scenario, &mut sink) {
            Ok(r) => r,
            Err(_) => {
                defmt::error!("run {=usize}: the trace writer rejected the robot id", index);
                ok = false;
                continue;
            }
        };
        defmt::info!(
            "run {=usize} done: {=u32} entries, {=u32} dropped, {=u32} encode errors, final state {=u8}",
            index,
            report.entries,
            report.dropped,
            report.encode_errors,
            report.final_state
        );
        ok &= report.dropped == 0 && report.encode_errors == 0 && !sink.failed();
    }
    ok
}
