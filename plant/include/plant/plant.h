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
 *   rotor and stage inertias from drv.h. Torque-speed envelope (motoring quadrant only):
 *   |tau| <= torque_limit_Nm up to speed_rated_rpm, then constant power,
 *   torque_limit * n_rated / |n|, up to speed_max_rpm, held at its speed_max value above that
 *   (the overspeed fault protects). Braking (generating) torque keeps the full limit.
 * Holding brake: whenever the power stage is off (every state but Operation enabled, Quick stop
 *   active and Fault reaction active) a brake of PLANT_BRAKE_TORQUE_FACTOR x peak torque acts on
 *   the motor shaft (Coulomb: stops and holds the shaft).
 * Compliance (off by default): [drive] stiffness_Nm_rad > 0 splits the train at the crank into
 *   motor side and mechanism, coupled by a spring with backlash_rad dead band (both at the crank)
 *   and 2 % of critical damping (against the Eq. 8 inertia); the mechanism side keeps the
 *   symplectic step (B = 0, the shaft torque as its drive), the motor side (rotor and stages, a
 *   constant inertia) is stepped with semi-implicit Euler.
 * Workpiece: force F(s) from the scenario (config [workpiece] or a profile's), scaled by
 *   force_scale and a per-blank scatter factor, only on the down stroke below the contact height.
 *   Elastic unloading: with s_min the lowest height reached on this stroke and F_min the force
 *   there, F = F(s) while s <= s_min (loading, s_min follows s), else
 *   F = max(0, F_min - k_wp (s - s_min)) with k_wp = plant_config_t.workpiece_stiffness_N_m
 *   (default 5e8 N/m = 500 kN/mm, press frame + die). A new blank is inserted every time the ram
 *   rises above the contact height (unless no_blank).
 * Ram linear encoder: kin_s() of the true crank angle in nm (+ optional uniform noise).
 *
 * ---- Drive ---------------------------------------------------------------------------------
 * CiA 402 state machine: see plant_cia402_next(). Modes 8 CSP, 9 CSV, 10 CST (others ignored:
 * modes_display keeps the last supported mode, initially CSP). Cascade in every sub-step:
 *   CSP: w_ref = Kp (p_ref - p) + velocity_offset;       CSV: w_ref = target_velocity + offset
 *   velocity PI (Kv, Ti, anti-windup by clamping): tau_ref = Kv e + Kv/Ti int e + torque_offset
 *   CST: tau_ref = target_torque + torque_offset
 *   current loop: first order, bandwidth current_bandwidth_hz: tau_em follows tau_ref.
 * The drive's feedback is the true motor angle and speed (a high-resolution encoder with an
 * observer); the reported position_actual is quantised to counts (+ injected encoder noise, which
 * also enters the position loop).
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
    double i2t_ratio; /* 1.0 = RMS rating reached */
    /* Not in PlantTruth (yet): handy for tests. */
    double motor_angle_rad;      /* true, unwrapped */
    double motor_torque_mean_Nm; /* mean over the cycle */
    int state;                   /* plant_cia402_state_t */
} plant_truth_t;

/* ---- Configuration --------------------------------------------------------------------------- */

#define PLANT_MAX_FORCE_POINTS 256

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
     * noise has a stream of its own, so the other streams (scatter, encoders) do not change. */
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
} plant_config_t;

/* Fills `out` from a loaded press config: mechanism, train, drive, period, the config's
 * [workpiece] scenario, defaults for the rest (initial angle -pi, offset 0, k_wp 5e8 N/m, no
 * faults, force_scale 1). Set-up only. Returns PLANT_E_CONFIG for values the plant cannot run
 * (loop rate below 1/period, backlash without stiffness, no motor torque constant...). */
plant_err_t plant_config_from_cfg(plant_config_t *out, const cfg_press_t *cfg);

/* Replaces the force scenario (e.g. from a profile's cam table). n <= PLANT_MAX_FORCE_POINTS,
 * heights decreasing. Set-up only. */
plant_err_t plant_config_set_force(plant_config_t *c, int n, const double *h_m, const double *F_N);

/* ---- The plant ------------------------------------------------------------------------------- */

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
    unsigned long wp_blanks;  /* blanks met so far (strokes through the contact height) */
    uint64_t rng_gauge;       /* the tonnage channel's noise */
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
