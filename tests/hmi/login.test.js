// The bridge's login (--auth-tokens) in headless Chromium, against the real bridge and the fake
// runtime: a viewer's page (token in its address) shows the live press without the command and
// upload controls, and the bridge refuses its POSTs; an operator's page has them and commands;
// a page without a token gets no data ("login required").
'use strict';
const { test, before, after } = require('node:test');
const assert = require('node:assert/strict');
const fs = require('node:fs');
const os = require('node:os');
const path = require('node:path');
const { startFakeRuntime, startBridge, stop } = require('./procs');
const { launch, open } = require('./browser');

const BRIDGE = process.env.BRIDGE_BIN;
const FAKE = process.env.FAKE_BIN;
const OP = 'operator-token-0123456789abcdef';
const VI = 'viewer-token-0123456789abcdef';

let fake, bridge, browser, dir, url;

before(async () => {
  dir = fs.mkdtempSync(path.join(os.tmpdir(), 'press-login-'));
  fs.writeFileSync(path.join(dir, 'tokens'), `operator ${OP} lead\nviewer ${VI} panel\n`);
  fake = await startFakeRuntime(FAKE);
  bridge = await startBridge(BRIDGE, fake.domain, ['--auth-tokens', path.join(dir, 'tokens')]);
  url = `http://127.0.0.1:${bridge.port}/`;
  browser = await launch();
});

after(async () => {
  if (browser) await browser.close();
  await stop(bridge && bridge.child);
  await stop(fake && fake.child);
  if (dir) fs.rmSync(dir, { recursive: true, force: true });
});

test('a viewer sees the press but no command buttons, and its POSTs are refused', async () => {
  const p = await open(browser.context, `${url}?token=${VI}`);
  await p.locator('#runtime-state', { hasText: 'runtime live' }).waitFor({ timeout: 20000 });
  await p.waitForFunction(() => document.body.dataset.role === 'viewer', null, { timeout: 10000 });
  assert.equal(await p.locator('#btn-power-on').isVisible(), false);
  assert.equal(await p.locator('#btn-estop').isVisible(), false);
  assert.equal(await p.locator('#btn-upload').isVisible(), false);
  assert.equal(await p.locator('#axis-state').textContent(), 'Disabled');
  const r = await fetch(url + 'api/command', {
    method: 'POST',
    headers: { 'Content-Type': 'application/json', Authorization: `Bearer ${VI}` },
    body: JSON.stringify({ command: 'power-on' }),
  });
  assert.equal(r.status, 403);
  assert.match((await r.json()).error, /not permitted: role viewer may not command/);
  await p.close();
});

test('an operator has the buttons and commands', async () => {
  const p = await open(browser.context, `${url}#token=${OP}`);
  await p.waitForFunction(() => document.body.dataset.role === 'operator', null, { timeout: 10000 });
  assert.equal(await p.locator('#btn-power-on').isVisible(), true);
  await p.click('#btn-power-on');
  await p.locator('#cmd-result', { hasText: 'power-on: accepted' }).waitFor({ timeout: 5000 });
  await p.close();
});

test('without a token the page gets no data', async () => {
  const p = await open(browser.context, url);
  await p.locator('#conn-state', { hasText: /login required|reconnecting/ }).waitFor({ timeout: 10000 });
  assert.equal((await fetch(url + 'api/status')).status, 401);
  await p.close();
});
