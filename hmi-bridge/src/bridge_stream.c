/* bridge_stream: the WebSocket stream at /ws. A broadcast thread builds one JSON snapshot per
 * tick and offers it to every client; each client has one pending-frame slot and a sender
 * thread. A frame that arrives before the previous one was written replaces it (counted as
 * dropped): a slow client costs at most one frame being written plus one pending, whatever its
 * speed, and never delays the others.
 *
 * Client-to-bridge messages are JSON text ({"op": "ping"}); binary, fragmented, oversized or
 * malformed messages close the connection with a reason (RFC 6455 codes 1003, 1009, 1007), and
 * clients above --max-clients are closed with 1013 and a reason. Nothing a client sends reaches
 * DDS. */
#include <stdatomic.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

#include <cjson/cJSON.h>
#include <civetweb.h>

#include "bridge.h"
#include "bridge_auth.h"

struct bridge_frame {
    atomic_int refs;
    size_t len;
    char text[];
};

static bridge_frame_t *frame_new(const char *text, size_t len)
{
    bridge_frame_t *f = malloc(sizeof *f + len + 1);
    if (f == NULL)
        return NULL;
    atomic_init(&f->refs, 1);
    f->len = len;
    memcpy(f->text, text, len + 1);
    return f;
}

static bridge_frame_t *frame_ref(bridge_frame_t *f)
{
    atomic_fetch_add(&f->refs, 1);
    return f;
}

static void frame_unref(bridge_frame_t *f)
{
    if (f != NULL && atomic_fetch_sub(&f->refs, 1) == 1)
        free(f);
}

/* Writes a close frame with an RFC 6455 status code and a reason (at most 123 bytes). */
static void ws_close(struct mg_connection *conn, unsigned code, const char *reason)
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

static void ws_send_json(struct mg_connection *conn, cJSON *o)
{
    char *text = cJSON_PrintUnformatted(o);
    if (text != NULL) {
        mg_websocket_write(conn, MG_WEBSOCKET_OPCODE_TEXT, text, strlen(text));
        cJSON_free(text);
    }
}

static void offer(bridge_client_t *c, bridge_frame_t *f)
{
    pthread_mutex_lock(&c->lock);
    if (c->pending != NULL) {
        frame_unref(c->pending);
        c->dropped++;
    }
    c->pending = frame_ref(f);
    pthread_cond_signal(&c->wake);
    pthread_mutex_unlock(&c->lock);
}

static void *sender_thread(void *arg)
{
    bridge_client_t *c = arg;
    bridge_stream_t *s = c->stream;

    cJSON *hello = cJSON_CreateObject();
    cJSON_AddStringToObject(hello, "type", "hello");
    cJSON_AddStringToObject(hello, "press_id", s->cfg->press_id);
    cJSON_AddNumberToObject(hello, "domain", s->cfg->domain);
    cJSON_AddNumberToObject(hello, "rate_hz", s->cfg->rate_hz);
    cJSON_AddNumberToObject(hello, "client", c->index);
    cJSON_AddNumberToObject(hello, "max_message_bytes", BRIDGE_WS_MSG_MAX);
    ws_send_json(c->conn, hello);
    cJSON_Delete(hello);

    pthread_mutex_lock(&c->lock);
    for (;;) {
        while (c->pending == NULL && c->state == BRIDGE_SLOT_OPEN)
            pthread_cond_wait(&c->wake, &c->lock);
        if (c->state != BRIDGE_SLOT_OPEN)
            break;
        bridge_frame_t *f = c->pending;
        c->pending = NULL;
        bool failed = c->write_failed;
        pthread_mutex_unlock(&c->lock);
        /* Blocks while this client's socket is full; the broadcast thread meanwhile replaces
         * the pending frame instead of queueing. */
        int w =
            failed ? -1 : mg_websocket_write(c->conn, MG_WEBSOCKET_OPCODE_TEXT, f->text, f->len);
        frame_unref(f);
        pthread_mutex_lock(&c->lock);
        if (w > 0)
            c->sent++;
        else
            c->write_failed = true;
    }
    pthread_mutex_unlock(&c->lock);
    return NULL;
}

/* ---- civetweb callbacks ---------------------------------------------------------------------- */

/* Same-origin check: a page from another site must not drive the press through the operator's
 * browser. Requests without Origin (non-browser clients) pass. */
static bool origin_ok(const struct mg_connection *conn)
{
    const char *origin = mg_get_header(conn, "Origin");
    const char *host = mg_get_header(conn, "Host");
    if (origin == NULL)
        return true;
    if (host == NULL)
        return false;
    const char *o = strstr(origin, "://");
    return o != NULL && strcmp(o + 3, host) == 0;
}

static int on_connect(const struct mg_connection *conn, void *cbdata)
{
    const bridge_stream_t *st = cbdata;
    char msg[256];
    int status = 403;
    if (!origin_ok(conn))
        snprintf(msg, sizeof msg, "cross-origin WebSocket refused (Origin %.100s)",
                 mg_get_header(conn, "Origin"));
    else if ((status = bridge_auth_check(st->cfg->auth, conn, 0, msg, sizeof msg)) == 0)
        return 0;
    /* Refused before the handshake, so a plain HTTP answer can still be sent (civetweb's
     * mg_send_http_error sends nothing on a WebSocket request, hence the raw response). */
    cJSON *o = cJSON_CreateObject();
    cJSON_AddStringToObject(o, "error", msg);
    cJSON_AddNumberToObject(o, "status", status);
    char *body = cJSON_PrintUnformatted(o);
    cJSON_Delete(o);
    if (body != NULL) {
        mg_printf((struct mg_connection *)conn,
                  "HTTP/1.1 %d %s\r\nContent-Type: application/json\r\n"
                  "Content-Length: %zu\r\nConnection: close\r\n\r\n%s",
                  status, status == 401 ? "Unauthorized" : "Forbidden", strlen(body), body);
        cJSON_free(body);
    }
    return 1;
}

/* The slot is taken once the handshake has succeeded: from here on civetweb always calls the
 * close handler, which frees it. */
static void on_ready(struct mg_connection *conn, void *cbdata)
{
    bridge_stream_t *s = cbdata;
    bridge_client_t *c = NULL;
    pthread_mutex_lock(&s->lock);
    for (int i = 0; i < s->cfg->max_clients; i++) {
        if (s->clients[i].state == BRIDGE_SLOT_FREE) {
            c = &s->clients[i];
            c->state = BRIDGE_SLOT_OPEN;
            c->conn = conn;
            c->pending = NULL;
            c->sent = c->dropped = 0;
            c->write_failed = c->sender_started = false;
            s->n_open++;
            break;
        }
    }
    if (c == NULL)
        s->rejected++;
    pthread_mutex_unlock(&s->lock);
    mg_set_user_connection_data(conn, c);
    if (c == NULL) {
        char reason[120];
        snprintf(reason, sizeof reason, "too many clients: the limit is %d (--max-clients)",
                 s->cfg->max_clients);
        ws_close(conn, 1013, reason);
        return;
    }
    if (pthread_create(&c->sender, NULL, sender_thread, c) == 0)
        c->sender_started = true;
    else
        ws_close(conn, 1011, "bridge could not start a sender thread");
}

static int on_data(struct mg_connection *conn, int bits, char *data, size_t len, void *cbdata)
{
    (void)cbdata;
    bridge_client_t *c = mg_get_user_connection_data(conn);
    int opcode = bits & 0x0f;
    bool fin = (bits & 0x80) != 0;
    if (opcode == MG_WEBSOCKET_OPCODE_CONNECTION_CLOSE)
        return 0;
    if (c == NULL)
        return 0; /* a rejected client: its close is on the way */
    if (opcode == MG_WEBSOCKET_OPCODE_PING) {
        mg_websocket_write(conn, MG_WEBSOCKET_OPCODE_PONG, data, len);
        return 1;
    }
    if (opcode == MG_WEBSOCKET_OPCODE_PONG)
        return 1;
    if (!fin || opcode == MG_WEBSOCKET_OPCODE_CONTINUATION) {
        ws_close(conn, 1003, "fragmented messages are not accepted");
        return 0;
    }
    if (opcode == MG_WEBSOCKET_OPCODE_BINARY) {
        ws_close(conn, 1003, "binary frames are not accepted: send JSON text");
        return 0;
    }
    if (opcode != MG_WEBSOCKET_OPCODE_TEXT) {
        ws_close(conn, 1002, "unknown WebSocket opcode");
        return 0;
    }
    if (len > BRIDGE_WS_MSG_MAX) {
        char reason[120];
        snprintf(reason, sizeof reason, "message of %zu bytes exceeds the limit of %u bytes", len,
                 BRIDGE_WS_MSG_MAX);
        ws_close(conn, 1009, reason);
        return 0;
    }
    cJSON *reply = NULL;
    char msg[120];
    if (!bridge_ws_message(data, len, &reply, msg, sizeof msg)) {
        ws_close(conn, 1007, msg);
        return 0;
    }
    ws_send_json(conn, reply);
    cJSON_Delete(reply);
    return 1;
}

static void on_close(const struct mg_connection *conn, void *cbdata)
{
    bridge_stream_t *s = cbdata;
    bridge_client_t *c = mg_get_user_connection_data(conn);
    if (c == NULL)
        return;
    pthread_mutex_lock(&s->lock);
    pthread_mutex_lock(&c->lock);
    c->state = BRIDGE_SLOT_CLOSING; /* the broadcast thread offers no more frames */
    pthread_cond_signal(&c->wake);
    pthread_mutex_unlock(&c->lock);
    pthread_mutex_unlock(&s->lock);
    if (c->sender_started)
        pthread_join(c->sender, NULL);
    frame_unref(c->pending);
    c->pending = NULL;
    pthread_mutex_lock(&s->lock);
    c->state = BRIDGE_SLOT_FREE;
    c->conn = NULL;
    s->n_open--;
    pthread_mutex_unlock(&s->lock);
}

/* ---- broadcast thread ------------------------------------------------------------------------ */

static void *broadcast_thread(void *arg)
{
    bridge_stream_t *s = arg;
    static bridge_view_t view; /* one broadcast thread; too large for a small stack */
    static bridge_trace_point_t pts[BRIDGE_TRACE_PER_FRAME];
    uint64_t trace_from = 0;
    const long long period_ns = (long long)(1e9 / s->cfg->rate_hz);
    struct timespec next;
    clock_gettime(CLOCK_MONOTONIC, &next);
    uint64_t seq = 0;
    while (__atomic_load_n(&s->running, __ATOMIC_ACQUIRE)) {
        long long ns = next.tv_nsec + period_ns;
        next.tv_sec += (time_t)(ns / 1000000000LL);
        next.tv_nsec = (long)(ns % 1000000000LL);
        clock_nanosleep(CLOCK_MONOTONIC, TIMER_ABSTIME, &next, NULL);

        int n = bridge_dds_snapshot(s->dds, &view, pts, BRIDGE_TRACE_PER_FRAME, &trace_from);
        pthread_mutex_lock(&s->lock);
        int open = s->n_open;
        pthread_mutex_unlock(&s->lock);
        if (open == 0)
            continue;
        cJSON *o = bridge_view_json(&view, pts, n);
        cJSON_AddNumberToObject(o, "seq", (double)++seq);
        cJSON_AddNumberToObject(o, "clients", open);
        char *text = cJSON_PrintUnformatted(o);
        cJSON_Delete(o);
        if (text == NULL)
            continue;
        bridge_frame_t *f = frame_new(text, strlen(text));
        cJSON_free(text);
        if (f == NULL)
            continue;
        pthread_mutex_lock(&s->lock);
        s->frames++;
        for (int i = 0; i < s->cfg->max_clients; i++)
            if (s->clients[i].state == BRIDGE_SLOT_OPEN)
                offer(&s->clients[i], f);
        pthread_mutex_unlock(&s->lock);
        frame_unref(f);
    }
    return NULL;
}

bridge_err_t bridge_stream_init(bridge_stream_t *s, bridge_dds_t *dds, const bridge_config_t *cfg)
{
    memset(s, 0, sizeof *s);
    s->dds = dds;
    s->cfg = cfg;
    s->clients = calloc((size_t)cfg->max_clients, sizeof *s->clients);
    if (s->clients == NULL)
        return BRIDGE_E_NOMEM;
    for (int i = 0; i < cfg->max_clients; i++) {
        bridge_client_t *c = &s->clients[i];
        c->index = i;
        c->stream = s;
        pthread_mutex_init(&c->lock, NULL);
        pthread_cond_init(&c->wake, NULL);
    }
    pthread_mutex_init(&s->lock, NULL);
    s->started_s = bridge_now_s();
    s->running = true;
    if (pthread_create(&s->thread, NULL, broadcast_thread, s) != 0) {
        s->running = false;
        bridge_stream_fini(s);
        return BRIDGE_E_NOMEM;
    }
    return BRIDGE_OK;
}

/* Call after the HTTP server has stopped (mg_stop closes every WebSocket first). */
void bridge_stream_fini(bridge_stream_t *s)
{
    if (s->clients == NULL)
        return;
    if (__atomic_exchange_n(&s->running, false, __ATOMIC_ACQ_REL))
        pthread_join(s->thread, NULL);
    for (int i = 0; i < s->cfg->max_clients; i++) {
        frame_unref(s->clients[i].pending);
        pthread_mutex_destroy(&s->clients[i].lock);
        pthread_cond_destroy(&s->clients[i].wake);
    }
    pthread_mutex_destroy(&s->lock);
    free(s->clients);
    s->clients = NULL;
}

void bridge_stream_attach(bridge_stream_t *s, struct mg_context *ctx)
{
    mg_set_websocket_handler(ctx, "/ws", on_connect, on_ready, on_data, on_close, s);
}

cJSON *bridge_stream_json(bridge_stream_t *s)
{
    cJSON *o = cJSON_CreateObject();
    uint64_t sent = 0, dropped = 0;
    pthread_mutex_lock(&s->lock);
    cJSON *per = cJSON_CreateArray();
    for (int i = 0; i < s->cfg->max_clients; i++) {
        bridge_client_t *c = &s->clients[i];
        if (c->state != BRIDGE_SLOT_OPEN)
            continue;
        pthread_mutex_lock(&c->lock);
        cJSON *e = cJSON_CreateObject();
        cJSON_AddNumberToObject(e, "client", i);
        cJSON_AddNumberToObject(e, "sent", (double)c->sent);
        cJSON_AddNumberToObject(e, "dropped", (double)c->dropped);
        sent += c->sent;
        dropped += c->dropped;
        pthread_mutex_unlock(&c->lock);
        cJSON_AddItemToArray(per, e);
    }
    cJSON_AddNumberToObject(o, "clients", s->n_open);
    cJSON_AddNumberToObject(o, "max_clients", s->cfg->max_clients);
    cJSON_AddNumberToObject(o, "rejected", (double)s->rejected);
    cJSON_AddNumberToObject(o, "frames", (double)s->frames);
    pthread_mutex_unlock(&s->lock);
    cJSON_AddNumberToObject(o, "rate_hz", s->cfg->rate_hz);
    cJSON_AddNumberToObject(o, "sent", (double)sent);
    cJSON_AddNumberToObject(o, "dropped", (double)dropped);
    cJSON_AddItemToObject(o, "per_client", per);
    cJSON_AddNumberToObject(o, "uptime_s", bridge_now_s() - s->started_s);
    return o;
}
