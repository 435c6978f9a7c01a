/* The drive's CiA 402 state machine (device side), as listed in plant.h and
 * ../shared/notes/motion-control-anchors.md. Pure: state + controlword + events -> state. */
#include "plant/plant.h"

#include "plant__internal.h"

static const struct {
    const char *name;
    uint16_t bits;
} states[PLANT_ST_COUNT] = {
    [PLANT_ST_NOT_READY] = {"Not ready to switch on", 0x00},
    [PLANT_ST_SWITCH_ON_DISABLED] = {"Switch on disabled", 0x40},
    [PLANT_ST_READY_TO_SWITCH_ON] = {"Ready to switch on", 0x21},
    [PLANT_ST_SWITCHED_ON] = {"Switched on", 0x23},
    [PLANT_ST_OPERATION_ENABLED] = {"Operation enabled", 0x27},
    [PLANT_ST_QUICK_STOP_ACTIVE] = {"Quick stop active", 0x07},
    [PLANT_ST_FAULT_REACTION] = {"Fault reaction active", 0x0F},
    [PLANT_ST_FAULT] = {"Fault", 0x08},
};

const char *plant_cia402_state_name(plant_cia402_state_t s)
{
    return (unsigned)s < PLANT_ST_COUNT ? states[s].name : "invalid";
}

uint16_t plant_cia402_state_bits(plant_cia402_state_t s)
{
    return (unsigned)s < PLANT_ST_COUNT ? states[s].bits : 0;
}

/* Commands decoded from the controlword with bit 7 masked off (bit 7 only matters in Fault).
 * Order matters: Disable voltage (bit 1 = 0) wins over everything, then Quick stop (bit 2 = 0). */
typedef enum cmd {
    CMD_NONE,
    CMD_DISABLE_VOLTAGE,
    CMD_QUICK_STOP,
    CMD_SHUTDOWN,
    CMD_SWITCH_ON,
    CMD_ENABLE,
} cmd_t;

static cmd_t decode(uint16_t cw)
{
    if ((cw & 0x02u) == 0)
        return CMD_DISABLE_VOLTAGE;
    if ((cw & 0x06u) == 0x02u)
        return CMD_QUICK_STOP;
    switch (cw & 0x0Fu) {
    case 0x06u:
    case 0x0Eu: /* bit 3 is "don't care" for Shutdown (0xxx x110) */
        return CMD_SHUTDOWN;
    case 0x07u:
        return CMD_SWITCH_ON; /* also Disable operation */
    case 0x0Fu:
        return CMD_ENABLE; /* also Switch on + Enable operation */
    default:
        return CMD_NONE; /* unreachable: bits 1, 2 set leave 0x06, 0x07, 0x0E, 0x0F */
    }
}

plant_cia402_state_t plant__cia402_events(plant_cia402_state_t s, const plant_cia402_events_t *ev)
{
    if (s == PLANT_ST_NOT_READY)
        return PLANT_ST_SWITCH_ON_DISABLED; /* 1: self-test done */
    if (ev->fault && s != PLANT_ST_FAULT && s != PLANT_ST_FAULT_REACTION)
        return PLANT_ST_FAULT_REACTION; /* 13 */
    if (s == PLANT_ST_FAULT_REACTION && ev->reaction_done)
        return PLANT_ST_FAULT; /* 14 */
    if (s == PLANT_ST_QUICK_STOP_ACTIVE && ev->stopped)
        return PLANT_ST_SWITCH_ON_DISABLED; /* 12, quick stop option code 2 */
    return s;
}

plant_cia402_state_t plant_cia402_next(plant_cia402_state_t s, uint16_t cw, uint16_t cw_prev,
                                       const plant_cia402_events_t *ev)
{
    plant_cia402_state_t e = plant__cia402_events(s, ev);
    if (e != s || s == PLANT_ST_FAULT_REACTION)
        return e; /* an event transition this evaluation; Fault reaction ignores commands */
    if (s == PLANT_ST_FAULT) {
        int rising = (cw & 0x80u) && !(cw_prev & 0x80u);
        return rising && ev->reset_allowed ? PLANT_ST_SWITCH_ON_DISABLED : s; /* 15 */
    }
    cmd_t c = decode(cw);
    switch (s) {
    case PLANT_ST_SWITCH_ON_DISABLED:
        return c == CMD_SHUTDOWN ? PLANT_ST_READY_TO_SWITCH_ON : s; /* 2 */
    case PLANT_ST_READY_TO_SWITCH_ON:
        if (c == CMD_DISABLE_VOLTAGE || c == CMD_QUICK_STOP)
            return PLANT_ST_SWITCH_ON_DISABLED; /* 7 */
        if (c == CMD_SWITCH_ON)
            return PLANT_ST_SWITCHED_ON; /* 3 */
        if (c == CMD_ENABLE)
            return PLANT_ST_OPERATION_ENABLED; /* 3 + 4 */
        return s;
    case PLANT_ST_SWITCHED_ON:
        if (c == CMD_DISABLE_VOLTAGE || c == CMD_QUICK_STOP)
            return PLANT_ST_SWITCH_ON_DISABLED; /* 10 */
        if (c == CMD_SHUTDOWN)
            return PLANT_ST_READY_TO_SWITCH_ON; /* 6 */
        if (c == CMD_ENABLE)
            return PLANT_ST_OPERATION_ENABLED; /* 4 */
        return s;
    case PLANT_ST_OPERATION_ENABLED:
        if (c == CMD_DISABLE_VOLTAGE)
            return PLANT_ST_SWITCH_ON_DISABLED; /* 9 */
        if (c == CMD_QUICK_STOP)
            return PLANT_ST_QUICK_STOP_ACTIVE; /* 11 */
        if (c == CMD_SHUTDOWN)
            return PLANT_ST_READY_TO_SWITCH_ON; /* 8 */
        if (c == CMD_SWITCH_ON)
            return PLANT_ST_SWITCHED_ON; /* 5 */
        return s;
    case PLANT_ST_QUICK_STOP_ACTIVE:
        return c == CMD_DISABLE_VOLTAGE ? PLANT_ST_SWITCH_ON_DISABLED : s; /* 12 */
    default:
        return s;
    }
}
