/* axis_state: the PLCopen names of the press axis's states (PLCopen Motion Control Part 1 state
 * diagram, spelled as TwinCAT and CODESYS do: Disabled, Standstill, Homing, DiscreteMotion,
 * SynchronizedMotion, Stopping, ErrorStop), the one table of them. Everything that prints or
 * reads an axis state by name uses it: the runtime (plc_state_name), pressctl, press-cell and the
 * HMI bridge (pdds_axis_state_name) and the cell's CSV reader (csv_axis_state).
 *
 * The states are numbered as AxisState in idl/press.idl and plc_state_t in runtime/plc.h, which
 * both check it at compile time. Pure and realtime-safe: no allocation, no locks, no I/O. */
#ifndef PRESS_AXIS_STATE_H
#define PRESS_AXIS_STATE_H

#define PRESS_AXIS_STATE_COUNT 7

/* The name of state s (0 .. PRESS_AXIS_STATE_COUNT - 1); "Unknown" for any other value. */
const char *press_axis_state_name(int s);

/* The state named `name` (exactly as press_axis_state_name spells it); -1 for any other text. */
int press_axis_state_parse(const char *name);

#endif
