# Shared by the cell's integration scripts (tests/test_cell_*.sh, tests/test_pressctl_*.sh).
# Usage in a script: BIN=... SRC=... WORK=...; . cell_lib.sh
# Every process a script starts is remembered and killed (by pid) when the script ends.
set -u
STARTED_PIDS=()

fail() {
    echo "FAIL: $*" >&2
    exit 1
}

cleanup() {
    local p
    for p in "${STARTED_PIDS[@]}"; do
        kill -TERM "$p" 2>/dev/null
    done
    sleep 0.3
    for p in "${STARTED_PIDS[@]}"; do
        kill -KILL "$p" 2>/dev/null
        wait "$p" 2>/dev/null
    done
}
trap cleanup EXIT

[ -n "${PRESS_DOMAIN:-}" ] || fail "PRESS_DOMAIN is not set (run through test_cell_tool domain)"
export PRESS_DDS_CONFIG="$SRC/config/cyclonedds-local.xml"
rm -rf "$WORK"
mkdir -p "$WORK"

# start_plant_runtime [runtime args...]: press-plant and press-runtime in lockstep on
# $PRESS_DOMAIN, logs in $WORK; sets PLANT_PID and RUNTIME_PID.
start_plant_runtime() {
    "$BIN/press-plant" --domain "$PRESS_DOMAIN" --mode lockstep >"$WORK/plant.log" 2>&1 &
    PLANT_PID=$!
    STARTED_PIDS+=("$PLANT_PID")
    # As press-cell does in lockstep: a slow answer on a loaded machine is waited for.
    "$BIN/press-runtime" --domain "$PRESS_DOMAIN" --mode lockstep --lockstep-timeout-ms 2000 \
        --state-dir "$WORK/state" "$@" >"$WORK/runtime.log" 2>&1 &
    RUNTIME_PID=$!
    STARTED_PIDS+=("$RUNTIME_PID")
    "$BIN/pressctl" status --domain "$PRESS_DOMAIN" --timeout 15 >/dev/null ||
        fail "press-runtime did not answer (see $WORK/runtime.log)"
}

# expect_exit CODE CMD...: runs CMD, output in $OUT, and checks its exit code.
expect_exit() {
    local want=$1
    shift
    OUT=$("$@" 2>&1)
    local got=$?
    echo "\$ ${*#$BIN/} -> exit $got"
    echo "$OUT" | sed 's/^/    /'
    [ "$got" -eq "$want" ] || fail "expected exit $want, got $got from: $*"
}

# expect_output TEXT: the last command's output contains TEXT (grep -E, case-insensitive).
expect_output() {
    echo "$OUT" | grep -qiE -- "$1" || fail "expected output matching '$1'"
}

# wait_status REGEX: polls `pressctl status --json` until it matches REGEX (grep -E; at most
# 20 s): the status is published at 10 Hz, so a command's effect shows a moment later.
wait_status() {
    for _ in $(seq 100); do
        "$BIN/pressctl" status --json --domain "$PRESS_DOMAIN" --timeout 5 2>/dev/null |
            grep -qE -- "$1" && return 0
        sleep 0.2
    done
    "$BIN/pressctl" status --domain "$PRESS_DOMAIN" --timeout 5
    fail "the status never matched '$1'"
}

# wait_cell_stroking LOG: waits (at most 30 s) until press-cell $CELL_PID has the press stroking
# (its log LOG is shown when it ends first) and sets PLANT_PID and RUNTIME_PID to its children.
wait_cell_stroking() {
    for _ in $(seq 150); do
        if "$BIN/pressctl" status --json --domain "$PRESS_DOMAIN" --timeout 1 2>/dev/null |
            grep -q '"axis_state":[[:space:]]*"SynchronizedMotion"'; then
            break
        fi
        kill -0 "$CELL_PID" 2>/dev/null || { cat "$1"; fail "press-cell ended early"; }
        sleep 0.2
    done
    PLANT_PID=$(ps -o pid= -o comm= --ppid "$CELL_PID" | awk '$2 == "press-plant" {print $1}')
    RUNTIME_PID=$(ps -o pid= -o comm= --ppid "$CELL_PID" | awk '$2 == "press-runtime" {print $1}')
    [ -n "$PLANT_PID" ] && [ -n "$RUNTIME_PID" ] || fail "children of press-cell not found"
    STARTED_PIDS+=("$PLANT_PID" "$RUNTIME_PID")
}
