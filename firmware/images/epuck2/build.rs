//! Puts this image's `memory.x` on the linker's path and compiles in its build-time settings:
//! `PFSM_FSM` checked with the parser `pfsm fsm check` uses (a malformed machine fails the build
//! with the parser's message), the numeric settings checked as numbers. See `src/main.rs`.

use pfsm_image_build::{fail, link_memory_x, machine_source, setting_source, write_out};

/// The machine run when `PFSM_FSM` is not set: Results-Transferability, experiment 1, e-puck
/// foraging, first machine.
const DEFAULT_FSM: &str = "--nstates 4 --s0 0 --rwm0 4 --n0 2 --n0x0 0 --c0x0 0 --p0x0 0.5 \
    --n0x1 0 --c0x1 3 --p0x1 6 --w0x1 15.42 --s1 2 --n1 2 --n1x0 0 --c1x0 2 --p1x0 0.13 --n1x1 0 \
    --c1x1 2 --p1x1 0.45 --s2 4 --att2 4.89 --n2 2 --n2x0 0 --c2x0 2 --p2x0 0.16 --n2x1 0 \
    --c2x1 5 --p2x1 0.44 --s3 1 --n3 3 --n3x0 2 --c3x0 5 --p3x0 0.44 --n3x1 1 --c3x1 4 --p3x1 8 \
    --w3x1 1.65 --n3x2 0 --c3x2 4 --p3x2 6 --w3x2 9.63";

fn main() {
    link_memory_x(include_bytes!("memory.x"));
    println!("cargo:rerun-if-env-changed=PFSM_FSM");
    let fsm = match std::env::var("PFSM_FSM") {
        Ok(text) => text,
        Err(std::env::VarError::NotPresent) => DEFAULT_FSM.to_string(),
        Err(std::env::VarError::NotUnicode(_)) => fail("PFSM_FSM is not UTF-8"),
    };
    let mut source = match machine_source("MACHINE", &fsm) {
        Ok(source) => source,
        Err(e) => fail(&format!("PFSM_FSM: {e}")),
    };
    source += &setting_source::<u16>("PFSM_ROBOT_ID", "ROBOT_ID", "u16");
    source += &setting_source::<u64>("PFSM_SEED", "SEED", "u64");
    source += &setting_source::<u32>("PFSM_RUN", "RUN", "u32");
    source += &setting_source::<u32>("PFSM_STEPS", "STEPS", "u32");
    write_out("settings.rs", &source);
}
