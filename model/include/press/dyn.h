/* dyn: Lagrangian dynamics of the slider-crank on the crank angle, the paper's Eq. (7) and (8).
 *
 * The printed Eq. (7) was damaged in conversion (`(l-l)` where (l - l') is meant, a stray 2 in
 * m1 r^2); what is implemented here is derived again from the energies, Eq. (22)-(29):
 *
 *   T = 1/2 M(theta) w^2 with
 *   M = I1 + m1 r'^2 + I2 c^2
 *       + m2 r^2 [ ((l - l')/l)^2 cos^2 theta + sin^2 theta (1 + (l'/l) c)^2 ]
 *       + m3 r^2 sin^2 theta (1 + c)^2
 *   V = -g [ m1 r' cos theta + m2 (r cos theta + l' cos beta) + m3 (r cos theta + l cos beta) ]
 *
 * and the Euler-Lagrange equation (6) with the generalised forces of Eq. (26)-(27):
 *
 *   M(theta) al + 1/2 M'(theta) w^2 + G(theta) = tau + F ds/dtheta
 *
 * where G = dV/dtheta = g r sin theta (m1 r'/r + m2 (1 + (l'/l) c) + m3 (1 + c)) and F is the
 * workpiece's reaction on the ram, positive upward (it opposes the down stroke, so the drive
 * supplies F |ds/dt| of power while forming). This equals the paper's Eq. (7) term by term once
 * (l - l') and m1 r'^2 are read for the damaged symbols.
 *
 * I1 is the crank's inertia about its own centre of gravity; Eq. (8) and Eq. (28) add m1 r'^2.
 *
 * realtime-safe: no allocation, no locks, no I/O. */
#ifndef PRESS_DYN_H
#define PRESS_DYN_H

#include "press/kin.h"

#define DYN_G_M_S2 9.80665

typedef struct dyn_params {
    kin_params_t kin;
    double m1_kg;   /* crank shaft + main gear */
    double I1_kgm2; /* about its centre of gravity */
    double r1_m;    /* r': crank cg distance from the crank axis */
    double m2_kg;   /* connecting rod */
    double I2_kgm2; /* about its cg */
    double l1_m;    /* l': rod cg distance from the crank pin */
    double m3_kg;   /* ram + upper die */
    double g_m_s2;  /* gravity; 0 disables it */
} dyn_params_t;

/* Generalised inertia M(theta) on the crank (kg m^2) and dM/dtheta. */
double dyn_inertia(const dyn_params_t *p, double theta);
double dyn_inertia_deriv(const dyn_params_t *p, double theta);
/* Gravity term G(theta) = dV/dtheta (Nm) and potential energy V(theta) (J, zero level at the
 * crank axis). */
double dyn_gravity(const dyn_params_t *p, double theta);
double dyn_potential(const dyn_params_t *p, double theta);
/* Every per-angle term a simulation step needs, from one sin/cos pair and one square root (the
 * plant evaluates them 16 times per 1 ms cycle). Each field equals what its separate function
 * returns: kin_s, kin_ds, dyn_inertia, dyn_inertia_deriv, dyn_gravity. */
typedef struct dyn_terms {
    double s_m;         /* ram height s(theta), Eq. (1) */
    double ds_m_rad;    /* ds/dtheta: the force's lever, Q = F ds/dtheta (Eq. 26-27) */
    double M_kgm2;      /* M(theta) */
    double dM_kgm2_rad; /* dM/dtheta */
    double G_Nm;        /* G(theta) = dV/dtheta */
} dyn_terms_t;
void dyn_terms(const dyn_params_t *p, double theta, dyn_terms_t *t);
/* Generalised force of a ram force F (upward positive) on the crank: Q = F ds/dtheta
 * = F r sin(theta) (1 + c), Eq. (26)-(27). */
double dyn_force_torque(const dyn_params_t *p, double theta, double force_N);
/* Inverse dynamics: the crank torque tau needed for (theta, w, al) against force F, Eq. (7). */
double dyn_inverse(const dyn_params_t *p, double theta, double w, double al, double force_N);
/* The same from the terms at theta (dyn_terms), for a caller that has them already. */
double dyn_inverse_terms(const dyn_terms_t *t, double w, double al, double force_N);
/* Forward dynamics: crank acceleration under crank torque tau and force F. */
double dyn_forward(const dyn_params_t *p, double theta, double w, double tau_Nm, double force_N);
/* Total mechanical energy T + V (J). */
double dyn_energy(const dyn_params_t *p, double theta, double w);
/* Eq. (8): the constant system inertia on the crank used by the paper's sizing (kg m^2). */
double dyn_isys_eq8(const dyn_params_t *p);

#endif
