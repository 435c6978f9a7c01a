#!/usr/bin/env bash
# A child killed mid-run makes press-cell stop the others and exit 4; a killed press-cell takes
# its children with it (PR_SET_PDEATHSIG). No process of the cell is left (checked by pid).
# Usage: test_cell_child_killed.sh BIN_DIR SOURCE_DIR WORK_DIR (PRESS_DOMAIN set by test_cell_tool).
BIN=$1 SRC=$2 WORK=$3
. "$(dirname "$0")/cell_lib.sh"

# start_cell NAME: press-cell live (lockstep: the fastest way to be mid-stroke); waits until the press is stroking and sets
# CELL_PID, PLANT_PID, RUNTIME_PID.
start_cell() {
    "$BIN/press-cell" --domain "$PRESS_DOMAIN" --mode lockstep --live --out "$WORK/$1" \
        >"$WORK/$1.log" 2>&1 &
    CELL_PID=$!
    STARTED_PIDS+=("$CELL_PID")
    wait_cell_stroking "$WORK/$1.log"
    echo "$1: press-cell $CELL_PID, press-plant $PLANT_PID, press-runtime $RUNTIME_PID"
}

# gone PID...: each pid is gone within 10 s (not running; a zombie would still answer kill -0,
# but our children are reaped by press-cell, or by init once it is gone).
gone() {
    local p
    for p in "$@"; do
        for _ in $(seq 100); do
            kill -0 "$p" 2>/dev/null || continue 2
            sleep 0.1
        done
        fail "process $p survived"
    done
}

for victim in plant runtime; do
    start_cell "kill-$victim"
    if [ "$victim" = plant ]; then kill -KILL "$PLANT_PID"; else kill -KILL "$RUNTIME_PID"; fi
    wait "$CELL_PID"
    rc=$?
    cat "$WORK/kill-$victim.log"
    [ "$rc" -eq 4 ] || fail "press-cell exited $rc after the $victim was killed, expected 4"
    grep -q "press-$victim (pid [0-9]*) was killed by signal 9" "$WORK/kill-$victim.log" ||
        fail "press-cell did not name the killed $victim"
    gone "$PLANT_PID" "$RUNTIME_PID"
done

# press-cell itself killed: the children die with it.
start_cell kill-cell
kill -KILL "$CELL_PID"
wait "$CELL_PID" 2>/dev/null
gone "$PLANT_PID" "$RUNTIME_PID"
echo "PASS"
