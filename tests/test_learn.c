/* learn: the forming force learned from stroke to stroke. The update rule per bin (gain and
 * forgetting), the bound by the capacity limit, off and reset; and in the cycle against the plant
 * library: a plant whose blank needs 1.3 x the profile's force table is learned, the learned
 * force's error against the plant's true force curve falling stroke over stroke (printed). */
#include "press_test.h"

#include <string.h>

#include "runtime/learn.h"
#include "test_runtime_sim.h"

static const cfg_learn_t lcfg = {.enabled = 1, .gain = 0.5, .forgetting = 0.9, .height_max_m = 0.1};

/* Every bin of the down stroke sampled with measured - table = m. */
static void stroke_with(learn_t *l, double m)
{
    for (int i = 0; i < 4000; i++) {
        double h = 0.1 * (i + 0.5) / 4000;
        learn_sample(l, h, -0.1, 100e3 + m, 100e3);
    }
    learn_stroke_end(l, 1);
}

static void test_learn_update_is_gain_and_forgetting(void **state)
{
    (void)state;
    learn_t l;
    learn_init(&l, &lcfg);
    /* D <- 0.9 (D + 0.5 (m - D)): from 0 with m = 10 kN: 4.5, 6.525, 7.43625 kN; fixed point
     * lambda g m / (1 - lambda + lambda g) = 0.45 / 0.55 x 10 kN = 8.1818 kN. */
    const double want[3] = {4500.0, 6525.0, 7436.25};
    for (int k = 0; k < 3; k++) {
        stroke_with(&l, 10e3);
        assert_near(learn_correction(&l, 0.05, -0.1), want[k], 1e-6);
    }
    for (int k = 0; k < 200; k++)
        stroke_with(&l, 10e3);
    assert_near(learn_correction(&l, 0.05, -0.1), 0.45 / 0.55 * 10e3, 1e-3);
    assert_int_equal(l.strokes, 203);
    /* The up stroke learned nothing; above height_max_m nothing applies. */
    assert_near(learn_correction(&l, 0.05, 0.1), 0.0, 0.0);
    assert_near(learn_correction(&l, 0.15, -0.1), 0.0, 0.0);
    /* Bounded: by the limit passed, and at 0. */
    assert_near(learn_force(&l, 0.05, -0.1, 100e3, 105e3), 105e3, 0.0);
    assert_near(learn_force(&l, 0.05, -0.1, 100e3, 1e9), 100e3 + 0.45 / 0.55 * 10e3, 1e-3);
    /* A stroke that did not end well, or while off, changes nothing; off uses the table. */
    double d0 = learn_correction(&l, 0.05, -0.1);
    for (int i = 0; i < 4000; i++)
        learn_sample(&l, 0.1 * (i + 0.5) / 4000, -0.1, 500e3, 100e3);
    learn_stroke_end(&l, 0);
    assert_near(learn_correction(&l, 0.05, -0.1), d0, 0.0);
    learn_set_on(&l, 0);
    stroke_with(&l, 90e3);
    assert_near(learn_correction(&l, 0.05, -0.1), d0, 0.0);
    assert_near(learn_force(&l, 0.05, -0.1, 100e3, 1e9), 100e3, 0.0);
    learn_set_on(&l, 1);
    learn_reset(&l);
    assert_near(learn_correction(&l, 0.05, -0.1), 0.0, 0.0);
    assert_int_equal(l.strokes, 0);
}

typedef struct conv {
    sim_t *s;
    unsigned long stroke;
    double err_rms[16], true_peak;
    int n;
} conv_t;

/* The plant's blank (the profile's force table) at height h, piecewise linear. */
static double blank_force(const plant_config_t *pc, double h)
{
    for (int i = 0; i + 1 < pc->n_force; i++)
        if (h <= pc->force_h_m[i] && h >= pc->force_h_m[i + 1]) {
            double u = (pc->force_h_m[i] - h) / (pc->force_h_m[i] - pc->force_h_m[i + 1]);
            return pc->force_N[i] + u * (pc->force_N[i + 1] - pc->force_N[i]);
        }
    return 0.0;
}

/* At each stroke end: the learned force of the down stroke against the plant's true force curve
 * (the blank the plant presses x force_scale), RMS over 1-39 mm, over the true peak. The table is
 * the profile's (the same curve: the plant presses the profile's blank). */
static void on_rec(void *ctx, const rt_record_t *r, const plant_truth_t *t)
{
    (void)t;
    conv_t *c = ctx;
    if (r->stroke_count == c->stroke || c->n >= 16)
        return;
    c->stroke = r->stroke_count;
    double sq = 0.0, peak = 0.0;
    int n = 0;
    for (double h = 0.001; h <= 0.039; h += 0.0001, n++) {
        double table = cam_force(&c->s->rt.active->cam, h, -0.1);
        double truth = c->s->pc.faults.force_scale * blank_force(&c->s->pc, h);
        double F = learn_force(&c->s->rt.learn, h, -0.1, table, 1e12);
        sq += (F - truth) * (F - truth);
        peak = fmax(peak, truth);
    }
    c->true_peak = peak;
    c->err_rms[c->n++] = sqrt(sq / n) / peak;
}

static void test_learn_converges_on_a_plant_force_that_is_not_the_table(void **state)
{
    (void)state;
    cfg_press_t cfg;
    sim_load_cfg(&cfg);
    sim_t *s = calloc(1, sizeof *s);
    sim_init_plant(s, &cfg, -M_PI, 0, 0, "soft-motion.json");
    s->pc.faults.force_scale = 1.3;
    sim_replant(s);
    /* The profile's table is the config's workpiece (Fig. 2); the blank needs 1.3 x it. */
    rt_post_profile(&s->rt, sim_profile(&cfg, "soft-motion.json"));
    sim_power_and_home(s);
    conv_t c = {.s = s, .stroke = (unsigned long)-1}; /* index 0: before learning */
    s->on_record = on_rec;
    s->ctx = &c;
    assert_int_equal(sim_cmd(s, PLC_CMD_START, 6, 0), PLC_ACCEPTED);
    assert_true(sim_until_state(s, PLC_SYNCHRONIZED_MOTION, 5000) > 0);
    int n = sim_until_state(s, PLC_STANDSTILL, 7 * 3000);
    if (n < 0)
        print_error("not at rest: state %s, alarms 0x%x, strokes %lu\n",
                    plc_state_name(s->last.axis_state), (unsigned)s->last.alarms,
                    s->last.stroke_count);
    for (int i = 0; i < s->n_events; i++)
        if (s->events[i].kind == RT_EV_ALARM && s->events[i].active) {
            char m[256];
            const rt_event_t *e = &s->events[i];
            sup_format_band(m, sizeof m, e->alarm, e->value, e->limit_lo, e->limit, e->height_m);
            print_error("alarm: %s\n", m);
        }
    assert_true(n > 0);
    assert_int_equal(s->last.stroke_count, 6);
    assert_int_equal(s->last.alarms, 0);
    assert_int_equal(c.n, 7);
    print_message("learned force error against the true force (RMS over 1-39 mm / peak %.1f kN)"
                  " after each stroke:\n",
                  c.true_peak * 1e-3);
    for (int k = 0; k < c.n; k++)
        print_message("  %s %d: %.2f %%\n", k ? "after stroke" : "before learning, stroke", k,
                      100.0 * c.err_rms[k]);
    /* Before learning the error is the table's 30 % mismatch (measured 15.7 % of the true peak
     * as RMS over the range); the gain 0.5 halves it per stroke until the estimate's own error
     * and the forgetting's bias (2 % of the mismatch) remain. Each stroke better than the one
     * before, one stroke learned below 60 % of the mismatch, the last below 3 % of the peak. */
    for (int k = 1; k < c.n; k++)
        assert_true(c.err_rms[k] < c.err_rms[k - 1]);
    assert_true(c.err_rms[0] > 0.1);
    assert_true(c.err_rms[1] < 0.6 * c.err_rms[0]);
    assert_true(c.err_rms[c.n - 1] < 0.03);
    sim_fini(s);
    free(s);
}

/* The acceptance's hard case (issue 16): the blank needs 1.3 x the table, every blank scatters
 * +-10 % and the masses and inertias are 10 % off the model, on the realistic plant with the
 * runtime's defaults (dual loop, compliance feedforward), 10 strokes. The learned force against
 * the plant's true force curve (1.3 x the table: the blanks' mean) after each stroke. */
static void test_learn_converges_in_the_hard_case(void **state)
{
    (void)state;
    cfg_press_t cfg;
    sim_load_cfg(&cfg);
    sim_t *s = calloc(1, sizeof *s);
    sim_init_plant(s, &cfg, -M_PI, 0, 0, "soft-motion.json");
    s->pc.faults.force_scale = 1.3;
    s->pc.faults.scatter_pct = 10;
    s->pc.faults.mismatch_pct = 10;
    sim_replant(s);
    rt_post_profile(&s->rt, sim_profile(&cfg, "soft-motion.json"));
    sim_power_and_home(s);
    conv_t c = {.s = s, .stroke = (unsigned long)-1};
    s->on_record = on_rec;
    s->ctx = &c;
    assert_int_equal(sim_cmd(s, PLC_CMD_START, 10, 0), PLC_ACCEPTED);
    assert_true(sim_until_state(s, PLC_SYNCHRONIZED_MOTION, 5000) > 0);
    assert_true(sim_until_state(s, PLC_STANDSTILL, 11 * 3000) > 0);
    assert_int_equal(s->last.stroke_count, 10);
    assert_int_equal(s->last.alarms, 0);
    assert_int_equal(c.n, 11);
    print_message("hard case: learned force error against the true force curve (RMS over 1-39 mm"
                  " / peak %.1f kN):\n",
                  c.true_peak * 1e-3);
    for (int k = 0; k < c.n; k++)
        print_message("  %s %d: %.2f %%\n", k ? "after stroke" : "before learning, stroke", k,
                      100.0 * c.err_rms[k]);
    /* Measured: 15.74 % before learning, 7.85, 2.74, 1.30, 0.23 % after strokes 1-4, then
     * 0.73-2.41 % (each stroke learns half of its own blank's deviation from the mean: the +-10 %
     * scatter no stroke-to-stroke learning can predict). Each stroke better than the one before
     * (by at least 40 %) until the error is below the scatter's 3 %; after the 4th every stroke
     * stays below 3 %. */
    assert_true(c.err_rms[0] > 0.1);
    for (int k = 1; k <= 4; k++)
        assert_true(c.err_rms[k] < 0.6 * c.err_rms[k - 1] || c.err_rms[k] < 0.03);
    for (int k = 4; k < c.n; k++)
        assert_true(c.err_rms[k] < 0.03);
    sim_fini(s);
    free(s);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_learn_update_is_gain_and_forgetting),
        cmocka_unit_test(test_learn_converges_on_a_plant_force_that_is_not_the_table),
        cmocka_unit_test(test_learn_converges_in_the_hard_case),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
