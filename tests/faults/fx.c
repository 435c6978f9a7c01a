/* fx: harness of the cell-level fault tests (see fx.h). */
#include "fx.h"

#include <errno.h>
#include <fcntl.h>
#include <math.h>
#include <setjmp.h>
#include <signal.h>
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/prctl.h>
#include <sys/resource.h>
#include <sys/stat.h>
#include <sys/wait.h>
#include <time.h>
#include <unistd.h>

#include "press/diag.h"

#define FX_MAX_PROCS 16

/* The only file-scope state: the children, for the exit and signal handlers. */
static struct {
    pid_t pid;
    int reaped;
} g_procs[FX_MAX_PROCS];
static int g_nprocs;

static void kill_all(void)
{
    for (int i = 0; i < g_nprocs; i++)
        if (!g_procs[i].reaped)
            kill(g_procs[i].pid, SIGTERM);
    for (int k = 0; k < 30; k++) {
        int left = 0;
        for (int i = 0; i < g_nprocs; i++)
            if (!g_procs[i].reaped) {
                if (waitpid(g_procs[i].pid, NULL, WNOHANG) == g_procs[i].pid)
                    g_procs[i].reaped = 1;
                else
                    left++;
            }
        if (left == 0)
            return;
        struct timespec t = {0, 50000000L};
        nanosleep(&t, NULL);
    }
    for (int i = 0; i < g_nprocs; i++)
        if (!g_procs[i].reaped) {
            kill(g_procs[i].pid, SIGKILL);
            waitpid(g_procs[i].pid, NULL, 0);
            g_procs[i].reaped = 1;
        }
}

static void on_signal(int sig)
{
    for (int i = 0; i < g_nprocs; i++)
        if (!g_procs[i].reaped)
            kill(g_procs[i].pid, SIGKILL);
    _exit(128 + sig);
}

static void mark_reaped(pid_t pid)
{
    for (int i = 0; i < g_nprocs; i++)
        if (g_procs[i].pid == pid)
            g_procs[i].reaped = 1;
}

double fx_now_s(void)
{
    return client_now_s();
}

void fx_sleep_ms(int ms)
{
    client_sleep_ms(ms);
}

const char *fx_path(fx_t *fx, const char *name, char *buf, size_t n)
{
    snprintf(buf, n, "%s/%s", fx->work, name);
    return buf;
}

void fx_fail(fx_t *fx, const char *fmt, ...)
{
    va_list ap;
    va_start(ap, fmt);
    fprintf(stderr, "FAIL [%s]: ", fx->scenario);
    vfprintf(stderr, fmt, ap);
    fprintf(stderr, "\n  (logs in %s)\n", fx->work);
    va_end(ap);
    fflush(stderr);
    fx_print_alarms(fx);
    if (!fx->injected && fx->retry_jmp != NULL && fx->attempt + 1 < FX_ATTEMPTS) {
        fprintf(stderr,
                "RETRY [%s]: the set-up failed before the fault was injected (attempt %d "
                "of %d)\n",
                fx->scenario, fx->attempt + 1, FX_ATTEMPTS);
        siglongjmp(*(sigjmp_buf *)fx->retry_jmp, 1);
    }
    exit(1);
}

void fx_defer(fx_t *fx, bool ok, const char *fmt, ...)
{
    if (ok)
        return;
    char msg[512];
    va_list ap;
    va_start(ap, fmt);
    vsnprintf(msg, sizeof msg, fmt, ap);
    va_end(ap);
    fprintf(stderr, "FAIL (the scenario goes on) [%s]: %s\n", fx->scenario, msg);
    size_t k = strlen(fx->deferred);
    snprintf(fx->deferred + k, sizeof fx->deferred - k, "%s%s", k ? "; " : "", msg);
    fx->n_deferred++;
}

void fx_deferred(fx_t *fx)
{
    if (fx->n_deferred > 0) {
        fx->injected = true; /* a result, not a set-up problem: no retry */
        fx_fail(fx, "%d check(s) failed: %s", fx->n_deferred, fx->deferred);
    }
}

void fx_restart(fx_t *fx)
{
    kill_all();
    if (fx->cl_open)
        client_fini(&fx->cl);
    fx->cl_open = false;
    fx->plant = fx->runtime = -1;
    fx->injected = false;
    fx->n_deferred = 0;
    fx->deferred[0] = '\0';
    fx->attempt++;
    fx_sleep_ms(200); /* the dead processes' last samples */
    atomic_store(&fx->in.n, 0);
    atomic_store(&fx->truth.n, 0);
    atomic_store(&fx->state.n, 0);
    atomic_store(&fx->alarm.n, 0);
    atomic_store(&fx->result.n, 0);
    char buf[3000];
    snprintf(buf, sizeof buf, "rm -rf '%s-attempt%d' && mv '%s' '%s-attempt%d' && mkdir -p '%s'",
             fx->work, fx->attempt, fx->work, fx->work, fx->attempt, fx->work);
    if (system(buf) != 0)
        fprintf(stderr, "fx_restart: %s failed\n", buf);
}

/* ---- processes ----------------------------------------------------------------------------- */

pid_t fx_spawn(fx_t *fx, const char *log, const char *prog, const char *const *args)
{
    char path[1024], logp[1024], dom[16];
    snprintf(path, sizeof path, "%s/%s", fx->bin, prog);
    snprintf(logp, sizeof logp, "%s/%s.log", fx->work, log);
    snprintf(dom, sizeof dom, "%d", fx->domain);
    const char *argv[64];
    int n = 0;
    argv[n++] = path;
    for (int i = 0; args != NULL && args[i] != NULL && n < 60; i++)
        argv[n++] = args[i];
    argv[n++] = "--domain";
    argv[n++] = dom;
    argv[n] = NULL;
    FX_CHECK(fx, g_nprocs < FX_MAX_PROCS, "too many processes");
    fflush(NULL);
    pid_t pid = fork();
    FX_CHECK(fx, pid >= 0, "fork: %s", strerror(errno));
    if (pid == 0) {
        prctl(PR_SET_PDEATHSIG, SIGKILL);
        /* Ahead of the builds and tests that share the machine (best effort: needs root), so
         * that a scheduling stall does not pass for a fault. Not a realtime priority: Cyclone's
         * receive thread must not get one (../shared/notes/cyclonedds-0.10.2.md). */
        (void)setpriority(PRIO_PROCESS, 0, -10);
        int fd = open(logp, O_WRONLY | O_CREAT | O_APPEND, 0644);
        if (fd >= 0) {
            dup2(fd, 1);
            dup2(fd, 2);
            close(fd);
        }
        close(fx->domain_fd);
        execv(path, (char *const *)argv);
        fprintf(stderr, "exec %s: %s\n", path, strerror(errno));
        _exit(127);
    }
    g_procs[g_nprocs].pid = pid;
    g_procs[g_nprocs].reaped = 0;
    g_nprocs++;
    printf("started %s (pid %d):", prog, (int)pid);
    for (int i = 1; i < n; i++)
        printf(" %s", argv[i]);
    printf("\n");
    return pid;
}

bool fx_alive(pid_t pid)
{
    int st;
    pid_t r = waitpid(pid, &st, WNOHANG);
    if (r == pid) {
        mark_reaped(pid);
        return false;
    }
    return r == 0;
}

void fx_kill(fx_t *fx, pid_t pid)
{
    (void)fx;
    kill(pid, SIGKILL);
    waitpid(pid, NULL, 0);
    mark_reaped(pid);
}

int fx_stop(fx_t *fx, pid_t pid)
{
    (void)fx;
    kill(pid, SIGTERM);
    int st = 0;
    for (int k = 0; k < 100; k++) {
        pid_t r = waitpid(pid, &st, WNOHANG);
        if (r == pid) {
            mark_reaped(pid);
            return WIFEXITED(st) ? WEXITSTATUS(st) : 128 + WTERMSIG(st);
        }
        fx_sleep_ms(50);
    }
    kill(pid, SIGKILL);
    waitpid(pid, &st, 0);
    mark_reaped(pid);
    return 128 + SIGKILL;
}

/* ---- observer ------------------------------------------------------------------------------ */

static void log_init(fx_log_t *l, size_t size)
{
    l->size = size;
    l->v = calloc(FX_LOG_CAP, size);
    atomic_store(&l->n, 0);
}

/* A reader with the topic's QoS but a deep history, so that the observer thread loses nothing
 * between two passes. */
static dds_entity_t deep_reader(fx_t *fx, pdds_topic_t t, int depth)
{
    dds_entity_t rd = pdds_reader_depth(fx->pp, t, depth);
    FX_CHECK(fx, rd > 0, "observer reader %s: %s", pdds_topic_name(t), dds_strretcode(rd));
    return rd;
}

/* Takes every waiting sample of a fixed-size topic into its log. */
static void drain(dds_entity_t rd, fx_log_t *l)
{
    enum { BATCH = 64 };
    static _Thread_local unsigned char buf[BATCH * 512];
    void *ptrs[BATCH];
    dds_sample_info_t si[BATCH];
    if (l->size > 512)
        abort();
    for (;;) {
        for (int i = 0; i < BATCH; i++)
            ptrs[i] = buf + (size_t)i * l->size;
        int n = dds_take(rd, ptrs, si, BATCH, BATCH);
        if (n <= 0)
            return;
        size_t k = atomic_load_explicit(&l->n, memory_order_relaxed);
        for (int i = 0; i < n && k < FX_LOG_CAP; i++)
            if (si[i].valid_data)
                memcpy((unsigned char *)l->v + k++ * l->size, ptrs[i], l->size);
        atomic_store_explicit(&l->n, k, memory_order_release);
    }
}

static void *observer(void *arg)
{
    fx_t *fx = arg;
    while (!atomic_load(&fx->stop)) {
        if (atomic_load(&fx->process_data)) {
            drain(fx->rd_in, &fx->in);
            drain(fx->rd_truth, &fx->truth);
        }
        drain(fx->rd_state, &fx->state);
        drain(fx->rd_alarm, &fx->alarm);
        drain(fx->rd_result, &fx->result);
        struct timespec t = {0, 500000L};
        nanosleep(&t, NULL);
    }
    return NULL;
}

void fx_init(fx_t *fx, const char *scenario, const char *bin, const char *src, const char *work)
{
    memset(fx, 0, sizeof *fx);
    fx->bin = bin;
    fx->src = src;
    fx->work = work;
    fx->plant = fx->runtime = -1;
    snprintf(fx->scenario, sizeof fx->scenario, "%s", scenario);
    setvbuf(stdout, NULL, _IOLBF, 0);
    atexit(kill_all);
    struct sigaction sa;
    memset(&sa, 0, sizeof sa);
    sa.sa_handler = on_signal;
    sigaction(SIGINT, &sa, NULL);
    sigaction(SIGTERM, &sa, NULL);
    sigaction(SIGHUP, &sa, NULL);

    fx->domain = pdds_domain_reserve(1, 99, &fx->domain_fd);
    if (fx->domain < 0) {
        fprintf(stderr, "FAIL [%s]: no free DDS domain id in [1, 99]\n", scenario);
        exit(2);
    }
    char buf[1024];
    snprintf(buf, sizeof buf, "%d", fx->domain);
    setenv("PRESS_DOMAIN", buf, 1);
    snprintf(buf, sizeof buf, "%s/config/cyclonedds-local.xml", src);
    setenv("PRESS_DDS_CONFIG", buf, 1);
    snprintf(buf, sizeof buf, "rm -rf '%s' && mkdir -p '%s'", work, work);
    if (system(buf) != 0) {
        fprintf(stderr, "FAIL [%s]: cannot create %s\n", scenario, work);
        exit(2);
    }
    snprintf(buf, sizeof buf, "%s/config/press-50t.ini", src);
    diag_t d;
    diag_init(&d);
    int bad = cfg_load(buf, &fx->cfg, &d);
    diag_fini(&d);
    FX_CHECK(fx, bad == 0, "%s: cannot load the press config", buf);

    fx->pp = pdds_participant(fx->domain);
    FX_CHECK(fx, fx->pp > 0, "observer participant: %s", dds_strretcode(fx->pp));
    fx->rd_state = deep_reader(fx, PDDS_PRESS_STATE, 4096);
    fx->rd_alarm = deep_reader(fx, PDDS_ALARM, 256);
    fx->rd_result = deep_reader(fx, PDDS_COMMAND_RESULT, 4096);
    fx->wr_ctl = pdds_writer(fx->pp, PDDS_PLANT_CONTROL);
    fx->wr_cmd = pdds_writer(fx->pp, PDDS_PRESS_COMMAND);
    fx->wr_upload = pdds_writer(fx->pp, PDDS_PROFILE_UPLOAD);
    FX_CHECK(fx, fx->wr_ctl > 0 && fx->wr_cmd > 0 && fx->wr_upload > 0, "observer writers");
    log_init(&fx->in, sizeof(press_DriveInputs));
    log_init(&fx->truth, sizeof(press_PlantTruth));
    log_init(&fx->state, sizeof(press_PressState));
    log_init(&fx->alarm, sizeof(press_Alarm));
    log_init(&fx->result, sizeof(press_CommandResult));
    FX_CHECK(fx, fx->in.v && fx->truth.v && fx->state.v && fx->alarm.v && fx->result.v,
             "out of memory");
    FX_CHECK(fx, pthread_create(&fx->thread, NULL, observer, fx) == 0, "observer thread");
    printf("[%s] domain %d, work %s\n", scenario, fx->domain, work);
}

void fx_observe_process_data(fx_t *fx)
{
    if (atomic_load(&fx->process_data))
        return;
    fx->rd_in = deep_reader(fx, PDDS_DRIVE_INPUTS, 4096);
    fx->rd_truth = deep_reader(fx, PDDS_PLANT_TRUTH, 4096);
    FX_CHECK(fx,
             pdds_wait_matched_reader(fx->rd_in, 1, 5000) == 0 &&
                 pdds_wait_matched_reader(fx->rd_truth, 1, 5000) == 0,
             "the observer's process-data readers did not match the plant and runtime");
    atomic_store(&fx->process_data, 1);
}

void fx_fini(fx_t *fx)
{
    kill_all();
    if (fx->cl_open)
        client_fini(&fx->cl);
    fx->cl_open = false;
    atomic_store(&fx->stop, 1);
    pthread_join(fx->thread, NULL);
    dds_delete(fx->pp);
    free(fx->in.v);
    free(fx->truth.v);
    free(fx->state.v);
    free(fx->alarm.v);
    free(fx->result.v);
    close(fx->domain_fd);
}

/* ---- realtime thresholds ------------------------------------------------------------------- */

#define FX_RT_WATCHDOG_CYCLES 50u /* = CELL_RT_WATCHDOG_CYCLES (cli/press_cell.c) */
#define FX_RT_PD_LOSS_CYCLES  60u /* = CELL_RT_PD_LOSS_CYCLES */

void fx_rt_limits(fx_t *fx, fx_rt_limits_t *l)
{
    int v = 0;
    FILE *f = fopen("/sys/kernel/realtime", "r");
    if (f != NULL) {
        if (fscanf(f, "%d", &v) != 1)
            v = 0;
        fclose(f);
    }
    l->widened = v != 1;
    l->watchdog_cycles =
        l->widened ? FX_RT_WATCHDOG_CYCLES : (unsigned)fx->cfg.runtime.watchdog_cycles;
    l->pd_loss_cycles = l->widened ? FX_RT_PD_LOSS_CYCLES : (unsigned)fx->cfg.drive.pd_loss_cycles;
    snprintf(l->watchdog_arg, sizeof l->watchdog_arg, "%u", l->watchdog_cycles);
    snprintf(l->pd_loss_arg, sizeof l->pd_loss_arg, "%u", l->pd_loss_cycles);
    printf("  realtime thresholds: runtime watchdog %u cycles, drive process-data loss %u cycles "
           "(%s)\n",
           l->watchdog_cycles, l->pd_loss_cycles,
           l->widened ? "widened as press-cell does: the kernel is not PREEMPT_RT"
                      : "the config's: PREEMPT_RT kernel");
}

/* ---- client -------------------------------------------------------------------------------- */

void fx_client(fx_t *fx, double timeout_s)
{
    if (fx->cl_open)
        client_fini(&fx->cl);
    client_config_t cc = {.press_id = "press-1",
                          .domain = fx->domain,
                          .timeout_s = timeout_s,
                          .client_id = "fault-test"};
    FX_CHECK(fx, client_init(&fx->cl, &cc) == CLIENT_OK, "client_init");
    fx->cl_open = true;
    FX_CHECK(fx, client_wait_status(&fx->cl) == CLIENT_OK, "no RuntimeStatus from press-runtime");
}

void fx_cmd(fx_t *fx, press_CommandKind k, uint32_t count, bool continuous, const char *name,
            bool want_accept, press_CommandResult *res)
{
    press_CommandResult r;
    memset(&r, 0, sizeof r);
    client_rc_t rc = client_command(&fx->cl, k, count, continuous, name, &r);
    printf("  cmd %s -> %s: %s\n", client_command_str(k), client_rc_str(rc), r.reason);
    FX_CHECK(fx, rc == CLIENT_OK || rc == CLIENT_REFUSED, "cmd %s: %s", client_command_str(k),
             client_rc_str(rc));
    FX_CHECK(fx, (rc == CLIENT_OK) == want_accept, "cmd %s %s, expected %s: %s",
             client_command_str(k), rc == CLIENT_OK ? "accepted" : "refused",
             want_accept ? "accepted" : "refused", r.reason);
    if (res != NULL)
        *res = r;
}

void fx_upload(fx_t *fx, const char *rel_path, bool activate)
{
    char path[1024];
    snprintf(path, sizeof path, "%s/%s", fx->src, rel_path);
    static client_upload_result_t r;
    client_rc_t rc = client_upload_file(&fx->cl, path, activate, &r);
    printf("  upload %s -> %s\n", rel_path, client_rc_str(rc));
    FX_CHECK(fx, rc == CLIENT_OK, "upload %s: %s: %s", rel_path, client_rc_str(rc), r.reasons);
}

const press_RuntimeStatus *fx_wait_status(fx_t *fx, fx_status_pred_t pred, const void *arg,
                                          double timeout_s, const char *what)
{
    double t_end = fx_now_s() + timeout_s;
    for (;;) {
        client_poll_status(&fx->cl);
        if (fx->cl.n_status > 0 && pred(&fx->cl.status, arg))
            return &fx->cl.status;
        if (fx_now_s() > t_end)
            fx_fail(fx,
                    "timeout (%.1f s) waiting for %s; last status: axis %s, drive %s, "
                    "homed %d, strokes %lu, alarms %u",
                    timeout_s, what, client_axis_state_str(fx->cl.status.axis_state),
                    fx->cl.status.drive_state, fx->cl.status.homed,
                    (unsigned long)fx->cl.status.stroke_count, fx->cl.status.n_alarms);
        fx_sleep_ms(10);
    }
}

typedef struct axis_want {
    press_AxisState st;
    int homed;
} axis_want_t;

static bool axis_is(const press_RuntimeStatus *s, const void *arg)
{
    const axis_want_t *w = arg;
    return s->axis_state == w->st && (w->homed < 0 || (int)s->homed == w->homed);
}

void fx_wait_axis(fx_t *fx, press_AxisState st, int homed, double timeout_s)
{
    axis_want_t w = {st, homed};
    char what[96];
    snprintf(what, sizeof what, "axis %s%s", client_axis_state_str(st),
             homed < 0 ? ""
             : homed   ? " and homed"
                       : " and not homed");
    fx_wait_status(fx, axis_is, &w, timeout_s, what);
}

void fx_power_home(fx_t *fx)
{
    fx_cmd(fx, press_CMD_POWER_ON, 0, false, NULL, true, NULL);
    fx_wait_axis(fx, press_AXIS_STANDSTILL, -1, 10.0);
    fx_cmd(fx, press_CMD_HOME, 0, false, NULL, true, NULL);
    fx_wait_axis(fx, press_AXIS_STANDSTILL, 1, 20.0);
}

const press_PressState *fx_last_state(fx_t *fx)
{
    size_t n = fx_n(&fx->state);
    return n > 0 ? FX_AT(&fx->state, press_PressState, n - 1) : NULL;
}

const press_PressState *fx_wait_press_state(fx_t *fx, fx_state_pred_t pred, const void *arg,
                                            double timeout_s, const char *what)
{
    double t_end = fx_now_s() + timeout_s;
    size_t seen = fx_n(&fx->state);
    for (;;) {
        size_t n = fx_n(&fx->state);
        for (; seen < n; seen++) {
            const press_PressState *s = FX_AT(&fx->state, press_PressState, seen);
            if (pred(s, arg))
                return s;
        }
        if (fx_now_s() > t_end)
            fx_fail(fx, "timeout (%.1f s) waiting for PressState: %s", timeout_s, what);
        fx_sleep_ms(1);
    }
}

long fx_find_alarm(fx_t *fx, uint32_t code, size_t from)
{
    size_t n = fx_n(&fx->alarm);
    for (size_t i = from; i < n; i++) {
        const press_Alarm *a = FX_AT(&fx->alarm, press_Alarm, i);
        if (a->active && a->code == code)
            return (long)i;
    }
    return -1;
}

const press_Alarm *fx_wait_alarm(fx_t *fx, uint32_t code, size_t from, double timeout_s)
{
    double t_end = fx_now_s() + timeout_s;
    for (;;) {
        long i = fx_find_alarm(fx, code, from);
        if (i >= 0) {
            const press_Alarm *a = FX_AT(&fx->alarm, press_Alarm, i);
            printf("  alarm %u at cycle %llu: %s\n", (unsigned)a->code,
                   (unsigned long long)a->cycle, a->message);
            return a;
        }
        if (fx_now_s() > t_end)
            fx_fail(fx, "timeout (%.1f s) waiting for alarm code %u", timeout_s, (unsigned)code);
        fx_sleep_ms(5);
    }
}

void fx_print_alarms(fx_t *fx)
{
    size_t n = fx_n(&fx->alarm);
    for (size_t i = 0; i < n; i++) {
        const press_Alarm *a = FX_AT(&fx->alarm, press_Alarm, i);
        fprintf(stderr, "  alarm log: seq %u cycle %llu code %u %s: %s\n", (unsigned)a->seq,
                (unsigned long long)a->cycle, (unsigned)a->code, a->active ? "raised" : "cleared",
                a->message);
    }
}

press_PlantControl fx_plant_control_none(void)
{
    press_PlantControl c;
    memset(&c, 0, sizeof c);
    pdds_strlcpy(c.press_id, "press-1", sizeof c.press_id);
    c.force_scale = 1.0;
    return c;
}

void fx_plant_control(fx_t *fx, const press_PlantControl *c)
{
    press_PlantControl s = *c;
    s.seq = ++fx->ctl_seq;
    dds_return_t rc = dds_write(fx->wr_ctl, &s);
    FX_CHECK(fx, rc == 0, "PlantControl write: %s", dds_strretcode(rc));
}

/* ---- the runtime's record ------------------------------------------------------------------ */

static int col(char **names, int n, const char *want)
{
    for (int i = 0; i < n; i++)
        if (strcmp(names[i], want) == 0)
            return i;
    return -1;
}

void fx_record_load(fx_t *fx, const char *path, fx_record_t *r)
{
    memset(r, 0, sizeof *r);
    FILE *f = fopen(path, "r");
    FX_CHECK(fx, f != NULL, "%s: %s", path, strerror(errno));
    char *line = NULL;
    size_t cap = 0;
    ssize_t len = getline(&line, &cap, f);
    FX_CHECK(fx, len > 0, "%s: no header", path);
    char *names[64];
    int nc = 0;
    line[strcspn(line, "\r\n")] = '\0';
    for (char *t = strtok(line, ","); t != NULL && nc < 64; t = strtok(NULL, ","))
        names[nc++] = strdup(t);
    const char *want[] = {"cycle",
                          "ram_height_cmd_m",
                          "ram_height_act_m",
                          "crank_angle_cmd_rad",
                          "crank_angle_act_rad",
                          "crank_speed_cmd_rad_s",
                          "crank_speed_act_rad_s",
                          "following_error_m",
                          "stroke_phase",
                          "axis_state",
                          "in_touch",
                          "stroke_count",
                          "statusword"};
    enum { NW = sizeof want / sizeof want[0] };
    int ci[NW];
    for (int i = 0; i < NW; i++) {
        ci[i] = col(names, nc, want[i]);
        FX_CHECK(fx, ci[i] >= 0, "%s: no column %s", path, want[i]);
    }
    size_t capn = 1 << 16;
#define FX_ALLOC(p) (p) = realloc((p), capn * sizeof *(p))
    for (;;) {
        len = getline(&line, &cap, f);
        if (len <= 0)
            break;
        if (line[len - 1] != '\n')
            break; /* a torn last row (flushed mid-line) */
        if (r->n == 0 || r->n == capn) {
            if (r->n == capn)
                capn *= 2;
            FX_ALLOC(r->cycle);
            FX_ALLOC(r->ram_cmd);
            FX_ALLOC(r->ram_act);
            FX_ALLOC(r->crank_cmd);
            FX_ALLOC(r->crank_act);
            FX_ALLOC(r->w_cmd);
            FX_ALLOC(r->w_act);
            FX_ALLOC(r->fe_m);
            FX_ALLOC(r->phase);
            FX_ALLOC(r->axis);
            FX_ALLOC(r->in_touch);
            FX_ALLOC(r->strokes);
            FX_ALLOC(r->statusword);
        }
        char *fld[64];
        int k = 0;
        for (char *p = line, *t; k < 64 && (t = strsep(&p, ",\n")) != NULL;)
            fld[k++] = t;
        if (k < nc)
            continue;
        size_t i = r->n++;
        r->cycle[i] = strtoull(fld[ci[0]], NULL, 10);
        r->ram_cmd[i] = strtod(fld[ci[1]], NULL);
        r->ram_act[i] = strtod(fld[ci[2]], NULL);
        r->crank_cmd[i] = strtod(fld[ci[3]], NULL);
        r->crank_act[i] = strtod(fld[ci[4]], NULL);
        r->w_cmd[i] = strtod(fld[ci[5]], NULL);
        r->w_act[i] = strtod(fld[ci[6]], NULL);
        r->fe_m[i] = strtod(fld[ci[7]], NULL);
        r->phase[i] = strtod(fld[ci[8]], NULL);
        r->axis[i] = atoi(fld[ci[9]]);
        r->in_touch[i] = atoi(fld[ci[10]]);
        r->strokes[i] = strtoul(fld[ci[11]], NULL, 10);
        r->statusword[i] = (unsigned)strtoul(fld[ci[12]], NULL, 10);
    }
#undef FX_ALLOC
    for (int i = 0; i < nc; i++)
        free(names[i]);
    free(line);
    fclose(f);
    printf("  record %s: %zu rows\n", path, r->n);
}

void fx_record_free(fx_record_t *r)
{
    free(r->cycle);
    free(r->ram_cmd);
    free(r->ram_act);
    free(r->crank_cmd);
    free(r->crank_act);
    free(r->w_cmd);
    free(r->w_act);
    free(r->fe_m);
    free(r->phase);
    free(r->axis);
    free(r->in_touch);
    free(r->strokes);
    free(r->statusword);
    memset(r, 0, sizeof *r);
}

long fx_record_find(const fx_record_t *r, unsigned long long cycle)
{
    for (size_t i = 0; i < r->n; i++)
        if (r->cycle[i] == cycle)
            return (long)i;
    return -1;
}

/* ---- CiA 402 decode ------------------------------------------------------------------------ */

bool fx_sw_fault_reaction(unsigned sw)
{
    return (sw & 0x4Fu) == 0x0Fu;
}

bool fx_sw_fault(unsigned sw)
{
    return (sw & 0x4Fu) == 0x08u;
}

bool fx_sw_operation_enabled(unsigned sw)
{
    return (sw & 0x6Fu) == 0x27u;
}
