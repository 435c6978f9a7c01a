#include "runtime/learn.h"

#include <math.h>
#include <string.h>

void learn_init(learn_t *l, const cfg_learn_t *cfg)
{
    memset(l, 0, sizeof *l);
    l->cfg = *cfg;
    l->bin_m = cfg->height_max_m > 0 ? cfg->height_max_m / LEARN_BINS : 0.0;
    l->on = cfg->enabled > 0;
}

void learn_reset(learn_t *l)
{
    memset(l->bin, 0, sizeof l->bin);
    l->strokes = 0;
    l->last_update_rms_N = 0.0;
}

void learn_set_on(learn_t *l, int on)
{
    l->on = on != 0;
    learn_stroke_begin(l);
}

void learn_stroke_begin(learn_t *l)
{
    for (int d = 0; d < 2; d++)
        for (int i = 0; i < LEARN_BINS; i++) {
            l->bin[d][i].sum_N = 0.0;
            l->bin[d][i].cnt = 0;
        }
}

static int dir_of(double v)
{
    return v < 0.0 ? 0 : 1;
}

void learn_sample(learn_t *l, double height_m, double ram_speed_m_s, double force_meas_N,
                  double force_table_N)
{
    if (!l->on || !(l->bin_m > 0) || !(height_m >= 0.0) || !(height_m < l->cfg.height_max_m))
        return;
    int i = (int)floor(height_m / l->bin_m);
    if (i >= LEARN_BINS)
        return;
    learn_bin_t *b = &l->bin[dir_of(ram_speed_m_s)][i];
    b->sum_N += force_meas_N - force_table_N;
    b->cnt++;
}

void learn_stroke_end(learn_t *l, int good)
{
    if (good && l->on) {
        double g = l->cfg.gain, lam = l->cfg.forgetting, sq = 0.0;
        unsigned n = 0;
        for (int d = 0; d < 2; d++)
            for (int i = 0; i < LEARN_BINS; i++) {
                learn_bin_t *b = &l->bin[d][i];
                if (b->cnt == 0)
                    continue;
                double e = b->sum_N / b->cnt - b->D_N;
                b->D_N = lam * (b->D_N + g * e);
                b->known = 1;
                sq += g * e * g * e;
                n++;
            }
        l->strokes++;
        l->last_update_rms_N = n > 0 ? sqrt(sq / n) : 0.0;
    }
    learn_stroke_begin(l);
}

double learn_correction(const learn_t *l, double height_m, double ram_speed_m_s)
{
    if (!(l->bin_m > 0) || !(height_m >= 0.0) || !(height_m < l->cfg.height_max_m))
        return 0.0;
    const learn_bin_t *row = l->bin[dir_of(ram_speed_m_s)];
    /* Linear between the two bin centres around h; a bin nothing was learned in counts as 0. */
    double u = height_m / l->bin_m - 0.5;
    int i0 = (int)floor(u);
    double f = u - i0;
    double a = i0 >= 0 && row[i0].known ? row[i0].D_N : 0.0;
    double b = i0 + 1 < LEARN_BINS && row[i0 + 1].known ? row[i0 + 1].D_N : 0.0;
    if (i0 < 0)
        a = b;
    if (i0 + 1 >= LEARN_BINS)
        b = a;
    return a + f * (b - a);
}

double learn_force(const learn_t *l, double height_m, double ram_speed_m_s, double table_N,
                   double limit_N)
{
    if (!l->on)
        return table_N;
    double F = table_N + learn_correction(l, height_m, ram_speed_m_s);
    if (F > limit_N)
        F = limit_N;
    return F > 0.0 ? F : 0.0;
}
