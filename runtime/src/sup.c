#include "runtime/sup.h"

#include <math.h>
#include <stdio.h>

#include "press/drv.h"
#include "press/dyn.h"
#include "press/kin.h"

const char *sup_alarm_name(sup_alarm_t a)
{
#define SUP_ALARM_NAME(code, num, sev, name) [num] = name,
    static const char *names[SUP_ALARM_COUNT] = {SUP_ALARMS(SUP_ALARM_NAME)};
#undef SUP_ALARM_NAME
    return (unsigned)a < SUP_ALARM_COUNT && names[a] ? names[a] : "unknown alarm";
}

int sup_alarm_severity(sup_alarm_t a)
{
#define SUP_ALARM_SEV(code, num, sev, name) [num] = sev,
    static const int sev[SUP_ALARM_COUNT] = {SUP_ALARMS(SUP_ALARM_SEV)};
#undef SUP_ALARM_SEV
    return (unsigned)a < SUP_ALARM_COUNT ? sev[a] : 2;
}

void sup_init(sup_t *s, const cfg_press_t *cfg)
{
    s->cfg = cfg;
    s->lim.fe_ram_m = cfg->runtime.fe_window_ram_m;
    s->lim.fe_motor_rad = cfg->runtime.fe_window_motor_rad;
    s->lim.torque_limit_Nm = cfg->drive.torque_limit_Nm;
    s->lim.overspeed_rad_s = cfg->runtime.overspeed_ratio * cfg_crank_speed_max(cfg);
    s->lim.tonnage_ratio = cfg->runtime.tonnage_limit_ratio;
    s->lim.tonnage_flat_N = 0.0;
    s->lim.watchdog_cycles = (unsigned)cfg->runtime.watchdog_cycles;
    /* The crank torque of a motor-torque error (drv_crank_torque is affine in the motor torque
     * at a given speed and acceleration) over the force error allowed. */
    double dq = fabs(drv_crank_torque(&cfg->train, 0.0, 0.0,
                                      SUP_FORCE_TORQUE_ERR_RATIO * cfg->drive.torque_limit_Nm) -
                     drv_crank_torque(&cfg->train, 0.0, 0.0, 0.0));
    double ds_min =
        cfg->nominal_force_N > 0 ? dq / (SUP_FORCE_ERR_RATIO * cfg->nominal_force_N) : 0;
    s->lim.force_ds_min_m = ds_min > SUP_FORCE_DS_MIN ? ds_min : SUP_FORCE_DS_MIN;
    s->missed_in_row = 0;
    s->sat_in_row = 0;
    s->force_last_N = 0.0;
    drv_prep_init(&s->train, &cfg->train);
}

double sup_tonnage_limit(const sup_t *s, double height_m)
{
    double lim = s->lim.tonnage_ratio * cfg_capacity_N(s->cfg, height_m);
    if (s->cfg->nominal_force_N > 0 && lim > s->cfg->nominal_force_N)
        lim = s->cfg->nominal_force_N;
    if (s->lim.tonnage_flat_N > 0 && lim > s->lim.tonnage_flat_N)
        lim = s->lim.tonnage_flat_N;
    return lim;
}

int sup_force_estimate(sup_t *s, double theta, double w, double al, double motor_torque_Nm,
                       double *force_N)
{
    const cfg_press_t *c = s->cfg;
    dyn_terms_t t; /* s, ds/dtheta and Eq. (7)'s terms from one evaluation of the geometry */
    dyn_terms(&c->mech, theta, &t);
    double ds = t.ds_m_rad;
    if (t.s_m > SUP_FORCE_HEIGHT_FRACTION * cfg_stroke_m(c)) {
        s->force_last_N = 0.0;
        *force_N = 0.0;
        return 0;
    }
    if (fabs(ds) < s->lim.force_ds_min_m) {
        *force_N = s->force_last_N;
        return 0;
    }
    /* Eq. (7): tau = M al + M'/2 w^2 + G - F ds/dtheta, so F = (tau(F = 0) - tau) / ds. */
    double tau_crank = drv_prep_crank_torque(&s->train, w, al, motor_torque_Nm, NULL);
    double tau_free = dyn_inverse_terms(&t, w, al, 0.0);
    s->force_last_N = (tau_free - tau_crank) / ds;
    *force_N = s->force_last_N;
    return 1;
}

static int trip_set(sup_trip_t *t, sup_alarm_t a, double v, double lim, double h)
{
    t->alarm = a;
    t->value = v;
    t->limit = lim;
    t->height_m = h;
    return 1;
}

int sup_watchdog(sup_t *s, int fresh, double height_m, sup_trip_t *trip)
{
    trip->alarm = SUP_NONE;
    if (fresh) {
        s->missed_in_row = 0;
        return 0;
    }
    s->missed_in_row++;
    if (s->missed_in_row >= s->lim.watchdog_cycles)
        return trip_set(trip, SUP_WATCHDOG, (double)s->missed_in_row,
                        (double)s->lim.watchdog_cycles, height_m);
    return 0;
}

int sup_check(sup_t *s, const sup_input_t *in, sup_trip_t *trip)
{
    trip->alarm = SUP_NONE;
    double h = in->height_m;
    if (fabs(in->crank_speed_rad_s) > s->lim.overspeed_rad_s)
        return trip_set(trip, SUP_OVERSPEED, fabs(in->crank_speed_rad_s), s->lim.overspeed_rad_s,
                        h);
    if (in->force_valid) {
        double lim = sup_tonnage_limit(s, h);
        if (in->force_N > lim)
            return trip_set(trip, SUP_TONNAGE, in->force_N, lim, h);
    }
    if (!in->motion) {
        s->sat_in_row = 0;
        return 0;
    }
    double sat = SUP_TORQUE_SAT_RATIO * s->lim.torque_limit_Nm;
    if (in->internal_limit || fabs(in->torque_Nm) >= sat)
        s->sat_in_row++;
    else
        s->sat_in_row = 0;
    if (s->sat_in_row >= SUP_TORQUE_SAT_CYCLES)
        return trip_set(trip, SUP_TORQUE_SAT, fabs(in->torque_Nm), sat, h);
    if (fabs(in->fe_ram_m) > s->lim.fe_ram_m)
        return trip_set(trip, SUP_FE_RAM, fabs(in->fe_ram_m), s->lim.fe_ram_m, h);
    if (fabs(in->fe_motor_rad) > s->lim.fe_motor_rad)
        return trip_set(trip, SUP_FE_MOTOR, fabs(in->fe_motor_rad), s->lim.fe_motor_rad, h);
    return 0;
}

size_t sup_format(char *buf, size_t n, sup_alarm_t a, double value, double limit, double height_m)
{
    double hmm = height_m * 1e3;
    int k;
    switch (a) {
    case SUP_FE_RAM:
        k = snprintf(buf, n, "%s %.4f mm exceeds the window %.4f mm at ram height %.3f mm",
                     sup_alarm_name(a), value * 1e3, limit * 1e3, hmm);
        break;
    case SUP_FE_MOTOR:
        k = snprintf(buf, n, "%s %.3f rad exceeds the window %.3f rad at ram height %.3f mm",
                     sup_alarm_name(a), value, limit, hmm);
        break;
    case SUP_TORQUE_SAT:
        /* The trip counts cycles at or above the limit or with the drive's internal-limit bit
         * (statusword bit 11) set: the torque measured last may be below the limit. */
        k = snprintf(buf, n,
                     "%s: %.1f Nm measured; at or above %.1f Nm or at the drive's internal limit "
                     "for %d cycles at ram height %.3f mm",
                     sup_alarm_name(a), value, limit, SUP_TORQUE_SAT_CYCLES, hmm);
        break;
    case SUP_TONNAGE:
        k = snprintf(buf, n, "%s: force %.1f kN above the limit %.1f kN at ram height %.3f mm",
                     sup_alarm_name(a), value * 1e-3, limit * 1e-3, hmm);
        break;
    case SUP_OVERSPEED:
        k = snprintf(buf, n, "%s: %.3f rad/s above %.3f rad/s at ram height %.3f mm",
                     sup_alarm_name(a), value, limit, hmm);
        break;
    case SUP_WATCHDOG:
    case SUP_FRAME_LOST:
        k = snprintf(buf, n, "%s: %.0f cycles in a row without fresh feedback (limit %.0f)",
                     sup_alarm_name(a), value, limit);
        break;
    case SUP_DRIVE_FAULT:
        k = snprintf(buf, n, "%s: error code 0x%04X (%s) at ram height %.3f mm", sup_alarm_name(a),
                     (unsigned)value,
                     (unsigned)value == 0x8611u   ? "following error"
                     : (unsigned)value == 0x8400u ? "overspeed"
                     : (unsigned)value == 0x2310u ? "i2t overload"
                     : (unsigned)value == 0x8130u ? "process data lost"
                                                  : "drive specific",
                     hmm);
        break;
    case SUP_NO_DRIVE:
        k = snprintf(buf, n, "%s: no feedback for %.0f cycles after power on (limit %.0f)",
                     sup_alarm_name(a), value, limit);
        break;
    case SUP_HOMING_FAILED:
        k = snprintf(buf, n,
                     "%s: ram encoder mismatch %.4f mm after the probe move (limit %.4f mm)",
                     sup_alarm_name(a), value * 1e3, limit * 1e3);
        break;
    default:
        k = snprintf(buf, n, "%s at ram height %.3f mm", sup_alarm_name(a), hmm);
        break;
    }
    return k < 0 ? 0 : (size_t)k;
}

size_t sup_format_band(char *buf, size_t n, sup_alarm_t a, double value, double limit_lo,
                       double limit, double height_m)
{
    if (a != SUP_DIE_PROTECTION)
        return sup_format(buf, n, a, value, limit, height_m);
    int k = snprintf(buf, n, "%s: %.1f kN outside the band %.1f .. %.1f kN at ram height %.3f mm",
                     sup_alarm_name(a), value * 1e-3, limit_lo * 1e-3, limit * 1e-3,
                     height_m * 1e3);
    return k < 0 ? 0 : (size_t)k;
}
