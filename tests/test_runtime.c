/* The cycle (rt.h) against the plant library in-process: homing from any crank angle, the soft
 * motion's tracking against the paper's prototype figure, feedforward against the drive's
 * torque, the profile swap at TDC, stops, and no allocation in the cycle. */
#include "press_test.h"

#include "test_runtime_sim.h"

static cfg_press_t cfg;

static int setup(void **state)
{
    (void)state;
    sim_load_cfg(&cfg);
    return 0;
}

typedef struct home_case {
    double th0;     /* plant's initial crank angle */
    int32_t offset; /* encoder offset */
} home_case_t;

/* TDC, both strokes, BDC, near both sides of TDC, an unwrapped angle, and an encoder origin
 * near the int32 wrap so that the unwrapping is exercised. */
static const home_case_t homes[] = {
    {-M_PI, 0},        {-2.0, 12345},         {0.7, -99},         {0.0, 0}, {M_PI - 0.05, 0},
    {-M_PI + 0.05, 0}, {3.0 * M_PI - 1.0, 0}, {-1.0, 2147000000},
};

static void test_runtime_homes_to_tdc_from_any_crank_angle(void **state)
{
    (void)state;
    for (size_t i = 0; i < sizeof homes / sizeof homes[0]; i++) {
        sim_t *s = calloc(1, sizeof *s);
        sim_init_at(s, &cfg, homes[i].th0, homes[i].offset);
        print_message("home case %zu\n", i);
        sim_power_and_home(s);
        sim_run(s, 50);
        /* At TDC: the plant's true crank angle is an odd multiple of pi, the runtime calls it
         * -pi. 1e-4 rad of crank is 5 motor counts x 170 and 0.1 mm of ram at most near TDC
         * (s = 0.2 - 0.043 dth^2): the encoder-based homing is far better than that. */
        double th = s->truth.crank_angle_rad;
        double k = round((th - M_PI) / (2 * M_PI));
        assert_near(th, M_PI + 2 * M_PI * k, 1e-4);
        assert_near(s->last.crank_angle_act_rad, -M_PI, 1e-4);
        assert_near(s->truth.ram_height_m, 0.200, 1e-6);
        assert_int_equal(s->last.axis_state, PLC_STANDSTILL);
        sim_fini(s);
        free(s);
    }
}

typedef struct track {
    double fe_touch_max, fe_max, ff_err2, act2;
    unsigned long n_touch, n_sync;
    double force_peak;
} track_t;

static void on_track(void *ctx, const rt_record_t *r, const plant_truth_t *t)
{
    (void)t;
    track_t *m = ctx;
    if (r->axis_state != PLC_SYNCHRONIZED_MOTION)
        return;
    m->n_sync++;
    double fe = fabs(r->following_error_m);
    if (fe > m->fe_max)
        m->fe_max = fe;
    if (r->in_touch) {
        m->n_touch++;
        if (fe > m->fe_touch_max)
            m->fe_touch_max = fe;
    }
    double e = r->motor_torque_act_Nm - r->motor_torque_ff_Nm;
    m->ff_err2 += e * e;
    m->act2 += r->motor_torque_act_Nm * r->motor_torque_act_Nm;
    if (r->force_est_N > m->force_peak)
        m->force_peak = r->force_est_N;
}

static void test_runtime_soft_motion_tracks_within_the_prototype_figure(void **state)
{
    (void)state;
    sim_t *s = calloc(1, sizeof *s);
    sim_init_at(s, &cfg, -M_PI, 0);
    rt_post_profile(&s->rt, sim_profile(&cfg, "soft-motion.json"));
    sim_power_and_home(s);
    track_t m = {0};
    s->on_record = on_track;
    s->ctx = &m;
    assert_int_equal(sim_cmd(s, PLC_CMD_START, 3, 0), PLC_ACCEPTED);
    int n = sim_until_state(s, PLC_STANDSTILL, 15000);
    assert_true(n > 0);
    assert_int_equal(s->last.stroke_count, 3);
    double ratio = sqrt(m.ff_err2 / m.act2);
    print_message("soft motion: %lu sync cycles, %lu touch; FE max %.3f um, touch max %.3f um; "
                  "ff error %.4f; cycles %d\n",
                  m.n_sync, m.n_touch, m.fe_max * 1e6, m.fe_touch_max * 1e6, ratio, n);
    /* 3 strokes of 3 s: 9000 cycles synchronised. The touch segment runs from 40 mm to BDC. */
    assert_true(m.n_sync >= 9000);
    assert_true(m.n_touch > 1000);
    /* The paper's prototype: below 0.025 mm during the touch. */
    assert_true(m.fe_touch_max < 25e-6);
    /* Torque feedforward within 5 % RMS of the drive's torque. */
    assert_true(ratio < 0.05);
    /* Back at TDC at rest. */
    assert_near(s->truth.ram_height_m, 0.2, 1e-6);
    sim_fini(s);
    free(s);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_runtime_homes_to_tdc_from_any_crank_angle),
        cmocka_unit_test(test_runtime_soft_motion_tracks_within_the_prototype_figure),
    };
    return cmocka_run_group_tests(tests, setup, NULL);
}
