#include "press/drv.h"

#include <math.h>
#include <stddef.h>

double drv_ratio_range(const drv_train_t *t, int from, int to)
{
    double n = 1.0;
    for (int i = from; i < to && i < t->n_stages; i++)
        n *= t->stage[i].ratio;
    return n;
}

double drv_efficiency_range(const drv_train_t *t, int from, int to)
{
    double e = 1.0;
    for (int i = from; i < to && i < t->n_stages; i++)
        e *= t->stage[i].efficiency;
    return e;
}

double drv_ratio_total(const drv_train_t *t)
{
    return drv_ratio_range(t, 0, t->n_stages);
}

double drv_efficiency_total(const drv_train_t *t)
{
    return drv_efficiency_range(t, 0, t->n_stages);
}

double drv_reflect_inertia(double J_kgm2, double n, double eta)
{
    return J_kgm2 / (n * n * eta);
}

double drv_gear_inertia_at_motor(const drv_train_t *t)
{
    double J = 0.0;
    for (int k = 0; k < t->n_stages; k++) {
        double n = drv_ratio_range(t, 0, k);
        J += t->stage[k].inertia_kgm2 / (n * n);
    }
    return J;
}

/* Direction of power flow at a stage: motoring when the torque the load side asks for and the
 * shaft's motion have the same sign. */
static int motoring(double tau, double w, double al)
{
    double pw = tau * w;
    if (pw != 0.0)
        return pw > 0.0;
    double pa = tau * al;
    return pa >= 0.0;
}

double drv_motor_torque(const drv_train_t *t, double w_crank, double al_crank, double tau_crank)
{
    double tau = tau_crank;
    double w = w_crank, al = al_crank;
    for (int k = t->n_stages - 1; k >= 0; k--) {
        const drv_stage_t *s = &t->stage[k];
        w *= s->ratio;
        al *= s->ratio;
        double out = motoring(tau, w, al) ? tau / (s->ratio * s->efficiency)
                                          : tau * s->efficiency / s->ratio;
        tau = out + s->inertia_kgm2 * al;
    }
    return tau + t->motor.rotor_inertia_kgm2 * al + t->motor.viscous_Nms_rad * w;
}

void drv_prep_init(drv_prep_t *d, const drv_train_t *t)
{
    d->n_stages = t->n_stages;
    d->ratio = drv_ratio_total(t);
    d->rotor_kgm2 = t->motor.rotor_inertia_kgm2;
    d->viscous_Nms = t->motor.viscous_Nms_rad;
    double n = d->ratio;
    for (int k = 0; k < t->n_stages; k++) {
        const drv_stage_t *s = &t->stage[k];
        d->inertia_kgm2[k] = s->inertia_kgm2;
        d->speed_ratio[k] = n;
        d->motoring[k] = s->ratio * s->efficiency;
        d->generating[k] = s->ratio / s->efficiency;
        n /= s->ratio;
    }
}

/* Relative rounding band around a stage torque's sign change: the torque at another
 * acceleration of the branch differs from its value extrapolated along the branch by a few
 * rounding errors of the magnitudes it is added up from (~1e-15 of them). */
#define BRANCH_ROUNDING_BAND 1e-12

/* Narrows [*lo, *hi] to the accelerations al + x over which tau - dtau x keeps the sign of tau by
 * more than BRANCH_ROUNDING_BAND (size + |dtau x|); empties it when tau is within the band. */
static void branch_narrow(double tau, double dtau, double size, double al, double *lo, double *hi)
{
    double margin = fabs(tau) - BRANCH_ROUNDING_BAND * size;
    if (!(margin > 0.0)) {
        *lo = INFINITY;
        *hi = -INFINITY;
        return;
    }
    if (dtau == 0.0)
        return;
    double reach = margin / (fabs(dtau) * (1.0 + BRANCH_ROUNDING_BAND));
    if ((tau > 0.0) == (dtau > 0.0)) { /* a larger al drives tau towards zero */
        if (al + reach < *hi)
            *hi = al + reach;
    } else if (al - reach > *lo) {
        *lo = al - reach;
    }
}

double drv_prep_crank_torque(const drv_prep_t *d, double w_crank, double al_crank, double tau_motor,
                             drv_branch_t *b)
{
    double w = w_crank * d->ratio, al = al_crank * d->ratio;
    double tau = tau_motor - d->rotor_kgm2 * al - d->viscous_Nms * w;
    /* Along with tau: its slope in al_crank and the size of what it is added up from. */
    double dtau = d->rotor_kgm2 * d->ratio;
    double size = fabs(tau_motor) + fabs(d->viscous_Nms * w) + dtau * fabs(al_crank);
    double lo = -INFINITY, hi = INFINITY;
    if (w_crank == 0.0)
        lo = INFINITY, hi = -INFINITY;
    for (int k = 0; k < d->n_stages; k++) {
        double nk = d->speed_ratio[k], J = d->inertia_kgm2[k];
        w = w_crank * nk;
        al = al_crank * nk;
        tau -= J * al;
        if (b != NULL) {
            dtau += J * nk;
            size += J * fabs(al);
            branch_narrow(tau, dtau, size, al_crank, &lo, &hi);
        }
        /* tau is what the stage's input shaft passes on; power flows to the load when it pushes
         * the way the shaft turns. */
        double f = motoring(tau, w, al) ? d->motoring[k] : d->generating[k];
        tau *= f;
        dtau *= f;
        size *= f;
    }
    if (b == NULL)
        return tau;
    b->inertia_kgm2 = dtau;
    b->al_lo_rad_s2 = lo;
    b->al_hi_rad_s2 = hi;
    return tau;
}

double drv_crank_torque(const drv_train_t *t, double w_crank, double al_crank, double tau_motor)
{
    drv_prep_t d;
    drv_prep_init(&d, t);
    return drv_prep_crank_torque(&d, w_crank, al_crank, tau_motor, NULL);
}

double drv_motor_rpm(const drv_train_t *t, double w_crank)
{
    return w_crank * drv_ratio_total(t) * DRV_RPM_PER_RAD_S;
}

double drv_crank_speed(const drv_train_t *t, double motor_rpm)
{
    return motor_rpm / DRV_RPM_PER_RAD_S / drv_ratio_total(t);
}

double drv_stiffness_at_crank(const drv_train_t *t, double k_extra_Nm_rad)
{
    double c = k_extra_Nm_rad > 0.0 ? 1.0 / k_extra_Nm_rad : 0.0; /* compliance, rad/Nm */
    for (int k = 0; k < t->n_stages; k++) {
        double r = drv_ratio_range(t, k + 1, t->n_stages), kk = t->stage[k].stiffness_Nm_rad;
        if (kk > 0.0)
            c += 1.0 / (kk * r * r);
    }
    return c > 0.0 ? 1.0 / c : 0.0;
}

double drv_backlash_at_crank(const drv_train_t *t, double b_extra_rad)
{
    double b = b_extra_rad;
    for (int k = 0; k < t->n_stages; k++)
        b += t->stage[k].backlash_rad / drv_ratio_range(t, k + 1, t->n_stages);
    return b;
}

/* The largest I >= 0 with (E + sg R I)^2 + (X I)^2 <= U^2: the root of
 * (R^2 + X^2) I^2 + 2 sg E R I + E^2 - U^2 = 0. */
static double current_limit(double E, double R, double X, double U, double sg)
{
    double a = R * R + X * X, b = 2.0 * sg * E * R, c = E * E - U * U;
    if (!(a > 0.0))
        return E < U ? INFINITY : 0.0;
    double disc = b * b - 4.0 * a * c;
    if (disc < 0.0)
        return 0.0;
    double I = (-b + sqrt(disc)) / (2.0 * a);
    return I > 0.0 ? I : 0.0;
}

void drv_voltage_torque(const drv_motor_t *m, double u_dc_V, double w_motor_rad_s,
                        double *motoring_Nm, double *generating_Nm)
{
    if (!(m->back_emf_V_s_rad > 0.0) || !(u_dc_V > 0.0) || !(m->torque_constant_Nm_A > 0.0)) {
        *motoring_Nm = *generating_Nm = INFINITY;
        return;
    }
    double w = fabs(w_motor_rad_s), U = u_dc_V / sqrt(6.0);
    double E = m->back_emf_V_s_rad * w, X = m->pole_pairs * w * m->inductance_H;
    *motoring_Nm = m->torque_constant_Nm_A * current_limit(E, m->resistance_ohm, X, U, 1.0);
    *generating_Nm = m->torque_constant_Nm_A * current_limit(E, m->resistance_ohm, X, U, -1.0);
}

double drv_torque_available(const drv_motor_t *m, double torque_limit_Nm, double u_dc_V,
                            double w_motor_rad_s, int motoring)
{
    double mot = 0.0, gen = 0.0;
    drv_voltage_torque(m, u_dc_V, w_motor_rad_s, &mot, &gen);
    if (isfinite(mot)) {
        double v = motoring ? mot : gen;
        return v < torque_limit_Nm ? v : torque_limit_Nm;
    }
    double rpm = fabs(w_motor_rad_s) * DRV_RPM_PER_RAD_S;
    if (!motoring || rpm <= m->speed_rated_rpm || !(m->speed_rated_rpm > 0.0))
        return torque_limit_Nm;
    return torque_limit_Nm * m->speed_rated_rpm / (rpm < m->speed_max_rpm ? rpm : m->speed_max_rpm);
}
