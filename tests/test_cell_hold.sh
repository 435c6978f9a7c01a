#!/usr/bin/env bash
# Holding the ram on the realistic plant (issue 16's acceptance), lockstep, the reference config's
# defaults (dual loop on the ram scale, compliance feedforward, learning, BDC compensation), soft
# motion, 10 strokes. touch_fe_max_m is measured: the ram command minus the ram's linear scale
# while in touch (summary.json per_stroke, from cycles.csv).
#   soft: every stroke's touch_fe_max_m < 25 um, bdc_repeatability_m < 5 um (measured 9.9-14.8 um
#         and 0.0 um);
#   --hard: the blank 1.3 x the table, +-10 % scatter, masses 10 % off the model: strokes 6-10
#         each < 25 um (measured 9.9-12.9 um).
# The tolerances are the issue's; the measured figures are printed.
# Usage: test_cell_hold.sh BIN_DIR SOURCE_DIR WORK_DIR [--hard]
BIN=$1 SRC=$2 WORK=$3 WHAT=${4:-}
. "$(dirname "$0")/cell_lib.sh"

args=()
first=1
if [ "$WHAT" = --hard ]; then
    args=(--plant-arg --force-scale --plant-arg 1.3 --plant-arg --scatter-pct --plant-arg 10
          --plant-arg --mismatch-pct --plant-arg 10)
    first=6
fi
expect_exit 0 "$BIN/press-cell" --domain "$PRESS_DOMAIN" --mode lockstep --strokes 10 \
    --profile "$SRC/profiles/soft-motion.json" --out "$WORK/cell" "${args[@]}"
S=$WORK/cell/summary.json
"$BIN/test_cell_tool" check "$S" strokes_completed=10 final_state==Standstill plant==realistic ||
    fail "10 strokes did not complete on the realistic plant"
jq -r '.per_stroke[] | "stroke \(.stroke): touch_fe_max_m \(.touch_fe_max_m * 1e6) um, bdc_error_m \(.bdc_error_m * 1e6) um, bdc_offset_m \(.bdc_offset_m * 1e6) um"' "$S"
echo "bdc_repeatability_m $(jq '.bdc_repeatability_m * 1e6' "$S") um"
jq -e --argjson f "$first" '[.per_stroke[] | select(.stroke >= $f) | .touch_fe_max_m] | length == 11 - $f and all(. < 25e-6)' "$S" >/dev/null ||
    fail "a stroke from stroke $first on held the touch worse than 25 um"
if [ "$WHAT" != --hard ]; then
    jq -e '.bdc_repeatability_m < 5e-6' "$S" >/dev/null || fail "BDC repeatability not below 5 um"
fi
echo "PASS"
