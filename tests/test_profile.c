/* Motion profiles (profile.h) on the reference press: the library in profiles/ is valid and the
 * soft motion reproduces the paper's figures; the compiled cam is continuous at joins and between
 * strokes and finite through TDC and BDC; a quintic approach is refused for overspeed; every file
 * in profiles/invalid/ is refused with the reason recorded in tests/data/profile-invalid.txt. */
#include "press_test.h"

#include <dirent.h>
#include <stdlib.h>
#include <string.h>

#include "press/ff.h"
#include "press/fileio.h"
#include "press/profile.h"

static cfg_press_t cfg;

static int setup(void **state)
{
    (void)state;
    diag_t d;
    diag_init(&d);
    int bad = cfg_load(PRESS_SOURCE_DIR "/config/press-50t.ini", &cfg, &d);
    diag_fini(&d);
    return bad ? -1 : 0;
}

/* Builds text; returns the problem count and keeps the messages joined in msgs (if given). */
static int build_text(const char *text, const char *src, cam_table_t *cam, prof_figures_t *fig,
                      char *msgs, size_t n)
{
    diag_t d;
    diag_init(&d);
    int bad = prof_build(text, strlen(text), src, &cfg, cam, fig, &d);
    if (msgs != NULL)
        diag_join(&d, msgs, n);
    diag_fini(&d);
    return bad;
}

/* Loads, compiles and validates a file by the three steps (so that figures exist even when the
 * physics checks fail). */
static int build_file(const char *path, cam_table_t *cam, prof_figures_t *fig, char *msgs, size_t n)
{
    diag_t d;
    diag_init(&d);
    prof_profile_t p;
    memset(fig, 0, sizeof *fig);
    memset(cam, 0, sizeof *cam);
    int bad = prof_load(path, &cfg, &p, &d);
    if (bad == 0)
        bad = prof_compile(&p, &cfg, cam, &d);
    if (bad == 0) {
        bad = prof_validate(&p, cam, &cfg, fig, &d);
        if (bad != 0)
            cam_fini(cam);
    }
    prof_fini(&p);
    if (msgs != NULL)
        diag_join(&d, msgs, n);
    diag_fini(&d);
    return bad;
}

static const char *const library[] = {"soft-motion", "crank",      "pendulum",
                                      "coining",     "multi-step", "link"};
#define N_LIBRARY (sizeof library / sizeof library[0])

static void lib_path(char *buf, size_t n, const char *name)
{
    snprintf(buf, n, "%s/profiles/%s.json", PRESS_SOURCE_DIR, name);
}

/* The stroke after this one starts where it ends (rotary: 2 pi on; pendulum: mirrored): angle,
 * speed and ram motion to rounding (1e-9), the crank acceleration to tol_al. */
static void assert_next_stroke_joins(const cam_table_t *cam, double tol_al)
{
    cam_sample_t e0, s1;
    cam_eval_stroke(cam, 0, cam->cycle_time_s, &e0);
    cam_eval_stroke(cam, 1, 0.0, &s1);
    assert_near(e0.theta_rad, s1.theta_rad, 1e-9);
    assert_near(e0.w_rad_s, s1.w_rad_s, 1e-9);
    assert_near(e0.al_rad_s2, s1.al_rad_s2, tol_al);
    assert_near(e0.s_m, s1.s_m, 1e-9);
    assert_near(e0.v_m_s, s1.v_m_s, 1e-9);
    assert_near(e0.a_m_s2, s1.a_m_s2, tol_al);
}

/* Builds a library profile that must be valid. */
static void build_lib(const char *name, cam_table_t *cam, prof_figures_t *fig)
{
    char path[512], msgs[4096];
    snprintf(path, sizeof path, "%s/profiles/%s.json", PRESS_SOURCE_DIR, name);
    int bad = build_file(path, cam, fig, msgs, sizeof msgs);
    if (bad)
        print_error("%s\n", msgs);
    assert_int_equal(bad, 0);
}

static void test_profile_library_is_valid_for_the_reference_press(void **state)
{
    (void)state;
    for (size_t i = 0; i < N_LIBRARY; i++) {
        char path[512], msgs[4096];
        cam_table_t cam;
        prof_figures_t f;
        lib_path(path, sizeof path, library[i]);
        int bad = build_file(path, &cam, &f, msgs, sizeof msgs);
        if (bad)
            print_error("%s\n", msgs);
        assert_int_equal(bad, 0);
        print_message("%-12s %5.2f s %5.1f spm  crank %.2f rad/s %.0f Nm  motor %.0f rpm peak "
                      "%.1f Nm rms %.1f Nm  force %.0f kN (%.0f %% capacity)\n",
                      library[i], f.cycle_time_s, f.spm, f.crank_speed_max_rad_s,
                      f.crank_torque_max_Nm, f.motor_speed_max_rpm, f.motor_torque_peak_Nm,
                      f.motor_torque_rms_Nm, f.force_peak_N * 1e-3, f.force_capacity_ratio * 100);
        assert_true(f.crank_speed_max_rad_s <= cfg_crank_speed_max(&cfg));
        assert_true(f.motor_torque_rms_Nm <= cfg.train.motor.torque_rms_limit_Nm);
        cam_fini(&cam);
    }
    /* Every .json in profiles/ is valid, not only the listed ones. */
    DIR *dir = opendir(PRESS_SOURCE_DIR "/profiles");
    assert_non_null(dir);
    struct dirent *e;
    int n = 0;
    while ((e = readdir(dir)) != NULL) {
        size_t l = strlen(e->d_name);
        if (l < 6 || strcmp(e->d_name + l - 5, ".json") != 0)
            continue;
        char path[512], msgs[4096];
        cam_table_t cam;
        prof_figures_t f;
        snprintf(path, sizeof path, "%s/profiles/%s", PRESS_SOURCE_DIR, e->d_name);
        int bad = build_file(path, &cam, &f, msgs, sizeof msgs);
        if (bad)
            print_error("%s\n", msgs);
        assert_int_equal(bad, 0);
        cam_fini(&cam);
        n++;
    }
    closedir(dir);
    assert_true(n >= (int)N_LIBRARY);
}

/* The paper's soft motion (Table 1, Section 6): peak crank speed about 7 rad/s and below the
 * motor's 7.44 rad/s; peak crank torque 12,100 Nm within 5 % (the quasi-static force peak alone
 * is 12.13 kNm; gravity and inertia shift it); RMS motor torque under the permissible 126 Nm
 * (the paper has 110 Nm with its own, lost, speed profile). */
static void test_soft_motion_reproduces_the_papers_figures(void **state)
{
    (void)state;
    cam_table_t cam;
    prof_figures_t f;
    build_lib("soft-motion", &cam, &f);
    assert_near(f.cycle_time_s, 3.0, 1e-12);
    assert_near(f.spm, 20.0, 1e-9);
    assert_true(f.crank_speed_max_rad_s >= 6.3 && f.crank_speed_max_rad_s <= 7.44);
    assert_rel(f.crank_torque_max_Nm, 12100.0, 0.05);
    assert_true(f.motor_torque_rms_Nm < 126.0);
    assert_true(f.motor_speed_max_rpm <= 3700.0);
    assert_near(f.force_peak_N, 265000.0, 1e-6);
    /* The cam carries the force scenario and the limits. */
    assert_int_equal(cam.n_force, 7);
    assert_near(cam.contact_height_m, 0.040, 1e-12);
    assert_near(cam.fe_window_m, 0.0005, 1e-12);
    /* 16.4 mm lies between the 20 mm (188 kN) and 10 mm (245 kN) points: linear, 208.5 kN. */
    assert_near(cam_force(&cam, 0.0164, -0.01), 188000.0 + 0.36 * 57000.0, 1e-6);
    assert_near(cam_force(&cam, 0.0164, +0.01), 0.0, 0.0);
    cam_fini(&cam);
}

/* The figures are those of ff_at() at 1 ms steps: the sizing computes the same (1e-9 relative:
 * the same sums in the same order). */
static void test_figures_agree_with_ff_at_on_a_1ms_grid(void **state)
{
    (void)state;
    cam_table_t cam;
    prof_figures_t f;
    build_lib("soft-motion", &cam, &f);
    int n = 3000;
    double sum = 0.0, peak = 0.0;
    for (int k = 0; k < n; k++) {
        cam_sample_t cs;
        ff_load_t ld;
        ff_at(&cfg, &cam, 0, (double)k * 1e-3, &cs, &ld);
        sum += ld.motor_torque_Nm * ld.motor_torque_Nm;
        peak = fmax(peak, fabs(ld.motor_torque_Nm));
    }
    assert_rel(f.motor_torque_rms_Nm, sqrt(sum / n), 1e-9);
    assert_rel(f.motor_torque_peak_Nm, peak, 1e-9);
    cam_fini(&cam);
}

static const char quintic_soft_motion[] =
    "{\"format_version\": 1, \"name\": \"quintic\", \"mode\": \"rotary\", \"cycle_time_s\": 3.0,"
    " \"points\": ["
    "  {\"t_s\": 0.0, \"height_m\": 0.200, \"law\": \"poly345\"},"
    "  {\"t_s\": 0.5, \"height_m\": 0.040, \"law\": \"poly345\"},"
    "  {\"t_s\": 2.1, \"height_m\": 0.000, \"law\": \"poly345\"},"
    "  {\"t_s\": 3.0, \"height_m\": 0.200}]}";

/* A rest-to-rest quintic TDC -> 40 mm in 0.5 s turns the crank 2.21 rad, peak 1.875 x 2.21 / 0.5
 * = 8.3-8.5 rad/s, over the motor's 3700 rpm / 52.05 = 7.44 rad/s: refused, and the message names
 * the segment, the quantity, the value and the limit. */
static void test_quintic_approach_is_rejected_for_overspeed(void **state)
{
    (void)state;
    cam_table_t cam;
    prof_figures_t f;
    char msgs[4096];
    int bad = build_text(quintic_soft_motion, "quintic.json", &cam, &f, msgs, sizeof msgs);
    print_message("%s\n", msgs);
    assert_true(bad >= 1);
    assert_non_null(strstr(msgs, "quintic.json: segment 1 (0.000-0.500 s): crank speed 8."));
    assert_non_null(strstr(msgs, "exceeds 7.44 rad/s (motor 3700 rpm / ratio 52.05)"));
    assert_true(f.crank_speed_max_rad_s > 8.3 && f.crank_speed_max_rad_s < 8.7);
}

/* Across a segment join (t -+ 1e-7 s) the crank angle may move by w dt (<= 1.5e-6 rad), the speed
 * by al dt (<= 1e-5 rad/s) and the acceleration by jk dt (<= 2e-4 rad/s^2 for jerks up to
 * 1000 rad/s^3); any jump would be orders larger. The stroke after the last one starts where it
 * ended (rotary: 2 pi on; pendulum: mirrored) to rounding. */
static void test_cam_is_continuous_at_joins_and_between_strokes(void **state)
{
    (void)state;
    for (size_t i = 0; i < N_LIBRARY; i++) {
        cam_table_t cam;
        prof_figures_t f;
        build_lib(library[i], &cam, &f);
        for (int s = 1; s < cam.n_segments; s++) {
            cam_sample_t a, b;
            cam_eval(&cam, cam.seg_t0[s] - 1e-7, &a);
            cam_eval(&cam, cam.seg_t0[s] + 1e-7, &b);
            assert_near(a.theta_rad, b.theta_rad, 1e-5);
            assert_near(a.w_rad_s, b.w_rad_s, 1e-4);
            assert_near(a.al_rad_s2, b.al_rad_s2, 1e-3);
            assert_near(a.s_m, b.s_m, 1e-6);
            assert_near(a.v_m_s, b.v_m_s, 1e-5);
            assert_int_equal(b.segment, s);
        }
        assert_next_stroke_joins(&cam, 1e-9);
        cam_fini(&cam);
    }
}

/* Key points are met: the cam's ram height at each key time equals the key height (1e-9 m: the
 * key times fall on grid nodes, where the cam holds the planned values). */
static void test_cam_passes_through_the_key_points(void **state)
{
    (void)state;
    static const struct {
        double t, s;
    } soft[] = {{0.0, 0.200}, {0.5, 0.040}, {2.1, 0.0}, {3.0, 0.200}};
    cam_table_t cam;
    prof_figures_t f;
    build_lib("soft-motion", &cam, &f);
    for (size_t i = 0; i < 4; i++) {
        cam_sample_t cs;
        cam_eval(&cam, soft[i].t, &cs);
        assert_near(cs.s_m, soft[i].s, 1e-9);
    }
    /* The crank speeds given at the key points: 2.7 rad/s at TDC, 0.76 rad/s at 40 mm, 0 at BDC. */
    cam_sample_t cs;
    cam_eval(&cam, 0.0, &cs);
    assert_near(cs.w_rad_s, 2.7, 1e-9);
    assert_near(cs.theta_rad, -M_PI, 1e-12);
    cam_eval(&cam, 0.5, &cs);
    assert_near(cs.w_rad_s, 0.76, 1e-9);
    cam_eval(&cam, 2.1, &cs);
    assert_near(cs.w_rad_s, 0.0, 1e-9);
    assert_near(cs.theta_rad, 0.0, 1e-9);
    cam_fini(&cam);
}

/* Through TDC and BDC the crank acceleration and jerk stay finite and small: scanned every
 * 0.05 ms over +-20 ms around each dead-centre passage of every library profile, |al| below
 * 100 rad/s^2 and |jk| below 2000 rad/s^3 (the largest anywhere in the library are about
 * 43 rad/s^2 and 840 rad/s^3), and the ram is at rest at the dead centre while the crank may
 * not be (soft motion passes TDC at 2.7 rad/s). */
static void test_crank_accel_and_jerk_finite_at_both_dead_centres(void **state)
{
    (void)state;
    for (size_t i = 0; i < N_LIBRARY; i++) {
        cam_table_t cam;
        prof_figures_t f;
        build_lib(library[i], &cam, &f);
        /* Find the dead-centre passages: TDC at the stroke's ends (rotary) and BDC where theta
         * crosses 0. */
        double t_bdc = -1.0;
        for (double t = 0.0; t < cam.cycle_time_s; t += 1e-4) {
            cam_sample_t cs;
            cam_eval(&cam, t, &cs);
            if (cs.theta_rad >= 0.0) {
                t_bdc = t;
                break;
            }
        }
        assert_true(t_bdc >= 0.0);
        /* Bisection on the sign of theta pins the BDC crossing down. */
        for (double lo = t_bdc - 1e-4, hi = t_bdc; hi - lo > 1e-12;) {
            cam_sample_t cs;
            double mid = 0.5 * (lo + hi);
            cam_eval(&cam, mid, &cs);
            if (cs.theta_rad >= 0.0)
                hi = mid;
            else
                lo = mid;
            t_bdc = hi;
        }
        double centres[3] = {t_bdc, 0.0, cam.cycle_time_s};
        int n_c = cam.mode == CAM_ROTARY ? 3 : 1;
        for (int c = 0; c < n_c; c++) {
            for (double dt = -0.02; dt <= 0.02; dt += 5e-5) {
                cam_sample_t cs;
                cam_eval(&cam, centres[c] + dt, &cs);
                assert_true(isfinite(cs.al_rad_s2) && isfinite(cs.jk_rad_s3));
                assert_true(fabs(cs.al_rad_s2) < 100.0);
                assert_true(fabs(cs.jk_rad_s3) < 2000.0);
                assert_true(isfinite(cs.a_m_s2) && isfinite(cs.j_m_s3));
            }
            cam_sample_t dc;
            cam_eval(&cam, centres[c], &dc);
            /* At the dead centre the ram is at rest (s' = 0) whatever the crank speed: 1e-9 m/s
             * is the rounding of s' w, with the BDC crossing located to 1e-12 s. */
            assert_near(dc.v_m_s, 0.0, 1e-9);
        }
        cam_fini(&cam);
    }
}

/* Pendulum: the next stroke is the mirror image (theta -> -theta) with the same ram motion. */
/* Springback (issue 15): coining presses to 400 kN at BDC and declares 5e8 N/m of unloading
 * stiffness. The expected force holds 400 kN at rest at the bottom (the dwell), falls by k x the
 * rise on the way up (0.4 mm: 200 kN) and is 0 from 0.8 mm; the way down keeps the loading curve.
 * The same law as the plant's workpiece (plant.h), so feedforward and validation see it. */
static void test_coining_springs_back_on_the_way_up(void **state)
{
    (void)state;
    cam_table_t cam;
    prof_figures_t f;
    build_lib("coining", &cam, &f);
    assert_near(cam.unloading_stiffness_N_m, 5e8, 0.0);
    assert_near(cam.bottom_height_m, 0.0, 1e-9);
    assert_near(cam_force(&cam, 0.0, 0.0), 400e3, 1.0);
    assert_near(cam_force(&cam, 4e-4, 0.01), 400e3 - 5e8 * 4e-4, 1.0);
    assert_near(cam_force(&cam, 0.9e-3, 0.01), 0.0, 0.0);
    assert_near(cam_force(&cam, 0.0015, -0.01), 225e3, 1.0); /* loading: 150 + 0.5 x 150 kN */
    cam_fini(&cam);
}

static void test_pendulum_next_stroke_mirrors_with_the_same_ram_motion(void **state)
{
    (void)state;
    cam_table_t cam;
    prof_figures_t f;
    build_lib("pendulum", &cam, &f);
    assert_int_equal(cam.mode, CAM_PENDULUM);
    assert_near(cam.theta_start_rad, -cam.theta_end_rad, 1e-12);
    assert_true(cam.theta_end_rad < M_PI);
    for (double t = 0.0; t <= cam.cycle_time_s; t += 0.01) {
        cam_sample_t a, b;
        cam_eval_stroke(&cam, 0, t, &a);
        cam_eval_stroke(&cam, 1, t, &b);
        assert_near(a.theta_rad, -b.theta_rad, 1e-12);
        assert_near(a.s_m, b.s_m, 1e-12);
        assert_near(a.v_m_s, b.v_m_s, 1e-12);
    }
    cam_fini(&cam);
}

/* Point tables: a periodic cubic spline in crank space through the points; the rotary table joins
 * its next stroke with continuous speed and acceleration, the pendulum table its mirror image. */
static void test_point_table_spline_passes_through_points_and_joins_strokes(void **state)
{
    (void)state;
    static const char *const tables[] = {
        "{\"format_version\": 1, \"name\": \"tab\", \"mode\": \"rotary\", \"cycle_time_s\": 2.0,"
        " \"table\": [[0, 0.2], [0.3, 0.15], [0.6, 0.06], [1.0, 0.01], [1.2, 0.0],"
        " [1.4, 0.01], [1.7, 0.1], [2.0, 0.2]]}",
        "{\"format_version\": 1, \"name\": \"tab\", \"mode\": \"pendulum\", \"cycle_time_s\": 1.6,"
        " \"table\": [[0, 0.08], [0.3, 0.05], [0.6, 0.02], [0.8, 0.0], [1.0, 0.02],"
        " [1.3, 0.06], [1.6, 0.08]]}",
    };
    for (size_t i = 0; i < 2; i++) {
        cam_table_t cam;
        prof_figures_t f;
        char msgs[2048];
        int bad = build_text(tables[i], "table.json", &cam, &f, msgs, sizeof msgs);
        if (bad)
            print_error("%s\n", msgs);
        assert_int_equal(bad, 0);
        prof_profile_t p;
        diag_t d;
        diag_init(&d);
        assert_int_equal(prof_parse(tables[i], strlen(tables[i]), "t", &cfg, &p, &d), 0);
        for (int k = 0; k < p.n_points; k++) {
            cam_sample_t cs;
            cam_eval(&cam, p.points[k].t_s, &cs);
            /* Table times fall on grid nodes: the spline's value there, 1e-9 m. */
            assert_near(cs.s_m, p.points[k].s_m, 1e-9);
        }
        prof_fini(&p);
        diag_fini(&d);
        assert_next_stroke_joins(&cam, 1e-6);
        cam_fini(&cam);
    }
}

/* A ram velocity at a key point becomes the crank speed that gives it (Eq. 3): the cam's ram
 * velocity there is the one asked for (1e-9 m/s at a node). */
static void test_ram_velocity_at_a_key_point_is_met(void **state)
{
    (void)state;
    const char *text =
        "{\"format_version\": 1, \"name\": \"v\", \"mode\": \"rotary\", \"cycle_time_s\": 3.0,"
        " \"points\": ["
        "  {\"t_s\": 0.0, \"height_m\": 0.200, \"law\": \"cycloidal\"},"
        "  {\"t_s\": 0.6, \"height_m\": 0.040, \"law\": \"modified_sine\", \"velocity_m_s\": "
        "-0.08, \"accel_m_s2\": 0.1},"
        "  {\"t_s\": 2.1, \"height_m\": 0.000, \"law\": \"poly345\"},"
        "  {\"t_s\": 3.0, \"height_m\": 0.200}]}";
    cam_table_t cam;
    prof_figures_t f;
    char msgs[2048];
    int bad = build_text(text, "v.json", &cam, &f, msgs, sizeof msgs);
    if (bad)
        print_error("%s\n", msgs);
    assert_int_equal(bad, 0);
    cam_sample_t cs;
    cam_eval(&cam, 0.6, &cs);
    assert_near(cs.s_m, 0.040, 1e-9);
    assert_near(cs.v_m_s, -0.08, 1e-9);
    assert_near(cs.a_m_s2, 0.1, 1e-9);
    cam_fini(&cam);
}

static void test_invalid_files_are_rejected_with_their_reason(void **state)
{
    (void)state;
    char *table = NULL;
    size_t len = 0;
    char err[512];
    assert_int_equal(fio_read_file(PRESS_SOURCE_DIR "/tests/data/profile-invalid.txt", 1 << 20,
                                   &table, &len, err, sizeof err),
                     0);
    int listed = 0;
    char *save = NULL;
    char names[128][64];
    for (char *line = strtok_r(table, "\n", &save); line != NULL;
         line = strtok_r(NULL, "\n", &save)) {
        if (line[0] == '#' || line[0] == '\0')
            continue;
        char *tab = strchr(line, '\t');
        assert_non_null(tab);
        *tab = '\0';
        const char *expect = tab + 1;
        char path[512];
        snprintf(path, sizeof path, "%s/profiles/invalid/%s", PRESS_SOURCE_DIR, line);
        cam_table_t cam;
        prof_figures_t f;
        static char msgs[16384];
        int bad = build_file(path, &cam, &f, msgs, sizeof msgs);
        if (bad == 0 || strstr(msgs, expect) == NULL)
            print_error("%s: expected \"%s\", got (%d problems):\n%s\n", line, expect, bad, msgs);
        assert_true(bad > 0);
        assert_non_null(strstr(msgs, expect));
        /* Every message names the file. */
        assert_non_null(strstr(msgs, line));
        assert_true(listed < 128);
        snprintf(names[listed], sizeof names[listed], "%s", line);
        listed++;
    }
    free(table);
    assert_true(listed >= 40);
    /* Every file in the folder has its line in the table. */
    DIR *dir = opendir(PRESS_SOURCE_DIR "/profiles/invalid");
    assert_non_null(dir);
    struct dirent *e;
    while ((e = readdir(dir)) != NULL) {
        if (e->d_name[0] == '.')
            continue;
        int found = 0;
        for (int i = 0; i < listed; i++)
            found |= strcmp(names[i], e->d_name) == 0;
        if (!found)
            print_error("profiles/invalid/%s has no line in tests/data/profile-invalid.txt\n",
                        e->d_name);
        assert_true(found);
    }
    closedir(dir);
}

/* All problems are reported, not just the first: structure problems in several places, and the
 * physics problems of several segments. */
static void test_all_problems_are_reported(void **state)
{
    (void)state;
    const char *text =
        "{\"format_version\": 1, \"name\": \"many\", \"mode\": \"rotary\", \"cycle_time_s\": 3.0,"
        " \"colour\": \"red\", \"points\": ["
        "  {\"t_s\": 0.0, \"height_m\": 0.200, \"law\": \"poly345\"},"
        "  {\"t_s\": 0.5, \"height_m\": 0.250, \"law\": \"sine\"},"
        "  {\"t_s\": 0.4, \"height_m\": 0.000, \"law\": \"poly345\"},"
        "  {\"t_s\": 3.0, \"height_m\": 0.200}]}";
    cam_table_t cam;
    prof_figures_t f;
    char msgs[4096];
    int bad = build_text(text, "many.json", &cam, &f, msgs, sizeof msgs);
    assert_int_equal(bad, 4);
    assert_non_null(strstr(msgs, "unknown field 'colour'"));
    assert_non_null(strstr(msgs, "unknown law 'sine'"));
    assert_non_null(strstr(msgs, "height 250.00 mm"));
    assert_non_null(strstr(msgs, "point 3: time 0.4000 s is not after"));
    /* Physics: two segments too fast, both named. */
    const char *fast =
        "{\"format_version\": 1, \"name\": \"fast\", \"mode\": \"rotary\", \"cycle_time_s\": 0.8,"
        " \"points\": ["
        "  {\"t_s\": 0.0, \"height_m\": 0.200, \"law\": \"poly345\"},"
        "  {\"t_s\": 0.4, \"height_m\": 0.000, \"law\": \"poly345\"},"
        "  {\"t_s\": 0.8, \"height_m\": 0.200}]}";
    bad = build_text(fast, "fast.json", &cam, &f, msgs, sizeof msgs);
    assert_true(bad >= 2);
    assert_non_null(strstr(msgs, "segment 1 (0.000-0.400 s): crank speed"));
    assert_non_null(strstr(msgs, "segment 2 (0.400-0.800 s): crank speed"));
}

/* The runtime's tonnage monitor trips at ratio x capacity: with a config ratio of 0.5 the soft
 * motion's 265 kN at 4 mm (63 % of the capacity there) is refused; with 1.0 it is not. */
static void test_force_against_the_configured_tonnage_trip_ratio(void **state)
{
    (void)state;
    char path[512], msgs[4096];
    cam_table_t cam;
    prof_figures_t f;
    lib_path(path, sizeof path, "soft-motion");
    cfg_press_t saved = cfg;
    cfg.runtime.tonnage_limit_ratio = 0.5;
    int bad = build_file(path, &cam, &f, msgs, sizeof msgs);
    cfg = saved;
    assert_int_equal(bad, 1);
    assert_non_null(strstr(msgs, "exceeds the tonnage monitor's trip level"));
    assert_non_null(strstr(msgs, "(0.50 x capacity)"));
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_profile_library_is_valid_for_the_reference_press),
        cmocka_unit_test(test_soft_motion_reproduces_the_papers_figures),
        cmocka_unit_test(test_figures_agree_with_ff_at_on_a_1ms_grid),
        cmocka_unit_test(test_quintic_approach_is_rejected_for_overspeed),
        cmocka_unit_test(test_cam_is_continuous_at_joins_and_between_strokes),
        cmocka_unit_test(test_cam_passes_through_the_key_points),
        cmocka_unit_test(test_crank_accel_and_jerk_finite_at_both_dead_centres),
        cmocka_unit_test(test_pendulum_next_stroke_mirrors_with_the_same_ram_motion),
        cmocka_unit_test(test_coining_springs_back_on_the_way_up),
        cmocka_unit_test(test_point_table_spline_passes_through_points_and_joins_strokes),
        cmocka_unit_test(test_ram_velocity_at_a_key_point_is_met),
        cmocka_unit_test(test_invalid_files_are_rejected_with_their_reason),
        cmocka_unit_test(test_all_problems_are_reported),
        cmocka_unit_test(test_force_against_the_configured_tonnage_trip_ratio),
    };
    return cmocka_run_group_tests(tests, setup, NULL);
}
