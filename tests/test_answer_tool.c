/* test_answer_tool: sends many commands from one client, one at a time, and counts those that got
 * no CommandResult within the per-command timeout (test_command_answers.sh). Accepted and refused
 * are both answers. The answer times are printed as measured (the client's monotonic clock, from
 * the write to the answer); they are not judged: this is a behaviour test, not a speed test.
 *
 * Exit codes: 0 every command answered, 1 some unanswered, 2 usage, 3 no runtime. */
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "client.h"
#include "press/opt.h"

enum { O_HELP, O_COUNT, O_COMMAND, O_DOMAIN, O_TIMEOUT };
static const opt_t rows[] = {
    OPT_HELP_ROW(O_HELP),
    {O_COUNT, "count", OPT_ARG, 0, "N", "commands to send (1 to 100000, default 300)"},
    {O_COMMAND, "command", OPT_ARG, 0, "WORD",
     "the command, as pressctl cmd names it (default reset)"},
    {O_DOMAIN, "domain", OPT_ARG, 0, "N", "DDS domain (default $PRESS_DOMAIN or 0)"},
    {O_TIMEOUT, "timeout", OPT_ARG, 0, "S",
     "seconds each command may wait for its answer (default 10)"},
    OPT_END_ROW};
static const opt_spec_t spec = {
    "test_answer_tool",
    NULL,
    "Sends commands one at a time from one client and counts the unanswered.",
    rows,
    "exit codes: 0 every command answered, 1 some unanswered, 2 usage, 3 no runtime",
    0};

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
    opt_parser_t p;
    if (opt_init(&p, &spec) != OPT_OK) {
        fprintf(stderr, "%s\n", p.err);
        return 2;
    }
    const char *v;
    for (int id; (id = opt_next(&p, argc, argv, &v)) != OPT_END;) {
        long long n = 0;
        int bad = 0;
        switch (id) {
        case O_HELP:
            opt_print_help(&spec, stdout);
            return 0;
        case O_COUNT:
            bad = opt_arg_integer(&p, v, 1, 100000, &n) != OPT_OK;
            count = (long)n;
            break;
        case O_COMMAND:
            word = v;
            break;
        case O_DOMAIN:
            bad = opt_arg_integer(&p, v, 0, 230, &n) != OPT_OK;
            cc.domain = (int)n;
            break;
        case O_TIMEOUT:
            bad = opt_arg_number(&p, v, 0.001, 86400, &cc.timeout_s) != OPT_OK;
            break;
        default: /* OPT_ERROR */
            bad = 1;
        }
        if (bad) {
            fprintf(stderr, "%s\n", p.err);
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
