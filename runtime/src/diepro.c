#include "runtime/diepro.h"

#include <math.h>
#include <string.h>

void diepro_init(diepro_t *d, const cfg_diepro_t *cfg)
{
    memset(d, 0, sizeof *d);
    d->cfg = *cfg;
    d->bin_m = cfg->height_max_m > 0 ? cfg->height_max_m / DIEPRO_BINS : 0.0;
    d->learn_strokes = cfg->learn_strokes >= 1 ? (unsigned)cfg->learn_strokes : 1u;
}

void diepro_reset(diepro_t *d)
{
    memset(d->bin, 0, sizeof d->bin);
    d->learned = 0;
    d->armed = 0;
}

void diepro_stroke_begin(diepro_t *d)
{
    for (int i = 0; i < DIEPRO_BINS; i++) {
        d->bin[i].sum_N = 0.0;
        d->bin[i].cnt = 0;
    }
}

void diepro_stroke_end(diepro_t *d, int good)
{
    if (good && !d->armed) {
        for (int i = 0; i < DIEPRO_BINS; i++) {
            diepro_bin_t *b = &d->bin[i];
            if (b->cnt == 0)
                continue;
            /* Welford's update with this stroke's mean force in the bin. */
            double x = b->sum_N / b->cnt;
            b->n++;
            double dx = x - b->mean_N;
            b->mean_N += dx / b->n;
            b->m2_N2 += dx * (x - b->mean_N);
        }
        if (++d->learned >= d->learn_strokes)
            d->armed = 1;
    }
    diepro_stroke_begin(d);
}

/* Bin index of height h, or -1 outside [0, height_max_m). */
static int bin_of(const diepro_t *d, double h)
{
    if (!(d->bin_m > 0) || !(h >= 0.0))
        return -1;
    double i = floor(h / d->bin_m);
    return i < DIEPRO_BINS ? (int)i : -1;
}

static int bin_learned(const diepro_t *d, int i)
{
    return i >= 0 && i < DIEPRO_BINS && d->bin[i].n >= d->learn_strokes;
}

int diepro_band(const diepro_t *d, double height_m, double *lo, double *hi, double *mean)
{
    if (!d->armed)
        return 0;
    /* The two bin centres around h: i0 below or at, i1 = i0 + 1 above. */
    double u = height_m / d->bin_m - 0.5;
    int i0 = (int)floor(u);
    double f = u - i0;
    if (!bin_learned(d, i0) || !bin_learned(d, i0 + 1)) {
        /* At the edge of the learned range: the bin that holds h alone. */
        int i = bin_of(d, height_m);
        if (!bin_learned(d, i))
            return 0;
        i0 = i;
        f = 0.0;
    }
    const diepro_bin_t *a = &d->bin[i0], *b = f > 0.0 ? &d->bin[i0 + 1] : a;
    double n = d->learn_strokes;
    double sa = n > 1 ? sqrt(a->m2_N2 / (a->n - 1)) : 0.0;
    double sb = n > 1 ? sqrt(b->m2_N2 / (b->n - 1)) : 0.0;
    double m = a->mean_N + f * (b->mean_N - a->mean_N);
    double sig = sa + f * (sb - sa);
    double half = d->cfg.k_sigma * sig;
    if (half < d->cfg.min_band_N)
        half = d->cfg.min_band_N;
    if (half < d->cfg.min_band_ratio * fabs(m))
        half = d->cfg.min_band_ratio * fabs(m);
    *lo = m - half;
    *hi = m + half;
    if (mean != NULL)
        *mean = m;
    return 1;
}

int diepro_sample(diepro_t *d, double height_m, double force_N, sup_trip_t *trip)
{
    trip->alarm = SUP_NONE;
    if (!(d->cfg.enabled > 0) || !(height_m < d->cfg.height_max_m))
        return 0;
    if (!d->armed) {
        int i = bin_of(d, height_m);
        if (i >= 0) {
            d->bin[i].sum_N += force_N;
            d->bin[i].cnt++;
        }
        return 0;
    }
    double lo, hi;
    if (!diepro_band(d, height_m, &lo, &hi, NULL) || (force_N >= lo && force_N <= hi))
        return 0;
    trip->alarm = SUP_DIE_PROTECTION;
    trip->value = force_N;
    trip->limit_lo = lo;
    trip->limit = hi;
    trip->height_m = height_m;
    return 1;
}
