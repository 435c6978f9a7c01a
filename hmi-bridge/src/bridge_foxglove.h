/* bridge_foxglove: the Foxglove WebSocket protocol (foxglove.websocket.v1, JSON encoding) on the
 * bridge's port at path "/", so that Foxglove-compatible viewers plot the press with no code of
 * ours. A WebSocket handshake on "/" that offers the subprotocol foxglove.websocket.v1 is served
 * here; one without it is refused (400). The channels (idl/README.md, "Standard viewers"):
 *   <press_id>/PressState     every new PressState, sent at up to FOXGLOVE_RATE_HZ
 *   <press_id>/RuntimeStatus  every new RuntimeStatus (10 Hz)
 *   <press_id>/Alarm          every Alarm event
 *   <press_id>/TonnageTrace   the tonnage trace: every PressState point the bridge keeps, with
 *                             the plant's measured forming force at that moment
 * each with a JSON Schema whose properties are the IDL's field names. Non-realtime: threads,
 * locks, allocation. */
#ifndef BRIDGE_FOXGLOVE_H
#define BRIDGE_FOXGLOVE_H

#include "bridge.h"

#define FOXGLOVE_SUBPROTOCOL    "foxglove.websocket.v1"
#define FOXGLOVE_RATE_HZ        200 /* the per-client send tick: PressState at up to this rate */
#define FOXGLOVE_MAX_CLIENTS    4  /* Foxglove connections at once (each holds a civetweb worker) */
#define FOXGLOVE_TRACE_PER_TICK 64 /* tonnage-trace points sent per tick at most */

/* Registers the handler for "/" on ctx (after mg_start; listen_port: the bound port, to find a
 * connection's socket); detach after mg_stop. */
int bridge_foxglove_attach(struct mg_context *ctx, bridge_dds_t *dds, const bridge_config_t *cfg,
                           int listen_port);
/* Makes every connection's reader end within 200 ms (before mg_stop, which waits for them). */
void bridge_foxglove_stop_readers(void);
void bridge_foxglove_detach(void);

/* The JSON Schema of a channel ("PressState", "RuntimeStatus", "Alarm", "TonnageTrace") as
 * text (static storage), or NULL. */
const char *bridge_foxglove_schema(const char *channel);

#endif
