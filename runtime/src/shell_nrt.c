/* press-runtime's non-realtime side. On the main thread: drains the core's state records and
 * retired profiles, publishes PressState and RuntimeStatus and writes the --record CSV. On the
 * request thread (shell_req.c calls shell_nrt_requests): drains the core's events, publishes
 * Alarm and CommandResult, takes PressCommand and ProfileUpload, compiles and stores profiles
 * (prof_build, fio_write_atomic). Everything here may allocate and block; none of it runs on the
 * realtime thread. */
#include <dirent.h>
#include <errno.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>

#include "press/fileio.h"
#include "press/profile.h"
#include "shell__internal.h"

#define REASONS_MAX     16384
#define START_COUNT_MAX 1000000u

/* ---- profile store ------------------------------------------------------------------------- */

/* Profile names become file names: 1-63 of [A-Za-z0-9._-], not starting with a dot. */
static int name_ok(const char *n, char *why, size_t wn)
{
    size_t len = strnlen(n, CAM_NAME_LEN);
    if (len == 0 || len >= CAM_NAME_LEN) {
        snprintf(why, wn, "profile name must have 1 to %d characters", CAM_NAME_LEN - 1);
        return 0;
    }
    if (n[0] == '.') {
        snprintf(why, wn, "profile name '%s' must not start with '.'", n);
        return 0;
    }
    for (size_t i = 0; i < len; i++) {
        char c = n[i];
        if (!((c >= 'a' && c <= 'z') || (c >= 'A' && c <= 'Z') || (c >= '0' && c <= '9') ||
              c == '.' || c == '_' || c == '-')) {
            snprintf(why, wn, "profile name '%s': character %zu is not one of A-Z a-z 0-9 . _ -", n,
                     i + 1);
            return 0;
        }
    }
    return 1;
}

static int mkdir_p(const char *path)
{
    char tmp[1024];
    if (snprintf(tmp, sizeof tmp, "%s", path) >= (int)sizeof tmp) {
        errno = ENAMETOOLONG;
        return -1;
    }
    for (char *p = tmp + 1; *p; p++) {
        if (*p != '/')
            continue;
        *p = '\0';
        if (mkdir(tmp, 0755) != 0 && errno != EEXIST)
            return -1;
        *p = '/';
    }
    return mkdir(tmp, 0755) != 0 && errno != EEXIST ? -1 : 0;
}

static void profile_path(const shell_t *sh, const char *name, char *out, size_t n)
{
    /* A path that does not fit is left empty, so that opening it fails rather than a
     * truncated name being written. */
    if (snprintf(out, n, "%s/profiles/%s.json", sh->state_dir, name) >= (int)n)
        out[0] = '\0';
}

shell_profile_t *shell_find_profile(shell_t *sh, const char *name)
{
    for (int i = 0; i < sh->n_profiles; i++)
        if (strcmp(sh->profiles[i].name, name) == 0)
            return &sh->profiles[i];
    return NULL;
}

/* Adds `name` to the store's list, kept sorted by name (ProfileList and the status string are
 * in that order); with fig != NULL its figures are recorded. */
static int add_profile(shell_t *sh, const char *name, const prof_figures_t *fig)
{
    shell_profile_t *p = shell_find_profile(sh, name);
    if (p == NULL) {
        if (sh->n_profiles == SHELL_MAX_PROFILES)
            return -1;
        int at = 0;
        while (at < sh->n_profiles && strcmp(sh->profiles[at].name, name) < 0)
            at++;
        memmove(&sh->profiles[at + 1], &sh->profiles[at],
                (size_t)(sh->n_profiles - at) * sizeof sh->profiles[0]);
        sh->n_profiles++;
        p = &sh->profiles[at];
        memset(p, 0, sizeof *p);
        pdds_strlcpy(p->name, name, sizeof p->name);
        profile_path(sh, name, p->path, sizeof p->path);
    }
    if (fig != NULL) {
        p->fig = *fig;
        p->have_fig = 1;
    }
    sh->plist_dirty = 1;
    return 0;
}

/* Compiles text into a table named `name`. Returns the number of problems (in diag). */
static int build(shell_t *sh, const char *text, size_t len, const char *source, const char *name,
                 cam_table_t *cam, prof_figures_t *fig, diag_t *d)
{
    int n = prof_build(text, len, source, &sh->cfg, cam, fig, d);
    if (n == 0)
        pdds_strlcpy(cam->name, name, sizeof cam->name);
    return n;
}

/* Reads and compiles a stored profile; on success hands it to the core. */
static int post_stored(shell_t *sh, const shell_profile_t *sp, char *why, size_t wn)
{
    char *text = NULL, err[512];
    size_t len = 0;
    if (fio_read_file(sp->path, PROF_MAX_FILE_BYTES, &text, &len, err, sizeof err) != 0) {
        snprintf(why, wn, "%s", err);
        return -1;
    }
    cam_table_t cam;
    prof_figures_t fig;
    diag_t d;
    diag_init(&d);
    int n = build(sh, text, len, sp->path, sp->name, &cam, &fig, &d);
    free(text);
    if (n != 0) {
        diag_join(&d, why, wn);
        diag_fini(&d);
        return -1;
    }
    diag_fini(&d);
    /* The figures of the stored profile, for ProfileList (the request thread's or, before it
     * starts, the main thread's: the store is written under mu). */
    pthread_mutex_lock(&sh->mu);
    shell_profile_t *stored = shell_find_profile(sh, sp->name);
    if (stored != NULL && !stored->have_fig) {
        stored->fig = fig;
        stored->have_fig = 1;
        sh->plist_dirty = 1;
    }
    pthread_mutex_unlock(&sh->mu);
    rt_profile_t *p = rt_profile_new(&cam);
    if (p == NULL || rt_post_profile(&sh->rt, p) != 0) {
        rt_profile_free(p);
        cam_fini(&cam);
        snprintf(why, wn, "profile hand-over queue full, try again");
        return -1;
    }
    return 0;
}

int shell_profile_figures(shell_t *sh, shell_profile_t *sp)
{
    if (sp->have_fig)
        return 0;
    char *text = NULL, err[512];
    size_t len = 0;
    if (fio_read_file(sp->path, PROF_MAX_FILE_BYTES, &text, &len, err, sizeof err) != 0)
        return -1;
    cam_table_t cam;
    prof_figures_t fig;
    memset(&fig, 0, sizeof fig);
    diag_t d;
    diag_init(&d);
    int n = build(sh, text, len, sp->path, sp->name, &cam, &fig, &d);
    free(text);
    diag_fini(&d);
    if (n == 0)
        cam_fini(&cam);
    pthread_mutex_lock(&sh->mu);
    sp->fig = fig; /* as compiled: also when the config no longer accepts it (zeros if none) */
    sp->have_fig = 1;
    sh->plist_dirty = 1;
    pthread_mutex_unlock(&sh->mu);
    return n == 0 ? 0 : -1;
}

/* Names `name` as the active profile in the store (DIR/active, atomically): what a restarted
 * runtime runs. Returns 0, or -1 with the reason in why. */
static int store_active(shell_t *sh, const char *name, char *why, size_t wn)
{
    char path[1100];
    snprintf(path, sizeof path, "%s/active", sh->state_dir);
    if (fio_write_atomic(path, name, strlen(name)) == 0)
        return 0;
    snprintf(why, wn, "the selection cannot be stored (%s: %s)", path, strerror(errno));
    return -1;
}

static void write_active(shell_t *sh, const char *name)
{
    char why[1200];
    if (store_active(sh, name, why, sizeof why) != 0)
        fprintf(stderr, "press-runtime: %s\n", why);
}

static int json_only(const struct dirent *e)
{
    size_t n = strlen(e->d_name);
    return n > 5 && e->d_name[0] != '.' && strcmp(e->d_name + n - 5, ".json") == 0;
}

static int by_name(const void *x, const void *y)
{
    return strcmp(((const shell_profile_t *)x)->name, ((const shell_profile_t *)y)->name);
}

int shell_store_open(shell_t *sh)
{
    const char *dir = sh->o.state_dir;
    if (dir == NULL)
        dir = getenv("PRESS_STATE_DIR");
    if (dir != NULL)
        snprintf(sh->state_dir, sizeof sh->state_dir, "%s", dir);
    else
        snprintf(sh->state_dir, sizeof sh->state_dir, "/tmp/press-runtime/%s", sh->o.press);
    char sub[1100];
    snprintf(sub, sizeof sub, "%s/profiles", sh->state_dir);
    if (mkdir_p(sub) != 0) {
        fprintf(stderr, "press-runtime: --state-dir %s: %s\n", sub, strerror(errno));
        return -1;
    }
    /* Reload every stored profile that still compiles (the config may have changed). */
    struct dirent **list = NULL;
    int n = scandir(sub, &list, json_only, alphasort);
    for (int i = 0; i < n; i++) {
        char name[CAM_NAME_LEN], why[256];
        size_t len = strlen(list[i]->d_name) - 5;
        if (len < sizeof name) {
            memcpy(name, list[i]->d_name, len);
            name[len] = '\0';
            if (name_ok(name, why, sizeof why) && add_profile(sh, name, NULL) != 0)
                fprintf(stderr, "press-runtime: more than %d stored profiles; %s ignored\n",
                        SHELL_MAX_PROFILES, name);
        }
        free(list[i]);
    }
    free(list);
    qsort(sh->profiles, (size_t)sh->n_profiles, sizeof sh->profiles[0], by_name);
    char path[1100], *text = NULL, err[512];
    size_t len = 0;
    snprintf(path, sizeof path, "%s/active", sh->state_dir);
    if (fio_read_file(path, CAM_NAME_LEN, &text, &len, err, sizeof err) == 0) {
        char name[CAM_NAME_LEN];
        pdds_strlcpy(name, text, sizeof name);
        name[strcspn(name, "\r\n")] = '\0';
        free(text);
        shell_profile_t *sp = shell_find_profile(sh, name);
        char why[REASONS_MAX];
        if (sp == NULL)
            fprintf(stderr, "press-runtime: active profile '%s' is not stored; none active\n",
                    name);
        else if (post_stored(sh, sp, why, sizeof why) != 0)
            fprintf(stderr, "press-runtime: active profile '%s' no longer valid:\n%s\n", name, why);
        else {
            /* Handed over: the cycle makes it active on its first cycle. RuntimeStatus names it
             * from the start (its event is published by the request thread, which may come
             * after the first status). */
            pdds_strlcpy(sh->active, name, sizeof sh->active);
            sh->active_spm = sp->have_fig ? sp->fig.spm : 0.0;
        }
        if (sp != NULL && strcmp(sh->active, name) == 0 && !sh->o.quiet)
            fprintf(stderr, "press-runtime: reloaded %d stored profiles, active '%s'\n",
                    sh->n_profiles, name);
    }
    return 0;
}

/* Compiles `text`, stores it atomically under `name` and, when asked, hands it to the core.
 * Returns the number of problems (reasons in diag); nothing changes on a rejection. */
static int accept_profile(shell_t *sh, const char *name, const char *text, size_t len,
                          const char *source, int activate, prof_figures_t *fig, diag_t *d)
{
    cam_table_t cam;
    memset(fig, 0, sizeof *fig);
    int n = build(sh, text, len, source, name, &cam, fig, d);
    shell_req_trace(sh, "profile-built", name, 0); /* where an accepted upload's time goes */
    if (n != 0)
        return n;
    char path[1100];
    profile_path(sh, name, path, sizeof path);
    if (shell_find_profile(sh, name) == NULL && sh->n_profiles == SHELL_MAX_PROFILES) {
        diag_add(d, "%s: the store holds %d profiles already (the limit)", source,
                 SHELL_MAX_PROFILES);
        cam_fini(&cam);
        return 1;
    }
    if (fio_write_atomic(path, text, len) != 0) {
        diag_add(d, "%s: storing %s: %s", source, path, strerror(errno));
        cam_fini(&cam);
        return 1;
    }
    shell_req_trace(sh, "profile-stored", name, 0); /* written and fsync'ed */
    pthread_mutex_lock(&sh->mu);
    add_profile(sh, name, fig);
    pthread_mutex_unlock(&sh->mu);
    if (!activate) {
        cam_fini(&cam);
        return 0;
    }
    /* The selection is stored before the core gets the profile: one that a restart would
     * forget is refused, never taken silently. */
    char why[1200];
    if (store_active(sh, name, why, sizeof why) != 0) {
        diag_add(d, "%s: stored, but not activated: %s", source, why);
        cam_fini(&cam);
        return 1;
    }
    rt_profile_t *p = rt_profile_new(&cam);
    if (p == NULL || rt_post_profile(&sh->rt, p) != 0) {
        rt_profile_free(p);
        cam_fini(&cam);
        diag_add(d, "%s: stored, but the hand-over queue is full: select it again", source);
        return 1;
    }
    return 0;
}

int shell_preload(shell_t *sh, const char *path)
{
    char *text = NULL, err[512];
    size_t len = 0;
    if (fio_read_file(path, PROF_MAX_FILE_BYTES, &text, &len, err, sizeof err) != 0) {
        fprintf(stderr, "press-runtime: --profile: %s\n", err);
        return -1;
    }
    /* The name: the profile's own ("name" in the JSON), else the file's base name without
     * .json (as pressctl upload names it). */
    const char *b = strrchr(path, '/');
    b = b ? b + 1 : path;
    char name[CAM_NAME_LEN], why[256];
    pdds_strlcpy(name, b, sizeof name);
    char *dot = strstr(name, ".json");
    if (dot != NULL)
        *dot = '\0';
    prof_profile_t pp;
    prof_init(&pp);
    diag_t pd;
    diag_init(&pd);
    if (prof_parse(text, len, path, &sh->cfg, &pp, &pd) == 0 && pp.name[0] != '\0')
        pdds_strlcpy(name, pp.name, sizeof name);
    diag_fini(&pd);
    prof_fini(&pp);
    if (!name_ok(name, why, sizeof why)) {
        fprintf(stderr, "press-runtime: --profile %s: %s\n", path, why);
        free(text);
        return -1;
    }
    prof_figures_t fig;
    diag_t d;
    diag_init(&d);
    int n = accept_profile(sh, name, text, len, path, 1, &fig, &d);
    free(text);
    for (int i = 0; i < d.n_msgs; i++)
        fprintf(stderr, "press-runtime: %s\n", d.msgs[i]);
    diag_fini(&d);
    return n == 0 ? 0 : -1;
}

/* ---- recording ----------------------------------------------------------------------------- */

static const char *csv_header =
    "press_id,cycle,time_s,ram_height_cmd_m,ram_height_act_m,ram_speed_m_s,crank_angle_cmd_rad,"
    "crank_angle_act_rad,crank_speed_cmd_rad_s,crank_speed_act_rad_s,motor_torque_ff_Nm,"
    "motor_torque_act_Nm,force_est_N,following_error_m,following_error_motor_rad,axis_state,"
    "stroke_count,stroke_phase,statusword,in_touch,force_expected_N,force_measured_N,"
    "ram_height_true_m,bus_power_W,comp_offset_rad,fb_correction_rad,bdc_offset_m\n";

int shell_record_open(shell_t *sh)
{
    if (sh->o.record == NULL)
        return 0;
    sh->record = fopen(sh->o.record, "w");
    if (sh->record == NULL) {
        fprintf(stderr, "press-runtime: --record %s: %s\n", sh->o.record, strerror(errno));
        return -1;
    }
    fputs(csv_header, sh->record);
    fflush(sh->record);
    if (shell_truth_open(sh) != 0)
        fprintf(stderr, "press-runtime: --record: no PlantTruth reader: truth columns NaN\n");
    return 0;
}

/* One row per record; no wall-clock values, so two lockstep runs give identical files. The
 * columns: PressState's fields, then force_expected_N (the cam table's force at the height,
 * PressState.force_est_N), while force_est_N is the runtime's estimate from the drive torque
 * (Eq. 7 solved for F, 0 where it is not valid); force_measured_N, ram_height_true_m and
 * bus_power_W come from the plant's truth (NaN without one); then what the runtime added to the
 * target (comp_offset_rad, fb_correction_rad: crank rad) and the stroke's BDC offset (m).
 * bus_power_W to 6 digits (1 ppm: the energies drawn from it need no more): pinned and unpinned
 * lockstep runs differ in it at 1e-12 W in the start-up cycles before homing (test_cell_cpu; the
 * other columns agree to their 9 digits there, and from the homing on everything is identical). */
void shell_record_row(shell_t *sh, const rt_record_t *r, const double *force_measured_N,
                      const double *ram_height_true_m, const double *bus_power_W)
{
    double fm = force_measured_N ? *force_measured_N : NAN;
    double ht = ram_height_true_m ? *ram_height_true_m : NAN;
    double pb = bus_power_W ? *bus_power_W : NAN;
    fprintf(sh->record,
            "%s,%llu,%.3f,%.9g,%.9g,%.9g,%.9g,%.9g,%.9g,%.9g,%.9g,%.9g,%.9g,%.9g,%.9g,%d,%lu,%.9g,"
            "%u,%d,%.9g,%.9g,%.9g,%.6g,%.9g,%.9g,%.9g\n",
            sh->o.press, (unsigned long long)r->cycle, r->time_s, r->ram_height_cmd_m,
            r->ram_height_act_m, r->ram_speed_m_s, r->crank_angle_cmd_rad, r->crank_angle_act_rad,
            r->crank_speed_cmd_rad_s, r->crank_speed_act_rad_s, r->motor_torque_ff_Nm,
            r->motor_torque_act_Nm, r->force_meas_N, r->following_error_m,
            r->following_error_motor_rad, (int)r->axis_state, r->stroke_count, r->stroke_phase,
            (unsigned)r->statusword, r->in_touch, r->force_est_N, fm, ht, pb, r->comp_offset_rad,
            r->fb_correction_rad, r->bdc_offset_m);
    sh->records_written++;
}

/* ---- publishing ---------------------------------------------------------------------------- */

static void publish_state(shell_t *sh, const rt_record_t *r)
{
    press_PressState s;
    memset(&s, 0, sizeof s);
    pdds_strlcpy(s.press_id, sh->o.press, sizeof s.press_id);
    s.cycle = r->cycle;
    s.time_s = r->time_s;
    s.ram_height_cmd_m = r->ram_height_cmd_m;
    s.ram_height_act_m = r->ram_height_act_m;
    s.ram_speed_cmd_m_s = r->ram_speed_m_s;
    s.crank_angle_cmd_rad = r->crank_angle_cmd_rad;
    s.crank_angle_act_rad = r->crank_angle_act_rad;
    s.crank_speed_cmd_rad_s = r->crank_speed_cmd_rad_s;
    s.crank_speed_act_rad_s = r->crank_speed_act_rad_s;
    s.motor_torque_ff_Nm = r->motor_torque_ff_Nm;
    s.motor_torque_act_Nm = r->motor_torque_act_Nm;
    s.force_est_N = r->force_est_N;
    s.following_error_m = r->following_error_m;
    s.following_error_motor_rad = r->following_error_motor_rad;
    s.axis_state = (press_AxisState)r->axis_state;
    s.stroke_count = (uint32_t)r->stroke_count;
    s.stroke_phase = r->stroke_phase;
    s.statusword = r->statusword;
    s.in_touch = r->in_touch != 0;
    s.force_learned_N = r->force_learned_N;
    dds_write(sh->wr_state, &s);
}

static void publish_result_kind(shell_t *sh, uint32_t kind, const rt_command_t *c, int accepted,
                                const char *reason, plc_state_t st)
{
    press_CommandResult r;
    memset(&r, 0, sizeof r);
    pdds_strlcpy(r.press_id, sh->o.press, sizeof r.press_id);
    pdds_strlcpy(r.client_id, c->client_id, sizeof r.client_id);
    r.seq = c->seq;
    r.kind = kind;
    r.accepted = accepted != 0;
    pdds_strlcpy(r.reason, reason, sizeof r.reason);
    r.axis_state = (press_AxisState)st;
    dds_write(sh->wr_result, &r);
    shell_req_trace(sh, "command-result", r.client_id, r.seq);
}

static void publish_result(shell_t *sh, const rt_command_t *c, int accepted, const char *reason,
                           plc_state_t st)
{
    uint32_t k = c->cmd == PLC_CMD_LEARN ? (uint32_t)press_CMD_LEARN
                 : (uint32_t)(c->cmd < PLC_CMD_JOG ? c->cmd : PLC_CMD_SELECT);
    publish_result_kind(sh, k, c, accepted, reason, st);
}

/* An Alarm sample for event e with the given code: key, sequence, cycle, severity. */
static void alarm_head(shell_t *sh, const rt_event_t *e, sup_alarm_t code, press_Alarm *a)
{
    memset(a, 0, sizeof *a);
    pdds_strlcpy(a->press_id, sh->o.press, sizeof a->press_id);
    a->seq = ++sh->alarm_seq;
    a->cycle = e->cycle;
    a->code = (uint32_t)code;
    int sev = sup_alarm_severity(code);
    a->severity = sev == 0 ? press_SEV_INFO : sev == 1 ? press_SEV_WARNING : press_SEV_ERROR;
}

static void publish_alarm(shell_t *sh, const rt_event_t *e)
{
    press_Alarm a;
    alarm_head(sh, e, e->alarm, &a);
    a.active = e->active != 0;
    if (e->active)
        sup_format_band(a.message, sizeof a.message, e->alarm, e->value, e->limit_lo, e->limit,
                        e->height_m);
    else
        snprintf(a.message, sizeof a.message, "%s cleared by reset", sup_alarm_name(e->alarm));
    dds_write(sh->wr_alarm, &a);
    if (!sh->o.quiet)
        fprintf(stderr, "press-runtime: alarm %u %s: %s\n", (unsigned)a.code,
                a.active ? "raised" : "cleared", a.message);
    pthread_mutex_lock(&sh->mu);
    if (e->active)
        sh->active_alarms |= 1u << (unsigned)e->alarm;
    else
        sh->active_alarms &= ~(1u << (unsigned)e->alarm);
    /* The status carries the message of every active alarm: a client that joins late gets it
     * with the status, whatever the Alarm history (64 samples, info events among them) kept. */
    if ((unsigned)e->alarm < SUP_ALARM_COUNT)
        pdds_strlcpy(sh->alarm_msg[e->alarm], e->active ? a.message : "",
                     sizeof sh->alarm_msg[e->alarm]);
    pthread_mutex_unlock(&sh->mu);
}

/* Profile hand-overs as info events (not latched alarms), with the cycle they happened in. */
static void publish_profile_event(shell_t *sh, const rt_event_t *e)
{
    press_Alarm a;
    int queued = e->kind == RT_EV_PROFILE_QUEUED;
    alarm_head(sh, e, queued ? SUP_PROFILE_QUEUED : SUP_PROFILE_ACTIVE, &a);
    a.active = false;
    if (queued)
        snprintf(a.message, sizeof a.message,
                 "profile '%s' queued at cycle %llu: it becomes active at the next TDC", e->name,
                 (unsigned long long)e->cycle);
    else
        snprintf(a.message, sizeof a.message, "profile '%s' active from cycle %llu (%.1f spm)",
                 e->name, (unsigned long long)e->cycle, e->value);
    dds_write(sh->wr_alarm, &a);
}

static void on_event(shell_t *sh, const rt_event_t *e)
{
    switch (e->kind) {
    case RT_EV_COMMAND: {
        char reason[256];
        if (e->reason == PLC_ACCEPTED)
            snprintf(reason, sizeof reason, "%s accepted", plc_cmd_name(e->command.cmd));
        else
            plc_refusal(reason, sizeof reason, e->command.cmd, e->reason, &e->view);
        publish_result(sh, &e->command, e->reason == PLC_ACCEPTED, reason, e->view.state);
        break;
    }
    case RT_EV_ALARM:
        publish_alarm(sh, e);
        break;
    case RT_EV_PROFILE_ACTIVE:
        publish_profile_event(sh, e);
        pthread_mutex_lock(&sh->mu);
        pdds_strlcpy(sh->active, e->name, sizeof sh->active);
        sh->active_spm = e->value;
        if (strcmp(sh->queued, e->name) == 0)
            sh->queued[0] = '\0';
        sh->plist_dirty = 1; /* ProfileList names the active profile */
        pthread_mutex_unlock(&sh->mu);
        write_active(sh, e->name);
        if (!sh->o.quiet)
            fprintf(stderr, "press-runtime: profile '%s' active (cycle %llu)\n", e->name,
                    (unsigned long long)e->cycle);
        break;
    case RT_EV_PROFILE_QUEUED:
        publish_profile_event(sh, e);
        pthread_mutex_lock(&sh->mu);
        pdds_strlcpy(sh->queued, e->name, sizeof sh->queued);
        pthread_mutex_unlock(&sh->mu);
        break;
    }
}

/* ---- clients ------------------------------------------------------------------------------- */

/* The stored names, comma-separated; when they do not all fit, the last whole names that fit
 * are followed by ",..." (the complete list is on ProfileList). */
static void stored_list(const shell_t *sh, char *buf, size_t n)
{
    buf[0] = '\0';
    size_t k = 0, more = 4; /* room kept for ",..." */
    for (int i = 0; i < sh->n_profiles; i++) {
        size_t need = strlen(sh->profiles[i].name) + (i ? 1 : 0);
        size_t room = i + 1 == sh->n_profiles ? n - k : (n - k > more ? n - k - more : 0);
        if (need + 1 > room) {
            snprintf(buf + k, n - k, "%s...", k ? "," : "");
            return;
        }
        k += (size_t)snprintf(buf + k, n - k, "%s%s", i ? "," : "", sh->profiles[i].name);
    }
}

void shell_nrt_command(shell_t *sh, const press_PressCommand *pc)
{
    rt_command_t c;
    memset(&c, 0, sizeof c);
    c.seq = pc->seq;
    pdds_strlcpy(c.client_id, pc->client_id, sizeof c.client_id);
    c.count = pc->count;
    c.continuous = pc->continuous;
    char reason[256];
    plc_state_t st = (plc_state_t)atomic_load(&sh->last_axis);
    if (pc->kind > (uint32_t)press_CMD_LEARN) {
        snprintf(reason, sizeof reason, "unknown command kind %u (known: 0 to %d)",
                 (unsigned)pc->kind, (int)press_CMD_LEARN);
        publish_result_kind(sh, pc->kind, &c, 0, reason, st);
        return;
    }
    if (pc->kind == press_CMD_DELETE) {
        char name[CAM_NAME_LEN];
        pdds_strlcpy(name, pc->name, sizeof name);
        int ok = shell_req_delete(sh, name, reason, sizeof reason);
        publish_result_kind(sh, press_CMD_DELETE, &c, ok == 0, reason, st);
        return;
    }
    if (pc->kind == press_CMD_RESET_STATS) {
        /* Not for the axis: the cycle clears its statistics after its next frame. */
        atomic_store(&sh->stats->reset_requested, 1);
        publish_result_kind(sh, press_CMD_RESET_STATS, &c, 1,
                            "reset-stats accepted: the cycle's timing statistics (latency, "
                            "compute, exchange, overruns) restart from its next cycle",
                            st);
        return;
    }
    if (pc->kind == press_CMD_LEARN) {
        /* The learned forming force: on, off or reset, in the cycle (learn.h). */
        static const char *const ops[3] = {"off", "on", "reset"};
        c.cmd = PLC_CMD_LEARN;
        c.count = 3;
        for (uint32_t i = 0; i < 3; i++)
            if (strncmp(pc->name, ops[i], sizeof pc->name) == 0)
                c.count = i;
        if (c.count == 3) {
            snprintf(reason, sizeof reason, "learn refused: '%.64s' is not on, off or reset",
                     pc->name);
            publish_result(sh, &c, 0, reason, st);
            return;
        }
    } else {
        c.cmd = (plc_cmd_t)pc->kind;
    }
    if (c.cmd == PLC_CMD_START && !pc->continuous && pc->count > START_COUNT_MAX) {
        snprintf(reason, sizeof reason, "start refused: count %u exceeds %u strokes",
                 (unsigned)pc->count, START_COUNT_MAX);
        publish_result(sh, &c, 0, reason, st);
        return;
    }
    if (c.cmd == PLC_CMD_SELECT) {
        char name[CAM_NAME_LEN], why[REASONS_MAX];
        pdds_strlcpy(name, pc->name, sizeof name);
        shell_profile_t *sp =
            strnlen(pc->name, sizeof pc->name) < CAM_NAME_LEN ? shell_find_profile(sh, name) : NULL;
        if (sp == NULL) {
            char list[200];
            stored_list(sh, list, sizeof list);
            snprintf(reason, sizeof reason,
                     "select refused: no stored profile '%.63s' (stored: %.140s)", name,
                     list[0] ? list : "none");
            publish_result(sh, &c, 0, reason, st);
            return;
        }
        /* Stored first (what a restart runs), then handed over; the old name is put back when
         * the hand-over fails. */
        if (store_active(sh, name, why, sizeof why) != 0) {
            snprintf(reason, sizeof reason, "select refused: %.150s; '%.63s' stays active", why,
                     sh->active[0] ? sh->active : "none");
            publish_result(sh, &c, 0, reason, st);
            return;
        }
        if (post_stored(sh, sp, why, sizeof why) != 0) {
            if (sh->active[0] != '\0')
                write_active(sh, sh->active);
            snprintf(reason, sizeof reason, "select refused: %.230s", why);
            publish_result(sh, &c, 0, reason, st);
            return;
        }
        snprintf(reason, sizeof reason,
                 "select accepted: '%s' becomes active at the next TDC (at once when the cam is "
                 "not running)",
                 name);
        publish_result(sh, &c, 1, reason, st);
        return;
    }
    if (rt_post_command(&sh->rt, &c) != 0) {
        snprintf(reason, sizeof reason, "%s refused: %s", plc_cmd_name(c.cmd),
                 plc_reason_text(PLC_R_QUEUE_FULL));
        publish_result(sh, &c, 0, reason, st);
    }
}

static void on_upload(shell_t *sh, const press_ProfileUpload *u)
{
    press_ProfileStatus ps;
    memset(&ps, 0, sizeof ps);
    pdds_strlcpy(ps.press_id, sh->o.press, sizeof ps.press_id);
    pdds_strlcpy(ps.name, u->name, sizeof ps.name);
    pdds_strlcpy(ps.client_id, u->client_id, sizeof ps.client_id);
    ps.seq = u->seq;
    shell_req_trace(sh, "upload-take", ps.client_id, ps.seq);
    char *reasons = calloc(1, REASONS_MAX);
    if (reasons == NULL)
        return;
    char name[CAM_NAME_LEN], why[256];
    pdds_strlcpy(name, u->name, sizeof name);
    size_t name_len = strnlen(u->name, sizeof u->name);
    size_t len = u->text != NULL ? strnlen(u->text, PROF_MAX_FILE_BYTES + 1) : 0;
    prof_figures_t fig;
    memset(&fig, 0, sizeof fig);
    if (name_len >= CAM_NAME_LEN) {
        /* Never store under a truncated name: the client would not find it again. */
        snprintf(reasons, REASONS_MAX, "profile name of %zu characters: at most %d", name_len,
                 CAM_NAME_LEN - 1);
    } else if (!name_ok(name, why, sizeof why)) {
        snprintf(reasons, REASONS_MAX, "%s", why);
    } else if (u->text == NULL || len == 0) {
        snprintf(reasons, REASONS_MAX, "%s: empty profile text", name);
    } else if (len > PROF_MAX_FILE_BYTES) {
        snprintf(reasons, REASONS_MAX, "%s: profile text larger than %d bytes", name,
                 PROF_MAX_FILE_BYTES);
    } else {
        diag_t d;
        diag_init(&d);
        char source[CAM_NAME_LEN + 16];
        snprintf(source, sizeof source, "%s", name);
        int n = accept_profile(sh, name, u->text, len, source, u->activate, &fig, &d);
        if (n != 0)
            diag_join(&d, reasons, REASONS_MAX);
        diag_fini(&d);
        ps.accepted = n == 0;
    }
    ps.reasons = reasons;
    ps.figures.cycle_time_s = fig.cycle_time_s;
    ps.figures.spm = fig.spm;
    ps.figures.crank_speed_max_rad_s = fig.crank_speed_max_rad_s;
    ps.figures.motor_speed_max_rpm = fig.motor_speed_max_rpm;
    ps.figures.motor_torque_peak_Nm = fig.motor_torque_peak_Nm;
    ps.figures.motor_torque_rms_Nm = fig.motor_torque_rms_Nm;
    ps.figures.force_peak_N = fig.force_peak_N;
    ps.figures.force_capacity_ratio = fig.force_capacity_ratio;
    dds_write(sh->wr_pstatus, &ps);
    shell_req_trace(sh, "upload-result", ps.client_id, ps.seq);
    if (name_len < CAM_NAME_LEN)
        shell_req_status_written(sh, ps.name, ps.accepted);
    if (!sh->o.quiet)
        fprintf(stderr, "press-runtime: upload '%s' from %s: %s%s%s\n", name, ps.client_id,
                ps.accepted ? "accepted" : "rejected", ps.accepted ? "" : ":\n", reasons);
    free(reasons);
}

int shell_nrt_poll(shell_t *sh)
{
    rt_record_t r;
    int n = 0;
    /* At most SHELL_POLL_RECORDS per pass, so that RuntimeStatus stays at 10 Hz when the cycle
     * makes records faster than they are published (lockstep with PressState subscribers). */
    while (n < SHELL_POLL_RECORDS && rt_pop_record(&sh->rt, &r) == 0) {
        n++;
        publish_state(sh, &r);
        if (sh->record != NULL)
            shell_truth_record(sh, &r);
        if (sh->trace != NULL)
            fprintf(sh->trace, "%llu,%llu,%d,%d,0x%04x,0x%04x\n", (unsigned long long)r.cycle,
                    (unsigned long long)r.echo, r.fresh, (int)r.axis_state, (unsigned)r.statusword,
                    (unsigned)r.controlword);
        sh->last = r;
        sh->have_last = 1;
        atomic_store_explicit(&sh->last_axis, (int)r.axis_state, memory_order_relaxed);
    }
    if (sh->record != NULL)
        shell_truth_flush(sh, 0);
    rt_profile_t *p;
    while ((p = rt_pop_retired(&sh->rt)) != NULL)
        rt_profile_free(p);
    return n;
}

void shell_nrt_requests(shell_t *sh)
{
    rt_event_t e;
    while (rt_pop_event(&sh->rt, &e) == 0)
        on_event(sh, &e);

    press_PressCommand pc;
    void *ptr = &pc;
    dds_sample_info_t si;
    /* At most a command ring's quarter per pass (the request thread then waits
     * 5 ms, shell_req.c): a flood of commands is answered at the rate the cycle takes them, and the
     * rest is overwritten in the reader's history (keep last 16) instead of burning the CPU
     * the cycle and the PressState stream need. */
    int n = 0;
    while (n < SHELL_CMDS_PER_PASS && dds_take(sh->rd_cmd, &ptr, &si, 1, 1) > 0) {
        n++;
        if (si.valid_data && strcmp(pc.press_id, sh->o.press) == 0)
            shell_req_command(sh, &pc, si.publication_handle);
    }
    sh->req_busy = n == SHELL_CMDS_PER_PASS;
    shell_req_release(sh);

    void *buf[1] = {NULL};
    /* The oldest upload is taken (from its instance) once its sender can hear the answer
     * (shell_req_upload_heard) and the ProfileStatus writer may answer it now
     * (shell_req_upload_may); until then it stays in the reader, and so do the later. */
    while ((sh->uploads_held = !shell_req_upload_may(sh)) == 0 &&
           dds_read(sh->rd_upload, buf, &si, 1, 1) > 0) {
        const press_ProfileUpload *u = buf[0];
        int go = !si.valid_data ||
                 shell_req_upload_heard(sh, si.publication_handle, u->client_id, u->seq);
        dds_instance_handle_t inst = si.instance_handle;
        dds_return_loan(sh->rd_upload, buf, 1);
        buf[0] = NULL;
        if (!go || dds_take_instance(sh->rd_upload, buf, &si, 1, 1, inst) <= 0)
            break;
        u = buf[0];
        if (si.valid_data && strcmp(u->press_id, sh->o.press) == 0)
            on_upload(sh, u);
        dds_return_loan(sh->rd_upload, buf, 1);
        buf[0] = NULL;
    }
}

void shell_timing(const shell_t *sh, char *buf, size_t n)
{
    const char *kernel = pdds_kernel_is_rt() ? "PREEMPT_RT kernel" : "kernel without PREEMPT_RT";
    double x = sh->o.lockstep_max_speed;
    if (!sh->lockstep)
        snprintf(buf, n, "realtime: %.0f Hz clocks (%s)", 1.0 / sh->rt.period_s, kernel);
    else if (x > 0.999 && x < 1.001)
        snprintf(buf, n, "lockstep paced to real time (%s)", kernel);
    else if (x > 0)
        snprintf(buf, n, "lockstep at most %.3g x real time (%s)", x, kernel);
    else
        snprintf(buf, n, "lockstep as fast as the plant answers (%s)", kernel);
}

void shell_nrt_status(shell_t *sh)
{
    shell_stats_t *st = sh->stats;
    const rt_record_t *r = &sh->last;
    press_RuntimeStatus s;
    memset(&s, 0, sizeof s);
    pdds_strlcpy(s.press_id, sh->o.press, sizeof s.press_id);
    s.cycle = r->cycle;
    s.axis_state = (press_AxisState)r->axis_state;
    pdds_strlcpy(s.drive_state, cia402_state_name(sh->have_last ? r->drive_state : CIA402_UNKNOWN),
                 sizeof s.drive_state);
    s.statusword = r->statusword;
    s.drive_error_code = r->drive_error_code;
    s.homed = r->homed != 0;
    pdds_strlcpy(s.mode, sh->lockstep ? "lockstep" : "realtime", sizeof s.mode);
    s.stroke_count = (uint32_t)r->stroke_count;
    s.strokes_remaining = (uint32_t)r->strokes_remaining;
    s.continuous = r->continuous != 0;
    pthread_mutex_lock(&sh->mu);
    pdds_strlcpy(s.active_profile, sh->active, sizeof s.active_profile);
    pdds_strlcpy(s.queued_profile, sh->queued, sizeof s.queued_profile);
    s.spm = sh->active[0] != '\0' ? sh->active_spm : 0.0;
    size_t used = 0;
    for (unsigned a = 1; a < SUP_ALARM_COUNT && s.n_alarms < 8; a++) {
        if (!(sh->active_alarms & (1u << a)))
            continue;
        s.active_alarms[s.n_alarms++] = a;
        int w = snprintf(s.alarm_messages + used, sizeof s.alarm_messages - used, "%s\n",
                         sh->alarm_msg[a][0] ? sh->alarm_msg[a] : sup_alarm_name((sup_alarm_t)a));
        if (w > 0 && (size_t)w < sizeof s.alarm_messages - used)
            used += (size_t)w;
        else
            s.alarm_messages[used] = '\0'; /* a line that does not fit is left out whole */
    }
    s.lockstep_max_speed = sh->lockstep ? sh->o.lockstep_max_speed : 0.0;
    if (sh->timing[0] == '\0')
        shell_timing(sh, sh->timing, sizeof sh->timing);
    pdds_strlcpy(s.timing, sh->timing, sizeof s.timing);
    stored_list(sh, s.stored_profiles, sizeof s.stored_profiles);
    pthread_mutex_unlock(&sh->mu);
    s.stats.cycles = atomic_load(&st->cycles);
    s.stats.overruns = (uint32_t)atomic_load(&st->overruns);
    s.stats.frames_lost = (uint32_t)r->frames_lost;
    s.stats.latency_p50_us = hist_quantile_us(&st->latency, 0.50);
    s.stats.latency_p99_us = hist_quantile_us(&st->latency, 0.99);
    s.stats.latency_max_us = hist_max_us(&st->latency);
    s.stats.compute_p50_us = hist_quantile_us(&st->compute, 0.50);
    s.stats.compute_p99_us = hist_quantile_us(&st->compute, 0.99);
    s.stats.exchange_p50_us = hist_quantile_us(&st->exchange, 0.50);
    s.stats.exchange_p99_us = hist_quantile_us(&st->exchange, 0.99);
    s.stats.latency_p999_us = hist_quantile_us(&st->latency, 0.999);
    s.stats.wakeups = hist_count(&st->latency);
    /* Later than one period: in the bins from the period's microseconds on (bin i is [i, i+1)). */
    s.stats.late_wakeups = hist_count_from(&st->latency, (int)lround(sh->rt.period_s * 1e6));
    s.learn_on = r->learn_on != 0;
    s.learn_strokes = (uint32_t)r->learn_strokes;
    s.learn_update_rms_N = r->learn_update_rms_N;
    s.diepro_armed = r->diepro_armed != 0;
    s.diepro_strokes = (uint32_t)r->diepro_strokes;
    dds_write(sh->wr_status, &s);
    if (sh->record != NULL)
        fflush(sh->record);
}

void shell_nrt_fini(shell_t *sh)
{
    if (sh->record != NULL) {
        shell_truth_close(sh);
        fclose(sh->record);
        sh->record = NULL;
    }
}
