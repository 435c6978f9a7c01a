/* The tonnage channel (issue 16, item 6): coining with a blank that needs 1.3 x the profile's
 * force loads the press beyond its 490.3 kN rating in the last 0.27 mm above BDC, where the force
 * estimated from the drive's torque is blind (ds/dtheta -> 0). Without the drive's tonnage channel
 * no alarm comes on the ideal plant (the problem, measured); with the frame strain gauges (1 % low,
 * +-1 kN noise, the plant's defaults) the tonnage alarm stops the press before the true force
 * exceeds the rating by more than 2 %, in the cycle the gauges cross the limit. */
#include "press_test.h"

#include "test_runtime_sim.h"

typedef struct watch {
    sim_t *s;
    double true_peak_N, true_at_trip_N, gauge_at_trip_N;
    double over_rating_s; /* time with the true force above the rating */
    int tripped;
} watch_t;

static void on_rec(void *ctx, const rt_record_t *r, const plant_truth_t *t)
{
    watch_t *w = ctx;
    double F = t->forming_force_N;
    w->true_peak_N = fmax(w->true_peak_N, F);
    if (F > w->s->cfg.nominal_force_N)
        w->over_rating_s += w->s->rt.period_s;
    if (!w->tripped && (r->alarms & (1u << SUP_TONNAGE))) {
        w->tripped = 1;
        w->true_at_trip_N = F;
        w->gauge_at_trip_N = r->force_tonnage_N;
    }
}

static void run_coining(watch_t *w, int gauges, int ideal)
{
    cfg_press_t cfg;
    sim_load_cfg(&cfg);
    if (ideal) { /* the runtime told the press is rigid, as press-runtime --rigid */
        cfg.control.compliance_ff = 0;
        cfg.control.feedback = CFG_FEEDBACK_MOTOR;
        cfg.control.bdc_comp = 0;
    }
    sim_t *s = calloc(1, sizeof *s);
    sim_init_at(s, &cfg, -M_PI, 0);
    rt_profile_t *p = sim_profile(&cfg, "coining.json");
    /* The plant presses the profile's blank (as press-plant --profile), 1.3 x its force. */
    assert_int_equal(
        plant_config_set_force(&s->pc, p->cam.n_force, p->cam.force_h_m, p->cam.force_N), PLANT_OK);
    s->pc.contact_height_m = p->cam.contact_height_m;
    s->pc.faults.force_scale = 1.3;
    s->pc.faults.no_tonnage = !gauges;
    if (ideal)
        plant_config_ideal(&s->pc);
    sim_replant(s);
    rt_post_profile(&s->rt, p);
    sim_power_and_home(s);
    w->s = s;
    s->on_record = on_rec;
    s->ctx = w;
    assert_int_equal(sim_cmd(s, PLC_CMD_START, 2, 0), PLC_ACCEPTED);
    for (int i = 0; i < 2 * 2700 + 3000 && s->last.axis_state != PLC_ERROR_STOP; i++)
        sim_step(s);
    sim_run(s, 500); /* the quick stop after a trip */
}

static void test_tonnage_sees_the_overload_at_bdc_only_with_the_gauges(void **state)
{
    (void)state;
    const double rating = 490.3e3;
    /* On the ideal plant (the runtime's model; the one of the measurement): on the
     * realistic one the frame stretch (F / k) moves the ram's last 0.27 mm to a crank angle where
     * the torque estimate still sees the force, and it trips (measured: 490.8 kN at 0.538 mm). */
    watch_t blind = {0};
    run_coining(&blind, 0, 1);
    print_message(
        "ideal plant, no tonnage channel: true peak %.1f kN, %.3f s above the rating, alarm %s\n",
        blind.true_peak_N * 1e-3, blind.over_rating_s, blind.tripped ? "yes" : "none");
    /* The problem: 520 kN (1.3 x 400 kN) and no alarm. */
    assert_false(blind.tripped);
    assert_true(blind.true_peak_N > 1.05 * rating);
    assert_int_equal(blind.s->last.stroke_count, 2);
    sim_fini(blind.s);
    free(blind.s);

    watch_t g = {0};
    run_coining(&g, 1, 0);
    print_message("realistic plant, frame strain gauges: alarm at %.1f kN (the larger of gauges "
                  "and estimate), true %.1f kN (%.2f %% of the "
                  "rating); true peak after the quick stop %.1f kN\n",
                  g.gauge_at_trip_N * 1e-3, g.true_at_trip_N * 1e-3,
                  100.0 * g.true_at_trip_N / rating, g.true_peak_N * 1e-3);
    assert_true(g.tripped);
    assert_int_equal(g.s->last.axis_state, PLC_ERROR_STOP);
    assert_true(g.gauge_at_trip_N > rating);
    /* The acceptance: the alarm before the true force exceeds the rating by more than 2 %. */
    assert_true(g.true_at_trip_N < 1.02 * rating);
    sim_fini(g.s);
    free(g.s);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_tonnage_sees_the_overload_at_bdc_only_with_the_gauges),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
