/* pressctl upload | cmd | status | watch | record: the client commands towards a running
 * press-runtime. The protocol lives in client_dds.c (shared with press-cell); this file is the
 * command line and the printing. Exit codes: 0 ok, 1 refused or rejected, 2 usage or input error,
 * 3 no runtime answered within --timeout. */
#include <errno.h>
#include <math.h>
#include <signal.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>
#include <unistd.h>

#include <cjson/cJSON.h>

#include "press/opt.h"
#include "press_json.h"

#include "client.h"
#include "pressctl.h"

static volatile sig_atomic_t interrupted;

static void on_signal(int sig)
{
    (void)sig;
    interrupted = 1;
}

static void catch_interrupts(void)
{
    struct sigaction sa;
    memset(&sa, 0, sizeof sa);
    sa.sa_handler = on_signal;
    sigaction(SIGINT, &sa, NULL);
    sigaction(SIGTERM, &sa, NULL);
}

enum {
    O_HELP,
    O_ACTIVATE,
    O_STROKES,
    O_CONTINUOUS,
    O_JSON,
    O_SECONDS,
    O_OUT,
    O_PRESS,
    O_DOMAIN,
    O_TIMEOUT,
    O_DDS_CONFIG,
    O_SECURITY,
};

/* The options every client command takes, after its own. */
#define CLIENT_ROWS                                                                                \
    {O_PRESS, "press", OPT_ARG, 0, "ID", "the press (default press-1)"},                           \
        {O_DOMAIN, "domain", OPT_ARG, 0, "N", "DDS domain, 0..230 (default $PRESS_DOMAIN or 0)"},  \
        {O_TIMEOUT, "timeout", OPT_ARG,                                                            \
         0,         "S",       "how long to wait for the runtime, 0.001..86400 s (default 5)"},    \
        PDDS_OPT_ROWS(O_DDS_CONFIG, O_SECURITY), OPT_END_ROW

#define CLIENT_EXIT_CODES                                                                          \
    "exit codes: 0 ok, 1 refused or rejected, 2 usage or input error, 3 no runtime\n"              \
    "answered within the timeout"

static const opt_t upload_rows[] = {
    OPT_HELP_ROW(O_HELP),
    {O_ACTIVATE, "activate", OPT_FLAG, 0, NULL,
     "also select it: active now, or at the next TDC while\nthe cam runs"},
    CLIENT_ROWS};
static const opt_t cmd_rows[] = {
    OPT_HELP_ROW(O_HELP),
    {O_STROKES, "strokes", OPT_ARG, 0, "N", "start: N strokes, 1..1000000 (default: one)"},
    {O_CONTINUOUS, "continuous", OPT_FLAG, 0, NULL, "start: stroke until stop or halt"},
    CLIENT_ROWS};
static const opt_t json_rows[] = {
    OPT_HELP_ROW(O_HELP), {O_JSON, "json", OPT_FLAG, 0, NULL, "as JSON"}, CLIENT_ROWS};
static const opt_t watch_rows[] = {
    OPT_HELP_ROW(O_HELP),
    {O_SECONDS, "seconds", OPT_ARG, 0, "S", "stop after S seconds (default: at Ctrl-C)"},
    CLIENT_ROWS};
static const opt_t record_rows[] = {
    OPT_HELP_ROW(O_HELP),
    {O_SECONDS, "seconds", OPT_ARG, 0, "S", "record for S seconds (needed)"},
    {O_OUT, "out", OPT_ARG, 0, "FILE.csv", "the CSV file, a row per PressState (needed)"},
    CLIENT_ROWS};
static const opt_t plain_rows[] = {OPT_HELP_ROW(O_HELP), CLIENT_ROWS};

/* The client commands: argv[0] of pressctl_client_main, the command line, the help. */
static const opt_spec_t specs[] = {
    {"pressctl upload", "FILE [--activate] [options]",
     "Uploads a profile to a running press-runtime, which compiles, checks and stores it.",
     upload_rows, CLIENT_EXIT_CODES, OPT_WORDS},
    {"pressctl cmd",
     "power-on|power-off|home|start [--strokes N|--continuous]|stop|\n"
     "                    halt|quick-stop|estop|reset|select NAME|reset-stats|\n"
     "                    delete NAME|learn on|off|reset [options]",
     "Sends one command to the runtime and prints its answer (reset-stats: the cycle's timing\n"
     "statistics; learn: the forming force learned from stroke to stroke).",
     cmd_rows, CLIENT_EXIT_CODES, OPT_WORDS},
    {"pressctl status", "[--json] [options]",
     "The runtime's status, its timing and every active alarm with its message.", json_rows,
     CLIENT_EXIT_CODES, OPT_WORDS},
    {"pressctl watch", "[--seconds S] [options]", "Live terminal view at 10 Hz.", watch_rows,
     CLIENT_EXIT_CODES, OPT_WORDS},
    {"pressctl record", "--seconds S --out FILE.csv [options]",
     "Every PressState for S seconds, a CSV row each.", record_rows, CLIENT_EXIT_CODES, OPT_WORDS},
    {"pressctl profile list", "[--json] [options]",
     "The runtime's stored profiles, all of them, with their figures.", json_rows,
     CLIENT_EXIT_CODES, OPT_WORDS},
    {"pressctl profile delete", "NAME [options]",
     "Removes a stored profile (refused for the active or queued one).", plain_rows,
     CLIENT_EXIT_CODES, OPT_WORDS},
};

/* The spec of sub-command `sub` ("upload", ..., "list", "delete"), NULL for none. */
static const opt_spec_t *spec_of(const char *sub)
{
    for (size_t i = 0; i < sizeof specs / sizeof specs[0]; i++) {
        const char *name = strrchr(specs[i].prog, ' ') + 1;
        if (strcmp(name, sub) == 0)
            return &specs[i];
    }
    return NULL;
}

/* The options common to every client command and those of the sub-command. */
typedef struct args {
    const opt_spec_t *spec;
    client_config_t cc;
    const char *pos[2]; /* positional words after the sub-command */
    int n_pos;
    bool json, activate, continuous;
    long strokes; /* -1: not given */
    double seconds;
    const char *out;
} args_t;

/* Returns 0, or 2 (usage error, message printed); --help prints the sub-command's help and
 * exits 0. */
static int parse_args(int argc, char **argv, args_t *a)
{
    memset(a, 0, sizeof *a);
    a->cc.domain = -1;
    a->cc.timeout_s = 5.0;
    a->strokes = -1;
    a->seconds = -1;
    a->spec = spec_of(argv[0]);
    opt_parser_t p;
    if (a->spec == NULL || opt_init(&p, a->spec) != OPT_OK) {
        fprintf(stderr, "pressctl: %s: no such client command\n", argv[0]);
        return 2;
    }
    const char *v;
    for (int id; (id = opt_next(&p, argc, argv, &v)) != OPT_END;) {
        long long n = 0;
        opt_err_t e = OPT_OK;
        switch (id) {
        case O_HELP:
            opt_print_help(a->spec, stdout);
            exit(0);
        case O_JSON:
            a->json = true;
            break;
        case O_ACTIVATE:
            a->activate = true;
            break;
        case O_CONTINUOUS:
            a->continuous = true;
            break;
        case O_DDS_CONFIG:
            if (pdds_set_config("pressctl", v) != 0)
                return 2;
            break;
        case O_SECURITY:
            if (pdds_set_security("pressctl", v) != 0)
                return 2;
            break;
        case O_PRESS:
            a->cc.press_id = v;
            break;
        case O_DOMAIN:
            e = opt_arg_integer(&p, v, 0, 230, &n), a->cc.domain = (int)n;
            break;
        case O_TIMEOUT:
            e = opt_arg_number(&p, v, 0.001, 86400, &a->cc.timeout_s);
            break;
        case O_STROKES:
            e = opt_arg_integer(&p, v, 1, 1000000, &n), a->strokes = (long)n;
            break;
        case O_SECONDS:
            e = opt_arg_number(&p, v, 0.001, 1e7, &a->seconds);
            break;
        case O_OUT:
            a->out = v;
            break;
        case OPT_WORD:
            if (a->n_pos >= 2) {
                fprintf(stderr, "%s: unexpected argument %s (see %s --help)\n", a->spec->prog, v,
                        a->spec->prog);
                return 2;
            }
            a->pos[a->n_pos++] = v;
            break;
        default: /* OPT_ERROR */
            e = p.e;
            break;
        }
        if (e != OPT_OK) {
            fprintf(stderr, "%s\n", p.err);
            return 2;
        }
    }
    return 0;
}

static int no_runtime(const client_t *c, const args_t *a, const char *what)
{
    fprintf(stderr,
            "pressctl: no press-runtime for press '%s' answered %s within %.1f s "
            "(domain %d; is the cell running?)\n",
            c->press_id, what, a->cc.timeout_s, pdds_domain_from_env(a->cc.domain));
    return 3;
}

/* DDS Security refused the reader or writer `what` needs (the role's permissions for this press).
 */
static int not_permitted(const client_t *c, const char *what)
{
    const char *role = pdds_security_role();
    printf("not permitted: role %s may not %s\n", role ? role : "(none)", what);
    fprintf(stderr,
            "pressctl: DDS Security refused it for press '%s' (see %s/%s/permissions.xml)\n",
            c->press_id, pdds_security_dir(), pdds_security_role());
    return 1;
}

static int do_upload(client_t *c, const args_t *a)
{
    client_upload_result_t r;
    client_rc_t rc = client_upload_file(c, a->pos[0], a->activate, &r);
    switch (rc) {
    case CLIENT_OK:
        printf("%s: accepted as '%s' (cycle %.3f s, %.1f spm, crank speed max %.2f rad/s, motor "
               "torque peak %.1f Nm, RMS %.1f Nm, force peak %.1f kN)\n",
               a->pos[0], r.name, r.figures.cycle_time_s, r.figures.spm,
               r.figures.crank_speed_max_rad_s, r.figures.motor_torque_peak_Nm,
               r.figures.motor_torque_rms_Nm, r.figures.force_peak_N / 1e3);
        break;
    case CLIENT_REFUSED:
        printf("%s: rejected as '%s':\n%s%s", a->pos[0], r.name, r.reasons,
               r.reasons[0] && r.reasons[strlen(r.reasons) - 1] == '\n' ? "" : "\n");
        break;
    case CLIENT_EINPUT:
        fprintf(stderr, "pressctl upload: %s\n", r.reasons);
        break;
    case CLIENT_ENOTPERMITTED:
        return not_permitted(c, "upload");
    default:
        return no_runtime(c, a, "the upload");
    }
    return client_rc_exit(rc);
}

static int do_cmd(client_t *c, const args_t *a)
{
    press_CommandKind kind;
    if (a->n_pos < 1 || !client_command_parse(a->pos[0], &kind)) {
        fprintf(stderr, "pressctl cmd: %s%s: not a command\n", a->n_pos ? "" : "(missing)",
                a->n_pos ? a->pos[0] : "");
        opt_print_help(a->spec, stderr);
        return 2;
    }
    bool named = kind == press_CMD_SELECT || kind == press_CMD_DELETE;
    if (named && a->n_pos != 2) {
        fprintf(stderr, "pressctl cmd %s: needs the profile NAME\n", a->pos[0]);
        return 2;
    }
    int has_arg = named || kind == press_CMD_LEARN;
    if (kind == press_CMD_LEARN &&
        (a->n_pos != 2 || (strcmp(a->pos[1], "on") != 0 && strcmp(a->pos[1], "off") != 0 &&
                           strcmp(a->pos[1], "reset") != 0))) {
        fprintf(stderr, "pressctl cmd learn: needs on, off or reset%s%s\n",
                a->n_pos >= 2 ? ", not " : "", a->n_pos >= 2 ? a->pos[1] : "");
        return 2;
    }
    if (!has_arg && a->n_pos != 1) {
        fprintf(stderr, "pressctl cmd %s: unexpected argument %s\n", a->pos[0], a->pos[1]);
        return 2;
    }
    if (kind != press_CMD_START && (a->strokes >= 0 || a->continuous)) {
        fprintf(stderr, "pressctl cmd %s: --strokes and --continuous go with start\n", a->pos[0]);
        return 2;
    }
    if (a->strokes >= 0 && a->continuous) {
        fprintf(stderr, "pressctl cmd start: --strokes N or --continuous, not both\n");
        return 2;
    }
    press_CommandResult r;
    uint32_t count = a->strokes > 0 ? (uint32_t)a->strokes : 0;
    client_rc_t rc = client_command(c, kind, count, a->continuous, has_arg ? a->pos[1] : NULL, &r);
    if (rc == CLIENT_OK)
        printf("%s: accepted (axis %s)\n", a->pos[0], client_axis_state_str(r.axis_state));
    else if (rc == CLIENT_REFUSED && strstr(r.reason, "refused") != NULL)
        printf("%s\n", r.reason); /* the runtime's text names the command already */
    else if (rc == CLIENT_REFUSED)
        printf("%s: refused: %s (axis %s)\n", a->pos[0], r.reason,
               client_axis_state_str(r.axis_state));
    else if (rc == CLIENT_ENOTPERMITTED)
        return not_permitted(c, "command");
    else
        return no_runtime(c, a, "the command");
    return client_rc_exit(rc);
}

static void print_status_json(const press_RuntimeStatus *s)
{
    cJSON *o = press_json_status(s, client_axis_state_str(s->axis_state));
    char *txt = cJSON_Print(o);
    puts(txt);
    free(txt);
    cJSON_Delete(o);
}

/* pressctl profile list: the runtime's ProfileList, every stored profile (RuntimeStatus's
 * stored_profiles string is cut at 256 characters). */
static int do_list(client_t *c, const args_t *a)
{
    static client_profile_list_t l;
    if (client_profile_list(c, &l) != CLIENT_OK)
        return no_runtime(c, a, "with its profile list");
    if (a->json) {
        cJSON *o = cJSON_CreateObject();
        cJSON_AddStringToObject(o, "press_id", c->press_id);
        cJSON_AddStringToObject(o, "active_profile", l.active);
        cJSON *arr = cJSON_AddArrayToObject(o, "profiles");
        for (uint32_t i = 0; i < l.n; i++) {
            cJSON *e = cJSON_CreateObject();
            const press_ProfileFigures *f = &l.p[i].figures;
            cJSON_AddStringToObject(e, "name", l.p[i].name);
            cJSON_AddNumberToObject(e, "cycle_time_s", f->cycle_time_s);
            cJSON_AddNumberToObject(e, "spm", f->spm);
            cJSON_AddNumberToObject(e, "crank_speed_max_rad_s", f->crank_speed_max_rad_s);
            cJSON_AddNumberToObject(e, "motor_speed_max_rpm", f->motor_speed_max_rpm);
            cJSON_AddNumberToObject(e, "motor_torque_peak_Nm", f->motor_torque_peak_Nm);
            cJSON_AddNumberToObject(e, "motor_torque_rms_Nm", f->motor_torque_rms_Nm);
            cJSON_AddNumberToObject(e, "force_peak_N", f->force_peak_N);
            cJSON_AddNumberToObject(e, "force_capacity_ratio", f->force_capacity_ratio);
            cJSON_AddItemToArray(arr, e);
        }
        char *txt = cJSON_Print(o);
        puts(txt);
        free(txt);
        cJSON_Delete(o);
        return 0;
    }
    printf("%u stored profile%s (expected figures of the model, as compiled by the runtime):\n",
           (unsigned)l.n, l.n == 1 ? "" : "s");
    for (uint32_t i = 0; i < l.n; i++) {
        const press_ProfileFigures *f = &l.p[i].figures;
        printf("%c %-40s %6.1f spm  cycle %.3f s  torque peak %.1f Nm RMS %.1f Nm  force peak "
               "%.1f kN\n",
               strcmp(l.p[i].name, l.active) == 0 ? '*' : ' ', l.p[i].name, f->spm, f->cycle_time_s,
               f->motor_torque_peak_Nm, f->motor_torque_rms_Nm, f->force_peak_N / 1e3);
    }
    return 0;
}

static void print_status_text(FILE *f, const press_RuntimeStatus *s, const char *eol)
{
    fprintf(f, "press %s  cycle %llu  mode %s%s%s%s", s->press_id, (unsigned long long)s->cycle,
            s->mode, s->timing[0] ? "  timing: " : "", s->timing, eol);
    fprintf(f, "axis %s  drive %s (statusword 0x%04x, error 0x%04x)  %s%s",
            client_axis_state_str(s->axis_state), s->drive_state, s->statusword,
            s->drive_error_code, s->homed ? "homed" : "not homed", eol);
    fprintf(f, "profile active '%s' queued '%s'  %.1f spm  stored: %s%s", s->active_profile,
            s->queued_profile, s->spm, s->stored_profiles[0] ? s->stored_profiles : "(none)", eol);
    fprintf(f, "strokes %lu  remaining %lu%s%s", (unsigned long)s->stroke_count,
            (unsigned long)s->strokes_remaining, s->continuous ? "  continuous" : "", eol);
    fprintf(f, "alarms %u:", s->n_alarms);
    for (unsigned i = 0; i < s->n_alarms && i < 8; i++)
        fprintf(f, " %lu", (unsigned long)s->active_alarms[i]);
    fprintf(f, "%s", eol);
    fprintf(f,
            "cycles %llu  overruns %lu  frames lost %lu  latency p50/p99/max %.0f/%.0f/%.0f us  "
            "compute p99 %.1f us  exchange p50/p99 %.0f/%.0f us%s",
            (unsigned long long)s->stats.cycles, (unsigned long)s->stats.overruns,
            (unsigned long)s->stats.frames_lost, s->stats.latency_p50_us, s->stats.latency_p99_us,
            s->stats.latency_max_us, s->stats.compute_p99_us, s->stats.exchange_p50_us,
            s->stats.exchange_p99_us, eol);
}

/* The message of each active alarm: the status carries them (alarm_messages, one line each in
 * the order of active_alarms); the Alarm history (transient-local, delivered on joining, but
 * perhaps not yet, and only the newest 64 events) fills in one a runtime without that field
 * left out. */
static void print_active_alarms(client_t *c, FILE *f)
{
    const press_RuntimeStatus *s = &c->status;
    char msg[8][257];
    memset(msg, 0, sizeof msg);
    const char *p = s->alarm_messages;
    for (unsigned i = 0; i < s->n_alarms && i < 8 && *p != '\0'; i++) {
        size_t len = strcspn(p, "\n");
        snprintf(msg[i], sizeof msg[i], "%.*s", (int)(len < 256 ? len : 256), p);
        p += len;
        if (*p == '\n')
            p++;
    }
    press_Alarm al;
    void *buf[1] = {&al};
    dds_sample_info_t si;
    while (dds_take(c->rd_alarm, buf, &si, 1, 1) > 0) {
        if (!si.valid_data || strcmp(al.press_id, c->press_id) != 0 || !al.active)
            continue;
        for (unsigned i = 0; i < s->n_alarms && i < 8; i++)
            if (s->active_alarms[i] == al.code && msg[i][0] == '\0')
                memcpy(msg[i], al.message, sizeof msg[i]);
    }
    for (unsigned i = 0; i < s->n_alarms && i < 8; i++)
        fprintf(f, "alarm %lu: %s\n", (unsigned long)s->active_alarms[i],
                msg[i][0] ? msg[i] : "(no message in the alarm history)");
}

static int do_status(client_t *c, const args_t *a)
{
    client_rc_t st = client_wait_status(c);
    if (st == CLIENT_ENOTPERMITTED)
        return not_permitted(c, "read the status");
    if (st != CLIENT_OK)
        return no_runtime(c, a, "with its status");
    if (a->json) {
        print_status_json(&c->status);
    } else {
        print_status_text(stdout, &c->status, "\n");
        print_active_alarms(c, stdout);
    }
    return 0;
}

/* Keeps the newest PressState of our press; returns true when one came. */
static bool take_state(client_t *c, press_PressState *latest)
{
    bool got = false;
    press_PressState s;
    void *buf[1] = {&s};
    dds_sample_info_t si;
    while (dds_take(c->rd_state, buf, &si, 1, 1) > 0) {
        if (si.valid_data && strcmp(s.press_id, c->press_id) == 0) {
            *latest = s;
            got = true;
        }
    }
    return got;
}

static int do_watch(client_t *c, const args_t *a)
{
    client_rc_t st = client_wait_status(c);
    if (st == CLIENT_ENOTPERMITTED)
        return not_permitted(c, "read the status");
    if (st != CLIENT_OK)
        return no_runtime(c, a, "with its status");
    catch_interrupts();
    bool tty = isatty(STDOUT_FILENO);
    press_PressState ps;
    memset(&ps, 0, sizeof ps);
    bool have_ps = false;
    char alarms[5][300];
    int n_alarms = 0;
    double end = a->seconds > 0 ? client_now_s() + a->seconds : INFINITY;
    while (!interrupted && client_now_s() < end) {
        client_poll_status(c);
        have_ps |= take_state(c, &ps);
        press_Alarm al;
        void *buf[1] = {&al};
        dds_sample_info_t si;
        while (dds_take(c->rd_alarm, buf, &si, 1, 1) > 0) {
            if (!si.valid_data || strcmp(al.press_id, c->press_id) != 0)
                continue;
            memmove(alarms[1], alarms[0], sizeof alarms[0] * 4);
            snprintf(alarms[0], sizeof alarms[0], "#%lu %s code %lu: %s", (unsigned long)al.seq,
                     al.active ? "raised" : "cleared", (unsigned long)al.code, al.message);
            if (n_alarms < 5)
                n_alarms++;
        }
        /* A terminal gets a redrawn screen; a pipe gets one block per frame. */
        const char *eol = tty ? "\033[K\n" : "\n";
        if (tty)
            fputs("\033[H\033[2J", stdout);
        print_status_text(stdout, &c->status, eol);
        if (have_ps) {
            char line[256];
            client_watch_line(line, sizeof line, &ps, eol);
            fputs(line, stdout);
        } else
            printf("(no PressState yet)%s", eol);
        for (int i = 0; i < n_alarms; i++)
            printf("alarm %s%s", alarms[i], eol);
        if (!tty)
            puts("--");
        fflush(stdout);
        client_sleep_ms(100); /* 10 Hz */
    }
    return 0;
}

static int do_record(client_t *c, const args_t *a)
{
    if (a->seconds <= 0 || a->out == NULL) {
        fprintf(stderr, "pressctl record: needs --seconds S and --out FILE.csv\n");
        return 2;
    }
    FILE *f = fopen(a->out, "w");
    if (f == NULL) {
        fprintf(stderr, "pressctl record: %s: %s\n", a->out, strerror(errno));
        return 2;
    }
    /* Line-buffered: every row reaches the file as a whole line, so a killed recorder leaves a
     * readable CSV up to the kill (issue 10, item 6). */
    setvbuf(f, NULL, _IOLBF, 0);
    client_state_csv_header(f);
    catch_interrupts();

    if (c->rd_state < 0) {
        fclose(f);
        return not_permitted(c, "read PressState");
    }
    unsigned long rows = 0, gaps = 0;
    unsigned long long first = 0, last = 0;
    double t0 = client_now_s();
    double end = t0 + a->seconds;
    while (!interrupted && client_now_s() < end) {
        press_PressState s;
        void *buf[1] = {&s};
        dds_sample_info_t si;
        while (dds_take(c->rd_state, buf, &si, 1, 1) > 0) {
            if (!si.valid_data || strcmp(s.press_id, c->press_id) != 0)
                continue;
            client_state_csv_row(f, &s);
            if (rows == 0)
                first = s.cycle;
            else if (s.cycle != last + 1)
                gaps++;
            last = s.cycle;
            rows++;
        }
        if (rows == 0 && client_now_s() - t0 > a->cc.timeout_s) {
            fclose(f);
            return no_runtime(c, a, "with PressState samples");
        }
        client_sleep_ms(5); /* the reader keeps 1024 samples: 5 ms of polling never overflows it */
    }
    fclose(f);
    fprintf(stderr, "pressctl record: %lu rows to %s (cycles %llu..%llu, %lu gaps)\n", rows, a->out,
            first, last, gaps);
    return 0;
}

int pressctl_client_main(int argc, char **argv)
{
    args_t a;
    int rc = parse_args(argc, argv, &a);
    if (rc != 0)
        return rc;
    const char *sub = argv[0];
    bool upload = strcmp(sub, "upload") == 0;
    bool del = strcmp(sub, "delete") == 0; /* pressctl profile delete NAME */
    if (upload && a.n_pos != 1) {
        fprintf(stderr, "pressctl upload: needs one FILE\n");
        return 2;
    }
    if (del && a.n_pos != 1) {
        fprintf(stderr, "pressctl profile delete: needs one profile NAME\n");
        return 2;
    }
    if (!upload && !del && strcmp(sub, "cmd") != 0 && a.n_pos != 0) {
        fprintf(stderr, "%s: unexpected argument %s (see %s --help)\n", a.spec->prog, a.pos[0],
                a.spec->prog);
        return 2;
    }
    if (strcmp(sub, "record") == 0 && (a.seconds <= 0 || a.out == NULL)) {
        fprintf(stderr, "pressctl record: needs --seconds S and --out FILE.csv\n");
        return 2;
    }
    bool wants_state = strcmp(sub, "watch") == 0 || strcmp(sub, "record") == 0;
    a.cc.state_depth = wants_state ? 1024 : 0;
    client_t c;
    if (client_init(&c, &a.cc) != CLIENT_OK) {
        fprintf(stderr, "pressctl %s: cannot open DDS on domain %d\n", sub,
                pdds_domain_from_env(a.cc.domain));
        return 3;
    }
    if (upload)
        rc = do_upload(&c, &a);
    else if (strcmp(sub, "cmd") == 0)
        rc = do_cmd(&c, &a);
    else if (del) {
        args_t d = a;
        d.pos[0] = "delete";
        d.pos[1] = a.pos[0];
        d.n_pos = 2;
        rc = do_cmd(&c, &d);
    } else if (strcmp(sub, "list") == 0)
        rc = do_list(&c, &a);
    else if (strcmp(sub, "status") == 0)
        rc = do_status(&c, &a);
    else if (strcmp(sub, "watch") == 0)
        rc = do_watch(&c, &a);
    else
        rc = do_record(&c, &a);
    client_fini(&c);
    return rc;
}
