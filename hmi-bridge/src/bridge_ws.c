/* bridge_ws: the bridge's own RFC 6455 server side for /ws: the opening handshake's accept key
 * (SHA-1, FIPS 180-4, and base64) and the reading of client frames from the socket.
 *
 * Why not civetweb's WebSocket reader: it reads a whole frame into a buffer of the length the
 * frame header declares (up to 2 GB) before any handler sees it, so 16 MiB frames, though far
 * over the 4096-byte message limit, were read whole: RSS 12.6 -> 76.8 MB after five, 340 MB
 * after 30 at once, never returned. Here the header is read first (at most 14 bytes) and a
 * declared length over the limit closes the connection (1009) before any payload byte is
 * stored; a payload is read into a buffer of at most BRIDGE_WS_MSG_MAX bytes. Writing stays
 * with civetweb (mg_websocket_write), which frames and locks per connection.
 *
 * civetweb hands a request handler no way to read past the request head (mg_read stops at the
 * declared body, none for a GET), so frames are read from the connection's socket, found by its
 * peer address (bridge_conn.c). On a TLS connection (--tls-cert) the socket carries ciphertext:
 * the frames are read through civetweb's own OpenSSL session of the connection (bridge_tls.c
 * finds it), with SSL_read under the connection's lock, the lock civetweb's writes take (one
 * SSL object must not be read and written by two threads at once); the socket is non-blocking
 * (civetweb makes it so), so a read waits in poll(), never inside SSL_read with the lock held.
 * The header is read first there too, so the bound holds under TLS the same way. */
#include <errno.h>
#include <limits.h>
#include <poll.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <strings.h>
#include <sys/socket.h>
#include <unistd.h>

#include <civetweb.h>
#include <openssl/err.h>
#include <openssl/ssl.h>

#include "bridge.h"

/* ---- SHA-1 (FIPS 180-4 section 6.1) and base64 (RFC 4648) ----------------------------------- */

static uint32_t rol(uint32_t x, int n)
{
    return (x << n) | (x >> (32 - n));
}

static void sha1_block(uint32_t h[5], const unsigned char *p)
{
    uint32_t w[80];
    for (int t = 0; t < 16; t++)
        w[t] = (uint32_t)p[4 * t] << 24 | (uint32_t)p[4 * t + 1] << 16 |
               (uint32_t)p[4 * t + 2] << 8 | (uint32_t)p[4 * t + 3];
    for (int t = 16; t < 80; t++)
        w[t] = rol(w[t - 3] ^ w[t - 8] ^ w[t - 14] ^ w[t - 16], 1);
    uint32_t a = h[0], b = h[1], c = h[2], d = h[3], e = h[4];
    for (int t = 0; t < 80; t++) {
        uint32_t f, k;
        if (t < 20) {
            f = (b & c) | (~b & d);
            k = 0x5a827999u;
        } else if (t < 40) {
            f = b ^ c ^ d;
            k = 0x6ed9eba1u;
        } else if (t < 60) {
            f = (b & c) | (b & d) | (c & d);
            k = 0x8f1bbcdcu;
        } else {
            f = b ^ c ^ d;
            k = 0xca62c1d6u;
        }
        uint32_t tmp = rol(a, 5) + f + e + k + w[t];
        e = d;
        d = c;
        c = rol(b, 30);
        b = a;
        a = tmp;
    }
    h[0] += a;
    h[1] += b;
    h[2] += c;
    h[3] += d;
    h[4] += e;
}

void bridge_sha1(const void *data, size_t len, unsigned char out[20])
{
    uint32_t h[5] = {0x67452301u, 0xefcdab89u, 0x98badcfeu, 0x10325476u, 0xc3d2e1f0u};
    const unsigned char *p = data;
    size_t left = len;
    for (; left >= 64; left -= 64, p += 64)
        sha1_block(h, p);
    /* Padding: 0x80, zeros, the bit length as 64-bit big-endian. */
    unsigned char tail[128];
    memset(tail, 0, sizeof tail);
    memcpy(tail, p, left);
    tail[left] = 0x80;
    size_t tail_len = left + 1 + 8 <= 64 ? 64 : 128;
    uint64_t bits = (uint64_t)len * 8u;
    for (int i = 0; i < 8; i++)
        tail[tail_len - 1 - (size_t)i] = (unsigned char)(bits >> (8 * i));
    sha1_block(h, tail);
    if (tail_len == 128)
        sha1_block(h, tail + 64);
    for (int i = 0; i < 5; i++) {
        out[4 * i] = (unsigned char)(h[i] >> 24);
        out[4 * i + 1] = (unsigned char)(h[i] >> 16);
        out[4 * i + 2] = (unsigned char)(h[i] >> 8);
        out[4 * i + 3] = (unsigned char)h[i];
    }
}

static size_t base64(const unsigned char *in, size_t n, char *out)
{
    static const char tab[] = "ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789+/";
    size_t o = 0;
    for (size_t i = 0; i < n; i += 3) {
        uint32_t v = (uint32_t)in[i] << 16;
        if (i + 1 < n)
            v |= (uint32_t)in[i + 1] << 8;
        if (i + 2 < n)
            v |= in[i + 2];
        out[o++] = tab[(v >> 18) & 63];
        out[o++] = tab[(v >> 12) & 63];
        out[o++] = i + 1 < n ? tab[(v >> 6) & 63] : '=';
        out[o++] = i + 2 < n ? tab[v & 63] : '=';
    }
    out[o] = '\0';
    return o;
}

bool bridge_ws_accept_key(const char *client_key, char out[29])
{
    /* RFC 6455 section 4.2.2: base64(SHA-1(key + the protocol's GUID)). */
    static const char guid[] = "258EAFA5-E914-47DA-95CA-C5AB0DC85B11";
    char buf[128];
    size_t n = strlen(client_key);
    if (n == 0 || n + sizeof guid > sizeof buf)
        return false;
    memcpy(buf, client_key, n);
    memcpy(buf + n, guid, sizeof guid - 1);
    unsigned char d[20];
    bridge_sha1(buf, n + sizeof guid - 1, d);
    base64(d, sizeof d, out);
    return true;
}

/* ---- frames -----------------------------------------------------------------------------------
 */

int bridge_ws_parse_header(const unsigned char *b, size_t n, bridge_ws_frame_t *f)
{
    if (n < 2)
        return 0;
    f->fin = (b[0] & 0x80) != 0;
    f->rsv = (b[0] >> 4) & 7;
    f->opcode = b[0] & 0x0f;
    f->masked = (b[1] & 0x80) != 0;
    unsigned len7 = b[1] & 0x7f;
    size_t need = 2u + (len7 == 126 ? 2u : len7 == 127 ? 8u : 0u) + (f->masked ? 4u : 0u);
    if (n < need)
        return 0;
    size_t at = 2;
    if (len7 == 126) {
        f->length = (uint64_t)b[2] << 8 | b[3];
        at = 4;
    } else if (len7 == 127) {
        f->length = 0;
        for (int i = 0; i < 8; i++)
            f->length = f->length << 8 | b[2 + i];
        at = 10;
    } else {
        f->length = len7;
    }
    if (f->masked)
        memcpy(f->mask, b + at, 4);
    else
        memset(f->mask, 0, 4);
    return (int)need;
}

/* One read of at most n bytes from the connection: > 0 bytes read, 0 the peer closed, -1 an
 * error, -EAGAIN nothing there yet (*events: what to poll for). */
static ssize_t read_some(const bridge_ws_io_t *io, unsigned char *buf, size_t n, short *events)
{
    *events = POLLIN;
    if (io->ssl == NULL) {
        ssize_t r = recv(io->fd, buf, n, 0);
        if (r < 0 && (errno == EINTR || errno == EAGAIN || errno == EWOULDBLOCK))
            return -EAGAIN;
        return r < 0 ? -1 : r;
    }
    mg_lock_connection(io->conn);
    ERR_clear_error();
    int r = SSL_read(io->ssl, buf, n > INT_MAX ? INT_MAX : (int)n);
    int e = r > 0 ? SSL_ERROR_NONE : SSL_get_error(io->ssl, r);
    mg_unlock_connection(io->conn);
    if (r > 0)
        return r;
    if (e == SSL_ERROR_WANT_READ || e == SSL_ERROR_WANT_WRITE) {
        *events = e == SSL_ERROR_WANT_WRITE ? POLLOUT : POLLIN;
        return -EAGAIN;
    }
    /* A close_notify, or end of file without one (SSL_ERROR_SYSCALL / SSL_ERROR_SSL). */
    return e == SSL_ERROR_ZERO_RETURN ? 0 : -1;
}

/* Reads exactly n bytes, waiting up to timeout_ms for each part. 1: done, 0: the peer closed,
 * -1: error or timeout, -2: the bridge is stopping (*stop set). */
static int read_exact(const bridge_ws_io_t *io, unsigned char *buf, size_t n, int timeout_ms,
                      const bool *stop)
{
    size_t got = 0;
    while (got < n) {
        if (__atomic_load_n(stop, __ATOMIC_ACQUIRE))
            return -2;
        short events;
        /* TLS: bytes may wait decrypted in the session with nothing on the socket, so the read
         * comes first and poll() only when it had nothing. */
        ssize_t r = read_some(io, buf + got, n - got, &events);
        if (r > 0) {
            got += (size_t)r;
            continue;
        }
        if (r == 0)
            return 0;
        if (r != -EAGAIN)
            return -1;
        struct pollfd pfd = {.fd = io->fd, .events = events};
        int waited = 0, pr;
        /* In slices, so that a stop is seen within 200 ms. */
        while ((pr = poll(&pfd, 1, 200)) == 0) {
            waited += 200;
            if (__atomic_load_n(stop, __ATOMIC_ACQUIRE))
                return -2;
            if (waited >= timeout_ms)
                return -1;
        }
        if (pr < 0 && errno != EINTR)
            return -1;
    }
    return 1;
}

int bridge_ws_read_frame(const bridge_ws_io_t *io, bridge_ws_frame_t *f, char *payload, size_t max,
                         int idle_ms, const bool *stop)
{
    unsigned char hdr[14];
    int r = read_exact(io, hdr, 2, idle_ms, stop);
    if (r != 1)
        return r == 0 ? BRIDGE_WS_PEER_CLOSED : r == -2 ? BRIDGE_WS_STOPPING : BRIDGE_WS_IDLE;
    size_t need = 2u +
                  ((hdr[1] & 0x7f) == 126   ? 2u
                   : (hdr[1] & 0x7f) == 127 ? 8u
                                            : 0u) +
                  ((hdr[1] & 0x80) ? 4u : 0u);
    /* The rest of the header belongs to the frame already begun: a short wait only. */
    r = read_exact(io, hdr + 2, need - 2, 5000, stop);
    if (r != 1)
        return r == -2 ? BRIDGE_WS_STOPPING : BRIDGE_WS_PEER_CLOSED;
    bridge_ws_parse_header(hdr, need, f);
    if (f->length > max)
        return BRIDGE_WS_TOO_LONG; /* refused from the header: no payload byte is read */
    r = read_exact(io, (unsigned char *)payload, (size_t)f->length, 5000, stop);
    if (r != 1)
        return r == -2 ? BRIDGE_WS_STOPPING : BRIDGE_WS_PEER_CLOSED;
    for (size_t i = 0; i < f->length; i++)
        payload[i] = (char)(payload[i] ^ f->mask[i & 3]);
    return BRIDGE_WS_FRAME;
}

void bridge_ws_discard(const bridge_ws_io_t *io, int ms)
{
    /* After a close frame: our FIN follows it (plain TCP; under TLS civetweb's close sends the
     * close_notify and the FIN), and up to 64 KiB that the peer still sends (the rest of a
     * refused frame) are read into a fixed scratch buffer and dropped, so that the close frame
     * is not lost under a reset; after that, or ms, the socket is closed (a reset if the peer
     * still sends). */
    if (io->ssl == NULL)
        shutdown(io->fd, SHUT_WR);
    unsigned char scratch[4096];
    double end = bridge_now_s() + ms / 1000.0;
    size_t dropped = 0;
    while (bridge_now_s() < end && dropped < 65536) {
        short events;
        ssize_t r = read_some(io, scratch, sizeof scratch, &events);
        if (r > 0) {
            dropped += (size_t)r;
            continue;
        }
        if (r != -EAGAIN)
            break;
        struct pollfd pfd = {.fd = io->fd, .events = events};
        int left = (int)((end - bridge_now_s()) * 1000.0) + 1;
        if (poll(&pfd, 1, left) <= 0)
            break;
    }
}

/* ---- a connection: handshake, reader loop ----------------------------------------------------
 */

void bridge_ws_close(struct mg_connection *conn, unsigned code, const char *reason)
{
    char payload[125];
    size_t n = strlen(reason);
    if (n > sizeof payload - 2)
        n = sizeof payload - 2;
    payload[0] = (char)((code >> 8) & 0xff);
    payload[1] = (char)(code & 0xff);
    memcpy(payload + 2, reason, n);
    mg_websocket_write(conn, MG_WEBSOCKET_OPCODE_CONNECTION_CLOSE, payload, n + 2);
}

bool bridge_ws_accept(struct mg_connection *conn, int listen_port, const char *subprotocol,
                      bridge_ws_io_t *io)
{
    const struct mg_request_info *ri = mg_get_request_info(conn);
    const char *up = mg_get_header(conn, "Upgrade");
    const char *key = mg_get_header(conn, "Sec-WebSocket-Key");
    const char *ver = mg_get_header(conn, "Sec-WebSocket-Version");
    char accept[29];
    if (strcmp(ri->request_method, "GET") != 0 || up == NULL || strcasecmp(up, "websocket") != 0 ||
        key == NULL || !bridge_ws_accept_key(key, accept)) {
        mg_printf(conn,
                  "HTTP/1.1 400 Bad Request\r\nContent-Length: 0\r\nConnection: close\r\n\r\n");
        return false;
    }
    if (ver == NULL || strcmp(ver, "13") != 0) {
        mg_printf(conn, "HTTP/1.1 426 Upgrade Required\r\nSec-WebSocket-Version: 13\r\n"
                        "Content-Length: 0\r\nConnection: close\r\n\r\n");
        return false;
    }
    io->fd = bridge_conns_fd(listen_port, ri->remote_addr, ri->remote_port);
    io->conn = conn;
    io->ssl = NULL;
    /* TLS (--tls-cert): the frames are read through civetweb's session of the connection, with
     * the same bound from the header as on plain TCP. */
    if (io->fd >= 0 && ri->is_ssl)
        io->ssl = bridge_tls_session(conn, io->fd);
    if (io->fd < 0 || (ri->is_ssl && io->ssl == NULL)) {
        const char *why = io->fd < 0 ? "the connection's socket was not found"
                                     : "the TLS connection's session was not found";
        mg_printf(conn,
                  "HTTP/1.1 501 Not Implemented\r\nContent-Type: text/plain\r\n"
                  "Content-Length: %zu\r\nConnection: close\r\n\r\n%s",
                  strlen(why), why);
        return false;
    }
    /* Bounded kernel memory and backlog per client: a slow client's socket holds about
     * BRIDGE_WS_SNDBUF bytes (the kernel doubles it) instead of the default growth to 4 MB, so
     * its frames are dropped (and their trace points sent with the next one) within a few
     * frames instead of arriving seconds late. */
    int sndbuf = BRIDGE_WS_SNDBUF;
    setsockopt(io->fd, SOL_SOCKET, SO_SNDBUF, &sndbuf, sizeof sndbuf);
    mg_printf(conn,
              "HTTP/1.1 101 Switching Protocols\r\nUpgrade: websocket\r\nConnection: Upgrade\r\n"
              "Sec-WebSocket-Accept: %s\r\n%s%s%s\r\n",
              accept, subprotocol != NULL ? "Sec-WebSocket-Protocol: " : "",
              subprotocol != NULL ? subprotocol : "", subprotocol != NULL ? "\r\n" : "");
    return true;
}

void bridge_ws_serve(const bridge_ws_io_t *io, size_t max, const bool *stop,
                     bool (*on_frame)(void *ctx, const bridge_ws_frame_t *f, char *payload),
                     void *ctx)
{
    /* A client silent for BRIDGE_WS_IDLE_MS gets a ping (browsers answer it); after
     * BRIDGE_WS_PINGS unanswered ones the connection is closed, so a dead peer frees its slot. */
    char *payload = malloc(max);
    int unanswered = 0;
    bool discard = false;
    while (payload != NULL) {
        bridge_ws_frame_t f;
        int r = bridge_ws_read_frame(io, &f, payload, max, BRIDGE_WS_IDLE_MS, stop);
        if (r == BRIDGE_WS_IDLE) {
            if (++unanswered > BRIDGE_WS_PINGS) {
                bridge_ws_close(io->conn, 1001, "no answer to pings");
                break;
            }
            mg_websocket_write(io->conn, MG_WEBSOCKET_OPCODE_PING, "", 0);
            continue;
        }
        if (r != BRIDGE_WS_FRAME && r != BRIDGE_WS_TOO_LONG) {
            if (r == BRIDGE_WS_STOPPING)
                bridge_ws_close(io->conn, 1001, "the bridge is stopping");
            break;
        }
        unanswered = 0;
        if (r == BRIDGE_WS_TOO_LONG) {
            char reason[120];
            snprintf(reason, sizeof reason,
                     "message of %llu bytes exceeds the limit of %zu bytes (refused from its "
                     "header)",
                     (unsigned long long)f.length, max);
            bridge_ws_close(io->conn, 1009, reason);
            discard = true;
            break;
        }
        if (!on_frame(ctx, &f, payload)) {
            discard = true;
            break;
        }
    }
    free(payload);
    if (discard)
        bridge_ws_discard(io, 1000);
    /* A sender blocked on a full socket fails at once instead of at its write timeout. */
    shutdown(io->fd, SHUT_RDWR);
}
