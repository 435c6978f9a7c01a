/* test_fault_cell: the cell-level fault scenarios of issue 10, each against the real processes
 * (press-plant and press-runtime from BIN_DIR, on a DDS domain of their own, loopback config).
 *
 *   test_fault_cell SCENARIO BIN_DIR SOURCE_DIR WORK_DIR
 *
 * Scenarios (one CTest test each, tests/faults.cmake):
 *   plant-killed     SIGKILL the plant mid-stroke: watchdog within 3 cycles, ErrorStop, alarm;
 *                    restart the plant, reset, home and run without restarting the runtime.
 *   runtime-killed   SIGKILL the runtime mid-stroke: the drive detects the loss of process data
 *                    after pd_loss_cycles and quick-stops; the stopping distance matches the
 *                    ramp; the restarted runtime reloads its profiles, reports the drive fault
 *                    and recovers on reset.
 *   frame-loss       1 % of frames dropped and some delayed: strokes complete, misses counted;
 *                    then a burst longer than the watchdog limit trips it.
 *   overload         tonnage: the workpiece force (plant --force-scale) crosses the envelope.
 *   following-error  plant parameter mismatch: the ram's following error leaves its window.
 *   estop-forming    emergency stop while the ram forms the part.
 *   hostile          malformed and hostile profiles and commands against a live, running cell.
 *
 * The numbers each scenario measures are printed ("measured: ...") for the README table
 * (tests/faults/README-faults.md). */
#include <math.h>
#include <setjmp.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <unistd.h>

#include "faults/fx.h"
#include "press/kin.h"

/* ---- small helpers ------------------------------------------------------------------------- */

static void start_plant(fx_t *fx, const char *mode, const char *const *extra)
{
    const char *args[40] = {"--mode", mode};
    int n = 2;
    for (int i = 0; extra != NULL && extra[i] != NULL && n < 38; i++)
        args[n++] = extra[i];
    args[n] = NULL;
    fx->plant = fx_spawn(fx, "plant", "press-plant", args);
}

static void start_runtime(fx_t *fx, const char *mode, const char *record, const char *const *extra)
{
    char state[1024], rec[1024];
    fx_path(fx, "state", state, sizeof state);
    fx_path(fx, record, rec, sizeof rec);
    const char *args[40] = {"--mode", mode, "--state-dir", state, "--record", rec};
    int n = 6;
    for (int i = 0; extra != NULL && extra[i] != NULL && n < 38; i++)
        args[n++] = extra[i];
    args[n] = NULL;
    fx->runtime = fx_spawn(fx, "runtime", "press-runtime", args);
}

/* Plant and runtime, the client, `profile` uploaded and active, the axis powered and homed: the
 * starting point of most scenarios. `mode` is "lockstep", "realtime", or "rt-answer": the
 * runtime on its 1 kHz clock and the plant answering every frame as it comes (plant lockstep),
 * like an EtherCAT slave that processes the frame on the fly; or "lockstep-paced": lockstep at
 * most LOCKSTEP_PACE x real time, for the scenarios that act on the moving press from outside
 * (a command's wall-clock latency must not pass for a whole stroke on a fast machine). */
#define LOCKSTEP_PACE "5"
static void start_cell(fx_t *fx, const char *mode, const char *const *plant_args,
                       const char *profile)
{
    int answer = strcmp(mode, "rt-answer") == 0, paced = strcmp(mode, "lockstep-paced") == 0;
    const char *pace[] = {"--lockstep-max-speed", LOCKSTEP_PACE, NULL};
    if (paced)
        mode = "lockstep";
    /* The plant presses the blank the profile declares (--profile), as press-cell runs it. */
    char prof[1024];
    snprintf(prof, sizeof prof, "%s/%s", fx->src, profile);
    const char *args[40] = {"--profile", prof};
    int n = 2;
    for (int i = 0; plant_args != NULL && plant_args[i] != NULL && n < 38; i++)
        args[n++] = plant_args[i];
    args[n] = NULL;
    start_plant(fx, answer ? "lockstep" : mode, args);
    start_runtime(fx, answer ? "realtime" : mode, "runtime.csv", paced ? pace : NULL);
    fx_client(fx, 15.0);
    fx_upload(fx, profile, true);
    fx_power_home(fx);
}

static bool state_in_motion(const press_PressState *s, const void *arg)
{
    const double *phase = arg;
    return s->axis_state == press_AXIS_SYNCHRONIZED_MOTION && s->stroke_phase >= phase[0] &&
           s->stroke_phase <= phase[1];
}

static bool state_fast(const press_PressState *s, const void *arg)
{
    const double *w = arg;
    return s->axis_state == press_AXIS_SYNCHRONIZED_MOTION && fabs(s->crank_speed_act_rad_s) >= *w;
}

static bool status_strokes_at_least(const press_RuntimeStatus *s, const void *arg)
{
    return s->stroke_count >= *(const unsigned long *)arg && s->axis_state == press_AXIS_STANDSTILL;
}

static bool status_error_stop(const press_RuntimeStatus *s, const void *arg)
{
    (void)arg;
    return s->axis_state == press_AXIS_ERROR_STOP;
}

static bool status_not_error(const press_RuntimeStatus *s, const void *arg)
{
    (void)arg;
    return s->axis_state == press_AXIS_DISABLED || s->axis_state == press_AXIS_STANDSTILL;
}

static bool status_drive_seen(const press_RuntimeStatus *s, const void *arg)
{
    (void)arg;
    return strcmp(s->drive_state, "Unknown") != 0 && strcmp(s->drive_state, "unknown") != 0 &&
           s->drive_state[0] != '\0' && s->statusword != 0;
}

/* Reset an ErrorStop and bring the axis back to homed Standstill. */
static void reset_power_home(fx_t *fx)
{
    fx_cmd(fx, press_CMD_RESET, 0, false, NULL, true, NULL);
    fx_wait_status(fx, status_not_error, NULL, 10.0, "axis out of ErrorStop after reset");
    if (fx->cl.status.axis_state == press_AXIS_DISABLED)
        fx_cmd(fx, press_CMD_POWER_ON, 0, false, NULL, true, NULL);
    fx_wait_axis(fx, press_AXIS_STANDSTILL, -1, 10.0);
    fx_cmd(fx, press_CMD_HOME, 0, false, NULL, true, NULL);
    fx_wait_axis(fx, press_AXIS_STANDSTILL, 1, 30.0);
}

/* Runs `n` strokes (start count n, or one stroke for n = 1) and waits until they are done. */
static void run_strokes(fx_t *fx, unsigned long n, double timeout_s)
{
    client_poll_status(&fx->cl);
    unsigned long want = (unsigned long)fx->cl.status.stroke_count + n;
    fx_cmd(fx, press_CMD_START, n == 1 ? 0u : (uint32_t)n, false, NULL, true, NULL);
    fx_wait_status(fx, status_strokes_at_least, &want, timeout_s, "the strokes to complete");
}

/* The last record cycle before `before` whose feedback was fresh: while the crank moves every
 * fresh input changes the measured crank angle, a missing one leaves it as it was (the runtime
 * keeps the last inputs). */
static long last_fresh_cycle(const fx_record_t *r, unsigned long long before)
{
    long best = -1;
    for (size_t i = 1; i < r->n && r->cycle[i] < before; i++)
        if (r->crank_act[i] != r->crank_act[i - 1])
            best = (long)r->cycle[i];
    return best;
}

static double wrap_pi(double a)
{
    return a - 2.0 * M_PI * floor((a + M_PI) / (2.0 * M_PI));
}

/* ---- 1. plant killed ----------------------------------------------------------------------- */

static int plant_killed(fx_t *fx, const char *mode)
{
    /* Lockstep: the config's watchdog (3 cycles), issue 10's figure. Realtime: the thresholds
     * for the kernel (fx_rt_limits: widened on one without PREEMPT_RT, where the recovery's
     * homing and stroke would otherwise trip on scheduling stalls); detection is checked
     * against the watchdog the runtime was given. */
    int rt = strcmp(mode, "realtime") == 0;
    fx_rt_limits_t lim = {.watchdog_cycles = (unsigned)fx->cfg.runtime.watchdog_cycles};
    if (rt)
        fx_rt_limits(fx, &lim);
    const char *pargs[] = {"--pd-loss-cycles", lim.pd_loss_arg, NULL};
    const char *rargs[] = {"--watchdog-cycles", lim.watchdog_arg, NULL};
    start_plant(fx, mode, rt ? pargs : NULL);
    start_runtime(fx, mode, "runtime.csv", rt ? rargs : NULL);
    fx_client(fx, 15.0);
    fx_upload(fx, "profiles/soft-motion.json", true);
    fx_power_home(fx);
    fx_cmd(fx, press_CMD_START, 0, true, NULL, true, NULL);
    /* Mid-stroke: in the approach, well before the touch (stroke phase 0.05-0.12 of 3 s). */
    double phase[2] = {0.05, 0.12};
    fx_wait_press_state(fx, state_in_motion, phase, 20.0, "synchronized motion mid-stroke");
    size_t alarm_from = fx_n(&fx->alarm);
    fx->injected = true;
    fx_kill(fx, fx->plant);
    fx->plant = -1;
    /* Where the crank stopped: the runtime's last measurement (homed: its angle is the true
     * crank angle). */
    const press_PressState *ls = fx_last_state(fx);
    FX_CHECK(fx, ls != NULL, "no PressState seen");
    double last_angle = ls->crank_angle_act_rad;
    printf("  plant killed at crank angle %.4f rad\n", last_angle);

    const press_Alarm *a = fx_wait_alarm(fx, 6 /* SUP_WATCHDOG */, alarm_from, 5.0);
    unsigned long long alarm_cycle = a->cycle;
    FX_CHECK(fx, strstr(a->message, "feedback") != NULL || strstr(a->message, "watchdog"),
             "the watchdog alarm does not name its cause: '%s'", a->message);
    fx_wait_status(fx, status_error_stop, NULL, 5.0, "ErrorStop after the plant died");

    /* Detection: cycles from the last fresh feedback to the alarm, from the runtime's record
     * (flushed at 10 Hz: wait for it). */
    fx_sleep_ms(400);
    fx_record_t r;
    char rec[1024];
    fx_record_load(fx, fx_path(fx, "runtime.csv", rec, sizeof rec), &r);
    long fresh = last_fresh_cycle(&r, alarm_cycle);
    FX_CHECK(fx, fresh >= 0, "no fresh feedback before the alarm in the record");
    long det = (long)alarm_cycle - fresh;
    long ia = fx_record_find(&r, alarm_cycle);
    FX_CHECK(fx, ia >= 0, "alarm cycle %llu not in the record", alarm_cycle);
    long wd = (long)lim.watchdog_cycles;
    printf("measured: plant-killed (%s): last fresh feedback cycle %ld, watchdog alarm cycle "
           "%llu: detected after %ld cycles (watchdog %ld); record axis at the alarm %d\n",
           mode, fresh, alarm_cycle, det, wd, r.axis[ia]);
    /* The watchdog counts the cycles without fresh feedback after the last fresh one: it trips
     * on the wd-th, neither earlier (a trip before the limit would be a false one) nor later. */
    fx_defer(fx, det == wd, "watchdog detection took %ld cycles (watchdog %ld)", det, wd);
    FX_CHECK(fx, r.axis[ia] == press_AXIS_ERROR_STOP,
             "the record of the alarm cycle shows axis %d, not ErrorStop", r.axis[ia]);
    fx_record_free(&r);

    /* The plant comes back (a rebooted drive, the crank where it stopped); the same runtime
     * resets, homes and runs. */
    char ang[32];
    snprintf(ang, sizeof ang, "%.6f", wrap_pi(last_angle));
    const char *again[] = {"--initial-angle", ang, "--pd-loss-cycles", lim.pd_loss_arg, NULL};
    if (!rt)
        again[2] = NULL;
    start_plant(fx, mode, again);
    pid_t rt_pid = fx->runtime;
    if (strcmp(mode, "lockstep") == 0) {
        /* In lockstep a resting runtime runs no cycles, so it meets the new drive on reset. */
        reset_power_home(fx);
    } else {
        fx_wait_status(fx, status_drive_seen, NULL, 15.0, "the runtime to see the new drive");
        reset_power_home(fx);
    }
    run_strokes(fx, 1, 30.0);
    FX_CHECK(fx, fx_alive(rt_pid) && fx->runtime == rt_pid, "the runtime did not survive");
    printf("  after the plant restart: reset, home and one stroke done by the same runtime (pid "
           "%d)\n",
           (int)rt_pid);
    fx_deferred(fx);
    return 0;
}

/* ---- 2. runtime killed --------------------------------------------------------------------- */

static long truth_at(fx_t *fx, double t_s)
{
    size_t n = fx_n(&fx->truth);
    long best = -1;
    double bd = 1e9;
    for (size_t i = 0; i < n; i++) {
        double d = fabs(FX_AT(&fx->truth, press_PlantTruth, i)->sim_time_s - t_s);
        if (d < bd) {
            bd = d;
            best = (long)i;
        }
    }
    return best;
}

static bool status_has_fault(const press_RuntimeStatus *s, const void *arg)
{
    return s->drive_error_code == *(const unsigned *)arg;
}

static int runtime_killed(fx_t *fx)
{
    /* What is tested is the drive's loss detection (after the pd_loss_cycles it was given), its
     * quick stop, and the restart. On a kernel without PREEMPT_RT both thresholds are the
     * widened ones press-cell uses there (fx_rt_limits), because single stalls of several
     * milliseconds on such a machine would trip the 5-cycle loss detection and the 3-cycle
     * watchdog during the set-up or the recovery without any fault. */
    fx_rt_limits_t lim;
    fx_rt_limits(fx, &lim);
    /* No blank: the stopping distance is then the drive's ramp alone (a forming force would
     * shorten it). */
    const char *pargs[] = {"--no-blank", "--pd-loss-cycles", lim.pd_loss_arg, NULL};
    start_plant(fx, "realtime", pargs);
    const char *rargs[] = {"--watchdog-cycles", lim.watchdog_arg, NULL};
    start_runtime(fx, "realtime", "runtime.csv", rargs);
    fx_client(fx, 15.0);
    fx_upload(fx, "profiles/soft-motion.json", false);
    fx_upload(fx, "profiles/crank.json", true);
    fx_power_home(fx);
    fx_cmd(fx, press_CMD_START, 0, true, NULL, true, NULL);
    /* crank.json turns the crank at a constant 6.98 rad/s: the stop starts from a known speed. */
    double w_min = 6.5;
    fx_wait_press_state(fx, state_fast, &w_min, 20.0, "the crank at speed");
    fx_observe_process_data(fx);
    fx_sleep_ms(200);
    /* From a little before the kill, so that the last fresh exchange is in the window. */
    size_t in_from = fx_n(&fx->in);
    in_from = in_from > 200 ? in_from - 200 : 0;
    fx->injected = true;
    fx_kill(fx, fx->runtime);
    fx->runtime = -1;
    client_fini(&fx->cl);
    fx->cl_open = false;

    /* The drive: the echoed cycle stops advancing; pd_loss_cycles later the fault reaction
     * (quick-stop ramp) starts; then Fault with the ram at rest. */
    double t_end = fx_now_s() + 5.0;
    long i_fresh = -1, i_react = -1, i_fault = -1;
    for (;;) {
        size_t n = fx_n(&fx->in);
        i_fresh = i_react = i_fault = -1;
        for (size_t i = in_from; i < n; i++) {
            const press_DriveInputs *s = FX_AT(&fx->in, press_DriveInputs, i);
            if (i > in_from &&
                s->cycle_echo != FX_AT(&fx->in, press_DriveInputs, i - 1)->cycle_echo &&
                i_react < 0)
                i_fresh = (long)i;
            if (i_react < 0 && fx_sw_fault_reaction(s->statusword))
                i_react = (long)i;
            if (i_react >= 0 && fx_sw_fault(s->statusword)) {
                i_fault = (long)i;
                break;
            }
        }
        if (i_fault >= 0)
            break;
        FX_CHECK(fx, fx_now_s() < t_end,
                 "the drive did not fault after the runtime died (reaction seen: %s)",
                 i_react >= 0 ? "yes" : "no");
        fx_sleep_ms(20);
    }
    fx_sleep_ms(300); /* the ram at rest for a while */
    FX_CHECK(fx, i_fresh >= 0, "no fresh exchange seen before the kill");
    const press_DriveInputs *df = FX_AT(&fx->in, press_DriveInputs, i_fresh);
    const press_DriveInputs *dr = FX_AT(&fx->in, press_DriveInputs, i_react);
    const press_DriveInputs *dz = FX_AT(&fx->in, press_DriveInputs, i_fault);
    long missed = (long)dr->frames_missed - (long)df->frames_missed;
    long cycles = (long)((dr->drive_time_ns - df->drive_time_ns) / 1000000ull);
    int pd_loss = (int)lim.pd_loss_cycles;
    printf("measured: runtime-killed: drive fault reaction after %ld missed frames (%ld cycles "
           "after the last fresh one; pd_loss_cycles %d), error 0x%04X\n",
           missed, cycles, pd_loss, (unsigned)dz->error_code);
    fx_defer(fx, missed == pd_loss, "the drive reacted after %ld missed frames, configured %d",
             missed, pd_loss);
    fx_defer(fx, dz->error_code == 0x8130u, "drive error 0x%04X, expected 0x8130 (process data)",
             (unsigned)dz->error_code);

    /* Stopping distance. The ramp starts at the beginning of the reaction's cycle, from the
     * speed at the end of the cycle before (PlantTruth of that instant). */
    double T = fx->cfg.runtime.period_s;
    double t_react_end = (double)dr->drive_time_ns * 1e-9;
    long i0 = truth_at(fx, t_react_end - T);
    FX_CHECK(fx, i0 >= 0, "no PlantTruth");
    const press_PlantTruth *p0 = FX_AT(&fx->truth, press_PlantTruth, i0);
    size_t nt = fx_n(&fx->truth);
    const press_PlantTruth *pe = FX_AT(&fx->truth, press_PlantTruth, nt - 1);
    double dt0 = p0->sim_time_s - (t_react_end - T);
    double th0 = p0->crank_angle_rad - p0->crank_speed_rad_s * dt0; /* observer missed it */
    double w0 = p0->crank_speed_rad_s;
    double a_c = fx->cfg.drive.quick_stop_decel_rad_s2 / drv_ratio_total(&fx->cfg.train);
    double expect = w0 * w0 / (2.0 * a_c);
    double dist = fabs(pe->crank_angle_rad - th0);
    /* Tolerance: the velocity loop follows the ramp with a lag of about 1/(its crossover,
     * 930 rad/s) ~ 1 ms, i.e. w0 x 1 ms of extra travel; the drive's "at rest" ends the ramp at
     * up to STOP_SPEED; and the start instant is known to the sub-step. Five per cent of the
     * expected distance plus two cycles of travel at w0 covers these with margin; a drive that
     * did not ramp (coasting against friction) or ramped at another rate misses by far more. */
    double tol = 0.05 * expect + 2.0 * T * w0;
    printf("measured: runtime-killed: crank speed at the stop %.3f rad/s, stopping distance %.4f "
           "rad at the crank, expected w^2/(2a) = %.4f rad (a = %.2f rad/s^2), difference %.4f "
           "rad (tolerance %.4f); final speed %.2e rad/s\n",
           w0, dist, expect, a_c, dist - expect, tol, pe->crank_speed_rad_s);
    fx_defer(fx, fabs(pe->crank_speed_rad_s) < 1e-3, "the ram is not at rest (%.4f rad/s)",
             pe->crank_speed_rad_s);
    fx_defer(fx, fabs(dist - expect) <= tol,
             "stopping distance %.4f rad, expected %.4f +- %.4f rad", dist, expect, tol);

    /* Leftovers a kill can leave in the store: a temporary file (a write in progress) and a torn
     * profile written by something that did not write atomically. The restarted runtime must
     * reload the good ones, ignore the temporary file and refuse the torn one with a reason. */
    char p[1100];
    FILE *f = fopen(fx_path(fx, "state/profiles/crank.json.tmp.99999", p, sizeof p), "w");
    FX_CHECK(fx, f != NULL, "%s", p);
    fputs("{\"format_version\": 1, \"name\": \"cra", f);
    fclose(f);
    f = fopen(fx_path(fx, "state/profiles/torn.json", p, sizeof p), "w");
    FX_CHECK(fx, f != NULL, "%s", p);
    fputs("{\"format_version\": 1, \"name\": \"torn\", \"mode\": \"rot", f);
    fclose(f);

    start_runtime(fx, "realtime", "runtime2.csv", rargs);
    fx_client(fx, 15.0);
    unsigned code = 0x8130u;
    const press_RuntimeStatus *s =
        fx_wait_status(fx, status_has_fault, &code, 10.0, "the drive's fault 0x8130 reported");
    printf("  restarted runtime: active '%s', stored '%s', drive %s error 0x%04X\n",
           s->active_profile, s->stored_profiles, s->drive_state, (unsigned)s->drive_error_code);
    FX_CHECK(fx, strcmp(s->active_profile, "crank") == 0, "active profile '%s', expected crank",
             s->active_profile);
    FX_CHECK(fx, strstr(s->stored_profiles, "crank") && strstr(s->stored_profiles, "soft-motion"),
             "stored profiles '%s' lack crank or soft-motion", s->stored_profiles);
    FX_CHECK(fx, strstr(s->stored_profiles, ".tmp") == NULL,
             "the temporary file is listed as a profile: '%s'", s->stored_profiles);
    const press_Alarm *a = fx_wait_alarm(fx, 7 /* SUP_DRIVE_FAULT */, 0, 5.0);
    FX_CHECK(fx, strstr(a->message, "0x8130") != NULL,
             "the drive-fault alarm does not give the "
             "code: '%s'",
             a->message);
    press_CommandResult res;
    fx_cmd(fx, press_CMD_SELECT, 0, false, "torn", false, &res);
    reset_power_home(fx);
    run_strokes(fx, 2, 30.0);
    client_poll_status(&fx->cl);
    FX_CHECK(fx, strcmp(fx->cl.status.active_profile, "crank") == 0,
             "active profile changed to '%s'", fx->cl.status.active_profile);
    printf("  recovered: reset, home and 2 strokes of crank after the restart\n");
    fx_deferred(fx);
    return 0;
}

/* ---- 3. frame loss and delay --------------------------------------------------------------- */

static unsigned long plant_count(fx_t *fx, const char *what)
{
    char p[1024], line[512];
    FILE *f = fopen(fx_path(fx, "plant.log", p, sizeof p), "r");
    FX_CHECK(fx, f != NULL, "%s", p);
    unsigned long v = 0;
    int found = 0;
    while (fgets(line, sizeof line, f) != NULL) {
        char *at = strstr(line, what);
        if (at == NULL)
            continue;
        /* "..., 91 dropped, 14 delayed, ...": the number before the word. */
        char *q = at;
        while (q > line && q[-1] == ' ')
            q--;
        while (q > line && q[-1] >= '0' && q[-1] <= '9')
            q--;
        v = strtoul(q, NULL, 10);
        found = 1;
    }
    fclose(f);
    FX_CHECK(fx, found, "the plant log has no '%s' count", what);
    return v;
}

static int frame_loss(fx_t *fx)
{
    /* Lockstep: every drop and delay is decided by the plant's seeded generator, so the run is
     * reproducible; the runtime waits 100 ms for an answer before it counts the frame lost (with
     * 20 ms a loaded machine's scheduling stalls added losses of their own; the runtime's default,
     * 200 ms, would make the 156 injected losses cost 30 s). */
    /* Seed 17: over its first 16,000 frames no drop or delay falls where three cycles in a row
     * could be lost, even when a delayed answer costs two (checked against the plant's
     * splitmix64 stream); 175 drops, 88 delays, some of them back to back. */
    const char *pargs[] = {"--drop-pct", "1",      "--delay-pct", "0.5", "--delay-cycles",
                           "2",          "--seed", "17",          NULL};
    fx->injected = true; /* drops and delays from the first frame: no retry */
    start_plant(fx, "lockstep", pargs);
    const char *rargs[] = {"--lockstep-timeout-ms", "100", NULL};
    start_runtime(fx, "lockstep", "runtime.csv", rargs);
    fx_client(fx, 15.0);
    fx_upload(fx, "profiles/soft-motion.json", true);
    fx_power_home(fx);
    /* About 20 s on an idle machine (156 answers waited for 100 ms each); more under load. */
    run_strokes(fx, 2, 100.0);
    client_poll_status(&fx->cl);
    press_RuntimeStatus s = fx->cl.status;
    FX_CHECK(fx, fx_find_alarm(fx, 6 /* SUP_WATCHDOG */, 0) < 0,
             "the watchdog tripped on single misses");
    FX_CHECK(fx, s.n_alarms == 0, "%u alarms active after the strokes", s.n_alarms);
    unsigned long lost = s.stats.frames_lost;
    /* Injection off for the burst (the runtime rests, so no frame is exchanged meanwhile and the
     * plant's counts stay those of the strokes). */
    press_PlantControl c = fx_plant_control_none();
    fx_plant_control(fx, &c);
    fx_sleep_ms(400);

    /* A burst longer than the limit: the plant freezes (no answers at all). */
    fx_cmd(fx, press_CMD_START, 0, true, NULL, true, NULL);
    double phase[2] = {0.05, 0.5};
    fx_wait_press_state(fx, state_in_motion, phase, 20.0, "synchronized motion");
    size_t from = fx_n(&fx->alarm);
    c.freeze = true;
    fx_plant_control(fx, &c);
    const press_Alarm *a = fx_wait_alarm(fx, 6, from, 10.0);
    unsigned long long ac = a->cycle;
    fx_wait_status(fx, status_error_stop, NULL, 5.0, "ErrorStop after the burst");
    fx_sleep_ms(400);
    fx_record_t r;
    char rec[1024];
    fx_record_load(fx, fx_path(fx, "runtime.csv", rec, sizeof rec), &r);
    long fresh = last_fresh_cycle(&r, ac);
    printf("measured: frame-loss: burst: last fresh cycle %ld, watchdog at cycle %llu (%ld "
           "cycles, limit %.0f)\n",
           fresh, ac, (long)ac - fresh, fx->cfg.runtime.watchdog_cycles);
    FX_CHECK(fx, (long)ac - fresh == (long)fx->cfg.runtime.watchdog_cycles,
             "the burst tripped the watchdog after %ld cycles, configured %.0f", (long)ac - fresh,
             fx->cfg.runtime.watchdog_cycles);
    fx_record_free(&r);
    /* No recovery here: in lockstep the runtime runs no cycle while it rests in ErrorStop without
     * a link, so the frozen plant's crank would resume at speed (plant-killed covers recovery).
     * The plant's own counts, printed when it stops: the frames it dropped and delayed during
     * the strokes (none since the injection was switched off). */
    FX_CHECK(fx, fx_stop(fx, fx->plant) == 0, "the plant did not stop cleanly");
    fx->plant = -1;
    unsigned long dropped = plant_count(fx, "dropped"), delayed = plant_count(fx, "delayed");
    printf("measured: frame-loss: %lu strokes in %llu cycles; plant dropped %lu and delayed %lu "
           "frames; the runtime counted %lu frames lost, no watchdog trip\n",
           (unsigned long)s.stroke_count, (unsigned long long)s.stats.cycles, dropped, delayed,
           lost);
    FX_CHECK(fx, dropped > 0 && delayed > 0, "the plant injected nothing");
    /* Every drop costs exactly one cycle (the runtime times out, the next exchange is fresh). A
     * delayed answer costs one cycle, or two when the late answer arrives after (and replaces)
     * the fresh one of a later cycle. */
    FX_CHECK(fx, lost >= dropped + delayed && lost <= dropped + 2 * delayed,
             "runtime counted %lu lost frames; the plant dropped %lu and delayed %lu", lost,
             dropped, delayed);
    return 0;
}

/* ---- 4. overload, following error, emergency stop ------------------------------------------ */

/* The cycle whose outputs took the drive out of Operation enabled (quick stop or disable
 * voltage), at or after `from`: from the runtime's record, where the statusword read in cycle
 * c + 1 answers the outputs of cycle c (lockstep). Exact, unlike the observer's best-effort
 * copy of the outputs. -1 when the drive never left it. */
static long stop_cycle(fx_t *fx, unsigned long long from)
{
    fx_sleep_ms(300); /* the record is flushed at 10 Hz */
    fx_record_t r;
    char rec[1024];
    fx_record_load(fx, fx_path(fx, "runtime.csv", rec, sizeof rec), &r);
    long c = -1;
    for (size_t i = 0; i < r.n && c < 0; i++)
        if (r.cycle[i] > from && !fx_sw_operation_enabled(r.statusword[i]))
            c = (long)r.cycle[i] - 1;
    fx_record_free(&r);
    return c;
}

/* Waits until the ram is at rest (PlantTruth crank speed below 1e-3 rad/s for 20 cycles, or,
 * in lockstep, on the last cycle simulated before the runtime went quiet: simulated time stops
 * when the runtime rests in ErrorStop with the drive off); returns the crank angle travelled
 * since `from_angle`. */
static double wait_rest(fx_t *fx, double from_angle, double timeout_s)
{
    double t_end = fx_now_s() + timeout_s, t_last = fx_now_s();
    size_t n_last = 0;
    for (;;) {
        size_t n = fx_n(&fx->truth);
        if (n != n_last)
            n_last = n, t_last = fx_now_s();
        const press_PlantTruth *p = n > 0 ? FX_AT(&fx->truth, press_PlantTruth, n - 1) : NULL;
        const press_PressState *ps = fx_last_state(fx);
        if (n > 20) {
            int rest = 1;
            for (size_t i = n - 20; i < n; i++)
                rest &= fabs(FX_AT(&fx->truth, press_PlantTruth, i)->crank_speed_rad_s) < 1e-3;
            /* Lockstep, simulation stopped: the plant's last sample or, should the observer have
             * missed it, the runtime's last measurement. */
            int quiet = fx_now_s() - t_last > 0.3 &&
                        (fabs(p->crank_speed_rad_s) < 1e-3 ||
                         (ps != NULL && fabs(ps->crank_speed_act_rad_s) < 1e-3));
            if (rest || quiet)
                return p->crank_angle_rad - from_angle;
        }
        FX_CHECK(fx, fx_now_s() < t_end,
                 "the ram did not come to rest (%zu PlantTruth samples, last speed %.4g rad/s; "
                 "runtime's last %.4g rad/s)",
                 n, p != NULL ? p->crank_speed_rad_s : NAN,
                 ps != NULL ? ps->crank_speed_act_rad_s : NAN);
        fx_sleep_ms(20);
    }
}

static int overload(fx_t *fx)
{
    /* The workpiece pushes back 2.2 x harder than the profile expects: about 580 kN near 4 mm,
     * above the 490 kN rating. On the ideal plant (--ideal): the scenario times the trip against
     * the true crossing to one cycle, which needs the runtime's force estimate (Eq. 7 from the
     * drive torque) to be the true force; on the realistic plant the bearings' load friction
     * (not in the runtime's model) biases it up by about 1 % and the trip comes 5 cycles early
     * (measured), the estimate's accuracy there being issue 16's tonnage work. */
    const char *pargs[] = {"--force-scale", "2.2", "--ideal", NULL};
    start_cell(fx, "lockstep", pargs, "profiles/soft-motion.json");
    fx_observe_process_data(fx);
    fx->injected = true; /* the overload is in the plant from the start */
    size_t from = fx_n(&fx->alarm);
    fx_cmd(fx, press_CMD_START, 0, false, NULL, true, NULL);
    const press_Alarm *a = fx_wait_alarm(fx, 4 /* SUP_TONNAGE */, from, 30.0);
    unsigned long long ac = a->cycle;
    FX_CHECK(fx,
             strstr(a->message, "force") && strstr(a->message, "limit") &&
                 strstr(a->message, "height"),
             "the tonnage alarm lacks force, limit or height: '%s'", a->message);
    fx_wait_status(fx, status_error_stop, NULL, 5.0, "ErrorStop after the overload");
    long stop = stop_cycle(fx, ac > 5 ? ac - 5 : 0);
    /* The true crossing: the first PlantTruth where the force exceeds the envelope at its height
     * (the capacity curve and the rating, as the runtime's supervision defines it). PlantTruth of
     * cycle k is the state the runtime reads in cycle k + 1. */
    size_t nt = fx_n(&fx->truth);
    long cross = -1;
    double f_cross = 0, h_cross = 0, lim_cross = 0;
    for (size_t i = 0; i < nt && cross < 0; i++) {
        const press_PlantTruth *p = FX_AT(&fx->truth, press_PlantTruth, i);
        double lim =
            fmin(fx->cfg.runtime.tonnage_limit_ratio * cfg_capacity_N(&fx->cfg, p->ram_height_m),
                 fx->cfg.nominal_force_N);
        if (p->forming_force_N > lim) {
            cross = (long)p->cycle + 1;
            f_cross = p->forming_force_N;
            h_cross = p->ram_height_m;
            lim_cross = lim;
        }
    }
    double rest = wait_rest(fx, 0.0, 5.0);
    (void)rest;
    printf("measured: overload: true force crossed the envelope (%.1f kN > %.1f kN at %.3f mm) "
           "visible in cycle %ld; tonnage alarm in cycle %llu (%+ld cycles); drive stopped by the "
           "outputs of "
           "cycle %ld; alarm: %s\n",
           f_cross * 1e-3, lim_cross * 1e-3, h_cross * 1e3, cross, ac, (long)ac - cross, stop,
           a->message);
    FX_CHECK(
        fx, stop >= 0 && (unsigned long long)stop <= ac + 1,
        "the drive was not stopped within one cycle of the alarm (stopped by the outputs of %ld, "
        "alarm %llu)",
        stop, ac);
    FX_CHECK(fx, cross >= 0, "the true force never crossed the envelope");
    FX_CHECK(fx, (long)ac - cross <= 1 && (long)ac - cross >= -1,
             "the tonnage trip came %ld cycles after the true crossing (limit 1)",
             (long)ac - cross);
    return 0;
}

static int following_error(fx_t *fx)
{
    /* The ram's linear encoder starts to read up to +-2 mm off in the middle of the forming
     * stroke (PlantControl ram noise): the ram's following error (command minus linear encoder)
     * leaves its 0.5 mm window. A parameter mismatch cannot do it on this drive: with the true
     * masses and inertias 10 x the nominal ones the ram's following error stays below 2.2 um
     * (measured), the cascade absorbs the feedforward's error. */
    start_cell(fx, "lockstep-paced", NULL, "profiles/soft-motion.json");
    fx_observe_process_data(fx);
    size_t from = fx_n(&fx->alarm);
    fx_cmd(fx, press_CMD_START, 0, false, NULL, true, NULL);
    double phase[2] = {0.25, 0.6};
    fx_wait_press_state(fx, state_in_motion, phase, 20.0, "the forming stroke");
    press_PlantControl c = fx_plant_control_none();
    c.ram_noise_nm = 2e6;
    fx->injected = true;
    fx_plant_control(fx, &c);
    double t_end = fx_now_s() + 20.0;
    long ia = -1;
    while ((ia = fx_find_alarm(fx, 1, from)) < 0 && (ia = fx_find_alarm(fx, 2, from)) < 0) {
        FX_CHECK(fx, fx_now_s() < t_end, "no following-error alarm");
        fx_sleep_ms(5);
    }
    const press_Alarm *a = FX_AT(&fx->alarm, press_Alarm, ia);
    printf("  alarm %u at cycle %llu: %s\n", (unsigned)a->code, (unsigned long long)a->cycle,
           a->message);
    fx_wait_status(fx, status_error_stop, NULL, 5.0, "ErrorStop after the following error");
    fx_sleep_ms(400);
    fx_record_t r;
    char rec[1024];
    fx_record_load(fx, fx_path(fx, "runtime.csv", rec, sizeof rec), &r);
    double win = fx->cfg.runtime.fe_window_ram_m;
    long first = -1;
    for (size_t i = 0; i < r.n && first < 0; i++)
        if (fabs(r.fe_m[i]) > win)
            first = (long)r.cycle[i];
    long stop = stop_cycle(fx, a->cycle > 5 ? a->cycle - 5 : 0);
    printf("measured: following-error: first recorded |fe| above %.3f mm in cycle %ld, alarm in "
           "cycle %llu, drive stopped by the outputs of cycle %ld; alarm: %s\n",
           win * 1e3, first, (unsigned long long)a->cycle, stop, a->message);
    FX_CHECK(fx, a->code == 1, "motor following error tripped (code %u), not the ram's",
             (unsigned)a->code);
    /* The record of cycle k holds the following error that cycle k's supervision checked. */
    FX_CHECK(fx, first >= 0 && (long)a->cycle == first,
             "the following-error alarm at cycle %llu, the first crossing in cycle %ld",
             (unsigned long long)a->cycle, first);
    FX_CHECK(fx, stop >= 0 && (unsigned long long)stop == a->cycle,
             "the quick stop left in cycle %ld, the alarm is in cycle %llu", stop,
             (unsigned long long)a->cycle);
    FX_CHECK(fx, strstr(a->message, "window") && strstr(a->message, "height"),
             "the alarm lacks the window or the height: '%s'", a->message);
    fx_record_free(&r);
    c.ram_noise_nm = 0;
    fx_plant_control(fx, &c);
    return 0;
}

static int estop_forming(fx_t *fx)
{
    /* Lockstep at most 5 x real time (an unpaced cell runs some 20 x faster than real time, and
     * a loaded machine delays the command by more than the forming lasts then); the emergency
     * stop is written straight onto the topic the moment the first PlantTruth of the forming
     * phase is seen; forming lasts 1.6 s of the 3 s stroke, 320 ms of wall-clock time. */
    start_cell(fx, "lockstep-paced", NULL, "profiles/soft-motion.json");
    fx_observe_process_data(fx);
    size_t from = fx_n(&fx->alarm);
    fx_cmd(fx, press_CMD_START, 0, false, NULL, true, NULL);
    /* The trigger is the plant's own newest PlantTruth (one sample a cycle, straight from the
     * plant): the ram between the contact height and 10 mm, forming. */
    double contact = fx->cfg.workpiece.contact_height_m, h_touch = -1, t_end = fx_now_s() + 20;
    while (h_touch < 0) {
        size_t n = fx_n(&fx->truth);
        const press_PlantTruth *p = n > 0 ? FX_AT(&fx->truth, press_PlantTruth, n - 1) : NULL;
        if (p != NULL && p->ram_height_m < contact - 1e-3 && p->ram_height_m > 0.01 &&
            p->forming_force_N > 0)
            h_touch = p->ram_height_m;
        FX_CHECK(fx, fx_now_s() < t_end, "no forming seen");
        fx_sleep_ms(0);
    }
    fx->injected = true;
    press_PressCommand c;
    memset(&c, 0, sizeof c);
    pdds_strlcpy(c.press_id, "press-1", sizeof c.press_id);
    pdds_strlcpy(c.client_id, "estop-button", sizeof c.client_id);
    c.seq = 1;
    c.kind = press_CMD_ESTOP;
    FX_CHECK(fx, dds_write(fx->wr_cmd, &c) == 0, "estop write");
    const press_Alarm *a = fx_wait_alarm(fx, 8 /* SUP_ESTOP */, from, 5.0);
    fx_wait_status(fx, status_error_stop, NULL, 5.0, "ErrorStop after the emergency stop");
    long stop = stop_cycle(fx, a->cycle > 5 ? a->cycle - 5 : 0);
    size_t nt = fx_n(&fx->truth);
    double th_a = 0, h_a = -1, f_a = 0;
    for (size_t i = 0; i < nt; i++) {
        const press_PlantTruth *p = FX_AT(&fx->truth, press_PlantTruth, i);
        if (p->cycle + 1 == a->cycle) {
            th_a = p->crank_angle_rad;
            h_a = p->ram_height_m;
            f_a = p->forming_force_N;
        }
    }
    double travel = wait_rest(fx, th_a, 5.0);
    const press_PlantTruth *pe = FX_AT(&fx->truth, press_PlantTruth, fx_n(&fx->truth) - 1);
    printf("measured: estop-forming: forming seen at %.3f mm (PlantTruth); emergency stop read in "
           "cycle %llu "
           "at ram height %.3f mm with %.1f kN forming force; drive stopped by the outputs of "
           "cycle %ld; "
           "crank travel after it %.4f rad; ram at rest at %.3f mm\n",
           h_touch * 1e3, (unsigned long long)a->cycle, h_a * 1e3, f_a * 1e-3, stop, travel,
           pe->ram_height_m * 1e3);
    if (!(h_a >= 0 && h_a < contact && f_a > 1e3)) {
        /* The command's way through a loaded machine took longer than the forming phase: that
         * is the set-up's timing, not the press's reaction; try again. */
        fx->injected = false;
        fx_fail(fx,
                "the emergency stop did not land during forming (ram at %.3f mm, force %.1f "
                "kN)",
                h_a * 1e3, f_a * 1e-3);
    }
    FX_CHECK(fx, stop >= 0 && (unsigned long long)stop == a->cycle,
             "the emergency stop reached the drive in cycle %ld, the alarm is in cycle %llu", stop,
             (unsigned long long)a->cycle);
    /* In forming the crank turns at about 1 rad/s or less; the quick-stop ramp (38 rad/s^2 at
     * the crank) stops it within w^2/(2a) = 0.013 rad; 0.05 rad allows for the velocity loop. */
    FX_CHECK(fx, fabs(travel) < 0.05, "the crank travelled %.4f rad after the emergency stop",
             travel);
    reset_power_home(fx);
    return 0;
}

/* ---- 5. hostile input ---------------------------------------------------------------------- */
int fault_hostile(fx_t *fx, const char *mode); /* test_fault_hostile.c */

int main(int argc, char **argv)
{
    if (argc != 5) {
        fprintf(stderr, "usage: test_fault_cell SCENARIO BIN_DIR SOURCE_DIR WORK_DIR\n");
        return 2;
    }
    static fx_t fx;
    fx_init(&fx, argv[1], argv[2], argv[3], argv[4]);
    const char *sc = argv[1];
    int rc;
    static sigjmp_buf retry;
    if (sigsetjmp(retry, 1) != 0)
        fx_restart(&fx);
    fx.retry_jmp = &retry;
    if (strcmp(sc, "plant-killed") == 0)
        rc = plant_killed(&fx, "realtime");
    else if (strcmp(sc, "plant-killed-lockstep") == 0)
        rc = plant_killed(&fx, "lockstep");
    else if (strcmp(sc, "runtime-killed") == 0)
        rc = runtime_killed(&fx);
    else if (strcmp(sc, "frame-loss") == 0)
        rc = frame_loss(&fx);
    else if (strcmp(sc, "overload") == 0)
        rc = overload(&fx);
    else if (strcmp(sc, "following-error") == 0)
        rc = following_error(&fx);
    else if (strcmp(sc, "estop-forming") == 0)
        rc = estop_forming(&fx);
    else if (strcmp(sc, "hostile") == 0)
        rc = fault_hostile(&fx, "lockstep");
    else if (strcmp(sc, "hostile-realtime") == 0)
        rc = fault_hostile(&fx, "realtime");
    else {
        fprintf(stderr, "test_fault_cell: unknown scenario %s\n", sc);
        rc = 2;
    }
    fx_fini(&fx);
    if (rc == 0)
        printf("PASS [%s]\n", sc);
    return rc;
}
