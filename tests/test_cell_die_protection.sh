#!/usr/bin/env bash
# Die protection in the cell (issue 16, item 5), lockstep, reference config (learn_strokes 4):
# a double blank in stroke 7 (press-plant --double-blank-at-stroke 7) is ErrorStop in stroke 7
# with the die-protection alarm naming force, band and height; with --scatter 100 strokes of
# 10 % material scatter and no double blank run through without a die-protection trip.
# Usage: test_cell_die_protection.sh BIN_DIR SOURCE_DIR WORK_DIR [--scatter]
BIN=$1 SRC=$2 WORK=$3 WHAT=${4:-}
. "$(dirname "$0")/cell_lib.sh"

if [ "$WHAT" = --scatter ]; then
    expect_exit 0 "$BIN/press-cell" --domain "$PRESS_DOMAIN" --mode lockstep --strokes 100 \
        --profile "$SRC/profiles/soft-motion.json" --out "$WORK/scatter" \
        --plant-arg --scatter-pct --plant-arg 10
    "$BIN/test_cell_tool" check "$WORK/scatter/summary.json" strokes_completed=100 \
        final_state==Standstill || fail "100 strokes with 10 % scatter did not complete"
    ! grep -q "alarm 15" "$WORK/scatter/press-runtime.log" || fail "die protection tripped"
    echo "PASS"
    exit 0
fi

expect_exit 6 "$BIN/press-cell" --domain "$PRESS_DOMAIN" --mode lockstep --strokes 10 \
    --profile "$SRC/profiles/soft-motion.json" --out "$WORK/db7" \
    --plant-arg --double-blank-at-stroke --plant-arg 7
"$BIN/test_cell_tool" check "$WORK/db7/summary.json" strokes_completed=6 \
    final_state==ErrorStop || fail "not ErrorStop after 6 completed strokes"
line=$(grep "alarm 15 raised" "$WORK/db7/press-runtime.log") || fail "no die-protection alarm"
echo "$line"
echo "$line" | grep -Eq "die protection: .*: [0-9.]+ kN outside the band -?[0-9.]+ \.\. [0-9.]+ kN at ram height [0-9.]+ mm" ||
    fail "the alarm does not name force, band and height"
# The only error alarm: the capacity (tonnage) limit did not see it first.
[ "$(grep -c "alarm [0-9]* raised" "$WORK/db7/press-runtime.log")" -eq 1 ] ||
    fail "other alarms were raised"
echo "PASS"
