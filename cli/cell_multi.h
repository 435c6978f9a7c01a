/* cell_multi: press-cell --presses N, several presses in one cell. Each press is a cell of its
 * own (this program again, as a child, with --press press-K, the shared --domain, --out
 * OUT/press-K and, with --hmi, its own bridge port), all on one DDS domain, keyed by press id;
 * this parent starts them, forwards Ctrl-C (each stops its press at TDC), waits for all and
 * prints each press's own summary. set-up only. */
#ifndef PRESS_CELL_MULTI_H
#define PRESS_CELL_MULTI_H

typedef struct cell_multi {
    int presses;        /* N >= 2: press-1 .. press-N */
    int domain;         /* the domain every sub-cell uses */
    const char *out;    /* parent folder: OUT/press-K per press, OUT/press-K.log its output */
    const char *listen; /* with hmi: ADDR:PORT of press-1; press-K gets PORT + K - 1 */
    int hmi;
} cell_multi_t;

/* Runs the sub-cells with argv (press-cell's own arguments) less --presses, --press, --domain,
 * --out and --listen. Returns the first non-zero exit code of a sub-cell in press order, 0 when
 * all ended with 0, 3 when one could not be started; `interrupted` is polled (a signal counter)
 * and forwarded as SIGINT. */
int cell_multi_run(const cell_multi_t *m, int argc, char **argv, volatile const int *interrupted);

#endif
