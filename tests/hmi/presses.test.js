// One press-hmi-bridge serving two presses (--press press-1 --press press-2) against two fake
// runtimes on one domain (tests/hmi/fake_runtime.c, each answering only its own press id and
// logging every command it takes): the API addresses a press with ?press=ID (default the first),
// a command to one press changes that press only and is taken by that press's runtime only,
// /ws shows one press per client and switches with {"op": "select"}, every frame lists both
// presses, and the Foxglove channels of both are advertised. Run by ctest as
// `node --experimental-websocket --test` (tests/hmi.cmake, hmi_presses).
'use strict';
const { test, before, after } = require('node:test');
const assert = require('node:assert/strict');
const fs = require('node:fs');
const os = require('node:os');
const path = require('node:path');
const { FoxgloveClient } = require('../../hmi-bridge/web/node_modules/@foxglove/ws-protocol');
const { WsClient } = require('./wsclient');
const { startFakeRuntime, startAndWait, startBridge, stop, until } = require('./procs');

const BRIDGE = process.env.BRIDGE_BIN;
const FAKE = process.env.FAKE_BIN;
let fake1, fake2, bridge, base;

async function api(path, { method = 'GET', body } = {}) {
  const r = await fetch(base + path, {
    method, body, headers: body === undefined ? {} : { 'Content-Type': 'application/json' },
  });
  const text = await r.text();
  let json = null;
  try { json = JSON.parse(text); } catch { /* not JSON */ }
  return { status: r.status, json };
}
const cmd = (press, o) => api(`/api/command${press ? `?press=${press}` : ''}`, { method: 'POST', body: JSON.stringify(o) });
const status = async (press) => (await api(`/api/status${press ? `?press=${press}` : ''}`)).json;
// Commands a fake runtime took (its log line per command it answered: its own press id only).
const taken = (fake) => fake.child.log.filter((l) => /fake_runtime: command/.test(l)).length;

before(async () => {
  assert.ok(BRIDGE && FAKE, 'BRIDGE_BIN and FAKE_BIN come from ctest (tests/hmi.cmake)');
  fake1 = await startFakeRuntime(FAKE, ['--press', 'press-1']);
  const f2 = await startAndWait(FAKE, ['--domain', String(fake1.domain), '--press', 'press-2', '--exit-after', '110'],
    /fake_runtime: domain (\d+)/, { name: 'fake_runtime press-2' });
  fake2 = { child: f2.child, domain: fake1.domain };
  bridge = await startBridge(BRIDGE, fake1.domain, ['--press', 'press-1', '--press', 'press-2', '--max-clients', '4']);
  base = `http://127.0.0.1:${bridge.port}`;
  // Discovery on loopback takes well under a second; 10 s covers a loaded machine.
  for (const p of ['press-1', 'press-2'])
    await until(async () => { const s = await status(p); return s && s.state && s.status; }, 10000, 100, `${p}: PressState and RuntimeStatus`);
});

after(async () => {
  await stop(bridge && bridge.child);
  await stop(fake1 && fake1.child);
  await stop(fake2 && fake2.child);
});

test('the bridge names both presses and refuses a duplicate --press', async () => {
  assert.match(bridge.child.log.join('\n'), /presses press-1, press-2/);
  const dup = await startAndWait(BRIDGE, ['--domain', String(fake1.domain), '--listen', '127.0.0.1:0',
    '--press', 'press-1', '--press', 'press-1'], /given twice/, { name: 'bridge dup' });
  assert.ok(dup.match);
});

test('the status of each press is its own; without ?press= it is the first press', async () => {
  const s1 = await status('press-1'), s2 = await status('press-2'), s0 = await status();
  assert.equal(s1.press_id, 'press-1');
  assert.equal(s2.press_id, 'press-2');
  assert.equal(s0.press_id, 'press-1');
  assert.equal(s1.status.press_id, 'press-1');
  assert.equal(s2.status.press_id, 'press-2');
  assert.deepEqual(s1.presses.map((p) => p.press_id), ['press-1', 'press-2']);
  for (const p of s1.presses) {
    assert.equal(p.axis_state, 'Disabled');
    assert.equal(p.active_alarms, 0);
  }
  const bad = await api('/api/status?press=press-9');
  assert.equal(bad.status, 404);
  assert.match(bad.json.error, /press 'press-9' is not served by this bridge \(it serves press-1, press-2\)/);
});

test('a command to press-2 changes press-2 only and only its runtime takes it', async () => {
  const n1 = taken(fake1), n2 = taken(fake2);
  const r = await cmd('press-2', { command: 'power-on' });
  assert.equal(r.status, 200, JSON.stringify(r.json));
  assert.equal(r.json.press_id, 'press-2');
  assert.equal(r.json.state_reached, true, JSON.stringify(r.json));
  assert.equal((await status('press-2')).status.axis_state, 'Standstill');
  assert.equal((await status('press-1')).status.axis_state, 'Disabled');
  await until(() => taken(fake2) === n2 + 1, 3000, 50, 'press-2 took the command');
  await new Promise((res) => setTimeout(res, 500));
  assert.equal(taken(fake1), n1, 'press-1 took no command');
  const s = await status('press-1');
  assert.deepEqual(s.presses.map((p) => p.axis_state), ['Disabled', 'Standstill']);
  // Back, so that the other tests see both presses at rest.
  assert.equal((await cmd('press-2', { command: 'power-off' })).status, 200);
  // A press not served: 404 before anything reaches DDS.
  const bad = await cmd('press-7', { command: 'power-on' });
  assert.equal(bad.status, 404);
  await new Promise((res) => setTimeout(res, 300));
  assert.equal(taken(fake1), n1);
  assert.equal(taken(fake2), n2 + 2);
});

test('the press list marks the press in ErrorStop with its active alarm, the other stays clear', async () => {
  assert.equal((await cmd('press-2', { command: 'estop' })).status, 200);
  const s = await until(async () => {
    const j = await status();
    return j.presses[1].active_alarms === 1 ? j : null;
  }, 5000, 50, 'press-2 with one active alarm');
  assert.deepEqual(s.presses.map((p) => [p.press_id, p.axis_state, p.active_alarms]),
    [['press-1', 'Disabled', 0], ['press-2', 'ErrorStop', 1]]);
  assert.equal(s.alarms.recent.length, 0, 'press-1 (the default) has no alarm event of press-2');
  const s2 = await status('press-2');
  assert.ok(s2.alarms.recent.some((e) => e.code === 100 && e.active), 'press-2 has its alarm event');
  assert.equal((await cmd('press-2', { command: 'reset' })).status, 200);
  await until(async () => (await status()).presses[1].active_alarms === 0, 5000, 50, 'press-2 alarm cleared');
});

test('an unknown /ws?press= is refused; a client shows one press and switches with select', async () => {
  await assert.rejects(WsClient.connect(bridge.port, { path: '/ws?press=press-9' }), /404/);
  const ws = await WsClient.connect(bridge.port, { path: '/ws?press=press-2' });
  try {
    const hello = await ws.next((m) => m.type === 'hello', 5000);
    assert.equal(hello.press_id, 'press-2');
    assert.deepEqual(hello.presses, ['press-1', 'press-2']);
    const f2 = await ws.next((m) => m.type === 'state', 5000);
    assert.equal(f2.press_id, 'press-2');
    assert.equal(f2.status.press_id, 'press-2');
    assert.deepEqual(f2.presses.map((p) => p.press_id), ['press-1', 'press-2']);
    assert.ok(f2.trace.length > 0, 'the trace of press-2');
    // Every message from here on, in order (a frame may come in the same read as the answer).
    const msgs = [];
    ws.on('message', (t) => { try { msgs.push(JSON.parse(t)); } catch { /* not JSON */ } });
    ws.send(JSON.stringify({ op: 'select', press: 'press-1' }));
    const at = await until(() => { const i = msgs.findIndex((m) => m.type === 'selected'); return i >= 0 ? i + 1 : 0; },
      5000, 20, 'the answer to select');
    assert.equal(msgs[at - 1].press_id, 'press-1');
    // After the answer every frame is press-1's, its first one with press-1's ring.
    await until(() => msgs.slice(at).filter((m) => m.type === 'state').length >= 6, 5000, 20, '6 frames after select');
    const after = msgs.slice(at).filter((m) => m.type === 'state');
    for (const f of after) {
      assert.equal(f.press_id, 'press-1');
      assert.equal(f.status.press_id, 'press-1');
    }
    assert.ok(after[0].trace.length > 100, `press-1's ring first (${after[0].trace.length} points)`);
    ws.send(JSON.stringify({ op: 'select', press: 'press-9' }));
    const err = await ws.next((m) => m.type === 'error', 5000);
    assert.match(err.message, /press 'press-9' is not served/);
    ws.send(JSON.stringify({ op: 'select' }));
    assert.match((await ws.next((m) => m.type === 'error', 5000)).message, /select needs "press"/);
  } finally {
    ws.close();
  }
});

test('Foxglove: the four channels of each press are advertised and carry their own press', async () => {
  const sock = new WebSocket(`ws://127.0.0.1:${bridge.port}/`, [FoxgloveClient.SUPPORTED_SUBPROTOCOL]);
  const client = new FoxgloveClient({ ws: sock });
  try {
    const chans = await new Promise((res) => client.on('advertise', res));
    const topics = chans.map((c) => c.topic).sort();
    const want = [];
    for (const p of ['press-1', 'press-2'])
      for (const t of ['Alarm', 'PressState', 'RuntimeStatus', 'TonnageTrace']) want.push(`${p}/${t}`);
    assert.deepEqual(topics, want.sort());
    assert.equal(new Set(chans.map((c) => c.id)).size, 8, 'eight channel ids');
    const st2 = chans.find((c) => c.topic === 'press-2/RuntimeStatus');
    const subId = client.subscribe(st2.id);
    const msg = await new Promise((res, rej) => {
      const t = setTimeout(() => rej(new Error('no press-2/RuntimeStatus message in 5 s')), 5000);
      client.on('message', (m) => {
        if (m.subscriptionId === subId) {
          clearTimeout(t);
          res(JSON.parse(new TextDecoder().decode(m.data)));
        }
      });
    });
    assert.equal(msg.press_id, 'press-2');
  } finally {
    client.close();
  }
});

test('with the login, a viewer of a two-press bridge is refused (403) for either press', async () => {
  const dir = fs.mkdtempSync(path.join(os.tmpdir(), 'hmi-presses-login-'));
  const OP = 'operator-token-0123456789', VI = 'viewer-token-0123456789';
  fs.writeFileSync(path.join(dir, 'tokens'), `operator ${OP} lead\nviewer ${VI} panel\n`);
  const b = await startBridge(BRIDGE, fake1.domain, ['--press', 'press-1', '--press', 'press-2',
    '--auth-tokens', path.join(dir, 'tokens')]);
  try {
    const post = (press, tok, o) => fetch(`http://127.0.0.1:${b.port}/api/command?press=${press}`, {
      method: 'POST', headers: { 'Content-Type': 'application/json', Authorization: `Bearer ${tok}` }, body: JSON.stringify(o),
    });
    const n1 = taken(fake1), n2 = taken(fake2);
    for (const p of ['press-1', 'press-2']) {
      const r = await post(p, VI, { command: 'power-on' });
      assert.equal(r.status, 403, p);
      assert.match((await r.json()).error, /not permitted: role viewer may not command/);
      const st = await fetch(`http://127.0.0.1:${b.port}/api/status?press=${p}`, { headers: { Authorization: `Bearer ${VI}` } });
      const j = await st.json();
      assert.equal(j.role, 'viewer');
      assert.equal(j.press_id, p);
    }
    // The operator commands the press it names (reset-stats: accepted in any state).
    const r = await post('press-2', OP, { command: 'reset-stats' });
    assert.equal(r.status, 200);
    await until(() => taken(fake2) === n2 + 1, 3000, 50, 'press-2 took the operator\'s command');
    assert.equal(taken(fake1), n1, 'press-1 took none');
  } finally {
    await stop(b.child);
    fs.rmSync(dir, { recursive: true, force: true });
  }
});
