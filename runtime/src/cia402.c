#include "runtime/cia402.h"

cia402_state_t cia402_decode(uint16_t sw)
{
    switch (sw & 0x4Fu) {
    case 0x00u:
        return CIA402_NOT_READY;
    case 0x40u:
        return CIA402_SWITCH_ON_DISABLED;
    case 0x0Fu:
        return CIA402_FAULT_REACTION_ACTIVE;
    case 0x08u:
        return CIA402_FAULT;
    default:
        break;
    }
    switch (sw & 0x6Fu) {
    case 0x21u:
        return CIA402_READY_TO_SWITCH_ON;
    case 0x23u:
        return CIA402_SWITCHED_ON;
    case 0x27u:
        return CIA402_OPERATION_ENABLED;
    case 0x07u:
        return CIA402_QUICK_STOP_ACTIVE;
    default:
        return CIA402_UNKNOWN;
    }
}

const char *cia402_state_name(cia402_state_t s)
{
    static const char *names[] = {
        [CIA402_NOT_READY] = "Not ready to switch on",
        [CIA402_SWITCH_ON_DISABLED] = "Switch on disabled",
        [CIA402_READY_TO_SWITCH_ON] = "Ready to switch on",
        [CIA402_SWITCHED_ON] = "Switched on",
        [CIA402_OPERATION_ENABLED] = "Operation enabled",
        [CIA402_QUICK_STOP_ACTIVE] = "Quick stop active",
        [CIA402_FAULT_REACTION_ACTIVE] = "Fault reaction active",
        [CIA402_FAULT] = "Fault",
        [CIA402_UNKNOWN] = "Unknown",
    };
    if ((unsigned)s > CIA402_UNKNOWN)
        return "Unknown";
    return names[s];
}

int cia402_powered(cia402_state_t s)
{
    return s == CIA402_OPERATION_ENABLED || s == CIA402_QUICK_STOP_ACTIVE ||
           s == CIA402_FAULT_REACTION_ACTIVE;
}

int cia402_faulted(cia402_state_t s)
{
    return s == CIA402_FAULT || s == CIA402_FAULT_REACTION_ACTIVE;
}

void cia402_init(cia402_master_t *m)
{
    m->state = CIA402_UNKNOWN;
    m->controlword = CIA402_CW_DISABLE_VOLTAGE;
    m->reset_phase = 0;
    m->reset_requested = 0;
}

void cia402_fault_reset(cia402_master_t *m)
{
    m->reset_requested = 1;
}

/* Fault: bit 7 low for one cycle, then high (the rising edge) for up to RESET_HOLD cycles; if the
 * drive is still in Fault then (its cause has not gone), low again and retry while requested. */
static uint16_t fault_cw(cia402_master_t *m)
{
    if (!m->reset_requested) {
        m->reset_phase = 0;
        return CIA402_CW_DISABLE_VOLTAGE;
    }
    m->reset_phase++;
    if (m->reset_phase == 1)
        return CIA402_CW_DISABLE_VOLTAGE;
    if (m->reset_phase > CIA402_RESET_HOLD_CYCLES + 1) {
        m->reset_phase = 0;
        return CIA402_CW_DISABLE_VOLTAGE;
    }
    return CIA402_CW_FAULT_RESET;
}

uint16_t cia402_step(cia402_master_t *m, uint16_t statusword, cia402_request_t req)
{
    cia402_state_t s = cia402_decode(statusword);
    m->state = s;
    uint16_t cw;
    if (s == CIA402_FAULT) {
        cw = fault_cw(m);
    } else {
        if (s != CIA402_FAULT_REACTION_ACTIVE) {
            /* Out of Fault: the reset has done its work. */
            m->reset_requested = 0;
            m->reset_phase = 0;
        }
        switch (req) {
        case CIA402_REQ_QUICK_STOP:
            /* From Operation enabled this is transition 11; in the other states it drops the
             * power towards Switch on disabled (7, 10, 12). */
            cw = CIA402_CW_QUICK_STOP;
            break;
        case CIA402_REQ_ENABLE:
            switch (s) {
            case CIA402_SWITCH_ON_DISABLED:
                cw = CIA402_CW_SHUTDOWN;
                break;
            case CIA402_READY_TO_SWITCH_ON:
                cw = CIA402_CW_SWITCH_ON;
                break;
            case CIA402_SWITCHED_ON:
            case CIA402_OPERATION_ENABLED:
                cw = CIA402_CW_ENABLE_OP;
                break;
            case CIA402_QUICK_STOP_ACTIVE:
                /* Keep the quick stop until the drive finishes it; re-enabling starts from
                 * Switch on disabled (no transition 16 assumed). */
                cw = CIA402_CW_QUICK_STOP;
                break;
            default:
                cw = CIA402_CW_DISABLE_VOLTAGE;
                break;
            }
            break;
        case CIA402_REQ_DISABLE:
        default:
            cw = s == CIA402_QUICK_STOP_ACTIVE ? CIA402_CW_QUICK_STOP : CIA402_CW_DISABLE_VOLTAGE;
            break;
        }
    }
    m->controlword = cw;
    return cw;
}
