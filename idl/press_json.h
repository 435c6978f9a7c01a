/* press_json: JSON forms of the contract's samples that more than one client prints, so that
 * `pressctl status --json` and the web bridge's status carry the same keys and values.
 * Non-realtime (allocates). */
#ifndef PRESS_JSON_H
#define PRESS_JSON_H

#include <cjson/cJSON.h>

#include "press.h"

/* RuntimeStatus as a JSON object (caller deletes it). The axis state is given as text because
 * the two clients spell it their own way (pressctl "Standstill", the web HMI "STANDSTILL").
 * Non-finite numbers become null. */
cJSON *press_json_status(const press_RuntimeStatus *s, const char *axis_state_name);

/* PressState as a JSON object (caller deletes it): every field of idl/press.idl under its own
 * name, in its order; the axis state as the text given, or as its number when axis_state_name
 * is NULL (the Foxglove channel's schema has it as a number). Non-finite numbers become null.
 * The one form for the bridge's /ws stream and its Foxglove PressState channel. */
cJSON *press_json_state(const press_PressState *s, const char *axis_state_name);

#endif
