#!/usr/bin/env bash
# A second press-runtime with the press id of one already on the domain refuses to start (exit 1,
# saying why) and leaves the first one running; one with another press id starts beside it.
# Usage: test_runtime_duplicate.sh BIN_DIR SOURCE_DIR WORK_DIR (PRESS_DOMAIN set by test_cell_tool).
BIN=$1 SRC=$2 WORK=$3
. "$(dirname "$0")/cell_lib.sh"
start_plant_runtime
expect_exit 1 timeout 20 "$BIN/press-runtime" --domain "$PRESS_DOMAIN" --state-dir "$WORK/state2"
expect_output "another press-runtime serves press-1 on domain $PRESS_DOMAIN"
kill -0 "$RUNTIME_PID" || fail "the first runtime ended"
expect_exit 0 "$BIN/pressctl" status --domain "$PRESS_DOMAIN" --timeout 5
"$BIN/press-runtime" --domain "$PRESS_DOMAIN" --press press-2 --state-dir "$WORK/state3" \
    >"$WORK/runtime2.log" 2>&1 &
STARTED_PIDS+=($!)
expect_exit 0 "$BIN/pressctl" status --press press-2 --domain "$PRESS_DOMAIN" --timeout 10
echo "PASS"
