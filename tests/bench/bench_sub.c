/* bench_sub: one extra PressState subscriber, the load a monitoring client puts on the runtime
 * (issue 9, item 6). Its own participant on the loopback config, a PressState reader with the
 * topic's QoS (best effort, keep last 1), a waitset, and a take of every sample until --seconds
 * have passed. The benchmark starts ten of these as separate processes, so the runtime's writer
 * sends to ten more unicast locators, as it would for ten monitoring PCs.
 *
 * Prints one JSON object: samples taken and the process's peak RSS. Not a test.
 *
 * Usage: bench_sub --domain N [--press ID] [--seconds S] */
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/resource.h>
#include <time.h>

#include "press/opt.h"
#include "press_dds.h"

enum { O_HELP, O_DOMAIN, O_PRESS, O_SECONDS };

static const opt_t options[] = {
    OPT_HELP_ROW(O_HELP),
    {O_DOMAIN, "domain", OPT_ARG, 0, "N", "the runtime's DDS domain, 0..230"},
    {O_PRESS, "press", OPT_ARG, 0, "ID", "its press id (default press-1)"},
    {O_SECONDS, "seconds", OPT_ARG, 0, "S", "take PressState samples for S seconds (default 10)"},
    OPT_END_ROW,
};

static const opt_spec_t spec = {
    "bench_sub",
    "--domain N [--press ID] [--seconds S]",
    "One extra PressState subscriber; one JSON object (samples, peak RSS).",
    options,
    NULL,
    0};

static double now_s(void)
{
    struct timespec t;
    clock_gettime(CLOCK_MONOTONIC, &t);
    return (double)t.tv_sec + (double)t.tv_nsec * 1e-9;
}

int main(int argc, char **argv)
{
    int domain = -1;
    double seconds = 10.0;
    const char *press = "press-1";
    opt_parser_t p;
    opt_init(&p, &spec);
    const char *v;
    for (int id; (id = opt_next(&p, argc, argv, &v)) != OPT_END;) {
        long long n = 0;
        opt_err_t e = OPT_OK;
        if (id == O_HELP) {
            opt_print_help(&spec, stdout);
            return 0;
        } else if (id == O_DOMAIN) {
            e = opt_arg_integer(&p, v, 0, 230, &n), domain = (int)n;
        } else if (id == O_PRESS) {
            press = v;
        } else if (id == O_SECONDS) {
            e = opt_arg_number(&p, v, 0, 1e6, &seconds);
        } else {
            e = p.e; /* OPT_ERROR */
        }
        if (e != OPT_OK) {
            fprintf(stderr, "%s\n", p.err);
            return 2;
        }
    }
    dds_entity_t pp = pdds_participant(pdds_domain_from_env(domain));
    if (pp < 0) {
        fprintf(stderr, "bench_sub: participant: %s\n", dds_strretcode(pp));
        return 2;
    }
    dds_entity_t rd = pdds_reader(pp, PDDS_PRESS_STATE);
    dds_entity_t ws = dds_create_waitset(pp);
    dds_entity_t rc = dds_create_readcondition(rd, DDS_ANY_STATE);
    if (rd < 0 || ws < 0 || rc < 0 || dds_waitset_attach(ws, rc, rd) < 0) {
        fprintf(stderr, "bench_sub: reader or waitset failed\n");
        dds_delete(pp);
        return 2;
    }
    unsigned long samples = 0, ours = 0;
    double end = now_s() + seconds;
    press_PressState buf[16];
    void *ptrs[16];
    dds_sample_info_t si[16];
    for (int i = 0; i < 16; i++)
        ptrs[i] = &buf[i];
    for (double t = now_s(); t < end; t = now_s()) {
        dds_duration_t left = (dds_duration_t)((end - t) * 1e9);
        dds_waitset_wait(ws, NULL, 0, left < DDS_SECS(1) ? left : DDS_SECS(1));
        int n;
        while ((n = dds_take(rd, ptrs, si, 16, 16)) > 0)
            for (int i = 0; i < n; i++)
                if (si[i].valid_data) {
                    samples++;
                    ours += strcmp(buf[i].press_id, press) == 0;
                }
    }
    struct rusage ru;
    getrusage(RUSAGE_SELF, &ru);
    printf("{\"samples\": %lu, \"samples_of_press\": %lu, \"vmhwm_kB\": %ld}\n", samples, ours,
           ru.ru_maxrss);
    dds_delete(pp);
    return 0;
}
