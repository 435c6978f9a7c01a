/* bench_profile: the speed targets of issue 3 (a benchmark, not a test; not registered with
 * CTest). Compiling a 10,000-point table profile should take under 20 ms, evaluating the cam at
 * one instant under 200 ns. Usage: bench_profile [config.ini] */
#include <math.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

#include "press/profile.h"

static double now_s(void)
{
    struct timespec ts;
    clock_gettime(CLOCK_MONOTONIC, &ts);
    return (double)ts.tv_sec + 1e-9 * (double)ts.tv_nsec;
}

int main(int argc, char **argv)
{
    const char *cpath = argc > 1 ? argv[1] : cfg_default_path();
    cfg_press_t cfg;
    diag_t d;
    diag_init(&d);
    if (cfg_load(cpath, &cfg, &d) != 0) {
        fprintf(stderr, "bench_profile: cannot load %s\n", cpath);
        return 2;
    }
    /* A 10,000-point rotary table over a 20 s cycle: a smooth crank motion sampled in time. */
    const int n = 10000;
    const double T = 20.0;
    size_t cap = (size_t)n * 48 + 256, len = 0;
    char *text = malloc(cap);
    if (text == NULL)
        return 2;
    len += (size_t)snprintf(text + len, cap - len,
                            "{\"format_version\": 1, \"name\": \"bench\", \"mode\": \"rotary\", "
                            "\"cycle_time_s\": %.1f, \"table\": [",
                            T);
    for (int i = 0; i < n; i++) {
        double t = T * i / (n - 1);
        double u = t / T;
        double th = -M_PI + 2.0 * M_PI * (u - sin(2.0 * M_PI * u) / (4.0 * M_PI));
        double s = i == 0 || i == n - 1 ? 0.2 : kin_s(&cfg.mech.kin, th);
        len += (size_t)snprintf(text + len, cap - len, "%s[%.6f, %.9f]", i ? ", " : "", t, s);
    }
    len += (size_t)snprintf(text + len, cap - len, "]}");

    prof_profile_t p;
    if (prof_parse(text, len, "bench", &cfg, &p, &d) != 0) {
        char buf[2048];
        diag_join(&d, buf, sizeof buf);
        fprintf(stderr, "%s\n", buf);
        return 1;
    }
    const int reps = 20;
    double best = 1e9;
    cam_table_t cam;
    for (int r = 0; r < reps; r++) {
        double t0 = now_s();
        if (prof_compile(&p, &cfg, &cam, &d) != 0)
            return 1;
        double dt = now_s() - t0;
        best = fmin(best, dt);
        if (r + 1 < reps)
            cam_fini(&cam);
    }
    double t0 = now_s();
    prof_profile_t p2;
    prof_parse(text, len, "bench", &cfg, &p2, &d);
    double parse_s = now_s() - t0;
    prof_fini(&p2);
    printf("compile %d-point table (%zu nodes): %.2f ms best of %d (target < 20 ms); parse %.2f "
           "ms\n",
           n, cam.n, best * 1e3, reps, parse_s * 1e3);

    const int evals = 2000000;
    volatile double sink = 0.0;
    uint64_t x = 88172645463325252ull;
    t0 = now_s();
    for (int i = 0; i < evals; i++) {
        x ^= x << 13;
        x ^= x >> 7;
        x ^= x << 17;
        cam_sample_t cs;
        cam_eval(&cam, T * (double)(x >> 11) * (1.0 / 9007199254740992.0), &cs);
        sink += cs.s_m;
    }
    double per = (now_s() - t0) / evals;
    printf("cam_eval at random instants: %.1f ns per call (target < 200 ns)\n", per * 1e9);
    cam_fini(&cam);
    prof_fini(&p);
    diag_fini(&d);
    free(text);
    (void)sink;
    return 0;
}
