#!/usr/bin/env bash
# press-cell --presses 2: two presses (press-1, press-2) in one cell on one DDS domain, 3 strokes
# each, each with its own summary and recording of its own press id only; with DDS Security the
# same (each press's runtime and plant under their roles, in their press's partition).
# Usage: test_cell_presses.sh BIN_DIR SOURCE_DIR WORK_DIR (PRESS_DOMAIN set by test_cell_tool).
BIN=$1 SRC=$2 WORK=$3
. "$(dirname "$0")/cell_lib.sh"
check_run() { # out_dir
    for p in press-1 press-2; do
        [ -s "$1/$p/summary.json" ] || fail "no $1/$p/summary.json"
        grep -Eq '"strokes_completed":[[:space:]]*3,' "$1/$p/summary.json" ||
            fail "$p: not 3 strokes: $(cat "$1/$p/summary.json")"
        grep -Eq '"final_state":[[:space:]]*"Standstill"' "$1/$p/summary.json" || fail "$p: final state"
        # The recording holds its own press's rows only (the other press shares the domain).
        [ "$(cut -d, -f1 "$1/$p/cycles.csv" | sort -u | grep -v press_id)" = "$p" ] ||
            fail "$p: cycles.csv holds rows of another press"
    done
}
expect_exit 0 "$BIN/press-cell" --presses 2 --strokes 3 --domain "$PRESS_DOMAIN" --out "$WORK/open"
expect_output "==== press-1 "
expect_output "==== press-2 "
expect_output "press-2: exit 0"
check_run "$WORK/open"
"$SRC/config/security/make-pki.sh" "$WORK/pki" >/dev/null || fail "make-pki.sh"
expect_exit 0 "$BIN/press-cell" --presses 2 --strokes 3 --domain "$PRESS_DOMAIN" --out "$WORK/secure" \
    --security "$WORK/pki"
check_run "$WORK/secure"
expect_exit 2 "$BIN/press-cell" --presses 2 --press press-7
expect_exit 2 "$BIN/press-cell" --presses 9
echo "PASS"
