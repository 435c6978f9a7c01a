/* cfg: one press, described by a human-editable INI file in config/ (see config/press-50t.ini for
 * every key, its unit and its source). One loader with validation: unknown sections or keys,
 * missing keys, bad numbers and values that break a rule give an error that names the file, the
 * key, the value and the rule. All problems are reported, not just the first.
 *
 * cfg_parse() is pure (text in, struct out); cfg_load() reads the file first.
 * set-up only: allocates nothing after return, but reads files and is not for the cycle. */
#ifndef PRESS_CFG_H
#define PRESS_CFG_H

#include <stddef.h>

#include "press/diag.h"
#include "press/drv.h"
#include "press/dyn.h"

#define CFG_MAX_FORCE_POINTS 32
#define CFG_MAX_FILE_BYTES   (256 * 1024)

/* The servo drive's parameters (used by press-plant's simulated drive). */
typedef struct cfg_drive {
    double encoder_counts_per_rev;     /* motor encoder resolution */
    double loop_rate_hz;               /* cascade rate inside each cycle, >= 8 kHz */
    double pos_kp_1_s;                 /* position loop: speed command per position error */
    double vel_kp_Nms;                 /* velocity loop P gain, Nm per rad/s at the motor */
    double vel_ti_s;                   /* velocity loop integral time */
    double current_bandwidth_hz;       /* torque (current) loop, first order */
    double torque_limit_Nm;            /* <= motor peak torque */
    double speed_limit_rpm;            /* velocity command clamp */
    double overspeed_rpm;              /* fault threshold */
    double following_error_window_rad; /* motor side, 0x6065 */
    double i2t_time_constant_s;        /* thermal model of the RMS rating */
    double pd_loss_cycles;             /* missing outputs in a row before the drive quick-stops */
    double quick_stop_decel_rad_s2;    /* motor side */
    double backlash_rad;               /* at the crank, in series with the stages', 0 = none */
    double stiffness_Nm_rad;           /* torsional, at the crank, in series with the stages',
                                        * 0 = rigid */
    double delay_s;                    /* computation + PWM delay of the torque command */
    double dc_bus_V;                   /* DC-bus voltage: the voltage limit, 0 = none */
    double speed_filter_s;             /* speed from encoder counts: first-order filter, 0 = the
                                        * true speed (ideal feedback) */
    double braking_power_W;            /* peak power the drive can take back (braking resistor
                                        * and bus), the regenerating check */
} cfg_drive_t;

/* The press frame between bed and crank bearings (frame stretch under tonnage). */
typedef struct cfg_frame {
    double stiffness_N_m; /* vertical, ram force per frame stretch; 0 = rigid */
} cfg_frame_t;

/* Friction in the crank bearings (a torque at the crank) and the ram guides (a force on the
 * ram): Coulomb with a breakaway (Stribeck) term at low speed, and viscous. */
typedef struct cfg_friction {
    double crank_coulomb_Nm;      /* load-independent running torque */
    double crank_breakaway_Nm;    /* static torque at standstill (>= Coulomb), 0 = Coulomb */
    double crank_stribeck_rad_s;  /* speed at which the breakaway excess has decayed (1/e) */
    double crank_viscous_Nms_rad; /* oil shear */
    double crank_load_m;          /* bearing friction torque per N of forming force (mu r) */
    double guide_coulomb_N;       /* ram guides (gibs) */
    double guide_viscous_Ns_m;
} cfg_friction_t;

/* Sensors besides the motor encoder ([drive] encoder_counts_per_rev). */
typedef struct cfg_sensors {
    double ram_scale_resolution_m; /* linear scale on the ram: one count, 0 = 1 nm (the field) */
    double ram_scale_noise_m;      /* uniform +- noise on the scale */
} cfg_sensors_t;

/* The runtime's supervision and cycle settings. */
typedef struct cfg_runtime {
    double period_s;            /* cycle period */
    double watchdog_cycles;     /* missing/late feedback in a row that is a fault */
    double fe_window_ram_m;     /* ram following error (linear encoder) */
    double fe_window_motor_rad; /* motor following error */
    double tonnage_limit_ratio; /* force above ratio * capacity(height) trips */
    double overspeed_ratio;     /* crank speed above ratio * max speed trips */
    double home_speed_rad_s;    /* crank speed for homing and moves to the profile start */
    double home_accel_rad_s2;
    double home_jerk_rad_s3;
} cfg_runtime_t;

/* A named workpiece scenario (press-plant --workpiece NAME selects it; it is never a default):
 * forming force against ram height on the down stroke. */
typedef struct cfg_workpiece {
    char name[64];
    int n_points;
    double height_m[CFG_MAX_FORCE_POINTS]; /* decreasing */
    double force_N[CFG_MAX_FORCE_POINTS];
    double contact_height_m; /* highest height with force */
} cfg_workpiece_t;

/* Die protection (tonnage signature, runtime/diepro.h): the force envelope against ram height
 * learned from the first learn_strokes good strokes of a profile. Optional section
 * [die_protection]; every key has a default (config/press-50t.ini). */
typedef struct cfg_diepro {
    double enabled;        /* 1 on, 0 off */
    double learn_strokes;  /* good strokes learned before the envelope is armed */
    double k_sigma;        /* band half-width = k sigma of the learned strokes, at least... */
    double min_band_N;     /* ...this many newtons... */
    double min_band_ratio; /* ...and this fraction of the learned mean force */
    double height_max_m;   /* watched below this ram height only */
} cfg_diepro_t;

/* The forming force learned from stroke to stroke (runtime/learn.h). Optional section
 * [learning]; every key has a default (config/press-50t.ini). */
typedef struct cfg_learn {
    double enabled;      /* 1 on at start-up, 0 off (pressctl cmd learn on|off) */
    double gain;         /* learning gain gamma, (0, 1] */
    double forgetting;   /* forgetting factor lambda, (0, 1] */
    double height_max_m; /* learned below this ram height only */
} cfg_learn_t;

/* The runtime's control options (runtime/comp.h). Optional section [control]. */
typedef struct cfg_control {
    double compliance_ff; /* 1: the expected wind-up, backlash and frame stretch in the target */
} cfg_control_t;

typedef struct cfg_press {
    char name[64];
    char source[256];       /* the file it came from */
    double nominal_force_N; /* rated press force (50 t = 490.3 kN) */
    dyn_params_t mech;
    drv_train_t train;
    cfg_drive_t drive;
    cfg_runtime_t runtime;
    cfg_workpiece_t workpiece;
    cfg_frame_t frame;
    cfg_friction_t friction;
    cfg_sensors_t sensors;
    cfg_diepro_t diepro; /* [die_protection], optional */
    cfg_learn_t learn;   /* [learning], optional */
    cfg_control_t control; /* [control], optional */
} cfg_press_t;

/* Parses `text` (a whole INI file; `source` names it in messages). Returns 0 when valid, or the
 * number of problems, each added to `diag`. */
int cfg_parse(const char *text, const char *source, cfg_press_t *out, diag_t *diag);
/* Reads and parses a file. A missing, unreadable, empty or oversized file is one problem. */
int cfg_load(const char *path, cfg_press_t *out, diag_t *diag);

/* The reference press's file: $PRESS_CONFIG, else config/press-50t.ini of the source tree. */
const char *cfg_default_path(void);

/* A command-line value that overrides or selects a setting: a finite number in [lo, hi] and
 * nothing else (the same rule as a config value). Returns 0, or -1 with "OPT VALUE: expected a
 * number in [lo, hi]" in err (s NULL: "(missing)"). The number rule of opt_number (opt.h), which
 * the programs' option parsers call. */
int cfg_option_number(const char *opt, const char *s, double lo, double hi, double *out, char *err,
                      size_t errlen);

/* Derived figures. */
double cfg_stroke_m(const cfg_press_t *c);        /* 2 r */
double cfg_crank_speed_max(const cfg_press_t *c); /* rad/s, from the motor's max speed */
/* Force the motor's peak torque can hold at ram height s on the down stroke (Fig. 6b):
 * F = tau_peak n eta / (ds/dtheta), quasi-static. Infinite at BDC. */
double cfg_capacity_N(const cfg_press_t *c, double height_m);
/* Workpiece force from the config's scenario at height s (0 outside it). */
double cfg_workpiece_force(const cfg_workpiece_t *w, double height_m);

#endif
