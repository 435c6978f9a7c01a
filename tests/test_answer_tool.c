/* test_answer_tool: sends many commands from one client, one at a time, and counts those that got
 * no CommandResult within the per-command timeout (test_command_answers.sh). Accepted and refused
 * are both answers. The answer times are printed as measured (the client's monotonic clock, from
 * the write to the answer); they are not judged: this is a behaviour test, not a speed test.
 *
 * Exit codes: 0 every command answered, 1 some unanswered, 2 usage, 3 no runtime. */
#include <getopt.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "client.h"

static const struct option opts[] = {
    {"count", required_argument, NULL, 'n'},  {"command", required_argument, NULL, 'c'},
    {"domain", required_argument, NULL, 'd'}, {"timeout", required_argument, NULL, 't'},
    {"help", no_argument, NULL, 'h'},         {NULL, 0, NULL, 0},
};
static const char *const helps[] = {
    "N      commands to send (1 to 100000, default 300)",
    "WORD   the command, as pressctl cmd names it (default reset)",
    "N      DDS domain (default $PRESS_DOMAIN or 0)",
    "S      seconds each command may wait for its answer (default 10)",
    "       this text",
};

static void usage(FILE *f)
{
    fprintf(f, "usage: test_answer_tool [options]\n");
    for (int i = 0; opts[i].name != NULL; i++)
        fprintf(f, "  --%-8s %s\n", opts[i].name, helps[i]);
}

static int cmp(const void *a, const void *b)
{
    double x = *(const double *)a, y = *(const double *)b;
    return x < y ? -1 : x > y;
}

int main(int argc, char **argv)
{
    client_config_t cc = {.timeout_s = 10.0, .domain = -1};
    long count = 300;
    const char *word = "reset";
    int o;
    while ((o = getopt_long(argc, argv, "", opts, NULL)) != -1) {
        char *end = NULL;
        switch (o) {
        case 'n':
            count = strtol(optarg, &end, 10);
            if (*end != '\0' || count < 1 || count > 100000) {
                fprintf(stderr, "test_answer_tool: --count %s: not in [1, 100000]\n", optarg);
                return 2;
            }
            break;
        case 'c':
            word = optarg;
            break;
        case 'd':
            cc.domain = (int)strtol(optarg, &end, 10);
            if (*end != '\0' || cc.domain < 0 || cc.domain > 230) {
                fprintf(stderr, "test_answer_tool: --domain %s: not in [0, 230]\n", optarg);
                return 2;
            }
            break;
        case 't':
            cc.timeout_s = strtod(optarg, &end);
            if (*end != '\0' || !(cc.timeout_s > 0)) {
                fprintf(stderr, "test_answer_tool: --timeout %s: not a positive number\n", optarg);
                return 2;
            }
            break;
        case 'h':
            usage(stdout);
            return 0;
        default:
            usage(stderr);
            return 2;
        }
    }
    press_CommandKind kind;
    if (!client_command_parse(word, &kind)) {
        fprintf(stderr, "test_answer_tool: --command %s: not a command pressctl knows\n", word);
        return 2;
    }
    static client_t c;
    cc.client_id = "test-answer-tool";
    if (client_init(&c, &cc) != CLIENT_OK || client_wait_status(&c) != CLIENT_OK) {
        fprintf(stderr, "test_answer_tool: no press-runtime answered\n");
        return 3;
    }
    double *ms = calloc((size_t)count, sizeof *ms);
    if (ms == NULL)
        return 3;
    long answered = 0, lost = 0, accepted = 0;
    for (long i = 0; i < count; i++) {
        press_CommandResult r;
        double t0 = client_now_s();
        client_rc_t rc = client_command(&c, kind, 0, false, NULL, &r);
        if (rc == CLIENT_OK || rc == CLIENT_REFUSED) {
            ms[answered++] = (client_now_s() - t0) * 1e3;
            accepted += rc == CLIENT_OK;
        } else {
            lost++;
            fprintf(stderr, "test_answer_tool: command %ld (%s, seq %u): %s\n", i + 1, word,
                    (unsigned)c.seq, client_rc_str(rc));
        }
    }
    qsort(ms, (size_t)answered, sizeof *ms, cmp);
    printf("measured: %ld '%s' commands from one client: %ld unanswered within %.0f s, %ld "
           "accepted, %ld refused; answer time (client clock, not judged) p50 %.1f ms, max %.1f "
           "ms\n",
           count, word, lost, cc.timeout_s, accepted, answered - accepted,
           answered ? ms[answered / 2] : 0.0, answered ? ms[answered - 1] : 0.0);
    free(ms);
    client_fini(&c);
    return lost == 0 ? 0 : 1;
}
