/* hist: a fixed latency histogram (1 us bins up to HIST_MAX_US, then one overflow bin) that the
 * realtime thread fills and a non-realtime thread reads for p50/p99/max. Counters are relaxed
 * atomics: a reader sees a consistent-enough snapshot without stopping the writer.
 *
 * hist_init() is set-up only; hist_add(), hist_reset(): realtime-safe, by the writer: no
 * allocation, no locks, no I/O; hist_quantile_us(), hist_max_us(): any thread (a quantile read
 * during a reset is one of what was there or what is left). */
#ifndef RUNTIME_HIST_H
#define RUNTIME_HIST_H

#include <stdatomic.h>
#include <stdint.h>

#define HIST_MAX_US 20000

typedef struct hist {
    _Atomic uint32_t bins[HIST_MAX_US + 1];
    _Atomic uint64_t count;
    _Atomic uint64_t max_ns;
} hist_t;

void hist_init(hist_t *h);
void hist_add(hist_t *h, int64_t ns);
/* Empties the histogram (the writer's thread; relaxed stores: 20,001 bins, some microseconds). */
void hist_reset(hist_t *h);
/* The q-quantile (0..1) in us (bin upper edge); 0 when empty. */
double hist_quantile_us(hist_t *h, double q);
double hist_max_us(hist_t *h);
uint64_t hist_count(hist_t *h);
/* The samples of `us` microseconds or more. */
uint64_t hist_count_from(hist_t *h, int us);

#endif
