// A small RFC 6455 client over a raw TCP socket, for the bridge's tests and its load client.
// Raw on purpose: the tests must be able to send what a browser never would (binary,
// fragmented, oversized and garbage frames) and to stall reading like a slow client.
'use strict';
const net = require('node:net');
const tls = require('node:tls');
const crypto = require('node:crypto');
const { EventEmitter } = require('node:events');

class WsClient extends EventEmitter {
  // Connects and completes the handshake; resolves with the client. Events: 'message' (text),
  // 'close' ({code, reason}), 'frame' ({opcode, payload}). secure: over TLS (wss; the test
  // certificate is self-signed, so it is not verified).
  static connect(port, { path = '/ws', host = '127.0.0.1', hostHeader, headers = {}, timeoutMs = 5000, secure = false } = {}) {
    return new Promise((resolve, reject) => {
      const c = new WsClient();
      const sock = secure ? tls.connect({ port, host, rejectUnauthorized: false }) : net.connect(port, host);
      const timer = setTimeout(() => { sock.destroy(); reject(new Error(`no handshake in ${timeoutMs} ms`)); }, timeoutMs);
      c.sock = sock;
      const key = crypto.randomBytes(16).toString('base64');
      let buf = Buffer.alloc(0);
      let open = false, ready = false;
      sock.on(secure ? 'secureConnect' : 'connect', () => {
        const extra = Object.entries(headers).map(([k, v]) => `${k}: ${v}\r\n`).join('');
        sock.write(`GET ${path} HTTP/1.1\r\nHost: ${hostHeader || `${host}:${port}`}\r\nUpgrade: websocket\r\n` +
                   `Connection: Upgrade\r\nSec-WebSocket-Key: ${key}\r\n` +
                   `Sec-WebSocket-Version: 13\r\n${extra}\r\n`);
      });
      sock.on('data', (d) => {
        buf = Buffer.concat([buf, d]);
        if (!open) {
          const end = buf.indexOf('\r\n\r\n');
          if (end < 0) return;
          const head = buf.subarray(0, end).toString();
          buf = buf.subarray(end + 4);
          clearTimeout(timer);
          if (!/^HTTP\/1\.1 101/.test(head)) {
            sock.destroy();
            reject(new Error(`handshake refused: ${head.split('\r\n')[0]}`));
            return;
          }
          open = true;
          resolve(c);
          // Frames that came with the handshake are parsed once the caller has had a chance
          // to attach its listeners (after the promise's continuation has run).
          setImmediate(() => { ready = true; buf = c._parse(buf); });
          return;
        }
        if (ready) buf = c._parse(buf);
      });
      sock.on('error', (e) => { if (!open) { clearTimeout(timer); reject(e); } else c.emit('error', e); });
      sock.on('close', () => {
        if (!open) { clearTimeout(timer); reject(new Error('connection closed during the handshake')); } if (!c.closed) { c.closed = { code: 1006, reason: 'socket closed' }; c.emit('close', c.closed); } });
    });
  }

  _parse(buf) {
    for (;;) {
      if (buf.length < 2) return buf;
      const b0 = buf[0], b1 = buf[1];
      let len = b1 & 0x7f, off = 2;
      if (len === 126) { if (buf.length < 4) return buf; len = buf.readUInt16BE(2); off = 4; }
      else if (len === 127) { if (buf.length < 10) return buf; len = Number(buf.readBigUInt64BE(2)); off = 10; }
      if (buf.length < off + len) return buf;
      const payload = buf.subarray(off, off + len);
      buf = buf.subarray(off + len);
      const opcode = b0 & 0x0f;
      this.emit('frame', { opcode, payload });
      if (opcode === 9) this.sendFrame(10, payload); // ping: answer as a browser does
      if (opcode === 1) this.emit('message', payload.toString());
      else if (opcode === 8) {
        const code = payload.length >= 2 ? payload.readUInt16BE(0) : 1005;
        const reason = payload.subarray(2).toString();
        if (!this.closed) { this.closed = { code, reason }; this.emit('close', this.closed); }
        this.sock.end();
      }
    }
  }

  // Sends one frame (masked, as a client must). fin=false makes a fragment.
  sendFrame(opcode, payload, { fin = true, declaredLength } = {}) {
    const data = Buffer.isBuffer(payload) ? payload : Buffer.from(payload);
    const len = declaredLength ?? data.length;
    let head;
    if (len < 126) { head = Buffer.alloc(2); head[1] = 0x80 | len; }
    else if (len < 65536) { head = Buffer.alloc(4); head[1] = 0x80 | 126; head.writeUInt16BE(len, 2); }
    else { head = Buffer.alloc(10); head[1] = 0x80 | 127; head.writeBigUInt64BE(BigInt(len), 2); }
    head[0] = (fin ? 0x80 : 0) | opcode;
    const mask = crypto.randomBytes(4);
    const masked = Buffer.alloc(data.length);
    for (let i = 0; i < data.length; i++) masked[i] = data[i] ^ mask[i & 3];
    this.sock.write(Buffer.concat([head, mask, masked]));
  }

  send(text) { this.sendFrame(1, text); }
  close() { if (!this.sock.destroyed) { this.sendFrame(8, Buffer.from([0x03, 0xe8])); this.sock.end(); } }
  destroy() { this.sock.destroy(); }

  // Resolves with the next message that satisfies pred (parsed JSON), or rejects after ms.
  next(pred = () => true, ms = 5000) {
    return new Promise((resolve, reject) => {
      const t = setTimeout(() => { this.off('message', on); reject(new Error(`no matching message in ${ms} ms`)); }, ms);
      const on = (text) => {
        let m; try { m = JSON.parse(text); } catch { return; }
        if (pred(m)) { clearTimeout(t); this.off('message', on); resolve(m); }
      };
      this.on('message', on);
    });
  }

  // Resolves with {code, reason} when the bridge closes the connection, or rejects after ms.
  closedWithin(ms = 5000) {
    if (this.closed) return Promise.resolve(this.closed);
    return new Promise((resolve, reject) => {
      const t = setTimeout(() => reject(new Error(`not closed in ${ms} ms`)), ms);
      this.once('close', (c) => { clearTimeout(t); resolve(c); });
    });
  }
}

module.exports = { WsClient };
