/* profile_parse: JSON text -> prof_profile_t, with every structural check (format in
 * profiles/README.md). Nothing here knows the press beyond its stroke.
 * set-up only. */
#include "press/profile.h"

#include <cJSON.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "press/fileio.h"

/* Heights and times within this of a limit count as on it (m, s): below any physical meaning,
 * above the rounding of a decimal number written in a file. */
#define PROF_EPS 1e-9

void prof_init(prof_profile_t *p)
{
    memset(p, 0, sizeof *p);
    p->mode = CAM_ROTARY;
}

void prof_fini(prof_profile_t *p)
{
    free(p->points);
    prof_init(p);
}

/* Parsing context: where messages go and what they are prefixed with. */
typedef struct pctx {
    const char *src;
    diag_t *diag;
    int problems;
} pctx_t;

#define PROBLEM(c, ...)                                                                            \
    do {                                                                                           \
        (c)->problems++;                                                                           \
        diag_add((c)->diag, __VA_ARGS__);                                                          \
    } while (0)

/* Refuses members of obj whose names are not in known[] and names that appear twice. */
static void check_members(pctx_t *c, const cJSON *obj, const char *where, const char *const *known,
                          int n_known)
{
    for (const cJSON *m = obj->child; m != NULL; m = m->next) {
        int found = 0;
        for (int i = 0; i < n_known; i++)
            if (m->string != NULL && strcmp(m->string, known[i]) == 0)
                found = 1;
        if (!found) {
            PROBLEM(c, "%s: %s: unknown field '%s'", c->src, where, m->string ? m->string : "?");
            continue;
        }
        for (const cJSON *o = obj->child; o != m; o = o->next)
            if (o->string != NULL && strcmp(o->string, m->string) == 0) {
                PROBLEM(c, "%s: %s: duplicate field '%s'", c->src, where, m->string);
                break;
            }
    }
}

/* A finite number member. Returns 1 when present and good, 0 when absent (a problem if required),
 * -1 when present but bad. */
static int get_number(pctx_t *c, const cJSON *obj, const char *key, const char *where, int required,
                      double *out)
{
    const cJSON *v = cJSON_GetObjectItemCaseSensitive(obj, key);
    if (v == NULL) {
        if (required)
            PROBLEM(c, "%s: %s: missing field '%s'", c->src, where, key);
        return 0;
    }
    if (!cJSON_IsNumber(v)) {
        PROBLEM(c, "%s: %s: field '%s' must be a number", c->src, where, key);
        return -1;
    }
    if (!isfinite(v->valuedouble)) {
        PROBLEM(c, "%s: %s: field '%s' is not a finite number", c->src, where, key);
        return -1;
    }
    *out = v->valuedouble;
    return 1;
}

static const cJSON *get_string(pctx_t *c, const cJSON *obj, const char *key, const char *where,
                               int required)
{
    const cJSON *v = cJSON_GetObjectItemCaseSensitive(obj, key);
    if (v == NULL) {
        if (required)
            PROBLEM(c, "%s: %s: missing field '%s'", c->src, where, key);
        return NULL;
    }
    if (!cJSON_IsString(v) || v->valuestring == NULL) {
        PROBLEM(c, "%s: %s: field '%s' must be a string", c->src, where, key);
        return NULL;
    }
    return v;
}

static int count_items(const cJSON *arr)
{
    int n = 0;
    for (const cJSON *e = arr->child; e != NULL && n <= PROF_MAX_POINTS; e = e->next)
        n++;
    return n;
}

/* A point with nothing given yet: NAN for every number, so that a later check can tell. */
static void point_unset(prof_point_t *pt)
{
    pt->t_s = NAN;
    pt->s_m = NAN;
    pt->v_m_s = NAN;
    pt->a_m_s2 = NAN;
    pt->w_rad_s = NAN;
    pt->law = LAW_DWELL;
}

static void parse_point(pctx_t *c, const cJSON *e, int i, int last, prof_point_t *pt)
{
    static const char *const known[] = {"t_s",        "height_m",          "law",    "velocity_m_s",
                                        "accel_m_s2", "crank_speed_rad_s", "comment"};
    char where[48];
    snprintf(where, sizeof where, "point %d", i + 1);
    point_unset(pt);
    if (!cJSON_IsObject(e)) {
        PROBLEM(c, "%s: %s: must be an object {\"t_s\": ..., \"height_m\": ..., \"law\": ...}",
                c->src, where);
        return;
    }
    check_members(c, e, where, known, (int)(sizeof known / sizeof known[0]));
    get_number(c, e, "t_s", where, 1, &pt->t_s);
    get_number(c, e, "height_m", where, 1, &pt->s_m);
    get_number(c, e, "velocity_m_s", where, 0, &pt->v_m_s);
    get_number(c, e, "accel_m_s2", where, 0, &pt->a_m_s2);
    get_number(c, e, "crank_speed_rad_s", where, 0, &pt->w_rad_s);
    /* Plausibility bounds far above any press (the physics checks give the real limits), so
     * that an enormous value is named here instead of overflowing the planner. */
    static const struct {
        const char *key;
        double lim;
        const char *unit;
    } bounds[] = {{"velocity_m_s", PROF_MAX_ABS_VELOCITY_M_S, "m/s"},
                  {"accel_m_s2", PROF_MAX_ABS_ACCEL_M_S2, "m/s^2"},
                  {"crank_speed_rad_s", PROF_MAX_ABS_CRANK_SPEED_RAD_S, "rad/s"}};
    const double vals[] = {pt->v_m_s, pt->a_m_s2, pt->w_rad_s};
    for (int b = 0; b < 3; b++)
        if (isfinite(vals[b]) && fabs(vals[b]) > bounds[b].lim)
            PROBLEM(c, "%s: %s: %s %.6g exceeds the plausible limit +-%g %s", c->src, where,
                    bounds[b].key, vals[b], bounds[b].lim, bounds[b].unit);
    const cJSON *law = get_string(c, e, "law", where, !last);
    if (law != NULL) {
        int k = law_from_name(law->valuestring);
        if (k < 0)
            PROBLEM(c,
                    "%s: %s: unknown law '%.40s' (dwell, constant_velocity, cycloidal, "
                    "modified_sine, modified_trapezoid, poly345, poly4567)",
                    c->src, where, law->valuestring);
        else
            pt->law = (law_kind_t)k;
    }
    const cJSON *cm = cJSON_GetObjectItemCaseSensitive(e, "comment");
    if (cm != NULL && !cJSON_IsString(cm))
        PROBLEM(c, "%s: %s: field 'comment' must be a string", c->src, where);
}

static void parse_table_point(pctx_t *c, const cJSON *e, int i, prof_point_t *pt)
{
    point_unset(pt);
    if (!cJSON_IsArray(e) || cJSON_GetArraySize(e) != 2 || !cJSON_IsNumber(e->child) ||
        !cJSON_IsNumber(e->child->next)) {
        PROBLEM(c, "%s: table point %d: must be a pair of numbers [t_s, height_m]", c->src, i + 1);
        return;
    }
    double t = e->child->valuedouble, s = e->child->next->valuedouble;
    if (!isfinite(t) || !isfinite(s)) {
        PROBLEM(c, "%s: table point %d: not a finite number", c->src, i + 1);
        return;
    }
    pt->t_s = t;
    pt->s_m = s;
}

/* Times, heights and the mode's end conditions of the parsed points. */
static void check_points(pctx_t *c, prof_profile_t *p, double stroke_m)
{
    const char *what = p->is_table ? "table point" : "point";
    int n = p->n_points;
    for (int i = 0; i < n; i++) {
        prof_point_t *pt = &p->points[i];
        if (isnan(pt->t_s) || isnan(pt->s_m))
            continue;
        if (pt->s_m < -PROF_EPS || pt->s_m > stroke_m + PROF_EPS)
            PROBLEM(c, "%s: %s %d (t %.4f s): height %.2f mm outside [0, %.1f mm] (stroke)", c->src,
                    what, i + 1, pt->t_s, pt->s_m * 1e3, stroke_m * 1e3);
        else
            pt->s_m = fmin(fmax(pt->s_m, 0.0), stroke_m);
        if (i == 0 && fabs(pt->t_s) > PROF_EPS)
            PROBLEM(c, "%s: %s 1: time %.4f s must be 0 (a profile starts at t = 0)", c->src, what,
                    pt->t_s);
        if (i == n - 1 && fabs(pt->t_s - p->cycle_time_s) > PROF_EPS && p->cycle_time_s > 0.0)
            PROBLEM(c, "%s: %s %d: time %.4f s must equal cycle_time_s %.4f s", c->src, what, i + 1,
                    pt->t_s, p->cycle_time_s);
        if (i > 0 && !isnan(p->points[i - 1].t_s)) {
            double dt = pt->t_s - p->points[i - 1].t_s;
            if (!(dt > 0.0))
                PROBLEM(c, "%s: %s %d: time %.4f s is not after point %d's %.4f s", c->src, what,
                        i + 1, pt->t_s, i, p->points[i - 1].t_s);
            else if (dt < PROF_MIN_SEGMENT_S - PROF_EPS)
                PROBLEM(c, "%s: segment %d (%.4f-%.4f s): duration %.3f ms below %.1f ms", c->src,
                        i, p->points[i - 1].t_s, pt->t_s, dt * 1e3, PROF_MIN_SEGMENT_S * 1e3);
        }
    }
    if (n < 2 || isnan(p->points[0].s_m) || isnan(p->points[n - 1].s_m))
        return;
    double s0 = p->points[0].s_m, s1 = p->points[n - 1].s_m;
    if (p->mode == CAM_ROTARY) {
        if (fabs(s0 - stroke_m) > PROF_EPS || fabs(s1 - stroke_m) > PROF_EPS)
            PROBLEM(c,
                    "%s: rotary profile must start and end at TDC (height %.1f mm): "
                    "starts at %.2f mm, ends at %.2f mm",
                    c->src, stroke_m * 1e3, s0 * 1e3, s1 * 1e3);
    } else if (fabs(s0 - s1) > PROF_EPS) {
        PROBLEM(c,
                "%s: pendulum profile must end at the height it starts at: starts at %.2f mm, "
                "ends at %.2f mm",
                c->src, s0 * 1e3, s1 * 1e3);
    } else if (!(s0 > 0.0)) {
        PROBLEM(c, "%s: pendulum profile must start above BDC: starts at %.2f mm", c->src,
                s0 * 1e3);
    }
}

static void parse_force(pctx_t *c, const cJSON *f, prof_profile_t *p, double stroke_m)
{
    static const char *const known[] = {"heights_m", "forces_N", "unloading_stiffness_N_m",
                                        "comment"};
    if (!cJSON_IsObject(f)) {
        PROBLEM(c, "%s: force: must be an object {\"heights_m\": [...], \"forces_N\": [...]}",
                c->src);
        return;
    }
    check_members(c, f, "force", known, 4);
    double k = PROF_UNLOADING_STIFFNESS_N_M;
    if (get_number(c, f, "unloading_stiffness_N_m", "force", 0, &k) == 1 && !(k > 0.0)) {
        PROBLEM(c, "%s: force: unloading_stiffness_N_m %g must be > 0 (N/m of springback)", c->src,
                k);
        k = PROF_UNLOADING_STIFFNESS_N_M;
    }
    p->force_unloading_N_m = k;
    const cJSON *h = cJSON_GetObjectItemCaseSensitive(f, "heights_m");
    const cJSON *F = cJSON_GetObjectItemCaseSensitive(f, "forces_N");
    if (h == NULL || F == NULL) {
        PROBLEM(c, "%s: force: missing field '%s'", c->src, h == NULL ? "heights_m" : "forces_N");
        return;
    }
    if (!cJSON_IsArray(h) || !cJSON_IsArray(F)) {
        PROBLEM(c, "%s: force: 'heights_m' and 'forces_N' must be arrays of numbers", c->src);
        return;
    }
    int nh = cJSON_GetArraySize(h), nf = cJSON_GetArraySize(F);
    if (nh != nf) {
        PROBLEM(c, "%s: force: %d heights but %d forces", c->src, nh, nf);
        return;
    }
    if (nh < 2 || nh > CAM_MAX_FORCE_POINTS) {
        PROBLEM(c, "%s: force: %d points, need 2 to %d", c->src, nh, CAM_MAX_FORCE_POINTS);
        return;
    }
    int i = 0, bad = 0;
    for (const cJSON *a = h->child, *b = F->child; a && b; a = a->next, b = b->next, i++) {
        if (!cJSON_IsNumber(a) || !cJSON_IsNumber(b) || !isfinite(a->valuedouble) ||
            !isfinite(b->valuedouble)) {
            PROBLEM(c, "%s: force point %d: not a finite number", c->src, i + 1);
            bad = 1;
            continue;
        }
        double hh = a->valuedouble, ff = b->valuedouble;
        if (hh < -PROF_EPS || hh > stroke_m + PROF_EPS) {
            PROBLEM(c, "%s: force point %d: height %.2f mm outside [0, %.1f mm] (stroke)", c->src,
                    i + 1, hh * 1e3, stroke_m * 1e3);
            bad = 1;
        }
        if (ff < 0.0) {
            PROBLEM(c,
                    "%s: force point %d: force %.1f kN is negative (the scenario is the "
                    "workpiece's reaction, upward)",
                    c->src, i + 1, ff * 1e-3);
            bad = 1;
        }
        if (i > 0 && !(hh < p->force_h_m[i - 1])) {
            PROBLEM(c,
                    "%s: force point %d: height %.2f mm is not below the previous %.2f mm "
                    "(heights must decrease)",
                    c->src, i + 1, hh * 1e3, p->force_h_m[i - 1] * 1e3);
            bad = 1;
        }
        p->force_h_m[i] = fmin(fmax(hh, 0.0), stroke_m);
        p->force_N[i] = ff;
    }
    p->n_force = bad ? 0 : nh;
}

static void parse_limits(pctx_t *c, const cJSON *l, prof_profile_t *p)
{
    static const char *const known[] = {"fe_window_m", "tonnage_limit_N", "jerk_limit_rad_s3",
                                        "comment"};
    static const char *const keys[] = {"fe_window_m", "tonnage_limit_N", "jerk_limit_rad_s3"};
    if (!cJSON_IsObject(l)) {
        PROBLEM(c, "%s: limits: must be an object", c->src);
        return;
    }
    check_members(c, l, "limits", known, 4);
    double *dst[] = {&p->fe_window_m, &p->tonnage_limit_N, &p->jerk_limit_rad_s3};
    for (int i = 0; i < 3; i++) {
        double v;
        if (get_number(c, l, keys[i], "limits", 0, &v) == 1) {
            if (!(v > 0.0))
                PROBLEM(c, "%s: limits: %s %g must be positive", c->src, keys[i], v);
            else
                *dst[i] = v;
        }
    }
}

/* 1-based line number of byte off. */
static int line_of(const char *text, size_t off)
{
    int line = 1;
    for (size_t i = 0; i < off; i++)
        line += text[i] == '\n';
    return line;
}

/* The text must be UTF-8 (RFC 8259) without NUL characters, raw or escaped (\u0000): a name
 * or string cut short at a NUL would be stored and shown as something else than was sent.
 * Returns the offset of the first offending byte, or len when the text is clean; *what says
 * which rule. */
static size_t text_check(const char *text, size_t len, const char **what)
{
    const unsigned char *u = (const unsigned char *)text;
    size_t backslashes = 0;
    for (size_t i = 0; i < len;) {
        unsigned char b = u[i];
        if (b == 0) {
            *what = "NUL byte";
            return i;
        }
        if (b == 'u' && backslashes % 2 == 1 && i + 4 < len && u[i + 1] == '0' && u[i + 2] == '0' &&
            u[i + 3] == '0' && u[i + 4] == '0') {
            *what = "escaped NUL character (\\u0000)";
            return i - 1;
        }
        backslashes = b == '\\' ? backslashes + 1 : 0;
        size_t n = b < 0x80             ? 1
                   : (b & 0xE0) == 0xC0 ? 2
                   : (b & 0xF0) == 0xE0 ? 3
                   : (b & 0xF8) == 0xF0 ? 4
                                        : 0;
        int ok = n != 0 && i + n <= len && !(n == 2 && b < 0xC2);
        for (size_t k = 1; ok && k < n; k++)
            ok = (u[i + k] & 0xC0) == 0x80;
        if (ok && n == 3) {
            unsigned cp = ((b & 0x0Fu) << 12) | ((u[i + 1] & 0x3Fu) << 6) | (u[i + 2] & 0x3Fu);
            ok = cp >= 0x800 && !(cp >= 0xD800 && cp <= 0xDFFF);
        } else if (ok && n == 4) {
            unsigned cp = ((b & 0x07u) << 18) | ((u[i + 1] & 0x3Fu) << 12) |
                          ((u[i + 2] & 0x3Fu) << 6) | (u[i + 3] & 0x3Fu);
            ok = cp >= 0x10000 && cp <= 0x10FFFF;
        }
        if (!ok) {
            *what = "invalid UTF-8";
            return i;
        }
        i += n;
    }
    return len;
}

int prof_parse(const char *text, size_t len, const char *source, const cfg_press_t *cfg,
               prof_profile_t *out, diag_t *diag)
{
    static const char *const known[] = {"format_version", "name",         "description",
                                        "mode",           "cycle_time_s", "points",
                                        "table",          "force",        "limits"};
    pctx_t c = {source ? source : "profile", diag, 0};
    prof_init(out);
    snprintf(out->source, sizeof out->source, "%s", c.src);
    double stroke_m = cfg_stroke_m(cfg);
    if (text == NULL || len == 0) {
        PROBLEM(&c, "%s: empty file", c.src);
        return c.problems;
    }
    if (len > PROF_MAX_FILE_BYTES) {
        PROBLEM(&c, "%s: %zu bytes exceeds the limit of %d bytes", c.src, len, PROF_MAX_FILE_BYTES);
        return c.problems;
    }
    const char *what = NULL;
    size_t bad = text_check(text, len, &what);
    if (bad < len) {
        PROBLEM(&c, "%s: line %d (byte %zu): %s (a profile is UTF-8 text without NUL characters)",
                c.src, line_of(text, bad), bad, what);
        return c.problems;
    }
    const char *end = NULL;
    cJSON *root = cJSON_ParseWithLengthOpts(text, len, &end, 0);
    size_t off = (end != NULL && end >= text && end <= text + len) ? (size_t)(end - text) : 0;
    if (root == NULL) {
        PROBLEM(&c, "%s: line %d (byte %zu): not valid JSON (syntax error or truncated file)",
                c.src, line_of(text, off), off);
        return c.problems;
    }
    /* cJSON stops after the first value; anything but white space after it is refused, so that
     * two profiles pasted into one file, or a stray NUL byte, are not half read. */
    size_t rest = off;
    while (rest < len &&
           (text[rest] == ' ' || text[rest] == '\t' || text[rest] == '\n' || text[rest] == '\r'))
        rest++;
    if (rest < len) {
        PROBLEM(&c, "%s: line %d (byte %zu): unexpected content after the JSON object", c.src,
                line_of(text, rest), rest);
        cJSON_Delete(root);
        return c.problems;
    }
    if (!cJSON_IsObject(root)) {
        PROBLEM(&c, "%s: the top level must be a JSON object", c.src);
        cJSON_Delete(root);
        return c.problems;
    }
    check_members(&c, root, "top level", known, (int)(sizeof known / sizeof known[0]));

    double ver = 0.0;
    if (get_number(&c, root, "format_version", "top level", 1, &ver) == 1 &&
        ver != (double)PROF_FORMAT_VERSION)
        PROBLEM(&c, "%s: format_version %g is not supported (this reader knows %d)", c.src, ver,
                PROF_FORMAT_VERSION);
    const cJSON *name = get_string(&c, root, "name", "top level", 1);
    if (name != NULL) {
        size_t nl = strlen(name->valuestring);
        if (nl == 0 || nl >= CAM_NAME_LEN)
            PROBLEM(&c, "%s: name length %zu outside [1, %d] characters", c.src, nl,
                    CAM_NAME_LEN - 1);
        else
            snprintf(out->name, sizeof out->name, "%s", name->valuestring);
    }
    get_string(&c, root, "description", "top level", 0);
    const cJSON *mode = get_string(&c, root, "mode", "top level", 1);
    if (mode != NULL) {
        if (strcmp(mode->valuestring, "rotary") == 0)
            out->mode = CAM_ROTARY;
        else if (strcmp(mode->valuestring, "pendulum") == 0)
            out->mode = CAM_PENDULUM;
        else
            PROBLEM(&c, "%s: mode '%.40s' unknown (rotary or pendulum)", c.src, mode->valuestring);
    }
    if (get_number(&c, root, "cycle_time_s", "top level", 1, &out->cycle_time_s) == 1 &&
        !(out->cycle_time_s > 0.0 && out->cycle_time_s <= PROF_MAX_CYCLE_TIME_S)) {
        PROBLEM(&c, "%s: cycle_time_s %g s outside (0, %g s]", c.src, out->cycle_time_s,
                PROF_MAX_CYCLE_TIME_S);
        out->cycle_time_s = 0.0;
    }

    const cJSON *pts = cJSON_GetObjectItemCaseSensitive(root, "points");
    const cJSON *tab = cJSON_GetObjectItemCaseSensitive(root, "table");
    if ((pts == NULL) == (tab == NULL)) {
        PROBLEM(&c, "%s: give exactly one of 'points' (key points with laws) or 'table'", c.src);
    } else {
        const cJSON *arr = pts ? pts : tab;
        out->is_table = tab != NULL;
        int min_n = out->is_table ? 3 : 2;
        if (!cJSON_IsArray(arr)) {
            PROBLEM(&c, "%s: field '%s' must be an array", c.src, pts ? "points" : "table");
        } else {
            int n = count_items(arr);
            if (n < min_n || n > PROF_MAX_POINTS) {
                PROBLEM(&c, "%s: %s: %s%d points, need %d to %d", c.src, pts ? "points" : "table",
                        n > PROF_MAX_POINTS ? "more than " : "",
                        n > PROF_MAX_POINTS ? PROF_MAX_POINTS : n, min_n, PROF_MAX_POINTS);
            } else {
                out->points = calloc((size_t)n, sizeof *out->points);
                if (out->points == NULL) {
                    PROBLEM(&c, "%s: out of memory for %d points", c.src, n);
                } else {
                    out->n_points = n;
                    int i = 0;
                    for (const cJSON *e = arr->child; e != NULL; e = e->next, i++) {
                        if (out->is_table)
                            parse_table_point(&c, e, i, &out->points[i]);
                        else
                            parse_point(&c, e, i, i == n - 1, &out->points[i]);
                    }
                    check_points(&c, out, stroke_m);
                }
            }
        }
    }
    const cJSON *force = cJSON_GetObjectItemCaseSensitive(root, "force");
    if (force != NULL)
        parse_force(&c, force, out, stroke_m);
    const cJSON *lim = cJSON_GetObjectItemCaseSensitive(root, "limits");
    if (lim != NULL)
        parse_limits(&c, lim, out);
    cJSON_Delete(root);
    return c.problems;
}

int prof_load_force(const char *path, const cfg_press_t *cfg, prof_force_t *out, diag_t *diag)
{
    char *text = NULL;
    size_t len = 0;
    char err[512];
    memset(out, 0, sizeof *out);
    if (fio_read_file(path, PROF_MAX_FILE_BYTES, &text, &len, err, sizeof err) != 0) {
        diag_add(diag, "%s", err);
        return 1;
    }
    pctx_t c = {path, diag, 0};
    cJSON *root = cJSON_ParseWithLength(text, len);
    free(text);
    if (root == NULL) {
        PROBLEM(&c, "%s: not JSON", path);
        return c.problems;
    }
    prof_profile_t *p = calloc(1, sizeof *p);
    if (p == NULL) {
        cJSON_Delete(root);
        PROBLEM(&c, "%s: out of memory", path);
        return c.problems;
    }
    parse_force(&c, root, p, 2.0 * cfg->mech.kin.r_m);
    cJSON_Delete(root);
    out->n = p->n_force;
    for (int i = 0; i < p->n_force; i++) {
        out->h_m[i] = p->force_h_m[i];
        out->F_N[i] = p->force_N[i];
    }
    out->unloading_stiffness_N_m = p->force_unloading_N_m;
    free(p);
    return c.problems;
}

int prof_load(const char *path, const cfg_press_t *cfg, prof_profile_t *out, diag_t *diag)
{
    char *text = NULL;
    size_t len = 0;
    char err[512];
    prof_init(out);
    if (fio_read_file(path, PROF_MAX_FILE_BYTES, &text, &len, err, sizeof err) != 0) {
        diag_add(diag, "%s", err);
        return 1;
    }
    int n = prof_parse(text, len, path, cfg, out, diag);
    free(text);
    return n;
}
