/* bench_upload: a profile upload against a running press-runtime, timed from the write of the
 * ProfileUpload sample to the matching ProfileStatus (issue 9, item 5), with the runtime's
 * overruns counted over an idle window before and over an equal window that contains the upload.
 * It uses the same client library as `pressctl upload` (cli/client.h), after the client has
 * discovered the runtime (its first RuntimeStatus), so the figure excludes DDS discovery; the
 * benchmark times the whole `pressctl upload` process separately.
 *
 * Prints one JSON object. Not a test: it never judges the figures. Exit 3 when no runtime
 * answered.
 *
 * Usage: bench_upload --domain N [--press ID] [--window-s S] FILE */
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/resource.h>

#include "client.h"

/* The newest status, after waiting long enough for one written since the call (10 Hz). */
static void fresh_status(client_t *c)
{
    client_sleep_ms(250);
    (void)client_poll_status(c);
}

int main(int argc, char **argv)
{
    client_config_t cc = {0};
    cc.timeout_s = 10.0;
    cc.client_id = "bench-upload";
    cc.domain = -1;
    double window_s = 1.0;
    const char *file = NULL;
    int bad = 0;
    for (int i = 1; i < argc; i++) {
        if (strcmp(argv[i], "--domain") == 0 && i + 1 < argc)
            cc.domain = atoi(argv[++i]);
        else if (strcmp(argv[i], "--press") == 0 && i + 1 < argc)
            cc.press_id = argv[++i];
        else if (strcmp(argv[i], "--window-s") == 0 && i + 1 < argc)
            window_s = atof(argv[++i]);
        else if (argv[i][0] != '-' && file == NULL)
            file = argv[i];
        else
            bad = 1;
    }
    if (bad || file == NULL) {
        fprintf(stderr, "usage: bench_upload --domain N [--press ID] [--window-s S] FILE\n");
        return 2;
    }
    static client_t c;
    if (client_init(&c, &cc) != CLIENT_OK || client_wait_status(&c) != CLIENT_OK) {
        fprintf(stderr, "bench_upload: no runtime answered on domain %d\n", cc.domain);
        return 3;
    }
    int ms = (int)(window_s * 1000.0);
    /* Idle window: overruns without an upload. */
    fresh_status(&c);
    unsigned long o0 = c.status.stats.overruns;
    unsigned long long c0 = c.status.stats.cycles;
    client_sleep_ms(ms);
    fresh_status(&c);
    unsigned long o1 = c.status.stats.overruns;
    unsigned long long c1 = c.status.stats.cycles;
    /* Upload window of the same length. */
    static client_upload_result_t r;
    double t0 = client_now_s();
    client_rc_t rc = client_upload_file(&c, file, false, &r);
    double upload_ms = (client_now_s() - t0) * 1e3;
    int left = ms - (int)upload_ms;
    client_sleep_ms(left > 0 ? left : 0);
    fresh_status(&c);
    unsigned long o2 = c.status.stats.overruns;
    unsigned long long c2 = c.status.stats.cycles;
    struct rusage ru;
    getrusage(RUSAGE_SELF, &ru);
    printf("{\"result\": \"%s\", \"accepted\": %s, \"name\": \"%s\", \"upload_ms\": %.2f, "
           "\"idle_overruns\": %lu, \"idle_cycles\": %llu, \"upload_overruns\": %lu, "
           "\"upload_cycles\": %llu, \"vmhwm_kB\": %ld}\n",
           client_rc_str(rc), rc == CLIENT_OK ? "true" : "false", r.name, upload_ms, o1 - o0,
           c1 - c0, o2 - o1, c2 - c1, ru.ru_maxrss);
    if (rc == CLIENT_REFUSED)
        fprintf(stderr, "bench_upload: rejected: %s\n", r.reasons);
    client_fini(&c);
    return rc == CLIENT_ENOANSWER || rc == CLIENT_EDDS ? 3 : 0;
}
