// Headless Debian Chromium driven by playwright-core (hmi-bridge/web/node_modules), with the flags
// this closed network needs and a fresh user-data-dir per launch.
'use strict';
const fs = require('node:fs');
const os = require('node:os');
const path = require('node:path');

const SRC = process.env.PRESS_SOURCE_DIR || path.resolve(__dirname, '../..');
const CHROMIUM = process.env.CHROMIUM || '/usr/bin/chromium';
const FLAGS = ['--headless', '--no-sandbox', '--disable-gpu', '--disable-quic', '--no-first-run',
  '--disable-background-networking', '--disable-component-update', '--disable-sync'];

function playwright() {
  const p = path.join(SRC, 'hmi-bridge/web/node_modules/playwright-core');
  if (!fs.existsSync(p)) throw new Error(`${p} is missing: run .ci/install-deps (npm install in hmi-bridge/web)`);
  if (!fs.existsSync(CHROMIUM)) throw new Error(`${CHROMIUM} is missing: run .ci/install-deps (Debian package chromium)`);
  return require(p);
}

// Resolves with {context, close()}: a persistent context on a new empty profile folder.
// extraArgs go to Chromium after the flags above (e.g. --host-resolver-rules=...); viewport
// defaults to 1280x1400.
async function launch(extraArgs = [], viewport = { width: 1280, height: 1400 }) {
  const { chromium } = playwright();
  const dir = fs.mkdtempSync(path.join(os.tmpdir(), 'hmi-chromium-'));
  const context = await chromium.launchPersistentContext(dir, {
    executablePath: CHROMIUM, headless: true, args: [...FLAGS, ...extraArgs], viewport,
  });
  return {
    context,
    async close() {
      await context.close().catch(() => {});
      fs.rmSync(dir, { recursive: true, force: true });
    },
  };
}

// Opens url in a new page and records uncaught page errors in page.errors.
async function open(context, url) {
  const page = await context.newPage();
  page.errors = [];
  page.on('pageerror', (e) => page.errors.push(String(e)));
  // Console errors (a missing favicon is one on every load) are kept apart: a bridge that a
  // test stops also logs WebSocket errors there.
  page.consoleErrors = [];
  page.on('console', (m) => { if (m.type() === 'error') page.consoleErrors.push(`${m.text()} ${JSON.stringify(m.location())}`); });
  await page.goto(url);
  return page;
}

module.exports = { launch, open, SRC };
