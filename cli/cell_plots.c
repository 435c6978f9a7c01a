/* cell_plots: the run's PNG plots (report_plots in cell_report.h), drawn through the project's
 * gnuplot wrapper (plot.h) from the production strokes of cycles.csv. */
#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "cell_csv.h"
#include "cell_report.h"
#include "plot.h"
#include "press.h"

/* Columns kept per row, in this order, as one interleaved array (plot_series_t.stride). */
enum { P_T, P_CMD, P_ACT, P_FE, P_FF, P_TQ, P_FORCE, P_DOWN_H, P_N };

/* Reads the rows of the production strokes (SynchronizedMotion) into a new array of P_N doubles
 * per row. P_DOWN_H is the ram height on the down stroke while there is force, NAN elsewhere
 * (gnuplot leaves NAN points out), for the force-height plot. */
static double *load_rows(const char *csv_path, size_t *n_rows, char *err, size_t errlen)
{
    csv_reader_t rd;
    static const char *const names[] = {"time_s",
                                        "ram_height_cmd_m",
                                        "ram_height_act_m",
                                        "following_error_m",
                                        "motor_torque_ff_Nm",
                                        "motor_torque_act_Nm",
                                        "force_est_N",
                                        "ram_speed_m_s",
                                        "axis_state"};
    int col[9];
    if (csv_open_columns(&rd, csv_path, names, 9, col, err, errlen) != 0)
        return NULL;
    int c_truth = csv_column(&rd, "forming_force_N");
    size_t cap = 4096, n = 0;
    double *v = malloc(cap * P_N * sizeof *v);
    while (v != NULL && csv_next(&rd) == 1) {
        if (csv_axis_state(&rd, col[8]) != press_AXIS_SYNCHRONIZED_MOTION)
            continue;
        if (n == cap) {
            cap *= 2;
            double *nv = realloc(v, cap * P_N * sizeof *v);
            if (nv == NULL) {
                free(v);
                v = NULL;
                break;
            }
            v = nv;
        }
        double *r = v + n * P_N;
        for (int i = 0; i < P_DOWN_H; i++)
            r[i] = csv_num(&rd, col[i]);
        if (c_truth >= 0)
            r[P_FORCE] = csv_num(&rd, c_truth);
        bool down = csv_num(&rd, col[7]) < 0;
        r[P_DOWN_H] = down && r[P_FORCE] > 0 ? r[P_ACT] : NAN;
        n++;
    }
    csv_close(&rd);
    if (v == NULL)
        snprintf(err, errlen, "%s: out of memory", csv_path);
    else if (n == 0)
        snprintf(err, errlen, "%s: no rows of production strokes (SynchronizedMotion) to plot",
                 csv_path);
    if (n == 0) {
        free(v);
        return NULL;
    }
    *n_rows = n;
    return v;
}

static plot_series_t column(const double *rows, size_t n, int x, int y, const char *title,
                            double xscale, double yscale)
{
    plot_series_t s;
    memset(&s, 0, sizeof s);
    s.title = title;
    s.x = rows + x;
    s.y = rows + y;
    s.n = n;
    s.stride = P_N;
    s.xscale = xscale;
    s.yscale = yscale;
    return s;
}

/* The three plots against time: each a title, a y label and one or two columns (the second
 * dashed), with a scale from SI to the unit of the label. */
typedef struct time_plot {
    const char *file, *title, *ylabel;
    int y[2];
    const char *legend[2];
    double yscale;
} time_plot_t;

static const time_plot_t time_plots[] = {
    {"ram_height.png",
     "Ram height: command and linear encoder",
     "ram height above BDC (mm)",
     {P_CMD, P_ACT},
     {"command", "actual (linear encoder)"},
     1e3},
    {"following_error.png",
     "Ram following error (command - linear encoder)",
     "following error (um)",
     {P_FE, -1},
     {"following error", NULL},
     1e6},
    /* The runtime's feedforward (Eq. 7, 13) against the drive's actual torque. */
    {"motor_torque.png",
     "Motor torque: feedforward and actual",
     "motor torque (Nm)",
     {P_TQ, P_FF},
     {"actual (drive)", "feedforward"},
     1},
};

int report_plots(const char *csv_path, const char *out_dir, const cfg_press_t *cfg,
                 char names[][512], int max, char *err, size_t errlen)
{
    size_t n = 0;
    double *rows = load_rows(csv_path, &n, err, errlen);
    if (rows == NULL)
        return -1;
    int written = 0;
    plot_spec_t spec;
    plot_series_t s[2];
    char path[512];

    for (size_t k = 0; k < sizeof time_plots / sizeof time_plots[0]; k++) {
        const time_plot_t *tp = &time_plots[k];
        plot_spec_init(&spec);
        spec.title = tp->title;
        spec.xlabel = "time (s)";
        spec.ylabel = tp->ylabel;
        spec.n_series = tp->y[1] >= 0 ? 2 : 1;
        for (int i = 0; i < spec.n_series; i++)
            s[i] = column(rows, n, P_T, tp->y[i], tp->legend[i], 1, tp->yscale);
        s[1].style = "lines lw 1 dt 2";
        spec.series = s;
        snprintf(path, sizeof path, "%s/%s", out_dir, tp->file);
        if (plot_xy(path, &spec, err, errlen) != 0)
            goto fail;
        if (written < max)
            snprintf(names[written], 512, "%s", path);
        written++;
    }

    /* Forming force against ram height on the down stroke, over the press's capacity curve (the
     * force the motor's peak torque holds at each height, Fig. 6b). The capacity is infinite at
     * the dead centres, so the plot is cut at 1.5 times the nominal force. */
    enum { N_CAP = 400 };
    double cap_h[N_CAP], cap_f[N_CAP];
    double stroke = cfg_stroke_m(cfg);
    for (int i = 0; i < N_CAP; i++) {
        cap_h[i] = stroke * (0.0025 + 0.995 * i / (N_CAP - 1.0));
        cap_f[i] = cfg_capacity_N(cfg, cap_h[i]);
    }
    plot_spec_init(&spec);
    spec.title = "Forming force against ram height, over the capacity curve";
    spec.xlabel = "ram height above BDC (mm)";
    spec.ylabel = "force (kN)";
    spec.xmin = 0;
    spec.xmax = stroke * 1e3;
    spec.ymin = 0;
    spec.ymax = 1.5 * cfg->nominal_force_N / 1e3;
    memset(&s[0], 0, sizeof s[0]);
    s[0].title = "capacity (motor peak torque)";
    s[0].x = cap_h;
    s[0].y = cap_f;
    s[0].n = N_CAP;
    s[0].xscale = 1e3;
    s[0].yscale = 1e-3;
    s[1] = column(rows, n, P_DOWN_H, P_FORCE, "forming force (down stroke)", 1e3, 1e-3);
    s[1].style = "points pt 7 ps 0.3";
    spec.series = s;
    spec.n_series = 2;
    snprintf(path, sizeof path, "%s/force_capacity.png", out_dir);
    if (plot_xy(path, &spec, err, errlen) != 0)
        goto fail;
    if (written < max)
        snprintf(names[written], 512, "%s", path);
    written++;
    free(rows);
    return written;
fail:
    free(rows);
    return -1;
}
