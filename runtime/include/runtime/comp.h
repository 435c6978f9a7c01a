/* comp: compliance-aware feedforward (issue 16, item 2). The motor-side position loop holds the
 * motor on its target; under load the train winds up, its backlash is crossed on each torque
 * reversal, and the frame stretches, so the ram sits off the kinematic command by
 *     the wind-up  tau_crank / k_crank  and half the backlash  b / 2 sign(tau_crank)  (crank rad),
 *     the stretch  F / k_frame  (m of ram height, upward under the forming force F).
 * comp_offset() returns the crank angle to add to the target so that the ram meets the command:
 *     d_theta = tau_crank / k_crank + b / 2 tanh(tau_crank / COMP_BACKLASH_TAU_NM)
 *               - (F / k_frame) ds/dtheta / ((ds/dtheta)^2 + COMP_DS_MIN_M_RAD^2)
 * with the feedforward's crank torque and force (the reversal is predicted from the feedforward
 * torque's sign, the tanh smooths it over a few Nm) and the stiffnesses of the config
 * (drv_stiffness_at_crank, drv_backlash_at_crank, [frame] stiffness_N_m). Near the dead centres
 * ds/dtheta -> 0 and no crank angle moves the ram (on either side of BDC the angle that would
 * lower the ram points the other way): the stretch term is 1 / (ds/dtheta) far from the dead
 * centre and blends smoothly to 0 through it (at most F / k_frame / (2 COMP_DS_MIN_M_RAD)), and
 * the whole offset is limited to COMP_MAX_RAD: no division by ~0, a bounded offset without a
 * jump. Within the band the motor-side loop holds the kinematic angle; the stretch there is what
 * BDC compensation would have to take up. comp_slew() limits its change per cycle (power on, a
 * profile's start, the backlash crossing: no step into the drive).
 *
 * comp_init() is set-up only; comp_offset() and comp_slew() are realtime-safe (pure arithmetic). */
#ifndef RUNTIME_COMP_H
#define RUNTIME_COMP_H

#include "press/cfg.h"

#define COMP_BACKLASH_TAU_NM 50.0 /* crank torque over which the backlash term turns over */
#define COMP_DS_MIN_M_RAD    0.01 /* ds/dtheta of the blend (about 0.4 mm above BDC) */
#define COMP_MAX_RAD         0.01 /* the offset's bound, crank rad (0.57 deg) */
#define COMP_SLEW_RAD        2e-4 /* per cycle, crank rad */
/* Natural frequency of the offset's shaping filter (comp_shape_step): 1200 rad/s (191 Hz), the
 * train's own mode (stiffness at the crank 1.28e7 Nm/rad between the motor side's 67 kg m^2 and
 * the crank's ~10 kg m^2): a backlash crossing as fast as the train can follow without ringing.
 * Measured on the realistic plant, soft motion, dual loop (5 ms), 10 strokes: the largest touch
 * error 19.1 um at 700 rad/s, 13.3 at 1000, 13.0 at 1300, 15.8 at 1600. */
#define COMP_SHAPE_WN_RAD_S 1200.0

typedef struct comp {
    int on;
    double k_crank_Nm_rad; /* 0 = rigid */
    double backlash_rad;
    double k_frame_N_m; /* 0 = rigid */
    const kin_params_t *kin;
} comp_t;

void comp_init(comp_t *c, const cfg_press_t *cfg);
/* The crank angle to add to the target at crank angle theta under the feedforward's crank torque
 * and forming force. 0 when off. */
double comp_offset(const comp_t *c, double theta, double tau_crank_Nm, double force_N);
/* prev moved towards want by at most COMP_SLEW_RAD. */
double comp_slew(double prev, double want);

/* The offset's path to the drive: a critically damped second-order filter of natural frequency
 * w_n (x'' = w_n^2 (u - x) - 2 w_n x'), so that a step of the offset (the backlash crossed on a
 * torque reversal) reaches the drive as a smooth move that ends at rest: the motor side lands on
 * the other flank without an impact. x is the offset added to the target, v its speed (the
 * velocity offset), a_mean its mean acceleration over the cycle (for the torque offset of the
 * motor side's inertia). */
typedef struct comp_shape {
    double x, v, a_mean;
} comp_shape_t;

void comp_shape_step(comp_shape_t *s, double u, double w_n, double T);

#endif
