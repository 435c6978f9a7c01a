#!/usr/bin/env bash
# press_bench.sh: the benchmarks of issue 9 in one invocation (`make bench` runs it through the
# generated build/bin/press-bench). It prints one table and writes results.json (and the raw
# outputs under raw/) into the output folder. A benchmark, not a test: it reports targets as met
# or not met and always exits 0 once the table is written (2 on usage or missing programs).
#
# What is measured (all in this run, on this machine, side by side with the references):
#  1 wake-up latency: press-runtime's cycle in realtime mode (with press-plant, realtime) and
#    cyclictest at the same interval, SCHED_FIFO priority and CPU, alternated A/B/A/B;
#  2 exchange round trip: press-runtime -> press-plant -> press-runtime in lockstep (the runtime's
#    exchange statistic: outputs written to matching inputs read) and ddsperf ping/pong with the
#    same QoS (best effort, keep last 1) and the same loopback config, before and after;
#  3 cycle cost: bench_cycle (the core against plantsim, no DDS): instructions per cycle under
#    callgrind and us per cycle p50/p99;
#  4 simulation speed in lockstep: over DDS (press-cell's summary.json, with the exchange on one
#    CPU as press-cell places it by default and with --cpu none; and the lockstep session
#    of item 2) and in-process (bench_cycle);
#  5 profile upload: a 10,000-point table to accepted (bench_upload, and the whole pressctl upload
#    process) against the runtime in realtime mode; overruns in an idle and in the upload window;
#  6 HMI load: the runtime's p99 with the bridge and 0 / 20 WebSocket clients, and with 0 / 10
#    extra PressState subscriber processes, each condition a fresh realtime session, alternated;
#  7 memory: peak RSS (VmHWM) of every process;
#  8 DDS Security: the lockstep exchange round trip with security on (make pki, every process
#    under its role) against off, alternated sessions in this run, as a ratio;
#  9 answer latency: commands and uploads answered by press-runtime while stroking, in lockstep
#    and in realtime, with 0 and then 10 PressState subscriber processes in one session per mode,
#    as a ratio (bench_answer; answer.json beside results.json, one line per mode under the table);
#  and, from bench_profile (issue 3), compiling a 10,000-point table and one cam_eval.
#
# Usage: press_bench.sh --bin DIR --src DIR --out DIR [--quick] [--report-only]
#   --quick        shorter windows (a smoke run of the driver; figures less stable)
#   --report-only  measure nothing: rebuild results.json and the table from OUT/raw
set -uo pipefail

BIN= SRC= OUT= QUICK=0 REPORT_ONLY=0
while [ $# -gt 0 ]; do
    case "$1" in
    --bin) BIN=$2; shift 2 ;;
    --src) SRC=$2; shift 2 ;;
    --out) OUT=$2; shift 2 ;;
    --quick) QUICK=1; shift ;;
    --report-only) REPORT_ONLY=1; shift ;;
    *) echo "usage: press_bench.sh --bin DIR --src DIR --out DIR [--quick] [--report-only]" >&2; exit 2 ;;
    esac
done
[ -n "$BIN" ] && [ -n "$SRC" ] && [ -n "$OUT" ] || { echo "press_bench: --bin, --src and --out are needed" >&2; exit 2; }

# Windows (s) and repetitions. The whole run takes about 9 min on 2 cores; --quick about 2.5.
WAKE_REPS=5 # A/B pairs of wake-up windows
WAKE_S=12   # each wake-up window
EXCH_S=10   # lockstep session (exchange, speed over DDS)
PERF_S=8    # each ddsperf window (2)
HMI_REPS=6  # rounds of the four HMI conditions (one session each)
HMI_S=8     # each HMI / subscriber window
UP_WIN_S=3  # idle and upload windows
UP_REPS=5   # idle/upload window pairs
SEC_REPS=3  # open/secure lockstep session pairs (item 8), EXCH_S each
ANS_N=100   # answers timed per condition (item 9: bench_answer, as many commands and uploads)
if [ $QUICK = 1 ]; then WAKE_REPS=2 WAKE_S=5 EXCH_S=4 PERF_S=3 HMI_REPS=2 HMI_S=5 UP_WIN_S=1 UP_REPS=2 SEC_REPS=1 ANS_N=30; fi
PERIOD_US=1000
PRIO=49     # press-runtime's default SCHED_FIFO priority; cyclictest gets the same
RT_KERNEL=$(cat /sys/kernel/realtime 2>/dev/null || echo 0) # 1 on a PREEMPT_RT kernel
CPU=1       # the runtime's realtime thread and cyclictest both pinned here
[ "$(nproc)" -ge 2 ] || CPU=0
PRESS=press-1
PROFILE=$SRC/profiles/soft-motion.json

for p in press-runtime press-plant pressctl press-cell press-hmi-bridge bench_cycle bench_sub bench_upload bench_answer; do
    [ -x "$BIN/$p" ] || { echo "press_bench: $BIN/$p is missing (build first)" >&2; exit 2; }
done
for p in cyclictest ddsperf valgrind jq node; do
    command -v $p >/dev/null || { echo "press_bench: $p is missing (.ci/install-deps)" >&2; exit 2; }
done

mkdir -p "$OUT"
RAW=$OUT/raw
if [ $REPORT_ONLY = 0 ]; then
    rm -rf "$RAW"
    mkdir -p "$RAW"
fi
export CYCLONEDDS_URI="file://$SRC/config/cyclonedds-local.xml"
export PRESS_SOURCE_DIR=$SRC
unset PRESS_DOMAIN

log() { printf '[press-bench %s] %s\n' "$(date +%T)" "$*" >&2; }

# ---- processes we start (only these are ever signalled) --------------------------------------
PIDS=()
cleanup() {
    for p in "${PIDS[@]}"; do kill -TERM "$p" 2>/dev/null; done
    sleep 0.3
    for p in "${PIDS[@]}"; do kill -KILL "$p" 2>/dev/null; done
}
trap cleanup EXIT
trap 'exit 130' INT TERM
stop_pid() { # pid: TERM, wait up to 3 s, then KILL
    local p=$1 i
    kill -TERM "$p" 2>/dev/null || return 0
    for i in $(seq 30); do kill -0 "$p" 2>/dev/null || break; sleep 0.1; done
    kill -KILL "$p" 2>/dev/null
    wait "$p" 2>/dev/null
    return 0
}
vmhwm() { awk '/^VmHWM:/ {print $2}' "/proc/$1/status" 2>/dev/null || echo null; }

# ---- DDS domains: the flock scheme of pdds_domain_reserve(), one domain per phase ------------
DOMAINS=()
reserve_domain() {
    local id fd
    for id in $(seq 70 99); do
        exec {fd}>"/tmp/press-dds-domain-$id.lock"
        if flock -n "$fd"; then DOMAINS+=("$id"); return 0; fi
        exec {fd}>&-
    done
    echo "press_bench: no free DDS domain in 70..99" >&2
    exit 2
}
for i in 1 2 3 4 5; do reserve_domain; done
D_WAKE=${DOMAINS[0]} D_EXCH=${DOMAINS[1]} D_UP=${DOMAINS[2]} D_HMI=${DOMAINS[3]} D_CELL=${DOMAINS[4]}

# DDS Security of the session (item 8): empty, or --security DIR/<role> for each process.
CTL_SEC=() PL_SEC=() RT_SEC=()
status_json() { # domain -> RuntimeStatus as JSON on stdout (empty when none)
    "$BIN/pressctl" status --json --domain "$1" --press $PRESS "${CTL_SEC[@]}" 2>/dev/null
}
wait_status() { # domain timeout_s
    local t=0
    while [ "$t" -lt $(($2 * 10)) ]; do
        status_json "$1" >/dev/null && return 0
        sleep 0.1
        t=$((t + 1))
    done
    return 1
}
axis_state() { status_json "$1" | jq -r '.axis_state // "none"' 2>/dev/null; }

# A runtime session: press-plant and press-runtime in MODE on DOMAIN with a fresh state dir.
# Sets RT_PID, PL_PID.
session_start() { # name domain mode [runtime args...]
    local name=$1 dom=$2 mode=$3
    shift 3
    rm -rf "$RAW/$name.state"
    # Realtime windows measure latency, not the link supervision: on a kernel without PREEMPT_RT
    # they run with press-cell's widened thresholds, so that every window is of a stroking press
    # (a 3-cycle watchdog trip would leave some windows in ErrorStop, others not).
    local pl_extra=() rt_extra=()
    if [ "$mode" = realtime ] && [ "$RT_KERNEL" != 1 ]; then
        pl_extra=(--pd-loss-cycles 60)
        rt_extra=(--watchdog-cycles 50)
    fi
    "$BIN/press-plant" --domain "$dom" --mode "$mode" --press $PRESS --quiet "${pl_extra[@]}" "${PL_SEC[@]}" \
        >"$RAW/$name.plant.log" 2>&1 &
    PL_PID=$!
    PIDS+=("$PL_PID")
    "$BIN/press-runtime" --domain "$dom" --mode "$mode" --press $PRESS \
        --state-dir "$RAW/$name.state" --profile "$PROFILE" "${rt_extra[@]}" "${RT_SEC[@]}" "$@" \
        >"$RAW/$name.runtime.log" 2>&1 &
    RT_PID=$!
    PIDS+=("$RT_PID")
    wait_status "$dom" 10 || log "$name: no RuntimeStatus within 10 s"
}
# Brings the press to continuous strokes from whatever state it is in (ErrorStop: reset;
# Disabled: power on; Standstill: home, then start), waiting in between, up to timeout_s. The
# state is polled twice a second, so the client adds little load. Commands and answers go to
# RAW/name.motion.log. Returns 1 when the press is not stroking by then.
ensure_stroking() { # name domain timeout_s
    local name=$1 dom=$2 end=$((SECONDS + $3)) st state
    c() { "$BIN/pressctl" cmd "$@" --domain "$dom" --press $PRESS --timeout 15 "${CTL_SEC[@]}"; }
    while [ $SECONDS -lt $end ]; do
        st=$(status_json "$dom") || { sleep 0.5; continue; }
        state=$(jq -r .axis_state <<<"$st")
        case "$state" in
        SynchronizedMotion) return 0 ;;
        ErrorStop) c reset ;;
        Disabled) c power-on ;;
        Standstill) if [ "$(jq -r .homed <<<"$st")" = true ]; then c start --continuous; else c home; fi ;;
        esac >>"$RAW/$name.motion.log" 2>&1 # Homing, DiscreteMotion, Stopping: wait
        sleep 0.5
    done
    return 1
}
# Stops the session; writes RAW/name.mem.json and, unless a window_end wrote it already,
# RAW/name.status.json (the last RuntimeStatus).
session_stop() { # name domain
    local name=$1 dom=$2
    [ -s "$RAW/$name.status.json" ] ||
        status_json "$dom" >"$RAW/$name.status.json" || echo '{}' >"$RAW/$name.status.json"
    jq -n --argjson rt "$(vmhwm $RT_PID)" --argjson pl "$(vmhwm $PL_PID)" \
        '{"press-runtime": $rt, "press-plant": $pl}' >"$RAW/$name.mem.json"
    stop_pid "$RT_PID"
    stop_pid "$PL_PID"
}

# Starts a measuring window in a session: waits (up to timeout_s) for the press to stroke, then
# `pressctl cmd reset-stats`, so that the runtime's statistics cover the window alone, not the
# start-up, homing and the way to the profile's start. Logs when the press did not get there.
# A window whose press was not stroking, or whose reset went unanswered, is kept in raw/ and
# results.json but left out of the medians (window_reset false, or another axis state).
window_begin() { # name domain timeout_s
    ensure_stroking "$1" "$2" "$3" || log "$1: not stroking when the window began"
    WINDOW_RESET=false
    local try
    for try in 1 2; do
        if "$BIN/pressctl" cmd reset-stats --domain "$2" --press $PRESS --timeout 15 "${CTL_SEC[@]}" \
            >>"$RAW/$1.motion.log" 2>&1; then
            WINDOW_RESET=true
            return 0
        fi
    done
    log "$1: reset-stats refused or unanswered"
}
# Writes RAW/name.status.json: the RuntimeStatus at the end of a window, with window_reset.
window_end() { # name domain
    local st
    st=$(status_json "$2") || st='{}'
    jq --argjson r "$WINDOW_RESET" '. + {window_reset: $r}' <<<"$st" >"$RAW/$1.status.json" ||
        echo '{}' >"$RAW/$1.status.json"
}

# cyclictest histogram -> JSON (quantiles as the upper edge of their 1 us bin, as press-runtime's
# histogram reports them).
cyclictest_json() { # histogram file
    awk -v period="$PERIOD_US" '
        /^[0-9]+[ \t]+[0-9]+/ { b = $1 + 0; n[b] = $2 + 0; tot += $2; if (b > nb) nb = b; next }
        /^# Histogram Overflows:/ { ov = $4 + 0 }
        /^# Max Latencies:/ { mx = $4 + 0 }
        END {
            tot += ov; late = ov
            for (b = period; b <= nb; b++) late += n[b]
            split("0.5 0.99 0.999", qs, " ")
            for (i = 1; i <= 3; i++) {
                need = qs[i] * tot; acc = 0; q[i] = "null"
                for (b = 0; b <= nb; b++) { acc += n[b]; if (acc >= need) { q[i] = b + 1; break } }
            }
            printf "{\"cycles\": %d, \"p50_us\": %s, \"p99_us\": %s, \"p999_us\": %s, \"max_us\": %d, \"late_share\": %.6f}\n",
                tot, q[1], q[2], q[3], mx, tot ? late / tot : 0
        }' "$1"
}

# ddsperf ping lines (half the round trip) -> JSON of the round trip: medians over the per-second
# reports of p50 and p99, times 2; the first report (discovery, warm-up) is dropped.
ddsperf_json() { # ping output file
    grep -E ' size [0-9]+ mean ' "$1" | tail -n +2 |
        sed -E 's/.* 50% ([0-9.]+)us .* 99% ([0-9.]+)us max ([0-9.]+)us cnt ([0-9]+).*/\1 \2 \3 \4/' |
        jq -Rs 'split("\n") | map(select(length > 0) | split(" ") | map(tonumber)) as $r
            | def med: sort | if length == 0 then null else .[(length / 2 | floor)] end;
            {reports: ($r | length), roundtrips: ($r | map(.[3]) | add),
             rtt_p50_us: ($r | map(.[0] * 2) | med), rtt_p99_us: ($r | map(.[1] * 2) | med),
             rtt_max_us: ($r | map(.[2] * 2) | max)}'
}

ddsperf_run() { # name domain seconds
    ddsperf -i "$2" -u -D $(($3 + 1)) pong waitset >"$RAW/$1.pong.log" 2>&1 &
    local pong=$!
    PIDS+=("$pong")
    sleep 0.5
    ddsperf -i "$2" -u -D "$3" ping size 80 waitset >"$RAW/$1.ping.log" 2>&1
    stop_pid "$pong"
    ddsperf_json "$RAW/$1.ping.log" >"$RAW/$1.json"
}

# press-trace lines of the runtime's log and of bench_answer's stderr -> per hop p50/p99/max (ms)
# of its commands and uploads: to_runtime (write -> taken), runtime (taken -> answer written),
# to_client (answer written -> at the client). One monotonic clock for every process.
answer_hops() { # runtime.log client.err
    cat "$1" "$2" | awk '$1 == "press-trace" && $4 == "bench-answer" { print $5, $2 ":" $3, $6 }' |
        jq -Rs 'split("\n") | map(select(length > 0) | split(" ")) | group_by(.[0])
            | map(map({(.[1]): (.[2] | tonumber)}) | add) as $s
            | def q(v): (v | sort) as $v | ($v | length) as $n
                | if $n == 0 then null else {n: $n, p50_ms: ($v[$n / 2 | floor] * 1000 | round / 1000),
                    p99_ms: ($v[[($n * 99 / 100 | floor), $n - 1] | min] * 1000 | round / 1000),
                    max_ms: ($v[$n - 1] * 1000 | round / 1000)} end;
              def hops(k): [$s[] | select(.["client:\(k)-write"] and .["runtime:\(k)-take"]
                    and .["runtime:\(k)-result"] and .["client:\(k)-answer"])] as $a
                | {to_runtime: q($a | map((.["runtime:\(k)-take"] - .["client:\(k)-write"]) * 1000)),
                   runtime: q($a | map((.["runtime:\(k)-result"] - .["runtime:\(k)-take"]) * 1000)),
                   to_client: q($a | map((.["client:\(k)-answer"] - .["runtime:\(k)-result"]) * 1000))};
              {command: hops("command"), upload: hops("upload")}'
}

T_START=$SECONDS
if [ $REPORT_ONLY = 1 ] && [ -f "$RAW/settings.sh" ]; then
    . "$RAW/settings.sh" # the windows the raw outputs were taken with
fi
measure() {
declare -p QUICK WAKE_REPS WAKE_S EXCH_S PERF_S HMI_REPS HMI_S UP_WIN_S UP_REPS SEC_REPS >"$RAW/settings.sh"
log "output in $OUT; domains ${DOMAINS[*]}; windows: wake ${WAKE_S}s x$((2 * WAKE_REPS)), hmi ${HMI_S}s x$((4 * HMI_REPS))"

# ---- 3, 4: cycle cost and in-process simulation speed (no DDS) -------------------------------
log "cycle cost: bench_cycle (20000 cycles) and callgrind (2000 cycles, rt_cycle and plant_step)"
"$BIN/bench_cycle" --cycles 20000 >"$RAW/cycle.json" 2>"$RAW/cycle.err" || echo '{}' >"$RAW/cycle.json"
for what in rt plant; do
    valgrind --tool=callgrind --collect-atstart=no --callgrind-out-file="$RAW/callgrind.$what.out" \
        "$BIN/bench_cycle" --cycles 2000 --callgrind $what >"$RAW/callgrind.$what.json" 2>"$RAW/callgrind.$what.err"
    ir=$(awk '/^(summary|totals):/ {print $2; exit}' "$RAW/callgrind.$what.out" 2>/dev/null)
    echo "{\"instructions\": ${ir:-null}, \"cycles\": 2000}" >"$RAW/callgrind.$what.sum.json"
done

# The profile library's own figures (issue 3): compiling a 10,000-point table, one cam_eval.
if [ -x "$BIN/bench_profile" ]; then
    "$BIN/bench_profile" >"$RAW/profile.log" 2>&1
    sed -nE 's/^compile .*: ([0-9.]+) ms best.*parse ([0-9.]+) ms.*/{"compile_ms": \1, "parse_ms": \2}/p;
             s/^cam_eval .*: ([0-9.]+) ns per call.*/{"cam_eval_ns": \1}/p' "$RAW/profile.log" |
        jq -s 'add // {}' >"$RAW/profile.json"
fi

# ---- 1: wake-up latency, A/B/A/B ------------------------------------------------------------
for rep in $(seq $WAKE_REPS); do
    log "wake-up A$rep: press-runtime realtime (prio $PRIO, cpu $CPU) + press-plant, ${WAKE_S}s"
    session_start wake_rt$rep "$D_WAKE" realtime --prio $PRIO --cpu $CPU --period-us $PERIOD_US
    window_begin wake_rt$rep "$D_WAKE" 30
    sleep "$WAKE_S"
    window_end wake_rt$rep "$D_WAKE"
    session_stop wake_rt$rep "$D_WAKE"
    log "wake-up B$rep: cyclictest -m -p $PRIO -i $PERIOD_US -a $CPU, ${WAKE_S}s"
    cyclictest -m -q -p $PRIO -i $PERIOD_US -a $CPU -l $((WAKE_S * 1000000 / PERIOD_US)) -h 20000 \
        >"$RAW/wake_ct$rep.hist" 2>"$RAW/wake_ct$rep.err"
    cyclictest_json "$RAW/wake_ct$rep.hist" >"$RAW/wake_ct$rep.json"
done

# ---- 2, 4: exchange round trip and lockstep speed over DDS -----------------------------------
log "exchange: ddsperf ping/pong best effort, ${PERF_S}s"
ddsperf_run perf1 "$D_EXCH" "$PERF_S"
log "exchange: press-runtime + press-plant lockstep, continuous strokes, ${EXCH_S}s"
session_start exch "$D_EXCH" lockstep
ensure_stroking exch "$D_EXCH" 30 || log "exch: not stroking"
s0=$(status_json "$D_EXCH") || s0='{}'
t0=$(date +%s.%N)
sleep "$EXCH_S"
s1=$(status_json "$D_EXCH") || s1='{}'
t1=$(date +%s.%N)
jq -n --argjson a "$s0" --argjson b "$s1" --arg t0 "$t0" --arg t1 "$t1" '
    {state: ($b.axis_state // null), cycles: (($b.cycle // 0) - ($a.cycle // 0)),
     wall_s: (($t1 | tonumber) - ($t0 | tonumber))}
    | .sim_speed_factor = (if .wall_s > 0 then .cycles * 0.001 / .wall_s else null end)' \
    >"$RAW/exch.speed.json"
session_stop exch "$D_EXCH"
log "exchange: ddsperf again, ${PERF_S}s"
ddsperf_run perf2 "$D_EXCH" "$PERF_S"

# ---- 8: the exchange with DDS Security on against off -----------------------------------------
# SEC_REPS pairs of lockstep sessions, open and secure alternated (which comes first alternates
# too), each a window of EXCH_S on the stroking press begun with reset-stats; the runtime's
# exchange statistic, medians of each condition.
if "$SRC/config/security/make-pki.sh" "$RAW/pki" >"$RAW/pki.log" 2>&1; then
    for rep in $(seq "$SEC_REPS"); do
        order="open on"
        [ $((rep % 2)) = 0 ] && order="on open"
        for cond in $order; do
            if [ "$cond" = on ]; then
                CTL_SEC=(--security "$RAW/pki/engineer") PL_SEC=(--security "$RAW/pki/plant")
                RT_SEC=(--security "$RAW/pki/runtime")
            fi
            log "security $rep: lockstep exchange, security $cond, ${EXCH_S}s"
            session_start "sec_${cond}_$rep" "$D_EXCH" lockstep
            window_begin "sec_${cond}_$rep" "$D_EXCH" 30
            sleep "$EXCH_S"
            window_end "sec_${cond}_$rep" "$D_EXCH"
            session_stop "sec_${cond}_$rep" "$D_EXCH"
            CTL_SEC=() PL_SEC=() RT_SEC=()
        done
    done
else
    log "security: make-pki.sh failed (see $RAW/pki.log); not measured"
fi

# Three alternated pairs of 10 strokes: press-cell as it places the exchange by default (one CPU)
# and with --cpu none; a 3-stroke run lasts half a second, which the host's noise moves by 20 %.
for i in 1 2 3; do
    log "simulation speed over DDS $i: press-cell --mode lockstep --strokes 10 (exchange on one CPU, its default)"
    /usr/bin/time -f '%M' -o "$RAW/cell$i.maxrss" "$BIN/press-cell" --mode lockstep --strokes 10 \
        --domain "$D_CELL" --out "$RAW/cell$i" >"$RAW/cell$i.log" 2>&1
    echo $? >"$RAW/cell$i.rc"
    log "simulation speed over DDS $i: press-cell --mode lockstep --strokes 10 --cpu none (placed by the kernel)"
    "$BIN/press-cell" --mode lockstep --strokes 10 --cpu none --domain "$D_CELL" \
        --out "$RAW/cell-none$i" >"$RAW/cell-none$i.log" 2>&1
done

# ---- 5: profile upload against the realtime runtime -----------------------------------------
log "upload: a 10,000-point table to press-runtime in realtime mode"
"$BIN/bench_cycle" --write-table "$RAW/bench-10k.json" >"$RAW/table.json" 2>"$RAW/table.err"
session_start up "$D_UP" realtime --prio $PRIO --cpu $CPU --period-us $PERIOD_US
sleep 1
# UP_REPS idle/upload window pairs, each upload under a new name (overruns on this machine come in
# bursts at any time: one pair says little). upload.json: the median time, the summed counts.
for i in $(seq "$UP_REPS"); do
    sed "s/\"name\": \"bench-10k\"/\"name\": \"bench-10k-$i\"/" "$RAW/bench-10k.json" \
        >"$RAW/bench-10k-$i.json"
    "$BIN/bench_upload" --domain "$D_UP" --press $PRESS --window-s $UP_WIN_S \
        "$RAW/bench-10k-$i.json" >"$RAW/upload$i.json" 2>"$RAW/upload$i.err" || true
    [ -s "$RAW/upload$i.json" ] || echo '{}' >"$RAW/upload$i.json"
done
jq -s '{result: (map(.result) | unique | join(",")), accepted: all(.accepted == true),
        name: "bench-10k-1..\(length)", pairs: length,
        upload_ms: (map(.upload_ms // empty) | sort | if length > 0 then .[length / 2 | floor]
                    else null end),
        upload_ms_max: (map(.upload_ms // empty) | max),
        idle_overruns: (map(.idle_overruns // 0) | add), idle_cycles: (map(.idle_cycles // 0) | add),
        upload_overruns: (map(.upload_overruns // 0) | add),
        upload_cycles: (map(.upload_cycles // 0) | add),
        vmhwm_kB: (map(.vmhwm_kB // 0) | max), runs: .}' "$RAW"/upload[0-9]*.json \
    >"$RAW/upload.json" 2>/dev/null || echo '{}' >"$RAW/upload.json"
# The whole pressctl process (DDS discovery included), under another name so it is uploaded anew.
sed 's/"name": "bench-10k"/"name": "bench-10k-ctl"/' "$RAW/bench-10k.json" >"$RAW/bench-10k-ctl.json"
ts=$(date +%s.%N)
/usr/bin/time -f '%M' -o "$RAW/pressctl.maxrss" "$BIN/pressctl" upload "$RAW/bench-10k-ctl.json" \
    --domain "$D_UP" --press $PRESS >"$RAW/pressctl-upload.log" 2>&1
rc=$?
echo "{\"rc\": $rc, \"wall_ms\": $(awk -v a="$ts" -v b="$(date +%s.%N)" 'BEGIN {printf "%.1f", (b - a) * 1000}')}" \
    >"$RAW/pressctl-upload.json"
session_stop up "$D_UP"

# ---- 6: HMI load, alternated -----------------------------------------------------------------
WS_PORT=$((18000 + D_HMI))
ws_load() { # clients seconds -> RAW/<file> (JSON line when the load client prints one)
    if [ -f "$SRC/tests/hmi/ws_load.js" ]; then
        node "$SRC/tests/hmi/ws_load.js" --clients "$1" --seconds "$2" --port "$WS_PORT"
    else # the same load from the HMI tests' client library: N clients reading every frame
        node -e '
            const { WsClient } = require(process.argv[1]);
            const [n, s, port] = process.argv.slice(2).map(Number);
            let msgs = 0, ok = 0;
            Promise.all(Array.from({ length: n }, () => WsClient.connect(port).then((c) => {
                ok++; c.on("message", () => msgs++); return c; }).catch(() => null)))
              .then((cs) => setTimeout(() => {
                  console.log(JSON.stringify({ clients: ok, messages: msgs }));
                  cs.forEach((c) => c && c.sock && c.sock.destroy()); process.exit(0); }, s * 1000));
        ' "$SRC/tests/hmi/wsclient.js" "$1" "$2" "$WS_PORT"
    fi
}
# The HMI side (bridge, WebSocket clients, subscribers) runs on the other core than the cycle, as
# on a controller whose realtime core is kept for the cycle (with one core only: unpinned).
HMI_PIN= HMI_CPU=
if [ "$(nproc)" -ge 2 ]; then HMI_CPU=$((CPU == 0 ? 1 : 0)) HMI_PIN="taskset -c $HMI_CPU"; fi
# One realtime session per round, stroking, with the bridge up; in it four windows, each begun
# with reset-stats once its load is connected: the conditions differ by the load alone, not by
# where a new session's threads happened to land (sessions differ by more than 10 % here).
hmi_round() { # rep
    local rep=$1 sess=hmi_$1 p lp
    session_start "$sess" "$D_HMI" realtime --prio $PRIO --cpu $CPU --period-us $PERIOD_US
    $HMI_PIN "$BIN/press-hmi-bridge" --domain "$D_HMI" --press $PRESS \
        --listen "127.0.0.1:$WS_PORT" >"$RAW/$sess.bridge.log" 2>&1 &
    BR_PID=$!
    PIDS+=("$BR_PID")
    local order="ws0 ws20 sub0 sub10"
    [ $((rep % 2)) = 0 ] && order="ws20 ws0 sub10 sub0" # loaded first in every other round
    for w in $order; do
        local name=hmi_${w}_$rep n=${w//[a-z]/}
        lp=()
        log "hmi $rep: ${w%%[0-9]*} load $n, ${HMI_S}s"
        if [ "$n" -gt 0 ] && [ "${w%%[0-9]*}" = ws ]; then
            (
                [ -n "$HMI_CPU" ] && taskset -pc "$HMI_CPU" $BASHPID >/dev/null # node inherits it
                ws_load "$n" $((HMI_S + 5))
            ) >"$RAW/$name.load.json" 2>"$RAW/$name.load.err" &
            lp+=($!)
        elif [ "$n" -gt 0 ]; then
            for i in $(seq "$n"); do
                $HMI_PIN "$BIN/bench_sub" --domain "$D_HMI" --press $PRESS --seconds $((HMI_S + 5)) \
                    >"$RAW/$name.sub$i.json" 2>&1 &
                lp+=($!)
            done
        fi
        PIDS+=("${lp[@]}")
        sleep 2 # connected, matched
        window_begin "$name" "$D_HMI" 20
        sleep "$HMI_S"
        window_end "$name" "$D_HMI"
        for p in "${lp[@]}"; do wait "$p" 2>/dev/null; done
    done
    local br
    br=$(vmhwm "$BR_PID")
    session_stop "$sess" "$D_HMI"
    stop_pid "$BR_PID"
    jq --argjson br "$br" '. + {"press-hmi-bridge": $br}' "$RAW/$sess.mem.json" >"$RAW/$sess.mem2.json"
    mv "$RAW/$sess.mem2.json" "$RAW/$sess.mem.json"
}
for rep in $(seq $HMI_REPS); do
    hmi_round "$rep"
done

# ---- 9: answer latency with 0 and 10 PressState subscribers, one session per mode (issue 19) ---
# Lockstep (raw/answer0.json, answer10.json) and realtime (raw/answer_rt0.json, answer_rt10.json).
# The press as operators run it: lockstep paced to real time with press-cell --live's settings
# (its mode on a kernel without PREEMPT_RT; flat-out lockstep keeps both cores busy with the
# exchange, and every process, the client too, waits for a CPU), and realtime. The runtime and
# bench_answer trace every request (PRESS_TRACE_REQUESTS): raw/answer*.hops.json split each
# answer into its hops (write -> taken by the runtime -> answered by it -> answer at the client).
export PRESS_TRACE_REQUESTS=1
for mode in lockstep realtime; do
    sfx=; [ $mode = realtime ] && sfx=_rt
    paced=(); [ $mode = lockstep ] && paced=(--lockstep-max-speed 1 --lockstep-resend-ms 100 --lockstep-timeout-ms 5000)
    log "answers: press-runtime $mode${paced:+ paced to real time}, stroking; bench_answer with 0, then 10 bench_sub processes"
    session_start ans$sfx "$D_EXCH" $mode "${paced[@]}"
    ensure_stroking ans$sfx "$D_EXCH" 30 || log "ans$sfx: not stroking"
    "$BIN/bench_answer" --domain "$D_EXCH" --press $PRESS --count $ANS_N >"$RAW/answer${sfx}0.json" \
        2>"$RAW/answer${sfx}0.err" || echo '{}' >"$RAW/answer${sfx}0.json"
    lp=()
    for i in $(seq 10); do
        "$BIN/bench_sub" --domain "$D_EXCH" --press $PRESS --seconds 300 >"$RAW/answer$sfx.sub$i.json" 2>&1 &
        lp+=($!)
    done
    PIDS+=("${lp[@]}")
    sleep 2 # matched
    "$BIN/bench_answer" --domain "$D_EXCH" --press $PRESS --count $ANS_N >"$RAW/answer${sfx}10.json" \
        2>"$RAW/answer${sfx}10.err" || echo '{}' >"$RAW/answer${sfx}10.json"
    for p in "${lp[@]}"; do stop_pid "$p"; done
    session_stop ans$sfx "$D_EXCH"
    for n in 0 10; do
        answer_hops "$RAW/ans$sfx.runtime.log" "$RAW/answer${sfx}$n.err" >"$RAW/answer${sfx}$n.hops.json" ||
            echo '{}' >"$RAW/answer${sfx}$n.hops.json"
    done
done
unset PRESS_TRACE_REQUESTS

}
[ $REPORT_ONLY = 1 ] || measure

# ---- results.json and the table ---------------------------------------------------------------
# The preemption model in effect: the build's (uname -v), and for PREEMPT_DYNAMIC the boot-time
# choice (preempt= on the command line, else the config's default) or debugfs's current one.
preempt=$(cat /sys/kernel/debug/sched/preempt 2>/dev/null | tr -d '\n')
if [ -z "$preempt" ]; then
    preempt=$(tr ' ' '\n' </proc/cmdline | sed -n 's/^preempt=//p' | head -1)
    if [ -n "$preempt" ]; then
        preempt="preempt=$preempt"
    else
        preempt=$(zcat /proc/config.gz 2>/dev/null |
            sed -nE 's/^CONFIG_PREEMPT(_NONE|_VOLUNTARY|)=y$/\1/p' | head -1)
        case "$preempt" in
        _NONE) preempt="boot default: none" ;; _VOLUNTARY) preempt="boot default: voluntary" ;;
        "") preempt=$(zcat /proc/config.gz 2>/dev/null | grep -q '^CONFIG_PREEMPT=y' && echo "boot default: full") ;;
        esac
    fi
fi
uname_v=$(uname -v)
case "$uname_v" in
*PREEMPT_RT*) kpre=PREEMPT_RT ;; *PREEMPT_DYNAMIC*) kpre=PREEMPT_DYNAMIC ;;
*PREEMPT*) kpre=PREEMPT ;; *) kpre=none ;;
esac
jf() { [ -s "$1" ] && jq -c . "$1" 2>/dev/null || echo null; }
jlist() { local f out=; for f in "$@"; do out+="${out:+,}$(jf "$f")"; done; echo "[$out]"; }
subs_vmhwm=$(cat "$RAW"/hmi_sub10_*.sub*.json 2>/dev/null | jq -s 'map(.vmhwm_kB // empty) | max // null')
jq -n \
    --arg date "$(date -u +%FT%TZ)" --arg cpu "$(awk -F': ' '/model name/ {print $2; exit}' /proc/cpuinfo)" \
    --argjson nproc "$(nproc)" --arg kernel "$(uname -r)" --arg preempt "$kpre${preempt:+ ($preempt)}" \
    --arg commit "$(git -C "$SRC" rev-parse --short HEAD 2>/dev/null || echo unknown)" \
    --argjson quick $QUICK --argjson wake_s $WAKE_S --argjson hmi_s $HMI_S --argjson prio $PRIO \
    --argjson wake_reps $WAKE_REPS --argjson hmi_reps $HMI_REPS --argjson up_win_s $UP_WIN_S \
    --argjson cpu_pin $CPU --argjson period_us $PERIOD_US --argjson rt_kernel "$RT_KERNEL" \
    --argjson rtw "$(jlist "$RAW"/wake_rt*.status.json)" --argjson ctw "$(jlist "$RAW"/wake_ct*.json)" \
    --argjson perf1 "$(jf "$RAW/perf1.json")" --argjson perf2 "$(jf "$RAW/perf2.json")" \
    --argjson exch "$(jf "$RAW/exch.status.json")" --argjson exspeed "$(jf "$RAW/exch.speed.json")" \
    --argjson cycle "$(jf "$RAW/cycle.json")" \
    --argjson cg_rt "$(jf "$RAW/callgrind.rt.sum.json")" --argjson cg_pl "$(jf "$RAW/callgrind.plant.sum.json")" \
    --argjson cells "$(jlist "$RAW"/cell[0-9]/summary.json)" \
    --argjson cell_rcs "[$(cat "$RAW"/cell[0-9].rc 2>/dev/null | paste -sd, -)]" \
    --argjson cells_none "$(jlist "$RAW"/cell-none[0-9]/summary.json)" \
    --argjson cell_rss "$(cat "$RAW"/cell[0-9].maxrss 2>/dev/null | grep -E '^[0-9]+$' | sort -n | tail -1 | grep . || echo null)" \
    --argjson up "$(jf "$RAW/upload.json")" --argjson upctl "$(jf "$RAW/pressctl-upload.json")" \
    --argjson upctl_rss "$(cat "$RAW/pressctl.maxrss" 2>/dev/null | tail -1 | grep -E '^[0-9]+$' || echo null)" \
    --argjson upst "$(jf "$RAW/up.status.json")" --argjson table "$(jf "$RAW/table.json")" \
    --argjson prof "$(jf "$RAW/profile.json")" \
    --argjson ws0 "$(jlist "$RAW"/hmi_ws0_*.status.json)" --argjson ws20 "$(jlist "$RAW"/hmi_ws20_*.status.json)" \
    --argjson sub0 "$(jlist "$RAW"/hmi_sub0_*.status.json)" --argjson sub10 "$(jlist "$RAW"/hmi_sub10_*.status.json)" \
    --argjson wsload "$(jlist "$RAW"/hmi_ws20_*.load.json)" \
    --argjson subs_rss "$subs_vmhwm" \
    --argjson mem "$(cat "$RAW"/*.mem.json | jq -s '.')" \
    --argjson sec_open "$(jlist "$RAW"/sec_open_*.status.json)" \
    --argjson sec_on "$(jlist "$RAW"/sec_on_*.status.json)" \
    -f "$SRC/tests/bench/results.jq" >"$OUT/results.json"

jq -r -f "$SRC/tests/bench/table.jq" "$OUT/results.json" | tee "$OUT/table.md"
# Item 9 (issue 19), beside the table: answer latency with 10 PressState subscribers over none,
# lockstep (the top level, as before) and realtime ("realtime").
jq -n --argjson a "$(jf "$RAW/answer0.json")" --argjson b "$(jf "$RAW/answer10.json")" \
    --argjson ra "$(jf "$RAW/answer_rt0.json")" --argjson rb "$(jf "$RAW/answer_rt10.json")" \
    --argjson ha "$(jf "$RAW/answer0.hops.json")" --argjson hb "$(jf "$RAW/answer10.hops.json")" \
    --argjson hra "$(jf "$RAW/answer_rt0.hops.json")" --argjson hrb "$(jf "$RAW/answer_rt10.hops.json")" '
    def r(x; y): if (x // 0) > 0 and y != null then (y / x * 100 | round / 100) else null end;
    def cmp(a; b; ha; hb): {none: a, ten_subscribers: b, target: "ratio <= 2, every answer <= 50 ms",
     command_p50_ratio: r(a.command.p50_ms; b.command.p50_ms),
     command_p99_ratio: r(a.command.p99_ms; b.command.p99_ms),
     upload_p50_ratio: r(a.upload.p50_ms; b.upload.p50_ms),
     upload_p99_ratio: r(a.upload.p99_ms; b.upload.p99_ms),
     hops: {none: ha, ten_subscribers: hb}};
    cmp($a; $b; $ha; $hb) + {mode: "lockstep paced to real time", realtime: (cmp($ra; $rb; $hra; $hrb) + {mode: "realtime"})}' >"$OUT/answer.json" 2>/dev/null &&
    jq -r 'def line(m; x): "| answers (measured, \(m), stroking) | command p50/p99/max \(x.none.command.p50_ms)/\(x.none.command.p99_ms)/\(x.none.command.max_ms) ms -> \(x.ten_subscribers.command.p50_ms)/\(x.ten_subscribers.command.p99_ms)/\(x.ten_subscribers.command.max_ms) ms with 10 PressState subscribers (ratio \(x.command_p50_ratio)/\(x.command_p99_ratio)); upload p50/p99/max \(x.none.upload.p50_ms)/\(x.none.upload.p99_ms)/\(x.none.upload.max_ms) -> \(x.ten_subscribers.upload.p50_ms)/\(x.ten_subscribers.upload.p99_ms)/\(x.ten_subscribers.upload.max_ms) ms (ratio \(x.upload_p50_ratio)/\(x.upload_p99_ratio)); unanswered \(x.none.unanswered)/\(x.ten_subscribers.unanswered); target ratio <= 2, max <= 50 ms |";
        def hop(m; x): "| answer hops, max (measured, \(m), 0 -> 10 subscribers) | command: to the runtime \(x.hops.none.command.to_runtime.max_ms) -> \(x.hops.ten_subscribers.command.to_runtime.max_ms), in the runtime \(x.hops.none.command.runtime.max_ms) -> \(x.hops.ten_subscribers.command.runtime.max_ms), to the client \(x.hops.none.command.to_client.max_ms) -> \(x.hops.ten_subscribers.command.to_client.max_ms) ms; upload: \(x.hops.none.upload.to_runtime.max_ms) -> \(x.hops.ten_subscribers.upload.to_runtime.max_ms), \(x.hops.none.upload.runtime.max_ms) -> \(x.hops.ten_subscribers.upload.runtime.max_ms), \(x.hops.none.upload.to_client.max_ms) -> \(x.hops.ten_subscribers.upload.to_client.max_ms) ms |";
        line("lockstep paced to real time"; .), hop("lockstep paced"; .), line("realtime"; .realtime), hop("realtime"; .realtime)' \
        "$OUT/answer.json" | tee -a "$OUT/table.md"
log "results: $OUT/results.json (raw outputs in $RAW); $((SECONDS - T_START)) s"
exit 0
