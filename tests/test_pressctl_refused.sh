#!/usr/bin/env bash
# Commands the runtime must refuse in the state it is in are refused with a reason (exit 1), and
# the same commands are accepted (exit 0) once the state allows them.
# Usage: test_pressctl_refused.sh BIN_DIR SOURCE_DIR WORK_DIR (PRESS_DOMAIN set by test_cell_tool).
BIN=$1 SRC=$2 WORK=$3
. "$(dirname "$0")/cell_lib.sh"
start_plant_runtime
C=("$BIN/pressctl")
D=(--domain "$PRESS_DOMAIN" --timeout 10)

wait_axis() {
    wait_status "\"axis_state\":[[:space:]]*\"$1\""
}

expect_exit 0 "${C[@]}" upload "$SRC/profiles/soft-motion.json" --activate "${D[@]}"
expect_exit 1 "${C[@]}" cmd start --strokes 1 "${D[@]}"
expect_output "refused: .+"
expect_exit 1 "${C[@]}" cmd home "${D[@]}"
expect_output "refused: .+"
expect_exit 1 "${C[@]}" cmd select no-such-profile "${D[@]}"
expect_output "refused"

expect_exit 0 "${C[@]}" cmd power-on "${D[@]}"
wait_axis Standstill
# Powered but not homed: start says why not.
expect_exit 1 "${C[@]}" cmd start --strokes 1 "${D[@]}"
expect_output "refused: .*hom"
expect_exit 0 "${C[@]}" cmd home "${D[@]}"
sleep 0.3
wait_axis Standstill
wait_status '"homed":[[:space:]]*true'
expect_exit 0 "${C[@]}" cmd start --strokes 1 "${D[@]}"
# An emergency stop is accepted in any state; afterwards start is refused until reset.
expect_exit 0 "${C[@]}" cmd estop "${D[@]}"
wait_axis ErrorStop
expect_exit 1 "${C[@]}" cmd start --strokes 1 "${D[@]}"
expect_output "refused: .+"
expect_exit 0 "${C[@]}" cmd reset "${D[@]}"
# Usage errors never reach the runtime.
expect_exit 2 "${C[@]}" cmd start --strokes 0 "${D[@]}"
expect_exit 2 "${C[@]}" cmd jump "${D[@]}"
expect_exit 2 "${C[@]}" cmd select "${D[@]}"
echo "PASS"
