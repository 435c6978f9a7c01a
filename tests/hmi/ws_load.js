#!/usr/bin/env node
// Load client for press-hmi-bridge's WebSocket stream, for the benchmark (20 clients must leave
// the runtime's cycle statistics unchanged within noise). Opens N clients on loopback, reads
// every frame for S seconds, closes them and prints one JSON line:
//   {"clients":N,"seconds":S,"connected":n,"frames":total,"rate_hz_min":..,"rate_hz_mean":..,
//    "bytes":..,"frame_bytes_mean":..,"closed_early":k,"runtime_p99_us":[first,last]}
// runtime_p99_us is RuntimeStatus.stats.latency_p99_us seen in the first and last frame.
//
// usage: node tests/hmi/ws_load.js [--port 8080] [--host 127.0.0.1] --clients N --seconds S
// Only loopback hosts are accepted; it always stops after S seconds (S <= 600).
'use strict';
const { WsClient } = require('./wsclient');

function args(argv) {
  const o = { port: 8080, host: '127.0.0.1', clients: 20, seconds: 10 };
  for (let i = 2; i < argv.length; i += 2) {
    const k = argv[i].replace(/^--/, ''), v = argv[i + 1];
    if (!(k in o) || v === undefined) {
      console.error(`usage: ws_load.js [--port P] [--host 127.0.0.1] --clients N --seconds S (bad: ${argv[i]})`);
      process.exit(2);
    }
    o[k] = k === 'host' ? v : Number(v);
  }
  if (!/^(127\.\d+\.\d+\.\d+|localhost|::1)$/.test(o.host)) {
    console.error(`ws_load.js: ${o.host} is not a loopback address`);
    process.exit(2);
  }
  if (!(o.clients >= 1 && o.clients <= 256 && o.seconds > 0 && o.seconds <= 600)) {
    console.error('ws_load.js: --clients 1..256, --seconds (0, 600]');
    process.exit(2);
  }
  return o;
}

async function main() {
  const o = args(process.argv);
  const stats = [];
  let first = null, last = null;
  const conns = await Promise.all(Array.from({ length: o.clients }, async () => {
    const st = { frames: 0, bytes: 0, closed: false };
    stats.push(st);
    try {
      const ws = await WsClient.connect(o.port, { host: o.host });
      ws.on('message', (t) => {
        st.frames++;
        st.bytes += t.length;
        if (st === stats[0] && t.startsWith('{"type":"state"')) {
          const m = JSON.parse(t);
          const p99 = m.status ? m.status.stats.latency_p99_us : null;
          if (first === null) first = p99;
          last = p99;
        }
      });
      ws.on('close', () => { st.closed = true; });
      return ws;
    } catch (e) {
      st.closed = true;
      st.error = e.message;
      return null;
    }
  }));
  const t0 = Date.now();
  await new Promise((r) => setTimeout(r, o.seconds * 1000));
  const dt = (Date.now() - t0) / 1000;
  const open = stats.filter((s) => !s.closed).length;
  for (const c of conns) if (c) c.close();
  const rates = stats.map((s) => s.frames / dt);
  const frames = stats.reduce((a, s) => a + s.frames, 0);
  const bytes = stats.reduce((a, s) => a + s.bytes, 0);
  console.log(JSON.stringify({
    clients: o.clients, seconds: Number(dt.toFixed(3)), connected: conns.filter(Boolean).length,
    frames, rate_hz_min: Number(Math.min(...rates).toFixed(2)),
    rate_hz_mean: Number((rates.reduce((a, r) => a + r, 0) / rates.length).toFixed(2)),
    bytes, frame_bytes_mean: frames ? Math.round(bytes / frames) : 0,
    closed_early: o.clients - open, runtime_p99_us: [first, last],
    errors: stats.filter((s) => s.error).map((s) => s.error).slice(0, 3),
  }));
  setTimeout(() => process.exit(0), 200);
}

main();
