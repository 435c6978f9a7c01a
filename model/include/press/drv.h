/* drv: the drive train between the servo motor and the crank: reducer stages with their ratios,
 * efficiencies and inertias, and the motor's catalogue data. The paper's Eq. (12)-(15), (18)-(21).
 *
 * Stage 0 is at the motor, the last stage drives the crank. Each stage's inertia is given at its
 * input shaft (a reducer's catalogue "inertia reflected to its input"; for the pinion:crank stage,
 * the pinion shaft). Efficiency applies in the direction of power flow: when the motor drives the
 * load (motoring) a stage's input torque is tau_out / (n eta); when the load drives the motor
 * (generating) it is tau_out eta / n.
 *
 * realtime-safe: no allocation, no locks, no I/O. */
#ifndef PRESS_DRV_H
#define PRESS_DRV_H

#define DRV_MAX_STAGES    4
#define DRV_NAME_LEN      64
#define DRV_RPM_PER_RAD_S (60.0 / (2.0 * 3.14159265358979323846))

typedef struct drv_stage {
    char name[DRV_NAME_LEN];
    double ratio;            /* input speed / output speed, > 0 */
    double efficiency;       /* (0, 1] */
    double inertia_kgm2;     /* at the stage's input shaft */
    double stiffness_Nm_rad; /* torsional, at the stage's output shaft, 0 = rigid */
    double backlash_rad;     /* at the stage's output shaft, 0 = none */
} drv_stage_t;

typedef struct drv_motor {
    char name[DRV_NAME_LEN];
    double rotor_inertia_kgm2;
    double torque_peak_Nm;
    double torque_rated_Nm; /* nominal, the base of the per mille torque units */
    double torque_stall_Nm;
    double torque_rms_limit_Nm; /* permissible RMS for the duty used */
    double speed_max_rpm;
    double speed_rated_rpm;
    double power_rated_W;
    double torque_constant_Nm_A;
    double viscous_Nms_rad; /* b of Eq. (13), at the motor shaft */
    /* Electrical data for the voltage-limited torque-speed envelope (drv_voltage_torque); 0 in
     * back_emf_V_s_rad = not given (no voltage limit). Per phase, rms. */
    double back_emf_V_s_rad; /* phase back-EMF per rad/s of the shaft */
    double resistance_ohm;   /* phase resistance */
    double inductance_H;     /* phase (synchronous) inductance */
    double pole_pairs;
    double cogging_Nm;      /* cogging torque amplitude, 0 = none */
    double cogging_per_rev; /* cogging periods per revolution */
} drv_motor_t;

typedef struct drv_train {
    int n_stages;
    drv_stage_t stage[DRV_MAX_STAGES];
    drv_motor_t motor;
} drv_train_t;

/* Product of the stage ratios (motor speed / crank speed) and of the efficiencies. */
double drv_ratio_total(const drv_train_t *t);
double drv_efficiency_total(const drv_train_t *t);
/* Ratio and efficiency of stages [from, to) only. */
double drv_ratio_range(const drv_train_t *t, int from, int to);
double drv_efficiency_range(const drv_train_t *t, int from, int to);

/* Eq. (15)/(21): an inertia J on a shaft reflected through ratio n with efficiency eta:
 * J / (n^2 eta). */
double drv_reflect_inertia(double J_kgm2, double n, double eta);

/* Inertia of all stages reflected to the motor shaft (without the rotor, without the load),
 * exact per stage: sum_k J_k / (prod_{i<k} n_i)^2. This is J_g of Eq. (13). */
double drv_gear_inertia_at_motor(const drv_train_t *t);

/* Motor torque for a crank motion against a crank load torque, Eq. (13) done stage by stage:
 * the load torque tau_crank (what the mechanism needs, Eq. (7)) passes each stage with its
 * efficiency in the direction of power flow, each stage's inertia adds its J al at its input,
 * then the rotor's J_M al and viscous friction b w at the motor. Crank speed and acceleration
 * in rad/s and rad/s^2; returns Nm at the motor shaft. With zero crank speed the direction of
 * power flow is taken from the sign of tau_crank * al_crank, motoring when that is zero too. */
double drv_motor_torque(const drv_train_t *t, double w_crank, double al_crank, double tau_crank);

/* The inverse of drv_motor_torque for the plant: the torque that reaches the crank when the
 * motor's electromagnetic torque is tau_motor and the train turns at (w, al). */
double drv_crank_torque(const drv_train_t *t, double w_crank, double al_crank, double tau_motor);

/* drv_crank_torque() with the train's constants worked out once, for a caller that evaluates it
 * many times (the plant: a few times per sub-step). Filled by drv_prep_init (set-up only). */
typedef struct drv_prep {
    int n_stages;
    double ratio;                        /* total: motor speed / crank speed */
    double rotor_kgm2, viscous_Nms;      /* J_M and b at the motor shaft */
    double inertia_kgm2[DRV_MAX_STAGES]; /* stage k's inertia at its input */
    double speed_ratio[DRV_MAX_STAGES];  /* stage k's input speed / crank speed */
    double motoring[DRV_MAX_STAGES];     /* ratio x efficiency: torque passed on, motoring */
    double generating[DRV_MAX_STAGES];   /* ratio / efficiency: torque passed on, generating */
} drv_prep_t;

void drv_prep_init(drv_prep_t *d, const drv_train_t *t);

/* drv_crank_torque's power-flow branch: while no stage changes its direction of power flow the
 * crank torque is linear in the crank acceleration, torque = A - B al, B being the train's
 * inertia as the crank sees it in that branch. drv_prep_crank_torque() gives it with the range of
 * accelerations (same speed and motor torque) over which it holds beyond doubt: every stage's
 * torque keeps its sign there by more than a rounding band. The range is empty at standstill,
 * where the acceleration decides the flow. */
typedef struct drv_branch {
    double inertia_kgm2; /* B = -d torque / d al within the branch */
    double al_lo_rad_s2; /* the branch holds for al_lo <= al <= al_hi */
    double al_hi_rad_s2;
} drv_branch_t;

/* drv_crank_torque(), and its branch in *b (b may be NULL: the torque alone, cheaper). */
double drv_prep_crank_torque(const drv_prep_t *d, double w_crank, double al_crank, double tau_motor,
                             drv_branch_t *b);

/* Compliance of the train seen at the crank: the stages' torsional springs in series, each
 * reflected to the crank through the ratio r_k of the stages after it (its output turns r_k
 * times the crank): 1 / k = sum 1 / (k_k r_k^2), over the stages with k_k > 0, plus an extra
 * spring k_extra at the crank (0 = none). 0 when no stage and no extra spring is compliant
 * (rigid). The backlash at the crank: sum b_k / r_k + b_extra. */
double drv_stiffness_at_crank(const drv_train_t *t, double k_extra_Nm_rad);
double drv_backlash_at_crank(const drv_train_t *t, double b_extra_rad);

/* The voltage-limited torque at motor speed w (rad/s) on a DC bus of u_dc_V (space-vector
 * modulation, linear range: phase rms voltage U = u_dc / sqrt 6), for a permanent-magnet motor
 * under i_d = 0 control (no field weakening): with the back-EMF E = k_e |w|, the reactance
 * X = p |w| L and the phase current I (rms), the voltage equation U^2 = (E +- R I)^2 + (X I)^2
 * gives the largest current, + when motoring (the drive pushes against the back-EMF), - when
 * generating (the back-EMF helps); the torque is k_t I. *motoring_Nm and *generating_Nm get the
 * two (INFINITY when the motor gives no electrical data or u_dc_V is 0: no voltage limit). */
void drv_voltage_torque(const drv_motor_t *m, double u_dc_V, double w_motor_rad_s,
                        double *motoring_Nm, double *generating_Nm);

/* The torque-speed envelope of the motor on its drive at motor speed w (rad/s): the largest
 * torque the drive can apply, motoring (torque with the speed) or braking. With electrical data
 * and a bus (drv_voltage_torque): min(torque_limit, the voltage-limited torque). Without (the
 * ideal plant, an old catalogue entry): torque_limit up to the rated speed, then constant power,
 * torque_limit n_rated / |n|, held at its speed_max value above that; braking at the full limit.
 * The plant, the profile check and the sizing all take the envelope from here. */
double drv_torque_available(const drv_motor_t *m, double torque_limit_Nm, double u_dc_V,
                            double w_motor_rad_s, int motoring);

/* Motor speed (rpm) for a crank speed (rad/s) and back. */
double drv_motor_rpm(const drv_train_t *t, double w_crank);
double drv_crank_speed(const drv_train_t *t, double motor_rpm);

#endif
