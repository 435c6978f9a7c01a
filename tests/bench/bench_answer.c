/* bench_answer: how long press-runtime takes to answer (issue 19, item 4): N commands that go
 * through the cycle (`home` while the press strokes: refused by the axis state machine, so the
 * motion goes on) and N uploads (rejected: invalid text), each timed from the write to its
 * answer, one at a time. The benchmark runs it with 0 and with 10 PressState subscriber
 * processes (bench_sub) in one session and reports the ratio: answers are served on the
 * runtime's request thread, so the subscribers' load on the PressState stream must not delay
 * them (target: within 2x, and none beyond 50 ms).
 *
 * Prints one JSON object (milliseconds). Not a test: it never judges the figures.
 *
 * Usage: bench_answer --domain N [--press ID] [--count N] */
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "client.h"
#include "press/opt.h"

static int cmp(const void *a, const void *b)
{
    double x = *(const double *)a, y = *(const double *)b;
    return x < y ? -1 : x > y;
}

static void print_stats(const char *key, double *v, int n)
{
    qsort(v, (size_t)n, sizeof *v, cmp);
    printf("\"%s\": {\"n\": %d, \"p50_ms\": %.3f, \"p99_ms\": %.3f, \"max_ms\": %.3f}", key, n,
           n ? v[n / 2] : 0.0, n ? v[(n * 99) / 100 < n ? (n * 99) / 100 : n - 1] : 0.0,
           n ? v[n - 1] : 0.0);
}

enum { O_HELP, O_DOMAIN, O_PRESS, O_COUNT };

static const opt_t options[] = {
    OPT_HELP_ROW(O_HELP),
    {O_DOMAIN, "domain", OPT_ARG, 0, "N", "the runtime's DDS domain, 0..230"},
    {O_PRESS, "press", OPT_ARG, 0, "ID", "its press id (default press-1)"},
    {O_COUNT, "count", OPT_ARG, 0, "N", "commands and uploads timed, 1..100000 (default 50)"},
    OPT_END_ROW,
};

static const opt_spec_t spec = {
    "bench_answer",
    "--domain N [--press ID] [--count N]",
    "How long press-runtime takes to answer a command and an upload; one JSON object (ms).",
    options,
    "exit codes: 0 ok, 2 usage, 3 no runtime answered",
    0};

int main(int argc, char **argv)
{
    client_config_t cc = {.timeout_s = 10.0, .client_id = "bench-answer", .domain = -1};
    int count = 50;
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
        } else if (id == O_COUNT) {
            e = opt_arg_integer(&p, v, 1, 100000, &n), count = (int)n;
        } else {
            e = p.e; /* OPT_ERROR */
        }
        if (e != OPT_OK) {
            fprintf(stderr, "%s\n", p.err);
            return 2;
        }
    }
    static client_t c;
    if (client_init(&c, &cc) != CLIENT_OK || client_wait_status(&c) != CLIENT_OK) {
        fprintf(stderr, "bench_answer: no runtime answered on domain %d\n", cc.domain);
        return 3;
    }
    /* One command and one upload before the timed ones: the first of each also waits for this
     * client's writer and reader to match the runtime's (discovery, 130-170 ms measured here),
     * which is the client's start-up, not the runtime's answer. */
    {
        press_CommandResult r0;
        static client_upload_result_t u0;
        (void)client_command(&c, press_CMD_HOME, 0, false, NULL, &r0);
        (void)client_upload_text(&c, "bench-answer-warm-up", "{\"format_version\": 1}", false, &u0);
    }
    double *cmd = calloc((size_t)count, sizeof *cmd), *up = calloc((size_t)count, sizeof *up);
    int nc = 0, nu = 0, lost = 0;
    for (int i = 0; i < count; i++) {
        press_CommandResult r;
        double t0 = client_now_s();
        client_rc_t rc = client_command(&c, press_CMD_HOME, 0, false, NULL, &r);
        if (rc == CLIENT_OK || rc == CLIENT_REFUSED)
            cmd[nc++] = (client_now_s() - t0) * 1e3;
        else
            lost++;
        static client_upload_result_t u;
        char name[32];
        snprintf(name, sizeof name, "bench-answer-%d", i);
        t0 = client_now_s();
        rc = client_upload_text(&c, name, "{\"format_version\": 1}", false, &u);
        if (rc == CLIENT_OK || rc == CLIENT_REFUSED)
            up[nu++] = (client_now_s() - t0) * 1e3;
        else
            lost++;
    }
    client_poll_status(&c);
    printf("{\"axis_state\": \"%s\", \"unanswered\": %d, ",
           client_axis_state_str(c.status.axis_state), lost);
    print_stats("command", cmd, nc);
    printf(", ");
    print_stats("upload", up, nu);
    printf("}\n");
    free(cmd);
    free(up);
    client_fini(&c);
    return 0;
}
