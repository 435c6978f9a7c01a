/* cell_multi: press-cell --presses N, several presses in one cell. Each press is a cell of its
 * own (this program again, as a child, with --press press-K, the shared --domain and --out
 * OUT/press-K), all on one DDS domain, keyed by press id; with --hmi this parent starts one
 * press-hmi-bridge for all of them (--press press-1 ... --press press-N on --listen: the page
 * selects the press; under --security as DIR/bridge) before the presses and stops it after the
 * last. It forwards Ctrl-C (each stops its press at TDC), waits for all and prints each press's
 * own summary. set-up only. */
#ifndef PRESS_CELL_MULTI_H
#define PRESS_CELL_MULTI_H

typedef struct cell_multi {
    int presses;        /* N >= 2: press-1 .. press-N */
    int domain;         /* the domain every sub-cell uses */
    const char *out;    /* parent folder: OUT/press-K per press, OUT/press-K.log its output */
    const char *listen; /* with hmi: ADDR:PORT of the one bridge for every press */
    int hmi;
    const char *config;     /* the bridge's --config (the presses' configuration) */
    const char *dds_config; /* --dds-config for the bridge, NULL: none */
    const char *security;   /* --security DIR: the bridge runs as DIR/bridge; NULL: none */
} cell_multi_t;

/* Runs the sub-cells with argv (press-cell's own arguments) less --presses, --press, --domain,
 * --out, --listen and --hmi. Returns the first non-zero exit code of a sub-cell in press order, 0
 * when all ended with 0, 3 when one (or the bridge) could not be started, 4 when the bridge died
 * while the presses ran (they are then stopped); `interrupted` is polled (a signal counter) and
 * forwarded as SIGINT. */
int cell_multi_run(const cell_multi_t *m, int argc, char **argv, volatile const int *interrupted);

#endif
