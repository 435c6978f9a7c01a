/* sup: the limits one by one (just below and just above each), the force estimate against the
 * feedforward model it inverts, and the trips in the running cycle against the plant library:
 * ram following error, tonnage envelope and watchdog stop the press in the cycle that sees the
 * crossing, with an alarm naming the value and the limit. */
#include "press_test.h"

#include "press/ff.h"
#include "press/kin.h"
#include "test_runtime_sim.h"

static cfg_press_t cfg;

static int setup(void **state)
{
    (void)state;
    sim_load_cfg(&cfg);
    return 0;
}

typedef struct lim_case {
    const char *what;
    sup_input_t in;
    sup_alarm_t expect;
} lim_case_t;

/* Reference press limits: ram window 0.5 mm, motor window 3 rad, torque 400 Nm (saturated from
 * 392 Nm), crank overspeed 1.02 x 7.445 = 7.594 rad/s, tonnage min(capacity(h), 490.3 kN). At
 * 100 mm (theta = 90.0 deg + rod angle) the capacity is about 191 kN (ds/dtheta = 0.1 m/rad). */
static const lim_case_t lims[] = {
    {"quiet", {.motion = 1, .height_m = 0.1}, SUP_NONE},
    {"ram FE below", {.motion = 1, .fe_ram_m = 0.000499, .height_m = 0.1}, SUP_NONE},
    {"ram FE above", {.motion = 1, .fe_ram_m = -0.000501, .height_m = 0.1}, SUP_FE_RAM},
    {"ram FE not in motion", {.motion = 0, .fe_ram_m = 0.01, .height_m = 0.1}, SUP_NONE},
    {"motor FE above", {.motion = 1, .fe_motor_rad = 3.01, .height_m = 0.1}, SUP_FE_MOTOR},
    {"motor FE below", {.motion = 1, .fe_motor_rad = -2.99, .height_m = 0.1}, SUP_NONE},
    {"overspeed", {.crank_speed_rad_s = -7.7, .height_m = 0.1}, SUP_OVERSPEED},
    {"speed ok", {.crank_speed_rad_s = 7.5, .height_m = 0.1}, SUP_NONE},
    {"tonnage above", {.force_N = 200e3, .force_valid = 1, .height_m = 0.1}, SUP_TONNAGE},
    {"tonnage below", {.force_N = 180e3, .force_valid = 1, .height_m = 0.1}, SUP_NONE},
    {"tonnage not valid", {.force_N = 1e9, .force_valid = 0, .height_m = 0.1}, SUP_NONE},
    {"rated force near BDC", {.force_N = 495e3, .force_valid = 1, .height_m = 0.001}, SUP_TONNAGE},
    {"below rating near BDC", {.force_N = 480e3, .force_valid = 1, .height_m = 0.001}, SUP_NONE},
};

static void test_sup_each_limit_trips_just_above_and_not_below(void **state)
{
    (void)state;
    for (size_t i = 0; i < sizeof lims / sizeof lims[0]; i++) {
        sup_t s;
        sup_init(&s, &cfg);
        sup_trip_t t;
        int r = sup_check(&s, &lims[i].in, &t);
        if (t.alarm != lims[i].expect || r != (lims[i].expect != SUP_NONE))
            fail_msg("%s: got %s", lims[i].what, sup_alarm_name(t.alarm));
    }
}

static void test_sup_torque_saturation_needs_cycles_in_a_row(void **state)
{
    (void)state;
    sup_t s;
    sup_init(&s, &cfg);
    sup_trip_t t;
    sup_input_t sat = {.motion = 1, .torque_Nm = 395.0, .height_m = 0.1};
    sup_input_t ok = {.motion = 1, .torque_Nm = 300.0, .height_m = 0.1};
    for (int i = 0; i < SUP_TORQUE_SAT_CYCLES - 1; i++)
        assert_int_equal(sup_check(&s, &sat, &t), 0);
    assert_int_equal(sup_check(&s, &ok, &t), 0); /* the run is broken: count again */
    for (int i = 0; i < SUP_TORQUE_SAT_CYCLES - 1; i++)
        assert_int_equal(sup_check(&s, &sat, &t), 0);
    assert_int_equal(sup_check(&s, &sat, &t), 1);
    assert_int_equal(t.alarm, SUP_TORQUE_SAT);
    /* The drive's internal-limit bit counts like the torque. */
    sup_init(&s, &cfg);
    sup_input_t lim = {.motion = 1, .internal_limit = 1, .height_m = 0.1};
    for (int i = 0; i < SUP_TORQUE_SAT_CYCLES - 1; i++)
        assert_int_equal(sup_check(&s, &lim, &t), 0);
    assert_int_equal(sup_check(&s, &lim, &t), 1);
}

static void test_sup_watchdog_tolerates_fewer_misses_than_configured(void **state)
{
    (void)state;
    sup_t s;
    sup_init(&s, &cfg);
    sup_trip_t t;
    unsigned n = (unsigned)cfg.runtime.watchdog_cycles; /* 3 */
    for (int k = 0; k < 5; k++) {
        for (unsigned i = 0; i + 1 < n; i++)
            assert_int_equal(sup_watchdog(&s, 0, 0.1, &t), 0);
        assert_int_equal(sup_watchdog(&s, 1, 0.1, &t), 0); /* a fresh frame resets the count */
    }
    for (unsigned i = 0; i + 1 < n; i++)
        assert_int_equal(sup_watchdog(&s, 0, 0.1, &t), 0);
    assert_int_equal(sup_watchdog(&s, 0, 0.1, &t), 1);
    assert_int_equal(t.alarm, SUP_WATCHDOG);
    assert_near(t.value, n, 0);
}

static void test_sup_force_estimate_inverts_the_feedforward(void **state)
{
    (void)state;
    /* The motor torque ff_eval gives for (theta, w, al, F) must give F back: the estimate is the
     * same model solved for F. 1e-6 relative: both are closed form; what is lost is rounding. */
    const double cases[][4] = {
        {-0.5, -1.0, 0.5, 200e3}, {-0.3, -0.8, -2.0, 50e3}, {-1.2, -2.5, 3.0, 0.0},
        {0.7, 3.0, -4.0, 10e3},   {-1.4, 6.0, 0.0, 1e5},
    };
    for (size_t i = 0; i < sizeof cases / sizeof cases[0]; i++) {
        ff_load_t ld;
        ff_eval(&cfg, cases[i][0], cases[i][1], cases[i][2], cases[i][3], &ld);
        sup_t s;
        sup_init(&s, &cfg);
        double F;
        assert_int_equal(
            sup_force_estimate(&s, cases[i][0], cases[i][1], cases[i][2], ld.motor_torque_Nm, &F),
            1);
        assert_near(F, cases[i][3], 1e-6 * 490e3);
    }
    /* At BDC the estimate keeps its last value instead of dividing by ~0; in the upper half of
     * the stroke it is not made at all (0 N). */
    sup_t s;
    sup_init(&s, &cfg);
    double F;
    assert_int_equal(sup_force_estimate(&s, -0.5, 0.0, 0.0, 100.0, &F), 1);
    double F_last = F;
    assert_int_equal(sup_force_estimate(&s, 1e-5, 0.0, 0.0, 100.0, &F), 0);
    assert_near(F, F_last, 0.0);
    assert_int_equal(sup_force_estimate(&s, -2.8, 1.0, 0.0, 100.0, &F), 0);
    assert_near(F, 0.0, 0.0);
}

/* Near BDC the estimate stops where a motor-torque error of 1 % of the drive's limit (4 Nm)
 * would read as more than 5 % of the nominal force (24.5 kN): at |ds/dtheta| = 7.8e-3 m/rad on
 * the reference press, not at the old 1e-3 m/rad, where that error read as 192 kN. Just above
 * the bound the error stays within 5 %; below it the last estimate is held. */
static void test_sup_force_estimate_stops_where_torque_errors_blow_up_near_bdc(void **state)
{
    (void)state;
    sup_t s;
    sup_init(&s, &cfg);
    const kin_params_t *k = &cfg.mech.kin;
    double ds_min = s.lim.force_ds_min_m;
    print_message("force estimate bound |ds/dtheta| >= %.2e m/rad\n", ds_min);
    assert_true(ds_min > 7e-3 && ds_min < 9e-3);
    double dtau = SUP_FORCE_TORQUE_ERR_RATIO * cfg.drive.torque_limit_Nm;
    /* The crank angle where ds/dtheta = ds_min (approaching BDC, theta < 0), by bisection. */
    double lo = -0.5, hi = -1e-6;
    for (int i = 0; i < 60; i++) {
        double mid = 0.5 * (lo + hi);
        if (fabs(kin_ds(k, mid)) > ds_min)
            lo = mid;
        else
            hi = mid;
    }
    double F;
    ff_load_t ld;
    const double F_true = 100e3;
    ff_eval(&cfg, lo * 1.0001, 0.0, 0.0, F_true, &ld); /* just above the bound */
    assert_int_equal(sup_force_estimate(&s, lo * 1.0001, 0.0, 0.0, ld.motor_torque_Nm + dtau, &F),
                     1);
    assert_true(fabs(F - F_true) <= SUP_FORCE_ERR_RATIO * cfg.nominal_force_N);
    double F_held = F;
    double th_in = lo * 0.5; /* inside the bound: ds/dtheta about half of it */
    print_message("ram height at the bound %.3f mm; inside it at %.3f mm the estimate is held\n",
                  kin_s(k, lo) * 1e3, kin_s(k, th_in) * 1e3);
    ff_eval(&cfg, th_in, 0.0, 0.0, F_true, &ld);
    assert_int_equal(sup_force_estimate(&s, th_in, 0.0, 0.0, ld.motor_torque_Nm + dtau, &F), 0);
    assert_near(F, F_held, 0.0);
}

static void test_sup_messages_name_value_limit_and_height(void **state)
{
    (void)state;
    char buf[256];
    sup_format(buf, sizeof buf, SUP_TONNAGE, 245000.0, 122400.0, 0.01);
    assert_string_equal(buf, "tonnage envelope exceeded: force 245.0 kN above the limit 122.4 kN "
                             "at ram height 10.000 mm");
    sup_format(buf, sizeof buf, SUP_FE_RAM, 0.000612, 0.0005, 0.0123);
    assert_string_equal(buf, "ram following error 0.6120 mm exceeds the window 0.5000 mm at ram "
                             "height 12.300 mm");
    sup_format(buf, sizeof buf, SUP_WATCHDOG, 3, 3, 0.1);
    assert_string_equal(buf, "drive feedback missing (watchdog): 3 cycles in a row without fresh "
                             "feedback (limit 3)");
    /* A trip on the drive's internal-limit bit may have a measured torque below the limit: the
     * message says both ways of being saturated, not "45.9 Nm at or above 392 Nm". */
    sup_format(buf, sizeof buf, SUP_TORQUE_SAT, 45.9, 392.0, 0.2);
    assert_string_equal(buf, "motor torque saturated: 45.9 Nm measured; at or above 392.0 Nm or at "
                             "the drive's internal limit for 5 cycles at ram height 200.000 mm");
}

/* ---- trips in the running cycle ------------------------------------------------------------ */

typedef struct trip_watch {
    sim_t *s;
    sup_alarm_t alarm;
    double window; /* ram FE window (FE test) */
    int crossed;   /* first record beyond the limit seen */
    unsigned long long cross_cycle, trip_cycle;
    int trip_state_ok;    /* ErrorStop in the crossing cycle's own record */
    uint16_t cw_at_cross; /* controlword sent in that cycle */
} trip_watch_t;

static void note_crossing(trip_watch_t *w, const rt_record_t *r)
{
    w->crossed = 1;
    w->cross_cycle = r->cycle;
    w->trip_state_ok = r->axis_state == PLC_ERROR_STOP && (r->alarms & (1u << w->alarm));
    w->cw_at_cross = w->s->out.controlword;
}

static void on_fe(void *ctx, const rt_record_t *r, const plant_truth_t *t)
{
    (void)t;
    trip_watch_t *w = ctx;
    if (!w->crossed && fabs(r->following_error_m) > w->window && r->axis_state != PLC_DISABLED)
        note_crossing(w, r);
}

/* The ideal plant (the runtime's model) pressing the soft motion's blank: these tests are about
 * the supervision's logic (which cycle trips, what the alarm says), measured against a plant
 * whose every figure the test can predict; the realistic plant's figures are measured by
 * test_plant and the cell. */
static sim_t *sim_running(const cfg_press_t *c, int strokes)
{
    sim_t *s = calloc(1, sizeof *s);
    sim_init_plant(s, c, -M_PI, 0, 1, "soft-motion.json");
    /* Validated against the reference press (a lowered limit would reject the profile). */
    rt_profile_t *p = sim_profile(&cfg, "soft-motion.json");
    p->cam.fe_window_m = 0.0; /* the config's window applies */
    rt_post_profile(&s->rt, p);
    sim_power_and_home(s);
    assert_int_equal(sim_cmd(s, PLC_CMD_START, (uint32_t)strokes, 0), PLC_ACCEPTED);
    return s;
}

static const rt_event_t *find_alarm(const sim_t *s, sup_alarm_t a)
{
    for (int i = 0; i < s->n_events; i++)
        if (s->events[i].kind == RT_EV_ALARM && s->events[i].alarm == a && s->events[i].active)
            return &s->events[i];
    return NULL;
}

/* The trip came in the crossing cycle itself: that cycle's record is in ErrorStop with the
 * alarm latched, its outputs carry the quick stop, and the alarm event has its cycle. */
static const rt_event_t *assert_stopped_at_crossing(sim_t *s, const trip_watch_t *w)
{
    assert_true(sim_until_state(s, PLC_ERROR_STOP, 5000) > 0);
    assert_true(w->crossed);
    assert_true(w->trip_state_ok);
    assert_int_equal(w->cw_at_cross, CIA402_CW_QUICK_STOP);
    const rt_event_t *e = find_alarm(s, w->alarm);
    assert_non_null(e);
    assert_int_equal(e->cycle, w->cross_cycle);
    return e;
}

static void test_sup_ram_following_error_stops_in_the_crossing_cycle(void **state)
{
    (void)state;
    /* A window of 0.4 um: the soft motion's following error (about 1.3 um at most, 0.1 um in
     * the touch) crosses it somewhere in the stroke. */
    cfg_press_t c = cfg;
    c.runtime.fe_window_ram_m = 0.4e-6;
    sim_t *s = sim_running(&c, 1);
    trip_watch_t w = {.s = s, .alarm = SUP_FE_RAM, .window = c.runtime.fe_window_ram_m};
    s->on_record = on_fe;
    s->ctx = &w;
    const rt_event_t *e = assert_stopped_at_crossing(s, &w);
    assert_true(e->value > e->limit && e->limit == c.runtime.fe_window_ram_m);
    /* The drive's quick stop ends with the power stage off; the axis stays in ErrorStop. */
    sim_run(s, 1000);
    assert_int_equal(s->last.axis_state, PLC_ERROR_STOP);
    assert_int_equal(s->last.drive_state, CIA402_SWITCH_ON_DISABLED);
    assert_true(fabs(s->truth.crank_speed_rad_s) < 1e-3);
    sim_fini(s);
    free(s);
}

static void on_tonnage(void *ctx, const rt_record_t *r, const plant_truth_t *t)
{
    (void)t;
    trip_watch_t *w = ctx;
    if (w->crossed || r->force_tonnage_N == 0.0)
        return;
    if (r->force_tonnage_N > sup_tonnage_limit(&w->s->rt.sup, r->ram_height_act_m))
        note_crossing(w, r);
}

static void test_sup_tonnage_envelope_stops_within_one_cycle_of_the_crossing(void **state)
{
    (void)state;
    /* The envelope at 30 % of the capacity curve: the deep-drawing force (110 kN at 30 mm,
     * 245 kN at 10 mm) crosses it on the way down. */
    cfg_press_t c = cfg;
    c.runtime.tonnage_limit_ratio = 0.3;
    sim_t *s = sim_running(&c, 1);
    trip_watch_t w = {.s = s, .alarm = SUP_TONNAGE};
    s->on_record = on_tonnage;
    s->ctx = &w;
    const rt_event_t *e = assert_stopped_at_crossing(s, &w);
    char msg[256];
    sup_format(msg, sizeof msg, e->alarm, e->value, e->limit, e->height_m);
    print_message("tonnage trip at cycle %llu: %s\n", (unsigned long long)e->cycle, msg);
    /* Below the contact height, above the limit, and the limit is 30 % of the capacity. */
    assert_true(e->height_m < 0.040 && e->value > e->limit);
    assert_near(e->limit, 0.3 * cfg_capacity_N(&c, e->height_m), 1.0);
    sim_fini(s);
    free(s);
}

typedef struct force_watch {
    double err_max, F_max;
    unsigned long n;
} force_watch_t;

static void on_force(void *ctx, const rt_record_t *r, const plant_truth_t *t)
{
    force_watch_t *w = ctx;
    if (r->force_meas_N == 0.0 || r->axis_state != PLC_SYNCHRONIZED_MOTION)
        return;
    w->n++;
    w->err_max = fmax(w->err_max, fabs(r->force_meas_N - t->forming_force_N));
    w->F_max = fmax(w->F_max, t->forming_force_N);
}

static void test_sup_force_estimate_follows_the_plants_true_force(void **state)
{
    (void)state;
    sim_t *s = sim_running(&cfg, 1);
    force_watch_t w = {0};
    s->on_record = on_force;
    s->ctx = &w;
    assert_true(sim_until_state(s, PLC_STANDSTILL, 8000) > 0);
    print_message("force estimate: %lu cycles, max error %.2f kN, true peak %.1f kN\n", w.n,
                  w.err_max * 1e-3, w.F_max * 1e-3);
    /* The estimate comes from the drive's mean torque over the last cycle, the truth is the
     * force at its end: the force changes by up to about 1 kN per cycle on the steep flanks of
     * Fig. 2, and the estimate is cut off near BDC (lim.force_ds_min_m). 2 % of the peak. */
    assert_true(w.F_max > 260e3);
    assert_true(w.err_max < 0.02 * w.F_max);
    sim_fini(s);
    free(s);
}

static void test_sup_watchdog_trips_on_the_third_missing_frame_not_before(void **state)
{
    (void)state;
    sim_t *s = sim_running(&cfg, 1);
    sim_run(s, 1000);
    /* Two lost frames in a row are tolerated and counted. */
    s->drop = 2;
    sim_run(s, 3);
    assert_int_equal(s->last.axis_state, PLC_SYNCHRONIZED_MOTION);
    sim_run(s, 100);
    assert_int_equal(s->last.axis_state, PLC_SYNCHRONIZED_MOTION);
    assert_int_equal(s->last.frames_lost, 2);
    /* Three are a fault: ErrorStop in the cycle that misses the third. */
    s->drop = 3;
    unsigned long long c0 = s->last.cycle;
    /* Cycle c0+1's outputs are the first lost exchange; cycles c0+2..c0+4 miss their feedback. */
    sim_run(s, 4);
    assert_int_equal(s->last.axis_state, PLC_ERROR_STOP);
    const rt_event_t *e = find_alarm(s, SUP_WATCHDOG);
    assert_non_null(e);
    assert_int_equal(e->cycle, c0 + 4);
    assert_false(s->last.homed); /* the link was lost: the position must be found again */
    /* The link is back: reset, home and run again. */
    sim_run(s, 10);
    assert_int_equal(sim_cmd(s, PLC_CMD_RESET, 0, 0), PLC_ACCEPTED);
    assert_true(sim_until_state(s, PLC_STANDSTILL, 3000) > 0);
    assert_int_equal(sim_cmd(s, PLC_CMD_START, 1, 0), PLC_R_NOT_HOMED);
    assert_int_equal(sim_cmd(s, PLC_CMD_HOME, 0, 0), PLC_ACCEPTED);
    assert_true(sim_until_state(s, PLC_STANDSTILL, 20000) > 0);
    assert_int_equal(sim_cmd(s, PLC_CMD_START, 1, 0), PLC_ACCEPTED);
    assert_true(sim_until_state(s, PLC_STANDSTILL, 8000) > 0);
    assert_int_equal(s->last.alarms, 0);
    sim_fini(s);
    free(s);
}

/* Frames lost on the way to a drive that runs only the frames it gets (the realtime runtime
 * against a frame-driven drive, test_fault_hostile-realtime): the runtime's setpoint moves on
 * for n cycles, the drive then sees the newest one at once and its position loop catches up at
 * the torque limit. That torque is no ram force: on the way down at 80 mm, with no workpiece
 * yet, the estimate must not trip the tonnage envelope (it did: 221 kN against 193 kN at
 * 77 mm in the cell, here from n = 1 on). Every n from 1 to 6. The estimate resumes once the
 * drive has followed its setpoints again for force_settle_cycles (20). */
static void test_sup_tonnage_ignores_the_catch_up_after_frames_the_drive_never_saw(void **state)
{
    (void)state;
    for (int n = 1; n <= 6; n++) {
        /* The subject is the tonnage estimate: the watchdog is widened, and so is the ram's
         * following-error window, because the catch-up is a real following error of n cycles
         * of travel (0.45 mm a cycle here: the ram moves at 0.45 m/s). */
        cfg_press_t c = cfg;
        c.runtime.watchdog_cycles = 50;
        c.runtime.fe_window_ram_m = 0.01;
        sim_t *s = sim_running(&c, 1);
        while (!(s->last.axis_state == PLC_SYNCHRONIZED_MOTION && s->last.ram_height_act_m < 0.08))
            sim_step(s);
        /* n cycles whose frames the drive never got: the runtime keeps the last answer. */
        for (int k = 0; k < n; k++) {
            rt_cycle(&s->rt, &s->in, &s->out);
            sim_drain(s);
        }
        double tau_max = 0.0;
        for (int k = 0; k < 5; k++) {
            sim_step(s);
            tau_max = fmax(tau_max, fabs(s->last.motor_torque_act_Nm));
        }
        print_message("%d frames skipped at %.1f mm: drive torque up to %.0f Nm\n", n,
                      s->last.ram_height_act_m * 1e3, tau_max);
        /* To the end of the stroke, or to the trip the catch-up causes by itself: from two
         * frames on, the drive stays at its torque limit for five cycles and more (torque
         * saturation is a real trip; the press did not follow). Never a tonnage trip. */
        int done = sim_until_state(s, PLC_STANDSTILL, 8000);
        for (int i = 0; i < s->n_events; i++)
            if (s->events[i].kind == RT_EV_ALARM && s->events[i].active) {
                char msg[256];
                sup_format(msg, sizeof msg, s->events[i].alarm, s->events[i].value,
                           s->events[i].limit, s->events[i].height_m);
                print_message("  alarm at cycle %llu: %s\n", (unsigned long long)s->events[i].cycle,
                              msg);
                assert_int_equal(s->events[i].alarm, SUP_TORQUE_SAT);
                assert_true(n >= 2);
            }
        assert_null(find_alarm(s, SUP_TONNAGE));
        if (n == 1) {
            assert_true(done > 0);
            assert_int_equal(s->last.alarms, 0);
            assert_int_equal(s->last.stroke_count, 1);
        }
        sim_fini(s);
        free(s);
    }
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_sup_each_limit_trips_just_above_and_not_below),
        cmocka_unit_test(test_sup_torque_saturation_needs_cycles_in_a_row),
        cmocka_unit_test(test_sup_watchdog_tolerates_fewer_misses_than_configured),
        cmocka_unit_test(test_sup_force_estimate_inverts_the_feedforward),
        cmocka_unit_test(test_sup_force_estimate_stops_where_torque_errors_blow_up_near_bdc),
        cmocka_unit_test(test_sup_messages_name_value_limit_and_height),
        cmocka_unit_test(test_sup_ram_following_error_stops_in_the_crossing_cycle),
        cmocka_unit_test(test_sup_tonnage_envelope_stops_within_one_cycle_of_the_crossing),
        cmocka_unit_test(test_sup_force_estimate_follows_the_plants_true_force),
        cmocka_unit_test(test_sup_watchdog_trips_on_the_third_missing_frame_not_before),
        cmocka_unit_test(test_sup_tonnage_ignores_the_catch_up_after_frames_the_drive_never_saw),
    };
    return cmocka_run_group_tests(tests, setup, NULL);
}
