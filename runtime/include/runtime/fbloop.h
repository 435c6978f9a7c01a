/* fbloop: the full closed loop on the ram's linear scale (issue 16, item 1), as the press
 * controller's outer loop around the drive's cascade.
 *
 * The drive closes its position and velocity loops on the motor encoder (16 kHz, CSP). The
 * runtime knows the ram's height from the linear scale on the slide (DriveInputs.ram_encoder_nm)
 * and the crank kinematics (Eq. 1-4); once per cycle it corrects the target it sends by c (crank
 * rad), the part of the motor-to-ram difference that the compliance model (comp.h) does not
 * explain. For the feedback the cycle k has in hand (sampled at the end of cycle j, normally
 * j = k - 1), with
 *     e_s = s_cmd(j) - s_scale          the ram following error (m), the measured figure,
 *     e_d = fe_motor(j) / n             the drive's own following error, at the crank,
 *     ds  = ds/dtheta at theta_cmd(j)   (Eq. 2),
 * the load side's crank-angle error is e_s / ds (the kinematics' first-order inverse: the crank
 * angle that would put the ram on its command, frame stretch included), and
 *     c_meas = c(j) + e_s / ds - e_d
 * is the unexplained difference measured: with target = theta_cmd + comp + c the drive's error
 * then equals theta_cmd - theta_ram, i.e. its position loop closes on the ram. Near BDC and TDC
 * ds -> 0 and no crank angle moves the ram; the measurement is blended with weight
 * a = ds^2 / (ds^2 + ds0^2) into the motor side with the compliance model (c = 0 there):
 *     c_meas = a (c(j) - e_d) + e_s ds / (ds^2 + ds0^2)
 * which never divides by ~0 and is continuous in theta (the band ds < ds0, about 0.4 mm above
 * BDC with FB_DS0_M_RAD, is held by the motor encoder and the compliance model alone).
 *   feedback = motor: c = 0 (the kinematic target and the compliance model, motor encoder only).
 *   feedback = ram:   c = c_meas each cycle: the position loop on the ram scale, the velocity
 *                     loop on the motor encoder (full closed loop). On the reference press the
 *                     compliant train inside that loop makes it unstable (torque saturation in
 *                     the first stroke, measured): it shows why dual is the default.
 *   feedback = dual:  c follows c_meas through a first-order low pass of time constant
 *                     dual_time_constant_s: the ram scale below its corner, the motor encoder
 *                     above it (dual loop: the train's resonance stays out of the position loop).
 * c is bounded to +-FB_MAX_RAD, 0 while the angle is unknown (before homing) or nothing is
 * commanded, held over a cycle without fresh feedback.
 *
 * Why in the runtime and not in the drive's second encoder input: a drive's load encoder input
 * takes a linear scale with a constant ratio to the motor; the crank's s(theta) is nonlinear,
 * has no inverse at the dead centres and carries the frame stretch under the forming force, which
 * only the press controller knows (its force feedforward, comp.h). Press controllers with a slide
 * scale close this loop themselves around the drive, as here.
 *
 * fbloop_init() is set-up only; the rest is realtime-safe (arithmetic, no allocation). */
#ifndef RUNTIME_FBLOOP_H
#define RUNTIME_FBLOOP_H

#include "press/cfg.h"

#define FB_DS0_M_RAD 0.01  /* ds/dtheta of the dead-centre blend (as comp.h's COMP_DS_MIN_M_RAD) */
#define FB_MAX_RAD   0.005 /* bound of the correction, crank rad (0.29 deg, 0.4 mm at 90 deg) */

typedef enum fb_mode {
    FB_MOTOR = 0,
    FB_RAM = 1,
    FB_DUAL = 2,
} fb_mode_t;

typedef struct fbloop {
    fb_mode_t mode;
    double beta; /* low-pass step per cycle: T / (tau + T); 1 for ram, 0 for motor */
    const kin_params_t *kin;
} fbloop_t;

/* The mode's name (motor, ram, dual); "?" for a bad value. */
const char *fb_mode_name(int mode);

void fbloop_init(fbloop_t *f, const cfg_press_t *cfg, double period_s);

/* The load side's blend weight a = ds^2 / (ds^2 + ds0^2) at theta. */
double fbloop_weight(const fbloop_t *f, double theta);

/* c_meas of the header: the correction the feedback sampled at the end of the cycle whose
 * command was theta_cmd measures. c_ref is the correction that cycle sent, e_s_m the ram
 * following error, e_d_rad the drive's following error at the crank. */
double fbloop_measure(const fbloop_t *f, double theta_cmd, double c_ref, double e_s_m,
                      double e_d_rad);

/* The correction for the next target from the last one and c_meas (low pass, bound). */
double fbloop_next(const fbloop_t *f, double c_prev, double c_meas);

#endif
