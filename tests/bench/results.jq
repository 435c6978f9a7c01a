# results.jq: builds build/bench/results.json from the raw outputs press_bench.sh collected (its
# --argjson variables). Every figure keeps where it came from; a figure that could not be taken is
# null with the reason in "missing", and a target whose figure is null is "not measured", never met.

def mean: map(select(. != null)) | if length == 0 then null else add / length end;
# The median of the non-null values (mean of the middle two for an even count): one disturbed
# window on a shared machine moves it less than the mean.
def median: map(select(. != null)) | sort | length as $n
    | if $n == 0 then null elif $n % 2 == 1 then .[($n - 1) / 2] else (.[$n / 2 - 1] + .[$n / 2]) / 2 end;
def ratio(a; b): if a == null or b == null or b == 0 then null else a / b end;
def verdict(ok): if ok == null then "not measured" elif ok then "met" else "not met" end;
def cmp(x; f): if x == null then null else (x | f) end;

# The runtime's wake-up figures from one realtime session's RuntimeStatus. CycleStats carries
# p50, p99 and max only; the share of late cycles is overruns / cycles (an overrun counts every
# whole period missed, so a single very late wake-up counts more than once: an upper bound).
def rt_wake: if . == null or .stats == null then null else
    {cycles: .stats.cycles, p50_us: .stats.latency_p50_us, p99_us: .stats.latency_p99_us,
     p999_us: (.stats.latency_p999_us // null), max_us: .stats.latency_max_us,
     late_share: (if (.stats.wakeups // 0) > 0 then .stats.late_wakeups / .stats.wakeups
                  else null end),
     overruns: .stats.overruns, frames_lost: .stats.frames_lost,
     compute_p50_us: .stats.compute_p50_us, compute_p99_us: .stats.compute_p99_us,
     axis_state: .axis_state, homed: .homed, stroke_count: .stroke_count,
     active_alarms: .active_alarms, window_reset: (.window_reset // null)} end;
# The windows a median is taken over: of a stroking press whose statistics were reset at the
# window's start (the bench logs the others; they stay in the lists).
def used: map(select(. != null and .axis_state == "SynchronizedMotion" and .window_reset != false));
def agg(k): map(select(. != null) | .[k]) | median;
def wake_summary: {p50_us: agg("p50_us"), p99_us: agg("p99_us"), p999_us: agg("p999_us"),
                   max_us: (map(.max_us) | map(select(. != null)) | max),
                   late_share: agg("late_share")};

($rtw | map(rt_wake)) as $rtw
| $ctw
| ($rtw | used | wake_summary) as $rws
| ($ctw | map(select(. != null)) | wake_summary) as $cws
| ([$perf1, $perf2] | map(select(. != null))) as $perf
| {rtt_p50_us: ($perf | map(.rtt_p50_us) | mean), rtt_p99_us: ($perf | map(.rtt_p99_us) | mean)}
  as $dp
| {p50_us: ($exch.stats.exchange_p50_us // null), p99_us: ($exch.stats.exchange_p99_us // null)}
  as $ex
| ($ws0 | map(rt_wake)) as $w0 | ($ws20 | map(rt_wake)) as $w20
| ($sub0 | map(rt_wake)) as $s0 | ($sub10 | map(rt_wake)) as $s10
| def change(a; b): if a == null or b == null or a == 0 then null else (b - a) / a end;
  ($w0 | used | agg("p99_us")) as $w0p | ($w20 | used | agg("p99_us")) as $w20p
| ($s0 | used | agg("p99_us")) as $s0p | ($s10 | used | agg("p99_us")) as $s10p
| ($w0 | used | agg("compute_p99_us")) as $w0c | ($w20 | used | agg("compute_p99_us")) as $w20c
| ($s0 | used | agg("compute_p99_us")) as $s0c | ($s10 | used | agg("compute_p99_us")) as $s10c
| ($rtw + $w0 + $w20 + $s0 + $s10 + [$upst | rt_wake] | map(select(. != null and .max_us != null)))
  as $all_rt
| ($rtw | used | agg("compute_p99_us")) as $rt_compute_p99
| (if $cg_rt.instructions == null then null else $cg_rt.instructions / $cg_rt.cycles end) as $ipc_rt
| (if $cg_pl.instructions == null then null else $cg_pl.instructions / $cg_pl.cycles end) as $ipc_pl
| ($mem | map(to_entries) | add // [] | group_by(.key)
   | map({key: .[0].key, value: (map(.value) | map(select(. != null)) | max)}) | from_entries)
  as $rss
| {
  machine: {date: $date, nproc: $nproc, cpu: $cpu, kernel: $kernel, preempt: $preempt,
            commit: $commit, quick: ($quick == 1),
            command: "make bench   (or: ./build/bin/press-bench)"},
  settings: {period_us: $period_us, sched_fifo_priority: $prio, cpu: $cpu_pin,
             wake_window_s: $wake_s, wake_pairs: $wake_reps, hmi_window_s: $hmi_s,
             hmi_rounds: $hmi_reps, upload_window_s: $up_win_s,
             realtime_link_thresholds: (if $rt_kernel == 1 then "the config's (PREEMPT_RT kernel)"
                                        else "runtime --watchdog-cycles 50, plant --pd-loss-cycles 60 (no PREEMPT_RT, as press-cell)" end),
             aggregation: "median over the windows of each condition"},
  wakeup: {
    method: "A/B/A/B: press-runtime --mode realtime (with press-plant realtime) started, powered, homed and stroking, then reset-stats and one window of the stroking press, then cyclictest -m -p PRIO -i PERIOD -a CPU -h 20000 for the same time; quantiles are 1 us bin upper edges",
    runtime_runs: $rtw, cyclictest_runs: $ctw, runtime: $rws, cyclictest: $cws,
    runtime_windows_used: ($rtw | used | length),
    ratio: {p50: ratio($rws.p50_us; $cws.p50_us), p99: ratio($rws.p99_us; $cws.p99_us),
            p999: ratio($rws.p999_us; $cws.p999_us), max: ratio($rws.max_us; $cws.max_us),
            late_share: ratio($rws.late_share; $cws.late_share)},
    # Every realtime session of the run (wake-up, HMI, upload): the largest wake-up and how many
    # sessions saw one later than 50 ms (cyclictest: its windows).
    all_sessions: {sessions: ($all_rt | length), max_us: ($all_rt | map(.max_us) | max),
                   over_50ms: ($all_rt | map(select(.max_us > 50000)) | length),
                   cyclictest_windows: ($ctw | map(select(. != null)) | length),
                   cyclictest_max_us: ($ctw | map(select(. != null) | .max_us) | max),
                   cyclictest_over_50ms: ($ctw | map(select(. != null and .max_us > 50000)) | length)}},
  exchange: {
    method: "press-runtime's exchange statistic in lockstep (DriveOutputs written to the matching DriveInputs read, waitset on both sides) against ddsperf ping/pong -u (best effort, keep last 1), waitset, 80-byte samples, same loopback config; ddsperf's half round trip x 2, median of its per-second reports, mean of the runs before and after",
    runtime: $ex, ddsperf_runs: $perf, ddsperf: $dp,
    ratio: {p50: ratio($ex.p50_us; $dp.rtt_p50_us), p99: ratio($ex.p99_us; $dp.rtt_p99_us)},
    lockstep_session: $exspeed},
  cycle: {
    method: "bench_cycle: rt_cycle() (all phases) against plantsim in-process, no DDS, soft-motion continuous strokes; callgrind collects only inside the call over 2000 cycles",
    instructions_per_cycle: $ipc_rt, plant_instructions_per_cycle: $ipc_pl,
    bench_cycle: $cycle, runtime_compute_p99_us_realtime: $rt_compute_p99},
  sim_speed: {method: "press-cell --mode lockstep --strokes 10, three runs with its default placement (the exchange on one CPU) alternated with three --cpu none; median of each",
              over_dds_press_cell: ($cells | map(.sim_speed_factor? // null) | median),
              over_dds_press_cell_runs: ($cells | map(.sim_speed_factor? // null)), press_cell_rc: $cell_rcs,
              over_dds_press_cell_cpu_none: ($cells_none | map(.sim_speed_factor? // null) | median),
              over_dds_press_cell_cpu_none_runs: ($cells_none | map(.sim_speed_factor? // null)),
              press_cell_summaries: $cells, over_dds_lockstep_session: ($exspeed.sim_speed_factor // null),
              in_process: ($cycle.sim_speed_factor // null)},
  upload: {points: 10000, table: $table, bench_upload: $up, pressctl_upload: $upctl,
           runtime_state: ($upst.axis_state // null),
           # Overruns come at a background rate on this machine. The upload window (same length
           # as the idle one) is said to cause none while its count stays within what the idle
           # count explains: idle + 2 sqrt(idle) + 1 (Poisson, about 2 sigma).
           overrun_allowance: (if $up.idle_overruns == null then null
                               else ($up.idle_overruns + 2 * ($up.idle_overruns | sqrt) + 1 | floor) end)},
  profile: $prof,
  plant: {cycle_p50_us: ($cycle.plant_p50_us // null), cycle_p99_us: ($cycle.plant_p99_us // null),
          instructions_per_cycle: $ipc_pl},
  hmi: {method: "one realtime session per round (stroking, bridge up), four windows in it (0 / 20 WebSocket clients, 0 / 10 PressState subscribers; loaded first in every other round), each begun with reset-stats once its load is connected; median over the rounds",
        windows_used: {ws0: ($w0 | used | length), ws20: ($w20 | used | length),
                       sub0: ($s0 | used | length), sub10: ($s10 | used | length),
                       of: ($w0 | length)},
        ws0: $w0, ws20: $w20, ws_load: $wsload, sub0: $s0, sub10: $s10,
        latency_p99_us: {ws0: $w0p, ws20: $w20p, sub0: $s0p, sub10: $s10p},
        compute_p99_us: {ws0: $w0c, ws20: $w20c, sub0: $s0c, sub10: $s10c},
        change: {ws: change($w0p; $w20p), sub: change($s0p; $s10p),
                 ws_compute: change($w0c; $w20c), sub_compute: change($s0c; $s10c)}},
  security: (($sec_open | used | map(.stats.exchange_p50_us) | median) as $so50
    | ($sec_on | used | map(.stats.exchange_p50_us) | median) as $ss50
    | ($sec_open | used | map(.stats.exchange_p99_us) | median) as $so99
    | ($sec_on | used | map(.stats.exchange_p99_us) | median) as $ss99
    | {method: "press-runtime's exchange statistic in lockstep (DriveOutputs written to the matching DriveInputs read), sessions with DDS Security (make pki; plant, runtime and the client under their roles; governance: discovery and liveliness encrypted, the process data signed, one layer) alternated with open ones in this run, each a window begun with reset-stats on the stroking press; medians over the windows",
       windows_used: {open: ($sec_open | used | length), secure: ($sec_on | used | length),
                      of: ($sec_open | length)},
       open: {p50_us: $so50, p99_us: $so99}, secure: {p50_us: $ss50, p99_us: $ss99},
       ratio: {p50: ratio($ss50; $so50), p99: ratio($ss99; $so99)},
       open_runs: ($sec_open | map(.stats // null)), secure_runs: ($sec_on | map(.stats // null))}),
  memory_vmhwm_kB: ($rss + {"press-cell": $cell_rss, "pressctl upload": $upctl_rss,
                            "bench_sub (each)": $subs_rss, "bench_upload": ($up.vmhwm_kB // null),
                            "bench_cycle": ($cycle.vmhwm_kB // null)}),
  missing: [
    (if $rws.p999_us == null then "press-runtime wake-up p99.9: no latency_p999_us in the realtime sessions' RuntimeStatus" else empty end),
    (if $rws.p50_us == null then "press-runtime wake-up: no RuntimeStatus from the realtime sessions" else empty end),
    (if $ex.p50_us == null then "exchange: no RuntimeStatus from the lockstep session" else empty end),
    (if $ipc_rt == null then "callgrind: no instruction total" else empty end),
    (if ($sec_on | used | length) == 0 or ($sec_open | used | length) == 0 then "security: no stroking open and secure lockstep windows (see raw/sec_*)" else empty end),
    (if ($cells | map(.sim_speed_factor? // null) | median) == null then "press-cell lockstep summaries: no sim_speed_factor (exit codes \($cell_rcs))" else empty end),
    (if ($up.accepted // null) == null then "upload: bench_upload gave no result" else empty end)
  ]
}
| . as $r
| .targets = [
    {what: "wake-up p99 ratio to cyclictest", value: $r.wakeup.ratio.p99, target: "<= 1.2",
     verdict: verdict(cmp($r.wakeup.ratio.p99; . <= 1.2))},
    {what: "exchange p50 ratio to ddsperf", value: $r.exchange.ratio.p50, target: "<= 1.5",
     verdict: verdict(cmp($r.exchange.ratio.p50; . <= 1.5))},
    {what: "exchange p50 with DDS Security / without, lockstep", value: $r.security.ratio.p50,
     target: "<= 1.6", verdict: verdict(cmp($r.security.ratio.p50; . <= 1.6))},
    {what: "compute p99, press-runtime realtime (us)", value: $rt_compute_p99, target: "< 20",
     verdict: verdict(cmp($rt_compute_p99; . < 20))},
    {what: "compute p99, bench_cycle in-process (us)", value: ($cycle.compute_p99_us // null),
     target: "< 20", verdict: verdict(cmp($cycle.compute_p99_us // null; . < 20))},
    {what: "lockstep over DDS, press-cell (x real time)", value: $r.sim_speed.over_dds_press_cell,
     target: ">= 20", verdict: verdict(cmp($r.sim_speed.over_dds_press_cell; . >= 20))},
    {what: "lockstep in-process (x real time)", value: $r.sim_speed.in_process, target: ">= 1000",
     verdict: verdict(cmp($r.sim_speed.in_process; . >= 1000))},
    {what: "upload accepted (ms), overruns idle / upload window",
     value: ($up.upload_ms // null), target: "<= 100, overruns within the idle rate",
     verdict: verdict(if ($up.accepted // null) == null then null
                      else ($up.accepted and $up.upload_ms <= 100
                            and $up.upload_overruns <= $r.upload.overrun_allowance) end)},
    {what: "plant: one simulated 1 ms cycle, p50 (us)", value: $r.plant.cycle_p50_us, target: "< 10",
     verdict: verdict(cmp($r.plant.cycle_p50_us; . < 10))},
    {what: "profile: compile 10,000-point table (ms)", value: ($prof.compile_ms // null),
     target: "< 20", verdict: verdict(cmp($prof.compile_ms // null; . < 20))},
    {what: "profile: cam_eval (ns)", value: ($prof.cam_eval_ns // null), target: "< 200",
     verdict: verdict(cmp($prof.cam_eval_ns // null; . < 200))},
    {what: "HMI: p99 change with 20 WebSocket clients", value: $r.hmi.change.ws, target: "|change| <= 10 %",
     verdict: verdict(cmp($r.hmi.change.ws; fabs <= 0.10))},
    {what: "HMI: p99 change with 10 PressState subscribers", value: $r.hmi.change.sub,
     target: "|change| <= 10 %", verdict: verdict(cmp($r.hmi.change.sub; fabs <= 0.10))}
  ]
