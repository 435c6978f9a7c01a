/* cell_report: summary of a press-cell run from its cycles.csv (see cell_report.h). */
#include "cell_report.h"

#include <errno.h>
#include <math.h>
#include <stdlib.h>
#include <string.h>

#include <cjson/cJSON.h>

#include "cell_csv.h"
#include "press.h"
#include "press/drvcheck.h"

/* The number of the stroke's group for stroke_count value sc (groups in order of appearance). */
static report_stroke_t *stroke_of(report_t *r, double sc, double *first_sc)
{
    if (*first_sc < 0)
        *first_sc = sc;
    double k = sc - *first_sc;
    if (k < 0 || k >= REPORT_MAX_STROKES)
        return NULL;
    unsigned long i = (unsigned long)k;
    while (r->n_per_stroke <= i) {
        report_stroke_t *p = &r->per_stroke[r->n_per_stroke];
        memset(p, 0, sizeof *p);
        p->stroke = r->n_per_stroke + 1;
        p->cmd_min = INFINITY;
        p->bdc_height_m = p->bdc_error_m = p->bdc_offset_m = NAN;
        p->force_peak_measured_N = NAN;
        r->n_per_stroke++;
    }
    return &r->per_stroke[i];
}

int report_from_csv(const char *csv_path, report_t *r, char *err, size_t errlen)
{
    csv_reader_t rd;
    enum { C_CYCLE, C_CMD, C_ACT, C_FE, C_FF, C_TQ, C_FORCE, C_AXIS, C_STROKE, C_TOUCH, C_W, C_N };
    static const char *const names[C_N] = {"cycle",
                                           "ram_height_cmd_m",
                                           "ram_height_act_m",
                                           "following_error_m",
                                           "motor_torque_ff_Nm",
                                           "motor_torque_act_Nm",
                                           "force_est_N",
                                           "axis_state",
                                           "stroke_count",
                                           "in_touch",
                                           "crank_speed_act_rad_s"};
    int col[C_N];
    if (csv_open_columns(&rd, csv_path, names, C_N, col, err, errlen) != 0)
        return -1;
    /* The plant's true forming force, when the recording carries it (press-runtime's
     * force_measured_N, or a forming_force_N column), the cam's expectation, the bus power. */
    int c_truth_force = csv_column(&rd, "force_measured_N");
    if (c_truth_force < 0)
        c_truth_force = csv_column(&rd, "forming_force_N");
    int c_expected = csv_column(&rd, "force_expected_N");
    int c_bus = csv_column(&rd, "bus_power_W");
    int c_bdc_off = csv_column(&rd, "bdc_offset_m");
    double f_exp_peak = 0, f_est_peak = 0, f_meas_peak = NAN, first_sc = -1;
    double *bus = NULL;
    size_t n_bus = 0, cap_bus = 0;
    int bus_ok = c_bus >= 0;
    memset(r->per_stroke, 0, sizeof r->per_stroke);
    r->n_per_stroke = 0;

    double sum_tq2 = 0, sum_err2 = 0;
    double fe_max = 0, fe_touch = 0, tq_peak = 0, f_peak = 0, w_max = 0;
    unsigned long rows = 0, motion = 0, touch = 0, gaps = 0;
    double stroke_first = -1, stroke_last = -1, prev_cycle = -1;
    while (csv_next(&rd) == 1) {
        rows++;
        double cyc = csv_num(&rd, col[C_CYCLE]);
        if (prev_cycle >= 0 && cyc != prev_cycle + 1)
            gaps++;
        prev_cycle = cyc;
        if (csv_axis_state(&rd, col[C_AXIS]) != press_AXIS_SYNCHRONIZED_MOTION) {
            if (stroke_first >= 0 && stroke_last < csv_num(&rd, col[C_STROKE]))
                stroke_last = csv_num(&rd, col[C_STROKE]);
            continue;
        }
        motion++;
        double stroke = csv_num(&rd, col[C_STROKE]);
        if (stroke_first < 0)
            stroke_first = stroke;
        if (stroke > stroke_last)
            stroke_last = stroke;
        double fe = fabs(csv_num(&rd, col[C_FE]));
        double tq = csv_num(&rd, col[C_TQ]);
        double ff = csv_num(&rd, col[C_FF]);
        double f_est = csv_num(&rd, col[C_FORCE]);
        double f_meas = c_truth_force >= 0 ? csv_num(&rd, c_truth_force) : NAN;
        double f_exp = c_expected >= 0 ? csv_num(&rd, c_expected) : NAN;
        fe_max = fmax(fe_max, fe);
        int in_touch = csv_bool(&rd, col[C_TOUCH]);
        if (in_touch) {
            touch++;
            fe_touch = fmax(fe_touch, fe);
        }
        tq_peak = fmax(tq_peak, fabs(tq));
        sum_tq2 += tq * tq;
        sum_err2 += (tq - ff) * (tq - ff);
        /* Without a measurement (an old recording), the force column is the figure. */
        f_peak = fmax(f_peak, fabs(c_truth_force >= 0 ? f_meas : f_est));
        if (isfinite(f_meas))
            f_meas_peak = isfinite(f_meas_peak) ? fmax(f_meas_peak, fabs(f_meas)) : fabs(f_meas);
        if (isfinite(f_exp))
            f_exp_peak = fmax(f_exp_peak, fabs(f_exp));
        if (isfinite(f_est))
            f_est_peak = fmax(f_est_peak, fabs(f_est));
        if (bus_ok) {
            double P = csv_num(&rd, c_bus);
            if (!isfinite(P))
                bus_ok = 0;
            else {
                if (n_bus == cap_bus) {
                    size_t nc = cap_bus ? 2 * cap_bus : 4096;
                    double *nb = realloc(bus, nc * sizeof *nb);
                    if (nb == NULL)
                        bus_ok = 0;
                    else
                        bus = nb, cap_bus = nc;
                }
                if (bus_ok)
                    bus[n_bus++] = P;
            }
        }
        report_stroke_t *ps = stroke_of(r, stroke, &first_sc);
        if (ps != NULL) {
            ps->fe_max_m = fmax(ps->fe_max_m, fe);
            if (in_touch)
                ps->touch_fe_max_m = fmax(ps->touch_fe_max_m, fe);
            ps->sum_tq2 += tq * tq;
            ps->sum_err2 += (tq - ff) * (tq - ff);
            if (isfinite(f_meas))
                ps->force_peak_measured_N = isfinite(ps->force_peak_measured_N)
                                                ? fmax(ps->force_peak_measured_N, fabs(f_meas))
                                                : fabs(f_meas);
            if (isfinite(f_exp))
                ps->force_peak_expected_N = fmax(ps->force_peak_expected_N, fabs(f_exp));
            double cmd = csv_num(&rd, col[C_CMD]), act = csv_num(&rd, col[C_ACT]);
            if (cmd <= ps->cmd_min + 1e-9) { /* the lowest commanded point; its last row */
                ps->cmd_min = fmin(ps->cmd_min, cmd);
                ps->bdc_height_m = act;
                ps->bdc_error_m = cmd - act;
                ps->bdc_offset_m = c_bdc_off >= 0 ? csv_num(&rd, c_bdc_off) : NAN;
            }
        }
        w_max = fmax(w_max, fabs(csv_num(&rd, col[C_W])));
    }
    int bad = rd.bad_line;
    csv_close(&rd);
    if (bad > 0) {
        snprintf(err, errlen, "%s: line %d: not a row of numbers", csv_path, bad);
        return -1;
    }
    r->rows = rows;
    r->rows_motion = motion;
    r->rows_touch = touch;
    r->cycle_gaps = gaps;
    r->following_error_max_m = fe_max;
    r->following_error_touch_max_m = fe_touch;
    r->motor_torque_peak_Nm = tq_peak;
    r->motor_torque_rms_Nm = motion ? sqrt(sum_tq2 / (double)motion) : 0;
    r->torque_ff_error_rms_ratio = sum_tq2 > 0 ? sqrt(sum_err2 / sum_tq2) : 0;
    r->ram_force_peak_N = c_truth_force >= 0 ? f_meas_peak : f_peak;
    r->force_peak_expected_N = c_expected >= 0 ? f_exp_peak : NAN;
    r->force_peak_estimated_N = f_est_peak;
    r->force_mismatch = c_expected >= 0 && isfinite(r->ram_force_peak_N) &&
                        fabs(r->ram_force_peak_N - f_exp_peak) > 0.1 * f_exp_peak;
    r->crank_speed_max_rad_s = w_max;
    if (stroke_first >= 0)
        r->strokes_completed = (unsigned long)(stroke_last - stroke_first);
    /* Completed strokes only: the group of the final stroke_count is the rest after them. */
    if (r->n_per_stroke > r->strokes_completed)
        r->n_per_stroke =
            r->strokes_completed < REPORT_MAX_STROKES ? r->strokes_completed : REPORT_MAX_STROKES;
    for (unsigned long i = 0; i < r->n_per_stroke; i++) {
        report_stroke_t *ps = &r->per_stroke[i];
        ps->torque_ff_error_rms_ratio = ps->sum_tq2 > 0 ? sqrt(ps->sum_err2 / ps->sum_tq2) : 0;
    }
    r->bdc_repeatability_m = 0.0;
    unsigned long k0 = r->n_per_stroke > 5 ? r->n_per_stroke - 5 : 0, nk = r->n_per_stroke - k0;
    if (nk >= 2) {
        double m = 0, v = 0;
        for (unsigned long i = k0; i < r->n_per_stroke; i++)
            m += r->per_stroke[i].bdc_height_m;
        m /= (double)nk;
        for (unsigned long i = k0; i < r->n_per_stroke; i++) {
            double d = r->per_stroke[i].bdc_height_m - m;
            v += d * d;
        }
        r->bdc_repeatability_m = sqrt(v / (double)(nk - 1));
    }
    r->energy_drawn_J_per_stroke = r->energy_returned_J_per_stroke = NAN;
    r->regen_power_peak_W = r->capacitor_energy_J = NAN;
    if (bus_ok && n_bus > 0) {
        drvchk_energy_t en;
        drvchk_energy(bus, n_bus, 1e-3, &en); /* one row per 1 ms cycle */
        double ns = r->strokes_completed > 0 ? (double)r->strokes_completed : 1.0;
        r->energy_drawn_J_per_stroke = en.drawn_J / ns;
        r->energy_returned_J_per_stroke = en.returned_J / ns;
        r->regen_power_peak_W = en.regen_power_peak_W;
        r->capacitor_energy_J = en.capacitor_energy_J;
    }
    free(bus);
    return 0;
}

int report_write_json(const char *path, const report_t *r)
{
    cJSON *o = cJSON_CreateObject();
    cJSON_AddNumberToObject(o, "strokes_completed", (double)r->strokes_completed);
    cJSON_AddStringToObject(o, "mode", r->mode);
    cJSON_AddStringToObject(o, "profile", r->profile);
    cJSON_AddStringToObject(o, "plant", r->plant);
    cJSON_AddNumberToObject(o, "cycle_time_s", r->cycle_time_s);
    cJSON_AddNumberToObject(o, "spm", r->spm);
    cJSON_AddNumberToObject(o, "following_error_max_m", r->following_error_max_m);
    cJSON_AddNumberToObject(o, "following_error_touch_max_m", r->following_error_touch_max_m);
    cJSON_AddNumberToObject(o, "motor_torque_peak_Nm", r->motor_torque_peak_Nm);
    cJSON_AddNumberToObject(o, "motor_torque_rms_Nm", r->motor_torque_rms_Nm);
    cJSON_AddNumberToObject(o, "torque_ff_error_rms_ratio", r->torque_ff_error_rms_ratio);
    cJSON_AddNumberToObject(o, "ram_force_peak_N", r->ram_force_peak_N);
    cJSON_AddNumberToObject(o, "force_peak_expected_N", r->force_peak_expected_N);
    cJSON_AddNumberToObject(o, "force_peak_estimated_N", r->force_peak_estimated_N);
    cJSON_AddNumberToObject(o, "cycles", (double)r->cycles);
    cJSON_AddNumberToObject(o, "overruns", (double)r->overruns);
    cJSON_AddNumberToObject(o, "frames_lost", (double)r->frames_lost);
    cJSON_AddNumberToObject(o, "sim_speed_factor", r->sim_speed_factor);
    cJSON_AddStringToObject(o, "final_state", r->final_state);
    cJSON *ps = cJSON_AddArrayToObject(o, "per_stroke");
    for (unsigned long i = 0; i < r->n_per_stroke; i++) {
        const report_stroke_t *s = &r->per_stroke[i];
        cJSON *e = cJSON_CreateObject();
        cJSON_AddNumberToObject(e, "stroke", (double)s->stroke);
        cJSON_AddNumberToObject(e, "touch_fe_max_m", s->touch_fe_max_m);
        cJSON_AddNumberToObject(e, "fe_max_m", s->fe_max_m);
        cJSON_AddNumberToObject(e, "bdc_height_m", s->bdc_height_m);
        cJSON_AddNumberToObject(e, "bdc_error_m", s->bdc_error_m);
        if (isfinite(s->bdc_offset_m))
            cJSON_AddNumberToObject(e, "bdc_offset_m", s->bdc_offset_m);
        cJSON_AddNumberToObject(e, "force_peak_measured_N", s->force_peak_measured_N);
        cJSON_AddNumberToObject(e, "force_peak_expected_N", s->force_peak_expected_N);
        cJSON_AddNumberToObject(e, "torque_ff_error_rms_ratio", s->torque_ff_error_rms_ratio);
        cJSON_AddItemToArray(ps, e);
    }
    cJSON_AddNumberToObject(o, "bdc_repeatability_m", r->bdc_repeatability_m);
    cJSON_AddNumberToObject(o, "energy_drawn_J_per_stroke", r->energy_drawn_J_per_stroke);
    cJSON_AddNumberToObject(o, "energy_returned_J_per_stroke", r->energy_returned_J_per_stroke);
    cJSON_AddNumberToObject(o, "regen_power_peak_W", r->regen_power_peak_W);
    cJSON_AddNumberToObject(o, "capacitor_energy_J", r->capacitor_energy_J);
    char *txt = cJSON_Print(o);
    cJSON_Delete(o);
    if (txt == NULL) {
        errno = ENOMEM;
        return -1;
    }
    FILE *f = fopen(path, "w");
    int rc = -1;
    if (f != NULL) {
        fputs(txt, f);
        fputc('\n', f);
        rc = fclose(f) == 0 ? 0 : -1;
    }
    free(txt);
    return rc;
}

void report_print(FILE *f, const report_t *r, bool paper)
{
    /* The paper's figures (../shared/reference/press-50t.md) for the soft motion on the 50 t
     * press; "-" where the paper gives none. */
    struct row {
        const char *what;
        const char *paper;
        char ours[96];
    } rows[24];
    int n = 0;
#define ROW(w, p, ...)                                                                             \
    do {                                                                                           \
        rows[n].what = (w);                                                                        \
        rows[n].paper = (p);                                                                       \
        snprintf(rows[n].ours, sizeof rows[n].ours, __VA_ARGS__);                                  \
        n++;                                                                                       \
    } while (0)
    ROW("profile", "soft motion", "%s", r->profile);
    ROW("mode", "-", "%s", r->mode);
    ROW("plant", "a real press", "%s", r->plant[0] ? r->plant : "-");
    ROW("strokes completed", "-", "%lu", r->strokes_completed);
    ROW("cycle time", "3 s", "%.3f s", r->cycle_time_s);
    ROW("strokes per minute", "20 spm", "%.2f spm", r->spm);
    ROW("max crank speed", "~7 rad/s (67 rpm)", "%.2f rad/s", r->crank_speed_max_rad_s);
    ROW("following error, touch (measured)", "< 0.025 mm (prototype)", "%.5f mm (%.2f um)",
        r->following_error_touch_max_m * 1e3, r->following_error_touch_max_m * 1e6);
    ROW("following error, stroke (measured)", "-", "%.5f mm (%.2f um)",
        r->following_error_max_m * 1e3, r->following_error_max_m * 1e6);
    ROW("motor torque RMS over the cycle", "110 Nm (< 126 Nm)", "%.1f Nm", r->motor_torque_rms_Nm);
    ROW("motor torque peak", "<= 400 Nm (peak rating)", "%.1f Nm", r->motor_torque_peak_Nm);
    ROW("torque feedforward error (RMS ratio)", "-", "%.2f %%", r->torque_ff_error_rms_ratio * 100);
    ROW("forming force peak, measured (plant)", "265 kN (deep drawing)", "%.1f kN",
        r->ram_force_peak_N / 1e3);
    ROW("forming force peak, expected (cam)", "-", "%.1f kN", r->force_peak_expected_N / 1e3);
    ROW("forming force peak, estimated (torque)", "-", "%.1f kN", r->force_peak_estimated_N / 1e3);
    ROW("BDC repeatability (ram scale, last 5)", "+-0.01 mm (servo presses)", "%.2f um",
        r->bdc_repeatability_m * 1e6);
    ROW("DC bus per stroke: drawn / returned", "-", "%.2f / %.2f kJ",
        r->energy_drawn_J_per_stroke / 1e3, r->energy_returned_J_per_stroke / 1e3);
    ROW("cycles / overruns / frames lost", "-", "%llu / %lu / %lu", r->cycles, r->overruns,
        r->frames_lost);
    ROW("simulation speed", "-", "%.1f x real time", r->sim_speed_factor);
    ROW("final state", "-", "%s", r->final_state);
#undef ROW
    if (paper) {
        fprintf(f, "%-38s %-26s %s\n", "quantity", "paper", "this run");
        fprintf(f, "%-38s %-26s %s\n", "--------", "-----", "--------");
        for (int i = 0; i < n; i++)
            fprintf(f, "%-38s %-26s %s\n", rows[i].what, rows[i].paper, rows[i].ours);
    } else {
        for (int i = 0; i < n; i++)
            fprintf(f, "%-38s %s\n", rows[i].what, rows[i].ours);
    }
    if (r->force_mismatch)
        fprintf(f,
                "warning: the measured forming force peak %.1f kN differs from the expected "
                "%.1f kN by more than 10 %% of the expected peak\n",
                r->ram_force_peak_N / 1e3, r->force_peak_expected_N / 1e3);
}
