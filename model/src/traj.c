#include "press/traj.h"

#include <math.h>

const char *traj_strerror(traj_err_t e)
{
    switch (e) {
    case TRAJ_OK:
        return "ok";
    case TRAJ_E_LIMITS:
        return "speed, acceleration and jerk limits must be positive and finite";
    case TRAJ_E_INPUT:
        return "start and end values must be finite";
    }
    return "unknown traj error";
}

static int limits_ok(const traj_limits_t *l)
{
    return isfinite(l->v_max) && isfinite(l->a_max) && isfinite(l->j_max) && l->v_max > 0 &&
           l->a_max > 0 && l->j_max > 0;
}

/* Builds the plan from phases of constant jerk, integrating the state exactly phase by phase.
 * Phases of zero duration are dropped. */
static void build(traj_t *tr, double p, double v, double a, int n, const double *jerk,
                  const double *dur)
{
    tr->n = 0;
    tr->t0[0] = 0.0;
    double t = 0.0;
    for (int i = 0; i < n; i++) {
        double T = dur[i];
        if (!(T > 0.0))
            continue;
        int k = tr->n++;
        tr->t0[k] = t;
        tr->jerk[k] = jerk[i];
        tr->p0[k] = p;
        tr->v0[k] = v;
        tr->a0[k] = a;
        double j = jerk[i];
        p += T * (v + T * (a / 2.0 + T * j / 6.0));
        v += T * (a + T * j / 2.0);
        a += T * j;
        t += T;
    }
    tr->t0[tr->n] = t;
    tr->p0[tr->n] = p;
    tr->v0[tr->n] = v;
    tr->a0[tr->n] = a;
    tr->duration_s = t;
}

traj_err_t traj_plan_move(traj_t *tr, double p_start, double p_end, const traj_limits_t *lim)
{
    if (!limits_ok(lim))
        return TRAJ_E_LIMITS;
    if (!isfinite(p_start) || !isfinite(p_end))
        return TRAJ_E_INPUT;
    double D = fabs(p_end - p_start);
    double sg = p_end >= p_start ? 1.0 : -1.0;
    double vm = lim->v_max, am = lim->a_max, jm = lim->j_max;
    double Tj, Ta, Tv, v;
    /* Acceleration phase to a speed v: with a_max reached (v jm >= am^2) it lasts am/jm + v/am,
     * otherwise 2 sqrt(v/jm); accelerating and decelerating cover v * Ta together. */
    v = vm;
    Tj = (v * jm >= am * am) ? am / jm : sqrt(v / jm);
    Ta = (v * jm >= am * am) ? Tj + v / am : 2.0 * Tj;
    if (D >= v * Ta) {
        Tv = (D - v * Ta) / v;
    } else {
        /* v_max is not reached: the peak speed solves D = v Ta(v). */
        Tv = 0.0;
        v = 0.5 * am * (-am / jm + sqrt(am * am / (jm * jm) + 4.0 * D / am));
        if (v * jm >= am * am) {
            Tj = am / jm;
            Ta = Tj + v / am;
        } else {
            v = pow(0.5 * D * sqrt(jm), 2.0 / 3.0);
            Tj = sqrt(v / jm);
            Ta = 2.0 * Tj;
        }
    }
    double Tc = Ta - 2.0 * Tj;
    if (Tc < 0.0)
        Tc = 0.0;
    const double jerk[7] = {sg * jm, 0.0, -sg * jm, 0.0, -sg * jm, 0.0, sg * jm};
    const double dur[7] = {Tj, Tc, Tj, Tv, Tj, Tc, Tj};
    build(tr, p_start, 0.0, 0.0, D > 0.0 ? 7 : 0, jerk, dur);
    /* Remove the rounding of the integration: the move ends exactly where it was asked to. */
    tr->p0[tr->n] = p_end;
    tr->v0[tr->n] = 0.0;
    tr->a0[tr->n] = 0.0;
    return TRAJ_OK;
}

traj_err_t traj_plan_stop(traj_t *tr, double p0, double v0, double a0, const traj_limits_t *lim)
{
    if (!limits_ok(lim))
        return TRAJ_E_LIMITS;
    if (!isfinite(p0) || !isfinite(v0) || !isfinite(a0))
        return TRAJ_E_INPUT;
    double sg = v0 > 0.0 ? 1.0 : v0 < 0.0 ? -1.0 : (a0 >= 0.0 ? 1.0 : -1.0);
    double v = sg * v0, a = sg * a0, am = lim->a_max, jm = lim->j_max;
    /* Three phases: jerk -jm from a to -ap, hold -ap for T2, jerk +jm back to 0. The speed lost
     * is (a^2 - ap^2)/(2 jm) + ap T2 + ap^2/(2 jm) = v; with T2 = 0 that gives ap below. */
    double ap = sqrt(jm * v + 0.5 * a * a), T2 = 0.0;
    if (ap > am) {
        ap = am;
        T2 = (v + a * a / (2.0 * jm) - ap * ap / jm) / ap;
    }
    if (ap < -a) {
        /* Already decelerating harder than needed: release the deceleration at full jerk. */
        const double jerk[1] = {sg * jm};
        const double dur[1] = {-a / jm};
        build(tr, p0, v0, a0, 1, jerk, dur);
        return TRAJ_OK;
    }
    const double jerk[3] = {-sg * jm, 0.0, sg * jm};
    const double dur[3] = {(a + ap) / jm, T2, ap / jm};
    build(tr, p0, v0, a0, 3, jerk, dur);
    /* The exact integration leaves rounding-level speed and acceleration: a stop ends at rest. */
    tr->v0[tr->n] = 0.0;
    tr->a0[tr->n] = 0.0;
    return TRAJ_OK;
}

void traj_eval(const traj_t *tr, double t_s, traj_point_t *out)
{
    if (tr->n == 0) {
        out->p = tr->p0[0];
        out->v = out->a = out->j = 0.0;
        return;
    }
    if (!(t_s > 0.0)) {
        out->p = tr->p0[0];
        out->v = tr->v0[0];
        out->a = tr->a0[0];
        out->j = tr->jerk[0];
        return;
    }
    if (t_s >= tr->duration_s) {
        out->p = tr->p0[tr->n];
        out->v = tr->v0[tr->n];
        out->a = tr->a0[tr->n];
        out->j = 0.0;
        return;
    }
    int k = 0;
    while (k + 1 < tr->n && t_s >= tr->t0[k + 1])
        k++;
    double dt = t_s - tr->t0[k], j = tr->jerk[k];
    double v = tr->v0[k], a = tr->a0[k];
    out->p = tr->p0[k] + dt * (v + dt * (a / 2.0 + dt * j / 6.0));
    out->v = v + dt * (a + dt * j / 2.0);
    out->a = a + dt * j;
    out->j = j;
}

double traj_end(const traj_t *tr)
{
    return tr->p0[tr->n];
}
