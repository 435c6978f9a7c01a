/* cell_report: summary of a press-cell run from its cycles.csv (see cell_report.h). */
#include "cell_report.h"

#include <errno.h>
#include <math.h>
#include <stdlib.h>
#include <string.h>

#include <cjson/cJSON.h>

#include "cell_csv.h"
#include "press.h"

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
    /* The plant's true forming force, when the recording carries it, is the better figure. */
    int c_truth_force = csv_column(&rd, "forming_force_N");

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
        double f = c_truth_force >= 0 ? csv_num(&rd, c_truth_force) : csv_num(&rd, col[C_FORCE]);
        fe_max = fmax(fe_max, fe);
        if (csv_bool(&rd, col[C_TOUCH])) {
            touch++;
            fe_touch = fmax(fe_touch, fe);
        }
        tq_peak = fmax(tq_peak, fabs(tq));
        sum_tq2 += tq * tq;
        sum_err2 += (tq - ff) * (tq - ff);
        f_peak = fmax(f_peak, fabs(f));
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
    r->ram_force_peak_N = f_peak;
    r->crank_speed_max_rad_s = w_max;
    if (stroke_first >= 0)
        r->strokes_completed = (unsigned long)(stroke_last - stroke_first);
    return 0;
}

int report_write_json(const char *path, const report_t *r)
{
    cJSON *o = cJSON_CreateObject();
    cJSON_AddNumberToObject(o, "strokes_completed", (double)r->strokes_completed);
    cJSON_AddStringToObject(o, "mode", r->mode);
    cJSON_AddStringToObject(o, "profile", r->profile);
    cJSON_AddNumberToObject(o, "cycle_time_s", r->cycle_time_s);
    cJSON_AddNumberToObject(o, "spm", r->spm);
    cJSON_AddNumberToObject(o, "following_error_max_m", r->following_error_max_m);
    cJSON_AddNumberToObject(o, "following_error_touch_max_m", r->following_error_touch_max_m);
    cJSON_AddNumberToObject(o, "motor_torque_peak_Nm", r->motor_torque_peak_Nm);
    cJSON_AddNumberToObject(o, "motor_torque_rms_Nm", r->motor_torque_rms_Nm);
    cJSON_AddNumberToObject(o, "torque_ff_error_rms_ratio", r->torque_ff_error_rms_ratio);
    cJSON_AddNumberToObject(o, "ram_force_peak_N", r->ram_force_peak_N);
    cJSON_AddNumberToObject(o, "cycles", (double)r->cycles);
    cJSON_AddNumberToObject(o, "overruns", (double)r->overruns);
    cJSON_AddNumberToObject(o, "frames_lost", (double)r->frames_lost);
    cJSON_AddNumberToObject(o, "sim_speed_factor", r->sim_speed_factor);
    cJSON_AddStringToObject(o, "final_state", r->final_state);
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
    } rows[16];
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
    ROW("strokes completed", "-", "%lu", r->strokes_completed);
    ROW("cycle time", "3 s", "%.3f s", r->cycle_time_s);
    ROW("strokes per minute", "20 spm", "%.2f spm", r->spm);
    ROW("max crank speed", "~7 rad/s (67 rpm)", "%.2f rad/s", r->crank_speed_max_rad_s);
    ROW("following error, touch (near BDC)", "< 0.025 mm (prototype)", "%.5f mm (%.2f um)",
        r->following_error_touch_max_m * 1e3, r->following_error_touch_max_m * 1e6);
    ROW("following error, whole stroke", "-", "%.5f mm (%.2f um)", r->following_error_max_m * 1e3,
        r->following_error_max_m * 1e6);
    ROW("motor torque RMS over the cycle", "110 Nm (< 126 Nm)", "%.1f Nm", r->motor_torque_rms_Nm);
    ROW("motor torque peak", "<= 400 Nm (peak rating)", "%.1f Nm", r->motor_torque_peak_Nm);
    ROW("torque feedforward error (RMS ratio)", "-", "%.2f %%", r->torque_ff_error_rms_ratio * 100);
    ROW("forming force peak", "265 kN (deep drawing)", "%.1f kN", r->ram_force_peak_N / 1e3);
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
}
