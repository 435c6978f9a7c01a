/* VDI 2143 motion laws (law.h): characteristic values against the anchors table in
 * ../shared/notes/motion-control-anchors.md, rest-to-rest end conditions, derivatives against
 * numerical differentiation, continuity of the piecewise laws at their break points, names. */
#include "press_test.h"

#include "press/law.h"

typedef struct anchor {
    law_kind_t law;
    double cv, ca, cj;
} anchor_t;

/* The anchors table (motion-control-anchors.md), values as printed there. */
static const anchor_t anchors[] = {
    {LAW_CYCLOIDAL, 2.000, 6.283, 39.48},          {LAW_MODIFIED_SINE, 1.760, 5.528, 69.47},
    {LAW_MODIFIED_TRAPEZOID, 2.000, 4.888, 61.43}, {LAW_POLY_345, 1.875, 5.774, 60.0},
    {LAW_POLY_4567, 2.188, 7.513, 52.5},
};
#define N_ANCHORS (sizeof anchors / sizeof anchors[0])

/* The table prints four significant figures, so a correct law lies within half a unit of the
 * last printed digit: 0.0005 for Cv and Ca (printed to 3 decimals), 0.005 for Cj (2 decimals,
 * one decimal for 60.0 and 52.5, where the exact values are 60 and 52.5). Poly 4-5-6-7's exact
 * Cv = 35/16 = 2.1875 is printed 2.188, exactly half a unit off, hence the 1 % allowance on top. */
static void test_law_characteristics_match_vdi2143_table(void **state)
{
    (void)state;
    for (size_t i = 0; i < N_ANCHORS; i++) {
        double cv, ca, cj;
        law_characteristics(anchors[i].law, &cv, &ca, &cj);
        print_message("%-20s Cv %.4f Ca %.4f Cj %.3f\n", law_name(anchors[i].law), cv, ca, cj);
        assert_near(cv, anchors[i].cv, 0.000505);
        assert_near(ca, anchors[i].ca, 0.000505);
        assert_near(cj, anchors[i].cj, 0.00505);
    }
}

/* Rest-to-rest: f(0) = 0, f(1) = 1, zero speed and acceleration at both ends, to rounding
 * (1e-12: the laws are sums of terms of order 1..100, so rounding is about 1e-14). */
static void test_law_rest_to_rest_laws_start_and_end_at_rest(void **state)
{
    (void)state;
    for (size_t i = 0; i < N_ANCHORS; i++) {
        law_value_t a = law_eval(anchors[i].law, 0.0), b = law_eval(anchors[i].law, 1.0);
        assert_near(a.f, 0.0, 1e-12);
        assert_near(b.f, 1.0, 1e-12);
        assert_near(a.f1, 0.0, 1e-12);
        assert_near(b.f1, 0.0, 1e-12);
        assert_near(a.f2, 0.0, 1e-12);
        assert_near(b.f2, 0.0, 1e-12);
    }
}

/* Central differences with h = 1e-6: truncation h^2/6 |f''''| <= 1e-12 * 2000 / 6 and rounding
 * about 1e-16 * |f| / h <= 1e-8 (for f''' from f'', |f''| <= 8), so 1e-6 has margin. The grid
 * avoids the break points of the piecewise laws (k/8), where f''' may jump. */
static void test_law_derivatives_match_numerical(void **state)
{
    (void)state;
    const double h = 1e-6;
    for (int k = 0; k < LAW_COUNT; k++) {
        for (int i = 1; i < 1000; i++) {
            double u = (i + 0.37) / 1001.0;
            law_value_t p = law_eval((law_kind_t)k, u + h), m = law_eval((law_kind_t)k, u - h);
            law_value_t c = law_eval((law_kind_t)k, u);
            assert_near(c.f1, (p.f - m.f) / (2 * h), 1e-6);
            assert_near(c.f2, (p.f1 - m.f1) / (2 * h), 1e-6);
            assert_near(c.f3, (p.f2 - m.f2) / (2 * h), 1e-5);
        }
    }
}

/* Position, speed and acceleration are continuous at the break points of the piecewise laws
 * (1/8, 3/8, 1/2, 5/8, 7/8): across +-1e-9 they may change by at most |next derivative| * 1e-9,
 * which is below 1e-6 for every law here. */
static void test_law_piecewise_laws_are_continuous_at_break_points(void **state)
{
    (void)state;
    const double br[] = {0.125, 0.375, 0.5, 0.625, 0.875};
    const law_kind_t laws[] = {LAW_MODIFIED_SINE, LAW_MODIFIED_TRAPEZOID};
    for (size_t l = 0; l < 2; l++) {
        for (size_t i = 0; i < sizeof br / sizeof br[0]; i++) {
            law_value_t a = law_eval(laws[l], br[i] - 1e-9), b = law_eval(laws[l], br[i] + 1e-9);
            assert_near(a.f, b.f, 1e-6);
            assert_near(a.f1, b.f1, 1e-6);
            assert_near(a.f2, b.f2, 1e-6);
        }
    }
}

static void test_law_dwell_and_constant_velocity(void **state)
{
    (void)state;
    for (int i = 0; i <= 10; i++) {
        double u = i / 10.0;
        law_value_t d = law_eval(LAW_DWELL, u), c = law_eval(LAW_CONST_VELOCITY, u);
        assert_near(d.f, 0.0, 0.0);
        assert_near(d.f1, 0.0, 0.0);
        assert_near(c.f, u, 1e-15);
        assert_near(c.f1, 1.0, 0.0);
        assert_near(c.f2, 0.0, 0.0);
    }
}

static void test_law_names_round_trip_and_unknown_is_refused(void **state)
{
    (void)state;
    for (int k = 0; k < LAW_COUNT; k++)
        assert_int_equal(law_from_name(law_name((law_kind_t)k)), k);
    assert_int_equal(law_from_name("sine"), -1);
    assert_int_equal(law_from_name(""), -1);
    assert_int_equal(law_from_name(NULL), -1);
    assert_string_equal(law_name(LAW_POLY_345), "poly345");
}

/* Outside [0, 1] the law holds its end values (clamped), never extrapolates. */
static void test_law_clamps_outside_unit_interval(void **state)
{
    (void)state;
    law_value_t a = law_eval(LAW_CYCLOIDAL, -0.5), b = law_eval(LAW_CYCLOIDAL, 1.5);
    assert_near(a.f, 0.0, 1e-15);
    assert_near(b.f, 1.0, 1e-15);
    law_value_t n = law_eval(LAW_POLY_345, NAN);
    assert_near(n.f, 0.0, 0.0);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_law_characteristics_match_vdi2143_table),
        cmocka_unit_test(test_law_rest_to_rest_laws_start_and_end_at_rest),
        cmocka_unit_test(test_law_derivatives_match_numerical),
        cmocka_unit_test(test_law_piecewise_laws_are_continuous_at_break_points),
        cmocka_unit_test(test_law_dwell_and_constant_velocity),
        cmocka_unit_test(test_law_names_round_trip_and_unknown_is_refused),
        cmocka_unit_test(test_law_clamps_outside_unit_interval),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
