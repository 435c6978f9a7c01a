// End-to-end test of the web HMI against the real cell: press-plant, press-runtime and
// press-hmi-bridge started with the agreed command lines on a reserved DDS domain (lockstep by
// default: deterministic on a loaded machine; HMI_E2E_MODE=realtime for the 1 kHz clock).
// Headless Chromium opens the page and, with the page's own controls only: uploads
// profiles/soft-motion.json through the file picker (accepted, activated), powers on and homes
// (the ram height changes), starts two strokes (they are counted), uploads an invalid profile
// (profiles/invalid/overspeed.json: the runtime's reason is shown) and presses the emergency
// stop (the axis state changes). The screenshot is kept as $HMI_ARTIFACTS/hmi-e2e.png.
// `press-cell --live --hmi` runs its own power-on/home/start sequence, so it is not used here.
// Exit 0 pass, 1 fail, 77 skipped (the cell's programs are not built).
'use strict';
const assert = require('node:assert/strict');
const fs = require('node:fs');
const os = require('node:os');
const path = require('node:path');
const { startAndWait, startBridge, stop, until } = require('./procs');
const { launch, open, SRC } = require('./browser');

const BIN = process.env.PRESS_BIN_DIR;
const ART = process.env.HMI_ARTIFACTS || path.resolve('artifacts');
const VALID = path.join(SRC, 'profiles/soft-motion.json');
const INVALID = path.join(SRC, 'profiles/invalid/overspeed.json');
const MODE = process.env.HMI_E2E_MODE || 'lockstep';

function step(msg) { process.stdout.write(`e2e: ${msg}\n`); }

async function main() {
  const need = ['press-plant', 'press-runtime', 'press-hmi-bridge', 'fake_runtime'];
  const missing = need.filter((p) => !fs.existsSync(path.join(BIN || '', p)));
  if (!BIN || missing.length) {
    step(`SKIP: not built in ${BIN}: ${missing.join(', ')}`);
    return 77;
  }
  const hold = await startAndWait(path.join(BIN, 'fake_runtime'), ['--reserve-domain', '--hold-domain', '--exit-after', '110'],
    /fake_runtime: domain (\d+)/, { name: 'domain' });
  const domain = Number(hold.match[1]);
  const out = fs.mkdtempSync(path.join(os.tmpdir(), 'hmi-e2e-'));
  step(`domain ${domain}, mode ${MODE}, state in ${out}`);
  const common = ['--domain', String(domain)];
  const procs = [];
  let browser, page;
  try {
    procs.push(await startAndWait(path.join(BIN, 'press-plant'), [...common, '--mode', MODE, '--profile', VALID],
      /press-plant: .* on domain/, { name: 'press-plant' }));
    // A page watched by a person (and by this test, every 100 ms) needs a press that moves at a
    // watchable pace: lockstep at most 2 x real time (unpaced it runs some 20 x).
    const pace = MODE === 'lockstep' ? ['--lockstep-max-speed', '2'] : [];
    procs.push(await startAndWait(path.join(BIN, 'press-runtime'), [...common, '--mode', MODE, ...pace, '--state-dir', path.join(out, 'state')],
      /press-runtime: .* on domain/, { name: 'press-runtime' }));
    const bridge = await startBridge(path.join(BIN, 'press-hmi-bridge'), domain);
    procs.push(bridge);
    const base = `http://127.0.0.1:${bridge.port}`;
    // The runtime's status has reached the bridge.
    await until(async () => {
      try { const s = await (await fetch(`${base}/api/status`)).json(); return s.status; } catch { return null; }
    }, 30000, 200, 'the runtime status through the bridge');
    step(`cell is up, bridge on ${base}`);

    browser = await launch();
    page = await open(browser.context, `${base}/`);
    const text = (id) => page.locator(`#${id}`).textContent();
    await page.locator('#conn-state', { hasText: 'connected' }).waitFor({ timeout: 20000 });
    await page.locator('#runtime-state', { hasText: 'runtime live' }).waitFor({ timeout: 20000 });
    step(`page live: axis ${await text('axis-state')}, drive ${await text('drive-state')}, ram ${await text('ram-height')} mm`);

    // Upload a valid profile with the file picker and activate it.
    await page.setInputFiles('#profile-file', VALID);
    await page.check('#profile-activate');
    await page.click('#btn-upload');
    await page.locator('#upload-result[data-accepted="true"]').waitFor({ timeout: 15000 });
    step(`upload: ${await text('upload-verdict')}`);
    await page.locator('#active-profile', { hasText: 'soft-motion' }).or(page.locator('#queued-profile', { hasText: 'soft-motion' })).first().waitFor({ timeout: 10000 });
    await page.uncheck('#profile-activate');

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
    await page.locator('#axis-state', { hasText: 'ErrorStop' }).waitFor({ timeout: 10000 });
    step(`estop: axis ${await text('axis-state')}, alarms: ${(await page.locator('#alarms li').allTextContents()).slice(0, 3).join(' | ')}`);
    await page.waitForTimeout(500); // let the plots draw the stop
    fs.mkdirSync(ART, { recursive: true });
    await page.screenshot({ path: path.join(ART, 'hmi-e2e.png'), fullPage: true });
    assert.deepEqual(page.errors, [], 'no uncaught errors in the page');
    step(`PASS (screenshot ${path.join(ART, 'hmi-e2e.png')})`);
    return 0;
  } catch (e) {
    if (page) {
      // What the operator would have seen, for the log and as a picture.
      const ids = ['conn-state', 'runtime-state', 'axis-state', 'drive-state', 'homed', 'stroke-count', 'cmd-result', 'upload-result', 'alarms'];
      for (const id of ids) step(`page #${id}: ${await page.locator(`#${id}`).textContent().catch(() => '?')}`);
      fs.mkdirSync(ART, { recursive: true });
      await page.screenshot({ path: path.join(ART, 'hmi-e2e-failed.png'), fullPage: true }).catch(() => {});
    }
    for (const p of procs) step(`${p.child.spawnargs[0]} output:\n${p.child.log.slice(-30).join('\n')}`);
    throw e;
  } finally {
    if (browser) await browser.close();
    for (const p of procs.reverse()) await stop(p.child, 10000);
    await stop(hold.child);
    fs.rmSync(out, { recursive: true, force: true });
  }
}

main().then((rc) => { process.exitCode = rc; }, (e) => {
  step(`FAIL: ${e.stack || e}`);
  process.exitCode = 1;
});
