/* drvcheck: the drive checks shared by profile validation and sizing (see drvcheck.h). */
#include "press/drvcheck.h"

#include <math.h>
#include <string.h>

/* Exceedances smaller than this fraction of the limit are rounding, not a violation. */
#define DRVCHK_TOL 1e-9

double drvchk_bus_power(const drv_motor_t *m, double tau_Nm, double w_rad_s)
{
    double I = m->torque_constant_Nm_A > 0.0 ? tau_Nm / m->torque_constant_Nm_A : 0.0;
    return tau_Nm * w_rad_s + 3.0 * m->resistance_ohm * I * I;
}

void drvchk_energy_fn(size_t n, double dt_s, double (*P_at)(const void *ctx, size_t k),
                      const void *ctx, drvchk_energy_t *out)
{
    memset(out, 0, sizeof *out);
    if (n == 0)
        return;
    double sum = 0.0;
    for (size_t k = 0; k < n; k++) {
        double P = P_at(ctx, k);
        sum += P;
        if (P > 0.0)
            out->drawn_J += P * dt_s;
        else
            out->returned_J -= P * dt_s;
        out->regen_power_peak_W = fmax(out->regen_power_peak_W, -P);
        out->bus_power_peak_W = fmax(out->bus_power_peak_W, P);
    }
    out->mean_power_W = sum / (double)n;
    double e = 0.0, lo = 0.0, hi = 0.0;
    for (size_t k = 0; k < n; k++) {
        e += (P_at(ctx, k) - out->mean_power_W) * dt_s;
        lo = fmin(lo, e);
        hi = fmax(hi, e);
    }
    out->capacitor_energy_J = hi - lo;
}

static double array_at(const void *ctx, size_t k)
{
    return ((const double *)ctx)[k];
}

void drvchk_energy(const double *P_W, size_t n, double dt_s, drvchk_energy_t *out)
{
    drvchk_energy_fn(n, dt_s, array_at, P_W, out);
}

void drvchk_init(drvchk_t *c, const cfg_press_t *cfg, double dt_s)
{
    memset(c, 0, sizeof *c);
    c->cfg = cfg;
    c->dt_s = dt_s;
    double tp = cfg->train.motor.torque_peak_Nm, tl = cfg->drive.torque_limit_Nm;
    c->torque_limit_Nm = tl > 0.0 && tl < tp ? tl : tp;
}

void drvchk_add(drvchk_t *c, double t_s, double w, double tau)
{
    const drv_motor_t *m = &c->cfg->train.motor;
    c->n++;
    c->sum_tq2 += tau * tau;
    if (fabs(tau) > c->torque_peak_Nm) {
        c->torque_peak_Nm = fabs(tau);
        c->torque_peak_t_s = t_s;
    }
    double pm = tau * w;
    if (pm > c->motoring_power_peak_W) {
        c->motoring_power_peak_W = pm;
        c->motoring_power_t_s = t_s;
    }
    double pb = drvchk_bus_power(m, tau, w);
    if (-pb > c->regen_power_peak_W) {
        c->regen_power_peak_W = -pb;
        c->regen_power_t_s = t_s;
    }
    if (pb > 0.0)
        c->drawn_J += pb * c->dt_s;
    else
        c->returned_J -= pb * c->dt_s;
    /* Envelope: motoring when the torque drives with the speed. The torque limit itself is the
     * peak-torque check's; this one is about the voltage limit (none without electrical data). */
    int motoring = tau * w >= 0.0;
    double mot = 0.0, gen = 0.0;
    drv_voltage_torque(m, c->cfg->drive.dc_bus_V, w, &mot, &gen);
    double volt = motoring ? mot : gen;
    double avail = volt;
    double ratio = volt > 0.0 ? fabs(tau) / volt : (tau != 0.0 ? INFINITY : 0.0);
    if (ratio > c->env_ratio) {
        c->env_ratio = ratio;
        c->env_t_s = t_s;
        c->env_speed_rpm = fabs(w) * DRV_RPM_PER_RAD_S;
        c->env_torque_Nm = fabs(tau);
        c->env_available_Nm = avail;
        c->env_motoring = motoring;
    }
}

int drvchk_finish(drvchk_t *c)
{
    const drv_motor_t *m = &c->cfg->train.motor;
    c->torque_rms_Nm = c->n > 0 ? sqrt(c->sum_tq2 / (double)c->n) : 0.0;
    c->torque_ok = c->torque_peak_Nm <= c->torque_limit_Nm * (1.0 + DRVCHK_TOL);
    c->rms_ok = c->torque_rms_Nm <= m->torque_rms_limit_Nm * (1.0 + DRVCHK_TOL);
    c->envelope_ok = c->env_ratio <= 1.0 + DRVCHK_TOL;
    c->motoring_ok = c->motoring_power_peak_W < m->power_rated_W;
    c->regen_ok = !(c->cfg->drive.braking_power_W > 0.0) ||
                  c->regen_power_peak_W <= c->cfg->drive.braking_power_W;
    return !c->torque_ok + !c->rms_ok + !c->envelope_ok + !c->motoring_ok + !c->regen_ok;
}

int drvchk_explain(const drvchk_t *c, const char *src, diag_t *diag)
{
    const drv_motor_t *m = &c->cfg->train.motor;
    int n = 0;
    if (!c->envelope_ok) {
        diag_add(diag,
                 "%s: drive: at %.0f rpm (%.3f s) the motion needs %.1f Nm %s, the voltage-limited "
                 "envelope gives %.1f Nm there (DC bus %.0f V; torque limit %.0f Nm)",
                 src, c->env_speed_rpm, c->env_t_s, c->env_torque_Nm,
                 c->env_motoring ? "motoring" : "braking", c->env_available_Nm,
                 c->cfg->drive.dc_bus_V, c->torque_limit_Nm);
        n++;
    }
    if (!c->motoring_ok) {
        diag_add(diag,
                 "%s: drive: motoring peak power %.2f kW at %.3f s (Eq. 9, tau w) is not below the "
                 "motor's rated %.2f kW (Eq. 10)",
                 src, c->motoring_power_peak_W * 1e-3, c->motoring_power_t_s,
                 m->power_rated_W * 1e-3);
        n++;
    }
    if (!c->regen_ok) {
        diag_add(diag,
                 "%s: drive: regenerating peak power %.2f kW at %.3f s exceeds the drive's "
                 "braking capability %.2f kW ([drive] braking_power_W)",
                 src, c->regen_power_peak_W * 1e-3, c->regen_power_t_s,
                 c->cfg->drive.braking_power_W * 1e-3);
        n++;
    }
    return n;
}
