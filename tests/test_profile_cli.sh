#!/usr/bin/env bash
# pressctl profile check: exit 0 when every file is valid, 1 when one is invalid (with the file,
# segment, quantity, value and limit in the message), 2 on usage or I/O errors; --json parses.
# Usage: test_profile_cli.sh BIN_DIR SOURCE_DIR
set -u
BIN=$1 SRC=$2
P="$BIN/pressctl"
fails=0
check() { # check EXPECTED_EXIT DESCRIPTION CMD...
    local want=$1 what=$2
    shift 2
    out=$("$@" 2>&1)
    rc=$?
    if [ "$rc" != "$want" ]; then
        echo "FAIL: $what: exit $rc, expected $want"
        echo "$out" | head -20
        fails=$((fails + 1))
    fi
}
expect() { # expect REGEX: the last output matches
    if ! echo "$out" | grep -qE -- "$1"; then
        echo "FAIL: output lacks /$1/:"
        echo "$out" | head -20
        fails=$((fails + 1))
    fi
}

check 0 "library valid" "$P" profile check "$SRC"/profiles/*.json --config "$SRC/config/press-50t.ini"
expect "soft-motion.json: valid"
expect "RMS motor torque +[0-9.]+ Nm +\(limit 126 Nm\)"
check 1 "overspeed refused" "$P" profile check "$SRC/profiles/invalid/overspeed.json"
expect "overspeed.json: segment 1 \(0.000-0.500 s\): crank speed 8.51 rad/s at 0.250 s exceeds 7.44 rad/s \(motor 3700 rpm / ratio 52.05\)"
check 1 "one invalid among valid" "$P" profile check "$SRC/profiles/crank.json" "$SRC/profiles/invalid/jerk-limit.json"
expect "crank.json: valid"
expect "jerk-limit.json: INVALID"
check 1 "oversized file is invalid, not an I/O error" "$P" profile check "$SRC/profiles/invalid/too-large.json"
check 2 "missing file" "$P" profile check "$SRC/profiles/no-such-file.json"
check 2 "no files" "$P" profile check
check 2 "unknown sub-command" "$P" profile frobnicate x.json
check 2 "unknown option" "$P" profile check --frob "$SRC/profiles/crank.json"
check 2 "bad config" "$P" profile check "$SRC/profiles/crank.json" --config /nonexistent.ini
check 0 "json" "$P" profile check "$SRC/profiles/soft-motion.json" --json
if command -v python3 > /dev/null; then
    echo "$out" | python3 -c 'import json,sys; d=json.load(sys.stdin); p=d["profiles"][0]; assert d["valid"] and p["valid"]; f=p["figures"]; assert 6.3 <= f["crank_speed_max_rad_s"] <= 7.44, f; assert f["motor_torque_rms_Nm"] < 126' \
        || { echo "FAIL: --json output"; fails=$((fails + 1)); }
fi
check 1 "json invalid" "$P" profile check "$SRC/profiles/invalid/motor-torque-rms.json" --json
expect '"valid":[[:space:]]*false'
expect "exceeds the permissible 126 Nm"
[ "$fails" = 0 ] && echo "all pressctl profile checks passed"
exit $((fails > 0))
