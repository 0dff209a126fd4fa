#!/usr/bin/env bash
# Builds both firmware images and prints their section sizes (text/data/bss, bytes), the e-puck2
# image's flash (text + data) and static RAM (data + bss) against their limits, then for each image
# its code and read-only data by origin: which crates the flash goes to.
#
# Usage: scripts/image-size.sh
# Needs llvm-size and llvm-nm: `rustup component add llvm-tools` (or a system LLVM).
# Exit status 1 if the e-puck2 image's flash exceeds 56 KiB or its static RAM 16 KiB.
set -euo pipefail

root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
target=thumbv7em-none-eabihf

tool() {
    local bin
    bin="$(rustc --print sysroot)/lib/rustlib/$(rustc -vV | sed -n 's/^host: //p')/bin/$1"
    if [ -x "$bin" ]; then echo "$bin"; return; fi
    if command -v "$1" >/dev/null; then command -v "$1"; return; fi
    echo "image-size: $1 not found; install it: rustup component add llvm-tools" >&2
    exit 2
}
size="$(tool llvm-size)"
nm="$(tool llvm-nm)"

if [ ! -d "$(rustc --print sysroot)/lib/rustlib/$target" ]; then
    echo "image-size: Rust target $target missing; install it: rustup target add $target" >&2
    exit 2
fi

for image in epuck2 qemu; do
    (cd "$root/firmware/images/$image" && cargo build --release --quiet)
done

epuck2="$root/firmware/images/epuck2/target/$target/release/pfsm-epuck2"
qemu="$root/firmware/images/qemu/target/$target/release/pfsm-qemu"

echo "== section sizes (bytes)"
"$size" "$epuck2" "$qemu"

# The e-puck2 image's budget: flash = text + data (data's initial values live in flash), static RAM
# = data + bss.
read -r text data bss < <("$size" "$epuck2" | awk 'NR == 2 { print $1, $2, $3 }')
flash=$((text + data))
ram=$((data + bss))
flash_limit=$((56 * 1024))
ram_limit=$((16 * 1024))
awk -v f="$flash" -v r="$ram" 'BEGIN {
    printf "== e-puck2 image: flash %d bytes (%.1f KiB; limit 56 KiB, goal 48 KiB), static RAM %d bytes (%.1f KiB; limit 16 KiB)\n", f, f / 1024, r, r / 1024
}'
status=0
if [ "$flash" -gt "$flash_limit" ]; then
    echo "image-size: the e-puck2 image's flash ($flash bytes) exceeds 56 KiB" >&2
    status=1
fi
if [ "$ram" -gt "$ram_limit" ]; then
    echo "image-size: the e-puck2 image's static RAM ($ram bytes) exceeds 16 KiB" >&2
    status=1
fi

# Code + read-only data by origin, from an image's symbol table (sizes in decimal). LTO inlines code
# into its callers (the run loop holds the inlined control step), so the per-crate figures are
# lower bounds and "image" holds what was inlined into the image's own functions.
#   controller+logger: pfsm_firmware (without the scripted robot) and pfsm_shared
#   config parser:     pfsm_shared::config and core's float parsing (none since the machine is
#                      compiled in; listed so that a regression shows)
#   float formatting:  core's float printing (likewise none)
#   script:            pfsm_firmware::script (the emulator's scripted robot)
#   math:              libm and compiler_builtins (soft f64, memcpy)
#   defmt:             defmt and its transport (defmt-rtt, the emulator's stderr logger)
#   hal+runtime:       stm32f4xx-hal, embedded-hal(-bus), cortex-m(-rt), semihosting, panic handler
#   image:             the image's own code (main, drivers glue, interrupt handlers)
#   other:             everything else (core::fmt, core)
by_origin() {
    echo "== $1 image: code + read-only data by origin (bytes)"
    "$nm" --demangle --print-size --radix=d "$2" |
        awk 'NF >= 4 && $3 ~ /^[tTrR]$/ {
            name = $0; size = $2 + 0
            if (name ~ /pfsm_firmware::script|pfsm_firmware\.\.script/) c = "script"
            else if (name ~ /pfsm_shared::config|pfsm_shared\.\.config|dec2flt|FromStr/) c = "config parser"
            else if (name ~ /flt2dec|fmt::float/) c = "float formatting"
            else if (name ~ /pfsm_(firmware|shared)/) c = "controller+logger"
            else if (name ~ /libm::|compiler_builtins|__aeabi|memcpy|memset|memmove/) c = "math"
            else if (name ~ /defmt/) c = "defmt"
            else if (name ~ /stm32f4xx_hal|embedded_hal|cortex_m|semihosting|panic_|__pre_init|Reset|HardFault|DefaultHandler/) c = "hal+runtime"
            else if (name ~ /pfsm_epuck2|pfsm_qemu|pfsm_image/) c = "image"
            else c = "other"
            sum[c] += size
        } END {
            for (c in sum) printf "%-18s %d\n", c, sum[c]
        }' | sort
}
by_origin e-puck2 "$epuck2"
by_origin emulator "$qemu"
exit "$status"
