// The operator's page in headless Chromium at 1366x768 against the real bridge and the fake
// runtime: the readouts, the layout (tonnage monitor without scrolling, 44 px buttons,
// diagnostics folded away), the quick stop's label, and stale values when a link goes down
// (issue 17, items 3 and 5).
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

let fake, bridge, browser, page;
const text = (id) => page.locator(`#${id}`).textContent();
const cmd = (c, extra = {}) => fetch(`http://127.0.0.1:${bridge.port}/api/command`, {
  method: 'POST', headers: { 'Content-Type': 'application/json' }, body: JSON.stringify({ command: c, ...extra }),
});

before(async () => {
  fake = await startFakeRuntime(FAKE);
  bridge = await startBridge(BRIDGE, fake.domain);
  browser = await launch([], { width: 1366, height: 768 });
  page = await open(browser.context, `http://127.0.0.1:${bridge.port}/`);
  await page.locator('#link-state', { hasText: 'links up' }).waitFor({ timeout: 30000 });
});

after(async () => {
  if (browser) await browser.close();
  await stop(bridge && bridge.child);
  if (fake && fake.child && !fake.child.exited) process.kill(fake.child.pid, 'SIGCONT');
  await stop(fake && fake.child);
});

test('readouts: crank angle, crank speed in rad/s and spm, motor torque, measured force, last stroke peak', async () => {
  assert.equal((await cmd('power-on')).status, 200);
  assert.equal((await cmd('home')).status, 200);
  await page.locator('#homed', { hasText: 'yes' }).waitFor({ timeout: 10000 });
  assert.equal((await cmd('start', { continuous: true })).status, 200);
  // The fake strokes once a second with 255 kN at BDC; after a whole stroke the peak shows.
  await page.locator('#peak-force', { hasText: 'kN capacity' }).waitFor({ timeout: 15000 });
  const num = /^-?\d+(\.\d+)?$/;
  for (const id of ['crank-angle', 'crank-speed', 'crank-spm', 'motor-torque', 'force-measured', 'ram-height']) {
    assert.match(await text(id), num, id);
  }
  const deg = Number(await text('crank-angle'));
  assert.ok(deg >= 0 && deg < 360, `crank angle ${deg} deg`);
  // Peak of the fake's force (250 kN x 1.02 at the bottom, in 1 mm bins) against the envelope.
  const m = (await text('peak-force')).match(/^([\d.]+) kN of (\d+) kN capacity at (\d+) mm \((\d+) %\)$/);
  assert.ok(m, await text('peak-force'));
  assert.ok(Number(m[1]) > 200 && Number(m[1]) <= 255.1, `peak ${m[1]} kN`);
  assert.ok(Number(m[2]) > 0 && Number(m[2]) <= 490.4, `capacity ${m[2]} kN`);
  // Axis states by their PLCopen names, as pressctl prints them.
  assert.equal(await text('axis-state'), 'SynchronizedMotion');
  // A value that rounds to zero never shows as "-0.000".
  assert.equal(await page.evaluate(() => fmt(-0.0001, 3)), '0.000');
  assert.equal(await page.evaluate(() => fmt(-0.2, 1)), '-0.2');
  assert.doesNotMatch(await text('following-error'), /^-0\.0+$/);
});

test('layout at 1366x768: the tonnage monitor without scrolling, 44 px buttons, diagnostics folded', async () => {
  const box = await page.locator('#plot-tonnage canvas').first().boundingBox();
  assert.ok(box && box.y >= 0 && box.y + box.height <= 768, `tonnage plot at ${JSON.stringify(box)}`);
  assert.equal(await page.evaluate(() => window.scrollY), 0);
  for (const b of await page.locator('button:visible').all()) {
    const r = await b.boundingBox();
    assert.ok(r.height >= 44 && r.width >= 44, `${await b.textContent()}: ${r.width}x${r.height} px`);
  }
  fs.mkdirSync(ART, { recursive: true });
  await page.screenshot({ path: path.join(ART, 'hmi-operator-1366x768.png') });
  // Developer figures (latency, the server's config path) are in a closed <details>.
  assert.equal(await page.locator('#diagnostics').evaluate((d) => d.open), false);
  assert.equal(await page.locator('#config-path').isVisible(), false);
  await page.click('#diagnostics summary');
  await page.locator('#config-path', { hasText: 'press-50t.ini' }).waitFor({ timeout: 5000 });
  await page.click('#diagnostics summary');
  // The stop button is a software quick stop, and says so.
  assert.match(await text('btn-estop'), /software quick stop/i);
  assert.match(await text('estop-note'), /not an emergency stop/);
});

test('stale values are greyed with their age, and the page says which link is down', async () => {
  const stale = () => page.locator('#main').evaluate((m) => m.classList.contains('stale'));
  await page.locator('#link-state', { hasText: 'links up' }).waitFor({ timeout: 10000 });
  // The runtime stops answering (its process frozen): frames still come, its status ages.
  process.kill(fake.child.pid, 'SIGSTOP');
  try {
    await page.locator('#link-state', { hasText: 'runtime link down' }).waitFor({ timeout: 10000 });
    assert.equal(await stale(), true);
    assert.match(await page.locator('#ram-height').getAttribute('data-age'), /^\d+\.\d s old$/);
    const grey = await page.locator('#ram-height').evaluate((e) => getComputedStyle(e).color);
    assert.equal(grey, 'rgb(156, 163, 175)');
  } finally {
    process.kill(fake.child.pid, 'SIGCONT');
  }
  await page.locator('#link-state', { hasText: 'links up' }).waitFor({ timeout: 10000 });
  assert.equal(await page.locator('#ram-height').getAttribute('data-age'), '');
  // The bridge goes away: the page must not show "runtime live" beside stale values.
  await stop(bridge.child);
  await page.locator('#link-state', { hasText: 'bridge link down' }).waitFor({ timeout: 10000 });
  assert.equal(await stale(), true);
  assert.notEqual(await text('runtime-state'), 'runtime live');
  assert.deepEqual(page.errors, []);
});
