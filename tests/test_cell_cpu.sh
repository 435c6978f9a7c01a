#!/usr/bin/env bash
# Lockstep placement (--cpu): press-runtime puts DDS's threads, on whose receive thread the
# lockstep cycle runs, on the CPU asked for and its main thread (clients, recording) on the
# others; press-plant puts every thread there; press-cell does both for its children and says
# which CPU; a CPU the process may not use is refused with the CPUs it may use, before anything
# starts. Checked from /proc (Cpus_allowed_list of every thread), and the press still strokes.
# Usage: test_cell_cpu.sh BIN SRC WORK (through test_cell_tool domain, which sets PRESS_DOMAIN)
BIN=$1 SRC=$2 WORK=$3
. "$(dirname "$0")/cell_lib.sh"

allowed=$(grep Cpus_allowed_list /proc/self/status | cut -f2)
CPU=$(taskset -c -p $$ | sed 's/.*: //; s/[-,].*//') # the first CPU this script may use
n_allowed=$(nproc)

# thread_cpus PID NAME: the Cpus_allowed_list of PID's threads named NAME (one per line)
thread_cpus() {
    local t
    for t in /proc/$1/task/*; do
        [ "$(cat "$t/comm" 2>/dev/null)" = "$2" ] && grep Cpus_allowed_list "$t/status" | cut -f2
    done
}

# in_list N LIST: N is in the CPU list LIST ("0-3,6")
in_list() {
    local part lo hi
    for part in ${2//,/ }; do
        lo=${part%-*} hi=${part#*-}
        [ "$1" -ge "$lo" ] && [ "$1" -le "$hi" ] && return 0
    done
    return 1
}

# --- refused: a CPU outside the allowed set --------------------------------------------------
expect_exit 1 "$BIN/press-runtime" --domain "$PRESS_DOMAIN" --mode lockstep --cpu 1023 \
    --state-dir "$WORK/refused"
expect_output "--cpu 1023: not one of the CPUs this process may use \($allowed\)"
expect_exit 1 "$BIN/press-plant" --domain "$PRESS_DOMAIN" --cpu 1023
expect_output "--cpu 1023: not one of the CPUs this process may use \($allowed\)"
expect_exit 2 "$BIN/press-cell" --domain "$PRESS_DOMAIN" --cpu 1023 --out "$WORK/cell-refused"
expect_output "--cpu 1023: not one of the CPUs this process may use \($allowed\)"
expect_exit 2 "$BIN/press-cell" --domain "$PRESS_DOMAIN" --cpu two --out "$WORK/cell-refused"
expect_output "--cpu two: auto, none or a CPU number"
expect_exit 2 "$BIN/press-cell" --domain "$PRESS_DOMAIN" --mode realtime --cpu 0 \
    --out "$WORK/cell-refused"
expect_output "--cpu is for lockstep"
[ ! -e "$WORK/cell-refused/cycles.csv" ] || fail "a refused press-cell left a recording"

# --- press-runtime and press-plant --cpu in lockstep -----------------------------------------
start_plant_runtime --cpu "$CPU"
kill "$PLANT_PID"
wait "$PLANT_PID" 2>/dev/null
"$BIN/press-plant" --domain "$PRESS_DOMAIN" --mode lockstep --cpu "$CPU" >"$WORK/plant.log" 2>&1 &
PLANT_PID=$!
STARTED_PIDS+=("$PLANT_PID")
sleep 1
for name in recv tev gc; do
    got=$(thread_cpus "$RUNTIME_PID" $name)
    echo "press-runtime thread $name: CPUs $got"
    [ "$got" = "$CPU" ] || fail "press-runtime's $name thread on CPUs '$got', expected $CPU"
done
main=$(grep Cpus_allowed_list /proc/$RUNTIME_PID/status | cut -f2)
echo "press-runtime main thread: CPUs $main (allowed $allowed, $n_allowed CPUs)"
if [ "$n_allowed" -ge 2 ]; then
    [ -n "$main" ] && ! in_list "$CPU" "$main" ||
        fail "press-runtime's main thread still on CPU $CPU ($main)"
else
    [ "$main" = "$CPU" ] || fail "press-runtime's main thread on '$main' with one CPU"
fi
for t in /proc/$PLANT_PID/task/*; do
    got=$(grep Cpus_allowed_list "$t/status" | cut -f2)
    [ "$got" = "$CPU" ] || fail "press-plant thread $(cat "$t/comm") on CPUs '$got', expected $CPU"
done
echo "press-plant: every thread on CPU $CPU"
# Still a press: power on and home on the pinned pair.
"$BIN/pressctl" cmd power-on --domain "$PRESS_DOMAIN" >/dev/null || fail "power-on refused"
"$BIN/pressctl" cmd home --domain "$PRESS_DOMAIN" >/dev/null || fail "home refused"
for i in $(seq 150); do
    st=$("$BIN/pressctl" status --json --domain "$PRESS_DOMAIN" | jq -r '"\(.axis_state) \(.homed)"')
    [ "$st" = "Standstill true" ] && break
    sleep 0.1
done
[ "$st" = "Standstill true" ] || fail "not homed on the pinned pair (state $st)"
echo "homed on the pinned pair"
kill "$RUNTIME_PID" "$PLANT_PID"
wait "$RUNTIME_PID" "$PLANT_PID" 2>/dev/null

# --- press-cell --cpu N: passes it on and says so; the run is the same as unpinned ------------
expect_exit 0 "$BIN/press-cell" --domain "$PRESS_DOMAIN" --strokes 1 --cpu "$CPU" --out "$WORK/cell"
expect_output "press-runtime and press-plant exchange on CPU $CPU"
jq -e '.strokes_completed == 1 and .frames_lost == 0' "$WORK/cell/summary.json" >/dev/null ||
    fail "press-cell --cpu $CPU: $(cat "$WORK/cell/summary.json")"
expect_exit 0 "$BIN/press-cell" --domain "$PRESS_DOMAIN" --strokes 1 --cpu none --out "$WORK/cell-none"
if echo "$OUT" | grep -q "exchange on CPU"; then fail "--cpu none placed the children"; fi
# Placement changes where the work runs, not what it computes: the recordings are identical.
cmp "$WORK/cell/cycles.csv" "$WORK/cell-none/cycles.csv" ||
    fail "the pinned and the unpinned run recorded different cycles"
echo "pinned and unpinned recordings identical ($(wc -l <"$WORK/cell/cycles.csv") lines)"
echo "PASS"
