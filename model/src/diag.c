#include "press/diag.h"

#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

void diag_init(diag_t *d)
{
    memset(d, 0, sizeof *d);
}

void diag_fini(diag_t *d)
{
    for (int i = 0; i < d->n_msgs; i++)
        free(d->msgs[i]);
    free(d->msgs);
    memset(d, 0, sizeof *d);
}

void diag_add(diag_t *d, const char *fmt, ...)
{
    d->count++;
    if (d->n_msgs >= DIAG_MAX_MSGS)
        return;
    if (d->n_msgs == d->cap) {
        int ncap = d->cap ? 2 * d->cap : 8;
        char **nm = realloc(d->msgs, (size_t)ncap * sizeof *nm);
        if (nm == NULL)
            return;
        d->msgs = nm;
        d->cap = ncap;
    }
    va_list ap;
    va_start(ap, fmt);
    char buf[512];
    vsnprintf(buf, sizeof buf, fmt, ap);
    va_end(ap);
    char *m = strdup(buf);
    if (m != NULL)
        d->msgs[d->n_msgs++] = m;
}

size_t diag_join(const diag_t *d, char *buf, size_t n)
{
    size_t len = 0;
    if (n == 0)
        return 0;
    buf[0] = '\0';
    for (int i = 0; i < d->n_msgs; i++) {
        int w = snprintf(buf + len, n - len, "%s%s", i ? "\n" : "", d->msgs[i]);
        if (w < 0 || (size_t)w >= n - len) {
            len = n - 1;
            break;
        }
        len += (size_t)w;
    }
    if (d->count > d->n_msgs && len + 40 < n)
        len += (size_t)snprintf(buf + len, n - len, "\n(%d more problems)", d->count - d->n_msgs);
    return len;
}
