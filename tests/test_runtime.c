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
        /* The ideal plant: the homing logic, judged by the true crank angle, which the
         * realistic train's backlash (0.54 mrad at the crank) and twist set apart from the
         * motor's by more than the 1e-4 rad asked here, and which no homing on the motor
         * encoder can see at TDC (ds/dtheta = 0 there). */
        sim_init_plant(s, &cfg, homes[i].th0, homes[i].offset, 1, NULL);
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

/* Three soft-motion strokes with the profile's blank; the figures of the run. */
static void soft_motion_run(int ideal, track_t *m, double *ratio)
{
    sim_t *s = calloc(1, sizeof *s);
    sim_init_plant(s, &cfg, -M_PI, 0, ideal, "soft-motion.json");
    rt_post_profile(&s->rt, sim_profile(&cfg, "soft-motion.json"));
    sim_power_and_home(s);
    memset(m, 0, sizeof *m);
    s->on_record = on_track;
    s->ctx = m;
    assert_int_equal(sim_cmd(s, PLC_CMD_START, 3, 0), PLC_ACCEPTED);
    int n = sim_until_state(s, PLC_STANDSTILL, 15000);
    assert_true(n > 0);
    assert_int_equal(s->last.stroke_count, 3);
    *ratio = sqrt(m->ff_err2 / m->act2);
    print_message("soft motion, %s plant: %lu sync cycles, %lu touch; FE max %.3f um, touch max "
                  "%.3f um; ff error %.4f; cycles %d\n",
                  ideal ? "ideal" : "realistic", m->n_sync, m->n_touch, m->fe_max * 1e6,
                  m->fe_touch_max * 1e6, *ratio, n);
    /* 3 strokes of 3 s: 9000 cycles synchronised. The touch segment runs from 40 mm to BDC. */
    assert_true(m->n_sync >= 9000);
    assert_true(m->n_touch > 1000);
    /* Back at TDC at rest (the realistic ram scale reads the frame, unloaded there). */
    assert_near(s->truth.ram_height_m, 0.2, ideal ? 1e-6 : 5e-6);
    sim_fini(s);
    free(s);
}

/* On the ideal plant (the runtime's own model) the cascade with the Eq. 7 feedforward holds the
 * paper's prototype figure, below 0.025 mm during the touch, with the torque feedforward within
 * 5 % RMS of the drive's torque: the control law is right for its model. On the realistic plant
 * (compliant train, backlash, frame stretch under 265 kN, friction, drive delay) the runtime's
 * defaults (issue 16: the dual loop on the ram scale, the compliance feedforward with its shaped
 * backlash crossing, the learned force) hold it too: measured 11.95 um (141 um with the motor
 * loop alone), ff error 4.0 % (friction, and the crossing's torque). The bounds: the paper's
 * 25 um on both plants, the ff errors with margin. */
static void test_runtime_soft_motion_tracks_within_the_prototype_figure(void **state)
{
    (void)state;
    track_t m;
    double ratio;
    soft_motion_run(1, &m, &ratio);
    assert_true(m.fe_touch_max < 25e-6);
    assert_true(ratio < 0.05);
    soft_motion_run(0, &m, &ratio);
    assert_true(m.fe_touch_max < 25e-6);
    assert_true(ratio < 0.08);
}

static sim_t *running(void)
{
    sim_t *s = calloc(1, sizeof *s);
    sim_init_at(s, &cfg, -M_PI, 0);
    rt_post_profile(&s->rt, sim_profile(&cfg, "soft-motion.json"));
    sim_power_and_home(s);
    assert_int_equal(sim_cmd(s, PLC_CMD_START, 0, 1), PLC_ACCEPTED);
    sim_run(s, 2500); /* in the forming segment of the first stroke */
    assert_int_equal(s->last.axis_state, PLC_SYNCHRONIZED_MOTION);
    assert_true(s->last.in_touch);
    return s;
}

static void post(sim_t *s, plc_cmd_t c)
{
    rt_command_t cmd;
    memset(&cmd, 0, sizeof cmd);
    cmd.cmd = c;
    cmd.seq = 9999;
    assert_int_equal(rt_post_command(&s->rt, &cmd), 0);
}

typedef struct stop_case {
    plc_cmd_t cmd;
    plc_state_t during, after;
} stop_case_t;

/* Quick stop: the drive's ramp, then the axis powers up again at standstill. Emergency stop:
 * the same ramp, ErrorStop, power off. */
static const stop_case_t stops[] = {
    {PLC_CMD_QUICK_STOP, PLC_STOPPING, PLC_STANDSTILL},
    {PLC_CMD_ESTOP, PLC_ERROR_STOP, PLC_ERROR_STOP},
};

static void test_runtime_quick_and_emergency_stop_act_in_the_cycle_they_are_read(void **state)
{
    (void)state;
    for (size_t i = 0; i < sizeof stops / sizeof stops[0]; i++) {
        sim_t *s = running();
        post(s, stops[i].cmd);
        sim_step(s);
        /* The cycle that read the command sent the quick-stop controlword and changed state. */
        assert_int_equal(s->out.controlword, CIA402_CW_QUICK_STOP);
        assert_int_equal(s->last.axis_state, stops[i].during);
        assert_int_equal(s->events[s->n_events - 1].kind, RT_EV_COMMAND);
        assert_int_equal(s->events[s->n_events - 1].reason, PLC_ACCEPTED);
        double s0 = s->truth.ram_height_m;
        /* Ramp of 2000 rad/s^2 at the motor from about 1 rad/s of crank (52 rad/s of motor):
         * 26 ms and about 0.013 rad of crank, a fraction of a millimetre of ram here. */
        sim_run(s, 300);
        assert_true(fabs(s->truth.crank_speed_rad_s) < 1e-3);
        assert_true(fabs(s->truth.ram_height_m - s0) < 1e-3);
        assert_int_equal(s->last.axis_state, stops[i].after);
        if (stops[i].cmd == PLC_CMD_ESTOP) {
            assert_true(s->last.alarms & (1u << SUP_ESTOP));
            assert_int_equal(s->last.drive_state, CIA402_SWITCH_ON_DISABLED);
            /* Reset, power on, and the press runs again (still homed: the encoder kept count). */
            assert_int_equal(sim_cmd(s, PLC_CMD_START, 1, 0), PLC_R_ERROR_STOP);
            assert_int_equal(sim_cmd(s, PLC_CMD_RESET, 0, 0), PLC_ACCEPTED);
            assert_int_equal(s->last.axis_state, PLC_DISABLED);
            assert_int_equal(s->last.alarms, 0);
            assert_int_equal(sim_cmd(s, PLC_CMD_POWER_ON, 0, 0), PLC_ACCEPTED);
            assert_true(sim_until_state(s, PLC_STANDSTILL, 200) > 0);
        }
        /* From where it stopped, start moves back to the TDC and runs a stroke. */
        assert_int_equal(sim_cmd(s, PLC_CMD_START, 1, 0), PLC_ACCEPTED);
        assert_true(sim_until_state(s, PLC_SYNCHRONIZED_MOTION, 10000) > 0);
        assert_true(sim_until_state(s, PLC_STANDSTILL, 10000) > 0);
        assert_near(s->truth.ram_height_m, 0.2, 1e-6);
        sim_fini(s);
        free(s);
    }
}

static void test_runtime_halt_decelerates_on_the_path_then_start_resumes(void **state)
{
    (void)state;
    sim_t *s = running();
    double th0 = s->last.crank_angle_cmd_rad;
    assert_int_equal(sim_cmd(s, PLC_CMD_HALT, 0, 0), PLC_ACCEPTED);
    assert_int_equal(s->last.axis_state, PLC_DISCRETE_MOTION);
    /* Halt is not a stop: stop cannot be aborted by it, but it can be stopped. */
    int n = sim_until_state(s, PLC_STANDSTILL, 3000);
    assert_true(n > 0);
    /* The crank kept moving forward along the profile (no reversal), then rests. */
    assert_true(s->last.crank_angle_cmd_rad > th0);
    assert_true(fabs(s->truth.crank_speed_rad_s) < 1e-3);
    assert_int_equal(s->last.alarms, 0);
    assert_int_equal(sim_cmd(s, PLC_CMD_START, 1, 0), PLC_ACCEPTED);
    assert_true(sim_until_state(s, PLC_STANDSTILL, 12000) > 0);
    assert_near(s->truth.ram_height_m, 0.2, 1e-6);
    sim_fini(s);
    free(s);
}

static void test_runtime_stop_ends_the_run_at_tdc(void **state)
{
    (void)state;
    sim_t *s = running();
    unsigned long k = s->last.stroke_count;
    assert_int_equal(sim_cmd(s, PLC_CMD_STOP, 0, 0), PLC_ACCEPTED);
    assert_int_equal(s->last.axis_state, PLC_SYNCHRONIZED_MOTION); /* the stroke goes on */
    assert_true(sim_until_state(s, PLC_STANDSTILL, 6000) > 0);
    assert_int_equal(s->last.stroke_count, k + 1);
    assert_near(s->truth.ram_height_m, 0.2, 1e-6);
    assert_near(s->last.crank_angle_act_rad, M_PI, 1e-4); /* the TDC after stroke 0 */
    sim_fini(s);
    free(s);
}

static void test_runtime_drive_fault_is_error_stop_and_reset_clears_it(void **state)
{
    (void)state;
    sim_t *s = running();
    plant_raise_fault(&s->plant, PLANT_ERR_INJECTED);
    assert_true(sim_until_state(s, PLC_ERROR_STOP, 5) > 0);
    assert_true(s->last.alarms & (1u << SUP_DRIVE_FAULT));
    int found = 0;
    for (int i = 0; i < s->n_events; i++)
        found |= s->events[i].kind == RT_EV_ALARM && s->events[i].alarm == SUP_DRIVE_FAULT &&
                 (unsigned)s->events[i].value == PLANT_ERR_INJECTED;
    assert_true(found);
    sim_run(s, 500); /* the drive's fault reaction ends in Fault */
    assert_int_equal(s->last.drive_state, CIA402_FAULT);
    assert_int_equal(sim_cmd(s, PLC_CMD_RESET, 0, 0), PLC_ACCEPTED);
    assert_true(sim_until_state(s, PLC_STANDSTILL, 200) > 0);
    assert_int_equal(s->last.drive_state, CIA402_OPERATION_ENABLED);
    assert_int_equal(s->last.alarms, 0);
    sim_fini(s);
    free(s);
}

static void test_runtime_jog_moves_the_crank_by_the_asked_angle(void **state)
{
    (void)state;
    sim_t *s = calloc(1, sizeof *s);
    sim_init_at(s, &cfg, -M_PI, 0);
    sim_power_and_home(s);
    rt_command_t cmd;
    memset(&cmd, 0, sizeof cmd);
    cmd.cmd = PLC_CMD_JOG;
    cmd.jog_rad = 0.5;
    assert_int_equal(rt_post_command(&s->rt, &cmd), 0);
    sim_step(s);
    assert_int_equal(s->last.axis_state, PLC_DISCRETE_MOTION);
    assert_true(sim_until_state(s, PLC_STANDSTILL, 5000) > 0);
    sim_run(s, 20);
    /* 1e-5 rad: the drive's position loop settles to counts (1.2e-7 rad of crank each). The
     * motor (the crank angle the runtime reads) leads the command by the compliance feedforward
     * (the train's expected wind-up under the holding torque and half its backlash, comp.h) and
     * the dual loop's correction (fbloop.h), which puts the ram itself on the command: its
     * linear scale within 0.5 um (5 of its 0.1 um counts, with its noise) of the kinematic
     * height of the commanded angle. */
    assert_near(s->last.crank_angle_cmd_rad, -M_PI + 0.5, 1e-5);
    assert_near(s->last.crank_angle_act_rad, -M_PI + 0.5 + s->rt.comp_rad + s->rt.fb_rad, 1e-5);
    assert_near(s->last.ram_height_act_m, kin_s(&cfg.mech.kin, -M_PI + 0.5), 5e-7);
    sim_fini(s);
    free(s);
}

/* ---- A drive found in Fault: the restarted runtime's recovery ---------------------------------
 */

/* The link of a realtime cell: the plant's answer to cycle k reaches the runtime `late` cycles
 * after the next cycle starts (0: in time, as in lockstep; 1: an answer to k - 2, which the
 * realtime runtime still takes as fresh), or never (`lost`: the frame did not reach the drive,
 * which runs the cycle on its extrapolated setpoint). Of the answers waiting at a cycle's start
 * the runtime takes the newest, as press-runtime's take does. */
typedef struct late_link {
    rt_drive_in_t q[4];
    uint64_t visible[4]; /* the first cycle that sees it */
    int n;
} late_link_t;

static void step_link(sim_t *s, late_link_t *l, int late, int lost)
{
    uint64_t k = s->rt.cycle;
    rt_cycle(&s->rt, s->have_in ? &s->in : NULL, &s->out);
    sim_drain(s);
    if (lost) {
        plant_missing_frame(&s->plant, NULL, &s->truth);
    } else {
        plant_rx_t rx;
        plant_tx_t tx;
        sim_copy_out(&rx, &s->out);
        plant_step(&s->plant, &rx, &tx, &s->truth);
        assert_true(l->n < 4);
        sim_copy_in(&l->q[l->n], &tx);
        l->visible[l->n++] = k + 1 + (uint64_t)late;
    }
    int keep = 0;
    for (int i = 0; i < l->n; i++) {
        if (l->visible[i] <= k + 1) {
            s->in = l->q[i];
            s->have_in = 1;
        } else {
            l->q[keep] = l->q[i];
            l->visible[keep++] = l->visible[i];
        }
    }
    l->n = keep;
}

/* Runs until the record shows `st` (at most max cycles) with the answers of every cycle
 * k % 7 == 3 one cycle late. Returns the cycles, or -1. */
static int until_state_jittery(sim_t *s, late_link_t *l, plc_state_t st, int max)
{
    for (int i = 0; i < max; i++) {
        step_link(s, l, s->rt.cycle % 7 == 3, 0);
        if (s->last.axis_state == st)
            return i + 1;
    }
    return -1;
}

static int cw_seen(const uint16_t *cw, int n, uint16_t want, int from)
{
    for (int i = from; i < n; i++)
        if (cw[i] == want)
            return i;
    return -1;
}

/* A runtime that starts while the drive is in Fault (0x8130, process data lost: the runtime it
 * replaces was killed): it reports the fault at once (alarm with the code, ErrorStop), leaves the
 * drive in Fault until the operator resets, then sends the rising edge of bit 7 (0x00 then
 * 0x80) and walks Switch on disabled -> Ready to switch on -> Switched on -> Operation enabled
 * (0x06, 0x07, 0x0F) to a powered Standstill, homes and runs a stroke. The link is a realtime
 * one (feedback up to 2 cycles old is fresh) with late answers and a double loss during the
 * walk: none of it may trip the watchdog (3 in a row) or leave the drive in Fault. */
static void test_runtime_restart_finds_the_drive_in_fault_and_recovers_on_reset(void **state)
{
    (void)state;
    sim_t *s = calloc(1, sizeof *s);
    assert_non_null(s);
    sim_init_at(s, &cfg, -1.0, 0);
    rt_set_feedback_age(&s->rt, 2, 0);
    /* The drive faulted before this runtime's first frame: its own clock ran the fault reaction
     * with no master. */
    plant_raise_fault(&s->plant, PLANT_ERR_PD_LOSS);
    for (int i = 0; i < 50; i++)
        plant_missing_frame(&s->plant, NULL, &s->truth);
    assert_int_equal(plant_state(&s->plant), PLANT_ST_FAULT);
    rt_post_profile(&s->rt, sim_profile(&cfg, "soft-motion.json"));
    late_link_t l = {0};
    int lost = 0;
    assert_true(until_state_jittery(s, &l, PLC_ERROR_STOP, 10) > 0);
    const rt_event_t *a = NULL;
    for (int i = 0; i < s->n_events; i++)
        if (s->events[i].kind == RT_EV_ALARM && s->events[i].alarm == SUP_DRIVE_FAULT)
            a = &s->events[i];
    assert_non_null(a);
    assert_int_equal((unsigned)a->value, PLANT_ERR_PD_LOSS);
    /* No reset asked: the drive stays in Fault, the runtime in ErrorStop, bit 7 low. */
    for (int i = 0; i < 200; i++) {
        step_link(s, &l, 0, 0);
        assert_int_equal(s->last.controlword & CIA402_CW_FAULT_RESET, 0);
    }
    assert_int_equal(s->last.axis_state, PLC_ERROR_STOP);
    assert_int_equal(s->last.drive_state, CIA402_FAULT);
    /* Reset, then power on: the controlwords of the walk, in order, with late and lost
     * answers all along. */
    enum { NCW = 400 };
    uint16_t cw[NCW];
    int n = 0;
    rt_command_t c = {.cmd = PLC_CMD_RESET, .seq = 901};
    assert_int_equal(rt_post_command(&s->rt, &c), 0);
    c.cmd = PLC_CMD_POWER_ON;
    c.seq = 902;
    assert_int_equal(rt_post_command(&s->rt, &c), 0);
    for (; n < NCW && s->last.axis_state != PLC_STANDSTILL; n++) {
        /* Two frames in a row lost once the reset edge has gone out (placed clear of a late
         * answer: a late one right after them would make three cycles without fresh feedback,
         * a real watchdog trip). */
        int edge = cw_seen(cw, n, CIA402_CW_FAULT_RESET, 0) >= 0;
        int drop = (lost == 0 && edge && s->rt.cycle % 7 == 4) || lost == 1;
        lost += drop;
        step_link(s, &l, s->rt.cycle % 7 == 3, drop);
        cw[n] = s->last.controlword;
        assert_int_not_equal(s->last.axis_state, PLC_ERROR_STOP);
    }
    int accepted = 0;
    for (int i = 0; i < s->n_events; i++)
        accepted += s->events[i].kind == RT_EV_COMMAND && s->events[i].command.seq >= 901 &&
                    s->events[i].reason == PLC_ACCEPTED;
    assert_int_equal(accepted, 2);
    assert_int_equal(lost, 2);
    assert_int_equal(s->last.axis_state, PLC_STANDSTILL);
    assert_int_equal(s->last.drive_state, CIA402_OPERATION_ENABLED);
    assert_int_equal(s->last.alarms, 0);
    int i_edge = cw_seen(cw, n, CIA402_CW_FAULT_RESET, 0);
    assert_true(i_edge > 0 && cw[i_edge - 1] == CIA402_CW_DISABLE_VOLTAGE); /* the edge */
    int i_sd = cw_seen(cw, n, CIA402_CW_SHUTDOWN, i_edge);
    int i_so = cw_seen(cw, n, CIA402_CW_SWITCH_ON, i_sd);
    int i_en = cw_seen(cw, n, CIA402_CW_ENABLE_OP, i_so);
    assert_true(i_sd > i_edge && i_so > i_sd && i_en > i_so);
    print_message("recovery walk: reset edge after %d cycles, shutdown %d, switch on %d, enable "
                  "%d, Standstill after %d; %lu frames lost on the way\n",
                  i_edge, i_sd, i_so, i_en, n, s->last.frames_lost);
    /* Home and one stroke on the same jittery link. */
    assert_int_equal(sim_cmd(s, PLC_CMD_HOME, 0, 0), PLC_ACCEPTED);
    l.n = 0;
    assert_true(until_state_jittery(s, &l, PLC_STANDSTILL, 20000) > 0);
    assert_true(s->last.homed);
    assert_int_equal(sim_cmd(s, PLC_CMD_START, 1, 0), PLC_ACCEPTED);
    l.n = 0;
    assert_true(until_state_jittery(s, &l, PLC_SYNCHRONIZED_MOTION, 5000) > 0);
    assert_true(until_state_jittery(s, &l, PLC_STANDSTILL, 8000) > 0);
    assert_int_equal(s->last.stroke_count, 1);
    assert_int_equal(s->last.alarms, 0);
    sim_fini(s);
    free(s);
}

/* The realtime link's worst ordinary case for the following-error check: frame k does not reach
 * the drive in time, so the drive's clock runs its cycle k on the extrapolated setpoint and sends
 * its inputs again with the echo of k-1, while the drive's own answer to k-1 was delivered too
 * late for the master to take it first. The master then holds an answer echoing k-1 whose
 * values were sampled one drive cycle later (drive_time_ns says so). Compared with what cycle
 * k-1 sent, the ram is one cycle of motion ahead (0.3-0.7 mm at full speed: more than the 0.5 mm
 * window, a false trip); compared with the cycle the values belong to, it is on the path. */
static void test_runtime_compares_extrapolated_feedback_with_the_cycle_it_belongs_to(void **state)
{
    (void)state;
    sim_t *s = calloc(1, sizeof *s);
    assert_non_null(s);
    sim_init_at(s, &cfg, -M_PI, 0);
    rt_set_feedback_age(&s->rt, 2, 0);
    rt_post_profile(&s->rt, sim_profile(&cfg, "soft-motion.json"));
    sim_power_and_home(s);
    assert_int_equal(sim_cmd(s, PLC_CMD_START, 0, 1), PLC_ACCEPTED);
    /* Into the stroke, where the ram moves fast. */
    int n = 0;
    while (n < 5000 &&
           !(s->last.axis_state == PLC_SYNCHRONIZED_MOTION && fabs(s->last.ram_speed_m_s) > 0.3)) {
        sim_step(s);
        n++;
    }
    assert_true(fabs(s->last.ram_speed_m_s) > 0.3);
    double v = fabs(s->last.ram_speed_m_s), fe_before = fabs(s->last.following_error_m);
    /* Cycle k-1: the drive runs it and answers, but the answer is late: cycle k runs without it. */
    sim_step(s); /* rt cycle k-1 with the answer to k-2; the plant runs k-1: s->in echoes k-1 */
    rt_drive_in_t answer_k1 = s->in;
    rt_cycle(&s->rt, NULL, &s->out); /* cycle k: no fresh answer yet; frame k is lost */
    sim_drain(s);
    plant_tx_t tx;
    plant_missing_frame(&s->plant, &tx, &s->truth); /* the drive extrapolates its cycle k */
    sim_copy_in(&s->in, &tx);
    assert_int_equal(s->in.cycle_echo, answer_k1.cycle_echo);   /* echoes k-1 again ... */
    assert_true(s->in.drive_time_ns > answer_k1.drive_time_ns); /* ... sampled a cycle later */
    sim_step(s); /* cycle k+1 takes that answer: fresh (new echo, 2 cycles old) */
    double fe = fabs(s->last.following_error_m);
    print_message("extrapolated answer at %.3f m/s: ram following error %.2f um (before %.2f um; "
                  "one cycle of motion is %.1f um)\n",
                  v, fe * 1e6, fe_before * 1e6, v * 1e3 * 1e3 * cfg.runtime.period_s);
    /* On the path: within 10 % of one cycle's motion (the extrapolation's own error is the
     * setpoint's second difference, micrometres), not a whole cycle behind. */
    assert_true(fe < 0.1 * v * cfg.runtime.period_s);
    assert_int_equal(s->last.alarms, 0);
    /* And the run goes on without an alarm. */
    sim_run(s, 500);
    assert_int_equal(s->last.axis_state, PLC_SYNCHRONIZED_MOTION);
    assert_int_equal(s->last.alarms, 0);
    sim_fini(s);
    free(s);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_runtime_homes_to_tdc_from_any_crank_angle),
        cmocka_unit_test(test_runtime_soft_motion_tracks_within_the_prototype_figure),
        cmocka_unit_test(test_runtime_quick_and_emergency_stop_act_in_the_cycle_they_are_read),
        cmocka_unit_test(test_runtime_halt_decelerates_on_the_path_then_start_resumes),
        cmocka_unit_test(test_runtime_stop_ends_the_run_at_tdc),
        cmocka_unit_test(test_runtime_drive_fault_is_error_stop_and_reset_clears_it),
        cmocka_unit_test(test_runtime_jog_moves_the_crank_by_the_asked_angle),
        cmocka_unit_test(test_runtime_restart_finds_the_drive_in_fault_and_recovers_on_reset),
        cmocka_unit_test(test_runtime_compares_extrapolated_feedback_with_the_cycle_it_belongs_to),
    };
    return cmocka_run_group_tests(tests, setup, NULL);
}
