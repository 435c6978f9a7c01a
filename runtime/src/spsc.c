#include "runtime/spsc.h"

#include <stdlib.h>
#include <string.h>

int spsc_init(spsc_t *q, size_t elem_size, size_t capacity)
{
    memset(q, 0, sizeof *q);
    if (elem_size == 0 || capacity == 0 || capacity > ((size_t)1 << 24))
        return -1;
    size_t cap = 1;
    while (cap < capacity)
        cap <<= 1;
    /* calloc touches nothing; memset prefaults the pages so the cycle never takes a page fault
     * on first use of a slot (mlockall keeps them). */
    q->buf = malloc(elem_size * cap);
    if (q->buf == NULL)
        return -1;
    memset(q->buf, 0, elem_size * cap);
    q->elem_size = elem_size;
    q->capacity = cap;
    atomic_init(&q->head, 0);
    atomic_init(&q->tail, 0);
    atomic_init(&q->dropped, 0);
    return 0;
}

void spsc_fini(spsc_t *q)
{
    free(q->buf);
    memset(q, 0, sizeof *q);
}

int spsc_push(spsc_t *q, const void *elem)
{
    size_t h = atomic_load_explicit(&q->head, memory_order_relaxed);
    size_t t = atomic_load_explicit(&q->tail, memory_order_acquire);
    if (h - t >= q->capacity) {
        atomic_fetch_add_explicit(&q->dropped, 1, memory_order_relaxed);
        return -1;
    }
    memcpy(q->buf + (h & (q->capacity - 1)) * q->elem_size, elem, q->elem_size);
    atomic_store_explicit(&q->head, h + 1, memory_order_release);
    return 0;
}

int spsc_pop(spsc_t *q, void *elem)
{
    size_t t = atomic_load_explicit(&q->tail, memory_order_relaxed);
    size_t h = atomic_load_explicit(&q->head, memory_order_acquire);
    if (h == t)
        return -1;
    memcpy(elem, q->buf + (t & (q->capacity - 1)) * q->elem_size, q->elem_size);
    atomic_store_explicit(&q->tail, t + 1, memory_order_release);
    return 0;
}

size_t spsc_count(spsc_t *q)
{
    size_t h = atomic_load_explicit(&q->head, memory_order_acquire);
    size_t t = atomic_load_explicit(&q->tail, memory_order_acquire);
    return h - t;
}

unsigned long spsc_dropped(spsc_t *q)
{
    return atomic_load_explicit(&q->dropped, memory_order_relaxed);
}
