#!/usr/bin/env bash
# pressctl record writes every PressState it receives as a CSV row and flushes row by row: a
# recorder killed with SIGKILL leaves a readable CSV up to the kill (issue 10, item 6); one that
# runs out its --seconds ends cleanly with exit 0. Also pressctl watch against the same cell.
# Usage: test_pressctl_record.sh BIN_DIR SOURCE_DIR WORK_DIR (PRESS_DOMAIN set by test_cell_tool).
BIN=$1 SRC=$2 WORK=$3
. "$(dirname "$0")/cell_lib.sh"
"$BIN/press-cell" --domain "$PRESS_DOMAIN" --mode lockstep --live --out "$WORK/cell" \
    >"$WORK/cell.log" 2>&1 &
CELL_PID=$!
STARTED_PIDS+=("$CELL_PID")
"$BIN/pressctl" status --domain "$PRESS_DOMAIN" --timeout 15 >/dev/null || fail "no runtime"

expect_exit 0 "$BIN/pressctl" record --seconds 1 --out "$WORK/full.csv" --domain "$PRESS_DOMAIN"
rows=$("$BIN/test_cell_tool" csv "$WORK/full.csv") || fail "full.csv is not a clean CSV"
# 1 s at 1 kHz; best effort over loopback loses a few, so half is a safe floor.
[ "$rows" -ge 500 ] || fail "only $rows rows in 1 s"

"$BIN/pressctl" record --seconds 60 --out "$WORK/killed.csv" --domain "$PRESS_DOMAIN" &
REC_PID=$!
STARTED_PIDS+=("$REC_PID")
sleep 2
kill -KILL "$REC_PID"
wait "$REC_PID" 2>/dev/null
rows=$("$BIN/test_cell_tool" csv "$WORK/killed.csv") || fail "killed.csv is not readable"
echo "killed recorder left $rows rows"
[ "$rows" -ge 500 ] || fail "only $rows rows after 2 s"

# watch: a frame per 100 ms with the status and the newest PressState (not a terminal here, so
# one block per frame separated by "--"); 1 s gives about 10 frames, at least 5 on a busy machine.
expect_exit 0 "$BIN/pressctl" watch --seconds 1 --domain "$PRESS_DOMAIN"
frames=$(echo "$OUT" | grep -c '^--$')
[ "$frames" -ge 5 ] || fail "watch drew $frames frames in 1 s"
expect_output "ram +[0-9.]+ mm \(cmd"

expect_exit 2 "$BIN/pressctl" record --seconds 1 --domain "$PRESS_DOMAIN"
expect_exit 2 "$BIN/pressctl" record --seconds 1 --out /nonexistent/x.csv --domain "$PRESS_DOMAIN"
kill -INT "$CELL_PID"
wait "$CELL_PID"
rc=$?
[ "$rc" -eq 0 ] || { cat "$WORK/cell.log"; fail "press-cell --live exited $rc after Ctrl-C"; }
echo "PASS"
