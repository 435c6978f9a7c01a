/* plantsim in-process (no DDS): the drive's cascade (step responses), the integrator (energy
 * drift of the free mechanism), tracking of the paper's soft motion with the runtime's kind of
 * feedforward, every fault and its reaction, the workpiece model and encoder wrap-around. */
#include "press_test.h"

#include <stdlib.h>
#include <string.h>

#include "plant/plant.h"
#include "press/ff.h"
#include "press/profile.h"

static cfg_press_t ref;
static plant_config_t pc0;      /* the reference press, every non-ideality on (the default) */
static plant_config_t pc_ideal; /* the same, plant_config_ideal(): the runtime's own model */
static plant_t plant;           /* large: not on the stack */

static int setup(void **state)
{
    (void)state;
    diag_t d;
    diag_init(&d);
    int n = cfg_load(PRESS_SOURCE_DIR "/config/press-50t.ini", &ref, &d);
    diag_fini(&d);
    if (n != 0 || plant_config_from_cfg(&pc0, &ref) != PLANT_OK)
        return -1;
    pc_ideal = pc0;
    plant_config_ideal(&pc_ideal);
    return 0;
}

#define SW_STATE(sw, mask) ((sw) & (mask))

static double sgn_of(double x)
{
    return (x > 0.0) - (x < 0.0);
}

static double cps(const plant_t *p) /* counts per rad at the motor */
{
    return p->counts_per_rad;
}

/* Brings the drive to Operation enabled in `mode` holding the actual position. */
static void enable(plant_t *p, plant_rx_t *rx, uint8_t mode, plant_tx_t *tx, plant_truth_t *tr)
{
    memset(rx, 0, sizeof *rx);
    rx->modes_of_operation = mode;
    for (int k = 0; k < 10; k++) {
        rx->cycle++;
        rx->controlword = k < 3 ? 0x06 : 0x0F;
        rx->target_position = plant_counts_from_crank(p, plant_crank_angle(p));
        plant_step(p, rx, tx, tr);
    }
    assert_int_equal(plant_state(p), PLANT_ST_OPERATION_ENABLED);
    assert_int_equal(SW_STATE(tx->statusword, 0x6F), 0x27);
}

static void step(plant_t *p, plant_rx_t *rx, plant_tx_t *tx, plant_truth_t *tr)
{
    rx->cycle++;
    plant_step(p, rx, tx, tr);
}

/* A press without gravity and workpiece at mid-stroke: the cascade alone, on the ideal plant
 * (rigid, frictionless, true feedback: what these tests measure is the cascade's tuning and the
 * train's energy flow, not the press's non-idealities, which have tests of their own). */
static void init_bare(plant_t *p)
{
    plant_config_t c = pc_ideal;
    c.mech.g_m_s2 = 0.0;
    c.n_force = 0;
    c.initial_crank_angle_rad = -M_PI / 2;
    assert_int_equal(plant_init(p, &c), PLANT_OK);
}

/* The bare press, enabled in `mode` holding its position. */
static void enable_bare(plant_rx_t *rx, uint8_t mode, plant_tx_t *tx, plant_truth_t *tr)
{
    init_bare(&plant);
    enable(&plant, rx, mode, tx, tr);
}

/* ---- Enable sequence ------------------------------------------------------------------------ */

static void test_plant_enables_through_the_cia402_sequence(void **state)
{
    (void)state;
    plant_rx_t rx = {0};
    plant_tx_t tx;
    assert_int_equal(plant_init(&plant, &pc0), PLANT_OK);
    rx.modes_of_operation = PLANT_MODE_CSP;
    rx.target_position = plant_counts_from_crank(&plant, plant_crank_angle(&plant));
    plant_step(&plant, &rx, &tx, NULL); /* controlword 0: Not ready -> Switch on disabled */
    assert_int_equal(SW_STATE(tx.statusword, 0x4F), 0x40);
    rx.controlword = 0x06;
    step(&plant, &rx, &tx, NULL);
    assert_int_equal(SW_STATE(tx.statusword, 0x6F), 0x21);
    rx.controlword = 0x07;
    step(&plant, &rx, &tx, NULL);
    assert_int_equal(SW_STATE(tx.statusword, 0x6F), 0x23);
    rx.controlword = 0x0F;
    step(&plant, &rx, &tx, NULL);
    assert_int_equal(SW_STATE(tx.statusword, 0x6F), 0x27);
    assert_int_equal(tx.modes_display, PLANT_MODE_CSP);
    assert_int_equal(tx.error_code, 0);
    assert_true(tx.statusword & PLANT_SW_REMOTE);
    assert_true(tx.statusword & PLANT_SW_VOLTAGE_ENABLED);
    assert_int_equal(tx.cycle_echo, rx.cycle);
}

/* ---- Cascade step responses ----------------------------------------------------------------- */

/* CSV step of 10 rad/s at the motor (no gravity, no load, far below every limit). The velocity
 * loop is a PI with crossover Kv / J = 27 / 0.029 = 930 rad/s and its zero at 1/Ti = 167 rad/s
 * behind a 1.5 kHz current loop: phase margin about 70 deg, so some 10 % overshoot (the PI zero
 * overshoots even with ample margin), 90 % rise in 2-3 ms (1.8/crossover plus the current loop)
 * and settling to 2 % within about 15 ms (the integral's 1/Ti = 6 ms tail). Bounds: 1.5x those,
 * at 1 ms resolution. */
static void test_plant_velocity_step_settles_with_bounded_overshoot(void **state)
{
    (void)state;
    plant_rx_t rx;
    plant_tx_t tx;
    plant_truth_t tr;
    init_bare(&plant);
    enable(&plant, &rx, PLANT_MODE_CSV, &tx, &tr);
    const double w_step = 10.0;
    rx.target_velocity = (int32_t)lround(w_step * cps(&plant));
    double peak = 0.0;
    int t90 = -1, settle = 0;
    for (int k = 1; k <= 100; k++) {
        step(&plant, &rx, &tx, &tr);
        double w = tr.motor_speed_rpm / DRV_RPM_PER_RAD_S;
        peak = fmax(peak, w);
        if (t90 < 0 && w >= 0.9 * w_step)
            t90 = k;
        if (fabs(w - w_step) > 0.02 * w_step)
            settle = k;
    }
    print_message("velocity step: overshoot %.1f %%, rise 90 %% %d ms, settle 2 %% %d ms\n",
                  (peak - w_step) / w_step * 100, t90, settle);
    assert_true(peak <= 1.18 * w_step);
    assert_true(t90 >= 1 && t90 <= 4);
    assert_true(settle <= 22);
    /* The velocity actual reported is the cycle's mean, in counts/s. */
    assert_near(tx.velocity_actual / cps(&plant), w_step, 0.02 * w_step);
}

/* CSP step of 0.05 rad at the motor (8345 counts; small enough that neither the torque nor the
 * speed limit is reached). With the velocity loop about 4.6x faster than Kp = 200 1/s, the
 * position loop is close to first order with tau = 1/Kp = 5 ms: 90 % at 11.5 ms, 2 % at 19.6 ms,
 * no overshoot. Bounds: overshoot below 5 %, 90 % within 8-14 ms, 2 % within 26 ms. */
static void test_plant_position_step_is_first_order_without_overshoot(void **state)
{
    (void)state;
    plant_rx_t rx;
    plant_tx_t tx;
    plant_truth_t tr;
    enable_bare(&rx, PLANT_MODE_CSP, &tx, &tr);
    const double x_step = 0.05;
    double x0 = tr.motor_angle_rad;
    rx.target_position = tx.position_actual + (int32_t)lround(x_step * cps(&plant));
    double peak = 0.0;
    int t90 = -1, settle = 0;
    for (int k = 1; k <= 200; k++) {
        step(&plant, &rx, &tx, &tr);
        double x = tr.motor_angle_rad - x0;
        peak = fmax(peak, x);
        if (t90 < 0 && x >= 0.9 * x_step)
            t90 = k;
        if (fabs(x - x_step) > 0.02 * x_step)
            settle = k;
    }
    print_message("position step: overshoot %.2f %%, rise 90 %% %d ms, settle 2 %% %d ms\n",
                  (peak - x_step) / x_step * 100, t90, settle);
    assert_true(peak <= 1.05 * x_step);
    assert_true(t90 >= 8 && t90 <= 14);
    assert_true(settle <= 26);
    /* At rest on target the following error is within a few counts and target reached is set. */
    assert_true(abs(tx.following_error_actual) <= 5);
    assert_true(tx.statusword & PLANT_SW_TARGET_REACHED);
}

/* ---- Integrator ----------------------------------------------------------------------------- */

/* The free mechanism (no drive torque, no force, no friction, gravity on) is conservative: the
 * semi-implicit Euler integrator at the drive's 16 kHz must keep T + V. Started at BDC with
 * 15 rad/s (enough to go over TDC) it revolves about 17 times in 10 s. Semi-implicit Euler's
 * energy error is O(dt) and oscillates within each revolution without growing: the conserved
 * modified energy differs from T + V by about dt w M'/M ~ 6e-5 x 15 x 0.6 = 5e-4 of it (measured
 * 1.4e-4 peak). Bounds: peak deviation below 5e-4 of the kinetic energy at the start, and the net
 * change after whole revolutions (same phase, BDC) below 1e-6 of it (measured 6e-8; the
 * semi-implicit Euler in (theta, w) this replaced drifted by 2e-3 over the same run). */
static double energy_of(const dyn_params_t *m, double th, double p)
{
    return dyn_energy(m, th, p / dyn_inertia(m, th));
}

static void test_plant_free_mechanism_conserves_energy(void **state)
{
    (void)state;
    const dyn_params_t *m = &pc0.mech;
    const double dt = pc0.period_s / pc0.substeps;
    double th = 0.0, w0 = 15.0, p = dyn_inertia(m, 0.0) * w0;
    const double E0 = energy_of(m, th, p), T0 = 0.5 * dyn_inertia(m, 0.0) * w0 * w0;
    double worst = 0.0;
    long n = lround(10.0 / dt);
    for (long i = 0; i < n; i++) {
        plant_mech_step(m, &th, &p, 0.0, 0.0, dt);
        worst = fmax(worst, fabs(energy_of(m, th, p) - E0));
    }
    /* Continue to the next BDC and interpolate the momentum there. */
    double target = 2.0 * M_PI * ceil(th / (2.0 * M_PI));
    double th_prev = th, p_prev = p;
    while (th < target) {
        th_prev = th, p_prev = p;
        plant_mech_step(m, &th, &p, 0.0, 0.0, dt);
    }
    double u = (target - th_prev) / (th - th_prev);
    double E_end = energy_of(m, target, p_prev + u * (p - p_prev));
    print_message("free mechanism: peak |dE|/T0 %.2e, net change %.2e after %.0f revolutions\n",
                  worst / T0, fabs(E_end - E0) / T0, target / (2 * M_PI));
    assert_true(target / (2 * M_PI) > 15);
    assert_true(worst / T0 < 5e-4);
    assert_true(fabs(E_end - E0) / T0 < 1e-6);
}

/* ---- Tracking of the soft motion ------------------------------------------------------------ */

typedef struct track_result {
    double ram_err_max_m, ram_err_rms_m; /* forming zone, down stroke */
    double torque_rel_rms;               /* RMS(ff - actual) / RMS(actual) over a stroke */
    double force_max_N;
    int state;
} track_result_t;

/* Runs the paper's soft motion (profiles/soft-motion.json) for two strokes the way the runtime
 * does: target(k) = cam((k+1) T), velocity and torque offsets at mid-cycle from the nominal
 * model (ff_at: Eq. 7 and 13 with the expected force). Figures are taken on the second stroke
 * (the first starts with the cam's 2.7 rad/s at TDC from rest). */
static void run_soft_motion(const plant_config_t *c, int torque_ff, track_result_t *res)
{
    diag_t d;
    diag_init(&d);
    prof_profile_t prof;
    prof_init(&prof);
    cam_table_t cam;
    memset(&cam, 0, sizeof cam);
    int n = prof_load(PRESS_SOURCE_DIR "/profiles/soft-motion.json", &ref, &prof, &d);
    if (n == 0)
        n = prof_compile(&prof, &ref, &cam, &d);
    for (int i = 0; i < d.n_msgs; i++)
        print_message("%s\n", d.msgs[i]);
    diag_fini(&d);
    assert_int_equal(n, 0);

    plant_config_t pc = *c;
    pc.initial_crank_angle_rad = cam.theta_start_rad;
    /* The blank is the profile's (the plant presses what the profile declares). */
    assert_int_equal(plant_config_set_force(&pc, prof.n_force, prof.force_h_m, prof.force_N),
                     PLANT_OK);
    assert_int_equal(plant_init(&plant, &pc), PLANT_OK);
    plant_rx_t rx;
    plant_tx_t tx;
    plant_truth_t tr;
    enable(&plant, &rx, PLANT_MODE_CSP, &tx, &tr);
    const double T = pc.period_s, tpm = ref.train.motor.torque_rated_Nm / 1000.0;
    const double n_tot = drv_ratio_total(&ref.train);
    long per_stroke = lround(cam.cycle_time_s / T);
    double e2 = 0.0, dq2 = 0.0, a2 = 0.0;
    long ne = 0;
    memset(res, 0, sizeof *res);
    for (long k = 0; k < 2 * per_stroke; k++) {
        unsigned long stroke = (unsigned long)(k / per_stroke);
        double t_end = (double)(k % per_stroke + 1) * T, t_mid = t_end - 0.5 * T;
        cam_sample_t cs_end, cs_mid;
        ff_load_t load;
        cam_eval_stroke(&cam, stroke, t_end, &cs_end);
        ff_at(&ref, &cam, stroke, t_mid, &cs_mid, &load);
        rx.target_position = plant_counts_from_crank(&plant, cs_end.theta_rad);
        rx.velocity_offset = (int32_t)lround(cs_mid.w_rad_s * n_tot * cps(&plant));
        rx.torque_offset = torque_ff ? (int16_t)lround(load.motor_torque_Nm / tpm) : 0;
        step(&plant, &rx, &tx, &tr);
        if (stroke != 1)
            continue;
        double e = cs_end.s_m - tr.ram_height_m;
        if (cs_end.v_m_s < 0.0 && cs_end.s_m < cam.contact_height_m) {
            res->ram_err_max_m = fmax(res->ram_err_max_m, fabs(e));
            e2 += e * e;
            ne++;
        }
        double act = tx.torque_actual * tpm;
        dq2 += (load.motor_torque_Nm - act) * (load.motor_torque_Nm - act);
        a2 += act * act;
        res->force_max_N = fmax(res->force_max_N, tr.forming_force_N);
    }
    res->ram_err_rms_m = ne > 0 ? sqrt(e2 / (double)ne) : 0.0;
    res->torque_rel_rms = sqrt(dq2 / a2);
    res->state = plant_state(&plant);
    cam_fini(&cam);
    prof_fini(&prof);
}

/* With the nominal model's feedforward and true parameters equal to it, the ram follows the cam
 * within 0.005 mm while forming (the product target; the paper's prototype: 0.025 mm) and the
 * torque feedforward is within 5 % RMS of the drive's torque actual (the runtime's acceptance).
 * "True parameters equal to the model" is the ideal plant (plant_config_ideal); the realistic
 * one has its own test below. */
static void test_plant_tracks_soft_motion_with_feedforward(void **state)
{
    (void)state;
    track_result_t r;
    run_soft_motion(&pc_ideal, 1, &r);
    print_message("soft motion, ff: ram error max %.4f mm rms %.4f mm, torque ff vs actual "
                  "%.2f %% rms, peak force %.0f kN\n",
                  r.ram_err_max_m * 1e3, r.ram_err_rms_m * 1e3, r.torque_rel_rms * 100,
                  r.force_max_N / 1e3);
    assert_int_equal(r.state, PLANT_ST_OPERATION_ENABLED);
    assert_true(r.ram_err_max_m < 0.005e-3);
    assert_true(r.torque_rel_rms < 0.05);
    assert_near(r.force_max_N, 265e3, 1e3); /* the scenario's peak was met */
}

/* Parameter mismatch (+10 % masses and inertias) and +-10 % material scatter: the feedforward is
 * now wrong by up to 10 % of the load torque. The loops must still hold the paper's 0.025 mm;
 * the torque feedforward error becomes visible (measured 7.6 % RMS): above 1 % (so the
 * mismatch did act) and below 10 % (the mismatch itself). */
static void test_plant_tracks_soft_motion_despite_mismatch_and_scatter(void **state)
{
    (void)state;
    plant_config_t c = pc_ideal; /* the mismatch alone, on the model-exact plant */
    c.faults.mismatch_pct = 10.0;
    c.faults.scatter_pct = 10.0;
    c.faults.seed = 42;
    track_result_t r;
    run_soft_motion(&c, 1, &r);
    print_message("soft motion, +10 %% mismatch, 10 %% scatter: ram error max %.4f mm, torque ff "
                  "vs actual %.2f %% rms\n",
                  r.ram_err_max_m * 1e3, r.torque_rel_rms * 100);
    assert_int_equal(r.state, PLANT_ST_OPERATION_ENABLED);
    assert_true(r.ram_err_max_m < 0.025e-3);
    assert_true(r.torque_rel_rms > 0.01 && r.torque_rel_rms < 0.10);
}

/* ---- Faults --------------------------------------------------------------------------------- */

/* Runs until the drive reaches `until` or n cycles pass; returns the cycles taken (-1: never). */
static int run_until(plant_t *p, plant_rx_t *rx, int fresh, int until, int n, plant_tx_t *tx,
                     plant_truth_t *tr)
{
    for (int k = 1; k <= n; k++) {
        if (fresh)
            step(p, rx, tx, tr);
        else
            plant_missing_frame(p, tx, tr);
        if ((int)plant_state(p) == until)
            return k;
    }
    return -1;
}

/* A CSP target two motor revolutions away exceeds the 6.283 rad window at once: fault 0x8611,
 * statusword bit 13, Fault reaction (the quick-stop ramp), then Fault with the power off. */
static void test_plant_following_error_window_faults(void **state)
{
    (void)state;
    plant_rx_t rx;
    plant_tx_t tx;
    plant_truth_t tr;
    enable_bare(&rx, PLANT_MODE_CSP, &tx, &tr);
    rx.target_position += (int32_t)lround(4.0 * M_PI * cps(&plant));
    step(&plant, &rx, &tx, &tr);
    assert_int_equal(SW_STATE(tx.statusword, 0x4F), 0x0F);
    assert_int_equal(tx.error_code, PLANT_ERR_FOLLOWING);
    assert_true(tx.statusword & PLANT_SW_FOLLOWING_ERROR);
    assert_true(run_until(&plant, &rx, 1, PLANT_ST_FAULT, 500, &tx, &tr) > 0);
    assert_int_equal(SW_STATE(tx.statusword, 0x4F), 0x08);
    assert_int_equal(tx.error_code, PLANT_ERR_FOLLOWING);
    /* Power off: the brake holds the motor. */
    for (int k = 0; k < 20; k++)
        step(&plant, &rx, &tx, &tr);
    assert_near(tr.motor_speed_rpm, 0.0, 1e-9);
    assert_near(tr.motor_torque_Nm, 0.0, 1e-12);
}

/* CST at 400 Nm on the free press accelerates past 3900 rpm within about 40 ms: fault 0x8400,
 * quick-stop ramp back to rest, Fault. The reset is accepted once the speed is below the
 * threshold, i.e. right away after the ramp. */
static void test_plant_overspeed_faults_and_ramps_down(void **state)
{
    (void)state;
    plant_rx_t rx;
    plant_tx_t tx;
    plant_truth_t tr;
    init_bare(&plant);
    enable(&plant, &rx, PLANT_MODE_CST, &tx, &tr);
    rx.target_torque = (int16_t)lround(400.0 / (ref.train.motor.torque_rated_Nm / 1000.0));
    int k = run_until(&plant, &rx, 1, PLANT_ST_FAULT_REACTION, 200, &tx, &tr);
    assert_true(k > 0);
    assert_int_equal(tx.error_code, PLANT_ERR_OVERSPEED);
    assert_true(tr.motor_speed_rpm > ref.drive.overspeed_rpm);
    /* 3900 rpm = 408 rad/s at 2000 rad/s^2: about 0.2 s of ramp. */
    int kr = run_until(&plant, &rx, 1, PLANT_ST_FAULT, 400, &tx, &tr);
    assert_true(kr > 180 && kr < 260);
    print_message("overspeed: ramp %d ms, speed at Fault %.3f rpm\n", kr, tr.motor_speed_rpm);
    assert_true(fabs(tr.motor_speed_rpm) < 1.5); /* ramp done below 1 rpm */
    rx.controlword = 0x80;
    step(&plant, &rx, &tx, &tr);
    assert_int_equal(SW_STATE(tx.statusword, 0x4F), 0x40);
    assert_int_equal(tx.error_code, 0);
}

/* Holding the crank at mid-stroke against gravity needs about 8 Nm at the motor; with an RMS
 * rating of 4 Nm and a 0.2 s thermal time constant the i2t model x' = (q^2 - x)/tau with
 * q = tau/T_rms trips (x = 1) at t = tau ln(q^2 / (q^2 - 1)). The measured trip time matches that
 * within 10 % (q itself is measured from the drive's torque). The reset is refused while the
 * model is above 0.9 and accepted once it has cooled. */
static void test_plant_i2t_overload_faults_at_the_thermal_time(void **state)
{
    (void)state;
    plant_config_t c = pc0;
    c.n_force = 0;
    c.initial_crank_angle_rad = -M_PI / 2;
    c.train.motor.torque_rms_limit_Nm = 4.0;
    c.drive.i2t_time_constant_s = 0.2;
    /* The thermal model's law, measured on the ideal plant: the realistic one's backlash lets
     * the crank settle against gravity on a torque that shifts with friction. */
    plant_config_ideal(&c);
    assert_int_equal(plant_init(&plant, &c), PLANT_OK);
    plant_rx_t rx;
    plant_tx_t tx;
    plant_truth_t tr;
    enable(&plant, &rx, PLANT_MODE_CSP, &tx, &tr);
    for (int k = 0; k < 30; k++) /* settle on the holding torque */
        step(&plant, &rx, &tx, &tr);
    double q = fabs(tr.motor_torque_Nm) / 4.0;
    double x = tr.i2t_ratio, tau = 0.2;
    assert_true(q > 1.5);
    double expect_s = tau * log((q * q - x) / (q * q - 1.0));
    int k = run_until(&plant, &rx, 1, PLANT_ST_FAULT_REACTION, 2000, &tx, &tr);
    assert_true(k > 0);
    assert_int_equal(tx.error_code, PLANT_ERR_I2T);
    assert_rel(k * 1e-3, expect_s, 0.10);
    assert_true(run_until(&plant, &rx, 1, PLANT_ST_FAULT, 100, &tx, &tr) > 0);
    /* Hot: the rising edge is refused. */
    rx.controlword = 0x80;
    step(&plant, &rx, &tx, &tr);
    assert_int_equal(plant_state(&plant), PLANT_ST_FAULT);
    /* Cool down (power off: x decays with tau), then a new rising edge resets. */
    rx.controlword = 0x00;
    for (int i = 0; i < 300; i++)
        step(&plant, &rx, &tx, &tr);
    assert_true(tr.i2t_ratio < PLANT_I2T_WARNING);
    rx.controlword = 0x80;
    step(&plant, &rx, &tx, &tr);
    assert_int_equal(plant_state(&plant), PLANT_ST_SWITCH_ON_DISABLED);
}

/* CSP at 100 counts a cycle; one frame is missing, the next one comes with a target that
 * repeats the extrapolated one (a master whose setpoint lagged by that cycle), then three frames
 * are missing: the drive extrapolates them with the master's last one-cycle increment (100
 * counts, from the two frames in a row before), not with the correction the first frame after
 * the gap carried (0 here), which would hold the axis and leave a jump of 300 counts. */
static void test_plant_extrapolates_missing_frames_with_the_masters_speed(void **state)
{
    (void)state;
    plant_rx_t rx;
    plant_tx_t tx;
    plant_truth_t tr;
    enable_bare(&rx, PLANT_MODE_CSP, &tx, &tr);
    const int32_t d = 100;
    for (int k = 0; k < 20; k++) {
        rx.target_position += d;
        step(&plant, &rx, &tx, &tr);
    }
    const double d_rad = d / cps(&plant);
    double r0 = plant.p_ref_end;
    plant_missing_frame(&plant, &tx, &tr);
    assert_near(plant.p_ref_end - r0, d_rad, 1e-9);
    /* The frame after the gap: the target the drive extrapolated to, no further. */
    rx.target_position += d;
    step(&plant, &rx, &tx, &tr);
    assert_near(plant.p_ref_end - r0, d_rad, 1e-9);
    r0 = plant.p_ref_end;
    for (int k = 1; k <= 3; k++) {
        plant_missing_frame(&plant, &tx, &tr);
        assert_near(plant.p_ref_end - r0, k * d_rad, 1e-9);
    }
}

/* Moving at 200 rad/s (1910 rpm) in CSV, the outputs stop arriving: after pd_loss_cycles (5)
 * missing frames the drive quick-stops on the ramp and then faults with 0x8130. The stopping
 * distance from the ramp's start matches w0^2 / (2 a) within 3 % (the velocity loop lags the
 * ramp by a few ms). Fault reset needs a rising edge of bit 7: holding 0x80 does nothing. */
static void test_plant_process_data_loss_quick_stops_then_faults(void **state)
{
    (void)state;
    plant_rx_t rx;
    plant_tx_t tx;
    plant_truth_t tr;
    init_bare(&plant);
    enable(&plant, &rx, PLANT_MODE_CSV, &tx, &tr);
    const double w0 = 200.0, a = ref.drive.quick_stop_decel_rad_s2;
    rx.target_velocity = (int32_t)lround(w0 * cps(&plant));
    for (int k = 0; k < 100; k++)
        step(&plant, &rx, &tx, &tr);
    int missed = 0;
    while (plant_state(&plant) == PLANT_ST_OPERATION_ENABLED && missed < 20) {
        plant_missing_frame(&plant, &tx, &tr);
        missed++;
    }
    assert_int_equal(missed, (int)ref.drive.pd_loss_cycles);
    assert_int_equal(plant_state(&plant), PLANT_ST_FAULT_REACTION);
    assert_int_equal(tx.error_code, PLANT_ERR_PD_LOSS);
    assert_int_equal(tx.frames_missed, (uint32_t)missed);
    /* The last cycle ran one (1 ms) in the ramp already; measure from the speed it left. */
    double x0 = tr.motor_angle_rad, w1 = tr.motor_speed_rpm / DRV_RPM_PER_RAD_S;
    assert_true(run_until(&plant, &rx, 0, PLANT_ST_FAULT, 500, &tx, &tr) > 0);
    double dist = tr.motor_angle_rad - x0;
    print_message("pd loss: stopping distance %.2f rad, ramp %.2f rad\n", dist, w1 * w1 / (2 * a));
    assert_rel(dist, w1 * w1 / (2 * a), 0.03);
    assert_true(w1 < w0 && w1 > w0 - 3.0); /* one ms of ramp: 2 rad/s less, plus loop lag */
    assert_int_equal(tx.error_code, PLANT_ERR_PD_LOSS);
    /* Frames again: bit 7 held high before and after is no edge. */
    rx.controlword = 0x80;
    step(&plant, &rx, &tx, &tr); /* rising edge: reset */
    assert_int_equal(plant_state(&plant), PLANT_ST_SWITCH_ON_DISABLED);
}

static void test_plant_fault_reset_needs_a_rising_edge(void **state)
{
    (void)state;
    plant_rx_t rx;
    plant_tx_t tx;
    plant_truth_t tr;
    enable_bare(&rx, PLANT_MODE_CSP, &tx, &tr);
    rx.controlword = 0x8F; /* bit 7 high while enabled: ignored outside Fault */
    step(&plant, &rx, &tx, &tr);
    assert_int_equal(plant_state(&plant), PLANT_ST_OPERATION_ENABLED);
    plant_raise_fault(&plant, 0);
    assert_true(run_until(&plant, &rx, 1, PLANT_ST_FAULT, 50, &tx, &tr) > 0);
    assert_int_equal(tx.error_code, PLANT_ERR_INJECTED);
    for (int k = 0; k < 5; k++) /* bit 7 still high: no edge */
        step(&plant, &rx, &tx, &tr);
    assert_int_equal(plant_state(&plant), PLANT_ST_FAULT);
    rx.controlword = 0x00;
    step(&plant, &rx, &tx, &tr);
    assert_int_equal(plant_state(&plant), PLANT_ST_FAULT);
    rx.controlword = 0x80;
    step(&plant, &rx, &tx, &tr);
    assert_int_equal(plant_state(&plant), PLANT_ST_SWITCH_ON_DISABLED);
    assert_int_equal(tx.error_code, 0);
}

/* Quick stop (0x02) from Operation enabled at 300 rad/s: Quick stop active (0x07), the ramp
 * stops the motor in w0^2 / (2 a) (within 3 %), then Switch on disabled (option code 2). */
static void test_plant_quick_stop_ramps_to_switch_on_disabled(void **state)
{
    (void)state;
    plant_rx_t rx;
    plant_tx_t tx;
    plant_truth_t tr;
    init_bare(&plant);
    enable(&plant, &rx, PLANT_MODE_CSV, &tx, &tr);
    const double a = ref.drive.quick_stop_decel_rad_s2;
    rx.target_velocity = (int32_t)lround(300.0 * cps(&plant));
    for (int k = 0; k < 200; k++)
        step(&plant, &rx, &tx, &tr);
    double x0 = tr.motor_angle_rad, w0 = tr.motor_speed_rpm / DRV_RPM_PER_RAD_S;
    rx.controlword = 0x02;
    step(&plant, &rx, &tx, &tr);
    assert_int_equal(SW_STATE(tx.statusword, 0x6F), 0x07);
    assert_true(run_until(&plant, &rx, 1, PLANT_ST_SWITCH_ON_DISABLED, 400, &tx, &tr) > 0);
    assert_rel(tr.motor_angle_rad - x0, w0 * w0 / (2 * a), 0.03);
    assert_int_equal(tx.error_code, 0);
}

/* --fault-at-cycle N raises the injected fault exactly at the plant's N-th cycle. */
static void test_plant_injected_fault_at_cycle(void **state)
{
    (void)state;
    plant_config_t c = pc0;
    c.faults.fault_at_cycle = 25;
    c.faults.fault_code = 0xFF07;
    assert_int_equal(plant_init(&plant, &c), PLANT_OK);
    plant_rx_t rx;
    plant_tx_t tx;
    plant_truth_t tr;
    enable(&plant, &rx, PLANT_MODE_CSP, &tx, &tr); /* 10 cycles */
    for (int k = 11; k < 25; k++) {
        step(&plant, &rx, &tx, &tr);
        assert_int_equal(tx.error_code, 0);
    }
    step(&plant, &rx, &tx, &tr);
    assert_int_equal(tx.error_code, 0xFF07);
}

/* ---- Workpiece and encoders ----------------------------------------------------------------- */

/* The force follows the scenario on the way down (and is zero above the contact height), the up
 * stroke unloads elastically to zero, a seeded scatter gives the same force for the same seed,
 * and no blank means no force. Driven in CSV at a slow crank speed through BDC. */
static double peak_force(const plant_config_t *c, double *at_20mm)
{
    plant_config_t pc = *c;
    pc.initial_crank_angle_rad = -1.2; /* 64 mm above BDC on the down stroke */
    assert_int_equal(plant_init(&plant, &pc), PLANT_OK);
    plant_rx_t rx;
    plant_tx_t tx;
    plant_truth_t tr;
    enable(&plant, &rx, PLANT_MODE_CSV, &tx, &tr);
    rx.target_velocity = (int32_t)lround(0.5 * plant.ratio * cps(&plant)); /* 0.5 rad/s crank */
    double peak = 0.0, prev_s = 1.0;
    *at_20mm = -1.0;
    for (int k = 0; k < 4000 && plant_crank_angle(&plant) < 0.8; k++) {
        step(&plant, &rx, &tx, &tr);
        peak = fmax(peak, tr.forming_force_N);
        if (tr.crank_angle_rad < 0.0 && prev_s > 0.020 && tr.ram_height_m <= 0.020)
            *at_20mm = tr.forming_force_N;
        if (tr.crank_angle_rad > 0.0)
            assert_true(tr.forming_force_N <= 1e-9); /* up stroke: unloaded */
        if (tr.ram_height_m > 0.0401)
            assert_true(tr.forming_force_N == 0.0);
        prev_s = tr.ram_height_m;
    }
    assert_int_equal(plant_state(&plant), PLANT_ST_OPERATION_ENABLED);
    return peak;
}

static void test_plant_workpiece_force_scatter_and_no_blank(void **state)
{
    (void)state;
    double f20, f20b;
    /* The workpiece's law on the ideal plant (the frame stretch would move the heights at which
     * the force is read), with the config's named scenario selected. */
    plant_config_t c = pc_ideal;
    const cfg_workpiece_t *w = &ref.workpiece;
    assert_int_equal(plant_config_set_force(&c, w->n_points, w->height_m, w->force_N), PLANT_OK);
    double peak = peak_force(&c, &f20);
    /* 188 kN at 20 mm (Fig. 2); within 1 kN: one cycle moves the ram 0.03 mm there (0.3 kN). */
    assert_near(f20, 188e3, 1e3);
    assert_near(peak, 265e3, 1e3);
    c.faults.scatter_pct = 10.0;
    c.faults.seed = 7;
    double p1 = peak_force(&c, &f20), p2 = peak_force(&c, &f20b);
    assert_near(p1, p2, 1e-6); /* deterministic for a seed */
    assert_true(fabs(p1 - 265e3) <= 0.1 * 265e3 + 1e3 && fabs(p1 - 265e3) > 1.0);
    c.faults.no_blank = 1;
    assert_near(peak_force(&c, &f20), 0.0, 0.0);
}

/* Elastic unloading: reversing 0.1 mm after reaching 20 mm drops the force by k_wp x 0.1 mm =
 * 50 kN (5e8 N/m), and going down again reloads along the same line back onto the curve. */
static void test_plant_workpiece_unloads_elastically(void **state)
{
    (void)state;
    plant_config_t pc = pc_ideal; /* the workpiece's law, without frame stretch */
    const cfg_workpiece_t *w = &ref.workpiece;
    assert_int_equal(plant_config_set_force(&pc, w->n_points, w->height_m, w->force_N), PLANT_OK);
    double th20;
    assert_int_equal(kin_theta_from_s(&pc.mech.kin, 0.020, -1, &th20), KIN_OK);
    pc.initial_crank_angle_rad = -1.2;
    assert_int_equal(plant_init(&plant, &pc), PLANT_OK);
    plant_rx_t rx;
    plant_tx_t tx;
    plant_truth_t tr;
    enable(&plant, &rx, PLANT_MODE_CSP, &tx, &tr);
    /* Move to 20 mm in CSP along a slow ramp, hold, then back up 0.1 mm. */
    double th = -1.2;
    while (th < th20) {
        th = fmin(th + 0.5e-3, th20);
        rx.target_position = plant_counts_from_crank(&plant, th);
        step(&plant, &rx, &tx, &tr);
    }
    for (int k = 0; k < 100; k++)
        step(&plant, &rx, &tx, &tr);
    double F_hold = tr.forming_force_N, s_hold = tr.ram_height_m;
    assert_near(F_hold, 188e3, 1e3);
    double th_up;
    assert_int_equal(kin_theta_from_s(&pc.mech.kin, s_hold + 1e-4, -1, &th_up), KIN_OK);
    rx.target_position = plant_counts_from_crank(&plant, th_up);
    for (int k = 0; k < 100; k++)
        step(&plant, &rx, &tx, &tr);
    double ds = tr.ram_height_m - s_hold;
    assert_near(ds, 1e-4, 2e-6);
    assert_near(tr.forming_force_N, F_hold - 5e8 * ds, 1e3);
    rx.target_position = plant_counts_from_crank(&plant, th20);
    for (int k = 0; k < 100; k++)
        step(&plant, &rx, &tx, &tr);
    assert_near(tr.forming_force_N, F_hold, 2e3);
}

/* Positions wrap modulo 2^32: with an encoder offset just below INT32_MAX the drive runs
 * through the wrap in CSP without a following-error fault, and counts convert back to the crank
 * angle (nearest turn) to within one count. */
static void test_plant_encoder_counts_wrap_modulo_2_32(void **state)
{
    (void)state;
    plant_config_t c = pc_ideal; /* count arithmetic: the crank angle is the motor's / ratio */
    c.n_force = 0;
    c.initial_crank_angle_rad = 0.0;
    c.encoder_offset_counts = INT32_MAX - 2000000;
    assert_int_equal(plant_init(&plant, &c), PLANT_OK);
    plant_rx_t rx;
    plant_tx_t tx;
    plant_truth_t tr;
    enable(&plant, &rx, PLANT_MODE_CSP, &tx, &tr);
    double th = 0.0, w = 1.0; /* crank rad/s: 1.5 M counts per 0.03 rad... */
    int wrapped = 0;
    int32_t prev = tx.position_actual;
    for (int k = 0; k < 300; k++) {
        th += w * 1e-3;
        rx.target_position = plant_counts_from_crank(&plant, th);
        rx.velocity_offset = (int32_t)lround(w * plant.ratio * cps(&plant));
        step(&plant, &rx, &tx, &tr);
        if (tx.position_actual < prev)
            wrapped = 1;
        prev = tx.position_actual;
        assert_int_equal(plant_state(&plant), PLANT_ST_OPERATION_ENABLED);
    }
    assert_true(wrapped);
    double back = plant_crank_from_counts(&plant, tx.position_actual, th);
    assert_near(back, tr.crank_angle_rad, 1.5 / (plant.ratio * cps(&plant)));
    assert_true(abs(tx.following_error_actual) < 2000);
}

/* Encoder noise enters the reported position (and the loop) but stays within its amplitude. */
static void test_plant_encoder_noise_stays_within_amplitude(void **state)
{
    (void)state;
    plant_config_t c = pc_ideal; /* injected noise against a rigid train's crank angle */
    c.n_force = 0;
    c.faults.encoder_noise_counts = 50;
    assert_int_equal(plant_init(&plant, &c), PLANT_OK);
    plant_rx_t rx;
    plant_tx_t tx;
    plant_truth_t tr;
    enable(&plant, &rx, PLANT_MODE_CSP, &tx, &tr);
    int32_t target = rx.target_position;
    int differ = 0;
    for (int k = 0; k < 200; k++) {
        step(&plant, &rx, &tx, &tr);
        int32_t true_c = plant_counts_from_crank(&plant, tr.crank_angle_rad);
        int32_t d = (int32_t)((uint32_t)tx.position_actual - (uint32_t)true_c);
        assert_true(abs(d) <= 51);
        differ += d != 0;
        assert_true(abs((int32_t)((uint32_t)tx.position_actual - (uint32_t)target)) < 400);
    }
    assert_true(differ > 100);
}

/* The ideal plant's envelope (no voltage limit): full torque to rated speed, constant power to
 * max speed, held above it. The drive obeys it: during a CST run at the torque limit, the torque
 * above rated speed stays on the constant-power curve (within 1 %: the current loop lags the
 * falling limit slightly). The realistic envelope has its test below. */
static void test_plant_torque_speed_envelope(void **state)
{
    (void)state;
    const double r = 1.0 / DRV_RPM_PER_RAD_S; /* rad/s per rpm */
#define pc0 pc_ideal
    assert_near(plant_torque_envelope(&pc0, 0.0), 400.0, 1e-9);
    assert_near(plant_torque_envelope(&pc0, 3000.0 * r), 400.0, 1e-9);
    assert_near(plant_torque_envelope(&pc0, -3500.0 * r), 400.0 * 3000.0 / 3500.0, 1e-9);
    assert_near(plant_torque_envelope(&pc0, 3700.0 * r), 400.0 * 3000.0 / 3700.0, 1e-9);
    assert_near(plant_torque_envelope(&pc0, 3900.0 * r), 400.0 * 3000.0 / 3700.0, 1e-9);
    plant_rx_t rx;
    plant_tx_t tx;
    plant_truth_t tr;
    init_bare(&plant);
    enable(&plant, &rx, PLANT_MODE_CST, &tx, &tr);
    rx.target_torque = 1000 * 400 / 62 + 1; /* above the limit: clamped */
    int checked = 0;
    while (plant_state(&plant) == PLANT_ST_OPERATION_ENABLED && checked < 1000) {
        step(&plant, &rx, &tx, &tr);
        double env = plant_torque_envelope(&pc0, tr.motor_speed_rpm * r);
        assert_true(tr.motor_torque_Nm <= env * 1.01);
        if (tr.motor_speed_rpm > 3100.0) {
            assert_true(tx.statusword & PLANT_SW_INTERNAL_LIMIT);
            checked++;
        }
    }
    assert_true(checked > 3);
}

/* Efficiency in the direction of power flow, checked by energy (independent of how the plant
 * solves it): on the bare press under CST, stage by stage from the motor,
 *   motoring:   dKE_mech = eta2 (eta1 (W - W_f - dKE_0) - dKE_1)
 *   generating: eta1 (eta2 (-dKE_mech) - dKE_1) = dKE_0 + W_f - W
 * with W the motor's work, W_f its viscous loss, dKE_0 the rotor + reducer inertia, dKE_1 the
 * pinion shaft. W is summed per cycle from the mean torque and the angle turned (the torque is
 * constant within 0.1 ms of a change, the speed close to linear): within 1 %; a wrong direction
 * (eta for 1/eta) is a 4 % error per stage. */
typedef struct energies {
    double W, Wf, ke0, ke1, kem;
} energies_t;

static void cst_phase(double torque_Nm, int cycles, energies_t *e)
{
    plant_rx_t rx = plant.rx;
    plant_tx_t tx;
    plant_truth_t tr;
    const drv_train_t *t = &pc0.train;
    double J0 = t->motor.rotor_inertia_kgm2 + t->stage[0].inertia_kgm2,
           J1 = t->stage[1].inertia_kgm2;
    double n0 = t->stage[0].ratio;
    double wm0 = plant.w_m, wc0 = plant.w_c, th0 = plant.theta_c;
    memset(e, 0, sizeof *e);
    rx.target_torque = (int16_t)lround(torque_Nm / (t->motor.torque_rated_Nm / 1000.0));
    double phi = plant.phi_m;
    for (int k = 0; k < cycles; k++) {
        double w_start = plant.w_m;
        step(&plant, &rx, &tx, &tr);
        e->W += tr.motor_torque_mean_Nm * (tr.motor_angle_rad - phi);
        double w_mean = 0.5 * (w_start + plant.w_m);
        e->Wf += t->motor.viscous_Nms_rad * w_mean * (tr.motor_angle_rad - phi);
        phi = tr.motor_angle_rad;
    }
    e->ke0 = 0.5 * J0 * (plant.w_m * plant.w_m - wm0 * wm0);
    e->ke1 = 0.5 * J1 * (plant.w_m * plant.w_m - wm0 * wm0) / (n0 * n0);
    e->kem = 0.5 * dyn_inertia(&pc0.mech, plant.theta_c) * plant.w_c * plant.w_c -
             0.5 * dyn_inertia(&pc0.mech, th0) * wc0 * wc0;
}

#undef pc0

static void test_plant_efficiency_follows_the_power_flow(void **state)
{
    (void)state;
    plant_rx_t rx;
    plant_tx_t tx;
    plant_truth_t tr;
    init_bare(&plant);
    enable(&plant, &rx, PLANT_MODE_CST, &tx, &tr);
    const double e1 = pc0.train.stage[0].efficiency, e2 = pc0.train.stage[1].efficiency;
    energies_t m, g;
    cst_phase(100.0, 80, &m); /* motoring: speeds up to about 280 rad/s */
    assert_int_equal(plant_state(&plant), PLANT_ST_OPERATION_ENABLED);
    double want_m = e2 * (e1 * (m.W - m.Wf - m.ke0) - m.ke1);
    print_message("motoring: dKE_mech %.1f J, from the stages %.1f J (W %.1f J)\n", m.kem, want_m,
                  m.W);
    assert_rel(m.kem, want_m, 0.01);
    cst_phase(-100.0, 40, &g); /* generating: the load drives the motor while it slows */
    assert_true(plant.w_m > 0.0);
    double lhs = e1 * (e2 * (-g.kem) - g.ke1), rhs = g.ke0 + g.Wf - g.W;
    print_message("generating: %.1f J reach the motor shaft, %.1f J accounted there\n", lhs, rhs);
    assert_rel(lhs, rhs, 0.01);
}

/* Torsional stiffness k at the crank (off by default): holding the crank at mid-stroke against
 * gravity G twists the train by G / k, plus half the backlash (gravity keeps one flank in
 * contact). G is taken from the model at the held angle; within 3 % (the drive's small position
 * error and the damping's transient are gone after 0.5 s). */
static void test_plant_compliant_train_twists_by_load_over_stiffness(void **state)
{
    (void)state;
    static const double backlash[] = {0.0, 1e-3};
    for (size_t i = 0; i < 2; i++) {
        plant_config_t c = pc_ideal; /* the spring alone: no friction to hold the crank */
        c.n_force = 0;
        c.initial_crank_angle_rad = -M_PI / 2;
        c.drive.stiffness_Nm_rad = 2e6;
        c.drive.backlash_rad = backlash[i];
        assert_int_equal(plant_init(&plant, &c), PLANT_OK);
        plant_rx_t rx;
        plant_tx_t tx;
        plant_truth_t tr;
        enable(&plant, &rx, PLANT_MODE_CSP, &tx, &tr);
        for (int k = 0; k < 500; k++)
            step(&plant, &rx, &tx, &tr);
        assert_int_equal(plant_state(&plant), PLANT_ST_OPERATION_ENABLED);
        double twist = tr.motor_angle_rad / plant.ratio - tr.crank_angle_rad;
        double G = dyn_gravity(&c.mech, tr.crank_angle_rad);
        double want = G / 2e6 + 0.5 * backlash[i] * sgn_of(G);
        print_message("stiffness 2e6 Nm/rad, backlash %.0e rad: twist %.3e rad, G/k + b/2 %.3e\n",
                      backlash[i], twist, want);
        assert_rel(twist, want, 0.03);
    }
}

/* Backlash without a spring to close it against is refused. */
static void test_plant_config_rejects_backlash_without_stiffness(void **state)
{
    (void)state;
    cfg_press_t c = ref;
    c.drive.backlash_rad = 1e-3;
    c.drive.stiffness_Nm_rad = 0.0;
    for (int k = 0; k < c.train.n_stages; k++) /* a rigid train */
        c.train.stage[k].stiffness_Nm_rad = 0.0;
    plant_config_t pc;
    assert_int_equal(plant_config_from_cfg(&pc, &c), PLANT_E_CONFIG);
    c.drive.stiffness_Nm_rad = 1e6;
    assert_int_equal(plant_config_from_cfg(&pc, &c), PLANT_OK);
}

/* ---- The realistic plant's non-idealities, each against its physics (issue 15) ------------- */

/* The stages' springs in series at the crank: 1/k = 1/(k1 r1^2) + 1/k2 (stage 1's output turns
 * r1 = 5 times the crank), the play b1 / r1 + b2; the static wind-up of that lumped spring under
 * gravity's known torque G at mid-stroke is G / k + b / 2 (one flank in contact), within 3 % (the
 * cascade's small error and the damped transient after 0.5 s; friction off: it would hold part
 * of G). */
static void test_plant_stage_springs_wind_up_by_load_over_series_stiffness(void **state)
{
    (void)state;
    const drv_stage_t *s1 = &ref.train.stage[0], *s2 = &ref.train.stage[1];
    double r1 = s2->ratio;
    double k = 1.0 / (1.0 / (s1->stiffness_Nm_rad * r1 * r1) + 1.0 / s2->stiffness_Nm_rad);
    double b = s1->backlash_rad / r1 + s2->backlash_rad;
    assert_rel(pc0.drive.stiffness_Nm_rad, k, 1e-12);
    assert_rel(pc0.drive.backlash_rad, b, 1e-12);
    plant_config_t c = pc_ideal;
    c.drive.stiffness_Nm_rad = k;
    c.drive.backlash_rad = b;
    c.n_force = 0;
    c.initial_crank_angle_rad = -M_PI / 2;
    assert_int_equal(plant_init(&plant, &c), PLANT_OK);
    plant_rx_t rx;
    plant_tx_t tx;
    plant_truth_t tr;
    enable(&plant, &rx, PLANT_MODE_CSP, &tx, &tr);
    for (int i = 0; i < 500; i++)
        step(&plant, &rx, &tx, &tr);
    double twist = tr.motor_angle_rad / plant.ratio - tr.crank_angle_rad;
    double G = dyn_gravity(&c.mech, tr.crank_angle_rad);
    double want = G / k + 0.5 * b * sgn_of(G);
    print_message("stages in series: k %.3e Nm/rad, b %.3e rad: twist %.4e rad, G/k + b/2 %.4e\n",
                  k, b, twist, want);
    assert_rel(twist, want, 0.03);
}

/* Backlash is a dead band: without gravity the crank does not move while the motor side swings
 * +-0.4 b inside the play (friction keeps it at rest: no torque reaches it), and follows once the
 * motor side moves past it (a 3 b move leaves the crank about 2.5 b on, the other flank's half
 * band behind; within 0.3 b for the spring's wind-up against friction). */
static void test_plant_backlash_is_a_dead_band_on_reversal(void **state)
{
    (void)state;
    plant_config_t c = pc_ideal;
    c.drive.stiffness_Nm_rad = pc0.drive.stiffness_Nm_rad;
    c.drive.backlash_rad = pc0.drive.backlash_rad;
    c.friction = pc0.friction;
    c.mech.g_m_s2 = 0.0;
    c.n_force = 0;
    c.initial_crank_angle_rad = -M_PI / 2;
    assert_int_equal(plant_init(&plant, &c), PLANT_OK);
    plant_rx_t rx;
    plant_tx_t tx;
    plant_truth_t tr;
    enable(&plant, &rx, PLANT_MODE_CSP, &tx, &tr);
    const double b = c.drive.backlash_rad, th0 = tr.crank_angle_rad;
    double moved = 0.0;
    for (int k = 0; k < 2000; k++) { /* two slow swings of +-0.4 b, 1 s each */
        double a = 0.4 * b * sin(2 * M_PI * k / 1000.0);
        rx.target_position = plant_counts_from_crank(&plant, -M_PI / 2 + a);
        step(&plant, &rx, &tx, &tr);
        moved = fmax(moved, fabs(tr.crank_angle_rad - th0));
    }
    print_message("backlash %.3e rad: crank moved %.3e rad while the motor swung +-0.4 b\n", b,
                  moved);
    assert_true(moved < 1e-3 * b);
    for (int k = 1; k <= 1000; k++) {
        rx.target_position = plant_counts_from_crank(&plant, -M_PI / 2 + 3 * b * k / 1000.0);
        step(&plant, &rx, &tx, &tr);
    }
    for (int k = 0; k < 300; k++)
        step(&plant, &rx, &tx, &tr);
    double on = tr.crank_angle_rad - th0;
    print_message("after a 3 b move of the motor side: crank on by %.3f b\n", on / b);
    assert_near(on, 2.5 * b, 0.3 * b);
}

/* The friction law (plant.h): at the crank (T_c + mu_r |F| + (T_s - T_c) exp(-(w/w_s)^2))
 * tanh(w/w_eps) + b w, and the guides' force times ds/dtheta, opposing the speed; evaluated at
 * speeds and loads where each term is known in closed form. */
static void test_plant_friction_follows_coulomb_stribeck_viscous(void **state)
{
    (void)state;
    const cfg_friction_t *f = &pc0.friction;
    assert_near(plant_friction_torque(&pc0, 0.0, 0.0, 0.0), 0.0, 0.0);
    /* 1 rad/s at a dead centre (ds/dtheta = 0: no guide term), no load: Coulomb + viscous
     * (the breakaway excess is exp(-400): nothing). */
    assert_near(plant_friction_torque(&pc0, 1.0, 0.0, 0.0),
                -(f->crank_coulomb_Nm + f->crank_viscous_Nms_rad), 1e-9);
    assert_near(plant_friction_torque(&pc0, -1.0, 0.0, 0.0),
                f->crank_coulomb_Nm + f->crank_viscous_Nms_rad, 1e-9);
    /* At the Stribeck speed the excess has fallen to 1/e. */
    double ws = f->crank_stribeck_rad_s;
    double want = f->crank_coulomb_Nm + (f->crank_breakaway_Nm - f->crank_coulomb_Nm) / M_E;
    assert_near(plant_friction_torque(&pc0, ws, 0.0, 0.0),
                -(want * tanh(ws / 2e-3) + f->crank_viscous_Nms_rad * ws), 1e-9);
    /* Under 265 kN the bearings add mu r F. */
    assert_near(plant_friction_torque(&pc0, 1.0, 265e3, 0.0) -
                    plant_friction_torque(&pc0, 1.0, 0.0, 0.0),
                -f->crank_load_m * 265e3, 1e-9);
    /* Guides at ds/dtheta = 0.05 m/rad and 1 rad/s: (F_gc + c v) s', v = 0.05 m/s. */
    assert_near(
        plant_friction_torque(&pc0, 1.0, 0.0, 0.05) - plant_friction_torque(&pc0, 1.0, 0.0, 0.0),
        -(f->guide_coulomb_N * tanh(0.05 / 2e-4) + f->guide_viscous_Ns_m * 0.05) * 0.05, 1e-9);
}

/* The voltage-limited envelope at three speeds: full torque at 1000 rpm (the bus allows more
 * current than the limit there), and at 3000 and 3700 rpm the torque whose current satisfies
 * the voltage equation U^2 = (E + R I)^2 + (X I)^2 exactly (U = 565 / sqrt 6 V, E = k_e w,
 * X = p w L); braking keeps more than motoring. The drive obeys it: a CST run at the limit stays
 * on it (within 1 %: the current loop lags the falling limit). */
static void test_plant_voltage_limited_envelope_at_three_speeds(void **state)
{
    (void)state;
    const drv_motor_t *m = &pc0.train.motor;
    const double r = 1.0 / DRV_RPM_PER_RAD_S, U = pc0.drive.dc_bus_V / sqrt(6.0);
    assert_near(plant_torque_envelope(&pc0, 1000 * r), pc0.drive.torque_limit_Nm, 1e-9);
    static const double rpm[] = {3000, 3700};
    for (int i = 0; i < 2; i++) {
        double w = rpm[i] * r, T = plant_torque_envelope(&pc0, w);
        double I = T / m->torque_constant_Nm_A, E = m->back_emf_V_s_rad * w;
        double X = m->pole_pairs * w * m->inductance_H;
        double lhs = (E + m->resistance_ohm * I) * (E + m->resistance_ohm * I) + X * X * I * I;
        print_message("envelope at %.0f rpm: %.1f Nm motoring, %.1f Nm braking\n", rpm[i], T,
                      plant_braking_envelope(&pc0, w));
        assert_rel(lhs, U * U, 1e-9);
        assert_true(T < pc0.drive.torque_limit_Nm);
        assert_true(plant_braking_envelope(&pc0, w) > T);
    }
    assert_true(plant_torque_envelope(&pc0, 3700 * r) < plant_torque_envelope(&pc0, 3000 * r));
    /* The command obeys the envelope; the torque lags it through the current loop (and the
     * delay, off here: it has its own test) while the bare train accelerates at full torque
     * through the steep part of the curve: measured at most 1.5 % above it, bound 2 %. */
    plant_config_t c = pc0;
    c.drive.delay_s = 0.0;
    c.mech.g_m_s2 = 0.0;
    c.n_force = 0;
    c.initial_crank_angle_rad = -M_PI / 2;
    assert_int_equal(plant_init(&plant, &c), PLANT_OK);
    plant_rx_t rx;
    plant_tx_t tx;
    plant_truth_t tr;
    enable(&plant, &rx, PLANT_MODE_CST, &tx, &tr);
    rx.target_torque = 1000 * 400 / 62 + 1;
    int checked = 0;
    double worst = 0.0;
    while (plant_state(&plant) == PLANT_ST_OPERATION_ENABLED && checked < 200) {
        step(&plant, &rx, &tx, &tr);
        double env = plant_torque_envelope(&c, tr.motor_speed_rpm * r);
        worst = fmax(worst, tr.motor_torque_Nm / env);
        if (tr.motor_speed_rpm > 2500.0)
            checked++;
    }
    print_message("CST at the limit: torque at most %.2f %% of the envelope\n", worst * 100);
    assert_true(worst <= 1.02);
    assert_true(checked > 10);
}

/* Frame stretch: the ram's true height is the kinematic one plus F / k_frame, and the ram scale
 * reads the true height to its resolution (whole 0.1 um counts, within half a count plus the
 * 0.05 um noise). Pressing the deep-drawing blank on the realistic plant. */
static void test_plant_frame_stretches_and_the_scale_reads_the_true_ram(void **state)
{
    (void)state;
    plant_config_t c = pc0;
    const cfg_workpiece_t *w = &ref.workpiece;
    assert_int_equal(plant_config_set_force(&c, w->n_points, w->height_m, w->force_N), PLANT_OK);
    c.initial_crank_angle_rad = -1.2;
    assert_int_equal(plant_init(&plant, &c), PLANT_OK);
    plant_rx_t rx;
    plant_tx_t tx;
    plant_truth_t tr;
    enable(&plant, &rx, PLANT_MODE_CSV, &tx, &tr);
    rx.target_velocity = (int32_t)lround(0.5 * plant.ratio * cps(&plant));
    double F_max = 0.0, res = c.sensors.ram_scale_resolution_m;
    for (int k = 0; k < 3000 && plant_crank_angle(&plant) < 0.0; k++) {
        step(&plant, &rx, &tx, &tr);
        double stretch = tr.ram_height_m - tr.ram_height_kin_m;
        assert_near(stretch, tr.forming_force_N / c.frame.stiffness_N_m, 1e-12);
        double reading = tx.ram_encoder_nm * 1e-9;
        assert_near(fmod(fabs((double)tx.ram_encoder_nm), res * 1e9), 0.0, 1e-6);
        assert_near(reading, tr.ram_height_m, 0.5 * res + c.sensors.ram_scale_noise_m + 1e-12);
        F_max = fmax(F_max, tr.forming_force_N);
    }
    print_message("frame: %.1f kN peak stretches the frame %.1f um\n", F_max / 1e3,
                  F_max / c.frame.stiffness_N_m * 1e6);
    assert_true(F_max > 200e3);
}

/* The torque command's delay: in a CST step the current loop sees the command delay_s later;
 * the first cycle's mean torque is the discrete first-order response started n_delay sub-steps
 * late (computed here from the same recurrence: alpha = 1 - exp(-2 pi f dt)). */
static void test_plant_drive_delay_holds_the_torque_back(void **state)
{
    (void)state;
    plant_config_t c = pc_ideal;
    c.drive.delay_s = pc0.drive.delay_s;
    c.mech.g_m_s2 = 0.0;
    c.n_force = 0;
    c.initial_crank_angle_rad = -M_PI / 2;
    assert_int_equal(plant_init(&plant, &c), PLANT_OK);
    plant_rx_t rx;
    plant_tx_t tx;
    plant_truth_t tr;
    enable(&plant, &rx, PLANT_MODE_CST, &tx, &tr);
    rx.target_torque = 1000; /* rated torque, 62 Nm */
    step(&plant, &rx, &tx, &tr);
    int N = c.substeps, nd = (int)lround(c.drive.delay_s * N / c.period_s);
    double dt = c.period_s / N, alpha = 1.0 - exp(-2.0 * M_PI * c.drive.current_bandwidth_hz * dt);
    double tau = 0.0, sum = 0.0;
    for (int i = 0; i < N; i++) {
        tau += alpha * ((i >= nd ? 62.0 : 0.0) - tau);
        sum += tau;
    }
    print_message("delay %d sub-steps: first cycle's mean torque %.3f Nm, expected %.3f Nm\n", nd,
                  tr.motor_torque_mean_Nm, sum / N);
    assert_true(nd >= 1);
    assert_near(tr.motor_torque_mean_Nm, sum / N, 1e-9);
}

/* Changing the mismatch at run time keeps the crank speed continuous (the momentum is rescaled),
 * so the drive sees a load change, not a jump in speed. */
static void test_plant_runtime_mismatch_keeps_speed_continuous(void **state)
{
    (void)state;
    plant_rx_t rx;
    plant_tx_t tx;
    plant_truth_t tr;
    init_bare(&plant);
    enable(&plant, &rx, PLANT_MODE_CSV, &tx, &tr);
    rx.target_velocity = (int32_t)lround(200.0 * cps(&plant));
    for (int k = 0; k < 100; k++)
        step(&plant, &rx, &tx, &tr);
    double w0 = plant.w_c;
    plant_faults_t f = plant.cfg.faults;
    f.mismatch_pct = 50.0;
    plant_set_faults(&plant, &f);
    assert_near(plant.p_c / (dyn_inertia(&plant.mech_true, plant.theta_c) + plant.B_c), w0,
                1e-12 * fabs(w0));
    step(&plant, &rx, &tx, &tr);
    assert_near(plant.w_c, w0, 0.01 * w0);
}

/* ---- Frame synchronisation (press-plant --mode realtime) --------------------------------------
 */

/* The drive runs one cycle per master frame: in order they run, a duplicate or a frame for a
 * cycle the drive's clock gave up on is stale, skipped cycles run as missing first (at most
 * PLANT_SYNC_MAX_CATCH_UP). A restarted master (new identity, counter from 0 again) is run from
 * its first frame: judged against the old master's cycles its frames were all stale until its
 * counter passed the old one (found by test_fault_runtime-killed: the restarted runtime's frames
 * were dropped for 4.3 s, its watchdog lost the link while it walked the drive out of Fault). */
static void test_plant_sync_runs_frames_in_order_and_follows_a_restarted_master(void **state)
{
    (void)state;
    plant_sync_t s;
    plant_sync_init(&s);
    unsigned miss = 99;
    const uint64_t A = 0x1111, B = 0x2222;
    for (uint64_t c = 0; c < 5000; c++) {
        assert_int_equal(plant_sync_frame(&s, c, A, &miss), PLANT_SYNC_RUN);
        assert_int_equal(miss, 0);
    }
    assert_int_equal(plant_sync_frame(&s, 4999, A, &miss), PLANT_SYNC_STALE); /* duplicate */
    /* The clock gives up on 5000 and 5001; their frames come late and are stale, 5002 runs. */
    plant_sync_missing(&s);
    plant_sync_missing(&s);
    assert_int_equal(plant_sync_frame(&s, 5000, A, &miss), PLANT_SYNC_STALE);
    assert_int_equal(plant_sync_frame(&s, 5001, A, &miss), PLANT_SYNC_STALE);
    assert_int_equal(plant_sync_frame(&s, 5002, A, &miss), PLANT_SYNC_RUN);
    assert_int_equal(miss, 0);
    /* Frames 5003-5005 never arrived: three missing cycles before 5006; a long gap catches up
     * at most PLANT_SYNC_MAX_CATCH_UP. */
    assert_int_equal(plant_sync_frame(&s, 5006, A, &miss), PLANT_SYNC_RUN);
    assert_int_equal(miss, 3);
    assert_int_equal(plant_sync_frame(&s, 5106 + PLANT_SYNC_MAX_CATCH_UP + 10, A, &miss),
                     PLANT_SYNC_RUN);
    assert_int_equal(miss, PLANT_SYNC_MAX_CATCH_UP);
    assert_int_equal(s.stale, 3);
    /* The master dies; the drive's clock runs on for a while (4000 cycles more). */
    for (int k = 0; k < 4000; k++)
        plant_sync_missing(&s);
    /* A restarted master: every frame from its first runs. */
    for (uint64_t c = 0; c < 100; c++) {
        assert_int_equal(plant_sync_frame(&s, c, B, &miss), PLANT_SYNC_RUN);
        assert_int_equal(miss, 0);
    }
    assert_int_equal(s.new_masters, 1);
    assert_int_equal(plant_sync_frame(&s, 99, B, &miss), PLANT_SYNC_STALE);
    /* The same identity with its counter far back (a master reset in place) is new too; a frame
     * a little behind the last one is only late. */
    assert_int_equal(plant_sync_frame(&s, 99 - PLANT_SYNC_RESTART_CYCLES + 1, B, &miss),
                     PLANT_SYNC_STALE);
    assert_int_equal(plant_sync_frame(&s, 10, B, &miss), PLANT_SYNC_RUN);
    assert_int_equal(miss, 0);
    assert_int_equal(s.new_masters, 2);
    assert_int_equal(plant_sync_frame(&s, 11, B, &miss), PLANT_SYNC_RUN);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_plant_enables_through_the_cia402_sequence),
        cmocka_unit_test(test_plant_velocity_step_settles_with_bounded_overshoot),
        cmocka_unit_test(test_plant_position_step_is_first_order_without_overshoot),
        cmocka_unit_test(test_plant_free_mechanism_conserves_energy),
        cmocka_unit_test(test_plant_tracks_soft_motion_with_feedforward),
        cmocka_unit_test(test_plant_tracks_soft_motion_despite_mismatch_and_scatter),
        cmocka_unit_test(test_plant_following_error_window_faults),
        cmocka_unit_test(test_plant_overspeed_faults_and_ramps_down),
        cmocka_unit_test(test_plant_i2t_overload_faults_at_the_thermal_time),
        cmocka_unit_test(test_plant_extrapolates_missing_frames_with_the_masters_speed),
        cmocka_unit_test(test_plant_process_data_loss_quick_stops_then_faults),
        cmocka_unit_test(test_plant_fault_reset_needs_a_rising_edge),
        cmocka_unit_test(test_plant_quick_stop_ramps_to_switch_on_disabled),
        cmocka_unit_test(test_plant_injected_fault_at_cycle),
        cmocka_unit_test(test_plant_workpiece_force_scatter_and_no_blank),
        cmocka_unit_test(test_plant_workpiece_unloads_elastically),
        cmocka_unit_test(test_plant_encoder_counts_wrap_modulo_2_32),
        cmocka_unit_test(test_plant_encoder_noise_stays_within_amplitude),
        cmocka_unit_test(test_plant_torque_speed_envelope),
        cmocka_unit_test(test_plant_efficiency_follows_the_power_flow),
        cmocka_unit_test(test_plant_compliant_train_twists_by_load_over_stiffness),
        cmocka_unit_test(test_plant_config_rejects_backlash_without_stiffness),
        cmocka_unit_test(test_plant_runtime_mismatch_keeps_speed_continuous),
        cmocka_unit_test(test_plant_stage_springs_wind_up_by_load_over_series_stiffness),
        cmocka_unit_test(test_plant_backlash_is_a_dead_band_on_reversal),
        cmocka_unit_test(test_plant_friction_follows_coulomb_stribeck_viscous),
        cmocka_unit_test(test_plant_voltage_limited_envelope_at_three_speeds),
        cmocka_unit_test(test_plant_frame_stretches_and_the_scale_reads_the_true_ram),
        cmocka_unit_test(test_plant_drive_delay_holds_the_torque_back),
        cmocka_unit_test(test_plant_sync_runs_frames_in_order_and_follows_a_restarted_master),
    };
    return cmocka_run_group_tests(tests, setup, NULL);
}
