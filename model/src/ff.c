#include "press/ff.h"

#include "press/drv.h"
#include "press/dyn.h"

void ff_eval(const cfg_press_t *cfg, double theta, double w, double al, double force_N,
             ff_load_t *out)
{
    double n = drv_ratio_total(&cfg->train);
    out->force_N = force_N;
    out->crank_torque_Nm = dyn_inverse(&cfg->mech, theta, w, al, force_N);
    out->crank_power_W = out->crank_torque_Nm * w;
    out->motor_speed_rpm = w * n * DRV_RPM_PER_RAD_S;
    out->motor_accel_rad_s2 = al * n;
    out->motor_torque_Nm = drv_motor_torque(&cfg->train, w, al, out->crank_torque_Nm);
}

void ff_at(const cfg_press_t *cfg, const cam_table_t *cam, unsigned long k, double t_s,
           cam_sample_t *cs, ff_load_t *out)
{
    cam_eval_stroke(cam, k, t_s, cs);
    double f = cam_force(cam, cs->s_m, cs->v_m_s);
    ff_eval(cfg, cs->theta_rad, cs->w_rad_s, cs->al_rad_s2, f, out);
}
