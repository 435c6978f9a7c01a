/* diepro: die protection, the tonnage signature of a stroke (issue 16, item 5).
 *
 * Real presses watch each stroke's force against the force of the strokes before it: a double
 * blank, a missing blank or a slug in the die changes the force long before it reaches the press's
 * capacity. From the first learn_strokes good strokes of a profile ([die_protection] of the
 * config) diepro learns the force against ram height on the down stroke, below height_max_m, in
 * DIEPRO_BINS bins: per bin the mean and the standard deviation over the strokes of each stroke's
 * mean force in the bin (Welford). Then it is armed: a sample whose force leaves
 *     mean(h) +- max(k_sigma sigma(h), min_band_N, min_band_ratio |mean(h)|)
 * (mean and sigma linear between the centres of the two bins around h, both learned in every one
 * of the learn_strokes strokes) is a trip, in the cycle of the sample. Heights no learning stroke
 * measured in all of its strokes are not watched. It is separate from the capacity (tonnage)
 * limit of sup.h, which stays.
 *
 * A stroke is good when it ends (diepro_stroke_end) without a trip; a stroke cut short (an
 * ErrorStop, a halt) is dropped (diepro_stroke_begin clears what it gathered). A new profile
 * resets the envelope (diepro_reset).
 *
 * diepro_init() is set-up only; everything else is realtime-safe: fixed arrays, no allocation,
 * no locks, no I/O. */
#ifndef RUNTIME_DIEPRO_H
#define RUNTIME_DIEPRO_H

#include "press/cfg.h"
#include "runtime/sup.h"

#define DIEPRO_BINS 200

/* One height bin: this stroke's sum and count, the learned strokes' statistics. */
typedef struct diepro_bin {
    double sum_N;
    unsigned cnt;
    unsigned n;    /* learned strokes that measured this bin */
    double mean_N; /* over those strokes (of each stroke's bin mean) */
    double m2_N2;  /* Welford's sum of squared deviations */
} diepro_bin_t;

typedef struct diepro {
    cfg_diepro_t cfg;
    double bin_m;           /* height_max_m / DIEPRO_BINS */
    unsigned learn_strokes; /* from the config */
    unsigned learned;       /* good strokes learned so far */
    int armed;
    diepro_bin_t bin[DIEPRO_BINS];
} diepro_t;

void diepro_init(diepro_t *d, const cfg_diepro_t *cfg);
/* Forgets the envelope (a new profile). */
void diepro_reset(diepro_t *d);
/* A stroke begins: drops what an unfinished stroke gathered. */
void diepro_stroke_begin(diepro_t *d);
/* A stroke ended; good = without a trip. Learns it while not armed; arms at learn_strokes. */
void diepro_stroke_end(diepro_t *d, int good);
/* The band at height h. Returns 1 with [*lo, *hi] (and the learned mean in *mean, may be NULL)
 * where the envelope is learned, else 0. */
int diepro_band(const diepro_t *d, double height_m, double *lo, double *hi, double *mean);
/* One valid force sample of the down stroke at ram height h. While learning it is gathered;
 * once armed it is checked: returns 1 with SUP_DIE_PROTECTION in *trip (value = force,
 * [limit_lo, limit] = the band, height) when it is outside the band, else 0. Nothing happens
 * when disabled or above height_max_m. */
int diepro_sample(diepro_t *d, double height_m, double force_N, sup_trip_t *trip);

#endif
