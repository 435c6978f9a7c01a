/* bridge_stream: the WebSocket stream at /ws. A broadcast thread builds one JSON snapshot per
 * tick and offers it to every client; each client has one pending-frame slot and a sender
 * thread. A frame that arrives before the previous one was written replaces it (counted as
 * dropped): a slow client costs at most one frame being written plus one pending, whatever its
 * speed, and never delays the others. The trace points are not in the shared frame: each
 * client has its own cursor into the bridge's trace ring, and its sender adds every point since
 * that cursor to the frame it writes, so a dropped frame drops no point (only a client more
 * than the ring, BRIDGE_TRACE_LEN points, behind loses the oldest, reported as trace_lost).
 *
 * Client-to-bridge messages are JSON text ({"op": "ping"}); binary, fragmented, oversized or
 * malformed messages close the connection with a reason (RFC 6455 codes 1003, 1009, 1007), and
 * clients above --max-clients are closed with 1013 and a reason. Nothing a client sends reaches
 * DDS. Several presses (--press, repeatable): each client shows one press, chosen with
 * /ws?press=ID (default the first) and changed with {"op": "select", "press": ID}; every frame
 * carries the press_id it is about and the list of every served press with its axis state and
 * active alarms (the page's selector), and the trace is that press's, from the client's own
 * cursor into that press's ring (a select starts it at the oldest point the ring holds).
 * The handshake and the reading of client frames are the bridge's own (bridge_ws.c: a
 * frame's length is refused from its header): civetweb's connect handler runs the connection on
 * its worker thread for the connection's life; writes go through civetweb. */
#include <stdatomic.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <strings.h>
#include <sys/socket.h>
#include <time.h>

#include <cjson/cJSON.h>
#include <civetweb.h>

#include "bridge.h"
#include "bridge_auth.h"

struct bridge_frame {
    atomic_int refs;
    int press; /* the press it is about */
    size_t len;
    char text[];
};

static bridge_frame_t *frame_new(const char *text, size_t len)
{
    bridge_frame_t *f = malloc(sizeof *f + len + 1);
    if (f == NULL)
        return NULL;
    atomic_init(&f->refs, 1);
    f->press = 0;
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

/* The frame f with this client's trace spliced in before its closing brace:
 * ...,"trace":[rows since the client's cursor],"trace_lost":n}. Returns a new text (free()) or
 * NULL. */
static char *with_trace(bridge_client_t *c, const bridge_frame_t *f, bridge_trace_point_t *pts,
                        size_t *len, bool *skip)
{
    uint64_t lost = 0;
    *skip = false;
    pthread_mutex_lock(&c->lock);
    uint64_t from = c->trace_from;
    uint32_t gen = c->select_gen;
    bool same = c->press == f->press;
    pthread_mutex_unlock(&c->lock);
    if (!same) {
        *skip = true; /* selected another press since the frame was offered */
        return NULL;
    }
    int n = bridge_dds_trace(c->stream->dds, f->press, pts, BRIDGE_TRACE_PER_FRAME, &from,
                             &lost);
    pthread_mutex_lock(&c->lock);
    same = c->select_gen == gen;
    if (same)
        c->trace_from = from;
    pthread_mutex_unlock(&c->lock);
    if (!same) {
        *skip = true; /* these points are of the press before the select */
        return NULL;
    }
    cJSON *tr = bridge_trace_json(pts, n);
    char *rows = cJSON_PrintUnformatted(tr);
    cJSON_Delete(tr);
    if (rows == NULL || f->len < 2 || f->text[f->len - 1] != '}') {
        cJSON_free(rows);
        return NULL;
    }
    size_t rl = strlen(rows), cap = f->len + rl + 64;
    char *out = malloc(cap);
    if (out != NULL) {
        memcpy(out, f->text, f->len - 1);
        int k = snprintf(out + f->len - 1, cap - (f->len - 1), ",\"trace\":%s,\"trace_lost\":%llu}",
                         rows, (unsigned long long)lost);
        *len = f->len - 1 + (size_t)k;
    }
    cJSON_free(rows);
    pthread_mutex_lock(&c->lock);
    c->trace_sent += (uint64_t)n;
    c->trace_lost += lost;
    pthread_mutex_unlock(&c->lock);
    return out;
}

static void *sender_thread(void *arg)
{
    bridge_client_t *c = arg;
    bridge_stream_t *s = c->stream;
    bridge_trace_point_t *pts = malloc(BRIDGE_TRACE_LEN * sizeof *pts);

    cJSON *hello = cJSON_CreateObject();
    cJSON_AddStringToObject(hello, "type", "hello");
    pthread_mutex_lock(&c->lock);
    int press = c->press;
    pthread_mutex_unlock(&c->lock);
    cJSON_AddStringToObject(hello, "press_id", s->cfg->presses[press]);
    cJSON *ids = cJSON_AddArrayToObject(hello, "presses");
    for (int k = 0; k < s->cfg->n_presses; k++)
        cJSON_AddItemToArray(ids, cJSON_CreateString(s->cfg->presses[k]));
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
        /* The trace is this client's: every point since its cursor, whatever frames were
         * dropped before this one. Blocks while this client's socket is full; the broadcast
         * thread meanwhile replaces the pending frame instead of queueing. */
        size_t len = 0;
        bool skipped = false; /* a frame of the press selected before */
        pthread_mutex_lock(&c->write_lock);
        char *text = failed || pts == NULL ? NULL : with_trace(c, f, pts, &len, &skipped);
        int w =
            text == NULL ? -1 : mg_websocket_write(c->conn, MG_WEBSOCKET_OPCODE_TEXT, text, len);
        pthread_mutex_unlock(&c->write_lock);
        free(text);
        frame_unref(f);
        pthread_mutex_lock(&c->lock);
        if (w > 0)
            c->sent++;
        else if (!skipped)
            c->write_failed = true;
    }
    pthread_mutex_unlock(&c->lock);
    free(pts);
    return NULL;
}

/* ---- the connection: handshake, reader loop, close ------------------------------------------ */

/* Takes a free slot for conn and starts its sender, or NULL when every slot is taken. */
static bridge_client_t *open_slot(bridge_stream_t *s, struct mg_connection *conn, int press)
{
    bridge_client_t *c = NULL;
    pthread_mutex_lock(&s->lock);
    for (int i = 0; i < s->cfg->max_clients; i++) {
        if (s->clients[i].state == BRIDGE_SLOT_FREE) {
            c = &s->clients[i];
            c->state = BRIDGE_SLOT_OPEN;
            c->conn = conn;
            c->pending = NULL;
            c->sent = c->dropped = c->trace_sent = c->trace_lost = 0;
            c->write_failed = c->sender_started = false;
            c->press = press;
            c->select_gen = 0;
            /* A new client gets the whole ring first (the last seconds of the plots). */
            uint64_t head = bridge_dds_trace_head(s->dds, press);
            c->trace_from = head > BRIDGE_TRACE_LEN ? head - BRIDGE_TRACE_LEN : 0;
            s->n_open++;
            break;
        }
    }
    if (c == NULL)
        s->rejected++;
    pthread_mutex_unlock(&s->lock);
    return c;
}

static void close_slot(bridge_stream_t *s, bridge_client_t *c)
{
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

/* {"op": "select", "press": ID}: the client shows that press from now on. Its pending frame
 * (of the press before) is dropped and its trace starts at the oldest point of the new press's
 * ring; the reply is {"type": "selected", press_id} or an error naming the presses served. */
static void select_press(bridge_client_t *c, const char *id)
{
    bridge_stream_t *s = c->stream;
    int k = bridge_dds_press_index(s->dds, id);
    cJSON *r = cJSON_CreateObject();
    if (k < 0) {
        char m[BRIDGE_PRESSES_MAX * 35 + 96];
        int at = snprintf(m, sizeof m, "press '%.32s' is not served by this bridge (it serves", id);
        for (int i = 0; i < s->cfg->n_presses && at > 0 && (size_t)at < sizeof m; i++)
            at +=
                snprintf(m + at, sizeof m - (size_t)at, "%s %s", i ? "," : "", s->cfg->presses[i]);
        if (at > 0 && (size_t)at < sizeof m)
            snprintf(m + at, sizeof m - (size_t)at, ")");
        cJSON_AddStringToObject(r, "type", "error");
        cJSON_AddStringToObject(r, "message", m);
    } else {
        pthread_mutex_lock(&c->write_lock); /* released after the answer is written */
        uint64_t head = bridge_dds_trace_head(s->dds, k);
        pthread_mutex_lock(&c->lock);
        __atomic_store_n(&c->press, k, __ATOMIC_RELAXED);
        c->select_gen++;
        c->trace_from = head > BRIDGE_TRACE_LEN ? head - BRIDGE_TRACE_LEN : 0;
        frame_unref(c->pending);
        c->pending = NULL;
        pthread_mutex_unlock(&c->lock);
        cJSON_AddStringToObject(r, "type", "selected");
        cJSON_AddStringToObject(r, "press_id", s->cfg->presses[k]);
        ws_send_json(c->conn, r);
        pthread_mutex_unlock(&c->write_lock);
        cJSON_Delete(r);
        return;
    }
    ws_send_json(c->conn, r);
    cJSON_Delete(r);
}

/* One client frame, already unmasked. Returns false when the connection must close (the close
 * frame already sent). */
static bool on_frame(bridge_client_t *c, struct mg_connection *conn, const bridge_ws_frame_t *f,
                     char *data)
{
    size_t len = (size_t)f->length;
    if (f->opcode == MG_WEBSOCKET_OPCODE_CONNECTION_CLOSE) {
        bridge_ws_close(conn, 1000, "closed by the client");
        return false;
    }
    if (f->opcode == MG_WEBSOCKET_OPCODE_PING) {
        mg_websocket_write(conn, MG_WEBSOCKET_OPCODE_PONG, data, len);
        return true;
    }
    if (f->opcode == MG_WEBSOCKET_OPCODE_PONG)
        return true;
    if (!f->masked || f->rsv != 0) {
        bridge_ws_close(conn, 1002,
                        f->masked ? "reserved bits set" : "client frames must be masked");
        return false;
    }
    if (!f->fin || f->opcode == MG_WEBSOCKET_OPCODE_CONTINUATION) {
        bridge_ws_close(conn, 1003, "fragmented messages are not accepted");
        return false;
    }
    if (f->opcode == MG_WEBSOCKET_OPCODE_BINARY) {
        bridge_ws_close(conn, 1003, "binary frames are not accepted: send JSON text");
        return false;
    }
    if (f->opcode != MG_WEBSOCKET_OPCODE_TEXT) {
        bridge_ws_close(conn, 1002, "unknown WebSocket opcode");
        return false;
    }
    cJSON *reply = NULL;
    char msg[120], press[33];
    int sel = bridge_ws_select(data, len, press, msg, sizeof msg);
    if (sel == 1 && c != NULL) {
        select_press(c, press);
        return true;
    }
    if (sel < 0) {
        reply = cJSON_CreateObject();
        cJSON_AddStringToObject(reply, "type", "error");
        cJSON_AddStringToObject(reply, "message", msg);
    } else if (!bridge_ws_message(data, len, &reply, msg, sizeof msg)) {
        bridge_ws_close(conn, 1007, msg);
        return false;
    }
    ws_send_json(conn, reply);
    cJSON_Delete(reply);
    return true;
}

/* The press of /ws?press=ID (the first --press without it), or -1 when the bridge does not
 * serve it. */
static int ws_press(bridge_stream_t *s, const struct mg_connection *conn)
{
    const char *qs = mg_get_request_info(conn)->query_string;
    char id[64] = "";
    if (qs != NULL && mg_get_var(qs, strlen(qs), "press", id, sizeof id) < -1)
        return -1;
    return bridge_dds_press_index(s->dds, id);
}

/* bridge_ws_serve's frame callback: ctx is the client. */
static bool on_ws_frame(void *ctx, const bridge_ws_frame_t *f, char *data)
{
    bridge_client_t *c = ctx;
    return on_frame(c, c->conn, f, data);
}

/* civetweb's WebSocket connect handler, called on the worker thread before its handshake, once
 * civetweb has checked the version and the key: the bridge answers the handshake itself, runs
 * the connection to its end here, and returns 1 so that civetweb does not run its own reader
 * and closes the connection. */
static int h_ws(const struct mg_connection *cconn, void *cbdata)
{
    bridge_stream_t *s = cbdata;
    struct mg_connection *conn = (struct mg_connection *)cconn; /* it is this thread's */
    /* The login (--auth-tokens, bridge_auth.h): a token for the WebSocket too. */
    char amsg[256];
    int astatus = bridge_auth_check(s->cfg->auth, conn, 0, amsg, sizeof amsg);
    if (astatus != 0) {
        cJSON *o = cJSON_CreateObject();
        cJSON_AddStringToObject(o, "error", amsg);
        cJSON_AddNumberToObject(o, "status", astatus);
        char *body = cJSON_PrintUnformatted(o);
        cJSON_Delete(o);
        mg_printf(conn,
                  "HTTP/1.1 %d %s\r\nContent-Type: application/json\r\nContent-Length: %zu\r\n"
                  "Connection: close\r\n\r\n%s",
                  astatus, astatus == 401 ? "Unauthorized" : "Forbidden",
                  body != NULL ? strlen(body) : 0, body != NULL ? body : "");
        cJSON_free(body);
        return 1;
    }
    int press = ws_press(s, conn);
    if (press < 0) {
        const char *why = "{\"error\":\"/ws?press=: a press this bridge does not serve (GET "
                          "/api/status lists them)\",\"status\":404}";
        mg_printf(conn,
                  "HTTP/1.1 404 Not Found\r\nContent-Type: application/json\r\n"
                  "Content-Length: %zu\r\nConnection: close\r\n\r\n%s",
                  strlen(why), why);
        return 1;
    }
    bridge_ws_io_t io;
    if (!bridge_ws_accept(conn, s->listen_port, NULL, &io))
        return 1;
    bridge_client_t *c = open_slot(s, conn, press);
    if (c == NULL) {
        char reason[120];
        snprintf(reason, sizeof reason, "too many clients: the limit is %d (--max-clients)",
                 s->cfg->max_clients);
        bridge_ws_close(conn, 1013, reason);
        bridge_ws_discard(&io, 1000);
        return 1;
    }
    if (pthread_create(&c->sender, NULL, sender_thread, c) == 0)
        c->sender_started = true;
    else
        bridge_ws_close(conn, 1011, "bridge could not start a sender thread");
    if (c->sender_started)
        bridge_ws_serve(&io, BRIDGE_WS_MSG_MAX, &s->stopping, on_ws_frame, c);
    close_slot(s, c);
    return 1;
}

/* ---- broadcast thread ------------------------------------------------------------------------ */

static void *broadcast_thread(void *arg)
{
    bridge_stream_t *s = arg;
    static bridge_view_t view; /* one broadcast thread; too large for a small stack */
    const long long period_ns = (long long)(1e9 / s->cfg->rate_hz);
    struct timespec next;
    clock_gettime(CLOCK_MONOTONIC, &next);
    uint64_t seq = 0;
    while (__atomic_load_n(&s->running, __ATOMIC_ACQUIRE)) {
        long long ns = next.tv_nsec + period_ns;
        next.tv_sec += (time_t)(ns / 1000000000LL);
        next.tv_nsec = (long)(ns % 1000000000LL);
        clock_nanosleep(CLOCK_MONOTONIC, TIMER_ABSTIME, &next, NULL);

        /* One frame per press that a client shows; the trace is added per client by its
         * sender (with_trace). Every frame lists every press (the page's selector). */
        bool shown[BRIDGE_PRESSES_MAX] = {false};
        pthread_mutex_lock(&s->lock);
        int open = s->n_open;
        for (int i = 0; i < s->cfg->max_clients; i++)
            if (s->clients[i].state == BRIDGE_SLOT_OPEN)
                shown[__atomic_load_n(&s->clients[i].press, __ATOMIC_RELAXED)] = true;
        pthread_mutex_unlock(&s->lock);
        if (open == 0)
            continue;
        bridge_press_summary_t sum[BRIDGE_PRESSES_MAX];
        int n_presses = bridge_dds_summaries(s->dds, sum);
        seq++;
        for (int k = 0; k < n_presses; k++) {
            if (!shown[k])
                continue;
            bridge_dds_snapshot(s->dds, k, &view, NULL, 0, NULL);
            cJSON *o = bridge_view_json(&view, NULL, 0);
            cJSON_AddNumberToObject(o, "seq", (double)seq);
            cJSON_AddNumberToObject(o, "clients", open);
            cJSON_AddStringToObject(o, "press_id", s->cfg->presses[k]);
            cJSON_AddItemToObject(o, "presses", bridge_presses_json(sum, n_presses));
            char *text = cJSON_PrintUnformatted(o);
            cJSON_Delete(o);
            if (text == NULL)
                continue;
            bridge_frame_t *f = frame_new(text, strlen(text));
            cJSON_free(text);
            if (f == NULL)
                continue;
            f->press = k;
            pthread_mutex_lock(&s->lock);
            s->frames++;
            for (int i = 0; i < s->cfg->max_clients; i++) {
                bridge_client_t *c = &s->clients[i];
                if (c->state == BRIDGE_SLOT_OPEN &&
                    __atomic_load_n(&c->press, __ATOMIC_RELAXED) == k)
                    offer(c, f);
            }
            pthread_mutex_unlock(&s->lock);
            frame_unref(f);
        }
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
        pthread_mutex_init(&c->write_lock, NULL);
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
        pthread_mutex_destroy(&s->clients[i].write_lock);
        pthread_cond_destroy(&s->clients[i].wake);
    }
    pthread_mutex_destroy(&s->lock);
    free(s->clients);
    s->clients = NULL;
}

void bridge_stream_attach(bridge_stream_t *s, struct mg_context *ctx, int listen_port)
{
    s->listen_port = listen_port;
    /* h_ws serves every connection to its end (plain TCP and TLS): civetweb's reader, its ready,
     * data and close handlers never run. */
    mg_set_websocket_handler(ctx, "/ws", h_ws, NULL, NULL, NULL, s);
}

void bridge_stream_stop_readers(bridge_stream_t *s)
{
    __atomic_store_n(&s->stopping, true, __ATOMIC_RELEASE);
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
        cJSON_AddNumberToObject(e, "trace_sent", (double)c->trace_sent);
        cJSON_AddNumberToObject(e, "trace_lost", (double)c->trace_lost);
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
