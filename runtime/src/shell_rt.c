/* press-runtime's realtime thread: the clock (realtime mode) or the plant's answers (lockstep)
 * pace rt_cycle(); the only DDS calls are a best-effort write of DriveOutputs and a non-blocking
 * take of DriveInputs (in lockstep also the wait for the answer, which is the pacing). */
#include <errno.h>
#include <pthread.h>
#include <sched.h>
#include <string.h>
#include <time.h>

#include "shell__internal.h"

#define PREFAULT_STACK_BYTES (256 * 1024)
#define LINKUP_RESEND_NS     20000000LL /* lockstep, link not up yet: send the frame again */

static int64_t now_ns(void)
{
    struct timespec t;
    clock_gettime(CLOCK_MONOTONIC, &t);
    return (int64_t)t.tv_sec * 1000000000LL + t.tv_nsec;
}

static struct timespec ts_of(int64_t ns)
{
    struct timespec t = {.tv_sec = (time_t)(ns / 1000000000LL),
                         .tv_nsec = (long)(ns % 1000000000LL)};
    return t;
}

static void to_dds(const shell_t *sh, const rt_drive_out_t *o, press_DriveOutputs *d)
{
    memset(d, 0, sizeof *d);
    pdds_strlcpy(d->press_id, sh->o.press, sizeof d->press_id);
    d->cycle = o->cycle;
    d->controlword = o->controlword;
    d->modes_of_operation = o->modes_of_operation;
    d->target_position = o->target_position;
    d->target_velocity = o->target_velocity;
    d->target_torque = o->target_torque;
    d->velocity_offset = o->velocity_offset;
    d->torque_offset = o->torque_offset;
    d->master_time_ns = o->master_time_ns;
}

static void from_dds(const press_DriveInputs *d, rt_drive_in_t *i)
{
    i->cycle_echo = d->cycle_echo;
    i->statusword = d->statusword;
    i->modes_display = d->modes_display;
    i->error_code = d->error_code;
    i->position_actual = d->position_actual;
    i->velocity_actual = d->velocity_actual;
    i->torque_actual = d->torque_actual;
    i->following_error_actual = d->following_error_actual;
    i->ram_encoder_nm = d->ram_encoder_nm;
    i->drive_time_ns = d->drive_time_ns;
    i->frames_missed = d->frames_missed;
}

/* Wall-clock times (ns) at which the last cycles' outputs were written, by cycle: the exchange
 * time of an answer is its source timestamp (the plant's write, same host clock) minus these. */
#define WRITE_RING 16
typedef struct xchg {
    int64_t written[WRITE_RING];
} xchg_t;

static int64_t wall_ns(void)
{
    struct timespec t;
    clock_gettime(CLOCK_REALTIME, &t);
    return (int64_t)t.tv_sec * 1000000000LL + t.tv_nsec;
}

/* Takes every DriveInputs sample waiting (non-blocking; fixed-size type, no allocation) and keeps
 * the newest of this press. Returns 1 when one was taken; *echo_hit when one answers `cycle`.
 * Each answer to one of the last WRITE_RING cycles adds its exchange time to the histogram. */
static int take_inputs(shell_t *sh, rt_drive_in_t *in, uint64_t cycle, int *echo_hit,
                       const xchg_t *x)
{
    press_DriveInputs s;
    void *ptr = &s;
    dds_sample_info_t si;
    int got = 0;
    while (dds_take(sh->rd_in, &ptr, &si, 1, 1) > 0) {
        if (!si.valid_data || strcmp(s.press_id, sh->o.press) != 0)
            continue;
        from_dds(&s, in);
        got = 1;
        if (s.cycle_echo == cycle)
            *echo_hit = 1;
        if (x != NULL && s.cycle_echo <= sh->rt.cycle && s.cycle_echo + WRITE_RING > sh->rt.cycle)
            hist_add(&sh->stats->exchange,
                     si.source_timestamp - x->written[s.cycle_echo % WRITE_RING]);
    }
    return got;
}

static int done(shell_t *sh)
{
    return atomic_load(&sh->stop) || (sh->o.max_cycles != 0 && sh->rt.cycle >= sh->o.max_cycles);
}

static int plant_matched(shell_t *sh)
{
    dds_publication_matched_status_t st;
    return dds_get_publication_matched_status(sh->wr_out, &st) == 0 && st.current_count > 0;
}

/* Lockstep: write outputs k, wait (bounded) for the inputs with cycle_echo k; no answer in time
 * is a lost frame. While the core is quiescent no cycle runs (simulated time stands still; posted
 * profiles are taken by rt_idle), except to bring the link up with a matched plant (so that a
 * drive in Fault is reported at once); without a matched plant a cycle a command needs runs on
 * a 1 ms clock without waiting. */
static void run_lockstep(shell_t *sh)
{
    shell_stats_t *st = sh->stats;
    dds_entity_t ws = dds_create_waitset(sh->pp);
    dds_entity_t rc = dds_create_readcondition(sh->rd_in, DDS_ANY_STATE);
    dds_waitset_attach(ws, rc, sh->rd_in);
    rt_drive_in_t in;
    memset(&in, 0, sizeof in);
    int have_in = 0;
    xchg_t x = {{0}};
    int64_t timeout_ns = sh->o.lockstep_timeout_ms * 1000000LL;
    while (!done(sh)) {
        int matched = plant_matched(sh);
        if (rt_quiescent(&sh->rt) && !(matched && !sh->rt.link_up)) {
            rt_idle(&sh->rt);
            struct timespec d = {0, 1000000L};
            clock_nanosleep(CLOCK_MONOTONIC, 0, &d, NULL);
            continue;
        }
        int64_t t0 = now_ns();
        rt_drive_out_t out;
        rt_cycle(&sh->rt, have_in ? &in : NULL, &out);
        int64_t t1 = now_ns();
        hist_add(&st->compute, t1 - t0);
        atomic_fetch_add_explicit(&st->cycles, 1, memory_order_relaxed);
        press_DriveOutputs d;
        to_dds(sh, &out, &d);
        x.written[out.cycle % WRITE_RING] = wall_ns();
        dds_write(sh->wr_out, &d);
        if (!matched) {
            struct timespec p = {0, 1000000L};
            clock_nanosleep(CLOCK_MONOTONIC, 0, &p, NULL);
            (void)take_inputs(sh, &in, out.cycle, &(int){0}, NULL);
            continue;
        }
        int hit = 0;
        int64_t deadline = t1 + (sh->rt.link_up ? timeout_ns : LINKUP_RESEND_NS);
        for (;;) {
            if (take_inputs(sh, &in, out.cycle, &hit, &x))
                have_in = 1;
            if (hit || done(sh))
                break;
            int64_t left = deadline - now_ns();
            if (left <= 0) {
                /* Until the link is up, an unanswered frame is sent again rather than lost:
                 * discovery may not have finished in both directions, and the number of
                 * recorded cycles must not depend on how long it takes. */
                if (sh->rt.link_up || spsc_count(&sh->rt.cmds) != 0)
                    break;
                dds_write(sh->wr_out, &d);
                deadline = now_ns() + LINKUP_RESEND_NS;
                continue;
            }
            dds_waitset_wait(ws, NULL, 0, left);
        }
    }
    dds_delete(rc);
    dds_delete(ws);
}

/* Realtime: absolute deadlines at the period; the newest inputs are taken at the start of each
 * cycle. Overrun policy: a wake-up later than one whole period skips to the next period boundary
 * (no burst of catch-up cycles) and counts the periods missed as overruns. */
static void run_realtime(shell_t *sh)
{
    shell_stats_t *st = sh->stats;
    int64_t period = (int64_t)(sh->rt.period_s * 1e9 + 0.5);
    int64_t next = now_ns() + period;
    xchg_t x = {{0}};
    rt_drive_in_t in;
    memset(&in, 0, sizeof in);
    int have_in = 0;
    uint64_t last_cycle = (uint64_t)-1;
    while (!done(sh)) {
        struct timespec ts = ts_of(next);
        while (clock_nanosleep(CLOCK_MONOTONIC, TIMER_ABSTIME, &ts, NULL) == EINTR)
            ;
        int64_t wake = now_ns();
        hist_add(&st->latency, wake - next);
        if (wake - next > period) {
            int64_t missed = (wake - next) / period;
            atomic_fetch_add_explicit(&st->overruns, (unsigned long)missed, memory_order_relaxed);
            next += missed * period;
        }
        next += period;
        int hit = 0;
        if (take_inputs(sh, &in, last_cycle, &hit, &x))
            have_in = 1;
        int64_t t_taken = now_ns();
        if (t_taken - wake > atomic_load_explicit(&st->take_max_ns, memory_order_relaxed))
            atomic_store_explicit(&st->take_max_ns, t_taken - wake, memory_order_relaxed);
        if (have_in) {
            uint64_t age = sh->rt.cycle - in.cycle_echo;
            atomic_fetch_add_explicit(&st->echo_age[age < 7 ? age : 7], 1, memory_order_relaxed);
        }
        rt_drive_out_t out;
        rt_cycle(&sh->rt, have_in ? &in : NULL, &out);
        int64_t t1 = now_ns();
        hist_add(&st->compute, t1 - wake);
        atomic_fetch_add_explicit(&st->cycles, 1, memory_order_relaxed);
        press_DriveOutputs d;
        to_dds(sh, &out, &d);
        x.written[out.cycle % WRITE_RING] = wall_ns();
        dds_write(sh->wr_out, &d);
        int64_t t_write = now_ns();
        if (t_write - t1 > atomic_load_explicit(&st->write_max_ns, memory_order_relaxed))
            atomic_store_explicit(&st->write_max_ns, t_write - t1, memory_order_relaxed);
        last_cycle = out.cycle;
    }
}

static void *rt_main(void *arg)
{
    shell_t *sh = arg;
    /* Prefault the stack the cycle will use, so that it never takes a page fault there. */
    volatile unsigned char buf[PREFAULT_STACK_BYTES];
    memset((void *)buf, 0, sizeof buf);
    if (sh->lockstep)
        run_lockstep(sh);
    else
        run_realtime(sh);
    atomic_store(&sh->stop, 1);
    return NULL;
}

int shell_rt_start(shell_t *sh)
{
    pthread_attr_t a;
    pthread_attr_init(&a);
    pthread_attr_setstacksize(&a, 2 * PREFAULT_STACK_BYTES + 65536);
    struct sched_param sp = {.sched_priority = sh->o.prio};
    pthread_attr_setinheritsched(&a, PTHREAD_EXPLICIT_SCHED);
    pthread_attr_setschedpolicy(&a, SCHED_FIFO);
    pthread_attr_setschedparam(&a, &sp);
    pthread_t th;
    int e = pthread_create(&th, &a, rt_main, sh);
    if (e == EPERM) {
        fprintf(stderr,
                "press-runtime: warning: SCHED_FIFO priority %d not permitted; the cycle runs "
                "at normal priority\n",
                sh->o.prio);
        pthread_attr_setinheritsched(&a, PTHREAD_INHERIT_SCHED);
        e = pthread_create(&th, &a, rt_main, sh);
    } else if (e == 0) {
        atomic_store(&sh->stats->rt_sched, 1);
    }
    pthread_attr_destroy(&a);
    if (e != 0) {
        fprintf(stderr, "press-runtime: realtime thread: %s\n", strerror(e));
        return -1;
    }
    if (sh->o.cpu >= 0) {
        cpu_set_t set;
        CPU_ZERO(&set);
        CPU_SET((size_t)sh->o.cpu, &set);
        int r = pthread_setaffinity_np(th, sizeof set, &set);
        if (r != 0)
            fprintf(stderr, "press-runtime: warning: --cpu %d: %s\n", sh->o.cpu, strerror(r));
    }
    sh->rt_thread = th;
    return 0;
}

void shell_rt_join(shell_t *sh)
{
    pthread_join(sh->rt_thread, NULL);
}
