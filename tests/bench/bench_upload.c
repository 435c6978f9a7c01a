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
#include "press/opt.h"

enum { O_HELP, O_DOMAIN, O_PRESS, O_WINDOW_S };

static const opt_t options[] = {
    OPT_HELP_ROW(O_HELP),
    {O_DOMAIN, "domain", OPT_ARG, 0, "N", "the runtime's DDS domain, 0..230"},
    {O_PRESS, "press", OPT_ARG, 0, "ID", "its press id (default press-1)"},
    {O_WINDOW_S, "window-s", OPT_ARG, 0, "S",
     "the idle window and the one with the upload, 0.01..3600 s (default 1)"},
    OPT_END_ROW,
};

static const opt_spec_t spec = {"bench_upload",
                                "--domain N [--press ID] [--window-s S] FILE",
                                "One profile upload timed to its ProfileStatus; one JSON object.",
                                options,
                                "exit codes: 0 ok, 2 usage, 3 no runtime answered",
                                OPT_WORDS};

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
            e = opt_arg_integer(&p, v, 0, 230, &n), cc.domain = (int)n;
        } else if (id == O_PRESS) {
            cc.press_id = v;
        } else if (id == O_WINDOW_S) {
            e = opt_arg_number(&p, v, 0.01, 3600, &window_s);
        } else if (id == OPT_WORD && file == NULL) {
            file = v;
        } else if (id == OPT_WORD) {
            fprintf(stderr, "bench_upload: one FILE, not also %s\n", v);
            return 2;
        } else {
            e = p.e; /* OPT_ERROR */
        }
        if (e != OPT_OK) {
            fprintf(stderr, "%s\n", p.err);
            return 2;
        }
    }
    if (file == NULL) {
        fprintf(stderr, "bench_upload: no FILE to upload (see bench_upload --help)\n");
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
