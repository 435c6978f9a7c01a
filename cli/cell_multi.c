/* cell_multi: several presses in one cell (see cell_multi.h). */
#include "cell_multi.h"

#include <errno.h>
#include <signal.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/wait.h>
#include <time.h>
#include <unistd.h>

#include "cell_proc.h"

#define MULTI_MAX  8
#define MULTI_ARGS 96

static void sleep_ms(int ms)
{
    struct timespec ts = {ms / 1000, (long)(ms % 1000) * 1000000L};
    nanosleep(&ts, NULL);
}

/* The parent's options that each sub-cell gets its own value of: 1 for those that take a value,
 * 2 for --hmi (the parent's one bridge serves every press), 0 for the others. */
static int own_option(const char *a)
{
    static const char *const own[] = {"--presses", "--press", "--domain", "--out", "--listen"};
    for (size_t i = 0; i < sizeof own / sizeof own[0]; i++)
        if (strcmp(a, own[i]) == 0)
            return 1;
    return strcmp(a, "--hmi") == 0 ? 2 : 0;
}

/* Starts the one press-hmi-bridge for presses ids[0 .. n - 1]. Returns 0, or -1 with a message. */
static int start_bridge(const cell_multi_t *m, const char *self, const char *dom, char ids[][24],
                        int n, proc_t *bridge)
{
    char prog[600], log[620], role[4200];
    snprintf(prog, sizeof prog, "%s/press-hmi-bridge", self);
    snprintf(log, sizeof log, "%s/bridge.log", m->out);
    const char *av[MULTI_ARGS];
    int k = 0;
    av[k++] = prog;
    av[k++] = "--config";
    av[k++] = m->config;
    av[k++] = "--domain";
    av[k++] = dom;
    av[k++] = "--listen";
    av[k++] = m->listen;
    for (int i = 0; i < n; i++) {
        av[k++] = "--press";
        av[k++] = ids[i];
    }
    if (m->dds_config != NULL) {
        av[k++] = "--dds-config";
        av[k++] = m->dds_config;
    }
    if (m->security != NULL) {
        snprintf(role, sizeof role, "%s/bridge", m->security);
        av[k++] = "--security";
        av[k++] = role;
    }
    av[k] = NULL;
    char err[700];
    if (proc_spawn(bridge, "press-hmi-bridge", (char *const *)av, log, err, sizeof err) != 0) {
        fprintf(stderr, "press-cell: %s\n", err);
        return -1;
    }
    return 0;
}

static void print_log(const char *press, const char *path)
{
    FILE *f = fopen(path, "r");
    printf("\n==== %s (%s) ====\n", press, path);
    if (f == NULL) {
        printf("(no output: %s)\n", strerror(errno));
        return;
    }
    char line[1024];
    while (fgets(line, sizeof line, f) != NULL)
        fputs(line, stdout);
    fclose(f);
}

int cell_multi_run(const cell_multi_t *m, int argc, char **argv, volatile const int *interrupted)
{
    if (m->presses < 2 || m->presses > MULTI_MAX || argc + 12 > MULTI_ARGS)
        return 2;
    char self[512], path[600], dom[16];
    if (proc_self_dir(self, sizeof self) != 0) {
        fprintf(stderr, "press-cell: cannot find my own folder (/proc/self/exe)\n");
        return 3;
    }
    snprintf(path, sizeof path, "%s/press-cell", self);
    snprintf(dom, sizeof dom, "%d", m->domain);
    proc_t child[MULTI_MAX], bridge = {.pid = 0};
    char ids[MULTI_MAX][24], outs[MULTI_MAX][600], logs[MULTI_MAX][620];
    int started = 0, rc = 0;
    for (int k = 0; k < m->presses; k++)
        snprintf(ids[k], sizeof ids[k], "press-%d", (k + 1) % 100);
    /* The bridge first, so that the page is there while the presses start. */
    if (m->hmi) {
        if (start_bridge(m, self, dom, ids, m->presses, &bridge) != 0)
            return 3;
        printf("press-cell: web HMI at http://%s/ (one bridge for press-1 .. press-%d: the page "
               "selects the press; log %s/bridge.log)\n",
               m->listen, m->presses, m->out);
    }
    for (int k = 0; k < m->presses; k++) {
        const char *av[MULTI_ARGS];
        int n = 0;
        av[n++] = path;
        for (int i = 1; i < argc; i++) {
            int own = own_option(argv[i]);
            if (own) {
                i += own == 1; /* and its value */
                continue;
            }
            av[n++] = argv[i];
        }
        snprintf(outs[k], sizeof outs[k], "%s/%s", m->out, ids[k]);
        snprintf(logs[k], sizeof logs[k], "%s/%s.log", m->out, ids[k]);
        av[n++] = "--press";
        av[n++] = ids[k];
        av[n++] = "--domain";
        av[n++] = dom;
        av[n++] = "--out";
        av[n++] = outs[k];
        av[n] = NULL;
        char err[700];
        if (proc_spawn(&child[k], ids[k], (char *const *)av, logs[k], err, sizeof err) != 0) {
            fprintf(stderr, "press-cell: %s\n", err);
            rc = 3;
            break;
        }
        started++;
    }
    fflush(stdout);
    /* Wait for all; a Ctrl-C is passed on, so that each stops its press at TDC. A sub-cell that
     * could not start stops the others. */
    int forwarded = 0, running = started;
    bool bridge_said = false;
    while (running > 0) {
        /* The bridge ending while the presses run is a child that died (as in a one-press
         * cell): the presses are stopped. */
        if (m->hmi && !bridge_said && proc_poll(&bridge)) {
            char d[200];
            proc_describe(&bridge, d, sizeof d);
            fprintf(stderr, "press-cell: %s while the presses ran; stopping them\n", d);
            proc_tail_log(&bridge, 8);
            bridge_said = true;
            if (rc == 0)
                rc = 4;
            forwarded = *interrupted; /* the SIGINT below */
            for (int k = 0; k < started; k++)
                if (child[k].running)
                    kill(child[k].pid, SIGINT);
        }
        if (rc == 3 || *interrupted > forwarded) {
            forwarded = *interrupted > forwarded ? *interrupted : forwarded + 1;
            for (int k = 0; k < started; k++)
                if (child[k].running)
                    kill(child[k].pid, SIGINT);
        }
        running = 0;
        for (int k = 0; k < started; k++)
            if (!proc_poll(&child[k]))
                running++;
        if (running > 0)
            sleep_ms(100);
    }
    if (m->hmi && proc_stop(&bridge, 5.0))
        fprintf(stderr, "press-cell: press-hmi-bridge ignored SIGTERM for 5 s; killed\n");
    for (int k = 0; k < started; k++) {
        int st = child[k].status;
        int code = WIFEXITED(st) ? WEXITSTATUS(st) : 4;
        print_log(ids[k], logs[k]);
        printf("press-cell: %s: exit %d, summary %s/summary.json\n", ids[k], code, outs[k]);
        if (rc == 0 && code != 0)
            rc = code;
    }
    return rc;
}
