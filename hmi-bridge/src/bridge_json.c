/* bridge_json: the bridge's JSON formats, both directions. Pure functions over plain structs:
 * no DDS calls, no I/O, so tests link them directly. Units are SI, with the unit in the key. */
#include <math.h>
#include <stdio.h>
#include <string.h>

#include <cjson/cJSON.h>

#include "press_json.h"

#include "bridge.h"

const char *bridge_strerror(bridge_err_t e)
{
    switch (e) {
#define BRIDGE_STR_(code, text)                                                                    \
    case code:                                                                                     \
        return text;
        BRIDGE_ERRORS(BRIDGE_STR_)
#undef BRIDGE_STR_
    }
    return "unknown bridge error";
}

/* Command names on the HTTP API, in press_CommandKind order. */
static const char *const command_names[] = {
    "power-on",   "power-off", "home",  "start",  "stop",        "halt",
    "quick-stop", "estop",     "reset", "select", "reset-stats",
};
#define N_COMMANDS (sizeof command_names / sizeof command_names[0])

const char *bridge_command_name(press_CommandKind k)
{
    return (unsigned)k < N_COMMANDS ? command_names[k] : "unknown";
}

const char *bridge_axis_state_name(press_AxisState s)
{
    return pdds_axis_state_name(s); /* PLCopen names, as pressctl prints them */
}

const char *bridge_severity_name(int severity)
{
    switch (severity) {
    case press_SEV_INFO:
        return "info";
    case press_SEV_WARNING:
        return "warning";
    case press_SEV_ERROR:
        return "error";
    default:
        return "unknown";
    }
}

/* Profile and stored-profile names: 1..64 characters that are safe in a file name. */
static bool valid_name(const char *s, char *msg, size_t msg_len)
{
    size_t n = strlen(s);
    if (n == 0 || n > 64) {
        snprintf(msg, msg_len, "name must have 1 to 64 characters (has %zu)", n);
        return false;
    }
    for (size_t i = 0; i < n; i++) {
        char c = s[i];
        if (!((c >= 'a' && c <= 'z') || (c >= 'A' && c <= 'Z') || (c >= '0' && c <= '9') ||
              c == '_' || c == '-' || c == '.')) {
            snprintf(msg, msg_len, "name '%.64s': character %zu is not one of [A-Za-z0-9_.-]", s,
                     i + 1);
            return false;
        }
    }
    return true;
}

/* Parses `len` bytes as one JSON value (the body need not be NUL-terminated). */
static cJSON *parse_bytes(const char *body, size_t len, char *msg, size_t msg_len)
{
    /* Before cJSON, which would cut a string at an escaped NUL (bridge_guard.c). */
    if (!bridge_json_text_ok(body, len, msg, msg_len))
        return NULL;
    const char *end = NULL;
    cJSON *root = cJSON_ParseWithLengthOpts(body, len, &end, false);
    if (root == NULL) {
        size_t at = end != NULL && end >= body ? (size_t)(end - body) : 0;
        snprintf(msg, msg_len, "malformed JSON near byte %zu of %zu", at, len);
        return NULL;
    }
    /* Nothing but white space may follow the value. */
    for (const char *p = end; p != NULL && p < body + len; p++) {
        if (*p != ' ' && *p != '\t' && *p != '\r' && *p != '\n' && *p != '\0') {
            snprintf(msg, msg_len, "malformed JSON: trailing data at byte %zu of %zu",
                     (size_t)(p - body), len);
            cJSON_Delete(root);
            return NULL;
        }
    }
    return root;
}

bridge_err_t bridge_parse_command(const char *body, size_t len, bridge_cmd_t *out, char *msg,
                                  size_t msg_len)
{
    memset(out, 0, sizeof *out);
    cJSON *root = parse_bytes(body, len, msg, msg_len);
    if (root == NULL)
        return BRIDGE_E_INPUT;
    bridge_err_t rc = BRIDGE_E_INPUT;
    if (!cJSON_IsObject(root)) {
        snprintf(msg, msg_len, "the body must be a JSON object like {\"command\": \"start\"}");
        goto out;
    }
    const cJSON *cmd = NULL, *strokes = NULL, *cont = NULL, *name = NULL;
    for (const cJSON *it = root->child; it != NULL; it = it->next) {
        if (strcmp(it->string, "command") == 0)
            cmd = it;
        else if (strcmp(it->string, "strokes") == 0)
            strokes = it;
        else if (strcmp(it->string, "continuous") == 0)
            cont = it;
        else if (strcmp(it->string, "name") == 0)
            name = it;
        else {
            snprintf(msg, msg_len,
                     "unknown field '%.40s' (known: command, strokes, continuous, name)",
                     it->string);
            goto out;
        }
    }
    if (!cJSON_IsString(cmd)) {
        snprintf(msg, msg_len, "field 'command' (a string) is missing");
        goto out;
    }
    size_t k = 0;
    while (k < N_COMMANDS && strcmp(command_names[k], cmd->valuestring) != 0)
        k++;
    if (k == N_COMMANDS) {
        snprintf(msg, msg_len,
                 "unknown command '%.40s' (known: power-on, power-off, home, start, stop, halt, "
                 "quick-stop, estop, reset, select, reset-stats)",
                 cmd->valuestring);
        goto out;
    }
    out->kind = (press_CommandKind)k;
    if (strokes != NULL) {
        if (out->kind != press_CMD_START) {
            snprintf(msg, msg_len, "'strokes' only goes with the start command");
            goto out;
        }
        double v = cJSON_IsNumber(strokes) ? strokes->valuedouble : -1.0;
        if (!(v >= 0.0 && v <= (double)BRIDGE_MAX_STROKES && v == floor(v))) {
            snprintf(msg, msg_len, "'strokes' must be an integer in [0, %u]", BRIDGE_MAX_STROKES);
            goto out;
        }
        out->count = (uint32_t)v;
    }
    if (cont != NULL) {
        if (out->kind != press_CMD_START || !cJSON_IsBool(cont)) {
            snprintf(msg, msg_len, "'continuous' is a boolean of the start command");
            goto out;
        }
        out->continuous = cJSON_IsTrue(cont);
        if (out->continuous && out->count > 0) {
            snprintf(msg, msg_len, "give either 'strokes' or 'continuous', not both");
            goto out;
        }
    }
    if (out->kind == press_CMD_SELECT) {
        if (!cJSON_IsString(name)) {
            snprintf(msg, msg_len, "select needs 'name' (a stored profile)");
            goto out;
        }
        if (!valid_name(name->valuestring, msg, msg_len))
            goto out;
        pdds_strlcpy(out->name, name->valuestring, sizeof out->name);
    } else if (name != NULL) {
        snprintf(msg, msg_len, "'name' only goes with the select command");
        goto out;
    }
    rc = BRIDGE_OK;
    msg[0] = '\0';
out:
    cJSON_Delete(root);
    return rc;
}

bridge_err_t bridge_check_profile(const char *body, size_t len, const char *query_name,
                                  char name[65], char *msg, size_t msg_len)
{
    name[0] = '\0';
    if (len > BRIDGE_UPLOAD_MAX) {
        snprintf(msg, msg_len, "profile of %zu bytes exceeds the limit of %zu bytes", len,
                 BRIDGE_UPLOAD_MAX);
        return BRIDGE_E_INPUT;
    }
    cJSON *root = parse_bytes(body, len, msg, msg_len);
    if (root == NULL)
        return BRIDGE_E_INPUT;
    bridge_err_t rc = BRIDGE_E_INPUT;
    if (!cJSON_IsObject(root)) {
        snprintf(msg, msg_len, "a profile is a JSON object");
        goto out;
    }
    const char *n = NULL;
    if (query_name != NULL && query_name[0] != '\0')
        n = query_name;
    else {
        const cJSON *jn = cJSON_GetObjectItemCaseSensitive(root, "name");
        if (cJSON_IsString(jn))
            n = jn->valuestring;
    }
    if (n == NULL) {
        snprintf(msg, msg_len, "the profile has no name: give ?name= or a \"name\" field");
        goto out;
    }
    if (!valid_name(n, msg, msg_len))
        goto out;
    pdds_strlcpy(name, n, 65);
    rc = BRIDGE_OK;
    msg[0] = '\0';
out:
    cJSON_Delete(root);
    return rc;
}

int bridge_ws_message(const char *data, size_t len, cJSON **reply, char *msg, size_t msg_len)
{
    *reply = NULL;
    cJSON *root = parse_bytes(data, len, msg, msg_len);
    if (root == NULL)
        return 0;
    const cJSON *op = cJSON_GetObjectItemCaseSensitive(root, "op");
    if (!cJSON_IsObject(root) || !cJSON_IsString(op)) {
        snprintf(msg, msg_len, "messages are JSON objects with a string 'op'");
        cJSON_Delete(root);
        return 0;
    }
    cJSON *r = cJSON_CreateObject();
    if (strcmp(op->valuestring, "ping") == 0) {
        cJSON_AddStringToObject(r, "type", "pong");
        const cJSON *id = cJSON_GetObjectItemCaseSensitive(root, "id");
        if (id != NULL)
            cJSON_AddItemToObject(r, "id", cJSON_Duplicate(id, true));
    } else {
        char m[128];
        snprintf(m, sizeof m, "unknown op '%.40s' (known: ping, select)", op->valuestring);
        cJSON_AddStringToObject(r, "type", "error");
        cJSON_AddStringToObject(r, "message", m);
    }
    cJSON_Delete(root);
    *reply = r;
    msg[0] = '\0';
    return 1;
}

int bridge_ws_select(const char *data, size_t len, char press[33], char *msg, size_t msg_len)
{
    char m[8];
    cJSON *root = parse_bytes(data, len, m, sizeof m);
    const cJSON *op = cJSON_GetObjectItemCaseSensitive(root, "op");
    int r = 0;
    if (cJSON_IsObject(root) && cJSON_IsString(op) && strcmp(op->valuestring, "select") == 0) {
        const cJSON *p = cJSON_GetObjectItemCaseSensitive(root, "press");
        size_t n = cJSON_IsString(p) ? strlen(p->valuestring) : 0;
        if (n == 0 || n > 32) {
            snprintf(msg, msg_len, "select needs \"press\": a press id of 1 to 32 characters");
            r = -1;
        } else {
            pdds_strlcpy(press, p->valuestring, 33);
            r = 1;
        }
    }
    cJSON_Delete(root);
    return r;
}

/* A number, or null when it is not finite (JSON has no infinity). */
static void add_num(cJSON *o, const char *k, double v)
{
    if (isfinite(v))
        cJSON_AddNumberToObject(o, k, v);
    else
        cJSON_AddNullToObject(o, k);
}

/* PressState in the contract's form (press_json_state, shared with the Foxglove channel), plus
 * the v1 name of the commanded ram speed, kept for the scripts that read it (idl/README.md,
 * versioning). */
static cJSON *state_json(const press_PressState *s)
{
    cJSON *o = press_json_state(s, bridge_axis_state_name(s->axis_state));
    add_num(o, "ram_speed_m_s", s->ram_speed_cmd_m_s);
    return o;
}

cJSON *bridge_profile_json(const bridge_profile_rec_t *p)
{
    if (!p->valid)
        return cJSON_CreateNull();
    cJSON *o = cJSON_CreateObject();
    cJSON_AddStringToObject(o, "name", p->name);
    cJSON_AddStringToObject(o, "client_id", p->client_id);
    cJSON_AddNumberToObject(o, "seq", p->seq);
    cJSON_AddBoolToObject(o, "accepted", p->accepted);
    /* reasons: one per line in the DDS sample, an array here. */
    cJSON *reasons = cJSON_AddArrayToObject(o, "reasons");
    const char *s = p->reasons;
    while (*s != '\0') {
        const char *e = strchr(s, '\n');
        size_t n = e != NULL ? (size_t)(e - s) : strlen(s);
        if (n > 0) {
            char line[1024];
            size_t m = n < sizeof line - 1 ? n : sizeof line - 1;
            memcpy(line, s, m);
            line[m] = '\0';
            cJSON_AddItemToArray(reasons, cJSON_CreateString(line));
        }
        s += n;
        if (*s == '\n')
            s++;
    }
    const press_ProfileFigures *f = &p->figures;
    cJSON *fig = cJSON_AddObjectToObject(o, "figures");
    add_num(fig, "cycle_time_s", f->cycle_time_s);
    add_num(fig, "spm", f->spm);
    add_num(fig, "crank_speed_max_rad_s", f->crank_speed_max_rad_s);
    add_num(fig, "motor_speed_max_rpm", f->motor_speed_max_rpm);
    add_num(fig, "motor_torque_peak_Nm", f->motor_torque_peak_Nm);
    add_num(fig, "motor_torque_rms_Nm", f->motor_torque_rms_Nm);
    add_num(fig, "force_peak_N", f->force_peak_N);
    add_num(fig, "force_capacity_ratio", f->force_capacity_ratio);
    return o;
}

cJSON *bridge_view_json(const bridge_view_t *v, const bridge_trace_point_t *pts, int n_pts)
{
    cJSON *o = cJSON_CreateObject();
    cJSON_AddStringToObject(o, "type", "state");
    cJSON_AddNumberToObject(o, "version", (double)v->version);
    if (v->have_state) {
        cJSON_AddItemToObject(o, "state", state_json(&v->state));
        add_num(o, "state_age_s", v->now_s - v->state_rx_s);
    } else {
        cJSON_AddNullToObject(o, "state");
        cJSON_AddNullToObject(o, "state_age_s");
    }
    if (v->have_status) {
        cJSON_AddItemToObject(
            o, "status",
            press_json_status(&v->status, bridge_axis_state_name(v->status.axis_state)));
        add_num(o, "status_age_s", v->now_s - v->status_rx_s);
    } else {
        cJSON_AddNullToObject(o, "status");
        cJSON_AddNullToObject(o, "status_age_s");
    }
    if (v->have_truth)
        add_num(o, "forming_force_N", v->truth.forming_force_N);
    else
        cJSON_AddNullToObject(o, "forming_force_N");
    /* The stored profiles, complete (ProfileList); null before the first list arrived. */
    if (v->have_plist) {
        cJSON *pl = cJSON_AddArrayToObject(o, "profiles");
        for (uint32_t i = 0; i < v->n_plist; i++)
            cJSON_AddItemToArray(pl, cJSON_CreateString(v->plist[i]));
    } else {
        cJSON_AddNullToObject(o, "profiles");
    }

    /* Recent alarm events, newest last. */
    cJSON *al = cJSON_AddObjectToObject(o, "alarms");
    cJSON_AddNumberToObject(al, "events", v->n_alarms);
    cJSON *recent = cJSON_AddArrayToObject(al, "recent");
    uint32_t kept = v->n_alarms < BRIDGE_ALARMS_KEPT ? v->n_alarms : BRIDGE_ALARMS_KEPT;
    for (uint32_t i = v->n_alarms - kept; i < v->n_alarms; i++) {
        const bridge_alarm_rec_t *a = &v->alarms[i % BRIDGE_ALARMS_KEPT];
        cJSON *e = cJSON_CreateObject();
        cJSON_AddNumberToObject(e, "seq", a->seq);
        cJSON_AddNumberToObject(e, "cycle", (double)a->cycle);
        cJSON_AddNumberToObject(e, "code", a->code);
        cJSON_AddStringToObject(e, "severity", bridge_severity_name(a->severity));
        cJSON_AddBoolToObject(e, "active", a->active);
        cJSON_AddStringToObject(e, "message", a->message);
        cJSON_AddItemToArray(recent, e);
    }
    cJSON_AddItemToObject(o, "profile_status", bridge_profile_json(&v->profile));

    /* Trace: columns [cycle, t_s, h_cmd_m, h_act_m, tau_ff_Nm, tau_act_Nm, force_est_N,
     * force_act_N, force_h_m], one row per point, oldest first. */
    if (pts != NULL)
        cJSON_AddItemToObject(o, "trace", bridge_trace_json(pts, n_pts));
    return o;
}

cJSON *bridge_presses_json(const bridge_press_summary_t *p, int n)
{
    cJSON *a = cJSON_CreateArray();
    for (int k = 0; k < n; k++) {
        cJSON *o = cJSON_CreateObject();
        cJSON_AddStringToObject(o, "press_id", p[k].id);
        if (p[k].have_status) {
            cJSON_AddStringToObject(o, "axis_state", bridge_axis_state_name(p[k].axis));
            cJSON_AddBoolToObject(o, "homed", p[k].homed);
            cJSON_AddNumberToObject(o, "stroke_count", p[k].stroke_count);
            cJSON_AddNumberToObject(o, "active_alarms", p[k].active_alarms);
            add_num(o, "status_age_s", p[k].status_age_s);
        } else {
            cJSON_AddNullToObject(o, "axis_state");
            cJSON_AddBoolToObject(o, "homed", false);
            cJSON_AddNullToObject(o, "stroke_count");
            cJSON_AddNumberToObject(o, "active_alarms", 0);
            cJSON_AddNullToObject(o, "status_age_s");
        }
        cJSON_AddItemToArray(a, o);
    }
    return a;
}

cJSON *bridge_trace_json(const bridge_trace_point_t *pts, int n_pts)
{
    cJSON *tr = cJSON_CreateArray();
    for (int i = 0; i < n_pts; i++) {
        const bridge_trace_point_t *p = &pts[i];
        double row[9] = {(double)p->cycle, p->t_s,         p->h_cmd_m,
                         p->h_act_m,       p->tau_ff_Nm,   p->tau_act_Nm,
                         p->force_est_N,   p->force_act_N, p->force_h_m};
        cJSON *r = cJSON_CreateArray();
        for (int j = 0; j < 9; j++)
            cJSON_AddItemToArray(r, isfinite(row[j]) ? cJSON_CreateNumber(row[j])
                                                     : cJSON_CreateNull());
        cJSON_AddItemToArray(tr, r);
    }
    return tr;
}

cJSON *bridge_cmd_result_json(const bridge_cmd_t *cmd, const bridge_cmd_result_t *r)
{
    cJSON *o = cJSON_CreateObject();
    cJSON_AddStringToObject(o, "command", bridge_command_name(cmd->kind));
    cJSON_AddNumberToObject(o, "seq", r->seq);
    cJSON_AddBoolToObject(o, "accepted", r->accepted);
    cJSON_AddStringToObject(o, "reason", r->reason);
    cJSON_AddStringToObject(o, "axis_state", bridge_axis_state_name(r->axis_state));
    return o;
}

void bridge_state_wait_json(cJSON *o, const bridge_state_wait_t *w)
{
    if (!w->has_target)
        return;
    cJSON_AddStringToObject(o, "state_target", w->target);
    cJSON_AddBoolToObject(o, "state_reached", w->reached);
    cJSON_AddStringToObject(o, "state", w->state);
    cJSON_AddStringToObject(o, "state_reason", w->reason);
    if (w->reached)
        add_num(o, "state_after_s", w->after_s);
}

cJSON *bridge_capacity_json(const cfg_press_t *c, const char *source, int n)
{
    cJSON *o = cJSON_CreateObject();
    cJSON_AddStringToObject(o, "config", source);
    cJSON_AddStringToObject(o, "press", c->name);
    const double stroke_m = cfg_stroke_m(c);
    add_num(o, "stroke_m", stroke_m);
    add_num(o, "nominal_force_N", c->nominal_force_N);
    add_num(o, "tonnage_limit_ratio", c->runtime.tonnage_limit_ratio);
    /* Rows [height_m, capacity_N, envelope_N]: capacity is what the motor's peak torque holds at
     * that height (cfg_capacity_N, Fig. 6b), the envelope the lower of it and the rated force.
     * Heights run from the top of the stroke to a hundredth of a millimetre above BDC, denser
     * near BDC where the curve bends; at BDC itself the capacity is infinite. */
    cJSON *pts = cJSON_AddArrayToObject(o, "points");
    if (n < 2)
        n = 2;
    for (int i = 0; i < n; i++) {
        double u = 1.0 - (double)i / (double)(n - 1); /* 1 at the top, 0 at BDC */
        double h = 1e-5 + (stroke_m - 1e-5) * u * u;
        double cap = cfg_capacity_N(c, h);
        double env = isfinite(cap) && cap < c->nominal_force_N ? cap : c->nominal_force_N;
        cJSON *r = cJSON_CreateArray();
        cJSON_AddItemToArray(r, cJSON_CreateNumber(h));
        cJSON_AddItemToArray(r, isfinite(cap) ? cJSON_CreateNumber(cap) : cJSON_CreateNull());
        cJSON_AddItemToArray(r, cJSON_CreateNumber(env));
        cJSON_AddItemToArray(pts, r);
    }
    cJSON *wp = cJSON_AddArrayToObject(o, "workpiece");
    for (int i = 0; i < c->workpiece.n_points; i++) {
        cJSON *r = cJSON_CreateArray();
        cJSON_AddItemToArray(r, cJSON_CreateNumber(c->workpiece.height_m[i]));
        cJSON_AddItemToArray(r, cJSON_CreateNumber(c->workpiece.force_N[i]));
        cJSON_AddItemToArray(wp, r);
    }
    return o;
}
