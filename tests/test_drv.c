/* Drive train, Eq. (12)-(15), (18)-(21): ratios, efficiencies in the direction of power flow,
 * reflected inertias and the reference press's figures (0.519, 0.0146 kg m^2, ratio 1, 71 spm,
 * 50 t at 7 mm). */
#include "press_test.h"

#include "press/cfg.h"
#include "press/drv.h"
#include "press/dyn.h"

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

static void test_drv_total_ratio_and_efficiency(void **state)
{
    (void)state;
    assert_near(drv_ratio_total(&ref.train), 52.05, 1e-12);
    assert_near(drv_efficiency_total(&ref.train), 0.9216, 1e-12);
    assert_near(drv_ratio_range(&ref.train, 1, 2), 5.0, 0.0);
}

/* Eq. (21): J_L = I_sys / (5^2 0.96) + I_psh = 0.519 at the pinion; Eq. (15):
 * J'_L = J_L / (10.41^2 0.96) + J_g = 0.0146 at the motor; Eq. (14): ratio to the rotor's 0.0145
 * is 1.0. Tolerances are the paper's printed precision. */
static void test_drv_reference_reflected_inertias(void **state)
{
    (void)state;
    double isys = dyn_isys_eq8(&ref.mech);
    const drv_stage_t *reducer = &ref.train.stage[0], *pinion = &ref.train.stage[1];
    double jl = drv_reflect_inertia(isys, pinion->ratio, pinion->efficiency) + pinion->inertia_kgm2;
    assert_near(jl, 0.519, 0.0005);
    double jlm =
        drv_reflect_inertia(jl, reducer->ratio, reducer->efficiency) + reducer->inertia_kgm2;
    assert_near(jlm, 0.0146, 0.00005);
    assert_near(jlm / ref.train.motor.rotor_inertia_kgm2, 1.0, 0.01);
}

/* 3700 rpm / 52.05 = 71.1 rpm at the crank = 71 strokes per minute rotary (paper step 14). */
static void test_drv_max_strokes_per_minute(void **state)
{
    (void)state;
    double w = cfg_crank_speed_max(&ref);
    assert_near(w, 7.444, 0.001);
    assert_near(w * 60.0 / (2 * M_PI), 71.09, 0.01);
    assert_near(drv_motor_rpm(&ref.train, w), 3700.0, 1e-9);
}

/* Capacity from the motor's peak torque (Fig. 6b): 50 t at about 7 mm above BDC; the height
 * where the capacity falls to the nominal force is 7.0 mm within 0.3 mm. */
static void test_drv_rated_force_point_at_7_mm(void **state)
{
    (void)state;
    double lo = 0.001, hi = 0.05;
    for (int i = 0; i < 60; i++) {
        double mid = 0.5 * (lo + hi);
        if (cfg_capacity_N(&ref, mid) >= ref.nominal_force_N)
            lo = mid;
        else
            hi = mid;
    }
    assert_near(lo, 0.007, 0.0003);
    /* ... and the capacity there is F = 400 * 52.05 * 0.9216 / (ds/dtheta). */
    double th;
    kin_theta_from_s(&ref.mech.kin, 0.007, -1, &th);
    assert_near(cfg_capacity_N(&ref, 0.007), 400 * 52.05 * 0.9216 / fabs(kin_ds(&ref.mech.kin, th)),
                1e-6);
}

/* Efficiency in the direction of power flow: with no inertia and no friction, a motoring load
 * needs tau/(n eta) at the motor; a generating one gives back tau eta / n. */
static void test_drv_efficiency_follows_power_flow(void **state)
{
    (void)state;
    drv_train_t t = ref.train;
    t.motor.rotor_inertia_kgm2 = 0;
    t.motor.viscous_Nms_rad = 0;
    for (int k = 0; k < t.n_stages; k++)
        t.stage[k].inertia_kgm2 = 0;
    double n = 52.05, eta = 0.9216;
    assert_near(drv_motor_torque(&t, 1.0, 0.0, 1000.0), 1000.0 / (n * eta), 1e-9);
    assert_near(drv_motor_torque(&t, 1.0, 0.0, -1000.0), -1000.0 * eta / n, 1e-9);
    assert_near(drv_motor_torque(&t, -1.0, 0.0, -1000.0), -1000.0 / (n * eta), 1e-9);
    /* At standstill the acceleration decides; holding with neither is motoring. */
    assert_near(drv_motor_torque(&t, 0.0, 0.0, 1000.0), 1000.0 / (n * eta), 1e-9);
}

/* Eq. (13) stage by stage: rotor and stage inertias add J al at their shafts; the crank-side
 * inverse gives back the load torque. */
static void test_drv_motor_torque_inertia_and_round_trip(void **state)
{
    (void)state;
    const drv_train_t *t = &ref.train;
    double al = 10.0; /* crank rad/s^2, no load, w = 0: pure acceleration, motoring */
    /* The pinion shaft's J al is load for the reducer, so it passes stage 1 with 1/(n eta). */
    double expect =
        (t->motor.rotor_inertia_kgm2 + 0.0096) * al * 52.05 + 0.0794 * al * 5.0 / (10.41 * 0.96);
    assert_near(drv_motor_torque(t, 0.0, al, 0.0), expect, 1e-9);
    assert_near(drv_gear_inertia_at_motor(t), 0.0096 + 0.0794 / (10.41 * 10.41), 1e-12);
    const double cases[][3] = {
        {2.0, 5.0, 8000.0}, {-3.0, 1.0, 2000.0}, {4.0, -30.0, -500.0}, {0.5, 0.0, 12000.0}};
    for (int i = 0; i < 4; i++) {
        double tm = drv_motor_torque(t, cases[i][0], cases[i][1], cases[i][2]);
        double back = drv_crank_torque(t, cases[i][0], cases[i][1], tm);
        assert_near(back, cases[i][2], 1e-6 * fabs(cases[i][2]) + 1e-9);
    }
}

/* The power-flow branch drv_prep_crank_torque() reports: over its range of accelerations the
 * crank torque is the straight line A - B al through the evaluated point (to 1e-9 of the torques
 * involved: rounding is ~1e-15 of them), the range contains that point, and just past a finite
 * end (1e-6 relative, far beyond the 1e-12 band the range is narrowed by) a stage's flow has
 * turned, so B differs: by the efficiency's 4 % at least, checked at 0.1 %. At standstill the
 * range is empty (the acceleration decides the flow). */
static void test_drv_branch_is_linear_over_its_range_and_ends_where_the_flow_turns(void **state)
{
    (void)state;
    drv_prep_t d;
    drv_prep_init(&d, &ref.train);
    const double ws[] = {-3.0, 0.5, 4.0, 0.0}, taus[] = {-200.0, -0.5, 0.3, 150.0};
    const double als[] = {-40.0, -1.0, 0.0, 2.0, 30.0};
    int ends = 0;
    for (int i = 0; i < 4; i++)
        for (int j = 0; j < 4; j++)
            for (int k = 0; k < 5; k++) {
                double w = ws[i], tm = taus[j], al = als[k];
                drv_branch_t b;
                double t0 = drv_prep_crank_torque(&d, w, al, tm, &b);
                assert_near(t0, drv_crank_torque(&ref.train, w, al, tm), 1e-12 * fabs(t0));
                if (w == 0.0) {
                    assert_true(b.al_lo_rad_s2 > b.al_hi_rad_s2);
                    continue;
                }
                if (b.al_lo_rad_s2 > b.al_hi_rad_s2)
                    continue; /* the flow turns within rounding of al itself */
                assert_true(b.al_lo_rad_s2 <= al && al <= b.al_hi_rad_s2);
                double lo = fmax(b.al_lo_rad_s2, al - 50.0), hi = fmin(b.al_hi_rad_s2, al + 50.0);
                for (int e = 0; e <= 4; e++) {
                    double x = lo + (hi - lo) * e / 4.0;
                    double line = t0 - b.inertia_kgm2 * (x - al);
                    double tol = 1e-9 * (fabs(t0) + b.inertia_kgm2 * fabs(x - al) + 1.0);
                    assert_near(drv_crank_torque(&ref.train, w, x, tm), line, tol);
                }
                const double end[2] = {b.al_lo_rad_s2, b.al_hi_rad_s2};
                for (int e = 0; e < 2; e++) {
                    if (!isfinite(end[e]))
                        continue;
                    double past = end[e] + (e ? 1.0 : -1.0) * 1e-6 * (1.0 + fabs(end[e]));
                    drv_branch_t b2;
                    (void)drv_prep_crank_torque(&d, w, past, tm, &b2);
                    assert_true(fabs(b2.inertia_kgm2 - b.inertia_kgm2) > 1e-3 * b.inertia_kgm2);
                    ends++;
                }
            }
    print_message("%d finite range ends checked\n", ends);
    assert_true(ends >= 10);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_drv_total_ratio_and_efficiency),
        cmocka_unit_test(test_drv_reference_reflected_inertias),
        cmocka_unit_test(test_drv_max_strokes_per_minute),
        cmocka_unit_test(test_drv_rated_force_point_at_7_mm),
        cmocka_unit_test(test_drv_efficiency_follows_power_flow),
        cmocka_unit_test(test_drv_motor_torque_inertia_and_round_trip),
        cmocka_unit_test(test_drv_branch_is_linear_over_its_range_and_ends_where_the_flow_turns),
    };
    return cmocka_run_group_tests(tests, load_ref, NULL);
}
