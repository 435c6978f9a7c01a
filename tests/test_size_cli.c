/* pressctl size as a program: the JSON has exactly the issue's keys with the library's values,
 * the CSV exactly its columns, the text report every row of the paper's figures table, the
 * plots are PNGs, and --select ranks the paper's drive first. Runs $PRESSCTL. */
#include "press_test.h"

#include <cjson/cJSON.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <sys/wait.h>
#include <unistd.h>

#include "press/cfg.h"
#include "press/fileio.h"
#include "press/profile.h"
#include "press/size.h"

static cfg_press_t ref;
static size_trace_t tr;
static size_result_t res;
static char tmpdir[256];

static int setup(void **state)
{
    (void)state;
    diag_t d;
    diag_init(&d);
    if (cfg_load(PRESS_SOURCE_DIR "/config/press-50t.ini", &ref, &d) != 0)
        return -1;
    char *text = NULL, err[512];
    size_t len = 0;
    if (fio_read_file(PRESS_SOURCE_DIR "/profiles/soft-motion.json", PROF_MAX_FILE_BYTES, &text,
                      &len, err, sizeof err) != 0)
        return -1;
    cam_table_t cam;
    prof_figures_t fig;
    int bad = prof_build(text, len, "soft-motion.json", &ref, &cam, &fig, &d);
    free(text);
    diag_fini(&d);
    if (bad != 0)
        return -1;
    size_limits_t lim = size_limits_default();
    int rc = size_trace_from_cam(&tr, &ref, &cam, SIZE_DT_S) == SIZE_OK &&
                     size_run(&ref, &tr, &lim, &res) == SIZE_OK
                 ? 0
                 : -1;
    cam_fini(&cam);
    snprintf(tmpdir, sizeof tmpdir, "/tmp/test_size_cli.XXXXXX");
    if (mkdtemp(tmpdir) == NULL)
        return -1;
    return rc;
}

static int teardown(void **state)
{
    (void)state;
    size_trace_fini(&tr);
    char cmd[512];
    snprintf(cmd, sizeof cmd, "rm -rf '%s'", tmpdir);
    return system(cmd) == 0 ? 0 : -1;
}

/* Runs `pressctl size ARGS`, returns its stdout (caller frees) and exit code. */
static char *run(const char *args, int *code)
{
    const char *bin = getenv("PRESSCTL");
    assert_non_null(bin);
    char cmd[2048];
    snprintf(cmd, sizeof cmd, "'%s' size %s 2>/dev/null", bin, args);
    FILE *p = popen(cmd, "r");
    assert_non_null(p);
    size_t cap = 1 << 16, len = 0;
    char *buf = malloc(cap);
    assert_non_null(buf);
    size_t r;
    while ((r = fread(buf + len, 1, cap - len - 1, p)) > 0) {
        len += r;
        if (cap - len < 4096) {
            cap *= 2;
            buf = realloc(buf, cap);
            assert_non_null(buf);
        }
    }
    buf[len] = '\0';
    int st = pclose(p);
    *code = WIFEXITED(st) ? WEXITSTATUS(st) : -1;
    return buf;
}

/* Runs `pressctl size OPTION TMPDIR/NAME` and expects exit code 0; the path goes to path. */
static void run_to_file(const char *option, const char *name, char *path, size_t n)
{
    char args[1200];
    snprintf(path, n, "%s/%s", tmpdir, name);
    snprintf(args, sizeof args, "%s '%s'", option, path);
    int code = -1;
    free(run(args, &code));
    assert_int_equal(code, 0);
}

/* The object has exactly these keys, in any order. */
static void assert_keys(const cJSON *o, const char *const *keys, int n)
{
    assert_non_null(o);
    assert_int_equal(cJSON_GetArraySize(o), n);
    for (int i = 0; i < n; i++)
        if (cJSON_GetObjectItemCaseSensitive(o, keys[i]) == NULL)
            fail_msg("missing key '%s'", keys[i]);
}

static double num(const cJSON *o, const char *key)
{
    const cJSON *v = cJSON_GetObjectItemCaseSensitive(o, key);
    if (!cJSON_IsNumber(v))
        fail_msg("'%s' is not a number", key);
    return v->valuedouble;
}

/* The issue's key list exactly, SI units, and the library's figures (cJSON prints doubles with
 * enough digits to round-trip: 1e-12 relative). */
static void test_size_cli_json_has_exactly_the_issue_keys(void **state)
{
    (void)state;
    int code = -1;
    char *out = run("--json", &code);
    assert_int_equal(code, 0);
    cJSON *j = cJSON_Parse(out);
    assert_non_null(j);
    /* Issue 6's keys, and issue 15's drive checks and regeneration. */
    const char *top[] = {
        "press",  "drive",       "crank", "pinion", "motor", "capacity", "spm_max_unloaded",
        "checks", "regeneration"};
    assert_keys(j, top, 9);
    const char *press[] = {"r_m",   "l_m",     "m1_kg", "I1_kgm2", "r1_m",
                           "m2_kg", "I2_kgm2", "l1_m",  "m3_kg"};
    assert_keys(cJSON_GetObjectItem(j, "press"), press, 9);
    const char *drive[] = {"ratio_total",         "efficiency_total",  "motor_name",
                           "motor_inertia_kgm2",  "gear_inertia_kgm2", "torque_peak_limit_Nm",
                           "torque_rms_limit_Nm", "speed_limit_rpm"};
    assert_keys(cJSON_GetObjectItem(j, "drive"), drive, 8);
    const char *crank[] = {"speed_max_rad_s", "torque_max_Nm", "power_max_W"};
    assert_keys(cJSON_GetObjectItem(j, "crank"), crank, 3);
    const char *pinion[] = {"speed_max_rpm", "torque_max_Nm", "power_max_W"};
    assert_keys(cJSON_GetObjectItem(j, "pinion"), pinion, 3);
    const char *motor[] = {"speed_max_rpm", "torque_peak_Nm", "torque_rms_Nm", "load_inertia_kgm2",
                           "inertia_ratio"};
    assert_keys(cJSON_GetObjectItem(j, "motor"), motor, 5);
    const char *cap[] = {"rated_force_N", "rated_height_m", "curve"};
    cJSON *c = cJSON_GetObjectItem(j, "capacity");
    assert_keys(c, cap, 3);
    const char *checks[] = {"peak_torque_ok", "rms_torque_ok", "speed_ok",   "inertia_ratio_ok",
                            "power_ok",       "regen_ok",      "envelope_ok"};
    assert_keys(cJSON_GetObjectItem(j, "checks"), checks, 7);
    const char *regen[] = {"motoring_power_peak_W",     "regen_power_peak_W",
                           "energy_drawn_J_per_stroke", "energy_returned_J_per_stroke",
                           "bus_power_mean_W",          "capacitor_energy_J"};
    assert_keys(cJSON_GetObjectItem(j, "regeneration"), regen, 6);
    cJSON *curve = cJSON_GetObjectItem(c, "curve");
    assert_int_equal(cJSON_GetArraySize(curve), res.capacity.n);
    const char *pt[] = {"height_m", "force_N"};
    assert_keys(cJSON_GetArrayItem(curve, 0), pt, 2);

    assert_rel(num(cJSON_GetObjectItem(j, "press"), "I1_kgm2"), ref.mech.I1_kgm2, 1e-12);
    assert_rel(num(cJSON_GetObjectItem(j, "drive"), "ratio_total"), 52.05, 1e-12);
    assert_rel(num(cJSON_GetObjectItem(j, "crank"), "torque_max_Nm"), res.crank.torque_max_Nm,
               1e-12);
    assert_rel(num(cJSON_GetObjectItem(j, "pinion"), "power_max_W"), res.pinion.power_max_W, 1e-12);
    assert_rel(num(cJSON_GetObjectItem(j, "motor"), "torque_rms_Nm"), res.motor.torque_rms_Nm,
               1e-12);
    assert_rel(num(cJSON_GetObjectItem(j, "motor"), "load_inertia_kgm2"), res.inertia.load_kgm2,
               1e-12);
    assert_rel(num(c, "rated_height_m"), res.capacity.rated_height_m, 1e-12);
    assert_rel(num(j, "spm_max_unloaded"), res.spm_max_unloaded, 1e-12);
    assert_true(cJSON_IsTrue(cJSON_GetObjectItem(cJSON_GetObjectItem(j, "checks"), "speed_ok")));
    cJSON_Delete(j);
    free(out);
}

/* The CSV: the issue's header exactly, one row per 1 ms of the 3 s cycle, the trace's values
 * (printed with 9 significant digits: 1e-8 relative), crank angle 0 at BDC. */
static void test_size_cli_csv_has_the_issue_columns(void **state)
{
    (void)state;
    char path[512];
    run_to_file("--csv", "cycle.csv", path, sizeof path);
    char *text = NULL, err[512];
    size_t len = 0;
    assert_int_equal(fio_read_file(path, 1 << 24, &text, &len, err, sizeof err), 0);
    const char *header = "t_s,ram_height_m,ram_speed_m_s,ram_accel_m_s2,crank_angle_rad,"
                         "crank_speed_rad_s,crank_accel_rad_s2,force_N,crank_torque_Nm,"
                         "crank_power_W,motor_speed_rpm,motor_torque_Nm\n";
    assert_memory_equal(text, header, strlen(header));
    int rows = 0;
    for (char *p = text; *p; p++)
        rows += *p == '\n';
    assert_int_equal(rows - 1, (int)tr.n);
    /* Row 831 (t = 0.830 s, near the peak crank torque). */
    char *line = text;
    for (int i = 0; i < 832; i++)
        line = strchr(line, '\n') + 1;
    double v[12];
    char *q = line;
    for (int i = 0; i < 12; i++) {
        v[i] = strtod(q, &q);
        q++;
    }
    const size_sample_t *s = &tr.s[831];
    assert_near(v[0], 0.831, 1e-12);
    assert_rel(v[1], s->ram_height_m, 1e-8);
    assert_rel(v[4], s->crank_angle_rad, 1e-8);
    assert_rel(v[8], s->crank_torque_Nm, 1e-8);
    assert_rel(v[11], s->motor_torque_Nm, 1e-8);
    free(text);
}

/* The text report shows, for every row of the figures table of press-50t.md, the paper's figure
 * beside ours; the following error is named as press-cell's. */
static void test_size_cli_report_lists_every_paper_row(void **state)
{
    (void)state;
    int code = -1;
    char *out = run("", &code);
    assert_int_equal(code, 0);
    const char *rows[] = {"about 7 rad/s (67 rpm)",
                          "12100 Nm",
                          "about 10 kW",
                          "335 rpm",
                          "2521 Nm",
                          "10.42 kW",
                          "3782 Nm",
                          "15 kW",
                          "0.519 kg m^2",
                          "0.0146 kg m^2",
                          "about 1",
                          "110 Nm (< 126 Nm)",
                          "50 t at 7 mm, 400 Nm",
                          "about 71 spm",
                          "< 0.025 mm",
                          "measured by press-cell",
                          "Eq. 10",
                          "Eq. 17",
                          "Eq. 11"};
    for (size_t i = 0; i < sizeof rows / sizeof rows[0]; i++)
        if (strstr(out, rows[i]) == NULL)
            fail_msg("report lacks '%s'", rows[i]);
    char mine[64];
    snprintf(mine, sizeof mine, "%.1f Nm (< 126 Nm)", res.motor.torque_rms_Nm);
    assert_non_null(strstr(out, mine));
    free(out);
}

/* --plots: the six figures are PNG files (gnuplot-nox is a dependency, .ci/install-deps). */
static void test_size_cli_plots_are_png_files(void **state)
{
    (void)state;
    char dir[512];
    run_to_file("--plots", "plots", dir, sizeof dir);
    const char *names[] = {"fig2-ram-force",          "fig4a-ram",         "fig4b-crank",
                           "fig5-crank-torque-power", "fig6a-motor-locus", "fig6b-capacity"};
    for (size_t i = 0; i < sizeof names / sizeof names[0]; i++) {
        char path[700];
        snprintf(path, sizeof path, "%s/%s.png", dir, names[i]);
        FILE *f = fopen(path, "rb");
        if (f == NULL)
            fail_msg("no %s", path);
        unsigned char magic[8] = {0};
        size_t got = fread(magic, 1, 8, f);
        fclose(f);
        assert_int_equal(got, 8);
        assert_memory_equal(magic, "\x89PNG\r\n\x1a\n", 8);
    }
}

/* --select --json: the paper's Parker M 2053090 with the SEW 10.41 ranks first (the smallest
 * feasible motor, and for it the inertia ratio nearest 1); every infeasible one says why. */
static void test_size_cli_select_ranks_the_papers_drive_first(void **state)
{
    (void)state;
    int code = -1;
    char *out = run("--select --json", &code);
    assert_int_equal(code, 0);
    cJSON *j = cJSON_Parse(out);
    assert_non_null(j);
    cJSON *sel = cJSON_GetObjectItem(j, "select");
    assert_true(cJSON_GetArraySize(sel) >= 4 * 2);
    cJSON *first = cJSON_GetArrayItem(sel, 0);
    assert_string_equal(cJSON_GetObjectItem(first, "motor")->valuestring, "Parker M 2053090");
    assert_rel(num(first, "reducer_ratio"), 10.41, 0.0);
    assert_true(cJSON_IsTrue(cJSON_GetObjectItem(first, "feasible")));
    cJSON *e;
    cJSON_ArrayForEach(e, sel)
    {
        if (!cJSON_IsTrue(cJSON_GetObjectItem(e, "feasible")))
            assert_true(strlen(cJSON_GetObjectItem(e, "reason")->valuestring) > 0);
    }
    cJSON_Delete(j);
    free(out);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_size_cli_json_has_exactly_the_issue_keys),
        cmocka_unit_test(test_size_cli_csv_has_the_issue_columns),
        cmocka_unit_test(test_size_cli_report_lists_every_paper_row),
        cmocka_unit_test(test_size_cli_plots_are_png_files),
        cmocka_unit_test(test_size_cli_select_ranks_the_papers_drive_first),
    };
    return cmocka_run_group_tests(tests, setup, teardown);
}
