/* Kinematics, Eq. (1)-(4): derivatives against numerical differentiation on a dense grid
 * (dead centres included), inverse kinematics round trip, finite transforms at TDC/BDC. */
#include "press_test.h"

#include "press/kin.h"

static const kin_params_t ref = {.r_m = 0.100, .l_m = 0.700};

/* The grid: 20,001 points over one revolution plus points within 1e-6 rad of both dead
 * centres. */
static double grid_point(int i, int n)
{
    return -M_PI + 2.0 * M_PI * (double)i / (double)(n - 1);
}

static const double near_dc[] = {0.0,   1e-6,        -1e-6,        5e-7,        -5e-7,       M_PI,
                                 -M_PI, M_PI - 1e-6, -M_PI + 1e-6, M_PI + 1e-6, -M_PI - 1e-6};

/* Central differences with h = 1e-5 rad: truncation h^2/6 |f'''| <= 1e-10 * 0.12 m and rounding
 * about eps * 0.8 m / h = 2e-11 m, so 1e-8 (m/rad, m/rad^2, ...) leaves two orders of margin. */
#define H   1e-5
#define TOL 1e-8

static void check_derivatives_at(double th)
{
    double d1 = (kin_s(&ref, th + H) - kin_s(&ref, th - H)) / (2 * H);
    double d2 = (kin_ds(&ref, th + H) - kin_ds(&ref, th - H)) / (2 * H);
    double d3 = (kin_d2s(&ref, th + H) - kin_d2s(&ref, th - H)) / (2 * H);
    assert_near(kin_ds(&ref, th), d1, TOL);
    assert_near(kin_d2s(&ref, th), d2, TOL);
    assert_near(kin_d3s(&ref, th), d3, TOL);
}

static void test_kin_derivatives_match_numerical_on_dense_grid(void **state)
{
    (void)state;
    const int n = 20001;
    for (int i = 0; i < n; i++)
        check_derivatives_at(grid_point(i, n));
}

static void test_kin_derivatives_match_numerical_near_dead_centres(void **state)
{
    (void)state;
    for (size_t i = 0; i < sizeof near_dc / sizeof near_dc[0]; i++)
        check_derivatives_at(near_dc[i]);
}

static void test_kin_dead_centres_positions_and_factor(void **state)
{
    (void)state;
    assert_near(kin_s(&ref, 0.0), 0.0, 1e-15);
    assert_near(kin_s(&ref, M_PI), 0.2, 1e-15);
    assert_near(kin_s(&ref, -M_PI), 0.2, 1e-15);
    /* Near BDC ds/dtheta ~ r theta (1 + r/l), not (1 - r/l) (reference notes). */
    double th = 1e-4;
    assert_near(kin_ds(&ref, th) / th, 0.1 * (1.0 + 1.0 / 7.0), 1e-8);
    /* Near TDC the factor is (1 - r/l). */
    assert_near(kin_ds(&ref, M_PI - th) / th, 0.1 * (1.0 - 1.0 / 7.0), 1e-8);
}

/* Inverse kinematics round trip: s -> theta -> s to 1e-9 m on both branches, dead centres
 * included; the branch puts theta on the right side. */
static void test_kin_inverse_round_trip_both_branches(void **state)
{
    (void)state;
    const int n = 4001;
    for (int i = 0; i < n; i++) {
        double s = 0.2 * (double)i / (double)(n - 1);
        for (int b = -1; b <= 1; b += 2) {
            double th = 99.0;
            assert_int_equal(kin_theta_from_s(&ref, s, b, &th), KIN_OK);
            assert_true(b < 0 ? (th <= 0.0 && th >= -M_PI) : (th >= 0.0 && th <= M_PI));
            assert_near(kin_s(&ref, th), s, 1e-9);
        }
    }
    static const double tiny[] = {1e-12, 1e-9, 1e-6, 0.2 - 1e-12, 0.2 - 1e-9, 0.2 - 1e-6};
    for (size_t i = 0; i < sizeof tiny / sizeof tiny[0]; i++) {
        double th;
        assert_int_equal(kin_theta_from_s(&ref, tiny[i], -1, &th), KIN_OK);
        assert_near(kin_s(&ref, th), tiny[i], 1e-9);
    }
}

static void test_kin_inverse_rejects_heights_outside_stroke(void **state)
{
    (void)state;
    double th;
    assert_int_equal(kin_theta_from_s(&ref, -1e-6, -1, &th), KIN_E_RANGE);
    assert_int_equal(kin_theta_from_s(&ref, 0.2 + 1e-6, 1, &th), KIN_E_RANGE);
    assert_int_equal(kin_theta_from_s(&ref, NAN, 1, &th), KIN_E_RANGE);
}

/* The crank-to-ram transform is finite at TDC and BDC for any finite crank motion, and agrees
 * with differentiating s(theta(t)) numerically. */
static void test_kin_ram_from_crank_finite_at_dead_centres_and_consistent(void **state)
{
    (void)state;
    const double w = 3.0, al = -20.0, jk = 150.0;
    for (size_t i = 0; i < sizeof near_dc / sizeof near_dc[0]; i++) {
        double th0 = near_dc[i];
        double s, v, a, j;
        kin_ram_from_crank(&ref, th0, w, al, jk, &s, &v, &a, &j);
        assert_true(isfinite(s) && isfinite(v) && isfinite(a) && isfinite(j));
        /* theta(t) = th0 + w t + al t^2/2 + jk t^3/6; differentiate s(theta(t)) at t = 0. */
        const double h = 1e-4;
        double sp[5];
        for (int k = -2; k <= 2; k++) {
            double t = k * h;
            sp[k + 2] = kin_s(&ref, th0 + w * t + al * t * t / 2 + jk * t * t * t / 6);
        }
        double vn = (sp[3] - sp[1]) / (2 * h);
        double an = (sp[3] - 2 * sp[2] + sp[1]) / (h * h);
        double jn = (sp[4] - 2 * sp[3] + 2 * sp[1] - sp[0]) / (2 * h * h * h);
        /* Tolerances from the difference formulas' truncation, h^2/6 times the next
         * derivative (|ds/dt^3| ~ 21 m/s^3 here gives 3.4e-8 m/s for v), and rounding
         * (eps * 0.2 m / h^k: 1e-5 for a, 0.1 for j). */
        assert_near(v, vn, 1e-7);
        assert_near(a, an, 1e-4);
        assert_near(j, jn, 0.5);
    }
}

static void test_kin_crank_from_ram_refused_at_dead_centres(void **state)
{
    (void)state;
    double w = 42.0, al = 42.0;
    assert_int_equal(kin_crank_from_ram(&ref, 0.0, 0.0, 0.0, &w, &al), KIN_E_DEAD_CENTRE);
    assert_int_equal(kin_crank_from_ram(&ref, M_PI, 0.0, 0.0, &w, &al), KIN_E_DEAD_CENTRE);
    assert_near(w, 42.0, 0.0);
    /* Away from them it inverts kin_ram_from_crank (Eq. 3-4). */
    double th = -1.0, v, a;
    kin_ram_from_crank(&ref, th, 2.5, -7.0, 0.0, NULL, &v, &a, NULL);
    assert_int_equal(kin_crank_from_ram(&ref, th, v, a, &w, &al), KIN_OK);
    assert_near(w, 2.5, 1e-12);
    assert_near(al, -7.0, 1e-10);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_kin_derivatives_match_numerical_on_dense_grid),
        cmocka_unit_test(test_kin_derivatives_match_numerical_near_dead_centres),
        cmocka_unit_test(test_kin_dead_centres_positions_and_factor),
        cmocka_unit_test(test_kin_inverse_round_trip_both_branches),
        cmocka_unit_test(test_kin_inverse_rejects_heights_outside_stroke),
        cmocka_unit_test(test_kin_ram_from_crank_finite_at_dead_centres_and_consistent),
        cmocka_unit_test(test_kin_crank_from_ram_refused_at_dead_centres),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
