/* press-runtime: the press master. A thin shell around the core (runtime/include/runtime/rt.h):
 * a realtime thread runs the cycle (shell_rt.c), the main thread serves the clients over DDS,
 * compiles and stores profiles and records (shell_nrt.c).
 *
 *   press-runtime [--config FILE] [--press ID] [--domain N] [--mode lockstep|realtime]
 *                 [--state-dir DIR] [--record FILE.csv] [--profile FILE] [--period-us N]
 *                 [--cpu N] [--prio P] [--lockstep-timeout-ms N] [--watchdog-cycles N]
 *                 [--max-cycles N] [--wait listener|waitset] [--lockstep-max-speed X]
 *                 [--lockstep-resend-ms N]
 *                 [--status-retention-s S] [--rigid] [--quiet] [--dds-config FILE]
 *                 [--security DIR/ROLE]
 *
 * Threads: the cycle (shell_rt.c), the main thread (PressState, RuntimeStatus, --record) and the
 * request thread (shell_req.c: commands, uploads, events, the profile store), so that an answer
 * never waits behind the PressState stream.
 * --status-retention-s S (default 60): a rejected upload's ProfileStatus is disposed S seconds
 *   after it was written (and at most 32 are kept at once); an accepted one lives as long as the
 *   profile is stored (`pressctl profile delete NAME` disposes it).
 * --state-dir: where accepted profiles are stored (DIR/profiles/NAME.json, written atomically)
 *   and the active one is named (DIR/active); both are reloaded at start. Default:
 *   $PRESS_STATE_DIR, else /tmp/press-runtime/<press id>.
 * --mode lockstep (default): each cycle waits for the plant's answer (cycle_echo = cycle, at most
 *   --lockstep-timeout-ms, 200 ms, else a lost frame: generous, because a loaded machine delays
 *   an answer by a hundred milliseconds now and then; each lost frame costs that much time); time =
 * cycle x period; no cycle runs while the axis rests and nothing is asked of it, so a recording
 * depends only on the commands. --wait listener (default) runs the next cycle inside Cyclone's
 * data-available callback of the plant's answer; --wait waitset wakes the cycle thread on a
 * waitset instead (one thread wake-up more per exchange; the results are the same).
 * --lockstep-max-speed X keeps the simulation at most X times faster than real time, for a person
 * or a test acting on the moving press (an emergency stop during forming lands in the same phase
 * of the stroke whatever the machine's speed; the recording does not change).
 * --mode realtime: clock_nanosleep(TIMER_ABSTIME) at the period (default [runtime] period_s, or
 *   --period-us), SCHED_FIFO at --prio (default 49) where permitted, mlockall, --cpu affinity.
 *   Feedback is fresh while the newest answer is at most 2 cycles old (the plant's clock is not
 *   ours); [runtime] watchdog_cycles (or --watchdog-cycles) stale cycles in a row lose the link
 *   and, with the axis powered, are a fault. The wake-up latency, compute time and exchange
 *   time go to RuntimeStatus; the exit line also gives the feedback age histogram.
 * --cpu N: the CPU the cycle runs on. Realtime: the cycle thread. Lockstep: the cycle runs in
 *   DDS's receive thread (--wait listener), so every DDS thread and the cycle thread go to N and
 *   the main thread (clients, recording) to the other CPUs; with press-plant --cpu N on the same
 *   CPU the exchange then needs no wake-up across CPUs (press-cell does this by default).
 * SIGINT/SIGTERM stop it cleanly. Exit codes: 0 ok, 1 start-up failed, 2 bad options. */
#include <signal.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/mman.h>
#include <sys/resource.h>
#include <time.h>
#include <unistd.h>

#include "press/opt.h"
#include "shell__internal.h"

static volatile sig_atomic_t g_signal; /* the only global: set by the signal handler */

static void on_signal(int sig)
{
    g_signal = sig;
}

enum {
    O_HELP,
    O_CONFIG,
    O_PRESS,
    O_DOMAIN,
    O_MODE,
    O_STATE_DIR,
    O_RECORD,
    O_PROFILE,
    O_PERIOD_US,
    O_CPU,
    O_PRIO,
    O_LOCKSTEP_TIMEOUT_MS,
    O_LOCKSTEP_RESEND_MS,
    O_WATCHDOG_CYCLES,
    O_MAX_CYCLES,
    O_WAIT,
    O_LOCKSTEP_MAX_SPEED,
    O_STATUS_RETENTION_S,
    O_RIGID,
    O_QUIET,
    O_DDS_CONFIG,
    O_SECURITY,
    O_REQUEST_PRIO,
};

/* Every option, its --help line and (in parse) its range. */
static const opt_t options[] = {
    OPT_HELP_ROW(O_HELP),
    {O_CONFIG, "config", OPT_ARG, 0, "FILE",
     "the press (default config/press-50t.ini, $PRESS_CONFIG)"},
    {O_PRESS, "press", OPT_ARG, 0, "ID",
     "press id of every topic, 1 to 32 characters (default press-1)"},
    {O_DOMAIN, "domain", OPT_ARG, 0, "N", "DDS domain, 0..230 (default $PRESS_DOMAIN or 0)"},
    {O_MODE, "mode", OPT_ARG, 0, "M",
     "lockstep (default: each cycle waits for the plant's\n"
     "answer; a heartbeat every 100 ms at rest) or realtime"},
    {O_STATE_DIR, "state-dir", OPT_ARG, 0, "DIR",
     "profile store (default $PRESS_STATE_DIR, else\n/tmp/press-runtime/<press id>)"},
    {O_RECORD, "record", OPT_ARG, 0, "FILE.csv", "every state record as a CSV row"},
    {O_PROFILE, "profile", OPT_ARG, 0, "FILE", "compile, store and activate a profile at start"},
    {O_PERIOD_US, "period-us", OPT_ARG, 0, "N",
     "cycle period, 100..10000 us (default the config's\n[runtime] period_s)"},
    {O_CPU, "cpu", OPT_ARG, 0, "N", "the CPU of the cycle (lockstep: and of DDS's threads)"},
    {O_PRIO, "prio", OPT_ARG, 0, "P",
     "realtime: SCHED_FIFO priority of the cycle, 1..98 (default 49)"},
    {O_LOCKSTEP_TIMEOUT_MS, "lockstep-timeout-ms", OPT_ARG, 0, "N",
     "lockstep: wait for an answer (default 200 ms)"},
    {O_LOCKSTEP_RESEND_MS, "lockstep-resend-ms", OPT_ARG, 0, "N",
     "lockstep: send an unanswered frame again every N ms\n"
     "within the timeout (the plant answers a frame it ran\n"
     "again without a new cycle; default 0: never)"},
    {O_WATCHDOG_CYCLES, "watchdog-cycles", OPT_ARG, 0, "N",
     "cycles without fresh feedback that lose the link\n"
     "(default the config's [runtime] watchdog_cycles)"},
    {O_MAX_CYCLES, "max-cycles", OPT_ARG, 0, "N", "stop after N cycles"},
    {O_WAIT, "wait", OPT_ARG, 0, "W",
     "lockstep: listener (the cycle in Cyclone's callback,\ndefault) or waitset"},
    {O_LOCKSTEP_MAX_SPEED, "lockstep-max-speed", OPT_ARG, 0, "X",
     "lockstep: at most X times real time (1: paced)"},
    {O_STATUS_RETENTION_S, "status-retention-s", OPT_ARG, 0, "S",
     "how long a rejected upload's status is kept (default 60)"},
    {O_REQUEST_PRIO, "request-prio", OPT_ARG, 0, "P",
     "SCHED_FIFO priority of the thread that answers commands\n"
     "and uploads, 0 (normal priority) or 1 .. --prio minus 2\n"
     "(default --prio minus 3: below the cycle and DDS's\n"
     "receive thread)"},
    {O_RIGID, "rigid", OPT_FLAG, 0, NULL,
     "the press is rigid: no compliance feedforward, the\n"
     "motor encoder alone, no BDC offset (the config's\n"
     "[control] compliance_ff = 0, feedback = motor,\n"
     "bdc_comp = 0; for press-plant --ideal, whose train\n"
     "and frame do not deflect)"},
    {O_QUIET, "quiet", OPT_FLAG, 0, NULL, "fewer log lines"},
    PDDS_OPT_ROWS(O_DDS_CONFIG, O_SECURITY),
    OPT_END_ROW,
};

static const opt_spec_t spec = {"press-runtime",
                                "[options]",
                                "The press master: the 1 kHz cycle and its DDS side.",
                                options,
                                "exit codes: 0 ok, 1 start-up failed, 2 bad options",
                                0};

/* One option's value: a string, an integer or a number in its range. */
static int take_integer(opt_parser_t *p, const char *arg, long long lo, long long hi,
                        long long *out)
{
    return opt_arg_integer(p, arg, lo, hi, out) == OPT_OK ? 0 : -1;
}

static int parse(int argc, char **argv, shell_opts_t *o)
{
    memset(o, 0, sizeof *o);
    o->press = "press-1";
    o->mode = "lockstep";
    o->wait = "listener";
    o->domain = -1;
    o->cpu = -1;
    o->prio = 49;
    o->request_prio = -1; /* --prio minus 3 */
    o->lockstep_timeout_ms = SHELL_LOCKSTEP_TIMEOUT_MS;
    o->status_retention_s = SHELL_RETENTION_S;
    opt_parser_t p;
    if (opt_init(&p, &spec) != OPT_OK) {
        fprintf(stderr, "%s\n", p.err);
        return -1;
    }
    const char *v;
    for (int id; (id = opt_next(&p, argc, argv, &v)) != OPT_END;) {
        long long n = 0;
        int r = 0;
        switch (id) {
        case O_HELP:
            opt_print_help(&spec, stdout);
            exit(0);
        case O_CONFIG:
            o->config = v;
            break;
        case O_PRESS:
            o->press = v;
            break;
        case O_MODE:
            o->mode = v;
            break;
        case O_STATE_DIR:
            o->state_dir = v;
            break;
        case O_RECORD:
            o->record = v;
            break;
        case O_PROFILE:
            o->profile = v;
            break;
        case O_WAIT:
            o->wait = v;
            break;
        case O_DOMAIN:
            r = take_integer(&p, v, 0, 230, &n), o->domain = (int)n;
            break;
        case O_PERIOD_US:
            r = take_integer(&p, v, 100, 10000, &n), o->period_us = (long)n;
            break;
        case O_CPU:
            r = take_integer(&p, v, 0, 1023, &n), o->cpu = (int)n;
            break;
        case O_PRIO:
            r = take_integer(&p, v, 1, 98, &n), o->prio = (int)n;
            break;
        case O_REQUEST_PRIO:
            r = take_integer(&p, v, 0, 96, &n), o->request_prio = (int)n;
            break;
        case O_LOCKSTEP_TIMEOUT_MS:
            r = take_integer(&p, v, 1, 10000, &n), o->lockstep_timeout_ms = (long)n;
            break;
        case O_LOCKSTEP_RESEND_MS:
            r = take_integer(&p, v, 0, 10000, &n), o->lockstep_resend_ms = (long)n;
            break;
        case O_LOCKSTEP_MAX_SPEED:
            r = opt_arg_number(&p, v, 0, 1e6, &o->lockstep_max_speed) == OPT_OK ? 0 : -1;
            break;
        case O_WATCHDOG_CYCLES:
            r = take_integer(&p, v, 1, 1000, &n), o->watchdog_cycles = (unsigned)n;
            break;
        case O_STATUS_RETENTION_S:
            r = opt_arg_number(&p, v, 0, 86400, &o->status_retention_s) == OPT_OK ? 0 : -1;
            break;
        case O_MAX_CYCLES:
            r = take_integer(&p, v, 0, 1000000000000000LL, &n),
            o->max_cycles = (unsigned long long)n;
            break;
        case O_QUIET:
            o->quiet = 1;
            break;
        case O_RIGID:
            o->rigid = 1;
            break;
        case O_DDS_CONFIG:
            if (pdds_set_config("press-runtime", v) != 0)
                return -1;
            break;
        case O_SECURITY:
            if (pdds_set_security("press-runtime", v) != 0)
                return -1;
            break;
        default: /* OPT_ERROR */
            r = -1;
            break;
        }
        if (r != 0) {
            fprintf(stderr, "%s\n", p.err);
            return -1;
        }
    }
    if (strcmp(o->mode, "lockstep") != 0 && strcmp(o->mode, "realtime") != 0) {
        fprintf(stderr, "press-runtime: --mode %s: expected lockstep or realtime\n", o->mode);
        return -1;
    }
    if (strcmp(o->wait, "listener") != 0 && strcmp(o->wait, "waitset") != 0) {
        fprintf(stderr, "press-runtime: --wait %s: expected listener or waitset\n", o->wait);
        return -1;
    }
    if (o->request_prio < 0)
        o->request_prio = o->prio > 3 ? o->prio - 3 : 0;
    else if (o->request_prio > o->prio - 2) {
        fprintf(stderr,
                "press-runtime: --request-prio %d: at most --prio minus 2 (%d), the priority of "
                "DDS's receive thread, or 0\n",
                o->request_prio, o->prio - 2);
        return -1;
    }
    if (strlen(o->press) == 0 || strlen(o->press) > 32) {
        fprintf(stderr, "press-runtime: --press %s: 1 to 32 characters\n", o->press);
        return -1;
    }
    pdds_set_press(o->press);
    return 0;
}

/* mlockall only where it cannot starve later allocations: as root or with an unlimited (or
 * large) RLIMIT_MEMLOCK; otherwise a warning. */
static void lock_memory(int quiet)
{
    struct rlimit rl;
    int ok = geteuid() == 0 || (getrlimit(RLIMIT_MEMLOCK, &rl) == 0 &&
                                (rl.rlim_cur == RLIM_INFINITY || rl.rlim_cur >= (rlim_t)1 << 30));
    if (!ok || mlockall(MCL_CURRENT | MCL_FUTURE) != 0)
        fprintf(stderr, "press-runtime: warning: memory not locked (mlockall%s)\n",
                ok ? " failed" : " needs root or RLIMIT_MEMLOCK >= 1 GiB");
    else if (!quiet)
        fprintf(stderr, "press-runtime: memory locked\n");
}

/* How long the start looks for another runtime with our press id (pdds_runtime_present): an
 * existing one is matched and its last status delivered in 16-46 ms on loopback, 180-240 ms with
 * DDS Security (EC P-256; shared/notes), both with room for a loaded machine. */
#define RUNTIME_SEEN_WAIT_MS        400
#define RUNTIME_SEEN_WAIT_SECURE_MS 1500

static int open_dds(shell_t *sh)
{
    int domain = pdds_domain_from_env(sh->o.domain);
    /* Realtime mode: DDS's receive thread at SCHED_FIFO just below the cycle (and the plant's),
     * so that the drive's answers are delivered within the period under normal-priority load.
     * Lockstep paced to real time or slower (--lockstep-max-speed <= 1, what press-cell --live
     * runs on a kernel without PREEMPT_RT) too: commands and uploads come in on that thread, and
     * paced it is busy a few per cent; faster lockstep keeps it at normal priority (the exchange
     * runs on it as fast as the plant answers and would take a CPU from everything else). */
    double x = sh->o.lockstep_max_speed;
    int rt_recv = !sh->lockstep || (x > 0.0 && x <= 1.0);
    sh->pp = rt_recv ? pdds_participant_rt(domain, sh->o.prio - 2) : pdds_participant(domain);
    if (sh->pp < 0) {
        fprintf(stderr, "press-runtime: participant on domain %d: %s\n", domain,
                dds_strretcode(sh->pp));
        return -1;
    }
    /* Two runtimes with one press id would both drive it (each sees the other's DriveOutputs
     * answered: "drive left Operation enabled"); the one that comes second refuses. */
    int other = pdds_runtime_present(sh->pp, sh->o.press,
                                     pdds_security_role() ? RUNTIME_SEEN_WAIT_SECURE_MS
                                                          : RUNTIME_SEEN_WAIT_MS);
    if (other != 0) {
        if (other > 0)
            fprintf(stderr,
                    "press-runtime: another press-runtime serves %s on domain %d (its "
                    "RuntimeStatus is there); not starting a second one for the same press\n",
                    sh->o.press, domain);
        else
            fprintf(stderr, "press-runtime: RuntimeStatus reader: %s\n", dds_strretcode(other));
        return -1;
    }
    dds_listener_t *l = shell_rt_listener(sh);
    sh->rd_in = pdds_reader_listener(sh->pp, PDDS_DRIVE_INPUTS, l);
    if (l != NULL)
        dds_delete_listener(l);
    sh->wr_out = pdds_writer(sh->pp, PDDS_DRIVE_OUTPUTS);
    sh->wr_state = pdds_writer(sh->pp, PDDS_PRESS_STATE);
    sh->wr_status = pdds_writer(sh->pp, PDDS_RUNTIME_STATUS);
    sh->wr_alarm = pdds_writer(sh->pp, PDDS_ALARM);
    sh->wr_result = pdds_writer(sh->pp, PDDS_COMMAND_RESULT);
    sh->wr_pstatus = pdds_writer(sh->pp, PDDS_PROFILE_STATUS);
    sh->rd_cmd = pdds_reader(sh->pp, PDDS_PRESS_COMMAND);
    /* ProfileUpload is keyed by (press_id, name) and its topic keeps the last sample per name:
     * two clients uploading one name at once would have the first overwritten in this reader
     * before the request thread took it, and its sender never answered. */
    sh->rd_upload = pdds_reader_depth(sh->pp, PDDS_PROFILE_UPLOAD, PDDS_UPLOADS_KEPT);
    dds_entity_t all[] = {sh->rd_in,     sh->wr_out,     sh->wr_state, sh->wr_status, sh->wr_alarm,
                          sh->wr_result, sh->wr_pstatus, sh->rd_cmd,   sh->rd_upload};
    for (size_t i = 0; i < sizeof all / sizeof all[0]; i++)
        if (all[i] < 0) {
            fprintf(stderr, "press-runtime: DDS reader/writer: %s\n", dds_strretcode(all[i]));
            return -1;
        }
    if (!sh->o.quiet)
        fprintf(stderr, "press-runtime: %s on domain %d, %s mode, period %.3f ms; %s\n",
                sh->o.press, domain, sh->o.mode, sh->rt.period_s * 1e3, pdds_security_banner());
    return 0;
}

int main(int argc, char **argv)
{
    static shell_t sh; /* large (histograms live apart); static keeps it off the stack */
    if (parse(argc, argv, &sh.o) != 0)
        return 2;
    int rc = 1;
    const char *cfg_path = sh.o.config != NULL ? sh.o.config : cfg_default_path();
    diag_t d;
    diag_init(&d);
    int n = cfg_load(cfg_path, &sh.cfg, &d);
    for (int i = 0; i < d.n_msgs; i++)
        fprintf(stderr, "press-runtime: %s\n", d.msgs[i]);
    diag_fini(&d);
    if (n != 0)
        return 1;
    if (sh.o.rigid) {
        /* A rigid press: the motor encoder is the ram's position (nothing to close on the
         * scale, no stretch at BDC to compensate). */
        sh.cfg.control.compliance_ff = 0;
        sh.cfg.control.feedback = CFG_FEEDBACK_MOTOR;
        sh.cfg.control.bdc_comp = 0;
    }
    sh.lockstep = strcmp(sh.o.mode, "lockstep") == 0;
    rt_err_t e = rt_init(&sh.rt, &sh.cfg, (double)sh.o.period_us * 1e-6);
    if (e != RT_OK) {
        fprintf(stderr, "press-runtime: %s: %s\n", cfg_path, rt_strerror(e));
        goto err_rt;
    }
    /* In realtime mode the plant answers each frame as it arrives (frame-synchronised, like an
     * EtherCAT slave); an answer to cycle k normally arrives before cycle k+1 starts, but a late
     * delivery makes it an answer to k-1 then: answers to the last two cycles are fresh. */
    if (!sh.lockstep)
        rt_set_feedback_age(&sh.rt, 2, 0);
    if (sh.o.watchdog_cycles > 0)
        sh.rt.sup.lim.watchdog_cycles = sh.o.watchdog_cycles;
    sh.stats = calloc(1, sizeof *sh.stats);
    if (sh.stats == NULL)
        goto err_stats;
    hist_init(&sh.stats->latency);
    hist_init(&sh.stats->compute);
    hist_init(&sh.stats->exchange);
    pthread_mutex_init(&sh.mu, NULL);
    atomic_store(&sh.last_axis, (int)PLC_DISABLED);
    if (shell_rt_prepare(&sh) != 0)
        goto err_dds;
    /* Lockstep --cpu: the cycle runs in DDS's receive thread, so DDS's threads go to the CPU
     * with the cycle thread (pinned before the participant creates them); the main thread moves
     * to the other CPUs once the cycle thread is started. */
    cpu_set_t nrt_cpus;
    CPU_ZERO(&nrt_cpus);
    if (sh.lockstep && sh.o.cpu >= 0 && pdds_pin_threads("press-runtime", sh.o.cpu, &nrt_cpus) != 0)
        goto err_dds;
    if (open_dds(&sh) != 0)
        goto err_dds;
    if (shell_store_open(&sh) != 0)
        goto err_dds;
    if (sh.o.profile != NULL && shell_preload(&sh, sh.o.profile) != 0)
        goto err_dds;
    if (shell_record_open(&sh) != 0)
        goto err_dds;
    lock_memory(sh.o.quiet);
    if (getenv("PRESS_RUNTIME_TRACE") != NULL)
        sh.trace = fopen(getenv("PRESS_RUNTIME_TRACE"), "w");

    struct sigaction sa;
    memset(&sa, 0, sizeof sa);
    sa.sa_handler = on_signal;
    sigaction(SIGINT, &sa, NULL);
    sigaction(SIGTERM, &sa, NULL);

    if (shell_rt_start(&sh) != 0)
        goto err_thread;
    if (shell_req_start(&sh) != 0) {
        atomic_store(&sh.stop, 1);
        shell_rt_join(&sh);
        goto err_thread;
    }
    pdds_move_thread("press-runtime", &nrt_cpus);
    struct timespec next;
    clock_gettime(CLOCK_MONOTONIC, &next);
    while (!atomic_load(&sh.stop)) {
        if (g_signal)
            atomic_store(&sh.stop, 1);
        int busy = shell_nrt_poll(&sh) == SHELL_POLL_RECORDS;
        struct timespec now;
        clock_gettime(CLOCK_MONOTONIC, &now);
        if (now.tv_sec > next.tv_sec ||
            (now.tv_sec == next.tv_sec && now.tv_nsec >= next.tv_nsec)) {
            shell_nrt_status(&sh);
            next.tv_nsec += 100000000L; /* RuntimeStatus at 10 Hz */
            if (next.tv_nsec >= 1000000000L) {
                next.tv_nsec -= 1000000000L;
                next.tv_sec++;
            }
        }
        struct timespec p = {0, 2000000L};
        if (!busy)
            nanosleep(&p, NULL);
    }
    shell_rt_join(&sh);
    shell_req_stop(&sh);
    while (shell_nrt_poll(&sh) == SHELL_POLL_RECORDS)
        ;
    shell_nrt_requests(&sh);
    shell_nrt_status(&sh);
    if (!sh.o.quiet)
        fprintf(stderr,
                "press-runtime: %s: %llu cycles, %lu frames lost, %lu overruns, %lu records "
                "written, %lu records dropped, longest exchange %.0f us, final state %s\n",
                sh.o.press, (unsigned long long)atomic_load(&sh.stats->cycles), sh.last.frames_lost,
                (unsigned long)atomic_load(&sh.stats->overruns), sh.records_written,
                spsc_dropped(&sh.rt.records), hist_max_us(&sh.stats->exchange),
                plc_state_name(sh.last.axis_state));
    if (!sh.lockstep && !sh.o.quiet) {
        fprintf(stderr, "press-runtime: feedback age (cycles since the answered one):");
        for (int i = 1; i < 8; i++)
            fprintf(stderr, " %d%s: %lu", i, i == 7 ? "+" : "",
                    (unsigned long)atomic_load(&sh.stats->echo_age[i]));
        fprintf(stderr, "; longest DDS write %.0f us, take %.0f us\n",
                (double)atomic_load(&sh.stats->write_max_ns) * 1e-3,
                (double)atomic_load(&sh.stats->take_max_ns) * 1e-3);
    }
    rc = 0;
err_thread:
    shell_nrt_fini(&sh);
    if (sh.trace != NULL)
        fclose(sh.trace);
err_dds:
    if (sh.pp > 0)
        dds_delete(sh.pp);
    shell_rt_fini(&sh);
    free(sh.stats);
err_stats:
    rt_fini(&sh.rt);
err_rt:
    return rc;
}
