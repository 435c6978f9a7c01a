#include "press/cfg.h"

#include <ini.h>
#include <errno.h>
#include <math.h>
#include <stddef.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "press/fileio.h"

#ifndef PRESS_SOURCE_DIR
#define PRESS_SOURCE_DIR "."
#endif

typedef enum rule {
    R_POS,    /* > 0 */
    R_NONNEG, /* >= 0 */
    R_EFF,    /* (0, 1] */
    R_COUNT,  /* whole number >= 1 */
    R_BOOL,   /* 0 or 1 */
} rule_t;

static const char *rule_text[] = {
    [R_POS] = "must be > 0",
    [R_NONNEG] = "must be >= 0",
    [R_EFF] = "must be in (0, 1]",
    [R_COUNT] = "must be a whole number >= 1",
    [R_BOOL] = "must be 0 or 1",
};

typedef struct key {
    const char *section;
    const char *name;
    size_t offset; /* of a double in cfg_press_t */
    rule_t rule;
} cfg_key_t;

#define K(sec, nm, field, rl)                                                                      \
    {                                                                                              \
        sec, nm, offsetof(cfg_press_t, field), rl                                                  \
    }

static const cfg_key_t keys[] = {
    K("press", "nominal_force_N", nominal_force_N, R_POS),
    K("mechanism", "r_m", mech.kin.r_m, R_POS),
    K("mechanism", "l_m", mech.kin.l_m, R_POS),
    K("mechanism", "m1_kg", mech.m1_kg, R_POS),
    K("mechanism", "I1_kgm2", mech.I1_kgm2, R_POS),
    K("mechanism", "r1_m", mech.r1_m, R_NONNEG),
    K("mechanism", "m2_kg", mech.m2_kg, R_POS),
    K("mechanism", "I2_kgm2", mech.I2_kgm2, R_POS),
    K("mechanism", "l1_m", mech.l1_m, R_NONNEG),
    K("mechanism", "m3_kg", mech.m3_kg, R_POS),
    K("mechanism", "g_m_s2", mech.g_m_s2, R_NONNEG),
    K("motor", "rotor_inertia_kgm2", train.motor.rotor_inertia_kgm2, R_POS),
    K("motor", "torque_peak_Nm", train.motor.torque_peak_Nm, R_POS),
    K("motor", "torque_rated_Nm", train.motor.torque_rated_Nm, R_POS),
    K("motor", "torque_stall_Nm", train.motor.torque_stall_Nm, R_POS),
    K("motor", "torque_rms_limit_Nm", train.motor.torque_rms_limit_Nm, R_POS),
    K("motor", "speed_max_rpm", train.motor.speed_max_rpm, R_POS),
    K("motor", "speed_rated_rpm", train.motor.speed_rated_rpm, R_POS),
    K("motor", "power_rated_W", train.motor.power_rated_W, R_POS),
    K("motor", "torque_constant_Nm_A", train.motor.torque_constant_Nm_A, R_POS),
    K("motor", "viscous_Nms_rad", train.motor.viscous_Nms_rad, R_NONNEG),
    K("drive", "encoder_counts_per_rev", drive.encoder_counts_per_rev, R_COUNT),
    K("drive", "loop_rate_hz", drive.loop_rate_hz, R_POS),
    K("drive", "pos_kp_1_s", drive.pos_kp_1_s, R_POS),
    K("drive", "vel_kp_Nms", drive.vel_kp_Nms, R_POS),
    K("drive", "vel_ti_s", drive.vel_ti_s, R_POS),
    K("drive", "current_bandwidth_hz", drive.current_bandwidth_hz, R_POS),
    K("drive", "torque_limit_Nm", drive.torque_limit_Nm, R_POS),
    K("drive", "speed_limit_rpm", drive.speed_limit_rpm, R_POS),
    K("drive", "overspeed_rpm", drive.overspeed_rpm, R_POS),
    K("drive", "following_error_window_rad", drive.following_error_window_rad, R_POS),
    K("drive", "i2t_time_constant_s", drive.i2t_time_constant_s, R_POS),
    K("drive", "pd_loss_cycles", drive.pd_loss_cycles, R_COUNT),
    K("drive", "quick_stop_decel_rad_s2", drive.quick_stop_decel_rad_s2, R_POS),
    K("drive", "backlash_rad", drive.backlash_rad, R_NONNEG),
    K("drive", "stiffness_Nm_rad", drive.stiffness_Nm_rad, R_NONNEG),
    K("motor", "back_emf_V_s_rad", train.motor.back_emf_V_s_rad, R_NONNEG),
    K("motor", "resistance_ohm", train.motor.resistance_ohm, R_NONNEG),
    K("motor", "inductance_H", train.motor.inductance_H, R_NONNEG),
    K("motor", "pole_pairs", train.motor.pole_pairs, R_COUNT),
    K("motor", "cogging_Nm", train.motor.cogging_Nm, R_NONNEG),
    K("motor", "cogging_per_rev", train.motor.cogging_per_rev, R_COUNT),
    K("drive", "delay_s", drive.delay_s, R_NONNEG),
    K("drive", "dc_bus_V", drive.dc_bus_V, R_NONNEG),
    K("drive", "speed_filter_s", drive.speed_filter_s, R_NONNEG),
    K("drive", "braking_power_W", drive.braking_power_W, R_POS),
    K("frame", "stiffness_N_m", frame.stiffness_N_m, R_NONNEG),
    K("friction", "crank_coulomb_Nm", friction.crank_coulomb_Nm, R_NONNEG),
    K("friction", "crank_breakaway_Nm", friction.crank_breakaway_Nm, R_NONNEG),
    K("friction", "crank_stribeck_rad_s", friction.crank_stribeck_rad_s, R_POS),
    K("friction", "crank_viscous_Nms_rad", friction.crank_viscous_Nms_rad, R_NONNEG),
    K("friction", "crank_load_m", friction.crank_load_m, R_NONNEG),
    K("friction", "guide_coulomb_N", friction.guide_coulomb_N, R_NONNEG),
    K("friction", "guide_viscous_Ns_m", friction.guide_viscous_Ns_m, R_NONNEG),
    K("sensors", "ram_scale_resolution_m", sensors.ram_scale_resolution_m, R_NONNEG),
    K("sensors", "ram_scale_noise_m", sensors.ram_scale_noise_m, R_NONNEG),
    K("runtime", "period_s", runtime.period_s, R_POS),
    K("runtime", "watchdog_cycles", runtime.watchdog_cycles, R_COUNT),
    K("runtime", "fe_window_ram_m", runtime.fe_window_ram_m, R_POS),
    K("runtime", "fe_window_motor_rad", runtime.fe_window_motor_rad, R_POS),
    K("runtime", "tonnage_limit_ratio", runtime.tonnage_limit_ratio, R_POS),
    K("runtime", "overspeed_ratio", runtime.overspeed_ratio, R_POS),
    K("runtime", "home_speed_rad_s", runtime.home_speed_rad_s, R_POS),
    K("runtime", "home_accel_rad_s2", runtime.home_accel_rad_s2, R_POS),
    K("runtime", "home_jerk_rad_s3", runtime.home_jerk_rad_s3, R_POS),
};
#define N_KEYS (sizeof keys / sizeof keys[0])

/* Keys that may be left out: their defaults apply (a config written before they existed keeps
 * working). Same rules and messages as the required ones. */
typedef struct opt_key {
    cfg_key_t key;
    double dflt;
} opt_key_t;

#define O(sec, nm, field, rl, d)                                                                   \
    {                                                                                              \
        K(sec, nm, field, rl), d                                                                   \
    }

static const opt_key_t opt_keys[] = {
    O("die_protection", "enabled", diepro.enabled, R_BOOL, 1.0),
    O("die_protection", "learn_strokes", diepro.learn_strokes, R_COUNT, 4.0),
    O("die_protection", "k_sigma", diepro.k_sigma, R_POS, 4.0),
    O("die_protection", "min_band_N", diepro.min_band_N, R_POS, 25000.0),
    O("die_protection", "min_band_ratio", diepro.min_band_ratio, R_NONNEG, 0.25),
    O("die_protection", "height_max_m", diepro.height_max_m, R_POS, 0.05),
    O("learning", "enabled", learn.enabled, R_BOOL, 1.0),
    O("learning", "gain", learn.gain, R_EFF, 0.5),
    O("learning", "forgetting", learn.forgetting, R_EFF, 0.99),
    O("learning", "height_max_m", learn.height_max_m, R_POS, 0.1),
    O("control", "compliance_ff", control.compliance_ff, R_BOOL, 1.0),
    O("control", "dual_time_constant_s", control.dual_time_constant_s, R_POS, 0.01),
    O("control", "bdc_comp", control.bdc_comp, R_BOOL, 1.0),
    O("control", "bdc_gain", control.bdc_gain, R_EFF, 0.5),
    O("control", "bdc_offset_max_m", control.bdc_offset_max_m, R_NONNEG, 5e-5),
};
#define N_OPT_KEYS (sizeof opt_keys / sizeof opt_keys[0])

static const char *stage_keys[] = {
    "name", "ratio", "efficiency", "inertia_kgm2", "stiffness_Nm_rad", "backlash_rad"};
#define N_STAGE_KEYS 6

typedef struct parse_ctx {
    const char *src;
    cfg_press_t *out;
    diag_t *diag;
    unsigned char seen[N_KEYS];
    unsigned char opt_seen[N_OPT_KEYS];
    unsigned char stage_seen[DRV_MAX_STAGES][N_STAGE_KEYS];
    int stage_present[DRV_MAX_STAGES];
    int feedback_seen;
    int press_name_seen, motor_name_seen, wp_name_seen, wp_h_seen, wp_f_seen, wp_nh, wp_nf;
} parse_ctx_t;

/* A finite number and nothing else ("12", "0.5e-3"; not "", "1x", "nan", "inf"). */
static int parse_number(const char *v, double *out);

int cfg_option_number(const char *opt, const char *s, double lo, double hi, double *out, char *err,
                      size_t errlen)
{
    double v = 0.0;
    if (s == NULL || parse_number(s, &v) != 0 || !(v >= lo && v <= hi)) {
        snprintf(err, errlen, "%s %s: expected a number in [%g, %g]", opt,
                 s != NULL ? s : "(missing)", lo, hi);
        return -1;
    }
    *out = v;
    return 0;
}

static int parse_number(const char *v, double *out)
{
    char *end = NULL;
    errno = 0;
    double x = strtod(v, &end);
    if (end == v || errno == ERANGE || !isfinite(x))
        return -1;
    while (*end == ' ' || *end == '\t')
        end++;
    if (*end != '\0')
        return -1;
    *out = x;
    return 0;
}

static int check_rule(parse_ctx_t *c, const char *sec, const char *name, const char *v, double x,
                      rule_t r)
{
    int ok = 1;
    switch (r) {
    case R_POS:
        ok = x > 0.0;
        break;
    case R_NONNEG:
        ok = x >= 0.0;
        break;
    case R_EFF:
        ok = x > 0.0 && x <= 1.0;
        break;
    case R_COUNT:
        ok = x >= 1.0 && floor(x) == x;
        break;
    case R_BOOL:
        ok = x == 0.0 || x == 1.0;
        break;
    }
    if (!ok)
        diag_add(c->diag, "%s: [%s] %s = %s: %s", c->src, sec, name, v, rule_text[r]);
    return ok;
}

static int parse_list(parse_ctx_t *c, const char *sec, const char *name, const char *v, double *dst,
                      int *n)
{
    char buf[2048];
    if (strlen(v) >= sizeof buf) {
        diag_add(c->diag, "%s: [%s] %s: list longer than %zu characters", c->src, sec, name,
                 sizeof buf - 1);
        return 0;
    }
    strcpy(buf, v);
    *n = 0;
    for (char *save = NULL, *tok = strtok_r(buf, ",", &save); tok;
         tok = strtok_r(NULL, ",", &save)) {
        while (*tok == ' ' || *tok == '\t')
            tok++;
        double x;
        if (parse_number(tok, &x) != 0) {
            diag_add(c->diag, "%s: [%s] %s: item %d '%s' is not a number", c->src, sec, name,
                     *n + 1, tok);
            return 0;
        }
        if (*n >= CFG_MAX_FORCE_POINTS) {
            diag_add(c->diag, "%s: [%s] %s: more than %d items", c->src, sec, name,
                     CFG_MAX_FORCE_POINTS);
            return 0;
        }
        dst[(*n)++] = x;
    }
    return 1;
}

static void copy_name(char *dst, size_t n, const char *v)
{
    snprintf(dst, n, "%s", v);
}

/* A numeric key's value: counted (twice is a problem), parsed, checked against its rule, set. */
static void set_key(parse_ctx_t *c, const cfg_key_t *k, unsigned char *seen, const char *v)
{
    if ((*seen)++)
        diag_add(c->diag, "%s: [%s] %s: given twice", c->src, k->section, k->name);
    double x;
    if (parse_number(v, &x) != 0) {
        diag_add(c->diag, "%s: [%s] %s = '%s': not a number", c->src, k->section, k->name, v);
        return;
    }
    if (check_rule(c, k->section, k->name, v, x, k->rule))
        *(double *)((char *)c->out + k->offset) = x;
}

static int on_entry(void *user, const char *sec, const char *name, const char *v)
{
    parse_ctx_t *c = user;
    if (name == NULL)
        return 1; /* a section header alone */

    if (strncmp(sec, "stage.", 6) == 0) {
        char *end = NULL;
        long k = strtol(sec + 6, &end, 10);
        if (end == sec + 6 || *end != '\0' || k < 1 || k > DRV_MAX_STAGES) {
            diag_add(c->diag,
                     "%s: [%s]: unknown section (stages are [stage.1] to [stage.%d], "
                     "stage 1 at the motor)",
                     c->src, sec, DRV_MAX_STAGES);
            return 1;
        }
        int s = (int)k - 1;
        c->stage_present[s] = 1;
        drv_stage_t *st = &c->out->train.stage[s];
        for (int i = 0; i < N_STAGE_KEYS; i++) {
            if (strcmp(name, stage_keys[i]) != 0)
                continue;
            if (c->stage_seen[s][i]++)
                diag_add(c->diag, "%s: [%s] %s: given twice", c->src, sec, name);
            if (i == 0) {
                copy_name(st->name, sizeof st->name, v);
                return 1;
            }
            double x;
            if (parse_number(v, &x) != 0) {
                diag_add(c->diag, "%s: [%s] %s = %s: not a number", c->src, sec, name, v);
                return 1;
            }
            if (i == 1 && check_rule(c, sec, name, v, x, R_POS))
                st->ratio = x;
            else if (i == 2 && check_rule(c, sec, name, v, x, R_EFF))
                st->efficiency = x;
            else if (i == 3 && check_rule(c, sec, name, v, x, R_NONNEG))
                st->inertia_kgm2 = x;
            else if (i == 4 && check_rule(c, sec, name, v, x, R_NONNEG))
                st->stiffness_Nm_rad = x;
            else if (i == 5 && check_rule(c, sec, name, v, x, R_NONNEG))
                st->backlash_rad = x;
            return 1;
        }
        diag_add(c->diag,
                 "%s: [%s] %s: unknown key (known: name, ratio, efficiency, inertia_kgm2, "
                 "stiffness_Nm_rad, backlash_rad)",
                 c->src, sec, name);
        return 1;
    }
    if (strcmp(sec, "press") == 0 && strcmp(name, "name") == 0) {
        c->press_name_seen++;
        copy_name(c->out->name, sizeof c->out->name, v);
        return 1;
    }
    if (strcmp(sec, "motor") == 0 && strcmp(name, "name") == 0) {
        c->motor_name_seen++;
        copy_name(c->out->train.motor.name, sizeof c->out->train.motor.name, v);
        return 1;
    }
    if (strcmp(sec, "workpiece") == 0 && strcmp(name, "name") == 0) {
        c->wp_name_seen++;
        copy_name(c->out->workpiece.name, sizeof c->out->workpiece.name, v);
        return 1;
    }
    if (strcmp(sec, "workpiece") == 0 && strcmp(name, "heights_m") == 0) {
        c->wp_h_seen++;
        parse_list(c, sec, name, v, c->out->workpiece.height_m, &c->wp_nh);
        return 1;
    }
    if (strcmp(sec, "workpiece") == 0 && strcmp(name, "forces_N") == 0) {
        c->wp_f_seen++;
        parse_list(c, sec, name, v, c->out->workpiece.force_N, &c->wp_nf);
        return 1;
    }
    if (strcmp(sec, "control") == 0 && strcmp(name, "feedback") == 0) {
        static const char *const modes[] = {"motor", "ram", "dual"};
        if (c->feedback_seen++)
            diag_add(c->diag, "%s: [control] feedback: given twice", c->src);
        for (int i = 0; i < 3; i++)
            if (strcmp(v, modes[i]) == 0) {
                c->out->control.feedback = i;
                return 1;
            }
        diag_add(c->diag, "%s: [control] feedback = %s: must be motor, ram or dual", c->src, v);
        return 1;
    }
    int known_section = strcmp(sec, "workpiece") == 0;
    for (size_t i = 0; i < N_OPT_KEYS; i++) {
        const cfg_key_t *k = &opt_keys[i].key;
        if (strcmp(sec, k->section) != 0)
            continue;
        known_section = 1;
        if (strcmp(name, k->name) != 0)
            continue;
        set_key(c, k, &c->opt_seen[i], v);
        return 1;
    }
    for (size_t i = 0; i < N_KEYS; i++) {
        if (strcmp(sec, keys[i].section) != 0)
            continue;
        known_section = 1;
        if (strcmp(name, keys[i].name) != 0)
            continue;
        set_key(c, &keys[i], &c->seen[i], v);
        return 1;
    }
    if (known_section)
        diag_add(c->diag, "%s: [%s] %s: unknown key", c->src, sec, name);
    else
        diag_add(c->diag, "%s: [%s]: unknown section (key %s)", c->src, sec, name);
    return 1;
}

static void cross_checks(parse_ctx_t *c)
{
    cfg_press_t *p = c->out;
    const char *s = c->src;
    if (p->mech.kin.r_m > 0 && p->mech.kin.l_m > 0 && p->mech.kin.r_m >= p->mech.kin.l_m)
        diag_add(c->diag, "%s: [mechanism] r_m = %g: must be < l_m = %g (crank shorter than rod)",
                 s, p->mech.kin.r_m, p->mech.kin.l_m);
    if (p->mech.l1_m > p->mech.kin.l_m && p->mech.kin.l_m > 0)
        diag_add(c->diag, "%s: [mechanism] l1_m = %g: must be <= l_m = %g (cg on the rod)", s,
                 p->mech.l1_m, p->mech.kin.l_m);
    if (p->drive.torque_limit_Nm > p->train.motor.torque_peak_Nm &&
        p->train.motor.torque_peak_Nm > 0)
        diag_add(c->diag,
                 "%s: [drive] torque_limit_Nm = %g: must be <= [motor] torque_peak_Nm = %g", s,
                 p->drive.torque_limit_Nm, p->train.motor.torque_peak_Nm);
    if (p->drive.loop_rate_hz > 0 && p->drive.loop_rate_hz < 8000.0)
        diag_add(c->diag, "%s: [drive] loop_rate_hz = %g: must be >= 8000 (8 kHz cascade)", s,
                 p->drive.loop_rate_hz);
    if (p->train.motor.torque_rated_Nm > p->train.motor.torque_peak_Nm &&
        p->train.motor.torque_peak_Nm > 0)
        diag_add(c->diag, "%s: [motor] torque_rated_Nm = %g: must be <= torque_peak_Nm = %g", s,
                 p->train.motor.torque_rated_Nm, p->train.motor.torque_peak_Nm);
    if (p->friction.crank_breakaway_Nm > 0 &&
        p->friction.crank_breakaway_Nm < p->friction.crank_coulomb_Nm)
        diag_add(c->diag,
                 "%s: [friction] crank_breakaway_Nm = %g: must be 0 or >= crank_coulomb_Nm = %g", s,
                 p->friction.crank_breakaway_Nm, p->friction.crank_coulomb_Nm);
    if (p->drive.delay_s > 0.002)
        diag_add(c->diag, "%s: [drive] delay_s = %g: must be <= 0.002 (two cycles)", s,
                 p->drive.delay_s);
    if (p->drive.dc_bus_V > 0 && p->train.motor.back_emf_V_s_rad > 0 &&
        p->drive.dc_bus_V / sqrt(6.0) <=
            p->train.motor.back_emf_V_s_rad * p->train.motor.speed_rated_rpm / DRV_RPM_PER_RAD_S)
        diag_add(c->diag,
                 "%s: [drive] dc_bus_V = %g: the motor's back-EMF at its rated speed (%g V rms "
                 "per phase) is above the bus's %g V: it cannot reach its rated speed",
                 s, p->drive.dc_bus_V,
                 p->train.motor.back_emf_V_s_rad * p->train.motor.speed_rated_rpm /
                     DRV_RPM_PER_RAD_S,
                 p->drive.dc_bus_V / sqrt(6.0));
    if (p->runtime.period_s > 0 && (p->runtime.period_s < 1e-4 || p->runtime.period_s > 0.01))
        diag_add(c->diag, "%s: [runtime] period_s = %g: must be in [0.0001, 0.01]", s,
                 p->runtime.period_s);

    /* Stages: contiguous from stage 1, each complete. */
    int n = 0;
    while (n < DRV_MAX_STAGES && c->stage_present[n])
        n++;
    for (int k = n; k < DRV_MAX_STAGES; k++)
        if (c->stage_present[k])
            diag_add(c->diag, "%s: [stage.%d]: stages must be numbered from 1 without gaps", s,
                     k + 1);
    if (n == 0)
        diag_add(c->diag, "%s: no [stage.1]: at least one reducer stage is required", s);
    for (int k = 0; k < n; k++)
        for (int i = 0; i < N_STAGE_KEYS; i++)
            if (!c->stage_seen[k][i])
                diag_add(c->diag, "%s: [stage.%d] %s: missing", s, k + 1, stage_keys[i]);
    p->train.n_stages = n;

    /* Workpiece: matching lists, heights strictly decreasing within the stroke, forces >= 0. */
    cfg_workpiece_t *w = &p->workpiece;
    if (!c->wp_h_seen || !c->wp_f_seen) {
        diag_add(c->diag, "%s: [workpiece] %s: missing", s,
                 c->wp_h_seen ? "forces_N" : "heights_m");
    } else if (c->wp_nh != c->wp_nf) {
        diag_add(c->diag, "%s: [workpiece]: %d heights but %d forces", s, c->wp_nh, c->wp_nf);
    } else {
        w->n_points = c->wp_nh;
        double stroke = 2.0 * p->mech.kin.r_m;
        for (int i = 0; i < w->n_points; i++) {
            if (w->height_m[i] < 0 || w->height_m[i] > stroke)
                diag_add(c->diag,
                         "%s: [workpiece] heights_m item %d = %g: outside [0, %g] (stroke)", s,
                         i + 1, w->height_m[i], stroke);
            if (i > 0 && !(w->height_m[i] < w->height_m[i - 1]))
                diag_add(c->diag,
                         "%s: [workpiece] heights_m item %d = %g: must be below item %d = %g "
                         "(heights decrease)",
                         s, i + 1, w->height_m[i], i, w->height_m[i - 1]);
            if (w->force_N[i] < 0)
                diag_add(c->diag, "%s: [workpiece] forces_N item %d = %g: must be >= 0", s, i + 1,
                         w->force_N[i]);
        }
        w->contact_height_m = w->n_points > 0 ? w->height_m[0] : 0.0;
    }
}

int cfg_parse(const char *text, const char *source, cfg_press_t *out, diag_t *diag)
{
    memset(out, 0, sizeof *out);
    snprintf(out->source, sizeof out->source, "%s", source);
    parse_ctx_t c;
    memset(&c, 0, sizeof c);
    c.src = source;
    c.out = out;
    c.diag = diag;
    for (size_t i = 0; i < N_OPT_KEYS; i++)
        *(double *)((char *)out + opt_keys[i].key.offset) = opt_keys[i].dflt;
    out->control.feedback = CFG_FEEDBACK_DUAL;
    int before = diag->count;
    int rc = ini_parse_string(text, on_entry, &c);
    if (rc > 0)
        diag_add(diag, "%s:%d: not an INI line (expected [section] or key = value)", source, rc);
    else if (rc < 0)
        diag_add(diag, "%s: could not be parsed (out of memory)", source);
    for (size_t i = 0; i < N_KEYS; i++)
        if (!c.seen[i])
            diag_add(diag, "%s: [%s] %s: missing", source, keys[i].section, keys[i].name);
    if (!c.press_name_seen)
        diag_add(diag, "%s: [press] name: missing", source);
    if (!c.motor_name_seen)
        diag_add(diag, "%s: [motor] name: missing", source);
    if (!c.wp_name_seen)
        diag_add(diag, "%s: [workpiece] name: missing (the scenario's name, for --workpiece NAME)",
                 source);
    cross_checks(&c);
    return diag->count - before;
}

int cfg_load(const char *path, cfg_press_t *out, diag_t *diag)
{
    char *text = NULL;
    size_t len = 0;
    char err[256];
    if (fio_read_file(path, CFG_MAX_FILE_BYTES, &text, &len, err, sizeof err) != 0) {
        memset(out, 0, sizeof *out);
        diag_add(diag, "%s", err);
        return 1;
    }
    if (len == 0 || strspn(text, " \t\r\n") == len) {
        free(text);
        memset(out, 0, sizeof *out);
        diag_add(diag, "%s: empty file", path);
        return 1;
    }
    int n = cfg_parse(text, path, out, diag);
    free(text);
    return n;
}

const char *cfg_default_path(void)
{
    const char *e = getenv("PRESS_CONFIG");
    return (e != NULL && *e != '\0') ? e : PRESS_SOURCE_DIR "/config/press-50t.ini";
}

double cfg_stroke_m(const cfg_press_t *c)
{
    return 2.0 * c->mech.kin.r_m;
}

double cfg_crank_speed_max(const cfg_press_t *c)
{
    return drv_crank_speed(&c->train, c->train.motor.speed_max_rpm);
}

double cfg_capacity_N(const cfg_press_t *c, double height_m)
{
    double theta;
    if (kin_theta_from_s(&c->mech.kin, height_m, -1, &theta) != KIN_OK)
        return 0.0;
    double d = fabs(kin_ds(&c->mech.kin, theta));
    double t = c->train.motor.torque_peak_Nm * drv_ratio_total(&c->train) *
               drv_efficiency_total(&c->train);
    return d > 0.0 ? t / d : INFINITY;
}

double cfg_workpiece_force(const cfg_workpiece_t *w, double height_m)
{
    if (w->n_points < 2 || height_m > w->height_m[0] || height_m < w->height_m[w->n_points - 1])
        return 0.0;
    for (int i = 1; i < w->n_points; i++) {
        if (height_m >= w->height_m[i]) {
            double h0 = w->height_m[i - 1], h1 = w->height_m[i];
            double u = (h0 - height_m) / (h0 - h1);
            return w->force_N[i - 1] + u * (w->force_N[i] - w->force_N[i - 1]);
        }
    }
    return w->force_N[w->n_points - 1];
}
