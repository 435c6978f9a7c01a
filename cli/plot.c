#include "plot.h"

#include <errno.h>
#include <fcntl.h>
#include <math.h>
#include <spawn.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/wait.h>
#include <unistd.h>

extern char **environ;

void plot_spec_init(plot_spec_t *spec)
{
    memset(spec, 0, sizeof *spec);
    spec->xmin = spec->xmax = spec->ymin = spec->ymax = spec->y2min = spec->y2max = NAN;
    spec->width_px = 1000;
    spec->height_px = 600;
}

/* A gnuplot double-quoted string: backslashes and quotes escaped. */
static void put_string(FILE *f, const char *s)
{
    fputc('"', f);
    for (; s != NULL && *s; s++) {
        if (*s == '"' || *s == '\\')
            fputc('\\', f);
        fputc(*s, f);
    }
    fputc('"', f);
}

static void put_range(FILE *f, const char *axis, double lo, double hi)
{
    if (isnan(lo) && isnan(hi))
        return;
    fprintf(f, "set %srange [", axis);
    if (!isnan(lo))
        fprintf(f, "%.17g", lo);
    fputc(':', f);
    if (!isnan(hi))
        fprintf(f, "%.17g", hi);
    fprintf(f, "]\n");
}

static int write_data(const char *path, const plot_spec_t *spec)
{
    FILE *f = fopen(path, "w");
    if (f == NULL)
        return -1;
    for (int i = 0; i < spec->n_series; i++) {
        const plot_series_t *s = &spec->series[i];
        size_t st = s->stride ? s->stride : 1;
        double xs = s->xscale != 0.0 ? s->xscale : 1.0, ys = s->yscale != 0.0 ? s->yscale : 1.0;
        fprintf(f, "# %s\n", s->title ? s->title : "");
        for (size_t k = 0; k < s->n; k++) {
            double x = s->x[k * st] * xs, y = s->y[k * st] * ys;
            if (isfinite(x) && isfinite(y))
                fprintf(f, "%.9g %.9g\n", x, y);
            else
                fprintf(f, "NaN NaN\n");
        }
        /* Two blank lines end a data block, so that `index i` selects series i. */
        fprintf(f, "\n\n");
    }
    return fclose(f) == 0 ? 0 : -1;
}

static int write_script(const char *path, const char *png, const char *dat, const plot_spec_t *spec)
{
    FILE *f = fopen(path, "w");
    if (f == NULL)
        return -1;
    fprintf(f, "# drawn by pressctl (cli/plot.c); run `gnuplot %s` to redraw\n", path);
    fprintf(f, "set terminal pngcairo size %d,%d enhanced font \"sans,11\"\n", spec->width_px,
            spec->height_px);
    fprintf(f, "set output ");
    put_string(f, png);
    fprintf(f, "\nset title ");
    put_string(f, spec->title);
    fprintf(f, " noenhanced\nset xlabel ");
    put_string(f, spec->xlabel);
    fprintf(f, " noenhanced\nset ylabel ");
    put_string(f, spec->ylabel);
    fprintf(f, " noenhanced\n");
    if (spec->y2label != NULL) {
        fprintf(f, "set y2label ");
        put_string(f, spec->y2label);
        fprintf(f, " noenhanced\nset y2tics\nset ytics nomirror\n");
    }
    fprintf(f, "set grid\nset key outside bottom center horizontal noenhanced\n");
    put_range(f, "x", spec->xmin, spec->xmax);
    put_range(f, "y", spec->ymin, spec->ymax);
    put_range(f, "y2", spec->y2min, spec->y2max);
    fprintf(f, "plot ");
    for (int i = 0; i < spec->n_series; i++) {
        const plot_series_t *s = &spec->series[i];
        fprintf(f, "%s", i ? ", \\\n     " : "");
        put_string(f, dat);
        fprintf(f, " index %d using 1:2 axes x1y%d with %s title ", i, s->y2 ? 2 : 1,
                s->style ? s->style : "lines lw 2");
        put_string(f, s->title);
    }
    fprintf(f, "\n");
    return fclose(f) == 0 ? 0 : -1;
}

/* Runs gnuplot on the script with its output in log; returns its exit status or -1. */
static int run_gnuplot(const char *script, const char *log, char *err, size_t errlen)
{
    const char *prog = getenv("PRESS_GNUPLOT");
    if (prog == NULL || *prog == '\0')
        prog = "gnuplot";
    posix_spawn_file_actions_t fa;
    posix_spawn_file_actions_init(&fa);
    posix_spawn_file_actions_addopen(&fa, 0, "/dev/null", O_RDONLY, 0);
    posix_spawn_file_actions_addopen(&fa, 1, log, O_WRONLY | O_CREAT | O_TRUNC, 0644);
    posix_spawn_file_actions_adddup2(&fa, 1, 2);
    char *args[] = {(char *)prog, (char *)script, NULL};
    pid_t pid;
    int rc = posix_spawnp(&pid, prog, &fa, NULL, args, environ);
    posix_spawn_file_actions_destroy(&fa);
    if (rc != 0) {
        snprintf(err, errlen, "cannot start %s: %s (install gnuplot-nox or set PRESS_GNUPLOT)",
                 prog, strerror(rc));
        return -1;
    }
    int status = 0;
    while (waitpid(pid, &status, 0) < 0) {
        if (errno != EINTR) {
            snprintf(err, errlen, "waiting for %s: %s", prog, strerror(errno));
            return -1;
        }
    }
    if (WIFEXITED(status) && WEXITSTATUS(status) == 0)
        return 0;
    /* The first line gnuplot wrote says what went wrong. */
    char first[200] = "";
    FILE *f = fopen(log, "r");
    if (f != NULL) {
        if (fgets(first, sizeof first, f) == NULL)
            first[0] = '\0';
        fclose(f);
    }
    first[strcspn(first, "\n")] = '\0';
    snprintf(err, errlen, "%s %s failed (%s %d)%s%s; see %s", prog, script,
             WIFEXITED(status) ? "exit" : "signal",
             WIFEXITED(status) ? WEXITSTATUS(status) : WTERMSIG(status), first[0] ? ": " : "",
             first, log);
    return -1;
}

int plot_xy(const char *path_png, const plot_spec_t *spec, char *err, size_t errlen)
{
    size_t len = strlen(path_png);
    if (len < 5 || strcmp(path_png + len - 4, ".png") != 0 || len > 4000) {
        snprintf(err, errlen, "%s: a plot's file name must end in .png", path_png);
        return -1;
    }
    char *base = malloc(len + 8);
    char *dat = malloc(len + 8), *gp = malloc(len + 8), *log = malloc(len + 8);
    int rc = -1;
    if (base == NULL || dat == NULL || gp == NULL || log == NULL) {
        snprintf(err, errlen, "%s: out of memory", path_png);
        goto out;
    }
    memcpy(base, path_png, len - 4);
    base[len - 4] = '\0';
    snprintf(dat, len + 8, "%s.dat", base);
    snprintf(gp, len + 8, "%s.gp", base);
    snprintf(log, len + 8, "%s.log", base);
    if (write_data(dat, spec) != 0) {
        snprintf(err, errlen, "%s: cannot write: %s", dat, strerror(errno));
        goto out;
    }
    if (write_script(gp, path_png, dat, spec) != 0) {
        snprintf(err, errlen, "%s: cannot write: %s", gp, strerror(errno));
        goto out;
    }
    if (run_gnuplot(gp, log, err, errlen) != 0)
        goto out;
    unlink(log);
    rc = 0;
out:
    free(base);
    free(dat);
    free(gp);
    free(log);
    return rc;
}
