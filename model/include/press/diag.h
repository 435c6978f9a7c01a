/* diag: a list of problems found while reading or checking something a person wrote (a config,
 * a profile). Each message names the file, the place, the quantity, the value and the limit.
 * set-up only (it allocates). */
#ifndef PRESS_DIAG_H
#define PRESS_DIAG_H

#include <stddef.h>

typedef struct diag {
    int count;  /* problems added, including those dropped past the cap */
    int n_msgs; /* messages kept */
    char **msgs;
    int cap;
} diag_t;

#define DIAG_MAX_MSGS 256

void diag_init(diag_t *d);
void diag_fini(diag_t *d);
/* Adds one problem (printf-style message). */
void diag_add(diag_t *d, const char *fmt, ...) __attribute__((format(printf, 2, 3)));
/* All messages joined with '\n' into buf (truncated to n). Returns the length written. */
size_t diag_join(const diag_t *d, char *buf, size_t n);

#endif
