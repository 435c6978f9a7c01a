/* traj: one-axis jerk-limited moves for homing, jogging and moving to a profile's start, and
 * jerk-limited stops from any moving state (halt, stop of a move, time-scale ramp of a cam).
 *
 * A plan is a list of at most TRAJ_MAX_PHASES phases of constant jerk; the state at the start of
 * each phase is stored, so evaluation is a short search and a cubic, in closed form. Planning is
 * closed form too (double-S / seven-segment profile, Biagiotti & Melchiorri ch. 3.4), so both
 * planning and evaluation may run inside the cycle.
 *
 * Units are the caller's (crank rad, rad/s, rad/s^2, rad/s^3 in the runtime); the limits must be
 * positive and finite.
 * realtime-safe: no allocation, no locks, no I/O. */
#ifndef PRESS_TRAJ_H
#define PRESS_TRAJ_H

#define TRAJ_MAX_PHASES 7

typedef enum traj_err {
    TRAJ_OK = 0,
    TRAJ_E_LIMITS = -1, /* a limit is not positive and finite */
    TRAJ_E_INPUT = -2,  /* a start or end value is not finite */
} traj_err_t;

const char *traj_strerror(traj_err_t e);

typedef struct traj_limits {
    double v_max, a_max, j_max;
} traj_limits_t;

typedef struct traj_point {
    double p, v, a, j;
} traj_point_t;

typedef struct traj {
    int n;                          /* phases in use */
    double t0[TRAJ_MAX_PHASES + 1]; /* phase start times; t0[n] = duration */
    double jerk[TRAJ_MAX_PHASES];   /* constant jerk of each phase */
    double p0[TRAJ_MAX_PHASES + 1]; /* state at each phase start; [n] = final state */
    double v0[TRAJ_MAX_PHASES + 1];
    double a0[TRAJ_MAX_PHASES + 1];
    double duration_s;
} traj_t;

/* Rest-to-rest move from p_start to p_end (time-optimal under the three limits). A zero-length
 * move gives a plan of duration 0 that holds p_start. */
traj_err_t traj_plan_move(traj_t *tr, double p_start, double p_end, const traj_limits_t *lim);

/* Brings (p0, v0, a0) to rest as soon as the limits allow (|a| <= a_max, |jerk| <= j_max). When
 * the start acceleration already decelerates harder than a stop needs, the plan releases it at
 * full jerk and ends with the small residual speed that implies (it is never reversed). */
traj_err_t traj_plan_stop(traj_t *tr, double p0, double v0, double a0, const traj_limits_t *lim);

/* State at time t after the plan's start (clamped: before 0 the start, after the end the end
 * state with v = a = j = 0 for a finished stop or move). */
void traj_eval(const traj_t *tr, double t_s, traj_point_t *out);

/* Final position of the plan. */
double traj_end(const traj_t *tr);

#endif
