/* profile_compile: a parsed profile -> a cam table, planned in crank-angle space.
 *
 * Key points are ram heights; each becomes a crank angle with kin_theta_from_s() (Eq. 2) on the
 * down branch (theta in [-pi, 0]) up to the lowest point and on the up branch after it. Between
 * key points the segment's VDI 2143 law runs in crank space,
 *
 *   theta(u) = theta_a + dtheta f(u) + T (w_a H1(u) + w_b H2(u)) + T^2 (al_a H3(u) + al_b H4(u)),
 *
 * with u = (t - t_a) / T and the quintic Hermite bases H1..H4 that carry the boundary crank speed
 * and acceleration without disturbing the law's rest-to-rest ends. Ram motion follows through
 * kin_ram_from_crank() (Eq. 3-4 the right way round), so crank speed, acceleration and jerk stay
 * finite at TDC and BDC, where a ram-space law ending with zero velocity and acceleration would
 * need an infinite crank acceleration.
 *
 * A point table is a cubic spline of crank angle through the table's points: periodic for a
 * rotary stroke (after removing the 2 pi per cycle), and for a pendulum periodic over the swing
 * and its mirror image, so that the next (mirrored) stroke joins with continuous speed and
 * acceleration.
 *
 * The result is sampled onto the cam's uniform grid (angle, speed, acceleration per node).
 * set-up only. */
#include "press/profile.h"

#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

/* Speeds and accelerations that must agree (at joins, across the cycle) may differ by this much
 * (rad/s, rad/s^2): rounding only. */
#define PROF_TOL 1e-6

/* The quintic Hermite bases on [0, 1] and their derivatives d^k/du^k, k = 0..3:
 * H1: unit slope at 0, H2: unit slope at 1, H3: unit curvature at 0, H4: unit curvature at 1;
 * every other end value and derivative up to the second is zero. */
static void hermite_bases(double u, double h[4][4])
{
    double u2 = u * u, u3 = u2 * u, u4 = u3 * u, u5 = u4 * u;
    /* H1 = u - 6u^3 + 8u^4 - 3u^5 */
    h[0][0] = u - 6.0 * u3 + 8.0 * u4 - 3.0 * u5;
    h[0][1] = 1.0 - 18.0 * u2 + 32.0 * u3 - 15.0 * u4;
    h[0][2] = -36.0 * u + 96.0 * u2 - 60.0 * u3;
    h[0][3] = -36.0 + 192.0 * u - 180.0 * u2;
    /* H2 = -4u^3 + 7u^4 - 3u^5 */
    h[1][0] = -4.0 * u3 + 7.0 * u4 - 3.0 * u5;
    h[1][1] = -12.0 * u2 + 28.0 * u3 - 15.0 * u4;
    h[1][2] = -24.0 * u + 84.0 * u2 - 60.0 * u3;
    h[1][3] = -24.0 + 168.0 * u - 180.0 * u2;
    /* H3 = (u^2 - 3u^3 + 3u^4 - u^5) / 2 */
    h[2][0] = 0.5 * (u2 - 3.0 * u3 + 3.0 * u4 - u5);
    h[2][1] = 0.5 * (2.0 * u - 9.0 * u2 + 12.0 * u3 - 5.0 * u4);
    h[2][2] = 0.5 * (2.0 - 18.0 * u + 36.0 * u2 - 20.0 * u3);
    h[2][3] = 0.5 * (-18.0 + 72.0 * u - 60.0 * u2);
    /* H4 = (u^3 - 2u^4 + u^5) / 2 */
    h[3][0] = 0.5 * (u3 - 2.0 * u4 + u5);
    h[3][1] = 0.5 * (3.0 * u2 - 8.0 * u3 + 5.0 * u4);
    h[3][2] = 0.5 * (6.0 * u - 24.0 * u2 + 20.0 * u3);
    h[3][3] = 0.5 * (6.0 - 48.0 * u + 60.0 * u2);
}

/* One planned segment in crank space. */
typedef struct seg {
    double t0, T;
    double th0, dth;
    double w0, w1, al0, al1;
    law_kind_t law;
} seg_t;

/* theta and its first three time derivatives at time t within the segment. */
static void seg_eval(const seg_t *s, double t, double out[4])
{
    double u = (t - s->t0) / s->T;
    if (u < 0.0)
        u = 0.0;
    if (u > 1.0)
        u = 1.0;
    double T = s->T;
    if (s->law == LAW_CONST_VELOCITY) {
        out[0] = s->th0 + s->dth * u;
        out[1] = s->dth / T;
        out[2] = 0.0;
        out[3] = 0.0;
        return;
    }
    law_value_t f = law_eval(s->law, u);
    double h[4][4];
    hermite_bases(u, h);
    double fl[4] = {f.f, f.f1, f.f2, f.f3};
    double scale = 1.0;
    for (int k = 0; k < 4; k++) {
        double x = s->dth * fl[k] + T * (s->w0 * h[0][k] + s->w1 * h[1][k]) +
                   T * T * (s->al0 * h[2][k] + s->al1 * h[3][k]);
        out[k] = (k == 0 ? s->th0 : 0.0) + x / scale;
        scale *= T;
    }
}

/* Crank angle of every point: the down branch up to and including the first lowest point, the up
 * branch after it. */
static void point_angles(const prof_profile_t *p, const kin_params_t *kin, double *theta)
{
    int m = 0;
    for (int i = 1; i < p->n_points; i++)
        if (p->points[i].s_m < p->points[m].s_m)
            m = i;
    for (int i = 0; i < p->n_points; i++) {
        double th = 0.0, s = p->points[i].s_m;
        /* The dead centres exactly: acos() near 1 turns the last bit of rounding into 1e-8 rad. */
        if (s >= 2.0 * kin->r_m)
            th = i <= m ? -M_PI : M_PI;
        else if (s > 0.0 && kin_theta_from_s(kin, s, i <= m ? -1 : 1, &th) != KIN_OK)
            th = 0.0;
        theta[i] = th;
    }
}

/* Boundary crank speeds and accelerations at the key points (see the header comment). Returns
 * the number of problems. */
static int boundary_conditions(const prof_profile_t *p, const kin_params_t *kin,
                               const double *theta, double *w, double *al, diag_t *diag)
{
    int bad = 0, n = p->n_points;
    const char *src = p->source;
    for (int i = 0; i < n; i++) {
        const prof_point_t *pt = &p->points[i];
        w[i] = NAN;
        al[i] = 0.0;
        double d1 = kin_ds(kin, theta[i]);
        if (isfinite(pt->w_rad_s)) {
            w[i] = pt->w_rad_s;
            if (isfinite(pt->v_m_s) && fabs(d1 * w[i] - pt->v_m_s) > PROF_TOL) {
                diag_add(diag,
                         "%s: point %d (t %.3f s): ram velocity %.4f m/s disagrees with crank "
                         "speed %.3f rad/s (which gives %.4f m/s)",
                         src, i + 1, pt->t_s, pt->v_m_s, w[i], d1 * w[i]);
                bad++;
            }
        } else if (isfinite(pt->v_m_s)) {
            double ww = 0.0;
            if (pt->v_m_s != 0.0 &&
                kin_crank_from_ram(kin, theta[i], pt->v_m_s, 0.0, &ww, NULL) != KIN_OK) {
                diag_add(diag,
                         "%s: point %d (t %.3f s): ram velocity %.4f m/s at a dead centre "
                         "(height %.1f mm): the ram is at rest there whatever the crank does; "
                         "give crank_speed_rad_s instead",
                         src, i + 1, pt->t_s, pt->v_m_s, pt->s_m * 1e3);
                bad++;
            }
            w[i] = ww;
        }
    }
    /* A constant-velocity segment fixes the crank speed at both its ends. */
    for (int i = 0; i + 1 < n; i++) {
        if (p->points[i].law != LAW_CONST_VELOCITY)
            continue;
        double ws = (theta[i + 1] - theta[i]) / (p->points[i + 1].t_s - p->points[i].t_s);
        for (int e = i; e <= i + 1; e++) {
            if (isnan(w[e])) {
                w[e] = ws;
            } else if (fabs(w[e] - ws) > PROF_TOL * fmax(1.0, fabs(ws))) {
                diag_add(diag,
                         "%s: segment %d (%.3f-%.3f s): constant crank speed %.3f rad/s "
                         "disagrees with %.3f rad/s at point %d (speed would jump)",
                         src, i + 1, p->points[i].t_s, p->points[i + 1].t_s, ws, w[e], e + 1);
                bad++;
            }
        }
    }
    for (int i = 0; i < n; i++) {
        const prof_point_t *pt = &p->points[i];
        if (isnan(w[i]))
            w[i] = 0.0;
        if (!isfinite(pt->a_m_s2))
            continue;
        double d1 = kin_ds(kin, theta[i]), d2 = kin_d2s(kin, theta[i]);
        if (fabs(d1) < KIN_DEAD_CENTRE_BAND_M) {
            if (fabs(pt->a_m_s2 - d2 * w[i] * w[i]) > PROF_TOL * fmax(1.0, fabs(pt->a_m_s2))) {
                diag_add(diag,
                         "%s: point %d (t %.3f s): ram acceleration %.4f m/s^2 at a dead centre "
                         "is set by the crank speed (s'' w^2 = %.4f m/s^2); leave it out",
                         src, i + 1, pt->t_s, pt->a_m_s2, d2 * w[i] * w[i]);
                bad++;
            }
        } else {
            al[i] = (pt->a_m_s2 - d2 * w[i] * w[i]) / d1;
        }
    }
    /* Segments that cannot take non-zero end conditions. */
    for (int i = 0; i + 1 < n; i++) {
        law_kind_t k = p->points[i].law;
        double t0 = p->points[i].t_s, t1 = p->points[i + 1].t_s;
        if (k == LAW_DWELL) {
            if (fabs(theta[i + 1] - theta[i]) > 1e-9) {
                diag_add(diag,
                         "%s: segment %d (%.3f-%.3f s): dwell from %.2f mm to %.2f mm: a dwell "
                         "holds its height",
                         src, i + 1, t0, t1, p->points[i].s_m * 1e3, p->points[i + 1].s_m * 1e3);
                bad++;
            }
            if (fabs(w[i]) > PROF_TOL || fabs(w[i + 1]) > PROF_TOL || fabs(al[i]) > PROF_TOL ||
                fabs(al[i + 1]) > PROF_TOL) {
                diag_add(diag,
                         "%s: segment %d (%.3f-%.3f s): dwell with crank speed %.3f / %.3f rad/s "
                         "at its ends: a dwell starts and ends at rest",
                         src, i + 1, t0, t1, w[i], w[i + 1]);
                bad++;
            }
        } else if (k == LAW_CONST_VELOCITY &&
                   (fabs(al[i]) > PROF_TOL || fabs(al[i + 1]) > PROF_TOL)) {
            diag_add(diag,
                     "%s: segment %d (%.3f-%.3f s): constant velocity with crank acceleration "
                     "%.3f / %.3f rad/s^2 at its ends",
                     src, i + 1, t0, t1, al[i], al[i + 1]);
            bad++;
        }
    }
    /* The next stroke starts where this one ends: rotary repeats the motion, pendulum mirrors it
     * (theta -> -theta), so speed and acceleration at the end must equal (or mirror) the
     * start's. */
    double sg = p->mode == CAM_ROTARY ? 1.0 : -1.0;
    if (fabs(w[n - 1] - sg * w[0]) > PROF_TOL || fabs(al[n - 1] - sg * al[0]) > PROF_TOL) {
        diag_add(diag,
                 "%s: points 1 and %d: the cycle ends with crank speed %.3f rad/s, accel %.3f "
                 "rad/s^2 but the next stroke starts with %.3f rad/s, %.3f rad/s^2",
                 src, n, w[n - 1], al[n - 1], sg * w[0], sg * al[0]);
        bad++;
    }
    return bad;
}

/* Solves the cyclic tridiagonal system a_i x_{i-1} + b_i x_i + c_i x_{i+1} = d_i (indices mod n,
 * n >= 3) by Sherman-Morrison on top of the Thomas algorithm. Overwrites b and d; x out. */
static int solve_cyclic(int n, const double *a, double *b, const double *c, double *d, double *x)
{
    double *z = calloc((size_t)n, sizeof *z), *cp = calloc((size_t)n, sizeof *cp);
    double *u = calloc((size_t)n, sizeof *u);
    if (!z || !cp || !u) {
        free(z);
        free(cp);
        free(u);
        return -1;
    }
    double alpha = c[n - 1], beta = a[0], gamma = -b[0];
    b[0] -= gamma;
    b[n - 1] -= alpha * beta / gamma;
    u[0] = gamma;
    u[n - 1] = alpha;
    /* Forward sweep shared by both right-hand sides. */
    cp[0] = c[0] / b[0];
    x[0] = d[0] / b[0];
    z[0] = u[0] / b[0];
    for (int i = 1; i < n; i++) {
        double m = b[i] - a[i] * cp[i - 1];
        cp[i] = c[i] / m;
        x[i] = (d[i] - a[i] * x[i - 1]) / m;
        z[i] = (u[i] - a[i] * z[i - 1]) / m;
    }
    for (int i = n - 2; i >= 0; i--) {
        x[i] -= cp[i] * x[i + 1];
        z[i] -= cp[i] * z[i + 1];
    }
    double fact = (x[0] + beta * x[n - 1] / gamma) / (1.0 + z[0] + beta * z[n - 1] / gamma);
    for (int i = 0; i < n; i++)
        x[i] -= fact * z[i];
    free(z);
    free(cp);
    free(u);
    return 0;
}

/* A periodic cubic spline through (t_i, y_i), i = 0..n-1, period P (y repeats after P). */
typedef struct pspline {
    int n;
    double P;
    double *t, *y, *M;
} pspline_t;

static int pspline_fit(pspline_t *s)
{
    int n = s->n;
    double *a = calloc((size_t)n, sizeof *a), *b = calloc((size_t)n, sizeof *b);
    double *c = calloc((size_t)n, sizeof *c), *d = calloc((size_t)n, sizeof *d);
    int rc = -1;
    if (!a || !b || !c || !d)
        goto out;
    for (int i = 0; i < n; i++) {
        int ip = (i + 1) % n, im = (i + n - 1) % n;
        double hi = (i + 1 < n ? s->t[i + 1] : s->t[0] + s->P) - s->t[i];
        double hm = s->t[i] - (i > 0 ? s->t[i - 1] : s->t[n - 1] - s->P);
        a[i] = hm;
        b[i] = 2.0 * (hm + hi);
        c[i] = hi;
        d[i] = 6.0 * ((s->y[ip] - s->y[i]) / hi - (s->y[i] - s->y[im]) / hm);
    }
    if (n == 2) {
        /* Both neighbours of each knot are the other knot. */
        double a01 = a[0] + c[0], a10 = a[1] + c[1];
        double det = b[0] * b[1] - a01 * a10;
        s->M[0] = (d[0] * b[1] - a01 * d[1]) / det;
        s->M[1] = (b[0] * d[1] - a10 * d[0]) / det;
        rc = 0;
    } else {
        rc = solve_cyclic(n, a, b, c, d, s->M);
    }
out:
    free(a);
    free(b);
    free(c);
    free(d);
    return rc;
}

/* Value and derivatives at t in [t_0, t_0 + P]; *k is a search hint (times increase). */
static void pspline_eval(const pspline_t *s, double t, int *k, double out[4])
{
    int n = s->n;
    while (*k + 1 < n && t >= s->t[*k + 1])
        (*k)++;
    int i = *k, ip = (i + 1) % n;
    double t1 = i + 1 < n ? s->t[i + 1] : s->t[0] + s->P;
    double h = t1 - s->t[i];
    double A = (t1 - t) / h, B = (t - s->t[i]) / h;
    double Mi = s->M[i], Mj = s->M[ip], yi = s->y[i], yj = s->y[ip];
    out[0] = A * yi + B * yj + ((A * A * A - A) * Mi + (B * B * B - B) * Mj) * h * h / 6.0;
    out[1] =
        (yj - yi) / h - (3.0 * A * A - 1.0) / 6.0 * h * Mi + (3.0 * B * B - 1.0) / 6.0 * h * Mj;
    out[2] = A * Mi + B * Mj;
    out[3] = (Mj - Mi) / h;
}

/* Fills the cam from the table's spline. */
static int compile_table(const prof_profile_t *p, const double *theta, cam_table_t *c)
{
    int K = p->n_points - 1; /* the last point is the first of the next period */
    int rot = p->mode == CAM_ROTARY;
    pspline_t s = {rot ? K : 2 * K, rot ? p->cycle_time_s : 2.0 * p->cycle_time_s, NULL, NULL,
                   NULL};
    double slope = rot ? (theta[K] - theta[0]) / p->cycle_time_s : 0.0;
    s.t = calloc((size_t)s.n, sizeof *s.t);
    s.y = calloc((size_t)s.n, sizeof *s.y);
    s.M = calloc((size_t)s.n, sizeof *s.M);
    int rc = -1;
    if (!s.t || !s.y || !s.M)
        goto out;
    for (int i = 0; i < K; i++) {
        s.t[i] = p->points[i].t_s;
        s.y[i] = theta[i] - slope * s.t[i];
        if (!rot) {
            s.t[K + i] = p->cycle_time_s + p->points[i].t_s;
            s.y[K + i] = -theta[i];
        }
    }
    if (pspline_fit(&s) != 0)
        goto out;
    int hint = 0;
    for (size_t j = 0; j < c->n; j++) {
        double t = j + 1 == c->n ? p->cycle_time_s : (double)j * c->dt_s, v[4];
        pspline_eval(&s, t, &hint, v);
        c->theta[j] = v[0] + slope * t;
        c->w[j] = v[1] + slope;
        c->al[j] = v[2];
    }
    rc = 0;
out:
    free(s.t);
    free(s.y);
    free(s.M);
    return rc;
}

int prof_compile(const prof_profile_t *p, const cfg_press_t *cfg, cam_table_t *out, diag_t *diag)
{
    const kin_params_t *kin = &cfg->mech.kin;
    int n = p->n_points;
    memset(out, 0, sizeof *out);
    if (n < 2 || p->points == NULL || !(p->cycle_time_s > 0.0)) {
        diag_add(diag, "%s: nothing to compile (no points or no cycle time)", p->source);
        return 1;
    }
    double *theta = calloc((size_t)n, sizeof *theta), *w = calloc((size_t)n, sizeof *w);
    double *al = calloc((size_t)n, sizeof *al);
    seg_t *segs = calloc((size_t)n, sizeof *segs);
    int bad = 0;
    if (!theta || !w || !al || !segs) {
        diag_add(diag, "%s: out of memory compiling %d points", p->source, n);
        bad = 1;
        goto out;
    }
    point_angles(p, kin, theta);
    if (!(theta[n - 1] > theta[0])) {
        diag_add(diag,
                 "%s: the stroke must pass BDC (crank %.3f rad at the start, %.3f at the end)",
                 p->source, theta[0], theta[n - 1]);
        bad++;
    }
    if (!p->is_table)
        bad += boundary_conditions(p, kin, theta, w, al, diag);
    if (bad)
        goto out;

    /* Grid: at most PROF_MAX_STEP_S, and at least four steps in the shortest segment. */
    double min_seg = p->cycle_time_s;
    for (int i = 0; i + 1 < n; i++)
        min_seg = fmin(min_seg, p->points[i + 1].t_s - p->points[i].t_s);
    double step = fmin(PROF_MAX_STEP_S, min_seg / 4.0);
    size_t steps = (size_t)ceil(p->cycle_time_s / step - 1e-9);
    if (steps < 1)
        steps = 1;
    if (cam_init(out, steps + 1, n - 1) != 0) {
        diag_add(diag, "%s: out of memory for a cam table of %zu nodes", p->source, steps + 1);
        bad = 1;
        goto out;
    }
    snprintf(out->name, sizeof out->name, "%s", p->name);
    out->mode = p->mode;
    out->kin = *kin;
    out->cycle_time_s = p->cycle_time_s;
    out->theta_start_rad = theta[0];
    out->theta_end_rad = theta[n - 1];
    out->dt_s = p->cycle_time_s / (double)steps;
    for (int i = 0; i < n; i++)
        out->seg_t0[i] = p->points[i].t_s;
    out->n_force = p->n_force;
    for (int i = 0; i < p->n_force; i++) {
        out->force_h_m[i] = p->force_h_m[i];
        out->force_N[i] = p->force_N[i];
    }
    out->contact_height_m = p->n_force > 0 ? p->force_h_m[0] : 0.0;
    out->fe_window_m = p->fe_window_m;
    out->tonnage_limit_N = p->tonnage_limit_N;

    if (p->is_table) {
        if (compile_table(p, theta, out) != 0) {
            diag_add(diag, "%s: out of memory fitting the spline", p->source);
            bad = 1;
        }
    } else {
        for (int i = 0; i + 1 < n; i++) {
            seg_t *s = &segs[i];
            s->t0 = p->points[i].t_s;
            s->T = p->points[i + 1].t_s - s->t0;
            s->th0 = theta[i];
            s->dth = theta[i + 1] - theta[i];
            s->w0 = w[i];
            s->w1 = w[i + 1];
            s->al0 = al[i];
            s->al1 = al[i + 1];
            s->law = p->points[i].law;
        }
        int k = 0;
        for (size_t j = 0; j < out->n; j++) {
            double t = j + 1 == out->n ? p->cycle_time_s : (double)j * out->dt_s, v[4];
            while (k + 2 < n && t >= segs[k + 1].t0)
                k++;
            seg_eval(&segs[k], t, v);
            out->theta[j] = v[0];
            out->w[j] = v[1];
            out->al[j] = v[2];
        }
    }
    /* Springback (cam_force): the stroke's lowest height and the loading force there. */
    out->unloading_stiffness_N_m = p->n_force > 0 ? p->force_unloading_N_m : 0.0;
    out->bottom_height_m = INFINITY;
    for (size_t j = 0; !bad && j < out->n; j++)
        out->bottom_height_m = fmin(out->bottom_height_m, kin_s(kin, out->theta[j]));
    out->bottom_force_N = bad ? 0.0 : cam_force(out, out->bottom_height_m, -1.0);
out:
    if (bad && out->theta != NULL)
        cam_fini(out);
    free(theta);
    free(w);
    free(al);
    free(segs);
    return bad;
}
