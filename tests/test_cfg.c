/* Config loader: the reference and the second press load cleanly; every validation rule gets a
 * bad file (the reference text with one edit) and an error naming the file, key, value and rule. */
#include "press_test.h"

#include <stdlib.h>
#include <string.h>
#include <unistd.h>

#include "press/cfg.h"
#include "press/fileio.h"

static char *ref_text;

static int load_text(void **state)
{
    (void)state;
    size_t len;
    char err[256];
    return fio_read_file(PRESS_SOURCE_DIR "/config/press-50t.ini", 1 << 20, &ref_text, &len, err,
                         sizeof err);
}

static int free_text(void **state)
{
    (void)state;
    free(ref_text);
    return 0;
}

static void test_cfg_reference_press_loads_with_paper_values(void **state)
{
    (void)state;
    cfg_press_t c;
    diag_t d;
    diag_init(&d);
    assert_int_equal(cfg_load(PRESS_SOURCE_DIR "/config/press-50t.ini", &c, &d), 0);
    diag_fini(&d);
    assert_string_equal(c.name, "press-50t");
    assert_near(c.mech.kin.r_m, 0.1, 0);
    assert_near(c.mech.kin.l_m, 0.7, 0);
    assert_int_equal(c.train.n_stages, 2);
    assert_near(c.train.stage[0].ratio, 10.41, 0);
    assert_near(c.train.motor.torque_peak_Nm, 400, 0);
    assert_string_equal(c.train.motor.name, "Parker M 2053090");
    assert_int_equal(c.workpiece.n_points, 7);
    assert_near(c.workpiece.contact_height_m, 0.040, 0);
    assert_near(cfg_workpiece_force(&c.workpiece, 0.004), 265000, 1e-9);
    assert_near(cfg_workpiece_force(&c.workpiece, 0.015), (188000 + 245000) / 2.0, 1e-6);
    assert_near(cfg_workpiece_force(&c.workpiece, 0.05), 0, 0);
    /* The full closed loop: dual on the reference press (issue 16). */
    assert_near(c.control.feedback, CFG_FEEDBACK_DUAL, 0);
    assert_near(c.control.bdc_offset_max_m, 5e-5, 0);
}

/* Several presses: a second file describes a different machine through the same loader. */
static void test_cfg_second_press_is_describable(void **state)
{
    (void)state;
    cfg_press_t c;
    diag_t d;
    diag_init(&d);
    int n = cfg_load(PRESS_SOURCE_DIR "/config/press-25t-compact.ini", &c, &d);
    if (n)
        print_error("%s\n", d.msgs[0]);
    diag_fini(&d);
    assert_int_equal(n, 0);
    assert_string_equal(c.name, "press-25t-compact");
    assert_near(cfg_stroke_m(&c), 0.12, 1e-12);
    assert_true(c.nominal_force_N < 3e5);
    /* It has no [die_protection]: the defaults of that optional section. */
    assert_near(c.diepro.enabled, 1.0, 0.0);
    assert_near(c.diepro.learn_strokes, 4.0, 0.0);
    assert_near(c.diepro.min_band_ratio, 0.25, 0.0);
}

/* One edit of the reference text (replace `from` by `to`) and the message the loader must give. */
typedef struct bad_case {
    const char *rule;
    const char *from, *to;
    const char *expect;
} bad_case_t;

static const bad_case_t bad[] = {
    {"unknown key", "m3_kg = 300", "m3_kg = 300\nm4_kg = 12", "[mechanism] m4_kg: unknown key"},
    {"unknown section", "[runtime]", "[runtim]", "[runtim]: unknown section"},
    {"missing key", "m2_kg = 80 ", "# m2_kg = 80 ", "[mechanism] m2_kg: missing"},
    {"missing name", "name = Parker M 2053090", "", "[motor] name: missing"},
    {"non-positive mass", "m1_kg = 180", "m1_kg = 0", "[mechanism] m1_kg = 0: must be > 0"},
    {"negative mass", "m3_kg = 300", "m3_kg = -300", "[mechanism] m3_kg = -300: must be > 0"},
    {"r >= l", "l_m = 0.700", "l_m = 0.100", "r_m = 0.1: must be < l_m = 0.1"},
    {"efficiency above 1", "efficiency = 0.96               ; paper\ninertia_kgm2 = 0.0096",
     "efficiency = 1.2\ninertia_kgm2 = 0.0096", "[stage.1] efficiency = 1.2: must be in (0, 1]"},
    {"efficiency zero", "efficiency = 0.96               ; paper\ninertia_kgm2 = 0.0794",
     "efficiency = 0\ninertia_kgm2 = 0.0794", "[stage.2] efficiency = 0: must be in (0, 1]"},
    {"not a number", "r_m = 0.100", "r_m = 0.1m", "[mechanism] r_m = '0.1m': not a number"},
    {"nan", "r_m = 0.100", "r_m = nan", "[mechanism] r_m = 'nan': not a number"},
    {"duplicate key", "m3_kg = 300", "m3_kg = 300\nm3_kg = 310", "[mechanism] m3_kg: given twice"},
    {"stage gap", "[stage.2]", "[stage.3]", "[stage.3]: stages must be numbered from 1"},
    {"stage key missing", "ratio = 5 ", "# ratio = 5 ", "[stage.2] ratio: missing"},
    {"torque limit above peak", "torque_limit_Nm = 400", "torque_limit_Nm = 450",
     "[drive] torque_limit_Nm = 450: must be <= [motor] torque_peak_Nm = 400"},
    {"cascade too slow", "loop_rate_hz = 16000", "loop_rate_hz = 4000",
     "[drive] loop_rate_hz = 4000: must be >= 8000"},
    {"encoder not whole", "encoder_counts_per_rev = 1048576", "encoder_counts_per_rev = 1000.5",
     "[drive] encoder_counts_per_rev = 1000.5: must be a whole number >= 1"},
    {"heights not decreasing", "0.040, 0.030, 0.020", "0.040, 0.030, 0.035",
     "heights_m item 3 = 0.035: must be below item 2 = 0.03"},
    {"height outside stroke", "0.040, 0.030, 0.020", "0.400, 0.030, 0.020",
     "heights_m item 1 = 0.4: outside [0, 0.2]"},
    {"list lengths differ", "110000, 188000, 245000, 265000, 110000, 0", "110000, 188000",
     "[workpiece]: 7 heights but 3 forces"},
    {"negative force", "0, 110000, 188000", "0, -110000, 188000",
     "forces_N item 2 = -110000: must be >= 0"},
    {"not ini", "[press]", "[press\n", "not an INI line"},
    {"optional flag not 0/1", "enabled = 1                     ; 1 on",
     "enabled = 2                     ; 1 on", "[die_protection] enabled = 2: must be 0 or 1"},
    {"optional count", "learn_strokes = 4 ", "learn_strokes = 0 ",
     "[die_protection] learn_strokes = 0: must be a whole number >= 1"},
    {"optional unknown key", "[die_protection]", "[die_protection]\nk_sigmaa = 3",
     "[die_protection] k_sigmaa: unknown key"},
    {"feedback mode", "feedback = dual ", "feedback = load ",
     "[control] feedback = load: must be motor, ram or dual"},
    {"feedback twice", "feedback = dual ", "feedback = dual\nfeedback = motor ",
     "[control] feedback: given twice"},
};

static void test_cfg_every_rule_has_a_named_error(void **state)
{
    (void)state;
    for (size_t i = 0; i < sizeof bad / sizeof bad[0]; i++) {
        const char *at = strstr(ref_text, bad[i].from);
        if (at == NULL) {
            print_error("case '%s': text '%s' not in the reference file\n", bad[i].rule,
                        bad[i].from);
            fail();
        }
        size_t pre = (size_t)(at - ref_text);
        size_t total = strlen(ref_text) - strlen(bad[i].from) + strlen(bad[i].to) + 1;
        char *txt = malloc(total);
        memcpy(txt, ref_text, pre);
        strcpy(txt + pre, bad[i].to);
        strcat(txt, at + strlen(bad[i].from));
        cfg_press_t c;
        diag_t d;
        diag_init(&d);
        int n = cfg_parse(txt, "bad.ini", &c, &d);
        char all[8192];
        diag_join(&d, all, sizeof all);
        int found = strstr(all, bad[i].expect) != NULL && strstr(all, "bad.ini") != NULL;
        if (n == 0 || !found)
            print_error("case '%s': expected '%s', got %d problems:\n%s\n", bad[i].rule,
                        bad[i].expect, n, all);
        diag_fini(&d);
        free(txt);
        assert_true(n > 0 && found);
    }
}

/* All problems are reported, not just the first. */
static void test_cfg_reports_every_problem(void **state)
{
    (void)state;
    cfg_press_t c;
    diag_t d;
    diag_init(&d);
    int n = cfg_parse("[press]\nname = x\nbogus = 1\n", "few.ini", &c, &d);
    assert_true(n > 40); /* every other required key is missing, each named */
    diag_fini(&d);
}

static void test_cfg_file_errors_name_the_path(void **state)
{
    (void)state;
    cfg_press_t c;
    diag_t d;
    char all[2048];
    diag_init(&d);
    assert_int_equal(cfg_load("/nonexistent/press.ini", &c, &d), 1);
    diag_join(&d, all, sizeof all);
    assert_non_null(strstr(all, "/nonexistent/press.ini: cannot open"));
    diag_fini(&d);

    char path[] = "/tmp/press-cfg-test-XXXXXX";
    int fd = mkstemp(path);
    assert_true(fd >= 0);
    close(fd);
    diag_init(&d);
    assert_int_equal(cfg_load(path, &c, &d), 1);
    diag_join(&d, all, sizeof all);
    assert_non_null(strstr(all, "empty file"));
    diag_fini(&d);

    /* Oversized: one byte over the documented limit. */
    FILE *f = fopen(path, "w");
    for (size_t i = 0; i <= CFG_MAX_FILE_BYTES; i++)
        fputc('#', f);
    fclose(f);
    diag_init(&d);
    assert_int_equal(cfg_load(path, &c, &d), 1);
    diag_join(&d, all, sizeof all);
    assert_non_null(strstr(all, "exceeds the limit of 262144 bytes"));
    diag_fini(&d);
    unlink(path);
}

/* Command-line values: a finite number in the range and nothing else; the message names the
 * option, the value and the range. */
static void test_cfg_option_number_takes_a_number_in_range_and_names_what_is_wrong(void **state)
{
    (void)state;
    char err[128];
    double x = -1.0;
    assert_int_equal(cfg_option_number("--drop-pct", "2.5", 0, 100, &x, err, sizeof err), 0);
    assert_true(x == 2.5);
    assert_int_equal(cfg_option_number("--drop-pct", "150", 0, 100, &x, err, sizeof err), -1);
    assert_string_equal(err, "--drop-pct 150: expected a number in [0, 100]");
    assert_true(x == 2.5); /* unchanged */
    assert_int_equal(cfg_option_number("--cpu", NULL, 0, 1023, &x, err, sizeof err), -1);
    assert_string_equal(err, "--cpu (missing): expected a number in [0, 1023]");
    static const char *const wrong[] = {"", "1x", "nan", "inf", "1e999", "-0.5"};
    for (size_t i = 0; i < sizeof wrong / sizeof wrong[0]; i++)
        assert_int_equal(cfg_option_number("--seed", wrong[i], 0, 1e15, &x, err, sizeof err), -1);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_cfg_reference_press_loads_with_paper_values),
        cmocka_unit_test(test_cfg_second_press_is_describable),
        cmocka_unit_test(test_cfg_every_rule_has_a_named_error),
        cmocka_unit_test(test_cfg_reports_every_problem),
        cmocka_unit_test(test_cfg_file_errors_name_the_path),
        cmocka_unit_test(test_cfg_option_number_takes_a_number_in_range_and_names_what_is_wrong),
    };
    return cmocka_run_group_tests(tests, load_text, free_text);
}
