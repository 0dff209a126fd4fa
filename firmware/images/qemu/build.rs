//! Puts this image's `memory.x` on the linker's path and compiles in the runs of `runs.txt`, each
//! machine checked with the parser `pfsm fsm check` uses: a malformed line fails the build with its
//! line number and the parser's message.

use pfsm_image_build::{fail, link_memory_x, runs_source, write_out};

fn main() {
    link_memory_x(include_bytes!("memory.x"));
    println!("cargo:rerun-if-changed=runs.txt");
    let text = std::fs::read_to_string("runs.txt")
        .unwrap_or_else(|e| fail(&format!("cannot read runs.txt: {e}")));
    let source = runs_source(&text).unwrap_or_else(|e| fail(&format!("runs.txt: {e}")));
    write_out("runs.rs", &source);
}
