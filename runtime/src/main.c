/* press-runtime: the press master. A thin shell around the core (runtime/include/runtime/rt.h):
 * a realtime thread runs the cycle (shell_rt.c), the main thread serves the clients over DDS,
 * compiles and stores profiles and records (shell_nrt.c).
 *
 *   press-runtime [--config FILE] [--press ID] [--domain N] [--mode lockstep|realtime]
 *                 [--state-dir DIR] [--record FILE.csv] [--profile FILE] [--period-us N]
 *                 [--cpu N] [--prio P] [--lockstep-timeout-ms N] [--watchdog-cycles N]
 *                 [--max-cycles N] [--wait listener|waitset] [--lockstep-max-speed X]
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

#include "shell__internal.h"

static volatile sig_atomic_t g_signal; /* the only global: set by the signal handler */

static void on_signal(int sig)
{
    g_signal = sig;
}

static void usage(FILE *f)
{
    fprintf(f, "usage: press-runtime [--config FILE] [--press ID] [--domain N] "
               "[--mode lockstep|realtime]\n"
               "  [--state-dir DIR] [--record FILE.csv] [--profile FILE] [--period-us N] "
               "[--cpu N]\n"
               "  [--prio P] [--lockstep-timeout-ms N] [--watchdog-cycles N] [--max-cycles N]\n"
               "  [--wait listener|waitset] [--lockstep-max-speed X] [--lockstep-resend-ms N]\n"
               "  [--status-retention-s S] [--rigid] [--quiet]\n"
               "\n"
               "  --config FILE          the press (default config/press-50t.ini, $PRESS_CONFIG)\n"
               "  --press ID             press id of every topic (default press-1)\n"
               "  --domain N             DDS domain (default $PRESS_DOMAIN or 0)\n"
               "  --mode M               lockstep (default: each cycle waits for the plant's\n"
               "                         answer; a heartbeat every 100 ms at rest) or realtime\n"
               "  --state-dir DIR        profile store (default $PRESS_STATE_DIR, else\n"
               "                         /tmp/press-runtime/<press id>)\n"
               "  --record FILE.csv      every state record as a CSV row\n"
               "  --profile FILE         compile, store and activate a profile at start\n"
               "  --period-us N          cycle period (default the config's [runtime] period_s)\n"
               "  --cpu N                the CPU of the cycle (lockstep: and of DDS's threads)\n"
               "  --prio P               realtime: SCHED_FIFO priority of the cycle (default 49)\n"
               "  --lockstep-timeout-ms N  lockstep: wait for an answer (default 200 ms)\n"
               "  --lockstep-resend-ms N lockstep: send an unanswered frame again every N ms\n"
               "                         within the timeout (the plant answers a frame it ran\n"
               "                         again without a new cycle; default 0: never)\n"
               "  --watchdog-cycles N    cycles without fresh feedback that lose the link\n"
               "                         (default the config's [runtime] watchdog_cycles)\n"
               "  --max-cycles N         stop after N cycles\n"
               "  --wait W               lockstep: listener (the cycle in Cyclone's callback,\n"
               "                         default) or waitset\n"
               "  --lockstep-max-speed X lockstep: at most X times real time (1: paced)\n"
               "  --status-retention-s S how long a rejected upload's status is kept\n"
               "  --rigid                the press is rigid: no compliance feedforward (the\n"
               "                         config's [control] compliance_ff off; for press-plant\n"
               "                         --ideal, whose train and frame do not deflect)\n"
               "  --quiet                fewer log lines\n");
    fputs(PDDS_OPTIONS_HELP, f);
}

static int num(const char *opt, const char *s, double lo, double hi, double *out)
{
    char err[256];
    int r = cfg_option_number(opt, s, lo, hi, out, err, sizeof err);
    if (r != 0)
        fprintf(stderr, "press-runtime: %s\n", err);
    return r;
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
    o->lockstep_timeout_ms = SHELL_LOCKSTEP_TIMEOUT_MS;
    o->status_retention_s = SHELL_RETENTION_S;
    for (int i = 1; i < argc; i++) {
        const char *a = argv[i], *v = i + 1 < argc ? argv[i + 1] : NULL;
        double x = 0.0;
        int r = 0, used = 1;
        if (!strcmp(a, "--config") && v)
            o->config = v;
        else if (!strcmp(a, "--press") && v)
            o->press = v;
        else if (!strcmp(a, "--mode") && v)
            o->mode = v;
        else if (!strcmp(a, "--state-dir") && v)
            o->state_dir = v;
        else if (!strcmp(a, "--record") && v)
            o->record = v;
        else if (!strcmp(a, "--profile") && v)
            o->profile = v;
        else if (!strcmp(a, "--wait") && v)
            o->wait = v;
        else if (!strcmp(a, "--domain"))
            r = num(a, v, 0, 230, &x), o->domain = (int)x;
        else if (!strcmp(a, "--period-us"))
            r = num(a, v, 100, 10000, &x), o->period_us = (long)x;
        else if (!strcmp(a, "--cpu"))
            r = num(a, v, 0, 1023, &x), o->cpu = (int)x;
        else if (!strcmp(a, "--prio"))
            r = num(a, v, 1, 98, &x), o->prio = (int)x;
        else if (!strcmp(a, "--lockstep-timeout-ms"))
            r = num(a, v, 1, 10000, &x), o->lockstep_timeout_ms = (long)x;
        else if (!strcmp(a, "--lockstep-resend-ms"))
            r = num(a, v, 0, 10000, &x), o->lockstep_resend_ms = (long)x;
        else if (!strcmp(a, "--lockstep-max-speed"))
            r = num(a, v, 0, 1e6, &x), o->lockstep_max_speed = x;
        else if (!strcmp(a, "--watchdog-cycles"))
            r = num(a, v, 1, 1000, &x), o->watchdog_cycles = (unsigned)x;
        else if (!strcmp(a, "--status-retention-s"))
            r = num(a, v, 0, 86400, &x), o->status_retention_s = x;
        else if (!strcmp(a, "--max-cycles"))
            r = num(a, v, 0, 1e15, &x), o->max_cycles = (unsigned long long)x;
        else if (!strcmp(a, "--quiet"))
            o->quiet = 1, used = 0;
        else if (!strcmp(a, "--rigid"))
            o->rigid = 1, used = 0;
        else if ((r = pdds_option("press-runtime", a, v)) != 0)
            r = r < 0 ? -1 : 0;
        else if (!strcmp(a, "--help") || !strcmp(a, "-h")) {
            usage(stdout);
            exit(0);
        } else {
            fprintf(stderr, "press-runtime: unknown or incomplete option %s\n", a);
            usage(stderr);
            return -1;
        }
        if (r != 0)
            return -1;
        i += used;
    }
    if (strcmp(o->mode, "lockstep") != 0 && strcmp(o->mode, "realtime") != 0) {
        fprintf(stderr, "press-runtime: --mode %s: expected lockstep or realtime\n", o->mode);
        return -1;
    }
    if (strcmp(o->wait, "listener") != 0 && strcmp(o->wait, "waitset") != 0) {
        fprintf(stderr, "press-runtime: --wait %s: expected listener or waitset\n", o->wait);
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
     * so that the drive's answers are delivered within the period under normal-priority load. */
    sh->pp = sh->lockstep ? pdds_participant(domain) : pdds_participant_rt(domain, sh->o.prio - 2);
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
    sh->rd_upload = pdds_reader(sh->pp, PDDS_PROFILE_UPLOAD);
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
    if (sh.o.rigid)
        sh.cfg.control.compliance_ff = 0;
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
