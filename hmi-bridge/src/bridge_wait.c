/* bridge_wait: a command's result in the state it leads to. The runtime's CommandResult says
 * whether it accepted the command and the axis state at acceptance (a start is answered in
 * Standstill); the operator wants to know whether the press got where the command leads. After
 * an accepted command the bridge watches the RuntimeStatus samples that arrive after the answer
 * until the axis is in the command's target state (home: Standstill and homed), the axis falls
 * into ErrorStop on the way (the reason: the newest active alarm), or --state-timeout-ms passes
 * (the reason: the state it is still in). Commands without a target (select, reset-stats) are
 * reported as they are. */
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

#include "bridge.h"

/* The states a command leads to; n = 0 when it has none. */
static int targets(press_CommandKind k, press_AxisState t[2], bool *homed)
{
    *homed = false;
    switch (k) {
    case press_CMD_POWER_ON:
    case press_CMD_HALT:
    case press_CMD_QUICK_STOP:
    case press_CMD_STOP:
        t[0] = press_AXIS_STANDSTILL;
        return 1;
    case press_CMD_HOME:
        t[0] = press_AXIS_STANDSTILL;
        *homed = true;
        return 1;
    case press_CMD_START:
        t[0] = press_AXIS_SYNCHRONIZED_MOTION;
        return 1;
    case press_CMD_POWER_OFF:
        t[0] = press_AXIS_DISABLED;
        return 1;
    case press_CMD_ESTOP:
        t[0] = press_AXIS_ERROR_STOP;
        return 1;
    case press_CMD_RESET: /* PLCopen Reset: to Standstill when enabled, else Disabled */
        t[0] = press_AXIS_DISABLED;
        t[1] = press_AXIS_STANDSTILL;
        return 2;
    default:
        return 0;
    }
}

void bridge_wait_state(bridge_dds_t *d, int press, press_CommandKind kind, int timeout_ms,
                       bridge_state_wait_t *out)
{
    memset(out, 0, sizeof *out);
    press_AxisState t[2];
    bool need_homed;
    int n = targets(kind, t, &need_homed);
    out->has_target = n > 0;
    if (n == 0)
        return;
    snprintf(out->target, sizeof out->target, "%s%s%s%s", bridge_axis_state_name(t[0]),
             n > 1 ? " or " : "", n > 1 ? bridge_axis_state_name(t[1]) : "",
             need_homed ? " (homed)" : "");
    static __thread bridge_view_t *v; /* large: one per civetweb worker, on the heap */
    if (v == NULL && (v = malloc(sizeof *v)) == NULL) {
        snprintf(out->reason, sizeof out->reason, "out of memory");
        return;
    }
    double t0 = bridge_now_s(), t_end = t0 + timeout_ms / 1000.0;
    const struct timespec step = {0, 20000000L}; /* 20 ms; RuntimeStatus comes at 10 Hz or more */
    for (;;) {
        bridge_dds_snapshot(d, press, v, NULL, 0, NULL);
        /* Only a status the runtime sent after it answered tells the command's effect. */
        if (v->have_status && v->status_rx_s > t0) {
            press_AxisState s = v->status.axis_state;
            pdds_strlcpy(out->state, bridge_axis_state_name(s), sizeof out->state);
            bool hit = (s == t[0] || (n > 1 && s == t[1])) && (!need_homed || v->status.homed);
            if (hit) {
                out->reached = true;
                out->after_s = bridge_now_s() - t0;
                return;
            }
            if (s == press_AXIS_ERROR_STOP) {
                const char *why = "no alarm message";
                for (uint32_t i = v->n_alarms; i > 0 && v->n_alarms - i < BRIDGE_ALARMS_KEPT; i--) {
                    const bridge_alarm_rec_t *a = &v->alarms[(i - 1) % BRIDGE_ALARMS_KEPT];
                    if (a->active) {
                        why = a->message;
                        break;
                    }
                }
                /* The alarm message is cut to what fits (reason: 300 bytes). */
                snprintf(out->reason, sizeof out->reason,
                         "went to ErrorStop instead of %.40s: %.220s", out->target, why);
                return;
            }
        }
        if (bridge_now_s() >= t_end) {
            snprintf(out->reason, sizeof out->reason, "%s not reached within %d ms: still %s",
                     out->target, timeout_ms, out->state[0] ? out->state : "without status");
            return;
        }
        nanosleep(&step, NULL);
    }
}
