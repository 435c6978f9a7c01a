/* drvcheck: the one set of drive checks of a motion against a press's motor and drive, used by
 * `pressctl profile check` and the runtime's upload validation (prof_validate) and by `pressctl
 * size` (size_run) alike, so that a profile is valid under all three or under none:
 *   - peak motor torque (Eq. 13) against the peak torque (the drive's limit when lower);
 *   - RMS motor torque (Eq. 16) against the permissible RMS (Eq. 17);
 *   - the voltage-limited torque-speed envelope (drv_torque_available) at every sample: the
 *     torque needed at that speed against the torque available there, motoring or braking;
 *   - motoring peak power tau w > 0 (Eq. 9 at the motor shaft) against the motor's rating
 *     (Eq. 10), and regenerating peak power (the power returned to the DC bus, -(tau w + 3 R
 *     I^2) when the load drives the motor) against the drive's braking capability
 *     ([drive] braking_power_W): both reported, each its own check.
 * And the regeneration figures press builders size a braking resistor or a capacitor bank from
 * (per stroke, DC bus): energy drawn, energy returned, peak regenerated power, and the capacitor
 * energy that would cap the grid's peak at the stroke's mean power (the largest swing of the
 * integral of P - P_mean over the stroke: what a bank must store and give back for the grid to
 * supply a constant mean power).
 *
 * Usage: drvchk_init, drvchk_add for every sample of the stroke (equally spaced, the stroke's
 * samples once: t = 0 .. T - dt), drvchk_finish; drvchk_energy on the bus power samples for the
 * regeneration figures. realtime-safe: no allocation, no locks, no I/O
 * (drvchk_explain only formats). */
#ifndef PRESS_DRVCHECK_H
#define PRESS_DRVCHECK_H

#include <stddef.h>

#include "press/cfg.h"
#include "press/diag.h"

/* The DC-bus power of the motor at torque tau (Nm) and speed w (rad/s): tau w + 3 R (tau / Kt)^2
 * (mechanical power plus copper loss; positive drawn, negative returned). */
double drvchk_bus_power(const drv_motor_t *m, double tau_Nm, double w_rad_s);

typedef struct drvchk_energy {
    double drawn_J, returned_J; /* over the samples given: integral of P+ and of P- */
    double regen_power_peak_W;  /* max of -P */
    double bus_power_peak_W;    /* max of P */
    double mean_power_W;        /* P's mean */
    double capacitor_energy_J;  /* swing of the integral of (P - mean) */
} drvchk_energy_t;

/* The figures above from bus power samples P[0..n-1] spaced dt. pure. */
void drvchk_energy(const double *P_W, size_t n, double dt_s, drvchk_energy_t *out);
/* The same with sample k given by P_at(ctx, k) (called twice per sample). pure. */
void drvchk_energy_fn(size_t n, double dt_s, double (*P_at)(const void *ctx, size_t k),
                      const void *ctx, drvchk_energy_t *out);

typedef struct drvchk {
    /* Inputs of the run. */
    const cfg_press_t *cfg;
    double torque_limit_Nm; /* min(motor peak, drive limit) */
    /* Accumulated. */
    size_t n;
    double sum_tq2;
    double torque_peak_Nm, torque_peak_t_s;
    double motoring_power_peak_W, motoring_power_t_s; /* tau w > 0 */
    double regen_power_peak_W, regen_power_t_s;       /* -(bus power) > 0 */
    double env_ratio, env_t_s, env_speed_rpm, env_torque_Nm, env_available_Nm;
    int env_motoring;
    /* Bus energy over the samples (the capacitor needs the samples: drvchk_energy). */
    double dt_s, drawn_J, returned_J;
    /* Results (drvchk_finish). */
    double torque_rms_Nm;
    int torque_ok, rms_ok, envelope_ok, motoring_ok, regen_ok;
} drvchk_t;

void drvchk_init(drvchk_t *c, const cfg_press_t *cfg, double dt_s);
/* One sample: motor speed (rad/s) and torque (Nm) at time t. */
void drvchk_add(drvchk_t *c, double t_s, double w_motor_rad_s, double tau_motor_Nm);
/* The RMS, the capacitor energy and the verdicts. Returns the number of failed checks. */
int drvchk_finish(drvchk_t *c);
/* One diag message per failed check, naming the quantity, the value, the limit and where
 * ("src: drive: ..."). Returns the number added. */
int drvchk_explain(const drvchk_t *c, const char *src, diag_t *diag);

#endif
