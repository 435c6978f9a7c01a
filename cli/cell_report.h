/* cell_report: the evidence of a press-cell run, computed after the run from cycles.csv (every
 * PressState the runtime recorded): summary.json, the PNG plots and the demo's table beside the
 * paper's figures.
 *
 * Figures of the motion are taken over the production strokes only, i.e. the rows whose axis
 * state is SynchronizedMotion (the cam running): power-on, homing and the rest at TDC are not
 * part of the press's duty. set-up only (reads files, allocates). */
#ifndef PRESS_CELL_REPORT_H
#define PRESS_CELL_REPORT_H

#include <stdbool.h>
#include <stdio.h>

#include "press/cfg.h"

/* One completed production stroke (summary.json per_stroke[]). */
typedef struct report_stroke {
    unsigned long stroke;         /* 1, 2, ... in the run */
    double touch_fe_max_m;        /* max |following error| below the contact height */
    double fe_max_m;              /* over the stroke */
    double bdc_height_m;          /* the ram scale (ram_height_act_m) at the stroke's lowest
                                   * commanded point (the last row there: the end of a dwell) */
    double bdc_error_m;           /* the command there minus bdc_height_m */
    double bdc_offset_m;          /* the BDC compensation's height offset applied in the stroke
                                   * (cycles.csv bdc_offset_m, runtime/bdc.h); NaN: none */
    double force_peak_measured_N; /* the plant's true force (force_measured_N), NaN: none */
    double force_peak_expected_N; /* the cam table's (force_expected_N) */
    double torque_ff_error_rms_ratio;
    /* Accumulators. */
    double sum_tq2, sum_err2, cmd_min;
} report_stroke_t;

#define REPORT_MAX_STROKES 2000 /* per_stroke lists the first this many */

/* Everything summary.json holds (its keys are these names exactly), plus a few figures for the
 * demo's table that are not part of summary.json. */
typedef struct report {
    /* summary.json */
    unsigned long strokes_completed;
    char mode[16];
    char profile[65];
    char plant[16]; /* "realistic" (the config's non-idealities) or "ideal" (--plant-arg --ideal) */
    double cycle_time_s;
    double spm;
    double following_error_max_m;       /* max |ram command - ram encoder| over the strokes */
    double following_error_touch_max_m; /* the same, only where in_touch (below contact height) */
    double motor_torque_peak_Nm;        /* max |actual| */
    double motor_torque_rms_Nm;         /* Eq. (16) over whole strokes */
    double torque_ff_error_rms_ratio;   /* RMS(actual - feedforward) / RMS(actual) */
    /* Peak forming force on the ram, measured: the plant's true force (cycles.csv
     * force_measured_N, from PlantTruth; a recording's forming_force_N column is the same); NaN
     * when the recording has no measurement. The cam table's expectation and the runtime's
     * estimate from the drive torque beside it. */
    double ram_force_peak_N;
    double force_peak_expected_N;
    double force_peak_estimated_N;
    bool force_mismatch; /* |measured - expected| peak > 10 % of the expected peak: a warning */
    /* Per completed stroke, and the standard deviation (sample, n - 1) of bdc_height_m over the
     * last 5 of them (0 with fewer than 2). */
    unsigned long n_per_stroke;
    report_stroke_t per_stroke[REPORT_MAX_STROKES];
    double bdc_repeatability_m;
    /* Regeneration from the plant's truth (cycles.csv bus_power_W) over the production strokes:
     * per stroke drawn from and returned to the DC bus, the peak returned, and the capacitor
     * energy that caps the grid at the mean power (drvcheck.h); NaN without the truth. */
    double energy_drawn_J_per_stroke, energy_returned_J_per_stroke;
    double regen_power_peak_W, capacitor_energy_J;
    unsigned long long cycles;
    unsigned long overruns;
    unsigned long frames_lost;
    double sim_speed_factor; /* simulated s per wall s */
    char final_state[32];
    /* not in summary.json */
    double crank_speed_max_rad_s;
    unsigned long rows;        /* rows in cycles.csv */
    unsigned long rows_motion; /* rows of the production strokes */
    unsigned long rows_touch;
    unsigned long cycle_gaps; /* rows whose cycle is not the previous + 1 */
} report_t;

/* Reads cycles.csv (columns named as PressState's fields, in any order; see
 * client_state_csv_header) and fills the figures computed from it: following error, torque,
 * force, crank speed, row counts, and strokes_completed (stroke_count at the end of the strokes
 * minus at their start) when the CSV shows strokes. Returns 0, or -1 with the reason in err. */
int report_from_csv(const char *csv_path, report_t *r, char *err, size_t errlen);

/* Writes summary.json with exactly the keys of the issue. Returns 0 or -1 (errno). */
int report_write_json(const char *path, const report_t *r);

/* Draws the plots of the run into out_dir from cycles.csv: ram height command and actual,
 * following error, motor torque feedforward and actual, forming force against ram height over
 * the capacity curve (cfg_capacity_N). Names written are added to names[] (up to max) as paths.
 * Returns the number of plots written, or -1 with the reason in err. */
int report_plots(const char *csv_path, const char *out_dir, const cfg_press_t *cfg,
                 char names[][512], int max, char *err, size_t errlen);

/* The summary as a table for people; with `paper` set, a column with the paper's figure beside
 * each of ours (the demo). */
void report_print(FILE *f, const report_t *r, bool paper);

#endif
