/* size: the paper's servo motor and reducer selection method (Section 6 and 6.1, steps 1-14,
 * Eq. 8-21) over one cycle of a motion profile on a press.
 *
 * The press's drive train (drv.h) is read the way the paper reads it: the LAST stage is the
 * pinion : crank gear (1:5 at 0.96 for the reference press), the stages before it are the
 * reducer (the SEW 10.41 at 0.96). The load comes from ff_eval() (Eq. 7 on the crank, Eq. 13
 * stage by stage at the motor), the same function the profile validator and the runtime's
 * feedforward use, so the figures of all three agree.
 *
 * What is computed, with the paper's equation for each:
 *   crank:    peak |w|, |tau| (Eq. 7), |P| = |tau w| (Eq. 9) over the cycle;
 *   pinion:   Eq. 12 applied to the crank peaks with the pinion stage (n_p, eta_p):
 *             speed = n_p w, torque = tau / (n_p eta_p), power = torque x speed = P / eta_p;
 *             and the same torque and power times the torque factor (1.5, step 5);
 *   motor:    peak speed (Eq. 12/18 with the total ratio), peak and RMS torque of Eq. 13
 *             (Eq. 16 with 1 ms samples), the peak motor power tau_M w_M (Eq. 9 at the motor
 *             shaft: the system power P_s of Eq. 10), and step 8's design power of Eq. 20
 *             (factored pinion power / reducer efficiency: 16.28 kW in the paper);
 *   inertia:  I_sys (Eq. 8), J_L at the pinion (Eq. 21), J'_L at the motor (Eq. 15, reducer by
 *             reducer), the ratio n' (Eq. 14), the optimal ratio (Eq. 11);
 *   capacity: the force the motor's peak torque holds at each ram height (Fig. 6b), the rated
 *             height and the strokes per minute at the motor's maximum speed with no load.
 * Checks: Eq. 17 (peak and RMS), the peak torque with the torque factor through the reducer
 * (step 8, Eq. 19), the motor speed (Eq. 18), the inertia ratio against a limit, and the shared
 * drive checks of drvcheck.h, the ones `pressctl profile check` and the runtime apply: Eq. 10 on
 * the motoring peak power (tau w > 0: regenerating peaks are checked against the drive's braking
 * capability instead), the voltage-limited envelope at every sample. Step 8's factored power is
 * reported, not checked: the paper compares it with nothing but names it as the reducer's design
 * power.
 *
 * Trace and selection functions allocate (set-up only); the figure functions are pure and do not
 * allocate. No I/O anywhere: the catalogue is parsed from text. */
#ifndef PRESS_SIZE_H
#define PRESS_SIZE_H

#include <stddef.h>

#include "press/cam.h"
#include "press/cfg.h"
#include "press/diag.h"
#include "press/drv.h"
#include "press/drvcheck.h"

#define SIZE_DT_S              0.001 /* sample step of the cycle (the paper's 1 ms) */
#define SIZE_TORQUE_FACTOR     1.5   /* step 5: "torque factor of 1.5 for higher value of forces" */
#define SIZE_INERTIA_RATIO_MAX 3.0   /* Eq. 14: "basic servo drives may require 3:1 or smaller" */
#define SIZE_CURVE_STEP_M      0.0005 /* capacity curve: every 0.5 mm ... */
#define SIZE_CURVE_MAX         400    /* ... from 0.5 mm up to the stroke (TDC and BDC excluded) */
#define SIZE_MAX_MOTORS        16
#define SIZE_MAX_REDUCERS      16
#define SIZE_REASON_LEN        512

typedef enum size_err {
    SIZE_OK = 0,
    SIZE_E_ARG = -1,      /* a NULL, an empty trace, a train without a stage */
    SIZE_E_NOMEM = -2,    /* allocation failed */
    SIZE_E_PARSE = -3,    /* catalogue text invalid (details in the diag) */
    SIZE_E_CAPACITY = -4, /* more candidates than the output holds */
} size_err_t;

const char *size_strerror(size_err_t e);

/* One instant of the cycle: the CSV row of `pressctl size --csv`. Crank angle 0 at BDC. */
typedef struct size_sample {
    double t_s;
    double ram_height_m, ram_speed_m_s, ram_accel_m_s2;
    double crank_angle_rad, crank_speed_rad_s, crank_accel_rad_s2;
    double force_N;         /* forming force, upward on the ram */
    double crank_torque_Nm; /* Eq. 7 */
    double crank_power_W;   /* Eq. 9 */
    double motor_speed_rpm; /* Eq. 12/18 */
    double motor_torque_Nm; /* Eq. 13 */
} size_sample_t;

/* One cycle sampled every dt_s: samples k = 0 .. n-1 at t = k dt, n = round(cycle / dt). The
 * instant t = cycle is the next stroke's t = 0 and is not sampled twice, so that each sample
 * stands for one dt in the RMS of Eq. 16. */
typedef struct size_trace {
    size_t n;
    double dt_s;
    size_sample_t *s;
} size_trace_t;

/* Allocates n samples (zeroed). set-up only. */
size_err_t size_trace_init(size_trace_t *tr, size_t n, double dt_s);
void size_trace_fini(size_trace_t *tr);
/* Samples stroke 0 of the cam every dt_s through ff_at() (init included). set-up only. */
size_err_t size_trace_from_cam(size_trace_t *tr, const cfg_press_t *cfg, const cam_table_t *cam,
                               double dt_s);
/* Recomputes the motor columns for another drive train (Eq. 12/13); the crank columns do not
 * depend on the drive. realtime-safe: no allocation, no locks, no I/O. */
void size_trace_set_train(size_trace_t *tr, const drv_train_t *train);

typedef struct size_limits {
    double torque_factor;     /* SIZE_TORQUE_FACTOR */
    double inertia_ratio_max; /* SIZE_INERTIA_RATIO_MAX */
} size_limits_t;

size_limits_t size_limits_default(void);

typedef struct size_crank {
    double speed_max_rad_s, torque_max_Nm, power_max_W;
} size_crank_t;

typedef struct size_pinion {
    double ratio, efficiency; /* of the pinion : crank stage */
    double speed_max_rpm, torque_max_Nm, power_max_W;
    double torque_factored_Nm, power_factored_W; /* x torque factor, step 5 */
} size_pinion_t;

typedef struct size_motor {
    double speed_max_rpm;
    double torque_peak_Nm;   /* max |Eq. 13| */
    double torque_rms_Nm;    /* Eq. 16 */
    double power_peak_W;     /* max tau_M w_M > 0 over the cycle (motoring): P_s of Eq. 9-10 */
    double power_required_W; /* Eq. 20: factored pinion power / reducer efficiency (step 8) */
    double torque_through_reducer_Nm; /* Eq. 19: peak torque x i_g x eta_g (step 8) */
} size_motor_t;

typedef struct size_inertia {
    double isys_kgm2;     /* Eq. 8, on the crank */
    double pinion_kgm2;   /* Eq. 21: I_sys / (n_p^2 eta_p) + I_psh */
    double load_kgm2;     /* Eq. 15: J'_L at the motor, reducer stage by stage */
    double gear_kgm2;     /* J_g of Eq. 11/15: the reducer stages reflected to the motor */
    double rotor_kgm2;    /* J_M */
    double ratio;         /* Eq. 14: n' = J'_L / J_M */
    double reducer_ratio; /* i_g: product of the reducer stages */
    double reducer_efficiency;
    double optimal_ratio_eq11; /* Eq. 11 as printed: sqrt((J_L + J_g) / J_M), J_L at the pinion */
    double matched_ratio;      /* the reducer ratio that makes Eq. 14 = 1 under Eq. 15:
                                  sqrt(J_L / (eta_g (J_M - J_g))); 0 when J_M <= J_g */
} size_inertia_t;

typedef struct size_capacity {
    double rated_force_N;  /* the press's nominal force */
    double rated_height_m; /* highest height above BDC below which the capacity is at least the
                              nominal force (the stroke when it never drops below it) */
    int n;
    double height_m[SIZE_CURVE_MAX];
    double force_N[SIZE_CURVE_MAX];
} size_capacity_t;

typedef struct size_checks {
    int peak_torque_ok;   /* Eq. 17 on the Eq. 13 peak AND step 8's factored torque (Eq. 19) */
    int rms_torque_ok;    /* Eq. 17 on the RMS */
    int speed_ok;         /* motor speed <= its maximum (Eq. 18) */
    int inertia_ratio_ok; /* Eq. 14 <= limit */
    int power_ok;         /* Eq. 10: rated power > motoring peak power (drvcheck.h) */
    int regen_ok;         /* regenerating peak power <= the drive's braking capability */
    int envelope_ok;      /* voltage-limited torque-speed envelope at every sample */
} size_checks_t;

typedef struct size_result {
    double cycle_time_s;
    size_crank_t crank;
    size_pinion_t pinion;
    size_motor_t motor;
    size_inertia_t inertia;
    size_capacity_t capacity;
    double spm_max_unloaded; /* motor max rpm / total ratio: one crank turn per stroke */
    size_limits_t limits;    /* the limits the checks used */
    size_checks_t checks;
    drvchk_t drive;         /* the shared drive checks (drvcheck.h) over the trace */
    drvchk_energy_t energy; /* regeneration figures of one stroke on the DC bus */
} size_result_t;

/* Eq. 8, 11, 14, 15, 21 for a press and its drive train. pure. */
size_err_t size_inertia(const cfg_press_t *cfg, size_inertia_t *out);
/* Fig. 6b curve and rated point for the config's motor and train. pure. */
size_err_t size_capacity(const cfg_press_t *cfg, size_capacity_t *out);
/* Eq. 12 applied to crank peaks with the pinion stage. pure. */
void size_pinion_from_crank(const size_crank_t *crank, double n_p, double eta_p, double factor,
                            size_pinion_t *out);
/* Eq. 16: sqrt(sum tau_k^2 dt / (n dt)) of the trace's motor torque. pure. */
double size_rms_torque(const size_trace_t *tr);

/* Everything for one press and one trace whose motor columns belong to cfg->train. pure. */
size_err_t size_run(const cfg_press_t *cfg, const size_trace_t *tr, const size_limits_t *lim,
                    size_result_t *out);
/* All checks pass (the exit code of `pressctl size`). */
int size_checks_pass(const size_checks_t *c);
/* One line per failed check, naming the quantity, the value and the limit ("" when all pass).
 * Returns the length written. */
size_t size_explain(const size_result_t *r, const cfg_press_t *cfg, char *buf, size_t n);

/* The --select catalogue: motors and reducers (INI text, format in config/catalogue.ini). */
typedef struct size_catalogue {
    int n_motors;
    drv_motor_t motor[SIZE_MAX_MOTORS];
    int n_reducers;
    drv_stage_t reducer[SIZE_MAX_REDUCERS];
} size_catalogue_t;

/* Parses a catalogue. Returns 0 when valid, else the number of problems added to diag (each
 * names the source, the section, the key, the value and the rule). pure. */
int size_catalogue_parse(const char *text, const char *source, size_catalogue_t *out, diag_t *diag);

typedef struct size_candidate {
    int motor, reducer; /* indices into the catalogue */
    int pass;
    double torque_peak_Nm, torque_rms_Nm, speed_max_rpm, inertia_ratio, rated_height_m;
    char reason[SIZE_REASON_LEN]; /* why it fails, "" when it passes */
} size_candidate_t;

/* Walks the method over every motor x reducer combination: the press's reducer stages are
 * replaced by the catalogue reducer (the pinion stage stays), the motor by the catalogue motor.
 * Output order: the passing combinations first, smallest motor first (rated power, then stall
 * torque, then peak torque), for one motor the inertia ratio nearest 1 first; then the failing
 * ones in catalogue order. `tr` is used as scratch for the motor columns and restored to
 * cfg->train on return. set-up only (no allocation, but it is O(motors x reducers x samples)). */
size_err_t size_select(const cfg_press_t *cfg, size_trace_t *tr, const size_limits_t *lim,
                       const size_catalogue_t *cat, size_candidate_t *out, int max, int *n_out);

#endif
