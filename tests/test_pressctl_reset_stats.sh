#!/usr/bin/env bash
# pressctl cmd reset-stats: the runtime accepts it in any axis state (it is not an axis command),
# and its cycle's timing statistics restart from the next cycle while the cycle count and the
# lost frames keep counting. Realtime mode (the 1 kHz clock fills the wake-up histogram even
# without a plant): before the reset the wake-ups cover the whole run; after it, at most the
# cycles run since the command was sent. Lockstep: accepted at rest, nothing else changes.
# Usage: test_pressctl_reset_stats.sh BIN SRC WORK (through test_cell_tool domain)
BIN=$1 SRC=$2 WORK=$3
. "$(dirname "$0")/cell_lib.sh"
D=(--domain "$PRESS_DOMAIN" --timeout 10)
st() { "$BIN/pressctl" status --json "${D[@]}"; }

"$BIN/press-runtime" --domain "$PRESS_DOMAIN" --mode realtime --state-dir "$WORK/state" \
    >"$WORK/runtime.log" 2>&1 &
RUNTIME_PID=$!
STARTED_PIDS+=("$RUNTIME_PID")
"$BIN/pressctl" status "${D[@]}" >/dev/null || fail "press-runtime did not answer"
for i in $(seq 100); do
    [ "$(st | jq '.stats.wakeups')" -ge 500 ] && break
    sleep 0.1
done
s0=$(st)
w0=$(jq .stats.wakeups <<<"$s0") c0=$(jq .stats.cycles <<<"$s0") l0=$(jq .stats.frames_lost <<<"$s0")
echo "before: cycles $c0, wake-ups $w0, frames lost $l0"
[ "$w0" -ge 500 ] || fail "the realtime cycle did not run ($w0 wake-ups)"

expect_exit 0 "$BIN/pressctl" cmd reset-stats "${D[@]}"
expect_output "^reset-stats: accepted"
sleep 0.5
s1=$(st)
w1=$(jq .stats.wakeups <<<"$s1") c1=$(jq .stats.cycles <<<"$s1") l1=$(jq .stats.frames_lost <<<"$s1")
echo "after:  cycles $c1, wake-ups $w1, frames lost $l1"
[ "$c1" -gt "$c0" ] || fail "the cycle count stopped or restarted ($c0 -> $c1)"
[ "$w1" -ge 1 ] || fail "no wake-up counted after the reset"
[ "$w1" -le $((c1 - c0)) ] ||
    fail "wake-ups $w1 after the reset, more than the $((c1 - c0)) cycles since it was asked for"
[ "$l1" -ge "$l0" ] || fail "frames lost went back ($l0 -> $l1): supervision counters are not timing statistics"
jq -e '.stats.latency_p99_us > 0 and .stats.compute_p99_us > 0' <<<"$s1" >/dev/null ||
    fail "empty statistics after the reset: $(jq -c .stats <<<"$s1")"
kill "$RUNTIME_PID"
wait "$RUNTIME_PID" 2>/dev/null

# Lockstep at rest (no cycle runs): accepted all the same, and the axis is untouched.
start_plant_runtime
a0=$(st | jq -r .axis_state)
expect_exit 0 "$BIN/pressctl" cmd reset-stats "${D[@]}"
expect_output "^reset-stats: accepted"
[ "$(st | jq -r .axis_state)" = "$a0" ] || fail "reset-stats changed the axis state"
echo "PASS"
