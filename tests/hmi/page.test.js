// The web page in headless Chromium, against the real bridge and the fake runtime
// (tests/hmi/fake_runtime.c): two browsers at once, buttons, stroke counting, the upload
// result, the emergency stop, and reconnection after the bridge restarts. The same page against
// the real cell is tests/hmi/e2e.js.
'use strict';
const { test, before, after } = require('node:test');
const assert = require('node:assert/strict');
const fs = require('node:fs');
const path = require('node:path');
const { startFakeRuntime, startBridge, stop } = require('./procs');
const { launch, open } = require('./browser');

const BRIDGE = process.env.BRIDGE_BIN;
const FAKE = process.env.FAKE_BIN;
const ART = process.env.HMI_ARTIFACTS || path.resolve('artifacts');

let fake, bridge, browser, a, b, url;
const text = (p, id) => p.locator(`#${id}`).textContent();

before(async () => {
  fake = await startFakeRuntime(FAKE);
  bridge = await startBridge(BRIDGE, fake.domain);
  url = `http://127.0.0.1:${bridge.port}/`;
  browser = await launch();
  a = await open(browser.context, url);
  b = await open(browser.context, url);
});

after(async () => {
  if (browser) await browser.close();
  await stop(bridge && bridge.child);
  await stop(fake && fake.child);
});

test('both pages connect and show the live runtime', async () => {
  for (const p of [a, b]) {
    await p.locator('#conn-state', { hasText: 'connected' }).waitFor({ timeout: 20000 });
    await p.locator('#runtime-state', { hasText: 'runtime live' }).waitFor({ timeout: 20000 });
    assert.equal(await text(p, 'axis-state'), 'Disabled');
    assert.equal(await text(p, 'active-profile'), 'fake-default');
    assert.equal(await text(p, 'press-id'), 'press-1');
    // uPlot drew its canvases; the tonnage note comes from /api/capacity.
    assert.equal(await p.locator('#plot-height canvas').count() > 0, true);
    await p.locator('#tonnage-note', { hasText: 'press-50t' }).waitFor({ timeout: 5000 });
    // No console error on load (the favicon was a 404 on every load).
    assert.deepEqual(p.consoleErrors, []);
  }
  const s = await (await fetch(url + 'api/status')).json();
  assert.ok(s.bridge.clients >= 2, `${s.bridge.clients} WebSocket clients`);
});

test('buttons drive the runtime: power, home, start; the other page counts the strokes', async () => {
  await a.click('#btn-start');
  await a.locator('#cmd-result', { hasText: 'start: refused' }).waitFor({ timeout: 5000 });
  await a.click('#btn-power-on');
  await a.locator('#cmd-result', { hasText: 'power-on: accepted' }).waitFor({ timeout: 5000 });
  await a.click('#btn-home');
  await b.locator('#homed', { hasText: 'yes' }).waitFor({ timeout: 5000 });
  await a.fill('#strokes', '3');
  const h0 = await text(b, 'ram-height');
  await a.click('#btn-start');
  await a.locator('#cmd-result', { hasText: 'start: accepted' }).waitFor({ timeout: 5000 });
  // The fake makes one stroke per second; page B sees the count and the ram move.
  await b.waitForFunction(() => Number(document.getElementById('stroke-count').textContent) >= 1, null, { timeout: 5000 });
  await b.waitForFunction((h) => document.getElementById('ram-height').textContent !== h, h0, { timeout: 5000 });
  assert.notEqual(await text(b, 'strokes-remaining'), '0');
});

test('an invalid profile upload shows the runtime reasons', async () => {
  await a.fill('#profile-name', 'too-fast');
  await a.fill('#profile-text', JSON.stringify({ cycle_time_s: 0.1 }));
  await a.click('#btn-upload');
  const res = a.locator('#upload-result[data-accepted="false"]');
  await res.waitFor({ timeout: 5000 });
  assert.match(await text(a, 'upload-verdict'), /too-fast: refused/);
  assert.match(await a.locator('#upload-reasons li').first().textContent(), /cycle_time_s 0\.1 s is outside/);
  // Malformed JSON is refused by the bridge itself, with its message.
  await a.fill('#profile-text', '{"cycle_time_s": ');
  await a.click('#btn-upload');
  await a.locator('#upload-verdict', { hasText: 'upload failed (400)' }).waitFor({ timeout: 5000 });
  assert.match(await text(a, 'upload-verdict'), /malformed JSON/);
});

test('the emergency stop shows on both pages with its alarm', async () => {
  await b.click('#btn-estop');
  for (const p of [a, b]) {
    await p.locator('#axis-state', { hasText: 'ErrorStop' }).waitFor({ timeout: 5000 });
    await p.locator('#alarms li.active', { hasText: 'emergency stop' }).waitFor({ timeout: 5000 });
  }
  fs.mkdirSync(ART, { recursive: true });
  await a.screenshot({ path: path.join(ART, 'hmi-page-fake.png'), fullPage: true });
});

test('the page reconnects by itself after the bridge restarts', async () => {
  const port = bridge.port;
  await stop(bridge.child);
  await a.locator('#conn-state', { hasText: 'reconnecting' }).waitFor({ timeout: 5000 });
  bridge = await startBridge(BRIDGE, fake.domain, ['--listen', `127.0.0.1:${port}`]);
  for (const p of [a, b]) {
    await p.locator('#conn-state', { hasText: 'connected' }).waitFor({ timeout: 20000 });
    await p.locator('#runtime-state', { hasText: 'runtime live' }).waitFor({ timeout: 20000 });
  }
  assert.equal(await text(a, 'axis-state'), 'ErrorStop');
  await a.click('#btn-reset');
  await b.locator('#axis-state', { hasText: 'Disabled' }).waitFor({ timeout: 5000 });
  assert.deepEqual([...a.errors, ...b.errors], [], 'no uncaught errors in the pages');
});

test('without uPlot the page still shows the state and takes commands', async () => {
  const page = await browser.context.newPage();
  page.errors = [];
  page.on('pageerror', (e) => page.errors.push(String(e)));
  await page.route('**/vendor/uPlot.iife.min.js', (r) => r.fulfill({ status: 404, body: 'missing' }));
  await page.goto(url);
  await page.locator('#plot-height', { hasText: 'plots unavailable' }).waitFor({ timeout: 5000 });
  await page.locator('#runtime-state', { hasText: 'runtime live' }).waitFor({ timeout: 20000 });
  await page.click('#btn-power-on');
  await page.locator('#cmd-result', { hasText: 'power-on: accepted' }).waitFor({ timeout: 5000 });
  assert.deepEqual(page.errors, []);
  await page.close();
});
