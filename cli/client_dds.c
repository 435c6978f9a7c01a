/* client: the command and upload protocol towards press-runtime (see client.h). */
#include "client.h"

#include <stdlib.h>
#include <string.h>
#include <time.h>
#include <unistd.h>

#include <cjson/cJSON.h>

#include "press/fileio.h"
#include "press/profile.h"

/* How often the waits for a status or a profile list look (the answers to commands and
 * uploads wake their waits at once: answer_wait). */
#define CLIENT_POLL_MS 10

static const char *const rc_strs[] = {
#define CLIENT_RC_STR(name, str) str,
    CLIENT_RC_LIST(CLIENT_RC_STR)
#undef CLIENT_RC_STR
};

const char *client_rc_str(client_rc_t rc)
{
    if ((unsigned)rc >= sizeof rc_strs / sizeof rc_strs[0])
        return "unknown error";
    return rc_strs[rc];
}

int client_rc_exit(client_rc_t rc)
{
    switch (rc) {
    case CLIENT_OK:
        return 0;
    case CLIENT_REFUSED:
    case CLIENT_ENOTPERMITTED:
        return 1;
    case CLIENT_EINPUT:
        return 2;
    case CLIENT_ENOANSWER:
    case CLIENT_EDDS:
        return 3;
    }
    return 3;
}

double client_now_s(void)
{
    struct timespec ts;
    clock_gettime(CLOCK_MONOTONIC, &ts);
    return (double)ts.tv_sec + 1e-9 * (double)ts.tv_nsec;
}

void client_sleep_ms(int ms)
{
    struct timespec ts = {ms / 1000, (long)(ms % 1000) * 1000000L};
    nanosleep(&ts, NULL);
}

/* A waitset that triggers while `rd` holds a sample (0 when rd is not permitted). */
static dds_entity_t answer_waitset(dds_entity_t pp, dds_entity_t rd)
{
    if (rd < 0)
        return 0;
    dds_entity_t ws = dds_create_waitset(pp);
    dds_entity_t rc = dds_create_readcondition(rd, DDS_ANY_STATE);
    if (ws < 0 || rc < 0)
        return ws < 0 ? ws : rc;
    dds_return_t r = dds_waitset_attach(ws, rc, rd);
    return r < 0 ? r : ws;
}

/* Waits until an answer may have arrived in the reader of ws, or `end` (client_now_s) */
static void answer_wait(dds_entity_t ws, double end)
{
    double left_s = end - client_now_s();
    if (left_s > 0)
        dds_waitset_wait(ws, NULL, 0, (dds_duration_t)(left_s * 1e9));
}

/* $PRESS_TRACE_REQUESTS: one line per step of a request, with the monotonic clock (the same on
 * every process of the machine as press-runtime's trace): where an answer's time goes. */
static void trace(const client_t *c, const char *what, uint32_t seq)
{
    if (c->trace)
        fprintf(stderr, "press-trace client %s %s %u %.6f\n", what, c->client_id, (unsigned)seq,
                client_now_s());
}

client_rc_t client_init(client_t *c, const client_config_t *cfg)
{
    memset(c, 0, sizeof *c);
    pdds_strlcpy(c->press_id, cfg->press_id ? cfg->press_id : "press-1", sizeof c->press_id);
    if (cfg->client_id != NULL) {
        pdds_strlcpy(c->client_id, cfg->client_id, sizeof c->client_id);
    } else {
        char id[33];
        snprintf(id, sizeof id, "pressctl-%ld", (long)getpid());
        pdds_strlcpy(c->client_id, id, sizeof c->client_id);
    }
    double t = cfg->timeout_s > 0 ? cfg->timeout_s : 5.0;
    c->timeout_ms = (int)(t * 1000.0);
    /* Start the sequence at a time-dependent value so that a restarted client with the same id
     * never matches an answer meant for its predecessor. */
    c->seq = (uint32_t)(time(NULL) & 0xffff) << 8;

    pdds_set_press(c->press_id); /* the partition, under DDS Security */
    c->pp = pdds_participant(pdds_domain_from_env(cfg->domain));
    if (c->pp < 0)
        goto err_pp;
    c->rd_status = pdds_reader(c->pp, PDDS_RUNTIME_STATUS);
    c->rd_result = pdds_reader(c->pp, PDDS_COMMAND_RESULT);
    c->rd_pstatus = pdds_reader(c->pp, PDDS_PROFILE_STATUS);
    c->rd_alarm = pdds_reader(c->pp, PDDS_ALARM);
    c->rd_plist = pdds_reader(c->pp, PDDS_PROFILE_LIST);
    c->wr_cmd = pdds_writer(c->pp, PDDS_PRESS_COMMAND);
    c->wr_upload = pdds_writer(c->pp, PDDS_PROFILE_UPLOAD);
    /* A deeper history than the topic's KEEP_LAST 1 lets a recorder take bursts without losing
     * samples; history is the reader's own affair, so it still matches. */
    c->rd_state =
        cfg->state_depth > 0 ? pdds_reader_depth(c->pp, PDDS_PRESS_STATE, cfg->state_depth) : 0;
    const dds_entity_t all[] = {c->rd_status, c->rd_result, c->rd_pstatus, c->rd_alarm,
                                c->wr_cmd,    c->wr_upload, c->rd_state,   c->rd_plist};
    for (size_t i = 0; i < sizeof all / sizeof all[0]; i++)
        if (all[i] < 0 && all[i] != DDS_RETCODE_NOT_ALLOWED_BY_SECURITY)
            goto err_entities;
    if ((c->ws_result = answer_waitset(c->pp, c->rd_result)) < 0 ||
        (c->ws_pstatus = answer_waitset(c->pp, c->rd_pstatus)) < 0)
        goto err_entities;
    c->trace = getenv("PRESS_TRACE_REQUESTS") != NULL;
    return CLIENT_OK;

err_entities:
    dds_delete(c->pp);
err_pp:
    c->pp = 0;
    return CLIENT_EDDS;
}

void client_fini(client_t *c)
{
    if (c->pp > 0)
        dds_delete(c->pp);
    c->pp = 0;
}

bool client_poll_status(client_t *c)
{
    bool got = false;
    for (;;) {
        press_RuntimeStatus st;
        void *buf[1] = {&st};
        dds_sample_info_t si;
        if (dds_take(c->rd_status, buf, &si, 1, 1) <= 0)
            break;
        if (si.valid_data && strcmp(st.press_id, c->press_id) == 0) {
            c->status = st;
            c->status_src_ns = si.source_timestamp;
            c->n_status++;
            got = true;
        }
    }
    return got;
}

client_rc_t client_wait_status(client_t *c)
{
    if (c->rd_status < 0)
        return CLIENT_ENOTPERMITTED;
    double end = client_now_s() + c->timeout_ms / 1000.0;
    while (c->n_status == 0) {
        client_poll_status(c);
        if (c->n_status > 0)
            break;
        if (client_now_s() > end)
            return CLIENT_ENOANSWER;
        client_sleep_ms(CLIENT_POLL_MS);
    }
    return CLIENT_OK;
}

/* Waits until `wr` has a reader (the runtime's) and our `rd` a writer (the runtime's answer):
 * both topics are volatile, so a sample sent or answered before matching is lost. */
static client_rc_t wait_matched(client_t *c, dds_entity_t wr, dds_entity_t rd)
{
    if (pdds_wait_matched_writer(wr, 1, c->timeout_ms) != DDS_RETCODE_OK ||
        pdds_wait_matched_reader(rd, 1, c->timeout_ms) != DDS_RETCODE_OK)
        return CLIENT_ENOANSWER;
    trace(c, "matched", 0);
    return CLIENT_OK;
}

client_rc_t client_command(client_t *c, press_CommandKind kind, uint32_t count, bool continuous,
                           const char *name, press_CommandResult *out)
{
    memset(out, 0, sizeof *out);
    if (c->wr_cmd < 0 || c->rd_result < 0)
        return CLIENT_ENOTPERMITTED;
    client_rc_t rc = wait_matched(c, c->wr_cmd, c->rd_result);
    if (rc != CLIENT_OK)
        return rc;
    press_PressCommand cmd;
    memset(&cmd, 0, sizeof cmd);
    pdds_strlcpy(cmd.press_id, c->press_id, sizeof cmd.press_id);
    pdds_strlcpy(cmd.client_id, c->client_id, sizeof cmd.client_id);
    cmd.seq = ++c->seq;
    cmd.kind = kind;
    cmd.count = count;
    cmd.continuous = continuous;
    pdds_strlcpy(cmd.name, name ? name : "", sizeof cmd.name);
    trace(c, "command-write", cmd.seq);
    if (dds_write(c->wr_cmd, &cmd) < 0)
        return CLIENT_EDDS;

    double end = client_now_s() + c->timeout_ms / 1000.0;
    for (;;) {
        press_CommandResult r;
        void *buf[1] = {&r};
        dds_sample_info_t si;
        while (dds_take(c->rd_result, buf, &si, 1, 1) > 0) {
            if (si.valid_data && r.seq == cmd.seq && strcmp(r.client_id, cmd.client_id) == 0 &&
                strcmp(r.press_id, cmd.press_id) == 0) {
                *out = r;
                trace(c, "command-answer", cmd.seq);
                return r.accepted ? CLIENT_OK : CLIENT_REFUSED;
            }
        }
        if (client_now_s() > end) {
            trace(c, "command-timeout", cmd.seq);
            return CLIENT_ENOANSWER;
        }
        answer_wait(c->ws_result, end);
    }
}

client_rc_t client_upload_text(client_t *c, const char *name, const char *text, bool activate,
                               client_upload_result_t *out)
{
    memset(out, 0, sizeof *out);
    pdds_strlcpy(out->name, name, sizeof out->name);
    if (c->wr_upload < 0 || c->rd_pstatus < 0)
        return CLIENT_ENOTPERMITTED;
    client_rc_t rc = wait_matched(c, c->wr_upload, c->rd_pstatus);
    if (rc != CLIENT_OK)
        return rc;
    press_ProfileUpload up;
    memset(&up, 0, sizeof up);
    pdds_strlcpy(up.press_id, c->press_id, sizeof up.press_id);
    pdds_strlcpy(up.name, name, sizeof up.name);
    pdds_strlcpy(up.client_id, c->client_id, sizeof up.client_id);
    up.seq = ++c->seq;
    up.activate = activate;
    up.text = (char *)text; /* dds_write only reads it */
    trace(c, "upload-write", up.seq);
    if (dds_write(c->wr_upload, &up) < 0)
        return CLIENT_EDDS;

    double end = client_now_s() + c->timeout_ms / 1000.0;
    for (;;) {
        void *buf[1] = {NULL};
        dds_sample_info_t si;
        int n;
        /* ProfileStatus carries an unbounded string: read it on loan (see the Cyclone notes). */
        while ((n = dds_take(c->rd_pstatus, buf, &si, 1, 1)) > 0) {
            const press_ProfileStatus *ps = buf[0];
            bool match = si.valid_data && ps->seq == up.seq &&
                         strcmp(ps->client_id, up.client_id) == 0 &&
                         strcmp(ps->press_id, up.press_id) == 0 && strcmp(ps->name, up.name) == 0;
            if (match) {
                out->accepted = ps->accepted;
                pdds_strlcpy(out->reasons, ps->reasons ? ps->reasons : "", sizeof out->reasons);
                out->figures = ps->figures;
            }
            dds_return_loan(c->rd_pstatus, buf, n);
            if (match) {
                /* Done with this name: the runtime's reader can let go of the instance (a
                 * long-lived client uploading many names would otherwise keep them all there). */
                dds_unregister_instance(c->wr_upload, &up);
                trace(c, "upload-answer", up.seq);
                return out->accepted ? CLIENT_OK : CLIENT_REFUSED;
            }
            buf[0] = NULL;
        }
        if (client_now_s() > end) {
            trace(c, "upload-timeout", up.seq);
            return CLIENT_ENOANSWER;
        }
        answer_wait(c->ws_pstatus, end);
    }
}

client_rc_t client_profile_list(client_t *c, client_profile_list_t *out)
{
    memset(out, 0, sizeof *out);
    bool got = false;
    double end = client_now_s() + c->timeout_ms / 1000.0;
    for (;;) {
        void *buf[1] = {NULL};
        dds_sample_info_t si;
        int n;
        while ((n = dds_take(c->rd_plist, buf, &si, 1, 1)) > 0) {
            const press_ProfileList *l = buf[0];
            if (si.valid_data && strcmp(l->press_id, c->press_id) == 0) {
                out->n = l->profiles._length < press_PROFILE_LIST_MAX ? l->profiles._length
                                                                      : press_PROFILE_LIST_MAX;
                pdds_strlcpy(out->active, l->active_profile, sizeof out->active);
                for (uint32_t i = 0; i < out->n; i++) {
                    pdds_strlcpy(out->p[i].name, l->profiles._buffer[i].name,
                                 sizeof out->p[i].name);
                    out->p[i].figures = l->profiles._buffer[i].figures;
                }
                got = true;
            }
            dds_return_loan(c->rd_plist, buf, n);
            buf[0] = NULL;
        }
        if (got)
            return CLIENT_OK;
        if (client_now_s() > end)
            return CLIENT_ENOANSWER;
        client_sleep_ms(CLIENT_POLL_MS);
    }
}

void client_profile_name(const char *path, const char *text, char *name, size_t n)
{
    cJSON *root = text ? cJSON_Parse(text) : NULL;
    const cJSON *jn = root ? cJSON_GetObjectItemCaseSensitive(root, "name") : NULL;
    if (cJSON_IsString(jn) && jn->valuestring[0] != '\0') {
        pdds_strlcpy(name, jn->valuestring, n);
    } else {
        const char *base = strrchr(path, '/');
        base = base ? base + 1 : path;
        pdds_strlcpy(name, base, n);
        size_t len = strlen(name);
        if (len > 5 && strcmp(name + len - 5, ".json") == 0)
            name[len - 5] = '\0';
    }
    cJSON_Delete(root);
}

client_rc_t client_upload_file(client_t *c, const char *path, bool activate,
                               client_upload_result_t *out)
{
    char *text = NULL;
    size_t len = 0;
    char err[512];
    if (fio_read_file(path, PROF_MAX_FILE_BYTES, &text, &len, err, sizeof err) != 0) {
        memset(out, 0, sizeof *out);
        pdds_strlcpy(out->reasons, err, sizeof out->reasons);
        return CLIENT_EINPUT;
    }
    if (strlen(text) != len) {
        memset(out, 0, sizeof *out);
        snprintf(out->reasons, sizeof out->reasons, "%s: contains a NUL byte; not a JSON text",
                 path);
        free(text);
        return CLIENT_EINPUT;
    }
    char name[65];
    client_profile_name(path, text, name, sizeof name);
    client_rc_t rc = client_upload_text(c, name, text, activate, out);
    free(text);
    return rc;
}

const char *client_axis_state_str(press_AxisState s)
{
    return pdds_axis_state_name(s); /* one spelling for pressctl, press-cell and the HMI */
}

static const char *const cmd_words[] = {
    [press_CMD_POWER_ON] = "power-on",
    [press_CMD_POWER_OFF] = "power-off",
    [press_CMD_HOME] = "home",
    [press_CMD_START] = "start",
    [press_CMD_STOP] = "stop",
    [press_CMD_HALT] = "halt",
    [press_CMD_QUICK_STOP] = "quick-stop",
    [press_CMD_ESTOP] = "estop",
    [press_CMD_RESET] = "reset",
    [press_CMD_SELECT] = "select",
    [press_CMD_RESET_STATS] = "reset-stats",
    [press_CMD_DELETE] = "delete",
    [press_CMD_LEARN] = "learn",
};

const char *client_command_str(uint32_t k)
{
    if (k >= sizeof cmd_words / sizeof cmd_words[0])
        return "unknown";
    return cmd_words[k];
}

bool client_command_parse(const char *word, press_CommandKind *out)
{
    for (unsigned i = 0; i < sizeof cmd_words / sizeof cmd_words[0]; i++) {
        if (strcmp(word, cmd_words[i]) == 0) {
            *out = (press_CommandKind)i;
            return true;
        }
    }
    return false;
}

void client_state_csv_header(FILE *f)
{
    fputs(
        "press_id,cycle,time_s,ram_height_cmd_m,ram_height_act_m,ram_speed_m_s,crank_angle_cmd_rad,"
        "crank_angle_act_rad,crank_speed_cmd_rad_s,crank_speed_act_rad_s,motor_torque_ff_Nm,"
        "motor_torque_act_Nm,force_est_N,following_error_m,following_error_motor_rad,"
        "axis_state,stroke_count,stroke_phase,statusword,in_touch\n",
        f);
}

void client_state_csv_row(FILE *f, const press_PressState *s)
{
    fprintf(f,
            "%s,%llu,%.17g,%.17g,%.17g,%.17g,%.17g,%.17g,%.17g,%.17g,%.17g,%.17g,%.17g,%.17g,%.17g,"
            "%d,%lu,%.17g,%u,%d\n",
            s->press_id, (unsigned long long)s->cycle, s->time_s, s->ram_height_cmd_m,
            s->ram_height_act_m, s->ram_speed_cmd_m_s, s->crank_angle_cmd_rad,
            s->crank_angle_act_rad, s->crank_speed_cmd_rad_s, s->crank_speed_act_rad_s,
            s->motor_torque_ff_Nm, s->motor_torque_act_Nm, s->force_est_N, s->following_error_m,
            s->following_error_motor_rad, (int)s->axis_state, (unsigned long)s->stroke_count,
            s->stroke_phase, (unsigned)s->statusword, s->in_touch ? 1 : 0);
}

double client_unsigned_zero(double v, int decimals)
{
    char b[64];
    snprintf(b, sizeof b, "%.*f", decimals, v);
    /* Negative and every digit 0: the text is "-0", "-0.0..." . */
    return b[0] == '-' && strspn(b + 1, "0.") == strlen(b + 1) ? 0.0 : v;
}

void client_watch_line(char *buf, size_t n, const press_PressState *s, const char *eol)
{
    snprintf(buf, n,
             "ram %7.2f mm (cmd %7.2f)  following error %8.4f mm  crank %6.2f rad/s  "
             "torque %7.1f Nm (ff %7.1f)  force %7.1f kN%s%s",
             client_unsigned_zero(s->ram_height_act_m * 1e3, 2),
             client_unsigned_zero(s->ram_height_cmd_m * 1e3, 2),
             client_unsigned_zero(s->following_error_m * 1e3, 4),
             client_unsigned_zero(s->crank_speed_act_rad_s, 2),
             client_unsigned_zero(s->motor_torque_act_Nm, 1),
             client_unsigned_zero(s->motor_torque_ff_Nm, 1),
             client_unsigned_zero(s->force_est_N / 1e3, 1), s->in_touch ? "  touch" : "", eol);
}
