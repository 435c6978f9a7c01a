// Protocol tests of press-hmi-bridge: the real bridge against tests/hmi/fake_runtime (a small
// DDS stand-in for press-runtime that logs every command and upload it receives, so the tests
// can tell that refused input never reached DDS). Run by ctest as `node --test`.
'use strict';
const { test, before, after } = require('node:test');
const assert = require('node:assert/strict');
const fs = require('node:fs');
const net = require('node:net');
const os = require('node:os');
const path = require('node:path');
const http = require('node:http');
const https = require('node:https');
const { execFileSync } = require('node:child_process');
const { WsClient } = require('./wsclient');
const { startFakeRuntime, startBridge, startAndWait, stop, until } = require('./procs');

const BRIDGE = process.env.BRIDGE_BIN;
const FAKE = process.env.FAKE_BIN;
const STALL = process.env.STALL_BIN;
const SLOW = process.env.SLOW_BIN;
const PROF_MAX_FILE_BYTES = 1024 * 1024; // model/include/press/profile.h

let fake, bridge, base;

async function api(path, { method = 'GET', body, type = 'application/json', headers = {} } = {}) {
  const h = { ...headers };
  if (body !== undefined && type) h['Content-Type'] = type;
  const r = await fetch(base + path, { method, body, headers: h });
  const text = await r.text();
  let json = null;
  try { json = JSON.parse(text); } catch { /* not JSON */ }
  return { status: r.status, json, text, type: r.headers.get('content-type') };
}
const cmd = (o) => api('/api/command', { method: 'POST', body: JSON.stringify(o) });
const status = async () => (await api('/api/status')).json;
// Lines the fake runtime printed for commands/uploads it received (what reached DDS).
const received = () => fake.child.log.filter((l) => /fake_runtime: (command|upload)/.test(l)).length;
// The count once the fake's output has settled: its line for an answered request may be read
// from the pipe after the HTTP answer has been (both are asynchronous events here).
async function settled() {
  let n = received();
  for (;;) {
    await new Promise((r) => setTimeout(r, 300));
    if (received() === n) return n;
    n = received();
  }
}

before(async () => {
  assert.ok(BRIDGE && FAKE, 'BRIDGE_BIN and FAKE_BIN come from ctest (tests/hmi.cmake)');
  // --alarm-flood: 16 long warnings before the bridge joins (late-joiner history, big frames).
  fake = await startFakeRuntime(FAKE, ['--alarm-flood']);
  bridge = await startBridge(BRIDGE, fake.domain, ['--rate-hz', '30', '--max-clients', '4']);
  base = `http://127.0.0.1:${bridge.port}`;
  // Discovery on loopback takes well under a second; 10 s covers a loaded machine.
  await until(async () => { const s = await status(); return s.state && s.status; }, 10000, 100, 'first PressState and RuntimeStatus');
});

after(async () => {
  await stop(bridge && bridge.child);
  await stop(fake && fake.child);
});

test('serves the page and the uPlot files, and nothing else of the web folder', async () => {
  const page = await api('/');
  assert.equal(page.status, 200);
  assert.match(page.type, /text\/html/);
  assert.match(page.text, /<script src="\/vendor\/uPlot\.iife\.min\.js">/);
  for (const p of ['/app.js', '/style.css', '/vendor/uPlot.iife.min.js', '/vendor/uPlot.min.css', '/favicon.svg', '/favicon.ico']) {
    assert.equal((await api(p)).status, 200, p);
  }
  for (const p of ['/package.json', '/node_modules/uplot/package.json', '/../config/press-50t.ini', '/nope']) {
    const r = await api(p);
    assert.equal(r.status, 404, p);
    assert.ok(r.json && r.json.error, `${p}: JSON error body`);
  }
});

test('status carries the runtime state, status and the bridge counters', async () => {
  const s = await status();
  assert.equal(s.press_id, 'press-1');
  assert.equal(s.domain, fake.domain);
  assert.equal(s.status.axis_state, 'Disabled');
  assert.equal(s.status.active_profile, 'fake-default');
  assert.ok(s.state.ram_height_act_m >= 0 && s.state.ram_height_act_m <= 0.2001);
  // Ages: the fake publishes PressState at 500 Hz and RuntimeStatus at 10 Hz.
  assert.ok(s.state_age_s < 1.0 && s.status_age_s < 1.0, `ages ${s.state_age_s} ${s.status_age_s}`);
  assert.equal(s.bridge.max_clients, 4);
});

test('a bridge that joins late gets the alarm history', async () => {
  // The fake raised 16 alarms before the bridge existed (Alarm is TRANSIENT_LOCAL, KEEP_LAST 64).
  const a = (await status()).alarms;
  assert.ok(a.events >= 16, `${a.events} alarm events`);
  assert.deepEqual(a.recent.slice(0, 16).map((e) => e.code), Array.from({ length: 16 }, (_, i) => 200 + i));
  assert.equal(a.recent[0].message.length, 250);
});

test('capacity gives the tonnage envelope of the configured press', async () => {
  const r = await api('/api/capacity');
  assert.equal(r.status, 200);
  const c = r.json;
  assert.equal(c.press, 'press-50t');
  assert.ok(Math.abs(c.nominal_force_N - 490332.5) < 1e-6);
  assert.ok(c.points.length > 50);
  for (const [h, , env] of c.points) {
    assert.ok(h > 0 && h <= c.stroke_m + 1e-12);
    assert.ok(env <= c.nominal_force_N + 1e-6);
  }
  assert.ok(c.workpiece.length >= 2);
});

test('the stream sends hello, then state frames at the configured rate with trace rows', async () => {
  const ws = await WsClient.connect(bridge.port);
  const hello = await ws.next((m) => m.type === 'hello');
  assert.equal(hello.rate_hz, 30);
  const frames = [];
  ws.on('message', (t) => { const m = JSON.parse(t); if (m.type === 'state') frames.push(m); });
  await new Promise((r) => setTimeout(r, 2000));
  ws.close();
  // 30 Hz for 2 s is 60 frames. The HMI needs at least 20 Hz: 40 frames leave a third for a
  // loaded 2-core machine (the broadcast thread catches up on absolute deadlines).
  assert.ok(frames.length >= 40, `${frames.length} frames in 2 s`);
  for (let i = 1; i < frames.length; i++) assert.ok(frames[i].seq > frames[i - 1].seq);
  const rows = frames.flatMap((f) => f.trace);
  // PressState at 500 Hz sampled every ~4 ms: far more rows than frames.
  assert.ok(rows.length > frames.length, `${rows.length} trace rows`);
  for (const r of rows) {
    assert.equal(r.length, 9);
    assert.ok(r[3] >= -0.001 && r[3] <= 0.2011, `ram height ${r[3]}`);
    assert.ok(r[8] >= -0.001 && r[8] <= 0.2011, `PlantTruth ram height ${r[8]}`);
  }
  for (let i = 1; i < rows.length; i++) assert.ok(rows[i][0] > rows[i - 1][0], 'cycles increase');
});

test('commands go to the runtime and return its answer', async () => {
  let r = await cmd({ command: 'start' });
  assert.equal(r.status, 409, 'start before power-on and home is refused by the runtime');
  assert.equal(r.json.accepted, false);
  assert.match(r.json.reason, /Standstill/);
  r = await cmd({ command: 'power-on' });
  assert.equal(r.status, 200);
  assert.deepEqual([r.json.command, r.json.accepted, r.json.axis_state], ['power-on', true, 'Standstill']);
  // The answer waits for the state the command leads to: home is answered in Homing by the
  // runtime and reported once Standstill and homed (the fake homes in 0.3 s).
  r = await cmd({ command: 'home' });
  assert.equal(r.status, 200);
  assert.equal(r.json.axis_state, 'Homing', 'the state at acceptance');
  assert.deepEqual([r.json.state_target, r.json.state_reached, r.json.state], ['Standstill (homed)', true, 'Standstill']);
  assert.ok(r.json.state_after_s >= 0.2, `homed after ${r.json.state_after_s} s`);
  assert.equal((await status()).status.homed, true);
  r = await cmd({ command: 'start', strokes: 2 });
  assert.equal(r.status, 200);
  assert.equal(r.json.axis_state, 'SynchronizedMotion');
  // The fake makes one stroke per second.
  const ws = await WsClient.connect(bridge.port);
  const f = await ws.next((m) => m.type === 'state' && m.state && m.state.stroke_count >= 1, 5000);
  assert.ok(f.status.strokes_remaining <= 2);
  ws.close();
  r = await cmd({ command: 'estop' });
  assert.equal(r.status, 200);
  assert.equal(r.json.axis_state, 'ErrorStop');
  assert.equal(r.json.state_reached, true);
  const s = await until(async () => { const x = await status(); return x.status.axis_state === 'ErrorStop' && x.alarms.recent.length ? x : null; }, 3000);
  const a = s.alarms.recent[s.alarms.recent.length - 1];
  assert.deepEqual([a.code, a.active, a.severity], [100, true, 'error']);
  assert.match(a.message, /emergency stop/);
  r = await cmd({ command: 'reset' });
  assert.deepEqual([r.status, r.json.state_reached, r.json.state], [200, true, 'Disabled']);
  // Stop leads to Standstill at the end of the stroke (within a second in the fake).
  for (const k of ['power-on', 'home']) assert.equal((await cmd({ command: k })).json.state_reached, true, k);
  assert.equal((await cmd({ command: 'start', continuous: true })).json.state, 'SynchronizedMotion');
  r = await cmd({ command: 'stop' });
  assert.equal(r.status, 200);
  assert.deepEqual([r.json.axis_state, r.json.state_reached, r.json.state], ['Stopping', true, 'Standstill']);
  assert.equal((await cmd({ command: 'select', name: 'not-stored' })).status, 409);
});

test('bad commands get a 4xx with a message and never reach DDS', async () => {
  const before = await settled();
  const cases = [
    [{ body: '{"command": "start"' }, 400, /malformed JSON/],
    [{ body: '{"command": "launch"}' }, 400, /unknown command 'launch'/],
    [{ body: '{"command": "start", "strokes": -2}' }, 400, /strokes/],
    [{ body: '{"command": "start", "speed": 9}' }, 400, /unknown field 'speed'/],
    [{ body: '{"command": "select", "name": "../../etc"}' }, 400, /A-Za-z0-9/],
    [{ body: '"start"' }, 400, /JSON object/],
    [{ body: '{"command":"start"}', type: 'text/plain' }, 415, /application\/json/],
    [{ body: '{"command":"start"}', headers: { Origin: 'http://evil.example' } }, 403, /cross-origin/],
    // cJSON would decode \u0000 into a NUL that ends the string: this arrived as "halt".
    [{ body: '{"command":"halt\\u0000x"}' }, 400, /control character \(\\u0000\)/],
    [{ body: '{"command":"halt\\u0007"}' }, 400, /control character/],
    [{ body: '{"command":"select","name":"a\\nb"}' }, 400, /control character/],
    [{ body: '{"command":"halt","x":"\u0085"}' }, 400, /control character 0x85/],
    [{ body: JSON.stringify({ command: 'start', pad: 'x'.repeat(5000) }) }, 413, /limit of 4096 bytes/],
    [{ method: 'GET', body: undefined }, 405, /use POST/],
  ];
  for (const [o, code, re] of cases) {
    const r = await api('/api/command', { method: 'POST', ...o });
    assert.equal(r.status, code, `${o.body} -> ${r.status} ${r.text}`);
    assert.match(r.json.error, re);
  }
  assert.equal(await settled(), before, 'the fake runtime received nothing');
});

// A raw HTTP/1.1 request with any Host header (fetch does not let a test set Host). Resolves
// with {status, json}.
function rawRequest(port, { method = 'GET', path = '/', host, headers = {}, body = '' }) {
  return new Promise((resolve, reject) => {
    const sock = net.connect(port, '127.0.0.1');
    let data = '';
    sock.on('connect', () => {
      const h = { Host: host, ...headers, 'Content-Length': Buffer.byteLength(body), Connection: 'close' };
      sock.end(`${method} ${path} HTTP/1.1\r\n` + Object.entries(h).map(([k, v]) => `${k}: ${v}\r\n`).join('') + `\r\n${body}`);
    });
    sock.on('data', (d) => { data += d; });
    sock.on('error', reject);
    sock.on('close', () => {
      const m = data.match(/^HTTP\/1\.1 (\d+)/);
      const b = data.slice(data.indexOf('\r\n\r\n') + 4);
      let json = null;
      try { json = JSON.parse(b); } catch { /* not JSON */ }
      resolve({ status: m ? Number(m[1]) : 0, json, text: data });
    });
  });
}

test('a Host that is not this bridge is refused (DNS rebinding), for HTTP and the WebSocket', async () => {
  const port = bridge.port;
  const before = await settled();
  const evil = `press-hmi.attacker.example:${port}`;
  // The rebinding page: its Origin equals its own Host, both the attacker's name.
  for (const [method, path, body] of [['POST', '/api/command', '{"command":"halt"}'], ['GET', '/api/status', ''], ['GET', '/', '']]) {
    const r = await rawRequest(port, { method, path, host: evil, body, headers: { Origin: `http://${evil}`, 'Content-Type': 'application/json' } });
    assert.equal(r.status, 403, `${method} ${path}: ${r.text.slice(0, 200)}`);
    assert.match(r.json.error, /Host 'press-hmi\.attacker\.example:\d+' is not this bridge/);
  }
  const ws = await WsClient.connect(port, { headers: { Origin: `http://${evil}` }, hostHeader: evil }).then(() => 'open', (e) => e.message);
  assert.match(ws, /handshake refused: HTTP\/1\.1 403/);
  // The bridge's own names pass: the listen address, and localhost on a loopback listener.
  for (const host of [`127.0.0.1:${port}`, `localhost:${port}`]) {
    const r = await rawRequest(port, { path: '/api/status', host, headers: { Origin: `http://${host}` } });
    assert.equal(r.status, 200, `${host}: ${r.text.slice(0, 200)}`);
  }
  // The right name on the wrong port is somebody else's page.
  assert.equal((await rawRequest(port, { path: '/api/status', host: `127.0.0.1:${port + 1}` })).status, 403);
  assert.equal(await settled(), before, 'the fake runtime received nothing');
});

test('--allow-origin admits exactly the names listed', async () => {
  const b = await startBridge(BRIDGE, fake.domain, ['--allow-origin', 'http://press-hmi.local:8088']);
  try {
    let r = await rawRequest(b.port, { path: '/api/status', host: 'press-hmi.local:8088', headers: { Origin: 'http://press-hmi.local:8088' } });
    assert.equal(r.status, 200, r.text.slice(0, 200));
    r = await rawRequest(b.port, { path: '/api/status', host: `127.0.0.1:${b.port}`, headers: { Origin: 'http://press-hmi.local:9999' } });
    assert.equal(r.status, 403);
    assert.match(r.json.error, /cross-origin request refused/);
  } finally {
    await stop(b.child);
  }
  // A malformed entry is a usage error (exit 2) naming the entry.
  const bad = await startAndWait(BRIDGE, ['--allow-origin', 'press-hmi.local', '--listen', '127.0.0.1:0'], /allow-origin 'press-hmi\.local' is not/, { name: 'bridge-bad' });
  await new Promise((r) => (bad.child.exited ? r() : bad.child.once('exit', r)));
  assert.equal(bad.child.exited.code, 2);
});

test('uploads return the runtime validation result', async () => {
  let r = await api('/api/profile?name=good-one', { method: 'POST', body: JSON.stringify({ cycle_time_s: 2.0 }) });
  assert.equal(r.status, 200);
  assert.equal(r.json.accepted, true);
  assert.equal(r.json.name, 'good-one');
  assert.equal(r.json.figures.spm, 30);
  r = await api('/api/profile?activate=1', { method: 'POST', body: JSON.stringify({ name: 'too-fast', cycle_time_s: 0.1 }) });
  assert.equal(r.status, 422);
  assert.equal(r.json.accepted, false);
  assert.equal(r.json.reasons.length, 2);
  assert.match(r.json.reasons[0], /cycle_time_s 0\.1 s is outside/);
  assert.equal((await cmd({ command: 'select', name: 'good-one' })).status, 200);
  const s = await until(async () => { const x = await status(); return x.status.queued_profile === 'good-one' ? x : null; }, 3000);
  assert.match(s.status.stored_profiles, /good-one/);
  assert.equal(s.profile_status.name, 'too-fast');
});

test('the stored profiles come complete from ProfileList, where the status string is cut', async () => {
  // 20 names of 30 characters: more than RuntimeStatus.stored_profiles' 256 characters hold.
  const names = Array.from({ length: 20 }, (_, i) => `list-entry-with-a-long-name-${String(i).padStart(2, '0')}`);
  for (const n of names) {
    const r = await api(`/api/profile?name=${n}`, { method: 'POST', body: JSON.stringify({ cycle_time_s: 2.0 }) });
    assert.equal(r.status, 200, `${n}: ${r.text}`);
  }
  const s = await until(async () => { const x = await status(); return x.profiles && x.profiles.includes(names[19]) ? x : null; }, 5000, 100, 'the last name on ProfileList');
  for (const n of ['fake-default', 'good-one', ...names]) assert.ok(s.profiles.includes(n), `${n} in profiles`);
  assert.ok(!s.status.stored_profiles.includes(names[19]), 'the status string alone is cut (the test shows the difference)');
});

test('bad uploads get a 4xx with a message and never reach DDS', async () => {
  const before = await settled();
  const big = '{"name":"big","pad":"' + 'x'.repeat(PROF_MAX_FILE_BYTES) + '"}';
  const cases = [
    ['/api/profile?name=a', '{"cycle_time_s": ', 400, /malformed JSON/],
    ['/api/profile', '{"cycle_time_s": 2}', 400, /no name/],
    ['/api/profile?name=has%20space', '{"cycle_time_s": 2}', 400, /A-Za-z0-9/],
    ['/api/profile?name=a', '[1, 2]', 400, /JSON object/],
    ['/api/profile?name=a', '', 400, /no body/],
    ['/api/profile', big, 413, new RegExp(`limit of ${PROF_MAX_FILE_BYTES} bytes`)],
  ];
  for (const [path, body, code, re] of cases) {
    const r = await api(path, { method: 'POST', body });
    assert.equal(r.status, code, `${path} ${body.slice(0, 40)} -> ${r.status} ${r.text.slice(0, 200)}`);
    assert.match(r.json.error, re);
  }
  assert.equal(await settled(), before, 'the fake runtime received nothing');
});

test('WebSocket abuse closes the connection with a reason', async () => {
  const cases = [
    [(ws) => ws.sendFrame(2, Buffer.from([1, 2, 3])), 1003, /binary/],
    [(ws) => ws.send('x'.repeat(5000)), 1009, /limit of 4096 bytes/],
    [(ws) => ws.send('not json at all'), 1007, /malformed JSON/],
    [(ws) => ws.send('[1,2,3]'), 1007, /'op'/],
    [(ws) => ws.sendFrame(1, '{"op":', { fin: false }), 1003, /fragmented/],
  ];
  for (const [act, code, re] of cases) {
    const ws = await WsClient.connect(bridge.port);
    await ws.next((m) => m.type === 'hello');
    act(ws);
    const c = await ws.closedWithin(3000);
    assert.equal(c.code, code, `${re}: ${JSON.stringify(c)}`);
    assert.match(c.reason, re);
  }
  // An unknown op is answered, not fatal; ping still works afterwards.
  const ws = await WsClient.connect(bridge.port);
  ws.send('{"op":"subscribe"}');
  const err = await ws.next((m) => m.type === 'error');
  assert.match(err.message, /unknown op 'subscribe'/);
  ws.send('{"op":"ping","id":"p1"}');
  assert.equal((await ws.next((m) => m.type === 'pong')).id, 'p1');
  ws.close();
  const origin = await WsClient.connect(bridge.port, { headers: { Origin: 'http://evil.example' } }).then(() => 'open', (e) => e.message);
  assert.match(origin, /handshake refused: HTTP\/1\.1 403/, 'a cross-origin WebSocket is refused with 403');
});

test('clients above --max-clients are closed with a reason; a freed slot is reused', async () => {
  await until(async () => (await status()).bridge.clients === 0, 3000, 50, 'no clients left');
  const ok = [];
  for (let i = 0; i < 4; i++) ok.push(await WsClient.connect(bridge.port));
  const extra = await WsClient.connect(bridge.port);
  const c = await extra.closedWithin(3000);
  assert.equal(c.code, 1013);
  assert.match(c.reason, /too many clients: the limit is 4/);
  assert.ok((await status()).bridge.rejected >= 1);
  ok[0].close();
  await until(async () => (await status()).bridge.clients === 3, 3000, 50, 'slot freed');
  const again = await WsClient.connect(bridge.port);
  await again.next((m) => m.type === 'state');
  for (const w of [...ok.slice(1), again]) w.close();
});

test('a stalled client loses frames instead of growing memory, and does not slow the others', async () => {
  // A second bridge at 200 Hz: with the 16 long alarms a frame is ~6.5 kB, 1.3 MB/s, so the
  // stalled client's socket (4 KiB receive buffer; the kernel's send buffer grows to 4 MB)
  // is full within about 3 s and the bridge must drop from then on.
  const b = await startBridge(BRIDGE, fake.domain, ['--rate-hz', '200']);
  try {
    const st = async () => (await (await fetch(`http://127.0.0.1:${b.port}/api/status`)).json()).bridge;
    const rss = () => Number(fs.readFileSync(`/proc/${b.child.pid}/status`, 'utf8').match(/VmRSS:\s+(\d+)/)[1]);
    await until(async () => (await st()).frames === 0, 1000, 50, 'bridge idle').catch(() => {});
    const stalled = await startAndWait(STALL, [String(b.port), '30'], /stall_client: stalled/, { name: 'stall_client' });
    const normal = await WsClient.connect(b.port);
    let got = 0, late = 0;
    const tEnd = Date.now() + 7000;
    normal.on('message', () => { got++; if (Date.now() > tEnd - 2000) late++; });
    const rss0 = rss();
    await new Promise((r) => setTimeout(r, 7000));
    const s = await st();
    const [pa, pb] = s.per_client;
    const stall = pa.sent < pb.sent ? pa : pb, other = stall === pa ? pb : pa;
    // 7 s at 200 Hz is 1400 frames. The stalled client got only what its socket held (the
    // first ~3 s); the rest were dropped, one pending frame replacing the other.
    assert.ok(stall.dropped > 200, `stalled client: ${JSON.stringify(stall)}`);
    assert.ok(stall.sent < other.sent - 200, `stalled ${stall.sent} vs normal ${other.sent} sent`);
    // The normal client was not held up: frames kept reaching it in the last 2 s, long after
    // the stalled client's socket filled (a blocked broadcast would have starved both). Its own
    // drops depend on CPU load only (a starved sender thread also skips to the newest frame),
    // so they are not bounded here; 20 frames in 2 s is 5 % of the 200 Hz, a liveness bound.
    assert.ok(late >= 20, `normal client: ${late} frames in the last 2 s, ${got} in all, ${JSON.stringify(other)}`);
    // One pending frame (~6.5 kB) per client, whatever the stall: 8 MB of RSS growth would
    // mean a queue (1400 frames are ~9 MB) or a leak.
    const grown = rss() - rss0;
    assert.ok(grown < 8192, `bridge RSS grew by ${grown} kB`);
    normal.close();
    await stop(stalled.child);
  } finally {
    await stop(b.child);
  }
});

test('a slow client loses frames but no trace point: each client reads the trace from its own cursor', async () => {
  // 200 Hz of ~6.5 kB frames (the fake's 16 long alarms) is ~1.3 MB/s; the slow client reads
  // 100 kB/s through a 4 KiB receive buffer, so the bridge drops most of its frames.
  const b = await startBridge(BRIDGE, fake.domain, ['--rate-hz', '200']);
  try {
    const fast = await WsClient.connect(b.port);
    const fastCycles = [];
    fast.on('message', (t) => { const m = JSON.parse(t); if (m.type === 'state') for (const r of m.trace) fastCycles.push(r[0]); });
    const slow = await startAndWait(SLOW, [String(b.port), '6', '100000'], /slow_client: connected/, { name: 'slow_client' });
    const exited = new Promise((r) => (slow.child.exited ? r() : slow.child.once('exit', r)));
    await new Promise((r) => setTimeout(r, 4500));
    const per = (await (await fetch(`http://127.0.0.1:${b.port}/api/status`)).json()).bridge.per_client;
    await exited;
    fast.close();
    const res = JSON.parse(slow.child.log.find((l) => l.startsWith('{"frames"')));
    const slowStat = per.reduce((a, c) => (c.sent < a.sent ? c : a));
    const c = res.cycles;
    assert.ok(slowStat.dropped > 100, `the slow client must lose frames for this test to mean anything: ${JSON.stringify(slowStat)}`);
    assert.ok(c.length > 100, `${c.length} trace rows at the slow client`);
    for (let i = 1; i < c.length; i++) assert.ok(c[i] > c[i - 1], `rows in order, no repeat: ${c[i - 1]} then ${c[i]}`);
    // Every point the fast client got in the slow client's span reached the slow one too.
    const have = new Set(c);
    const span = fastCycles.filter((x) => x >= c[0] && x <= c[c.length - 1]);
    const missing = span.filter((x) => !have.has(x));
    console.log(`# slow client: ${res.frames} frames, ${slowStat.dropped} dropped, ${c.length} trace rows, ` +
      `${missing.length} of the fast client's ${span.length} rows in its span missing, trace_lost ${res.trace_lost}`);
    assert.equal(missing.length, 0, `missing cycles at the slow client: ${missing.slice(0, 10).join(', ')}...`);
    assert.equal(res.trace_lost, 0);
    assert.ok(span.length > 100, `${span.length} rows of the fast client in the slow client's span`);
  } finally {
    await stop(b.child);
  }
});

// N clients at once on the bridge b, each declaring a 16 MiB text frame: half of them send the
// payload right behind the header (the memory attack); the other half send the header alone and
// wait: the bridge must refuse from the header, so their close arrives with no payload sent (the
// old bridge waited for the payload, and then read it whole). Returns the bridge's RSS growth, kB.
async function hugeFrames(b, N, secure) {
  const opts = { secure, timeoutMs: 15000 };
  const base = `http${secure ? 's' : ''}://127.0.0.1:${b.port}`;
  const rss = () => Number(fs.readFileSync(`/proc/${b.child.pid}/status`, 'utf8').match(/VmRSS:\s+(\d+)/)[1]);
  const clientsNow = async () => {
    const r = await new Promise((resolve, reject) => {
      const req = (secure ? https : http).get(`${base}/api/status`, { rejectUnauthorized: false }, (res) => {
        let t = '';
        res.on('data', (d) => { t += d; });
        res.on('end', () => resolve(JSON.parse(t)));
      });
      req.on('error', reject);
    });
    return r.bridge.clients;
  };
  // Warm-up: N ordinary clients at once (their sender threads and malloc arenas), then closed.
  const warm = await Promise.all(Array.from({ length: N }, () => WsClient.connect(b.port, opts)));
  await Promise.all(warm.map((c) => c.next((m) => m.type === 'state')));
  for (const c of warm) c.close();
  await until(async () => (await clientsNow()) === 0, 5000, 50, 'warm-up clients gone');
  const rss0 = rss();
  const FRAME = 16 * 1024 * 1024;
  const payload = Buffer.alloc(FRAME, 0x61);
  const clients = await Promise.all(Array.from({ length: N }, () => WsClient.connect(b.port, opts)));
  for (const c of clients) c.on('error', () => {}); // the bridge may reset them mid-payload
  const closes = clients.map((c) => c.closedWithin(20000));
  clients.forEach((c, i) => {
    c.sendFrame(1, Buffer.alloc(0), { declaredLength: FRAME });
    if (i % 2 === 0) c.sock.write(payload);
  });
  const res = await Promise.all(closes);
  await new Promise((r) => setTimeout(r, 500));
  const grown = rss() - rss0;
  console.log(`# ${secure ? 'TLS: ' : ''}${N} frames of 16 MiB declared (${N / 2} with their payload): bridge RSS ${rss0} -> ${rss0 + grown} kB; ` +
    `closes ${JSON.stringify(res.map((r) => r.code))}`);
  res.forEach((r, i) => {
    if (i % 2 === 1) {
      assert.equal(r.code, 1009, JSON.stringify(r));
      assert.match(r.reason, /message of 16777216 bytes exceeds the limit of 4096 bytes \(refused from its header\)/);
    } else {
      // With the payload streaming in, the close frame may be lost under the reset that
      // closing a socket with unread data sends: 1009 or a reset (1006), never acceptance.
      assert.ok(r.code === 1009 || r.code === 1006, JSON.stringify(r));
    }
  });
  // The bridge still serves a client normally.
  const ok = await WsClient.connect(b.port, opts);
  await ok.next((m) => m.type === 'state');
  ok.close();
  for (const c of clients) c.destroy();
  return grown;
}

test('16 MiB WebSocket frames are refused from their header: the bridge RSS does not grow', async () => {
  const N = 30;
  // One test address opens them all: the per-address limit is raised for it.
  const b = await startBridge(BRIDGE, fake.domain, ['--max-clients', String(N + 2), '--max-conn-per-addr', String(2 * N)]);
  try {
    const grown = await hugeFrames(b, N, false);
    // One 16 MiB frame read whole would be 16384 kB on its own (the old bridge: +64 MB after
    // five, +330 MB after 30): the payloads were never buffered.
    assert.ok(grown < 16384, `bridge RSS grew by ${grown} kB`);
  } finally {
    await stop(b.child);
  }
});

test('under TLS too: 16 MiB WSS frames are refused from their header, the RSS does not grow', async () => {
  // civetweb read TLS connections' frames itself, each whole into a buffer of the declared
  // length before any handler saw it (+16 MiB per frame, the header-only ones never answered);
  // the bridge now reads them through civetweb's TLS session with the bound from the header.
  const dir = fs.mkdtempSync(path.join(os.tmpdir(), 'bridge-tls-'));
  const key = path.join(dir, 'key.pem'), cert = path.join(dir, 'cert.pem'), pem = path.join(dir, 'tls.pem');
  execFileSync('openssl', ['req', '-x509', '-newkey', 'ec', '-pkeyopt', 'ec_paramgen_curve:P-256', '-nodes', '-days', '2',
    '-subj', '/CN=localhost', '-keyout', key, '-out', cert], { stdio: 'ignore' });
  fs.writeFileSync(pem, fs.readFileSync(cert) + fs.readFileSync(key));
  const N = 10;
  const { child, match } = await startAndWait(BRIDGE, ['--domain', String(fake.domain), '--listen', '127.0.0.1:0', '--tls-cert', pem,
    '--max-clients', String(N + 2), '--max-conn-per-addr', String(2 * N)], /listening on https:\/\/127\.0\.0\.1:(\d+)\//, { name: 'press-hmi-bridge' });
  try {
    const grown = await hugeFrames({ child, port: Number(match[1]) }, N, true);
    // 5 frames read whole would be 81920 kB; one alone 16384 kB.
    assert.ok(grown < 16384, `bridge RSS grew by ${grown} kB`);
  } finally {
    await stop(child);
    fs.rmSync(dir, { recursive: true, force: true });
  }
});

test('half-sent requests from one address do not hold the workers: POST /api/command is answered', async () => {
  // The default pool: 32 WebSocket clients; the old bridge had 48 workers in all, and 48
  // half-sent heads held every one of them until civetweb's 10 s request timeout.
  const b = await startBridge(BRIDGE, fake.domain);
  const socks = [];
  let trickle;
  try {
    for (let i = 0; i < 48; i++) {
      const s = net.connect({ port: b.port, host: '127.0.0.1', localAddress: '127.0.0.2' });
      s.on('error', () => {});
      s.on('close', () => { s.closedAt = Date.now(); });
      s.write(`GET /api/status HTTP/1.1\r\nHost: 127.0.0.1:${b.port}\r\n`);
      socks.push(s);
    }
    // One more header line every 0.5 s: the head never ends. After 1.5 s (the bridge gives a
    // head 1 s before the limit applies) the 32 over the limit are shut down.
    trickle = setInterval(() => { for (const s of socks) if (!s.destroyed) s.write('X-Slow: 1\r\n'); }, 500);
    await new Promise((r) => setTimeout(r, 1500));
    const t0 = Date.now();
    const r = await fetch(`http://127.0.0.1:${b.port}/api/command`, {
      method: 'POST', headers: { 'Content-Type': 'application/json' }, body: '{"command":"reset-stats"}',
      signal: AbortSignal.timeout(30000),
    });
    const dt = Date.now() - t0;
    const openAtAnswer = socks.filter((s) => !s.closedAt).length;
    assert.equal(r.status, 200, await r.text());
    // Answered while the 16 half-sent heads this address may hold still held their workers
    // (they end at the 5 s head deadline): the answer did not wait for them. The other 32 were
    // shut down at once, counted as refused.
    const st = (await (await fetch(`http://127.0.0.1:${b.port}/api/status`)).json()).bridge.connections;
    console.log(`# command answered in ${dt} ms with ${openAtAnswer} half-sent heads open; ${JSON.stringify(st)}`);
    assert.equal(openAtAnswer, 16, `${openAtAnswer} half-sent connections open when the command was answered after ${dt} ms`);
    assert.equal(st.refused, 32);
    assert.equal(st.max_per_addr, 16);
    // The head deadline is a total: the trickled heads end although each line came in time.
    await until(() => socks.every((s) => s.closedAt), 15000, 100, 'half-sent heads closed by the head deadline');
  } finally {
    clearInterval(trickle);
    for (const s of socks) s.destroy();
    await stop(b.child);
  }
});

test('a command whose state is not reached in time says so, with the state it is still in', async () => {
  const b = await startBridge(BRIDGE, fake.domain, ['--state-timeout-ms', '300']);
  try {
    const c = (o) => fetch(`http://127.0.0.1:${b.port}/api/command`, { method: 'POST', headers: { 'Content-Type': 'application/json' }, body: JSON.stringify(o) }).then((r) => r.json());
    for (const k of ['reset', 'power-on', 'home']) await c({ command: k });
    assert.equal((await c({ command: 'start', continuous: true })).state_reached, true);
    await new Promise((r) => setTimeout(r, 200));
    // The fake finishes the stroke it is in (up to 1 s): not Standstill within 300 ms.
    const r = await c({ command: 'stop' });
    assert.equal(r.accepted, true);
    assert.equal(r.state_reached, false, JSON.stringify(r));
    assert.match(r.state_reason, /^Standstill not reached within 300 ms: still Stopping$/);
    await until(async () => (await (await fetch(`http://127.0.0.1:${b.port}/api/status`)).json()).status.axis_state === 'Standstill', 5000, 50, 'Standstill');
  } finally {
    await stop(b.child);
  }
});

test('a runtime that does not answer gives 504 with a message', async () => {
  const mute = await startFakeRuntime(FAKE, ['--no-answer']);
  const b = await startBridge(BRIDGE, mute.domain, ['--cmd-timeout-ms', '700', '--upload-timeout-ms', '700']);
  try {
    const url = `http://127.0.0.1:${b.port}`;
    const t0 = Date.now();
    let r = await fetch(url + '/api/command', { method: 'POST', headers: { 'Content-Type': 'application/json' }, body: '{"command":"home"}' });
    const dt = Date.now() - t0;
    assert.equal(r.status, 504);
    assert.match((await r.json()).error, /did not answer|no press-runtime/);
    // Bounded by the timeout (700 ms) plus HTTP overhead, never much more.
    assert.ok(dt >= 650 && dt < 5000, `504 after ${dt} ms`);
    r = await fetch(url + '/api/profile?name=p', { method: 'POST', headers: { 'Content-Type': 'application/json' }, body: '{"cycle_time_s":2}' });
    assert.equal(r.status, 504);
    assert.match((await r.json()).error, /upload of 'p'/);
  } finally {
    await stop(b.child);
    await stop(mute.child);
  }
});

test('the bridge stops cleanly on SIGTERM', async () => {
  const b = await startBridge(BRIDGE, fake.domain);
  const ws = await WsClient.connect(b.port);
  await ws.next((m) => m.type === 'state');
  const ex = await stop(b.child, 5000);
  assert.equal(ex.code, 0, JSON.stringify(ex));
  ws.destroy();
});
