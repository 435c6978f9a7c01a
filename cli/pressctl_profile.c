/* pressctl profile check FILE... [--config FILE] [--json]: validates motion profiles against a
 * press (parse, compile into a cam table, physics checks) and prints the verdict and the key
 * figures. Exit 0 when every file is valid, 1 when one is invalid, 2 on a usage or I/O error. */
#include <cJSON.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>

#include "press/cfg.h"
#include "press/fileio.h"
#include "press/opt.h"
#include "press/profile.h"
#include "pressctl.h"

enum { O_HELP, O_CONFIG, O_JSON };

static const opt_t check_rows[] = {
    OPT_HELP_ROW(O_HELP),
    {O_CONFIG, "config", OPT_ARG, 0, "FILE",
     "the press (default: $PRESS_CONFIG or config/press-50t.ini)"},
    {O_JSON, "json", OPT_FLAG, 0, NULL, "the verdicts and figures as JSON"},
    OPT_END_ROW,
};

static const opt_spec_t check_spec = {
    "pressctl profile check",
    "FILE... [--config FILE] [--json]",
    "Validates motion profiles (format: profiles/README.md) against the press.",
    check_rows,
    "exit codes: 0 all valid, 1 a profile is invalid, 2 usage or I/O error",
    OPT_WORDS};

/* pressctl profile itself: only --help, then check, list or delete with their own options. */
static const opt_t profile_rows[] = {OPT_HELP_ROW(O_HELP), OPT_END_ROW};

static const opt_spec_t profile_spec = {
    "pressctl profile",
    "check|list|delete ...",
    "\n"
    "  check FILE... [--config FILE] [--json]\n"
    "                 validate motion profiles (format: profiles/README.md) against the press\n"
    "                 (exit 0 all valid, 1 a profile is invalid, 2 usage or I/O error)\n"
    "  list [--json]  the runtime's stored profiles, all of them, with their figures\n"
    "  delete NAME    remove a stored profile (refused for the active or queued one)\n"
    "\n"
    "list and delete take --press, --domain, --timeout, --dds-config, --security (exit 0 ok,\n"
    "1 refused, 2 usage, 3 no runtime answered); `pressctl profile check|list|delete --help`\n"
    "lists each one's options.",
    profile_rows,
    NULL,
    OPT_STOP_AT_WORD};

typedef struct result {
    const char *path;
    int io_error;
    int problems;
    int have_figures;
    prof_figures_t fig;
    diag_t diag;
} result_t;

/* Reads, parses, compiles and validates one file. A file that cannot be read is an I/O error
 * (exit 2); one that is too large is invalid (a documented rule), like any other problem. */
static void check_one(const char *path, const cfg_press_t *cfg, result_t *r)
{
    memset(r, 0, sizeof *r);
    r->path = path;
    diag_init(&r->diag);
    char *text = NULL, err[512];
    size_t len = 0;
    if (fio_read_file(path, PROF_MAX_FILE_BYTES, &text, &len, err, sizeof err) != 0) {
        struct stat st;
        if (stat(path, &st) == 0 && S_ISREG(st.st_mode) &&
            (unsigned long long)st.st_size > (unsigned long long)PROF_MAX_FILE_BYTES) {
            diag_add(&r->diag, "%s", err);
            r->problems = 1;
        } else {
            diag_add(&r->diag, "%s", err);
            r->io_error = 1;
        }
        return;
    }
    prof_profile_t p;
    r->problems = prof_parse(text, len, path, cfg, &p, &r->diag);
    free(text);
    if (r->problems == 0) {
        cam_table_t cam;
        r->problems = prof_compile(&p, cfg, &cam, &r->diag);
        if (r->problems == 0) {
            r->problems = prof_validate(&p, &cam, cfg, &r->fig, &r->diag);
            r->have_figures = 1;
            cam_fini(&cam);
        }
    }
    prof_fini(&p);
}

static void print_text(const result_t *r, const cfg_press_t *cfg)
{
    if (r->io_error) {
        fprintf(stderr, "%s\n", r->diag.n_msgs ? r->diag.msgs[0] : r->path);
        return;
    }
    printf("%s: %s", r->path, r->problems ? "INVALID" : "valid");
    if (r->problems)
        printf(" (%d problem%s)", r->problems, r->problems == 1 ? "" : "s");
    printf("\n");
    for (int i = 0; i < r->diag.n_msgs; i++)
        printf("  %s\n", r->diag.msgs[i]);
    if (r->diag.count > r->diag.n_msgs)
        printf("  (%d more problems)\n", r->diag.count - r->diag.n_msgs);
    if (!r->have_figures)
        return;
    const prof_figures_t *f = &r->fig;
    const drv_motor_t *m = &cfg->train.motor;
    printf("  cycle time          %8.3f s      (%.1f strokes/min)\n", f->cycle_time_s, f->spm);
    printf("  peak crank speed    %8.2f rad/s  (limit %.2f rad/s)\n", f->crank_speed_max_rad_s,
           cfg_crank_speed_max(cfg));
    printf("  peak crank accel    %8.1f rad/s^2\n", f->crank_accel_max_rad_s2);
    printf("  peak crank torque   %8.0f Nm\n", f->crank_torque_max_Nm);
    printf("  peak motor speed    %8.0f rpm    (limit %.0f rpm)\n", f->motor_speed_max_rpm,
           m->speed_max_rpm);
    printf("  peak motor torque   %8.1f Nm     (limit %.0f Nm)\n", f->motor_torque_peak_Nm,
           m->torque_peak_Nm);
    printf("  RMS motor torque    %8.1f Nm     (limit %.0f Nm)\n", f->motor_torque_rms_Nm,
           m->torque_rms_limit_Nm);
    printf("  peak forming force  %8.1f kN     (%.0f %% of the capacity at its height)\n",
           f->force_peak_N * 1e-3, f->force_capacity_ratio * 100.0);
}

static cJSON *result_json(const result_t *r)
{
    cJSON *o = cJSON_CreateObject();
    cJSON_AddStringToObject(o, "file", r->path);
    cJSON_AddBoolToObject(o, "valid", !r->io_error && r->problems == 0);
    cJSON_AddBoolToObject(o, "io_error", r->io_error);
    cJSON_AddNumberToObject(o, "problem_count", r->io_error ? 1 : r->problems);
    cJSON *pr = cJSON_AddArrayToObject(o, "problems");
    for (int i = 0; i < r->diag.n_msgs; i++)
        cJSON_AddItemToArray(pr, cJSON_CreateString(r->diag.msgs[i]));
    if (r->have_figures) {
        const prof_figures_t *f = &r->fig;
        cJSON *g = cJSON_AddObjectToObject(o, "figures");
        cJSON_AddNumberToObject(g, "cycle_time_s", f->cycle_time_s);
        cJSON_AddNumberToObject(g, "spm", f->spm);
        cJSON_AddNumberToObject(g, "crank_speed_max_rad_s", f->crank_speed_max_rad_s);
        cJSON_AddNumberToObject(g, "crank_accel_max_rad_s2", f->crank_accel_max_rad_s2);
        cJSON_AddNumberToObject(g, "crank_jerk_max_rad_s3", f->crank_jerk_max_rad_s3);
        cJSON_AddNumberToObject(g, "crank_torque_max_Nm", f->crank_torque_max_Nm);
        cJSON_AddNumberToObject(g, "motor_speed_max_rpm", f->motor_speed_max_rpm);
        cJSON_AddNumberToObject(g, "motor_torque_peak_Nm", f->motor_torque_peak_Nm);
        cJSON_AddNumberToObject(g, "motor_torque_rms_Nm", f->motor_torque_rms_Nm);
        cJSON_AddNumberToObject(g, "force_peak_N", f->force_peak_N);
        cJSON_AddNumberToObject(g, "force_capacity_ratio", f->force_capacity_ratio);
        /* The drive checks' power figures and the regeneration (drvcheck.h), per stroke. */
        cJSON_AddNumberToObject(g, "motoring_power_peak_W", f->motor_power_motoring_peak_W);
        cJSON_AddNumberToObject(g, "regen_power_peak_W", f->motor_power_regen_peak_W);
        cJSON_AddNumberToObject(g, "energy_drawn_J_per_stroke", f->bus_energy_drawn_J);
        cJSON_AddNumberToObject(g, "energy_returned_J_per_stroke", f->bus_energy_returned_J);
        cJSON_AddNumberToObject(g, "capacitor_energy_J", f->capacitor_energy_J);
    }
    return o;
}

int pressctl_profile_main(int argc, char **argv)
{
    opt_parser_t p;
    if (opt_init(&p, &profile_spec) != OPT_OK) {
        fprintf(stderr, "%s\n", p.err);
        return 2;
    }
    const char *v;
    for (int id; (id = opt_next(&p, argc, argv, &v)) != OPT_END;) {
        if (id == O_HELP) {
            opt_print_help(&profile_spec, stdout);
            return 0;
        }
        fprintf(stderr, "%s\n", p.err); /* OPT_ERROR */
        return 2;
    }
    int k = opt_index(); /* check, list or delete: argv[k] */
    argc -= k - 1;
    argv += k - 1;
    /* list and delete talk to the runtime: pressctl_client.c's options and exit codes. */
    if (argc >= 2 && (strcmp(argv[1], "list") == 0 || strcmp(argv[1], "delete") == 0))
        return pressctl_client_main(argc - 1, argv + 1);
    if (argc < 2 || strcmp(argv[1], "check") != 0) {
        if (argc >= 2)
            fprintf(stderr, "pressctl profile: unknown command '%s'\n", argv[1]);
        opt_print_help(&profile_spec, stderr);
        return 2;
    }
    const char *config = NULL;
    int json = 0, n_files = 0;
    const char **files = calloc((size_t)argc, sizeof *files);
    if (files == NULL)
        return 2;
    opt_parser_t cp;
    if (opt_init(&cp, &check_spec) != OPT_OK) {
        fprintf(stderr, "%s\n", cp.err);
        free(files);
        return 2;
    }
        for (int id; (id = opt_next(&cp, argc - 1, argv + 1, &v)) != OPT_END;) {
        if (id == O_HELP) {
            opt_print_help(&check_spec, stdout);
            free(files);
            return 0;
        } else if (id == O_JSON) {
            json = 1;
        } else if (id == O_CONFIG) {
            config = v;
        } else if (id == OPT_WORD) {
            files[n_files++] = v;
        } else { /* OPT_ERROR */
            fprintf(stderr, "%s\n", cp.err);
            free(files);
            return 2;
        }
    }
    if (n_files == 0) {
        fprintf(stderr, "pressctl profile check: no FILE to check\n");
        opt_print_help(&check_spec, stderr);
        free(files);
        return 2;
    }
    cfg_press_t cfg;
    diag_t cd;
    diag_init(&cd);
    if (config == NULL)
        config = cfg_default_path();
    if (cfg_load(config, &cfg, &cd) != 0) {
        for (int i = 0; i < cd.n_msgs; i++)
            fprintf(stderr, "%s\n", cd.msgs[i]);
        diag_fini(&cd);
        free(files);
        return 2;
    }
    diag_fini(&cd);

    int any_invalid = 0, any_io = 0;
    cJSON *root = json ? cJSON_CreateObject() : NULL;
    cJSON *arr = NULL;
    if (root != NULL) {
        cJSON_AddStringToObject(root, "config", config);
        cJSON_AddStringToObject(root, "press", cfg.name);
        arr = cJSON_AddArrayToObject(root, "profiles");
    }
    for (int i = 0; i < n_files; i++) {
        result_t r;
        check_one(files[i], &cfg, &r);
        any_io |= r.io_error;
        any_invalid |= r.problems != 0;
        if (root != NULL)
            cJSON_AddItemToArray(arr, result_json(&r));
        else
            print_text(&r, &cfg);
        diag_fini(&r.diag);
    }
    if (root != NULL) {
        cJSON_AddBoolToObject(root, "valid", !any_io && !any_invalid);
        char *s = cJSON_Print(root);
        if (s != NULL)
            printf("%s\n", s);
        free(s);
        cJSON_Delete(root);
    }
    free(files);
    return any_io ? 2 : (any_invalid ? 1 : 0);
}
