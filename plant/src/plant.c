/* plantsim: the simulated drive, motor, reducer, mechanism and workpiece (see plant.h for the
 * model, the timing contract and the units). */
#include "plant/plant.h"

#include <math.h>
#include <string.h>

#include "plant__internal.h"

/* Motor speed below which a ramp counts as finished (rad/s at the motor, 1 rpm). */
#define STOP_SPEED_RAD_S 0.105
/* Structural damping of the compliant shaft, fraction of critical. */
#define SHAFT_DAMPING_RATIO 0.02

const char *plant_strerror(plant_err_t e)
{
    switch (e) {
    case PLANT_OK:
        return "ok";
    case PLANT_E_CONFIG:
        return "plant configuration out of range";
    case PLANT_E_RANGE:
        return "argument out of range";
    }
    return "unknown plant error";
}

/* ---- Small helpers ------------------------------------------------------------------------- */

/* splitmix64: deterministic, seeded per plant (no globals). */
uint64_t plant_rng_next(uint64_t *s)
{
    uint64_t z = (*s += 0x9E3779B97F4A7C15ull);
    z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ull;
    z = (z ^ (z >> 27)) * 0x94D049BB133111EBull;
    return z ^ (z >> 31);
}

/* Uniform in [-1, 1). */
static double rng_sym(uint64_t *s)
{
    return (double)(plant_rng_next(s) >> 11) * (2.0 / 9007199254740992.0) - 1.0;
}

static double clamp(double x, double lo, double hi)
{
    return x < lo ? lo : (x > hi ? hi : x);
}

static double sgn(double x)
{
    return (x > 0.0) - (x < 0.0);
}

static int powered(plant_cia402_state_t s)
{
    return s == PLANT_ST_OPERATION_ENABLED || s == PLANT_ST_QUICK_STOP_ACTIVE ||
           s == PLANT_ST_FAULT_REACTION;
}

/* ---- Configuration ------------------------------------------------------------------------- */

static plant_err_t config_check(const plant_config_t *c)
{
    const cfg_drive_t *d = &c->drive;
    if (!(c->period_s > 0.0) || c->substeps < 1 || c->substeps > 1000)
        return PLANT_E_CONFIG;
    if (!(d->encoder_counts_per_rev > 0.0) || !(c->train.motor.torque_constant_Nm_A > 0.0) ||
        !(c->train.motor.torque_rated_Nm > 0.0) || !(c->train.motor.torque_rms_limit_Nm > 0.0))
        return PLANT_E_CONFIG;
    if (!(d->vel_ti_s > 0.0) || !(d->i2t_time_constant_s > 0.0) || !(d->current_bandwidth_hz > 0.0))
        return PLANT_E_CONFIG;
    if (d->backlash_rad > 0.0 && !(d->stiffness_Nm_rad > 0.0))
        return PLANT_E_CONFIG; /* backlash needs a spring to close against */
    if (c->n_force < 0 || c->n_force > PLANT_MAX_FORCE_POINTS)
        return PLANT_E_CONFIG;
    if (d->delay_s < 0.0 || d->delay_s * c->substeps / c->period_s > PLANT_MAX_DELAY_SUBSTEPS)
        return PLANT_E_CONFIG;
    if (c->frame.stiffness_N_m < 0.0 || c->workpiece_stiffness_N_m < 0.0)
        return PLANT_E_CONFIG;
    return PLANT_OK;
}

plant_err_t plant_config_set_force(plant_config_t *c, int n, const double *h_m, const double *F_N)
{
    if (n < 0 || n > PLANT_MAX_FORCE_POINTS)
        return PLANT_E_RANGE;
    for (int i = 1; i < n; i++)
        if (!(h_m[i] < h_m[i - 1]))
            return PLANT_E_RANGE;
    c->n_force = n;
    for (int i = 0; i < n; i++) {
        c->force_h_m[i] = h_m[i];
        c->force_N[i] = F_N[i];
    }
    c->contact_height_m = n > 0 ? h_m[0] : 0.0;
    return PLANT_OK;
}

plant_err_t plant_config_from_cfg(plant_config_t *out, const cfg_press_t *cfg)
{
    memset(out, 0, sizeof *out);
    out->mech = cfg->mech;
    out->train = cfg->train;
    out->drive = cfg->drive;
    out->period_s = cfg->runtime.period_s;
    out->substeps = (int)lround(cfg->drive.loop_rate_hz * cfg->runtime.period_s);
    out->initial_crank_angle_rad = -M_PI;
    out->encoder_offset_counts = 0;
    out->workpiece_stiffness_N_m = PLANT_UNLOADING_STIFFNESS_N_M;
    out->faults.force_scale = 1.0;
    out->faults.seed = 1;
    out->faults.tonnage_gain_error_pct = -1.0;
    out->faults.tonnage_noise_N = 1000.0;
    /* The stages' springs and play lumped at the crank with the [drive] ones (plant.h). */
    out->drive.stiffness_Nm_rad = drv_stiffness_at_crank(&cfg->train, cfg->drive.stiffness_Nm_rad);
    out->drive.backlash_rad = drv_backlash_at_crank(&cfg->train, cfg->drive.backlash_rad);
    out->frame = cfg->frame;
    out->friction = cfg->friction;
    out->sensors = cfg->sensors;
    return config_check(out);
}

void plant_config_without(plant_config_t *c, unsigned bits)
{
    if (bits & PLANT_REAL_COMPLIANCE)
        c->drive.stiffness_Nm_rad = 0.0, c->drive.backlash_rad = 0.0;
    if (bits & PLANT_REAL_BACKLASH)
        c->drive.backlash_rad = 0.0;
    if (bits & PLANT_REAL_FRAME)
        c->frame.stiffness_N_m = 0.0;
    if (bits & PLANT_REAL_FRICTION)
        memset(&c->friction, 0, sizeof c->friction);
    if (bits & PLANT_REAL_DELAY)
        c->drive.delay_s = 0.0;
    if (bits & PLANT_REAL_VOLTAGE)
        c->drive.dc_bus_V = 0.0;
    if (bits & PLANT_REAL_FEEDBACK)
        c->drive.speed_filter_s = 0.0;
    if (bits & PLANT_REAL_RAM_SCALE)
        memset(&c->sensors, 0, sizeof c->sensors);
    if (bits & PLANT_REAL_COGGING)
        c->train.motor.cogging_Nm = 0.0;
    if (bits & PLANT_REAL_TONNAGE)
        c->faults.tonnage_gain_error_pct = 0.0, c->faults.tonnage_noise_N = 0.0;
}

void plant_config_ideal(plant_config_t *c)
{
    plant_config_without(c, PLANT_REAL_ALL);
}

unsigned plant_real_bit(const char *name)
{
    static const struct {
        const char *name;
        unsigned bit;
    } t[] = {{"compliance", PLANT_REAL_COMPLIANCE}, {"backlash", PLANT_REAL_BACKLASH},
             {"frame", PLANT_REAL_FRAME},           {"friction", PLANT_REAL_FRICTION},
             {"delay", PLANT_REAL_DELAY},           {"voltage", PLANT_REAL_VOLTAGE},
             {"feedback", PLANT_REAL_FEEDBACK},     {"ram-scale", PLANT_REAL_RAM_SCALE},
             {"cogging", PLANT_REAL_COGGING},       {"tonnage", PLANT_REAL_TONNAGE}};
    for (size_t i = 0; i < sizeof t / sizeof t[0]; i++)
        if (strcmp(name, t[i].name) == 0)
            return t[i].bit;
    return 0;
}

/* ---- Encoder counts ------------------------------------------------------------------------ */

static int64_t counts64(const plant_t *p, double phi_rad)
{
    return (int64_t)llround(phi_rad * p->counts_per_rad) + p->cfg.encoder_offset_counts;
}

static int32_t wrap32(int64_t c)
{
    return (int32_t)(uint32_t)(uint64_t)c;
}

/* The motor angle of a (wrapped) count value, taking the turn nearest to phi_near. */
static double motor_from_counts(const plant_t *p, int32_t c, double phi_near)
{
    int64_t n = counts64(p, phi_near);
    int32_t d = (int32_t)((uint32_t)c - (uint32_t)(uint64_t)n);
    return (double)(n + d - p->cfg.encoder_offset_counts) * p->rad_per_count;
}

int32_t plant_counts_from_crank(const plant_t *p, double theta_rad)
{
    return wrap32(counts64(p, theta_rad * p->ratio));
}

double plant_crank_from_counts(const plant_t *p, int32_t counts, double theta_near_rad)
{
    return motor_from_counts(p, counts, theta_near_rad * p->ratio) / p->ratio;
}

/* ---- Workpiece ----------------------------------------------------------------------------- */

/* The scenario's force at height s: piecewise linear over decreasing heights, 0 outside. *seg is
 * the segment of the last call: the ram moves little per sub-step, so it is usually the one
 * the binary search would find (the only lo with h[lo] >= s > h[lo + 1]) and the search is
 * skipped. */
static double force_curve(const plant_config_t *c, double s, int *seg)
{
    int n = c->n_force;
    if (n < 2 || s > c->force_h_m[0] || s < c->force_h_m[n - 1])
        return 0.0;
    int lo = *seg, hi = lo + 1;
    if (!(lo >= 0 && hi < n && s <= c->force_h_m[lo] && s > c->force_h_m[hi])) {
        lo = 0, hi = n - 1; /* binary search: bounded work in the cycle */
        while (hi - lo > 1) {
            int mid = (lo + hi) / 2;
            if (s <= c->force_h_m[mid])
                lo = mid;
            else
                hi = mid;
        }
        *seg = lo;
    }
    double u = (c->force_h_m[lo] - s) / (c->force_h_m[lo] - c->force_h_m[hi]);
    return c->force_N[lo] + u * (c->force_N[hi] - c->force_N[lo]);
}

static void new_blank(plant_t *p, double s)
{
    p->wp_in_stroke = 1;
    p->wp_s_min = s;
    p->wp_F_min = 0.0;
    p->wp_factor = 1.0 + p->cfg.faults.scatter_pct / 100.0 * rng_sym(&p->rng);
    p->wp_blanks++;
    if (p->cfg.faults.double_blank_at_stroke != 0 &&
        p->wp_blanks == p->cfg.faults.double_blank_at_stroke)
        p->wp_factor *= 2.0; /* two blanks on top of each other: twice the force */
}

/* Loading along the scenario below the lowest point reached; elastic unloading above it. */
static double workpiece_force(plant_t *p, double s)
{
    const plant_config_t *c = &p->cfg;
    if (c->n_force < 2 || s > c->contact_height_m) {
        p->wp_in_stroke = 0;
        return 0.0;
    }
    if (!p->wp_in_stroke)
        new_blank(p, c->contact_height_m);
    if (s <= p->wp_s_min) {
        double k = c->faults.no_blank ? 0.0 : c->faults.force_scale * p->wp_factor;
        p->wp_s_min = s;
        p->wp_F_min = k * force_curve(c, s, &p->wp_seg);
        return p->wp_F_min;
    }
    double F = p->wp_F_min - c->workpiece_stiffness_N_m * (s - p->wp_s_min);
    return F > 0.0 ? F : 0.0;
}

/* ---- Mechanics ----------------------------------------------------------------------------- */

/* The model's terms at one crank angle: one evaluation per sub-step. */
typedef struct mech_terms {
    double M, dM, G, Fs; /* M(theta), M'(theta), G(theta), F ds/dtheta (Eq. 7, 26-27) */
} mech_terms_t;

/* The mechanism's terms from the per-angle ones (dyn_terms) under ram force F. */
static void mech_terms(const dyn_terms_t *d, double F, mech_terms_t *t)
{
    t->M = d->M_kgm2;
    t->dM = d->dM_kgm2_rad;
    t->G = d->G_Nm;
    t->Fs = F * d->ds_m_rad;
}

/* Symplectic Euler in the generalised momentum p = (M + B) w (plant.h):
 * p+ = p + dt (p+^2 M' / (2 (M + B)^2) - G + Q + F s'), the root of a p+^2 - p+ + b = 0 that
 * tends to b as a -> 0, written 2b / (1 + sqrt(1 - 4ab)) (no cancellation); then
 * theta+ = theta + dt p+ / (M + B). Returns the speed p+ / (M + B) the angle moved with. */
static double symplectic_step(const mech_terms_t *t, double B, double Q, double dt, double *theta,
                              double *p)
{
    double Mt = t->M + B;
    double a = dt * t->dM / (2.0 * Mt * Mt), b = *p + dt * (Q + t->Fs - t->G);
    double disc = 1.0 - 4.0 * a * b;
    double p1 = disc > 0.0 ? 2.0 * b / (1.0 + sqrt(disc)) : b;
    double w = p1 / Mt;
    *p = p1;
    *theta += dt * w;
    return w;
}

void plant_mech_step(const dyn_params_t *m, double *theta, double *p, double tau_Nm, double force_N,
                     double dt_s)
{
    dyn_terms_t d;
    dyn_terms(m, *theta, &d);
    mech_terms_t t;
    mech_terms(&d, force_N, &t);
    (void)symplectic_step(&t, 0.0, tau_Nm, dt_s, theta, p);
}

/* drv_crank_torque() of the plant's train; br (may be NULL) receives its branch. */
static double crank_torque(const plant_t *p, double w, double al, double tau_m, drv_branch_t *br)
{
    return drv_prep_crank_torque(&p->train_prep, w, al, tau_m, br);
}

/* The rigid train's crank torque in its power-flow branch: drv_crank_torque(w, al, tau_m) =
 * A - B al. Newton on M al + M' w^2 / 2 + G - F s' = A - B al (from the last sub-step's al), B
 * from a secant over al .. al + 1. */
static void train_branch(const plant_t *p, const mech_terms_t *t, double w, double tau_m, double *A,
                         double *B)
{
    double h = 0.5 * t->dM * w * w + t->G - t->Fs, al = p->al_c;
    drv_branch_t br;
    double t0 = crank_torque(p, w, al, tau_m, &br);
    /* Within one branch the torque is exactly linear in al, so Newton's first step lands on the
     * solution and the next iterations give back the same A and B (to rounding). When the branch
     * at al holds over all the loop below would look at (al .. al + 1 and next .. next + 1), that
     * first step is the answer: one evaluation instead of the loop's two to six (usually four). */
    double A1 = t0 + br.inertia_kgm2 * al;
    double al1 = (A1 - h) / (t->M + br.inertia_kgm2);
    double lo = al < al1 ? al : al1, hi = (al < al1 ? al1 : al) + 1.0;
    if (lo >= br.al_lo_rad_s2 && hi <= br.al_hi_rad_s2) {
        *A = A1;
        *B = br.inertia_kgm2;
        return;
    }
    for (int it = 0; it < 3; it++) {
        if (it > 0)
            t0 = crank_torque(p, w, al, tau_m, NULL);
        *B = t0 - crank_torque(p, w, al + 1.0, tau_m, NULL);
        *A = t0 + *B * al;
        double next = (*A - h) / (t->M + *B);
        double d = next - al;
        al = next;
        if (fabs(d) <= 1e-9 * (1.0 + fabs(al)))
            break;
    }
}

/* Motor-side acceleration (in crank units) of the compliant train: the motor, rotor and stages
 * drive the shaft torque tau_s at the crank end: drv_motor_torque(w, al, tau_s) = tau_m. */
static double accel_motor_side(const plant_t *p, double w, double tau_m, double tau_s, double al)
{
    for (int it = 0; it < 3; it++) {
        double t0 = drv_motor_torque(&p->cfg.train, w, al, tau_s);
        double slope = drv_motor_torque(&p->cfg.train, w, al + 1.0, tau_s) - t0;
        double next = al - (t0 - tau_m) / slope;
        double d = next - al;
        al = next;
        if (fabs(d) <= 1e-9 * (1.0 + fabs(al)))
            break;
    }
    return al;
}

/* Regularisation of friction's sign at rest (plant.h): crank rad/s, ram m/s. */
#define FRICTION_W_EPS 2e-3
#define FRICTION_V_EPS 2e-4

double plant_friction_torque(const plant_config_t *c, double w, double force_N, double ds_m_rad)
{
    const cfg_friction_t *f = &c->friction;
    double tc = f->crank_coulomb_Nm + f->crank_load_m * fabs(force_N);
    if (f->crank_breakaway_Nm > f->crank_coulomb_Nm && f->crank_stribeck_rad_s > 0.0) {
        double u = w / f->crank_stribeck_rad_s;
        tc += (f->crank_breakaway_Nm - f->crank_coulomb_Nm) * exp(-u * u);
    }
    double tau = tc * tanh(w / FRICTION_W_EPS) + f->crank_viscous_Nms_rad * w;
    double v = ds_m_rad * w;
    double Fg = f->guide_coulomb_N * tanh(v / FRICTION_V_EPS) + f->guide_viscous_Ns_m * v;
    return -(tau + Fg * ds_m_rad);
}

/* Advances the train by one sub-step under electromagnetic torque tau_em; the brake (power stage
 * off) is Coulomb friction that stops and then holds the motor shaft. */
static void mech_substep(plant_t *p, double tau_em, int brake)
{
    const double dt = p->dt_s, n = p->ratio;
    /* One geometry evaluation: the true height (kinematic + the frame's stretch under the last
     * sub-step's force) for the workpiece, then the terms under its force. */
    dyn_terms_t d;
    dyn_terms(&p->mech_true, p->theta_c, &d);
    double kf = p->cfg.frame.stiffness_N_m;
    p->s_true = d.s_m + (kf > 0.0 ? p->force_N / kf : 0.0);
    p->force_N = workpiece_force(p, p->s_true);
    double tau_b = brake ? -sgn(p->w_m) * p->brake_torque_Nm : 0.0;
    const drv_motor_t *mo = &p->cfg.train.motor;
    double tau_cog =
        mo->cogging_Nm > 0.0 ? mo->cogging_Nm * sin(mo->cogging_per_rev * p->phi_m) : 0.0;
    p->tau_fric = plant_friction_torque(&p->cfg, p->w_c, p->force_N, d.ds_m_rad);
    mech_terms_t t;
    mech_terms(&d, p->force_N, &t);
    if (!p->compliant) {
        double A = 0.0, B = 0.0, w_old = p->w_c, th_old = p->theta_c;
        train_branch(p, &t, w_old, tau_em + tau_b + tau_cog, &A, &B);
        A += p->tau_fric;
        /* A branch change changes the momentum's inertia: keep the speed continuous. */
        if (B != p->B_c)
            p->p_c *= (t.M + B) / (t.M + p->B_c);
        p->B_c = B;
        double w = symplectic_step(&t, B, A, dt, &p->theta_c, &p->p_c);
        if (brake && (w_old == 0.0 || w_old * w <= 0.0)) {
            w = 0.0; /* the brake holds (its torque exceeds any load on this press) */
            p->p_c = 0.0;
            p->theta_c = th_old;
        }
        p->al_c = (w - w_old) / dt;
        p->w_c = w;
        p->w_m = n * p->w_c;
        p->phi_m = n * p->theta_c;
        return;
    }
    /* Two-mass train: spring (with backlash dead band) between the motor side and the crank. */
    double z = p->phi_m / n - p->theta_c, half = 0.5 * p->cfg.drive.backlash_rad;
    double zd = fabs(z) <= half ? 0.0 : z - sgn(z) * half;
    double tau_s = p->cfg.drive.stiffness_Nm_rad * zd;
    if (zd != 0.0)
        tau_s += p->shaft_damping_Nms * (p->w_m / n - p->w_c);
    p->w_c = symplectic_step(&t, 0.0, tau_s + p->tau_fric, dt, &p->theta_c, &p->p_c);
    double al_m = n * accel_motor_side(p, p->w_m / n, tau_em + tau_b + tau_cog, tau_s, p->al_c);
    double wm_new = p->w_m + al_m * dt;
    if (brake && (p->w_m == 0.0 || p->w_m * wm_new <= 0.0))
        wm_new = 0.0, al_m = 0.0;
    p->al_c = al_m / n; /* Newton start for the motor side next time */
    p->w_m = wm_new;
    p->phi_m += wm_new * dt;
}

/* ---- Drive --------------------------------------------------------------------------------- */

double plant_torque_envelope(const plant_config_t *c, double w_motor_rad_s)
{
    return drv_torque_available(&c->train.motor, c->drive.torque_limit_Nm, c->drive.dc_bus_V,
                                w_motor_rad_s, 1);
}

double plant_braking_envelope(const plant_config_t *c, double w_motor_rad_s)
{
    return drv_torque_available(&c->train.motor, c->drive.torque_limit_Nm, c->drive.dc_bus_V,
                                w_motor_rad_s, 0);
}

static void apply_mismatch(plant_t *p)
{
    double k = 1.0 + p->cfg.faults.mismatch_pct / 100.0;
    p->mech_true = p->cfg.mech;
    p->mech_true.m1_kg *= k;
    p->mech_true.I1_kgm2 *= k;
    p->mech_true.m2_kg *= k;
    p->mech_true.I2_kgm2 *= k;
    p->mech_true.m3_kg *= k;
}

plant_err_t plant_init(plant_t *p, const plant_config_t *cfg)
{
    plant_err_t e = config_check(cfg);
    if (e != PLANT_OK)
        return e;
    memset(p, 0, sizeof *p);
    p->cfg = *cfg;
    apply_mismatch(p);
    p->ratio = drv_ratio_total(&cfg->train);
    drv_prep_init(&p->train_prep, &cfg->train);
    p->dt_s = cfg->period_s / cfg->substeps;
    p->speed_limit_rad_s = cfg->drive.speed_limit_rpm / DRV_RPM_PER_RAD_S;
    p->vel_ki_Nm_rad = cfg->drive.vel_kp_Nms / cfg->drive.vel_ti_s;
    p->i2t_rate = p->dt_s / cfg->drive.i2t_time_constant_s;
    p->counts_per_rad = cfg->drive.encoder_counts_per_rev / (2.0 * M_PI);
    p->rad_per_count = 1.0 / p->counts_per_rad;
    p->torque_per_mille_Nm = cfg->train.motor.torque_rated_Nm / 1000.0;
    p->cur_alpha = 1.0 - exp(-2.0 * M_PI * cfg->drive.current_bandwidth_hz * p->dt_s);
    p->brake_torque_Nm = PLANT_BRAKE_TORQUE_FACTOR * cfg->train.motor.torque_peak_Nm;
    p->compliant = cfg->drive.stiffness_Nm_rad > 0.0;
    p->shaft_damping_Nms =
        2.0 * SHAFT_DAMPING_RATIO * sqrt(cfg->drive.stiffness_Nm_rad * dyn_isys_eq8(&cfg->mech));
    p->theta_c = cfg->initial_crank_angle_rad;
    p->phi_m = p->ratio * p->theta_c;
    p->p_ref_prev = p->p_ref_end = p->p_ref = p->phi_m;
    p->state = PLANT_ST_NOT_READY;
    p->mode = PLANT_MODE_CSP;
    p->rng = cfg->faults.seed;
    p->n_delay = (int)lround(cfg->drive.delay_s / p->dt_s);
    p->quantised = cfg->drive.speed_filter_s > 0.0;
    p->speed_beta = p->quantised ? 1.0 - exp(-p->dt_s / cfg->drive.speed_filter_s) : 1.0;
    p->phi_fb_prev = p->phi_m;
    p->rng_gauge = cfg->faults.seed ^ 0x9E3779B97F4A7C15ull;
    double s = kin_s(&p->mech_true.kin, p->theta_c);
    p->s_true = s;
    if (cfg->n_force >= 2 && s <= cfg->contact_height_m)
        new_blank(p, s);
    return PLANT_OK;
}

void plant_fini(plant_t *p)
{
    (void)p; /* nothing allocated */
}

void plant_set_faults(plant_t *p, const plant_faults_t *f)
{
    p->cfg.faults = *f;
    apply_mismatch(p);
    /* New masses change the momentum's inertia: keep the speed continuous. */
    p->p_c = (dyn_inertia(&p->mech_true, p->theta_c) + p->B_c) * p->w_c;
}

plant_cia402_state_t plant_state(const plant_t *p)
{
    return p->state;
}

double plant_crank_angle(const plant_t *p)
{
    return p->theta_c;
}

/* A fault detected by the drive: taken by the state machine at its next evaluation (the first
 * one detected wins; none while a fault is already being handled). */
static void detect(plant_t *p, uint16_t code)
{
    if (p->fault_pending == 0 && p->state != PLANT_ST_FAULT && p->state != PLANT_ST_FAULT_REACTION)
        p->fault_pending = code;
}

void plant_raise_fault(plant_t *p, uint16_t code)
{
    detect(p, code != 0 ? code : PLANT_ERR_INJECTED);
}

/* Whether the cause of the latched fault has gone (fault reset may be accepted). */
static int cause_gone(const plant_t *p, int fresh)
{
    switch (p->error_code) {
    case PLANT_ERR_I2T:
        return p->i2t < PLANT_I2T_WARNING;
    case PLANT_ERR_OVERSPEED:
        return fabs(p->w_m) * DRV_RPM_PER_RAD_S < p->cfg.drive.overspeed_rpm;
    case PLANT_ERR_PD_LOSS:
        return fresh;
    default:
        return 1; /* following error (the reference restarts at the actual), injected */
    }
}

/* State machine evaluation and the entry actions of the new state. */
static void set_state(plant_t *p, plant_cia402_state_t next)
{
    plant_cia402_state_t old = p->state;
    if (next == old)
        return;
    if (next == PLANT_ST_FAULT_REACTION) {
        p->error_code = p->fault_pending;
        p->fault_pending = 0;
    }
    if (old == PLANT_ST_FAULT) {
        p->error_code = PLANT_ERR_NONE;
        p->fe_flag = 0;
    }
    if (next == PLANT_ST_QUICK_STOP_ACTIVE || next == PLANT_ST_FAULT_REACTION) {
        p->ramp_w = p->w_m;
        p->ramp_active = 1;
        p->ramp_done = 0;
    }
    if (next == PLANT_ST_OPERATION_ENABLED || !powered(next)) {
        p->ramp_active = 0;
        p->ramp_done = 0;
    }
    if (!powered(next)) {
        p->vel_int = 0.0;
        p->tau_ref = p->tau_em = 0.0;
        memset(p->tau_delay, 0, sizeof p->tau_delay);
    }
    if (next == PLANT_ST_OPERATION_ENABLED) {
        /* Bumpless: the reference starts at the actual position. */
        p->p_ref_prev = p->p_ref_end = p->p_ref = p->phi_m;
        p->last_target_step = 0.0;
        p->ref_was_fresh = 0;
        p->vel_int = powered(old) ? p->vel_int : 0.0;
    }
    p->state = next;
}

/* The drive's position feedback: the true motor angle, or (quantised) its encoder counts; with
 * the injected noise. */
static double feedback_angle(plant_t *p, double noise_rad)
{
    double phi =
        p->quantised ? floor(p->phi_m * p->counts_per_rad + 0.5) * p->rad_per_count : p->phi_m;
    return phi + (noise_rad > 0.0 ? noise_rad * rng_sym(&p->rng) : 0.0);
}

/* The drive's speed: the true one, or the counts' difference per sub-step, filtered. */
static void update_speed_feedback(plant_t *p, double phi_fb)
{
    if (p->quantised)
        p->w_fb += p->speed_beta * ((phi_fb - p->phi_fb_prev) / p->dt_s - p->w_fb);
    else
        p->w_fb = p->w_m;
    p->phi_fb_prev = phi_fb;
}

/* The ram scale's reading in nm of true height s: its noise and the injected one, rounded to
 * its resolution. */
static double ram_scale_nm(plant_t *p, double s)
{
    const cfg_sensors_t *se = &p->cfg.sensors;
    double x = s;
    if (se->ram_scale_noise_m > 0.0) {
        /* Counter-based: the noise of the master's cycle k is a function of (seed, k) alone, so
         * that two runs agree sample for sample even when one of them ran a different number of
         * cycles before the master's first frame came (lost start-up frames in lockstep). */
        uint64_t st = p->cfg.faults.seed ^ (p->last_rx_cycle * 0xD1B54A32D192ED03ull);
        x += se->ram_scale_noise_m * rng_sym(&st);
    }
    if (p->cfg.faults.ram_noise_nm > 0.0)
        x += p->cfg.faults.ram_noise_nm * 1e-9 * rng_sym(&p->rng);
    if (se->ram_scale_resolution_m > 0.0)
        x = floor(x / se->ram_scale_resolution_m + 0.5) * se->ram_scale_resolution_m;
    return x * 1e9;
}

/* Velocity PI with conditional integration (no wind-up while the torque is limited). */
static double velocity_pi(plant_t *p, double w_ref, double tau_ff, double tau_max_pos,
                          double tau_max_neg)
{
    const cfg_drive_t *d = &p->cfg.drive;
    double e = w_ref - p->w_fb;
    double u = d->vel_kp_Nms * e + p->vel_int + tau_ff;
    double sat = clamp(u, -tau_max_neg, tau_max_pos);
    if (sat == u || sgn(e) != sgn(u))
        p->vel_int += p->vel_ki_Nm_rad * e * p->dt_s;
    else
        p->limited = 1;
    return sat;
}

/* One sub-step of the cascade: the torque command for this sub-step. */
static double cascade(plant_t *p, double phi_fb)
{
    const cfg_drive_t *d = &p->cfg.drive;
    const double rpc = p->rad_per_count, tpm = p->torque_per_mille_Nm;
    double w_lim = p->speed_limit_rad_s;
    double env = plant_torque_envelope(&p->cfg, p->w_m);
    double brk = plant_braking_envelope(&p->cfg, p->w_m);
    /* Motoring torque (same sign as the speed) is held to the envelope, braking to its own. */
    double tmax_pos = p->w_m > 0.0 ? env : brk;
    double tmax_neg = p->w_m < 0.0 ? env : brk;
    double tau_ff = p->rx.torque_offset * tpm;
    if (p->state != PLANT_ST_OPERATION_ENABLED) {
        /* Quick stop / fault reaction: velocity ramp to standstill at the quick-stop deceleration,
         * the position loop and the master's feedforward are off. */
        double dv = d->quick_stop_decel_rad_s2 * p->dt_s;
        p->ramp_w = fabs(p->ramp_w) <= dv ? 0.0 : p->ramp_w - sgn(p->ramp_w) * dv;
        return velocity_pi(p, p->ramp_w, 0.0, tmax_pos, tmax_neg);
    }
    double w_ref;
    switch (p->mode) {
    case PLANT_MODE_CST: {
        double t = (p->rx.target_torque + p->rx.torque_offset) * tpm;
        double sat = clamp(t, -tmax_neg, tmax_pos);
        if (sat != t)
            p->limited = 1;
        return sat;
    }
    case PLANT_MODE_CSV:
        w_ref = (p->rx.target_velocity + (double)p->rx.velocity_offset) * rpc;
        break;
    default: /* CSP */
        w_ref = d->pos_kp_1_s * (p->p_ref - phi_fb) + p->rx.velocity_offset * rpc;
        break;
    }
    if (fabs(w_ref) > w_lim) {
        w_ref = sgn(w_ref) * w_lim;
        p->limited = 1;
    }
    return velocity_pi(p, w_ref, tau_ff, tmax_pos, tmax_neg);
}

/* Phase: take this cycle's outputs (or hold the last ones) and move the CSP reference. */
static int process_inputs(plant_t *p, const plant_rx_t *rx)
{
    int fresh = rx != NULL;
    if (fresh) {
        p->rx = *rx;
        p->last_rx_cycle = rx->cycle;
        p->missed_in_row = 0;
        if (rx->modes_of_operation == PLANT_MODE_CSP || rx->modes_of_operation == PLANT_MODE_CSV ||
            rx->modes_of_operation == PLANT_MODE_CST)
            p->mode = rx->modes_of_operation;
    } else {
        p->frames_missed++;
        p->missed_in_row++;
    }
    return fresh;
}

static void update_reference(plant_t *p, int fresh)
{
    if (p->state != PLANT_ST_OPERATION_ENABLED || p->mode != PLANT_MODE_CSP) {
        p->p_ref_prev = p->p_ref_end = p->p_ref = p->phi_m; /* track: bumpless switch to CSP */
        p->last_target_step = 0.0;
        p->ref_was_fresh = 0;
        return;
    }
    p->p_ref_prev = p->p_ref_end;
    if (fresh)
        p->p_ref_end = motor_from_counts(p, p->rx.target_position, p->p_ref_end);
    else
        p->p_ref_end += p->last_target_step; /* extrapolate over a missing frame */
    /* Only two frames in a row give the master's speed: the first frame after missing ones
     * carries the correction of the extrapolation as well (0 when it overshot by a step), and
     * extrapolating the next gap with that would hold the axis back, or stop it, and leave a
     * jump for its position loop to catch up at the torque limit. */
    if (fresh && p->ref_was_fresh)
        p->last_target_step = p->p_ref_end - p->p_ref_prev;
    p->ref_was_fresh = fresh;
}

static uint16_t statusword(const plant_t *p, double fe_rad)
{
    uint16_t sw = plant_cia402_state_bits(p->state) | PLANT_SW_REMOTE;
    if (p->state != PLANT_ST_NOT_READY && p->state != PLANT_ST_SWITCH_ON_DISABLED &&
        p->state != PLANT_ST_FAULT)
        sw |= PLANT_SW_VOLTAGE_ENABLED;
    if (p->i2t > PLANT_I2T_WARNING)
        sw |= PLANT_SW_WARNING;
    if (p->limited)
        sw |= PLANT_SW_INTERNAL_LIMIT;
    if (p->state == PLANT_ST_OPERATION_ENABLED)
        sw |= PLANT_SW_FOLLOWS;
    if (p->fe_flag)
        sw |= PLANT_SW_FOLLOWING_ERROR;
    /* Target reached: at standstill with the following error within 1 % of the window, or a
     * finished quick stop. */
    int still = fabs(p->w_m) < STOP_SPEED_RAD_S;
    if ((p->state == PLANT_ST_OPERATION_ENABLED && still &&
         fabs(fe_rad) < 0.01 * p->cfg.drive.following_error_window_rad) ||
        (p->state == PLANT_ST_QUICK_STOP_ACTIVE && p->ramp_done))
        sw |= PLANT_SW_TARGET_REACHED;
    return sw;
}

static int16_t per_mille(double tau_Nm, double tpm)
{
    return (int16_t)lround(clamp(tau_Nm / tpm, -32768.0, 32767.0));
}

void plant_step(plant_t *p, const plant_rx_t *rx, plant_tx_t *tx, plant_truth_t *truth)
{
    const plant_config_t *c = &p->cfg;
    const cfg_drive_t *d = &c->drive;
    const int N = c->substeps;
    p->cycles++;
    p->limited = 0;

    /* process_inputs: fresh outputs or the last ones held; a missing frame is counted. */
    uint16_t cw_prev = p->rx.controlword;
    int fresh = process_inputs(p, rx);

    /* check_for_faults (cycle level): process-data loss while enabled, injected faults. */
    if (!fresh && p->state == PLANT_ST_OPERATION_ENABLED && p->missed_in_row >= d->pd_loss_cycles)
        detect(p, PLANT_ERR_PD_LOSS);
    if (c->faults.fault_at_cycle != 0 && p->cycles == c->faults.fault_at_cycle)
        detect(p, c->faults.fault_code != 0 ? c->faults.fault_code : PLANT_ERR_INJECTED);

    /* state machine: controlword and events (CiA 402 transitions in plant.h). */
    plant_cia402_events_t ev = {p->fault_pending != 0, p->ramp_done, p->ramp_done,
                                cause_gone(p, fresh)};
    set_state(p, plant_cia402_next(p->state, p->rx.controlword, fresh ? cw_prev : p->rx.controlword,
                                   &ev));

    /* get_pos_cmds: the CSP reference of this cycle. */
    update_reference(p, fresh);

    /* sub-steps: cascade, delay, current loop, mechanics, fast fault checks. */
    double phi_start = p->phi_m, tau_sum = 0.0;
    double noise_rad = c->faults.encoder_noise_counts * p->rad_per_count;
    double w_over = d->overspeed_rpm / DRV_RPM_PER_RAD_S;
    double Trms = c->train.motor.torque_rms_limit_Nm;
    double Kt = c->train.motor.torque_constant_Nm_A, R3 = 3.0 * c->train.motor.resistance_ohm;
    double phi_fb;
    p->bus_energy_J = 0.0;
    for (int i = 0; i < N; i++) {
        int on = powered(p->state);
        /* The reference at this sub-step's start, where the feedback is sampled. */
        p->p_ref = p->p_ref_prev + (p->p_ref_end - p->p_ref_prev) * (double)i / N;
        phi_fb = feedback_angle(p, noise_rad);
        update_speed_feedback(p, phi_fb);
        if (on) {
            p->tau_ref = cascade(p, phi_fb);
            double tau_cmd = p->tau_ref;
            if (p->n_delay > 0) { /* the command computed n_delay sub-steps ago acts now */
                tau_cmd = p->tau_delay[p->i_delay];
                p->tau_delay[p->i_delay] = p->tau_ref;
                p->i_delay = (p->i_delay + 1) % p->n_delay;
            }
            p->tau_em += p->cur_alpha * (tau_cmd - p->tau_em);
        }
        mech_substep(p, p->tau_em, !on);
        tau_sum += p->tau_em;
        double I = p->tau_em / Kt;
        p->bus_energy_J += (p->tau_em * p->w_m + R3 * I * I) * p->dt_s;
        if (fabs(p->w_m) > w_over)
            detect(p, PLANT_ERR_OVERSPEED);
        double q = p->tau_em / Trms;
        p->i2t += p->i2t_rate * (q * q - p->i2t);
        if (p->i2t >= 1.0)
            detect(p, PLANT_ERR_I2T);
    }

    /* The ramp is done when its reference is at zero and the motor has come to rest (judged at
     * the cycle's end, after the velocity loop's undershoot). */
    if (p->ramp_active && p->ramp_w == 0.0 && fabs(p->w_m) < STOP_SPEED_RAD_S)
        p->ramp_done = 1;

    /* check_for_faults (end of cycle): following error against the window (CSP). */
    p->p_ref = p->p_ref_end;
    phi_fb = feedback_angle(p, noise_rad);
    int csp = p->state == PLANT_ST_OPERATION_ENABLED && p->mode == PLANT_MODE_CSP;
    double fe = csp ? p->p_ref - phi_fb : 0.0;
    if (!csp) /* the reference follows the actual position: a switch to CSP is bumpless */
        p->p_ref_prev = p->p_ref_end = p->p_ref = p->phi_m;
    if (csp && fabs(fe) > d->following_error_window_rad) {
        detect(p, PLANT_ERR_FOLLOWING);
        p->fe_flag = 1;
    }
    ev.fault = p->fault_pending != 0;
    ev.reaction_done = ev.stopped = p->ramp_done;
    set_state(p, plant__cia402_events(p->state, &ev));

    /* update_status: DriveInputs and the truth. */
    double s_kin = kin_s(&p->mech_true.kin, p->theta_c);
    double kf = c->frame.stiffness_N_m, s = s_kin + (kf > 0.0 ? p->force_N / kf : 0.0);
    if (tx != NULL) {
        double ram_nm = ram_scale_nm(p, s);
        tx->cycle_echo = p->last_rx_cycle;
        tx->statusword = statusword(p, fe);
        tx->modes_display = p->mode;
        tx->error_code = p->error_code;
        tx->position_actual = wrap32(counts64(p, phi_fb));
        tx->velocity_actual =
            (int32_t)lround((p->phi_m - phi_start) / c->period_s * p->counts_per_rad);
        tx->torque_actual = per_mille(tau_sum / N, p->torque_per_mille_Nm);
        tx->following_error_actual =
            (int32_t)lround(clamp(fe * p->counts_per_rad, -2147483648.0, 2147483647.0));
        tx->ram_encoder_nm = (int32_t)lround(ram_nm);
        tx->drive_time_ns = p->cycles * (uint64_t)llround(c->period_s * 1e9);
        tx->frames_missed = p->frames_missed;
        const plant_faults_t *f = &c->faults;
        /* Counter-based noise, as the ram scale's: a function of (seed, master cycle) alone. */
        uint64_t gs = p->rng_gauge ^ (p->last_rx_cycle * 0xD1B54A32D192ED03ull);
        double g = p->force_N * (1.0 + f->tonnage_gain_error_pct / 100.0) +
                   (f->tonnage_noise_N > 0.0 ? f->tonnage_noise_N * rng_sym(&gs) : 0.0);
        tx->tonnage_N = f->no_tonnage ? 0 : (int32_t)lround(clamp(g, -2e9, 2e9));
        tx->tonnage_status = f->no_tonnage ? 0 : 1;
    }
    if (truth != NULL) {
        truth->cycle = p->last_rx_cycle;
        truth->sim_time_s = (double)p->cycles * c->period_s;
        truth->ram_height_m = s;
        truth->crank_angle_rad = p->theta_c;
        truth->crank_speed_rad_s = p->w_c;
        truth->forming_force_N = p->force_N;
        truth->motor_torque_Nm = p->tau_em;
        truth->motor_current_A = p->tau_em / c->train.motor.torque_constant_Nm_A;
        truth->motor_speed_rpm = p->w_m * DRV_RPM_PER_RAD_S;
        truth->i2t_ratio = p->i2t;
        truth->bus_power_W = p->bus_energy_J / c->period_s;
        truth->ram_height_kin_m = s_kin;
        truth->friction_torque_Nm = p->tau_fric;
        truth->motor_angle_rad = p->phi_m;
        truth->motor_torque_mean_Nm = tau_sum / N;
        truth->state = (int)p->state;
    }
}

void plant_missing_frame(plant_t *p, plant_tx_t *tx, plant_truth_t *truth)
{
    plant_step(p, NULL, tx, truth);
}
