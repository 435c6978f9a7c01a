/* spsc: a fixed-size single-producer / single-consumer ring of fixed-size elements, lock-free
 * (C11 acquire/release atomics on two indices). It carries records, events and commands between
 * the realtime cycle and the non-realtime threads, in either direction.
 *
 * spsc_init()/spsc_fini() allocate: set-up only.
 * spsc_push(), spsc_pop(), spsc_count(): realtime-safe: no allocation, no locks, no I/O. One thread
 * pushes, one thread pops. */
#ifndef RUNTIME_SPSC_H
#define RUNTIME_SPSC_H

#include <stdatomic.h>
#include <stddef.h>

typedef struct spsc {
    unsigned char *buf;
    size_t elem_size;
    size_t capacity;               /* a power of two */
    _Atomic size_t head;           /* next slot to write (producer) */
    _Atomic size_t tail;           /* next slot to read (consumer) */
    _Atomic unsigned long dropped; /* pushes refused because the ring was full */
} spsc_t;

/* capacity is rounded up to a power of two. Returns 0 or -1 (allocation failed, bad sizes). */
int spsc_init(spsc_t *q, size_t elem_size, size_t capacity);
void spsc_fini(spsc_t *q);

/* Copies one element in. Returns 0, or -1 when full (counted in dropped). Producer only. */
int spsc_push(spsc_t *q, const void *elem);
/* Copies one element out. Returns 0, or -1 when empty. Consumer only. */
int spsc_pop(spsc_t *q, void *elem);
/* Elements waiting (a snapshot; exact for the calling side's own operations). */
size_t spsc_count(spsc_t *q);
unsigned long spsc_dropped(spsc_t *q);

#endif
