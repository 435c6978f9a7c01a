/* cia402: the master's side of the CiA 402 drive profile. It decodes the statusword (0x6041)
 * into the drive's state and chooses the controlword (0x6040) that walks the drive towards what
 * the axis asks for: Operation enabled, a quick stop, or no power; it resets drive faults with a
 * rising edge of bit 7 when asked. Patterns as in motion-control-anchors.md.
 *
 * realtime-safe: no allocation, no locks, no I/O. */
#ifndef RUNTIME_CIA402_H
#define RUNTIME_CIA402_H

#include <stdint.h>

#define CIA402_CW_SHUTDOWN        0x0006u
#define CIA402_CW_SWITCH_ON       0x0007u
#define CIA402_CW_ENABLE_OP       0x000Fu
#define CIA402_CW_DISABLE_VOLTAGE 0x0000u
#define CIA402_CW_QUICK_STOP      0x0002u
#define CIA402_CW_FAULT_RESET     0x0080u

#define CIA402_SW_INTERNAL_LIMIT  0x0800u
#define CIA402_SW_FOLLOWING_ERROR 0x2000u

#define CIA402_MODE_CSP 8

/* Cycles the fault-reset bit is held high before the master drops it and tries again. */
#define CIA402_RESET_HOLD_CYCLES 10

typedef enum cia402_state {
    CIA402_NOT_READY,
    CIA402_SWITCH_ON_DISABLED,
    CIA402_READY_TO_SWITCH_ON,
    CIA402_SWITCHED_ON,
    CIA402_OPERATION_ENABLED,
    CIA402_QUICK_STOP_ACTIVE,
    CIA402_FAULT_REACTION_ACTIVE,
    CIA402_FAULT,
    CIA402_UNKNOWN, /* a pattern the profile does not define (or no statusword yet) */
} cia402_state_t;

/* What the axis wants from the drive this cycle. */
typedef enum cia402_request {
    CIA402_REQ_DISABLE,   /* power stage off (Switch on disabled, brake holds) */
    CIA402_REQ_ENABLE,    /* Operation enabled, following the setpoints */
    CIA402_REQ_QUICK_STOP /* the drive's own quick-stop ramp, now */
} cia402_request_t;

typedef struct cia402_master {
    cia402_state_t state; /* decoded from the last statusword */
    uint16_t controlword; /* last one chosen */
    int reset_phase;      /* fault reset: 0 idle, 1 bit 7 low, 2.. bit 7 high */
    int reset_requested;
} cia402_master_t;

cia402_state_t cia402_decode(uint16_t statusword);
const char *cia402_state_name(cia402_state_t s);
/* True for the states in which the power stage drives the motor. */
int cia402_powered(cia402_state_t s);
int cia402_faulted(cia402_state_t s);

void cia402_init(cia402_master_t *m);
/* Asks for a fault reset; it is carried out over the next cycles while the drive is in Fault. */
void cia402_fault_reset(cia402_master_t *m);
/* One cycle: decodes `statusword`, returns the controlword to send for `req`. */
uint16_t cia402_step(cia402_master_t *m, uint16_t statusword, cia402_request_t req);

#endif
