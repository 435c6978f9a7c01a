/* profile_validate: the physics checks of a compiled profile against the press and its drive,
 * and prof_build (parse + compile + validate).
 *
 * The cam is evaluated at steps of at most 1 ms (finer when a segment is short) with ff_at(), the
 * same load model the runtime's feedforward and the sizing use: crank torque by Eq. (7) with the
 * profile's forming force, motor torque by Eq. (13) through the drive train. Peaks are kept per
 * segment so that every offending segment is named once, with its worst value and the time.
 * set-up only. */
#include "press/profile.h"

#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "press/drvcheck.h"
#include "press/ff.h"

/* Exceedances smaller than this fraction of the limit are rounding, not a violation. */
#define PROF_LIMIT_TOL 1e-9

typedef struct peak {
    double v, t;
} peak_t;

typedef struct seg_peaks {
    peak_t w, tq, jk;
    peak_t over;       /* crank angle beyond the segment's end angles (rad) */
    peak_t dip;        /* ram below both end heights (m) */
    double th_a, th_b; /* the segment's end angles */
    double s_a, s_b;   /* and heights */
} seg_peaks_t;

/* Overshoot tolerances: interpolation noise of the cam, far below anything mechanical. */
#define PROF_OVERSHOOT_RAD 1e-6
#define PROF_OVERSHOOT_M   1e-6

static void keep(peak_t *p, double v, double t)
{
    if (fabs(v) > fabs(p->v)) {
        p->v = v;
        p->t = t;
    }
}

static const char *seg_word(const prof_profile_t *p)
{
    return p != NULL && p->is_table ? "table segment" : "segment";
}

/* Forming force of the scenario against the press's capacity curve, its rating and the profile's
 * tonnage limit, at every scenario point and every 0.1 mm between them. */
static int check_force(const cam_table_t *cam, const cfg_press_t *cfg, const char *src,
                       prof_figures_t *fig, diag_t *diag)
{
    int bad = 0;
    if (cam->n_force < 2)
        return 0;
    if (cam->tonnage_limit_N > cfg->nominal_force_N * (1.0 + PROF_LIMIT_TOL)) {
        diag_add(diag, "%s: limits: tonnage_limit_N %.1f kN exceeds the press rating %.1f kN", src,
                 cam->tonnage_limit_N * 1e-3, cfg->nominal_force_N * 1e-3);
        bad++;
    }
    double worst_cap = 0.0, worst_cap_h = 0.0, worst_cap_F = 0.0;
    double worst_F = 0.0, worst_F_h = 0.0;
    double h_top = cam->force_h_m[0], h_bot = cam->force_h_m[cam->n_force - 1];
    int steps = (int)ceil((h_top - h_bot) / 1e-4);
    for (int i = 0; i <= steps + cam->n_force; i++) {
        double h = i <= steps ? h_top - (h_top - h_bot) * (double)i / (double)(steps ? steps : 1)
                              : cam->force_h_m[i - steps - 1];
        double F = cam_force(cam, h, -1.0);
        double cap = cfg_capacity_N(cfg, h);
        double ratio = cap > 0.0 ? F / cap : (F > 0.0 ? INFINITY : 0.0);
        if (ratio > worst_cap) {
            worst_cap = ratio;
            worst_cap_h = h;
            worst_cap_F = F;
        }
        if (F > worst_F) {
            worst_F = F;
            worst_F_h = h;
        }
    }
    fig->force_peak_N = worst_F;
    fig->force_capacity_ratio = worst_cap;
    if (worst_cap > 1.0 + PROF_LIMIT_TOL) {
        diag_add(diag,
                 "%s: force: %.1f kN at %.2f mm exceeds the press capacity %.1f kN there "
                 "(motor %.0f Nm peak x ratio %.2f x efficiency %.3f / ds/dtheta)",
                 src, worst_cap_F * 1e-3, worst_cap_h * 1e3,
                 cfg_capacity_N(cfg, worst_cap_h) * 1e-3, cfg->train.motor.torque_peak_Nm,
                 drv_ratio_total(&cfg->train), drv_efficiency_total(&cfg->train));
        bad++;
    }
    if (worst_F > cfg->nominal_force_N * (1.0 + PROF_LIMIT_TOL)) {
        diag_add(diag, "%s: force: %.1f kN at %.2f mm exceeds the press rating %.1f kN", src,
                 worst_F * 1e-3, worst_F_h * 1e3, cfg->nominal_force_N * 1e-3);
        bad++;
    }
    if (cam->tonnage_limit_N > 0.0 && worst_F > cam->tonnage_limit_N * (1.0 + PROF_LIMIT_TOL)) {
        diag_add(diag, "%s: force: %.1f kN at %.2f mm exceeds the tonnage limit %.1f kN", src,
                 worst_F * 1e-3, worst_F_h * 1e3, cam->tonnage_limit_N * 1e-3);
        bad++;
    }
    /* Without a flat limit the runtime's tonnage monitor trips at ratio x capacity(height); a
     * ratio below 1 makes that stricter than the capacity itself. */
    double trip = cfg->runtime.tonnage_limit_ratio;
    if (cam->tonnage_limit_N <= 0.0 && trip > 0.0 && trip < 1.0 &&
        worst_cap > trip * (1.0 + PROF_LIMIT_TOL)) {
        diag_add(diag,
                 "%s: force: %.1f kN at %.2f mm exceeds the tonnage monitor's trip level %.1f kN "
                 "(%.2f x capacity)",
                 src, worst_cap_F * 1e-3, worst_cap_h * 1e3,
                 trip * cfg_capacity_N(cfg, worst_cap_h) * 1e-3, trip);
        bad++;
    }
    return bad;
}

typedef struct bus_ctx {
    const cfg_press_t *cfg;
    const cam_table_t *cam;
    double h_s, ratio;
} bus_ctx_t;

/* The DC-bus power of the cam's sample k (drvchk_bus_power of the feedforward's load). */
static double bus_power_at(const void *ctx, size_t k)
{
    const bus_ctx_t *b = ctx;
    cam_sample_t cs;
    ff_load_t ld;
    ff_at(b->cfg, b->cam, 0, (double)k * b->h_s, &cs, &ld);
    return drvchk_bus_power(&b->cfg->train.motor, ld.motor_torque_Nm, cs.w_rad_s * b->ratio);
}

int prof_validate(const prof_profile_t *p, const cam_table_t *cam, const cfg_press_t *cfg,
                  prof_figures_t *fig, diag_t *diag)
{
    const char *src = p != NULL ? p->source : cam->name;
    const drv_train_t *tr = &cfg->train;
    double ratio = drv_ratio_total(tr);
    double w_max = cfg_crank_speed_max(cfg);
    double tq_max =
        fmin(tr->motor.torque_peak_Nm, cfg->drive.torque_limit_Nm > 0.0 ? cfg->drive.torque_limit_Nm
                                                                        : tr->motor.torque_peak_Nm);
    double jk_max = p != NULL ? p->jerk_limit_rad_s3 : 0.0;
    int bad = 0;
    memset(fig, 0, sizeof *fig);
    fig->cycle_time_s = cam->cycle_time_s;
    fig->spm = cam->cycle_time_s > 0.0 ? 60.0 / cam->cycle_time_s : 0.0;

    /* A plan that is not finite everywhere (an overflow in the planner) is refused before any
     * figure is computed from it: comparisons with NaN would let it pass. */
    for (size_t k = 0; k < cam->n; k++) {
        if (!isfinite(cam->theta[k]) || !isfinite(cam->w[k]) || !isfinite(cam->al[k])) {
            diag_add(diag,
                     "%s: the planned crank motion is not finite at %.3f s (a boundary "
                     "condition too large for the segment)",
                     src, (double)k * cam->dt_s);
            return 1;
        }
    }
    int ns = cam->n_segments;
    seg_peaks_t *sp = calloc((size_t)ns, sizeof *sp);
    if (sp == NULL) {
        diag_add(diag, "%s: out of memory validating", src);
        return 1;
    }
    double min_seg = cam->cycle_time_s;
    for (int i = 0; i < ns; i++)
        min_seg = fmin(min_seg, cam->seg_t0[i + 1] - cam->seg_t0[i]);
    size_t steps = (size_t)ceil(cam->cycle_time_s / fmin(1e-3, min_seg / 4.0) - 1e-9);
    if (steps < 1)
        steps = 1;
    double h = cam->cycle_time_s / (double)steps, sum_sq = 0.0, th_abs_max = 0.0, th_abs_t = 0.0;
    /* The segments' end angles. */
    for (int i = 0; i <= ns; i++) {
        cam_sample_t cs;
        cam_eval(cam, cam->seg_t0[i], &cs);
        if (i < ns) {
            sp[i].th_a = cs.theta_rad;
            sp[i].s_a = cs.s_m;
        }
        if (i > 0) {
            sp[i - 1].th_b = cs.theta_rad;
            sp[i - 1].s_b = cs.s_m;
        }
    }
    /* The cycle is periodic: t = 0 and t = T are the same instant, so steps samples (rectangle
     * rule = trapezoid rule) give the RMS integral of Eq. (16). The last instant is also visited
     * for the peaks. The drive checks shared with the sizing (drvcheck.h) see the same samples. */
    drvchk_t dc;
    drvchk_init(&dc, cfg, h);
    for (size_t k = 0; k <= steps; k++) {
        double t = k == steps ? cam->cycle_time_s : (double)k * h;
        cam_sample_t cs;
        ff_load_t ld;
        ff_at(cfg, cam, 0, t, &cs, &ld);
        int sg = cs.segment < 0 ? 0 : (cs.segment >= ns ? ns - 1 : cs.segment);
        keep(&sp[sg].w, cs.w_rad_s, t);
        keep(&sp[sg].tq, ld.motor_torque_Nm, t);
        keep(&sp[sg].jk, cs.jk_rad_s3, t);
        double lo = fmin(sp[sg].th_a, sp[sg].th_b), hi = fmax(sp[sg].th_a, sp[sg].th_b);
        keep(&sp[sg].over, fmax(0.0, fmax(cs.theta_rad - hi, lo - cs.theta_rad)), t);
        keep(&sp[sg].dip, fmax(0.0, fmin(sp[sg].s_a, sp[sg].s_b) - cs.s_m), t);
        if (k < steps) {
            sum_sq += ld.motor_torque_Nm * ld.motor_torque_Nm;
            drvchk_add(&dc, t, cs.w_rad_s * ratio, ld.motor_torque_Nm);
        }
        fig->crank_speed_max_rad_s = fmax(fig->crank_speed_max_rad_s, fabs(cs.w_rad_s));
        fig->crank_accel_max_rad_s2 = fmax(fig->crank_accel_max_rad_s2, fabs(cs.al_rad_s2));
        fig->crank_jerk_max_rad_s3 = fmax(fig->crank_jerk_max_rad_s3, fabs(cs.jk_rad_s3));
        fig->motor_speed_max_rpm = fmax(fig->motor_speed_max_rpm, fabs(ld.motor_speed_rpm));
        fig->motor_torque_peak_Nm = fmax(fig->motor_torque_peak_Nm, fabs(ld.motor_torque_Nm));
        fig->crank_torque_max_Nm = fmax(fig->crank_torque_max_Nm, fabs(ld.crank_torque_Nm));
        if (fabs(cs.theta_rad) > th_abs_max) {
            th_abs_max = fabs(cs.theta_rad);
            th_abs_t = t;
        }
    }
    fig->motor_torque_rms_Nm = sqrt(sum_sq / (double)steps);

    for (int i = 0; i < ns; i++) {
        double t0 = cam->seg_t0[i], t1 = cam->seg_t0[i + 1];
        if (fabs(sp[i].w.v) > w_max * (1.0 + PROF_LIMIT_TOL)) {
            diag_add(diag,
                     "%s: %s %d (%.3f-%.3f s): crank speed %.2f rad/s at %.3f s exceeds %.2f "
                     "rad/s (motor %.0f rpm / ratio %.2f)",
                     src, seg_word(p), i + 1, t0, t1, fabs(sp[i].w.v), sp[i].w.t, w_max,
                     tr->motor.speed_max_rpm, ratio);
            bad++;
        }
        if (fabs(sp[i].tq.v) > tq_max * (1.0 + PROF_LIMIT_TOL)) {
            diag_add(diag,
                     "%s: %s %d (%.3f-%.3f s): motor torque %.1f Nm at %.3f s exceeds the peak "
                     "torque %.0f Nm (Eq. 7 and 13, forming force included)",
                     src, seg_word(p), i + 1, t0, t1, fabs(sp[i].tq.v), sp[i].tq.t, tq_max);
            bad++;
        }
        if (jk_max > 0.0 && fabs(sp[i].jk.v) > jk_max * (1.0 + PROF_LIMIT_TOL)) {
            diag_add(diag,
                     "%s: %s %d (%.3f-%.3f s): crank jerk %.1f rad/s^3 at %.3f s exceeds the "
                     "jerk limit %.1f rad/s^3",
                     src, seg_word(p), i + 1, t0, t1, fabs(sp[i].jk.v), sp[i].jk.t, jk_max);
            bad++;
        }
    }
    /* A key-point segment moves the crank from one end angle to the other without passing
     * either; otherwise the ram overshoots a key height (into the die on the way down) and comes
     * back: the boundary speeds are too high for the law and duration. A table's spline may
     * swing a little past its points, but never below both ends of an interval (towards the
     * die); one that crosses BDC goes down to 0 on purpose. */
    for (int i = 0; i < ns; i++) {
        double t0 = cam->seg_t0[i], t1 = cam->seg_t0[i + 1];
        int table = p != NULL && p->is_table;
        if (!table && sp[i].over.v > PROF_OVERSHOOT_RAD) {
            diag_add(diag,
                     "%s: segment %d (%.3f-%.3f s): crank overshoots its end angles (%.4f to "
                     "%.4f rad) by %.4f rad at %.3f s (boundary speeds too high for the law and "
                     "duration)",
                     src, i + 1, t0, t1, sp[i].th_a, sp[i].th_b, sp[i].over.v, sp[i].over.t);
            bad++;
        } else if (table && sp[i].th_a * sp[i].th_b >= 0.0 && sp[i].dip.v > PROF_OVERSHOOT_M) {
            diag_add(diag,
                     "%s: table segment %d (%.3f-%.3f s): the spline takes the ram %.3f mm below "
                     "its points (%.3f and %.3f mm) at %.3f s: add points or use key points",
                     src, i + 1, t0, t1, sp[i].dip.v * 1e3, sp[i].s_a * 1e3, sp[i].s_b * 1e3,
                     sp[i].dip.t);
            bad++;
        }
    }
    free(sp);
    double rms_lim = tr->motor.torque_rms_limit_Nm;
    if (fig->motor_torque_rms_Nm > rms_lim * (1.0 + PROF_LIMIT_TOL)) {
        diag_add(diag,
                 "%s: cycle (0-%.3f s): RMS motor torque %.1f Nm exceeds the permissible %.0f Nm "
                 "(Eq. 16-17)",
                 src, cam->cycle_time_s, fig->motor_torque_rms_Nm, rms_lim);
        bad++;
    }
    if (cam->mode == CAM_PENDULUM && th_abs_max > M_PI + 1e-9) {
        diag_add(diag, "%s: pendulum swings past TDC: crank angle %.3f rad at %.3f s beyond pi",
                 src, th_abs_max, th_abs_t);
        bad++;
    }
    bad += check_force(cam, cfg, src, fig, diag);
    /* Envelope, motoring and regenerating power (peak and RMS torque are reported above, per
     * segment, against the same limits). */
    drvchk_finish(&dc);
    fig->motor_power_motoring_peak_W = dc.motoring_power_peak_W;
    fig->motor_power_regen_peak_W = dc.regen_power_peak_W;
    bus_ctx_t bc = {cfg, cam, h, ratio};
    drvchk_energy_t en;
    drvchk_energy_fn(steps, h, bus_power_at, &bc, &en);
    fig->bus_energy_drawn_J = en.drawn_J;
    fig->bus_energy_returned_J = en.returned_J;
    fig->capacitor_energy_J = en.capacitor_energy_J;
    bad += drvchk_explain(&dc, src, diag);
    return bad;
}

int prof_build(const char *text, size_t len, const char *source, const cfg_press_t *cfg,
               cam_table_t *out, prof_figures_t *fig, diag_t *diag)
{
    prof_profile_t p;
    memset(out, 0, sizeof *out);
    memset(fig, 0, sizeof *fig);
    int bad = prof_parse(text, len, source, cfg, &p, diag);
    if (bad == 0)
        bad = prof_compile(&p, cfg, out, diag);
    if (bad == 0) {
        bad = prof_validate(&p, out, cfg, fig, diag);
        if (bad != 0)
            cam_fini(out);
    }
    prof_fini(&p);
    return bad;
}
