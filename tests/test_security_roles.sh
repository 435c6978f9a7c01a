#!/usr/bin/env bash
# DDS Security with the six roles of `make pki` (issue 18): press-plant and press-runtime run
# under their roles; pressctl with each client role is allowed what the role's permissions allow
# and refused the rest, at the creation of the reader or writer (NOT_ALLOWED_BY_SECURITY), or by
# never matching (no credentials, another CA).
# Usage: test_security_roles.sh BIN_DIR SOURCE_DIR WORK_DIR (PRESS_DOMAIN set by test_cell_tool).
BIN=$1 SRC=$2 WORK=$3
. "$(dirname "$0")/cell_lib.sh"
PKI=$WORK/pki
"$SRC/config/security/make-pki.sh" "$PKI" >/dev/null || fail "make-pki.sh $PKI"
"$SRC/config/security/make-pki.sh" "$WORK/other-ca" >/dev/null ||
    fail "make-pki.sh $WORK/other-ca"

"$BIN/press-plant" --domain "$PRESS_DOMAIN" --security "$PKI/plant" >"$WORK/plant.log" 2>&1 &
STARTED_PIDS+=($!)
"$BIN/press-runtime" --domain "$PRESS_DOMAIN" --lockstep-timeout-ms 2000 --state-dir "$WORK/state" \
    --security "$PKI/runtime" >"$WORK/runtime.log" 2>&1 &
STARTED_PIDS+=($!)
C=("$BIN/pressctl")
D=(--domain "$PRESS_DOMAIN" --timeout 15)
# The banners say which identity each runs as.
expect_exit 0 "${C[@]}" status "${D[@]}" --security "$PKI/viewer"
grep -q "DDS Security as role runtime" "$WORK/runtime.log" || fail "runtime banner: no role"
grep -q "DDS Security as role plant" "$WORK/plant.log" || fail "plant banner: no role"

D=(--domain "$PRESS_DOMAIN" --timeout 5)
# viewer: reads the state, may not command (its PressCommand writer is refused).
expect_exit 1 "${C[@]}" cmd power-on "${D[@]}" --security "$PKI/viewer"
echo "$OUT" | grep -qx "not permitted: role viewer may not command" ||
    fail "viewer: expected exactly 'not permitted: role viewer may not command'"
# operator: commands its press (press-1) and no other, and may not upload.
expect_exit 1 "${C[@]}" cmd power-on --press press-2 "${D[@]}" --security "$PKI/operator"
expect_output "^not permitted: role operator may not command$"
expect_exit 1 "${C[@]}" upload "$SRC/profiles/soft-motion.json" "${D[@]}" --security "$PKI/operator"
expect_output "^not permitted: role operator may not upload$"
expect_exit 0 "${C[@]}" cmd power-on "${D[@]}" --security "$PKI/operator"
# engineer: uploads and runs a stroke.
expect_exit 0 "${C[@]}" upload "$SRC/profiles/soft-motion.json" --activate "${D[@]}" \
    --security "$PKI/engineer"
expect_output "accepted as 'soft-motion'"
for _ in $(seq 50); do
    "${C[@]}" status --json "${D[@]}" --security "$PKI/engineer" 2>/dev/null |
        grep -q '"axis_state":[[:space:]]*"Standstill"' && break
    sleep 0.2
done
expect_exit 0 "${C[@]}" cmd home "${D[@]}" --security "$PKI/engineer"
sleep 0.3
for _ in $(seq 100); do
    "${C[@]}" status --json "${D[@]}" --security "$PKI/engineer" 2>/dev/null |
        grep -q '"homed":[[:space:]]*true' && break
    sleep 0.2
done
expect_exit 0 "${C[@]}" cmd start --continuous "${D[@]}" --security "$PKI/engineer"

# No credentials: the secure participants never match it; it receives nothing, not even the
# PressState of the stroking press (record waits 3 s of its 5 for a first sample), and nobody answers.
expect_exit 3 "${C[@]}" record --seconds 5 --out "$WORK/open.csv" --domain "$PRESS_DOMAIN" --timeout 3
expect_output "no press-runtime"
[ "$(wc -l <"$WORK/open.csv")" -eq 1 ] || fail "the open participant received PressState rows"
expect_exit 3 "${C[@]}" cmd stop --domain "$PRESS_DOMAIN" --timeout 3
# A certificate from another CA, with permissions of its own CA for press-1: the handshake
# fails, nothing matches, nobody answers.
expect_exit 3 "${C[@]}" status "${D[@]}" --timeout 3 --security "$WORK/other-ca/operator"
expect_exit 3 "${C[@]}" cmd stop "${D[@]}" --timeout 3 --security "$WORK/other-ca/engineer"
# The viewer sees the strokes the others cannot.
expect_exit 0 "${C[@]}" record --seconds 1 --out "$WORK/viewer.csv" "${D[@]}" \
    --security "$PKI/viewer"
[ "$(wc -l <"$WORK/viewer.csv")" -gt 100 ] || fail "the viewer received no PressState"
expect_exit 0 "${C[@]}" cmd stop "${D[@]}" --security "$PKI/operator"
# One HMI bridge for two presses (press-hmi-bridge --press press-1 --press press-2) as the
# bridge identity: its readers are in both presses' partitions, each press's command writer in its
# own; it serves press-1's runtime (stopped by now) through security; a press its permissions do not name
# (press-5: make pki grants press-1 .. press-4) is refused at the creation of the readers
# (NOT_ALLOWED_BY_SECURITY), and so is a bridge for press-1 and press-2 as the operator, whose
# permissions name press-1 only.
expect_exit 1 "$BIN/press-hmi-bridge" --domain "$PRESS_DOMAIN" --listen 127.0.0.1:0 \
    --press press-1 --press press-5 --security "$PKI/bridge"
expect_output "not allowed by security"
expect_exit 1 "$BIN/press-hmi-bridge" --domain "$PRESS_DOMAIN" --listen 127.0.0.1:0 \
    --press press-1 --press press-2 --security "$PKI/operator"
expect_output "not allowed by security"
"$BIN/press-hmi-bridge" --domain "$PRESS_DOMAIN" --listen 127.0.0.1:0 --press press-1 \
    --press press-2 --security "$PKI/bridge" >"$WORK/bridge.log" 2>&1 &
STARTED_PIDS+=($!)
port=
for _ in $(seq 100); do
    port=$(sed -n 's/.*listening on http:\/\/127\.0\.0\.1:\([0-9]*\)\/.*/\1/p' "$WORK/bridge.log")
    [ -n "$port" ] && break
    sleep 0.1
done
[ -n "$port" ] || fail "the two-press bridge did not start: $(cat "$WORK/bridge.log")"
grep -q "presses press-1, press-2" "$WORK/bridge.log" || fail "bridge banner: not both presses"
ok=
for _ in $(seq 100); do
    curl -s "http://127.0.0.1:$port/api/status?press=press-1" |
        grep -q '"status":{"press_id":"press-1"' && ok=1 && break
    sleep 0.2
done
[ -n "$ok" ] || fail "the bridge does not see press-1's status through security"
# press-2 has no runtime here: its command is answered 504 by the bridge.
code=$(curl -s -o "$WORK/cmd2.json" -w '%{http_code}' -X POST -H 'Content-Type: application/json' \
    -d '{"command":"halt"}' "http://127.0.0.1:$port/api/command?press=press-2")
[ "$code" = 504 ] || fail "a command to press-2 without a runtime: $code $(cat "$WORK/cmd2.json")"
# press-1 is commanded through the bridge (reset-stats: accepted in any state).
code=$(curl -s -o "$WORK/cmd1.json" -w '%{http_code}' -X POST -H 'Content-Type: application/json' \
    -d '{"command":"reset-stats"}' "http://127.0.0.1:$port/api/command?press=press-1")
[ "$code" = 200 ] || fail "reset-stats to press-1 through the bridge: $code $(cat "$WORK/cmd1.json")"
# A --security that names no identity is a usage error that says what is missing.
expect_exit 2 "${C[@]}" status "${D[@]}" --security "$PKI/nobody"
expect_output "--security .*nobody"
echo "PASS"
