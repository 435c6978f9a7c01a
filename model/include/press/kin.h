/* kin: slider-crank kinematics of the press, the paper's Eq. (1)-(4).
 *
 * Conventions (as in the paper and ../shared/reference/press-50t.md): the crank is above the ram;
 * crank angle theta = 0 at BDC, TDC at theta = +-pi; s = (l + r) - y is the ram height above BDC
 * (0 at BDC, 2r at TDC). A rotary stroke turns theta from -pi (TDC) through 0 (BDC) to +pi (TDC):
 * theta in (-pi, 0) is the down stroke, (0, pi) the up stroke. Functions accept any (unwrapped)
 * theta.
 *
 * Dead centres: Eq. (3)-(4) obtain crank motion from ram motion by dividing by sin(theta), which
 * vanishes at TDC and BDC. Motion is therefore planned in crank-angle space and transformed to ram
 * space with kin_ram_from_crank(), which only multiplies by ds/dtheta and its derivatives and is
 * finite everywhere. The inverse transform kin_crank_from_ram() is refused (KIN_E_DEAD_CENTRE)
 * where |ds/dtheta| is below a stated band, instead of returning a huge or infinite value.
 *
 * realtime-safe: no allocation, no locks, no I/O. */
#ifndef PRESS_KIN_H
#define PRESS_KIN_H

typedef struct kin_params {
    double r_m; /* crank radius */
    double l_m; /* connecting rod length, > r */
} kin_params_t;

typedef enum kin_err {
    KIN_OK = 0,
    KIN_E_RANGE = -1,       /* ram height outside [0, 2r] */
    KIN_E_DEAD_CENTRE = -2, /* ram-to-crank transform asked within the dead-centre band */
} kin_err_t;

const char *kin_strerror(kin_err_t e);

/* |ds/dtheta| below this (m/rad) counts as a dead centre for kin_crank_from_ram(): about
 * 0.01 deg from TDC/BDC for the reference press. */
#define KIN_DEAD_CENTRE_BAND_M 2.0e-5

/* c = dbeta/dtheta = r cos(theta) / sqrt(l^2 - r^2 sin^2 theta), Eq. (25). */
double kin_c(const kin_params_t *p, double theta);
/* s(theta), Eq. (1). */
double kin_s(const kin_params_t *p, double theta);
/* ds/dtheta = r sin(theta) (1 + c). */
double kin_ds(const kin_params_t *p, double theta);
/* d2s/dtheta2 and d3s/dtheta3 (analytic). */
double kin_d2s(const kin_params_t *p, double theta);
double kin_d3s(const kin_params_t *p, double theta);

/* Inverse kinematics, Eq. (2): the crank angle for ram height s on the down stroke
 * (branch < 0: theta in [-pi, 0]) or the up stroke (branch >= 0: theta in [0, pi]). */
kin_err_t kin_theta_from_s(const kin_params_t *p, double s_m, int branch, double *theta);

/* Ram height, velocity, acceleration and jerk from crank angle and its first three derivatives:
 *   v = s' w,  a = s'' w^2 + s' al,  j = s''' w^3 + 3 s'' w al + s' jk.
 * Finite everywhere, dead centres included. Any out pointer may be NULL. */
void kin_ram_from_crank(const kin_params_t *p, double theta, double w, double al, double jk,
                        double *s, double *v, double *a, double *j);

/* Crank speed and acceleration from ram velocity and acceleration at angle theta, Eq. (3)-(4):
 *   w = v / s',  al = (a - s'' w^2) / s'.
 * Returns KIN_E_DEAD_CENTRE (outputs untouched) where |s'| < KIN_DEAD_CENTRE_BAND_M. */
kin_err_t kin_crank_from_ram(const kin_params_t *p, double theta, double v, double a, double *w,
                             double *al);

#endif
