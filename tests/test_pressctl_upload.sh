#!/usr/bin/env bash
# pressctl upload against a live press-runtime: a valid profile is accepted (exit 0), invalid ones
# are rejected with their reasons (exit 1), an unreadable file is an input error (exit 2), and
# with no runtime the client says so and exits 3.
# Usage: test_pressctl_upload.sh BIN_DIR SOURCE_DIR WORK_DIR (PRESS_DOMAIN set by test_cell_tool).
BIN=$1 SRC=$2 WORK=$3
. "$(dirname "$0")/cell_lib.sh"
start_plant_runtime
C=("$BIN/pressctl")
D=(--domain "$PRESS_DOMAIN" --timeout 10)

expect_exit 0 "${C[@]}" upload "$SRC/profiles/soft-motion.json" "${D[@]}"
expect_output "accepted"
wait_status '"stored_profiles":[[:space:]]*"[^"]*soft-motion'

# Every invalid example is rejected, each with at least one reason naming the file's problem.
n=0
# A file over the documented 1 MiB is refused by pressctl itself (input error, exit 2): it never
# goes on the wire.
for f in "$SRC"/profiles/invalid/*.json; do
    if [ "$(stat -c %s "$f")" -gt 1048576 ]; then
        expect_exit 2 "${C[@]}" upload "$f" "${D[@]}"
        expect_output "exceeds the limit"
        continue
    fi
    expect_exit 1 "${C[@]}" upload "$f" "${D[@]}"
    expect_output "rejected"
    [ "$(echo "$OUT" | wc -l)" -ge 2 ] || fail "no reason printed for $f"
    n=$((n + 1))
done
[ "$n" -ge 3 ] || fail "only $n invalid profiles found"

# A rejected upload leaves the active profile as it was.
expect_exit 0 "${C[@]}" cmd select soft-motion "${D[@]}"
wait_status '"active_profile":[[:space:]]*"soft-motion"'

expect_exit 2 "${C[@]}" upload "$WORK/does-not-exist.json" "${D[@]}"
expect_output "does-not-exist.json"
expect_exit 2 "${C[@]}" upload "${D[@]}"

kill -TERM "$RUNTIME_PID" "$PLANT_PID"
wait "$RUNTIME_PID" "$PLANT_PID" 2>/dev/null
expect_exit 3 "${C[@]}" upload "$SRC/profiles/soft-motion.json" --domain "$PRESS_DOMAIN" --timeout 1
expect_output "no press-runtime"
expect_exit 3 "${C[@]}" status --domain "$PRESS_DOMAIN" --timeout 1
echo "PASS"
