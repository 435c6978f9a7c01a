/* fbloop: the full closed loop on the ram scale, and bdc: the stroke-to-stroke BDC offset.
 * The load side's measurement against the kinematics away from the dead centres, the blend to
 * the motor side through BDC (no jump, never a division by ~0), the modes and the bound; in the
 * cycle against the realistic plant the correction sent through BDC moves smoothly; the BDC
 * offset's update rule, bound and window. */
#include "press_test.h"

#include "press/kin.h"
#include "runtime/bdc.h"
#include "runtime/fbloop.h"
#include "test_runtime_sim.h"

static cfg_press_t cfg;

static int setup(void **state)
{
    (void)state;
    sim_load_cfg(&cfg);
    return 0;
}

static void test_fbloop_measures_the_ram_against_the_kinematics(void **state)
{
    (void)state;
    fbloop_t f;
    fbloop_init(&f, &cfg, 0.001);
    assert_int_equal(f.mode, FB_DUAL); /* the reference press's default */
    /* 90 deg before BDC: the ram 8 um above its command (e_s = ds delta with the crank delta
     * behind), the drive on its target: the measurement is delta, within the blend's 1 %
     * (ds0^2 / ds^2 = 1e-4 / 1e-2). */
    double th = -M_PI / 2, ds = kin_ds(&cfg.mech.kin, th), delta = 1e-4;
    assert_near(fbloop_measure(&f, th, 0.0, ds * delta, 0.0), delta, 0.015 * delta);
    /* What the drive's own following error explains is not corrected twice: a ram error that is
     * the drive's lag (e_s = ds e_d) measures the correction already sent. */
    assert_near(fbloop_measure(&f, th, 2e-4, ds * delta, delta), 2e-4, 0.015 * 2e-4);
    /* dual: a first-order low pass of T / (tau + T) per cycle; the bound. */
    double beta = 0.001 / (cfg.control.dual_time_constant_s + 0.001);
    assert_near(fbloop_next(&f, 0.0, 1e-3), beta * 1e-3, 1e-15);
    assert_near(fbloop_next(&f, 0.0, 1.0), FB_MAX_RAD, 0.0);
    assert_near(fbloop_next(&f, 0.0, -1.0), -FB_MAX_RAD, 0.0);
    /* ram: the measurement itself; motor: nothing. */
    cfg_press_t c2 = cfg;
    c2.control.feedback = CFG_FEEDBACK_RAM;
    fbloop_init(&f, &c2, 0.001);
    assert_near(fbloop_next(&f, 0.0, 1e-3), 1e-3, 0.0);
    c2.control.feedback = CFG_FEEDBACK_MOTOR;
    fbloop_init(&f, &c2, 0.001);
    assert_near(fbloop_next(&f, 3e-4, 1e-3), 0.0, 0.0);
    assert_string_equal(fb_mode_name(FB_DUAL), "dual");
}

static void test_fbloop_dead_centre_blend_has_no_jump(void **state)
{
    (void)state;
    fbloop_t f;
    fbloop_init(&f, &cfg, 0.001);
    /* Through BDC (theta = 0) in steps of 1 urad with a ram error of 50 um, a drive error of
     * 100 urad and 1 mrad of correction sent: the measurement is finite everywhere, 0 at BDC (the
     * motor side with the compliance model alone), and changes per step by at most its slope at
     * BDC, e_s / ds0^2 x d(ds/dtheta)/dtheta x step = 50e-6 / 1e-4 x 0.114 x 1e-6 = 5.7e-8 rad
     * (the weight's own slope adds 0.65 / ds0 x 0.114 x 0.9e-3 x 1e-6 = 6.7e-9): bounded at
     * 1e-7 per step. The load side's inverse e_s / ds alone would jump from -440 to +440 rad
     * across the step at BDC. */
    const double e_s = 50e-6, e_d = 100e-6, c_ref = 1e-3;
    double prev = fbloop_measure(&f, -0.3, c_ref, e_s, e_d), worst = 0.0, peak = fabs(prev);
    for (double th = -0.3 + 1e-6; th < 0.3; th += 1e-6) {
        double m = fbloop_measure(&f, th, c_ref, e_s, e_d);
        assert_true(isfinite(m));
        worst = fmax(worst, fabs(m - prev));
        peak = fmax(peak, fabs(m));
        prev = m;
    }
    print_message("through BDC: largest step %.3g rad per 1e-6 rad, largest measurement %.4g rad\n",
                  worst, peak);
    assert_true(worst < 1e-7);
    assert_near(fbloop_measure(&f, 0.0, c_ref, e_s, e_d), 0.0, 1e-12);
    assert_near(fbloop_weight(&f, 0.0), 0.0, 1e-12);
    assert_near(fbloop_weight(&f, -M_PI / 2), 1.0, 0.011);
}

typedef struct watch {
    double prev, worst_step, worst_bdc, prev_th;
    int have;
} watch_t;

static void on_rec(void *ctx, const rt_record_t *r, const plant_truth_t *t)
{
    (void)t;
    watch_t *w = ctx;
    if (r->axis_state != PLC_SYNCHRONIZED_MOTION) {
        w->have = 0;
        return;
    }
    double c = r->fb_correction_rad;
    if (w->have) {
        w->worst_step = fmax(w->worst_step, fabs(c - w->prev));
        /* Within 0.05 rad of BDC (ds/dtheta < 6 mm/rad, 0.14 mm of ram height). */
        double th = remainder(r->crank_angle_cmd_rad, 2 * M_PI);
        if (fabs(th) < 0.05)
            w->worst_bdc = fmax(w->worst_bdc, fabs(c - w->prev));
    }
    w->prev = c;
    w->have = 1;
}

static void test_fbloop_in_the_cycle_passes_bdc_smoothly(void **state)
{
    (void)state;
    sim_t *s = calloc(1, sizeof *s);
    sim_init_plant(s, &cfg, -M_PI, 0, 0, "soft-motion.json");
    rt_post_profile(&s->rt, sim_profile(&cfg, "soft-motion.json"));
    sim_power_and_home(s);
    watch_t w = {0};
    s->on_record = on_rec;
    s->ctx = &w;
    assert_int_equal(sim_cmd(s, PLC_CMD_START, 2, 0), PLC_ACCEPTED);
    assert_true(sim_until_state(s, PLC_SYNCHRONIZED_MOTION, 5000) > 0);
    assert_true(sim_until_state(s, PLC_STANDSTILL, 3 * 3000) > 0);
    assert_int_equal(s->last.alarms, 0);
    print_message("dual loop, 2 soft-motion strokes: the correction's largest change per cycle "
                  "%.3g rad, %.3g rad within 0.05 rad of BDC\n",
                  w.worst_step, w.worst_bdc);
    /* Measured 3.8e-5 rad per cycle at most, 2.0e-6 near BDC: bounded at 1e-4 and 1e-5 rad (a
     * jump of the load side's 1 / ds would be the bound's 5e-3). */
    assert_true(w.worst_step < 1e-4);
    assert_true(w.worst_bdc < 1e-5);
    sim_fini(s);
    free(s);
}

static void test_bdc_offset_learns_the_error_at_the_lowest_point_bounded(void **state)
{
    (void)state;
    bdc_t b;
    bdc_init(&b, &cfg);
    assert_true(b.on);
    /* A stroke: the command down to 0 and up, the scale 20 um above it at the lowest point. */
    for (int k = 0; k < 3; k++) {
        bdc_stroke_begin(&b);
        for (int i = 0; i <= 200; i++) {
            double s = abs(i - 100) * 1e-4;
            bdc_sample(&b, s, s + 20e-6);
        }
        bdc_stroke_end(&b, 1);
    }
    /* o <- o + gain e with e = -20 um each stroke (the error does not change: the sampled scale
     * is synthetic), bounded at bdc_offset_max_m. */
    double g = cfg.control.bdc_gain, max = cfg.control.bdc_offset_max_m;
    assert_near(b.next_m, fmax(-3 * g * 20e-6, -max), 1e-12);
    bdc_stroke_begin(&b);
    assert_near(b.offset_m, b.next_m, 0.0);
    /* The window: the whole offset at the lowest point, half at 1 mm above, none from 2 mm. */
    assert_near(bdc_height(&b, 0.0), b.offset_m, 1e-15);
    assert_near(bdc_height(&b, 0.001), 0.5 * b.offset_m, 1e-12);
    assert_near(bdc_height(&b, BDC_WINDOW_M), 0.0, 1e-15);
    /* A stroke cut short changes nothing; a reset forgets. */
    double keep = b.next_m;
    bdc_sample(&b, 0.0, 1.0);
    bdc_stroke_end(&b, 0);
    assert_near(b.next_m, keep, 0.0);
    bdc_reset(&b);
    bdc_stroke_begin(&b);
    assert_near(bdc_height(&b, 0.0), 0.0, 0.0);
    /* Off: no offset. */
    cfg_press_t off = cfg;
    off.control.bdc_comp = 0;
    bdc_init(&b, &off);
    bdc_stroke_begin(&b);
    bdc_sample(&b, 0.0, 20e-6);
    bdc_stroke_end(&b, 1);
    bdc_stroke_begin(&b);
    assert_near(bdc_height(&b, 0.0), 0.0, 0.0);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_fbloop_measures_the_ram_against_the_kinematics),
        cmocka_unit_test(test_fbloop_dead_centre_blend_has_no_jump),
        cmocka_unit_test(test_fbloop_in_the_cycle_passes_bdc_smoothly),
        cmocka_unit_test(test_bdc_offset_learns_the_error_at_the_lowest_point_bounded),
    };
    return cmocka_run_group_tests(tests, setup, NULL);
}
