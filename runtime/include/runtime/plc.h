/* plc: the PLCopen axis of the press (TwinCAT / CODESYS state names): its states, the commands a
 * client may give, and the check of a command against the axis state, with the reason for a
 * refusal. The state machine's transitions themselves run in the cycle (rt.h), which calls
 * plc_check() for every command it reads.
 *
 * The state and command enums are in the same order as AxisState and CommandKind in press.idl.
 * plc_check() and the names are pure and realtime-safe: no allocation, no locks, no I/O.
 * plc_refusal() formats with snprintf: for the non-realtime side. */
#ifndef RUNTIME_PLC_H
#define RUNTIME_PLC_H

#include <stddef.h>

typedef enum plc_state {
    PLC_DISABLED,
    PLC_STANDSTILL,
    PLC_HOMING,
    PLC_DISCRETE_MOTION,
    PLC_SYNCHRONIZED_MOTION,
    PLC_STOPPING,
    PLC_ERROR_STOP,
    PLC_STATE_COUNT
} plc_state_t;

typedef enum plc_cmd {
    PLC_CMD_POWER_ON,
    PLC_CMD_POWER_OFF,
    PLC_CMD_HOME,
    PLC_CMD_START, /* count 0 = single stroke, N strokes, or continuous */
    PLC_CMD_STOP,  /* synchronized motion: at TDC at the end of the stroke; else a stop ramp */
    PLC_CMD_HALT,  /* decelerate on the path, then Standstill */
    PLC_CMD_QUICK_STOP,
    PLC_CMD_ESTOP,
    PLC_CMD_RESET,
    PLC_CMD_SELECT, /* a stored profile by name (checked off the cycle) */
    PLC_CMD_JOG,    /* relative jerk-limited crank move (not in CommandKind: tests and tools) */
    PLC_CMD_LEARN,  /* the learned forming force: count 0 off, 1 on, 2 reset (CommandKind CMD_LEARN) */
    PLC_CMD_COUNT
} plc_cmd_t;

/* X-macro: reason code, text. The text completes "<command> refused: ...". */
#define PLC_REASONS(X)                                                                             \
    X(PLC_ACCEPTED, "accepted")                                                                    \
    X(PLC_R_NOT_POWERED, "axis not powered")                                                       \
    X(PLC_R_NOT_HOMED, "axis not homed")                                                           \
    X(PLC_R_BUSY, "axis busy with another motion")                                                 \
    X(PLC_R_ERROR_STOP, "axis in ErrorStop, reset first")                                          \
    X(PLC_R_NO_PROFILE, "no active profile")                                                       \
    X(PLC_R_STOPPING, "axis stopping (a stop cannot be aborted)")                                  \
    X(PLC_R_NOTHING_TO_RESET, "axis not in ErrorStop, nothing to reset")                           \
    X(PLC_R_MOVING, "axis moving, stop or halt first")                                             \
    X(PLC_R_BAD_ARGUMENT, "bad argument")                                                          \
    X(PLC_R_QUEUE_FULL, "command queue full")

#define PLC_REASON_ENUM(code, text) code,
typedef enum plc_reason { PLC_REASONS(PLC_REASON_ENUM) PLC_REASON_COUNT } plc_reason_t;
#undef PLC_REASON_ENUM

/* What the check looks at. */
typedef struct plc_view {
    plc_state_t state;
    int homed;
    int have_profile;
} plc_view_t;

const char *plc_state_name(plc_state_t s);
const char *plc_cmd_name(plc_cmd_t c);
const char *plc_reason_text(plc_reason_t r);

/* Accepted or the reason for a refusal. Quick stop and emergency stop are accepted in every
 * state. */
plc_reason_t plc_check(const plc_view_t *v, plc_cmd_t cmd);

/* "start refused: axis not homed (state Standstill, homed=no)" into buf. Returns the length. */
size_t plc_refusal(char *buf, size_t n, plc_cmd_t cmd, plc_reason_t r, const plc_view_t *v);

#endif
