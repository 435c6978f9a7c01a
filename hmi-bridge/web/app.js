// The servo press HMI page. Live data comes from the bridge's WebSocket (/ws: JSON snapshots
// with the newest PressState, RuntimeStatus, alarms, profile status and the trace points since
// the last snapshot); commands and uploads go to /api/command and /api/profile. SI units arrive;
// this page converts to mm, kN and s for people. It reconnects by itself when the bridge goes
// away (backoff up to 2 s).
//
// Several presses on one bridge (press-hmi-bridge --press A --press B): a selector above the
// panels shows every press with its axis state and active alarms; everything else on the page
// is the selected press's (?press=ID in the page's address, default the bridge's first press).
// Selecting another press asks the bridge over the open WebSocket ({"op": "select"}), clears the
// plots and readouts, and fills them from that press's trace (the bridge's ring first, the last
// ~5 s, then every point); commands and uploads go to the selected press only (?press=ID).
'use strict';

const WINDOW_S = 10;          // time plots show the last 10 s
const BIN_MM = 1;             // tonnage monitor: force signature in 1 mm bins of ram height
const STROKE_MM_DEFAULT = 200;

const $ = (id) => document.getElementById(id);
// Fixed decimals; a value that rounds to zero is "0.000", never "-0.000".
const fmt = (v, d = 1) => {
  if (v === null || v === undefined || !Number.isFinite(v)) return '-';
  const t = v.toFixed(d);
  return Number(t) === 0 ? t.replace('-', '') : t;
};

// ---- plots ------------------------------------------------------------------------------------

const series = { t: [], hCmd: [], hAct: [], tauFf: [], tauAct: [] };
let lastCycle = -1;
let plotHeight, plotTorque, plotTonnage;
let capacity = null;           // /api/capacity
let bins = [];                 // tonnage x: bin centres in mm
let envelope = [], capCurve = [], workpiece = [];
let forceNow = [], forcePrev = [], forceEst = [];
let lastPhase = null;
let traceLost = 0;
let lastPeak = null;           // last stroke's peak measured force: {kN, capKN, hMm}

function plotWidth(el) { return Math.max(300, el.clientWidth - 10); }

// The command/feedforward (first series) is drawn dashed and wider, so that the actual on top
// of it stays visible where both agree.
function makeTimePlot(el, labels, colors) {
  return new uPlot({
    width: plotWidth(el), height: 220,
    scales: { x: { time: false } },
    axes: [{ label: 's' }, {}],
    series: [{ label: 't (s)' }, ...labels.map((l, i) => ({ label: l, stroke: colors[i], width: i ? 1.5 : 3, dash: i ? undefined : [8, 4] }))],
    legend: { live: false },
  }, [[], ...labels.map(() => [])], el);
}

// Without uPlot (hmi-bridge/web/node_modules not installed) the panels and buttons still work.
const noPlot = { setData() {}, setSize() {}, height: 0 };

function initPlots() {
  if (typeof uPlot === 'undefined') {
    plotHeight = plotTorque = plotTonnage = noPlot;
    for (const id of ['plot-height', 'plot-torque', 'plot-tonnage'])
      $(id).textContent = 'plots unavailable: uPlot is not installed (run .ci/install-deps)';
    return;
  }
  plotHeight = makeTimePlot($('plot-height'), ['command (mm)', 'actual (mm)'], ['#2563eb', '#dc2626']);
  plotTorque = makeTimePlot($('plot-torque'), ['feedforward (Nm)', 'actual (Nm)'], ['#059669', '#d97706']);
  setupBins(STROKE_MM_DEFAULT);
  plotTonnage = new uPlot({
    width: plotWidth($('plot-tonnage')), height: 260,
    scales: { x: { time: false }, y: { range: (u, min, max) => [0, Math.max(100, max * 1.05)] } },
    axes: [{ label: 'ram height (mm)' }, { label: 'kN' }],
    series: [
      { label: 'h (mm)' },
      { label: 'envelope (kN)', stroke: '#111', width: 2, dash: [6, 4] },
      { label: 'motor capacity (kN)', stroke: '#9ca3af', width: 1 },
      { label: 'config workpiece (kN)', stroke: '#a78bfa', width: 1 },
      { label: 'this stroke (kN)', stroke: '#dc2626', width: 2, spanGaps: false },
      { label: 'last stroke (kN)', stroke: '#f59e0b', width: 1.5 },
      { label: 'expected (kN)', stroke: '#2563eb', width: 1, dash: [2, 3] },
    ],
    legend: { live: false },
  }, tonnageData(), $('plot-tonnage'));
  window.addEventListener('resize', () => {
    for (const [p, id] of [[plotHeight, 'plot-height'], [plotTorque, 'plot-torque'], [plotTonnage, 'plot-tonnage']])
      p.setSize({ width: plotWidth($(id)), height: p.height });
  });
}

function setupBins(strokeMm) {
  bins = [];
  for (let h = BIN_MM / 2; h < strokeMm; h += BIN_MM) bins.push(h);
  forceNow = bins.map(() => null);
  forcePrev = bins.map(() => null);
  forceEst = bins.map(() => null);
  envelope = bins.map(() => null);
  capCurve = bins.map(() => null);
  workpiece = bins.map(() => null);
}

// Linear interpolation in rows [[x, y], ...] sorted by x ascending.
function interp(rows, x) {
  if (!rows.length || x < rows[0][0] || x > rows[rows.length - 1][0]) return null;
  for (let i = 1; i < rows.length; i++) {
    if (x <= rows[i][0]) {
      const [x0, y0] = rows[i - 1], [x1, y1] = rows[i];
      if (y0 === null || y1 === null) return null;
      return x1 === x0 ? y1 : y0 + (y1 - y0) * (x - x0) / (x1 - x0);
    }
  }
  return null;
}

function applyCapacity(c) {
  capacity = c;
  setupBins(c.stroke_m * 1000);
  const env = c.points.map(([h, , e]) => [h * 1000, e / 1000]).sort((a, b) => a[0] - b[0]);
  // The torque capacity is infinite at the dead centres: clip at 1.5x the rated force for display.
  const clip = 1.5 * c.nominal_force_N / 1000;
  const cap = c.points.map(([h, k]) => [h * 1000, k === null ? clip : Math.min(clip, k / 1000)]).sort((a, b) => a[0] - b[0]);
  const wp = c.workpiece.map(([h, f]) => [h * 1000, f / 1000]).sort((a, b) => a[0] - b[0]);
  envelope = bins.map((h) => interp(env, h));
  capCurve = bins.map((h) => interp(cap, h));
  workpiece = bins.map((h) => interp(wp, h));
  $('tonnage-note').textContent = `${c.press}: rated ${fmt(c.nominal_force_N / 1000, 0)} kN; ` +
    `trip above ${fmt(c.tonnage_limit_ratio * 100, 0)} % of the envelope`;
  $('config-path').textContent = c.config;
  plotTonnage.setData(tonnageData());
}

function tonnageData() {
  return [bins, envelope, capCurve, workpiece, forceNow, forcePrev, forceEst];
}

// rows: [cycle, t_s, h_cmd_m, h_act_m, tau_ff_Nm, tau_act_Nm, force_est_N, force_act_N, force_h_m]
const bin = (hM) => Math.min(bins.length - 1, Math.max(0, Math.floor(hM * 1000 / BIN_MM)));
function addTrace(rows, phase, lost) {
  // Points the bridge's ring overwrote before this page read them: break the lines there
  // instead of drawing a straight segment across the gap.
  if (lost > 0 && series.t.length) {
    traceLost += lost;
    series.t.push(series.t[series.t.length - 1] + 1e-6);
    for (const k of ['hCmd', 'hAct', 'tauFf', 'tauAct']) series[k].push(null);
  }
  for (const r of rows) {
    if (r[0] <= lastCycle) {
      if (lastCycle - r[0] > 1000) resetSeries(); // the runtime restarted
      else continue;
    }
    lastCycle = r[0];
    series.t.push(r[1]);
    series.hCmd.push(r[2] === null ? null : r[2] * 1000);
    series.hAct.push(r[3] === null ? null : r[3] * 1000);
    series.tauFf.push(r[4]);
    series.tauAct.push(r[5]);
    // Measured force at the height of its own PlantTruth sample; expected force at the
    // runtime's ram height. Peak per 1 mm bin over the stroke.
    if (bins.length && r[7] !== null && r[8] !== null) {
      const i = bin(r[8]);
      forceNow[i] = Math.max(forceNow[i] ?? 0, r[7] / 1000);
    }
    if (bins.length && r[6] !== null && r[3] !== null) {
      const i = bin(r[3]);
      forceEst[i] = Math.max(forceEst[i] ?? 0, r[6] / 1000);
    }
  }
  // A new stroke (phase wrapped): this stroke's signature becomes the last one.
  if (phase !== null && lastPhase !== null && phase < lastPhase - 0.5) {
    forcePrev = forceNow;
    forceNow = bins.map(() => null);
    lastPeak = strokePeak(forcePrev);
  }
  lastPhase = phase;
  const tEnd = series.t.length ? series.t[series.t.length - 1] : 0;
  let cut = 0;
  while (cut < series.t.length && series.t[cut] < tEnd - WINDOW_S) cut++;
  if (cut > 0) for (const k of Object.keys(series)) series[k].splice(0, cut);
}

// The peak of a stroke's measured force signature, and the envelope (capacity, at most the rated
// force) at the height of that peak.
function strokePeak(sig) {
  let i = -1;
  for (let k = 0; k < sig.length; k++) if (sig[k] !== null && (i < 0 || sig[k] > sig[i])) i = k;
  if (i < 0) return null;
  return { kN: sig[i], capKN: envelope[i], hMm: bins[i] };
}

function resetSeries() {
  for (const k of Object.keys(series)) series[k].length = 0;
  lastCycle = -1;
}

// Everything on the page that belongs to one press, cleared when another press is selected.
function resetPress() {
  resetSeries();
  forceNow = bins.map(() => null);
  forcePrev = bins.map(() => null);
  forceEst = bins.map(() => null);
  lastPhase = null;
  lastPeak = null;
  traceLost = 0;
  strokeTimes.length = 0;
  storedShown = null;
  alarmsShown = '';
  lastMsg = null;
  for (const id of ['ram-height', 'following-error', 'crank-angle', 'crank-speed', 'crank-spm', 'motor-torque',
    'force-measured', 'peak-force', 'axis-state', 'drive-state', 'homed', 'stroke-count', 'strokes-remaining',
    'spm', 'spm-measured', 'active-profile', 'queued-profile', 'cycle-p99']) $(id).textContent = '-';
  $('axis-state').dataset.state = '';
  $('alarms').replaceChildren();
  $('cmd-result').textContent = '-';
  $('upload-result').textContent = '-';
  redraw();
}

let drawPending = false;
function redraw() {
  if (drawPending) return;
  drawPending = true;
  requestAnimationFrame(() => {
    drawPending = false;
    plotHeight.setData([series.t, series.hCmd, series.hAct]);
    plotTorque.setData([series.t, series.tauFf, series.tauAct]);
    plotTonnage.setData(tonnageData());
  });
}

// ---- state panels ----------------------------------------------------------------------------

const strokeTimes = []; // [runtime time s, stroke_count] for the measured rate

function showState(m) {
  const s = m.state, st = m.status;
  const alive = st && m.status_age_s !== null && m.status_age_s < 1.0;
  setBadge($('runtime-state'), alive ? 'runtime live' : (st ? 'runtime silent' : 'no runtime'), alive ? 'ok' : 'bad');
  if (s) {
    $('ram-height').textContent = fmt(s.ram_height_act_m * 1000, 2);
    $('following-error').textContent = fmt(s.following_error_m * 1000, 3);
    // Crank angle from TDC in [0, 360) deg; speed in rad/s and as strokes per minute
    // (one crank turn is one stroke: spm = omega * 60 / (2 pi)).
    const deg = s.crank_angle_act_rad * 180 / Math.PI;
    $('crank-angle').textContent = fmt(((deg % 360) + 360) % 360, 1);
    $('crank-speed').textContent = fmt(s.crank_speed_act_rad_s, 2);
    $('crank-spm').textContent = fmt(s.crank_speed_act_rad_s * 60 / (2 * Math.PI), 1);
    $('motor-torque').textContent = fmt(s.motor_torque_act_Nm, 1);
  }
  // Forming force measured at the plant (PlantTruth), kN.
  $('force-measured').textContent = m.forming_force_N === null ? '-' : fmt(m.forming_force_N / 1000, 1);
  $('peak-force').textContent = lastPeak === null ? '-' :
    `${fmt(lastPeak.kN, 1)} kN of ${fmt(lastPeak.capKN, 0)} kN capacity at ${fmt(lastPeak.hMm, 0)} mm` +
    (lastPeak.capKN ? ` (${fmt(100 * lastPeak.kN / lastPeak.capKN, 0)} %)` : '');
  $('trace-lost').textContent = String(traceLost);
  if (st) {
    $('axis-state').textContent = st.axis_state;
    $('axis-state').dataset.state = st.axis_state;
    $('drive-state').textContent = st.drive_state;
    $('homed').textContent = st.homed ? 'yes' : 'no';
    // The header says how the cell keeps time (e.g. lockstep paced to real time on a kernel
    // without PREEMPT_RT), from RuntimeStatus.timing; the bare mode where the runtime gives none.
    $('mode').textContent = st.timing || st.mode || '-';
    $('stroke-count').textContent = String(st.stroke_count);
    $('strokes-remaining').textContent = st.continuous ? 'continuous' : String(st.strokes_remaining);
    $('spm').textContent = fmt(st.spm, 1);
    $('active-profile').textContent = st.active_profile || '-';
    $('queued-profile').textContent = st.queued_profile || '-';
    // Wake-up latency in realtime mode; in lockstep there is no clock, so the compute time.
    const rt = st.mode === 'realtime';
    $('cycle-p99-label').textContent = rt ? 'Wake-up latency p99' : 'Cycle compute p99';
    $('cycle-p99').textContent = fmt(rt ? st.stats.latency_p99_us : st.stats.compute_p99_us, 0);
    if (s) measureSpm(st.stroke_count, s.time_s);
    showStored(st.stored_profiles);
    $('alarm-count').textContent = `${st.active_alarms.length} active`;
    setBadge($('alarm-count'), `${st.active_alarms.length} active`, st.active_alarms.length ? 'bad' : 'ok');
  } else if (s) {
    $('axis-state').textContent = s.axis_state;
    $('axis-state').dataset.state = s.axis_state;
    $('stroke-count').textContent = String(s.stroke_count);
  }
  showAlarms(m.alarms, st ? st.active_alarms : []);
}

// Strokes per minute over the last minute of the runtime's own time (lockstep runs faster than
// the wall clock), from the times the counter changed; the first change only starts the clock.
function measureSpm(count, tS) {
  const last = strokeTimes[strokeTimes.length - 1];
  if (last && (count < last[1] || tS < last[0])) strokeTimes.length = 0; // runtime restarted
  if (!strokeTimes.length || strokeTimes[strokeTimes.length - 1][1] !== count) strokeTimes.push([tS, count]);
  while (strokeTimes.length > 2 && tS - strokeTimes[0][0] > 60) strokeTimes.shift();
  if (strokeTimes.length >= 3) {
    const [t0, c0] = strokeTimes[1], [t1, c1] = strokeTimes[strokeTimes.length - 1];
    $('spm-measured').textContent = c1 > c0 && t1 > t0 ? fmt((c1 - c0) * 60 / (t1 - t0), 1) : '-';
  }
}

let storedShown = null;
function showStored(csv) {
  if (csv === storedShown) return;
  storedShown = csv;
  const sel = $('stored-profiles');
  const keep = sel.value;
  // A list cut by the runtime ends in "..." (the whole list is on DDS ProfileList): not a name.
  sel.replaceChildren(...(csv ? csv.split(',') : []).filter((n) => n && n !== '...')
    .map((n) => new Option(n, n)));
  if (keep) sel.value = keep;
}

let alarmsShown = '';
function showAlarms(a, activeCodes) {
  // Re-rendered when an event arrives or the runtime's set of active codes changes.
  const key = a ? `${a.events}/${activeCodes.join(',')}` : '';
  if (!a || key === alarmsShown) return;
  alarmsShown = key;
  const ul = $('alarms');
  ul.replaceChildren(...a.recent.slice().reverse().map((e) => {
    const li = document.createElement('li');
    const still = e.active && activeCodes.includes(e.code);
    li.className = still ? 'active' : (e.active ? '' : 'cleared');
    li.dataset.code = String(e.code);
    // Info events are notices, not alarms that were raised and cleared.
    const what = e.severity === 'info' ? 'INFO' : (e.active ? 'RAISED' : 'cleared');
    li.textContent = `${what} ${e.severity === 'info' ? '' : e.severity + ' '}${e.code}: ${e.message}`;
    return li;
  }));
}

function setBadge(el, text, cls) {
  el.textContent = text;
  el.className = `badge ${cls || ''}`;
}

// ---- stale data ------------------------------------------------------------------------------

// Every value is marked stale (greyed, with its age) when the newest WebSocket frame or the
// runtime's status in it is older than STALE_S, and the header says which link is down: the
// bridge's (no frames: the WebSocket is closed or silent) or the runtime's (frames arrive but
// the RuntimeStatus in them is old: the runtime or its DDS link is gone).
const STALE_S = 1.0;
let lastMsgAt = 0, lastMsg = null, wsOpen = false;

function updateStale() {
  const now = performance.now();
  const wsAge = lastMsgAt ? (now - lastMsgAt) / 1000 : Infinity;
  const st = lastMsg && lastMsg.status_age_s !== null && lastMsg.status_age_s !== undefined ? lastMsg.status_age_s : Infinity;
  const rtAge = st + (Number.isFinite(wsAge) ? wsAge : 0);
  let down = null, age = Infinity;
  if (!wsOpen || wsAge > STALE_S) { down = 'bridge link down'; age = wsAge; }
  else if (rtAge > STALE_S) { down = 'runtime link down'; age = rtAge; }
  const ageText = Number.isFinite(age) ? `${fmt(age, 1)} s old` : 'never received';
  $('main').classList.toggle('stale', down !== null);
  for (const el of document.querySelectorAll('.value')) el.dataset.age = down ? ageText : '';
  setBadge($('link-state'), down ? `${down}: values ${ageText}` : 'links up', down ? 'bad' : 'ok');
  $('link-state').dataset.down = down || '';
  $('frame-age').textContent = Number.isFinite(wsAge) ? fmt(wsAge, 2) : '-';
  $('status-age').textContent = Number.isFinite(rtAge) ? fmt(rtAge, 2) : '-';
  // Without the bridge nothing is known about the runtime: never "runtime live" then.
  if (down === 'bridge link down') setBadge($('runtime-state'), 'runtime unknown', 'bad');
}
setInterval(updateStale, 250);

// ---- WebSocket with reconnect -------------------------------------------------------------------

let ws = null, backoffMs = 250, hello = null;

// ---- the selected press ------------------------------------------------------------------------
// null until the bridge's hello names its default; the page's ?press=ID asks for one.
let selectedPress = new URLSearchParams(location.search).get('press') || null;
const pressQuery = () => (selectedPress ? `press=${encodeURIComponent(selectedPress)}` : '');
const withPress = (url) => { const q = pressQuery(); return q ? `${url}${url.includes('?') ? '&' : '?'}${q}` : url; };

// The selector: one button per press with its axis state, stroke count and active alarms;
// hidden when the bridge serves one press.
let pressesShown = '';
function showPresses(list) {
  const nav = $('press-select');
  if (!list || list.length < 2) { nav.hidden = true; return; }
  nav.hidden = false;
  const key = JSON.stringify([selectedPress, list.map((p) => [p.press_id, p.axis_state, p.active_alarms, p.stroke_count])]);
  if (key === pressesShown) return;
  pressesShown = key;
  nav.replaceChildren(...list.map((p) => {
    const b = document.createElement('button');
    b.type = 'button';
    b.dataset.press = p.press_id;
    b.dataset.testid = `press-${p.press_id}`;
    b.dataset.state = p.axis_state || '';
    b.dataset.alarms = String(p.active_alarms || 0);
    b.className = p.press_id === selectedPress ? 'selected' : '';
    const name = document.createElement('span');
    name.className = 'press-name';
    name.textContent = p.press_id;
    const axis = document.createElement('span');
    axis.className = 'press-axis';
    axis.textContent = p.axis_state ? `${p.axis_state}, ${p.stroke_count} strokes` : 'no runtime';
    b.append(name, axis);
    if (p.active_alarms > 0) {
      const al = document.createElement('span');
      al.className = 'press-alarm';
      al.title = `${p.active_alarms} active alarm(s)`;
      al.textContent = `\u26a0 ${p.active_alarms}`;
      b.append(al);
    }
    b.addEventListener('click', () => selectPress(p.press_id));
    return b;
  }));
}

function selectPress(id) {
  if (id === selectedPress) return;
  if (ws && ws.readyState === WebSocket.OPEN) ws.send(JSON.stringify({ op: 'select', press: id }));
}

// The bridge's answer to a select (or the hello): from now on this page shows press `id`.
function pressSelected(id) {
  const changed = id !== selectedPress;
  selectedPress = id;
  $('press-id').textContent = id;
  document.title = `Servo press ${id}`;
  // The address names the press where there is a choice (a reload shows the same press).
  const several = hello && hello.presses && hello.presses.length > 1;
  const u = new URL(location.href);
  if (u.searchParams.get('press') !== id && (several || u.searchParams.has('press'))) {
    u.searchParams.set('press', id);
    history.replaceState(null, '', u);
  }
  if (changed) resetPress();
  pressesShown = '';
}

// ---- login (the bridge's --auth-tokens) ---------------------------------------------------------
// The token comes with the page's address (?token=... or #token=...), is kept for this tab and
// sent with every API call and the WebSocket. A viewer's page has no command buttons (the bridge
// refuses its POSTs anyway).
const token = (() => {
  const q = new URLSearchParams(location.search).get('token') ||
            new URLSearchParams(location.hash.replace(/^#/, '')).get('token');
  try {
    if (q) sessionStorage.setItem('press-token', q);
    return q || sessionStorage.getItem('press-token') || '';
  } catch { return q || ''; }
})();
const authHeaders = () => (token ? { Authorization: `Bearer ${token}` } : {});

async function loadRole() {
  try {
    const r = await fetch(withPress('/api/status'), { headers: authHeaders() });
    const j = await r.json();
    const role = r.ok ? j.role : 'none';
    document.body.dataset.role = role;
    const acts = role === 'operator';
    for (const id of ['control-panel']) $(id).hidden = !acts;
    for (const id of ['btn-select', 'btn-upload', 'profile-file', 'profile-text']) $(id).hidden = !acts;
    if (!r.ok) setBadge($('conn-state'), `login required (${r.status})`, 'bad');
  } catch { /* retried on the next hello */ }
}

function connect() {
  const q = [pressQuery(), token ? `token=${encodeURIComponent(token)}` : ''].filter((x) => x).join('&');
  const url = `${location.protocol === 'https:' ? 'wss' : 'ws'}://${location.host}/ws${q ? `?${q}` : ''}`;
  ws = new WebSocket(url);
  let opened = false;
  ws.onopen = () => { opened = true; backoffMs = 250; wsOpen = true; setBadge($('conn-state'), 'connected', 'ok'); };
  ws.onmessage = (ev) => {
    const m = JSON.parse(ev.data);
    lastMsgAt = performance.now();
    if (m.type === 'hello') {
      hello = m;
      pressSelected(m.press_id);
      if (!capacity) loadCapacity();
      loadRole();
    } else if (m.type === 'selected') {
      pressSelected(m.press_id);
    } else if (m.type === 'state') {
      showPresses(m.presses);
      // A frame of the press shown before the select was answered.
      if (m.press_id && m.press_id !== selectedPress) return;
      lastMsg = m;
      addTrace(m.trace || [], m.state ? m.state.stroke_phase : null, m.trace_lost || 0);
      showState(m);
      updateStale();
      redraw();
    }
  };
  ws.onclose = async (ev) => {
    wsOpen = false;
    updateStale();
    setBadge($('conn-state'), ev.reason ? `reconnecting (${ev.reason})` : 'reconnecting', 'bad');
    // A handshake refused for ?press=ID of a press the bridge does not serve (404): its default.
    if (!opened && selectedPress) {
      try {
        const r = await fetch(withPress('/api/status'), { headers: authHeaders() });
        if (r.status === 404) {
          setBadge($('conn-state'), `press ${selectedPress} is not served by this bridge`, 'bad');
          selectedPress = null;
        }
      } catch { /* the bridge is away: retried */ }
    }
    setTimeout(connect, backoffMs);
    backoffMs = Math.min(2000, backoffMs * 2);
  };
}

async function loadCapacity() {
  try {
    const r = await fetch('/api/capacity', { headers: authHeaders() });
    if (r.ok) applyCapacity(await r.json());
  } catch { /* retried on the next hello */ }
}

// ---- commands and uploads -----------------------------------------------------------------------

async function post(url, body) {
  try {
    const r = await fetch(url, { method: 'POST', headers: { 'Content-Type': 'application/json', ...authHeaders() }, body });
    let j = null;
    try { j = await r.json(); } catch { /* not JSON */ }
    return { status: r.status, json: j };
  } catch (e) {
    return { status: 0, json: { error: `bridge unreachable: ${e.message}` } };
  }
}

async function command(name, extra = {}) {
  const out = $('cmd-result');
  out.textContent = `${name}: sent`;
  out.className = 'result';
  const press = selectedPress;
  const r = await post(withPress('/api/command'), JSON.stringify({ command: name, ...extra }));
  if (press !== selectedPress) return; // the answer of a press no longer shown
  const j = r.json || {};
  if (r.status === 200) {
    // The bridge waits for the state the command leads to and says whether it was reached.
    if (j.state_reached === false) {
      out.textContent = `${name}: accepted, but ${j.state_reason}`;
      out.className = 'result bad';
    } else {
      out.textContent = j.state_reached ? `${name}: accepted, ${j.state_target} reached` : `${name}: accepted (${j.axis_state})`;
      out.className = 'result ok';
    }
  } else if (j.accepted === false) {
    out.textContent = `${name}: refused: ${j.reason}`;
    out.className = 'result bad';
  } else {
    out.textContent = `${name}: error ${r.status}: ${j.error || 'no answer'}`;
    out.className = 'result bad';
  }
  out.dataset.status = String(r.status);
}

function wireButtons() {
  for (const b of document.querySelectorAll('button[data-command]')) {
    b.addEventListener('click', () => {
      const c = b.dataset.command;
      if (c === 'start') {
        const cont = $('continuous').checked;
        const n = Number($('strokes').value);
        command(c, cont ? { continuous: true } : { strokes: Number.isInteger(n) && n >= 0 ? n : 1 });
      } else command(c);
    });
  }
  $('btn-select').addEventListener('click', () => {
    const n = $('stored-profiles').value;
    if (n) command('select', { name: n });
  });
  $('profile-file').addEventListener('change', async (ev) => {
    const f = ev.target.files[0];
    if (!f) return;
    $('profile-text').value = await f.text();
    if (!$('profile-name').value) $('profile-name').placeholder = f.name.replace(/\.json$/i, '');
  });
  $('btn-upload').addEventListener('click', upload);
}

async function upload() {
  const out = $('upload-result');
  const text = $('profile-text').value;
  const name = $('profile-name').value.trim();
  const q = new URLSearchParams();
  if (name) q.set('name', name);
  if ($('profile-activate').checked) q.set('activate', '1');
  out.className = 'result';
  out.textContent = 'validating...';
  delete out.dataset.accepted;
  if (selectedPress) q.set('press', selectedPress);
  const r = await post(`/api/profile?${q}`, text);
  const j = r.json || {};
  out.replaceChildren();
  const head = document.createElement('div');
  head.id = 'upload-verdict';
  head.dataset.testid = 'upload-verdict';
  if (r.status === 200 || r.status === 422) {
    head.textContent = `${j.name}: ${j.accepted ? 'accepted' : 'refused'}` +
      (j.accepted && j.figures ? ` (${fmt(j.figures.spm, 1)} spm, peak torque ${fmt(j.figures.motor_torque_peak_Nm, 0)} Nm, ` +
        `force/capacity ${fmt(j.figures.force_capacity_ratio * 100, 0)} %)` : '');
    out.className = `result ${j.accepted ? 'ok' : 'bad'}`;
    out.dataset.accepted = String(!!j.accepted);
  } else {
    head.textContent = `upload failed (${r.status}): ${j.error || 'no answer'}`;
    out.className = 'result bad';
    out.dataset.accepted = 'false';
  }
  out.appendChild(head);
  const reasons = j.reasons || [];
  if (reasons.length) {
    const ul = document.createElement('ul');
    ul.id = 'upload-reasons';
    ul.dataset.testid = 'upload-reasons';
    for (const x of reasons) {
      const li = document.createElement('li');
      li.textContent = x;
      ul.appendChild(li);
    }
    out.appendChild(ul);
  }
  out.dataset.status = String(r.status);
}

initPlots();
wireButtons();
connect();
