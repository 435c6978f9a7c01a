#!/usr/bin/env bash
# press-hmi-bridge with a login (--auth-tokens) over TLS (--tls-cert): the API and the WebSocket
# need a token, a viewer reads but its POSTs are refused (403, "not permitted: role viewer may not
# command"), an operator commands; plain HTTP on the TLS port gets nothing; a bad token file is
# refused at start. TLS is civetweb's, with the OpenSSL 3 shim of hmi-bridge/src/bridge_tls_compat.c
# (without it Debian's civetweb 1.15 crashes on the first TLS connection): it must work here.
# Usage: test_bridge_login.sh BIN_DIR SOURCE_DIR WORK_DIR (PRESS_DOMAIN set by test_cell_tool).
BIN=$1 SRC=$2 WORK=$3
. "$(dirname "$0")/cell_lib.sh"
command -v curl >/dev/null || fail "curl is missing (.ci/install-deps)"
start_plant_runtime
openssl req -x509 -newkey ec -pkeyopt ec_paramgen_curve:P-256 -nodes -days 2 -subj /CN=localhost \
    -keyout "$WORK/key.pem" -out "$WORK/cert.pem" 2>/dev/null || fail "openssl req"
cat "$WORK/cert.pem" "$WORK/key.pem" >"$WORK/tls.pem"
OP=op-$(openssl rand -hex 12) VI=view-$(openssl rand -hex 12)
printf '# role token name\noperator %s line-lead\nviewer %s panel-2\n' "$OP" "$VI" >"$WORK/tokens"
TLS=(--tls-cert "$WORK/tls.pem") SCHEME=https
"$BIN/press-hmi-bridge" --domain "$PRESS_DOMAIN" --listen 127.0.0.1:0 "${TLS[@]}" \
    --auth-tokens "$WORK/tokens" >"$WORK/bridge.out" 2>"$WORK/bridge.err" &
STARTED_PIDS+=($!)
for _ in $(seq 100); do
    PORT=$(sed -n "s|.*listening on $SCHEME://127.0.0.1:\\([0-9]*\\)/.*|\\1|p" "$WORK/bridge.out")
    [ -n "$PORT" ] && break
    sleep 0.1
done
[ -n "$PORT" ] || fail "the bridge did not say it listens on $SCHEME (see $WORK/bridge.*)"
U=$SCHEME://127.0.0.1:$PORT
K=(curl -sk --max-time 10 -o "$WORK/body" -w '%{http_code}')
code() { # expected-code curl-args...: runs curl, checks the status
    local want=$1 got
    shift
    got=$("${K[@]}" "$@")
    echo "\$ curl $* -> $got: $(head -c 200 "$WORK/body")"
    [ "$got" = "$want" ] || fail "expected HTTP $want, got $got"
}
code 200 "$U/"
grep -q "btn-power-on" "$WORK/body" || fail "the page did not come"
code 401 "$U/api/status"
code 401 -H "Authorization: Bearer nope-nope-nope-nope" "$U/api/status"
code 200 -H "Authorization: Bearer $VI" "$U/api/status"
grep -q '"role":"viewer"' "$WORK/body" || fail "status does not say role viewer"
code 200 "$U/api/status?token=$OP"
grep -q '"role":"operator"' "$WORK/body" || fail "status does not say role operator"
code 403 -H "Authorization: Bearer $VI" -H 'Content-Type: application/json' \
    -d '{"command":"power-on"}' "$U/api/command"
grep -q 'not permitted: role viewer may not command' "$WORK/body" || fail "viewer POST message"
code 403 -H "Authorization: Bearer $VI" -H 'Content-Type: application/json' \
    -d '{}' "$U/api/profile?name=x"
code 401 -H 'Content-Type: application/json' -d '{"command":"power-on"}' "$U/api/command"
# Nothing reached the runtime so far; the operator's command does.
expect_exit 0 "$BIN/pressctl" status --json --domain "$PRESS_DOMAIN"
expect_output '"axis_state":[[:space:]]*"Disabled"'
code 200 -H "Authorization: Bearer $OP" -H 'Content-Type: application/json' \
    -d '{"command":"power-on"}' "$U/api/command"
# The WebSocket: refused without a token, upgraded with one (?token=, as the page sends it).
WS=(-H 'Connection: Upgrade' -H 'Upgrade: websocket' -H 'Sec-WebSocket-Version: 13'
    -H 'Sec-WebSocket-Key: dGhlIHNhbXBsZSBub25jZQ==' --max-time 2)
code 401 "${WS[@]}" "$U/ws"
got=$("${K[@]}" "${WS[@]}" "$U/ws?token=$VI")
[ "$got" = 101 ] || fail "WebSocket with the viewer's token: HTTP $got, expected 101"
# Plain HTTP on the TLS port is no way in.
got=$(curl -s --max-time 5 -o /dev/null -w '%{http_code}' "http://127.0.0.1:$PORT/api/status?token=$OP")
[ "$got" != 200 ] || fail "plain HTTP answered on the TLS port"
grep -q "login by token" "$WORK/bridge.err" || fail "banner: $(cat "$WORK/bridge.err")"
# A token file with a short token is refused, naming the line and the limit.
printf 'viewer short\n' >"$WORK/bad-tokens"
expect_exit 2 "$BIN/press-hmi-bridge" --domain "$PRESS_DOMAIN" --listen 127.0.0.1:0 \
    --auth-tokens "$WORK/bad-tokens"
expect_output "line 1: token is not 16 to 64 characters"
echo "PASS"
