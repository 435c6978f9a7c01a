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
/* Realtime: the cycles run at most after a stall (the widest watchdog, without PREEMPT_RT: 50) */
#define RT_MAX_CATCH_UP  100
#define LINKUP_RESEND_NS 20000000LL /* lockstep, link not up yet: send the frame again */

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
    i->tonnage_N = d->tonnage_N;
    i->tonnage_status = d->tonnage_status;
}

/* Wall-clock times (ns) at which the last cycles' outputs were written, by cycle: the exchange
 * time of an answer is its source timestamp (the plant's write, same host clock) minus these. */
typedef struct xchg {
    int64_t written[SHELL_WRITE_RING];
} xchg_t;

static int64_t wall_ns(void)
{
    struct timespec t;
    clock_gettime(CLOCK_REALTIME, &t);
    return (int64_t)t.tv_sec * 1000000000LL + t.tv_nsec;
}

/* Takes every DriveInputs sample waiting (non-blocking; fixed-size type, no allocation) and keeps
 * the newest of this press. Returns 1 when one was taken; *echo_hit when one answers `cycle`.
 * Each answer to one of the last SHELL_WRITE_RING cycles adds its exchange time to the
 * histogram (written: the write times by cycle, NULL for none). */
static int take_inputs(shell_t *sh, rt_drive_in_t *in, uint64_t cycle, int *echo_hit,
                       const int64_t *written)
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
        /* Only an answer to a frame this process wrote (not to a dead predecessor's cycle, nor
         * to a cycle run without a frame after a stall: their slots hold 0). */
        if (written != NULL && s.cycle_echo <= sh->rt.cycle &&
            s.cycle_echo + SHELL_WRITE_RING > sh->rt.cycle &&
            written[s.cycle_echo % SHELL_WRITE_RING] != 0)
            hist_add(&sh->stats->exchange,
                     si.source_timestamp - written[s.cycle_echo % SHELL_WRITE_RING]);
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

/* ---- lockstep -------------------------------------------------------------------------------
 * Write outputs k, wait (bounded) for the inputs with cycle_echo k; no answer in time is a lost
 * frame. While the core is quiescent no cycle runs (simulated time stands still; posted profiles
 * are taken by rt_idle), except to bring the link up with a matched plant (so that a drive in
 * Fault is reported at once); without a matched plant a cycle a command needs runs on a 1 ms
 * clock without waiting. With the listener, the answer's data-available callback runs the next
 * cycle at once (on_inputs); the cycle thread then only starts the chain, notices its end and
 * the answers that do not come. Everything below runs with ls->mu held. */

int shell_rt_prepare(shell_t *sh)
{
    shell_lockstep_t *ls = &sh->ls;
    memset(ls, 0, sizeof *ls);
    ls->listener = sh->lockstep && strcmp(sh->o.wait, "listener") == 0;
    if (sh->o.lockstep_max_speed > 0.0)
        ls->spacing_ns = (int64_t)(sh->rt.period_s * 1e9 / sh->o.lockstep_max_speed);
    pthread_condattr_t ca;
    pthread_condattr_init(&ca);
    pthread_condattr_setclock(&ca, CLOCK_MONOTONIC);
    int e = pthread_mutex_init(&ls->mu, NULL);
    if (e == 0 && (e = pthread_cond_init(&ls->cv, &ca)) != 0)
        pthread_mutex_destroy(&ls->mu);
    pthread_condattr_destroy(&ca);
    if (e != 0)
        fprintf(stderr, "press-runtime: lockstep: %s\n", strerror(e));
    return e == 0 ? 0 : -1;
}

void shell_rt_fini(shell_t *sh)
{
    pthread_cond_destroy(&sh->ls.cv);
    pthread_mutex_destroy(&sh->ls.mu);
}

/* Is the ring of state records 3/4 full? The main thread, which publishes PressState and writes
 * --record, is that far behind (seen in the 6-minute soak on this 2-vCPU VM at a load of 25: it
 * waited for a CPU ~12 s of every 15 s, the ring filled and 1534 records were dropped, holes of
 * 0.6-0.9 s in every subscriber's PressState). In lockstep the next cycle then waits for it:
 * the press's time stands still meanwhile, as for any stall of the host (the plant steps on the
 * runtime's frames), and no record is dropped. Realtime mode cannot wait: there a full ring
 * drops records, counted (records_dropped). */
static int ls_records_behind(shell_t *sh)
{
    return spsc_count(&sh->rt.records) >= RT_RECORD_RING * 3 / 4;
}

/* May the chain of cycles run on (a matched plant, and something for the axis to do)? */
static int ls_may_run(shell_t *sh)
{
    return !done(sh) && plant_matched(sh) && !(rt_quiescent(&sh->rt) && sh->rt.link_up) &&
           !ls_records_behind(sh);
}

/* --lockstep-max-speed: is it too early for the next frame? */
static int ls_early(const shell_lockstep_t *ls)
{
    return ls->spacing_ns > 0 && now_ns() - ls->sent_ns < ls->spacing_ns;
}

/* Runs the next cycle and sends its frame. */
static void ls_send(shell_t *sh, shell_lockstep_t *ls)
{
    shell_stats_t *st = sh->stats;
    int64_t t0 = now_ns();
    rt_drive_out_t out;
    rt_cycle(&sh->rt, ls->have_in ? &ls->in : NULL, &out);
    int64_t t1 = now_ns();
    hist_add(&st->compute, t1 - t0);
    atomic_fetch_add_explicit(&st->cycles, 1, memory_order_relaxed);
    to_dds(sh, &out, &ls->frame);
    ls->written[out.cycle % SHELL_WRITE_RING] = wall_ns();
    ls->pending = out.cycle;
    ls->waiting = 1;
    ls->sent_ns = ls->first_ns = t1;
    dds_write(sh->wr_out, &ls->frame);
    shell_stats_reset_if_requested(st);
}

/* Takes the answers waiting; 1 when the awaited one is among them. */
static int ls_take(shell_t *sh, shell_lockstep_t *ls)
{
    int hit = 0;
    if (take_inputs(sh, &ls->in, ls->pending, &hit, ls->written))
        ls->have_in = 1;
    if (hit)
        ls->hb_answered = 1; /* also the answer to a heartbeat */
    return ls->waiting && hit;
}

static void on_inputs(dds_entity_t rd, void *arg)
{
    shell_t *sh = arg;
    shell_lockstep_t *ls = &sh->ls;
    (void)rd;
    pthread_mutex_lock(&ls->mu);
    if (ls_take(sh, ls)) {
        ls->waiting = 0;
        if (ls_may_run(sh) && !ls_early(ls))
            ls_send(sh, ls);
        else
            pthread_cond_signal(&ls->cv); /* the cycle thread takes over */
    }
    pthread_mutex_unlock(&ls->mu);
}

dds_listener_t *shell_rt_listener(shell_t *sh)
{
    if (!sh->ls.listener)
        return NULL;
    dds_listener_t *l = dds_create_listener(sh);
    dds_lset_data_available(l, on_inputs);
    return l;
}

static void ls_sleep_1ms(shell_lockstep_t *ls)
{
    pthread_mutex_unlock(&ls->mu);
    struct timespec d = {0, 1000000L};
    clock_nanosleep(CLOCK_MONOTONIC, 0, &d, NULL);
    pthread_mutex_lock(&ls->mu);
}

/* A wait that ends this much later than asked is a stall of this process (the host gave it no
 * CPU), not time the plant had to answer in. */
#define LS_STALL_NS 100000000LL

/* Waits for the answer to the frame out (waitset or the listener's signal) until the deadline,
 * at most 50 ms at a time (so that a stop is noticed). A wait that ended more than LS_STALL_NS
 * late moves the frame's deadlines by as much: in lockstep a stall of the host delays both sides
 * alike, and the answer may be waiting already. (The 30-minute soak on this VM at a load of 25
 * tripped the watchdog on three frames in a row counted lost while the plant had answered every
 * one, the longest answer seen 1.76 s.) A dead plant still trips it: its frames go unanswered
 * while this process runs. */
static void ls_wait(shell_t *sh, shell_lockstep_t *ls, dds_entity_t ws, int64_t deadline)
{
    int64_t until = deadline < now_ns() + 50000000LL ? deadline : now_ns() + 50000000LL;
    if (ls->listener) {
        struct timespec ts = ts_of(until);
        pthread_cond_timedwait(&ls->cv, &ls->mu, &ts);
    } else {
        pthread_mutex_unlock(&ls->mu);
        dds_waitset_wait(ws, NULL, 0, until - now_ns());
        pthread_mutex_lock(&ls->mu);
        if (ls_take(sh, ls))
            ls->waiting = 0;
    }
    int64_t late = now_ns() - until;
    if (ls->waiting && late > LS_STALL_NS) {
        ls->first_ns += late;
        ls->sent_ns += late;
    }
}

/* While the core rests (no cycle runs): the heartbeat. Sends the last frame again every
 * SHELL_HEARTBEAT_NS; one unanswered for timeout_ns is missed, and as many missed in a row as
 * the watchdog's cycles (a stall of the machine delays an answer, a dead plant never gives one)
 * return 1: the link is lost, cycles must run for the watchdog to see it, until the link is
 * down or an answer comes. */
static int ls_heartbeat_lost(shell_t *sh, shell_lockstep_t *ls, int64_t timeout_ns)
{
    if (!sh->rt.link_up) {
        ls->hb_lost = ls->hb_waiting = 0;
        ls->hb_miss = 0;
        return 0;
    }
    if (!ls->listener)
        (void)ls_take(sh, ls);
    int64_t now = now_ns();
    if (ls->hb_answered) {
        ls->hb_answered = 0;
        ls->hb_waiting = 0;
        ls->hb_miss = 0;
        ls->hb_lost = 0;
    }
    if (ls->hb_lost)
        return 1;
    if (ls->hb_waiting && now - ls->hb_sent_ns > timeout_ns) {
        ls->hb_waiting = 0;
        if (++ls->hb_miss >= sh->rt.sup.lim.watchdog_cycles) {
            ls->hb_lost = 1;
            return 1;
        }
    }
    int64_t last = ls->hb_sent_ns > ls->sent_ns ? ls->hb_sent_ns : ls->sent_ns;
    if (!ls->hb_waiting && now - last >= SHELL_HEARTBEAT_NS) {
        ls->hb_answered = 0;
        ls->hb_waiting = 1;
        ls->hb_sent_ns = now;
        ls->written[ls->pending % SHELL_WRITE_RING] = wall_ns();
        dds_write(sh->wr_out, &ls->frame);
    }
    return 0;
}

static void run_lockstep(shell_t *sh)
{
    shell_lockstep_t *ls = &sh->ls;
    dds_entity_t ws = 0, rc = 0;
    if (!ls->listener) {
        ws = dds_create_waitset(sh->pp);
        rc = dds_create_readcondition(sh->rd_in, DDS_ANY_STATE);
        dds_waitset_attach(ws, rc, sh->rd_in);
    }
    int64_t timeout_ns = sh->o.lockstep_timeout_ms * 1000000LL;
    int64_t resend_ns = sh->o.lockstep_resend_ms * 1000000LL;
    pthread_mutex_lock(&ls->mu);
    while (!done(sh)) {
        if (ls->waiting) {
            int64_t give_up = ls->first_ns + timeout_ns;
            int64_t deadline = ls->sent_ns + (sh->rt.link_up ? timeout_ns : LINKUP_RESEND_NS);
            if (sh->rt.link_up) {
                deadline = give_up;
                if (resend_ns > 0 && ls->sent_ns + resend_ns < deadline)
                    deadline = ls->sent_ns + resend_ns;
            }
            if (now_ns() < deadline) {
                ls_wait(sh, ls, ws, deadline);
                if (!ls->waiting && ls_may_run(sh) && !ls_early(ls))
                    ls_send(sh, ls); /* waitset: the answer is in */
                continue;
            }
            /* Until the link is up, an unanswered frame is sent again rather than lost:
             * discovery may not have finished in both directions, and the number of recorded
             * cycles must not depend on how long it takes. */
            if (!sh->rt.link_up && spsc_count(&sh->rt.cmds) == 0) {
                ls->sent_ns = now_ns();
                dds_write(sh->wr_out, &ls->frame);
                continue;
            }
            /* --lockstep-resend-ms: within the timeout the frame goes out again (lost on the way
             * there, the plant runs it now; its answer lost, the plant answers it again without
             * a new cycle): in lockstep a lost message only delays the exchange. */
            if (sh->rt.link_up && resend_ns > 0 && now_ns() < give_up) {
                ls->sent_ns = now_ns();
                dds_write(sh->wr_out, &ls->frame);
                continue;
            }
            ls->waiting = 0; /* a lost frame: the next cycle runs on the feedback it has */
        }
        int matched = plant_matched(sh);
        if (rt_quiescent(&sh->rt) && !(matched && !sh->rt.link_up) &&
            !ls_heartbeat_lost(sh, ls, timeout_ns)) {
            rt_idle(&sh->rt);
            ls_sleep_1ms(ls);
            continue;
        }
        if (ls_records_behind(sh)) {
            ls_sleep_1ms(ls); /* the main thread catches up (ls_records_behind) */
            continue;
        }
        if (ls_early(ls)) {
            pthread_mutex_unlock(&ls->mu);
            struct timespec ts = ts_of(ls->sent_ns + ls->spacing_ns);
            clock_nanosleep(CLOCK_MONOTONIC, TIMER_ABSTIME, &ts, NULL);
            pthread_mutex_lock(&ls->mu);
            continue;
        }
        ls_send(sh, ls);
        if (!matched || ls->hb_lost) {
            /* No plant to wait for: the cycle runs on a 1 ms clock, its frames unanswered (the
             * watchdog counts them). */
            ls->waiting = 0;
            ls_sleep_1ms(ls);
            (void)take_inputs(sh, &ls->in, ls->pending, &(int){0}, NULL);
        }
    }
    ls->waiting = 0;
    pthread_mutex_unlock(&ls->mu);
    if (!ls->listener) {
        dds_delete(rc);
        dds_delete(ws);
    }
}

/* Realtime: absolute deadlines at the period; the newest inputs are taken at the start of each
 * cycle. Overrun policy: a wake-up later than one whole period counts the periods missed as
 * overruns, runs their cycles at once without sending frames (lost frames to both sides; at most
 * RT_MAX_CATCH_UP) and goes on at the next period boundary. */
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
            /* The drive's clock ran on through the periods missed (it ran them on extrapolated
             * setpoints, as lost frames): their cycles run now, without frames, so that the cycle
             * numbers stay those of the periods, as on a distributed clock, and the motion stays
             * on its time path. Otherwise every later frame would name a cycle the drive has
             * already run, and be stale to it. */
            for (int64_t k = 0; k < missed && k < RT_MAX_CATCH_UP; k++) {
                rt_drive_out_t skipped;
                rt_cycle(&sh->rt, have_in ? &in : NULL, &skipped);
                x.written[skipped.cycle % SHELL_WRITE_RING] = 0;
                atomic_fetch_add_explicit(&st->cycles, 1, memory_order_relaxed);
            }
        }
        next += period;
        int hit = 0;
        if (take_inputs(sh, &in, last_cycle, &hit, x.written))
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
        x.written[out.cycle % SHELL_WRITE_RING] = wall_ns();
        dds_write(sh->wr_out, &d);
        int64_t t_write = now_ns();
        if (t_write - t1 > atomic_load_explicit(&st->write_max_ns, memory_order_relaxed))
            atomic_store_explicit(&st->write_max_ns, t_write - t1, memory_order_relaxed);
        last_cycle = out.cycle;
        shell_stats_reset_if_requested(st);
    }
}

void shell_stats_reset_if_requested(shell_stats_t *st)
{
    /* A plain load each cycle; the read-modify-write only when a reset was asked for. */
    if (!atomic_load_explicit(&st->reset_requested, memory_order_relaxed) ||
        !atomic_exchange_explicit(&st->reset_requested, 0, memory_order_acquire))
        return;
    hist_reset(&st->latency);
    hist_reset(&st->compute);
    hist_reset(&st->exchange);
    atomic_store_explicit(&st->overruns, 0, memory_order_relaxed);
    atomic_store_explicit(&st->write_max_ns, 0, memory_order_relaxed);
    atomic_store_explicit(&st->take_max_ns, 0, memory_order_relaxed);
    for (int i = 0; i < 8; i++)
        atomic_store_explicit(&st->echo_age[i], 0, memory_order_relaxed);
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
