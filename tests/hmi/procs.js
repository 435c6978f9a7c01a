// Starts and stops the processes of the HMI tests (the bridge, the fake runtime, or the real
// plant and runtime) and waits for the line each prints when it is ready.
'use strict';
const { spawn } = require('node:child_process');
const path = require('node:path');

const children = new Set();
function killAll() { for (const c of children) { try { c.kill('SIGKILL'); } catch { /* gone */ } } }
process.on('exit', killAll);

// Spawns cmd and resolves with {child, match} when a stdout/stderr line matches re.
function startAndWait(cmd, args, re, { timeoutMs = 15000, env = {}, name = path.basename(cmd) } = {}) {
  return new Promise((resolve, reject) => {
    const child = spawn(cmd, args, { env: { ...process.env, ...env }, stdio: ['ignore', 'pipe', 'pipe'] });
    children.add(child);
    child.log = [];
    let done = false;
    const t = setTimeout(() => {
      if (done) return;
      done = true;
      child.kill('SIGKILL');
      reject(new Error(`${name} did not print ${re} within ${timeoutMs} ms; output:\n${child.log.join('\n')}`));
    }, timeoutMs);
    const onLine = (line) => {
      child.log.push(line);
      if (child.log.length > 400) child.log.shift();
      if (process.env.HMI_TEST_VERBOSE) process.stderr.write(`[${name}] ${line}\n`);
      const m = line.match(re);
      if (m && !done) { done = true; clearTimeout(t); resolve({ child, match: m }); }
    };
    for (const s of [child.stdout, child.stderr]) {
      let rest = '';
      s.on('data', (d) => {
        const lines = (rest + d.toString()).split('\n');
        rest = lines.pop();
        lines.forEach(onLine);
      });
    }
    child.on('exit', (code, sig) => {
      children.delete(child);
      child.exited = { code, sig };
      if (!done) { done = true; clearTimeout(t); reject(new Error(`${name} exited (${code ?? sig}) before it was ready; output:\n${child.log.join('\n')}`)); }
    });
  });
}

// Stops a child with SIGTERM and resolves with its exit code (SIGKILL after ms).
function stop(child, ms = 5000) {
  if (!child || child.exited) return Promise.resolve(child && child.exited);
  return new Promise((resolve) => {
    const t = setTimeout(() => child.kill('SIGKILL'), ms);
    child.once('exit', (code, sig) => { clearTimeout(t); resolve({ code, sig }); });
    child.kill('SIGTERM');
  });
}

async function startFakeRuntime(bin, extra = []) {
  const { child, match } = await startAndWait(bin, ['--reserve-domain', '--exit-after', '110', ...extra],
    /fake_runtime: domain (\d+)/, { name: 'fake_runtime' });
  return { child, domain: Number(match[1]) };
}

async function startBridge(bin, domain, extra = []) {
  const { child, match } = await startAndWait(bin, ['--domain', String(domain), '--listen', '127.0.0.1:0', ...extra],
    /listening on http:\/\/127\.0\.0\.1:(\d+)\//, { name: 'press-hmi-bridge' });
  return { child, port: Number(match[1]) };
}

// Polls fn until it returns a truthy value; resolves with it, rejects after ms.
async function until(fn, ms = 5000, stepMs = 50, what = 'condition') {
  const end = Date.now() + ms;
  let last;
  while (Date.now() < end) {
    last = await fn();
    if (last) return last;
    await new Promise((r) => setTimeout(r, stepMs));
  }
  throw new Error(`${what} not reached in ${ms} ms (last: ${JSON.stringify(last)})`);
}

module.exports = { startAndWait, stop, startFakeRuntime, startBridge, until, killAll };
