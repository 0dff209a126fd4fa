#!/bin/bash
# Runs the real irace (Debian's r-cran-irace 3.5) on this project's simulator with AutoMoDe's
# Chocolate-6S parameter file, then measures its best final elite on 30 fresh runs (seeds
# 1,000,000-1,000,029, the design bench's seeds) and appends one JSON line to RESULTS.
#   scripts/irace/run.sh BUDGET SEED OUT_DIR [RESULTS.jsonl]
# Environment: PFSM (pfsm binary, default target/release/pfsm), IRACE (the irace script,
# default from PATH or Debian's /usr/lib/R/site-library/irace/bin/irace), IRACE_PARALLEL (default 1).
# A measurement tool, not a test: see docs/design.md, "Comparing with irace".
set -eu
[ $# -ge 3 ] || { echo "usage: $0 BUDGET SEED OUT_DIR [RESULTS.jsonl]" >&2; exit 2; }
BUDGET=$1; SEED=$2; OUT=$3; RESULTS=${4:-}
HERE=$(cd "$(dirname "$0")" && pwd)
ROOT=$(cd "$HERE/../.." && pwd)
export PFSM=${PFSM:-$ROOT/target/release/pfsm}
[ -x "$PFSM" ] || { echo "$0: $PFSM not found: cargo build --release -p pfsm-host --bin pfsm" >&2; exit 1; }
IRACE=${IRACE:-$(command -v irace || echo /usr/lib/R/site-library/irace/bin/irace)}
[ -x "$IRACE" ] || { echo "$0: irace not found: apt-get install r-cran-irace" >&2; exit 1; }
mkdir -p "$OUT"
OUT=$(cd "$OUT" && pwd)
[ ! -e "$OUT/irace.Rdata" ] || { echo "$0: $OUT already holds an irace run" >&2; exit 1; }
cp "$HERE/parameters-chocolate-6s.txt" "$OUT/parameters.txt"
echo foraging > "$OUT/instances.txt"
cat > "$OUT/scenario.txt" <<SCEN
parameterFile = "$OUT/parameters.txt"
targetRunner = "$HERE/target-runner"
trainInstancesDir = ""
trainInstancesFile = "$OUT/instances.txt"
execDir = "$OUT"
logFile = "$OUT/irace.Rdata"
maxExperiments = $BUDGET
digits = 2
seed = $SEED
parallel = ${IRACE_PARALLEL:-1}
SCEN
export PFSM_LOG="$OUT/runs.txt"
start=$(date +%s)
"$IRACE" --scenario "$OUT/scenario.txt" > "$OUT/irace.log" 2>&1
wall=$(( $(date +%s) - start ))
unset PFSM_LOG
Rscript "$HERE/summarise.R" "$OUT/irace.Rdata" "$OUT"
best=$(head -n1 "$OUT/elites.txt")
scores=$("$PFSM" simulate --fsm "$best" --runs 30 --seed 1000000 --jobs 1 --score-only | paste -sd, -)
line="{\"tool\":\"irace-3.5\",\"budget\":$BUDGET,\"seed\":$SEED,\"wall_s\":$wall,\"best\":\"$best\",\"fresh_scores\":[$scores]}"
echo "$line"
if [ -n "$RESULTS" ]; then echo "$line" >> "$RESULTS"; fi
