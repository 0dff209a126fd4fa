#!/usr/bin/env bash
# Runs every test of the project on a fresh machine: sets up what the tests need, then runs them.
#
# Needs: rustup (for the thumbv7em-none-eabihf target) and, for the emulator test, qemu-system-arm
# (Debian: `apt-get install qemu-system-arm`; installed here when run as root with apt available).
set -euo pipefail
cd "$(dirname "$0")/.."

echo "== setup: rustup target thumbv7em-none-eabihf, llvm-tools (image sizes)"
rustup target add thumbv7em-none-eabihf
rustup component add llvm-tools

if ! command -v qemu-system-arm >/dev/null 2>&1; then
    if [ "$(id -u)" = 0 ] && command -v apt-get >/dev/null 2>&1; then
        echo "== setup: installing qemu-system-arm"
        apt-get update -qq
        DEBIAN_FRONTEND=noninteractive apt-get install -y -qq qemu-system-arm >/dev/null
    else
        echo "qemu-system-arm is missing; install it with: sudo apt-get install qemu-system-arm" >&2
        exit 1
    fi
fi

echo "== no_std: pfsm-shared and pfsm-firmware for thumbv7em-none-eabihf (the firmware with its defmt log too)"
cargo build -p pfsm-shared -p pfsm-firmware --target thumbv7em-none-eabihf
cargo build -p pfsm-firmware --features defmt --target thumbv7em-none-eabihf

echo "== firmware images (epuck2: built, not run; qemu: run by the tests)"
./scripts/image-size.sh

echo "== tests"
# Benchmarks are measured with `cargo bench`, not run here (they are compiled by clippy in CI).
cargo test --workspace --lib --bins --tests --examples
cargo test --workspace --doc
