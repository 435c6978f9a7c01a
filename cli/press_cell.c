/* press-cell: one command that runs the whole press cell. It starts press-plant, press-runtime
 * and (with --hmi) press-hmi-bridge as children on a fresh DDS domain, waits for discovery,
 * uploads the profile, powers on, homes, runs the strokes, stops at TDC, shuts the children down
 * in order and writes the evidence (cycles.csv, summary.json, plots) to the output folder.
 *
 * The sequence is a fixed list of steps (main), each waiting on the runtime's RuntimeStatus while
 * supervising the children; any failure ends in the same shutdown path with an exit code that
 * says what failed (see usage()). */
#include <errno.h>
#include <math.h>
#include <signal.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <time.h>
#include <unistd.h>

#include "cell_multi.h"
#include "cell_proc.h"
#include "cell_report.h"
#include "client.h"
#include "press/cfg.h"
#include "press/fileio.h"
#include "press/opt.h"
#include "press/profile.h"

#ifndef PRESS_SOURCE_DIR
#define PRESS_SOURCE_DIR "."
#endif

/* Exit codes: the number, the name and what it means (usage() and the last line of a failed run
 * print the text). */
#define CELL_EXIT_LIST(X)                                                                          \
    X(0, CELL_OK, "ok")                                                                            \
    X(1, CELL_EOUTPUT, "the output folder or a report could not be written")                       \
    X(2, CELL_EUSAGE, "usage error, or the config or profile file cannot be read")                 \
    X(3, CELL_ESTART, "a child failed to start (or ended before the cell was up)")                 \
    X(4, CELL_ECHILD, "a child died while the cell was running (the others are stopped)")          \
    X(5, CELL_ETIMEOUT, "timeout: no runtime status, no answer to a command, or no progress")      \
    X(6, CELL_EFAULT, "the press faulted (ErrorStop) or refused a command (not with --live)")      \
    X(7, CELL_EPROFILE, "the runtime rejected the profile")                                        \
    X(8, CELL_EINTR, "interrupted before the strokes were done")

enum {
#define CELL_EXIT_ENUM(num, name, text) name = num,
    CELL_EXIT_LIST(CELL_EXIT_ENUM)
#undef CELL_EXIT_ENUM
};

static const char *cell_exit_str(int rc)
{
    switch (rc) {
#define CELL_EXIT_CASE(num, name, text)                                                            \
    case num:                                                                                      \
        return text;
        CELL_EXIT_LIST(CELL_EXIT_CASE)
#undef CELL_EXIT_CASE
    }
    return "unknown";
}

enum { CHILD_PLANT, CHILD_RUNTIME, CHILD_HMI, CHILD_COUNT };

/* How long press-runtime waits for each plant answer in lockstep (its default is 200 ms). The
 * live cell, paced to real time for an operator, waits longer: on this shared 2-vCPU VM single
 * answers took up to 1.9 s under load (a soak's longest exchange), and in lockstep a slow answer
 * only delays both sides; a dead plant ends the cell at once (a dead child), a hung one is
 * noticed after the watchdog's cycles of these. */
#define CELL_LOCKSTEP_TIMEOUT_MS      "2000"
#define CELL_LIVE_LOCKSTEP_TIMEOUT_MS "5000"
/* Realtime mode runs both 1 kHz clocks on this machine's kernel, which is not PREEMPT_RT: single
 * stalls of several (under load, tens of) milliseconds happen (shared/notes: cyclictest max
 * 2.7-8.8 ms; measured here up to ~20 ms). The cell widens the runtime's watchdog and the
 * drive's process-data-loss limit for that, and counts every lost frame; the config's values
 * (3 and 5 cycles) stay the ones for lockstep and for an installation on a realtime kernel.
 * --runtime-arg / --plant-arg given later override these. */
#define CELL_RT_WATCHDOG_CYCLES "50"
#define CELL_RT_PD_LOSS_CYCLES  "60"

#define CELL_FWD_MAX 128

typedef struct cell_opts {
    const char *config;
    const char *profile;
    const char *press_id;
    const char *mode;
    const char *out;
    const char *listen;
    const char *cpu; /* lockstep: "auto" (default), "none" or a CPU number */
    unsigned long strokes;
    bool live, hmi, demo;
    bool mode_given; /* --mode on the command line (else --live picks it, see pick_live_mode) */
    bool paced;      /* lockstep paced to real time (--live on a kernel without PREEMPT_RT) */
    int domain;
    double timeout_s;
    const char *plant_args[16]; /* extra arguments for press-plant (fault injection, ...) */
    int n_plant_args;
    const char *runtime_args[16];
    int n_runtime_args;
    const char *dds_config; /* --dds-config FILE, for every child (NULL: the loopback file) */
    const char *security;   /* --security DIR: each child its role DIR/<role>, the cell engineer */
    int presses;            /* --presses N: N presses in one cell (cell_multi.c); 1: this one */
    bool press_given;
    /* argv without --presses/--press/--domain/--out/--listen, for cell_multi (which takes at
     * most 96 arguments: more make n_fwd exceed them, and cell_multi_run refuses). */
    const char *fwd[CELL_FWD_MAX];
    int n_fwd;
} cell_opts_t;

typedef struct cell {
    cell_opts_t o;
    cfg_press_t cfg;
    char out_dir[512];
    char csv_path[600];
    char profile_name[65];
    int domain, domain_fd;
    int cpu;          /* lockstep: the CPU of the exchange (-1: where the kernel puts it) */
    char cpu_arg[16]; /* its --cpu value for the children */
    proc_t child[CHILD_COUNT];
    bool up; /* discovery done: a child ending now is a crash (4), not a start failure */
    client_t cl;
    bool cl_open;
    char last_alarm[300];
    /* The production run, for the summary. */
    double cycle_time_s;
    unsigned long stroke0;
    uint64_t cycle0, cycle1;
    double wall0, wall1;
    /* Simulation speed: the first and the last status whose cycle moved, stamped with the
     * runtime's clock (so the 10 Hz delivery of the status does not enter the figure). */
    uint64_t speed_cycle[2];
    int64_t speed_ns[2];
    bool speed_started;
    bool progress_tty;
    bool progress_shown;
    double progress_last; /* when the progress line was last drawn */
} cell_t;

static volatile sig_atomic_t interrupts;

static void on_signal(int sig)
{
    (void)sig;
    interrupts++;
}

enum {
    O_HELP,
    O_CONFIG,
    O_PROFILE,
    O_MODE,
    O_OUT,
    O_LIVE,
    O_STROKES,
    O_HMI,
    O_LISTEN,
    O_PRESS,
    O_DOMAIN,
    O_TIMEOUT,
    O_DEMO,
    O_CPU,
    O_PLANT_ARG,
    O_RUNTIME_ARG,
    O_DDS_CONFIG,
    O_SECURITY,
    O_PRESSES,
};

static const opt_t options[] = {
    OPT_HELP_ROW(O_HELP),
    {O_CONFIG, "config", OPT_ARG, 0, "FILE",
     "the press (default: $PRESS_CONFIG, else config/press-50t.ini)"},
    {O_PROFILE, "profile", OPT_ARG, 0, "FILE",
     "the motion (default: " PRESS_SOURCE_DIR "/profiles/soft-motion.json)"},
    {O_MODE, "mode", OPT_ARG, 0, "M",
     "lockstep (deterministic, faster than real time; the runtime waits\n"
     "up to " CELL_LOCKSTEP_TIMEOUT_MS " ms for each plant answer; default)\n"
     "or realtime (1 kHz clocks; on a kernel without PREEMPT_RT the\n"
     "runtime's watchdog is widened to " CELL_RT_WATCHDOG_CYCLES " cycles and the drive's\n"
     "process-data loss to " CELL_RT_PD_LOSS_CYCLES " cycles; every lost frame is counted)"},
    {O_OUT, "out", OPT_ARG, 0, "DIR",
     "output folder (default: out/cell-<date>-<time>): cycles.csv (every\n"
     "PressState), summary.json, *.png plots, the children's logs"},
    {O_LIVE, "live", OPT_FLAG, 0, NULL,
     "run until Ctrl-C or SIGTERM (stop at TDC, then shut down) or a\n"
     "child dies; ErrorStop, drive faults and refused commands leave the\n"
     "cell up for the operator (reset from the web HMI or `pressctl cmd\n"
     "reset`). Without --mode: realtime on a PREEMPT_RT kernel, else\n"
     "lockstep paced to real time (the plant steps on the runtime's\n"
     "frames; it waits up to " CELL_LIVE_LOCKSTEP_TIMEOUT_MS " ms for each answer)"},
    {O_STROKES, "strokes", OPT_ARG, 0, "N",
     "run N strokes, 1..1000000 (default 3), then stop at TDC and shut down"},
    {O_HMI, "hmi", OPT_FLAG, 0, NULL,
     "also start press-hmi-bridge on --listen (default 127.0.0.1:8080)"},
    {O_LISTEN, "listen", OPT_ARG, 0, "ADDR", "the bridge's address (with --hmi)"},
    {O_PRESS, "press", OPT_ARG, 0, "ID", "the press id of every child and topic (default press-1)"},
    {O_DOMAIN, "domain", OPT_ARG, 0, "N",
     "DDS domain, 0..230 (default: a free one, reserved for this run)"},
    {O_TIMEOUT, "timeout", OPT_ARG, 0, "S",
     "discovery, answer and progress timeout, (0, 3600] s (default 20)"},
    {O_DEMO, "demo", OPT_FLAG, 0, NULL,
     "3 soft-motion strokes in lockstep and a table beside the paper"},
    {O_CPU, "cpu", OPT_ARG, 0, "C",
     "lockstep: the CPU press-runtime and press-plant run the exchange on\n"
     "(one CPU: no wake-up across CPUs per frame); auto (default) takes\n"
     "the idlest allowed CPU when there are two or more, none leaves it\n"
     "to the kernel; the runtime's clients and recording use the others"},
    {O_PLANT_ARG, "plant-arg", OPT_ARG, 0, "ARG",
     "pass ARG on to press-plant (repeatable, at most 16, in order);\n"
     "--plant-arg --ideal also gives press-runtime --rigid"},
    {O_RUNTIME_ARG, "runtime-arg", OPT_ARG, 0, "ARG",
     "pass ARG on to press-runtime (repeatable, at most 16, in order)"},
    {O_DDS_CONFIG, "dds-config", OPT_ARG, 0, "FILE",
     "Cyclone DDS network configuration for the cell and every child\n"
     "(default config/cyclonedds-local.xml, loopback)"},
    {O_SECURITY, "security", OPT_ARG, 0, "DIR",
     "DDS Security with the PKI in DIR (make pki DIR=...): press-plant as\n"
     "DIR/plant, press-runtime as DIR/runtime, the bridge as DIR/bridge,\n"
     "this program (uploads, commands) as DIR/engineer; default none: the\n"
     "domain is open"},
    {O_PRESSES, "presses", OPT_ARG, 0, "N",
     "N presses (2..8) in one cell on one domain: press-1 .. press-N, each\n"
     "a cell of its own (OUT/press-K: its summary, recording and logs;\n"
     "with --hmi its bridge on the --listen port + K - 1); each summary\n"
     "is printed; the exit code is the first press's that failed"},
    OPT_END_ROW,
};

#define CELL_EXIT_HELP(num, name, text) "  " #num " " text "\n"
static const opt_spec_t spec = {
    "press-cell",
    "[--config FILE] [--profile FILE] [--strokes N | --live]\n"
    "                  [--mode lockstep|realtime] [--out DIR] [--hmi [--listen ADDR]]\n"
    "                  [--domain N] [--press ID] [--timeout S] [--demo] [--cpu auto|none|N]\n"
    "                  [--plant-arg ARG]... [--runtime-arg ARG]...\n"
    "                  [--dds-config FILE] [--security DIR] [--presses N]",
    "\n"
    "Runs the press cell: press-plant, press-runtime and with --hmi press-hmi-bridge (from\n"
    "this program's folder) on a fresh DDS domain; uploads the profile, powers on, homes,\n"
    "runs N strokes (default 3) or until Ctrl-C (--live), stops at TDC and shuts down.",
    options,
    "exit codes:\n" CELL_EXIT_LIST(CELL_EXIT_HELP),
    0};
#undef CELL_EXIT_HELP

/* The options a sub-cell of --presses N gets its own value of (cell_multi.c). */
static bool own_for_multi(int id)
{
    return id == O_PRESSES || id == O_PRESS || id == O_DOMAIN || id == O_OUT || id == O_LISTEN;
}

static int parse_opts(int argc, char **argv, cell_opts_t *o)
{
    memset(o, 0, sizeof *o);
    o->config = cfg_default_path();
    o->profile = PRESS_SOURCE_DIR "/profiles/soft-motion.json";
    o->press_id = "press-1";
    o->mode = "lockstep";
    o->listen = "127.0.0.1:8080";
    o->cpu = "auto";
    o->strokes = 3;
    o->domain = -1;
    o->timeout_s = 20;
    bool strokes_given = false;
    /* The arguments as given, without the ones each sub-cell gets its own value of. */
    o->fwd[o->n_fwd++] = argv[0];
    opt_parser_t p;
    if (opt_init(&p, &spec) != OPT_OK) {
        fprintf(stderr, "%s\n", p.err);
        return CELL_EUSAGE;
    }
    const char *v;
    for (;;) {
        int from = opt_index() > 0 ? opt_index() : 1;
        int id = opt_next(&p, argc, argv, &v);
        if (id == OPT_END)
            break;
        if (id >= 0 && !own_for_multi(id)) {
            for (int i = from; i < opt_index(); i++) {
                if (o->n_fwd < CELL_FWD_MAX - 1)
                    o->fwd[o->n_fwd++] = argv[i];
                else
                    o->n_fwd = CELL_FWD_MAX; /* too many for cell_multi_run */
            }
        }
        long long n = 0;
        opt_err_t e = OPT_OK;
        switch (id) {
        case O_HELP:
            opt_print_help(&spec, stdout);
            exit(0);
        case O_CONFIG:
            o->config = v;
            break;
        case O_PROFILE:
            o->profile = v;
            break;
        case O_PRESS:
            o->press_id = v;
            o->press_given = true;
            break;
        case O_PRESSES:
            e = opt_arg_integer(&p, v, 1, 8, &n), o->presses = (int)n;
            break;
        case O_OUT:
            o->out = v;
            break;
        case O_LISTEN:
            o->listen = v;
            break;
        case O_CPU:
            o->cpu = v;
            if (strcmp(v, "auto") != 0 && strcmp(v, "none") != 0 &&
                opt_integer("--cpu", v, 0, CPU_SETSIZE - 1, &n, p.err, sizeof p.err) != OPT_OK) {
                fprintf(stderr, "press-cell: --cpu %s: auto, none or a CPU number in [0, %d]\n", v,
                        CPU_SETSIZE - 1);
                return CELL_EUSAGE;
            }
            break;
        case O_MODE:
            o->mode = v;
            o->mode_given = true;
            if (strcmp(o->mode, "lockstep") != 0 && strcmp(o->mode, "realtime") != 0) {
                fprintf(stderr, "press-cell: --mode %s: lockstep or realtime\n", o->mode);
                return CELL_EUSAGE;
            }
            break;
        case O_STROKES:
            e = opt_arg_integer(&p, v, 1, 1000000, &n), o->strokes = (unsigned long)n;
            strokes_given = true;
            break;
        case O_DOMAIN:
            e = opt_arg_integer(&p, v, 0, 230, &n), o->domain = (int)n;
            break;
        case O_TIMEOUT:
            e = opt_arg_number(&p, v, 0, 3600, &o->timeout_s);
            if (e == OPT_OK && !(o->timeout_s > 0)) {
                fprintf(stderr, "press-cell: --timeout %s: seconds in (0, 3600]\n", v);
                return CELL_EUSAGE;
            }
            break;
        case O_PLANT_ARG:
        case O_RUNTIME_ARG: {
            bool plant = id == O_PLANT_ARG;
            int *k = plant ? &o->n_plant_args : &o->n_runtime_args;
            if (*k >= 16) {
                fprintf(stderr, "press-cell: too many %s (at most 16)\n", p.flag);
                return CELL_EUSAGE;
            }
            (plant ? o->plant_args : o->runtime_args)[(*k)++] = v;
            break;
        }
        case O_DDS_CONFIG:
            o->dds_config = v;
            if (pdds_set_config("press-cell", o->dds_config) != 0)
                return CELL_EUSAGE;
            break;
        case O_SECURITY: {
            o->security = v;
            char own[4096];
            snprintf(own, sizeof own, "%s/engineer", o->security);
            if (pdds_set_security("press-cell", own) != 0)
                return CELL_EUSAGE;
            break;
        }
        case O_LIVE:
            o->live = true;
            break;
        case O_HMI:
            o->hmi = true;
            break;
        case O_DEMO:
            o->demo = true;
            break;
        default: /* OPT_ERROR */
            e = p.e;
            break;
        }
        if (e != OPT_OK) {
            fprintf(stderr, "%s\n", p.err);
            return CELL_EUSAGE;
        }
    }
    if (o->presses > 1 && (o->press_given || o->demo)) {
        fprintf(stderr, "press-cell: --presses N names the presses press-1 .. press-N; drop "
                        "--press/--demo\n");
        return CELL_EUSAGE;
    }
    if (o->live && strokes_given) {
        fprintf(stderr, "press-cell: --strokes N or --live, not both\n");
        return CELL_EUSAGE;
    }
    if (strcmp(o->mode, "lockstep") != 0 && strcmp(o->cpu, "auto") != 0) {
        fprintf(stderr, "press-cell: --cpu is for lockstep (in realtime mode --runtime-arg --cpu "
                        "--runtime-arg N pins the runtime's cycle thread)\n");
        return CELL_EUSAGE;
    }
    if (o->demo && (o->live || strcmp(o->mode, "lockstep") != 0)) {
        fprintf(stderr, "press-cell: --demo runs 3 strokes in lockstep; drop --live/--mode\n");
        return CELL_EUSAGE;
    }
    /* --live without --mode: the 1 kHz clocks where the kernel can hold them (PREEMPT_RT),
     * else lockstep paced to real time: the plant still steps on the runtime's frames, so a
     * stall of the host delays both sides alike instead of tripping the press. */
    if (o->live && !o->mode_given) {
        o->mode = pdds_kernel_is_rt() ? "realtime" : "lockstep";
        o->paced = !pdds_kernel_is_rt();
    }
    return CELL_OK;
}

/* mkdir -p */
static int make_dirs(const char *path)
{
    char buf[512];
    snprintf(buf, sizeof buf, "%s", path);
    for (char *p = buf + 1; *p; p++) {
        if (*p != '/')
            continue;
        *p = '\0';
        if (mkdir(buf, 0755) != 0 && errno != EEXIST)
            return -1;
        *p = '/';
    }
    if (mkdir(buf, 0755) != 0 && errno != EEXIST)
        return -1;
    return 0;
}

/* ---- children --------------------------------------------------------------------------- */

static int spawn_child(cell_t *c, int which, const char *prog, const char *const extra[],
                       int n_extra)
{
    char dir[512], path[600], log[700], dom[16];
    if (proc_self_dir(dir, sizeof dir) != 0) {
        fprintf(stderr, "press-cell: cannot find my own folder (/proc/self/exe)\n");
        return CELL_ESTART;
    }
    snprintf(path, sizeof path, "%s/%s", dir, prog);
    snprintf(log, sizeof log, "%s/%s.log", c->out_dir, prog);
    snprintf(dom, sizeof dom, "%d", c->domain);
    const char *argv[48];
    int n = 0;
    argv[n++] = path;
    argv[n++] = "--config";
    argv[n++] = c->o.config;
    argv[n++] = "--press";
    argv[n++] = c->o.press_id;
    argv[n++] = "--domain";
    argv[n++] = dom;
    if (which != CHILD_HMI) {
        argv[n++] = "--mode";
        argv[n++] = c->o.mode;
    }
    static const char *const roles[CHILD_COUNT] = {
        [CHILD_PLANT] = "plant", [CHILD_RUNTIME] = "runtime", [CHILD_HMI] = "bridge"};
    char role[4200];
    if (c->o.dds_config != NULL) {
        argv[n++] = "--dds-config";
        argv[n++] = c->o.dds_config;
    }
    if (c->o.security != NULL) {
        snprintf(role, sizeof role, "%s/%s", c->o.security, roles[which]);
        argv[n++] = "--security";
        argv[n++] = role;
    }
    for (int i = 0; i < n_extra; i++)
        argv[n++] = extra[i];
    argv[n] = NULL;
    char err[700];
    if (proc_spawn(&c->child[which], prog, (char *const *)argv, log, err, sizeof err) != 0) {
        fprintf(stderr, "press-cell: %s\n", err);
        return CELL_ESTART;
    }
    return CELL_OK;
}

/* Starts the plant (plant_only) or the runtime and the bridge. */
static int start_children(cell_t *c, bool plant_only)
{
    char state_dir[600];
    snprintf(state_dir, sizeof state_dir, "%s/state", c->out_dir);
    const char *plant[24] = {"--profile", c->o.profile};
    int np = 2;
    if (c->cpu >= 0) {
        plant[np++] = "--cpu";
        plant[np++] = c->cpu_arg;
    }
    bool widen = strcmp(c->o.mode, "realtime") == 0 && !pdds_kernel_is_rt();
    if (widen) {
        plant[np++] = "--pd-loss-cycles";
        plant[np++] = CELL_RT_PD_LOSS_CYCLES;
    }
    for (int i = 0; i < c->o.n_plant_args; i++)
        plant[np++] = c->o.plant_args[i];
    const char *rt[32] = {"--record", c->csv_path, "--state-dir", state_dir};
    int nr = 4;
    if (c->cpu >= 0) {
        rt[nr++] = "--cpu";
        rt[nr++] = c->cpu_arg;
    }
    if (strcmp(c->o.mode, "lockstep") == 0) {
        /* Lockstep is for reproducible runs: on a loaded machine the simulation should slow
         * down, not count a slow answer as a lost frame (that would make two runs differ). */
        rt[nr++] = "--lockstep-timeout-ms";
        rt[nr++] = c->o.paced ? CELL_LIVE_LOCKSTEP_TIMEOUT_MS : CELL_LOCKSTEP_TIMEOUT_MS;
        if (c->o.paced) {
            /* A frame or answer lost on a loaded machine is sent again, not counted lost: three
             * in a row tripped the watchdog of a 30-minute soak at 0.12 x real time. */
            rt[nr++] = "--lockstep-resend-ms";
            rt[nr++] = "100";
        }
        if (c->o.paced) {
            rt[nr++] = "--lockstep-max-speed";
            rt[nr++] = "1";
        }
    } else if (widen) {
        rt[nr++] = "--watchdog-cycles";
        rt[nr++] = CELL_RT_WATCHDOG_CYCLES;
    }
    /* The ideal plant's train and frame do not deflect: the runtime is told the press is rigid,
     * else its compliance feedforward would add a wind-up that is not there. */
    for (int i = 0; i < c->o.n_plant_args; i++)
        if (strcmp(c->o.plant_args[i], "--ideal") == 0) {
            rt[nr++] = "--rigid";
            break;
        }
    for (int i = 0; i < c->o.n_runtime_args; i++)
        rt[nr++] = c->o.runtime_args[i];
    const char *hmi[2] = {"--listen", c->o.listen};
    int rc = plant_only ? spawn_child(c, CHILD_PLANT, "press-plant", plant, np)
                        : spawn_child(c, CHILD_RUNTIME, "press-runtime", rt, nr);
    if (rc == CELL_OK && !plant_only && c->o.hmi)
        rc = spawn_child(c, CHILD_HMI, "press-hmi-bridge", hmi, 2);
    return rc;
}

/* Stops the children in an order that keeps the evidence: the bridge, then the runtime (which
 * flushes cycles.csv on SIGTERM), then the plant. */
static void stop_children(cell_t *c)
{
    static const int order[CHILD_COUNT] = {CHILD_HMI, CHILD_RUNTIME, CHILD_PLANT};
    for (int i = 0; i < CHILD_COUNT; i++) {
        proc_t *p = &c->child[order[i]];
        if (p->pid <= 0)
            continue;
        bool was_running = !proc_poll(p);
        if (proc_stop(p, 5.0))
            fprintf(stderr, "press-cell: %s (pid %ld) ignored SIGTERM for 5 s; killed\n", p->name,
                    (long)p->pid);
        else if (was_running && WIFEXITED(p->status) && WEXITSTATUS(p->status) != 0)
            fprintf(stderr, "press-cell: %s exited with status %d at shutdown\n", p->name,
                    WEXITSTATUS(p->status));
    }
}

/* ---- supervision ------------------------------------------------------------------------ */

static void end_progress(cell_t *c)
{
    if (c->progress_shown && c->progress_tty)
        fputc('\n', stderr);
    c->progress_shown = false;
}

/* Checks the children; a child that ended is a start failure before discovery and a crash after.
 * Also prints alarms as they come. Returns CELL_OK or the exit code. */
static int supervise(cell_t *c)
{
    for (int i = 0; i < CHILD_COUNT; i++) {
        proc_t *p = &c->child[i];
        if (p->pid > 0 && p->running && proc_poll(p)) {
            char d[200];
            proc_describe(p, d, sizeof d);
            end_progress(c);
            fprintf(stderr, "press-cell: %s%s\n", d,
                    c->up ? " while the cell was running" : " during start-up");
            proc_tail_log(p, 8);
            return c->up ? CELL_ECHILD : CELL_ESTART;
        }
    }
    if (c->cl_open) {
        press_Alarm al;
        void *buf[1] = {&al};
        dds_sample_info_t si;
        while (dds_take(c->cl.rd_alarm, buf, &si, 1, 1) > 0) {
            if (!si.valid_data || strcmp(al.press_id, c->cl.press_id) != 0)
                continue;
            end_progress(c);
            if (al.severity == press_SEV_INFO) {
                fprintf(stderr, "press-cell: info: %s\n", al.message);
                continue;
            }
            fprintf(stderr, "press-cell: alarm %lu %s: %s\n", (unsigned long)al.code,
                    al.active ? "raised" : "cleared", al.message);
            if (al.active)
                snprintf(c->last_alarm, sizeof c->last_alarm, "%s", al.message);
        }
    }
    return CELL_OK;
}

typedef bool (*cell_cond_t)(const cell_t *c, const void *arg);

/* Waits until cond holds on the newest RuntimeStatus, supervising the children. An ErrorStop is
 * a fault. `what` names the wait in messages; NULL makes a timeout silent (the caller has a
 * fallback). Returns CELL_OK or the exit code. */
static int wait_for(cell_t *c, cell_cond_t cond, const void *arg, double timeout_s,
                    const char *what)
{
    double end = client_now_s() + timeout_s;
    for (;;) {
        int rc = supervise(c);
        if (rc != CELL_OK)
            return rc;
        if (c->cl_open) {
            client_poll_status(&c->cl);
            if (c->cl.n_status > 0 && c->cl.status.axis_state == press_AXIS_ERROR_STOP) {
                fprintf(stderr, "press-cell: the press went to ErrorStop while %s%s%s\n",
                        what ? what : "starting", c->last_alarm[0] ? ": " : "", c->last_alarm);
                return CELL_EFAULT;
            }
        }
        if (cond(c, arg))
            return CELL_OK;
        if (interrupts > 0) {
            fprintf(stderr, "press-cell: interrupted while %s\n", what);
            return CELL_EINTR;
        }
        if (client_now_s() > end) {
            if (what != NULL)
                fprintf(stderr, "press-cell: timeout after %.1f s while %s\n", timeout_s, what);
            return CELL_ETIMEOUT;
        }
        client_sleep_ms(20);
    }
}

static bool have_status(const cell_t *c, const void *arg)
{
    (void)arg;
    return c->cl.n_status > 0;
}

static bool in_axis_state(const cell_t *c, const void *arg)
{
    return c->cl.n_status > 0 && c->cl.status.axis_state == *(const press_AxisState *)arg;
}

static bool homed_at_standstill(const cell_t *c, const void *arg)
{
    (void)arg;
    return c->cl.n_status > 0 && c->cl.status.homed &&
           c->cl.status.axis_state == press_AXIS_STANDSTILL;
}

/* The uploaded profile is active, or queued to become active at the next TDC. */
static bool profile_selected(const cell_t *c, const void *arg)
{
    (void)arg;
    return c->cl.n_status > 0 && (strcmp(c->cl.status.active_profile, c->profile_name) == 0 ||
                                  strcmp(c->cl.status.queued_profile, c->profile_name) == 0);
}

/* Sends a command; a refusal is a fault (exit 6), no answer a timeout (exit 5). */
static int command(cell_t *c, press_CommandKind kind, uint32_t count, bool continuous)
{
    press_CommandResult r;
    client_rc_t rc = client_command(&c->cl, kind, count, continuous, NULL, &r);
    if (rc == CLIENT_OK)
        return CELL_OK;
    end_progress(c);
    if (rc == CLIENT_REFUSED) {
        fprintf(stderr, "press-cell: the runtime refused %s: %s\n", client_command_str(kind),
                r.reason);
        return CELL_EFAULT;
    }
    fprintf(stderr, "press-cell: %s: %s\n", client_command_str(kind), client_rc_str(rc));
    return CELL_ETIMEOUT;
}

/* Notes the first and the newest status whose cycle moved past the start (see cell_t). */
static void track_speed(cell_t *c)
{
    uint64_t cyc = c->cl.status.cycle;
    if (cyc <= c->cycle0)
        return;
    int i = c->speed_started ? 1 : 0;
    if (i == 1 && cyc == c->speed_cycle[1])
        return;
    c->speed_cycle[i] = cyc;
    c->speed_ns[i] = c->cl.status_src_ns;
    if (!c->speed_started) {
        c->speed_cycle[1] = cyc;
        c->speed_ns[1] = c->cl.status_src_ns;
        c->speed_started = true;
    }
}

/* Simulated seconds per wall-clock second over the run. */
static double sim_speed(const cell_t *c)
{
    double period = c->cfg.runtime.period_s;
    double dt = 1e-9 * (double)(c->speed_ns[1] - c->speed_ns[0]);
    if (c->speed_started && c->speed_cycle[1] > c->speed_cycle[0] && dt > 0)
        return (double)(c->speed_cycle[1] - c->speed_cycle[0]) * period / dt;
    double wall = c->wall1 - c->wall0; /* fewer than two statuses: the cell's own clock */
    return wall > 0 ? (double)(c->cycle1 - c->cycle0) * period / wall : 0;
}

static void progress(cell_t *c, bool force)
{
    double t = client_now_s();
    if (!force && t - c->progress_last < (c->progress_tty ? 0.2 : 2.0))
        return;
    c->progress_last = t;
    const press_RuntimeStatus *s = &c->cl.status;
    double sim = (double)(s->cycle - c->cycle0) * c->cfg.runtime.period_s;
    char speed[32] = "x- real time";
    if (c->speed_started && c->speed_cycle[1] > c->speed_cycle[0])
        snprintf(speed, sizeof speed, "x%.2f real time", sim_speed(c));
    unsigned long done = s->stroke_count - c->stroke0;
    if (c->o.live)
        fprintf(stderr,
                "%sstroke %lu (live, Ctrl-C stops at TDC)  cycles %llu  sim %.1f s  "
                "%s  %s%s",
                c->progress_tty ? "\r" : "", done + 1, (unsigned long long)s->cycle, sim, speed,
                client_axis_state_str(s->axis_state), c->progress_tty ? "\033[K" : "\n");
    else
        fprintf(stderr, "%sstroke %lu/%lu  cycles %llu  sim %.1f s  %s  %s%s",
                c->progress_tty ? "\r" : "", done < c->o.strokes ? done + 1 : c->o.strokes,
                c->o.strokes, (unsigned long long)s->cycle, sim, speed,
                client_axis_state_str(s->axis_state), c->progress_tty ? "\033[K" : "\n");
    c->progress_shown = true;
}

/* Runs the strokes (or until interrupted with --live) and waits for the stop at TDC. */
static int run_strokes(cell_t *c)
{
    c->stroke0 = c->cl.status.stroke_count;
    int rc = command(c, press_CMD_START, c->o.live ? 0 : (uint32_t)c->o.strokes, c->o.live);
    if (rc != CELL_OK)
        return rc;
    c->wall0 = client_now_s();
    c->cycle0 = c->cl.status.cycle;
    uint64_t cycle_accepted = c->cycle0;
    double period = c->cfg.runtime.period_s;
    /* The strokes must be done within their simulated time plus a margin for the start and the
     * stop at TDC; more means the runtime is not running the profile. */
    double sim_limit = ((double)c->o.strokes + 2.0) * c->cycle_time_s + c->o.timeout_s;
    bool moving_seen = false, stop_sent = false;
    unsigned long n_seen = c->cl.n_status;
    double last_status_wall = client_now_s();
    int handled_interrupts = 0;
    for (;;) {
        rc = supervise(c);
        if (rc != CELL_OK)
            return rc;
        const press_RuntimeStatus *s = &c->cl.status;
        if (client_poll_status(&c->cl)) {
            last_status_wall = client_now_s();
            track_speed(c);
        }
        bool fresh = c->cl.n_status > n_seen && s->cycle > cycle_accepted;
        if (s->axis_state == press_AXIS_ERROR_STOP) {
            end_progress(c);
            fprintf(stderr, "press-cell: the press went to ErrorStop in stroke %lu%s%s\n",
                    s->stroke_count - c->stroke0 + 1, c->last_alarm[0] ? ": " : "", c->last_alarm);
            c->cycle1 = s->cycle;
            c->wall1 = client_now_s();
            return CELL_EFAULT;
        }
        if (fresh && s->axis_state != press_AXIS_STANDSTILL)
            moving_seen = true;
        bool counted_done =
            !c->o.live && s->stroke_count - c->stroke0 >= c->o.strokes && s->strokes_remaining == 0;
        if (fresh && s->axis_state == press_AXIS_STANDSTILL &&
            (counted_done || (stop_sent && moving_seen) || (stop_sent && c->o.live))) {
            c->cycle1 = s->cycle;
            c->wall1 = client_now_s();
            progress(c, true);
            end_progress(c);
            return stop_sent && !c->o.live && !counted_done ? CELL_EINTR : CELL_OK;
        }
        if (interrupts > handled_interrupts) {
            handled_interrupts = interrupts;
            if (stop_sent) {
                end_progress(c);
                fprintf(stderr, "press-cell: interrupted again; shutting down now\n");
                return CELL_EINTR;
            }
            end_progress(c);
            fprintf(stderr, "press-cell: stopping at TDC (Ctrl-C again to shut down at once)\n");
            rc = command(c, press_CMD_STOP, 0, false);
            if (rc != CELL_OK)
                return rc;
            stop_sent = true;
        }
        if (client_now_s() - last_status_wall > c->o.timeout_s) {
            end_progress(c);
            fprintf(stderr, "press-cell: no RuntimeStatus for %.1f s; the runtime is stuck\n",
                    c->o.timeout_s);
            return CELL_ETIMEOUT;
        }
        if (!c->o.live && !stop_sent && (double)(s->cycle - c->cycle0) * period > sim_limit) {
            end_progress(c);
            fprintf(stderr,
                    "press-cell: %lu of %lu strokes after %.1f simulated s (expected %.1f s); "
                    "giving up\n",
                    s->stroke_count - c->stroke0, c->o.strokes,
                    (double)(s->cycle - c->cycle0) * period,
                    (double)c->o.strokes * c->cycle_time_s);
            return CELL_ETIMEOUT;
        }
        progress(c, false);
        client_sleep_ms(20);
    }
}

/* ---- live ------------------------------------------------------------------------------ */

static bool axis_moving(press_AxisState st)
{
    return st == press_AXIS_HOMING || st == press_AXIS_DISCRETE_MOTION ||
           st == press_AXIS_SYNCHRONIZED_MOTION || st == press_AXIS_STOPPING;
}

/* --live: runs until Ctrl-C / SIGTERM or a child dies. An ErrorStop, a drive fault or a refused
 * command is the operator's to handle (reset from the web HMI or `pressctl cmd reset`): the cell
 * says so and stays up. Ctrl-C stops a moving press at TDC and then shuts down (a press at rest
 * or in ErrorStop at once); a second Ctrl-C shuts down at once. `started` says whether the
 * start-up sequence ended in continuous strokes. Returns CELL_OK, or CELL_ECHILD when a child
 * died. */
static int run_live(cell_t *c, bool started)
{
    c->stroke0 = c->cl.status.stroke_count;
    c->wall0 = client_now_s();
    c->cycle0 = c->cl.status.cycle;
    press_AxisState shown = started ? press_AXIS_SYNCHRONIZED_MOTION : c->cl.status.axis_state;
    bool stop_sent = false, stale_said = false;
    unsigned long n_at_stop = 0;
    double stop_deadline = 0, last_status_wall = client_now_s();
    int handled = interrupts;
    if (!started || shown == press_AXIS_ERROR_STOP)
        fprintf(stderr,
                "press-cell: the cell stays up (live): reset from the web HMI or "
                "`pressctl cmd reset --domain %d`, then power on, home and start\n",
                c->domain);
    for (;;) {
        int rc = supervise(c);
        if (rc != CELL_OK)
            return rc;
        const press_RuntimeStatus *s = &c->cl.status;
        if (client_poll_status(&c->cl)) {
            last_status_wall = client_now_s();
            stale_said = false;
            track_speed(c);
        }
        c->cycle1 = s->cycle;
        c->wall1 = client_now_s();
        if (s->axis_state != shown) {
            if (s->axis_state == press_AXIS_ERROR_STOP) {
                end_progress(c);
                fprintf(stderr,
                        "press-cell: the press went to ErrorStop%s%s; the cell stays up: reset "
                        "from the web HMI or `pressctl cmd reset --domain %d`\n",
                        c->last_alarm[0] ? ": " : "", c->last_alarm, c->domain);
            }
            shown = s->axis_state;
        }
        if (interrupts > handled) {
            handled = interrupts;
            end_progress(c);
            if (stop_sent || !axis_moving(s->axis_state)) {
                fprintf(stderr, "press-cell: shutting down (axis %s)\n",
                        client_axis_state_str(s->axis_state));
                return CELL_OK;
            }
            fprintf(stderr, "press-cell: stopping at TDC (Ctrl-C again to shut down at once)\n");
            press_CommandResult r;
            client_rc_t crc = client_command(&c->cl, press_CMD_STOP, 0, false, NULL, &r);
            if (crc != CLIENT_OK) {
                fprintf(stderr, "press-cell: stop: %s; shutting down\n",
                        crc == CLIENT_REFUSED ? r.reason : client_rc_str(crc));
                return CELL_OK;
            }
            stop_sent = true;
            n_at_stop = c->cl.n_status;
            stop_deadline = client_now_s() + 2.0 * c->cycle_time_s + c->o.timeout_s;
        }
        if (stop_sent && c->cl.n_status > n_at_stop + 1 && !axis_moving(s->axis_state)) {
            progress(c, true);
            end_progress(c);
            fprintf(stderr, "press-cell: stopped (axis %s); shutting down\n",
                    client_axis_state_str(s->axis_state));
            return CELL_OK;
        }
        if (stop_sent && client_now_s() > stop_deadline) {
            end_progress(c);
            fprintf(stderr, "press-cell: the press did not stop within %.1f s; shutting down\n",
                    2.0 * c->cycle_time_s + c->o.timeout_s);
            return CELL_ETIMEOUT;
        }
        if (!stale_said && client_now_s() - last_status_wall > c->o.timeout_s) {
            end_progress(c);
            fprintf(stderr, "press-cell: no RuntimeStatus for %.1f s (the cell stays up)\n",
                    c->o.timeout_s);
            stale_said = true;
        }
        progress(c, false);
        client_sleep_ms(20);
    }
}

/* ---- the sequence ------------------------------------------------------------------------ */

/* Waits until the plant's DriveOutputs reader is up (seen through a writer of ours that never
 * writes), so that the runtime, started next, finds its drive from its first cycles on. */
static int wait_for_plant(cell_t *c)
{
    /* The plant's DriveInputs writer seen by a reader (under DDS Security the cell, an engineer,
     * may read the process data but not write the drive's outputs). */
    dds_entity_t wr = pdds_reader(c->cl.pp, PDDS_DRIVE_INPUTS);
    if (wr < 0)
        return CELL_ESTART;
    double end = client_now_s() + c->o.timeout_s;
    int rc = CELL_OK;
    while (pdds_wait_matched_reader(wr, 1, 50) != DDS_RETCODE_OK) {
        if ((rc = supervise(c)) != CELL_OK)
            break;
        if (client_now_s() > end) {
            fprintf(stderr, "press-cell: press-plant did not appear on DDS within %.1f s\n",
                    c->o.timeout_s);
            rc = CELL_ETIMEOUT;
            break;
        }
    }
    dds_delete(wr);
    return rc;
}

/* Lockstep: the CPU both children run the exchange on (--cpu; see cell_proc.h). auto takes the
 * idlest of the CPUs press-cell may use over 50 ms, none (or a single CPU) leaves it to the
 * kernel. */
static int choose_cpu(cell_t *c)
{
    c->cpu = -1;
    if (strcmp(c->o.mode, "lockstep") != 0 || strcmp(c->o.cpu, "none") == 0)
        return CELL_OK;
    cpu_set_t allowed;
    if (sched_getaffinity(0, sizeof allowed, &allowed) != 0)
        return CELL_OK; /* placement is an optimisation: without the set, the kernel's */
    if (strcmp(c->o.cpu, "auto") != 0) {
        int n = atoi(c->o.cpu);
        if (!CPU_ISSET((size_t)n, &allowed)) {
            char list[256];
            fprintf(stderr, "press-cell: --cpu %d: not one of the CPUs this process may use (%s)\n",
                    n, pdds_cpu_list(&allowed, list, sizeof list));
            return CELL_EUSAGE;
        }
        c->cpu = n;
    } else if (CPU_COUNT(&allowed) >= 2) {
        static char before[1 << 16], after[1 << 16];
        if (proc_read_stat(before, sizeof before) == 0) {
            client_sleep_ms(50);
            if (proc_read_stat(after, sizeof after) == 0)
                c->cpu = proc_cpu_idlest(before, after, &allowed);
        }
    }
    if (c->cpu >= 0)
        snprintf(c->cpu_arg, sizeof c->cpu_arg, "%d", c->cpu);
    return CELL_OK;
}

static int bring_up(cell_t *c)
{
    int rc = start_children(c, true);
    if (rc != CELL_OK)
        return rc;
    client_config_t cc = {.press_id = c->o.press_id,
                          .domain = c->domain,
                          .timeout_s = c->o.timeout_s,
                          .client_id = NULL};
    char id[33];
    snprintf(id, sizeof id, "press-cell-%ld", (long)getpid());
    cc.client_id = id;
    if (client_init(&c->cl, &cc) != CLIENT_OK) {
        fprintf(stderr, "press-cell: cannot open DDS on domain %d\n", c->domain);
        return CELL_ESTART;
    }
    c->cl_open = true;
    rc = wait_for_plant(c);
    if (rc == CELL_OK)
        rc = start_children(c, false);
    if (rc == CELL_OK)
        rc = wait_for(c, have_status, NULL, c->o.timeout_s, "waiting for press-runtime's status");
    if (rc == CELL_OK)
        c->up = true;
    return rc;
}

static int upload_profile(cell_t *c)
{
    client_upload_result_t r;
    client_rc_t rc = client_upload_file(&c->cl, c->o.profile, false, &r);
    snprintf(c->profile_name, sizeof c->profile_name, "%s", r.name);
    if (rc == CLIENT_REFUSED) {
        fprintf(stderr, "press-cell: the runtime rejected %s:\n%s\n", c->o.profile, r.reasons);
        return CELL_EPROFILE;
    }
    if (rc == CLIENT_EINPUT) {
        fprintf(stderr, "press-cell: %s\n", r.reasons);
        return CELL_EUSAGE;
    }
    if (rc != CLIENT_OK) {
        fprintf(stderr, "press-cell: upload of %s: %s\n", c->o.profile, client_rc_str(rc));
        return CELL_ETIMEOUT;
    }
    c->cycle_time_s = r.figures.cycle_time_s;
    printf("press-cell: profile '%s' accepted: cycle %.3f s, %.1f spm, crank speed max %.2f "
           "rad/s, motor RMS %.1f Nm\n",
           r.name, r.figures.cycle_time_s, r.figures.spm, r.figures.crank_speed_max_rad_s,
           r.figures.motor_torque_rms_Nm);
    /* Stored, then selected by a command: the runtime takes commands (and a posted profile) in
     * its cycle, and in lockstep no cycle runs while it is idle, so a command is what fixes the
     * cycle at which the profile becomes active; the same in every run. */
    press_CommandResult cr;
    client_rc_t crc = client_command(&c->cl, press_CMD_SELECT, 0, false, c->profile_name, &cr);
    if (crc == CLIENT_REFUSED) {
        fprintf(stderr, "press-cell: the runtime refused to select '%s': %s\n", c->profile_name,
                cr.reason);
        return CELL_EFAULT;
    }
    if (crc != CLIENT_OK) {
        fprintf(stderr, "press-cell: select %s: %s\n", c->profile_name, client_rc_str(crc));
        return CELL_ETIMEOUT;
    }
    return wait_for(c, profile_selected, NULL, c->o.timeout_s,
                    "waiting for the profile to be active");
}

/* Lockstep: waits until the chain of cycles has come to rest (two new RuntimeStatus samples,
 * 100 ms apart, with the same cycle), so that the next command lands on the cycle after the rest
 * whatever the answer and status delays: a Standstill is reported some cycles before the crank
 * is calm and the chain stops, and a command that arrived in between would land on a cycle that
 * depends on the machine's timing (two recordings would differ). Realtime: nothing to wait for. */
static int wait_at_rest(cell_t *c)
{
    if (strcmp(c->o.mode, "lockstep") != 0)
        return CELL_OK;
    double end = client_now_s() + 10.0;
    unsigned long n = c->cl.n_status;
    uint64_t cycle = c->cl.status.cycle;
    int same = 0;
    while (same < 2 && client_now_s() < end) {
        int rc = supervise(c);
        if (rc != CELL_OK)
            return rc;
        client_poll_status(&c->cl);
        if (c->cl.n_status != n) {
            same = c->cl.status.cycle == cycle ? same + 1 : 0;
            cycle = c->cl.status.cycle;
            n = c->cl.n_status;
        }
        client_sleep_ms(20);
    }
    return CELL_OK;
}

static int power_on_and_home(cell_t *c)
{
    press_AxisState standstill = press_AXIS_STANDSTILL;
    int rc = command(c, press_CMD_POWER_ON, 0, false);
    if (rc == CELL_OK)
        rc = wait_for(c, in_axis_state, &standstill, c->o.timeout_s, "powering on");
    if (rc == CELL_OK)
        rc = wait_at_rest(c);
    if (rc == CELL_OK)
        rc = command(c, press_CMD_HOME, 0, false);
    if (rc == CELL_OK) {
        /* The status may still show the standstill from before the command: give homing a
         * moment to be seen before waiting for its end. */
        unsigned long n = c->cl.n_status;
        for (int i = 0; i < 50 && c->cl.n_status < n + 2; i++) {
            client_poll_status(&c->cl);
            client_sleep_ms(20);
        }
        rc = wait_for(c, homed_at_standstill, NULL, c->o.timeout_s + 30, "homing");
    }
    if (rc == CELL_OK)
        rc = wait_at_rest(c);
    return rc;
}

static void default_out_dir(char *buf, size_t n)
{
    time_t t = time(NULL);
    struct tm tm;
    localtime_r(&t, &tm);
    char stamp[32];
    strftime(stamp, sizeof stamp, "%Y%m%d-%H%M%S", &tm);
    snprintf(buf, n, "out/cell-%s", stamp);
}

/* The evidence: summary.json and the plots from cycles.csv. */
static int write_report(cell_t *c, report_t *r)
{
    memset(r, 0, sizeof *r);
    char err[600];
    if (report_from_csv(c->csv_path, r, err, sizeof err) != 0) {
        fprintf(stderr, "press-cell: %s\n", err);
        return CELL_EOUTPUT;
    }
    const press_RuntimeStatus *s = &c->cl.status;
    snprintf(r->mode, sizeof r->mode, "%s", c->o.mode);
    snprintf(r->profile, sizeof r->profile, "%s", c->profile_name);
    int ideal = 0; /* press-plant --ideal among the plant's arguments */
    for (int i = 0; i < c->o.n_plant_args; i++)
        ideal |= strcmp(c->o.plant_args[i], "--ideal") == 0;
    snprintf(r->plant, sizeof r->plant, "%s", ideal ? "ideal" : "realistic");
    r->cycle_time_s = c->cycle_time_s;
    r->spm = c->cycle_time_s > 0 ? 60.0 / c->cycle_time_s : 0;
    r->cycles = s->stats.cycles;
    r->overruns = s->stats.overruns;
    r->frames_lost = s->stats.frames_lost;
    r->sim_speed_factor = sim_speed(c);
    snprintf(r->final_state, sizeof r->final_state, "%s", client_axis_state_str(s->axis_state));
    char path[700];
    snprintf(path, sizeof path, "%s/summary.json", c->out_dir);
    if (report_write_json(path, r) != 0) {
        fprintf(stderr, "press-cell: %s: %s\n", path, strerror(errno));
        return CELL_EOUTPUT;
    }
    return CELL_OK;
}

int main(int argc, char **argv)
{
    cell_t c;
    memset(&c, 0, sizeof c);
    c.domain_fd = -1;
    /* Line by line, so that our lines and the children's logs interleave in time order. */
    setvbuf(stdout, NULL, _IOLBF, 0);
    int rc = parse_opts(argc, argv, &c.o);
    if (rc != CELL_OK)
        return rc;
    diag_t d;
    diag_init(&d);
    if (cfg_load(c.o.config, &c.cfg, &d) != 0) {
        for (int i = 0; i < d.n_msgs; i++)
            fprintf(stderr, "press-cell: %s\n", d.msgs[i]);
        diag_fini(&d);
        return CELL_EUSAGE;
    }
    diag_fini(&d);
    if (access(c.o.profile, R_OK) != 0) {
        fprintf(stderr, "press-cell: %s: %s\n", c.o.profile, strerror(errno));
        return CELL_EUSAGE;
    }
    if (c.o.out)
        snprintf(c.out_dir, sizeof c.out_dir, "%s", c.o.out);
    else if (c.o.demo)
        snprintf(c.out_dir, sizeof c.out_dir, "out/demo");
    else
        default_out_dir(c.out_dir, sizeof c.out_dir);
    if (make_dirs(c.out_dir) != 0) {
        fprintf(stderr, "press-cell: cannot create %s: %s\n", c.out_dir, strerror(errno));
        return CELL_EOUTPUT;
    }
    snprintf(c.csv_path, sizeof c.csv_path, "%s/cycles.csv", c.out_dir);
    unlink(c.csv_path); /* a previous run's recording must not pass for this one's */
    c.domain = c.o.domain >= 0 ? c.o.domain : pdds_domain_reserve(1, 99, &c.domain_fd);
    if (c.domain < 0) {
        fprintf(stderr, "press-cell: no free DDS domain id in [1, 99]\n");
        return CELL_ESTART;
    }
    if (c.o.presses > 1) {
        struct sigaction sm;
        memset(&sm, 0, sizeof sm);
        sm.sa_handler = on_signal;
        sigaction(SIGINT, &sm, NULL);
        sigaction(SIGTERM, &sm, NULL);
        printf("press-cell: %d presses on DDS domain %d, output in %s/press-1 .. press-%d\n",
               c.o.presses, c.domain, c.out_dir, c.o.presses);
        cell_multi_t m = {.presses = c.o.presses,
                          .domain = c.domain,
                          .out = c.out_dir,
                          .listen = c.o.listen,
                          .hmi = c.o.hmi};
        rc = cell_multi_run(&m, c.o.n_fwd, (char **)c.o.fwd, &interrupts);
        if (rc != CELL_OK)
            fprintf(stderr, "press-cell: exit %d: %s\n", rc, cell_exit_str(rc));
        if (c.domain_fd >= 0)
            close(c.domain_fd);
        return rc;
    }
    c.progress_tty = isatty(STDERR_FILENO);
    if ((rc = choose_cpu(&c)) != CELL_OK)
        return rc;

    struct sigaction sa;
    memset(&sa, 0, sizeof sa);
    sa.sa_handler = on_signal;
    sigaction(SIGINT, &sa, NULL);
    sigaction(SIGTERM, &sa, NULL);
    sigaction(SIGHUP, &sa, NULL);
    signal(SIGPIPE, SIG_IGN);

    printf("press-cell: %s, %s, %s on DDS domain %d, output in %s\n", c.o.profile,
           c.o.paced ? "lockstep paced to real time" : c.o.mode,
           c.o.live ? "live" : "counted strokes", c.domain, c.out_dir);
    if (c.o.paced)
        printf("press-cell: this kernel is not PREEMPT_RT: the live cell runs in lockstep paced to "
               "real time (the plant steps on the runtime's frames, so a stall of the machine "
               "delays both alike); --mode realtime runs the 1 kHz clocks\n");
    printf("press-cell: %s\n", pdds_security_banner());
    if (c.cpu >= 0)
        printf("press-cell: press-runtime and press-plant exchange on CPU %d\n", c.cpu);
    if (c.o.hmi)
        printf("press-cell: web HMI at http://%s/\n", c.o.listen);
    fflush(stdout);

    /* The fixed sequence; the first failure skips to the shutdown, except in a live cell, where
     * what the press refuses or faults on is left to the operator. */
    rc = bring_up(&c);
    if (rc == CELL_OK)
        rc = upload_profile(&c);
    if (rc == CELL_OK)
        rc = power_on_and_home(&c);
    if (rc == CELL_OK && !c.o.live)
        rc = run_strokes(&c);
    else if (c.o.live && c.up && rc != CELL_EINTR && rc != CELL_ECHILD) {
        bool started = rc == CELL_OK && command(&c, press_CMD_START, 0, true) == CELL_OK;
        rc = run_live(&c, started);
    }
    bool ran = c.wall1 > c.wall0;
    if (c.cl_open)
        client_poll_status(&c.cl);
    end_progress(&c);
    stop_children(&c);
    if (c.cl_open)
        client_fini(&c.cl);

    /* The evidence, also of a failed run: whatever the runtime recorded goes into summary.json
     * (final_state, frames lost, ...); plots need rows of production strokes. */
    report_t r;
    bool have_csv = access(c.csv_path, R_OK) == 0;
    if (!have_csv && ran) {
        fprintf(stderr, "press-cell: press-runtime left no recording %s: no summary\n", c.csv_path);
        if (rc == CELL_OK)
            rc = CELL_EOUTPUT;
    } else if (have_csv && c.cl.n_status > 0) {
        int rrc = write_report(&c, &r);
        int np = 0;
        char plots[8][512];
        if (rrc == CELL_OK && r.rows_motion > 0) {
            char err[600];
            np = report_plots(c.csv_path, c.out_dir, &c.cfg, plots, 8, err, sizeof err);
            if (np < 0) {
                fprintf(stderr, "press-cell: plots: %s\n", err);
                rrc = CELL_EOUTPUT;
            }
        }
        if (rrc == CELL_OK && ran) {
            printf("\n");
            report_print(stdout, &r, c.o.demo);
        }
        if (rrc == CELL_OK)
            printf("\nwrote %s/summary.json, %s%s\n", c.out_dir, c.csv_path,
                   ran ? "" : " (the strokes did not run)");
        for (int i = 0; i < np; i++)
            printf("wrote %s\n", plots[i]);
        if (rc == CELL_OK)
            rc = rrc;
    }
    if (c.o.demo && rc == CELL_OK) {
        printf("\nThe plant above is %s; the same on the %s plant: build/bin/press-cell --demo%s\n",
               r.plant,
               strcmp(r.plant, "ideal") == 0 ? "realistic" : "ideal (the runtime's own model)",
               strcmp(r.plant, "ideal") == 0 ? "" : " --plant-arg --ideal");
        printf("\nRun the cell live with the web HMI (Ctrl-C stops at TDC):\n"
               "  build/bin/press-cell --live --hmi --mode realtime\n"
               "and open http://%s/ in a browser.\n",
               c.o.listen);
    }
    if (rc != CELL_OK)
        fprintf(stderr, "press-cell: exit %d: %s\n", rc, cell_exit_str(rc));
    if (c.domain_fd >= 0)
        close(c.domain_fd);
    return rc;
}
