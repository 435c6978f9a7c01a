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
#include "press/profile.h"
#include "pressctl.h"

static void usage(FILE *f)
{
    fprintf(f, "usage: pressctl profile check FILE... [--config FILE] [--json]\n"
               "  validates motion profiles (format: profiles/README.md) against the press\n"
               "  exit 0 all valid, 1 a profile is invalid, 2 usage or I/O error\n"
               "       pressctl profile list [--json]    the runtime's stored profiles, all of\n"
               "                                         them, with their figures\n"
               "       pressctl profile delete NAME      removes a stored profile (refused for\n"
               "                                         the active or queued one)\n"
               "  (list and delete take --press, --domain, --timeout; exit 0 ok, 1 refused,\n"
               "  2 usage, 3 no runtime answered)\n");
}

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
    if (argc >= 2 && (strcmp(argv[1], "--help") == 0 || strcmp(argv[1], "-h") == 0)) {
        usage(stdout);
        return 0;
    }
    /* list and delete talk to the runtime: pressctl_client.c's options and exit codes. */
    if (argc >= 2 && (strcmp(argv[1], "list") == 0 || strcmp(argv[1], "delete") == 0))
        return pressctl_client_main(argc - 1, argv + 1);
    if (argc < 2 || strcmp(argv[1], "check") != 0) {
        usage(stderr);
        return 2;
    }
    const char *config = NULL;
    int json = 0, n_files = 0;
    const char **files = calloc((size_t)argc, sizeof *files);
    if (files == NULL)
        return 2;
    for (int i = 2; i < argc; i++) {
        if (strcmp(argv[i], "--json") == 0) {
            json = 1;
        } else if (strcmp(argv[i], "--config") == 0 && i + 1 < argc) {
            config = argv[++i];
        } else if (argv[i][0] == '-' && argv[i][1] != '\0') {
            fprintf(stderr, "pressctl profile check: unknown option '%s'\n", argv[i]);
            usage(stderr);
            free(files);
            return 2;
        } else {
            files[n_files++] = argv[i];
        }
    }
    if (n_files == 0) {
        usage(stderr);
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
