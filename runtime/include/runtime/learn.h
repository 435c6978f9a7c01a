/* learn: the forming force learned from stroke to stroke (issue 16, item 3).
 *
 * A real blank never matches the profile's force table. In every stroke the runtime measures the
 * force against ram height (the force estimated from the drive's torque, Eq. 7 solved for F,
 * sup_force_estimate) and learns a correction D(h) of the table's force per height bin, for the
 * down and the up stroke apart (the up stroke carries the springback the table knows nothing of).
 * At each good stroke's end, per bin the stroke measured (e = mean of F_measured - F_table over
 * the bin's samples, minus D):
 *     D <- lambda (D + gamma e)
 * with the learning gain gamma and the forgetting factor lambda ([learning] of the config;
 * lambda < 1 pulls D back towards the table where the strokes stop confirming it). The force
 * feedforward of the next strokes is F_table(h) + D(h) (D linear between bin centres, 0 where
 * no stroke measured), bounded to [0, the capacity limit at h] (the caller passes it). A new
 * profile resets D (learn_reset); learning can be switched off (the table alone is used, D is
 * kept) and reset from a client (pressctl cmd learn on|off|reset).
 *
 * learn_init() is set-up only; everything else is realtime-safe: fixed arrays, no allocation, no
 * locks, no I/O. */
#ifndef RUNTIME_LEARN_H
#define RUNTIME_LEARN_H

#include "press/cfg.h"

#define LEARN_BINS 400 /* per direction; height_max_m / LEARN_BINS each */

typedef struct learn_bin {
    double sum_N; /* this stroke: sum of F_measured - F_table */
    unsigned cnt;
    int known;  /* D has been learned here */
    double D_N; /* the correction of the table's force */
} learn_bin_t;

typedef struct learn {
    cfg_learn_t cfg;
    double bin_m;
    int on;                         /* learning and its feedforward in use */
    unsigned long strokes;          /* strokes learned since the last reset */
    double last_update_rms_N;       /* RMS of gamma e over the bins the last stroke measured */
    learn_bin_t bin[2][LEARN_BINS]; /* [0] down stroke, [1] up stroke */
} learn_t;

void learn_init(learn_t *l, const cfg_learn_t *cfg);
/* Forgets what was learned (a new profile, or pressctl cmd learn reset). */
void learn_reset(learn_t *l);
/* pressctl cmd learn on|off. */
void learn_set_on(learn_t *l, int on);
/* A stroke begins: drops what an unfinished stroke gathered. */
void learn_stroke_begin(learn_t *l);
/* One valid force sample: ram height, direction (ram speed < 0: down), the measured force and
 * the table's force for the same instant. Ignored when off or above height_max_m. */
void learn_sample(learn_t *l, double height_m, double ram_speed_m_s, double force_meas_N,
                  double force_table_N);
/* A stroke ended; good = without a trip. Updates D where it measured (when on). */
void learn_stroke_end(learn_t *l, int good);
/* The correction D at height h for the direction of ram_speed (0 where nothing is learned). */
double learn_correction(const learn_t *l, double height_m, double ram_speed_m_s);
/* The force feedforward: table + D when on, bounded to [0, limit_N]; the table when off. */
double learn_force(const learn_t *l, double height_m, double ram_speed_m_s, double table_N,
                   double limit_N);

#endif
