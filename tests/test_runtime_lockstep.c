/* press-runtime against the real press-plant process in lockstep, on a DDS domain reserved with
 * pdds_domain_reserve(), driven through the client library as pressctl and press-cell drive it:
 * upload soft motion, refused start before homing, power on, home, strokes; a rejected upload and
 * a profile swap requested mid-stroke; the runtime's --record CSV is then checked row by row
 * against the two profiles' cam tables. A second test restarts the runtime on the same state
 * directory and finds the stored profiles and the active one again.
 *
 * Usage: test_runtime_lockstep BIN_DIR (where press-plant and press-runtime are). */
#include "press_test.h"

#include <errno.h>
#include <signal.h>
#include <sys/prctl.h>
#include <stdlib.h>
#include <string.h>
#include <sys/wait.h>
#include <unistd.h>

#include "client.h"
#include "press/cam.h"
#include "press/cfg.h"
#include "press/fileio.h"
#include "press/profile.h"

static const char *bin_dir = ".";

typedef struct cell {
    int domain, lock_fd;
    pid_t plant, runtime;
    char dir[256], csv[300], state[300];
    client_t cl;
    int have_client;
} cell_t;

static cell_t cell; /* one cell for the group; each test stops what it starts */
static cfg_press_t cfg;

/* The child dies with this test program (PR_SET_PDEATHSIG), also when CTest kills it. */
static pid_t spawn(char *const argv[])
{
    pid_t parent = getpid();
    pid_t pid = fork();
    if (pid == 0) {
        prctl(PR_SET_PDEATHSIG, SIGKILL);
        if (getppid() != parent)
            _exit(127);
        execv(argv[0], argv);
        _exit(127);
    }
    if (pid < 0)
        fail_msg("fork %s: %s", argv[0], strerror(errno));
    return pid;
}

/* SIGTERM, up to 5 s for a clean exit, then SIGKILL. */
static void stop(pid_t *pid)
{
    if (*pid <= 0)
        return;
    kill(*pid, SIGTERM);
    for (int i = 0; i < 500; i++) {
        if (waitpid(*pid, NULL, WNOHANG) == *pid) {
            *pid = -1;
            return;
        }
        usleep(10000);
    }
    kill(*pid, SIGKILL);
    waitpid(*pid, NULL, 0);
    *pid = -1;
}

/* The realistic plant of the config, without a blank; ideal_blank: the ideal plant (--ideal)
 * pressing the soft motion's blank (--profile). */
static void start_plant_as(cell_t *c, int ideal_blank)
{
    char dom[16], path[512], prof[512];
    snprintf(dom, sizeof dom, "%d", c->domain);
    snprintf(path, sizeof path, "%s/press-plant", bin_dir);
    snprintf(prof, sizeof prof, "%s/profiles/soft-motion.json", PRESS_SOURCE_DIR);
    char *argv[] = {path, "--domain", dom, "--mode", "lockstep", "--quiet", NULL, NULL, NULL, NULL};
    if (ideal_blank) {
        argv[6] = "--ideal";
        argv[7] = "--profile";
        argv[8] = prof;
    }
    c->plant = spawn(argv);
}

static void start_plant(cell_t *c)
{
    start_plant_as(c, 0);
}

/* press-runtime on the cell's state dir and CSV; `profile` (may be NULL) is --profile. */
static void start_runtime_with(cell_t *c, const char *profile)
{
    char dom[16], path[512];
    snprintf(dom, sizeof dom, "%d", c->domain);
    snprintf(path, sizeof path, "%s/press-runtime", bin_dir);
    /* The test asserts zero lost frames: a generous answer timeout, so that a loaded machine's
     * occasional 100+ ms delays are waited out rather than counted. */
    char *argv[] = {path,
                    "--domain",
                    dom,
                    "--mode",
                    "lockstep",
                    "--state-dir",
                    c->state,
                    "--record",
                    c->csv,
                    "--quiet",
                    "--lockstep-timeout-ms",
                    "2000",
                    NULL,
                    NULL,
                    NULL};
    if (profile != NULL) {
        argv[12] = "--profile";
        argv[13] = (char *)profile;
    }
    c->runtime = spawn(argv);
}

static void start_runtime(cell_t *c)
{
    start_runtime_with(c, NULL);
}

static char *slurp(const char *path, size_t *len)
{
    char *t = NULL, err[256];
    if (fio_read_file(path, 64u << 20, &t, len, err, sizeof err) != 0)
        fail_msg("%s", err);
    return t;
}

/* press-runtime for the ideal plant: told the press is rigid ([control] compliance_ff = 0, a
 * copy of the reference config in the cell's folder), so that it adds no wind-up or stretch that
 * the ideal plant does not have (comp.h). */
static void start_runtime_rigid(cell_t *c)
{
    char src[512], dst[300], dom[16], path[512];
    snprintf(src, sizeof src, "%s/config/press-50t.ini", PRESS_SOURCE_DIR);
    assert_true(snprintf(dst, sizeof dst, "%s/rigid.ini", c->dir) < (int)sizeof dst);
    FILE *in = fopen(src, "rb"), *out = fopen(dst, "wb");
    assert_non_null(in);
    assert_non_null(out);
    char line[1024];
    int changed = 0;
    while (fgets(line, sizeof line, in) != NULL) {
        if (strncmp(line, "compliance_ff = 1", 17) == 0) {
            line[16] = '0';
            changed = 1;
        }
        fputs(line, out);
    }
    fclose(in);
    fclose(out);
    assert_true(changed);
    snprintf(dom, sizeof dom, "%d", c->domain);
    snprintf(path, sizeof path, "%s/press-runtime", bin_dir);
    char *argv[] = {path,
                    "--domain",
                    dom,
                    "--mode",
                    "lockstep",
                    "--state-dir",
                    c->state,
                    "--record",
                    c->csv,
                    "--quiet",
                    "--lockstep-timeout-ms",
                    "2000",
                    "--config",
                    dst,
                    NULL};
    c->runtime = spawn(argv);
}

static void open_client(cell_t *c)
{
    client_config_t cc = {
        .press_id = "press-1", .domain = c->domain, .timeout_s = 15, .client_id = "test-runtime"};
    assert_int_equal(client_init(&c->cl, &cc), CLIENT_OK);
    c->have_client = 1;
    assert_int_equal(client_wait_status(&c->cl), CLIENT_OK);
}

static void close_client(cell_t *c)
{
    if (c->have_client)
        client_fini(&c->cl);
    c->have_client = 0;
}

static int group_setup(void **state)
{
    (void)state;
    diag_t d;
    diag_init(&d);
    int n = cfg_load(cfg_default_path(), &cfg, &d);
    diag_fini(&d);
    if (n != 0)
        return -1;
    memset(&cell, 0, sizeof cell);
    cell.domain = pdds_domain_reserve(1, 99, &cell.lock_fd);
    if (cell.domain < 0)
        return -1;
    snprintf(cell.dir, sizeof cell.dir, "/tmp/test-runtime-lockstep-XXXXXX");
    if (mkdtemp(cell.dir) == NULL)
        return -1;
    snprintf(cell.state, sizeof cell.state, "%s/state", cell.dir);
    snprintf(cell.csv, sizeof cell.csv, "%s/rec.csv", cell.dir);
    return 0;
}

/* Whatever a test left running (a failed assertion returns early) is stopped after it. */
static int test_teardown(void **state)
{
    (void)state;
    close_client(&cell);
    stop(&cell.runtime);
    stop(&cell.plant);
    return 0;
}

static int group_teardown(void **state)
{
    (void)state;
    close_client(&cell);
    stop(&cell.runtime);
    stop(&cell.plant);
    char cmd[600];
    snprintf(cmd, sizeof cmd, "rm -rf '%s'", cell.dir);
    if (system(cmd) != 0)
        return -1;
    close(cell.lock_fd);
    return 0;
}

/* Polls RuntimeStatus until pred holds (at most timeout_s of wall time). */
typedef int (*pred_fn)(const press_RuntimeStatus *s, const void *arg);

static int wait_status(cell_t *c, pred_fn pred, const void *arg, double timeout_s)
{
    double t_end = client_now_s() + timeout_s;
    while (client_now_s() < t_end) {
        client_poll_status(&c->cl);
        if (c->cl.n_status > 0 && pred(&c->cl.status, arg))
            return 1;
        client_sleep_ms(10);
    }
    return 0;
}

static int is_state(const press_RuntimeStatus *s, const void *arg)
{
    return s->axis_state == *(const press_AxisState *)arg;
}

static int homed_standstill(const press_RuntimeStatus *s, const void *arg)
{
    (void)arg;
    return s->homed && s->axis_state == press_AXIS_STANDSTILL;
}

static int strokes_done(const press_RuntimeStatus *s, const void *arg)
{
    return s->stroke_count >= *(const uint32_t *)arg && s->axis_state == press_AXIS_STANDSTILL &&
           s->strokes_remaining == 0;
}

static int profile_running(const press_RuntimeStatus *s, const void *arg)
{
    return strcmp(s->active_profile, (const char *)arg) == 0 &&
           s->axis_state == press_AXIS_SYNCHRONIZED_MOTION;
}

static int running_stroke(const press_RuntimeStatus *s, const void *arg)
{
    return s->stroke_count >= *(const uint32_t *)arg &&
           s->axis_state == press_AXIS_SYNCHRONIZED_MOTION;
}

static char *read_text(const char *path, size_t *len)
{
    char *text = NULL, err[256];
    if (fio_read_file(path, PROF_MAX_FILE_BYTES, &text, len, err, sizeof err) != 0)
        fail_msg("%s", err);
    return text;
}

static char *profile_path(const char *file)
{
    static char path[512];
    const char *src = getenv("PRESS_SOURCE_DIR");
    snprintf(path, sizeof path, "%s/profiles/%s", src ? src : PRESS_SOURCE_DIR, file);
    return path;
}

/* Replaces the first occurrence of a with b in a malloc'ed string. */
static char *replace(char *s, const char *a, const char *b)
{
    char *p = strstr(s, a);
    assert_non_null(p);
    size_t n = strlen(s) - strlen(a) + strlen(b) + 1;
    char *r = malloc(n);
    assert_non_null(r);
    snprintf(r, n, "%.*s%s%s", (int)(p - s), s, b, p + strlen(a));
    free(s);
    return r;
}

/* Soft motion with a slower forming segment (2.1 s instead of 1.6 s, cycle 3.5 s), the same
 * TDC speed: a swap between the two at TDC continues without a stop. */
static char *soft_motion_b(void)
{
    size_t len;
    char *t = read_text(profile_path("soft-motion.json"), &len);
    t = replace(t, "\"name\": \"soft-motion\"", "\"name\": \"soft-motion-b\"");
    t = replace(t, "\"cycle_time_s\": 3.0", "\"cycle_time_s\": 3.5");
    t = replace(t, "{\"t_s\": 2.1", "{\"t_s\": 2.6");
    t = replace(t, "{\"t_s\": 3.0", "{\"t_s\": 3.5");
    return t;
}

static void build_cam(const char *text, cam_table_t *cam)
{
    prof_figures_t fig;
    diag_t d;
    diag_init(&d);
    int n = prof_build(text, strlen(text), "test", &cfg, cam, &fig, &d);
    if (n != 0) {
        char buf[2048];
        diag_join(&d, buf, sizeof buf);
        print_error("%s\n", buf);
    }
    diag_fini(&d);
    assert_int_equal(n, 0);
}

/* The --record CSV, the columns this test reads. */
typedef struct row {
    unsigned long long cycle;
    double cmd, act, fe, ff, tq, phase;
    int state, touch;
    unsigned long strokes;
} row_t;

static row_t *read_csv(const char *path, size_t *n_rows)
{
    FILE *f = fopen(path, "r");
    assert_non_null(f);
    char line[4096];
    assert_non_null(fgets(line, sizeof line, f));
    /* Columns by name from the header (PressState's field names). */
    const char *want[] = {"cycle",
                          "ram_height_cmd_m",
                          "ram_height_act_m",
                          "following_error_m",
                          "motor_torque_ff_Nm",
                          "motor_torque_act_Nm",
                          "stroke_phase",
                          "axis_state",
                          "in_touch",
                          "stroke_count"};
    int col[10];
    for (int k = 0; k < 10; k++) {
        col[k] = -1;
        int i = 0;
        char tmp[4096];
        snprintf(tmp, sizeof tmp, "%s", line);
        for (char *tok = strtok(tmp, ",\n"); tok; tok = strtok(NULL, ",\n"), i++)
            if (strcmp(tok, want[k]) == 0)
                col[k] = i;
        assert_true(col[k] >= 0);
    }
    size_t cap = 65536, n = 0;
    row_t *rows = malloc(cap * sizeof *rows);
    while (fgets(line, sizeof line, f)) {
        if (n == cap)
            rows = realloc(rows, (cap *= 2) * sizeof *rows);
        double v[64];
        int i = 0;
        char *save = NULL;
        for (char *tok = strtok_r(line, ",\n", &save); tok && i < 64;
             tok = strtok_r(NULL, ",\n", &save), i++)
            v[i] = strtod(tok, NULL);
        row_t *r = &rows[n++];
        r->cycle = (unsigned long long)v[col[0]];
        r->cmd = v[col[1]];
        r->act = v[col[2]];
        r->fe = v[col[3]];
        r->ff = v[col[4]];
        r->tq = v[col[5]];
        r->phase = v[col[6]];
        r->state = (int)v[col[7]];
        r->touch = (int)v[col[8]];
        r->strokes = (unsigned long)v[col[9]];
    }
    fclose(f);
    *n_rows = n;
    return rows;
}

/* The profile hand-over events (info Alarm samples, code 13 queued, 14 active) of `name`. */
static int profile_event_cycle(cell_t *c, unsigned code, const char *name,
                               unsigned long long *cycle)
{
    press_Alarm a;
    void *ptr = &a;
    dds_sample_info_t si;
    static struct {
        unsigned code;
        char msg[257];
        unsigned long long cycle;
    } seen[64];
    static int n_seen;
    while (dds_take(c->cl.rd_alarm, &ptr, &si, 1, 1) > 0)
        if (si.valid_data && n_seen < 64) {
            seen[n_seen].code = a.code;
            snprintf(seen[n_seen].msg, sizeof seen[n_seen].msg, "%s", a.message);
            seen[n_seen].cycle = a.cycle;
            n_seen++;
        }
    char quoted[80];
    snprintf(quoted, sizeof quoted, "'%s'", name);
    for (int i = n_seen - 1; i >= 0; i--)
        if (seen[i].code == code && strstr(seen[i].msg, quoted) != NULL) {
            *cycle = seen[i].cycle;
            return 1;
        }
    return 0;
}

static size_t row_at(const row_t *rows, size_t n, unsigned long long cycle)
{
    for (size_t i = 0; i < n; i++)
        if (rows[i].cycle == cycle)
            return i;
    fail_msg("no row for cycle %llu", cycle);
    return 0;
}

static double cam_height(const cam_table_t *c, double phase)
{
    cam_sample_t cs;
    cam_eval(c, phase * c->cycle_time_s, &cs);
    return cs.s_m;
}

static void test_runtime_lockstep_soft_motion_swap_at_tdc_and_rejected_upload(void **state)
{
    (void)state;
    cell_t *c = &cell;
    /* The ideal plant with the profile's blank: this test is about the processes (upload,
     * rejection, the swap at TDC over DDS) and checks the tracking of the runtime's model
     * through them; the realistic plant's tracking is measured in test_runtime, and the two
     * identical runs below use the realistic plant. */
    start_plant_as(c, 1);
    start_runtime_rigid(c);
    open_client(c);
    client_upload_result_t up;
    assert_int_equal(client_upload_file(&c->cl, profile_path("soft-motion.json"), true, &up),
                     CLIENT_OK);
    press_CommandResult res;
    assert_int_equal(client_command(&c->cl, press_CMD_POWER_ON, 0, false, NULL, &res), CLIENT_OK);
    press_AxisState standstill = press_AXIS_STANDSTILL;
    assert_true(wait_status(c, is_state, &standstill, 15));
    /* Start before homing is refused, and the reason says why. */
    assert_int_equal(client_command(&c->cl, press_CMD_START, 4, false, NULL, &res), CLIENT_REFUSED);
    assert_string_equal(res.reason, "start refused: axis not homed (state Standstill, homed=no)");
    assert_int_equal(client_command(&c->cl, press_CMD_HOME, 0, false, NULL, &res), CLIENT_OK);
    assert_true(wait_status(c, homed_standstill, NULL, 20));
    /* Continuous strokes, stopped once soft-motion-b has run: the test depends only on the order
     * of events, not on how fast the lockstep simulation runs on this machine. */
    assert_int_equal(client_command(&c->cl, press_CMD_START, 0, true, NULL, &res), CLIENT_OK);

    /* In the second stroke or later: an invalid profile is rejected with its reasons and changes
     * nothing; then soft-motion-b is accepted with `activate` and queued for the next TDC. */
    uint32_t one = 1;
    assert_true(wait_status(c, running_stroke, &one, 30));
    assert_int_equal(
        client_upload_file(&c->cl, profile_path("invalid/crank-overshoot.json"), true, &up),
        CLIENT_REFUSED);
    assert_true(strlen(up.reasons) > 0);
    print_message("rejected upload: %s\n", up.reasons);
    client_sleep_ms(150); /* a fresh RuntimeStatus (10 Hz) */
    client_poll_status(&c->cl);
    assert_string_equal(c->cl.status.active_profile, "soft-motion");
    assert_string_equal(c->cl.status.queued_profile, "");
    assert_int_equal(c->cl.status.axis_state, press_AXIS_SYNCHRONIZED_MOTION);
    char *b_text = soft_motion_b();
    assert_int_equal(client_upload_text(&c->cl, "soft-motion-b", b_text, true, &up), CLIENT_OK);
    /* Once soft-motion-b runs, stop at the end of the stroke: at least one whole stroke of it. */
    assert_true(wait_status(c, profile_running, "soft-motion-b", 40));
    assert_int_equal(client_command(&c->cl, press_CMD_STOP, 0, false, NULL, &res), CLIENT_OK);
    uint32_t two = 2;
    assert_true(wait_status(c, strokes_done, &two, 40));
    uint32_t strokes = c->cl.status.stroke_count;
    assert_string_equal(c->cl.status.active_profile, "soft-motion-b");
    assert_int_equal(c->cl.status.stats.frames_lost, 0);
    assert_int_equal(c->cl.status.n_alarms, 0);
    unsigned long long q = 0, a = 0;
    for (int i = 0; i < 100 && !(profile_event_cycle(c, 13, "soft-motion-b", &q) &&
                                 profile_event_cycle(c, 14, "soft-motion-b", &a));
         i++)
        client_sleep_ms(20);
    print_message("soft-motion-b queued at cycle %llu, active at cycle %llu, stopped after %u "
                  "strokes\n",
                  q, a, strokes);
    assert_true(q > 0 && a > q);
    close_client(c);
    stop(&c->runtime); /* flushes and closes the CSV */
    stop(&c->plant);

    cam_table_t cam_a, cam_b;
    size_t len;
    char *a_text = read_text(profile_path("soft-motion.json"), &len);
    build_cam(a_text, &cam_a);
    build_cam(b_text, &cam_b);
    free(a_text);
    free(b_text);
    size_t n;
    row_t *rows = read_csv(c->csv, &n);

    /* Tracking over the synchronised motion (soft motion and its variant). */
    double fe_touch = 0, e2 = 0, t2 = 0;
    unsigned long n_touch = 0, n_sync = 0;
    for (size_t i = 0; i < n; i++) {
        if (rows[i].state != press_AXIS_SYNCHRONIZED_MOTION)
            continue;
        n_sync++;
        if (rows[i].touch) {
            n_touch++;
            fe_touch = fmax(fe_touch, fabs(rows[i].fe));
        }
        e2 += (rows[i].tq - rows[i].ff) * (rows[i].tq - rows[i].ff);
        t2 += rows[i].tq * rows[i].tq;
    }
    double ratio = sqrt(e2 / t2);
    print_message("lockstep: %zu rows, %lu synchronised, %lu in touch: touch following error max "
                  "%.3f um, torque ff error RMS ratio %.5f; queued at cycle %llu, active at %llu\n",
                  n, n_sync, n_touch, fe_touch * 1e6, ratio, q, a);
    assert_true(n_touch > 4000);
    /* The paper's prototype: < 0.025 mm in the touch segment (we aim for 0.005 mm). */
    assert_true(fe_touch < 25e-6);
    /* Torque feedforward within 5 % RMS of the drive's actual torque. */
    assert_true(ratio < 0.05);

    /* The swap: queued mid-stroke (the cam running, phase strictly inside the stroke); every
     * synchronised row up to the next TDC follows soft-motion, the row at that TDC starts a new
     * stroke at phase 0, and every synchronised row after it follows soft-motion-b. Heights are
     * compared to the tables at the row's phase within 1e-8 m (the CSV's 9 significant digits). */
    size_t iq = row_at(rows, n, q), ia = row_at(rows, n, a);
    assert_int_equal(rows[iq].state, press_AXIS_SYNCHRONIZED_MOTION);
    assert_true(rows[iq].phase > 0.0 && rows[iq].phase < 1.0);
    assert_true(rows[ia].phase == 0.0 && rows[ia].strokes == rows[ia - 1].strokes + 1);
    for (size_t i = 0; i < n; i++) {
        if (rows[i].state != press_AXIS_SYNCHRONIZED_MOTION)
            continue;
        const cam_table_t *cm = i < ia ? &cam_a : &cam_b;
        assert_near(rows[i].cmd, cam_height(cm, rows[i].phase), 1e-8);
    }
    /* soft-motion-b ran whole strokes of 3.5 s after the swap. */
    unsigned long b_rows = 0;
    for (size_t i = ia; i < n; i++)
        b_rows += rows[i].state == press_AXIS_SYNCHRONIZED_MOTION;
    assert_true(b_rows >= 3500);
    assert_int_equal(rows[n - 1].strokes, strokes);
    free(rows);
    cam_fini(&cam_a);
    cam_fini(&cam_b);
}

static void test_runtime_lockstep_restart_reloads_stored_and_active_profiles(void **state)
{
    (void)state;
    cell_t *c = &cell;
    /* Same state directory as the test before: no upload now. */
    start_plant(c);
    start_runtime(c);
    open_client(c);
    double t_end = client_now_s() + 10;
    while (client_now_s() < t_end && strcmp(c->cl.status.active_profile, "soft-motion-b") != 0) {
        client_sleep_ms(20);
        client_poll_status(&c->cl);
    }
    assert_string_equal(c->cl.status.active_profile, "soft-motion-b");
    assert_string_equal(c->cl.status.stored_profiles, "soft-motion,soft-motion-b");
    /* A name that is not a file name is rejected and nothing is stored. */
    client_upload_result_t up;
    assert_int_equal(client_upload_text(&c->cl, "../escape", "{}", true, &up), CLIENT_REFUSED);
    print_message("rejected name: %s\n", up.reasons);
    press_CommandResult res;
    assert_int_equal(client_command(&c->cl, press_CMD_SELECT, 0, false, "nope", &res),
                     CLIENT_REFUSED);
    print_message("refused select: %s\n", res.reason);
    assert_int_equal(client_command(&c->cl, press_CMD_SELECT, 0, false, "soft-motion", &res),
                     CLIENT_OK);
    t_end = client_now_s() + 10;
    while (client_now_s() < t_end && strcmp(c->cl.status.active_profile, "soft-motion") != 0) {
        client_sleep_ms(20);
        client_poll_status(&c->cl);
    }
    assert_string_equal(c->cl.status.active_profile, "soft-motion");
    close_client(c);
    stop(&c->runtime);
    stop(&c->plant);
}

/* Power on, home and `n` strokes of the active profile; waits for the end of the run. */
static void power_home_run(cell_t *c, uint32_t n)
{
    press_CommandResult res;
    assert_int_equal(client_command(&c->cl, press_CMD_POWER_ON, 0, false, NULL, &res), CLIENT_OK);
    press_AxisState standstill = press_AXIS_STANDSTILL;
    assert_true(wait_status(c, is_state, &standstill, 15));
    assert_int_equal(client_command(&c->cl, press_CMD_HOME, 0, false, NULL, &res), CLIENT_OK);
    assert_true(wait_status(c, homed_standstill, NULL, 20));
    assert_int_equal(client_command(&c->cl, press_CMD_START, n, false, NULL, &res), CLIENT_OK);
    assert_true(wait_status(c, strokes_done, &n, 30));
}

static void test_runtime_lockstep_two_runs_record_identical_csv(void **state)
{
    (void)state;
    cell_t *c = &cell;
    char *text[2];
    size_t len[2];
    for (int run = 0; run < 2; run++) {
        /* A fresh state directory, the profile preloaded with --profile (no upload). */
        assert_true(snprintf(c->state, sizeof c->state, "%s/state-run%d", c->dir, run) <
                    (int)sizeof c->state);
        assert_true(snprintf(c->csv, sizeof c->csv, "%s/run%d.csv", c->dir, run) <
                    (int)sizeof c->csv);
        start_plant(c);
        start_runtime_with(c, profile_path("soft-motion.json"));
        open_client(c);
        double t_end = client_now_s() + 10;
        while (client_now_s() < t_end && strcmp(c->cl.status.active_profile, "soft-motion") != 0) {
            client_sleep_ms(20);
            client_poll_status(&c->cl);
        }
        assert_string_equal(c->cl.status.active_profile, "soft-motion");
        /* The link to the drive is up (the drive's state is known) before the first command. */
        while (client_now_s() < t_end && strcmp(c->cl.status.drive_state, "Unknown") == 0) {
            client_sleep_ms(20);
            client_poll_status(&c->cl);
        }
        assert_string_equal(c->cl.status.drive_state, "Switch on disabled");
        power_home_run(c, 1);
        close_client(c);
        stop(&c->runtime);
        stop(&c->plant);
        text[run] = slurp(c->csv, &len[run]);
    }
    /* Nothing in a row depends on the wall clock or on when a command arrived: simulated time
     * stands still while the axis rests, so the commands take effect at the same cycles. */
    size_t lines = 0;
    for (size_t i = 0; i < len[0]; i++)
        lines += text[0][i] == '\n';
    print_message("two lockstep runs: %zu and %zu bytes, %zu lines\n", len[0], len[1], lines);
    assert_true(lines > 4000);
    if (len[0] != len[1] || memcmp(text[0], text[1], len[0]) != 0) {
        /* Keep the evidence next to the work folder (which the teardown removes). */
        char cmd[1200];
        assert_true(snprintf(cmd, sizeof cmd, "cp '%s/run0.csv' '%s/run1.csv' /tmp/ 2>/dev/null",
                             c->dir, c->dir) < (int)sizeof cmd);
        if (system(cmd) == 0)
            print_error("different recordings kept as /tmp/run0.csv and /tmp/run1.csv\n");
    }
    assert_int_equal(len[0], len[1]);
    assert_memory_equal(text[0], text[1], len[0]);
    free(text[0]);
    free(text[1]);
}

int main(int argc, char **argv)
{
    if (argc > 1)
        bin_dir = argv[1];
    const struct CMUnitTest tests[] = {
        cmocka_unit_test_teardown(test_runtime_lockstep_soft_motion_swap_at_tdc_and_rejected_upload,
                                  test_teardown),
        cmocka_unit_test_teardown(test_runtime_lockstep_restart_reloads_stored_and_active_profiles,
                                  test_teardown),
        cmocka_unit_test_teardown(test_runtime_lockstep_two_runs_record_identical_csv,
                                  test_teardown),
    };
    return cmocka_run_group_tests(tests, group_setup, group_teardown);
}
