// Two presses in one cell on one web HMI (issue 18): `press-cell --presses 2 --live --hmi` (one
// bridge for press-1 and press-2; each press its own cell: upload, power on, home, continuous
// strokes), headless Chromium on the page. The selector shows both presses stroking; on press-1
// the page stops it and runs 3 strokes while press-2 strokes on (its axis state and counter
// through the bridge's API: the command reached press-1 only); the selector switches to press-2
// without a reload, the page shows press-2's own state and counter, and 3 strokes are run there
// while press-1 stays at rest; back on press-1 its count is where it was. SIGTERM ends the cell
// (exit 0) and each press's summary holds its own strokes, equal to what the page showed.
// Exit 0 pass, 1 fail, 77 skipped (the cell's programs are not built).
'use strict';
const assert = require('node:assert/strict');
const fs = require('node:fs');
const os = require('node:os');
const path = require('node:path');
const { launch, open } = require('./browser');
const { BIN, missingPrograms, stateRe } = require('./cell');
const { startAndWait, stop, until } = require('./procs');
const net = require('node:net');

const ART = process.env.HMI_ARTIFACTS || path.resolve('artifacts');
function step(msg) { process.stdout.write(`presses-cell: ${msg}\n`); }

function freePort() {
  return new Promise((resolve, reject) => {
    const s = net.createServer();
    s.once('error', reject);
    s.listen(0, '127.0.0.1', () => { const { port } = s.address(); s.close(() => resolve(port)); });
  });
}

async function main() {
  const missing = missingPrograms();
  if (missing) {
    step(`SKIP: ${missing}`);
    return 77;
  }
  const hold = await startAndWait(path.join(BIN, 'fake_runtime'), ['--reserve-domain', '--hold-domain', '--exit-after', '380'],
    /fake_runtime: domain (\d+)/, { name: 'domain' });
  const domain = Number(hold.match[1]);
  const port = await freePort();
  const out = fs.mkdtempSync(path.join(os.tmpdir(), 'hmi-presses-'));
  const base = `http://127.0.0.1:${port}`;
  let cell, browser, page, keep = false;
  const status = async (p) => {
    try { return await (await fetch(`${base}/api/status?press=${p}`)).json(); } catch { return null; }
  };
  try {
    cell = await startAndWait(path.join(BIN, 'press-cell'),
      ['--presses', '2', '--live', '--hmi', '--listen', `127.0.0.1:${port}`, '--domain', String(domain), '--out', path.join(out, 'cell')],
      /web HMI at http:\/\/127\.0\.0\.1:\d+\/ \(one bridge for press-1 \.\. press-2/, { name: 'press-cell', timeoutMs: 30000 });
    // Each press's own start-up (upload, power on, home, start) through to stroking.
    for (const p of ['press-1', 'press-2'])
      await until(async () => { const s = await status(p); return s && s.status && s.status.axis_state === 'SynchronizedMotion'; },
        120000, 500, `${p} stroking`);
    step(`press-cell up on domain ${domain}, one bridge at ${base}/ for both presses`);

    browser = await launch();
    page = await open(browser.context, `${base}/`);
    const text = (id) => page.locator(`#${id}`).textContent();
    const axis = (name) => page.locator('#axis-state', { hasText: stateRe(name) }).waitFor({ timeout: 30000 });
    const count = async () => Number(await text('stroke-count'));
    const button = (p) => page.locator(`#press-select button[data-press="${p}"]`);
    await page.locator('#conn-state', { hasText: 'connected' }).waitFor({ timeout: 30000 });
    // The selector: both presses, each with its axis state at a glance.
    for (const p of ['press-1', 'press-2'])
      await page.locator(`#press-select button[data-press="${p}"][data-state="SynchronizedMotion"]`).waitFor({ timeout: 20000 });
    assert.equal(await page.locator('#press-select button').count(), 2, 'two presses in the selector');
    assert.equal(await text('press-id'), 'press-1', 'the first press is shown by default');
    await axis('SynchronizedMotion');
    step(`selector: ${(await page.locator('#press-select').innerText()).replace(/\s+/g, ' ')}`);

    // press-1 from the page: stop at TDC, then 3 strokes; press-2 strokes on meanwhile.
    const p2before = (await status('press-2')).status.stroke_count;
    await page.click('#btn-stop');
    await axis('Standstill');
    assert.equal((await status('press-2')).status.axis_state, 'SynchronizedMotion', 'the stop reached press-1 only');
    const n1 = await count();
    await page.uncheck('#continuous');
    await page.fill('#strokes', '3');
    await page.click('#btn-start');
    await page.locator('#cmd-result', { hasText: /start.*accepted/ }).waitFor({ timeout: 30000 });
    await page.waitForFunction((n) => Number(document.getElementById('stroke-count').textContent) === n + 3 &&
      document.getElementById('axis-state').dataset.state === 'Standstill', n1, { timeout: 90000 });
    const p1final = await count();
    const s2 = (await status('press-2')).status;
    step(`press-1 from the page: stop, then 3 strokes: ${n1} -> ${p1final}; press-2 meanwhile ${s2.axis_state}, strokes ${p2before} -> ${s2.stroke_count}`);
    assert.equal(s2.axis_state, 'SynchronizedMotion', 'press-2 kept stroking');
    assert.ok(s2.stroke_count > p2before, 'press-2 counted on');
    assert.equal((await status('press-1')).status.stroke_count, p1final, 'the API says the same for press-1');
    await page.screenshot({ path: path.join(ART, 'hmi-presses-press-1.png'), fullPage: true });

    // Switch to press-2 without a reload: its own state and counter.
    await page.evaluate(() => { window.__noReload = true; });
    await button('press-2').click();
    await page.locator('#press-id', { hasText: /^press-2$/ }).waitFor({ timeout: 10000 });
    await axis('SynchronizedMotion');
    await page.waitForFunction(() => document.getElementById('stroke-count').textContent !== '-', null, { timeout: 10000 });
    const shown2 = await count(), api2 = (await status('press-2')).status.stroke_count;
    step(`selected press-2: page ${await text('axis-state')}, strokes ${shown2} (API ${api2}); address ${page.url()}`);
    assert.ok(Math.abs(api2 - shown2) <= 1, `the page shows press-2's count (${shown2} vs ${api2})`);
    assert.ok(await page.evaluate(() => window.__noReload === true), 'no reload');
    assert.match(page.url(), /[?&]press=press-2\b/);
    assert.ok(await button('press-2').evaluate((b) => b.classList.contains('selected')));
    await page.click('#btn-stop');
    await axis('Standstill');
    const n2 = await count();
    await page.fill('#strokes', '3');
    await page.click('#btn-start');
    await page.locator('#cmd-result', { hasText: /start.*accepted/ }).waitFor({ timeout: 30000 });
    await page.waitForFunction((n) => Number(document.getElementById('stroke-count').textContent) === n + 3 &&
      document.getElementById('axis-state').dataset.state === 'Standstill', n2, { timeout: 90000 });
    const p2final = await count();
    const s1 = (await status('press-1')).status;
    step(`press-2 from the page: stop, then 3 strokes: ${n2} -> ${p2final}; press-1 meanwhile ${s1.axis_state}, strokes ${s1.stroke_count}`);
    assert.equal(s1.axis_state, 'Standstill', 'press-1 stayed at rest');
    assert.equal(s1.stroke_count, p1final, 'press-1 made no stroke while press-2 was commanded');
    await page.screenshot({ path: path.join(ART, 'hmi-presses-press-2.png'), fullPage: true });

    // Back to press-1: its own count again.
    await button('press-1').click();
    await page.locator('#press-id', { hasText: /^press-1$/ }).waitFor({ timeout: 10000 });
    await page.waitForFunction((n) => Number(document.getElementById('stroke-count').textContent) === n, p1final, { timeout: 10000 });
    step(`back on press-1: strokes ${await count()}`);
    assert.deepEqual(page.errors, [], 'no uncaught errors in the page');
    await browser.close();
    browser = null;

    const r = await stop(cell.child, 60000);
    step(`press-cell after SIGTERM: ${JSON.stringify(r)}`);
    assert.equal(r.code, 0, 'press-cell ends with exit 0');
    for (const [p, shown] of [['press-1', p1final], ['press-2', p2final]]) {
      const dir = path.join(out, 'cell', p);
      const sum = JSON.parse(fs.readFileSync(path.join(dir, 'summary.json'), 'utf8'));
      step(`${p}: summary.json strokes_completed ${sum.strokes_completed}, final state ${sum.final_state} (page: ${shown})`);
      assert.equal(sum.strokes_completed, shown, `${p}: its summary counts the strokes the page showed`);
      assert.equal(sum.final_state, 'Standstill');
      const ids = new Set(fs.readFileSync(path.join(dir, 'cycles.csv'), 'utf8').split('\n').slice(1)
        .filter((l) => l).map((l) => l.split(',')[0]));
      assert.deepEqual([...ids], [p], `${p}: cycles.csv holds its own rows only`);
    }
    assert.ok(fs.existsSync(path.join(out, 'cell', 'bridge.log')), 'one bridge log for the cell');
    step('PASS');
    return 0;
  } catch (e) {
    keep = true;
    if (page) {
      for (const id of ['press-id', 'conn-state', 'axis-state', 'stroke-count', 'cmd-result', 'press-select'])
        step(`page #${id}: ${await page.locator(`#${id}`).innerText().catch(() => '?')}`);
      fs.mkdirSync(ART, { recursive: true });
      await page.screenshot({ path: path.join(ART, 'hmi-presses-failed.png'), fullPage: true }).catch(() => {});
    }
    if (cell) step(`press-cell output:\n${cell.child.log.slice(-30).join('\n')}`);
    step(`kept ${out} (the presses' logs and bridge.log)`);
    throw e;
  } finally {
    if (browser) await browser.close();
    if (cell) await stop(cell.child, 20000);
    await stop(hold.child);
    if (!keep) fs.rmSync(out, { recursive: true, force: true });
  }
}

main().then((rc) => { process.exitCode = rc; }, (e) => {
  step(`FAIL: ${e.stack || e}`);
  process.exitCode = 1;
});
