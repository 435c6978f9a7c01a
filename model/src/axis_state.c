#include "press/axis_state.h"

#include <string.h>

static const char *const names[PRESS_AXIS_STATE_COUNT] = {
    "Disabled",           "Standstill", "Homing",    "DiscreteMotion",
    "SynchronizedMotion", "Stopping",   "ErrorStop",
};

const char *press_axis_state_name(int s)
{
    return s >= 0 && s < PRESS_AXIS_STATE_COUNT ? names[s] : "Unknown";
}

int press_axis_state_parse(const char *name)
{
    for (int i = 0; name != NULL && i < PRESS_AXIS_STATE_COUNT; i++)
        if (strcmp(name, names[i]) == 0)
            return i;
    return -1;
}
