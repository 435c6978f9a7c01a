/* bench_plant: time of one simulated 1 ms cycle of plantsim in-process (target < 10 us), on a
 * moving, loaded press (CSP at constant crank speed through the forming zone). A benchmark, not a
 * test: it prints figures and never fails on speed. */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <time.h>

#include "plant/plant.h"
#include "press/opt.h"

static double now_s(void)
{
    struct timespec t;
    clock_gettime(CLOCK_MONOTONIC, &t);
    return (double)t.tv_sec + (double)t.tv_nsec * 1e-9;
}

enum { O_HELP };

static const opt_t options[] = {OPT_HELP_ROW(O_HELP), OPT_END_ROW};

static const opt_spec_t spec = {
    "bench_plant",
    "[CYCLES]",
    "Time of one simulated 1 ms cycle of plantsim in-process, over CYCLES cycles (1..1000000000,\n"
    "default 20000).",
    options,
    NULL,
    OPT_WORDS};

int main(int argc, char **argv)
{
    long cycles = 20000;
    int n_words = 0;
    opt_parser_t op;
    opt_init(&op, &spec);
    const char *v;
    for (int id; (id = opt_next(&op, argc, argv, &v)) != OPT_END;) {
        if (id == O_HELP) {
            opt_print_help(&spec, stdout);
            return 0;
        }
        if (id == OPT_ERROR) {
            fprintf(stderr, "%s\n", op.err);
            return 2;
        }
        /* OPT_WORD: the one CYCLES. */
        char err[128];
        long long n = 0;
        if (n_words++ > 0) {
            fprintf(stderr, "bench_plant: unexpected argument '%s' (see bench_plant --help)\n", v);
            return 2;
        }
        if (opt_integer("CYCLES", v, 1, 1000000000, &n, err, sizeof err) != OPT_OK) {
            fprintf(stderr, "bench_plant: %s\n", err);
            return 2;
        }
        cycles = (long)n;
    }
    static cfg_press_t cfg;
    diag_t d;
    diag_init(&d);
    int n = cfg_load(cfg_default_path(), &cfg, &d);
    diag_fini(&d);
    static plant_config_t pc;
    static plant_t p;
    if (n != 0 || plant_config_from_cfg(&pc, &cfg) != PLANT_OK || plant_init(&p, &pc) != PLANT_OK) {
        fprintf(stderr, "bench_plant: cannot set up the plant from %s\n", cfg_default_path());
        return 1;
    }
    const double w = 2.0; /* crank rad/s: a full stroke in about 3 s */
    double th = pc.initial_crank_angle_rad;
    plant_rx_t rx = {0};
    plant_tx_t tx;
    plant_truth_t tr;
    rx.modes_of_operation = PLANT_MODE_CSP;
    rx.target_position = plant_counts_from_crank(&p, th);
    for (int k = 0; k < 10; k++) {
        rx.cycle = (uint64_t)k;
        rx.controlword = k < 3 ? 0x06 : 0x0F;
        plant_step(&p, &rx, &tx, &tr);
    }
    double vel = w * p.ratio * p.counts_per_rad, worst = 0.0, t0 = now_s();
    for (long k = 0; k < cycles; k++) {
        th += w * pc.period_s;
        rx.cycle++;
        rx.target_position = plant_counts_from_crank(&p, th);
        rx.velocity_offset = (int32_t)lround(vel);
        double a = now_s();
        plant_step(&p, &rx, &tx, &tr);
        double b = now_s() - a;
        if (b > worst)
            worst = b;
    }
    double per = (now_s() - t0) / (double)cycles;
    printf("bench_plant: %ld cycles of %d sub-steps: mean %.2f us per 1 ms cycle, worst %.1f us "
           "(%.0fx real time); end state %s, error 0x%04X\n",
           cycles, pc.substeps, per * 1e6, worst * 1e6, pc.period_s / per,
           plant_cia402_state_name(plant_state(&p)), (unsigned)tx.error_code);
    return 0;
}
