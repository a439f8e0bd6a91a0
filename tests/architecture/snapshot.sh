#!/usr/bin/env bash
# Records what a refactoring must leave unchanged (issue 17): every exported benchmark problem
# (all `ies bench` kinds at N = 3) and the per-step CSVs of a 15-minute P1..P4 closed loop of
# Case 1 through ies.fmu. Run it with the binary before and after a change, then compare the two
# folders with compare_snapshots.py.
#   bash tests/architecture/snapshot.sh IES_BIN IES_FMU OUT_DIR
set -euo pipefail
ies=$1 fmu=$2 out=$3
mkdir -p "$out"
"$ies" bench --export "$out/bench" --kinds fast1,fast2,fast3,upper,slow,upper_cold,slow_cold \
    --horizon 3 --fmu "$fmu" > "$out/bench.log"
"$ies" run --case 1 --problems P1,P2,P3,P4 --hours 0.25 --fmu "$fmu" --out "$out/run" \
    --jobs 1 > "$out/run.log" 2>&1
