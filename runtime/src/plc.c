#include "runtime/plc.h"

#include <stdio.h>

#include "press/axis_state.h"

/* The names are model/axis_state's, the one table that pressctl, press-cell and the bridge print
 * too (through pdds_axis_state_name); plc_state_t numbers the states as it does. */
_Static_assert(PLC_DISABLED == 0 && PLC_STANDSTILL == 1 && PLC_HOMING == 2 &&
                   PLC_DISCRETE_MOTION == 3 && PLC_SYNCHRONIZED_MOTION == 4 && PLC_STOPPING == 5 &&
                   PLC_ERROR_STOP == 6 && PLC_STATE_COUNT == PRESS_AXIS_STATE_COUNT,
               "plc_state_t numbered as model/axis_state's table");

const char *plc_state_name(plc_state_t s)
{
    return press_axis_state_name((int)s);
}

const char *plc_cmd_name(plc_cmd_t c)
{
    static const char *names[PLC_CMD_COUNT] = {
        "power-on",   "power-off", "home",  "start",  "stop", "halt",
        "quick-stop", "estop",     "reset", "select", "jog",  "learn",
    };
    return (unsigned)c < PLC_CMD_COUNT ? names[c] : "unknown";
}

const char *plc_reason_text(plc_reason_t r)
{
#define PLC_REASON_TEXT(code, text) [code] = text,
    static const char *texts[PLC_REASON_COUNT] = {PLC_REASONS(PLC_REASON_TEXT)};
#undef PLC_REASON_TEXT
    return (unsigned)r < PLC_REASON_COUNT ? texts[r] : "unknown reason";
}

/* The refusal that applies to a motion command (home, start, jog) in a state other than
 * Standstill. */
static plc_reason_t not_standstill(plc_state_t s)
{
    switch (s) {
    case PLC_DISABLED:
        return PLC_R_NOT_POWERED;
    case PLC_ERROR_STOP:
        return PLC_R_ERROR_STOP;
    case PLC_STOPPING:
        return PLC_R_STOPPING;
    default:
        return PLC_R_BUSY;
    }
}

plc_reason_t plc_check(const plc_view_t *v, plc_cmd_t cmd)
{
    plc_state_t s = v->state;
    switch (cmd) {
    case PLC_CMD_QUICK_STOP:
    case PLC_CMD_ESTOP:
    case PLC_CMD_SELECT:
        return PLC_ACCEPTED;
    case PLC_CMD_LEARN:
        /* Takes effect at the next stroke's start in any state (the stroke under way keeps the
         * feedforward it began with only in the sense that its samples are dropped). */
        return PLC_ACCEPTED;
    case PLC_CMD_POWER_ON:
        /* MC_Power: from ErrorStop only after MC_Reset; when powered already it is a no-op. */
        return s == PLC_ERROR_STOP ? PLC_R_ERROR_STOP : PLC_ACCEPTED;
    case PLC_CMD_POWER_OFF:
        if (s == PLC_DISABLED || s == PLC_STANDSTILL || s == PLC_ERROR_STOP)
            return PLC_ACCEPTED;
        return PLC_R_MOVING;
    case PLC_CMD_HOME:
    case PLC_CMD_JOG:
        return s == PLC_STANDSTILL ? PLC_ACCEPTED : not_standstill(s);
    case PLC_CMD_START:
        if (s != PLC_STANDSTILL)
            return not_standstill(s);
        if (!v->homed)
            return PLC_R_NOT_HOMED;
        if (!v->have_profile)
            return PLC_R_NO_PROFILE;
        return PLC_ACCEPTED;
    case PLC_CMD_STOP:
        /* MC_Stop: also accepted while stopping (it already is) and at standstill. */
        if (s == PLC_DISABLED)
            return PLC_R_NOT_POWERED;
        if (s == PLC_ERROR_STOP)
            return PLC_R_ERROR_STOP;
        return PLC_ACCEPTED;
    case PLC_CMD_HALT:
        /* MC_Halt cannot abort MC_Stop. */
        if (s == PLC_STOPPING)
            return PLC_R_STOPPING;
        if (s == PLC_DISABLED)
            return PLC_R_NOT_POWERED;
        if (s == PLC_ERROR_STOP)
            return PLC_R_ERROR_STOP;
        return PLC_ACCEPTED;
    case PLC_CMD_RESET:
        return s == PLC_ERROR_STOP ? PLC_ACCEPTED : PLC_R_NOTHING_TO_RESET;
    case PLC_CMD_COUNT:
        break;
    }
    return PLC_R_BAD_ARGUMENT;
}

size_t plc_refusal(char *buf, size_t n, plc_cmd_t cmd, plc_reason_t r, const plc_view_t *v)
{
    int k = snprintf(buf, n, "%s refused: %s (state %s, homed=%s)", plc_cmd_name(cmd),
                     plc_reason_text(r), plc_state_name(v->state), v->homed ? "yes" : "no");
    return k < 0 ? 0 : (size_t)k;
}
