#!/usr/bin/env bash
# press-cell in lockstep is deterministic: two runs of the soft motion on the realistic plant (its
# noise from a seeded generator) give byte-identical cycles.csv files; the realistic run completes
# its strokes; the same run on the ideal plant (--plant-arg --ideal) meets issue 7's acceptance
# figures, which are those of the runtime's control against its own model.
# Usage: test_cell_lockstep.sh BIN_DIR SOURCE_DIR WORK_DIR (PRESS_DOMAIN set by test_cell_tool).
BIN=$1 SRC=$2 WORK=$3
. "$(dirname "$0")/cell_lib.sh"

for run in a b; do
    expect_exit 0 "$BIN/press-cell" --domain "$PRESS_DOMAIN" --mode lockstep --strokes 3 \
        --profile "$SRC/profiles/soft-motion.json" --out "$WORK/$run"
done
cmp "$WORK/a/cycles.csv" "$WORK/b/cycles.csv" || fail "the two lockstep runs differ"
rows=$("$BIN/test_cell_tool" csv "$WORK/a/cycles.csv") || fail "cycles.csv is not a clean CSV"
echo "cycles.csv: $rows rows, identical in both runs"
# 3 strokes of 3 s at 1 ms are 9000 production rows at least.
[ "$rows" -ge 9000 ] || fail "only $rows rows in cycles.csv"

# The realistic plant (issue 15): the strokes complete without a trip. Its touch following error
# (measured 141 um: frame stretch under 265 kN and the train's twist; 38.9 um with issue 16's
# compliance-aware feedforward) stays inside the 0.5 mm window with margin.
"$BIN/test_cell_tool" check "$WORK/a/summary.json" strokes_completed=3 frames_lost=0 \
    'following_error_touch_max_m<2.5e-4' 'sim_speed_factor>0' mode==lockstep \
    profile==soft-motion final_state==Standstill ||
    fail "summary.json of the realistic run misses its figures"

# Issue 7 acceptance on the ideal plant. The following-error bound is the paper's prototype
# (0.025 mm); the torque feedforward must explain the drive's torque within 5 % RMS. The ideal
# plant has no compliance: press-cell tells the runtime so (--plant-arg --ideal gives it
# --rigid), else it would add the config's wind-up and stretch to a rigid press (measured
# 130.7 um); the same command as the realistic run's, with the default config (issue 15). It
# must reproduce the ideal figures (measured: touch 0.10 um, feedforward error 0.0003): the
# bound of 0.002 catches an ideal plant whose strain gauges keep their calibration error, which
# the force learning then feeds forward (0.0053 measured before --ideal turned them ideal).
expect_exit 0 "$BIN/press-cell" --domain "$PRESS_DOMAIN" --mode lockstep --strokes 3 \
    --profile "$SRC/profiles/soft-motion.json" --out "$WORK/ideal" --plant-arg --ideal
"$BIN/test_cell_tool" check "$WORK/ideal/summary.json" strokes_completed=3 frames_lost=0 \
    'following_error_touch_max_m<2.5e-5' 'torque_ff_error_rms_ratio<0.05' \
    'torque_ff_error_rms_ratio<0.002' plant==ideal \
    'sim_speed_factor>0' mode==lockstep profile==soft-motion final_state==Standstill ||
    fail "summary.json misses the acceptance figures"
for p in ram_height following_error motor_torque force_capacity; do
    [ -s "$WORK/a/$p.png" ] || fail "no plot $p.png"
done
echo "PASS"
