#include "runtime/hist.h"

void hist_init(hist_t *h)
{
    for (int i = 0; i <= HIST_MAX_US; i++)
        atomic_init(&h->bins[i], 0);
    atomic_init(&h->count, 0);
    atomic_init(&h->max_ns, 0);
}

void hist_add(hist_t *h, int64_t ns)
{
    if (ns < 0)
        ns = 0;
    int64_t us = ns / 1000;
    if (us > HIST_MAX_US)
        us = HIST_MAX_US;
    atomic_fetch_add_explicit(&h->bins[us], 1, memory_order_relaxed);
    atomic_fetch_add_explicit(&h->count, 1, memory_order_relaxed);
    uint64_t m = atomic_load_explicit(&h->max_ns, memory_order_relaxed);
    if ((uint64_t)ns > m)
        atomic_store_explicit(&h->max_ns, (uint64_t)ns, memory_order_relaxed);
}

void hist_reset(hist_t *h)
{
    atomic_store_explicit(&h->count, 0, memory_order_relaxed);
    for (int i = 0; i <= HIST_MAX_US; i++)
        atomic_store_explicit(&h->bins[i], 0, memory_order_relaxed);
    atomic_store_explicit(&h->max_ns, 0, memory_order_relaxed);
}

double hist_quantile_us(hist_t *h, double q)
{
    /* The total of the bins as read, not `count`: a quantile stays one of the bins it was read
     * from while the writer adds or resets. */
    uint64_t n = 0;
    for (int i = 0; i <= HIST_MAX_US; i++)
        n += atomic_load_explicit(&h->bins[i], memory_order_relaxed);
    if (n == 0)
        return 0.0;
    uint64_t want = (uint64_t)(q * (double)n);
    if (want >= n)
        want = n - 1;
    uint64_t acc = 0;
    for (int i = 0; i <= HIST_MAX_US; i++) {
        acc += atomic_load_explicit(&h->bins[i], memory_order_relaxed);
        if (acc > want)
            return (double)(i + 1);
    }
    return (double)HIST_MAX_US;
}

double hist_max_us(hist_t *h)
{
    return (double)atomic_load_explicit(&h->max_ns, memory_order_relaxed) / 1000.0;
}

uint64_t hist_count_from(hist_t *h, int us)
{
    uint64_t n = 0;
    for (int i = us < 0 ? 0 : us; i <= HIST_MAX_US; i++)
        n += atomic_load_explicit(&h->bins[i], memory_order_relaxed);
    return n;
}

uint64_t hist_count(hist_t *h)
{
    return atomic_load_explicit(&h->count, memory_order_relaxed);
}
