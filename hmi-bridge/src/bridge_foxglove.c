/* bridge_foxglove: the Foxglove WebSocket protocol, server side (see bridge_foxglove.h).
 *
 * Protocol (foxglove.websocket.v1, https://github.com/foxglove/ws-protocol): on connecting the
 * server sends {"op":"serverInfo"} and {"op":"advertise","channels":[...]} (text); the client
 * sends {"op":"subscribe","subscriptions":[{"id":S,"channelId":C}]} and
 * {"op":"unsubscribe","subscriptionIds":[S]}; messages go out as binary frames: opcode 0x01,
 * subscription id (uint32 LE), receive timestamp (uint64 LE, ns since the epoch), then the JSON
 * payload. Each client has its own sender thread that wakes FOXGLOVE_RATE_HZ times a second,
 * copies the bridge's latest view (bridge_dds_snapshot) and sends what is new on the channels it
 * subscribed; a slow client only slows its own thread (it then skips PressState samples: each
 * tick sends the newest). Client messages larger than BRIDGE_WS_MSG_MAX (refused from the frame
 * header: the bridge's own reader, bridge_ws.c, plain TCP and TLS), binary or malformed ones
 * close the connection with a reason, like the /ws stream.
 *
 * A bridge that serves several presses advertises the four channels of each: press K (0-based,
 * in --press order) has the channel ids 4K + 1 .. 4K + 4, topics <press_id>/PressState ...; the
 * first press's ids are those of a one-press bridge. */
#include "bridge_foxglove.h"

#include <math.h>
#include <stdatomic.h>
#include <stddef.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

#include <cjson/cJSON.h>
#include <civetweb.h>

#include "bridge_auth.h"
#include "press_json.h"

enum { CH_STATE = 1, CH_STATUS, CH_ALARM, CH_TRACE, CH_COUNT = CH_TRACE };
static const char *const ch_names[CH_COUNT + 1] = {NULL, "PressState", "RuntimeStatus", "Alarm",
                                                   "TonnageTrace"};

typedef struct fg_client {
    struct mg_connection *conn;
    pthread_t thread;
    bool started;
    atomic_bool open;
    pthread_mutex_t lock; /* guards sub_id (on_data writes, the sender reads) */
    int64_t sub_id[BRIDGE_PRESSES_MAX][CH_COUNT + 1]; /* per press and channel; -1: none */
    pthread_mutex_t write_lock; /* civetweb: one writer at a time per connection */
} fg_client_t;

static struct {
    bridge_dds_t *dds;
    const bridge_config_t *cfg;
    int listen_port; /* the bound port, to find a connection's socket */
    bool stopping;   /* the readers end (bridge_foxglove_stop_readers) */
    char *schema[CH_COUNT + 1];
    pthread_mutex_t lock;
    int n_clients;
} fg;

/* ---- messages: fields named as in idl/press.idl ------------------------------------------- */

static void add_num(cJSON *o, const char *k, double v)
{
    if (isfinite(v))
        cJSON_AddNumberToObject(o, k, v);
    else
        cJSON_AddNullToObject(o, k);
}

/* PressState in the contract's form, the axis state as its number (as in idl/press.idl). */
static cJSON *msg_state(const press_PressState *s)
{
    return press_json_state(s, NULL);
}

static cJSON *msg_status(const press_RuntimeStatus *s)
{
    return press_json_status(s, bridge_axis_state_name(s->axis_state));
}

static cJSON *msg_alarm(const char *press_id, const bridge_alarm_rec_t *a)
{
    cJSON *o = cJSON_CreateObject();
    cJSON_AddStringToObject(o, "press_id", press_id);
    cJSON_AddNumberToObject(o, "seq", a->seq);
    cJSON_AddNumberToObject(o, "cycle", (double)a->cycle);
    cJSON_AddNumberToObject(o, "code", a->code);
    cJSON_AddNumberToObject(o, "severity", a->severity);
    cJSON_AddBoolToObject(o, "active", a->active);
    cJSON_AddStringToObject(o, "message", a->message);
    return o;
}

/* A tonnage-trace point: PressState's fields of that cycle and PlantTruth's measured force with
 * the ram height it was measured at (null when no PlantTruth was seen). */
static cJSON *msg_trace(const char *press_id, const bridge_trace_point_t *p)
{
    cJSON *o = cJSON_CreateObject();
    cJSON_AddStringToObject(o, "press_id", press_id);
    cJSON_AddNumberToObject(o, "cycle", (double)p->cycle);
    add_num(o, "time_s", p->t_s);
    add_num(o, "ram_height_cmd_m", p->h_cmd_m);
    add_num(o, "ram_height_act_m", p->h_act_m);
    add_num(o, "motor_torque_ff_Nm", p->tau_ff_Nm);
    add_num(o, "motor_torque_act_Nm", p->tau_act_Nm);
    add_num(o, "force_est_N", p->force_est_N);
    add_num(o, "forming_force_N", p->force_act_N);
    add_num(o, "ram_height_m", p->force_h_m);
    return o;
}

/* The JSON Schema of a message, derived from a message built from a zeroed sample, so that the
 * schema cannot name other fields than the messages carry. Numbers may be null (not finite). */
static cJSON *schema_of(const cJSON *m)
{
    cJSON *s = cJSON_CreateObject();
    if (cJSON_IsObject(m)) {
        cJSON_AddStringToObject(s, "type", "object");
        cJSON *props = cJSON_AddObjectToObject(s, "properties");
        cJSON *req = cJSON_AddArrayToObject(s, "required");
        for (const cJSON *f = m->child; f != NULL; f = f->next) {
            cJSON_AddItemToObject(props, f->string, schema_of(f));
            cJSON_AddItemToArray(req, cJSON_CreateString(f->string));
        }
    } else if (cJSON_IsArray(m)) {
        cJSON_AddStringToObject(s, "type", "array");
        cJSON *it = cJSON_AddObjectToObject(s, "items");
        cJSON_AddStringToObject(it, "type", "number");
    } else if (cJSON_IsString(m)) {
        cJSON_AddStringToObject(s, "type", "string");
    } else if (cJSON_IsBool(m)) {
        cJSON_AddStringToObject(s, "type", "boolean");
    } else {
        cJSON *t = cJSON_AddArrayToObject(s, "type");
        cJSON_AddItemToArray(t, cJSON_CreateString("number"));
        cJSON_AddItemToArray(t, cJSON_CreateString("null"));
    }
    return s;
}

static char *schema_text(cJSON *msg, const char *title)
{
    cJSON *s = schema_of(msg);
    cJSON_AddStringToObject(s, "title", title);
    char *t = cJSON_PrintUnformatted(s);
    cJSON_Delete(s);
    cJSON_Delete(msg);
    return t;
}

const char *bridge_foxglove_schema(const char *channel)
{
    for (int c = 1; c <= CH_COUNT; c++)
        if (strcmp(channel, ch_names[c]) == 0)
            return fg.schema[c];
    return NULL;
}

/* ---- sending ----------------------------------------------------------------------------- */

static void send_text(fg_client_t *c, cJSON *o)
{
    char *t = cJSON_PrintUnformatted(o);
    if (t != NULL) {
        pthread_mutex_lock(&c->write_lock);
        mg_websocket_write(c->conn, MG_WEBSOCKET_OPCODE_TEXT, t, strlen(t));
        pthread_mutex_unlock(&c->write_lock);
        cJSON_free(t);
    }
}

static void fg_close(fg_client_t *c, unsigned code, const char *reason)
{
    char payload[125];
    size_t n = strlen(reason) < sizeof payload - 2 ? strlen(reason) : sizeof payload - 2;
    payload[0] = (char)((code >> 8) & 0xff);
    payload[1] = (char)(code & 0xff);
    memcpy(payload + 2, reason, n);
    pthread_mutex_lock(&c->write_lock);
    mg_websocket_write(c->conn, MG_WEBSOCKET_OPCODE_CONNECTION_CLOSE, payload, n + 2);
    pthread_mutex_unlock(&c->write_lock);
}

/* One message on a subscription: 0x01, subscription id, receive time, JSON (consumes o). */
static int send_message(fg_client_t *c, int64_t sub, cJSON *o)
{
    char *t = cJSON_PrintUnformatted(o);
    cJSON_Delete(o);
    if (t == NULL)
        return -1;
    size_t len = strlen(t);
    unsigned char *b = malloc(13 + len);
    if (b == NULL) {
        cJSON_free(t);
        return -1;
    }
    struct timespec ts;
    clock_gettime(CLOCK_REALTIME, &ts);
    uint64_t ns = (uint64_t)ts.tv_sec * 1000000000ull + (uint64_t)ts.tv_nsec;
    uint32_t id = (uint32_t)sub;
    b[0] = 0x01;
    for (int i = 0; i < 4; i++)
        b[1 + i] = (unsigned char)(id >> (8 * i));
    for (int i = 0; i < 8; i++)
        b[5 + i] = (unsigned char)(ns >> (8 * i));
    memcpy(b + 13, t, len);
    cJSON_free(t);
    pthread_mutex_lock(&c->write_lock);
    int w = mg_websocket_write(c->conn, MG_WEBSOCKET_OPCODE_BINARY, (const char *)b, 13 + len);
    pthread_mutex_unlock(&c->write_lock);
    free(b);
    return w > 0 ? 0 : -1;
}

/* The channel id of channel ch (CH_STATE ..) of press k, and back. */
static int channel_id(int k, int ch)
{
    return k * CH_COUNT + ch;
}

static void send_hello(fg_client_t *c)
{
    const char *press = fg.cfg->press_id;
    cJSON *info = cJSON_CreateObject();
    cJSON_AddStringToObject(info, "op", "serverInfo");
    cJSON_AddStringToObject(info, "name", "press-hmi-bridge");
    cJSON_AddArrayToObject(info, "capabilities");
    cJSON *enc = cJSON_AddArrayToObject(info, "supportedEncodings");
    cJSON_AddItemToArray(enc, cJSON_CreateString("json"));
    cJSON *meta = cJSON_AddObjectToObject(info, "metadata");
    cJSON_AddStringToObject(meta, "press_id", press);
    char list[BRIDGE_PRESSES_MAX * 34] = "";
    for (int k = 0; k < fg.cfg->n_presses; k++)
        snprintf(list + strlen(list), sizeof list - strlen(list), "%s%s", k ? "," : "",
                 fg.cfg->presses[k]);
    cJSON_AddStringToObject(meta, "presses", list);
    char v[16];
    snprintf(v, sizeof v, "%u", (unsigned)press_CONTRACT_VERSION);
    cJSON_AddStringToObject(meta, "contract_version", v);
    send_text(c, info);
    cJSON_Delete(info);

    cJSON *adv = cJSON_CreateObject();
    cJSON_AddStringToObject(adv, "op", "advertise");
    cJSON *chs = cJSON_AddArrayToObject(adv, "channels");
    for (int k = 0; k < fg.cfg->n_presses; k++)
        for (int ch = 1; ch <= CH_COUNT; ch++) {
            cJSON *o = cJSON_CreateObject();
            char topic[80], schema_name[48];
            snprintf(topic, sizeof topic, "%s/%s", fg.cfg->presses[k], ch_names[ch]);
            snprintf(schema_name, sizeof schema_name, "press.%s", ch_names[ch]);
            cJSON_AddNumberToObject(o, "id", channel_id(k, ch));
            cJSON_AddStringToObject(o, "topic", topic);
            cJSON_AddStringToObject(o, "encoding", "json");
            cJSON_AddStringToObject(o, "schemaName", schema_name);
            cJSON_AddStringToObject(o, "schema", fg.schema[ch]);
            cJSON_AddStringToObject(o, "schemaEncoding", "jsonschema");
            cJSON_AddItemToArray(chs, o);
        }
    send_text(c, adv);
    cJSON_Delete(adv);
}

/* What a client has been sent of one press. */
typedef struct fg_seen {
    uint64_t trace_from, last_cycle;
    uint32_t alarms;
    double status_rx;
    bool first;
} fg_seen_t;

/* Sends what is new of press k on the channels the client subscribed. Returns 0, or -1 when a
 * write failed. */
static int send_press(fg_client_t *c, int k, fg_seen_t *seen, bridge_view_t *view,
                      bridge_trace_point_t *pts)
{
    const char *id = fg.cfg->presses[k];
    int n = bridge_dds_snapshot(fg.dds, k, view, pts, FOXGLOVE_TRACE_PER_TICK, &seen->trace_from);
    if (seen->first) {
        /* Alarms from now on (the /ws stream and the page show the history). */
        seen->alarms = view->n_alarms;
        seen->first = false;
    }
    int64_t sub[CH_COUNT + 1];
    pthread_mutex_lock(&c->lock);
    memcpy(sub, c->sub_id[k], sizeof sub);
    pthread_mutex_unlock(&c->lock);
    int rc = 0;
    if (view->have_state && view->state.cycle != seen->last_cycle) {
        seen->last_cycle = view->state.cycle;
        if (sub[CH_STATE] >= 0)
            rc |= send_message(c, sub[CH_STATE], msg_state(&view->state));
    }
    if (view->have_status && view->status_rx_s != seen->status_rx) {
        seen->status_rx = view->status_rx_s;
        if (sub[CH_STATUS] >= 0)
            rc |= send_message(c, sub[CH_STATUS], msg_status(&view->status));
    }
    for (; seen->alarms < view->n_alarms; seen->alarms++) {
        if (view->n_alarms - seen->alarms > BRIDGE_ALARMS_KEPT)
            continue; /* overwritten in the ring before this client saw it */
        if (sub[CH_ALARM] >= 0)
            rc |= send_message(c, sub[CH_ALARM],
                               msg_alarm(id, &view->alarms[seen->alarms % BRIDGE_ALARMS_KEPT]));
    }
    for (int i = 0; i < n && sub[CH_TRACE] >= 0; i++)
        rc |= send_message(c, sub[CH_TRACE], msg_trace(id, &pts[i]));
    return rc;
}

static void *sender(void *arg)
{
    fg_client_t *c = arg;
    bridge_view_t *view = malloc(sizeof *view);
    bridge_trace_point_t *pts = malloc(FOXGLOVE_TRACE_PER_TICK * sizeof *pts);
    if (view == NULL || pts == NULL) {
        free(view);
        free(pts);
        return NULL;
    }
    send_hello(c);
    fg_seen_t seen[BRIDGE_PRESSES_MAX];
    for (int k = 0; k < BRIDGE_PRESSES_MAX; k++)
        seen[k] = (fg_seen_t){.last_cycle = UINT64_MAX, .status_rx = -1.0, .first = true};
    const long period_ns = 1000000000L / FOXGLOVE_RATE_HZ;
    struct timespec next;
    clock_gettime(CLOCK_MONOTONIC, &next);
    while (atomic_load(&c->open)) {
        next.tv_nsec += period_ns;
        if (next.tv_nsec >= 1000000000L) {
            next.tv_nsec -= 1000000000L;
            next.tv_sec++;
        }
        clock_nanosleep(CLOCK_MONOTONIC, TIMER_ABSTIME, &next, NULL);
        int rc = 0;
        for (int k = 0; k < fg.cfg->n_presses && rc == 0; k++)
            rc = send_press(c, k, &seen[k], view, pts);
        if (rc != 0)
            break; /* the connection failed: civetweb closes it */
    }
    free(view);
    free(pts);
    return NULL;
}

/* ---- civetweb callbacks ------------------------------------------------------------------ */

static int refuse(const struct mg_connection *conn, int status, const char *why)
{
    cJSON *o = cJSON_CreateObject();
    cJSON_AddStringToObject(o, "error", why);
    cJSON_AddNumberToObject(o, "status", status);
    char *body = cJSON_PrintUnformatted(o);
    cJSON_Delete(o);
    if (body != NULL) {
        mg_printf((struct mg_connection *)conn,
                  "HTTP/1.1 %d %s\r\nContent-Type: application/json\r\nContent-Length: %zu\r\n"
                  "Connection: close\r\n\r\n%s",
                  status,
                  status == 403   ? "Forbidden"
                  : status == 503 ? "Service Unavailable"
                                  : "Bad Request",
                  strlen(body), body);
        cJSON_free(body);
    }
    return 1;
}

static fg_client_t *on_ready(struct mg_connection *conn);
static bool on_frame(void *ctx, const bridge_ws_frame_t *f, char *data);
static void on_close(fg_client_t *c);

static int on_connect(const struct mg_connection *conn, void *cbdata)
{
    (void)cbdata;
    /* The subprotocol selects this protocol on "/": civetweb accepts only the one listed, and
     * a client that offers none is told where the other stream is. */
    const char *proto = mg_get_header(conn, "Sec-WebSocket-Protocol");
    if (proto == NULL || strstr(proto, FOXGLOVE_SUBPROTOCOL) == NULL)
        return refuse(conn, 400,
                      "WebSocket on / speaks the Foxglove protocol: offer the subprotocol "
                      "foxglove.websocket.v1 (the HMI's JSON stream is at /ws)");
    /* Same-origin, as /ws: a page of another site must not read the press through the
     * operator's browser; clients without Origin (viewers, scripts) pass. */
    const char *origin = mg_get_header(conn, "Origin"), *host = mg_get_header(conn, "Host");
    const char *o = origin != NULL ? strstr(origin, "://") : NULL;
    if (origin != NULL && (host == NULL || o == NULL || strcmp(o + 3, host) != 0))
        return refuse(conn, 403, "cross-origin WebSocket refused");
    /* The bridge's login (--auth-tokens), as for /ws: the Foxglove channels only read. */
    char msg[256];
    int status = bridge_auth_check(fg.cfg->auth, conn, 0, msg, sizeof msg);
    if (status != 0)
        return refuse(conn, status, msg);
    pthread_mutex_lock(&fg.lock);
    int full = fg.n_clients >= FOXGLOVE_MAX_CLIENTS;
    if (!full)
        fg.n_clients++;
    pthread_mutex_unlock(&fg.lock);
    if (full) {
        char why[96];
        snprintf(why, sizeof why, "too many Foxglove clients: the limit is %d",
                 FOXGLOVE_MAX_CLIENTS);
        return refuse(conn, 503, why);
    }
    /* The bridge's handshake and reader, as for /ws (bridge_ws.c): a frame's length is refused
     * from its header, plain TCP and TLS; civetweb's reader, which read a frame whole first,
     * never runs (this handler returns 1: civetweb then closes the connection). */
    struct mg_connection *wconn = (struct mg_connection *)conn; /* this thread's */
    bridge_ws_io_t io;
    if (bridge_ws_accept(wconn, fg.listen_port, FOXGLOVE_SUBPROTOCOL, &io)) {
        fg_client_t *c = on_ready(wconn);
        if (c != NULL && c->started)
            bridge_ws_serve(&io, BRIDGE_WS_MSG_MAX, &fg.stopping, on_frame, c);
        on_close(c);
    } else {
        pthread_mutex_lock(&fg.lock);
        fg.n_clients--;
        pthread_mutex_unlock(&fg.lock);
    }
    return 1;
}

/* The client of a new connection, with its sender thread (NULL: out of memory). */
static fg_client_t *on_ready(struct mg_connection *conn)
{
    fg_client_t *c = calloc(1, sizeof *c);
    if (c == NULL) {
        bridge_ws_close(conn, 1011, "bridge out of memory");
        return NULL;
    }
    c->conn = conn;
    atomic_init(&c->open, true);
    for (int k = 0; k < BRIDGE_PRESSES_MAX; k++)
        for (int i = 0; i <= CH_COUNT; i++)
            c->sub_id[k][i] = -1;
    pthread_mutex_init(&c->lock, NULL);
    pthread_mutex_init(&c->write_lock, NULL);
    c->started = pthread_create(&c->thread, NULL, sender, c) == 0;
    if (!c->started)
        fg_close(c, 1011, "bridge could not start a sender thread");
    return c;
}

/* subscribe / unsubscribe; anything else is answered with a status message (level 2, error). */
static int client_op(fg_client_t *c, const cJSON *m, char *why, size_t wn)
{
    const cJSON *op = cJSON_GetObjectItemCaseSensitive(m, "op");
    if (!cJSON_IsString(op)) {
        snprintf(why, wn, "a message needs \"op\" (subscribe or unsubscribe)");
        return -1;
    }
    if (strcmp(op->valuestring, "subscribe") == 0) {
        const cJSON *subs = cJSON_GetObjectItemCaseSensitive(m, "subscriptions"), *s;
        if (!cJSON_IsArray(subs)) {
            snprintf(why, wn, "subscribe needs \"subscriptions\": [{\"id\", \"channelId\"}]");
            return -1;
        }
        cJSON_ArrayForEach(s, subs)
        {
            const cJSON *id = cJSON_GetObjectItemCaseSensitive(s, "id");
            const cJSON *ch = cJSON_GetObjectItemCaseSensitive(s, "channelId");
            int n_ch = fg.cfg->n_presses * CH_COUNT;
            if (!cJSON_IsNumber(id) || !cJSON_IsNumber(ch) || id->valuedouble < 0 ||
                id->valuedouble > 4294967295.0 || ch->valueint < 1 || ch->valueint > n_ch) {
                snprintf(why, wn, "subscription needs id in [0, 2^32) and channelId in [1, %d]",
                         n_ch);
                return -1;
            }
            pthread_mutex_lock(&c->lock);
            c->sub_id[(ch->valueint - 1) / CH_COUNT][(ch->valueint - 1) % CH_COUNT + 1] =
                (int64_t)id->valuedouble;
            pthread_mutex_unlock(&c->lock);
        }
        return 0;
    }
    if (strcmp(op->valuestring, "unsubscribe") == 0) {
        const cJSON *ids = cJSON_GetObjectItemCaseSensitive(m, "subscriptionIds"), *i;
        if (!cJSON_IsArray(ids)) {
            snprintf(why, wn, "unsubscribe needs \"subscriptionIds\": [...]");
            return -1;
        }
        cJSON_ArrayForEach(i, ids)
        {
            pthread_mutex_lock(&c->lock);
            for (int k = 0; k < BRIDGE_PRESSES_MAX; k++)
                for (int ch = 1; ch <= CH_COUNT; ch++)
                    if (cJSON_IsNumber(i) && c->sub_id[k][ch] == (int64_t)i->valuedouble)
                        c->sub_id[k][ch] = -1;
            pthread_mutex_unlock(&c->lock);
        }
        return 0;
    }
    snprintf(why, wn, "op '%.40s' is not supported (capabilities: none)", op->valuestring);
    return -1;
}

/* One client frame, unmasked, at most BRIDGE_WS_MSG_MAX bytes (bridge_ws_serve refused longer
 * ones from the header). Returns false when the connection must close (the close sent). */
static bool on_frame(void *ctx, const bridge_ws_frame_t *f, char *data)
{
    fg_client_t *c = ctx;
    size_t len = (size_t)f->length;
    if (f->opcode == MG_WEBSOCKET_OPCODE_CONNECTION_CLOSE) {
        fg_close(c, 1000, "closed by the client");
        return false;
    }
    if (f->opcode == MG_WEBSOCKET_OPCODE_PING) {
        pthread_mutex_lock(&c->write_lock);
        mg_websocket_write(c->conn, MG_WEBSOCKET_OPCODE_PONG, data, len);
        pthread_mutex_unlock(&c->write_lock);
        return true;
    }
    if (f->opcode == MG_WEBSOCKET_OPCODE_PONG)
        return true;
    if (!f->masked || f->rsv != 0) {
        fg_close(c, 1002, f->masked ? "reserved bits set" : "client frames must be masked");
        return false;
    }
    if (f->opcode != MG_WEBSOCKET_OPCODE_TEXT || !f->fin) {
        fg_close(c, 1003, "only whole JSON text messages are accepted");
        return false;
    }
    cJSON *m = cJSON_ParseWithLength(data, len);
    if (!cJSON_IsObject(m)) {
        cJSON_Delete(m);
        fg_close(c, 1007, "not a JSON object");
        return false;
    }
    char why[160];
    if (client_op(c, m, why, sizeof why) != 0) {
        cJSON *st = cJSON_CreateObject();
        cJSON_AddStringToObject(st, "op", "status");
        cJSON_AddNumberToObject(st, "level", 2);
        cJSON_AddStringToObject(st, "message", why);
        send_text(c, st);
        cJSON_Delete(st);
    }
    cJSON_Delete(m);
    return true;
}

/* The end of a connection: its sender stopped, the client freed, the count down. */
static void on_close(fg_client_t *c)
{
    if (c != NULL) {
        atomic_store(&c->open, false);
        if (c->started)
            pthread_join(c->thread, NULL);
        pthread_mutex_destroy(&c->lock);
        pthread_mutex_destroy(&c->write_lock);
        free(c);
    }
    pthread_mutex_lock(&fg.lock);
    fg.n_clients--;
    pthread_mutex_unlock(&fg.lock);
}

int bridge_foxglove_attach(struct mg_context *ctx, bridge_dds_t *dds, const bridge_config_t *cfg,
                           int listen_port)
{
    fg.dds = dds;
    fg.cfg = cfg;
    fg.listen_port = listen_port;
    fg.stopping = false;
    pthread_mutex_init(&fg.lock, NULL);
    static press_PressState s0;
    static press_RuntimeStatus r0;
    static bridge_alarm_rec_t a0;
    static bridge_trace_point_t t0;
    fg.schema[CH_STATE] = schema_text(msg_state(&s0), "press::PressState (idl/press.idl)");
    fg.schema[CH_STATUS] =
        schema_text(msg_status(&r0), "press::RuntimeStatus (idl/press.idl; axis_state as text)");
    fg.schema[CH_ALARM] = schema_text(msg_alarm("", &a0), "press::Alarm (idl/press.idl)");
    fg.schema[CH_TRACE] =
        schema_text(msg_trace("", &t0), "tonnage trace: PressState and PlantTruth's force");
    for (int ch = 1; ch <= CH_COUNT; ch++)
        if (fg.schema[ch] == NULL)
            return -1;
    static const char *protos[] = {FOXGLOVE_SUBPROTOCOL};
    static struct mg_websocket_subprotocols sp = {1, protos};
    /* on_connect serves every connection to its end: civetweb's ready, data and close handlers
     * never run. */
    mg_set_websocket_handler_with_subprotocols(ctx, "/", &sp, on_connect, NULL, NULL, NULL, NULL);
    return 0;
}

void bridge_foxglove_stop_readers(void)
{
    __atomic_store_n(&fg.stopping, true, __ATOMIC_RELEASE);
}

void bridge_foxglove_detach(void)
{
    for (int ch = 1; ch <= CH_COUNT; ch++) {
        cJSON_free(fg.schema[ch]);
        fg.schema[ch] = NULL;
    }
}
