// The shift-long soak (label soak, `make soak`; not in `make test`): `press-cell --live --hmi` as
// an operator starts it, for SOAK_MINUTES (default 30) with the page open in headless Chromium,
// 3 DDS readers (`pressctl record` for the whole run), SOAK_UPLOADS profile uploads (default 1000
// for 30 minutes, in proportion for a shorter run; soft-motion and link stored again, every 25th
// one activated, so that the profile swaps at TDC between the two) and periodic commands (status,
// reset-stats, select). soft-motion and link press the same deep-drawing blank (the plant's,
// from soft-motion); crank, a blanking profile without a forming force, would meet that blank at
// full speed and trip on torque saturation, truly (the plant's torque saturates). Checks:
//   - no trip: no alarm is raised but the emergency stop this test presses (a trip here would be
//     a deviation of a cell whose plant steps on the runtime's frames; test_fault_truth checks
//     the realtime ones against the plant's truth);
//   - no lost trace points at the page: in the trace rows the page received over its WebSocket,
//     no gap in the press's time wider than SOAK_GAP_MS (12 ms; the bridge keeps every 4th
//     cycle, 4 ms apart) anywhere: a PressState sample lost between the runtime and the bridge
//     is such a gap as much as one lost across a frame the bridge skipped for the page (both are
//     counted, and printed apart);
//   - press-runtime's and press-hmi-bridge's RSS flat: growth from the sample at 20 % of the run
//     (the warm-up: start-up allocations, the first uploads' and the readers' buffers are done by
//     then) to the end below 5 %;
//   - at 60 % of the run, EMERGENCY STOP from the page -> ErrorStop and its alarm on the page ->
//     Reset, Power on, Start from the page -> stroking again, the cell up;
//   - every upload accepted, every reader's recording complete, press-cell's exit 0 on SIGTERM.
// Each figure is printed as a `measured:` line. Exit 0 pass, 1 fail, 77 skipped (not built).
'use strict';
const assert = require('node:assert/strict');
const { spawn, execFile } = require('node:child_process');
const fs = require('node:fs');
const path = require('node:path');
const { launch, SRC } = require('./browser');
const { BIN, missingPrograms, startLiveCell, stopCell, stateRe, rssKb, alive } = require('./cell');

const MINUTES = Number(process.env.SOAK_MINUTES || 30);
const UPLOADS = Number(process.env.SOAK_UPLOADS || Math.round((1000 * MINUTES) / 30));
const GAP_MS = Number(process.env.SOAK_GAP_MS || 12);
const ART = process.env.HMI_ARTIFACTS || path.resolve('artifacts');

function step(msg) { process.stdout.write(`soak: ${msg}\n`); }
function measured(msg) { process.stdout.write(`measured: ${msg}\n`); }
const sleep = (ms) => new Promise((r) => setTimeout(r, ms));

// The alarms raised in the runtime's log but the emergency stop (alarm 8) this test presses.
function tripsIn(log) {
  return log.split('\n').filter((l) => /alarm \d+ raised/.test(l) && !/alarm 8 raised/.test(l));
}

// Runs a program to its end; resolves with {code, out}.
function run(cmd, args, timeoutMs = 60000) {
  return new Promise((resolve) => {
    execFile(cmd, args, { timeout: timeoutMs, maxBuffer: 1 << 22 }, (err, stdout, stderr) => {
      resolve({ code: err ? (typeof err.code === 'number' ? err.code : -1) : 0, out: `${stdout}${stderr}` });
    });
  });
}

async function main() {
  const missing = missingPrograms();
  if (missing) {
    step(`SKIP: ${missing}`);
    return 77;
  }
  if (!(MINUTES > 0) || !(UPLOADS >= 0)) throw new Error(`SOAK_MINUTES ${MINUTES} / SOAK_UPLOADS ${UPLOADS}: positive numbers`);
  const durMs = MINUTES * 60000;
  step(`${MINUTES} min, ${UPLOADS} uploads, trace gaps wider than ${GAP_MS} ms count as lost points`);
  const c = await startLiveCell([], { holdSeconds: Math.ceil(durMs / 1000) + 600 });
  const dom = ['--domain', String(c.domain), '--timeout', '20'];
  const ctl = path.join(BIN, 'pressctl');
  const readers = [];
  let browser, page;
  let stopping = false; // set when the run fails: the upload loops end with it
  try {
    const kids = c.pids();
    const rtPid = kids['press-runtime'], brPid = kids['press-hmi-bridg'];
    assert.ok(rtPid && brPid && kids['press-plant'], `the cell's children: ${JSON.stringify(kids)}`);
    step(`press-cell ${c.cell.child.pid} on domain ${c.domain}, page ${c.base}/, runtime ${rtPid}, bridge ${brPid}`);

    // Three DDS readers for the whole run.
    const recSeconds = Math.ceil(durMs / 1000) + 5;
    for (let i = 0; i < 3; i++) {
      const out = path.join(c.out, `reader-${i}.csv`);
      const p = spawn(ctl, ['record', '--seconds', String(recSeconds), '--out', out, ...dom], { stdio: ['ignore', 'pipe', 'pipe'] });
      p.log = '';
      p.stdout.on('data', (d) => { p.log = (p.log + d).slice(-2000); });
      p.stderr.on('data', (d) => { p.log = (p.log + d).slice(-2000); });
      p.done = new Promise((res) => p.on('close', (code, sig) => res({ code, sig })));
      readers.push({ p, out });
    }

    // The page, and every trace row it receives.
    browser = await launch();
    // A point is lost at the page wherever the press's time between two trace rows is wider
    // than GAP_MS: across a frame the bridge skipped for this client (the per-client cursor
    // should carry them) or inside a frame (a PressState sample the bridge never got).
    const trace = { frames: 0, rows: 0, lost: 0, lostSkipped: 0, lostMs: 0, sampling: 0, worstGapMs: 0, lastT: null, lastCycle: null, seqGaps: 0, lastSeq: null, sockets: 0 };
    page = await browser.context.newPage();
    page.errors = [];
    page.on('pageerror', (e) => page.errors.push(String(e)));
    page.on('websocket', (ws) => {
      trace.sockets++;
      trace.lastSeq = null;
      ws.on('framereceived', ({ payload }) => {
        let m;
        try { m = JSON.parse(payload); } catch { return; }
        if (m.type !== 'state') return;
        trace.frames++;
        const skipped = trace.lastSeq !== null && m.seq > trace.lastSeq + 1;
        if (skipped) trace.seqGaps += m.seq - trace.lastSeq - 1;
        trace.lastSeq = m.seq;
        let first = true;
        for (const row of m.trace || []) {
          const [cycle, t] = row;
          trace.rows++;
          if (trace.lastT !== null && cycle > trace.lastCycle) {
            const gap = (t - trace.lastT) * 1000;
            if (gap > GAP_MS) {
              trace.lost++;
              trace.lostMs += gap;
              if (first && skipped) trace.lostSkipped++;
              else trace.sampling++;
            }
            if (gap > trace.worstGapMs) trace.worstGapMs = gap;
          }
          trace.lastT = t;
          trace.lastCycle = cycle;
          first = false;
        }
      });
    });
    await page.goto(`${c.base}/`);
    const text = (id) => page.locator(`#${id}`).textContent();
    const axis = (name, ms = 30000) => page.locator('#axis-state', { hasText: stateRe(name) }).waitFor({ timeout: ms });
    await page.locator('#conn-state', { hasText: 'connected' }).waitFor({ timeout: 30000 });
    await axis('SynchronizedMotion');

    // Uploads (stored; every 25th activated, alternating link and soft-motion), commands, RSS.
    const profiles = ['soft-motion', 'link'].map((n) => path.join(SRC, `profiles/${n}.json`));
    const t0 = Date.now();
    const rss = { runtime: [], bridge: [] };
    const rtLogPath = path.join(c.out, 'cell', 'press-runtime.log');
    const sampleRss = () => {
      const t = (Date.now() - t0) / durMs;
      rss.runtime.push([t, rssKb(rtPid)]);
      rss.bridge.push([t, rssKb(brPid)]);
    };
    sampleRss();
    let uploadsOk = 0, uploadsFailed = 0, commandsOk = 0, commandsFailed = 0, activations = 0;
    let nextCommand = 0, nextRss = 0, estopDone = false, k = 0, selects = 0;
    const failures = [];
    // Two uploading clients, paced so that the uploads spread over the run (they go on after
    // its end until all are made when the machine is slower than that).
    const uploader = async () => {
      while (k < UPLOADS && !stopping) {
        const i = k++;
        const due = (i * durMs) / Math.max(UPLOADS, 1);
        if (Date.now() - t0 < due) await sleep(due - (Date.now() - t0));
        const activate = i % 25 === 24;
        const file = activate ? profiles[activations++ % 2 === 0 ? 1 : 0] : profiles[i % 2];
        const r = await run(ctl, ['upload', file, ...(activate ? ['--activate'] : []), ...dom]);
        if (r.code === 0) uploadsOk++;
        else { uploadsFailed++; failures.push(`upload ${i}: exit ${r.code}: ${r.out.trim()}`); }
      }
    };
    const uploaders = [uploader(), uploader()];
    while (Date.now() - t0 < durMs) {
      const el = Date.now() - t0;
      if (!c.cell.child.exited && !alive(rtPid)) throw new Error('press-runtime died');
      if (c.cell.child.exited) throw new Error(`press-cell ended: ${JSON.stringify(c.cell.child.exited)}`);
      if (el >= nextRss) {
        sampleRss();
        nextRss += 10000;
        // A trip ends the run at once (the checks at the end would find it 30 minutes later).
        const tripped = tripsIn(fs.readFileSync(rtLogPath, 'utf8'));
        if (tripped.length) throw new Error(`trip at ${(el / 1000).toFixed(0)} s: ${tripped.join(' | ')}`);
      }
      if (!estopDone && el >= 0.6 * durMs) {
        estopDone = true;
        await page.click('#btn-estop');
        await axis('ErrorStop');
        await page.locator('#alarms li', { hasText: /emergency stop/i }).first().waitFor({ timeout: 15000 });
        step(`EMERGENCY STOP from the page at ${(el / 1000).toFixed(0)} s: axis ${await text('axis-state')}`);
        await sleep(2000);
        for (const [name, pid] of Object.entries(kids)) assert.ok(alive(pid), `${name} is up in ErrorStop`);
        await page.click('#btn-reset');
        await axis('Disabled');
        await page.click('#btn-power-on');
        await axis('Standstill');
        const before = Number(await text('stroke-count'));
        await page.check('#continuous');
        await page.click('#btn-start');
        await axis('SynchronizedMotion');
        await page.waitForFunction((n) => Number(document.getElementById('stroke-count').textContent) > n, before, { timeout: 60000 });
        step(`Reset, Power on, Start from the page: stroking again (strokes ${before} -> ${await text('stroke-count')})`);
        measured('E-stop -> ErrorStop -> reset from the page -> stroking again: done, the cell up');
        continue;
      }
      if (el >= nextCommand) {
        const cmds = [['status', '--json'], ['cmd', 'reset-stats']];
        // Every fourth round a select (stored, swapped at the next TDC).
        if (selects++ % 4 === 3) cmds.push(['cmd', 'select', selects % 8 === 0 ? 'soft-motion' : 'link']);
        for (const a of cmds) {
          const r = await run(ctl, [...a, ...dom]);
          if (r.code === 0) commandsOk++;
          else { commandsFailed++; failures.push(`${a.join(' ')}: exit ${r.code}: ${r.out.trim()}`); }
        }
        nextCommand += 30000;
      }
      await sleep(50);
    }
    await Promise.all(uploaders);
    sampleRss();
    const status = JSON.parse((await run(ctl, ['status', '--json', ...dom])).out);
    step(`end of the run: axis ${status.axis_state}, strokes ${status.stroke_count}, alarms ${JSON.stringify(status.active_alarms)}`);
    await page.screenshot({ path: path.join(ART, 'hmi-soak.png'), fullPage: true }).catch(() => {});
    assert.deepEqual(page.errors, [], 'no uncaught errors in the page');
    await browser.close();
    browser = null;

    // Readers: complete recordings.
    const rows = [];
    for (const r of readers) {
      if (r.p.exitCode === null) r.p.kill('SIGTERM');
      const { code, sig } = await r.p.done;
      const n = fs.existsSync(r.out) ? fs.readFileSync(r.out, 'utf8').split('\n').length - 2 : 0;
      rows.push(n);
      if (!(code === 0 || sig === 'SIGTERM') || n <= 0) failures.push(`reader ${r.out}: exit ${code} ${sig}, ${n} rows: ${r.p.log}`);
    }
    const r = await stopCell(c, 600000); // the report of a 30-minute recording takes a while

    // Trips: every alarm raised in the runtime's log; only the emergency stop was asked for.
    const rtLog = fs.readFileSync(rtLogPath, 'utf8');
    const raised = rtLog.split('\n').filter((l) => /alarm \d+ raised/.test(l));
    const trips = tripsIn(rtLog);
    fs.mkdirSync(ART, { recursive: true });
    fs.writeFileSync(path.join(ART, 'soak-rss.csv'), `fraction_of_run,runtime_rss_kB,bridge_rss_kB\n${rss.runtime.map(([t, v], i) => `${t.toFixed(4)},${v},${rss.bridge[i][1]}`).join('\n')}\n`);
    const growth = (s) => {
      const base = s.find(([t, v]) => t >= 0.2 && v)?.[1];
      const end = [...s].reverse().find(([, v]) => v)?.[1];
      const max = Math.max(...s.map(([, v]) => v || 0));
      return { base, end, max, pct: base ? (100 * (end - base)) / base : NaN };
    };
    const g = { runtime: growth(rss.runtime), bridge: growth(rss.bridge) };
    measured(`duration ${MINUTES} min; strokes ${status.stroke_count}; frames lost ${status.stats.frames_lost}; overruns ${status.stats.overruns} (runtime status at the end)`);
    measured(`uploads ${uploadsOk} accepted, ${uploadsFailed} failed (${activations} activated); commands ${commandsOk} ok, ${commandsFailed} failed`);
    measured(`page: ${trace.frames} frames over ${trace.sockets} WebSocket(s), ${trace.seqGaps} frames skipped by the bridge for it, ${trace.rows} trace rows; trace lost: ${trace.lost} gaps > ${GAP_MS} ms (${trace.lostMs.toFixed(0)} ms of the press's time): ${trace.lostSkipped} across frames skipped for the page, ${trace.sampling} inside frames (samples the bridge did not get); widest gap ${trace.worstGapMs.toFixed(1)} ms`);
    measured(`DDS readers: ${rows.join(', ')} rows recorded`);
    for (const n of ['runtime', 'bridge']) measured(`${n} RSS ${g[n].base} kB at 20 % -> ${g[n].end} kB at the end (${g[n].pct.toFixed(2)} %), max ${g[n].max} kB`);
    measured(`alarms raised: ${raised.length} (${raised.length - trips.length} emergency stop), trips ${trips.length}${trips.length ? `: ${trips.join(' | ')}` : ''}`);
    measured(`press-cell exit after SIGTERM: ${JSON.stringify(r)}`);
    for (const f of failures.slice(0, 10)) step(`failure: ${f}`);
    assert.ok(estopDone, 'the E-stop part ran');
    assert.equal(trips.length, 0, 'no trip');
    assert.equal(trace.lost, 0, 'no trace points lost at the page');
    assert.ok(trace.rows > 0, 'the page received the trace');
    assert.equal(uploadsFailed, 0, 'every upload accepted');
    assert.equal(uploadsOk, UPLOADS, 'every upload made');
    assert.equal(commandsFailed, 0, 'every command answered');
    assert.equal(failures.length, 0, 'every reader complete');
    assert.ok(g.runtime.pct < 5, `press-runtime's RSS grew ${g.runtime.pct.toFixed(2)} % (limit 5 %)`);
    assert.ok(g.bridge.pct < 5, `press-hmi-bridge's RSS grew ${g.bridge.pct.toFixed(2)} % (limit 5 %)`);
    assert.equal(r.code, 0, 'press-cell exit 0 after SIGTERM');
    step('PASS');
    return 0;
  } catch (e) {
    if (page) {
      for (const id of ['conn-state', 'runtime-state', 'axis-state', 'drive-state', 'cmd-result', 'alarms']) {
        step(`page #${id}: ${await page.locator(`#${id}`).textContent().catch(() => '?')}`);
      }
      fs.mkdirSync(ART, { recursive: true });
      await page.screenshot({ path: path.join(ART, 'hmi-soak-failed.png'), fullPage: true }).catch(() => {});
    }
    step(`press-cell output:\n${c.cell.child.log.slice(-30).join('\n')}`);
    c.keep = true;
    throw e;
  } finally {
    stopping = true;
    if (browser) await browser.close();
    for (const r of readers) r.p.kill('SIGKILL');
    await stopCell(c, 30000);
    if (!process.env.SOAK_KEEP && !c.keep) fs.rmSync(c.out, { recursive: true, force: true });
    else step(`kept ${c.out}`);
  }
}

main().then((rc) => { process.exitCode = rc; }, (e) => {
  step(`FAIL: ${e.stack || e}`);
  process.exitCode = 1;
});
