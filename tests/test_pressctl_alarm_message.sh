#!/usr/bin/env bash
# An active alarm's message always reaches `pressctl status`: it comes with the runtime's status
# (alarm_messages), not only from the Alarm history, which a client may not have received yet
# when the status arrives and which keeps only the newest 64 events (info events among them).
# After the emergency stop, 70 profile activations push its raise out of that history; every one
# of 20 status calls (10 text, 10 JSON) still gives its message.
# Usage: test_pressctl_alarm_message.sh BIN_DIR SOURCE_DIR WORK_DIR (PRESS_DOMAIN set by
# test_cell_tool).
BIN=$1 SRC=$2 WORK=$3
. "$(dirname "$0")/cell_lib.sh"
start_plant_runtime
C=("$BIN/pressctl")
D=(--domain "$PRESS_DOMAIN" --timeout 10)

expect_exit 0 "${C[@]}" upload "$SRC/profiles/soft-motion.json" --activate "${D[@]}"
expect_exit 0 "${C[@]}" cmd power-on "${D[@]}"
wait_status '"axis_state":[[:space:]]*"Standstill"'
expect_exit 0 "${C[@]}" cmd estop "${D[@]}"
wait_status '"axis_state":[[:space:]]*"ErrorStop"'
# 70 info events on the Alarm topic (each select makes the profile active again at once).
for i in $(seq 70); do
    "${C[@]}" cmd select soft-motion "${D[@]}" >/dev/null || fail "select $i"
done
missing=0
for i in $(seq 10); do
    out=$("${C[@]}" status "${D[@]}")
    echo "$out" | grep -q "^alarm 8: emergency stop at ram height" || {
        missing=$((missing + 1))
        echo "call $i: $(echo "$out" | grep '^alarm')"
    }
    "${C[@]}" status --json "${D[@]}" | grep -q '"alarm_messages":[[:space:]]*\[[[:space:]]*"emergency stop' ||
        missing=$((missing + 1))
done
echo "measured: $missing of 20 status calls without the active alarm's message"
[ "$missing" -eq 0 ] || fail "the alarm message was missing from $missing status calls"
echo "PASS"
