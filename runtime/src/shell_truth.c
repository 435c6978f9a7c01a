/* press-runtime's recording of the plant's truth: the PlantTruth a simulated plant publishes
 * (press-plant; a real press has none) is joined into cycles.csv by cycle, so that the recording
 * holds the force that acted (force_measured_N), not only the runtime's expectation and
 * estimate. Non-realtime side only: the realtime cycle never sees the truth.
 *
 * Matching: the record of cycle k describes the instant t = k T, the state the answer to cycle
 * k - 1 reports; the plant's truth of that answer carries cycle = k - 1. The samples are taken
 * into a ring by cycle in the reader's data-available listener (Cyclone's receive thread, the
 * one that delivers the plant's answers: a busy non-realtime thread cannot make the reader's
 * history overflow), under a mutex the non-realtime side also takes. A record waits for its
 * truth in a FIFO (at most SHELL_TRUTH_WAIT_NS of wall time, or until a newer truth has come: the
 * sample was lost) and is written in order; without any truth (a real drive, or a plant that
 * never published) the truth columns are NaN after the wait. Everything here may allocate. */
#include <math.h>
#include <pthread.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

#include "shell__internal.h"

/* A truth sample is kept for this many cycles back. */
#define TRUTH_RING 16384
/* Records waiting for their truth (a lockstep run at 30x real time makes 6000 in 200 ms). */
#define PENDING_MAX 16384
/* How long a record waits for its truth before it is written without. */
#define SHELL_TRUTH_WAIT_NS 200000000LL

typedef struct truth_slot {
    uint64_t cycle;
    int valid;
    double force_N, height_m, bus_power_W;
} truth_slot_t;

typedef struct pending {
    rt_record_t r;
    int64_t t_ns;
} pending_t;

struct shell_truth {
    dds_entity_t rd;
    pthread_mutex_t mu; /* ring, have_any, newest: the listener writes, the recorder reads */
    const char *press;
    truth_slot_t ring[TRUTH_RING];
    int have_any;
    uint64_t newest;
    pending_t *q;
    size_t head, n;
};

static int64_t mono_ns(void)
{
    struct timespec t;
    clock_gettime(CLOCK_MONOTONIC, &t);
    return (int64_t)t.tv_sec * 1000000000LL + t.tv_nsec;
}

static void on_truth(dds_entity_t rd, void *arg);

int shell_truth_open(shell_t *sh)
{
    shell_truth_t *t = calloc(1, sizeof *t);
    if (t == NULL)
        return -1;
    t->q = calloc(PENDING_MAX, sizeof *t->q);
    if (t->q == NULL) {
        free(t);
        return -1;
    }
    pthread_mutex_init(&t->mu, NULL);
    t->press = sh->o.press;
    dds_listener_t *l = dds_create_listener(t);
    dds_lset_data_available(l, on_truth);
    t->rd = pdds_reader_listener(sh->pp, PDDS_PLANT_TRUTH, l);
    dds_delete_listener(l);
    if (t->rd < 0) {
        pthread_mutex_destroy(&t->mu);
        free(t->q);
        free(t);
        return -1;
    }
    sh->truth = t;
    return 0;
}

static void take_truth(shell_truth_t *t)
{
    press_PlantTruth s;
    void *ptr = &s;
    dds_sample_info_t si;
    while (dds_take(t->rd, &ptr, &si, 1, 1) > 0) {
        if (!si.valid_data || strcmp(s.press_id, t->press) != 0)
            continue;
        pthread_mutex_lock(&t->mu);
        truth_slot_t *e = &t->ring[s.cycle % TRUTH_RING];
        e->cycle = s.cycle;
        e->valid = 1;
        e->force_N = s.forming_force_N;
        e->height_m = s.ram_height_m;
        e->bus_power_W = s.bus_power_W;
        if (!t->have_any || s.cycle > t->newest)
            t->newest = s.cycle;
        t->have_any = 1;
        pthread_mutex_unlock(&t->mu);
    }
}

static void on_truth(dds_entity_t rd, void *arg)
{
    (void)rd;
    take_truth(arg);
}

/* The truth of record r (cycle k: truth cycle k - 1), or NULL. */
static const truth_slot_t *truth_of(const shell_truth_t *t, const rt_record_t *r)
{
    if (r->cycle == 0)
        return NULL;
    const truth_slot_t *e = &t->ring[(r->cycle - 1) % TRUTH_RING];
    return e->valid && e->cycle == r->cycle - 1 ? e : NULL;
}

void shell_truth_record(shell_t *sh, const rt_record_t *r)
{
    shell_truth_t *t = sh->truth;
    if (t == NULL) {
        shell_record_row(sh, r, NULL, NULL, NULL);
        return;
    }
    if (t->n == PENDING_MAX) /* full: the oldest goes without waiting longer */
        shell_truth_flush(sh, 1);
    pending_t *p = &t->q[(t->head + t->n) % PENDING_MAX];
    p->r = *r;
    p->t_ns = mono_ns();
    t->n++;
}

void shell_truth_flush(shell_t *sh, int force_one)
{
    shell_truth_t *t = sh->truth;
    if (t == NULL)
        return;
    int64_t now = mono_ns();
    while (t->n > 0) {
        pending_t *p = &t->q[t->head];
        pthread_mutex_lock(&t->mu);
        const truth_slot_t *e = truth_of(t, &p->r);
        truth_slot_t got = e ? *e : (truth_slot_t){0};
        int lost = t->have_any && p->r.cycle >= 1 && t->newest > p->r.cycle - 1 + 64;
        pthread_mutex_unlock(&t->mu);
        int waited = now - p->t_ns >= SHELL_TRUTH_WAIT_NS;
        if (e == NULL && !lost && !waited && !force_one && !atomic_load(&sh->stop))
            break;
        double F = e ? got.force_N : NAN, h = e ? got.height_m : NAN;
        double P = e ? got.bus_power_W : NAN;
        shell_record_row(sh, &p->r, &F, &h, &P);
        t->head = (t->head + 1) % PENDING_MAX;
        t->n--;
        force_one = 0;
    }
}

void shell_truth_close(shell_t *sh)
{
    shell_truth_t *t = sh->truth;
    if (t == NULL)
        return;
    while (t->n > 0)
        shell_truth_flush(sh, 1);
    dds_delete(t->rd); /* returns once a running callback has finished */
    pthread_mutex_destroy(&t->mu);
    free(t->q);
    free(t);
    sh->truth = NULL;
}
