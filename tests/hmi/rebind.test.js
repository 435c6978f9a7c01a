// DNS rebinding, in a real browser: a page served under an attacker's name that resolves to
// 127.0.0.1 must get nothing from the bridge and must not command the press through the
// operator's browser (issue 17). The real bridge and the fake runtime; Chromium's
// --host-resolver-rules stands in for the attacker's DNS answer.
'use strict';
const { test, before, after } = require('node:test');
const assert = require('node:assert/strict');
const { startFakeRuntime, startBridge, stop } = require('./procs');
const { launch } = require('./browser');

const BRIDGE = process.env.BRIDGE_BIN;
const FAKE = process.env.FAKE_BIN;

let fake, bridge;

before(async () => {
  fake = await startFakeRuntime(FAKE);
  bridge = await startBridge(BRIDGE, fake.domain);
});

after(async () => {
  await stop(bridge && bridge.child);
  await stop(fake && fake.child);
});

test('a page at a rebound name cannot command the press (DNS rebinding)', async () => {
  // The attacker's name resolves to 127.0.0.1, so the page, its fetches and its WebSocket reach
  // the bridge from the operator's browser as same-origin requests of press-hmi.attacker.example.
  const sent = () => fake.child.log.filter((l) => /fake_runtime: command/.test(l)).length;
  const n0 = sent();
  const evil = await launch(['--host-resolver-rules=MAP press-hmi.attacker.example 127.0.0.1']);
  try {
    const page = await evil.context.newPage();
    const resp = await page.goto(`http://press-hmi.attacker.example:${bridge.port}/`);
    assert.equal(resp.status(), 403, 'the page itself is refused');
    assert.match(await resp.text(), /Host 'press-hmi\.attacker\.example:\d+' is not this bridge/);
    const r = await page.evaluate(async () => {
      const x = await fetch('/api/command', { method: 'POST', headers: { 'Content-Type': 'application/json' }, body: '{"command":"halt"}' });
      return { status: x.status, body: await x.text() };
    });
    assert.equal(r.status, 403, r.body);
    const ws = await page.evaluate(() => new Promise((res) => {
      const w = new WebSocket(`ws://${location.host}/ws`);
      w.onopen = () => res('open');
      w.onclose = (e) => res(`closed ${e.code}`);
    }));
    assert.equal(ws, 'closed 1006', 'the WebSocket handshake is refused');
    // The same browser at the bridge's own address gets the page.
    const own = await evil.context.newPage();
    assert.equal((await own.goto(`http://127.0.0.1:${bridge.port}/`)).status(), 200);
  } finally {
    await evil.close();
  }
  await new Promise((res) => setTimeout(res, 300));
  assert.equal(sent(), n0, 'no command reached the runtime');
});
