/* fake_runtime: a stand-in for press-runtime (and the plant's PlantTruth) for the bridge's
 * protocol tests. It publishes PressState (500 Hz), RuntimeStatus (10 Hz), PlantTruth and Alarm,
 * and answers PressCommand and ProfileUpload with a small but checked state machine:
 *   Disabled --power-on--> Standstill --home--> (Homing 0.3 s) Standstill, homed
 *   Standstill & homed --start--> SynchronizedMotion, one stroke per second, stroke_count++
 *   stop: finishes the stroke; halt/quick-stop: Standstill now; estop: ErrorStop + alarm 100;
 *   reset: ErrorStop -> Disabled, alarm cleared; select NAME: NAME must have been uploaded.
 * Uploads are accepted when the text is a JSON object whose "cycle_time_s" is a number in
 * [0.5, 60] s; otherwise ProfileStatus lists every reason.
 *
 * usage: fake_runtime (--domain N | --reserve-domain) [--press ID] [--no-answer]
 *                     [--answer-delay-ms MS] [--exit-after S] [--hold-domain]
 *                     [--alarm-flood]
 * With --reserve-domain it takes a free domain id (pdds_domain_reserve) and prints
 * "fake_runtime: domain N" before publishing. It exits by itself after --exit-after seconds
 * (default 120) so that a failed test never leaves it running. With --hold-domain it only
 * holds the reserved id (no DDS at all) for a test that starts the real cell on it.
 * --alarm-flood raises 16 warnings with 250-character messages at start, so that every snapshot
 * the bridge streams is ~6 kB (the slow-client test fills socket buffers with them). */
#include <math.h>
#include <signal.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

#include <cjson/cJSON.h>

#include "press/opt.h"
#include "press_dds.h"

#define STROKE_M       0.2
#define FAKE_PERIOD_NS 2000000L /* 500 Hz */

typedef struct fake {
    char press_id[33];
    bool answer;
    int answer_delay_ms;
    dds_entity_t wr_state, wr_status, wr_truth, wr_alarm, wr_result, wr_pstatus;
    dds_entity_t rd_cmd, rd_upload;
    press_AxisState axis;
    bool homed, continuous, stopping;
    double homing_left_s;
    uint32_t strokes, strokes_left;
    double phase; /* 0..1 within a stroke */
    char stored[257];
    char active[65], queued[65];
    uint32_t alarm_seq;
    bool estop_alarm;
    uint64_t cycle;
} fake_t;

static volatile sig_atomic_t stop_flag;
static void on_signal(int s)
{
    (void)s;
    stop_flag = 1;
}

static void raise_alarm(fake_t *f, uint32_t code, bool active, const char *msg)
{
    press_Alarm a;
    memset(&a, 0, sizeof a);
    pdds_strlcpy(a.press_id, f->press_id, sizeof a.press_id);
    a.seq = ++f->alarm_seq;
    a.cycle = f->cycle;
    a.code = code;
    a.severity = press_SEV_ERROR;
    a.active = active;
    pdds_strlcpy(a.message, msg, sizeof a.message);
    dds_write(f->wr_alarm, &a);
}

static bool stored_has(const fake_t *f, const char *name)
{
    char buf[257];
    pdds_strlcpy(buf, f->stored, sizeof buf);
    for (char *save = NULL, *t = strtok_r(buf, ",", &save); t != NULL;
         t = strtok_r(NULL, ",", &save))
        if (strcmp(t, name) == 0)
            return true;
    return false;
}

/* The command state machine; returns whether accepted, with a reason when not. */
static bool apply(fake_t *f, const press_PressCommand *c, char *reason, size_t n)
{
    reason[0] = '\0';
    if (f->axis == press_AXIS_ERROR_STOP && c->kind != press_CMD_RESET &&
        c->kind != press_CMD_ESTOP && c->kind != press_CMD_RESET_STATS &&
        c->kind != press_CMD_LEARN) {
        snprintf(reason, n, "axis in ErrorStop: reset first");
        return false;
    }
    switch (c->kind) {
    case press_CMD_POWER_ON:
        if (f->axis != press_AXIS_DISABLED) {
            snprintf(reason, n, "already powered");
            return false;
        }
        f->axis = press_AXIS_STANDSTILL;
        return true;
    case press_CMD_POWER_OFF:
        f->axis = press_AXIS_DISABLED;
        return true;
    case press_CMD_HOME:
        if (f->axis != press_AXIS_STANDSTILL) {
            snprintf(reason, n, "home needs Standstill");
            return false;
        }
        f->axis = press_AXIS_HOMING;
        f->homing_left_s = 0.3;
        return true;
    case press_CMD_START:
        if (f->axis != press_AXIS_STANDSTILL || !f->homed) {
            snprintf(reason, n, "start needs Standstill and homed");
            return false;
        }
        f->axis = press_AXIS_SYNCHRONIZED_MOTION;
        f->continuous = c->continuous;
        f->strokes_left = c->continuous ? 0 : (c->count == 0 ? 1 : c->count);
        f->stopping = false;
        f->phase = 0.0;
        return true;
    case press_CMD_STOP:
        if (f->axis != press_AXIS_SYNCHRONIZED_MOTION) {
            snprintf(reason, n, "not running");
            return false;
        }
        f->stopping = true;
        f->axis = press_AXIS_STOPPING;
        return true;
    case press_CMD_HALT:
    case press_CMD_QUICK_STOP:
        if (f->axis != press_AXIS_DISABLED)
            f->axis = press_AXIS_STANDSTILL;
        return true;
    case press_CMD_ESTOP:
        f->axis = press_AXIS_ERROR_STOP;
        if (!f->estop_alarm)
            raise_alarm(f, 100, true, "emergency stop: button pressed on the HMI");
        f->estop_alarm = true;
        return true;
    case press_CMD_RESET:
        if (f->axis != press_AXIS_ERROR_STOP) {
            snprintf(reason, n, "nothing to reset");
            return false;
        }
        f->axis = press_AXIS_DISABLED;
        if (f->estop_alarm)
            raise_alarm(f, 100, false, "emergency stop: cleared by reset");
        f->estop_alarm = false;
        return true;
    case press_CMD_SELECT:
        if (!stored_has(f, c->name)) {
            snprintf(reason, n, "no stored profile '%s'", c->name);
            return false;
        }
        pdds_strlcpy(f->queued, c->name, sizeof f->queued);
        return true;
    case press_CMD_RESET_STATS: /* as the runtime: not an axis command, in any state */
    case press_CMD_LEARN:       /* as the runtime: in any state */
        return true;
    }
    snprintf(reason, n, "unknown command kind %d", (int)c->kind);
    return false;
}

static void sleep_ms(int ms)
{
    struct timespec ts = {ms / 1000, (long)(ms % 1000) * 1000000L};
    nanosleep(&ts, NULL);
}

static void serve_commands(fake_t *f)
{
    press_PressCommand c;
    void *buf[1] = {&c};
    dds_sample_info_t si;
    while (dds_take(f->rd_cmd, buf, &si, 1, 1) > 0) {
        if (!si.valid_data || strcmp(c.press_id, f->press_id) != 0 || !f->answer)
            continue;
        press_CommandResult r;
        memset(&r, 0, sizeof r);
        pdds_strlcpy(r.press_id, f->press_id, sizeof r.press_id);
        pdds_strlcpy(r.client_id, c.client_id, sizeof r.client_id);
        r.seq = c.seq;
        r.kind = c.kind;
        r.accepted = apply(f, &c, r.reason, sizeof r.reason);
        r.axis_state = f->axis;
        printf("fake_runtime: command kind %d seq %u from %s: %s\n", (int)c.kind, c.seq,
               c.client_id, r.accepted ? "accepted" : r.reason);
        fflush(stdout);
        if (f->answer_delay_ms > 0)
            sleep_ms(f->answer_delay_ms);
        dds_write(f->wr_result, &r);
    }
}

static void serve_uploads(fake_t *f)
{
    void *buf[1] = {NULL};
    dds_sample_info_t si;
    dds_return_t n;
    while ((n = dds_take(f->rd_upload, buf, &si, 1, 1)) > 0) {
        const press_ProfileUpload *u = buf[0];
        if (si.valid_data && strcmp(u->press_id, f->press_id) == 0 && f->answer) {
            press_ProfileStatus st;
            memset(&st, 0, sizeof st);
            pdds_strlcpy(st.press_id, f->press_id, sizeof st.press_id);
            pdds_strlcpy(st.name, u->name, sizeof st.name);
            pdds_strlcpy(st.client_id, u->client_id, sizeof st.client_id);
            st.seq = u->seq;
            char reasons[512] = "";
            cJSON *root = cJSON_Parse(u->text != NULL ? u->text : "");
            const cJSON *ct = cJSON_GetObjectItemCaseSensitive(root, "cycle_time_s");
            if (!cJSON_IsObject(root))
                snprintf(reasons, sizeof reasons, "%s: not a JSON object", u->name);
            else if (!cJSON_IsNumber(ct))
                snprintf(reasons, sizeof reasons, "%s: cycle_time_s: missing", u->name);
            else if (ct->valuedouble < 0.5 || ct->valuedouble > 60.0)
                snprintf(reasons, sizeof reasons,
                         "%s: cycle_time_s %.3g s is outside [0.5, 60] s\n"
                         "%s: crank speed would exceed 7.44 rad/s (motor 3700 rpm)",
                         u->name, ct->valuedouble, u->name);
            st.accepted = reasons[0] == '\0';
            st.reasons = reasons;
            if (cJSON_IsNumber(ct) && ct->valuedouble > 0) {
                st.figures.cycle_time_s = ct->valuedouble;
                st.figures.spm = 60.0 / ct->valuedouble;
            }
            cJSON_Delete(root);
            printf("fake_runtime: upload '%s' seq %u from %s: %s\n", u->name, u->seq, u->client_id,
                   st.accepted ? "accepted" : "refused");
            fflush(stdout);
            if (st.accepted) {
                if (!stored_has(f, u->name) &&
                    strlen(f->stored) + strlen(u->name) + 2 < sizeof f->stored) {
                    if (f->stored[0] != '\0')
                        strcat(f->stored, ",");
                    strcat(f->stored, u->name);
                }
                if (u->activate)
                    pdds_strlcpy(f->queued, u->name, sizeof f->queued);
            }
            if (f->answer_delay_ms > 0)
                sleep_ms(f->answer_delay_ms);
            dds_write(f->wr_pstatus, &st);
        }
        dds_return_loan(f->rd_upload, buf, n);
        buf[0] = NULL;
    }
}

/* One 2 ms step of the fake motion: one stroke per second while running. */
static void step(fake_t *f, double dt_s)
{
    if (f->axis == press_AXIS_HOMING) {
        f->homing_left_s -= dt_s;
        if (f->homing_left_s <= 0) {
            f->axis = press_AXIS_STANDSTILL;
            f->homed = true;
        }
    }
    if (f->axis == press_AXIS_SYNCHRONIZED_MOTION || f->axis == press_AXIS_STOPPING) {
        f->phase += dt_s / 1.0;
        if (f->phase >= 1.0) {
            f->phase = 0.0;
            f->strokes++;
            if (f->queued[0] != '\0') {
                pdds_strlcpy(f->active, f->queued, sizeof f->active);
                f->queued[0] = '\0';
            }
            bool more = f->continuous || (f->strokes_left > 1 && (f->strokes_left--, true));
            if (f->stopping || !more) {
                f->axis = press_AXIS_STANDSTILL;
                f->strokes_left = 0;
                f->continuous = false;
            }
        }
    }
}

static void publish(fake_t *f, double t_s, bool with_status)
{
    double th = 2.0 * M_PI * f->phase; /* 0 at TDC here */
    double h = 0.5 * STROKE_M * (1.0 + cos(th));
    press_PressState s;
    memset(&s, 0, sizeof s);
    pdds_strlcpy(s.press_id, f->press_id, sizeof s.press_id);
    s.cycle = f->cycle;
    s.time_s = t_s;
    s.ram_height_cmd_m = h;
    s.ram_height_act_m = h - 0.0001 * sin(th);
    s.ram_speed_cmd_m_s = -0.5 * STROKE_M * 2.0 * M_PI * sin(th);
    s.crank_angle_cmd_rad = th;
    s.crank_angle_act_rad = th;
    s.motor_torque_ff_Nm = 50.0 * sin(th);
    s.motor_torque_act_Nm = 52.0 * sin(th);
    s.in_touch = h < 0.04 && th < M_PI;
    s.force_est_N = s.in_touch ? 250000.0 * (0.04 - h) / 0.04 : 0.0;
    s.axis_state = f->axis;
    s.stroke_count = f->strokes;
    s.stroke_phase = f->phase;
    dds_write(f->wr_state, &s);

    press_PlantTruth pt;
    memset(&pt, 0, sizeof pt);
    pdds_strlcpy(pt.press_id, f->press_id, sizeof pt.press_id);
    pt.cycle = f->cycle;
    pt.sim_time_s = t_s;
    pt.ram_height_m = s.ram_height_act_m;
    pt.forming_force_N = s.force_est_N * 1.02;
    dds_write(f->wr_truth, &pt);

    if (!with_status)
        return;
    press_RuntimeStatus r;
    memset(&r, 0, sizeof r);
    pdds_strlcpy(r.press_id, f->press_id, sizeof r.press_id);
    r.cycle = f->cycle;
    r.axis_state = f->axis;
    pdds_strlcpy(r.drive_state,
                 f->axis == press_AXIS_DISABLED ? "SWITCH_ON_DISABLED" : "OPERATION_ENABLED",
                 sizeof r.drive_state);
    r.homed = f->homed;
    pdds_strlcpy(r.mode, "realtime", sizeof r.mode);
    pdds_strlcpy(r.active_profile, f->active, sizeof r.active_profile);
    pdds_strlcpy(r.queued_profile, f->queued, sizeof r.queued_profile);
    r.stroke_count = f->strokes;
    r.strokes_remaining = f->strokes_left;
    r.continuous = f->continuous;
    r.spm = 60.0;
    if (f->estop_alarm) {
        r.n_alarms = 1;
        r.active_alarms[0] = 100;
    }
    pdds_strlcpy(r.stored_profiles, f->stored, sizeof r.stored_profiles);
    r.stats.cycles = f->cycle;
    r.stats.latency_p99_us = 100.0;
    dds_write(f->wr_status, &r);
}

enum {
    O_HELP,
    O_DOMAIN,
    O_RESERVE_DOMAIN,
    O_PRESS,
    O_NO_ANSWER,
    O_ANSWER_DELAY_MS,
    O_EXIT_AFTER,
    O_HOLD_DOMAIN,
    O_ALARM_FLOOD,
};

static const opt_t options[] = {
    OPT_HELP_ROW(O_HELP),
    {O_DOMAIN, "domain", OPT_ARG, 0, "N", "publish on DDS domain N, 0..230"},
    {O_RESERVE_DOMAIN, "reserve-domain", OPT_FLAG, 0, NULL,
     "take a free domain id (pdds_domain_reserve) and print\n\"fake_runtime: domain N\""},
    {O_PRESS, "press", OPT_ARG, 0, "ID", "the press id (default press-1)"},
    {O_NO_ANSWER, "no-answer", OPT_FLAG, 0, NULL, "answer no command and no upload"},
    {O_ANSWER_DELAY_MS, "answer-delay-ms", OPT_ARG, 0, "MS", "answer this much later, 0..600000"},
    {O_EXIT_AFTER, "exit-after", OPT_ARG, 0, "S", "exit after S seconds (default 120)"},
    {O_HOLD_DOMAIN, "hold-domain", OPT_FLAG, 0, NULL, "only hold the reserved id (no DDS at all)"},
    {O_ALARM_FLOOD, "alarm-flood", OPT_FLAG, 0, NULL,
     "16 warnings with 250-character messages at start"},
    OPT_END_ROW,
};

static const opt_spec_t spec = {
    "fake_runtime",
    "(--domain N | --reserve-domain) [options]",
    "A stand-in for press-runtime (and the plant's PlantTruth) for the bridge's protocol tests.",
    options,
    NULL,
    0};

int main(int argc, char **argv)
{
    fake_t f;
    memset(&f, 0, sizeof f);
    pdds_strlcpy(f.press_id, "press-1", sizeof f.press_id);
    pdds_strlcpy(f.active, "fake-default", sizeof f.active);
    pdds_strlcpy(f.stored, "fake-default", sizeof f.stored);
    f.answer = true;
    f.axis = press_AXIS_DISABLED;
    int domain = -1, lock_fd = -1;
    double exit_after_s = 120.0;
    bool hold_only = false, alarm_flood = false;
    opt_parser_t p;
    opt_init(&p, &spec);
    const char *v;
    for (int id; (id = opt_next(&p, argc, argv, &v)) != OPT_END;) {
        long long n = 0;
        opt_err_t e = OPT_OK;
        switch (id) {
        case O_HELP:
            opt_print_help(&spec, stdout);
            return 0;
        case O_DOMAIN:
            e = opt_arg_integer(&p, v, 0, 230, &n), domain = (int)n;
            break;
        case O_RESERVE_DOMAIN:
            domain = pdds_domain_reserve(1, 99, &lock_fd);
            break;
        case O_PRESS:
            pdds_strlcpy(f.press_id, v, sizeof f.press_id);
            break;
        case O_NO_ANSWER:
            f.answer = false;
            break;
        case O_ANSWER_DELAY_MS:
            e = opt_arg_integer(&p, v, 0, 600000, &n), f.answer_delay_ms = (int)n;
            break;
        case O_ALARM_FLOOD:
            alarm_flood = true;
            break;
        case O_HOLD_DOMAIN:
            hold_only = true;
            break;
        case O_EXIT_AFTER:
            e = opt_arg_number(&p, v, 0, 86400, &exit_after_s);
            break;
        default: /* OPT_ERROR */
            e = p.e;
            break;
        }
        if (e != OPT_OK) {
            fprintf(stderr, "%s\n", p.err);
            return 2;
        }
    }
    if (domain < 0) {
        fprintf(stderr, "fake_runtime: give --domain N or --reserve-domain\n");
        return 2;
    }
    signal(SIGINT, on_signal);
    signal(SIGTERM, on_signal);
    if (hold_only) {
        printf("fake_runtime: domain %d\n", domain);
        fflush(stdout);
        for (double t = 0; t < exit_after_s && !stop_flag; t += 0.1)
            sleep_ms(100);
        return 0;
    }
    dds_entity_t pp = pdds_participant(domain);
    if (pp < 0) {
        fprintf(stderr, "fake_runtime: participant: %s\n", dds_strretcode(pp));
        return 1;
    }
    f.wr_state = pdds_writer(pp, PDDS_PRESS_STATE);
    f.wr_status = pdds_writer(pp, PDDS_RUNTIME_STATUS);
    f.wr_truth = pdds_writer(pp, PDDS_PLANT_TRUTH);
    f.wr_alarm = pdds_writer(pp, PDDS_ALARM);
    f.wr_result = pdds_writer(pp, PDDS_COMMAND_RESULT);
    f.wr_pstatus = pdds_writer(pp, PDDS_PROFILE_STATUS);
    f.rd_cmd = pdds_reader(pp, PDDS_PRESS_COMMAND);
    f.rd_upload = pdds_reader(pp, PDDS_PROFILE_UPLOAD);
    if (f.wr_state < 0 || f.wr_status < 0 || f.wr_truth < 0 || f.wr_alarm < 0 || f.wr_result < 0 ||
        f.wr_pstatus < 0 || f.rd_cmd < 0 || f.rd_upload < 0) {
        fprintf(stderr, "fake_runtime: could not create the DDS entities\n");
        return 1;
    }
    if (alarm_flood) {
        char msg[251];
        memset(msg, 'w', sizeof msg - 1);
        msg[sizeof msg - 1] = '\0';
        for (uint32_t i = 0; i < 16; i++)
            raise_alarm(&f, 200 + i, true, msg);
    }
    printf("fake_runtime: domain %d\n", domain);
    fflush(stdout);

    const double dt_s = FAKE_PERIOD_NS * 1e-9;
    const uint64_t max_cycles = (uint64_t)(exit_after_s / dt_s);
    struct timespec next;
    clock_gettime(CLOCK_MONOTONIC, &next);
    while (!stop_flag && f.cycle < max_cycles) {
        next.tv_nsec += FAKE_PERIOD_NS;
        if (next.tv_nsec >= 1000000000L) {
            next.tv_nsec -= 1000000000L;
            next.tv_sec++;
        }
        clock_nanosleep(CLOCK_MONOTONIC, TIMER_ABSTIME, &next, NULL);
        serve_commands(&f);
        serve_uploads(&f);
        step(&f, dt_s);
        f.cycle++;
        publish(&f, (double)f.cycle * dt_s, f.cycle % 50 == 0);
    }
    dds_delete(pp);
    return 0;
}
