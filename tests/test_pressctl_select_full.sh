#!/usr/bin/env bash
# A command whose effect cannot be persisted is refused with the reason: `select` (and `upload
# --activate`) on a profile store that is full (a 256 KiB tmpfs filled to the last block) says
# why, and the active profile stays what it was; with room again the same select is accepted.
# press-runtime runs in a mount namespace of its own (unshare -rm: no privileges needed) where
# its state folder is that tmpfs; without unshare the test is skipped (77).
# Usage: test_pressctl_select_full.sh BIN_DIR SOURCE_DIR WORK_DIR (PRESS_DOMAIN set by
# test_cell_tool).
BIN=$1 SRC=$2 WORK=$3
. "$(dirname "$0")/cell_lib.sh"
if ! unshare -rm true 2>/dev/null; then
    echo "SKIP: unshare -rm (a user and mount namespace) is not permitted here"
    exit 77
fi
C=("$BIN/pressctl")
D=(--domain "$PRESS_DOMAIN" --timeout 10)
STATE="$WORK/state"
mkdir -p "$STATE"

"$BIN/press-plant" --domain "$PRESS_DOMAIN" --mode lockstep >"$WORK/plant.log" 2>&1 &
STARTED_PIDS+=("$!")
# Inside the namespace: the tmpfs, the runtime, and on request ($WORK/fill) a filler file that
# takes every free block ($WORK/filled when done; $WORK/drain removes it again).
unshare -rm bash -c '
    mount -t tmpfs -o size=256k tmpfs "$1" || exit 1
    "$2/press-runtime" --domain "$3" --mode lockstep --lockstep-timeout-ms 2000 \
        --state-dir "$1" &
    rt=$!
    trap "kill -TERM $rt; wait $rt" TERM
    while [ ! -e "$4/fill" ]; do sleep 0.1; done
    dd if=/dev/zero of="$1/filler" bs=4k 2>/dev/null
    df -k "$1" | tail -1 >"$4/filled"
    while [ ! -e "$4/drain" ]; do sleep 0.1; done
    rm -f "$1/filler"
    touch "$4/drained"
    wait $rt
' ns "$STATE" "$BIN" "$PRESS_DOMAIN" "$WORK" >"$WORK/runtime.log" 2>&1 &
STARTED_PIDS+=("$!")
"${C[@]}" status --domain "$PRESS_DOMAIN" --timeout 15 >/dev/null ||
    { cat "$WORK/runtime.log"; fail "press-runtime did not answer"; }

expect_exit 0 "${C[@]}" upload "$SRC/profiles/soft-motion.json" --activate "${D[@]}"
expect_exit 0 "${C[@]}" upload "$SRC/profiles/crank.json" "${D[@]}"
wait_status '"active_profile":[[:space:]]*"soft-motion"'

touch "$WORK/fill"
for _ in $(seq 100); do [ -e "$WORK/filled" ] && break; sleep 0.1; done
[ -e "$WORK/filled" ] || fail "the store was not filled"
echo "store: $(cat "$WORK/filled")"

# Full: refused, with the reason; nothing changes.
expect_exit 1 "${C[@]}" cmd select crank "${D[@]}"
expect_output "select refused: the selection cannot be stored .*No space left on device"
expect_output "'soft-motion' stays active"
expect_exit 1 "${C[@]}" upload "$SRC/profiles/crank.json" --activate "${D[@]}"
expect_output "No space left on device"
sleep 0.5
expect_exit 0 "${C[@]}" status --json "${D[@]}"
expect_output '"active_profile":[[:space:]]*"soft-motion"'
expect_output '"queued_profile":[[:space:]]*""'

# Room again: the same select is accepted and runs.
touch "$WORK/drain"
for _ in $(seq 100); do [ -e "$WORK/drained" ] && break; sleep 0.1; done
expect_exit 0 "${C[@]}" cmd select crank "${D[@]}"
wait_status '"active_profile":[[:space:]]*"crank"'
echo "PASS"
