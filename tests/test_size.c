/* size: the paper's motor and reducer selection method (Section 6, Eq. 8-21). Every expected
 * value is computed here from the paper's formulas with the config's numbers, not copied from a
 * run; the paper's own figures are checked with the acceptance tolerances. */
#include "press_test.h"

#include <stdlib.h>
#include <string.h>

#include "press/cam.h"
#include "press/cfg.h"
#include "press/drv.h"
#include "press/dyn.h"
#include "press/fileio.h"
#include "press/kin.h"
#include "press/profile.h"
#include "press/size.h"

#define RPM (60.0 / (2.0 * M_PI))

static cfg_press_t ref;

static int load_ref(void **state)
{
    (void)state;
    diag_t d;
    diag_init(&d);
    int n = cfg_load(PRESS_SOURCE_DIR "/config/press-50t.ini", &ref, &d);
    diag_fini(&d);
    return n == 0 ? 0 : -1;
}

/* ---- press and drive figures -------------------------------------------------------------- */

/* Eq. 8, 21, 15, 14 and 11 by hand with the config's numbers. Same arithmetic in another order:
 * 1e-12 relative covers rounding. The paper's 0.519 and 0.0146 are checked to their printed
 * precision (0.0005) and the tolerance (0.0002); the ratio to 1.0 +- 0.05. */
static void test_size_inertias_follow_eq8_eq21_eq15(void **state)
{
    (void)state;
    const dyn_params_t *m = &ref.mech;
    double r = m->kin.r_m, l = m->kin.l_m;
    double isys =
        m->I1_kgm2 + m->m1_kg * m->r1_m * m->r1_m +
        ((l - m->l1_m) / l * m->m2_kg + m->l1_m / (2 * l) * m->m2_kg + m->m3_kg / 2) * r * r;
    const drv_stage_t *red = &ref.train.stage[0], *pin = &ref.train.stage[1];
    double jp = isys / (pin->ratio * pin->ratio * pin->efficiency) + pin->inertia_kgm2;
    double jm = jp / (red->ratio * red->ratio * red->efficiency) + red->inertia_kgm2;
    double jr = ref.train.motor.rotor_inertia_kgm2;

    size_inertia_t in;
    assert_int_equal(size_inertia(&ref, &in), SIZE_OK);
    assert_rel(in.isys_kgm2, isys, 1e-12);
    assert_rel(in.pinion_kgm2, jp, 1e-12);
    assert_rel(in.load_kgm2, jm, 1e-12);
    assert_rel(in.gear_kgm2, red->inertia_kgm2, 1e-12);
    assert_rel(in.ratio, jm / jr, 1e-12);
    assert_rel(in.reducer_ratio, red->ratio, 1e-12);
    assert_rel(in.optimal_ratio_eq11, sqrt((jp + red->inertia_kgm2) / jr), 1e-12);
    assert_rel(in.matched_ratio, sqrt(jp / (red->efficiency * (jr - red->inertia_kgm2))), 1e-12);

    assert_near(in.isys_kgm2, 10.55, 0.005);
    assert_near(in.pinion_kgm2, 0.519, 0.0005);
    assert_near(in.load_kgm2, 0.0146, 0.0002);
    assert_near(in.ratio, 1.0, 0.05);
}

/* The rated height solved independently: F_nom = tau_p n eta / (r sin(th) (1 + c)) for the
 * crank angle th before BDC by bisection here, then s from Eq. 1. size_capacity() bisects on the
 * height to 1e-10 m; 1e-7 m covers both. The paper's 7 mm within the 0.5 mm. */
static void test_size_rated_height_solves_the_capacity_equation(void **state)
{
    (void)state;
    double r = ref.mech.kin.r_m, l = ref.mech.kin.l_m;
    double hold = ref.train.motor.torque_peak_Nm * 52.05 * 0.9216; /* Nm at the crank */
    double need = hold / ref.nominal_force_N;                      /* ds/dtheta that holds F */
    double lo = 1e-6, hi = 1.2; /* |ds/dtheta| grows from 0 over this range of angles */
    for (int i = 0; i < 200; i++) {
        double th = 0.5 * (lo + hi);
        double ds = r * sin(th) * (1 + r * cos(th) / sqrt(l * l - r * r * sin(th) * sin(th)));
        if (ds < need)
            lo = th;
        else
            hi = th;
    }
    double th = 0.5 * (lo + hi);
    double s = (l + r) - (r * cos(th) + sqrt(l * l - r * r * sin(th) * sin(th)));

    size_capacity_t c;
    assert_int_equal(size_capacity(&ref, &c), SIZE_OK);
    assert_near(c.rated_height_m, s, 1e-7);
    assert_near(c.rated_height_m, 0.0070, 0.0005);
    assert_rel(c.rated_force_N, ref.nominal_force_N, 0.0);

    /* The curve: 0.5 mm steps strictly inside the stroke, each point F = hold / |ds/dtheta|. */
    assert_int_equal(c.n, 399);
    for (int i = 0; i < c.n; i += 37) {
        double h = c.height_m[i];
        assert_near(h, 0.0005 * (i + 1), 1e-12);
        double thh = acos((r * r + (r + l - h) * (r + l - h) - l * l) / (2 * r * (r + l - h)));
        double ds = r * sin(thh) * (1 + r * cos(thh) / sqrt(l * l - r * r * sin(thh) * sin(thh)));
        assert_rel(c.force_N[i], hold / ds, 1e-9);
    }
}

/* Step 14: 3700 rpm / 52.05 = 71.1 rpm at the crank, one stroke per turn. */
static void test_size_spm_is_max_motor_speed_over_ratio(void **state)
{
    (void)state;
    size_trace_t tr;
    assert_int_equal(size_trace_init(&tr, 10, 0.001), SIZE_OK);
    size_limits_t lim = size_limits_default();
    size_result_t res;
    assert_int_equal(size_run(&ref, &tr, &lim, &res), SIZE_OK);
    assert_rel(res.spm_max_unloaded, 3700.0 / 52.05, 1e-12);
    assert_near(res.spm_max_unloaded, 71.0, 0.5);
    size_trace_fini(&tr);
}

/* Eq. 12: n = w_M / w_L = tau_L / (tau_M eta): pinion speed n w, torque tau / (n eta), power
 * tau w / eta, and x 1.5 (step 5). Exact up to rounding. */
static void test_size_pinion_follows_crank_by_eq12(void **state)
{
    (void)state;
    size_crank_t c = {.speed_max_rad_s = 7.0, .torque_max_Nm = 12100.0, .power_max_W = 10000.0};
    size_pinion_t p;
    size_pinion_from_crank(&c, 5.0, 0.96, 1.5, &p);
    assert_rel(p.speed_max_rpm, 7.0 * 5.0 * RPM, 1e-12);
    assert_rel(p.torque_max_Nm, 12100.0 / (5.0 * 0.96), 1e-12);
    assert_rel(p.power_max_W, 10000.0 / 0.96, 1e-12);
    assert_rel(p.torque_factored_Nm, 1.5 * 12100.0 / 4.8, 1e-12);
    assert_rel(p.power_factored_W, 1.5 * 10000.0 / 0.96, 1e-12);
    /* The paper's step 4-5 figures from its crank figures: 335 rpm, 2521 Nm, 10.42 kW, 3782 Nm. */
    assert_near(p.speed_max_rpm, 335.0, 1.0);
    assert_near(p.torque_max_Nm, 2521.0, 1.0);
    assert_near(p.power_max_W, 10420.0, 5.0);
    assert_near(p.torque_factored_Nm, 3782.0, 1.0);
}

/* ---- the cycle on a synthetic cam --------------------------------------------------------- */

/* A press whose only inertia is the crank's J (no rod, no ram, no gravity, no friction), so that
 * Eq. 7 is tau = J al, and a cycloidal full turn in T:
 *   theta = -pi + 2 pi u - sin(2 pi u), u = t / T,
 *   w = (2 pi / T)(1 - cos 2 pi u), al = (2 pi / T)^2 sin 2 pi u. */
#define SYN_T 3.0
#define SYN_J 10.0

static void synthetic_press(cfg_press_t *c)
{
    *c = ref;
    c->mech.m1_kg = c->mech.m2_kg = c->mech.m3_kg = 0.0;
    c->mech.I2_kgm2 = 0.0;
    c->mech.r1_m = 0.0;
    c->mech.I1_kgm2 = SYN_J;
    c->mech.g_m_s2 = 0.0;
    c->train.motor.viscous_Nms_rad = 0.0;
}

static void cycloid_cam(cam_table_t *cam, const cfg_press_t *c)
{
    size_t n = 3001;
    assert_int_equal(cam_init(cam, n, 1), 0);
    cam->mode = CAM_ROTARY;
    cam->kin = c->mech.kin;
    cam->cycle_time_s = SYN_T;
    cam->dt_s = SYN_T / (double)(n - 1);
    cam->theta_start_rad = -M_PI;
    cam->theta_end_rad = M_PI;
    cam->seg_t0[0] = 0.0;
    cam->seg_t0[1] = SYN_T;
    double W = 2 * M_PI / SYN_T;
    for (size_t k = 0; k < n; k++) {
        double u = (double)k / (double)(n - 1);
        cam->theta[k] = -M_PI + 2 * M_PI * u - sin(2 * M_PI * u);
        cam->w[k] = W * (1 - cos(2 * M_PI * u));
        cam->al[k] = W * W * sin(2 * M_PI * u);
    }
}

/* The synthetic press, its cycloid and the 1 ms trace of it. */
static void synthetic_cycle(cfg_press_t *c, cam_table_t *cam, size_trace_t *tr)
{
    synthetic_press(c);
    cycloid_cam(cam, c);
    assert_int_equal(size_trace_from_cam(tr, c, cam, SIZE_DT_S), SIZE_OK);
}

/* Crank peaks at the instants the formulas give (speed 4 pi / T at T/2, torque J W^2 at T/4,
 * power J W^3 sin(x)(1 - cos x) largest at x = 2 pi / 3), and the motor torque of Eq. 13 with
 * the efficiency in the direction of power flow: while accelerating (motoring) the load passes
 * the stages as tau / (n eta), while braking (generating) as tau eta / n, so
 *   tau_M = al A+ or al A-, A+- = J (eta^+-1) / n + J_psh n_p (eta_r^+-1) / n_r + (J_r + J_M) n,
 * and the 1 ms RMS of Eq. 16 is W^2 sqrt((A+^2 + A-^2) / 4) exactly (the sum of sin^2 over each
 * half of a sampled period is a quarter of the samples). The cam's Hermite nodes are at the
 * samples, so only rounding separates the values: 1e-9 relative. */
static void test_size_cycle_matches_eq7_eq13_eq16_on_a_cycloid(void **state)
{
    (void)state;
    cfg_press_t c;
    cam_table_t cam;
    size_trace_t tr;
    synthetic_cycle(&c, &cam, &tr);
    assert_int_equal(tr.n, 3000);

    double W = 2 * M_PI / SYN_T, n = 52.05, eta = 0.9216;
    double nr = 10.41, er = 0.96, np = 5.0, ep = 0.96, jpsh = 0.0794, jr = 0.0096, jm = 0.0145;
    double Ap = SYN_J / (n * eta) + jpsh * np / (nr * er) + (jr + jm) * n;
    double Am = SYN_J * eta / n + jpsh * np * er / nr + (jr + jm) * n;

    /* Samples: BDC at T/2 with crank angle 0 and ram height 0; a quarter turn's torque. */
    assert_near(tr.s[1500].crank_angle_rad, 0.0, 1e-12);
    assert_near(tr.s[1500].ram_height_m, 0.0, 1e-12);
    assert_rel(tr.s[750].crank_torque_Nm, SYN_J * W * W, 1e-9);
    assert_rel(tr.s[750].motor_torque_Nm, W * W * Ap, 1e-9);
    assert_rel(tr.s[2250].motor_torque_Nm, -W * W * Am, 1e-9);
    assert_rel(tr.s[1500].motor_speed_rpm, 2 * W * n * RPM, 1e-9);

    size_limits_t lim = size_limits_default();
    size_result_t r;
    assert_int_equal(size_run(&c, &tr, &lim, &r), SIZE_OK);
    assert_rel(r.crank.speed_max_rad_s, 2 * W, 1e-9);
    assert_rel(r.crank.torque_max_Nm, SYN_J * W * W, 1e-9);
    assert_rel(r.crank.power_max_W, SYN_J * W * W * W * sin(2 * M_PI / 3) * 1.5, 1e-9);
    assert_rel(r.motor.torque_peak_Nm, W * W * fmax(Ap, Am), 1e-9);
    assert_rel(r.motor.torque_rms_Nm, W * W * sqrt((Ap * Ap + Am * Am) / 4), 1e-9);
    assert_rel(r.motor.speed_max_rpm, 2 * W * n * RPM, 1e-9);
    assert_rel(r.cycle_time_s, SYN_T, 1e-12);
    /* The pinion row from the crank row, Eq. 12; the design power of Eq. 20 (step 8). */
    assert_rel(r.pinion.torque_max_Nm, r.crank.torque_max_Nm / (np * ep), 1e-12);
    assert_rel(r.motor.power_required_W, 1.5 * r.crank.power_max_W / ep / er, 1e-12);
    assert_rel(r.motor.torque_through_reducer_Nm, 400.0 * nr * er, 1e-12);

    /* The motor columns are what drv_motor_torque() gives for the press's own train. */
    size_trace_t again;
    assert_int_equal(size_trace_from_cam(&again, &c, &cam, SIZE_DT_S), SIZE_OK);
    size_trace_set_train(&again, &c.train);
    for (size_t k = 0; k < tr.n; k += 101)
        assert_near(again.s[k].motor_torque_Nm, tr.s[k].motor_torque_Nm, 1e-12);
    size_trace_fini(&again);
    size_trace_fini(&tr);
    cam_fini(&cam);
}

/* Each check fails on its own when its limit is set just past the figure it guards, and the
 * explanation names the equation and both numbers. */
static void test_size_each_check_fails_with_its_reason(void **state)
{
    (void)state;
    cfg_press_t c;
    cam_table_t cam;
    size_trace_t tr;
    synthetic_cycle(&c, &cam, &tr);
    size_limits_t lim = size_limits_default();
    size_result_t base;
    assert_int_equal(size_run(&c, &tr, &lim, &base), SIZE_OK);
    assert_true(size_checks_pass(&base.checks));

    enum { PEAK, STEP8, RMS, SPEED, POWER, INERTIA };
    const struct {
        int which;
        const char *expect;
    } cases[] = {
        {PEAK, "Eq. 17: peak motor torque"}, {STEP8, "step 8 (Eq. 19)"},
        {RMS, "Eq. 17: RMS motor torque"},   {SPEED, "Eq. 18: motor speed"},
        {POWER, "Eq. 10: peak motor power"}, {INERTIA, "Eq. 14: inertia ratio"},
    };
    for (size_t i = 0; i < sizeof cases / sizeof cases[0]; i++) {
        cfg_press_t x = c;
        size_limits_t l = lim;
        drv_motor_t *m = &x.train.motor;
        switch (cases[i].which) {
        case PEAK:
            m->torque_peak_Nm = base.motor.torque_peak_Nm * 0.999;
            break;
        case STEP8:
            l.torque_factor =
                base.motor.torque_through_reducer_Nm / base.pinion.torque_max_Nm * 1.01;
            break;
        case RMS:
            m->torque_rms_limit_Nm = base.motor.torque_rms_Nm * 0.999;
            break;
        case SPEED:
            m->speed_max_rpm = base.motor.speed_max_rpm * 0.999;
            break;
        case POWER:
            m->power_rated_W = base.motor.power_peak_W * 0.999;
            break;
        case INERTIA:
            l.inertia_ratio_max = base.inertia.ratio * 0.999;
            break;
        }
        size_result_t r;
        assert_int_equal(size_run(&x, &tr, &l, &r), SIZE_OK);
        assert_false(size_checks_pass(&r.checks));
        char why[SIZE_REASON_LEN];
        size_explain(&r, &x, why, sizeof why);
        if (strstr(why, cases[i].expect) == NULL || strchr(why, ';') != NULL)
            fail_msg("case %zu: expected only '%s', got '%s'", i, cases[i].expect, why);
    }
    size_trace_fini(&tr);
    cam_fini(&cam);
}

/* ---- catalogue ---------------------------------------------------------------------------- */

static const char *good_catalogue = "[motor.a]\n"
                                    "name = Motor A\n"
                                    "rotor_inertia_kgm2 = 0.02\n"
                                    "torque_peak_Nm = 400 ; a comment\n"
                                    "torque_rated_Nm = 60\n"
                                    "torque_stall_Nm = 90\n"
                                    "torque_rms_limit_Nm = 120\n"
                                    "speed_max_rpm = 3000\n"
                                    "speed_rated_rpm = 3000\n"
                                    "power_rated_W = 18000\n"
                                    "[reducer.r]\n"
                                    "name = R\n"
                                    "ratio = 10\n"
                                    "efficiency = 0.95\n"
                                    "inertia_kgm2 = 0.001\n";

static void test_size_catalogue_parses_entries_with_defaults(void **state)
{
    (void)state;
    size_catalogue_t cat;
    diag_t d;
    diag_init(&d);
    assert_int_equal(size_catalogue_parse(good_catalogue, "t.ini", &cat, &d), 0);
    assert_int_equal(cat.n_motors, 1);
    assert_int_equal(cat.n_reducers, 1);
    assert_string_equal(cat.motor[0].name, "Motor A");
    assert_near(cat.motor[0].torque_peak_Nm, 400.0, 0.0);
    assert_near(cat.motor[0].viscous_Nms_rad, 0.0, 0.0); /* optional, default 0 */
    assert_near(cat.reducer[0].efficiency, 0.95, 0.0);
    diag_fini(&d);
}

/* Table of broken catalogues: each is refused with a message naming the file, the section and
 * the key or rule. */
static void test_size_catalogue_refuses_bad_entries(void **state)
{
    (void)state;
    const struct {
        const char *from, *to, *expect;
    } cases[] = {
        {"[reducer.r]", "[gearbox.r]", "[gearbox.r]: unknown section"},
        {"ratio = 10", "ratio = 10\nbacklash = 3", "[reducer.r] backlash: unknown key"},
        {"torque_peak_Nm = 400 ; a comment\n", "", "[motor.a] torque_peak_Nm: missing"},
        {"ratio = 10", "ratio = ten", "[reducer.r] ratio = 'ten': not a number"},
        {"efficiency = 0.95", "efficiency = 1.2",
         "[reducer.r] efficiency = 1.2: must be in (0, 1]"},
        {"speed_max_rpm = 3000", "speed_max_rpm = -1", "speed_max_rpm = -1: must be > 0"},
        {"ratio = 10", "ratio = 10\nratio = 11", "[reducer.r] ratio: given twice"},
        {"name = R\n", "", "[reducer.r] name: missing"},
        {"[reducer.r]\nname = R\nratio = 10\nefficiency = 0.95\ninertia_kgm2 = 0.001\n", "",
         "needs at least one [motor.<id>] and one [reducer.<id>]"},
        {"speed_rated_rpm = 3000", "speed_rated_rpm 3000", "not a 'key = value' line"},
    };
    for (size_t i = 0; i < sizeof cases / sizeof cases[0]; i++) {
        char text[2048];
        const char *at = strstr(good_catalogue, cases[i].from);
        assert_non_null(at);
        snprintf(text, sizeof text, "%.*s%s%s", (int)(at - good_catalogue), good_catalogue,
                 cases[i].to, at + strlen(cases[i].from));
        size_catalogue_t cat;
        diag_t d;
        diag_init(&d);
        int n = size_catalogue_parse(text, "bad.ini", &cat, &d);
        char all[4096];
        diag_join(&d, all, sizeof all);
        if (n == 0 || strstr(all, cases[i].expect) == NULL || strstr(all, "bad.ini: ") == NULL)
            fail_msg("case %zu: expected '%s', got %d problems: %s", i, cases[i].expect, n, all);
        diag_fini(&d);
    }
}

/* config/catalogue.ini, which must parse without a problem. */
static void load_shipped_catalogue(size_catalogue_t *cat)
{
    char *text = NULL, err[512];
    size_t len = 0;
    assert_int_equal(fio_read_file(PRESS_SOURCE_DIR "/config/catalogue.ini", 1 << 20, &text, &len,
                                   err, sizeof err),
                     0);
    diag_t d;
    diag_init(&d);
    int n = size_catalogue_parse(text, "catalogue.ini", cat, &d);
    char all[2048];
    diag_join(&d, all, sizeof all);
    diag_fini(&d);
    free(text);
    if (n != 0)
        fail_msg("config/catalogue.ini: %s", all);
}

/* The shipped catalogue parses, and its Parker M 2053090 and SEW 10.41 are the config's. */
static void test_size_shipped_catalogue_holds_the_paper_drive(void **state)
{
    (void)state;
    size_catalogue_t cat;
    load_shipped_catalogue(&cat);
    assert_true(cat.n_motors >= 4);
    int parker = -1, sew = -1;
    for (int i = 0; i < cat.n_motors; i++)
        if (strcmp(cat.motor[i].name, ref.train.motor.name) == 0)
            parker = i;
    for (int i = 0; i < cat.n_reducers; i++)
        if (cat.reducer[i].ratio == ref.train.stage[0].ratio)
            sew = i;
    assert_true(parker >= 0 && sew >= 0);
    const drv_motor_t *a = &cat.motor[parker], *b = &ref.train.motor;
    assert_near(a->rotor_inertia_kgm2, b->rotor_inertia_kgm2, 0.0);
    assert_near(a->torque_peak_Nm, b->torque_peak_Nm, 0.0);
    assert_near(a->torque_rms_limit_Nm, b->torque_rms_limit_Nm, 0.0);
    assert_near(a->speed_max_rpm, b->speed_max_rpm, 0.0);
    assert_near(a->power_rated_W, b->power_rated_W, 0.0);
    assert_near(a->viscous_Nms_rad, b->viscous_Nms_rad, 0.0);
    assert_near(cat.reducer[sew].efficiency, ref.train.stage[0].efficiency, 0.0);
    assert_near(cat.reducer[sew].inertia_kgm2, ref.train.stage[0].inertia_kgm2, 0.0);
}

/* ---- selection on a synthetic load -------------------------------------------------------- */

/* A steady load: crank at w0 against tau0, no acceleration. For a motor and reducer (n_r, eta_r)
 * with the press's pinion stage the motor torque is tau0 / (n_r eta_r 5 0.96) and its speed
 * w0 5 n_r; the RMS equals the peak. Expected pass/fail and order worked out below. */
static void test_size_select_ranks_smallest_feasible_motor_first(void **state)
{
    (void)state;
    const char *text = "[motor.big]\nname = big\nrotor_inertia_kgm2 = 0.02\ntorque_peak_Nm = 500\n"
                       "torque_rated_Nm = 80\ntorque_stall_Nm = 100\ntorque_rms_limit_Nm = 150\n"
                       "speed_max_rpm = 3000\nspeed_rated_rpm = 3000\npower_rated_W = 25000\n"
                       "[motor.weak]\nname = weak\nrotor_inertia_kgm2 = 0.02\ntorque_peak_Nm = 60\n"
                       "torque_rated_Nm = 20\ntorque_stall_Nm = 30\ntorque_rms_limit_Nm = 30\n"
                       "speed_max_rpm = 3000\nspeed_rated_rpm = 3000\npower_rated_W = 6000\n"
                       "[motor.mid]\nname = mid\nrotor_inertia_kgm2 = 0.02\ntorque_peak_Nm = 400\n"
                       "torque_rated_Nm = 60\ntorque_stall_Nm = 90\ntorque_rms_limit_Nm = 120\n"
                       "speed_max_rpm = 3000\nspeed_rated_rpm = 3000\npower_rated_W = 18000\n"
                       "[reducer.r10]\nname = r10\nratio = 10\nefficiency = 0.96\n"
                       "inertia_kgm2 = 0.005\n"
                       "[reducer.r40]\nname = r40\nratio = 40\nefficiency = 0.96\n"
                       "inertia_kgm2 = 0.001\n";
    size_catalogue_t cat;
    diag_t d;
    diag_init(&d);
    assert_int_equal(size_catalogue_parse(text, "sel.ini", &cat, &d), 0);
    diag_fini(&d);

    const double w0 = 2.0, tau0 = 4000.0;
    size_trace_t tr;
    assert_int_equal(size_trace_init(&tr, 1000, 0.001), SIZE_OK);
    for (size_t k = 0; k < tr.n; k++) {
        tr.s[k].t_s = (double)k * 0.001;
        tr.s[k].crank_speed_rad_s = w0;
        tr.s[k].crank_torque_Nm = tau0;
        tr.s[k].crank_power_W = tau0 * w0;
    }
    size_trace_set_train(&tr, &ref.train);
    double before = tr.s[0].motor_torque_Nm;

    /* r10: torque 4000 / (10 0.96 5 0.96) = 86.8 Nm, 954.9 rpm: mid and big pass, weak fails
     * its peak (60 Nm) and RMS (30 Nm). r40: 3820 rpm > 3000 rpm for all. Step 8 with r10:
     * 1.5 x 4000 / 4.8 = 1250 Nm <= 400 x 10 x 0.96 = 3840 Nm (mid). */
    size_limits_t lim = size_limits_default();
    size_candidate_t out[6];
    int n = 0;
    assert_int_equal(size_select(&ref, &tr, &lim, &cat, out, 6, &n), SIZE_OK);
    assert_int_equal(n, 6);
    assert_true(out[0].pass && out[1].pass);
    assert_string_equal(cat.motor[out[0].motor].name, "mid");
    assert_string_equal(cat.motor[out[1].motor].name, "big");
    assert_string_equal(cat.reducer[out[0].reducer].name, "r10");
    double tm = tau0 / (10 * 0.96 * 5 * 0.96); /* the catalogue gives no viscous term */
    assert_rel(out[0].torque_peak_Nm, tm, 1e-9);
    assert_rel(out[0].torque_rms_Nm, tm, 1e-9);
    assert_rel(out[0].speed_max_rpm, w0 * 50 * RPM, 1e-9);
    for (int i = 2; i < n; i++) {
        assert_false(out[i].pass);
        int r40 = strcmp(cat.reducer[out[i].reducer].name, "r40") == 0;
        const char *want = r40 ? "Eq. 18: motor speed" : "Eq. 17: peak motor torque";
        if (strstr(out[i].reason, want) == NULL)
            fail_msg("%s + %s: expected '%s' in '%s'", cat.motor[out[i].motor].name,
                     cat.reducer[out[i].reducer].name, want, out[i].reason);
    }
    /* Failing ones keep catalogue order: big+r40, weak+r10, weak+r40, mid+r40. */
    assert_string_equal(cat.motor[out[2].motor].name, "big");
    assert_string_equal(cat.motor[out[3].motor].name, "weak");
    assert_string_equal(cat.motor[out[5].motor].name, "mid");
    /* The trace's motor columns are the press's own again. */
    assert_near(tr.s[0].motor_torque_Nm, before, 0.0);
    /* Too small an output is refused, not overrun. */
    assert_int_equal(size_select(&ref, &tr, &lim, &cat, out, 5, &n), SIZE_E_CAPACITY);
    size_trace_fini(&tr);
}

/* ---- the reference press and the soft motion ----------------------------------------------- */

typedef struct reference_run {
    cam_table_t cam;
    prof_figures_t fig;
    size_trace_t tr;
    size_result_t r;
} reference_run_t;

static void run_reference(reference_run_t *x)
{
    char *text = NULL, err[512];
    size_t len = 0;
    assert_int_equal(fio_read_file(PRESS_SOURCE_DIR "/profiles/soft-motion.json",
                                   PROF_MAX_FILE_BYTES, &text, &len, err, sizeof err),
                     0);
    diag_t d;
    diag_init(&d);
    int bad = prof_build(text, len, "soft-motion.json", &ref, &x->cam, &x->fig, &d);
    if (bad != 0) {
        char all[2048];
        diag_join(&d, all, sizeof all);
        fail_msg("soft-motion.json: %s", all);
    }
    diag_fini(&d);
    free(text);
    assert_int_equal(size_trace_from_cam(&x->tr, &ref, &x->cam, SIZE_DT_S), SIZE_OK);
    size_limits_t lim = size_limits_default();
    assert_int_equal(size_run(&ref, &x->tr, &lim, &x->r), SIZE_OK);
}

static void free_reference(reference_run_t *x)
{
    size_trace_fini(&x->tr);
    cam_fini(&x->cam);
}

/* The acceptance figures for the reference press and the soft motion. */
static void test_size_reference_press_meets_the_papers_figures(void **state)
{
    (void)state;
    reference_run_t x;
    run_reference(&x);
    const size_result_t *r = &x.r;
    assert_near(r->capacity.rated_height_m, 0.0070, 0.0005);
    assert_near(r->spm_max_unloaded, 71.0, 0.5);
    assert_near(r->inertia.load_kgm2, 0.0146, 0.0002);
    assert_near(r->inertia.ratio, 1.0, 0.05);
    assert_true(r->crank.speed_max_rad_s >= 6.3 && r->crank.speed_max_rad_s <= 7.44);
    assert_near(r->crank.torque_max_Nm, 12100.0, 0.05 * 12100.0);
    /* Eq. 12 exactly: x5 in speed, /(5 x 0.96) in torque, /0.96 in power, x1.5 factored. */
    assert_rel(r->pinion.speed_max_rpm, r->crank.speed_max_rad_s * 5 * RPM, 1e-12);
    assert_rel(r->pinion.torque_max_Nm, r->crank.torque_max_Nm / 4.8, 1e-12);
    assert_rel(r->pinion.power_max_W, r->crank.power_max_W / 0.96, 1e-12);
    assert_rel(r->pinion.torque_factored_Nm, 1.5 * r->crank.torque_max_Nm / 4.8, 1e-12);
    /* The RMS is below the permissible 126 Nm (Eq. 17); the paper's 110 Nm is reported beside it
     * and the README says why it differs. */
    assert_true(r->motor.torque_rms_Nm < 126.0);
    assert_true(size_checks_pass(&r->checks));
    free_reference(&x);
}

/* Sizing and the profile validator sample the same load model (ff_at) at the same 1 ms: their
 * peaks and RMS agree. The validator also visits t = T, which equals t = 0 of the periodic
 * cycle: 1e-9 relative. */
static void test_size_agrees_with_the_profile_validator(void **state)
{
    (void)state;
    reference_run_t x;
    run_reference(&x);
    assert_rel(x.r.crank.speed_max_rad_s, x.fig.crank_speed_max_rad_s, 1e-9);
    assert_rel(x.r.crank.torque_max_Nm, x.fig.crank_torque_max_Nm, 1e-9);
    assert_rel(x.r.motor.torque_peak_Nm, x.fig.motor_torque_peak_Nm, 1e-9);
    assert_rel(x.r.motor.torque_rms_Nm, x.fig.motor_torque_rms_Nm, 1e-9);
    assert_rel(x.r.motor.speed_max_rpm, x.fig.motor_speed_max_rpm, 1e-9);
    free_reference(&x);
}

/* The quasi-static crank torque of the forming force (press-50t.md: about 12.13 kNm at 16.4 mm):
 * at the sample of peak crank torque, Eq. 7 is the force term F |ds/dtheta| plus inertia and
 * gravity terms that are small at the slow forming speed (< 3 % of it). */
static void test_size_peak_crank_torque_is_the_forming_force_term(void **state)
{
    (void)state;
    reference_run_t x;
    run_reference(&x);
    size_t at = 0;
    for (size_t k = 0; k < x.tr.n; k++)
        if (fabs(x.tr.s[k].crank_torque_Nm) > fabs(x.tr.s[at].crank_torque_Nm))
            at = k;
    const size_sample_t *s = &x.tr.s[at];
    double ds = fabs(kin_ds(&ref.mech.kin, s->crank_angle_rad));
    assert_true(s->force_N > 0.0 && s->ram_speed_m_s < 0.0);
    assert_near(s->crank_torque_Nm, s->force_N * ds, 0.03 * s->force_N * ds);
    free_reference(&x);
}

/* --select over the shipped catalogue: the paper's Parker M 2053090 with the SEW 10.41 passes
 * every check. */
static void test_size_select_finds_the_papers_drive_feasible(void **state)
{
    (void)state;
    reference_run_t x;
    run_reference(&x);
    size_catalogue_t cat;
    load_shipped_catalogue(&cat);
    size_candidate_t *out = calloc(SIZE_MAX_MOTORS * SIZE_MAX_REDUCERS, sizeof *out);
    assert_non_null(out);
    int n = 0;
    size_limits_t lim = size_limits_default();
    assert_int_equal(
        size_select(&ref, &x.tr, &lim, &cat, out, SIZE_MAX_MOTORS * SIZE_MAX_REDUCERS, &n),
        SIZE_OK);
    int found = 0;
    for (int i = 0; i < n; i++)
        if (strcmp(cat.motor[out[i].motor].name, "Parker M 2053090") == 0 &&
            cat.reducer[out[i].reducer].ratio == 10.41) {
            found = 1;
            assert_true(out[i].pass);
            assert_string_equal(out[i].reason, "");
            /* The candidate reproduces the press's own figures (same motor, same reducer). */
            assert_rel(out[i].torque_rms_Nm, x.r.motor.torque_rms_Nm, 1e-12);
        }
    assert_true(found);
    for (int i = 0; i < n; i++)
        if (!out[i].pass)
            assert_true(out[i].reason[0] != '\0');
    free(out);
    free_reference(&x);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_size_inertias_follow_eq8_eq21_eq15),
        cmocka_unit_test(test_size_rated_height_solves_the_capacity_equation),
        cmocka_unit_test(test_size_spm_is_max_motor_speed_over_ratio),
        cmocka_unit_test(test_size_pinion_follows_crank_by_eq12),
        cmocka_unit_test(test_size_cycle_matches_eq7_eq13_eq16_on_a_cycloid),
        cmocka_unit_test(test_size_each_check_fails_with_its_reason),
        cmocka_unit_test(test_size_catalogue_parses_entries_with_defaults),
        cmocka_unit_test(test_size_catalogue_refuses_bad_entries),
        cmocka_unit_test(test_size_shipped_catalogue_holds_the_paper_drive),
        cmocka_unit_test(test_size_select_ranks_smallest_feasible_motor_first),
        cmocka_unit_test(test_size_reference_press_meets_the_papers_figures),
        cmocka_unit_test(test_size_agrees_with_the_profile_validator),
        cmocka_unit_test(test_size_peak_crank_torque_is_the_forming_force_term),
        cmocka_unit_test(test_size_select_finds_the_papers_drive_feasible),
    };
    return cmocka_run_group_tests(tests, load_ref, NULL);
}
