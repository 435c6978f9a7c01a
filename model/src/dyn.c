#include "press/dyn.h"

#include <math.h>

#include "kin__angle.h"

/* The per-angle quantities every term needs, computed once: one sin/cos pair, one square root. */
typedef struct geo {
    kin__angle_t a; /* sin, cos, q */
    double c, dc;   /* c = dbeta/dtheta (Eq. 25), dc = dc/dtheta */
} geo_t;

static inline geo_t geo(const dyn_params_t *p, double theta)
{
    geo_t g;
    double r = p->kin.r_m, l = p->kin.l_m;
    g.a = kin__angle(&p->kin, theta);
    g.c = r * g.a.cs / g.a.q;
    /* c = r cos/q, q' = -r^2 sin cos / q: c' = -r sin/q + r cos r^2 sin cos / q^3
     *    = -r sin (q^2 - r^2 cos^2) / q^3 = -r sin (l^2 - r^2) / q^3. */
    g.dc = -r * g.a.sn * (l * l - r * r) / (g.a.q * g.a.q * g.a.q);
    return g;
}

static inline double inertia(const dyn_params_t *p, const geo_t *g)
{
    double r = p->kin.r_m, l = p->kin.l_m, sn = g->a.sn, cs = g->a.cs;
    double k2 = (l - p->l1_m) / l; /* (l - l')/l */
    double k1 = p->l1_m / l;       /* l'/l */
    double a2 = 1.0 + k1 * g->c, a3 = 1.0 + g->c;
    return p->I1_kgm2 + p->m1_kg * p->r1_m * p->r1_m + p->I2_kgm2 * g->c * g->c +
           p->m2_kg * r * r * (k2 * k2 * cs * cs + sn * sn * a2 * a2) +
           p->m3_kg * r * r * sn * sn * a3 * a3;
}

static inline double inertia_deriv(const dyn_params_t *p, const geo_t *g)
{
    double r = p->kin.r_m, l = p->kin.l_m, sn = g->a.sn, cs = g->a.cs;
    double k2 = (l - p->l1_m) / l;
    double k1 = p->l1_m / l;
    double a2 = 1.0 + k1 * g->c, a3 = 1.0 + g->c;
    double s2c = 2.0 * sn * cs; /* d(sin^2)/dtheta = -d(cos^2)/dtheta */
    return 2.0 * p->I2_kgm2 * g->c * g->dc +
           p->m2_kg * r * r * (-k2 * k2 * s2c + s2c * a2 * a2 + sn * sn * 2.0 * a2 * k1 * g->dc) +
           p->m3_kg * r * r * (s2c * a3 * a3 + sn * sn * 2.0 * a3 * g->dc);
}

static inline double gravity(const dyn_params_t *p, const geo_t *g)
{
    double r = p->kin.r_m, l = p->kin.l_m;
    return p->g_m_s2 * r * g->a.sn *
           (p->m1_kg * p->r1_m / r + p->m2_kg * (1.0 + p->l1_m / l * g->c) +
            p->m3_kg * (1.0 + g->c));
}

static double potential(const dyn_params_t *p, const geo_t *g)
{
    double r = p->kin.r_m, l = p->kin.l_m, cs = g->a.cs;
    /* l cos(beta) = q, l' cos(beta) = (l'/l) q. */
    return -p->g_m_s2 * (p->m1_kg * p->r1_m * cs + p->m2_kg * (r * cs + p->l1_m / l * g->a.q) +
                         p->m3_kg * (r * cs + g->a.q));
}

/* One term at one angle (the public single-term functions). */
static double term_at(const dyn_params_t *p, double theta,
                      double (*term)(const dyn_params_t *, const geo_t *))
{
    geo_t g = geo(p, theta);
    return term(p, &g);
}

double dyn_inertia(const dyn_params_t *p, double theta)
{
    return term_at(p, theta, inertia);
}

double dyn_inertia_deriv(const dyn_params_t *p, double theta)
{
    return term_at(p, theta, inertia_deriv);
}

double dyn_gravity(const dyn_params_t *p, double theta)
{
    return term_at(p, theta, gravity);
}

double dyn_potential(const dyn_params_t *p, double theta)
{
    return term_at(p, theta, potential);
}

void dyn_terms(const dyn_params_t *p, double theta, dyn_terms_t *t)
{
    /* All into locals first: stores through t could alias p, which would keep the compiler from
     * sharing the common subexpressions of the inlined terms. */
    geo_t g = geo(p, theta);
    double s = kin__s(&p->kin, &g.a), ds = kin__ds(&p->kin, &g.a);
    double M = inertia(p, &g), dM = inertia_deriv(p, &g), G = gravity(p, &g);
    t->s_m = s;
    t->ds_m_rad = ds;
    t->M_kgm2 = M;
    t->dM_kgm2_rad = dM;
    t->G_Nm = G;
}

double dyn_force_torque(const dyn_params_t *p, double theta, double force_N)
{
    return force_N * kin_ds(&p->kin, theta);
}

double dyn_inverse_terms(const dyn_terms_t *t, double w, double al, double force_N)
{
    return t->M_kgm2 * al + 0.5 * t->dM_kgm2_rad * w * w + t->G_Nm - force_N * t->ds_m_rad;
}

double dyn_inverse(const dyn_params_t *p, double theta, double w, double al, double force_N)
{
    dyn_terms_t t;
    dyn_terms(p, theta, &t);
    return dyn_inverse_terms(&t, w, al, force_N);
}

double dyn_forward(const dyn_params_t *p, double theta, double w, double tau_Nm, double force_N)
{
    dyn_terms_t t;
    dyn_terms(p, theta, &t);
    return (tau_Nm + force_N * t.ds_m_rad - 0.5 * t.dM_kgm2_rad * w * w - t.G_Nm) / t.M_kgm2;
}

double dyn_energy(const dyn_params_t *p, double theta, double w)
{
    geo_t g = geo(p, theta);
    return 0.5 * inertia(p, &g) * w * w + potential(p, &g);
}

double dyn_isys_eq8(const dyn_params_t *p)
{
    double r = p->kin.r_m, l = p->kin.l_m;
    return p->I1_kgm2 + p->m1_kg * p->r1_m * p->r1_m +
           ((l - p->l1_m) / l * p->m2_kg + p->l1_m / (2.0 * l) * p->m2_kg + 0.5 * p->m3_kg) * r * r;
}
