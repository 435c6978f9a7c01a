/* Frame synchronisation of the drive to the master's cycles (see plant.h). */
#include "plant/plant.h"

void plant_sync_init(plant_sync_t *s)
{
    s->slot = 0;
    s->last_frame = 0;
    s->master = 0;
    s->have = 0;
    s->stale = 0;
    s->new_masters = 0;
}

plant_sync_verdict_t plant_sync_frame(plant_sync_t *s, uint64_t cycle, uint64_t master_id,
                                      unsigned *n_missing)
{
    *n_missing = 0;
    if (s->have && (master_id != s->master || cycle + PLANT_SYNC_RESTART_CYCLES <= s->last_frame)) {
        /* A new master (restarted, its counter from 0 again): judged against the old master's
         * cycles every frame of it would be stale until its counter passed theirs. */
        s->new_masters++;
        s->have = 0;
    }
    if (s->have && cycle <= s->slot) {
        s->stale++;
        return PLANT_SYNC_STALE;
    }
    if (s->have && cycle > s->slot + 1) {
        uint64_t skipped = cycle - s->slot - 1;
        *n_missing =
            skipped < PLANT_SYNC_MAX_CATCH_UP ? (unsigned)skipped : PLANT_SYNC_MAX_CATCH_UP;
    }
    s->slot = cycle;
    s->last_frame = cycle;
    s->master = master_id;
    s->have = 1;
    return PLANT_SYNC_RUN;
}

void plant_sync_missing(plant_sync_t *s)
{
    if (s->have)
        s->slot++; /* before the first frame there is no master cycle to give up on */
}
