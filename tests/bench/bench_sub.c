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

#include "press_dds.h"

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
    for (int i = 1; i < argc; i++) {
        if (strcmp(argv[i], "--domain") == 0 && i + 1 < argc)
            domain = atoi(argv[++i]);
        else if (strcmp(argv[i], "--press") == 0 && i + 1 < argc)
            press = argv[++i];
        else if (strcmp(argv[i], "--seconds") == 0 && i + 1 < argc)
            seconds = atof(argv[++i]);
        else {
            fprintf(stderr, "usage: bench_sub --domain N [--press ID] [--seconds S]\n");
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
