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

/* The parent's options that each sub-cell gets its own value of (they take a value). */
static int own_option(const char *a)
{
    static const char *const own[] = {"--presses", "--press", "--domain", "--out", "--listen"};
    for (size_t i = 0; i < sizeof own / sizeof own[0]; i++)
        if (strcmp(a, own[i]) == 0)
            return 1;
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
    char host[256] = "127.0.0.1";
    long port = 8080;
    const char *colon = m->listen ? strrchr(m->listen, ':') : NULL;
    if (colon != NULL) {
        snprintf(host, sizeof host, "%.*s", (int)(colon - m->listen), m->listen);
        port = strtol(colon + 1, NULL, 10);
    }
    proc_t child[MULTI_MAX];
    char ids[MULTI_MAX][24], outs[MULTI_MAX][600], logs[MULTI_MAX][620], listens[MULTI_MAX][320];
    int started = 0, rc = 0;
    for (int k = 0; k < m->presses; k++) {
        const char *av[MULTI_ARGS];
        int n = 0;
        av[n++] = path;
        for (int i = 1; i < argc; i++) {
            if (own_option(argv[i])) {
                i++; /* and its value */
                continue;
            }
            av[n++] = argv[i];
        }
        snprintf(ids[k], sizeof ids[k], "press-%d", (k + 1) % 100);
        snprintf(outs[k], sizeof outs[k], "%s/%s", m->out, ids[k]);
        snprintf(logs[k], sizeof logs[k], "%s/%s.log", m->out, ids[k]);
        av[n++] = "--press";
        av[n++] = ids[k];
        av[n++] = "--domain";
        av[n++] = dom;
        av[n++] = "--out";
        av[n++] = outs[k];
        if (m->hmi) {
            snprintf(listens[k], sizeof listens[k], "%s:%ld", host, port > 0 ? port + k : 0);
            av[n++] = "--listen";
            av[n++] = listens[k];
            printf("press-cell: %s: web HMI at http://%s/\n", ids[k], listens[k]);
        }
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
    while (running > 0) {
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
