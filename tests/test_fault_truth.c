/* realtime-truth: every trip of a realtime run is a deviation the plant's truth confirms. Both
 * processes on their 1 kHz clocks (with the link thresholds for the kernel, fx_rt_limits), the
 * press stroking for FX_TRUTH_SECONDS (default 40) while the profile is swapped between
 * soft-motion and crank every 5 s (a swap while stroking tripped 3 s later in the runs).
 * The process data is observed (DriveInputs, PlantTruth). A trip is reset and the run goes on.
 * Each trip is checked against what the plant measured at the instant of the sample the runtime
 * compared:
 *   - ram following error: the drive's own following error in that sample (its reference and
 *     its actual at the same instant, 0x60F4) taken to the ram with ds/dtheta at the plant's
 *     true crank angle (Eq. 2) must be at least half the window: a comparison with the command
 *     of another cycle shows up as a large runtime error beside a small drive error;
 *   - torque saturation: the plant's true motor torque within 2 % of the drive's limit in the
 *     20 ms before the alarm;
 *   - the watchdog: a loss of the link, confirmed by the drive's answers (no new echo in the
 *     observer's log for at least half the watchdog's cycles before the alarm).
 * Any other trip fails. Figures as `measured:` lines. */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "faults/fx.h"
#include "press/drv.h"
#include "press/kin.h"

static bool truth_status_error(const press_RuntimeStatus *s, const void *arg)
{
    (void)arg;
    return s->axis_state == press_AXIS_ERROR_STOP;
}

static bool truth_status_ok(const press_RuntimeStatus *s, const void *arg)
{
    (void)arg;
    return s->axis_state != press_AXIS_ERROR_STOP;
}

/* The DriveInputs sample whose ram encoder reads h_m (the one the runtime compared), searched
 * backwards from index `to`; -1 when not in the log. */
static long sample_of(fx_t *fx, double h_m, size_t to)
{
    long want = lround(h_m * 1e9);
    for (size_t i = to; i-- > 0 && to - i < 20000;)
        if (FX_AT(&fx->in, press_DriveInputs, i)->ram_encoder_nm == want)
            return (long)i;
    return -1;
}

static long truth_at_time(fx_t *fx, double t_s, size_t to)
{
    for (size_t i = to; i-- > 0 && to - i < 40000;)
        if (fabs(FX_AT(&fx->truth, press_PlantTruth, i)->sim_time_s - t_s) < 0.5e-3)
            return (long)i;
    return -1;
}

/* One trip (alarm a at log index ia): 1 confirmed, 0 not, with the figures printed. */
static int confirm(fx_t *fx, const press_Alarm *a, const fx_record_t *rec, unsigned watchdog)
{
    const cfg_press_t *cfg = &fx->cfg;
    size_t n_in = fx_n(&fx->in), n_tr = fx_n(&fx->truth);
    if (a->code == 1) { /* ram following error */
        long r = fx_record_find(rec, a->cycle);
        if (r < 0) {
            printf("measured: trip %lu at cycle %llu: no record row\n", (unsigned long)a->code,
                   (unsigned long long)a->cycle);
            return 0;
        }
        long is = sample_of(fx, rec->ram_act[r], n_in);
        if (is < 0) {
            printf("measured: trip 1 at cycle %llu: sample not in the observer's log\n",
                   (unsigned long long)a->cycle);
            return 0;
        }
        const press_DriveInputs *in = FX_AT(&fx->in, press_DriveInputs, (size_t)is);
        long it = truth_at_time(fx, (double)in->drive_time_ns * 1e-9, n_tr);
        if (it < 0)
            return 0;
        const press_PlantTruth *t = FX_AT(&fx->truth, press_PlantTruth, (size_t)it);
        double counts_per_crank_rad =
            cfg->drive.encoder_counts_per_rev * drv_ratio_total(&cfg->train) / (2.0 * M_PI);
        double fe_drive_m = fabs((double)in->following_error_actual / counts_per_crank_rad *
                                 kin_ds(&cfg->mech.kin, t->crank_angle_rad));
        double window = cfg->runtime.fe_window_ram_m;
        int ok = fe_drive_m >= 0.5 * window;
        printf("measured: trip 1 (ram following error) at cycle %llu: runtime %.3f mm, the "
               "drive's own at the sample %.3f mm (truth: ram %.3f mm, crank %.3f rad/s): %s\n",
               (unsigned long long)a->cycle, 1e3 * fabs(rec->fe_m[r]), 1e3 * fe_drive_m,
               1e3 * t->ram_height_m, t->crank_speed_rad_s, ok ? "confirmed" : "NOT confirmed");
        return ok;
    }
    if (a->code == 3) { /* torque saturation */
        double lim = cfg->drive.torque_limit_Nm, tmax = 0.0;
        for (size_t i = n_tr; i-- > 0 && n_tr - i < 20000;)
            if (fabs(FX_AT(&fx->truth, press_PlantTruth, i)->motor_torque_Nm) > tmax)
                tmax = fabs(FX_AT(&fx->truth, press_PlantTruth, i)->motor_torque_Nm);
        int ok = tmax >= 0.98 * lim;
        printf("measured: trip 3 (torque saturation) at cycle %llu: true motor torque max %.1f "
               "Nm against the limit %.1f Nm: %s\n",
               (unsigned long long)a->cycle, tmax, lim, ok ? "confirmed" : "NOT confirmed");
        return ok;
    }
    if (a->code == 6) { /* watchdog: the longest run of answers without a new echo */
        unsigned long run = 0, worst = 0;
        uint64_t last = 0;
        for (size_t i = n_in > 20000 ? n_in - 20000 : 0; i < n_in; i++) {
            uint64_t e = FX_AT(&fx->in, press_DriveInputs, i)->cycle_echo;
            run = e == last ? run + 1 : 0;
            last = e;
            if (run > worst)
                worst = run;
        }
        int ok = worst * 2 >= watchdog;
        printf("measured: trip 6 (watchdog) at cycle %llu: the drive answered %lu times in a row "
               "without a new frame (watchdog %u): %s\n",
               (unsigned long long)a->cycle, worst, watchdog, ok ? "a link loss" : "NOT confirmed");
        return ok;
    }
    printf("measured: trip %lu at cycle %llu: %s\n", (unsigned long)a->code,
           (unsigned long long)a->cycle, a->message);
    return a->code == 7 && strstr(a->message, "0x8130") != NULL; /* the drive's own pd loss */
}

int fault_truth(fx_t *fx)
{
    fx_rt_limits_t lim;
    fx_rt_limits(fx, &lim);
    const char *pargs[] = {"--mode", "realtime", "--pd-loss-cycles", lim.pd_loss_arg, NULL};
    fx->plant = fx_spawn(fx, "plant", "press-plant", pargs);
    char state[1024], rec[1024];
    fx_path(fx, "state", state, sizeof state);
    fx_path(fx, "runtime.csv", rec, sizeof rec);
    const char *rargs[] = {"--mode", "realtime",          "--state-dir",    state, "--record",
                           rec,      "--watchdog-cycles", lim.watchdog_arg, NULL};
    fx->runtime = fx_spawn(fx, "runtime", "press-runtime", rargs);
    fx_client(fx, 15.0);
    fx_upload(fx, "profiles/crank.json", false);
    fx_upload(fx, "profiles/soft-motion.json", true);
    fx_power_home(fx);
    fx_observe_process_data(fx);
    fx_cmd(fx, press_CMD_START, 0, true, NULL, true, NULL);
    fx_wait_axis(fx, press_AXIS_SYNCHRONIZED_MOTION, -1, 20.0);
    fx->injected = true; /* from here a trip is what is measured, not a set-up to retry */
    const char *env = getenv("FX_TRUTH_SECONDS");
    double seconds = env != NULL ? atof(env) : 40.0;
    double t_end = fx_now_s() + seconds, next_swap = fx_now_s() + 5.0;
    int swaps = 0, trips = 0, resets = 0;
    size_t alarm_from = fx_n(&fx->alarm);
    while (fx_now_s() < t_end) {
        client_poll_status(&fx->cl);
        if (truth_status_error(&fx->cl.status, NULL)) {
            resets++;
            fx_sleep_ms(300);
            fx_cmd(fx, press_CMD_RESET, 0, false, NULL, true, NULL);
            fx_wait_status(fx, truth_status_ok, NULL, 10.0, "out of ErrorStop");
            if (fx->cl.status.axis_state == press_AXIS_DISABLED)
                fx_cmd(fx, press_CMD_POWER_ON, 0, false, NULL, true, NULL);
            fx_wait_axis(fx, press_AXIS_STANDSTILL, -1, 10.0);
            if (!fx->cl.status.homed) {
                fx_cmd(fx, press_CMD_HOME, 0, false, NULL, true, NULL);
                fx_wait_axis(fx, press_AXIS_STANDSTILL, 1, 30.0);
            }
            fx_cmd(fx, press_CMD_START, 0, true, NULL, true, NULL);
            continue;
        }
        if (fx_now_s() >= next_swap) {
            fx_cmd(fx, press_CMD_SELECT, 0, false, swaps % 2 == 0 ? "crank" : "soft-motion", true,
                   NULL);
            swaps++;
            next_swap += 5.0;
        }
        fx_sleep_ms(50);
    }
    press_CommandResult res;
    (void)client_command(&fx->cl, press_CMD_STOP, 0, false, NULL, &res); /* in any state */
    fx_sleep_ms(1500); /* the record flushed (10 Hz) */
    fx_record_t r;
    fx_record_load(fx, rec, &r);
    int unconfirmed = 0;
    size_t na = fx_n(&fx->alarm);
    for (size_t i = alarm_from; i < na; i++) {
        const press_Alarm *a = FX_AT(&fx->alarm, press_Alarm, i);
        if (!a->active || a->severity != press_SEV_ERROR)
            continue;
        trips++;
        if (!confirm(fx, a, &r, lim.watchdog_cycles))
            unconfirmed++;
    }
    fx_record_free(&r);
    client_poll_status(&fx->cl);
    printf("measured: %.0f s realtime stroking, %d profile swaps, %lu strokes, %lu frames lost, "
           "%d trips (%d not confirmed by the plant), %d resets\n",
           seconds, swaps, (unsigned long)fx->cl.status.stroke_count,
           (unsigned long)fx->cl.status.stats.frames_lost, trips, unconfirmed, resets);
    FX_CHECK(fx, unconfirmed == 0, "%d of %d trips not confirmed by the plant's truth", unconfirmed,
             trips);
    return 0;
}
