#include "press/drv.h"

#include <math.h>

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

double drv_crank_torque(const drv_train_t *t, double w_crank, double al_crank, double tau_motor)
{
    double n = drv_ratio_total(t);
    double w = w_crank * n, al = al_crank * n;
    double tau = tau_motor - t->motor.rotor_inertia_kgm2 * al - t->motor.viscous_Nms_rad * w;
    for (int k = 0; k < t->n_stages; k++) {
        const drv_stage_t *s = &t->stage[k];
        tau -= s->inertia_kgm2 * al;
        /* tau is what the stage's input shaft passes on; power flows to the load when it pushes
         * the way the shaft turns. */
        tau =
            motoring(tau, w, al) ? tau * s->ratio * s->efficiency : tau * s->ratio / s->efficiency;
        w /= s->ratio;
        al /= s->ratio;
    }
    return tau;
}

double drv_motor_rpm(const drv_train_t *t, double w_crank)
{
    return w_crank * drv_ratio_total(t) * DRV_RPM_PER_RAD_S;
}

double drv_crank_speed(const drv_train_t *t, double motor_rpm)
{
    return motor_rpm / DRV_RPM_PER_RAD_S / drv_ratio_total(t);
}
