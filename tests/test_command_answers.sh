#!/usr/bin/env bash
# Every command gets its CommandResult (issue 19): at rest and while stroking, in lockstep, a few
# hundred commands from one long-lived client (test_answer_tool) and a hundred from fresh
# pressctl processes (the first command of a new client: its CommandResult reader may not be
# matched by the runtime's writer yet when the command arrives; such answers were lost, about 1
# in 100-600 here, and pressctl waited its whole timeout, exit 3). Each command may wait 10 s: a
# behaviour test, not a speed test (the answer times are printed, not judged).
# Usage: test_command_answers.sh BIN_DIR SOURCE_DIR WORK_DIR (PRESS_DOMAIN set by test_cell_tool).
BIN=$1 SRC=$2 WORK=$3
. "$(dirname "$0")/cell_lib.sh"
N_TOOL=${N_TOOL:-300} N_FRESH=${N_FRESH:-100}
start_plant_runtime
C=("$BIN/pressctl")
D=(--domain "$PRESS_DOMAIN" --timeout 10)

expect_exit 0 "${C[@]}" upload "$SRC/profiles/soft-motion.json" --activate "${D[@]}"
expect_exit 0 "${C[@]}" cmd power-on "${D[@]}"
wait_status '"axis_state":[[:space:]]*"Standstill"'

# phase WORD EXIT: N_TOOL commands from one client, then N_FRESH from fresh pressctl processes,
# each expected to exit EXIT (1: refused); exit 3 is an unanswered command.
phase() {
    local word=$1 want=$2 lost=0 wrong=0 rc i
    "$BIN/test_answer_tool" --domain "$PRESS_DOMAIN" --count "$N_TOOL" --command "$word" ||
        fail "'$word': commands from one client went unanswered"
    for i in $(seq "$N_FRESH"); do
        "${C[@]}" cmd "$word" "${D[@]}" >"$WORK/fresh.out" 2>&1
        rc=$?
        if [ "$rc" -eq 3 ]; then
            lost=$((lost + 1))
            echo "fresh pressctl $i: $(cat "$WORK/fresh.out")"
        elif [ "$rc" -ne "$want" ]; then
            wrong=$((wrong + 1))
            echo "fresh pressctl $i: exit $rc: $(cat "$WORK/fresh.out")"
        fi
    done
    echo "measured: $N_FRESH '$word' commands from fresh pressctl processes: $lost unanswered, $wrong other than exit $want"
    [ "$lost" -eq 0 ] || fail "'$word': $lost of $N_FRESH commands from fresh pressctl processes unanswered"
    [ "$wrong" -eq 0 ] || fail "'$word': $wrong of $N_FRESH fresh commands exited other than $want"
}

# At rest (lockstep runs no cycle while the axis rests; reset is judged by the cycle: refused,
# nothing to reset).
phase reset 1
expect_exit 0 "${C[@]}" cmd home "${D[@]}"
wait_status '"homed":[[:space:]]*true'
wait_status '"axis_state":[[:space:]]*"Standstill"'
expect_exit 0 "${C[@]}" cmd start --continuous "${D[@]}"
wait_status '"axis_state":[[:space:]]*"SynchronizedMotion"'
# Stroking: home is refused by the cycle (busy with another motion); the strokes go on.
phase home 1
wait_status '"axis_state":[[:space:]]*"SynchronizedMotion"'
echo "PASS"
