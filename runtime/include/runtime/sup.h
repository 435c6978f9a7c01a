/* sup: supervision of the press in every cycle, and the alarm codes of the runtime.
 *
 * sup_check() compares one cycle's measurements with the limits: following error on the ram's
 * linear encoder and on the motor, torque saturation, the tonnage envelope against ram height
 * (the larger of the force estimated from the drive's torque, Eq. 7 solved for F, and the force
 * of the drive's tonnage channel, frame strain gauges, when it has one: rt.c), overspeed, and
 * counts missing
 * feedback for the watchdog. It returns the first trip with its value and limit; the cycle turns
 * a trip into ErrorStop in the same cycle. Messages are formatted off the cycle (sup_format).
 *
 * sup_init() is set-up only; sup_check(), sup_force_estimate(), sup_tonnage_limit() are
 * realtime-safe: no allocation, no locks, no I/O. sup_format() uses snprintf: not for the cycle. */
#ifndef RUNTIME_SUP_H
#define RUNTIME_SUP_H

#include <stddef.h>

#include "press/cfg.h"
#include "press/drv.h"

/* X-macro: code, severity (0 info, 1 warning, 2 error), short name. Codes are stable (they go to
 * clients in Alarm.code and RuntimeStatus.active_alarms). */
#define SUP_ALARMS(X)                                                                              \
    X(SUP_NONE, 0, 0, "none")                                                                      \
    X(SUP_FE_RAM, 1, 2, "ram following error")                                                     \
    X(SUP_FE_MOTOR, 2, 2, "motor following error")                                                 \
    X(SUP_TORQUE_SAT, 3, 2, "motor torque saturated")                                              \
    X(SUP_TONNAGE, 4, 2, "tonnage envelope exceeded")                                              \
    X(SUP_OVERSPEED, 5, 2, "crank overspeed")                                                      \
    X(SUP_WATCHDOG, 6, 2, "drive feedback missing (watchdog)")                                     \
    X(SUP_DRIVE_FAULT, 7, 2, "drive fault")                                                        \
    X(SUP_ESTOP, 8, 2, "emergency stop")                                                           \
    X(SUP_NO_DRIVE, 9, 2, "no process data from the drive")                                        \
    X(SUP_FRAME_LOST, 10, 1, "drive feedback late or missing")                                     \
    X(SUP_HOMING_FAILED, 11, 2, "homing failed")                                                   \
    X(SUP_DRIVE_LOST_POWER, 12, 2, "drive left Operation enabled")                                 \
    X(SUP_PROFILE_QUEUED, 13, 0, "profile queued for the next TDC")                                \
    X(SUP_PROFILE_ACTIVE, 14, 0, "profile active")                                                \
    X(SUP_DIE_PROTECTION, 15, 2, "die protection: force outside the learned envelope")

#define SUP_ALARM_ENUM(code, num, sev, name) code = num,
typedef enum sup_alarm { SUP_ALARMS(SUP_ALARM_ENUM) SUP_ALARM_COUNT } sup_alarm_t;
#undef SUP_ALARM_ENUM

const char *sup_alarm_name(sup_alarm_t a);
int sup_alarm_severity(sup_alarm_t a); /* 0 info, 1 warning, 2 error */

/* Cycles in a row with the torque at its limit before it is a trip. */
#define SUP_TORQUE_SAT_CYCLES 5
/* Fraction of the drive's torque limit that counts as saturated. */
#define SUP_TORQUE_SAT_RATIO 0.98
/* Near BDC F = Q / (ds/dtheta) amplifies every error of the crank torque Q without bound. The
 * estimate is made only where a motor-torque error of SUP_FORCE_TORQUE_ERR_RATIO of the drive's
 * torque limit (the friction and efficiency the model gets wrong, the drive's torque filter and
 * per-mille resolution) reads as at most SUP_FORCE_ERR_RATIO of the nominal force; below that
 * |ds/dtheta| (sup_limits_t.force_ds_min_m, never below SUP_FORCE_DS_MIN) it keeps its last
 * value. Reference press: 1 % of 400 Nm is 192 Nm at the crank, 5 % of 490 kN is 24.5 kN, so
 * 7.8e-3 m/rad: the last 0.27 mm of ram travel above BDC (the old fixed 1e-3 m/rad, 0.6 deg,
 * read one per-mille count of torque, 0.06 Nm, as 3 kN there). */
#define SUP_FORCE_TORQUE_ERR_RATIO 0.01
#define SUP_FORCE_ERR_RATIO        0.05
#define SUP_FORCE_DS_MIN           1e-3
/* The force is estimated (and the tonnage envelope watched) in the lower part of the stroke
 * only, below this fraction of it: that is where work is done, and towards TDC ds/dtheta falls
 * so that a torque disturbance of a few Nm would read as hundreds of kN. */
#define SUP_FORCE_HEIGHT_FRACTION 0.5

typedef struct sup_limits {
    double fe_ram_m;        /* ram following error window */
    double fe_motor_rad;    /* motor following error window */
    double torque_limit_Nm; /* drive's torque limit */
    double overspeed_rad_s; /* crank speed */
    double tonnage_ratio;   /* envelope = min(ratio x capacity(h), nominal force) */
    double tonnage_flat_N;  /* 0, or a profile's flat limit (taken when lower) */
    double force_ds_min_m;  /* |ds/dtheta| below which the force is not estimated (m/rad) */
    unsigned watchdog_cycles;
} sup_limits_t;

/* One cycle's measurements. */
typedef struct sup_input {
    int motion;               /* the master commands the motion (following errors apply) */
    double fe_ram_m;          /* ram command minus linear encoder */
    double fe_motor_rad;      /* drive's following error actual */
    double torque_Nm;         /* drive's torque actual */
    int internal_limit;       /* statusword bit 11 */
    double crank_speed_rad_s; /* actual */
    double height_m;          /* ram linear encoder */
    double force_N;           /* force estimate (sup_force_estimate) */
    int force_valid;
} sup_input_t;

typedef struct sup_trip {
    sup_alarm_t alarm;
    double value, limit, height_m;
    double limit_lo; /* a band's lower edge (SUP_DIE_PROTECTION: limit is its upper edge) */
} sup_trip_t;

typedef struct sup {
    const cfg_press_t *cfg;
    sup_limits_t lim;
    unsigned missed_in_row;
    unsigned sat_in_row;
    double force_last_N;
    drv_prep_t train; /* cfg->train's constants for the force estimate */
} sup_t;

/* Limits from the press config ([runtime], [drive]). */
void sup_init(sup_t *s, const cfg_press_t *cfg);

/* The tonnage envelope at ram height h: min(ratio x cfg_capacity_N(h), nominal force, flat). */
double sup_tonnage_limit(const sup_t *s, double height_m);

/* Ram force from the drive's torque: the crank torque the motor delivers (drv_crank_torque)
 * minus what the motion needs without force (Eq. 7 with F = 0), over ds/dtheta. theta is the
 * actual crank angle, w and al the commanded crank speed and acceleration (smooth: the caller
 * must only ask while the drive follows the command, see rt.c). Returns 0 and the last estimate
 * in *F when |ds/dtheta| < lim.force_ds_min_m, 0 and *F = 0 above SUP_FORCE_HEIGHT_FRACTION of
 * the stroke, else 1. */
int sup_force_estimate(sup_t *s, double theta, double w, double al, double motor_torque_Nm,
                       double *force_N);

/* Working counter and watchdog: counts cycles without fresh feedback in a row. Returns 1 with
 * SUP_WATCHDOG in *trip when watchdog_cycles are reached, else 0 (a single miss is tolerated). */
int sup_watchdog(sup_t *s, int fresh, double height_m, sup_trip_t *trip);

/* Checks one cycle's fresh feedback. Returns 1 and fills *trip on a trip (the first found in the
 * order: overspeed, tonnage, torque saturation, ram and motor following error), else 0. */
int sup_check(sup_t *s, const sup_input_t *in, sup_trip_t *trip);

/* "ram following error 0.612 mm exceeds the window 0.500 mm at ram height 12.300 mm". */
size_t sup_format(char *buf, size_t n, sup_alarm_t a, double value, double limit, double height_m);
/* The same for an alarm with a band [limit_lo, limit] (SUP_DIE_PROTECTION): "die protection:
 * force outside the learned envelope: 231.4 kN outside the band 98.2 .. 131.6 kN at ram height
 * 30.000 mm"; any other alarm as sup_format. */
size_t sup_format_band(char *buf, size_t n, sup_alarm_t a, double value, double limit_lo,
                       double limit, double height_m);

#endif
