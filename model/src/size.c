#include "press/size.h"

#include <ini.h>
#include <errno.h>
#include <math.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "press/dyn.h"
#include "press/ff.h"
#include "press/kin.h"

const char *size_strerror(size_err_t e)
{
    switch (e) {
    case SIZE_OK:
        return "ok";
    case SIZE_E_ARG:
        return "invalid argument (empty trace or a drive train without stages)";
    case SIZE_E_NOMEM:
        return "out of memory";
    case SIZE_E_PARSE:
        return "catalogue invalid";
    case SIZE_E_CAPACITY:
        return "more candidates than the output holds";
    }
    return "unknown error";
}

size_limits_t size_limits_default(void)
{
    size_limits_t l = {.torque_factor = SIZE_TORQUE_FACTOR,
                       .inertia_ratio_max = SIZE_INERTIA_RATIO_MAX};
    return l;
}

/* ---- the cycle ---------------------------------------------------------------------------- */

size_err_t size_trace_init(size_trace_t *tr, size_t n, double dt_s)
{
    memset(tr, 0, sizeof *tr);
    if (n < 2 || !(dt_s > 0.0))
        return SIZE_E_ARG;
    tr->s = calloc(n, sizeof *tr->s);
    if (tr->s == NULL)
        return SIZE_E_NOMEM;
    tr->n = n;
    tr->dt_s = dt_s;
    return SIZE_OK;
}

void size_trace_fini(size_trace_t *tr)
{
    free(tr->s);
    memset(tr, 0, sizeof *tr);
}

size_err_t size_trace_from_cam(size_trace_t *tr, const cfg_press_t *cfg, const cam_table_t *cam,
                               double dt_s)
{
    if (!(dt_s > 0.0) || !(cam->cycle_time_s > 0.0))
        return SIZE_E_ARG;
    size_t n = (size_t)llround(cam->cycle_time_s / dt_s);
    size_err_t e = size_trace_init(tr, n, dt_s);
    if (e != SIZE_OK)
        return e;
    for (size_t k = 0; k < n; k++) {
        cam_sample_t cs;
        ff_load_t ld;
        ff_at(cfg, cam, 0, (double)k * dt_s, &cs, &ld);
        size_sample_t *s = &tr->s[k];
        s->t_s = (double)k * dt_s;
        s->ram_height_m = cs.s_m;
        s->ram_speed_m_s = cs.v_m_s;
        s->ram_accel_m_s2 = cs.a_m_s2;
        s->crank_angle_rad = cs.theta_rad;
        s->crank_speed_rad_s = cs.w_rad_s;
        s->crank_accel_rad_s2 = cs.al_rad_s2;
        s->force_N = ld.force_N;
        s->crank_torque_Nm = ld.crank_torque_Nm;
        s->crank_power_W = ld.crank_power_W;
        s->motor_speed_rpm = ld.motor_speed_rpm;
        s->motor_torque_Nm = ld.motor_torque_Nm;
    }
    return SIZE_OK;
}

void size_trace_set_train(size_trace_t *tr, const drv_train_t *train)
{
    for (size_t k = 0; k < tr->n; k++) {
        size_sample_t *s = &tr->s[k];
        s->motor_speed_rpm = drv_motor_rpm(train, s->crank_speed_rad_s);
        s->motor_torque_Nm = drv_motor_torque(train, s->crank_speed_rad_s, s->crank_accel_rad_s2,
                                              s->crank_torque_Nm);
    }
}

double size_rms_torque(const size_trace_t *tr)
{
    /* Eq. 16 with equal time steps: sum tau_k^2 dt / (n dt). */
    double sum = 0.0;
    for (size_t k = 0; k < tr->n; k++)
        sum += tr->s[k].motor_torque_Nm * tr->s[k].motor_torque_Nm;
    return tr->n ? sqrt(sum / (double)tr->n) : 0.0;
}

/* ---- figures ------------------------------------------------------------------------------ */

size_err_t size_inertia(const cfg_press_t *cfg, size_inertia_t *out)
{
    const drv_train_t *t = &cfg->train;
    memset(out, 0, sizeof *out);
    if (t->n_stages < 1)
        return SIZE_E_ARG;
    int np = t->n_stages - 1; /* the pinion : crank stage */
    const drv_stage_t *p = &t->stage[np];
    out->isys_kgm2 = dyn_isys_eq8(&cfg->mech);
    /* Eq. 21: the crank's system inertia through the pinion stage, plus the pinion shaft. */
    out->pinion_kgm2 =
        drv_reflect_inertia(out->isys_kgm2, p->ratio, p->efficiency) + p->inertia_kgm2;
    /* Eq. 15, once per reducer stage towards the motor: J' = J / (n^2 eta) + J_g. */
    double J = out->pinion_kgm2;
    for (int k = np - 1; k >= 0; k--)
        J = drv_reflect_inertia(J, t->stage[k].ratio, t->stage[k].efficiency) +
            t->stage[k].inertia_kgm2;
    out->load_kgm2 = J;
    /* J_g: the reducer stages' own inertias at the motor shaft (without the pinion shaft, which
     * Eq. 21 puts into J_L). */
    for (int k = 0; k < np; k++) {
        double n = drv_ratio_range(t, 0, k);
        out->gear_kgm2 += t->stage[k].inertia_kgm2 / (n * n);
    }
    out->rotor_kgm2 = t->motor.rotor_inertia_kgm2;
    out->ratio = out->load_kgm2 / out->rotor_kgm2; /* Eq. 14 */
    out->reducer_ratio = drv_ratio_range(t, 0, np);
    out->reducer_efficiency = drv_efficiency_range(t, 0, np);
    /* Eq. 11 as printed, with J_L the load at the reducer's output (the pinion shaft, Eq. 21),
     * J_g the reducer and J_M the rotor. */
    out->optimal_ratio_eq11 = sqrt((out->pinion_kgm2 + out->gear_kgm2) / out->rotor_kgm2);
    /* Eq. 14 = 1 with Eq. 15: J_L / (n^2 eta_g) + J_g = J_M. */
    double room = out->rotor_kgm2 - out->gear_kgm2;
    out->matched_ratio =
        room > 0.0 ? sqrt(out->pinion_kgm2 / (out->reducer_efficiency * room)) : 0.0;
    return SIZE_OK;
}

size_err_t size_capacity(const cfg_press_t *cfg, size_capacity_t *out)
{
    memset(out, 0, sizeof *out);
    double stroke = cfg_stroke_m(cfg);
    double F = cfg->nominal_force_N;
    if (!(stroke > 0.0))
        return SIZE_E_ARG;
    double step = SIZE_CURVE_STEP_M;
    if (stroke / step > SIZE_CURVE_MAX)
        step = stroke / SIZE_CURVE_MAX;
    int n = 0;
    for (int i = 1; n < SIZE_CURVE_MAX; i++) {
        double h = i * step;
        if (h >= stroke - 1e-12)
            break;
        out->height_m[n] = h;
        out->force_N[n] = cfg_capacity_N(cfg, h);
        n++;
    }
    out->n = n;
    out->rated_force_N = F;
    /* Fig. 6b: the capacity falls from infinity at BDC as ds/dtheta grows. The rated height is
     * the first crossing of the nominal force, found on the curve and refined by bisection. */
    int i = 0;
    while (i < n && out->force_N[i] >= F)
        i++;
    if (i == n) {
        out->rated_height_m = stroke;
        return SIZE_OK;
    }
    double lo = i > 0 ? out->height_m[i - 1] : 0.0, hi = out->height_m[i];
    for (int it = 0; it < 60 && hi - lo > 1e-10; it++) {
        double mid = 0.5 * (lo + hi);
        if (cfg_capacity_N(cfg, mid) >= F)
            lo = mid;
        else
            hi = mid;
    }
    out->rated_height_m = 0.5 * (lo + hi);
    return SIZE_OK;
}

void size_pinion_from_crank(const size_crank_t *crank, double n_p, double eta_p, double factor,
                            size_pinion_t *out)
{
    /* Eq. 12: n = w_M / w_L = tau_L / (tau_M eta_g), so w_pinion = n w_crank and
     * tau_pinion = tau_crank / (n eta); the power follows as tau_pinion w_pinion = P / eta. */
    out->ratio = n_p;
    out->efficiency = eta_p;
    out->speed_max_rpm = crank->speed_max_rad_s * n_p * DRV_RPM_PER_RAD_S;
    out->torque_max_Nm = crank->torque_max_Nm / (n_p * eta_p);
    out->power_max_W = crank->power_max_W / eta_p;
    out->torque_factored_Nm = factor * out->torque_max_Nm;
    out->power_factored_W = factor * out->power_max_W;
}

typedef struct size_power_ctx {
    const size_trace_t *tr;
    const drv_motor_t *m;
} size_power_ctx_t;

/* Sample k's DC-bus power (drvchk_bus_power). */
static double size_bus_power_at(const void *ctx, size_t k)
{
    const size_power_ctx_t *c = ctx;
    const size_sample_t *s = &c->tr->s[k];
    return drvchk_bus_power(c->m, s->motor_torque_Nm, s->motor_speed_rpm / DRV_RPM_PER_RAD_S);
}

size_err_t size_run(const cfg_press_t *cfg, const size_trace_t *tr, const size_limits_t *lim,
                    size_result_t *out)
{
    memset(out, 0, sizeof *out);
    if (tr->n < 2 || cfg->train.n_stages < 1)
        return SIZE_E_ARG;
    const drv_train_t *t = &cfg->train;
    const drv_motor_t *m = &t->motor;
    out->cycle_time_s = (double)tr->n * tr->dt_s;
    out->limits = *lim;

    for (size_t k = 0; k < tr->n; k++) {
        const size_sample_t *s = &tr->s[k];
        out->crank.speed_max_rad_s = fmax(out->crank.speed_max_rad_s, fabs(s->crank_speed_rad_s));
        out->crank.torque_max_Nm = fmax(out->crank.torque_max_Nm, fabs(s->crank_torque_Nm));
        out->crank.power_max_W = fmax(out->crank.power_max_W, fabs(s->crank_power_W));
        out->motor.speed_max_rpm = fmax(out->motor.speed_max_rpm, fabs(s->motor_speed_rpm));
        out->motor.torque_peak_Nm = fmax(out->motor.torque_peak_Nm, fabs(s->motor_torque_Nm));
    }
    out->motor.torque_rms_Nm = size_rms_torque(tr);
    /* The shared drive checks (drvcheck.h) and the bus energy over the stroke. */
    drvchk_init(&out->drive, cfg, tr->dt_s);
    for (size_t k = 0; k < tr->n; k++)
        drvchk_add(&out->drive, tr->s[k].t_s, tr->s[k].motor_speed_rpm / DRV_RPM_PER_RAD_S,
                   tr->s[k].motor_torque_Nm);
    drvchk_finish(&out->drive);
    out->motor.power_peak_W = out->drive.motoring_power_peak_W;
    size_power_ctx_t pc = {tr, m};
    drvchk_energy_fn(tr->n, tr->dt_s, size_bus_power_at, &pc, &out->energy);

    const drv_stage_t *p = &t->stage[t->n_stages - 1];
    size_pinion_from_crank(&out->crank, p->ratio, p->efficiency, lim->torque_factor, &out->pinion);

    size_err_t e = size_inertia(cfg, &out->inertia);
    if (e == SIZE_OK)
        e = size_capacity(cfg, &out->capacity);
    if (e != SIZE_OK)
        return e;

    /* Step 8, Eq. 18-20: the factored pinion power through the reducer is what the motor must
     * deliver; its peak torque through the reducer must cover the factored pinion torque. */
    out->motor.power_required_W = out->pinion.power_factored_W / out->inertia.reducer_efficiency;
    out->motor.torque_through_reducer_Nm =
        m->torque_peak_Nm * out->inertia.reducer_ratio * out->inertia.reducer_efficiency;
    out->spm_max_unloaded = m->speed_max_rpm / drv_ratio_total(t);

    size_checks_t *c = &out->checks;
    c->peak_torque_ok = out->motor.torque_peak_Nm < m->torque_peak_Nm &&
                        out->motor.torque_through_reducer_Nm >= out->pinion.torque_factored_Nm;
    c->rms_torque_ok = out->motor.torque_rms_Nm < m->torque_rms_limit_Nm;
    c->speed_ok = out->motor.speed_max_rpm <= m->speed_max_rpm;
    c->inertia_ratio_ok = out->inertia.ratio <= lim->inertia_ratio_max;
    c->power_ok = out->drive.motoring_ok;
    c->regen_ok = out->drive.regen_ok;
    c->envelope_ok = out->drive.envelope_ok;
    return SIZE_OK;
}

int size_checks_pass(const size_checks_t *c)
{
    return c->peak_torque_ok && c->rms_torque_ok && c->speed_ok && c->inertia_ratio_ok &&
           c->power_ok && c->regen_ok && c->envelope_ok;
}

/* snprintf that appends and never overruns. */
static void append(char *buf, size_t n, size_t *len, const char *fmt, ...)
    __attribute__((format(printf, 4, 5)));
static void append(char *buf, size_t n, size_t *len, const char *fmt, ...)
{
    if (*len + 1 >= n)
        return;
    va_list ap;
    va_start(ap, fmt);
    int w = vsnprintf(buf + *len, n - *len, fmt, ap);
    va_end(ap);
    if (w < 0)
        return;
    *len = (size_t)w >= n - *len ? n - 1 : *len + (size_t)w;
}

size_t size_explain(const size_result_t *r, const cfg_press_t *cfg, char *buf, size_t n)
{
    const drv_motor_t *m = &cfg->train.motor;
    const size_checks_t *c = &r->checks;
    size_t len = 0;
    if (n == 0)
        return 0;
    buf[0] = '\0';
    const char *sep = "";
    if (r->motor.torque_peak_Nm >= m->torque_peak_Nm) {
        append(buf, n, &len, "%sEq. 17: peak motor torque %.1f Nm exceeds the motor's %.1f Nm", sep,
               r->motor.torque_peak_Nm, m->torque_peak_Nm);
        sep = "; ";
    }
    if (r->motor.torque_through_reducer_Nm < r->pinion.torque_factored_Nm) {
        append(buf, n, &len,
               "%sstep 8 (Eq. 19): peak torque through the reducer %.0f Nm x %.2f x %.2f = %.0f Nm "
               "is below the factored pinion torque %.0f Nm",
               sep, m->torque_peak_Nm, r->inertia.reducer_ratio, r->inertia.reducer_efficiency,
               r->motor.torque_through_reducer_Nm, r->pinion.torque_factored_Nm);
        sep = "; ";
    }
    if (!c->rms_torque_ok) {
        append(buf, n, &len, "%sEq. 17: RMS motor torque %.1f Nm exceeds the permissible %.1f Nm",
               sep, r->motor.torque_rms_Nm, m->torque_rms_limit_Nm);
        sep = "; ";
    }
    if (!c->speed_ok) {
        append(buf, n, &len, "%sEq. 18: motor speed %.0f rpm exceeds the motor's %.0f rpm", sep,
               r->motor.speed_max_rpm, m->speed_max_rpm);
        sep = "; ";
    }
    if (!c->power_ok) {
        append(buf, n, &len,
               "%sEq. 10: peak motor power %.2f kW (motoring, Eq. 9) is not below the rated %.2f "
               "kW",
               sep, r->motor.power_peak_W / 1000.0, m->power_rated_W / 1000.0);
        sep = "; ";
    }
    if (!c->regen_ok) {
        append(buf, n, &len,
               "%sregenerating peak power %.2f kW exceeds the drive's braking capability %.2f kW",
               sep, r->drive.regen_power_peak_W / 1000.0, cfg->drive.braking_power_W / 1000.0);
        sep = "; ";
    }
    if (!c->envelope_ok) {
        append(buf, n, &len,
               "%svoltage limit: at %.0f rpm the motion needs %.1f Nm, the envelope gives %.1f Nm",
               sep, r->drive.env_speed_rpm, r->drive.env_torque_Nm, r->drive.env_available_Nm);
        sep = "; ";
    }
    if (!c->inertia_ratio_ok) {
        append(buf, n, &len, "%sEq. 14: inertia ratio %.2f exceeds %.2f", sep, r->inertia.ratio,
               r->limits.inertia_ratio_max);
        sep = "; ";
    }
    return len;
}

/* ---- catalogue ---------------------------------------------------------------------------- */

typedef struct cat_key {
    const char *name;
    size_t offset; /* of a double in the entry */
    int required;
    int nonneg; /* >= 0 allowed (else > 0) */
    int eff;    /* (0, 1] */
} cat_key_t;

#define MK(nm, field, req, nn)                                                                     \
    {                                                                                              \
        nm, offsetof(drv_motor_t, field), req, nn, 0                                               \
    }
static const cat_key_t motor_keys[] = {
    MK("rotor_inertia_kgm2", rotor_inertia_kgm2, 1, 0),
    MK("torque_peak_Nm", torque_peak_Nm, 1, 0),
    MK("torque_rated_Nm", torque_rated_Nm, 1, 0),
    MK("torque_stall_Nm", torque_stall_Nm, 1, 0),
    MK("torque_rms_limit_Nm", torque_rms_limit_Nm, 1, 0),
    MK("speed_max_rpm", speed_max_rpm, 1, 0),
    MK("speed_rated_rpm", speed_rated_rpm, 1, 0),
    MK("power_rated_W", power_rated_W, 1, 0),
    MK("torque_constant_Nm_A", torque_constant_Nm_A, 0, 0),
    MK("viscous_Nms_rad", viscous_Nms_rad, 0, 1),
};
#define N_MOTOR_KEYS (sizeof motor_keys / sizeof motor_keys[0])

#define RK(nm, field, e)                                                                           \
    {                                                                                              \
        nm, offsetof(drv_stage_t, field), 1, 0, e                                                  \
    }
static const cat_key_t reducer_keys[] = {
    RK("ratio", ratio, 0),
    RK("efficiency", efficiency, 1),
    RK("inertia_kgm2", inertia_kgm2, 0),
};
#define N_REDUCER_KEYS (sizeof reducer_keys / sizeof reducer_keys[0])
#define N_KEYS_MAX     16

typedef struct cat_entry {
    char section[DRV_NAME_LEN];
    int is_motor, index;
    unsigned char seen[N_KEYS_MAX];
    int name_seen;
} cat_entry_t;

typedef struct cat_ctx {
    const char *src;
    size_catalogue_t *out;
    diag_t *diag;
    int problems;
    int n_entries;
    cat_entry_t entry[SIZE_MAX_MOTORS + SIZE_MAX_REDUCERS];
} cat_ctx_t;

static void cat_problem(cat_ctx_t *c, const char *fmt, ...) __attribute__((format(printf, 2, 3)));
static void cat_problem(cat_ctx_t *c, const char *fmt, ...)
{
    char msg[400];
    va_list ap;
    va_start(ap, fmt);
    vsnprintf(msg, sizeof msg, fmt, ap);
    va_end(ap);
    diag_add(c->diag, "%s: %s", c->src, msg);
    c->problems++;
}

static cat_entry_t *cat_find(cat_ctx_t *c, const char *section)
{
    for (int i = 0; i < c->n_entries; i++)
        if (strcmp(c->entry[i].section, section) == 0)
            return &c->entry[i];
    int is_motor = strncmp(section, "motor.", 6) == 0 && section[6] != '\0';
    int is_reducer = strncmp(section, "reducer.", 8) == 0 && section[8] != '\0';
    if (!is_motor && !is_reducer) {
        cat_problem(c, "[%s]: unknown section (expected [motor.<id>] or [reducer.<id>])", section);
        return NULL;
    }
    if (strlen(section) >= DRV_NAME_LEN) {
        cat_problem(c, "[%s]: section name longer than %d characters", section, DRV_NAME_LEN - 1);
        return NULL;
    }
    int *count = is_motor ? &c->out->n_motors : &c->out->n_reducers;
    int max = is_motor ? SIZE_MAX_MOTORS : SIZE_MAX_REDUCERS;
    if (*count >= max) {
        cat_problem(c, "[%s]: more than %d %s", section, max, is_motor ? "motors" : "reducers");
        return NULL;
    }
    cat_entry_t *e = &c->entry[c->n_entries++];
    memset(e, 0, sizeof *e);
    snprintf(e->section, sizeof e->section, "%s", section);
    e->is_motor = is_motor;
    e->index = (*count)++;
    return e;
}

static int cat_handler(void *user, const char *section, const char *name, const char *value)
{
    cat_ctx_t *c = user;
    cat_entry_t *e = cat_find(c, section);
    if (e == NULL)
        return 1;
    char *name_dst = e->is_motor ? c->out->motor[e->index].name : c->out->reducer[e->index].name;
    if (strcmp(name, "name") == 0) {
        if (e->name_seen)
            cat_problem(c, "[%s] name: given twice", section);
        else if (*value == '\0' || strlen(value) >= DRV_NAME_LEN)
            cat_problem(c, "[%s] name = '%s': must be 1 to %d characters", section, value,
                        DRV_NAME_LEN - 1);
        else
            snprintf(name_dst, DRV_NAME_LEN, "%s", value);
        e->name_seen = 1;
        return 1;
    }
    const cat_key_t *keys = e->is_motor ? motor_keys : reducer_keys;
    size_t nk = e->is_motor ? N_MOTOR_KEYS : N_REDUCER_KEYS;
    char *base =
        e->is_motor ? (char *)&c->out->motor[e->index] : (char *)&c->out->reducer[e->index];
    for (size_t i = 0; i < nk; i++) {
        if (strcmp(name, keys[i].name) != 0)
            continue;
        if (e->seen[i]) {
            cat_problem(c, "[%s] %s: given twice", section, name);
            return 1;
        }
        e->seen[i] = 1;
        char *end = NULL;
        errno = 0;
        double x = strtod(value, &end);
        while (end != NULL && (*end == ' ' || *end == '\t'))
            end++;
        if (end == value || errno == ERANGE || !isfinite(x) || *end != '\0') {
            cat_problem(c, "[%s] %s = '%s': not a number", section, name, value);
            return 1;
        }
        const char *rule = NULL;
        if (keys[i].eff && !(x > 0.0 && x <= 1.0))
            rule = "must be in (0, 1]";
        else if (keys[i].nonneg && !(x >= 0.0))
            rule = "must be >= 0";
        else if (!keys[i].nonneg && !keys[i].eff && !(x > 0.0))
            rule = "must be > 0";
        if (rule != NULL) {
            cat_problem(c, "[%s] %s = %g: %s", section, name, x, rule);
            return 1;
        }
        memcpy(base + keys[i].offset, &x, sizeof x);
        return 1;
    }
    cat_problem(c, "[%s] %s: unknown key", section, name);
    return 1;
}

int size_catalogue_parse(const char *text, const char *source, size_catalogue_t *out, diag_t *diag)
{
    cat_ctx_t *c = calloc(1, sizeof *c);
    if (c == NULL) {
        diag_add(diag, "%s: out of memory", source);
        return 1;
    }
    memset(out, 0, sizeof *out);
    c->src = source;
    c->out = out;
    c->diag = diag;
    int rc = ini_parse_string(text, cat_handler, c);
    if (rc > 0)
        cat_problem(c, "line %d: not a 'key = value' line or a [section]", rc);
    else if (rc < 0)
        cat_problem(c, "cannot be parsed (inih error %d)", rc);
    for (int i = 0; i < c->n_entries; i++) {
        cat_entry_t *e = &c->entry[i];
        const cat_key_t *keys = e->is_motor ? motor_keys : reducer_keys;
        size_t nk = e->is_motor ? N_MOTOR_KEYS : N_REDUCER_KEYS;
        if (!e->name_seen)
            cat_problem(c, "[%s] name: missing", e->section);
        for (size_t k = 0; k < nk; k++)
            if (keys[k].required && !e->seen[k])
                cat_problem(c, "[%s] %s: missing", e->section, keys[k].name);
    }
    if (c->problems == 0 && (out->n_motors == 0 || out->n_reducers == 0))
        cat_problem(c, "needs at least one [motor.<id>] and one [reducer.<id>] (has %d and %d)",
                    out->n_motors, out->n_reducers);
    int problems = c->problems;
    free(c);
    return problems;
}

/* ---- selection ---------------------------------------------------------------------------- */

/* Motor size for "smallest first": rated power, then stall torque, then peak torque. */
static int motor_cmp(const drv_motor_t *a, const drv_motor_t *b)
{
    if (a->power_rated_W != b->power_rated_W)
        return a->power_rated_W < b->power_rated_W ? -1 : 1;
    if (a->torque_stall_Nm != b->torque_stall_Nm)
        return a->torque_stall_Nm < b->torque_stall_Nm ? -1 : 1;
    if (a->torque_peak_Nm != b->torque_peak_Nm)
        return a->torque_peak_Nm < b->torque_peak_Nm ? -1 : 1;
    return 0;
}

static int cand_before(const size_catalogue_t *cat, const size_candidate_t *a,
                       const size_candidate_t *b)
{
    if (a->pass != b->pass)
        return a->pass;
    if (!a->pass)
        return 0; /* failing ones keep catalogue order */
    int m = motor_cmp(&cat->motor[a->motor], &cat->motor[b->motor]);
    if (m != 0)
        return m < 0;
    return fabs(a->inertia_ratio - 1.0) < fabs(b->inertia_ratio - 1.0);
}

size_err_t size_select(const cfg_press_t *cfg, size_trace_t *tr, const size_limits_t *lim,
                       const size_catalogue_t *cat, size_candidate_t *out, int max, int *n_out)
{
    *n_out = 0;
    if (cfg->train.n_stages < 1 || tr->n < 2)
        return SIZE_E_ARG;
    if (cat->n_motors * cat->n_reducers > max)
        return SIZE_E_CAPACITY;
    cfg_press_t *c = malloc(sizeof *c);
    size_result_t *r = malloc(sizeof *r);
    if (c == NULL || r == NULL) {
        free(c);
        free(r);
        return SIZE_E_NOMEM;
    }
    size_err_t err = SIZE_OK;
    int n = 0;
    for (int mi = 0; mi < cat->n_motors && err == SIZE_OK; mi++) {
        for (int ri = 0; ri < cat->n_reducers && err == SIZE_OK; ri++) {
            /* The candidate drive: catalogue reducer, then the press's own pinion stage. */
            *c = *cfg;
            c->train.n_stages = 2;
            c->train.stage[0] = cat->reducer[ri];
            c->train.stage[1] = cfg->train.stage[cfg->train.n_stages - 1];
            c->train.motor = cat->motor[mi];
            size_trace_set_train(tr, &c->train);
            err = size_run(c, tr, lim, r);
            if (err != SIZE_OK)
                break;
            size_candidate_t cd = {.motor = mi, .reducer = ri};
            cd.pass = size_checks_pass(&r->checks);
            cd.torque_peak_Nm = r->motor.torque_peak_Nm;
            cd.torque_rms_Nm = r->motor.torque_rms_Nm;
            cd.speed_max_rpm = r->motor.speed_max_rpm;
            cd.inertia_ratio = r->inertia.ratio;
            cd.rated_height_m = r->capacity.rated_height_m;
            size_explain(r, c, cd.reason, sizeof cd.reason);
            /* Stable insertion into the ranking. */
            int pos = n;
            while (pos > 0 && cand_before(cat, &cd, &out[pos - 1]))
                pos--;
            memmove(&out[pos + 1], &out[pos], (size_t)(n - pos) * sizeof *out);
            out[pos] = cd;
            n++;
        }
    }
    size_trace_set_train(tr, &cfg->train);
    free(c);
    free(r);
    *n_out = n;
    return err;
}
