#include "press/kin.h"

#include <math.h>

#include "kin__angle.h"

const char *kin_strerror(kin_err_t e)
{
    switch (e) {
    case KIN_OK:
        return "ok";
    case KIN_E_RANGE:
        return "ram height outside [0, stroke]";
    case KIN_E_DEAD_CENTRE:
        return "ram-to-crank transform at a dead centre";
    }
    return "unknown kinematics error";
}

double kin_c(const kin_params_t *p, double theta)
{
    return p->r_m * cos(theta) / kin__rod_q(p, sin(theta));
}

double kin_s(const kin_params_t *p, double theta)
{
    kin__angle_t a = kin__angle(p, theta);
    return kin__s(p, &a);
}

/* With u = r^2 sin(theta) cos(theta) = (r^2/2) sin(2 theta) and q as above:
 *   s'   = r sin + u / q
 *   s''  = r cos + u'/q + u^2/q^3              (q' = -u/q)
 *   s''' = -r sin + u''/q + 3 u u'/q^3 + 3 u^3/q^5
 * with u' = r^2 cos(2 theta), u'' = -2 r^2 sin(2 theta). */
double kin_ds(const kin_params_t *p, double theta)
{
    kin__angle_t a = kin__angle(p, theta);
    return kin__ds(p, &a);
}

double kin_d2s(const kin_params_t *p, double theta)
{
    double sn = sin(theta), cs = cos(theta);
    double r2 = p->r_m * p->r_m;
    double q = kin__rod_q(p, sn);
    double u = r2 * sn * cs, u1 = r2 * cos(2.0 * theta);
    return p->r_m * cs + u1 / q + u * u / (q * q * q);
}

double kin_d3s(const kin_params_t *p, double theta)
{
    double sn = sin(theta), cs = cos(theta);
    double r2 = p->r_m * p->r_m;
    double q = kin__rod_q(p, sn);
    double q2 = q * q;
    double u = r2 * sn * cs, u1 = r2 * cos(2.0 * theta), u2 = -2.0 * r2 * sin(2.0 * theta);
    return -p->r_m * sn + u2 / q + 3.0 * u * u1 / (q2 * q) + 3.0 * u * u * u / (q2 * q2 * q);
}

kin_err_t kin_theta_from_s(const kin_params_t *p, double s_m, int branch, double *theta)
{
    double r = p->r_m, l = p->l_m;
    if (!(s_m >= 0.0 && s_m <= 2.0 * r))
        return KIN_E_RANGE;
    /* Eq. (2): y = l + r - s; law of cosines in the triangle crank axis - crank pin - ram pin. */
    double y = l + r - s_m;
    double cs = (r * r + y * y - l * l) / (2.0 * r * y);
    if (cs > 1.0)
        cs = 1.0;
    if (cs < -1.0)
        cs = -1.0;
    double th = acos(cs);
    /* One Newton step on s(theta) = s_m polishes acos's loss of precision near the dead centres,
     * where d(acos)/dx is unbounded; it is skipped where s' is too small to divide by. */
    for (int i = 0; i < 2; i++) {
        kin__angle_t a = kin__angle(p, th);
        double d = kin__ds(p, &a);
        if (fabs(d) < 1e-9)
            break;
        double nt = th - (kin__s(p, &a) - s_m) / d;
        if (nt >= 0.0 && nt <= M_PI)
            th = nt;
    }
    *theta = branch < 0 ? -th : th;
    return KIN_OK;
}

void kin_ram_from_crank(const kin_params_t *p, double theta, double w, double al, double jk,
                        double *s, double *v, double *a, double *j)
{
    /* One sin/cos pair and one square root for all four (the cycle calls this every 1 ms). */
    kin__angle_t g = kin__angle(p, theta);
    double sn = g.sn, cs = g.cs, q = g.q, q2 = q * q;
    double r = p->r_m, r2 = r * r;
    double sn2 = 2.0 * sn * cs, cs2 = cs * cs - sn * sn; /* sin(2 theta), cos(2 theta) */
    double u = r2 * sn * cs, u1 = r2 * cs2, u2 = -2.0 * r2 * sn2;
    double d1 = kin__ds(p, &g);
    double d2 = r * cs + u1 / q + u * u / (q2 * q);
    if (s)
        *s = kin__s(p, &g);
    if (v)
        *v = d1 * w;
    if (a)
        *a = d2 * w * w + d1 * al;
    if (j) {
        double d3 = -r * sn + u2 / q + 3.0 * u * u1 / (q2 * q) + 3.0 * u * u * u / (q2 * q2 * q);
        *j = d3 * w * w * w + 3.0 * d2 * w * al + d1 * jk;
    }
}

kin_err_t kin_crank_from_ram(const kin_params_t *p, double theta, double v, double a, double *w,
                             double *al)
{
    double d1 = kin_ds(p, theta);
    if (fabs(d1) < KIN_DEAD_CENTRE_BAND_M)
        return KIN_E_DEAD_CENTRE;
    double ww = v / d1;
    if (w)
        *w = ww;
    if (al)
        *al = (a - kin_d2s(p, theta) * ww * ww) / d1;
    return KIN_OK;
}
