#!/usr/bin/env bash
# Builds the emulator image (firmware/images/qemu) and runs it in QEMU's mps2-an386 machine.
#
# Usage: scripts/qemu-run.sh [FRAMES_FILE [LOG_FILE]]
#   FRAMES_FILE  where the trace frames go, one hex line per frame (the image's semihosting stdout)
#                (default: firmware/images/qemu/target/frames.hex)
#   LOG_FILE     where the image's defmt log goes, binary (its semihosting stderr; QEMU's own
#                messages too) (default: firmware/images/qemu/target/defmt.bin); decode it with the
#                image's ELF, e.g. `defmt-print -e ELF < LOG_FILE`, or read it in tests/tests/qemu.rs
# Environment:
#   QEMU_TIMEOUT seconds before the emulator is killed (default 300)
#
# Exit status: the image's own (0 only if every run in runs.txt completed without a dropped or
# unencodable frame), 124 on timeout, or non-zero if a tool is missing.
set -euo pipefail

root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
image="$root/firmware/images/qemu"
frames="${1:-$image/target/frames.hex}"
log="${2:-$image/target/defmt.bin}"
target=thumbv7em-none-eabihf

if ! command -v qemu-system-arm >/dev/null; then
    echo "qemu-run: qemu-system-arm not found; install it: apt-get install qemu-system-arm" >&2
    exit 2
fi
if [ ! -d "$(rustc --print sysroot)/lib/rustlib/$target" ]; then
    echo "qemu-run: Rust target $target missing; install it: rustup target add $target" >&2
    exit 2
fi

# Cargo reads the image's .cargo/config.toml (target, linker script) only from inside its directory.
(cd "$image" && cargo build --release --quiet)
elf="$image/target/$target/release/pfsm-qemu"

mkdir -p "$(dirname "$frames")" "$(dirname "$log")"
status=0
timeout "${QEMU_TIMEOUT:-300}" qemu-system-arm \
    -machine mps2-an386 -cpu cortex-m4 \
    -nographic -monitor none -serial none \
    -semihosting-config enable=on,target=native \
    -kernel "$elf" >"$frames" 2>"$log" || status=$?
if [ "$status" != 0 ]; then
    echo "qemu-run: the image failed (exit $status); its defmt log is in $log (decode: defmt-print -e $elf < $log)" >&2
fi
exit "$status"
