# table.jq: the one table of `make bench` (markdown, readable in a terminal) from results.json.
def f(d): if . == null then "n/a" else (. * pow(10; d) | round / pow(10; d) | tostring) end;
def pct: if . == null then "n/a" else ((. * 1000 | round) / 10 | tostring) + " %" end;
def sgn: if . == null then "n/a" elif . >= 0 then "+" + pct else pct end;
def v(w): (.targets | map(select(.what == w)) | .[0].verdict // "");
def row(a; b; c; d; e; g; h): "| \(a) | \(b) | \(c) | \(d) | \(e) | \(g) | \(h) |";

. as $r
| .wakeup as $w | .exchange as $x | .cycle as $c | .hmi as $h
| [
  "| # | measure | press-runtime | reference | ratio | target | verdict |",
  "|---|---|---|---|---|---|---|",
  row("1"; "wake-up p50 (us)"; ($w.runtime.p50_us | f(0)); "cyclictest \($w.cyclictest.p50_us | f(0))"; ($w.ratio.p50 | f(2)); ""; ""),
  row("1"; "wake-up p99 (us)"; ($w.runtime.p99_us | f(0)); "cyclictest \($w.cyclictest.p99_us | f(0))"; ($w.ratio.p99 | f(2)); "ratio <= 1.2"; v("wake-up p99 ratio to cyclictest")),
  row("1"; "wake-up p99.9 (us)"; ($w.runtime.p999_us | f(0)); "cyclictest \($w.cyclictest.p999_us | f(0))"; ($w.ratio.p999 | f(2)); ""; ""),
  row("1"; "wake-up max (us)"; ($w.runtime.max_us | f(0)); "cyclictest \($w.cyclictest.max_us | f(0))"; ($w.ratio.max | f(2)); ""; ""),
  row("1"; "largest wake-up, all realtime sessions (us)"; "\($w.all_sessions.max_us | f(0)) (\($w.all_sessions.over_50ms) of \($w.all_sessions.sessions) sessions > 50 ms)"; "cyclictest \($w.all_sessions.cyclictest_max_us | f(0)) (\($w.all_sessions.cyclictest_over_50ms) of \($w.all_sessions.cyclictest_windows) windows)"; ""; ""; ""),
  row("1"; "cycles later than one period"; ($w.runtime.late_share | pct); "cyclictest \($w.cyclictest.late_share | pct)"; ($w.ratio.late_share | f(2)); ""; ""),
  row("2"; "exchange round trip p50 (us)"; ($x.runtime.p50_us | f(0)); "ddsperf \($x.ddsperf.rtt_p50_us | f(0))"; ($x.ratio.p50 | f(2)); "ratio <= 1.5"; v("exchange p50 ratio to ddsperf")),
  row("2"; "exchange round trip p99 (us)"; ($x.runtime.p99_us | f(0)); "ddsperf \($x.ddsperf.rtt_p99_us | f(0))"; ($x.ratio.p99 | f(2)); ""; ""),
  row("3"; "instructions per cycle (callgrind)"; ($c.instructions_per_cycle | f(0)); "plant_step \($c.plant_instructions_per_cycle | f(0))"; ""; ""; ""),
  row("3"; "rt_cycle us p50 / p99 (in-process)"; "\($c.bench_cycle.compute_p50_us | f(2)) / \($c.bench_cycle.compute_p99_us | f(2))"; "plant_step \($c.bench_cycle.plant_p50_us | f(2)) / \($c.bench_cycle.plant_p99_us | f(2))"; ""; "p99 < 20"; v("compute p99, bench_cycle in-process (us)")),
  row("3"; "compute p99 in press-runtime, realtime (us)"; ($c.runtime_compute_p99_us_realtime | f(1)); ""; ""; "< 20"; v("compute p99, press-runtime realtime (us)")),
  row("3"; "plant_step: one simulated 1 ms cycle p50 (us)"; ($r.plant.cycle_p50_us | f(2)); "issue 5"; ""; "< 10"; v("plant: one simulated 1 ms cycle, p50 (us)")),
  row("3"; "compile a 10,000-point table (ms)"; ($r.profile.compile_ms | f(2)); "parse \($r.profile.parse_ms | f(2)) ms, issue 3"; ""; "< 20"; v("profile: compile 10,000-point table (ms)")),
  row("3"; "cam_eval at one instant (ns)"; ($r.profile.cam_eval_ns | f(0)); "issue 3"; ""; "< 200"; v("profile: cam_eval (ns)")),
  row("4"; "lockstep over DDS, press-cell (x real time)"; ($r.sim_speed.over_dds_press_cell | f(1)); "press-cell --cpu none \($r.sim_speed.over_dds_press_cell_cpu_none | f(1)); lockstep session \($r.sim_speed.over_dds_lockstep_session | f(1))"; ""; ">= 20"; v("lockstep over DDS, press-cell (x real time)")),
  row("4"; "lockstep in-process, no DDS (x real time)"; ($r.sim_speed.in_process | f(0)); ""; ""; ">= 1000"; v("lockstep in-process (x real time)")),
  row("5"; "10,000-point upload to accepted (ms)"; ($r.upload.bench_upload.upload_ms | f(1)); "whole pressctl upload \($r.upload.pressctl_upload.wall_ms | f(0)) ms; prof_build of it \($r.upload.table.prof_build_ms | f(1)) ms"; ""; "<= 100"; v("upload accepted (ms), overruns idle / upload window")),
  row("5"; "overruns: idle / upload windows (sums over the pairs)"; "\($r.upload.bench_upload.idle_overruns // "n/a") / \($r.upload.bench_upload.upload_overruns // "n/a")"; "accepted: \($r.upload.bench_upload.accepted // "n/a")"; ""; "<= \($r.upload.overrun_allowance // "n/a") (idle rate)"; ""),
  row("6"; "p99 (us), 0 / 20 WebSocket clients"; "\($h.latency_p99_us.ws0 | f(0)) / \($h.latency_p99_us.ws20 | f(0))"; "compute p99 \($h.compute_p99_us.ws0 | f(1)) / \($h.compute_p99_us.ws20 | f(1))"; ($h.change.ws | sgn); "abs <= 10 %"; v("HMI: p99 change with 20 WebSocket clients")),
  row("6"; "p99 (us), 0 / 10 PressState subscribers"; "\($h.latency_p99_us.sub0 | f(0)) / \($h.latency_p99_us.sub10 | f(0))"; "compute p99 \($h.compute_p99_us.sub0 | f(1)) / \($h.compute_p99_us.sub10 | f(1))"; ($h.change.sub | sgn); "abs <= 10 %"; v("HMI: p99 change with 10 PressState subscribers"))
  ]
  + ($r.memory_vmhwm_kB | to_entries | map(row("7"; "peak RSS \(.key) (MB)"; (if .value == null then null else .value / 1024 end | f(1)); ""; ""; ""; "")))
  + [row("8"; "exchange p50 (us), DDS Security on / off"; "\($r.security.secure.p50_us | f(0)) / \($r.security.open.p50_us | f(0))"; "p99 \($r.security.secure.p99_us | f(0)) / \($r.security.open.p99_us | f(0)); windows \($r.security.windows_used.secure) / \($r.security.windows_used.open) of \($r.security.windows_used.of)"; ($r.security.ratio.p50 | f(2)); "ratio <= 1.6"; v("exchange p50 with DDS Security / without, lockstep"))]
  + ["",
     "Machine: \($r.machine.nproc) cores, \($r.machine.cpu), kernel \($r.machine.kernel) (\($r.machine.preempt)); commit \($r.machine.commit); \($r.machine.date)\(if $r.machine.quick then " (--quick)" else "" end)",
     "Runtime state in the wake-up windows: \($w.runtime_runs | map(if . == null then "none" else "\(.axis_state) (alarms \(.active_alarms))\(if .window_reset == false then ", not reset" else "" end)" end) | join("; ")); \($w.runtime_windows_used) of \($w.runtime_runs | length) in the medians",
     "HMI windows in the medians (stroking, statistics reset at the start): \($r.hmi.windows_used | "0 / 20 WebSocket clients \(.ws0) / \(.ws20), 0 / 10 subscribers \(.sub0) / \(.sub10), of \(.of) rounds")",
     "Reproduce: \($r.machine.command)"]
  + (if ($r.missing | length) > 0 then ["", "Not measured or approximated:"] + ($r.missing | map("- " + .)) else [] end)
| .[]
