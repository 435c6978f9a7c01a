/* Loss of the link as a press expects it (CiA 402 0x6007 abort connection option "quick stop",
 * 0x605A quick stop option "ramp, then Switch on disabled"): after its watchdog the master asks
 * for Quick stop, not Disable voltage, so that a drive that sees its frames again ramps the crank
 * down on its quick-stop deceleration instead of dropping the power stage onto the holding brake
 * (the plant library in-process, lockstep). */
#include "press_test.h"

#include "press/drv.h"
#include "test_runtime_sim.h"

static cfg_press_t cfg;

static int setup(void **state)
{
    (void)state;
    sim_load_cfg(&cfg);
    return 0;
}

static void test_link_loss_is_answered_with_quick_stop(void **state)
{
    (void)state;
    sim_t *s = calloc(1, sizeof *s);
    assert_non_null(s);
    sim_init_at(s, &cfg, -M_PI, 0);
    rt_post_profile(&s->rt, sim_profile(&cfg, "crank.json"));
    sim_power_and_home(s);
    assert_int_equal(sim_cmd(s, PLC_CMD_START, 0, 1), PLC_ACCEPTED);
    assert_true(sim_until_state(s, PLC_SYNCHRONIZED_MOTION, 5000) > 0);
    sim_run(s, 1500); /* at the crank profile's full speed */
    double w0 = fabs(s->truth.crank_speed_rad_s);
    assert_true(w0 > 5.0);
    /* The link goes for one frame more than the master's watchdog, fewer than the drive's own
     * process-data-loss limit: the drive is still enabled when the frames come back. */
    unsigned wd = s->rt.sup.lim.watchdog_cycles;
    assert_true(wd + 1 < (unsigned)cfg.drive.pd_loss_cycles);
    s->drop = (int)wd + 1;
    uint16_t cw_down = 0xFFFF;
    for (unsigned i = 0; i < wd + 1; i++) {
        sim_step(s);
        if (!s->rt.link_up)
            cw_down = s->out.controlword;
    }
    assert_false(s->rt.link_up);
    assert_int_equal(s->last.axis_state, PLC_ERROR_STOP);
    print_message("link down after %u cycles: controlword 0x%04x (quick stop 0x%04x, disable "
                  "voltage 0x%04x)\n",
                  wd, (unsigned)cw_down, CIA402_CW_QUICK_STOP, CIA402_CW_DISABLE_VOLTAGE);
    assert_int_equal(cw_down, CIA402_CW_QUICK_STOP);
    /* The frames come back: the drive ramps down; its deceleration is the quick-stop ramp's
     * (motor side), not the brake's. Measured 2194 rad/s^2 against the 2000 of the ramp (the
     * velocity loop's tracking of it; deterministic); 25 % is allowed. Disable voltage put the
     * brake on: 28037 rad/s^2, 14 x the ramp. */
    double a_max = 0.0, wm_prev = s->truth.motor_speed_rpm / DRV_RPM_PER_RAD_S;
    int n = 0;
    for (; n < 5000 && fabs(s->truth.motor_speed_rpm) > 1.0; n++) {
        sim_step(s);
        double wm = s->truth.motor_speed_rpm / DRV_RPM_PER_RAD_S;
        double a = fabs(wm - wm_prev) / cfg.runtime.period_s;
        if (a > a_max)
            a_max = a;
        wm_prev = wm;
    }
    double ramp = cfg.drive.quick_stop_decel_rad_s2;
    print_message("from %.2f rad/s of crank: stopped in %d cycles, deceleration max %.0f rad/s^2 "
                  "at the motor (quick-stop ramp %.0f rad/s^2)\n",
                  w0, n, a_max, ramp);
    assert_true(fabs(s->truth.motor_speed_rpm) <= 1.0);
    assert_true(a_max <= 1.25 * ramp);
    sim_fini(s);
    free(s);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_link_loss_is_answered_with_quick_stop),
    };
    return cmocka_run_group_tests(tests, setup, NULL);
}
