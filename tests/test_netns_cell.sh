#!/usr/bin/env bash
# The press cell on four "hosts" (issue 18): press-plant, press-runtime, press-hmi-bridge and the
# pressctl client each in a network namespace of its own, joined by a Linux bridge, with DDS
# Security (make pki) over config/cyclonedds-lan.xml (multicast) or cyclonedds-peers.xml (explicit
# unicast peers). Strokes run; the plant's link is taken down for 5 s mid-stroke: the runtime's
# watchdog trips (ErrorStop, alarm); the link comes back, DDS rediscovers (lease 3 s, SPDP 1 s),
# reset, power on, home, start: strokes resume. Namespaces, links and processes are removed at the
# end whatever happens (trap). Needs root and network namespaces: without them it says why and
# exits 77 (ctest: skipped).
# Usage: test_netns_cell.sh BIN_DIR SOURCE_DIR WORK_DIR multicast|peers (PRESS_DOMAIN set by
# test_cell_tool).
BIN=$1 SRC=$2 WORK=$3 MODE=$4
. "$(dirname "$0")/cell_lib.sh"
case "$MODE" in multicast | peers) ;; *) fail "mode '$MODE': multicast or peers" ;; esac

# Names unique per run (parallel runs each have their own bridge; interface names <= 15 chars).
tag=p$(($$ % 100000))${MODE:0:1}
BR=${tag}br
NET=10.231.77
ROLES=(plant runtime bridge ctl)
ns() { echo "${tag}-$1"; }
netns_cleanup() {
    cleanup # cell_lib: the processes, by pid
    for i in 0 1 2 3; do ip netns del "$(ns ${ROLES[$i]})" 2>/dev/null; done
    ip link del "$BR" 2>/dev/null
    true
}
trap netns_cleanup EXIT

skip() {
    echo "SKIP: $*"
    exit 77
}
[ "$(id -u)" -eq 0 ] || skip "needs root for network namespaces (ip netns)"
command -v ip >/dev/null || skip "no ip command (iproute2)"
ip link add "$BR" type bridge 2>"$WORK/ip.err" || skip "cannot create a bridge: $(cat "$WORK/ip.err")"
ip netns add "$(ns probe)" 2>"$WORK/ip.err" || skip "cannot create a network namespace: $(cat "$WORK/ip.err")"
ip netns del "$(ns probe)"
ip link set "$BR" up || fail "bridge up"
for i in 0 1 2 3; do
    n=$(ns ${ROLES[$i]})
    ip netns add "$n" || fail "ip netns add $n"
    ip link add "${tag}v${i}h" type veth peer name "${tag}v${i}n" || fail "veth $i"
    ip link set "${tag}v${i}n" netns "$n"
    ip link set "${tag}v${i}h" master "$BR" up
    ip -n "$n" link set lo up
    ip -n "$n" addr add "$NET.$((i + 1))/24" dev "${tag}v${i}n"
    ip -n "$n" link set "${tag}v${i}n" up || fail "link up in $n"
done

PKI=$WORK/pki
"$SRC/config/security/make-pki.sh" "$PKI" >/dev/null || fail "make-pki.sh $PKI"
if [ "$MODE" = multicast ]; then
    CFG=$SRC/config/cyclonedds-lan.xml
    export PRESS_DDS_NETWORK=$NET.0 # the network address: one value for every host
else
    CFG=$SRC/config/cyclonedds-peers.xml
    export PRESS_DDS_PEERS=$NET.1,$NET.2,$NET.3,$NET.4
    unset PRESS_DDS_NETWORK # one interface besides lo: "auto" finds it
fi
unset PRESS_DDS_CONFIG CYCLONEDDS_URI
in_ns() { # in_ns ROLE CMD...: CMD on that host
    local n
    n=$(ns "$1")
    shift
    ip netns exec "$n" "$@"
}
# in_ns_bg ROLE CMD... &: the same for a process in the background. exec, so that $! is the
# program itself (ip netns exec execs it in turn) and cleanup's kill reaches it; without it $!
# was the subshell, and the programs outlived the test.
in_ns_bg() {
    local n
    n=$(ns "$1")
    shift
    exec ip netns exec "$n" "$@"
}
COMMON=(--domain "$PRESS_DOMAIN" --dds-config "$CFG")
in_ns_bg plant "$BIN/press-plant" "${COMMON[@]}" --security "$PKI/plant" >"$WORK/plant.log" 2>&1 &
STARTED_PIDS+=($!)
# Lockstep at most 2x real time: a stroke takes 1.5 s, so the link goes down mid-stroke. A plant
# answer not there within 1 s is a lost frame; [runtime] watchdog_cycles (3) of them in a row trip
# the watchdog, 3 s into the 5 s outage (1 s and not less: a loaded machine delays an answer by a
# few hundred ms now and then, seen with 200 ms: a trip while homing, exchange p99 20 ms).
in_ns_bg runtime "$BIN/press-runtime" "${COMMON[@]}" --security "$PKI/runtime" \
    --lockstep-timeout-ms 1000 --lockstep-max-speed 2 --state-dir "$WORK/state" \
    >"$WORK/runtime.log" 2>&1 &
STARTED_PIDS+=($!)
in_ns_bg bridge "$BIN/press-hmi-bridge" "${COMMON[@]}" --security "$PKI/bridge" \
    --listen "$NET.3:8080" >"$WORK/bridge.log" 2>&1 &
STARTED_PIDS+=($!)

C=(in_ns ctl "$BIN/pressctl")
S=("${COMMON[@]}" --security "$PKI/engineer" --timeout 15)
json() { "${C[@]}" status --json "${S[@]}" 2>/dev/null; }
# wait_json REGEX SECONDS: polls the status until it matches.
wait_json() {
    local end=$((SECONDS + $2))
    while [ $SECONDS -lt $end ]; do
        json | tr -d '\n' | grep -qE -- "$1" && return 0
        sleep 0.2
    done
    json
    fail "the status never matched '$1' within $2 s (see $WORK/*.log)"
}
strokes() { json | sed -n 's/.*"stroke_count":[[:space:]]*\([0-9]*\).*/\1/p'; }

expect_exit 0 "${C[@]}" upload "$SRC/profiles/soft-motion.json" --activate "${S[@]}"
expect_exit 0 "${C[@]}" cmd power-on "${S[@]}"
wait_json '"axis_state":[[:space:]]*"Standstill"' 10
expect_exit 0 "${C[@]}" cmd home "${S[@]}"
wait_json '"homed":[[:space:]]*true' 20
wait_json '"axis_state":[[:space:]]*"Standstill"' 10
expect_exit 0 "${C[@]}" cmd start --continuous "${S[@]}"
wait_json '"stroke_count":[[:space:]]*[1-9]' 15
# The bridge, on its own host, serves the runtime's status to a browser on another.
in_ns ctl curl -s --max-time 5 "http://$NET.3:8080/api/status" >"$WORK/bridge-status.json" ||
    fail "the bridge did not answer over the LAN"
grep -q '"stroke_count"' "$WORK/bridge-status.json" || fail "the bridge has no runtime status"
grep -q "DDS Security as role bridge" "$WORK/bridge.log" || fail "bridge banner: no role"

# Mid-stroke: the cable between the plant and the switch is pulled for 5 s.
wait_json '"axis_state":[[:space:]]*"SynchronizedMotion"' 5
before=$(strokes)
echo "link down at stroke $before"
ip link set "${tag}v0h" down
sleep 5
# The runtime (still on the LAN with the client) has tripped its watchdog.
wait_json '"axis_state":[[:space:]]*"ErrorStop"' 5
ip link set "${tag}v0h" up
echo "link up"
"${C[@]}" status "${S[@]}" | grep -i "alarm" | tee "$WORK/alarms.txt"
grep -qiE "watchdog|lost|feedback" "$WORK/alarms.txt" || fail "no watchdog alarm after the outage"
# Rediscovery, then the operator's way back: reset, power on, home, start.
end=$((SECONDS + 15))
until "${C[@]}" cmd reset "${S[@]}" >"$WORK/reset.txt" 2>&1 &&
    json | tr -d '\n' | grep -qE '"axis_state":[[:space:]]*"(Disabled|Standstill)"'; do
    [ $SECONDS -lt $end ] || { cat "$WORK/reset.txt"; json; fail "reset not accepted within 15 s of the link coming back"; }
    sleep 0.5
done
end=$((SECONDS + 15))
until "${C[@]}" cmd power-on "${S[@]}" >/dev/null 2>&1; do
    [ $SECONDS -lt $end ] || fail "power-on not accepted within 15 s (plant rediscovered?)"
    sleep 0.5
done
wait_json '"axis_state":[[:space:]]*"Standstill"' 10
expect_exit 0 "${C[@]}" cmd home "${S[@]}"
wait_json '"homed":[[:space:]]*true' 20
wait_json '"axis_state":[[:space:]]*"Standstill"' 10
after0=$(strokes)
expect_exit 0 "${C[@]}" cmd start --strokes 2 "${S[@]}"
wait_json "\"stroke_count\":[[:space:]]*$((after0 + 2))[,}]" 20
wait_json '"axis_state":[[:space:]]*"Standstill"' 10
echo "strokes resumed: $after0 -> $(strokes)"
echo "PASS"
