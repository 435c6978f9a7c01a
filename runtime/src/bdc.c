#include "runtime/bdc.h"

#include <math.h>
#include <string.h>

void bdc_init(bdc_t *b, const cfg_press_t *cfg)
{
    memset(b, 0, sizeof *b);
    b->on = cfg->control.bdc_comp > 0;
    b->gain = cfg->control.bdc_gain;
    b->max_m = cfg->control.bdc_offset_max_m;
    b->cmd_min_m = INFINITY;
}

void bdc_reset(bdc_t *b)
{
    b->offset_m = b->next_m = 0.0;
    b->seen = 0;
    b->have_min = 0;
    b->cmd_min_m = INFINITY;
}

void bdc_stroke_begin(bdc_t *b)
{
    b->offset_m = b->on ? b->next_m : 0.0;
    b->cmd_min_m = INFINITY;
    b->seen = 0;
}

void bdc_sample(bdc_t *b, double s_cmd_m, double s_scale_m)
{
    if (s_cmd_m <= b->cmd_min_m + 1e-9) { /* the lowest commanded point; its last cycle */
        b->cmd_min_m = fmin(b->cmd_min_m, s_cmd_m);
        b->err_m = s_cmd_m - s_scale_m;
        b->seen = 1;
    }
}

void bdc_stroke_end(bdc_t *b, int good)
{
    if (!good || !b->seen)
        return;
    b->profile_min_m = b->cmd_min_m;
    b->have_min = 1;
    double o = b->offset_m + b->gain * b->err_m;
    b->next_m = o > b->max_m ? b->max_m : o < -b->max_m ? -b->max_m : o;
}

double bdc_height(const bdc_t *b, double s_cmd_m)
{
    if (!b->on || !b->have_min || b->offset_m == 0.0)
        return 0.0;
    double u = (s_cmd_m - b->profile_min_m) / BDC_WINDOW_M;
    if (u >= 1.0)
        return 0.0;
    if (u < 0.0)
        u = 0.0;
    return 0.5 * (1.0 + cos(M_PI * u)) * b->offset_m;
}
