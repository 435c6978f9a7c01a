#!/usr/bin/env bash
# press-cell's exit codes for what goes wrong before the strokes: usage (2), unreadable input (2),
# a profile the runtime rejects (7, with the reasons), a press fault (6), a child that cannot
# start (3).
# Usage: test_cell_exit_codes.sh BIN_DIR SOURCE_DIR WORK_DIR (PRESS_DOMAIN set by test_cell_tool).
BIN=$1 SRC=$2 WORK=$3
. "$(dirname "$0")/cell_lib.sh"
CELL=("$BIN/press-cell" --domain "$PRESS_DOMAIN")
expect_exit 2 "${CELL[@]}" --strokes 0
expect_exit 2 "${CELL[@]}" --live --strokes 2
expect_exit 2 "${CELL[@]}" --mode fast
expect_exit 2 "${CELL[@]}" --profile "$WORK/none.json"
expect_output "none.json"
expect_exit 2 "${CELL[@]}" --config "$WORK/none.ini"
expect_exit 0 "${CELL[@]}" --help
expect_output "exit codes"

bad=$(ls "$SRC"/profiles/invalid/*.json | head -n 1)
expect_exit 7 "${CELL[@]}" --profile "$bad" --out "$WORK/rejected"
expect_output "rejected"

# A drive fault injected mid-stroke (cycle 3000 is in the first stroke: homing ends near cycle
# 1150): the press goes to ErrorStop, press-cell exits 6 and its summary says so.
expect_exit 6 "${CELL[@]}" --strokes 3 --out "$WORK/fault" --plant-arg --fault-at-cycle \
    --plant-arg 3000
expect_output "ErrorStop"
"$BIN/test_cell_tool" check "$WORK/fault/summary.json" final_state==ErrorStop \
    strokes_completed=0 || fail "summary.json of the faulted run"

# A copy of press-cell whose folder lacks press-runtime: the start fails with 3.
mkdir -p "$WORK/bin"
cp "$BIN/press-cell" "$BIN/press-plant" "$WORK/bin/"
expect_exit 3 "$WORK/bin/press-cell" --domain "$PRESS_DOMAIN" --out "$WORK/nostart"
expect_output "press-runtime"
echo "PASS"
