/* client: talking to a running press-runtime over DDS, as `pressctl` and `press-cell` do. One
 * implementation of the command protocol (PressCommand answered by CommandResult with the same
 * client_id and seq) and of the profile upload (ProfileUpload answered by ProfileStatus with the
 * same name, client_id and seq), shared by both programs.
 *
 * The object is caller-owned: client_init() / client_fini(). Every function waits at most the
 * configured timeout and never longer. set-up only: everything here allocates and talks to the
 * network stack; none of it belongs in a realtime cycle. */
#ifndef PRESS_CLIENT_H
#define PRESS_CLIENT_H

#include <stdbool.h>
#include <stdint.h>
#include <stdio.h>

#include "press_dds.h"

/* The one error enum of this module, with a string for every code (client_rc_str). The order of
 * the first four is also pressctl's exit code (0 ok, 1 refused, 2 usage or input, 3 no answer). */
#define CLIENT_RC_LIST(X)                                                                          \
    X(CLIENT_OK, "ok")                                                                             \
    X(CLIENT_REFUSED, "refused by the runtime")                                                    \
    X(CLIENT_EINPUT, "bad input (usage, file or argument)")                                        \
    X(CLIENT_ENOANSWER, "no runtime answered within the timeout")                                  \
    X(CLIENT_EDDS, "DDS error")                                                                    \
    X(CLIENT_ENOTPERMITTED, "not permitted by the DDS Security role")

typedef enum client_rc {
#define CLIENT_RC_ENUM(name, str) name,
    CLIENT_RC_LIST(CLIENT_RC_ENUM)
#undef CLIENT_RC_ENUM
} client_rc_t;

const char *client_rc_str(client_rc_t rc);
/* pressctl's exit code for a result: 0, 1, 2 or 3 (DDS errors count as "no answer", a refusal by
 * DDS Security as "refused"). */
int client_rc_exit(client_rc_t rc);

typedef struct client_config {
    const char *press_id;  /* NULL: "press-1" */
    int domain;            /* < 0: $PRESS_DOMAIN, else 0 */
    double timeout_s;      /* <= 0: 5 s */
    const char *client_id; /* NULL: "<program>-<pid>" with program "pressctl" */
    int state_depth;       /* > 0: also open a PressState reader with this KEEP_LAST depth */
} client_config_t;

typedef struct client {
    char press_id[33];
    char client_id[33];
    int timeout_ms;
    uint32_t seq;
    dds_entity_t pp;
    dds_entity_t rd_status, rd_result, rd_pstatus, rd_alarm, rd_state, rd_plist;
    dds_entity_t wr_cmd, wr_upload;
    /* Waitsets on rd_result and rd_pstatus (data in the reader): an answer wakes its wait at
     * once, with no polling delay (0 when the reader is not permitted). */
    dds_entity_t ws_result, ws_pstatus;
    int trace; /* $PRESS_TRACE_REQUESTS set: each request's times on stderr (client_dds.c) */
    /* Newest RuntimeStatus of our press seen by client_poll_status(). */
    press_RuntimeStatus status;
    unsigned long n_status; /* samples seen so far; 0 = none yet */
    int64_t status_src_ns;  /* the runtime's wall clock when it wrote c->status */
} client_t;

/* The result of an upload: the runtime's ProfileStatus, with the reasons copied. */
typedef struct client_upload_result {
    bool accepted;
    char name[65];
    char reasons[8192]; /* one reason a line, empty when accepted (truncated if longer) */
    press_ProfileFigures figures;
} client_upload_result_t;

/* Under DDS Security (--security) a reader or writer that the role's permissions refuse
 * (DDS_RETCODE_NOT_ALLOWED_BY_SECURITY) is left out, not an error: the functions that need it
 * return CLIENT_ENOTPERMITTED (a viewer reads the status but may not command). */
client_rc_t client_init(client_t *c, const client_config_t *cfg);
void client_fini(client_t *c);

/* Takes every RuntimeStatus sample that arrived and keeps the newest of our press in c->status.
 * Returns true when at least one new sample came. Never waits. */
bool client_poll_status(client_t *c);
/* Waits for a first RuntimeStatus of our press (transient-local: the last one is delivered on
 * joining). CLIENT_ENOANSWER after the timeout. */
client_rc_t client_wait_status(client_t *c);

/* Sends one command and waits for its CommandResult. CLIENT_OK when accepted, CLIENT_REFUSED when
 * refused (the reason is in out->reason), CLIENT_ENOANSWER on timeout. `name` may be NULL. */
client_rc_t client_command(client_t *c, press_CommandKind kind, uint32_t count, bool continuous,
                           const char *name, press_CommandResult *out);

/* Uploads a profile's JSON text under `name` and waits for the matching ProfileStatus.
 * CLIENT_OK accepted, CLIENT_REFUSED rejected (out->reasons), CLIENT_ENOANSWER on timeout. */
client_rc_t client_upload_text(client_t *c, const char *name, const char *text, bool activate,
                               client_upload_result_t *out);
/* Reads the file (at most PROF_MAX_FILE_BYTES) and uploads it under the profile's own name (the
 * JSON's "name" field, else the file's base name without .json). A file that cannot be read is
 * CLIENT_EINPUT with the message in out->reasons. */
client_rc_t client_upload_file(client_t *c, const char *path, bool activate,
                               client_upload_result_t *out);

/* The name a profile file is uploaded under (see client_upload_file); writes into name[n]. */
void client_profile_name(const char *path, const char *text, char *name, size_t n);

/* The runtime's ProfileList (every stored profile with its figures), copied. */
typedef struct client_profile_list {
    uint32_t n;
    char active[65];
    struct {
        char name[65];
        press_ProfileFigures figures;
    } p[press_PROFILE_LIST_MAX];
} client_profile_list_t;

/* Waits for the ProfileList of our press (transient-local: the last one is delivered on
 * joining) and takes the newest. CLIENT_ENOANSWER after the timeout. */
client_rc_t client_profile_list(client_t *c, client_profile_list_t *out);

/* Names for people: "Standstill", "power-on", ... */
const char *client_axis_state_str(press_AxisState s);
const char *client_command_str(uint32_t k);
/* Parses a command word ("power-on", "quick-stop", ...). Returns false when unknown. */
bool client_command_parse(const char *word, press_CommandKind *out);

/* Monotonic clock in seconds, and a sleep (the polling of every wait here). */
double client_now_s(void);
void client_sleep_ms(int ms);

/* PressState as CSV, the format of press-runtime's --record: one header line and one row per
 * sample, columns named as the IDL fields in their order (axis_state as its number, in_touch as
 * 0/1). Numbers with %.17g so that a row is exact. */
void client_state_csv_header(FILE *f);
void client_state_csv_row(FILE *f, const press_PressState *s);

/* v, or +0 when v prints as zero with `decimals` decimals (printf writes -0.0000 for -0.00004):
 * what an operator reads is "0.0000", never "-0.0000". */
double client_unsigned_zero(double v, int decimals);
/* pressctl watch's PressState line (ram, following error, crank speed, torque, force), in mm,
 * rad/s, Nm and kN, no value that rounds to zero printed with a minus; `eol` ends it. */
void client_watch_line(char *buf, size_t n, const press_PressState *s, const char *eol);

#endif
