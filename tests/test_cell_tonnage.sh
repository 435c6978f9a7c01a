#!/usr/bin/env bash
# The tonnage channel in the cell (issue 16, item 6): coining with a blank of 1.3 x the profile's
# force overloads the press at BDC, where the force estimate from the drive's torque is blind;
# the frame strain gauges of the drive's tonnage channel stop it with the tonnage alarm in the
# first stroke (on the realistic plant the torque estimate, reading high there, may see it first:
# the monitor takes the larger). On the ideal plant with --plant-arg --no-tonnage (a press
# without the channel, the issue's measurement) the overload goes unseen (the true force is
# measured in-process: test_tonnage).
# Usage: test_cell_tonnage.sh BIN_DIR SOURCE_DIR WORK_DIR (PRESS_DOMAIN set by test_cell_tool).
BIN=$1 SRC=$2 WORK=$3
. "$(dirname "$0")/cell_lib.sh"

expect_exit 6 "$BIN/press-cell" --domain "$PRESS_DOMAIN" --mode lockstep --strokes 2 \
    --profile "$SRC/profiles/coining.json" --out "$WORK/gauges" \
    --plant-arg --force-scale --plant-arg 1.3
"$BIN/test_cell_tool" check "$WORK/gauges/summary.json" strokes_completed=0 \
    final_state==ErrorStop || fail "not ErrorStop in the first stroke"
line=$(grep "alarm 4 raised" "$WORK/gauges/press-runtime.log") || fail "no tonnage alarm"
echo "$line"
echo "$line" | grep -Eq "force 49[0-9]\.[0-9] kN above the limit 490\.3 kN at ram height 0\.[0-9]+ mm" ||
    fail "the alarm does not name a force just above the 490.3 kN rating near BDC"

expect_exit 0 "$BIN/press-cell" --domain "$PRESS_DOMAIN" --mode lockstep --strokes 2 \
    --profile "$SRC/profiles/coining.json" --out "$WORK/blind" \
    --plant-arg --force-scale --plant-arg 1.3 --plant-arg --no-tonnage --plant-arg --ideal
! grep -q "alarm 4 raised" "$WORK/blind/press-runtime.log" || fail "a tonnage alarm without gauges"
echo "PASS"
