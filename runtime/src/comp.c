#include "runtime/comp.h"

#include <math.h>
#include <string.h>

#include "press/kin.h"

void comp_init(comp_t *c, const cfg_press_t *cfg)
{
    memset(c, 0, sizeof *c);
    c->on = cfg->control.compliance_ff > 0;
    c->k_crank_Nm_rad = drv_stiffness_at_crank(&cfg->train, cfg->drive.stiffness_Nm_rad);
    c->backlash_rad = drv_backlash_at_crank(&cfg->train, cfg->drive.backlash_rad);
    c->k_frame_N_m = cfg->frame.stiffness_N_m;
    c->kin = &cfg->mech.kin;
}

double comp_offset(const comp_t *c, double theta, double tau_crank_Nm, double force_N)
{
    if (!c->on)
        return 0.0;
    double d = 0.0;
    if (c->k_crank_Nm_rad > 0.0)
        d += tau_crank_Nm / c->k_crank_Nm_rad;
    d += 0.5 * c->backlash_rad * tanh(tau_crank_Nm / COMP_BACKLASH_TAU_NM);
    if (c->k_frame_N_m > 0.0) {
        /* 1 / ds blended to 0 through the dead centre: ds / (ds^2 + ds0^2), smooth and odd. */
        double ds = kin_ds(c->kin, theta), ds0 = COMP_DS_MIN_M_RAD;
        d -= force_N / c->k_frame_N_m * ds / (ds * ds + ds0 * ds0);
    }
    return d > COMP_MAX_RAD ? COMP_MAX_RAD : d < -COMP_MAX_RAD ? -COMP_MAX_RAD : d;
}

double comp_slew(double prev, double want)
{
    double dd = want - prev;
    if (dd > COMP_SLEW_RAD)
        dd = COMP_SLEW_RAD;
    if (dd < -COMP_SLEW_RAD)
        dd = -COMP_SLEW_RAD;
    return prev + dd;
}

void comp_shape_step(comp_shape_t *s, double u, double w_n, double T)
{
    /* Ten semi-implicit Euler sub-steps per cycle: w_n dt <= 0.1 for w_n up to 1000 rad/s. */
    const int n = 10;
    double dt = T / n, v0 = s->v;
    for (int i = 0; i < n; i++) {
        s->v += dt * (w_n * w_n * (u - s->x) - 2.0 * w_n * s->v);
        s->x += dt * s->v;
    }
    s->a_mean = (s->v - v0) / T;
}
