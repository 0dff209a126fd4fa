#!/usr/bin/env bash
# Builds a profile-guided `pfsm` (target/pgo/release/pfsm) for long design campaigns.
#
# The simulator's inner loops are branchy (walls, bodies in reach, lost packets); laid out by a
# profile of real runs they run about 5% faster. The numbers are the same bit for bit: the
# profile changes code layout and inlining, not arithmetic.
#
# Steps: an instrumented build, a training workload (a short design, a simulation with dumps and
# an estimate on them, so that every main path has a profile), the merge, the final build.
# Needs rustup's llvm-tools component (installed here with `rustup component add llvm-tools`).
# About 10 minutes on 2 cores.
set -euo pipefail
cd "$(dirname "$0")/.."
root=$(pwd)

rustup component add llvm-tools
sysroot=$(rustc --print sysroot)
host=$(rustc -vV | sed -n 's/^host: //p')
profdata="$sysroot/lib/rustlib/$host/bin/llvm-profdata"
if [ ! -x "$profdata" ]; then
    echo "llvm-profdata not found at $profdata; install it with: rustup component add llvm-tools" >&2
    exit 1
fi

data="$root/target/pgo-data"
work="$root/target/pgo-train"
rm -rf "$data" "$work"
mkdir -p "$work"

echo "== instrumented build (target/pgo-gen)"
RUSTFLAGS="-Cprofile-generate=$data" cargo build --release -p pfsm-host --target-dir target/pgo-gen
gen="$root/target/pgo-gen/release/pfsm"
# The build scripts of the instrumented build write profiles too; only the workload's count.
rm -rf "$data"

echo "== training workload"
"$gen" design --budget 1500 --seed 3 --no-dumps --jobs 1 --out "$work/design" >/dev/null
canonical="--nstates 2 --s0 0 --rwm0 5 --n0 1 --n0x0 0 --c0x0 0 --p0x0 0.54 --s1 2 --n1 1 --n1x0 0 --c1x0 2 --p1x0 0.12"
"$gen" simulate --fsm "$canonical" --runs 10 --seed 1 --out "$work/runs" >/dev/null
"$gen" estimate --remove-state 1 "$work/runs" >/dev/null
"$gen" estimate --set 0.0.p=0.3 "$work/runs" >/dev/null

echo "== merge"
"$profdata" merge -o "$root/target/pgo.profdata" "$data"

echo "== profile-guided build (target/pgo)"
RUSTFLAGS="-Cprofile-use=$root/target/pgo.profdata" cargo build --release -p pfsm-host --target-dir target/pgo
echo "built $root/target/pgo/release/pfsm"
