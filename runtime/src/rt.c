#include "runtime/rt.h"

#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "press/drv.h"
#include "press/ff.h"
#include "press/kin.h"

/* Halt ramps decelerate this many times harder than homing moves (config [runtime] home_*):
 * 16 rad/s^2 at the crank is about 4 Nm at the motor, a small part of the peak torque. */
#define RT_HALT_FACTOR 4.0

const char *rt_strerror(rt_err_t e)
{
    switch (e) {
    case RT_OK:
        return "ok";
    case RT_E_NOMEM:
        return "out of memory";
    case RT_E_CONFIG:
        return "configuration not usable by the runtime";
    }
    return "unknown rt error";
}

rt_err_t rt_init(rt_t *rt, const cfg_press_t *cfg, double period_s)
{
    memset(rt, 0, sizeof *rt);
    rt->cfg = *cfg;
    rt->period_s = period_s > 0 ? period_s : cfg->runtime.period_s;
    double ratio = drv_ratio_total(&cfg->train);
    double cpr = cfg->drive.encoder_counts_per_rev;
    if (!(rt->period_s > 0) || !(ratio > 0) || !(cpr > 0) ||
        !(cfg->train.motor.torque_rated_Nm > 0))
        return RT_E_CONFIG;
    rt->counts_per_rad = cpr * ratio / (2.0 * M_PI);
    rt->motor_rad_per_count = 2.0 * M_PI / cpr;
    rt->per_mille_Nm = cfg->train.motor.torque_rated_Nm / 1000.0;
    rt->home_lim.v_max = cfg->runtime.home_speed_rad_s;
    rt->home_lim.a_max = cfg->runtime.home_accel_rad_s2;
    rt->home_lim.j_max = cfg->runtime.home_jerk_rad_s3;
    cia402_init(&rt->drive);
    sup_init(&rt->sup, &rt->cfg);
    diepro_init(&rt->diepro, &rt->cfg.diepro);
    learn_init(&rt->learn, &rt->cfg.learn);
    comp_init(&rt->comp, &rt->cfg);
    fbloop_init(&rt->fb, &rt->cfg, rt->period_s);
    bdc_init(&rt->bdc, &rt->cfg);
    rt->ratio = ratio;
    rt->comp_J_Nm_s2 =
        drv_motor_torque(&cfg->train, 0.0, 1.0, 0.0) - drv_motor_torque(&cfg->train, 0.0, 0.0, 0.0);
    if (spsc_init(&rt->cmds, sizeof(rt_command_t), RT_COMMAND_RING) != 0 ||
        spsc_init(&rt->events, sizeof(rt_event_t), RT_EVENT_RING) != 0 ||
        spsc_init(&rt->records, sizeof(rt_record_t), RT_RECORD_RING) != 0 ||
        spsc_init(&rt->prof_in, sizeof(rt_profile_t *), RT_PROFILE_RING) != 0 ||
        spsc_init(&rt->prof_out, sizeof(rt_profile_t *), 2 * RT_PROFILE_RING + 2) != 0) {
        rt_fini(rt);
        return RT_E_NOMEM;
    }
    rt->state = PLC_DISABLED;
    rt->motion = RT_M_NONE;
    rt->feedback_age = 1;
    rt->ref = &rt->hist[RT_HIST - 1];
    double kp = cfg->drive.pos_kp_1_s;
    rt->force_settle_cycles =
        kp > 0 ? (unsigned)ceil(RT_FORCE_SETTLE_TC / (kp * rt->period_s) - 1e-9) : 8u;
    rt->force_settle = rt->force_settle_cycles;
    return RT_OK;
}

void rt_set_feedback_age(rt_t *rt, unsigned age, int reuse)
{
    rt->feedback_age = age < 1 ? 1 : age >= RT_HIST ? RT_HIST - 1 : age;
    rt->feedback_reuse = reuse != 0;
}

void rt_fini(rt_t *rt)
{
    rt_profile_t *p;
    if (rt->prof_in.buf)
        while (spsc_pop(&rt->prof_in, &p) == 0)
            rt_profile_free(p);
    if (rt->prof_out.buf)
        while (spsc_pop(&rt->prof_out, &p) == 0)
            rt_profile_free(p);
    rt_profile_free(rt->active);
    rt_profile_free(rt->queued);
    rt->active = rt->queued = NULL;
    spsc_fini(&rt->cmds);
    spsc_fini(&rt->events);
    spsc_fini(&rt->records);
    spsc_fini(&rt->prof_in);
    spsc_fini(&rt->prof_out);
}

rt_profile_t *rt_profile_new(cam_table_t *cam)
{
    rt_profile_t *p = calloc(1, sizeof *p);
    if (p == NULL)
        return NULL;
    p->cam = *cam;
    memset(cam, 0, sizeof *cam);
    for (size_t i = 0; i < p->cam.n; i++)
        if (fabs(p->cam.w[i]) > p->w_max_rad_s)
            p->w_max_rad_s = fabs(p->cam.w[i]);
    p->spm = p->cam.cycle_time_s > 0 ? 60.0 / p->cam.cycle_time_s : 0.0;
    return p;
}

void rt_profile_free(rt_profile_t *p)
{
    if (p == NULL)
        return;
    cam_fini(&p->cam);
    free(p);
}

int rt_post_command(rt_t *rt, const rt_command_t *c)
{
    return spsc_push(&rt->cmds, c);
}

int rt_post_profile(rt_t *rt, rt_profile_t *p)
{
    return spsc_push(&rt->prof_in, &p);
}

int rt_pop_record(rt_t *rt, rt_record_t *r)
{
    return spsc_pop(&rt->records, r);
}

int rt_pop_event(rt_t *rt, rt_event_t *e)
{
    return spsc_pop(&rt->events, e);
}

rt_profile_t *rt_pop_retired(rt_t *rt)
{
    rt_profile_t *p = NULL;
    return spsc_pop(&rt->prof_out, &p) == 0 ? p : NULL;
}

/* ---- helpers used by the phases ------------------------------------------------------------ */

static void push_event(rt_t *rt, rt_event_t *e)
{
    e->cycle = rt->cycle;
    (void)spsc_push(&rt->events, e);
}

static void retire(rt_t *rt, rt_profile_t *p)
{
    /* The ring is sized for every profile that can be in flight; should it ever be full the
     * profile is leaked rather than freed here (no free() in the cycle). */
    if (p != NULL)
        (void)spsc_push(&rt->prof_out, &p);
}

/* A profile became active: what was learned for the last one does not hold for it. */
static void learned_reset(rt_t *rt)
{
    diepro_reset(&rt->diepro);
    learn_reset(&rt->learn);
    bdc_reset(&rt->bdc);
}

static void profile_event(rt_t *rt, rt_event_kind_t kind, const rt_profile_t *p)
{
    if (kind == RT_EV_PROFILE_ACTIVE)
        learned_reset(rt);
    rt_event_t e;
    memset(&e, 0, sizeof e);
    e.kind = kind;
    e.value = p->spm;
    memcpy(e.name, p->cam.name, CAM_NAME_LEN);
    e.name[CAM_NAME_LEN - 1] = '\0';
    push_event(rt, &e);
}

static void alarm_event(rt_t *rt, sup_alarm_t a, int active, double value, double limit, double h,
                        double limit_lo)
{
    rt_event_t e;
    memset(&e, 0, sizeof e);
    e.kind = RT_EV_ALARM;
    e.alarm = a;
    e.active = active;
    e.value = value;
    e.limit = limit;
    e.height_m = h;
    e.limit_lo = limit_lo;
    push_event(rt, &e);
}

static plc_view_t view(const rt_t *rt)
{
    plc_view_t v = {.state = rt->state, .homed = rt->homed, .have_profile = rt->active != NULL};
    return v;
}

static void cancel_run(rt_t *rt)
{
    rt->strokes_left = 0;
    rt->continuous = 0;
    rt->stop_at_end = 0;
    rt->start_after_move = 0;
    rt->move = RT_MV_NONE;
    rt->settle = 0;
    rt->after_stop = 0;
    rt->need_runup = 0;
}

static void hold(rt_t *rt, double th)
{
    rt->motion = RT_M_HOLD;
    rt->sp_end.th = th;
    rt->sp_end.w = rt->sp_end.al = 0.0;
}

/* A trip, an emergency stop or a drive fault: ErrorStop now; the drive quick-stops in this same
 * cycle (write outputs asks for it while the power stage is on). Each alarm is reported once
 * while it is latched. */
static void error_stop(rt_t *rt, const sup_trip_t *t)
{
    uint32_t bit = 1u << (unsigned)t->alarm;
    if (!(rt->alarms & bit)) {
        rt->alarms |= bit;
        alarm_event(rt, t->alarm, 1, t->value, t->limit, t->height_m, t->limit_lo);
    }
    if (rt->state != PLC_ERROR_STOP) {
        rt->state = PLC_ERROR_STOP;
        rt->motion = RT_M_NONE;
        cancel_run(rt);
    }
}

static void trip(rt_t *rt, sup_alarm_t a, double value, double limit)
{
    sup_trip_t t = {.alarm = a, .value = value, .limit = limit, .height_m = rt->s_act};
    error_stop(rt, &t);
}

/* Moves every stored crank angle by d (a new homing offset): the motion does not jump. */
static void shift_angles(rt_t *rt, double d)
{
    rt->off_rad += d;
    rt->th_act += d;
    rt->sp_end.th += d;
    rt->sp_mid.th += d;
    for (int i = 0; i < RT_HIST; i++) {
        rt->hist[i].end.th += d;
        rt->hist[i].mid.th += d;
    }
}

static int plan_move(rt_t *rt, double to, rt_move_t mv)
{
    if (traj_plan_move(&rt->traj, rt->sp_end.th, to, &rt->home_lim) != TRAJ_OK)
        return -1;
    rt->traj_t = 0.0;
    rt->traj_rev = 0;
    rt->motion = RT_M_TRAJ;
    rt->move = mv;
    return 0;
}

static traj_limits_t halt_limits(const rt_t *rt)
{
    traj_limits_t l = rt->home_lim;
    l.a_max *= RT_HALT_FACTOR;
    l.j_max *= RT_HALT_FACTOR;
    l.v_max = 1e9; /* a stop only slows down: no speed limit applies */
    return l;
}

/* A stop ramp from the current setpoint state (a move being stopped or halted, or the end of a
 * run of a moving cam). */
static void plan_stop(rt_t *rt, rt_move_t mv, plc_state_t during)
{
    traj_limits_t l = halt_limits(rt);
    if (traj_plan_stop(&rt->traj, rt->sp_end.th, rt->sp_end.w, rt->sp_end.al, &l) != TRAJ_OK) {
        hold(rt, rt->sp_end.th);
        rt->state = PLC_STANDSTILL;
        return;
    }
    rt->traj_t = 0.0;
    rt->traj_rev = 0;
    rt->motion = RT_M_TRAJ;
    rt->move = mv;
    rt->state = during;
}

/* Nearest angle th0 + 2 pi m to th. */
static double nearest_turn(double th0, double th)
{
    return th0 + 2.0 * M_PI * round((th - th0) / (2.0 * M_PI));
}

/* The cam at cam time tau (may run past the stroke end into the next stroke) of the run. */
static void cam_sp(const rt_t *rt, double tau, rt_sp_t *sp, cam_sample_t *cs)
{
    const cam_table_t *c = &rt->active->cam;
    unsigned long k = rt->k_run;
    while (tau >= c->cycle_time_s && c->cycle_time_s > 0) {
        tau -= c->cycle_time_s;
        k++;
    }
    cam_eval_stroke(c, k, tau, cs);
    sp->th = cs->theta_rad + rt->base_rad;
    sp->w = cs->w_rad_s;
    sp->al = cs->al_rad_s2;
}

/* The move's setpoint at time t into it (run backwards for a run-up). */
static void traj_sp(const rt_t *rt, double t, rt_sp_t *sp)
{
    traj_point_t q;
    if (rt->traj_rev) {
        traj_eval(&rt->traj, rt->traj.duration_s - t, &q);
        sp->th = rt->rev_anchor - q.p;
        sp->w = q.v;
        sp->al = -q.a;
        return;
    }
    traj_eval(&rt->traj, t, &q);
    sp->th = q.p;
    sp->w = q.v;
    sp->al = q.a;
}

/* Engages the cam at its start (the crank is there, at rest). */
static void begin_cam(rt_t *rt)
{
    const cam_table_t *c = &rt->active->cam;
    rt->base_rad = nearest_turn(c->theta_start_rad, rt->sp_end.th) - c->theta_start_rad;
    rt->k_run = 0;
    rt->tau = 0.0;
    rt->cam_ticks = 0;
    rt->motion = RT_M_CAM;
    rt->state = PLC_SYNCHRONIZED_MOTION;
    rt->start_after_move = 0;
    diepro_stroke_begin(&rt->diepro);
    learn_stroke_begin(&rt->learn);
    bdc_stroke_begin(&rt->bdc);
}

/* The run-up into a cam that starts with crank speed w0 and acceleration al0: the time reverse
 * of a stop ramp from (w0, -al0). It starts at rest L before the cam's start and ends exactly in
 * the cam's start state, on a cycle boundary (its clock starts at D - ceil(D/T) T <= 0, where the
 * plan still holds its rest state). */
static void start_runup(rt_t *rt)
{
    double D = rt->runup.duration_s, T = rt->period_s;
    rt->traj = rt->runup;
    rt->traj_rev = 1;
    rt->traj_t = D - ceil(D / T - 1e-9) * T;
    rt->motion = RT_M_TRAJ;
    rt->move = RT_MV_RUNUP;
    rt->state = PLC_DISCRETE_MOTION;
}

/* Start: engage the cam if the crank is at the profile's start, else move there first; a cam
 * that starts moving is entered through a run-up. */
static void begin_run(rt_t *rt)
{
    const cam_table_t *c = &rt->active->cam;
    double start = nearest_turn(c->theta_start_rad, rt->sp_end.th);
    cam_sample_t cs;
    cam_eval_stroke(c, 0, 0.0, &cs);
    rt->need_runup = 0;
    rt->start_after_move = 1;
    rt->state = PLC_DISCRETE_MOTION;
    if (fabs(cs.w_rad_s) >= RT_STANDSTILL_RAD_S) {
        traj_limits_t l = halt_limits(rt);
        if (traj_plan_stop(&rt->runup, 0.0, cs.w_rad_s, -cs.al_rad_s2, &l) != TRAJ_OK) {
            trip(rt, SUP_HOMING_FAILED, 0, 0);
            return;
        }
        rt->need_runup = 1;
        rt->rev_anchor = start;
        double from = start - traj_end(&rt->runup);
        if (fabs(from - rt->sp_end.th) < RT_AT_START_RAD) {
            start_runup(rt);
            return;
        }
        if (plan_move(rt, from, RT_MV_TO_START) != 0)
            trip(rt, SUP_HOMING_FAILED, 0, 0);
        return;
    }
    if (fabs(start - rt->sp_end.th) < RT_AT_START_RAD) {
        begin_cam(rt);
        return;
    }
    if (plan_move(rt, start, RT_MV_TO_START) != 0)
        trip(rt, SUP_HOMING_FAILED, 0, 0);
}

static int cam_engaged(const rt_t *rt)
{
    return rt->motion == RT_M_CAM || rt->motion == RT_M_CAM_HALT || rt->start_after_move;
}

/* ---- phase helpers ------------------------------------------------------------------------- */

static void apply_command(rt_t *rt, const rt_command_t *c)
{
    switch (c->cmd) {
    case PLC_CMD_POWER_ON:
        rt->power_req = 1;
        rt->no_drive_cycles = 0;
        break;
    case PLC_CMD_POWER_OFF:
        rt->power_req = 0;
        if (rt->state == PLC_STANDSTILL) {
            rt->state = PLC_DISABLED;
            rt->motion = RT_M_NONE;
        }
        break;
    case PLC_CMD_HOME:
        rt->state = PLC_HOMING;
        rt->homed = 0;
        rt->home_phi0 = rt->th_act - rt->off_rad;
        rt->home_s0 = rt->s_act;
        if (plan_move(rt, rt->sp_end.th + RT_HOME_PROBE_RAD, RT_MV_HOME_PROBE) != 0)
            trip(rt, SUP_HOMING_FAILED, 0, 0);
        break;
    case PLC_CMD_JOG:
        rt->state = PLC_DISCRETE_MOTION;
        if (plan_move(rt, rt->sp_end.th + c->jog_rad, RT_MV_JOG) != 0)
            hold(rt, rt->sp_end.th);
        break;
    case PLC_CMD_START:
        rt->continuous = c->continuous != 0;
        rt->strokes_left = rt->continuous ? 0 : (c->count == 0 ? 1 : c->count);
        rt->stop_at_end = 0;
        begin_run(rt);
        break;
    case PLC_CMD_STOP:
        if (rt->motion == RT_M_CAM) {
            rt->stop_at_end = 1;
        } else if (rt->motion == RT_M_TRAJ && rt->move != RT_MV_STOP) {
            cancel_run(rt);
            plan_stop(rt, RT_MV_STOP, PLC_STOPPING);
        }
        break;
    case PLC_CMD_HALT:
        if (rt->motion == RT_M_CAM) {
            /* Decelerate the cam's time scale: the ram stays on the profile's path. */
            traj_limits_t l = halt_limits(rt);
            double w = rt->active->w_max_rad_s > 0.1 ? rt->active->w_max_rad_s : 0.1;
            l.a_max /= w;
            l.j_max /= w;
            if (traj_plan_stop(&rt->traj, rt->tau, 1.0, 0.0, &l) == TRAJ_OK) {
                rt->traj_t = 0.0;
                rt->motion = RT_M_CAM_HALT;
                rt->state = PLC_DISCRETE_MOTION;
                rt->strokes_left = 0;
                rt->continuous = 0;
                rt->stop_at_end = 0;
            }
        } else if (rt->motion == RT_M_TRAJ && rt->move != RT_MV_STOP && rt->move != RT_MV_HALT) {
            cancel_run(rt);
            plan_stop(rt, RT_MV_HALT, PLC_DISCRETE_MOTION);
        }
        break;
    case PLC_CMD_QUICK_STOP:
        if (rt->state != PLC_DISABLED && rt->state != PLC_ERROR_STOP) {
            /* The drive's own quick-stop ramp, requested in this cycle's outputs. */
            cancel_run(rt);
            rt->state = PLC_STOPPING;
            rt->motion = RT_M_NONE;
            rt->qs_phase = 1;
        }
        break;
    case PLC_CMD_ESTOP:
        rt->power_req = 0;
        trip(rt, SUP_ESTOP, 0, 0);
        break;
    case PLC_CMD_RESET: {
        /* MC_Reset: clear the latched alarms and the drive's fault; the axis re-enters through
         * Disabled (and powers up again if power is still requested). */
        for (unsigned a = 1; a < SUP_ALARM_COUNT; a++)
            if (rt->alarms & (1u << a))
                alarm_event(rt, (sup_alarm_t)a, 0, 0, 0, rt->s_act, 0);
        rt->alarms = 0;
        rt->no_drive_cycles = 0;
        rt->reset_cycles = 0;
        cia402_fault_reset(&rt->drive);
        rt->state = PLC_DISABLED;
        rt->motion = RT_M_NONE;
        break;
    }
    case PLC_CMD_LEARN:
        if (c->count == 2)
            learn_reset(&rt->learn);
        else
            learn_set_on(&rt->learn, c->count == 1);
        break;
    case PLC_CMD_SELECT:
    case PLC_CMD_COUNT:
        break;
    }
}

/* Homing, after the probe: the crank angle from the ram's linear encoder at two points. Each
 * height has two candidate angles (down and up stroke); the probe's known crank increment tells
 * which one is right. The angle is then taken at whichever point has the larger ds/dtheta (the
 * better-conditioned inverse). Returns the new offset, or -1 with the residual. */
static int home_resolve(rt_t *rt, double *off, double *resid)
{
    const kin_params_t *k = &rt->cfg.mech.kin;
    double stroke = 2.0 * k->r_m;
    double s0 = fmin(fmax(rt->home_s0, 0.0), stroke);
    double s1 = fmin(fmax(rt->s_act, 0.0), stroke);
    double phi1 = rt->th_act - rt->off_rad, d = phi1 - rt->home_phi0;
    double best = INFINITY, th0 = 0.0;
    for (int br = -1; br <= 1; br += 2) {
        double c;
        if (kin_theta_from_s(k, s0, br, &c) != KIN_OK)
            continue;
        double e = fabs(kin_s(k, c + d) - s1);
        if (e < best) {
            best = e;
            th0 = c;
        }
    }
    *resid = best;
    if (!(best <= RT_HOME_TOL_M))
        return -1;
    double th1 = th0 + d;
    if (fabs(kin_ds(k, th1)) > fabs(kin_ds(k, th0))) {
        double c;
        if (kin_theta_from_s(k, s1, sin(th1) >= 0 ? 1 : -1, &c) == KIN_OK)
            th1 = nearest_turn(c, th1);
        *off = th1 - phi1;
    } else {
        *off = th0 - rt->home_phi0;
    }
    return 0;
}

static void move_done(rt_t *rt)
{
    double end = traj_end(&rt->traj);
    switch (rt->move) {
    case RT_MV_HOME_PROBE: {
        double off, resid;
        if (home_resolve(rt, &off, &resid) != 0) {
            trip(rt, SUP_HOMING_FAILED, resid, RT_HOME_TOL_M);
            return;
        }
        hold(rt, end);
        shift_angles(rt, off - rt->off_rad);
        rt->angle_known = 1;
        /* TDC nearest to where the probe ended: an odd multiple of pi. */
        double tdc = nearest_turn(M_PI, rt->sp_end.th);
        if (plan_move(rt, tdc, RT_MV_HOME_TDC) != 0)
            trip(rt, SUP_HOMING_FAILED, 0, 0);
        return;
    }
    case RT_MV_HOME_TDC:
        /* Rebase: this TDC is -pi, the start of stroke 0 of a rotary profile. */
        hold(rt, end);
        shift_angles(rt, -M_PI - end);
        rt->homed = 1;
        rt->state = PLC_STANDSTILL;
        rt->move = RT_MV_NONE;
        return;
    case RT_MV_TO_START:
        hold(rt, end);
        rt->move = RT_MV_NONE;
        if (rt->start_after_move && rt->active != NULL && rt->need_runup)
            start_runup(rt);
        else if (rt->start_after_move && rt->active != NULL)
            begin_cam(rt);
        else
            rt->state = PLC_STANDSTILL;
        return;
    case RT_MV_RUNUP:
        /* The last cycle ended in the cam's start state: engage it. */
        rt->traj_rev = 0;
        rt->move = RT_MV_NONE;
        rt->sp_end.th = rt->rev_anchor;
        begin_cam(rt);
        return;
    case RT_MV_STOP:
        hold(rt, end);
        rt->move = RT_MV_NONE;
        if (rt->after_stop == 2 && rt->active != NULL) {
            rt->after_stop = 0;
            begin_run(rt);
            return;
        }
        if (rt->after_stop == 1 && rt->active != NULL) {
            rt->after_stop = 0;
            double start = nearest_turn(rt->active->cam.theta_start_rad, end);
            rt->state = PLC_DISCRETE_MOTION;
            if (plan_move(rt, start, RT_MV_TO_TDC) != 0)
                rt->state = PLC_STANDSTILL;
            return;
        }
        rt->after_stop = 0;
        rt->state = PLC_STANDSTILL;
        return;
    default:
        hold(rt, end);
        rt->move = RT_MV_NONE;
        rt->state = PLC_STANDSTILL;
        return;
    }
}

/* The stroke ended at t = k T (the cam time reached the cycle time): count it, swap in a queued
 * profile (this is the TDC, on a cycle boundary), and continue, stop or move on. */
static void stroke_end(rt_t *rt)
{
    rt->stroke_count++;
    diepro_stroke_end(&rt->diepro, 1); /* a stroke with a trip never gets here */
    learn_stroke_end(&rt->learn, 1);
    bdc_stroke_end(&rt->bdc, 1);
    bdc_stroke_begin(&rt->bdc);
    if (!rt->continuous && rt->strokes_left > 0)
        rt->strokes_left--;
    int more = !rt->stop_at_end && (rt->continuous || rt->strokes_left > 0);
    rt_sp_t endp = rt->sp_end; /* = the cam at the stroke end (sp_end of the last cycle) */
    int seamless = 1;
    if (rt->queued != NULL) {
        retire(rt, rt->active);
        rt->active = rt->queued;
        rt->queued = NULL;
        profile_event(rt, RT_EV_PROFILE_ACTIVE, rt->active);
        const cam_table_t *c = &rt->active->cam;
        double start = nearest_turn(c->theta_start_rad, endp.th);
        cam_sample_t cs;
        cam_eval(c, 0.0, &cs);
        seamless = fabs(start - endp.th) < RT_AT_START_RAD && fabs(cs.w_rad_s - endp.w) < 1e-3;
        rt->k_run = 0;
        rt->base_rad = start - c->theta_start_rad;
    } else {
        rt->k_run++;
    }
    rt->tau = 0.0;
    rt->cam_ticks = 0;
    if (more && seamless)
        return;
    if (fabs(endp.w) < RT_STANDSTILL_RAD_S) {
        hold(rt, endp.th);
        if (more) {
            begin_run(rt);
            return;
        }
        cancel_run(rt);
        rt->state = PLC_STANDSTILL;
        return;
    }
    /* The cam ends moving (it turns through TDC): a stop ramp, then back to the TDC, or on to
     * the new profile's start when strokes remain. */
    unsigned long left = rt->strokes_left;
    int cont = rt->continuous;
    cancel_run(rt);
    plan_stop(rt, RT_MV_STOP, PLC_DISCRETE_MOTION);
    rt->after_stop = more ? 2 : 1;
    if (more) {
        rt->strokes_left = left;
        rt->continuous = cont;
    }
}

static cia402_request_t drive_request(const rt_t *rt)
{
    cia402_state_t ds = rt->drive.state;
    switch (rt->state) {
    case PLC_ERROR_STOP:
        /* Quick stop while the drive is, or may be, powered: with the link lost its state is
         * unknown, and a drive that sees these frames again must ramp down on its quick-stop
         * deceleration (CiA 402 0x6007 = 3, 0x605A), not drop its power stage onto the brake. */
        return cia402_powered(ds) || !rt->link_up ? CIA402_REQ_QUICK_STOP : CIA402_REQ_DISABLE;
    case PLC_DISABLED:
        return rt->power_req ? CIA402_REQ_ENABLE : CIA402_REQ_DISABLE;
    case PLC_STOPPING:
        /* Quick stop: until the drive has finished it, then power up again. */
        if (rt->motion == RT_M_NONE && rt->qs_phase == 1)
            return CIA402_REQ_QUICK_STOP;
        return CIA402_REQ_ENABLE;
    default:
        return CIA402_REQ_ENABLE;
    }
}

/* Profiles handed over: active at once while the cam is not engaged, else queued for the next
 * TDC (a newer one replaces a queued one). */
static void take_profiles(rt_t *rt)
{
    rt_profile_t *np;
    while (spsc_pop(&rt->prof_in, &np) == 0) {
        if (cam_engaged(rt)) {
            retire(rt, rt->queued);
            rt->queued = np;
            profile_event(rt, RT_EV_PROFILE_QUEUED, np);
        } else {
            retire(rt, rt->active);
            rt->active = np;
            profile_event(rt, RT_EV_PROFILE_ACTIVE, np);
        }
    }
    if (rt->queued != NULL && !cam_engaged(rt)) {
        retire(rt, rt->active);
        rt->active = rt->queued;
        rt->queued = NULL;
        profile_event(rt, RT_EV_PROFILE_ACTIVE, rt->active);
    }
}

void rt_idle(rt_t *rt)
{
    take_profiles(rt);
}

/* ---- the cycle's phases -------------------------------------------------------------------- */

/* What one cycle's phases hand each other; it lives on the cycle's stack. */
typedef struct rt_cyc {
    const rt_drive_in_t *in; /* the newest feedback taken since the last cycle, or NULL */
    cia402_state_t ds;       /* the drive's state as decoded in this cycle */
    double tau_k;            /* cam time at t = k T (0 at the TDC that ended a stroke) */
    int controlled;          /* the master's setpoint drives an enabled drive (supervision) */
    double s_cmd, v_cmd;     /* ram height and speed of the command the feedback belongs to */
    uint16_t cw;             /* the controlword sent */
} rt_cyc_t;

/* 1. Read inputs: the newest feedback; the motor position is unwrapped (int32 counts wrap)
 *    and everything converted to SI (crank rad, m, Nm) for the instant t = k T. */
static void read_inputs(rt_t *rt, rt_cyc_t *c)
{
    const double T = rt->period_s;
    const rt_drive_in_t *in = c->in;
    /* Fresh: a new answer (newer than the last one taken) to one of the last feedback_age
     * cycles; it is compared with what that cycle sent (hist). */
    rt->fresh = in != NULL && in->cycle_echo < rt->cycle &&
                in->cycle_echo + rt->feedback_age >= rt->cycle &&
                (!rt->have_echo || in->cycle_echo > rt->last_echo || rt->feedback_reuse);
    /* Did the drive run every setpoint since the last fresh answer, one drive cycle per master
     * cycle and none of them extrapolated? Not when frames were lost on the way to it (it ran
     * missing cycles: frames_missed grew) or when it ran only the newest of several (its clock
     * advanced less than the echo: the reference jumped by the cycles it never saw). */
    int followed = 0;
    uint64_t ahead = 0; /* drive cycles the answer's values were sampled after its echo */
    if (rt->fresh && rt->have_echo && rt->link_up) {
        uint64_t d_echo = in->cycle_echo - rt->last_echo;
        double d_drive = (double)(in->drive_time_ns - rt->in.drive_time_ns) * 1e-9 / T;
        followed = in->frames_missed == rt->in.frames_missed && d_echo >= 1 &&
                   fabs(d_drive - (double)d_echo) < 0.5;
        /* More drive cycles than echoes: the drive's clock ran cycles past the echoed one on
         * its extrapolated setpoint (frames that did not come in time) and sampled these values
         * at the end of the last of them. Counted from the answer in hand, which was itself
         * sampled a_prev = last_ref - last_echo cycles after its echo: of the d_drive cycles
         * since, the ones up to the new echo's frame advanced the master's cycles one for one
         * (d_echo - a_prev of them), the rest ran after it:
         *     ahead = a_prev + d_drive - d_echo.
         * A drive that ran fewer cycles than echoes skipped setpoints (it is behind): its values
         * belong to the echoed frame (ahead 0). The extrapolated cycles all count in
         * frames_missed, which bounds ahead from above, so that an answer in hand whose a_prev
         * was wrong (one from before the drive's first frame) is not carried on. */
        double a_prev = (double)(rt->last_ref - rt->last_echo);
        double a = a_prev + d_drive - (double)d_echo;
        double missed = (double)(uint32_t)(in->frames_missed - rt->in.frames_missed);
        if (a > missed)
            a = missed;
        if (a > 0.5)
            ahead = (uint64_t)llround(a);
    }
    if (rt->fresh && !followed)
        rt->force_settle = rt->force_settle_cycles;
    else if (rt->fresh && rt->force_settle > 0)
        rt->force_settle--;
    if (rt->fresh) {
        rt->last_echo = in->cycle_echo;
        rt->have_echo = 1;
    }
    /* The setpoints the feedback in hand belongs to: this answer's cycle (or, when the drive
     * sampled it `ahead` cycles later, that cycle: an actual is compared with the command of the
     * instant it was taken, as on distributed clocks), or while no fresh one came the last
     * answered cycle (so that command and actual in the record and in the checks always belong
     * to the same cycle), or the last cycle when that is too old to be kept. */
    uint64_t ref_cycle = rt->cycle - 1;
    if (rt->fresh)
        ref_cycle = rt->last_ref =
            in->cycle_echo + ahead < rt->cycle ? in->cycle_echo + ahead : rt->cycle - 1;
    else if (rt->have_echo && rt->last_ref + RT_HIST > rt->cycle)
        ref_cycle = rt->last_ref;
    rt->ref = &rt->hist[ref_cycle % RT_HIST];
    /* Only fresh feedback is used: an answer to an old cycle (a late or duplicated frame) or
     * to a cycle this master never sent (another master on the bus) changes nothing. */
    if (rt->fresh) {
        if (!rt->link_up)
            rt->pos_counts = in->position_actual;
        else
            rt->pos_counts += (int32_t)((uint32_t)in->position_actual - (uint32_t)rt->pos_raw);
        rt->pos_raw = in->position_actual;
        rt->in = *in;
    }
    rt->th_act = (double)rt->pos_counts / rt->counts_per_rad + rt->off_rad;
    rt->w_act = (double)rt->in.velocity_actual / rt->counts_per_rad;
    rt->s_act = (double)rt->in.ram_encoder_nm * 1e-9;
    rt->tau_act = (double)rt->in.torque_actual * rt->per_mille_Nm;
    rt->fe_motor_rad = (double)rt->in.following_error_actual * rt->motor_rad_per_count;
}

/* 2. Working counter and watchdog: feedback that does not answer the last cycle is a lost
 *    frame; watchdog_cycles in a row loses the link (and the homing), a fault when powered. */
static void supervise_link(rt_t *rt)
{
    sup_trip_t tr;
    if (rt->link_up) {
        if (!rt->fresh)
            rt->frames_lost++;
        if (sup_watchdog(&rt->sup, rt->fresh, rt->s_act, &tr)) {
            int powered = rt->power_req || rt->state != PLC_DISABLED ||
                          cia402_powered(cia402_decode(rt->in.statusword));
            if (powered)
                error_stop(rt, &tr);
            rt->link_up = 0;
            rt->homed = 0;
            rt->angle_known = 0;
        }
    } else if (rt->fresh) {
        rt->link_up = 1;
        rt->no_drive_cycles = 0;
        (void)sup_watchdog(&rt->sup, 1, rt->s_act, &tr);
    } else if (rt->power_req && ++rt->no_drive_cycles >= RT_NO_DRIVE_CYCLES) {
        rt->power_req = 0;
        trip(rt, SUP_NO_DRIVE, (double)rt->no_drive_cycles, RT_NO_DRIVE_CYCLES);
    }
}

/* 3. CiA 402 master: decode the drive's state; a drive fault, or a drive that leaves
 *    Operation enabled under a powered axis, is ErrorStop (the controlword is chosen last). */
static void master_drive(rt_t *rt, rt_cyc_t *c)
{
    cia402_state_t ds = rt->link_up ? cia402_decode(rt->in.statusword) : CIA402_UNKNOWN;
    c->ds = rt->drive.state = ds;
    if (rt->link_up && cia402_faulted(ds) && !rt->drive.reset_requested &&
        !(rt->alarms & (1u << SUP_DRIVE_FAULT)))
        trip(rt, SUP_DRIVE_FAULT, (double)rt->in.error_code, 0);
    if (rt->link_up && ds != CIA402_OPERATION_ENABLED && !cia402_faulted(ds) &&
        (rt->state == PLC_STANDSTILL || rt->state == PLC_HOMING ||
         rt->state == PLC_DISCRETE_MOTION || rt->state == PLC_SYNCHRONIZED_MOTION ||
         (rt->state == PLC_STOPPING && rt->motion != RT_M_NONE)))
        trip(rt, SUP_DRIVE_LOST_POWER, (double)rt->in.statusword, 0);
}

/* 4. Axis state machine: profiles handed over (active now, or queued for the next TDC while
 *    the cam runs), commands checked and applied, transitions the drive completes. */
static void run_axis_state(rt_t *rt, const rt_cyc_t *c)
{
    const cia402_state_t ds = c->ds;
    take_profiles(rt);
    rt_command_t cmd;
    for (int i = 0; i < RT_CMDS_PER_CYCLE && spsc_pop(&rt->cmds, &cmd) == 0; i++) {
        rt_event_t e;
        memset(&e, 0, sizeof e);
        e.kind = RT_EV_COMMAND;
        e.command = cmd;
        e.view = view(rt);
        e.reason = plc_check(&e.view, cmd.cmd);
        if (e.reason == PLC_ACCEPTED)
            apply_command(rt, &cmd);
        push_event(rt, &e);
    }
    if (rt->state == PLC_DISABLED && rt->power_req && ds == CIA402_OPERATION_ENABLED) {
        rt->state = PLC_STANDSTILL;
        hold(rt, rt->th_act);
    }
    if (rt->state == PLC_STOPPING && rt->motion == RT_M_NONE) {
        if (rt->qs_phase == 1 && ds != CIA402_OPERATION_ENABLED && ds != CIA402_QUICK_STOP_ACTIVE)
            rt->qs_phase = 2;
        if (rt->qs_phase == 2 && ds == CIA402_OPERATION_ENABLED) {
            rt->qs_phase = 0;
            rt->state = PLC_STANDSTILL;
            hold(rt, rt->th_act);
        }
    }
    if (rt->drive.reset_requested && ds == CIA402_FAULT &&
        ++rt->reset_cycles > 3 * CIA402_RESET_HOLD_CYCLES) {
        /* The drive refused the reset: its cause is still there. */
        rt->drive.reset_requested = 0;
        trip(rt, SUP_DRIVE_FAULT, (double)rt->in.error_code, 0);
    }
}

/* 5. Setpoints: for t = (k+1) T (the target) and (k + 1/2) T (for the offsets), from the cam
 *    at the cycle's time, a jerk-limited move, a hold, or the actual position. */
static void make_setpoints(rt_t *rt, rt_cyc_t *c)
{
    const double T = rt->period_s;
    if (rt->motion == RT_M_CAM && rt->tau >= rt->active->cam.cycle_time_s - 0.5 * T)
        stroke_end(rt);
    c->tau_k = rt->tau;
    if (rt->motion == RT_M_TRAJ && rt->traj_t >= rt->traj.duration_s - 1e-9) {
        if (rt->move == RT_MV_HOME_PROBE && rt->settle == 0)
            rt->settle = RT_SETTLE_CYCLES;
        if (rt->settle > 1)
            rt->settle--;
        else {
            rt->settle = 0;
            move_done(rt);
        }
    }
    if (rt->motion == RT_M_CAM_HALT && rt->traj_t >= rt->traj.duration_s - 1e-9) {
        hold(rt, rt->sp_end.th);
        rt->state = PLC_STANDSTILL;
    }
    cam_sample_t cs;
    traj_point_t q;
    switch (rt->motion) {
    case RT_M_NONE:
        rt->sp_end.th = rt->sp_mid.th = rt->th_act;
        rt->sp_end.w = rt->sp_end.al = rt->sp_mid.w = rt->sp_mid.al = 0.0;
        break;
    case RT_M_HOLD:
        rt->sp_mid = rt->sp_end;
        break;
    case RT_M_TRAJ:
        traj_sp(rt, rt->traj_t + 0.5 * T, &rt->sp_mid);
        traj_sp(rt, rt->traj_t + T, &rt->sp_end);
        break;
    case RT_M_CAM:
        cam_sp(rt, rt->tau + 0.5 * T, &rt->sp_mid, &cs);
        cam_sp(rt, rt->tau + T, &rt->sp_end, &cs);
        break;
    case RT_M_CAM_HALT:
        /* theta(tau(t)): w = theta' tau', al = theta'' tau'^2 + theta' tau''. */
        traj_eval(&rt->traj, rt->traj_t + 0.5 * T, &q);
        cam_sp(rt, q.p, &rt->sp_mid, &cs);
        rt->sp_mid.al = rt->sp_mid.al * q.v * q.v + rt->sp_mid.w * q.a;
        rt->sp_mid.w *= q.v;
        traj_eval(&rt->traj, rt->traj_t + T, &q);
        cam_sp(rt, q.p, &rt->sp_end, &cs);
        rt->sp_end.al = rt->sp_end.al * q.v * q.v + rt->sp_end.w * q.a;
        rt->sp_end.w *= q.v;
        break;
    }
}

/* 6. Feedforward: velocity offset = the setpoint's crank speed at mid-cycle; torque offset =
 *    Eq. (7) + Eq. (13) (ff_eval) at mid-cycle with the expected forming force (cam_force). */
static void make_feedforward(rt_t *rt)
{
    double s_mid, v_mid;
    kin_ram_from_crank(&rt->cfg.mech.kin, rt->sp_mid.th, rt->sp_mid.w, rt->sp_mid.al, 0.0, &s_mid,
                       &v_mid, NULL, NULL);
    rt->force_ff = rt->active != NULL && rt->motion != RT_M_NONE
                       ? cam_force(&rt->active->cam, s_mid, v_mid)
                       : 0.0;
    /* The force the torque feedforward expects: the table corrected by what the strokes before
     * measured (learn.h), bounded by the capacity limit. */
    rt->force_learn = rt->motion == RT_M_CAM || rt->motion == RT_M_CAM_HALT
                          ? learn_force(&rt->learn, s_mid, v_mid, rt->force_ff,
                                        sup_tonnage_limit(&rt->sup, s_mid))
                          : rt->force_ff;
    if (rt->motion != RT_M_NONE) {
        ff_load_t ld;
        ff_eval(&rt->cfg, rt->sp_mid.th, rt->sp_mid.w, rt->sp_mid.al, rt->force_learn, &ld);
        rt->tau_ff = ld.motor_torque_Nm;
        /* The wind-up, backlash and frame stretch the load causes, added to the target. */
        double want = comp_offset(&rt->comp, rt->sp_end.th, ld.crank_torque_Nm, rt->force_learn);
        /* The BDC offset near the profile's lowest point (bdc.h), as a crank angle. */
        if (rt->motion == RT_M_CAM || rt->motion == RT_M_CAM_HALT) {
            const kin_params_t *k = &rt->cfg.mech.kin;
            double h = bdc_height(&rt->bdc, kin_s(k, rt->sp_end.th));
            double ds = kin_ds(k, rt->sp_end.th), ds0 = FB_DS0_M_RAD;
            want += h * ds / (ds * ds + ds0 * ds0);
        }
        rt->comp_want_rad = comp_slew(rt->comp_want_rad, want);
        /* Its path to the drive is shaped (comp_shape_step): the backlash is crossed as a move
         * that ends at rest on the other flank, its speed in the velocity offset (phase 8) and
         * the torque that accelerates the motor side through it in the torque offset. */
        comp_shape_step(&rt->comp_sh, rt->comp_want_rad, COMP_SHAPE_WN_RAD_S, rt->period_s);
        rt->comp_rad = rt->comp_sh.x;
        rt->tau_comp = rt->comp_J_Nm_s2 * rt->comp_sh.a_mean;
        rt->tau_ff += rt->tau_comp;
    } else {
        rt->tau_ff = rt->tau_comp = 0.0;
    }
}

/* In ErrorStop the setpoint follows the actual position and no feedforward is sent. */
static void stop_setpoints(rt_t *rt)
{
    if (rt->state == PLC_ERROR_STOP) {
        rt->motion = RT_M_NONE;
        rt->sp_end.th = rt->sp_mid.th = rt->th_act;
        rt->sp_end.w = rt->sp_end.al = rt->sp_mid.w = rt->sp_mid.al = 0.0;
        rt->tau_ff = 0.0;
    }
}

/* The force the tonnage monitor checks: whichever sees it, the larger of the estimate from the
 * drive's torque (where it is valid) and the frame strain gauges when the drive has the channel.
 * The gauges see the force everywhere, also in the last ~0.27 mm above BDC where the estimate is
 * blind (sup.h); the estimate needs no calibration (a gauge 1 % low would let the torque
 * saturate first where the capacity curve, not the rating, is the limit). */
static void tonnage_source(rt_t *rt, sup_input_t *si)
{
    if (rt->in.tonnage_status == 1) {
        double g = (double)rt->in.tonnage_N;
        si->force_N = si->force_valid && si->force_N > g ? si->force_N : g;
        si->force_valid = 1;
    }
    rt->force_tonnage = si->force_valid ? si->force_N : 0.0;
}

/* 7. Supervision: following errors (ram encoder, motor), torque saturation, tonnage envelope
 *    against ram height, overspeed. A trip is ErrorStop with a quick stop in this cycle. */
static void supervise(rt_t *rt, rt_cyc_t *c)
{
    sup_trip_t tr;
    /* The force (Eq. 7 solved for F) is the crank torque the motion with the commanded speed
     * and acceleration does not explain (the drive's torque less what the feedforward spent
     * accelerating the motor side through the compliance offset, comp_shape_step). That holds while the drive follows those setpoints:
     * not in the cycles after it skipped or extrapolated some (force_settle), where its
     * torque is the position loop catching up, e.g. 400 Nm at the limit after four frames
     * that never reached it (test_fault_hostile-realtime: 221 kN at 77 mm, no workpiece).
     * Meanwhile the estimate holds its last value and the tonnage is not checked; torque
     * saturation and the following errors are. */
    c->controlled =
        rt->motion != RT_M_NONE && rt->ref->controlled && c->ds == CIA402_OPERATION_ENABLED;
    rt->force_valid = 0;
    rt->force_tonnage = 0.0;
    if (c->controlled && rt->fresh && rt->angle_known && rt->force_settle == 0)
        rt->force_valid =
            sup_force_estimate(&rt->sup, rt->ref->mid.th, rt->ref->mid.w, rt->ref->mid.al,
                               rt->tau_act - rt->ref->tau_comp, &rt->force_meas);
    /* Until homing has related the encoder to the crank, the ram command is unknown: the ram
     * following error is not checked (the motor's is). The command's height and speed (for the
     * record) come from one evaluation at its angle. */
    const rt_sp_t *ref = &rt->ref->end;
    double s_end;
    kin_ram_from_crank(&rt->cfg.mech.kin, ref->th, ref->w, ref->al, 0.0, &s_end, &c->v_cmd, NULL,
                       NULL);
    c->s_cmd = rt->angle_known ? s_end : rt->s_act;
    if (rt->fresh && rt->link_up && rt->state != PLC_ERROR_STOP) {
        sup_input_t si = {
            .motion = c->controlled,
            .fe_ram_m = c->s_cmd - rt->s_act,
            .fe_motor_rad = rt->fe_motor_rad,
            .torque_Nm = rt->tau_act,
            .internal_limit = (rt->in.statusword & CIA402_SW_INTERNAL_LIMIT) != 0,
            .crank_speed_rad_s = rt->w_act,
            .height_m = rt->s_act,
            .force_N = rt->force_meas,
            .force_valid = rt->force_valid,
        };
        tonnage_source(rt, &si);
        rt->sup.lim.fe_ram_m = rt->active != NULL && rt->active->cam.fe_window_m > 0
                                   ? rt->active->cam.fe_window_m
                                   : rt->cfg.runtime.fe_window_ram_m;
        rt->sup.lim.tonnage_flat_N = rt->active != NULL ? rt->active->cam.tonnage_limit_N : 0.0;
        if (sup_check(&rt->sup, &si, &tr))
            error_stop(rt, &tr);
    }
    stop_setpoints(rt);
}

/* The forming force measured in this cycle for the die protection and the learning: the frame
 * strain gauges when the drive has the tonnage channel (the force itself, at t = k T: no model
 * and no train dynamics in it, and valid through BDC), else the estimate from the drive's torque
 * (Eq. 7, at mid-cycle) where it is valid. Returns 0 when neither is; *at_end tells which. */
static int measured_force(const rt_t *rt, double *F, int *at_end)
{
    if (rt->fresh && rt->in.tonnage_status == 1) {
        *F = (double)rt->in.tonnage_N;
        *at_end = 1;
        return 1;
    }
    *F = rt->force_meas;
    *at_end = 0;
    return rt->force_valid;
}

/* 7b. Die protection (diepro.h): the force of the down stroke against the envelope learned from
 *     the profile's first strokes; leaving it is ErrorStop in this cycle, like a trip of 7. */
static void protect_die(rt_t *rt, const rt_cyc_t *c)
{
    sup_trip_t tr;
    double F;
    int at_end;
    if (rt->state == PLC_ERROR_STOP || !rt->ref->cam || !(c->v_cmd < 0.0) ||
        !measured_force(rt, &F, &at_end))
        return;
    if (diepro_sample(&rt->diepro, rt->s_act, F, &tr)) {
        error_stop(rt, &tr);
        stop_setpoints(rt);
    }
}

/* 7c. Learning (learn.h): the force measured in this cycle against the table's at the same
 *     instant, at the setpoint's height then (the feedforward looks the force up by the
 *     setpoint's height too): the end of the cycle for the gauges, mid-cycle for the estimate. */
static void learn_force_sample(rt_t *rt, const rt_cyc_t *c)
{
    double F;
    int at_end;
    if (rt->state == PLC_ERROR_STOP || !rt->ref->cam || rt->active == NULL ||
        !measured_force(rt, &F, &at_end))
        return;
    double h = kin_s(&rt->cfg.mech.kin, at_end ? rt->ref->end.th : rt->ref->mid.th);
    learn_sample(&rt->learn, h, c->v_cmd, F, cam_force(&rt->active->cam, h, c->v_cmd));
}

/* 7e. BDC compensation (bdc.h): the ram scale at the profile's lowest commanded point against
 *     the command, for the next stroke's offset. */
static void sample_bdc(rt_t *rt, const rt_cyc_t *c)
{
    if (rt->state != PLC_ERROR_STOP && rt->ref->cam && rt->fresh && rt->angle_known)
        bdc_sample(&rt->bdc, c->s_cmd, rt->s_act);
}

/* 7d. Full closed loop (fbloop.h): the target's correction from the ram scale against the
 *     command of the cycle sampled, blended to the motor side near the dead centres. Only with
 *     the crank angle known (homed), the axis commanded and fresh feedback; held otherwise. */
static void close_on_ram(rt_t *rt, const rt_cyc_t *c)
{
    if (rt->motion == RT_M_NONE || !rt->angle_known || rt->state == PLC_ERROR_STOP) {
        rt->fb_rad = 0.0;
        return;
    }
    if (!rt->fresh || !rt->link_up || !rt->ref->controlled)
        return;
    double e_s = c->s_cmd - rt->s_act, e_d = rt->fe_motor_rad / rt->ratio;
    double meas = fbloop_measure(&rt->fb, rt->ref->end.th, rt->ref->fb_rad, e_s, e_d);
    rt->fb_rad = fbloop_next(&rt->fb, rt->fb_rad, meas);
}

/* 8. Write outputs: the controlword that walks the drive to what the axis needs, the target
 *    position in counts (wrapping like the drive's), the offsets in drive units. */
static void write_outputs(rt_t *rt, rt_cyc_t *c, rt_drive_out_t *out)
{
    c->cw = cia402_step(&rt->drive, rt->link_up ? rt->in.statusword : 0, drive_request(rt));
    rt->drive.state = c->ds;
    if (rt->motion == RT_M_NONE) {
        rt->comp_rad = rt->comp_want_rad = 0.0; /* the setpoint follows the actual position */
        memset(&rt->comp_sh, 0, sizeof rt->comp_sh);
    }
    close_on_ram(rt, c);
    /* What the compliance model adds to the kinematic target is a planned motion: the target
     * moves linearly over the cycle, so its change is a speed over it (velocity offset). The ram
     * scale's correction is a measurement: the drive's position loop follows it. */
    double w_add =
        rt->motion != RT_M_NONE ? (rt->comp_rad - rt->added_prev_rad) / rt->period_s : 0.0;
    rt->added_prev_rad = rt->comp_rad;
    double added = rt->comp_rad + rt->fb_rad;
    double tgt = round((rt->sp_end.th + added - rt->off_rad) * rt->counts_per_rad);
    double vo = rt->motion != RT_M_NONE ? round((rt->sp_mid.w + w_add) * rt->counts_per_rad) : 0.0;
    double to = round(rt->tau_ff / rt->per_mille_Nm);
    out->cycle = rt->cycle;
    out->controlword = c->cw;
    out->modes_of_operation = CIA402_MODE_CSP;
    out->target_position = (int32_t)(uint32_t)(uint64_t)(int64_t)tgt;
    out->target_velocity = 0;
    out->target_torque = 0;
    out->velocity_offset = (int32_t)fmax(fmin(vo, 2147483647.0), -2147483648.0);
    out->torque_offset = (int16_t)fmax(fmin(to, 32767.0), -32768.0);
    out->master_time_ns = (uint64_t)llround((double)rt->cycle * rt->period_s * 1e9);
}

/* 9. State record for the non-realtime thread (SPSC ring; dropped and counted when full):
 *    the snapshot at t = k T, command and actual of the same sampled cycle. */
static void record_state(rt_t *rt, const rt_cyc_t *c)
{
    const rt_sp_t *ref = &rt->ref->end;
    rt_record_t r;
    r.cycle = rt->cycle;
    r.time_s = (double)rt->cycle * rt->period_s;
    r.ram_height_cmd_m = c->s_cmd;
    r.ram_height_act_m = rt->s_act;
    r.ram_speed_m_s = c->v_cmd;
    r.crank_angle_cmd_rad = ref->th;
    r.crank_angle_act_rad = rt->th_act;
    r.crank_speed_cmd_rad_s = ref->w;
    r.crank_speed_act_rad_s = rt->w_act;
    r.motor_torque_ff_Nm = rt->ref->tau_ff;
    r.motor_torque_act_Nm = rt->tau_act;
    r.force_est_N = rt->ref->force_ff;
    r.following_error_m = c->s_cmd - rt->s_act;
    r.following_error_motor_rad = rt->fe_motor_rad;
    r.axis_state = rt->state;
    r.stroke_count = rt->stroke_count;
    r.stroke_phase =
        rt->active != NULL && rt->ref->cam ? c->tau_k / rt->active->cam.cycle_time_s : 0.0;
    r.statusword = rt->in.statusword;
    r.in_touch = rt->ref->cam && rt->active != NULL && c->v_cmd < 0 &&
                 c->s_cmd < rt->active->cam.contact_height_m;
    r.drive_state = c->ds;
    r.drive_error_code = rt->in.error_code;
    r.homed = rt->homed;
    r.continuous = rt->continuous;
    r.strokes_remaining = rt->strokes_left;
    r.alarms = rt->alarms;
    r.fresh = rt->fresh;
    r.echo = rt->in.cycle_echo;
    r.controlword = c->cw;
    r.force_meas_N = rt->force_valid ? rt->force_meas : 0.0;
    r.frames_lost = rt->frames_lost;
    r.records_dropped = spsc_dropped(&rt->records);
    r.force_learned_N = rt->ref->force_learn;
    r.learn_on = rt->learn.on;
    r.learn_strokes = rt->learn.strokes;
    r.learn_update_rms_N = rt->learn.last_update_rms_N;
    r.diepro_armed = rt->diepro.armed;
    r.diepro_strokes = rt->diepro.learned;
    r.force_tonnage_N = rt->force_tonnage;
    double Fs;
    int at_end;
    r.force_sensed_N = measured_force(rt, &Fs, &at_end) ? Fs : 0.0;
    r.comp_offset_rad = rt->comp_rad;
    r.fb_correction_rad = rt->fb_rad;
    r.bdc_offset_m = rt->bdc.offset_m;
    (void)spsc_push(&rt->records, &r);
}

/* 10. End of cycle: what this cycle sent goes into the history (feedback to it is compared with
 *     it), and the plan's and the cam's clocks advance to t = (k+1) T. */
static void end_cycle(rt_t *rt, const rt_cyc_t *c)
{
    const double T = rt->period_s;
    rt_hist_t *h = &rt->hist[rt->cycle % RT_HIST];
    h->end = rt->sp_end;
    h->mid = rt->sp_mid;
    h->tau_ff = rt->tau_ff;
    h->force_ff = rt->force_ff;
    h->force_learn = rt->force_learn;
    h->controlled = rt->motion != RT_M_NONE && c->ds == CIA402_OPERATION_ENABLED;
    h->cam = rt->motion == RT_M_CAM || rt->motion == RT_M_CAM_HALT;
    h->fb_rad = rt->fb_rad;
    h->tau_comp = rt->tau_comp;
    /* Quiescence needs the crank at rest for a while, the brake or the hold settled. */
    int resting = rt->motion == RT_M_NONE || rt->motion == RT_M_HOLD;
    rt->calm = resting && fabs(rt->w_act) < RT_STANDSTILL_RAD_S ? rt->calm + 1 : 0;
    if (rt->motion == RT_M_TRAJ || rt->motion == RT_M_CAM_HALT)
        rt->traj_t += T;
    if (rt->motion == RT_M_CAM) {
        rt->cam_ticks++;
        rt->tau = (double)rt->cam_ticks * T;
    } else if (rt->motion == RT_M_CAM_HALT) {
        traj_point_t q;
        traj_eval(&rt->traj, rt->traj_t, &q);
        rt->tau = q.p;
    }
    rt->cycle++;
}

/* ---- the cycle ----------------------------------------------------------------------------- */

/* One cycle of the master, as its phases (LinuxCNC's motion controller reads the same way);
 * each phase is a function above with what it does in its comment. realtime-safe. */
void rt_cycle(rt_t *rt, const rt_drive_in_t *in, rt_drive_out_t *out)
{
    rt_cyc_t c = {.in = in};
    read_inputs(rt, &c);        /* 1. feedback, fresh or not, in SI at t = k T */
    supervise_link(rt);         /* 2. working counter and watchdog */
    master_drive(rt, &c);       /* 3. CiA 402 master: the drive's state and faults */
    run_axis_state(rt, &c);     /* 4. profiles, commands, PLCopen transitions */
    make_setpoints(rt, &c);     /* 5. target and mid-cycle setpoints */
    make_feedforward(rt);       /* 6. velocity and torque offsets, Eq. (7) + (13) */
    supervise(rt, &c);          /* 7. following errors, torque, tonnage, speed */
    protect_die(rt, &c);        /* 7b. the force against the learned envelope */
    learn_force_sample(rt, &c); /* 7c. the force measured, for the next strokes' feedforward */
    sample_bdc(rt, &c);         /* 7e. the ram at the lowest point, for the next BDC offset */
    write_outputs(rt, &c, out); /* 8. controlword, target, offsets */
    record_state(rt, &c);       /* 9. the snapshot for the non-realtime side */
    end_cycle(rt, &c);          /* 10. history and clocks advance */
}

int rt_quiescent(rt_t *rt)
{
    if (spsc_count(&rt->cmds) != 0)
        return 0;
    cia402_state_t ds = rt->drive.state;
    int off = !rt->link_up || ds == CIA402_SWITCH_ON_DISABLED || ds == CIA402_FAULT;
    /* Disabled with the drive off rests at once (the brake held it already); after a stop the
     * crank must have been at rest for RT_CALM_CYCLES. */
    if (rt->state == PLC_DISABLED)
        return !rt->power_req && off && !rt->drive.reset_requested;
    if (rt->link_up && rt->calm < RT_CALM_CYCLES)
        return 0;
    switch (rt->state) {
    case PLC_STANDSTILL:
        return rt->motion == RT_M_HOLD && ds == CIA402_OPERATION_ENABLED;
    case PLC_ERROR_STOP:
        return off && !rt->drive.reset_requested;
    default:
        return 0;
    }
}
