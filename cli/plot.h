/* plot: x-y line plots as PNG through gnuplot (Debian gnuplot-nox, pngcairo terminal), for the
 * command-line tools (pressctl size, press-cell). For each plot it writes the data next to the
 * image (NAME.dat, one block per series) and the script (NAME.gp), then runs gnuplot on the
 * script; both files are kept so a figure can be restyled and redrawn by hand.
 *
 * The gnuplot program is $PRESS_GNUPLOT when set, else `gnuplot` on the PATH.
 * set-up only: writes files and starts a process. */
#ifndef PRESS_PLOT_H
#define PRESS_PLOT_H

#include <stddef.h>

typedef struct plot_series {
    const char *title;   /* legend entry */
    const double *x, *y; /* element i is x[i * stride], y[i * stride] */
    size_t n;
    size_t stride;         /* in doubles; 0 = 1 (plain arrays) */
    double xscale, yscale; /* multiplied on output, for units at the edge (0 = 1) */
    int y2;                /* draw against the right-hand axis */
    const char *style;     /* gnuplot "with" clause; NULL = "lines lw 2" */
} plot_series_t;

typedef struct plot_spec {
    const char *title, *xlabel, *ylabel, *y2label; /* y2label NULL = no right-hand axis */
    double xmin, xmax, ymin, ymax, y2min, y2max;   /* NAN = automatic */
    int width_px, height_px;
    int n_series;
    const plot_series_t *series;
} plot_spec_t;

/* Automatic ranges, 1000 x 600 pixels, no series. */
void plot_spec_init(plot_spec_t *spec);

/* Draws spec into path_png (which must end in ".png"; NAME.dat and NAME.gp go beside it).
 * Returns 0, or -1 with a message naming the file or the gnuplot failure in err. */
int plot_xy(const char *path_png, const plot_spec_t *spec, char *err, size_t errlen);

#endif
