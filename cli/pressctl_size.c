/* pressctl size: the paper's motor and reducer selection method (Section 6) for a press and a
 * profile: crank, pinion and motor loads, the checks, the capacity curve, the figures beside the
 * paper's, a CSV of the cycle, gnuplot figures and the catalogue walk (--select).
 *
 * Everything is computed and every file written before anything is printed, so that bad input
 * gives its error and no partial report. Exit codes: 0 ok, 1 a check failed (or --select found no
 * feasible combination), 2 usage or input error. */
#include <cjson/cJSON.h>
#include <errno.h>
#include <math.h>
#include <stddef.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <unistd.h>

#include "plot.h"
#include "pressctl.h"
#include "press/cfg.h"
#include "press/diag.h"
#include "press/fileio.h"
#include "press/opt.h"
#include "press/profile.h"
#include "press/size.h"

#ifndef PRESS_SOURCE_DIR
#define PRESS_SOURCE_DIR "."
#endif

#define DEFAULT_PROFILE     "profiles/soft-motion.json"
#define DEFAULT_CATALOGUE   "config/catalogue.ini"
#define CATALOGUE_MAX_BYTES (256 * 1024)
#define MAX_CANDIDATES      (SIZE_MAX_MOTORS * SIZE_MAX_REDUCERS)
#define G_M_S2              9.80665 /* tonnes-force at the edge only */

typedef struct opts {
    const char *config, *profile, *csv, *plots;
    int json, select;
} opts_t;

enum { O_HELP, O_CONFIG, O_PROFILE, O_JSON, O_CSV, O_PLOTS, O_SELECT };

static const opt_t options[] = {
    OPT_HELP_ROW(O_HELP),
    {O_CONFIG, "config", OPT_ARG, 0, "FILE",
     "the press (default: $PRESS_CONFIG or config/press-50t.ini)"},
    {O_PROFILE, "profile", OPT_ARG, 0, "FILE",
     "the motion (default: " DEFAULT_PROFILE "; a relative path not\n"
     "found here is looked up in the source tree)"},
    {O_JSON, "json", OPT_FLAG, 0, NULL,
     "the figures as JSON (SI units) instead of the text report"},
    {O_CSV, "csv", OPT_ARG, 0, "FILE", "the cycle at 1 ms steps"},
    {O_PLOTS, "plots", OPT_ARG, 0, "DIR",
     "PNG figures in the manner of the paper's Fig. 2, 4, 5, 6 (gnuplot)"},
    {O_SELECT, "select", OPT_FLAG, 0, NULL,
     "walk the method over the catalogue ($PRESS_CATALOGUE or\n" DEFAULT_CATALOGUE
     ") and rank the motor + reducer combinations"},
    OPT_END_ROW,
};

static const opt_spec_t size_spec = {
    "pressctl size",
    "[--config FILE] [--profile FILE] [--json] [--csv FILE]\n"
    "                     [--plots DIR] [--select]",
    NULL,
    options,
    "exit codes: 0 ok, 1 a check failed (--select: no feasible combination),\n"
    "            2 usage or input error",
    0};

static const char *source_dir(void)
{
    const char *e = getenv("PRESS_SOURCE_DIR");
    return (e != NULL && *e != '\0') ? e : PRESS_SOURCE_DIR;
}

/* A relative path that does not exist here is taken from the source tree. */
static const char *resolve(const char *path, char *buf, size_t n)
{
    if (path[0] == '/' || access(path, F_OK) == 0)
        return path;
    snprintf(buf, n, "%s/%s", source_dir(), path);
    return access(buf, F_OK) == 0 ? buf : path;
}

/* Returns 0, 1 for --help, -1 for a usage error (message printed). */
static int parse_args(int argc, char **argv, opts_t *o)
{
    memset(o, 0, sizeof *o);
    opt_parser_t p;
    if (opt_init(&p, &size_spec) != OPT_OK) {
        fprintf(stderr, "%s\n", p.err);
        return -1;
    }
    const char *v;
    for (int id; (id = opt_next(&p, argc, argv, &v)) != OPT_END;) {
        const char **val = NULL;
        switch (id) {
        case O_HELP:
            return 1;
        case O_CONFIG:
            val = &o->config;
            break;
        case O_PROFILE:
            val = &o->profile;
            break;
        case O_CSV:
            val = &o->csv;
            break;
        case O_PLOTS:
            val = &o->plots;
            break;
        case O_JSON:
            o->json = 1;
            break;
        case O_SELECT:
            o->select = 1;
            break;
        default: /* OPT_ERROR */
            fprintf(stderr, "%s\n", p.err);
            return -1;
        }
        if (val != NULL) {
            if (v[0] == '\0') {
                fprintf(stderr, "pressctl size: %s needs a value\n", p.flag);
                return -1;
            }
            *val = v;
        }
    }
    return 0;
}

static void print_diag(const diag_t *d)
{
    for (int i = 0; i < d->n_msgs; i++)
        fprintf(stderr, "%s\n", d->msgs[i]);
    if (d->count > d->n_msgs)
        fprintf(stderr, "(%d more problems)\n", d->count - d->n_msgs);
}

/* ---- CSV ---------------------------------------------------------------------------------- */

static int write_csv(const char *path, const size_trace_t *tr)
{
    size_t cap = 256 + tr->n * 320, len = 0;
    char *buf = malloc(cap);
    if (buf == NULL) {
        fprintf(stderr, "%s: out of memory\n", path);
        return -1;
    }
    len += (size_t)snprintf(buf, cap,
                            "t_s,ram_height_m,ram_speed_m_s,ram_accel_m_s2,crank_angle_rad,"
                            "crank_speed_rad_s,crank_accel_rad_s2,force_N,crank_torque_Nm,"
                            "crank_power_W,motor_speed_rpm,motor_torque_Nm\n");
    for (size_t k = 0; k < tr->n && len < cap; k++) {
        const size_sample_t *s = &tr->s[k];
        int w = snprintf(
            buf + len, cap - len, "%.3f,%.9g,%.9g,%.9g,%.9g,%.9g,%.9g,%.9g,%.9g,%.9g,%.9g,%.9g\n",
            s->t_s, s->ram_height_m, s->ram_speed_m_s, s->ram_accel_m_s2, s->crank_angle_rad,
            s->crank_speed_rad_s, s->crank_accel_rad_s2, s->force_N, s->crank_torque_Nm,
            s->crank_power_W, s->motor_speed_rpm, s->motor_torque_Nm);
        if (w < 0 || (size_t)w >= cap - len) {
            fprintf(stderr, "%s: CSV buffer too small\n", path);
            free(buf);
            return -1;
        }
        len += (size_t)w;
    }
    int rc = fio_write_atomic(path, buf, len);
    if (rc != 0)
        fprintf(stderr, "%s: cannot write: %s\n", path, strerror(errno));
    free(buf);
    return rc;
}

/* ---- plots -------------------------------------------------------------------------------- */

#define SAMPLE_STRIDE  (sizeof(size_sample_t) / sizeof(double))
#define COL(tr, field) (&(tr)->s[0].field)

/* A figure of quantities against time: up to three columns of the trace. */
typedef struct time_col {
    const char *title;
    size_t offset; /* of the column in size_sample_t */
    double scale;  /* SI to the unit in the title */
    int y2;
} time_col_t;

typedef struct time_plot {
    const char *file, *title, *ylabel, *y2label;
    time_col_t col[3];
} time_plot_t;

#define TC(title, field, scale, y2)                                                                \
    {                                                                                              \
        title, offsetof(size_sample_t, field), scale, y2                                           \
    }
static const time_plot_t time_plots[] = {
    {"fig2-ram-force.png",
     "Ram motion and forming force (paper Fig. 2)",
     "ram height above BDC (mm)",
     "forming force (kN)",
     {TC("ram height (mm)", ram_height_m, 1e3, 0), TC("force (kN)", force_N, 1e-3, 1)}},
    {"fig4a-ram.png",
     "Ram velocity and acceleration (paper Fig. 4a)",
     "velocity (m/s)",
     "acceleration (m/s^2)",
     {TC("ram velocity (m/s)", ram_speed_m_s, 1.0, 0),
      TC("ram acceleration (m/s^2)", ram_accel_m_s2, 1.0, 1)}},
    {"fig4b-crank.png",
     "Crank angle, speed and acceleration (paper Fig. 4b; 0 at BDC)",
     "angle (rad), speed (rad/s)",
     "acceleration (rad/s^2)",
     {TC("crank angle (rad)", crank_angle_rad, 1.0, 0),
      TC("crank speed (rad/s)", crank_speed_rad_s, 1.0, 0),
      TC("crank acceleration (rad/s^2)", crank_accel_rad_s2, 1.0, 1)}},
    {"fig5-crank-torque-power.png",
     "Crank torque (Eq. 7) and power (Eq. 9) (paper Fig. 5)",
     "crank torque (kNm)",
     "crank power (kW)",
     {TC("crank torque (kNm)", crank_torque_Nm, 1e-3, 0),
      TC("crank power (kW)", crank_power_W, 1e-3, 1)}},
};

static int draw(const char *dir, const char *name, plot_spec_t *spec, const plot_series_t *s, int n)
{
    char path[4096], err[1024];
    snprintf(path, sizeof path, "%s/%s", dir, name);
    spec->series = s;
    spec->n_series = n;
    if (plot_xy(path, spec, err, sizeof err) != 0) {
        fprintf(stderr, "pressctl size: plot: %s\n", err);
        return -1;
    }
    return 0;
}

static int write_plots(const char *dir, const cfg_press_t *cfg, const size_trace_t *tr,
                       const size_result_t *r)
{
    struct stat st;
    if (stat(dir, &st) != 0) {
        if (mkdir(dir, 0777) != 0) {
            fprintf(stderr, "%s: cannot create the plot folder: %s\n", dir, strerror(errno));
            return -1;
        }
    } else if (!S_ISDIR(st.st_mode)) {
        fprintf(stderr, "%s: not a folder\n", dir);
        return -1;
    }
    const drv_motor_t *m = &cfg->train.motor;
    plot_spec_t sp;
    plot_series_t s[4];
    int bad = 0;

    /* Fig. 2, 4a, 4b, 5: quantities of the cycle against time. */
    for (size_t i = 0; i < sizeof time_plots / sizeof time_plots[0]; i++) {
        const time_plot_t *tp = &time_plots[i];
        plot_spec_init(&sp);
        sp.title = tp->title;
        sp.xlabel = "time (s)";
        sp.ylabel = tp->ylabel;
        sp.y2label = tp->y2label;
        int n = 0;
        for (; n < 3 && tp->col[n].title != NULL; n++) {
            const time_col_t *c = &tp->col[n];
            s[n] = (plot_series_t){.title = c->title,
                                   .x = COL(tr, t_s),
                                   .y = (const double *)((const char *)tr->s + c->offset),
                                   .n = tr->n,
                                   .stride = SAMPLE_STRIDE,
                                   .yscale = c->scale,
                                   .y2 = c->y2};
        }
        bad |= draw(dir, tp->file, &sp, s, n);
    }

    /* Fig. 6a: the motor's speed-torque locus against its envelope. */
    double env_x[] = {0.0, m->speed_max_rpm, m->speed_max_rpm, 0.0, 0.0};
    double env_y[] = {m->torque_peak_Nm, m->torque_peak_Nm, -m->torque_peak_Nm, -m->torque_peak_Nm,
                      m->torque_peak_Nm};
    double rms_x[] = {0.0, m->speed_max_rpm, NAN, 0.0, m->speed_max_rpm};
    double rms_y[] = {m->torque_rms_limit_Nm, m->torque_rms_limit_Nm, NAN, -m->torque_rms_limit_Nm,
                      -m->torque_rms_limit_Nm};
    double op_x[] = {m->speed_rated_rpm}, op_y[] = {m->torque_rated_Nm};
    plot_spec_init(&sp);
    sp.title = "Motor speed-torque locus (Eq. 12, 13) and the motor's envelope (paper Fig. 6a)";
    sp.xlabel = "motor speed (rpm)";
    sp.ylabel = "motor torque (Nm)";
    sp.xmin = 0.0;
    sp.xmax = m->speed_max_rpm * 1.1;
    sp.ymin = -m->torque_peak_Nm * 1.15;
    sp.ymax = m->torque_peak_Nm * 1.15;
    s[0] = (plot_series_t){.title = "locus over the cycle",
                           .x = COL(tr, motor_speed_rpm),
                           .y = COL(tr, motor_torque_Nm),
                           .n = tr->n,
                           .stride = SAMPLE_STRIDE,
                           .style = "lines lw 2"};
    s[1] = (plot_series_t){.title = "peak torque and maximum speed",
                           .x = env_x,
                           .y = env_y,
                           .n = 5,
                           .style = "lines lw 2 dt 2"};
    s[2] = (plot_series_t){.title = "permissible RMS torque",
                           .x = rms_x,
                           .y = rms_y,
                           .n = 5,
                           .style = "lines lw 1 dt 3"};
    s[3] = (plot_series_t){
        .title = "rated point", .x = op_x, .y = op_y, .n = 1, .style = "points pt 7 ps 1.5"};
    bad |= draw(dir, "fig6a-motor-locus.png", &sp, s, 4);

    /* Fig. 6b: stroke capacity from the motor's peak torque. */
    const size_capacity_t *c = &r->capacity;
    double nom_x[] = {0.0, cfg_stroke_m(cfg)}, nom_y[] = {c->rated_force_N, c->rated_force_N};
    double rp_x[] = {c->rated_height_m}, rp_y[] = {c->rated_force_N};
    double tf = 1.0 / (1000.0 * G_M_S2);
    plot_spec_init(&sp);
    sp.title = "Stroke capacity at the motor's peak torque (paper Fig. 6b)";
    sp.xlabel = "ram height above BDC (mm)";
    sp.ylabel = "force (t)";
    sp.xmin = 0.0;
    sp.xmax = cfg_stroke_m(cfg) * 1e3;
    sp.ymin = 0.0;
    sp.ymax = 3.0 * c->rated_force_N * tf;
    s[0] = (plot_series_t){.title = "capacity",
                           .x = c->height_m,
                           .y = c->force_N,
                           .n = (size_t)c->n,
                           .xscale = 1e3,
                           .yscale = tf};
    s[1] = (plot_series_t){.title = "nominal force",
                           .x = nom_x,
                           .y = nom_y,
                           .n = 2,
                           .xscale = 1e3,
                           .yscale = tf,
                           .style = "lines lw 1 dt 2"};
    s[2] = (plot_series_t){.title = "rated point",
                           .x = rp_x,
                           .y = rp_y,
                           .n = 1,
                           .xscale = 1e3,
                           .yscale = tf,
                           .style = "points pt 7 ps 1.5"};
    bad |= draw(dir, "fig6b-capacity.png", &sp, s, 3);
    return bad ? -1 : 0;
}

/* ---- JSON --------------------------------------------------------------------------------- */

static cJSON *json_report(const cfg_press_t *cfg, const size_result_t *r,
                          const size_catalogue_t *cat, const size_candidate_t *cand, int n_cand)
{
    const dyn_params_t *mp = &cfg->mech;
    const drv_motor_t *m = &cfg->train.motor;
    cJSON *root = cJSON_CreateObject();
    cJSON *o = cJSON_AddObjectToObject(root, "press");
    cJSON_AddNumberToObject(o, "r_m", mp->kin.r_m);
    cJSON_AddNumberToObject(o, "l_m", mp->kin.l_m);
    cJSON_AddNumberToObject(o, "m1_kg", mp->m1_kg);
    cJSON_AddNumberToObject(o, "I1_kgm2", mp->I1_kgm2);
    cJSON_AddNumberToObject(o, "r1_m", mp->r1_m);
    cJSON_AddNumberToObject(o, "m2_kg", mp->m2_kg);
    cJSON_AddNumberToObject(o, "I2_kgm2", mp->I2_kgm2);
    cJSON_AddNumberToObject(o, "l1_m", mp->l1_m);
    cJSON_AddNumberToObject(o, "m3_kg", mp->m3_kg);

    o = cJSON_AddObjectToObject(root, "drive");
    cJSON_AddNumberToObject(o, "ratio_total", drv_ratio_total(&cfg->train));
    cJSON_AddNumberToObject(o, "efficiency_total", drv_efficiency_total(&cfg->train));
    cJSON_AddStringToObject(o, "motor_name", m->name);
    cJSON_AddNumberToObject(o, "motor_inertia_kgm2", m->rotor_inertia_kgm2);
    cJSON_AddNumberToObject(o, "gear_inertia_kgm2", r->inertia.gear_kgm2);
    cJSON_AddNumberToObject(o, "torque_peak_limit_Nm", m->torque_peak_Nm);
    cJSON_AddNumberToObject(o, "torque_rms_limit_Nm", m->torque_rms_limit_Nm);
    cJSON_AddNumberToObject(o, "speed_limit_rpm", m->speed_max_rpm);

    o = cJSON_AddObjectToObject(root, "crank");
    cJSON_AddNumberToObject(o, "speed_max_rad_s", r->crank.speed_max_rad_s);
    cJSON_AddNumberToObject(o, "torque_max_Nm", r->crank.torque_max_Nm);
    cJSON_AddNumberToObject(o, "power_max_W", r->crank.power_max_W);

    o = cJSON_AddObjectToObject(root, "pinion");
    cJSON_AddNumberToObject(o, "speed_max_rpm", r->pinion.speed_max_rpm);
    cJSON_AddNumberToObject(o, "torque_max_Nm", r->pinion.torque_max_Nm);
    cJSON_AddNumberToObject(o, "power_max_W", r->pinion.power_max_W);

    o = cJSON_AddObjectToObject(root, "motor");
    cJSON_AddNumberToObject(o, "speed_max_rpm", r->motor.speed_max_rpm);
    cJSON_AddNumberToObject(o, "torque_peak_Nm", r->motor.torque_peak_Nm);
    cJSON_AddNumberToObject(o, "torque_rms_Nm", r->motor.torque_rms_Nm);
    cJSON_AddNumberToObject(o, "load_inertia_kgm2", r->inertia.load_kgm2);
    cJSON_AddNumberToObject(o, "inertia_ratio", r->inertia.ratio);

    o = cJSON_AddObjectToObject(root, "capacity");
    cJSON_AddNumberToObject(o, "rated_force_N", r->capacity.rated_force_N);
    cJSON_AddNumberToObject(o, "rated_height_m", r->capacity.rated_height_m);
    cJSON *curve = cJSON_AddArrayToObject(o, "curve");
    for (int i = 0; i < r->capacity.n; i++) {
        cJSON *pt = cJSON_CreateObject();
        cJSON_AddNumberToObject(pt, "height_m", r->capacity.height_m[i]);
        cJSON_AddNumberToObject(pt, "force_N", r->capacity.force_N[i]);
        cJSON_AddItemToArray(curve, pt);
    }

    cJSON_AddNumberToObject(root, "spm_max_unloaded", r->spm_max_unloaded);

    o = cJSON_AddObjectToObject(root, "checks");
    cJSON_AddBoolToObject(o, "peak_torque_ok", r->checks.peak_torque_ok);
    cJSON_AddBoolToObject(o, "rms_torque_ok", r->checks.rms_torque_ok);
    cJSON_AddBoolToObject(o, "speed_ok", r->checks.speed_ok);
    cJSON_AddBoolToObject(o, "inertia_ratio_ok", r->checks.inertia_ratio_ok);
    cJSON_AddBoolToObject(o, "power_ok", r->checks.power_ok);
    cJSON_AddBoolToObject(o, "regen_ok", r->checks.regen_ok);
    cJSON_AddBoolToObject(o, "envelope_ok", r->checks.envelope_ok);

    /* Regeneration, per stroke on the DC bus (drvcheck.h): what a braking resistor or a
     * capacitor bank is sized from. */
    o = cJSON_AddObjectToObject(root, "regeneration");
    cJSON_AddNumberToObject(o, "motoring_power_peak_W", r->drive.motoring_power_peak_W);
    cJSON_AddNumberToObject(o, "regen_power_peak_W", r->energy.regen_power_peak_W);
    cJSON_AddNumberToObject(o, "energy_drawn_J_per_stroke", r->energy.drawn_J);
    cJSON_AddNumberToObject(o, "energy_returned_J_per_stroke", r->energy.returned_J);
    cJSON_AddNumberToObject(o, "bus_power_mean_W", r->energy.mean_power_W);
    cJSON_AddNumberToObject(o, "capacitor_energy_J", r->energy.capacitor_energy_J);

    /* Only with --select: the ranking (not part of the base report's keys). */
    if (cand != NULL) {
        cJSON *sel = cJSON_AddArrayToObject(root, "select");
        for (int i = 0; i < n_cand; i++) {
            const size_candidate_t *c = &cand[i];
            cJSON *e = cJSON_CreateObject();
            cJSON_AddStringToObject(e, "motor", cat->motor[c->motor].name);
            cJSON_AddStringToObject(e, "reducer", cat->reducer[c->reducer].name);
            cJSON_AddNumberToObject(e, "reducer_ratio", cat->reducer[c->reducer].ratio);
            cJSON_AddBoolToObject(e, "feasible", c->pass);
            cJSON_AddNumberToObject(e, "torque_peak_Nm", c->torque_peak_Nm);
            cJSON_AddNumberToObject(e, "torque_rms_Nm", c->torque_rms_Nm);
            cJSON_AddNumberToObject(e, "speed_max_rpm", c->speed_max_rpm);
            cJSON_AddNumberToObject(e, "inertia_ratio", c->inertia_ratio);
            cJSON_AddNumberToObject(e, "rated_height_m", c->rated_height_m);
            cJSON_AddStringToObject(e, "reason", c->reason);
            cJSON_AddItemToArray(sel, e);
        }
    }
    return root;
}

/* ---- text report -------------------------------------------------------------------------- */

/* One row of the paper-beside-ours table: relative difference when both are numbers. */
static void row(const char *what, const char *paper_txt, double paper, const char *ours_txt,
                double ours)
{
    char diff[64] = "";
    if (isfinite(paper) && isfinite(ours) && paper != 0.0)
        snprintf(diff, sizeof diff, "%+.1f %%", 100.0 * (ours - paper) / paper);
    printf("  %-40s %-22s %-24s %s\n", what, paper_txt, ours_txt, diff);
}

static void print_report(const char *cfg_path, const char *prof_path, const cfg_press_t *cfg,
                         const cam_table_t *cam, const size_trace_t *tr, const size_result_t *r)
{
    const drv_train_t *t = &cfg->train;
    const drv_motor_t *m = &t->motor;
    const size_inertia_t *in = &r->inertia;
    char b[128];
    double tonne = 1000.0 * G_M_S2;

    printf("pressctl size: %s (%s)\n", cfg->name, cfg_path);
    printf("profile %s (%s): cycle %.3f s, %zu samples at %.0f ms\n", cam->name, prof_path,
           r->cycle_time_s, tr->n, tr->dt_s * 1e3);
    printf("drive: %s; ", m->name);
    for (int k = 0; k < t->n_stages; k++)
        printf("%s%s %.4g at %.3g", k ? ", " : "", t->stage[k].name, t->stage[k].ratio,
               t->stage[k].efficiency);
    printf("; total %.2f at %.4f\n\n", drv_ratio_total(t), drv_efficiency_total(t));

    printf("The paper's figures (reference press, soft motion) beside ours\n");
    printf("  %-40s %-22s %-24s %s\n", "quantity", "paper", "ours", "difference");
    snprintf(b, sizeof b, "%.2f rad/s (%.1f rpm)", r->crank.speed_max_rad_s,
             r->crank.speed_max_rad_s * DRV_RPM_PER_RAD_S);
    row("max crank speed", "about 7 rad/s (67 rpm)", 7.0, b, r->crank.speed_max_rad_s);
    snprintf(b, sizeof b, "%.0f Nm", r->crank.torque_max_Nm);
    row("max crank torque (Eq. 7)", "12100 Nm", 12100.0, b, r->crank.torque_max_Nm);
    snprintf(b, sizeof b, "%.2f kW", r->crank.power_max_W / 1e3);
    row("max crank power (Eq. 9)", "about 10 kW", 10e3, b, r->crank.power_max_W);
    snprintf(b, sizeof b, "%.1f rpm", r->pinion.speed_max_rpm);
    row("pinion max speed (Eq. 12)", "335 rpm", 335.0, b, r->pinion.speed_max_rpm);
    snprintf(b, sizeof b, "%.0f Nm", r->pinion.torque_max_Nm);
    row("pinion max torque (Eq. 12)", "2521 Nm", 2521.0, b, r->pinion.torque_max_Nm);
    snprintf(b, sizeof b, "%.2f kW", r->pinion.power_max_W / 1e3);
    row("pinion max power (Eq. 12)", "10.42 kW", 10.42e3, b, r->pinion.power_max_W);
    snprintf(b, sizeof b, "%.0f Nm", r->pinion.torque_factored_Nm);
    row("pinion torque x torque factor 1.5", "3782 Nm", 3782.0, b, r->pinion.torque_factored_Nm);
    snprintf(b, sizeof b, "%.2f kW", r->pinion.power_factored_W / 1e3);
    row("pinion power x torque factor 1.5", "15 kW", 15e3, b, r->pinion.power_factored_W);
    snprintf(b, sizeof b, "%.2f kW", r->motor.power_required_W / 1e3);
    row("motor power required (Eq. 20, step 8)", "16.28 kW", 16.28e3, b, r->motor.power_required_W);
    snprintf(b, sizeof b, "%.2f kg m^2", in->isys_kgm2);
    row("system inertia on the crank (Eq. 8)", "10.55 kg m^2", 10.55, b, in->isys_kgm2);
    snprintf(b, sizeof b, "%.4f kg m^2", in->pinion_kgm2);
    row("inertia reflected to the pinion (Eq. 21)", "0.519 kg m^2", 0.519, b, in->pinion_kgm2);
    snprintf(b, sizeof b, "%.5f kg m^2", in->load_kgm2);
    row("load inertia at the motor (Eq. 15)", "0.0146 kg m^2", 0.0146, b, in->load_kgm2);
    snprintf(b, sizeof b, "%.3f", in->ratio);
    row("inertia ratio load : motor (Eq. 14)", "about 1", 1.0, b, in->ratio);
    snprintf(b, sizeof b, "%.1f Nm (< %.0f Nm)", r->motor.torque_rms_Nm, m->torque_rms_limit_Nm);
    row("motor RMS torque, 3 s cycle (Eq. 16)", "110 Nm (< 126 Nm)", 110.0, b,
        r->motor.torque_rms_Nm);
    snprintf(b, sizeof b, "%.1f t at %.2f mm, %.0f Nm", r->capacity.rated_force_N / tonne,
             r->capacity.rated_height_m * 1e3, m->torque_peak_Nm);
    row("rated force point (Fig. 6b)", "50 t at 7 mm, 400 Nm", 7.0e-3, b,
        r->capacity.rated_height_m);
    snprintf(b, sizeof b, "%.2f spm", r->spm_max_unloaded);
    row("max strokes/min, no load", "about 71 spm", 71.0, b, r->spm_max_unloaded);
    row("following error in touch near BDC", "< 0.025 mm (measured)", NAN, "-", NAN);
    printf("  %-40s %s\n", "", "(a closed-loop figure: measured by press-cell, not by sizing)");
    printf(
        "  The rated-point difference is that of the height; the paper's 'about' figures are\n"
        "  compared with the number given. The paper's 15 kW is 1.5 x 10.42 kW = 15.6 kW rounded\n"
        "  (its step 8 divides 15.63 kW by 0.96 for the 16.28 kW).\n\n");

    printf("Motor (Eq. 12, 13 stage by stage with efficiency in the direction of power flow)\n");
    printf("  max speed %.0f rpm, peak torque %.1f Nm, RMS torque %.1f Nm, peak power %.2f kW\n\n",
           r->motor.speed_max_rpm, r->motor.torque_peak_Nm, r->motor.torque_rms_Nm,
           r->motor.power_peak_W / 1e3);

    const size_checks_t *c = &r->checks;
    int peak_eq17 = r->motor.torque_peak_Nm < m->torque_peak_Nm;
    int peak_step8 = r->motor.torque_through_reducer_Nm >= r->pinion.torque_factored_Nm;
    printf("Checks\n");
    printf("  [%s] Eq. 17 peak torque: %.1f Nm < %.0f Nm\n", peak_eq17 ? "ok  " : "FAIL",
           r->motor.torque_peak_Nm, m->torque_peak_Nm);
    printf("  [%s] step 8, Eq. 19: %.0f Nm x %.2f x %.2f = %.0f Nm >= %.1f x pinion torque = %.0f "
           "Nm\n",
           peak_step8 ? "ok  " : "FAIL", m->torque_peak_Nm, in->reducer_ratio,
           in->reducer_efficiency, r->motor.torque_through_reducer_Nm, r->limits.torque_factor,
           r->pinion.torque_factored_Nm);
    printf("  [%s] Eq. 17 RMS torque: %.1f Nm < %.0f Nm\n", c->rms_torque_ok ? "ok  " : "FAIL",
           r->motor.torque_rms_Nm, m->torque_rms_limit_Nm);
    printf("  [%s] Eq. 18 speed: %.0f rpm <= %.0f rpm\n", c->speed_ok ? "ok  " : "FAIL",
           r->motor.speed_max_rpm, m->speed_max_rpm);
    printf("  [%s] Eq. 10 power: rated %.2f kW > peak motor power %.2f kW (Eq. 9 at the motor, "
           "motoring)\n",
           c->power_ok ? "ok  " : "FAIL", m->power_rated_W / 1e3, r->motor.power_peak_W / 1e3);
    printf("  [%s] regenerating peak power %.2f kW <= the drive's braking %.2f kW\n",
           c->regen_ok ? "ok  " : "FAIL", r->drive.regen_power_peak_W / 1e3,
           cfg->drive.braking_power_W / 1e3);
    printf("  [%s] voltage limit: at worst %.0f %% of the voltage-limited torque (%.1f Nm needed, "
           "%.1f Nm available at %.0f rpm on a %.0f V bus)\n",
           c->envelope_ok ? "ok  " : "FAIL", r->drive.env_ratio * 100, r->drive.env_torque_Nm,
           r->drive.env_available_Nm, r->drive.env_speed_rpm, cfg->drive.dc_bus_V);
    printf("  [info] regeneration per stroke: %.2f kJ drawn from the DC bus, %.2f kJ returned, "
           "peak %.2f kW returned; a capacitor of %.2f kJ caps the grid at the mean %.2f kW\n",
           r->energy.drawn_J / 1e3, r->energy.returned_J / 1e3, r->energy.regen_power_peak_W / 1e3,
           r->energy.capacitor_energy_J / 1e3, r->energy.mean_power_W / 1e3);
    printf("  [info] step 8, Eq. 20: factored design power %.2f kW = %.1f x %.2f kW / %.2f (%s the "
           "rated %.2f kW)\n",
           r->motor.power_required_W / 1e3, r->limits.torque_factor, r->pinion.power_max_W / 1e3,
           in->reducer_efficiency, r->motor.power_required_W < m->power_rated_W ? "below" : "above",
           m->power_rated_W / 1e3);
    printf("  [%s] Eq. 14 inertia ratio: %.3f <= %.1f\n", c->inertia_ratio_ok ? "ok  " : "FAIL",
           in->ratio, r->limits.inertia_ratio_max);
    printf(
        "\nOptimal ratio (Eq. 11, as printed: sqrt((J_L + J_g) / J_M)) with J_L = %.4f kg m^2\n"
        "  (the load at the pinion shaft, Eq. 21), J_g = %.4f kg m^2 (the reducer at its input)\n"
        "  and J_M = %.4f kg m^2 (rotor): %.2f. The ratio that makes Eq. 14 equal 1 under\n"
        "  Eq. 15, sqrt(J_L / (eta_g (J_M - J_g))): %.2f. This press uses %.2f.\n",
        in->pinion_kgm2, in->gear_kgm2, in->rotor_kgm2, in->optimal_ratio_eq11, in->matched_ratio,
        in->reducer_ratio);
    printf("\nCapacity (Fig. 6b, motor at %.0f Nm): %.1f t held up to %.2f mm above BDC;",
           m->torque_peak_Nm, r->capacity.rated_force_N / tonne, r->capacity.rated_height_m * 1e3);
    const double at_mm[] = {5, 10, 20, 50, 100};
    for (size_t i = 0; i < sizeof at_mm / sizeof at_mm[0]; i++)
        if (at_mm[i] * 1e-3 < cfg_stroke_m(cfg))
            printf("%s %.0f mm: %.1f t", i ? "," : "", at_mm[i],
                   cfg_capacity_N(cfg, at_mm[i] * 1e-3) / tonne);
    printf("\n");
}

static void print_select(const size_catalogue_t *cat, const char *path,
                         const size_candidate_t *cand, int n)
{
    int feasible = 0;
    for (int i = 0; i < n; i++)
        feasible += cand[i].pass;
    printf("\nSelection over %s: %d motors x %d reducers, %d feasible (smallest motor first)\n",
           path, cat->n_motors, cat->n_reducers, feasible);
    printf("  %-4s %-28s %-34s %8s %8s %8s %6s %8s\n", "rank", "motor", "reducer", "peak Nm",
           "RMS Nm", "rpm", "J'/J_M", "50t@mm");
    for (int i = 0; i < n; i++) {
        const size_candidate_t *c = &cand[i];
        char rank[16];
        snprintf(rank, sizeof rank, "%d", i + 1);
        printf("  %-4s %-28s %-34s %8.1f %8.1f %8.0f %6.2f %8.2f\n", c->pass ? rank : "-",
               cat->motor[c->motor].name, cat->reducer[c->reducer].name, c->torque_peak_Nm,
               c->torque_rms_Nm, c->speed_max_rpm, c->inertia_ratio, c->rated_height_m * 1e3);
        if (!c->pass)
            printf("       fails: %s\n", c->reason);
    }
}

/* ---- main --------------------------------------------------------------------------------- */

int pressctl_size_main(int argc, char **argv)
{
    opts_t o;
    int pa = parse_args(argc, argv, &o);
    if (pa != 0) {
        if (pa > 0)
            opt_print_help(&size_spec, stdout);
        return pa > 0 ? 0 : 2;
    }
    int rc = 2;
    char pbuf[4096], cbuf[4096], err[1024];
    const char *cfg_path = o.config ? o.config : cfg_default_path();
    const char *prof_path = resolve(o.profile ? o.profile : DEFAULT_PROFILE, pbuf, sizeof pbuf);
    const char *cat_path = NULL;
    cfg_press_t *cfg = calloc(1, sizeof *cfg);
    size_result_t *res = calloc(1, sizeof *res);
    size_catalogue_t *cat = calloc(1, sizeof *cat);
    size_candidate_t *cand = calloc(MAX_CANDIDATES, sizeof *cand);
    cam_table_t cam;
    size_trace_t tr;
    prof_figures_t fig;
    diag_t d;
    char *text = NULL;
    size_t len = 0;
    int n_cand = 0;
    memset(&cam, 0, sizeof cam);
    memset(&tr, 0, sizeof tr);
    diag_init(&d);
    if (cfg == NULL || res == NULL || cat == NULL || cand == NULL) {
        fprintf(stderr, "pressctl size: out of memory\n");
        goto out;
    }

    /* Input: the press, the profile (parsed, compiled and validated against the press's drive:
     * a profile the motor cannot do is refused here), the catalogue. */
    if (cfg_load(cfg_path, cfg, &d) != 0) {
        print_diag(&d);
        goto out;
    }
    if (cfg->train.n_stages < 1) {
        fprintf(stderr, "%s: the drive train has no stage\n", cfg_path);
        goto out;
    }
    if (fio_read_file(prof_path, PROF_MAX_FILE_BYTES, &text, &len, err, sizeof err) != 0) {
        fprintf(stderr, "%s\n", err);
        goto out;
    }
    if (prof_build(text, len, prof_path, cfg, &cam, &fig, &d) != 0) {
        print_diag(&d);
        goto out;
    }
    if (o.select) {
        const char *e = getenv("PRESS_CATALOGUE");
        cat_path = (e != NULL && *e != '\0') ? e : resolve(DEFAULT_CATALOGUE, cbuf, sizeof cbuf);
        free(text);
        text = NULL;
        if (fio_read_file(cat_path, CATALOGUE_MAX_BYTES, &text, &len, err, sizeof err) != 0) {
            fprintf(stderr, "%s\n", err);
            goto out;
        }
        if (size_catalogue_parse(text, cat_path, cat, &d) != 0) {
            print_diag(&d);
            goto out;
        }
    }

    /* The method: the cycle at 1 ms, the figures, the checks, the catalogue walk. */
    size_limits_t lim = size_limits_default();
    size_err_t se = size_trace_from_cam(&tr, cfg, &cam, SIZE_DT_S);
    if (se == SIZE_OK)
        se = size_run(cfg, &tr, &lim, res);
    if (se == SIZE_OK && o.select)
        se = size_select(cfg, &tr, &lim, cat, cand, MAX_CANDIDATES, &n_cand);
    if (se != SIZE_OK) {
        fprintf(stderr, "pressctl size: %s\n", size_strerror(se));
        goto out;
    }

    /* Files first, so that a failure leaves no partial report. */
    if (o.csv != NULL && write_csv(o.csv, &tr) != 0)
        goto out;
    if (o.plots != NULL && write_plots(o.plots, cfg, &tr, res) != 0)
        goto out;

    if (o.json) {
        cJSON *j = json_report(cfg, res, cat, o.select ? cand : NULL, n_cand);
        char *s = j != NULL ? cJSON_Print(j) : NULL;
        cJSON_Delete(j);
        if (s == NULL) {
            fprintf(stderr, "pressctl size: out of memory\n");
            goto out;
        }
        printf("%s\n", s);
        cJSON_free(s);
    } else {
        print_report(cfg_path, prof_path, cfg, &cam, &tr, res);
        if (o.select)
            print_select(cat, cat_path, cand, n_cand);
    }
    rc = size_checks_pass(&res->checks) ? 0 : 1;
    if (o.select) {
        int feasible = 0;
        for (int i = 0; i < n_cand; i++)
            feasible += cand[i].pass;
        if (feasible == 0)
            rc = 1;
    }
out:
    free(text);
    size_trace_fini(&tr);
    if (cam.theta != NULL)
        cam_fini(&cam);
    diag_fini(&d);
    free(cfg);
    free(res);
    free(cat);
    free(cand);
    return rc;
}
