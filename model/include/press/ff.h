/* ff: the load a motion puts on the crank and the motor, from the nominal model. Used by the
 * runtime's torque feedforward (Eq. 7 with the nominal parameters, the expected forming force and
 * the motor-side inertia of Eq. 13), by profile validation and by sizing, so that all three
 * compute the same thing.
 * realtime-safe: no allocation, no locks, no I/O. */
#ifndef PRESS_FF_H
#define PRESS_FF_H

#include "press/cam.h"
#include "press/cfg.h"

typedef struct ff_load {
    double force_N;         /* forming force assumed (upward on the ram) */
    double crank_torque_Nm; /* Eq. (7) */
    double crank_power_W;   /* Eq. (9): tau w */
    double motor_speed_rpm; /* Eq. (12)/(18) */
    double motor_accel_rad_s2;
    double motor_torque_Nm; /* Eq. (13), stage by stage with efficiency in the direction of
                               power flow (drv_motor_torque) */
} ff_load_t;

/* Load for crank motion (theta, w, al) against force F. */
void ff_eval(const cfg_press_t *cfg, double theta, double w, double al, double force_N,
             ff_load_t *out);

/* Evaluates the cam at time t of stroke k and the load with the cam's expected force. */
void ff_at(const cfg_press_t *cfg, const cam_table_t *cam, unsigned long k, double t_s,
           cam_sample_t *cs, ff_load_t *out);

#endif
