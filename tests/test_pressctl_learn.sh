#!/usr/bin/env bash
# pressctl cmd learn on|off|reset (issue 16): the learned forming force is on by default
# ([learning] enabled = 1), switched off and on again and reset from a client in any axis state,
# the status shows it (learn_on, learn_strokes, diepro_armed); a wrong argument is refused by
# pressctl naming the three words, and nothing is sent.
# Usage: test_pressctl_learn.sh BIN SRC WORK (through test_cell_tool domain)
BIN=$1 SRC=$2 WORK=$3
. "$(dirname "$0")/cell_lib.sh"
D=(--domain "$PRESS_DOMAIN" --timeout 10)
st() { "$BIN/pressctl" status --json "${D[@]}"; }
# The status comes a few times a second: wait for the field to show the value.
wait_for() {
    for i in $(seq 50); do
        [ "$(st | jq -r "$1")" = "$2" ] && return 0
        sleep 0.1
    done
    fail "$1 is not $2: $(st | jq -c '{learn_on, learn_strokes, diepro_armed, diepro_strokes}')"
}

start_plant_runtime
"$BIN/pressctl" status "${D[@]}" >/dev/null || fail "press-runtime did not answer"
wait_for .learn_on true
wait_for .learn_strokes 0
wait_for .diepro_armed false
expect_exit 0 "$BIN/pressctl" cmd learn off "${D[@]}"
expect_output "^learn: accepted"
wait_for .learn_on false
expect_exit 0 "$BIN/pressctl" cmd learn on "${D[@]}"
wait_for .learn_on true
expect_exit 0 "$BIN/pressctl" cmd learn reset "${D[@]}"
expect_output "^learn: accepted"
expect_exit 2 "$BIN/pressctl" cmd learn maybe "${D[@]}"
expect_output "needs on, off or reset, not maybe"
expect_exit 2 "$BIN/pressctl" cmd learn "${D[@]}"
expect_output "needs on, off or reset"
echo "PASS"
