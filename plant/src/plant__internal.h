/* Internal to plantsim: shared between its source files, not part of the public API. */
#ifndef PLANT__INTERNAL_H
#define PLANT__INTERNAL_H

#include "plant/plant.h"

/* Only the event transitions of the state machine (1, 12, 13, 14): what the drive re-evaluates
 * at the end of a cycle, after the sub-steps raised faults or finished a ramp. */
plant_cia402_state_t plant__cia402_events(plant_cia402_state_t s, const plant_cia402_events_t *ev);

#endif
