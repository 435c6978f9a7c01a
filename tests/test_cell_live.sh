#!/usr/bin/env bash
# press-cell --live outlives what the operator is there to handle: an emergency stop (ErrorStop),
# a drive fault and refused commands leave every process up; reset, power-on and start bring it
# back to stroking. Without --mode on a kernel without PREEMPT_RT the live cell runs in lockstep
# paced to real time, and says so in its banner and in the runtime's status. SIGTERM stops at
# TDC and shuts down with exit 0, leaving no process behind. A counted run still exits 6 on a
# fault (test_cell_exit_codes).
# Usage: test_cell_live.sh BIN_DIR SOURCE_DIR WORK_DIR (PRESS_DOMAIN set by test_cell_tool).
BIN=$1 SRC=$2 WORK=$3
. "$(dirname "$0")/cell_lib.sh"
C=("$BIN/pressctl")
D=(--domain "$PRESS_DOMAIN" --timeout 10)

wait_axis() {
    wait_status "\"axis_state\":[[:space:]]*\"$1\""
}

# alive: press-cell and its children are all still running.
alive() {
    local p
    for p in "$CELL_PID" "$PLANT_PID" "$RUNTIME_PID"; do
        kill -0 "$p" 2>/dev/null || { cat "$WORK/cell.log"; fail "process $p ended ($1)"; }
    done
}

# press-cell's own defaults for --live (no --mode).
"$BIN/press-cell" --domain "$PRESS_DOMAIN" --live --out "$WORK/cell" >"$WORK/cell.log" 2>&1 &
CELL_PID=$!
STARTED_PIDS+=("$CELL_PID")
wait_cell_stroking "$WORK/cell.log"

if [ "$(cat /sys/kernel/realtime 2>/dev/null)" != 1 ]; then
    grep -q "lockstep paced to real time" "$WORK/cell.log" || fail "the banner does not say lockstep paced"
    expect_exit 0 "${C[@]}" status --json "${D[@]}"
    expect_output '"timing":[[:space:]]*"lockstep paced to real time'
    expect_output '"lockstep_max_speed":[[:space:]]*1'
fi

# A refused command: the cell stays up.
expect_exit 1 "${C[@]}" cmd home "${D[@]}"
sleep 1
alive "after a refused command"

# Emergency stop: ErrorStop with its alarm; the cell stays up; reset, power on, start: stroking.
expect_exit 0 "${C[@]}" cmd estop "${D[@]}"
wait_axis ErrorStop
expect_exit 0 "${C[@]}" status "${D[@]}"
expect_output "alarm 8: emergency stop"
sleep 2
alive "in ErrorStop after the emergency stop"
grep -q "the cell stays up" "$WORK/cell.log" || fail "press-cell did not say it stays up"
expect_exit 0 "${C[@]}" cmd reset "${D[@]}"
wait_axis Disabled
expect_exit 0 "${C[@]}" cmd power-on "${D[@]}"
wait_axis Standstill
expect_exit 0 "${C[@]}" cmd start --continuous "${D[@]}"
wait_axis SynchronizedMotion
alive "stroking again after the reset"

# A drive fault raised in the plant while stroking: ErrorStop (alarm 7), the cell up; reset
# clears the drive's fault.
"$BIN/test_cell_tool" plant-fault 0xFF42 || fail "PlantControl not delivered"
wait_axis ErrorStop
expect_exit 0 "${C[@]}" status "${D[@]}"
expect_output "alarm 7: drive fault"
sleep 1
alive "after the drive fault"
# The power is still asked for (unlike after the emergency stop): the reset powers up again.
expect_exit 0 "${C[@]}" cmd reset "${D[@]}"
wait_axis Standstill
expect_exit 0 "${C[@]}" cmd start --continuous "${D[@]}"
wait_axis SynchronizedMotion
alive "stroking again after the drive fault"

# SIGTERM: stop at TDC, then shut down, exit 0, no process left.
kill -TERM "$CELL_PID"
rc=0
wait "$CELL_PID" || rc=$?
cat "$WORK/cell.log"
[ "$rc" -eq 0 ] || fail "press-cell exited $rc after SIGTERM, expected 0"
grep -q "stopping at TDC" "$WORK/cell.log" || fail "no stop at TDC"
"$BIN/test_cell_tool" check "$WORK/cell/summary.json" final_state==Standstill ||
    fail "summary.json: the press did not end at standstill"
for p in "$PLANT_PID" "$RUNTIME_PID"; do
    for _ in $(seq 100); do
        kill -0 "$p" 2>/dev/null || continue 2
        sleep 0.1
    done
    fail "process $p survived press-cell"
done
echo "PASS"
