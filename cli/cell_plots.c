/* cell_plots: the run's PNG plots (report_plots in cell_report.h). They are drawn through the
 * project's gnuplot wrapper (cli/plot.h), which lands with `pressctl size`; until then press-cell
 * writes no plots and says so. */
#include "cell_report.h"

int report_plots(const char *csv_path, const char *out_dir, const cfg_press_t *cfg,
                 char names[][512], int max, char *err, size_t errlen)
{
    (void)csv_path, (void)out_dir, (void)cfg, (void)names, (void)max;
    snprintf(err, errlen, "not drawn: the plotting module (cli/plot.h) is not built yet");
    return -1;
}
