/* Internal to libpressmodel: the slider-crank's per-angle quantities from one sin/cos pair and
 * one square root, shared by kin.c and dyn.c so that every function of the two modules computes
 * s, ds/dtheta and the rod's projection q with the very same expressions (Eq. (1), (25)). */
#ifndef PRESS_KIN__ANGLE_H
#define PRESS_KIN__ANGLE_H

#include <math.h>

#include "press/kin.h"

typedef struct kin__angle {
    double sn, cs; /* sin(theta), cos(theta) */
    double q;      /* sqrt(l^2 - r^2 sin^2 theta) = l cos(beta): the rod's vertical projection */
} kin__angle_t;

static inline double kin__rod_q(const kin_params_t *p, double sn)
{
    return sqrt(p->l_m * p->l_m - p->r_m * p->r_m * sn * sn);
}

static inline kin__angle_t kin__angle(const kin_params_t *p, double theta)
{
    kin__angle_t a;
    a.sn = sin(theta);
    a.cs = cos(theta);
    a.q = kin__rod_q(p, a.sn);
    return a;
}

/* s(theta), Eq. (1): y = r cos(theta) + l cos(beta) is the ram's distance below the crank axis;
 * s = l + r - y. */
static inline double kin__s(const kin_params_t *p, const kin__angle_t *a)
{
    return p->l_m + p->r_m - p->r_m * a->cs - a->q;
}

/* ds/dtheta = r sin + u / q with u = r^2 sin(theta) cos(theta) (see kin.c). */
static inline double kin__ds(const kin_params_t *p, const kin__angle_t *a)
{
    return p->r_m * a->sn + p->r_m * p->r_m * a->sn * a->cs / a->q;
}

#endif
