#include "press/cam.h"

#include <math.h>
#include <stdlib.h>
#include <string.h>

int cam_init(cam_table_t *c, size_t n, int n_segments)
{
    memset(c, 0, sizeof *c);
    if (n < 2 || n_segments < 1)
        return -1;
    c->theta = calloc(n, sizeof *c->theta);
    c->w = calloc(n, sizeof *c->w);
    c->al = calloc(n, sizeof *c->al);
    c->seg_t0 = calloc((size_t)n_segments + 1, sizeof *c->seg_t0);
    if (!c->theta || !c->w || !c->al || !c->seg_t0) {
        cam_fini(c);
        return -1;
    }
    c->n = n;
    c->n_segments = n_segments;
    return 0;
}

void cam_fini(cam_table_t *c)
{
    free(c->theta);
    free(c->w);
    free(c->al);
    free(c->seg_t0);
    memset(c, 0, sizeof *c);
}

int cam_copy(cam_table_t *dst, const cam_table_t *src)
{
    cam_table_t t;
    if (cam_init(&t, src->n, src->n_segments) != 0)
        return -1;
    double *th = t.theta, *w = t.w, *al = t.al, *sg = t.seg_t0;
    t = *src;
    t.theta = th;
    t.w = w;
    t.al = al;
    t.seg_t0 = sg;
    memcpy(th, src->theta, src->n * sizeof *th);
    memcpy(w, src->w, src->n * sizeof *w);
    memcpy(al, src->al, src->n * sizeof *al);
    memcpy(sg, src->seg_t0, ((size_t)src->n_segments + 1) * sizeof *sg);
    *dst = t;
    return 0;
}

/* Quintic Hermite on one grid interval: position, velocity and acceleration match the nodes at
 * both ends, so the interpolant is C2 across nodes; jerk is its (finite) third derivative. */
static void hermite5(const cam_table_t *c, size_t k, double u, double *p, double *v, double *a,
                     double *j)
{
    double h = c->dt_s;
    double p0 = c->theta[k], p1 = c->theta[k + 1];
    double v0 = h * c->w[k], v1 = h * c->w[k + 1];
    double a0 = h * h * c->al[k], a1 = h * h * c->al[k + 1];
    double dp = p1 - p0;
    double c2 = 0.5 * a0;
    double c3 = 10.0 * dp - 6.0 * v0 - 4.0 * v1 - 1.5 * a0 + 0.5 * a1;
    double c4 = -15.0 * dp + 8.0 * v0 + 7.0 * v1 + 1.5 * a0 - a1;
    double c5 = 6.0 * dp - 3.0 * v0 - 3.0 * v1 - 0.5 * a0 + 0.5 * a1;
    *p = p0 + u * (v0 + u * (c2 + u * (c3 + u * (c4 + u * c5))));
    *v = (v0 + u * (2.0 * c2 + u * (3.0 * c3 + u * (4.0 * c4 + u * 5.0 * c5)))) / h;
    *a = (2.0 * c2 + u * (6.0 * c3 + u * (12.0 * c4 + u * 20.0 * c5))) / (h * h);
    *j = (6.0 * c3 + u * (24.0 * c4 + u * 60.0 * c5)) / (h * h * h);
}

void cam_eval(const cam_table_t *c, double t_s, cam_sample_t *out)
{
    double t = t_s;
    if (!(t > 0.0))
        t = 0.0;
    if (t > c->cycle_time_s)
        t = c->cycle_time_s;
    double x = t / c->dt_s;
    size_t k = (size_t)x;
    if (k >= c->n - 1)
        k = c->n - 2;
    double u = x - (double)k;
    hermite5(c, k, u, &out->theta_rad, &out->w_rad_s, &out->al_rad_s2, &out->jk_rad_s3);
    out->t_s = t;
    kin_ram_from_crank(&c->kin, out->theta_rad, out->w_rad_s, out->al_rad_s2, out->jk_rad_s3,
                       &out->s_m, &out->v_m_s, &out->a_m_s2, &out->j_m_s3);
    /* Binary search over segment start times: log2(segments) steps, no allocation. */
    int lo = 0, hi = c->n_segments;
    while (hi - lo > 1) {
        int mid = (lo + hi) / 2;
        if (t >= c->seg_t0[mid])
            lo = mid;
        else
            hi = mid;
    }
    out->segment = lo;
}

void cam_eval_stroke(const cam_table_t *c, unsigned long k, double t_s, cam_sample_t *out)
{
    cam_eval(c, t_s, out);
    if (c->mode == CAM_ROTARY) {
        out->theta_rad += 2.0 * M_PI * (double)k;
    } else if (k % 2 == 1) {
        /* s(-theta) = s(theta): the mirrored swing moves the ram identically. */
        out->theta_rad = -out->theta_rad;
        out->w_rad_s = -out->w_rad_s;
        out->al_rad_s2 = -out->al_rad_s2;
        out->jk_rad_s3 = -out->jk_rad_s3;
    }
}

double cam_force(const cam_table_t *c, double s_m, double v_m_s)
{
    if (c->n_force < 2)
        return 0.0;
    if (!(v_m_s < 0.0)) {
        if (!(c->unloading_stiffness_N_m > 0.0) || !(c->bottom_force_N > 0.0))
            return 0.0;
        double F =
            c->bottom_force_N - c->unloading_stiffness_N_m * fmax(0.0, s_m - c->bottom_height_m);
        return F > 0.0 ? F : 0.0;
    }
    if (s_m > c->force_h_m[0] || s_m < c->force_h_m[c->n_force - 1])
        return 0.0;
    /* Binary search over decreasing heights: no loop proportional to the table in the cycle
     * beyond log2(CAM_MAX_FORCE_POINTS) = 8 steps. */
    int lo = 0, hi = c->n_force - 1;
    while (hi - lo > 1) {
        int mid = (lo + hi) / 2;
        if (s_m <= c->force_h_m[mid])
            lo = mid;
        else
            hi = mid;
    }
    double h0 = c->force_h_m[lo], h1 = c->force_h_m[hi];
    double u = h0 > h1 ? (h0 - s_m) / (h0 - h1) : 0.0;
    return c->force_N[lo] + u * (c->force_N[hi] - c->force_N[lo]);
}
