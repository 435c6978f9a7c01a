/* cam: a compiled motion profile, evaluated by the 1 kHz cycle.
 *
 * The table holds the crank motion of one stroke (one cycle time) planned in crank-angle space,
 * sampled on a uniform time grid with quintic Hermite interpolation between nodes, so that
 * evaluation is constant time (index = floor(t / dt)), allocation-free and C2-continuous. Ram
 * quantities follow from the crank through kin_ram_from_crank(), finite at the dead centres.
 *
 * Crank angle is unwrapped and 0 at BDC: a rotary stroke runs from -pi (TDC) to +pi (TDC); the
 * next stroke adds 2 pi. A pendulum stroke runs from -theta_top through BDC to +theta_top; the
 * next stroke runs back (mirrored, theta -> -theta), which keeps the ram motion identical.
 *
 * cam_init()/cam_fini() and the compiler (profile.h) allocate: set-up only.
 * cam_eval() and cam_force(): realtime-safe: no allocation, no locks, no I/O. */
#ifndef PRESS_CAM_H
#define PRESS_CAM_H

#include <stddef.h>

#include "press/kin.h"

#define CAM_MAX_FORCE_POINTS 256
#define CAM_NAME_LEN         64

typedef enum cam_mode { CAM_ROTARY, CAM_PENDULUM } cam_mode_t;

typedef struct cam_sample {
    double t_s;       /* time in the stroke, [0, cycle_time) */
    double theta_rad; /* crank angle of stroke 0 (rotary: -pi..pi) */
    double w_rad_s;   /* crank speed */
    double al_rad_s2; /* crank acceleration */
    double jk_rad_s3; /* crank jerk */
    double s_m;       /* ram height above BDC */
    double v_m_s;     /* ram velocity (negative going down) */
    double a_m_s2;
    double j_m_s3;
    int segment; /* index of the profile segment (key-point interval) */
} cam_sample_t;

typedef struct cam_table {
    char name[CAM_NAME_LEN];
    cam_mode_t mode;
    kin_params_t kin;
    double cycle_time_s;
    double theta_start_rad, theta_end_rad; /* of stroke 0 */
    /* Uniform grid: n nodes at t_k = k dt, k = 0..n-1, t_{n-1} = cycle_time_s. */
    size_t n;
    double dt_s;
    double *theta, *w, *al; /* node values, n each */
    /* Segment boundaries in time (for cam_sample_t.segment and reports). */
    int n_segments;
    double *seg_t0; /* n_segments + 1 entries */
    /* Expected forming force on the down stroke, piecewise linear in ram height (decreasing
     * heights), 0 above contact_height_m and on the way up. */
    int n_force;
    double force_h_m[CAM_MAX_FORCE_POINTS];
    double force_N[CAM_MAX_FORCE_POINTS];
    double contact_height_m;
    /* Springback on the way up (the profile's force.unloading_stiffness_N_m, 0 = none): from the
     * stroke's lowest height and the loading force there (set by the compiler). */
    double unloading_stiffness_N_m;
    double bottom_height_m, bottom_force_N;
    /* Limits carried by the profile (0 = use the press config's). */
    double fe_window_m;
    double tonnage_limit_N; /* flat tonnage envelope, 0 = capacity curve x config ratio */
} cam_table_t;

/* Allocates the node arrays for n nodes and n_segments segments. Returns 0 or -1. */
int cam_init(cam_table_t *c, size_t n, int n_segments);
void cam_fini(cam_table_t *c);
/* Deep copy (set-up only). */
int cam_copy(cam_table_t *dst, const cam_table_t *src);

/* Evaluates stroke 0 at time t (clamped to [0, cycle_time]). */
void cam_eval(const cam_table_t *c, double t_s, cam_sample_t *out);

/* Evaluates stroke number k (>= 0) at time t within it: rotary adds 2 pi k to the angle; pendulum
 * mirrors odd strokes. */
void cam_eval_stroke(const cam_table_t *c, unsigned long k, double t_s, cam_sample_t *out);

/* Expected forming force at ram height s moving with ram velocity v: on the way down (v < 0)
 * the scenario's loading curve; at rest or on the way up the elastic springback from the stroke's
 * lowest point, max(0, F_bottom - k (s - s_bottom)) (k = unloading_stiffness_N_m; the plant's
 * workpiece law for a blank pressed to the bottom: a dwell there holds F_bottom). */
double cam_force(const cam_table_t *c, double s_m, double v_m_s);

#endif
