// End-to-end test of the web HMI against the real cell: `press-cell --live --hmi` starts
// press-plant, press-runtime and press-hmi-bridge on a reserved DDS domain; headless Chromium
// opens the page, powers and homes the press (the ram height changes), starts strokes (they are
// counted), uploads an invalid profile from profiles/invalid/ (the runtime's reason is shown) and
// presses the emergency stop (the axis state changes). The screenshot is kept as
// $HMI_ARTIFACTS/hmi-e2e.png. Exit 0 pass, 1 fail, 77 skipped (the cell's programs not built).
'use strict';
const assert = require('node:assert/strict');
const fs = require('node:fs');
const net = require('node:net');
const os = require('node:os');
const path = require('node:path');
const { startAndWait, stop, until } = require('./procs');
const { launch, open, SRC } = require('./browser');

const BIN = process.env.PRESS_BIN_DIR;
const ART = process.env.HMI_ARTIFACTS || path.resolve('artifacts');
const INVALID = path.join(SRC, 'profiles/invalid/overspeed.json');

function freePort() {
  return new Promise((resolve, reject) => {
    const s = net.createServer();
    s.listen(0, '127.0.0.1', () => { const p = s.address().port; s.close(() => resolve(p)); });
    s.on('error', reject);
  });
}

function step(msg) { process.stdout.write(`e2e: ${msg}\n`); }

async function main() {
  const need = ['press-cell', 'press-plant', 'press-runtime', 'press-hmi-bridge', 'fake_runtime'];
  const missing = need.filter((p) => !fs.existsSync(path.join(BIN || '', p)));
  if (!BIN || missing.length) {
    step(`SKIP: not built in ${BIN}: ${missing.join(', ')}`);
    return 77;
  }
  const hold = await startAndWait(path.join(BIN, 'fake_runtime'), ['--reserve-domain', '--hold-domain', '--exit-after', '110'],
    /fake_runtime: domain (\d+)/, { name: 'domain' });
  const domain = Number(hold.match[1]);
  const port = await freePort();
  const out = fs.mkdtempSync(path.join(os.tmpdir(), 'hmi-e2e-'));
  const base = `http://127.0.0.1:${port}`;
  step(`domain ${domain}, bridge on ${base}, cell output in ${out}`);
  const cell = await startAndWait(path.join(BIN, 'press-cell'),
    ['--live', '--hmi', '--mode', 'realtime', '--domain', String(domain), '--listen', `127.0.0.1:${port}`, '--out', out],
    /./, { name: 'press-cell', timeoutMs: 20000 });
  let browser;
  try {
    // The bridge is up and the runtime's status has reached it.
    await until(async () => {
      try { const s = await (await fetch(`${base}/api/status`)).json(); return s.status && s.state; } catch { return null; }
    }, 30000, 200, 'the runtime status through the bridge');
    step('cell is up');

    browser = await launch();
    const page = await open(browser.context, `${base}/`);
    const text = (id) => page.locator(`#${id}`).textContent();
    await page.locator('#conn-state', { hasText: 'connected' }).waitFor({ timeout: 10000 });
    await page.locator('#runtime-state', { hasText: 'runtime live' }).waitFor({ timeout: 10000 });
    step(`page live: axis ${await text('axis-state')}, drive ${await text('drive-state')}, ram ${await text('ram-height')} mm`);

    // Power on and home: the ram moves (homing runs to the profile's start), and the page shows it.
    await page.click('#btn-power-on');
    await page.locator('#cmd-result', { hasText: 'power-on: accepted' }).waitFor({ timeout: 10000 });
    const heights = new Set();
    const watch = setInterval(async () => { try { heights.add(await text('ram-height')); } catch { /* closing */ } }, 100);
    await page.click('#btn-home');
    await page.locator('#cmd-result', { hasText: 'home: accepted' }).waitFor({ timeout: 10000 });
    await page.locator('#homed', { hasText: 'yes' }).waitFor({ timeout: 30000 });
    step(`homed; ram heights seen: ${[...heights].slice(0, 8).join(', ')}`);

    // Start two strokes: the counter goes up and the ram height keeps changing.
    const before = Number(await text('stroke-count'));
    await page.fill('#strokes', '2');
    await page.click('#btn-start');
    await page.locator('#cmd-result', { hasText: 'start: accepted' }).waitFor({ timeout: 10000 });
    await page.waitForFunction((n) => Number(document.getElementById('stroke-count').textContent) > n, before, { timeout: 30000 });
    clearInterval(watch);
    assert.ok(heights.size >= 5, `the ram height changed on the page (${heights.size} values)`);
    step(`strokes ${before} -> ${await text('stroke-count')}, ${heights.size} ram heights seen`);

    // Upload an invalid profile through the file picker: the runtime's reason is shown.
    await page.setInputFiles('#profile-file', INVALID);
    await page.fill('#profile-name', 'e2e-invalid');
    await page.click('#btn-upload');
    await page.locator('#upload-result[data-accepted="false"]').waitFor({ timeout: 15000 });
    const verdict = await text('upload-verdict');
    const reasons = await page.locator('#upload-reasons li').allTextContents();
    step(`upload: ${verdict}; ${reasons.join(' | ')}`);
    assert.match(verdict, /refused/);
    assert.ok(reasons.length >= 1 && reasons.some((r) => /speed|rad\/s|rpm/i.test(r)), 'the overspeed reason is shown');

    // Emergency stop: the axis state changes and stays in error stop.
    await page.click('#btn-estop');
    await page.locator('#axis-state', { hasText: 'ERROR_STOP' }).waitFor({ timeout: 10000 });
    step(`estop: axis ${await text('axis-state')}, alarms: ${(await page.locator('#alarms li').allTextContents()).slice(0, 3).join(' | ')}`);
    await page.waitForTimeout(500); // let the plots draw the stop
    fs.mkdirSync(ART, { recursive: true });
    await page.screenshot({ path: path.join(ART, 'hmi-e2e.png'), fullPage: true });
    assert.deepEqual(page.errors, [], 'no uncaught errors in the page');
    step(`PASS (screenshot ${path.join(ART, 'hmi-e2e.png')})`);
    return 0;
  } finally {
    if (browser) await browser.close();
    const ex = await stop(cell.child, 10000);
    await stop(hold.child);
    if (process.exitCode) step(`press-cell output:\n${cell.child.log.join('\n')}`);
    step(`press-cell stopped (${JSON.stringify(ex)})`);
  }
}

main().then((rc) => { process.exitCode = rc; }, (e) => {
  step(`FAIL: ${e.stack || e}`);
  process.exitCode = 1;
});
