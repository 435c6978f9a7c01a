/* bench_cycle: the cost of one press-runtime cycle and the in-process simulation speed, without
 * DDS. The runtime's core (runtime/rt.h) runs against the plant library (plant/plant.h) in one
 * process, exactly as press-runtime and press-plant run in lockstep: the core is powered on,
 * homed and started on continuous strokes of a profile (default soft-motion.json), then N cycles
 * are measured while the press strokes (SynchronizedMotion, forming force included).
 *
 * Measured per cycle: rt_cycle() (all phases of the cycle, the figure press-runtime reports as
 * "compute") and plant_step() (one simulated 1 ms cycle of the drive and mechanism), each with
 * CLOCK_MONOTONIC around the call; quantiles are exact (all samples sorted). The simulation speed
 * is the simulated time over the wall-clock time of the whole loop (core, plant, draining the
 * rings as the non-realtime thread would).
 *
 * Under callgrind (`--callgrind rt` or `--callgrind plant`, with valgrind --collect-atstart=no)
 * only the chosen call is collected during the measured cycles, so the instruction count per
 * cycle is the collected total over N: repeatable from run to run.
 *
 * A benchmark, not a test: it prints one JSON object on stdout and never fails on speed. Exit 1
 * when the press could not be brought into SynchronizedMotion (the figures would be meaningless).
 *
 * `--write-table FILE` writes the 10,000-point profile of the upload benchmark instead: a rotary
 * point table over a 20 s cycle (the crank turns with a cycloidal time law, the ram height is the
 * slider-crank's at each instant), checked with prof_build() before it is written, so that the
 * upload measures an accepted profile; it prints the time prof_build() took (parse, compile,
 * validate: what the runtime does with an upload before it answers).
 *
 * Usage: bench_cycle [--cycles N] [--profile FILE] [--callgrind rt|plant] [--write-table FILE] */
#include <math.h>
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/resource.h>
#include <time.h>

#include "plant/plant.h"
#include "press/cfg.h"
#include "press/kin.h"
#include "press/opt.h"
#include "press/profile.h"
#include "runtime/rt.h"

#include <cmocka.h> /* test_runtime_sim.h's helpers assert; only its copy functions are used */

#include "../test_runtime_sim.h"

#if defined(__has_include)
#if __has_include(<valgrind/callgrind.h>)
#include <valgrind/callgrind.h>
#endif
#endif
#ifndef CALLGRIND_TOGGLE_COLLECT
#define CALLGRIND_TOGGLE_COLLECT
#endif

#define BENCH_SETUP_MAX_CYCLES 60000 /* power on + homing + move to the profile start */
#define BENCH_TABLE_POINTS     10000 /* the upload benchmark's profile (PROF_MAX_POINTS) */
#define BENCH_TABLE_CYCLE_S    20.0

typedef enum bench_collect { COLLECT_NONE, COLLECT_RT, COLLECT_PLANT } bench_collect_t;

typedef struct bench {
    cfg_press_t cfg;
    plant_config_t pc;
    plant_t plant;
    rt_t rt;
    rt_drive_in_t in;
    int have_in;
    rt_drive_out_t out;
    rt_record_t last;
    uint32_t seq;
    uint32_t answered_seq;
    plc_reason_t answer;
} bench_t;

static int64_t now_ns(void)
{
    struct timespec t;
    clock_gettime(CLOCK_MONOTONIC, &t);
    return (int64_t)t.tv_sec * 1000000000LL + t.tv_nsec;
}

/* What press-runtime's non-realtime thread does with the rings: records and events taken,
 * retired profiles freed. */
static void drain(bench_t *b)
{
    rt_record_t r;
    while (rt_pop_record(&b->rt, &r) == 0)
        b->last = r;
    rt_event_t e;
    while (rt_pop_event(&b->rt, &e) == 0)
        if (e.kind == RT_EV_COMMAND) {
            b->answered_seq = e.command.seq;
            b->answer = e.reason;
        }
    rt_profile_t *p;
    while ((p = rt_pop_retired(&b->rt)) != NULL)
        rt_profile_free(p);
}

/* One lockstep cycle; the durations of the two calls go to *t_rt_ns and *t_plant_ns. */
static void step(bench_t *b, bench_collect_t collect, int64_t *t_rt_ns, int64_t *t_plant_ns)
{
    plant_rx_t rx;
    plant_tx_t tx;
    int64_t t0 = now_ns();
    if (collect == COLLECT_RT)
        CALLGRIND_TOGGLE_COLLECT;
    rt_cycle(&b->rt, b->have_in ? &b->in : NULL, &b->out);
    if (collect == COLLECT_RT)
        CALLGRIND_TOGGLE_COLLECT;
    int64_t t1 = now_ns();
    sim_copy_out(&rx, &b->out);
    if (collect == COLLECT_PLANT)
        CALLGRIND_TOGGLE_COLLECT;
    plant_step(&b->plant, &rx, &tx, NULL);
    if (collect == COLLECT_PLANT)
        CALLGRIND_TOGGLE_COLLECT;
    int64_t t2 = now_ns();
    sim_copy_in(&b->in, &tx);
    b->have_in = 1;
    drain(b);
    if (t_rt_ns)
        *t_rt_ns = t1 - t0;
    if (t_plant_ns)
        *t_plant_ns = t2 - t1;
}

/* Posts a command and runs until the core answers it; returns the reason. */
static plc_reason_t command(bench_t *b, plc_cmd_t c, int continuous)
{
    rt_command_t cmd;
    memset(&cmd, 0, sizeof cmd);
    cmd.cmd = c;
    cmd.continuous = continuous;
    cmd.seq = ++b->seq;
    strcpy(cmd.client_id, "bench");
    if (rt_post_command(&b->rt, &cmd) != 0)
        return PLC_R_QUEUE_FULL;
    for (int i = 0; i < 20; i++) {
        step(b, COLLECT_NONE, NULL, NULL);
        if (b->answered_seq == cmd.seq)
            return b->answer;
    }
    return PLC_R_QUEUE_FULL;
}

static int until_state(bench_t *b, plc_state_t st, int max)
{
    for (int i = 0; i < max; i++) {
        step(b, COLLECT_NONE, NULL, NULL);
        if (b->last.axis_state == st)
            return i + 1;
    }
    return -1;
}

/* prof_build() with its problems printed; returns their number (0: *cam is valid). */
static int build(const char *text, size_t len, const char *path, const cfg_press_t *cfg,
                 cam_table_t *cam)
{
    prof_figures_t fig;
    diag_t d;
    diag_init(&d);
    int np = prof_build(text, len, path, cfg, cam, &fig, &d);
    if (np != 0) {
        char buf[2048];
        diag_join(&d, buf, sizeof buf);
        fprintf(stderr, "bench_cycle: %s\n", buf);
    }
    diag_fini(&d);
    return np;
}

static rt_profile_t *load_profile(const cfg_press_t *cfg, const char *path)
{
    static char text[PROF_MAX_FILE_BYTES];
    FILE *f = fopen(path, "rb");
    if (f == NULL) {
        fprintf(stderr, "bench_cycle: cannot open %s\n", path);
        return NULL;
    }
    size_t n = fread(text, 1, sizeof text, f);
    fclose(f);
    cam_table_t cam;
    return build(text, n, path, cfg, &cam) == 0 ? rt_profile_new(&cam) : NULL;
}

static int cmp_i64(const void *a, const void *b)
{
    int64_t x = *(const int64_t *)a, y = *(const int64_t *)b;
    return (x > y) - (x < y);
}

/* The q-quantile of n sorted samples in us (nearest rank). */
static double quantile_us(const int64_t *v, long n, double q)
{
    long i = (long)ceil(q * (double)n) - 1;
    if (i < 0)
        i = 0;
    if (i >= n)
        i = n - 1;
    return (double)v[i] * 1e-3;
}

/* The upload benchmark's profile: BENCH_TABLE_POINTS points (time, ram height) over one crank
 * revolution from TDC to TDC with the cycloidal law theta = -pi + 2 pi (u - sin(2 pi u) / 2 pi)
 * (zero speed at both ends). Returns 0 when written and accepted by prof_build(). */
static int write_table(const cfg_press_t *cfg, const char *path)
{
    const int n = BENCH_TABLE_POINTS;
    const double T = BENCH_TABLE_CYCLE_S;
    size_t cap = (size_t)n * 48 + 256, len = 0;
    char *text = malloc(cap);
    if (text == NULL)
        return 2;
    len += (size_t)snprintf(text + len, cap - len,
                            "{\"format_version\": 1, \"name\": \"bench-10k\", \"mode\": "
                            "\"rotary\", \"cycle_time_s\": %.1f, \"table\": [",
                            T);
    for (int i = 0; i < n && len < cap; i++) {
        double u = (double)i / (n - 1);
        double th = -M_PI + 2.0 * M_PI * (u - sin(2.0 * M_PI * u) / (2.0 * M_PI));
        double s = i == 0 || i == n - 1 ? kin_s(&cfg->mech.kin, -M_PI) : kin_s(&cfg->mech.kin, th);
        len += (size_t)snprintf(text + len, cap - len, "%s[%.6f, %.9f]", i ? ", " : "", T * u, s);
    }
    if (len < cap)
        len += (size_t)snprintf(text + len, cap - len, "]}\n");
    if (len >= cap) {
        free(text);
        return 2;
    }
    cam_table_t cam;
    int64_t t0 = now_ns();
    int np = build(text, len, path, cfg, &cam);
    double build_ms = (double)(now_ns() - t0) * 1e-6;
    if (np == 0)
        cam_fini(&cam);
    FILE *f = np == 0 ? fopen(path, "wb") : NULL;
    int rc = f != NULL && fwrite(text, 1, len, f) == len ? 0 : 2;
    if (f != NULL && fclose(f) != 0)
        rc = 2;
    free(text);
    if (rc == 0 && np == 0)
        printf("{\"points\": %d, \"bytes\": %zu, \"prof_build_ms\": %.2f}\n", n, len, build_ms);
    return np != 0 ? 1 : rc;
}

enum { O_HELP, O_CYCLES, O_PROFILE, O_CALLGRIND, O_WRITE_TABLE };

static const opt_t options[] = {
    OPT_HELP_ROW(O_HELP),
    {O_CYCLES, "cycles", OPT_ARG, 0, "N", "cycles timed, 100..1000000000 (default 20000)"},
    {O_PROFILE, "profile", OPT_ARG, 0, "FILE", "the motion (default profiles/soft-motion.json)"},
    {O_CALLGRIND, "callgrind", OPT_ARG, 0, "rt|plant",
     "under callgrind: collect only rt_cycle or only plant_step"},
    {O_WRITE_TABLE, "write-table", OPT_ARG, 0, "FILE",
     "write a 10,000-point profile to FILE and time its build (no cycles)"},
    OPT_END_ROW,
};

static const opt_spec_t spec = {
    "bench_cycle",
    "[--cycles N] [--profile FILE] [--callgrind rt|plant] [--write-table FILE]",
    "The runtime's core against plantsim in-process, no DDS; one JSON object.",
    options,
    NULL,
    0};

int main(int argc, char **argv)
{
    long cycles = 20000;
    const char *profile = PRESS_SOURCE_DIR "/profiles/soft-motion.json";
    bench_collect_t collect = COLLECT_NONE;
    const char *table = NULL;
    opt_parser_t op;
    opt_init(&op, &spec);
    const char *v;
    for (int id; (id = opt_next(&op, argc, argv, &v)) != OPT_END;) {
        long long n = 0;
        opt_err_t e = OPT_OK;
        if (id == O_HELP) {
            opt_print_help(&spec, stdout);
            return 0;
        } else if (id == O_CYCLES) {
            e = opt_arg_integer(&op, v, 100, 1000000000, &n), cycles = (long)n;
        } else if (id == O_PROFILE) {
            profile = v;
        } else if (id == O_CALLGRIND && (strcmp(v, "rt") == 0 || strcmp(v, "plant") == 0)) {
            collect = strcmp(v, "plant") == 0 ? COLLECT_PLANT : COLLECT_RT;
        } else if (id == O_CALLGRIND) {
            fprintf(stderr, "bench_cycle: --callgrind %s: expected rt or plant\n", v);
            return 2;
        } else if (id == O_WRITE_TABLE) {
            table = v;
        } else {
            e = op.e; /* OPT_ERROR */
        }
        if (e != OPT_OK) {
            fprintf(stderr, "%s\n", op.err);
            return 2;
        }
    }

    static bench_t b;
    diag_t d;
    diag_init(&d);
    int nerr = cfg_load(cfg_default_path(), &b.cfg, &d);
    diag_fini(&d);
    if (nerr != 0 || plant_config_from_cfg(&b.pc, &b.cfg) != PLANT_OK ||
        plant_init(&b.plant, &b.pc) != PLANT_OK || rt_init(&b.rt, &b.cfg, 0.0) != RT_OK) {
        fprintf(stderr, "bench_cycle: cannot set up from %s\n", cfg_default_path());
        return 2;
    }
    if (table != NULL)
        return write_table(&b.cfg, table);
    rt_profile_t *p = load_profile(&b.cfg, profile);
    if (p == NULL || rt_post_profile(&b.rt, p) != 0)
        return 2;

    /* Set-up, not measured: power on, home, start continuous strokes, reach the cam. */
    int ok = command(&b, PLC_CMD_POWER_ON, 0) == PLC_ACCEPTED &&
             until_state(&b, PLC_STANDSTILL, 2000) > 0 &&
             command(&b, PLC_CMD_HOME, 0) == PLC_ACCEPTED &&
             until_state(&b, PLC_STANDSTILL, BENCH_SETUP_MAX_CYCLES) > 0 &&
             command(&b, PLC_CMD_START, 1) == PLC_ACCEPTED &&
             until_state(&b, PLC_SYNCHRONIZED_MOTION, BENCH_SETUP_MAX_CYCLES) > 0;
    if (!ok) {
        fprintf(stderr, "bench_cycle: the press did not reach SynchronizedMotion (state %s)\n",
                plc_state_name(b.last.axis_state));
        return 1;
    }
    unsigned long strokes0 = b.last.stroke_count;

    int64_t *t_rt = malloc((size_t)cycles * sizeof *t_rt);
    int64_t *t_pl = malloc((size_t)cycles * sizeof *t_pl);
    if (t_rt == NULL || t_pl == NULL)
        return 2;
    long in_sync = 0;
    int64_t w0 = now_ns();
    for (long k = 0; k < cycles; k++) {
        step(&b, collect, &t_rt[k], &t_pl[k]);
        in_sync += b.last.axis_state == PLC_SYNCHRONIZED_MOTION;
    }
    double wall_s = (double)(now_ns() - w0) * 1e-9;
    qsort(t_rt, (size_t)cycles, sizeof *t_rt, cmp_i64);
    qsort(t_pl, (size_t)cycles, sizeof *t_pl, cmp_i64);
    struct rusage ru;
    getrusage(RUSAGE_SELF, &ru);

    printf("{\"cycles\": %ld, \"cycles_in_sync\": %ld, \"strokes\": %lu, \"profile\": \"%s\", "
           "\"compute_p50_us\": %.3f, \"compute_p99_us\": %.3f, \"compute_max_us\": %.3f, "
           "\"plant_p50_us\": %.3f, \"plant_p99_us\": %.3f, \"plant_max_us\": %.3f, "
           "\"wall_s\": %.4f, \"sim_speed_factor\": %.1f, \"final_state\": \"%s\", "
           "\"alarms\": %u, \"vmhwm_kB\": %ld}\n",
           cycles, in_sync, b.last.stroke_count - strokes0,
           b.rt.active ? b.rt.active->cam.name : "", quantile_us(t_rt, cycles, 0.5),
           quantile_us(t_rt, cycles, 0.99), quantile_us(t_rt, cycles, 1.0),
           quantile_us(t_pl, cycles, 0.5), quantile_us(t_pl, cycles, 0.99),
           quantile_us(t_pl, cycles, 1.0), wall_s, (double)cycles * b.rt.period_s / wall_s,
           plc_state_name(b.last.axis_state), (unsigned)b.last.alarms, ru.ru_maxrss);
    free(t_rt);
    free(t_pl);
    rt_fini(&b.rt);
    plant_fini(&b.plant);
    return 0;
}
