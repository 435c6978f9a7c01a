// The live cell from the operator's page: `press-cell --live --hmi` (its own start-up: upload,
// power on, home, continuous strokes), headless Chromium on the page. EMERGENCY STOP from the
// page (answered "accepted" by the runtime, twice): the page shows ErrorStop and the alarm, and
// every process of the cell stays up; Reset,
// Power on and Start (continuous) from the page bring the press back to stroking (the stroke
// counter goes on). SIGTERM then stops at TDC and ends press-cell with exit 0.
// Exit 0 pass, 1 fail, 77 skipped (the cell's programs are not built).
'use strict';
const assert = require('node:assert/strict');
const fs = require('node:fs');
const path = require('node:path');
const { launch, open } = require('./browser');
const { missingPrograms, startLiveCell, stopCell, stateRe, alive } = require('./cell');

const ART = process.env.HMI_ARTIFACTS || path.resolve('artifacts');

function step(msg) { process.stdout.write(`live-cell: ${msg}\n`); }

async function main() {
  const missing = missingPrograms();
  if (missing) {
    step(`SKIP: ${missing}`);
    return 77;
  }
  const c = await startLiveCell([], { holdSeconds: 170 });
  let browser, page;
  try {
    const kids = c.pids();
    step(`press-cell ${c.cell.child.pid} up on domain ${c.domain}, page at ${c.base}/; children ${JSON.stringify(kids)}`);
    assert.ok(kids['press-plant'] && kids['press-runtime'] && kids['press-hmi-bridg'], 'three children');
    browser = await launch();
    page = await open(browser.context, `${c.base}/`);
    const text = (id) => page.locator(`#${id}`).textContent();
    const axis = (name) => page.locator('#axis-state', { hasText: stateRe(name) }).waitFor({ timeout: 20000 });
    await page.locator('#conn-state', { hasText: 'connected' }).waitFor({ timeout: 20000 });
    await axis('SynchronizedMotion');
    step(`page: axis ${await text('axis-state')}, strokes ${await text('stroke-count')}`);
    // The header states how the live cell keeps time: on a kernel without PREEMPT_RT, lockstep
    // paced to real time (issue 17); on a realtime kernel, the 1 kHz clocks.
    const kernelRt = fs.existsSync('/sys/kernel/realtime') &&
      fs.readFileSync('/sys/kernel/realtime', 'utf8').trim() === '1';
    const mode = await text('mode');
    step(`page header mode: ${mode}`);
    assert.match(mode, kernelRt ? /realtime/ : /lockstep paced to real time/, 'the header says how the cell keeps time');

    // The reply to the E-stop is the runtime's acceptance, every time (not a gateway timeout of a
    // runtime that went away with the cell): once while stroking, once more in ErrorStop.
    const estopReply = async () => {
      await page.locator('#cmd-result').evaluate((el) => { el.textContent = '-'; });
      await page.click('#btn-estop');
      // The final reply (the page first says the command was sent).
      await page.locator('#cmd-result', { hasText: /estop.*(accepted|refused|error|fail)/i }).waitFor({ timeout: 15000 });
      const t = await text('cmd-result');
      assert.match(t, /estop.*accepted/i, `the E-stop reply: ${t}`);
      return t;
    };
    const reply1 = await estopReply();
    await axis('ErrorStop');
    const reply2 = await estopReply();
    step(`E-stop replies: "${reply1}", then in ErrorStop "${reply2}"`);
    await page.locator('#alarms li', { hasText: /emergency stop/i }).first().waitFor({ timeout: 10000 });
    const alarms = await page.locator('#alarms li').allTextContents();
    step(`after EMERGENCY STOP: axis ${await text('axis-state')}, alarms: ${alarms.slice(0, 3).join(' | ')}`);
    await page.waitForTimeout(2000);
    for (const [name, pid] of Object.entries(kids)) assert.ok(alive(pid), `${name} (pid ${pid}) is still up in ErrorStop`);
    assert.ok(!c.cell.child.exited, `press-cell is still up in ErrorStop (${JSON.stringify(c.cell.child.exited)})`);
    fs.mkdirSync(ART, { recursive: true });
    await page.screenshot({ path: path.join(ART, 'hmi-live-error-stop.png'), fullPage: true });

    await page.click('#btn-reset');
    await axis('Disabled');
    await page.click('#btn-power-on');
    await axis('Standstill');
    const before = Number(await text('stroke-count'));
    await page.check('#continuous');
    await page.click('#btn-start');
    await axis('SynchronizedMotion');
    await page.waitForFunction((n) => Number(document.getElementById('stroke-count').textContent) > n, before, { timeout: 30000 });
    step(`after Reset, Power on, Start: axis ${await text('axis-state')}, strokes ${before} -> ${await text('stroke-count')}`);
    for (const [name, pid] of Object.entries(kids)) assert.ok(alive(pid), `${name} (pid ${pid}) is still up`);
    await page.screenshot({ path: path.join(ART, 'hmi-live-stroking.png'), fullPage: true });
    assert.deepEqual(page.errors, [], 'no uncaught errors in the page');

    await browser.close();
    browser = null;
    const r = await stopCell(c);
    step(`press-cell after SIGTERM: ${JSON.stringify(r)}; its last lines:\n${c.cell.child.log.slice(-6).join('\n')}`);
    assert.equal(r.code, 0, 'press-cell ends with exit 0 after SIGTERM');
    assert.ok(c.cell.child.log.some((l) => /stopping at TDC/.test(l)), 'it stopped at TDC');
    step('PASS');
    return 0;
  } catch (e) {
    if (page) {
      for (const id of ['conn-state', 'runtime-state', 'axis-state', 'drive-state', 'cmd-result', 'alarms']) {
        step(`page #${id}: ${await page.locator(`#${id}`).textContent().catch(() => '?')}`);
      }
      fs.mkdirSync(ART, { recursive: true });
      await page.screenshot({ path: path.join(ART, 'hmi-live-failed.png'), fullPage: true }).catch(() => {});
    }
    step(`press-cell output:\n${c.cell.child.log.slice(-30).join('\n')}`);
    c.keep = true;
    step(`kept ${c.out} (the children's logs)`);
    throw e;
  } finally {
    if (browser) await browser.close();
    await stopCell(c, 20000);
    if (!c.keep) fs.rmSync(c.out, { recursive: true, force: true });
  }
}

main().then((rc) => { process.exitCode = rc; }, (e) => {
  step(`FAIL: ${e.stack || e}`);
  process.exitCode = 1;
});
