#include "runtime/fbloop.h"

#include <math.h>
#include <string.h>

#include "press/kin.h"

const char *fb_mode_name(int mode)
{
    switch (mode) {
    case FB_MOTOR:
        return "motor";
    case FB_RAM:
        return "ram";
    case FB_DUAL:
        return "dual";
    }
    return "?";
}

void fbloop_init(fbloop_t *f, const cfg_press_t *cfg, double period_s)
{
    memset(f, 0, sizeof *f);
    f->mode = (fb_mode_t)cfg->control.feedback;
    f->kin = &cfg->mech.kin;
    double tau = cfg->control.dual_time_constant_s;
    switch (f->mode) {
    case FB_RAM:
        f->beta = 1.0;
        break;
    case FB_DUAL:
        f->beta = period_s / (tau + period_s);
        break;
    default:
        f->mode = FB_MOTOR;
        f->beta = 0.0;
        break;
    }
}

double fbloop_weight(const fbloop_t *f, double theta)
{
    double ds = kin_ds(f->kin, theta), ds0 = FB_DS0_M_RAD;
    return ds * ds / (ds * ds + ds0 * ds0);
}

double fbloop_measure(const fbloop_t *f, double theta_cmd, double c_ref, double e_s_m,
                      double e_d_rad)
{
    double ds = kin_ds(f->kin, theta_cmd), ds0 = FB_DS0_M_RAD;
    double q = ds * ds + ds0 * ds0;
    return ds * ds / q * (c_ref - e_d_rad) + e_s_m * ds / q;
}

double fbloop_next(const fbloop_t *f, double c_prev, double c_meas)
{
    if (f->mode == FB_MOTOR)
        return 0.0;
    double c = c_prev + f->beta * (c_meas - c_prev);
    return c > FB_MAX_RAD ? FB_MAX_RAD : c < -FB_MAX_RAD ? -FB_MAX_RAD : c;
}
