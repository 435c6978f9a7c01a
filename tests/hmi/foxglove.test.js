// The Foxglove WebSocket protocol of press-hmi-bridge (hmi-bridge/src/bridge_foxglove.c) with the
// npm package @foxglove/ws-protocol's own client, against the real bridge and the fake runtime
// (PressState at 500 Hz, RuntimeStatus at 10 Hz, alarms): subprotocol foxglove.websocket.v1 on
// the bridge's port at path "/", JSON channels <press_id>/PressState, RuntimeStatus, Alarm and
// TonnageTrace with JSON Schemas whose properties are the IDL's field names, PressState at
// 100 Hz or more. Run by ctest as `node --experimental-websocket --test` (Node 20's WebSocket).
'use strict';
const { test, before, after } = require('node:test');
const assert = require('node:assert/strict');
const { FoxgloveClient } = require('../../hmi-bridge/web/node_modules/@foxglove/ws-protocol');
const { startFakeRuntime, startBridge, stop, until } = require('./procs');

const BRIDGE = process.env.BRIDGE_BIN;
const FAKE = process.env.FAKE_BIN;
let fake, bridge;

// The fields of press::PressState in idl/press.idl, in order.
const PRESS_STATE_FIELDS = ['press_id', 'cycle', 'time_s', 'ram_height_cmd_m', 'ram_height_act_m',
  'ram_speed_cmd_m_s', 'crank_angle_cmd_rad', 'crank_angle_act_rad', 'crank_speed_cmd_rad_s',
  'crank_speed_act_rad_s', 'motor_torque_ff_Nm', 'motor_torque_act_Nm', 'force_est_N',
  'following_error_m', 'following_error_motor_rad', 'axis_state', 'stroke_count', 'stroke_phase',
  'statusword', 'in_touch', 'force_learned_N'];

before(async () => {
  assert.ok(BRIDGE && FAKE, 'BRIDGE_BIN and FAKE_BIN come from ctest (tests/hmi.cmake)');
  fake = await startFakeRuntime(FAKE, ['--alarm-flood']);
  bridge = await startBridge(BRIDGE, fake.domain, ['--max-clients', '4']);
});

after(async () => {
  await stop(bridge && bridge.child);
  await stop(fake && fake.child);
});

function connect() {
  const ws = new WebSocket(`ws://127.0.0.1:${bridge.port}/`, [FoxgloveClient.SUPPORTED_SUBPROTOCOL]);
  return { ws, client: new FoxgloveClient({ ws }) };
}

test('advertises the press channels with JSON Schemas named as the IDL', async () => {
  const { client } = connect();
  const info = new Promise((res) => client.on('serverInfo', res));
  const adv = new Promise((res) => client.on('advertise', res));
  const si = await info;
  assert.equal(si.name, 'press-hmi-bridge');
  assert.deepEqual(si.supportedEncodings, ['json']);
  const chans = await adv;
  const byTopic = Object.fromEntries(chans.map((c) => [c.topic, c]));
  for (const t of ['PressState', 'RuntimeStatus', 'Alarm', 'TonnageTrace']) {
    const c = byTopic[`press-1/${t}`];
    assert.ok(c, `channel press-1/${t}`);
    assert.equal(c.encoding, 'json');
    assert.equal(c.schemaEncoding, 'jsonschema');
    assert.equal(c.schemaName, `press.${t}`);
    assert.equal(JSON.parse(c.schema).type, 'object');
  }
  const ps = JSON.parse(byTopic['press-1/PressState'].schema);
  assert.deepEqual(Object.keys(ps.properties), PRESS_STATE_FIELDS);
  const rs = JSON.parse(byTopic['press-1/RuntimeStatus'].schema);
  for (const f of ['press_id', 'cycle', 'axis_state', 'drive_state', 'active_profile', 'stats']) {
    assert.ok(rs.properties[f], `RuntimeStatus schema has ${f}`);
  }
  client.close();
});

test('PressState at 100 Hz or more, RuntimeStatus, Alarm and the tonnage trace, fields as the schema', async () => {
  const { client } = connect();
  const chans = await new Promise((res) => client.on('advertise', res));
  const ids = {};
  const got = {};
  const seen = { PressState: [], RuntimeStatus: [], Alarm: [], TonnageTrace: [] };
  for (const c of chans) {
    const name = c.topic.split('/')[1];
    ids[client.subscribe(c.id)] = { name, schema: JSON.parse(c.schema) };
  }
  client.on('message', ({ subscriptionId, data }) => {
    const { name } = ids[subscriptionId];
    const text = new TextDecoder().decode(data);
    seen[name].push({ t: performance.now(), msg: JSON.parse(text) });
    got[name] = true;
  });
  // The fake raises an alarm now and then; wait until every channel has spoken, then measure
  // the PressState rate over 2 s (the bridge forwards the newest sample at up to 200 Hz; the
  // fake publishes at 500 Hz).
  await until(async () => got.PressState && got.RuntimeStatus && got.TonnageTrace, 10000, 50,
    'PressState, RuntimeStatus and TonnageTrace messages');
  const n0 = seen.PressState.length;
  const t0 = performance.now();
  await new Promise((r) => setTimeout(r, 2000));
  const rate = (seen.PressState.length - n0) / ((performance.now() - t0) / 1000);
  console.log(`measured: foxglove: PressState ${rate.toFixed(0)} Hz over 2 s, ` +
    `RuntimeStatus ${seen.RuntimeStatus.length}, TonnageTrace ${seen.TonnageTrace.length}, ` +
    `Alarm ${seen.Alarm.length} messages`);
  assert.ok(rate >= 100, `PressState at ${rate.toFixed(0)} Hz (100 Hz or more expected)`);
  for (const [, { name, schema }] of Object.entries(ids)) {
    for (const { msg } of seen[name].slice(-3)) {
      assert.deepEqual(Object.keys(msg).sort(), Object.keys(schema.properties).sort(), `${name} fields`);
    }
  }
  const s = seen.PressState.at(-1).msg;
  assert.equal(s.press_id, 'press-1');
  assert.ok(s.ram_height_act_m >= 0 && s.ram_height_act_m <= 0.2001, `ram height ${s.ram_height_act_m}`);
  const cycles = seen.PressState.map((e) => e.msg.cycle);
  assert.ok(cycles.every((c, i) => i === 0 || c > cycles[i - 1]), 'PressState cycles increase');
  client.close();
});

test('a WebSocket on / without the Foxglove subprotocol is refused', async () => {
  const ws = new WebSocket(`ws://127.0.0.1:${bridge.port}/`);
  const outcome = await new Promise((res) => {
    ws.onopen = () => res('open');
    ws.onerror = () => res('error');
  });
  assert.equal(outcome, 'error');
});

test('a 16 MiB frame on / is refused from its header (1009), the bridge RSS does not grow', async () => {
  // civetweb's reader, which served "/" before, read a frame whole into a buffer of the length
  // its header declared before the 4096-byte limit applied (and never answered a header whose
  // payload did not come); the bridge's own reader refuses it from the header.
  const { WsClient } = require('./wsclient');
  const fs = require('node:fs');
  const rss = () => Number(fs.readFileSync(`/proc/${bridge.child.pid}/status`, 'utf8').match(/VmRSS:\s+(\d+)/)[1]);
  const proto = { 'Sec-WebSocket-Protocol': FoxgloveClient.SUPPORTED_SUBPROTOCOL };
  const rss0 = rss();
  const res = [];
  for (const withPayload of [false, true]) {
    const c = await WsClient.connect(bridge.port, { path: '/', headers: proto });
    c.on('error', () => {});
    const closed = c.closedWithin(10000);
    c.sendFrame(1, Buffer.alloc(0), { declaredLength: 16 * 1024 * 1024 });
    if (withPayload) c.sock.write(Buffer.alloc(16 * 1024 * 1024, 0x61));
    res.push(await closed);
    c.destroy();
  }
  const grown = rss() - rss0;
  console.log(`# Foxglove: 16 MiB frames declared: closes ${JSON.stringify(res)}; bridge RSS ${rss0} -> ${rss0 + grown} kB`);
  assert.equal(res[0].code, 1009, JSON.stringify(res[0]));
  assert.match(res[0].reason, /message of 16777216 bytes exceeds the limit of 4096 bytes \(refused from its header\)/);
  assert.ok(res[1].code === 1009 || res[1].code === 1006, JSON.stringify(res[1]));
  assert.ok(grown < 16384, `bridge RSS grew by ${grown} kB`);
  // And the protocol still works on a new connection.
  const { ws, client } = connect();
  await new Promise((r) => client.on('advertise', r));
  ws.close();
});
