#!/usr/bin/env bash
# The link is supervised at rest in lockstep: while no cycle runs, press-runtime sends its last
# frame again every 100 ms and the plant answers it without a simulated cycle (simulated time
# stands still at rest: the cycle count does not move). A plant killed while the axis rests,
# powered and homed, is noticed: ErrorStop with the watchdog alarm, instead of a status that keeps
# showing "Operation enabled".
# Usage: test_pressctl_plant_dies_at_rest.sh BIN_DIR SOURCE_DIR WORK_DIR (PRESS_DOMAIN set by
# test_cell_tool).
BIN=$1 SRC=$2 WORK=$3
. "$(dirname "$0")/cell_lib.sh"
start_plant_runtime
C=("$BIN/pressctl")
D=(--domain "$PRESS_DOMAIN" --timeout 10)
cycle() {
    "${C[@]}" status --json "${D[@]}" | sed -n 's/^[[:space:]]*"cycle":[[:space:]]*\([0-9]*\).*/\1/p'
}

expect_exit 0 "${C[@]}" upload "$SRC/profiles/soft-motion.json" --activate "${D[@]}"
expect_exit 0 "${C[@]}" cmd power-on "${D[@]}"
wait_status '"axis_state":[[:space:]]*"Standstill"'
expect_exit 0 "${C[@]}" cmd home "${D[@]}"
sleep 0.3
wait_status '"homed":[[:space:]]*true'
wait_status '"axis_state":[[:space:]]*"Standstill"'
# At rest: heartbeats only; no simulated cycle runs (2 s, 20 heartbeats).
sleep 1
c0=$(cycle)
sleep 2
c1=$(cycle)
echo "measured: cycle $c0 -> $c1 over 2 s at rest"
[ -n "$c0" ] && [ "$c0" = "$c1" ] || fail "cycles ran at rest ($c0 -> $c1)"
expect_exit 0 "${C[@]}" status "${D[@]}"
expect_output "drive Operation enabled"

t0=$(date +%s.%N)
kill -KILL "$PLANT_PID"
wait_status '"axis_state":[[:space:]]*"ErrorStop"'
t1=$(date +%s.%N)
expect_exit 0 "${C[@]}" status "${D[@]}"
expect_output "alarm 6: drive feedback missing \(watchdog\)"
echo "measured: ErrorStop $(echo "$t1 - $t0" | bc) s after the plant was killed at rest (heartbeat every 0.1 s, answer timeout 2 s)"
echo "PASS"
