/* bdc: BDC compensation (issue 16, item 4), stroke to stroke.
 *
 * In every stroke the runtime takes the ram's height on its linear scale at the profile's lowest
 * commanded point (the last cycle there: the end of a dwell), against the command:
 *     e = s_cmd_min - s_scale
 * the figure summary.json reports per stroke as bdc_error_m. After a good stroke the height
 * offset of the next stroke is
 *     o <- clamp(o + gain e, -offset_max, +offset_max)            ([control] bdc_gain,
 *                                                                  bdc_offset_max_m)
 * and in that stroke the command near its lowest point is s_cmd + w o, with the window
 *     w = (1 + cos(pi min(1, (s_cmd - s_cmd_min) / BDC_WINDOW_M))) / 2
 * (1 at the lowest point, 0 from BDC_WINDOW_M above it, smooth). The height is put into the
 * target as a crank angle through the kinematics' regularised inverse, as the dual loop does
 * (fbloop.h): d_theta = w o ds / (ds^2 + ds0^2). Where the lowest point is above the mechanical
 * BDC that moves the ram by w o; at the mechanical BDC itself (ds/dtheta = 0, every profile of
 * the library ends its down stroke there) no crank angle moves the ram, and the offset reaches
 * the ram only on the way down to it and up from it (by w o ds^2 / (ds^2 + ds0^2)): the height at
 * BDC under load is the frame's stretch, which a crank cannot take up (a real press's slide
 * adjustment would). The offset applied is reported per stroke (bdc_offset_m). A new profile
 * resets it.
 *
 * bdc_init() is set-up only; the rest is realtime-safe (arithmetic on a fixed struct). */
#ifndef RUNTIME_BDC_H
#define RUNTIME_BDC_H

#include "press/cfg.h"

#define BDC_WINDOW_M 0.002 /* height above the lowest point over which the offset fades out */

typedef struct bdc {
    int on;
    double gain, max_m;
    double offset_m;      /* applied in this stroke */
    double next_m;        /* for the next stroke */
    double cmd_min_m;     /* this stroke's lowest command so far */
    double err_m;         /* the error there (command - scale) */
    int seen;             /* this stroke sampled its lowest point */
    double profile_min_m; /* the lowest command of the last complete stroke (for the window) */
    int have_min;
} bdc_t;

void bdc_init(bdc_t *b, const cfg_press_t *cfg);
void bdc_reset(bdc_t *b);
void bdc_stroke_begin(bdc_t *b);
/* A cycle of the cam: the command's height and the scale's reading of the sampled cycle. */
void bdc_sample(bdc_t *b, double s_cmd_m, double s_scale_m);
/* The stroke ended (good: completed without a trip): the next stroke's offset. */
void bdc_stroke_end(bdc_t *b, int good);
/* The height to add to the command at s_cmd in this stroke (w o; 0 when off). */
double bdc_height(const bdc_t *b, double s_cmd_m);

#endif
