/* law: the VDI 2143 rest-to-rest motion laws in normalised form (u and f in [0, 1]).
 *
 * The modified sine and modified trapezoid are piecewise; they are written out for u <= 1/2 and
 * continued by their point symmetry about (1/2, 1/2): f(u) = 1 - f(1 - u), so f' and f''' are even
 * and f'' is odd about u = 1/2. */
#include "press/law.h"

#include <math.h>
#include <stddef.h>
#include <string.h>

static const char *const law_names[LAW_COUNT] = {
    [LAW_DWELL] = "dwell",
    [LAW_CONST_VELOCITY] = "constant_velocity",
    [LAW_CYCLOIDAL] = "cycloidal",
    [LAW_MODIFIED_SINE] = "modified_sine",
    [LAW_MODIFIED_TRAPEZOID] = "modified_trapezoid",
    [LAW_POLY_345] = "poly345",
    [LAW_POLY_4567] = "poly4567",
};

const char *law_name(law_kind_t k)
{
    if ((int)k < 0 || k >= LAW_COUNT)
        return "unknown";
    return law_names[k];
}

int law_from_name(const char *name)
{
    if (name == NULL)
        return -1;
    for (int k = 0; k < LAW_COUNT; k++)
        if (strcmp(name, law_names[k]) == 0)
            return k;
    return -1;
}

/* Modified sine, first half (u in [0, 1/2]): a quarter sine of period 1/2 up to u = 1/8, then a
 * sine of period 3/2 through the velocity peak at u = 1/2. Cv = 4 pi / (4 + pi) = 1.760,
 * Ca = 4 pi^2 / (4 + pi) = 5.528, Cj = 16 pi^3 / (4 + pi) = 69.47. */
static law_value_t modified_sine_half(double u)
{
    const double k = 1.0 / (4.0 + M_PI);
    law_value_t r;
    if (u <= 0.125) {
        double x = 4.0 * M_PI * u;
        r.f = k * (M_PI * u - 0.25 * sin(x));
        r.f1 = k * M_PI * (1.0 - cos(x));
        r.f2 = k * 4.0 * M_PI * M_PI * sin(x);
        r.f3 = k * 16.0 * M_PI * M_PI * M_PI * cos(x);
    } else {
        double x = M_PI / 3.0 + 4.0 * M_PI * u / 3.0;
        r.f = k * (2.0 + M_PI * u - 2.25 * sin(x));
        r.f1 = k * M_PI * (1.0 - 3.0 * cos(x));
        r.f2 = k * 4.0 * M_PI * M_PI * sin(x);
        r.f3 = k * (16.0 / 3.0) * M_PI * M_PI * M_PI * cos(x);
    }
    return r;
}

/* Modified trapezoid, first half: acceleration rises as a quarter sine to A by u = 1/8, stays at A
 * to u = 3/8, then falls as a cosine (frequency 4 pi) through zero at u = 1/2. f(1/2) = 1/2 gives
 * A = (1/2) / (1/(8 pi) + 1/16) = 4.888; Cv = 2 A/(4 pi) + A/4 = 2.000, Cj = 4 pi A = 61.43. */
static law_value_t modified_trapezoid_half(double u)
{
    const double k = 4.0 * M_PI;
    const double A = 0.5 / (1.0 / (8.0 * M_PI) + 1.0 / 16.0);
    law_value_t r;
    if (u <= 0.125) {
        double x = k * u;
        r.f = A * (u / k - sin(x) / (k * k));
        r.f1 = A * (1.0 - cos(x)) / k;
        r.f2 = A * sin(x);
        r.f3 = A * k * cos(x);
    } else if (u <= 0.375) {
        double p1 = A * (0.125 / k - 1.0 / (k * k)), v1 = A / k;
        double x = u - 0.125;
        r.f = p1 + v1 * x + 0.5 * A * x * x;
        r.f1 = v1 + A * x;
        r.f2 = A;
        r.f3 = 0.0;
    } else {
        double p1 = A * (0.125 / k - 1.0 / (k * k)), v1 = A / k;
        double p2 = p1 + 0.25 * v1 + A / 32.0, v2 = v1 + 0.25 * A;
        double x = u - 0.375;
        r.f = p2 + v2 * x + A * (1.0 - cos(k * x)) / (k * k);
        r.f1 = v2 + A * sin(k * x) / k;
        r.f2 = A * cos(k * x);
        r.f3 = -A * k * sin(k * x);
    }
    return r;
}

/* Evaluates a point-symmetric law from its first half. */
static law_value_t symmetric(law_value_t (*half)(double), double u)
{
    if (u <= 0.5)
        return half(u);
    law_value_t h = half(1.0 - u);
    law_value_t r = {1.0 - h.f, h.f1, -h.f2, h.f3};
    return r;
}

law_value_t law_eval(law_kind_t k, double u)
{
    law_value_t r = {0.0, 0.0, 0.0, 0.0};
    if (!(u > 0.0))
        u = 0.0;
    if (u > 1.0)
        u = 1.0;
    switch (k) {
    case LAW_DWELL:
    case LAW_COUNT:
        break;
    case LAW_CONST_VELOCITY:
        r.f = u;
        r.f1 = 1.0;
        break;
    case LAW_CYCLOIDAL: {
        double x = 2.0 * M_PI * u;
        r.f = u - sin(x) / (2.0 * M_PI);
        r.f1 = 1.0 - cos(x);
        r.f2 = 2.0 * M_PI * sin(x);
        r.f3 = 4.0 * M_PI * M_PI * cos(x);
        break;
    }
    case LAW_MODIFIED_SINE:
        r = symmetric(modified_sine_half, u);
        break;
    case LAW_MODIFIED_TRAPEZOID:
        r = symmetric(modified_trapezoid_half, u);
        break;
    case LAW_POLY_345: {
        double u2 = u * u, u3 = u2 * u;
        r.f = u3 * (10.0 - 15.0 * u + 6.0 * u2);
        r.f1 = 30.0 * u2 * (1.0 - 2.0 * u + u2);
        r.f2 = 60.0 * u * (1.0 - 3.0 * u + 2.0 * u2);
        r.f3 = 60.0 * (1.0 - 6.0 * u + 6.0 * u2);
        break;
    }
    case LAW_POLY_4567: {
        double u2 = u * u, u3 = u2 * u, u4 = u3 * u;
        r.f = u4 * (35.0 - 84.0 * u + 70.0 * u2 - 20.0 * u3);
        r.f1 = 140.0 * u3 * (1.0 - 3.0 * u + 3.0 * u2 - u3);
        r.f2 = 420.0 * u2 * (1.0 - 4.0 * u + 5.0 * u2 - 2.0 * u3);
        r.f3 = 840.0 * u * (1.0 - 6.0 * u + 10.0 * u2 - 5.0 * u3);
        break;
    }
    }
    return r;
}

void law_characteristics(law_kind_t k, double *cv, double *ca, double *cj)
{
    /* Dense sampling; the grid holds u = 1/8, 1/4, 3/8, 1/2 exactly, where the piecewise laws
     * peak, and the smooth peaks elsewhere are missed by O(h^2) = 1e-10 relative. */
    const int n = 80000;
    double mv = 0.0, ma = 0.0, mj = 0.0;
    for (int i = 0; i <= n; i++) {
        law_value_t v = law_eval(k, (double)i / n);
        mv = fmax(mv, fabs(v.f1));
        ma = fmax(ma, fabs(v.f2));
        mj = fmax(mj, fabs(v.f3));
    }
    if (cv)
        *cv = mv;
    if (ca)
        *ca = ma;
    if (cj)
        *cj = mj;
}
