/* bridge: press-hmi-bridge, the web HMI's server. It subscribes to the runtime's topics
 * (PressState, RuntimeStatus, Alarm, ProfileStatus, and the plant's PlantTruth for the measured
 * forming force), keeps the latest value of each, and serves the web page, a WebSocket stream of
 * JSON snapshots and a small HTTP API whose commands and uploads go out over DDS and return the
 * runtime's answer.
 *
 * Threads (none of this is realtime; the bridge is a DDS client of the runtime and never blocks
 * it: every topic it reads is written by the runtime whatever the bridge does):
 *   - the DDS thread (bridge_dds_*) waits on a waitset, takes samples, keeps the latest view and
 *     completes pending requests; no listeners are attached to any topic.
 *   - the broadcast thread (bridge_stream_*) builds one JSON snapshot per tick (rate_hz) and hands
 *     it to every WebSocket client as that client's latest frame, replacing an unsent one.
 *   - one sender thread per WebSocket client writes its latest frame; a slow client only loses
 *     frames (counted as dropped), it never makes memory grow.
 *   - civetweb's worker threads run the HTTP handlers and read the WebSocket frames.
 *
 * Everything here is set-up or non-realtime code: it allocates, locks and does I/O. */
#ifndef BRIDGE_H
#define BRIDGE_H

#include <pthread.h>
#include <stdbool.h>
#include <stddef.h>
#include <stdint.h>

#include "press_dds.h"
#include "press/cfg.h"
#include "press/profile.h"

/* Input limits. A larger request is answered with 413 (HTTP) or a close 1009 (WebSocket) and
 * never forwarded. The profile limit is the profile format's own (PROF_MAX_FILE_BYTES, 1 MiB). */
#define BRIDGE_CMD_BODY_MAX      4096u                         /* POST /api/command body, bytes */
#define BRIDGE_UPLOAD_MAX        ((size_t)PROF_MAX_FILE_BYTES) /* POST /api/profile body, bytes */
#define BRIDGE_WS_MSG_MAX        4096u    /* one client-to-bridge WebSocket message */
#define BRIDGE_MAX_CLIENTS_LIMIT 256      /* upper bound of --max-clients */
#define BRIDGE_MAX_STROKES       1000000u /* "strokes" of a start command */

#define BRIDGE_TRACE_LEN          1024 /* PressState points kept for the plots (4.1 s of the press) */
#define BRIDGE_TRACE_EVERY_CYCLES 4u   /* one trace point per 4 runtime cycles (4 ms at 1 kHz) */
/* Trace points in one /ws frame at most (~25 kB); the rest come with the next frames (a new
 * client's 1024 take 4). A frame over 100 kB would go out deflated with RSV1 set
 * (mg_websocket_write compresses those when the request offered gzip), which the bridge's own
 * handshake never negotiated: Chromium closes with "Invalid frame header". */
#define BRIDGE_TRACE_PER_FRAME 256
#define BRIDGE_STATE_DEPTH     1024 /* trace samples its reader holds (4.1 s of the press) */
#define BRIDGE_ALARMS_KEPT     16   /* recent Alarm events kept and streamed */
#define BRIDGE_REASONS_MAX     4096 /* ProfileStatus.reasons kept per status (truncated) */
#define BRIDGE_PENDING_MAX     16   /* commands and uploads waiting for the runtime at once */

#define BRIDGE_PRESSES_MAX PDDS_MAX_PRESSES /* presses one bridge serves (--press, repeatable) */

#define BRIDGE_ORIGIN_LEN       256 /* one --allow-origin entry, bytes */
#define BRIDGE_ALLOW_ORIGIN_MAX 8   /* --allow-origin entries */

/* One error enum for the bridge, with a string for every code (bridge_strerror). */
#define BRIDGE_ERRORS(X)                                                                           \
    X(BRIDGE_OK, "ok")                                                                             \
    X(BRIDGE_E_USAGE, "bad command-line option")                                                   \
    X(BRIDGE_E_CONFIG, "press configuration could not be loaded")                                  \
    X(BRIDGE_E_DDS, "DDS entity could not be created")                                             \
    X(BRIDGE_E_HTTP, "HTTP server could not be started")                                           \
    X(BRIDGE_E_NOMEM, "out of memory")                                                             \
    X(BRIDGE_E_INPUT, "invalid request")                                                           \
    X(BRIDGE_E_BUSY, "too many requests waiting for the runtime")                                  \
    X(BRIDGE_E_NO_RUNTIME, "no press-runtime matched on the domain")                               \
    X(BRIDGE_E_TIMEOUT, "the runtime did not answer in time")

typedef enum bridge_err {
#define BRIDGE_ENUM_(code, text) code,
    BRIDGE_ERRORS(BRIDGE_ENUM_)
#undef BRIDGE_ENUM_
} bridge_err_t;

const char *bridge_strerror(bridge_err_t e);

typedef struct bridge_config {
    char press_id[33]; /* the first --press: the press of a request that names none */
    char presses[BRIDGE_PRESSES_MAX][33]; /* every press served, in --press order */
    int n_presses;
    int domain;
    char listen[128];       /* civetweb listening_ports, e.g. "127.0.0.1:8080" (":0" = any) */
    char web_root[1024];    /* hmi-bridge/web of the source tree unless --web-root */
    char config_path[1024]; /* the press configuration (for /api/capacity) */
    double rate_hz;         /* WebSocket snapshot rate, >= 20 */
    int max_clients;        /* WebSocket clients at once */
    int cmd_timeout_ms;     /* runtime answer to a command */
    int upload_timeout_ms;  /* runtime answer to an upload (validation takes longer) */
    char allow_origin[BRIDGE_ALLOW_ORIGIN_MAX][BRIDGE_ORIGIN_LEN]; /* --allow-origin */
    int n_allow_origin;
    int max_conn_per_addr;          /* connections at once from one client address */
    int state_timeout_ms;           /* wait for the state an accepted command leads to */
    char tls_cert[1024];            /* --tls-cert: PEM with certificate and key; "" = plain HTTP */
    const struct bridge_auth *auth; /* --auth-tokens (bridge_auth.h); NULL = no login */
} bridge_config_t;

/* ---- Host, Origin and text checks (bridge_guard.c: pure, no I/O) ---------------------------- */

typedef struct bridge_guard {
    int port;              /* the bound port */
    bool any_address;      /* listening on every address */
    char listen_host[128]; /* the listen address's host (an IP literal or a name) */
    int n_allow;
    char allow[BRIDGE_ALLOW_ORIGIN_MAX][BRIDGE_ORIGIN_LEN];      /* exact Origin strings */
    char allow_host[BRIDGE_ALLOW_ORIGIN_MAX][BRIDGE_ORIGIN_LEN]; /* their hosts */
    int allow_port[BRIDGE_ALLOW_ORIGIN_MAX];
} bridge_guard_t;

/* Builds the rules from civetweb's listening address, the bound port and the --allow-origin
 * entries (scheme://host[:port]). BRIDGE_E_USAGE with a message when an entry is malformed. */
bridge_err_t bridge_guard_init(bridge_guard_t *g, const char *listen, int port,
                               const char (*allow)[BRIDGE_ORIGIN_LEN], int n_allow, char *msg,
                               size_t msg_len);
/* Whether a request's Host header names this bridge (see bridge_guard.c); a message if not. */
bool bridge_guard_host_ok(const bridge_guard_t *g, const char *host_header, char *msg,
                          size_t msg_len);
/* Whether an Origin header (NULL: none) may act on this bridge; a message if not. */
bool bridge_guard_origin_ok(const bridge_guard_t *g, const char *origin, char *msg, size_t msg_len);
/* Whether a JSON text is free of NUL bytes and of control characters in its strings (raw or
 * escaped, C0, DEL and C1); a message naming the first one if not. */
bool bridge_json_text_ok(const char *text, size_t len, char *msg, size_t msg_len);

/* ---- Latest view of the press (bridge_dds.c fills it, everyone else copies it) -------------- */

typedef struct bridge_trace_point {
    uint64_t cycle;
    double t_s;
    double h_cmd_m, h_act_m;
    double tau_ff_Nm, tau_act_Nm;
    double force_est_N;
    double force_act_N; /* PlantTruth.forming_force_N, NAN when no PlantTruth was seen */
    double force_h_m;   /* PlantTruth.ram_height_m of the same sample: force and height pair up
                         * even when the two topics' latest samples are cycles apart */
} bridge_trace_point_t;

typedef struct bridge_alarm_rec {
    uint32_t seq;
    uint64_t cycle;
    uint32_t code;
    int severity;
    bool active;
    char message[257];
} bridge_alarm_rec_t;

typedef struct bridge_profile_rec {
    bool valid;
    char name[65];
    char client_id[33];
    uint32_t seq;
    bool accepted;
    char reasons[BRIDGE_REASONS_MAX];
    press_ProfileFigures figures;
} bridge_profile_rec_t;

typedef struct bridge_view {
    uint64_t version; /* bumped on every new sample */
    double now_s;     /* monotonic time of the copy */
    bool have_state, have_status, have_truth;
    double state_rx_s, status_rx_s, truth_rx_s; /* monotonic time of the last sample */
    press_PressState state;
    press_RuntimeStatus status;
    press_PlantTruth truth;
    uint32_t n_alarms; /* events seen in all; the last BRIDGE_ALARMS_KEPT are kept */
    bridge_alarm_rec_t alarms[BRIDGE_ALARMS_KEPT]; /* ring indexed by event number */
    bridge_profile_rec_t profile;                  /* the last ProfileStatus seen (any client's) */
    /* The stored profiles' names from the newest ProfileList: the complete store (the
     * RuntimeStatus string stored_profiles is cut at 256 characters). */
    bool have_plist;
    uint32_t n_plist;
    char plist[press_PROFILE_LIST_MAX][65];
} bridge_view_t;

/* ---- Requests to the runtime -------------------------------------------------------------- */

typedef struct bridge_cmd {
    press_CommandKind kind;
    uint32_t count;
    bool continuous;
    char name[65];
} bridge_cmd_t;

typedef struct bridge_cmd_result {
    uint32_t seq;
    bool accepted;
    char reason[257];
    press_AxisState axis_state;
} bridge_cmd_result_t;

typedef struct bridge_pending {
    bool in_use, done, is_upload;
    int press; /* index of the press it was sent to */
    uint32_t seq;
    char name[65];
    bridge_cmd_result_t cmd;
    bridge_profile_rec_t *profile; /* the requester's record, filled by the DDS thread */
} bridge_pending_t;

/* What the bridge keeps of one press it serves (guarded by bridge_dds_t.lock). */
typedef struct bridge_press {
    char id[33];
    bridge_view_t view;
    bridge_trace_point_t trace[BRIDGE_TRACE_LEN];
    uint64_t trace_head; /* points written in all; the newest is trace[(head - 1) % LEN] */
} bridge_press_t;

typedef struct bridge_dds {
    const bridge_config_t *cfg;
    dds_entity_t pp, rd_state, rd_status, rd_alarm, rd_pstatus, rd_truth, rd_result, rd_plist;
    dds_entity_t rd_trace; /* PressState of every BRIDGE_TRACE_EVERY_CYCLES-th cycle, deep */
    dds_entity_t waitset;
    /* One PressCommand and one ProfileUpload writer per press (in its partition alone under
     * DDS Security). */
    dds_entity_t wr_cmd[BRIDGE_PRESSES_MAX], wr_upload[BRIDGE_PRESSES_MAX];
    char client_id[33];
    pthread_t thread;
    bool running;
    pthread_mutex_t lock; /* guards press[], pending, next_seq */
    pthread_cond_t answered;
    int n_presses; /* cfg->presses, in that order: press[0] is the default */
    bridge_press_t press[BRIDGE_PRESSES_MAX];
    bridge_pending_t pending[BRIDGE_PENDING_MAX];
    uint32_t next_seq;
} bridge_dds_t;

/* Creates the participant, readers, writers and the waitset, and starts the DDS thread.
 * set-up only. */
bridge_err_t bridge_dds_init(bridge_dds_t *d, const bridge_config_t *cfg);
void bridge_dds_fini(bridge_dds_t *d);

/* Every function below that takes `press` addresses the press with that index (0 ..
 * n_presses - 1, in --press order); the state of one press never enters another's view. */

/* The index of the press with this id, or -1 when the bridge does not serve it. An empty or
 * NULL id is the default press, 0. */
int bridge_dds_press_index(const bridge_dds_t *d, const char *press_id);

/* Copies the latest view (and up to max_points trace points newer than *trace_from, advancing
 * it; pass NULL points to skip the trace). Returns the number of points copied. */
int bridge_dds_snapshot(bridge_dds_t *d, int press, bridge_view_t *out,
                        bridge_trace_point_t *points, int max_points, uint64_t *trace_from);

/* Copies up to max_points trace points from *trace_from on, oldest first, and advances it (a
 * per-client cursor). *lost: points the ring overwrote before this client read them. */
int bridge_dds_trace(bridge_dds_t *d, int press, bridge_trace_point_t *points, int max_points,
                     uint64_t *trace_from, uint64_t *lost);
/* Points written in all (the cursor of the newest point + 1). */
uint64_t bridge_dds_trace_head(bridge_dds_t *d, int press);

/* One line per served press for a press selector: its axis state and alarms at a glance. */
typedef struct bridge_press_summary {
    char id[33];
    bool have_status;     /* a RuntimeStatus was seen */
    double status_age_s;  /* since the newest one (monotonic) */
    press_AxisState axis; /* from it */
    bool homed;
    uint32_t stroke_count;
    uint32_t active_alarms; /* its n_alarms: alarms active now */
} bridge_press_summary_t;

/* Fills out[0 .. n_presses - 1]; returns n_presses. */
int bridge_dds_summaries(bridge_dds_t *d, bridge_press_summary_t out[BRIDGE_PRESSES_MAX]);

/* Sends a PressCommand to the press and waits for the CommandResult with the same client_id
 * and seq from that press's runtime. BRIDGE_E_NO_RUNTIME / BRIDGE_E_TIMEOUT when nothing
 * answers within timeout_ms; BRIDGE_E_BUSY when BRIDGE_PENDING_MAX requests already wait. */
bridge_err_t bridge_dds_command(bridge_dds_t *d, int press, const bridge_cmd_t *cmd, int timeout_ms,
                                bridge_cmd_result_t *out);

/* Sends a ProfileUpload (the JSON text as given) to the press and waits for the ProfileStatus
 * with the same name, client_id and seq. */
bridge_err_t bridge_dds_upload(bridge_dds_t *d, int press, const char *name, const char *text,
                               bool activate, int timeout_ms, bridge_profile_rec_t *out);

/* ---- The state a command leads to (bridge_wait.c) ----------------------------------------- */

typedef struct bridge_state_wait {
    bool has_target;  /* the command leads to an axis state */
    bool reached;     /* the runtime reported it */
    char target[64];  /* e.g. "Standstill (homed)" */
    char state[32];   /* the last axis state seen after the answer */
    char reason[300]; /* why not reached */
    double after_s;   /* reached this long after the answer */
} bridge_state_wait_t;

/* After an accepted command: waits up to timeout_ms for the axis state the command leads to
 * (see bridge_wait.c), ErrorStop on the way, or the timeout. */
void bridge_wait_state(bridge_dds_t *d, int press, press_CommandKind kind, int timeout_ms,
                       bridge_state_wait_t *out);

/* ---- JSON (bridge_json.c: pure, no DDS calls, no I/O) -------------------------------------- */

const char *bridge_command_name(press_CommandKind k);
const char *bridge_axis_state_name(press_AxisState s);
const char *bridge_severity_name(int severity);

/* Parses a POST /api/command body: {"command": "...", "strokes": N, "continuous": bool,
 * "name": "..."}. Unknown fields, wrong types, out-of-range values and unknown commands are
 * refused with a message in msg. */
bridge_err_t bridge_parse_command(const char *body, size_t len, bridge_cmd_t *out, char *msg,
                                  size_t msg_len);

/* Checks a POST /api/profile body before it is forwarded: well-formed JSON, an object, and a
 * profile name from `query_name` (when not NULL/empty) or the body's "name" field; names are
 * 1..64 characters of [A-Za-z0-9_.-]. The runtime does the real validation. */
bridge_err_t bridge_check_profile(const char *body, size_t len, const char *query_name,
                                  char name[65], char *msg, size_t msg_len);

/* Checks one WebSocket text message from a client ({"op": "ping", "id": any}). Returns 1 and
 * a reply in *reply (caller cJSON_Delete's) when valid, 0 with a message when the message must
 * close the connection (invalid JSON, not an object, no "op"), and 1 with an error reply for an
 * unknown op. */
struct cJSON;
int bridge_ws_message(const char *data, size_t len, struct cJSON **reply, char *msg,
                      size_t msg_len);

/* JSON of a view (state, status, alarms, last profile status, ages), the trace points given,
 * and the command result / profile status of a request. */
struct cJSON *bridge_view_json(const bridge_view_t *v, const bridge_trace_point_t *pts, int n_pts);
/* The trace rows [cycle, t_s, h_cmd_m, h_act_m, tau_ff_Nm, tau_act_Nm, force_est_N, force_act_N,
 * force_h_m], oldest first, as a JSON array. */
struct cJSON *bridge_trace_json(const bridge_trace_point_t *pts, int n_pts);
struct cJSON *bridge_profile_json(const bridge_profile_rec_t *p);
struct cJSON *bridge_cmd_result_json(const bridge_cmd_t *cmd, const bridge_cmd_result_t *r);
/* Adds the outcome of bridge_wait_state: state_target, state_reached, state, state_reason,
 * state_after_s (nothing when the command has no target). */
void bridge_state_wait_json(struct cJSON *o, const bridge_state_wait_t *w);

/* The press list of /api/status and of every /ws frame: [{press_id, axis_state (null without a
 * status), homed, stroke_count, active_alarms, status_age_s}...] in --press order. */
struct cJSON *bridge_presses_json(const bridge_press_summary_t *p, int n);

/* Whether a /ws client message is {"op": "select", "press": ID}: 1 and the id (1..32
 * characters) in press, 0 when it is another message, -1 with a message when it is a select
 * without a valid press string. */
int bridge_ws_select(const char *data, size_t len, char press[33], char *msg, size_t msg_len);

/* The tonnage view's envelope: capacity cfg_capacity_N(h) over n heights from the top of the
 * stroke down to near BDC, the rated force, and the config's workpiece curve. */
struct cJSON *bridge_capacity_json(const cfg_press_t *c, const char *source, int n);

/* ---- WebSocket stream (bridge_stream.c) ---------------------------------------------------- */

struct mg_connection;
struct mg_context;

typedef struct bridge_frame bridge_frame_t; /* a refcounted, immutable JSON text */

typedef enum bridge_slot_state {
    BRIDGE_SLOT_FREE,
    BRIDGE_SLOT_OPEN,
    BRIDGE_SLOT_CLOSING
} bridge_slot_state_t;

typedef struct bridge_client {
    int index;
    bridge_slot_state_t state;
    struct mg_connection *conn;
    pthread_t sender;
    bool sender_started, write_failed;
    pthread_mutex_t lock; /* guards pending and state for the sender */
    pthread_cond_t wake;
    bridge_frame_t *pending; /* the newest unsent frame, or NULL */
    uint64_t sent, dropped;
    uint64_t trace_from; /* this client's trace cursor (bridge_dds_trace): a dropped frame's
                          * points go out with the next frame written */
    uint64_t trace_sent, trace_lost;
    pthread_mutex_t write_lock; /* a frame's last check and write, or a select and its answer:
                                 * no frame of the press before follows the answer */
    int press;                  /* the press this client shows (/ws?press=ID, {"op":"select"}) */
    uint32_t select_gen; /* bumped by each select: a trace read for the press before is dropped */
    struct bridge_stream *stream;
} bridge_client_t;

typedef struct bridge_stream {
    bridge_dds_t *dds;
    const bridge_config_t *cfg;
    pthread_mutex_t lock;     /* guards the slots' state and the counters below */
    bridge_client_t *clients; /* cfg->max_clients slots */
    int n_open;
    uint64_t rejected, frames;
    pthread_t thread;
    bool running;
    bool stopping;   /* the connections' readers end (bridge_stream_stop_readers) */
    int listen_port; /* the bound port, to find a connection's socket */
    double started_s;
} bridge_stream_t;

bridge_err_t bridge_stream_init(bridge_stream_t *s, bridge_dds_t *dds, const bridge_config_t *cfg);
void bridge_stream_fini(bridge_stream_t *s);
/* Registers /ws on the civetweb context listening on listen_port. */
void bridge_stream_attach(bridge_stream_t *s, struct mg_context *ctx, int listen_port);
/* Makes every connection's reader end within 200 ms (before mg_stop, which waits for them). */
void bridge_stream_stop_readers(bridge_stream_t *s);

/* ---- WebSocket framing (bridge_ws.c) ------------------------------------------------------- */

#define BRIDGE_WS_IDLE_MS 5000  /* a silent client gets a ping after this */
#define BRIDGE_WS_PINGS   3     /* unanswered pings before the connection is closed */
#define BRIDGE_WS_SNDBUF  65536 /* SO_SNDBUF of a WebSocket connection, bytes */

typedef struct bridge_ws_frame {
    bool fin, masked;
    unsigned rsv, opcode;
    uint64_t length; /* as the header declares it */
    unsigned char mask[4];
} bridge_ws_frame_t;

enum {
    BRIDGE_WS_FRAME = 1,       /* a frame and its payload were read */
    BRIDGE_WS_TOO_LONG = 2,    /* the header declares more than max: nothing of it was read */
    BRIDGE_WS_IDLE = 3,        /* nothing arrived within idle_ms */
    BRIDGE_WS_PEER_CLOSED = 0, /* end of file, an error, or a frame cut off */
    BRIDGE_WS_STOPPING = -1,   /* *stop was set */
};

void bridge_sha1(const void *data, size_t len, unsigned char out[20]);
/* Sec-WebSocket-Accept for a Sec-WebSocket-Key (RFC 6455 4.2.2); false if the key is too long. */
bool bridge_ws_accept_key(const char *client_key, char out[29]);
/* Parses a frame header from n bytes: its length in bytes, or 0 when more bytes are needed. */
int bridge_ws_parse_header(const unsigned char *b, size_t n, bridge_ws_frame_t *f);
/* The connection a frame reader reads: its socket and, on a TLS connection, civetweb's OpenSSL
 * session of it (bridge_tls_session), read with the connection locked (bridge_ws.c). */
struct ssl_st;
typedef struct bridge_ws_io {
    int fd;
    struct ssl_st *ssl;         /* NULL: plain TCP */
    struct mg_connection *conn; /* locked around each read of ssl */
} bridge_ws_io_t;

/* Reads one client frame into payload (at most max bytes), unmasked: the header first, and a
 * declared length over max is refused before any payload byte is read. Waits up to idle_ms for
 * a frame to begin. Returns one of the BRIDGE_WS_ codes above. */
int bridge_ws_read_frame(const bridge_ws_io_t *io, bridge_ws_frame_t *f, char *payload, size_t max,
                         int idle_ms, const bool *stop);
/* After a close frame: FIN, then drops what the peer still sends (at most 64 KiB, ms). */
void bridge_ws_discard(const bridge_ws_io_t *io, int ms);
/* A close frame with an RFC 6455 status code and a reason (at most 123 bytes). */
void bridge_ws_close(struct mg_connection *conn, unsigned code, const char *reason);
/* The opening handshake of a connection that civetweb's WebSocket connect handler hands over
 * (civetweb's own reader then never runs): checks the request (GET, Upgrade: websocket, a key,
 * version 13), finds the connection's socket (bridge_conns_fd on listen_port) and, under TLS,
 * its session, and answers 101 (with Sec-WebSocket-Protocol: subprotocol unless NULL). true
 * with *io set, or false with the refusal sent. */
bool bridge_ws_accept(struct mg_connection *conn, int listen_port, const char *subprotocol,
                      bridge_ws_io_t *io);
/* Reads the client's frames to the end of the connection, with the bound of max bytes from the
 * header (a longer frame is closed with 1009, no payload byte read); a ping after
 * BRIDGE_WS_IDLE_MS of silence (closed after BRIDGE_WS_PINGS unanswered); every other frame to
 * on_frame (false: close, the close frame already sent). Ends with the socket shut down. */
void bridge_ws_serve(const bridge_ws_io_t *io, size_t max, const bool *stop,
                     bool (*on_frame)(void *ctx, const bridge_ws_frame_t *f, char *payload),
                     void *ctx);

/* ---- TLS sessions (bridge_tls.c) ------------------------------------------------------------ */

/* civetweb's init_ssl callback: notes, on the worker thread that serves it, the OpenSSL session
 * of each TLS connection once its handshake is done. Returns 0 (civetweb loads the
 * certificate). */
int bridge_tls_init_ctx(void *ssl_ctx, void *user_data);
/* The OpenSSL session of the TLS connection conn that this worker thread serves, on socket fd;
 * NULL when there is none. */
struct ssl_st *bridge_tls_session(const struct mg_connection *conn, int fd);
/* Counters for /api/status: open clients, rejected connections, frames built, and per-client
 * sent/dropped sums. */
struct cJSON *bridge_stream_json(bridge_stream_t *s);

/* ---- Connections per client address (bridge_conn.c) ---------------------------------------- */

#define BRIDGE_CONN_ACTIVE_MAX 1024 /* connections that have sent a request head, tracked */
#define BRIDGE_CONN_GRACE_S    1.0  /* a head may take this long before the limit cuts it */
#define BRIDGE_CONN_SCAN_S     0.25 /* the limit is also enforced this often */

typedef struct bridge_conn_seen {
    char addr[48];
    int port;
    double since_s; /* first seen without a head */
} bridge_conn_seen_t;

typedef struct bridge_conn_peer {
    char addr[48]; /* civetweb's remote_addr text ("" = free entry) */
    int port;
} bridge_conn_peer_t;

typedef struct bridge_conns {
    pthread_mutex_t lock;   /* guards the counters and the active set */
    pthread_mutex_t police; /* one bridge_conns_police at a time */
    int max_per_addr;
    int listen_port;  /* the bound port: accepted connections have it as their local port */
    uint64_t refused; /* connections shut down before their head (over the limit) */
    int n_active;
    bridge_conn_peer_t active[BRIDGE_CONN_ACTIVE_MAX]; /* heads received, not closed yet */
    int n_seen;
    bridge_conn_seen_t seen[BRIDGE_CONN_ACTIVE_MAX]; /* without a head at the last scan */
    pthread_t thread;
    bool running;
} bridge_conns_t;

void bridge_conns_init(bridge_conns_t *t, int max_per_addr);
void bridge_conns_fini(bridge_conns_t *t);
/* Starts / stops the periodic scan (BRIDGE_CONN_SCAN_S) of connections to listen_port. */
bool bridge_conns_start(bridge_conns_t *t, int listen_port);
void bridge_conns_stop(bridge_conns_t *t);
/* Shuts down, for every client address with more than max_per_addr connections to listen_port,
 * the ones that have not sent a request head for BRIDGE_CONN_GRACE_S, newest first, down to the
 * limit. Returns how many. */
int bridge_conns_police(bridge_conns_t *t);
/* A request head arrived on remote_addr:port (begin_request) / the connection closed. */
void bridge_conns_active(bridge_conns_t *t, const char *addr, int port);
void bridge_conns_closed(bridge_conns_t *t, const char *addr, int port);
/* This process's socket accepted on listen_port whose peer is addr:port, or -1. */
int bridge_conns_fd(int listen_port, const char *addr, int port);
/* civetweb's init_connection and connection_close callbacks. */
int bridge_conn_on_init(const struct mg_connection *conn, void **conn_data);
void bridge_conn_on_close(const struct mg_connection *conn);

/* ---- HTTP server (bridge_http.c) ------------------------------------------------------------ */

/* A request head must arrive whole within this time (civetweb's request_timeout_ms, a total
 * for the head, not renewed by each byte); each read of a body or write of an answer is bounded
 * by it too. The whole body of a command or an upload must arrive within its own deadline. */
#define BRIDGE_REQUEST_TIMEOUT_MS 5000
#define BRIDGE_CMD_BODY_S         5.0  /* a command body, whole */
#define BRIDGE_UPLOAD_BODY_S      30.0 /* a profile upload (1 MiB at most), whole */

typedef struct bridge_http {
    const bridge_config_t *cfg;
    bridge_dds_t *dds;
    bridge_stream_t *stream;
    cfg_press_t press;
    char *capacity_text; /* GET /api/capacity, built once */
    struct mg_context *ctx;
    int port;
    bridge_guard_t guard; /* Host and Origin rules, set once the port is bound */
    bridge_conns_t conns; /* connections per client address */
    volatile int guard_ready;
} bridge_http_t;

bridge_err_t bridge_http_init(bridge_http_t *h, const bridge_config_t *cfg, bridge_dds_t *dds,
                              bridge_stream_t *stream);
void bridge_http_fini(bridge_http_t *h);

/* Monotonic seconds (CLOCK_MONOTONIC). */
double bridge_now_s(void);

#endif
