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

int main(int argc, char **argv)
{
    client_config_t cc = {.timeout_s = 10.0, .client_id = "bench-answer", .domain = -1};
    int count = 50;
    for (int i = 1; i < argc; i++) {
        if (strcmp(argv[i], "--domain") == 0 && i + 1 < argc)
            cc.domain = atoi(argv[++i]);
        else if (strcmp(argv[i], "--press") == 0 && i + 1 < argc)
            cc.press_id = argv[++i];
        else if (strcmp(argv[i], "--count") == 0 && i + 1 < argc)
            count = atoi(argv[++i]);
        else {
            fprintf(stderr, "usage: bench_answer --domain N [--press ID] [--count N]\n");
            return 2;
        }
    }
    if (count < 1 || count > 100000)
        count = 50;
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
