/* comp: the compliance-aware feedforward. Its terms against the physics (wind-up tau / k at the
 * crank, half the backlash on the torque's sign, the frame stretch F / k_frame over ds/dtheta),
 * off when switched off, and the dead-centre band: through BDC the offset stays bounded and has
 * no jump (never a division by ~0); the slew limit. */
#include "press_test.h"

#include "press/kin.h"
#include "runtime/comp.h"
#include "test_runtime_sim.h"

static cfg_press_t cfg;

static int setup(void **state)
{
    (void)state;
    sim_load_cfg(&cfg);
    return 0;
}

static void test_comp_terms_are_the_windup_the_backlash_and_the_stretch(void **state)
{
    (void)state;
    comp_t c;
    comp_init(&c, &cfg);
    assert_true(c.on && c.k_crank_Nm_rad > 0 && c.backlash_rad > 0 && c.k_frame_N_m > 0);
    /* At 90 deg before BDC (ds/dtheta about -r): the blend takes 1 % of 1 / ds
     * (ds0^2 / ds^2 = 1e-4 / 1e-2): within 1.5 % of the stretch term. */
    double th = -M_PI / 2, tau = 5000.0, F = 200e3;
    double ds = kin_ds(&cfg.mech.kin, th);
    double want = tau / c.k_crank_Nm_rad + 0.5 * c.backlash_rad * tanh(tau / COMP_BACKLASH_TAU_NM) -
                  F / c.k_frame_N_m / ds;
    assert_near(comp_offset(&c, th, tau, F), want, 0.015 * fabs(F / c.k_frame_N_m / ds));
    /* Torque reversal: the backlash term changes sign; no load, no offset. */
    assert_near(comp_offset(&c, th, -1e4, 0.0) + comp_offset(&c, th, 1e4, 0.0), 0.0, 1e-15);
    assert_near(comp_offset(&c, th, 0.0, 0.0), 0.0, 0.0);
    /* Off: nothing. */
    cfg_press_t off = cfg;
    off.control.compliance_ff = 0;
    comp_init(&c, &off);
    assert_near(comp_offset(&c, th, tau, F), 0.0, 0.0);
}

static void test_comp_dead_centre_blend_has_no_jump(void **state)
{
    (void)state;
    comp_t c;
    comp_init(&c, &cfg);
    /* Through BDC (theta = 0) in steps of 1 urad under 490 kN and 8 kNm: the offset never
     * exceeds its bound and changes per step by at most the stretch term's slope at BDC,
     * F / k_frame / ds0^2 x d(ds/dtheta)/dtheta x step = 490e3 / 3.27e9 / 1e-4 x 0.114 x 1e-6,
     * 0.17 urad: bounded at 1 urad per urad step, i.e. no jump (a sign flip of 1 / ds at BDC
     * would be a step of 2 x 0.01 rad). */
    double prev = comp_offset(&c, -0.3, 8000.0, 490e3), worst = 0.0, peak = fabs(prev);
    for (double th = -0.3 + 1e-6; th < 0.3; th += 1e-6) {
        double d = comp_offset(&c, th, 8000.0, 490e3);
        assert_true(isfinite(d));
        worst = fmax(worst, fabs(d - prev));
        peak = fmax(peak, fabs(d));
        prev = d;
    }
    print_message("through BDC: largest step %.3g rad per 1e-6 rad, largest offset %.4g rad\n",
                  worst, peak);
    assert_true(worst < 1e-6);
    assert_true(peak <= COMP_MAX_RAD);
    /* The slew limit. */
    assert_near(comp_slew(0.0, 1.0), COMP_SLEW_RAD, 0.0);
    assert_near(comp_slew(0.0, -1.0), -COMP_SLEW_RAD, 0.0);
    assert_near(comp_slew(0.0, 1e-5), 1e-5, 0.0);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_comp_terms_are_the_windup_the_backlash_and_the_stretch),
        cmocka_unit_test(test_comp_dead_centre_blend_has_no_jump),
    };
    return cmocka_run_group_tests(tests, setup, NULL);
}
