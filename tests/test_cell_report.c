/* cell_report and cell_csv: the summary figures of a press-cell run computed from a recording,
 * on synthetic recordings whose figures are known in closed form. */
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

#include <cjson/cJSON.h>

#include "cell_csv.h"
#include "cell_report.h"
#include "press/axis_state.h"
#include "client.h"
#include "press_test.h"

/* A recording of `n` production rows (SynchronizedMotion) between two rest rows: torque
 * act = 100 sin, feedforward = 0.98 act (so RMS(act - ff) / RMS(act) = 0.02 exactly), following
 * error 1e-6 * i (touch on rows [n/2, 3n/4)), stroke_count going from 5 to 8 across the run. */
static void write_recording(const char *path, int n, bool torn_tail)
{
    FILE *f = fopen(path, "w");
    assert_non_null(f);
    client_state_csv_header(f);
    press_PressState s;
    memset(&s, 0, sizeof s);
    for (int i = -1; i <= n; i++) {
        s.cycle = (uint64_t)(i + 1);
        s.time_s = 1e-3 * (i + 1);
        bool motion = i >= 0 && i < n;
        s.axis_state = motion ? press_AXIS_SYNCHRONIZED_MOTION : press_AXIS_STANDSTILL;
        s.stroke_count = (uint32_t)(i < 0 ? 5 : i >= n ? 8 : 5 + 3 * i / n);
        double ph = 2 * M_PI * (i < 0 ? 0 : i) / n;
        s.motor_torque_act_Nm = motion ? 100 * sin(ph) : 7.0;
        s.motor_torque_ff_Nm = 0.98 * s.motor_torque_act_Nm;
        /* Outside the production rows the error is large: it must not count. */
        s.following_error_m = motion ? 1e-6 * i : 1.0;
        s.in_touch = motion && i >= n / 2 && i < 3 * n / 4;
        s.force_est_N = motion ? 1000.0 * i : 1e9;
        s.crank_speed_act_rad_s = motion ? -7.0 * sin(ph) : 50;
        client_state_csv_row(f, &s);
    }
    if (torn_tail)
        fputs("123,0.5,0.1", f); /* a recorder killed mid-row */
    fclose(f);
}

static void test_report_figures_over_production_strokes_only(void **state)
{
    (void)state;
    char path[] = "/tmp/test_cell_report_XXXXXX";
    int fd = mkstemp(path);
    close(fd);
    const int n = 4000;
    write_recording(path, n, false);
    static report_t r;
    memset(&r, 0, sizeof r);
    char err[256];
    assert_int_equal(report_from_csv(path, &r, err, sizeof err), 0);
    assert_int_equal(r.rows, n + 2);
    assert_int_equal(r.rows_motion, n);
    assert_int_equal(r.rows_touch, n / 4);
    assert_int_equal(r.cycle_gaps, 0);
    assert_int_equal(r.strokes_completed, 3);
    /* Exact figures of the synthetic data; 1e-12 covers the %.17g round trip. */
    assert_near(r.following_error_max_m, 1e-6 * (n - 1), 1e-12);
    assert_near(r.following_error_touch_max_m, 1e-6 * (3 * n / 4 - 1), 1e-12);
    assert_near(r.torque_ff_error_rms_ratio, 0.02, 1e-12);
    assert_near(r.ram_force_peak_N, 1000.0 * (n - 1), 1e-6);
    /* RMS of 100 sin over whole periods is 100 / sqrt(2) (sampled evenly: exact to rounding);
     * the peak of the sampled sine is within 100 (1 - cos(pi / n)) of 100. */
    assert_near(r.motor_torque_rms_Nm, 100 / sqrt(2), 1e-9);
    assert_near(r.motor_torque_peak_Nm, 100, 100 * (1 - cos(M_PI / n)) + 1e-12);
    assert_near(r.crank_speed_max_rad_s, 7, 7 * (1 - cos(M_PI / n)) + 1e-12);
    /* Per stroke: stroke_count 5, 6, 7 over rows [k n/3, (k+1) n/3): each stroke's largest
     * error is its last row's; the ram command and scale are 0 throughout (BDC at 0, no error,
     * repeatability 0); the feedforward ratio is 0.02 in every stroke. */
    assert_int_equal(r.n_per_stroke, 3);
    for (unsigned long k = 0; k < 3; k++) {
        const report_stroke_t *ps = &r.per_stroke[k];
        assert_int_equal(ps->stroke, k + 1);
        long last = ((long)k + 1) * n / 3 - ((long)((k + 1) * (unsigned long)n) % 3 == 0);
        assert_near(ps->fe_max_m, 1e-6 * (double)last, 1e-12);
        assert_near(ps->bdc_height_m, 0.0, 0.0);
        assert_near(ps->torque_ff_error_rms_ratio, 0.02, 1e-9);
    }
    assert_near(r.bdc_repeatability_m, 0.0, 0.0);
    unlink(path);
}

static void test_report_reads_a_recording_cut_mid_row(void **state)
{
    (void)state;
    char path[] = "/tmp/test_cell_report_XXXXXX";
    int fd = mkstemp(path);
    close(fd);
    write_recording(path, 1000, true);
    report_t r;
    memset(&r, 0, sizeof r);
    char err[256];
    assert_int_equal(report_from_csv(path, &r, err, sizeof err), 0);
    assert_int_equal(r.rows, 1002); /* the torn row is left out */
    unlink(path);
}

static void test_report_names_a_missing_column(void **state)
{
    (void)state;
    char path[] = "/tmp/test_cell_report_XXXXXX";
    int fd = mkstemp(path);
    assert_true(write(fd, "cycle,time_s\n1,0.001\n", 21) == 21);
    close(fd);
    report_t r;
    char err[256] = "";
    assert_int_equal(report_from_csv(path, &r, err, sizeof err), -1);
    assert_non_null(strstr(err, "ram_height_cmd_m"));
    unlink(path);
}

/* One spelling of axis states: the CSV reader reads every name pdds_axis_state_name writes (the
 * one table, model/axis_state) back to its state, and numbers as numbers; anything else is -1. */
static void test_csv_reads_the_axis_state_names_pressctl_writes(void **state)
{
    (void)state;
    char path[] = "/tmp/test_cell_report_XXXXXX";
    int fd = mkstemp(path);
    FILE *f = fdopen(fd, "w");
    assert_non_null(f);
    fputs("axis_state\n", f);
    for (int s = 0; s < PRESS_AXIS_STATE_COUNT; s++)
        fprintf(f, "%s\n%d\n", pdds_axis_state_name((press_AxisState)s), s);
    fputs("SYNCHRONIZED_MOTION\nUnknown\n", f);
    fclose(f);
    csv_reader_t r;
    char err[256] = "";
    assert_int_equal(csv_open(&r, path, err, sizeof err), 0);
    for (int s = 0; s < PRESS_AXIS_STATE_COUNT; s++) {
        assert_string_equal(pdds_axis_state_name((press_AxisState)s), press_axis_state_name(s));
        assert_int_equal(csv_next(&r), 1);
        assert_int_equal(csv_axis_state(&r, 0), s);
        assert_int_equal(csv_next(&r), 1);
        assert_int_equal(csv_axis_state(&r, 0), s);
    }
    assert_int_equal(csv_next(&r), 1);
    assert_int_equal(csv_axis_state(&r, 0), -1); /* the old upper-case spelling is not a name */
    assert_int_equal(csv_next(&r), 1);
    assert_int_equal(csv_axis_state(&r, 0), -1);
    csv_close(&r);
    unlink(path);
}

/* pressctl watch: values that round to zero at their decimals print as 0 (printf alone wrote
 * "-0.0000 mm" for a following error of -40 nm); values that do not keep their sign. */
static void test_watch_prints_no_negative_zero(void **state)
{
    (void)state;
    press_PressState s;
    memset(&s, 0, sizeof s);
    s.ram_height_act_m = -1e-6;       /* -0.001 mm: "0.00" */
    s.ram_height_cmd_m = -4e-6;       /* -0.004 mm: "0.00" */
    s.following_error_m = -4e-8;      /* -0.00004 mm: "0.0000" */
    s.crank_speed_act_rad_s = -0.004; /* "0.00" */
    s.motor_torque_act_Nm = -0.04;    /* "0.0" */
    s.motor_torque_ff_Nm = -12.34;    /* a real negative: "-12.3" */
    s.force_est_N = -40.0;            /* -0.04 kN: "0.0" */
    char line[256];
    client_watch_line(line, sizeof line, &s, "\n");
    assert_null(strstr(line, "-0.0"));
    assert_null(strstr(line, "-0 "));
    assert_non_null(strstr(line, "following error   0.0000 mm"));
    assert_non_null(strstr(line, "ram    0.00 mm (cmd    0.00)"));
    assert_non_null(strstr(line, "(ff   -12.3)"));
    s.following_error_m = -6e-8; /* -0.00006 mm rounds to -0.0001: the sign stays */
    client_watch_line(line, sizeof line, &s, "\n");
    assert_non_null(strstr(line, "following error  -0.0001 mm"));
    assert_true(client_unsigned_zero(-0.0, 3) == 0.0 && !signbit(client_unsigned_zero(-0.0, 3)));
    assert_true(client_unsigned_zero(-0.5, 0) == 0.0);  /* printf: "-0" */
    assert_true(client_unsigned_zero(-0.6, 0) == -0.6); /* printf: "-1" */
}

static void test_summary_json_has_exactly_the_issue_keys(void **state)
{
    (void)state;
    static const char *const keys[] = {
        "strokes_completed", "mode", "profile", "cycle_time_s", "spm", "following_error_max_m",
        "following_error_touch_max_m", "motor_torque_peak_Nm", "motor_torque_rms_Nm",
        "torque_ff_error_rms_ratio", "ram_force_peak_N", "cycles", "overruns", "frames_lost",
        "sim_speed_factor", "final_state",
        /* issue 15 */
        "plant", "force_peak_expected_N", "force_peak_estimated_N", "energy_drawn_J_per_stroke",
        "energy_returned_J_per_stroke", "regen_power_peak_W", "capacitor_energy_J",
        /* issue 16's reporting interface */
        "per_stroke", "bdc_repeatability_m"};
    static report_t r; /* large (per_stroke): not on the stack */
    memset(&r, 0, sizeof r);
    r.strokes_completed = 3;
    snprintf(r.mode, sizeof r.mode, "lockstep");
    snprintf(r.final_state, sizeof r.final_state, "Standstill");
    r.following_error_touch_max_m = 4.5e-6;
    char path[] = "/tmp/test_cell_summary_XXXXXX";
    int fd = mkstemp(path);
    close(fd);
    assert_int_equal(report_write_json(path, &r), 0);
    FILE *f = fopen(path, "r");
    char buf[4096];
    size_t len = fread(buf, 1, sizeof buf - 1, f);
    buf[len] = '\0';
    fclose(f);
    cJSON *o = cJSON_Parse(buf);
    assert_non_null(o);
    assert_int_equal(cJSON_GetArraySize(o), (int)(sizeof keys / sizeof keys[0]));
    for (size_t i = 0; i < sizeof keys / sizeof keys[0]; i++)
        assert_non_null(cJSON_GetObjectItemCaseSensitive(o, keys[i]));
    assert_string_equal(cJSON_GetObjectItem(o, "final_state")->valuestring, "Standstill");
    assert_near(cJSON_GetObjectItem(o, "following_error_touch_max_m")->valuedouble, 4.5e-6, 1e-18);
    cJSON_Delete(o);
    unlink(path);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_report_figures_over_production_strokes_only),
        cmocka_unit_test(test_report_reads_a_recording_cut_mid_row),
        cmocka_unit_test(test_report_names_a_missing_column),
        cmocka_unit_test(test_summary_json_has_exactly_the_issue_keys),
        cmocka_unit_test(test_csv_reads_the_axis_state_names_pressctl_writes),
        cmocka_unit_test(test_watch_prints_no_negative_zero),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
