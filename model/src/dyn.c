#include "press/dyn.h"

#include <math.h>

/* The per-angle quantities every term needs, computed once. */
typedef struct geo {
    double sn, cs, q, c, dc; /* dc = dc/dtheta */
} geo_t;

static geo_t geo(const dyn_params_t *p, double theta)
{
    geo_t g;
    double r = p->kin.r_m, l = p->kin.l_m;
    g.sn = sin(theta);
    g.cs = cos(theta);
    g.q = sqrt(l * l - r * r * g.sn * g.sn);
    g.c = r * g.cs / g.q;
    /* c = r cos/q, q' = -r^2 sin cos / q: c' = -r sin/q + r cos r^2 sin cos / q^3
     *    = -r sin (q^2 - r^2 cos^2) / q^3 = -r sin (l^2 - r^2) / q^3. */
    g.dc = -r * g.sn * (l * l - r * r) / (g.q * g.q * g.q);
    return g;
}

double dyn_inertia(const dyn_params_t *p, double theta)
{
    geo_t g = geo(p, theta);
    double r = p->kin.r_m, l = p->kin.l_m;
    double k2 = (l - p->l1_m) / l; /* (l - l')/l */
    double k1 = p->l1_m / l;       /* l'/l */
    double a2 = 1.0 + k1 * g.c, a3 = 1.0 + g.c;
    return p->I1_kgm2 + p->m1_kg * p->r1_m * p->r1_m + p->I2_kgm2 * g.c * g.c +
           p->m2_kg * r * r * (k2 * k2 * g.cs * g.cs + g.sn * g.sn * a2 * a2) +
           p->m3_kg * r * r * g.sn * g.sn * a3 * a3;
}

double dyn_inertia_deriv(const dyn_params_t *p, double theta)
{
    geo_t g = geo(p, theta);
    double r = p->kin.r_m, l = p->kin.l_m;
    double k2 = (l - p->l1_m) / l;
    double k1 = p->l1_m / l;
    double a2 = 1.0 + k1 * g.c, a3 = 1.0 + g.c;
    double s2c = 2.0 * g.sn * g.cs; /* d(sin^2)/dtheta = -d(cos^2)/dtheta */
    return 2.0 * p->I2_kgm2 * g.c * g.dc +
           p->m2_kg * r * r *
               (-k2 * k2 * s2c + s2c * a2 * a2 + g.sn * g.sn * 2.0 * a2 * k1 * g.dc) +
           p->m3_kg * r * r * (s2c * a3 * a3 + g.sn * g.sn * 2.0 * a3 * g.dc);
}

double dyn_gravity(const dyn_params_t *p, double theta)
{
    geo_t g = geo(p, theta);
    double r = p->kin.r_m, l = p->kin.l_m;
    return p->g_m_s2 * r * g.sn *
           (p->m1_kg * p->r1_m / r + p->m2_kg * (1.0 + p->l1_m / l * g.c) + p->m3_kg * (1.0 + g.c));
}

double dyn_potential(const dyn_params_t *p, double theta)
{
    geo_t g = geo(p, theta);
    double r = p->kin.r_m, l = p->kin.l_m;
    /* l cos(beta) = q, l' cos(beta) = (l'/l) q. */
    return -p->g_m_s2 * (p->m1_kg * p->r1_m * g.cs + p->m2_kg * (r * g.cs + p->l1_m / l * g.q) +
                         p->m3_kg * (r * g.cs + g.q));
}

double dyn_force_torque(const dyn_params_t *p, double theta, double force_N)
{
    return force_N * kin_ds(&p->kin, theta);
}

double dyn_inverse(const dyn_params_t *p, double theta, double w, double al, double force_N)
{
    return dyn_inertia(p, theta) * al + 0.5 * dyn_inertia_deriv(p, theta) * w * w +
           dyn_gravity(p, theta) - dyn_force_torque(p, theta, force_N);
}

double dyn_forward(const dyn_params_t *p, double theta, double w, double tau_Nm, double force_N)
{
    return (tau_Nm + dyn_force_torque(p, theta, force_N) -
            0.5 * dyn_inertia_deriv(p, theta) * w * w - dyn_gravity(p, theta)) /
           dyn_inertia(p, theta);
}

double dyn_energy(const dyn_params_t *p, double theta, double w)
{
    return 0.5 * dyn_inertia(p, theta) * w * w + dyn_potential(p, theta);
}

double dyn_isys_eq8(const dyn_params_t *p)
{
    double r = p->kin.r_m, l = p->kin.l_m;
    return p->I1_kgm2 + p->m1_kg * p->r1_m * p->r1_m +
           ((l - p->l1_m) / l * p->m2_kg + p->l1_m / (2.0 * l) * p->m2_kg + 0.5 * p->m3_kg) * r * r;
}
