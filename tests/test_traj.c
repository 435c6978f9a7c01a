/* traj: jerk-limited moves and stops. Every plan is sampled densely and checked against its
 * limits, for continuity of position, speed and acceleration, and for where it ends. */
#include "press_test.h"

#include "press/traj.h"

/* The runtime's homing limits (config/press-50t.ini [runtime]) and a fast set. */
static const traj_limits_t home = {.v_max = 1.0, .a_max = 4.0, .j_max = 40.0};
static const traj_limits_t fast = {.v_max = 7.0, .a_max = 60.0, .j_max = 2000.0};

/* Samples the plan every 10 us: the limits hold to 1e-9 relative (they are met exactly by
 * construction, rounding only), and consecutive samples differ by at most what the limits allow
 * over 10 us plus rounding, which is what continuity means for a sampled signal. */
static void check_plan(const traj_t *tr, const traj_limits_t *l)
{
    const double h = 1e-5;
    traj_point_t prev, q;
    traj_eval(tr, 0.0, &prev);
    for (double t = h; t <= tr->duration_s + 2 * h; t += h) {
        traj_eval(tr, t, &q);
        assert_true(fabs(q.v) <= l->v_max * (1 + 1e-9) + 1e-12);
        assert_true(fabs(q.a) <= l->a_max * (1 + 1e-9) + 1e-12);
        assert_true(fabs(q.j) <= l->j_max * (1 + 1e-9));
        assert_true(fabs(q.p - prev.p) <= l->v_max * h * 1.0001 + 1e-12);
        assert_true(fabs(q.v - prev.v) <= l->a_max * h * 1.0001 + 1e-12);
        assert_true(fabs(q.a - prev.a) <= l->j_max * h * 1.0001 + 1e-12);
        prev = q;
    }
}

typedef struct move_case {
    double from, to;
    const traj_limits_t *lim;
    double expect_duration_s; /* 0: do not check */
} move_case_t;

/* Durations by hand: long moves reach v_max and a_max: T = D / v + v / a + a / j. The 2 rad home
 * move: 2/1 + 1/4 + 4/40 = 2.35 s. A 0.1 rad move reaches a_max but not v_max: v solves
 * D = v (a/j + v/a), v = 0.46332 rad/s, T = 2 (a/j + v/a) = 0.43166 s. A 0.01 rad move reaches
 * neither: v = (D sqrt(j) / 2)^(2/3) = 0.1 rad/s, T = 4 sqrt(v / j) = 0.2 s. */
static const move_case_t moves[] = {
    {0.0, 2.0, &home, 2.35},    {-M_PI, M_PI, &home, 2.0 * M_PI + 0.25 + 0.1},
    {1.0, 0.9, &home, 0.43166}, {0.0, 0.01, &home, 0.2},
    {0.0, 1e-6, &home, 0.0},    {5.0, -3.0, &fast, 8.0 / 7.0 + 7.0 / 60.0 + 60.0 / 2000.0},
    {0.0, 0.3, &fast, 0.0},     {2.0, 2.0, &home, 0.0},
};

static void test_traj_move_reaches_target_within_limits(void **state)
{
    (void)state;
    for (size_t i = 0; i < sizeof moves / sizeof moves[0]; i++) {
        const move_case_t *c = &moves[i];
        traj_t tr;
        assert_int_equal(traj_plan_move(&tr, c->from, c->to, c->lim), TRAJ_OK);
        check_plan(&tr, c->lim);
        traj_point_t q;
        traj_eval(&tr, tr.duration_s + 1.0, &q);
        assert_near(q.p, c->to, 1e-12);
        assert_near(q.v, 0.0, 0.0);
        /* Just before the end the plan is within rounding of the target (1e-9 rad). */
        traj_eval(&tr, tr.duration_s * (1 - 1e-12), &q);
        assert_near(q.p, c->to, 1e-9);
        if (c->expect_duration_s > 0)
            assert_near(tr.duration_s, c->expect_duration_s, 1e-4);
    }
}

static void test_traj_move_is_symmetric_and_passes_midpoint_at_half_time(void **state)
{
    (void)state;
    traj_t tr;
    assert_int_equal(traj_plan_move(&tr, 0.0, 3.0, &home), TRAJ_OK);
    traj_point_t q;
    traj_eval(&tr, tr.duration_s / 2, &q);
    assert_near(q.p, 1.5, 1e-9);
    assert_near(q.v, home.v_max, 1e-9);
}

typedef struct stop_case {
    double v0, a0;
    const traj_limits_t *lim;
} stop_case_t;

static const stop_case_t stops[] = {
    {1.0, 0.0, &home},  {-1.0, 0.0, &home}, {1.0, 4.0, &home},    {0.5, -2.0, &home},
    {0.05, 0.0, &home}, {7.0, 30.0, &fast}, {-6.0, -60.0, &fast}, {0.0, 0.0, &home},
};

static void test_traj_stop_comes_to_rest_within_limits(void **state)
{
    (void)state;
    for (size_t i = 0; i < sizeof stops / sizeof stops[0]; i++) {
        const stop_case_t *c = &stops[i];
        traj_t tr;
        assert_int_equal(traj_plan_stop(&tr, 1.0, c->v0, c->a0, c->lim), TRAJ_OK);
        traj_limits_t l = *c->lim;
        l.v_max = fabs(c->v0) + c->a0 * c->a0 / (2 * l.j_max) + 1e-12; /* speed only falls */
        check_plan(&tr, &l);
        traj_point_t q;
        traj_eval(&tr, tr.duration_s, &q);
        assert_near(q.v, 0.0, 1e-12);
        assert_near(q.a, 0.0, 1e-12);
        /* It never reverses: the position moves only in the direction of the initial speed. */
        double dir = c->v0 != 0 ? c->v0 : c->a0;
        assert_true((q.p - 1.0) * dir >= -1e-12);
    }
}

static void test_traj_stop_from_cruise_takes_the_shortest_time(void **state)
{
    (void)state;
    /* From 1 rad/s with a = 0: ramp to -4 in 0.1 s, hold 0.15 s, release in 0.1 s (1 = 0.2 +
     * 4 T2 + 0.2 gives T2 = 0.15 s): 0.35 s and 0.175 rad (symmetric, mean speed 0.5 rad/s). */
    traj_t tr;
    assert_int_equal(traj_plan_stop(&tr, 0.0, 1.0, 0.0, &home), TRAJ_OK);
    assert_near(tr.duration_s, 0.35, 1e-12);
    assert_near(traj_end(&tr), 0.175, 1e-12);
}

static void test_traj_rejects_bad_limits_and_inputs(void **state)
{
    (void)state;
    traj_t tr;
    traj_limits_t bad = home;
    bad.j_max = 0.0;
    assert_int_equal(traj_plan_move(&tr, 0, 1, &bad), TRAJ_E_LIMITS);
    bad = home;
    bad.v_max = NAN;
    assert_int_equal(traj_plan_stop(&tr, 0, 1, 0, &bad), TRAJ_E_LIMITS);
    assert_int_equal(traj_plan_move(&tr, 0, INFINITY, &home), TRAJ_E_INPUT);
    assert_int_equal(traj_plan_stop(&tr, NAN, 1, 0, &home), TRAJ_E_INPUT);
    assert_non_null(traj_strerror(TRAJ_E_INPUT));
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_traj_move_reaches_target_within_limits),
        cmocka_unit_test(test_traj_move_is_symmetric_and_passes_midpoint_at_half_time),
        cmocka_unit_test(test_traj_stop_comes_to_rest_within_limits),
        cmocka_unit_test(test_traj_stop_from_cruise_takes_the_shortest_time),
        cmocka_unit_test(test_traj_rejects_bad_limits_and_inputs),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
