/* profile: the motion profile a user writes (JSON, format in profiles/README.md), its parser,
 * its compiler into a cam table and its validation against the press model and the drive.
 *
 * set-up only: everything here allocates; run it off the realtime thread. */
#ifndef PRESS_PROFILE_H
#define PRESS_PROFILE_H

#include <stddef.h>

#include "press/cam.h"
#include "press/cfg.h"
#include "press/diag.h"
#include "press/law.h"

#define PROF_FORMAT_VERSION   1
#define PROF_MAX_POINTS       10000         /* key points or table points */
#define PROF_MAX_FILE_BYTES   (1024 * 1024) /* 1 MiB of JSON */
#define PROF_MAX_CYCLE_TIME_S 60.0
/* Plausibility bounds of a key point's optional boundary conditions (far above any press; the
 * physics checks against the motor and the drive give the real limits). */
#define PROF_MAX_ABS_VELOCITY_M_S      10.0
#define PROF_MAX_ABS_ACCEL_M_S2        1000.0
#define PROF_MAX_ABS_CRANK_SPEED_RAD_S 100.0
#define PROF_MIN_SEGMENT_S             0.001 /* shortest segment (one 1 kHz cycle) */
#define PROF_MAX_STEP_S                0.0005 /* cam grid step at most this (finer for short segments) */

typedef struct prof_point {
    double t_s;
    double s_m;
    /* Optional boundary conditions at the point (NAN when not given). */
    double v_m_s;   /* ram velocity */
    double a_m_s2;  /* ram acceleration */
    double w_rad_s; /* crank speed (the way to set speed at a dead centre) */
    law_kind_t law; /* law of the segment that starts here (unused on the last point) */
} prof_point_t;

typedef struct prof_profile {
    char name[CAM_NAME_LEN];
    char source[256];
    cam_mode_t mode;
    double cycle_time_s;
    int is_table; /* point table with cubic-spline interpolation instead of laws */
    int n_points;
    prof_point_t *points;
    int n_force; /* forming-force scenario, 0 = none */
    double force_h_m[CAM_MAX_FORCE_POINTS];
    double force_N[CAM_MAX_FORCE_POINTS];
    double force_unloading_N_m; /* force.unloading_stiffness_N_m: springback on the way up
                                 * (PROF_UNLOADING_STIFFNESS_N_M when not given) */
    double fe_window_m;         /* optional limits, 0 when absent */
    double tonnage_limit_N;
    double jerk_limit_rad_s3;
} prof_profile_t;

/* Key figures of a profile on a press (what `pressctl profile check` and ProfileStatus show). */
typedef struct prof_figures {
    double cycle_time_s;
    double spm;
    double crank_speed_max_rad_s;
    double crank_accel_max_rad_s2;
    double crank_jerk_max_rad_s3;
    double motor_speed_max_rpm;
    double motor_torque_peak_Nm;
    double motor_torque_rms_Nm;
    double force_peak_N;
    double force_capacity_ratio; /* max over the stroke of force / capacity(height) */
    double crank_torque_max_Nm;
    /* The shared drive checks' figures (drvcheck.h). */
    double motor_power_motoring_peak_W; /* tau w > 0 (Eq. 9), checked against the rating */
    double motor_power_regen_peak_W;    /* returned to the bus, against the braking capability */
    double bus_energy_drawn_J;          /* per stroke, from the DC bus */
    double bus_energy_returned_J;       /* per stroke, to the DC bus */
    double capacitor_energy_J;          /* caps the grid at the stroke's mean power */
} prof_figures_t;

/* The unloading stiffness of a force scenario that declares none: die + part, 500 kN/mm. */
#define PROF_UNLOADING_STIFFNESS_N_M 5e8

/* A forming-force scenario on its own (press-plant --workpiece FILE): a JSON object as a
 * profile's "force" member: {"heights_m": [...], "forces_N": [...], "unloading_stiffness_N_m":
 * K (optional), "comment": "..." (optional)}. */
typedef struct prof_force {
    int n;
    double h_m[CAM_MAX_FORCE_POINTS];
    double F_N[CAM_MAX_FORCE_POINTS];
    double unloading_stiffness_N_m;
} prof_force_t;

/* Reads and checks a force scenario file (the profile's rules for "force"). Returns the number
 * of problems added to diag. Set-up only. */
int prof_load_force(const char *path, const cfg_press_t *cfg, prof_force_t *out, diag_t *diag);

void prof_init(prof_profile_t *p);
void prof_fini(prof_profile_t *p);

/* Parses JSON text (len bytes, need not be NUL-terminated); `source` names it in messages.
 * Structural checks (types, ranges, counts, increasing times, heights in [0, stroke]) need the
 * stroke, hence the config. Returns the number of problems added to diag (0 = parsed). *out is
 * prof_fini'able whatever the result. */
int prof_parse(const char *text, size_t len, const char *source, const cfg_press_t *cfg,
               prof_profile_t *out, diag_t *diag);
int prof_load(const char *path, const cfg_press_t *cfg, prof_profile_t *out, diag_t *diag);

/* Compiles a parsed profile into a cam table (cam_init'ed here; caller cam_fini's). On problems
 * nothing is left allocated in *out. Messages number points and segments from 1. */
int prof_compile(const prof_profile_t *p, const cfg_press_t *cfg, cam_table_t *out, diag_t *diag);

/* Physics checks of a compiled profile against the press and its drive: crank speed against the
 * motor's maximum, peak motor torque (Eq. 7 and 13, forming force included) against the peak
 * torque, RMS torque (Eq. 16-17), force against the capacity curve, jerk limit. Fills figures
 * (always) and returns the number of problems. */
int prof_validate(const prof_profile_t *p, const cam_table_t *cam, const cfg_press_t *cfg,
                  prof_figures_t *fig, diag_t *diag);

/* All three in one: text -> validated cam table. Returns the number of problems; on 0, *out is
 * a valid table, otherwise nothing is left allocated in it. *fig is filled whenever the profile
 * compiled, valid or not. */
int prof_build(const char *text, size_t len, const char *source, const cfg_press_t *cfg,
               cam_table_t *out, prof_figures_t *fig, diag_t *diag);

#endif
