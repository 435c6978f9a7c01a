#!/usr/bin/env bash
# A Fast DDS 2.9 client (press_fastdds_client, generated from idl/press.idl, configured only by
# config/fastdds-loopback.xml) against a live press-plant and press-runtime in lockstep: contract
# version, a command and its result, PressState, an unknown command kind answered, a valid and an
# invalid upload with their ProfileStatus, ProfileList. fastdds-lan.xml must load in Fast DDS.
# Usage: test_fastdds_client.sh BIN_DIR SOURCE_DIR WORK_DIR (PRESS_DOMAIN set by test_cell_tool).
BIN=$1 SRC=$2 WORK=$3
. "$SRC/tests/cell_lib.sh"
"$BIN/press_fastdds_client" --xml "$SRC/config/fastdds-lan.xml" --check ||
    fail "config/fastdds-lan.xml does not load in Fast DDS"
start_plant_runtime
timeout 120 "$BIN/press_fastdds_client" --xml "$SRC/config/fastdds-loopback.xml" \
    --domain "$PRESS_DOMAIN" --profile "$SRC/profiles/soft-motion.json" --timeout 30 ||
    fail "the Fast DDS client failed (runtime log: $WORK/runtime.log)"
# What the Fast DDS client stored is visible to the project's own client.
expect_exit 0 "$BIN/pressctl" profile list --domain "$PRESS_DOMAIN" --timeout 10
expect_output "fastdds-soft"
echo "PASS"
