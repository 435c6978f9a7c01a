/* bridge_http: the HTTP side on civetweb. Static files from a fixed list (the page and the uPlot
 * files from hmi-bridge/web/node_modules), and the API (each call addresses one press with
 * ?press=ID, default the first --press; a press the bridge does not serve is 404):
 *   GET  /api/status     latest view, bridge counters
 *   GET  /api/capacity   tonnage envelope of the press in --config
 *   POST /api/command    {"command": ..., "strokes": N, "continuous": bool, "name": ...}
 *   POST /api/profile    a profile (JSON), ?name=...&activate=1; answers the runtime's status
 * Every error is JSON {"error": message, "status": code}. Bad input is answered here with a 4xx
 * and never reaches DDS. */
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>

#include <cjson/cJSON.h>
#include <civetweb.h>

#include "bridge.h"
#include "bridge_auth.h"
#include "bridge_foxglove.h"

#define CAPACITY_POINTS 121

static void send_text(struct mg_connection *conn, int status, const char *mime, const char *text,
                      size_t len)
{
    char clen[32];
    snprintf(clen, sizeof clen, "%zu", len);
    mg_response_header_start(conn, status);
    mg_response_header_add(conn, "Content-Type", mime, -1);
    mg_response_header_add(conn, "Cache-Control", "no-store", -1);
    mg_response_header_add(conn, "Content-Length", clen, -1);
    mg_response_header_send(conn);
    mg_write(conn, text, len);
}

/* Sends o (and deletes it). Returns the status, as civetweb's handlers do. */
static int send_json(struct mg_connection *conn, int status, cJSON *o)
{
    char *text = cJSON_PrintUnformatted(o);
    cJSON_Delete(o);
    if (text == NULL) {
        static const char oom[] = "{\"error\":\"out of memory\",\"status\":500}";
        send_text(conn, 500, "application/json", oom, sizeof oom - 1);
        return 500;
    }
    send_text(conn, status, "application/json", text, strlen(text));
    cJSON_free(text);
    return status;
}

static int send_error(struct mg_connection *conn, int status, const char *fmt, ...)
    __attribute__((format(printf, 3, 4)));
static int send_error(struct mg_connection *conn, int status, const char *fmt, ...)
{
    char msg[512];
    va_list ap;
    va_start(ap, fmt);
    vsnprintf(msg, sizeof msg, fmt, ap);
    va_end(ap);
    cJSON *o = cJSON_CreateObject();
    cJSON_AddStringToObject(o, "error", msg);
    cJSON_AddNumberToObject(o, "status", status);
    return send_json(conn, status, o);
}

static bool is_method(const struct mg_connection *conn, const char *m)
{
    return strcmp(mg_get_request_info(conn)->request_method, m) == 0;
}

/* Checks method, origin and content type of an API call. Returns 0 to go on, else the status
 * already sent. */
static int check_request(struct mg_connection *conn, const char *method)
{
    if (!is_method(conn, method)) {
        return send_error(conn, 405, "%s %s: use %s", mg_get_request_info(conn)->request_method,
                          mg_get_request_info(conn)->local_uri, method);
    }
    /* The login (--auth-tokens): a token for every API call, the operator role for a POST. */
    const bridge_http_t *hh = mg_get_user_data(mg_get_context(conn));
    char why[256];
    int arc = bridge_auth_check(hh->cfg->auth, conn, strcmp(method, "POST") == 0, why, sizeof why);
    if (arc != 0)
        return send_error(conn, arc, "%s", why);
    if (strcmp(method, "POST") == 0) {
        const char *ct = mg_get_header(conn, "Content-Type");
        if (ct == NULL || strncmp(ct, "application/json", 16) != 0)
            return send_error(conn, 415, "Content-Type must be application/json (got %s)",
                              ct != NULL ? ct : "none");
    }
    return 0;
}

/* Reads the request body into a new NUL-terminated buffer. A body over `limit` is refused with
 * 413 (read and discarded up to 4 x limit so the client sees the answer, then the connection is
 * closed). Returns 0 and the body, or the status already sent. */
static int read_body(struct mg_connection *conn, size_t limit, double deadline_s, const char *what,
                     char **out, size_t *len)
{
    double t_end = bridge_now_s() + deadline_s;
    *out = NULL;
    *len = 0;
    long long declared = mg_get_request_info(conn)->content_length;
    size_t cap = declared >= 0 && (unsigned long long)declared <= limit ? (size_t)declared : limit;
    char *buf = malloc(cap + 1);
    if (buf == NULL)
        return send_error(conn, 500, "out of memory");
    size_t n = 0;
    bool over = declared >= 0 && (unsigned long long)declared > limit;
    while (!over) {
        if (n == cap) {
            /* Full: one more byte tells whether an undeclared body is over the limit. */
            char extra;
            if (declared < 0 && mg_read(conn, &extra, 1) > 0)
                over = true;
            break;
        }
        if (bridge_now_s() > t_end) {
            free(buf);
            mg_disable_connection_keep_alive(conn);
            return send_error(conn, 408,
                              "%s: the body did not arrive within %.0f s (%zu bytes came)", what,
                              deadline_s, n);
        }
        int r = mg_read(conn, buf + n, cap - n);
        if (r <= 0)
            break;
        n += (size_t)r;
    }
    if (over) {
        free(buf);
        char sink[8192];
        size_t drained = 0;
        int r;
        while (drained < 4 * limit && (r = mg_read(conn, sink, sizeof sink)) > 0)
            drained += (size_t)r;
        mg_disable_connection_keep_alive(conn);
        if (declared >= 0)
            return send_error(conn, 413, "%s of %lld bytes exceeds the limit of %zu bytes", what,
                              declared, limit);
        return send_error(conn, 413, "%s exceeds the limit of %zu bytes", what, limit);
    }
    if (n == 0) {
        free(buf);
        return send_error(conn, 400, "%s: the request has no body", what);
    }
    buf[n] = '\0';
    *out = buf;
    *len = n;
    return 0;
}

static int status_code_for(bridge_err_t e)
{
    switch (e) {
    case BRIDGE_E_BUSY:
        return 503;
    case BRIDGE_E_NO_RUNTIME:
    case BRIDGE_E_TIMEOUT:
        return 504;
    case BRIDGE_E_INPUT:
        return 400;
    default:
        return 500;
    }
}

/* The press a request addresses: ?press=ID, or the first --press when it names none. Returns 0
 * and its index in *press, or the status already sent (404 for a press not served). */
static int request_press(bridge_http_t *h, struct mg_connection *conn, int *press)
{
    const char *qs = mg_get_request_info(conn)->query_string;
    char id[64] = "";
    if (qs != NULL && mg_get_var(qs, strlen(qs), "press", id, sizeof id) < -1)
        return send_error(conn, 400, "query parameter 'press' is too long (at most 32)");
    *press = bridge_dds_press_index(h->dds, id);
    if (*press >= 0)
        return 0;
    char list[BRIDGE_PRESSES_MAX * 35] = "";
    for (int k = 0; k < h->cfg->n_presses; k++)
        snprintf(list + strlen(list), sizeof list - strlen(list), "%s%s", k ? ", " : "",
                 h->cfg->presses[k]);
    return send_error(conn, 404, "press '%s' is not served by this bridge (it serves %s)", id,
                      list);
}

static int h_status(struct mg_connection *conn, void *cbdata)
{
    bridge_http_t *h = cbdata;
    int rc = check_request(conn, "GET");
    int press = 0;
    if (rc != 0 || (rc = request_press(h, conn, &press)) != 0)
        return rc;
    static __thread bridge_view_t v; /* large; one per civetweb worker */
    bridge_dds_snapshot(h->dds, press, &v, NULL, 0, NULL);
    cJSON *o = bridge_view_json(&v, NULL, 0);
    cJSON_ReplaceItemInObject(o, "type", cJSON_CreateString("status"));
    cJSON_AddStringToObject(o, "press_id", h->cfg->presses[press]);
    bridge_press_summary_t sum[BRIDGE_PRESSES_MAX];
    int n = bridge_dds_summaries(h->dds, sum);
    cJSON_AddItemToObject(o, "presses", bridge_presses_json(sum, n));
    cJSON_AddNumberToObject(o, "domain", h->cfg->domain);
    cJSON_AddStringToObject(o, "client_id", h->dds->client_id);
    cJSON_AddStringToObject(o, "role", bridge_role_str(bridge_auth_role(h->cfg->auth, conn)));
    cJSON *b = bridge_stream_json(h->stream);
    pthread_mutex_lock(&h->conns.lock);
    cJSON *cn = cJSON_AddObjectToObject(b, "connections");
    cJSON_AddNumberToObject(cn, "active", h->conns.n_active);
    cJSON_AddNumberToObject(cn, "refused", (double)h->conns.refused);
    cJSON_AddNumberToObject(cn, "max_per_addr", h->conns.max_per_addr);
    pthread_mutex_unlock(&h->conns.lock);
    cJSON_AddItemToObject(o, "bridge", b);
    return send_json(conn, 200, o);
}

static int h_capacity(struct mg_connection *conn, void *cbdata)
{
    bridge_http_t *h = cbdata;
    int rc = check_request(conn, "GET");
    if (rc != 0)
        return rc;
    send_text(conn, 200, "application/json", h->capacity_text, strlen(h->capacity_text));
    return 200;
}

static int h_command(struct mg_connection *conn, void *cbdata)
{
    bridge_http_t *h = cbdata;
    int rc = check_request(conn, "POST");
    int press = 0;
    if (rc != 0 || (rc = request_press(h, conn, &press)) != 0)
        return rc;
    char *body;
    size_t len;
    if ((rc = read_body(conn, BRIDGE_CMD_BODY_MAX, BRIDGE_CMD_BODY_S, "command", &body, &len)) != 0)
        return rc;
    bridge_cmd_t cmd;
    char msg[256];
    bridge_err_t e = bridge_parse_command(body, len, &cmd, msg, sizeof msg);
    free(body);
    if (e != BRIDGE_OK)
        return send_error(conn, 400, "%s", msg);
    bridge_cmd_result_t res;
    e = bridge_dds_command(h->dds, press, &cmd, h->cfg->cmd_timeout_ms, &res);
    if (e != BRIDGE_OK)
        return send_error(conn, status_code_for(e), "%s: %s (press %s, domain %d, %d ms)",
                          bridge_command_name(cmd.kind), bridge_strerror(e), h->cfg->presses[press],
                          h->cfg->domain, h->cfg->cmd_timeout_ms);
    /* 409: the request was valid but the runtime refused it in its present state. An accepted
     * command's answer waits for the state it leads to (bridge_wait.c). */
    cJSON *o = bridge_cmd_result_json(&cmd, &res);
    cJSON_AddStringToObject(o, "press_id", h->cfg->presses[press]);
    if (res.accepted && h->cfg->state_timeout_ms > 0) {
        bridge_state_wait_t w;
        bridge_wait_state(h->dds, press, cmd.kind, h->cfg->state_timeout_ms, &w);
        bridge_state_wait_json(o, &w);
    }
    return send_json(conn, res.accepted ? 200 : 409, o);
}

static int h_profile(struct mg_connection *conn, void *cbdata)
{
    bridge_http_t *h = cbdata;
    int rc = check_request(conn, "POST");
    int press = 0;
    if (rc != 0 || (rc = request_press(h, conn, &press)) != 0)
        return rc;
    const char *qs = mg_get_request_info(conn)->query_string;
    char qname[128] = "", qact[16] = "";
    if (qs != NULL) {
        if (mg_get_var(qs, strlen(qs), "name", qname, sizeof qname) < -1)
            return send_error(conn, 400, "query parameter 'name' is too long (at most 64)");
        mg_get_var(qs, strlen(qs), "activate", qact, sizeof qact);
    }
    char *body;
    size_t len;
    if ((rc = read_body(conn, BRIDGE_UPLOAD_MAX, BRIDGE_UPLOAD_BODY_S, "profile", &body, &len)) !=
        0)
        return rc;
    char name[65], msg[256];
    bridge_err_t e = bridge_check_profile(body, len, qname, name, msg, sizeof msg);
    if (e != BRIDGE_OK) {
        free(body);
        return send_error(conn, 400, "%s", msg);
    }
    bool activate = strcmp(qact, "1") == 0 || strcmp(qact, "true") == 0;
    bridge_profile_rec_t *res = malloc(sizeof *res);
    if (res == NULL) {
        free(body);
        return send_error(conn, 500, "out of memory");
    }
    e = bridge_dds_upload(h->dds, press, name, body, activate, h->cfg->upload_timeout_ms, res);
    free(body);
    if (e != BRIDGE_OK) {
        free(res);
        return send_error(
            conn, status_code_for(e), "upload of '%s': %s (press %s, domain %d, %d ms)", name,
            bridge_strerror(e), h->cfg->presses[press], h->cfg->domain, h->cfg->upload_timeout_ms);
    }
    /* 422: well-formed but the runtime's validation refused it; the reasons say why. */
    int status = res->accepted ? 200 : 422;
    cJSON *o = bridge_profile_json(res);
    cJSON_AddBoolToObject(o, "activate", activate);
    cJSON_AddStringToObject(o, "press_id", h->cfg->presses[press]);
    free(res);
    return send_json(conn, status, o);
}

/* The files the page needs, and nothing else of the web folder. */
static const struct {
    const char *uri, *file, *mime;
} static_files[] = {
    {"/", "index.html", "text/html; charset=utf-8"},
    {"/index.html", "index.html", "text/html; charset=utf-8"},
    {"/app.js", "app.js", "text/javascript; charset=utf-8"},
    {"/style.css", "style.css", "text/css; charset=utf-8"},
    {"/favicon.svg", "favicon.svg", "image/svg+xml"},
    {"/favicon.ico", "favicon.svg", "image/svg+xml"}, /* asked for by browsers without a link */
    {"/vendor/uPlot.iife.min.js", "node_modules/uplot/dist/uPlot.iife.min.js",
     "text/javascript; charset=utf-8"},
    {"/vendor/uPlot.min.css", "node_modules/uplot/dist/uPlot.min.css", "text/css; charset=utf-8"},
};

static int h_static(struct mg_connection *conn, void *cbdata)
{
    bridge_http_t *h = cbdata;
    const char *uri = mg_get_request_info(conn)->local_uri;
    for (size_t i = 0; i < sizeof static_files / sizeof static_files[0]; i++) {
        if (strcmp(uri, static_files[i].uri) != 0)
            continue;
        if (!is_method(conn, "GET") && !is_method(conn, "HEAD"))
            return send_error(conn, 405, "%s: use GET", uri);
        char path[1200];
        snprintf(path, sizeof path, "%s/%s", h->cfg->web_root, static_files[i].file);
        struct stat st;
        if (stat(path, &st) != 0)
            return send_error(conn, 404, "%s: %s is missing%s", uri, path,
                              strstr(path, "node_modules") != NULL
                                  ? " (run .ci/install-deps: npm install in hmi-bridge/web)"
                                  : "");
        mg_send_mime_file2(conn, path, static_files[i].mime, "Cache-Control: no-cache\r\n");
        return 200;
    }
    return send_error(conn, 404, "%s: not found", uri);
}

/* Sends a JSON error as a raw response and closes the connection: also right for a WebSocket
 * upgrade request, on which civetweb's error helpers send nothing. */
static int refuse_raw(struct mg_connection *conn, int status, const char *reason, const char *msg)
{
    cJSON *o = cJSON_CreateObject();
    cJSON_AddStringToObject(o, "error", msg);
    cJSON_AddNumberToObject(o, "status", status);
    char *body = cJSON_PrintUnformatted(o);
    cJSON_Delete(o);
    mg_printf(conn,
              "HTTP/1.1 %d %s\r\nContent-Type: application/json\r\nCache-Control: no-store\r\n"
              "Content-Length: %zu\r\nConnection: close\r\n\r\n%s",
              status, reason, body != NULL ? strlen(body) : 0, body != NULL ? body : "");
    cJSON_free(body);
    mg_disable_connection_keep_alive(conn);
    return status;
}

/* Every request, the WebSocket handshake included, passes here first: its Host must name this
 * bridge and its Origin (when a browser sent one) must be allowed (bridge_guard.c: DNS
 * rebinding). Returns 0 to go on, else the status already sent. */
static int begin_request(struct mg_connection *conn)
{
    bridge_http_t *h = mg_get_user_data(mg_get_context(conn));
    char msg[300];
    if (!__atomic_load_n(&h->guard_ready, __ATOMIC_ACQUIRE))
        return refuse_raw(conn, 503, "Service Unavailable", "the bridge is starting");
    const struct mg_request_info *ri = mg_get_request_info(conn);
    bridge_conns_active(&h->conns, ri->remote_addr, ri->remote_port);
    if (!bridge_guard_host_ok(&h->guard, mg_get_header(conn, "Host"), msg, sizeof msg))
        return refuse_raw(conn, 403, "Forbidden", msg);
    if (!bridge_guard_origin_ok(&h->guard, mg_get_header(conn, "Origin"), msg, sizeof msg))
        return refuse_raw(conn, 403, "Forbidden", msg);
    return 0;
}

static int log_message(const struct mg_connection *conn, const char *message)
{
    (void)conn;
    fprintf(stderr, "press-hmi-bridge: civetweb: %s\n", message);
    return 1;
}

bridge_err_t bridge_http_init(bridge_http_t *h, const bridge_config_t *cfg, bridge_dds_t *dds,
                              bridge_stream_t *stream)
{
    memset(h, 0, sizeof *h);
    h->cfg = cfg;
    h->dds = dds;
    h->stream = stream;

    diag_t dg;
    diag_init(&dg);
    int problems = cfg_load(cfg->config_path, &h->press, &dg);
    if (problems != 0) {
        for (int i = 0; i < dg.n_msgs; i++)
            fprintf(stderr, "press-hmi-bridge: %s\n", dg.msgs[i]);
        diag_fini(&dg);
        return BRIDGE_E_CONFIG;
    }
    diag_fini(&dg);
    cJSON *cap = bridge_capacity_json(&h->press, cfg->config_path, CAPACITY_POINTS);
    h->capacity_text = cJSON_PrintUnformatted(cap);
    cJSON_Delete(cap);
    if (h->capacity_text == NULL)
        return BRIDGE_E_NOMEM;

    /* TLS (--tls-cert): civetweb's, on the same address; "s" marks the port as TLS. */
    char listen_ports[sizeof cfg->listen + 2];
    snprintf(listen_ports, sizeof listen_ports, "%s%s", cfg->listen, cfg->tls_cert[0] ? "s" : "");
    char threads[16], req_timeout[16];
    /* Each WebSocket holds a worker for its whole life; one client address holds at most
     * max_conn_per_addr more (bridge_conn.c); 16 more serve the API whatever those do. */
    snprintf(threads, sizeof threads, "%d", cfg->max_clients + cfg->max_conn_per_addr + 16);
    snprintf(req_timeout, sizeof req_timeout, "%d", BRIDGE_REQUEST_TIMEOUT_MS);
    bridge_conns_init(&h->conns, cfg->max_conn_per_addr);
    /* No HTTP keep-alive: the API is low-rate, and a client reusing a connection that the
     * server's idle timeout is closing gets a reset (seen as "fetch failed" in the tests).
     * WebSocket pings are bridge_stream.c's (BRIDGE_WS_IDLE_MS). */
    // clang-format off
    const char *options[] = {
        "listening_ports", listen_ports,
        "num_threads", threads,
        "request_timeout_ms", req_timeout,
        "enable_keep_alive", "no",
        /* No civetweb WebSocket reader runs: /ws and "/" have the bridge's (bridge_ws.c). */
        cfg->tls_cert[0] ? "ssl_certificate" : NULL, cfg->tls_cert,
        NULL, NULL,
    };
    // clang-format on
    struct mg_callbacks cb;
    memset(&cb, 0, sizeof cb);
    cb.log_message = log_message;
    cb.begin_request = begin_request;
    cb.init_connection = bridge_conn_on_init;
    cb.connection_close = bridge_conn_on_close;
    cb.init_ssl = bridge_tls_init_ctx; /* the sessions, for /ws's reader (bridge_tls.c) */
    mg_init_library(cfg->tls_cert[0] ? MG_FEATURES_SSL : 0);
    h->ctx = mg_start(&cb, h, options);
    if (h->ctx == NULL) {
        fprintf(stderr, "press-hmi-bridge: cannot listen on %s (address in use or invalid)\n",
                cfg->listen);
        cJSON_free(h->capacity_text);
        h->capacity_text = NULL;
        mg_exit_library();
        bridge_conns_fini(&h->conns);
        return BRIDGE_E_HTTP;
    }
    mg_set_request_handler(h->ctx, "/api/status", h_status, h);
    mg_set_request_handler(h->ctx, "/api/capacity", h_capacity, h);
    mg_set_request_handler(h->ctx, "/api/command", h_command, h);
    mg_set_request_handler(h->ctx, "/api/profile", h_profile, h);
    struct mg_server_port ports[4];
    memset(ports, 0, sizeof ports);
    int n = mg_get_server_ports(h->ctx, 4, ports);
    h->port = n > 0 ? ports[0].port : -1;
    bridge_stream_attach(stream, h->ctx, h->port);
    /* A WebSocket on "/" with the subprotocol foxglove.websocket.v1: standard viewers. */
    if (bridge_foxglove_attach(h->ctx, dds, cfg, h->port) != 0)
        fprintf(stderr, "press-hmi-bridge: warning: Foxglove protocol not available\n");
    mg_set_request_handler(h->ctx, "/", h_static, h);
    bridge_conns_start(&h->conns, h->port);
    char msg[300];
    if (bridge_guard_init(&h->guard, cfg->listen, h->port,
                          (const char(*)[BRIDGE_ORIGIN_LEN])cfg->allow_origin, cfg->n_allow_origin,
                          msg, sizeof msg) != BRIDGE_OK) {
        fprintf(stderr, "press-hmi-bridge: %s\n", msg);
        bridge_http_fini(h);
        return BRIDGE_E_USAGE;
    }
    __atomic_store_n(&h->guard_ready, 1, __ATOMIC_RELEASE);
    return BRIDGE_OK;
}

void bridge_http_fini(bridge_http_t *h)
{
    if (h->ctx != NULL) {
        bridge_stream_stop_readers(h->stream); /* mg_stop waits for their worker threads */
        bridge_foxglove_stop_readers();
        bridge_conns_stop(&h->conns);
        mg_stop(h->ctx);
        h->ctx = NULL;
        bridge_foxglove_detach();
        mg_exit_library();
        bridge_conns_fini(&h->conns);
    }
    cJSON_free(h->capacity_text);
    h->capacity_text = NULL;
}
