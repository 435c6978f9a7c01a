// The live press cell for the browser tests: `press-cell --live --hmi` on a reserved DDS domain
// and a free port, as an operator starts it (no --mode: its own default for the kernel), and
// helpers to read the page and the processes.
'use strict';
const fs = require('node:fs');
const net = require('node:net');
const os = require('node:os');
const path = require('node:path');
const { startAndWait, stop, until } = require('./procs');

const BIN = process.env.PRESS_BIN_DIR;

// The cell's programs, or null with what is missing (the test then skips with 77).
function missingPrograms() {
  const need = ['press-plant', 'press-runtime', 'press-hmi-bridge', 'press-cell', 'pressctl', 'fake_runtime'];
  const missing = need.filter((p) => !fs.existsSync(path.join(BIN || '', p)));
  return !BIN || missing.length ? `not built in ${BIN}: ${missing.join(', ')}` : null;
}

// A TCP port nobody listens on now (the bridge takes it a moment later).
function freePort() {
  return new Promise((resolve, reject) => {
    const s = net.createServer();
    s.once('error', reject);
    s.listen(0, '127.0.0.1', () => { const { port } = s.address(); s.close(() => resolve(port)); });
  });
}

// An axis state name in any of its spellings (ERROR_STOP, ErrorStop, Error stop).
function stateRe(name) {
  const words = name.replace(/([a-z])([A-Z])/g, '$1 $2').split(/[\s_]+/);
  return new RegExp(`^\\s*${words.join('[_ ]?')}\\s*$`, 'i');
}

// Starts press-cell --live --hmi; resolves with {cell, domain, port, base, out, hold, pids()}
// once the press is stroking (the cell's own start-up sequence) and the page is served.
async function startLiveCell(extra = [], { holdSeconds = 600 } = {}) {
  const hold = await startAndWait(path.join(BIN, 'fake_runtime'), ['--reserve-domain', '--hold-domain', '--exit-after', String(holdSeconds)],
    /fake_runtime: domain (\d+)/, { name: 'domain' });
  const domain = Number(hold.match[1]);
  const port = await freePort();
  const out = fs.mkdtempSync(path.join(os.tmpdir(), 'hmi-live-'));
  const cell = await startAndWait(path.join(BIN, 'press-cell'),
    ['--live', '--hmi', '--listen', `127.0.0.1:${port}`, '--domain', String(domain), '--out', path.join(out, 'cell'), ...extra],
    /SynchronizedMotion/, { name: 'press-cell', timeoutMs: 90000 });
  const base = `http://127.0.0.1:${port}`;
  await until(async () => {
    try { const s = await (await fetch(`${base}/api/status`)).json(); return s.status; } catch { return null; }
  }, 30000, 200, 'the runtime status through the bridge');
  // The children, by name, from /proc (press-cell's direct children; comm is cut at 15
  // characters: press-hmi-bridg).
  const pids = () => {
    const found = {};
    for (const d of fs.readdirSync('/proc')) {
      if (!/^\d+$/.test(d)) continue;
      try {
        const st = fs.readFileSync(`/proc/${d}/stat`, 'utf8');
        const m = st.match(/^\d+ \((.*)\) \S+ (\d+)/);
        if (m && Number(m[2]) === cell.child.pid) found[m[1]] = Number(d);
      } catch { /* gone */ }
    }
    return found;
  };
  return { cell, hold, domain, port, base, out, pids };
}

// Resident set size of a process in kB (VmRSS), or null when it is gone.
function rssKb(pid) {
  try {
    const m = fs.readFileSync(`/proc/${pid}/status`, 'utf8').match(/VmRSS:\s+(\d+) kB/);
    return m ? Number(m[1]) : null;
  } catch { return null; }
}

function alive(pid) {
  try { process.kill(pid, 0); return true; } catch { return false; }
}

// SIGTERM to press-cell (stop at TDC, shut down); resolves with its exit {code, sig}.
async function stopCell(c, ms = 60000) {
  const r = await stop(c.cell.child, ms);
  await stop(c.hold.child);
  return r;
}

module.exports = { BIN, missingPrograms, startLiveCell, stopCell, stateRe, rssKb, alive };
