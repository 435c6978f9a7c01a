/* plant: the simulated press behind the runtime — a CiA 402 servo drive (state machine, cascade
 * loops, limits, faults), the servo motor, the reducer stages, the slider-crank mechanism and the
 * workpiece. This is the pure library `plantsim`: no DDS, no clocks, no globals, no I/O. The
 * `press-plant` process wraps it with DDS; the runtime's tests link it in-process.
 *
 * ---- Timing contract -----------------------------------------------------------------------
 * plant_step() simulates exactly one master period T (config [runtime] period_s, 1 ms) answering
 * the DriveOutputs of cycle k: the cycle runs from t = k T to (k+1) T. Inside it the cascade and
 * the mechanics are sub-stepped at [drive] loop_rate_hz (16 kHz: 16 sub-steps). The CSP target
 * position is interpolated linearly from the previous cycle's target (reached at t = k T) to this
 * cycle's target (reached at t = (k+1) T); velocity and torque offsets are held over the cycle.
 * So a master that wants the cam position theta(t) should send target(k) = theta((k+1) T) and the
 * offsets at mid-cycle, (k + 1/2) T. Everything in plant_tx_t is the state at t = (k+1) T, except
 * velocity_actual and torque_actual, which are means over the cycle (what a drive's filtered
 * actual values show).
 *
 * ---- Units and conventions -----------------------------------------------------------------
 * CiA 402 process data uses the drive's units: motor encoder counts (int32, wrapping modulo 2^32:
 * compare positions with unsigned difference arithmetic, (int32_t)((uint32_t)a - (uint32_t)b)),
 * counts/s, and torque in per mille of the motor's rated torque ([motor] torque_rated_Nm).
 * Encoder: [drive] encoder_counts_per_rev on the motor shaft; position_actual = round(motor angle
 * * cpr / 2 pi) + encoder offset, where motor angle = total ratio * crank angle for a rigid train.
 * Crank angle 0 at BDC, unwrapped (TDC at -pi, +pi); the plant starts at rest at
 * plant_config_t.initial_crank_angle_rad (default -pi, TDC). The runtime homes by itself (at TDC,
 * using the ram's linear encoder); nothing here assumes it.
 *
 * ---- Physics (what is simulated, and how) --------------------------------------------------
 * Mechanism: the Lagrangian dynamics of the press model (dyn.h, Eq. 7: M(theta), M', G, F s')
 *   with the TRUE parameters (the config's, optionally mismatched by +- % for fault injection),
 *   crank torque from drv_crank_torque() with each stage's efficiency in the direction of power
 *   flow. drv_crank_torque() is affine in the acceleration within a power-flow branch,
 *   tau_c = A - B al (B: the train's inertia reflected to the crank, n^2 eta or n^2 / eta per
 *   stage); the branch, A and B are found each sub-step by Newton (at most 3 iterations, exact
 *   once the branch is right).
 *   Integration: symplectic Euler in the generalised momentum p = (M(theta) + B) w at the
 *   sub-rate (16 kHz): p+ = p + dt (p+^2 M' / (2 (M + B)^2) - G + A + F s') (a quadratic in p+,
 *   solved in closed form), theta+ = theta + dt p+ / (M + B), all at theta. Symplectic for the
 *   conservative part, so the energy error of the free mechanism stays bounded instead of
 *   drifting (tested: tests/test_plant.c); one evaluation of the model per sub-step.
 * Motor: electromagnetic torque tau_em; current = tau_em / Kt; viscous friction b w at the motor;
 *   cogging tau_cog = A sin(N phi) on the shaft ([motor] cogging_Nm, cogging_per_rev); rotor and
 *   stage inertias from drv.h. Torque-speed envelope: drv_torque_available() (drv.h): with the
 *   motor's electrical data and [drive] dc_bus_V > 0 the voltage limit (back-EMF and reactance
 *   against the bus: the torque available falls with speed, braking keeps more), else (ideal)
 *   the limit up to speed_rated_rpm, then constant power; the overspeed fault protects above.
 *   Bus power: tau_em w + 3 R I^2 (I = tau_em / Kt, rms per phase), positive drawn from the DC
 *   bus, negative returned (regeneration).
 * Holding brake: whenever the power stage is off (every state but Operation enabled, Quick stop
 *   active and Fault reaction active) a brake of PLANT_BRAKE_TORQUE_FACTOR x peak torque acts on
 *   the motor shaft (Coulomb: stops and holds the shaft).
 * Compliance: the stages' torsional springs ([stage.N] stiffness_Nm_rad, backlash_rad, at each
 *   stage's output) and [drive] stiffness_Nm_rad, backlash_rad (at the crank) lumped in series
 *   at the crank (drv_stiffness_at_crank, drv_backlash_at_crank: the stiffness reflected through
 *   the ratio squared, the backlash through the ratio). Stiffness > 0 splits the train at the
 *   crank into motor side (rotor and stages, a constant inertia, semi-implicit Euler) and
 *   mechanism, coupled by the spring with its backlash dead band and 2 % of critical damping
 *   (against the Eq. 8 inertia); the mechanism keeps the symplectic step (B = 0, the shaft
 *   torque as its drive). Lumping puts every stage's inertia on the motor side of one spring:
 *   the first torsional mode, not the higher ones between the stages.
 * Frame: the ram's true height is the kinematic one plus the frame stretch F / k_frame ([frame]
 *   stiffness_N_m; quasi-static, F of the previous sub-step: 62.5 us of lag against a stretch
 *   of at most 0.15 mm). The workpiece and the ram scale see the true height.
 * Friction ([friction]): at the crank, opposing its speed w,
 *   tau_f = (T_c + mu_r |F| + (T_s - T_c) exp(-(w / w_s)^2)) tanh(w / w_eps) + b w
 *   (Coulomb, the load-dependent part of the bearings under the forming force F, the Stribeck
 *   breakaway and viscous oil shear), and in the ram guides a force
 *   F_g = F_gc tanh(v / v_eps) + c v against the ram speed v = s' w, at the crank F_g s'. The
 *   tanh (w_eps = 2 mrad/s, v_eps = 0.2 mm/s) keeps the sub-step explicit and stable at rest.
 * Workpiece: force F(s) from the scenario (a profile's force table, or a named one selected with
 *   plant_config_set_force), scaled by force_scale and a per-blank scatter factor, only on the
 *   down stroke below the contact height; none when no scenario is set (the default).
 *   Elastic unloading: with s_min the lowest height reached on this stroke and F_min the force
 *   there, F = F(s) while s <= s_min (loading, s_min follows s), else
 *   F = max(0, F_min - k_wp (s - s_min)) with k_wp = plant_config_t.workpiece_stiffness_N_m
 *   (the profile's unloading_stiffness_N_m, default PLANT_UNLOADING_STIFFNESS_N_M). A new blank
 *   is inserted every time the ram rises above the contact height (unless no_blank).
 * Ram linear scale: the true height (frame stretch included) + uniform noise ([sensors]
 *   ram_scale_noise_m, plus the injected ram_noise_nm), rounded to the scale's resolution
 *   ([sensors] ram_scale_resolution_m), in nm.
 * Noise and scatter come from the plant's seeded generator (plant_rng_next): two runs with the
 *   same seed and inputs are identical. The ram scale's noise is drawn from (seed, master cycle)
 *   alone, so that start-up frames lost before the master's first answered one do not shift it.
 * Ideal plant: plant_config_ideal() turns every non-ideality above off (rigid train, no
 *   backlash, rigid frame, no friction, no delay, no voltage limit, true feedback, 1 nm scale,
 *   no cogging): the plant is then the runtime's model, as before these were added.
 *
 * ---- Drive ---------------------------------------------------------------------------------
 * CiA 402 state machine: see plant_cia402_next(). Modes 8 CSP, 9 CSV, 10 CST (others ignored:
 * modes_display keeps the last supported mode, initially CSP). Cascade in every sub-step:
 *   CSP: w_ref = Kp (p_ref - p) + velocity_offset;       CSV: w_ref = target_velocity + offset
 *   velocity PI (Kv, Ti, anti-windup by clamping): tau_ref = Kv e + Kv/Ti int e + torque_offset
 *   CST: tau_ref = target_torque + torque_offset
 *   delay: tau_ref reaches the current loop [drive] delay_s later (computation and PWM), in whole
 *   sub-steps;
 *   current loop: first order, bandwidth current_bandwidth_hz: tau_em follows tau_ref.
 * Feedback: with [drive] speed_filter_s > 0 the encoder's counts (quantised to
 *   encoder_counts_per_rev, + injected noise) close the position loop and the speed is their
 *   difference per sub-step through a first-order filter of that time constant (quantisation
 *   noise); with 0 (ideal) the true motor angle and speed. position_actual is in counts.
 * Faults (0x603F codes below): following error beyond the window (CSP), overspeed, i2t overload
 * against the RMS rating, process-data loss for pd_loss_cycles in a row, injected fault. The
 * reaction (Fault reaction active) is the quick-stop ramp at quick_stop_decel_rad_s2 (motor side)
 * to standstill, then Fault with the power stage off (brake). Fault reset: rising edge of
 * controlword bit 7 in Fault, accepted when the cause has gone.
 *
 * Realtime rules: plant_config_from_cfg(), plant_init(), plant_fini() are set-up only;
 * plant_step(), plant_missing_frame(), the setters and getters are realtime-safe: no allocation,
 * no locks, no I/O. */
#ifndef PLANT_PLANT_H
#define PLANT_PLANT_H

#include <stdint.h>

#include "press/cfg.h"

/* ---- Errors ---------------------------------------------------------------------------------- */

typedef enum plant_err {
    PLANT_OK = 0,
    PLANT_E_CONFIG =
        -1,             /* a configuration value the plant cannot run (see plant_config_from_cfg) */
    PLANT_E_RANGE = -2, /* an argument out of range */
} plant_err_t;

const char *plant_strerror(plant_err_t e);

/* ---- CiA 402 constants ----------------------------------------------------------------------- */

#define PLANT_MODE_CSP 8
#define PLANT_MODE_CSV 9
#define PLANT_MODE_CST 10

/* Error codes reported in 0x603F (DriveInputs.error_code). */
#define PLANT_ERR_NONE      0x0000u
#define PLANT_ERR_I2T       0x2310u /* continuous over-current: i2t against the RMS rating */
#define PLANT_ERR_OVERSPEED 0x8400u /* speed above [drive] overspeed_rpm */
#define PLANT_ERR_FOLLOWING 0x8611u /* |following error| above 0x6065 window (CSP) */
#define PLANT_ERR_PD_LOSS   0x8130u /* process data lost for pd_loss_cycles cycles */
#define PLANT_ERR_INJECTED  0xFF00u /* raised by fault injection (default code) */

/* Statusword bits beyond the state pattern. */
#define PLANT_SW_VOLTAGE_ENABLED 0x0010u
#define PLANT_SW_QUICK_STOP      0x0020u
#define PLANT_SW_WARNING         0x0080u /* i2t above PLANT_I2T_WARNING */
#define PLANT_SW_REMOTE          0x0200u
#define PLANT_SW_TARGET_REACHED  0x0400u
#define PLANT_SW_INTERNAL_LIMIT  0x0800u /* torque or speed limited during this cycle */
#define PLANT_SW_FOLLOWS         0x1000u /* CSx: drive follows the command value */
#define PLANT_SW_FOLLOWING_ERROR 0x2000u

#define PLANT_I2T_WARNING         0.9
#define PLANT_BRAKE_TORQUE_FACTOR 2.0

/* Drive states (statusword patterns under masks 0x4F / 0x6F, motion-control-anchors.md). */
typedef enum plant_cia402_state {
    PLANT_ST_NOT_READY = 0,      /* 0x00 / 0x4F */
    PLANT_ST_SWITCH_ON_DISABLED, /* 0x40 / 0x4F */
    PLANT_ST_READY_TO_SWITCH_ON, /* 0x21 / 0x6F */
    PLANT_ST_SWITCHED_ON,        /* 0x23 / 0x6F */
    PLANT_ST_OPERATION_ENABLED,  /* 0x27 / 0x6F */
    PLANT_ST_QUICK_STOP_ACTIVE,  /* 0x07 / 0x6F */
    PLANT_ST_FAULT_REACTION,     /* 0x0F / 0x4F */
    PLANT_ST_FAULT,              /* 0x08 / 0x4F */
    PLANT_ST_COUNT
} plant_cia402_state_t;

const char *plant_cia402_state_name(plant_cia402_state_t s);
/* The statusword's state bits for s (0x00, 0x40, 0x21, 0x23, 0x27, 0x07, 0x0F, 0x08). */
uint16_t plant_cia402_state_bits(plant_cia402_state_t s);

/* Events of the state machine besides the controlword (inputs to plant_cia402_next). */
typedef struct plant_cia402_events {
    int fault;         /* a fault is active: transition 13 from any state but Fault */
    int reaction_done; /* fault reaction (quick-stop ramp) finished: 14 */
    int stopped;       /* quick stop ramp reached standstill: 12 */
    int reset_allowed; /* fault cause has gone: fault reset (15) may be accepted */
} plant_cia402_events_t;

/* One evaluation of the drive's state machine (pure). `cw` is this cycle's controlword, `cw_prev`
 * the previous cycle's (for the rising edge of bit 7). Transitions (CiA 402 numbering):
 *   1  Not ready -> Switch on disabled         (automatic, first evaluation)
 *   2  Switch on disabled -> Ready             Shutdown        (cw & 0x87) == 0x06
 *   3  Ready -> Switched on                    Switch on       (cw & 0x8F) == 0x07
 *   3+4 Ready -> Operation enabled             Switch on + enable (cw & 0x8F) == 0x0F
 *   4  Switched on -> Operation enabled        Enable op       (cw & 0x8F) == 0x0F
 *   5  Operation enabled -> Switched on        Disable op      (cw & 0x8F) == 0x07
 *   6  Switched on -> Ready                    Shutdown
 *   7  Ready -> Switch on disabled             Disable voltage (cw & 0x02) == 0 or Quick stop
 *                                              (cw & 0x06) == 0x02
 *   8  Operation enabled -> Ready              Shutdown
 *   9  Operation enabled -> Switch on disabled Disable voltage
 *   10 Switched on -> Switch on disabled       Disable voltage or Quick stop
 *   11 Operation enabled -> Quick stop active  Quick stop
 *   12 Quick stop active -> Switch on disabled when stopped (quick stop option code 2) or on
 *                                              Disable voltage
 *   13 any -> Fault reaction active            ev->fault
 *   14 Fault reaction active -> Fault          ev->reaction_done
 *   15 Fault -> Switch on disabled             rising edge of bit 7 and ev->reset_allowed
 * Bit 7 matters only in Fault; elsewhere the remaining bits decode as if it were 0. Every other
 * (state, controlword) pair stays. Transition 16 (Quick stop -> Operation enabled) is not
 * supported (option code 2). */
plant_cia402_state_t plant_cia402_next(plant_cia402_state_t s, uint16_t cw, uint16_t cw_prev,
                                       const plant_cia402_events_t *ev);

/* ---- Process data (mirrors of DriveOutputs / DriveInputs / PlantTruth in press.idl) ---------- */

typedef struct plant_rx { /* DriveOutputs: master to drive */
    uint64_t cycle;
    uint16_t controlword;       /* 0x6040 */
    uint8_t modes_of_operation; /* 0x6060 */
    int32_t target_position;    /* 0x607A, counts */
    int32_t target_velocity;    /* 0x60FF, counts/s (CSV) */
    int16_t target_torque;      /* 0x6071, per mille (CST) */
    int32_t velocity_offset;    /* 0x60B1, counts/s */
    int16_t torque_offset;      /* 0x60B2, per mille */
} plant_rx_t;

typedef struct plant_tx {           /* DriveInputs: drive to master */
    uint64_t cycle_echo;            /* rx.cycle of the frame this answers (last one seen) */
    uint16_t statusword;            /* 0x6041 */
    uint8_t modes_display;          /* 0x6061 */
    uint16_t error_code;            /* 0x603F */
    int32_t position_actual;        /* 0x6064, counts */
    int32_t velocity_actual;        /* 0x606C, counts/s, mean over the cycle */
    int16_t torque_actual;          /* 0x6077, per mille, mean over the cycle */
    int32_t following_error_actual; /* 0x60F4, counts: reference - actual at the cycle's end */
    int32_t ram_encoder_nm;         /* ram height above BDC, nm */
    uint64_t drive_time_ns;         /* simulated time at the cycle's end */
    uint32_t frames_missed;         /* cycles run without fresh outputs (plant_missing_frame) */
    int32_t tonnage_N;              /* frame strain gauges: the forming force, N (see faults) */
    uint8_t tonnage_status;         /* 0 no channel (faults.no_tonnage), 1 valid */
} plant_tx_t;

typedef struct plant_truth { /* PlantTruth */
    uint64_t cycle;
    double sim_time_s;
    double ram_height_m;
    double crank_angle_rad; /* unwrapped, 0 at BDC */
    double crank_speed_rad_s;
    double forming_force_N; /* upward on the ram */
    double motor_torque_Nm; /* electromagnetic, at the cycle's end */
    double motor_current_A;
    double motor_speed_rpm;
    double i2t_ratio;   /* 1.0 = RMS rating reached */
    double bus_power_W; /* mean over the cycle: drawn from the DC bus > 0, returned < 0 */
    /* Not in PlantTruth (yet): handy for tests. */
    double ram_height_kin_m;     /* kinematic height of the crank angle (no frame stretch) */
    double friction_torque_Nm;   /* friction at the crank (bearings + guides), against w */
    double motor_angle_rad;      /* true, unwrapped */
    double motor_torque_mean_Nm; /* mean over the cycle */
    int state;                   /* plant_cia402_state_t */
} plant_truth_t;

/* ---- Configuration --------------------------------------------------------------------------- */

#define PLANT_MAX_FORCE_POINTS 256
/* Unloading stiffness of a workpiece whose scenario declares none (die + part, 500 kN/mm). */
#define PLANT_UNLOADING_STIFFNESS_N_M 5e8

typedef struct plant_faults {
    double mismatch_pct;         /* true masses and inertias = config x (1 + pct/100) */
    double encoder_noise_counts; /* uniform +- on the motor encoder (feedback and report) */
    double ram_noise_nm;         /* uniform +- on the ram linear encoder */
    double force_scale;          /* workpiece force factor (1 = scenario) */
    int no_blank;                /* 1: no workpiece, no force */
    double scatter_pct;          /* per-blank material scatter, uniform +- % */
    uint64_t seed;               /* PRNG seed (noise and scatter); deterministic */
    uint64_t fault_at_cycle;     /* 0 = never; else raise PLANT_ERR_INJECTED at that cycle */
    uint16_t fault_code;         /* code for the injected fault (0 = PLANT_ERR_INJECTED) */
    /* 0 = never; else the workpiece force doubles in this stroke (a double blank, for the die
     * protection), strokes counted as the blanks the ram meets from the plant's start. */
    unsigned long double_blank_at_stroke;
    /* The tonnage channel (frame strain gauges on the press's uprights): the forming force the
     * frame carries x (1 + tonnage_gain_error_pct / 100) + uniform +- tonnage_noise_N, in whole
     * newtons; no_tonnage: a press without it (tonnage_status 0). Defaults (plant_config_from_cfg):
     * -1 % (a gauge calibrated 1 % low, the side that lets a real overload through; strain-gauge
     * tonnage monitors are specified to +-1 % of rated tonnage) and +-1 kN (0.2 % of 490 kN). Its
     * noise is a function of the seed and the master's cycle (the other streams do not change,
     * and lost start-up frames in lockstep cannot shift it). */
    double tonnage_gain_error_pct;
    double tonnage_noise_N;
    int no_tonnage;
} plant_faults_t;

typedef struct plant_config {
    dyn_params_t mech; /* nominal (config) mechanism; mismatch is applied on top */
    drv_train_t train;
    cfg_drive_t drive;
    double period_s; /* master period ([runtime] period_s) */
    int substeps;    /* loop_rate_hz * period_s, rounded, >= 1 */
    double initial_crank_angle_rad;
    int32_t encoder_offset_counts;
    double workpiece_stiffness_N_m;
    /* Forming-force scenario: decreasing heights, force at each, contact height. */
    int n_force;
    double force_h_m[PLANT_MAX_FORCE_POINTS];
    double force_N[PLANT_MAX_FORCE_POINTS];
    double contact_height_m;
    plant_faults_t faults;
    /* Non-idealities besides those in drive and train (plant.h, Physics). */
    cfg_frame_t frame;
    cfg_friction_t friction;
    cfg_sensors_t sensors;
} plant_config_t;

/* Fills `out` from a loaded press config: mechanism, train, drive (its stiffness and backlash
 * the train's at the crank, stages included), frame, friction, sensors, period; no workpiece
 * (a run presses what its profile declares, or a scenario it selects); defaults for the rest
 * (initial angle -pi, offset 0, k_wp PLANT_UNLOADING_STIFFNESS_N_M, no faults, force_scale 1).
 * Every non-ideality of the config is on. Set-up only. Returns PLANT_E_CONFIG for values the
 * plant cannot run (loop rate below 1/period, backlash without stiffness, no torque constant). */
plant_err_t plant_config_from_cfg(plant_config_t *out, const cfg_press_t *cfg);

/* The non-idealities plant_config_without() turns off, one bit each. */
typedef enum plant_real_bit {
    PLANT_REAL_COMPLIANCE = 1 << 0, /* train stiffness (rigid) and backlash */
    PLANT_REAL_BACKLASH = 1 << 1,   /* backlash only */
    PLANT_REAL_FRAME = 1 << 2,      /* frame stretch */
    PLANT_REAL_FRICTION = 1 << 3,   /* bearings and guides */
    PLANT_REAL_DELAY = 1 << 4,      /* torque command delay */
    PLANT_REAL_VOLTAGE = 1 << 5,    /* voltage limit (the ideal envelope instead) */
    PLANT_REAL_FEEDBACK = 1 << 6,   /* encoder quantisation and speed from counts */
    PLANT_REAL_RAM_SCALE = 1 << 7,  /* ram scale resolution and noise (1 nm, no noise) */
    PLANT_REAL_COGGING = 1 << 8,
    PLANT_REAL_TONNAGE = 1 << 9, /* the frame strain gauges' calibration error and noise */
    PLANT_REAL_ALL = (1 << 10) - 1
} plant_real_bit_t;

/* Turns the non-idealities in `bits` off. plant_config_ideal(c) = plant_config_without(c,
 * PLANT_REAL_ALL): the plant as the runtime's model sees it. Set-up only. */
void plant_config_without(plant_config_t *c, unsigned bits);
void plant_config_ideal(plant_config_t *c);
/* The bit of a name ("compliance", "backlash", "frame", "friction", "delay", "voltage",
 * "feedback", "ram-scale", "cogging", "tonnage"), 0 for an unknown name. PLANT_REAL_NAMES lists
 * them. */
unsigned plant_real_bit(const char *name);
#define PLANT_REAL_NAMES                                                                           \
    "compliance, backlash, frame, friction, delay, voltage, feedback, ram-scale, cogging, tonnage"

/* Replaces the force scenario (e.g. from a profile's cam table, or the config's named
 * [workpiece]). n <= PLANT_MAX_FORCE_POINTS, heights decreasing. Set-up only. */
plant_err_t plant_config_set_force(plant_config_t *c, int n, const double *h_m, const double *F_N);

/* ---- The plant ------------------------------------------------------------------------------- */

/* The longest torque command delay simulated, in sub-steps (2 ms at 16 kHz). */
#define PLANT_MAX_DELAY_SUBSTEPS 32

typedef struct plant {
    plant_config_t cfg;
    dyn_params_t mech_true; /* after mismatch */
    /* Derived constants. */
    double ratio, dt_s, counts_per_rad, rad_per_count, torque_per_mille_Nm;
    double cur_alpha; /* current loop: 1 - exp(-2 pi f dt) */
    double brake_torque_Nm;
    /* Mechanical state. */
    double theta_c, w_c; /* crank, rad and rad/s */
    double phi_m, w_m;   /* motor, rad and rad/s (= ratio x crank when rigid) */
    double al_c;         /* last crank acceleration (Newton start) */
    double p_c, B_c;     /* crank momentum (M + B) w and the B it was formed with */
    double tau_em;       /* electromagnetic torque */
    double tau_ref;      /* torque command into the current loop */
    /* Drive state. */
    plant_cia402_state_t state;
    uint16_t cw_prev;
    uint8_t mode;
    uint16_t error_code;
    int fe_flag;             /* following-error bit latched with the fault */
    double p_ref_prev;       /* reference position at the cycle's start (motor rad) */
    double p_ref_end;        /* target of the current cycle (motor rad) */
    double p_ref;            /* interpolated reference, motor rad */
    double last_target_step; /* the master's last one-cycle increment (between two frames of
                              * consecutive cycles), for extrapolation over missing frames */
    int32_t last_target_counts;
    int have_target;
    double vel_int; /* velocity PI integral (Nm) */
    double ramp_w;  /* quick-stop ramp speed reference */
    int ramp_active;
    double i2t;  /* thermal state, 1.0 = RMS rating */
    int limited; /* internal limit active this cycle */
    uint32_t missed_in_row;
    uint32_t frames_missed;
    uint64_t cycles; /* cycles simulated */
    uint64_t last_rx_cycle;
    plant_rx_t rx;            /* last fresh outputs */
    uint16_t fault_pending;   /* detected, not yet taken by the state machine */
    int ramp_done;            /* quick-stop / fault-reaction ramp reached standstill */
    int compliant;            /* stiffness > 0: two-mass train */
    double shaft_damping_Nms; /* compliant train: 2 % of critical */
    /* Workpiece. */
    double wp_s_min, wp_F_min, wp_factor;
    int wp_in_stroke;
    double force_N;
    uint64_t rng;
    drv_prep_t train_prep; /* cfg.train's constants for the sub-steps' crank torque */
    /* Sub-step constants of the drive (cfg.drive does not change after plant_init). */
    double speed_limit_rad_s; /* speed_limit_rpm at the motor */
    double vel_ki_Nm_rad;     /* velocity PI: kp / Ti */
    double i2t_rate;          /* dt / i2t time constant */
    int wp_seg;               /* force curve segment of the last lookup */
    int ref_was_fresh;        /* the last cycle's target came in a frame (not extrapolated) */
    /* Non-idealities. */
    double s_true;   /* true ram height (kinematic + frame stretch) at the last sub-step */
    double tau_fric; /* friction torque at the crank of the last sub-step */
    double tau_delay[PLANT_MAX_DELAY_SUBSTEPS]; /* torque commands on their way (ring) */
    int n_delay, i_delay;                       /* delay in sub-steps, ring index */
    double w_fb;             /* the drive's speed feedback (filtered from counts, or true) */
    double phi_fb_prev;      /* last sub-step's position feedback */
    double speed_beta;       /* speed filter: 1 - exp(-dt / tau) */
    int quantised;           /* feedback from counts (speed_filter_s > 0) */
    double bus_energy_J;     /* of the current cycle (for the mean bus power) */
    unsigned long wp_blanks; /* blanks met so far (strokes through the contact height) */
    uint64_t rng_gauge;      /* the tonnage channel's noise: its seed (with the master cycle) */
} plant_t;

/* Initialises the plant at rest at cfg->initial_crank_angle_rad, drive in Not ready to switch
 * on (the first step makes it Switch on disabled). Copies the config. Set-up only. */
plant_err_t plant_init(plant_t *p, const plant_config_t *cfg);
void plant_fini(plant_t *p);

/* Simulates one master period with fresh outputs `rx` (see the timing contract above); rx ==
 * NULL is a cycle without fresh outputs (same as plant_missing_frame). `tx` and `truth` may be
 * NULL. realtime-safe. */
void plant_step(plant_t *p, const plant_rx_t *rx, plant_tx_t *tx, plant_truth_t *truth);

/* A cycle without fresh outputs: the last outputs are held (the CSP target extrapolated with its
 * last increment), frames_missed counts it, and pd_loss_cycles in a row raise PLANT_ERR_PD_LOSS
 * (quick stop, then Fault). realtime-safe. */
void plant_missing_frame(plant_t *p, plant_tx_t *tx, plant_truth_t *truth);

/* Fault injection at run time (realtime-safe, take effect from the next sub-step). */
void plant_set_faults(plant_t *p, const plant_faults_t *f);
void plant_raise_fault(plant_t *p, uint16_t code);

/* Current state for tests and the shell. */
plant_cia402_state_t plant_state(const plant_t *p);
double plant_crank_angle(const plant_t *p);

/* Conversions between crank angle (rad, unwrapped) and motor encoder counts for this plant
 * (ratio, cpr and encoder offset; wraps modulo 2^32). */
int32_t plant_counts_from_crank(const plant_t *p, double theta_rad);
double plant_crank_from_counts(const plant_t *p, int32_t counts, double theta_near_rad);

/* ---- Pieces exposed for tests ---------------------------------------------------------------- */

/* One step of the integrator above on the bare mechanism (no drive train, B = 0) under crank
 * torque tau and ram force F. The state is (theta, p) with p = M(theta) w the generalised
 * momentum; the speed is p / dyn_inertia(theta). */
void plant_mech_step(const dyn_params_t *m, double *theta, double *p, double tau_Nm, double force_N,
                     double dt_s);

/* splitmix64: the plant's deterministic pseudo-random stream (noise, scatter), also used by the
 * process shell for its link faults. Returns the next 64-bit value and advances *state. */
uint64_t plant_rng_next(uint64_t *state);

/* Peak motoring torque available at motor speed w (rad/s) from the envelope above. */
double plant_torque_envelope(const plant_config_t *c, double w_motor_rad_s);
/* Peak braking (generating) torque available at motor speed w. */
double plant_braking_envelope(const plant_config_t *c, double w_motor_rad_s);
/* The friction torque at the crank (Physics above) at crank speed w, with the forming force F
 * on the ram and the ram's ds/dtheta there; it opposes w. */
double plant_friction_torque(const plant_config_t *c, double w_crank_rad_s, double force_N,
                             double ds_m_rad);

/* ---- Frame synchronisation (realtime shell) -------------------------------------------------
 * A drive on its own clock that runs one cycle per master frame, like an EtherCAT slave: the
 * shell (press-plant --mode realtime) keeps the clock; these functions decide, frame by frame,
 * which master cycles the drive has simulated. slot is the last master cycle run (with its frame,
 * or given up on and run extrapolated when the frame did not come in time). A frame for a cycle
 * after slot is run (the cycles it skips first run as missing, at most PLANT_SYNC_MAX_CATCH_UP);
 * a frame for slot or earlier is stale (late, or a duplicate) and is dropped. A frame from
 * another master than the last one (a restarted runtime: new identity, its cycle counter from 0
 * again), or far behind the last frame run, is a new master: the drive aligns to it at once,
 * keeping its own state (a fault it latched stays until that master resets it). Pure and
 * realtime-safe: no clocks, no allocation. */
/* As many as the master runs without frames after a stall of its own (press-runtime's
 * RT_MAX_CATCH_UP): fewer, and the setpoint of the first frame after it would be the remaining
 * cycles ahead of the drive, which its position loop then catches up at the torque limit (a ram
 * following error of 0.67 mm, a torque saturation, seen after 20-21 cycles without frames). */
#define PLANT_SYNC_MAX_CATCH_UP 100
/* A frame this many cycles or more behind the last frame run cannot be a late one (the drive
 * gives up on a frame after two periods): the master's counter started again. */
#define PLANT_SYNC_RESTART_CYCLES 64

typedef struct plant_sync {
    uint64_t slot;       /* the last master cycle simulated */
    uint64_t last_frame; /* the cycle of the last frame run */
    uint64_t master;     /* identity of the master that sent it (e.g. the DDS writer) */
    int have;            /* a frame has been run */
    unsigned long stale, new_masters;
} plant_sync_t;

typedef enum plant_sync_verdict {
    PLANT_SYNC_RUN,  /* run *n_missing cycles as missing, then this frame */
    PLANT_SYNC_STALE /* drop the frame (its cycle was run already) */
} plant_sync_verdict_t;

void plant_sync_init(plant_sync_t *s);
/* A frame for master cycle `cycle` from master `master_id` arrived. realtime-safe. */
plant_sync_verdict_t plant_sync_frame(plant_sync_t *s, uint64_t cycle, uint64_t master_id,
                                      unsigned *n_missing);
/* The drive's clock gave up on the next master cycle (no frame in time): it runs as missing.
 * realtime-safe. */
void plant_sync_missing(plant_sync_t *s);

#endif
