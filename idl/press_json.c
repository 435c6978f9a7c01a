#include "press_json.h"

#include <math.h>
#include <stdio.h>
#include <string.h>

static void add_num(cJSON *o, const char *k, double v)
{
    if (isfinite(v))
        cJSON_AddNumberToObject(o, k, v);
    else
        cJSON_AddNullToObject(o, k);
}

cJSON *press_json_status(const press_RuntimeStatus *s, const char *axis_state_name)
{
    cJSON *o = cJSON_CreateObject();
    cJSON_AddStringToObject(o, "press_id", s->press_id);
    cJSON_AddNumberToObject(o, "cycle", (double)s->cycle);
    cJSON_AddStringToObject(o, "axis_state", axis_state_name);
    cJSON_AddStringToObject(o, "drive_state", s->drive_state);
    cJSON_AddNumberToObject(o, "statusword", s->statusword);
    cJSON_AddNumberToObject(o, "drive_error_code", s->drive_error_code);
    cJSON_AddBoolToObject(o, "homed", s->homed);
    cJSON_AddStringToObject(o, "mode", s->mode);
    cJSON_AddStringToObject(o, "active_profile", s->active_profile);
    cJSON_AddStringToObject(o, "queued_profile", s->queued_profile);
    cJSON_AddNumberToObject(o, "stroke_count", s->stroke_count);
    cJSON_AddNumberToObject(o, "strokes_remaining", s->strokes_remaining);
    cJSON_AddBoolToObject(o, "continuous", s->continuous);
    add_num(o, "spm", s->spm);
    cJSON *codes = cJSON_AddArrayToObject(o, "active_alarms");
    unsigned n = s->n_alarms < 8 ? s->n_alarms : 8;
    for (unsigned i = 0; i < n; i++)
        cJSON_AddItemToArray(codes, cJSON_CreateNumber(s->active_alarms[i]));
    cJSON_AddStringToObject(o, "stored_profiles", s->stored_profiles);
    cJSON *st = cJSON_AddObjectToObject(o, "stats");
    cJSON_AddNumberToObject(st, "cycles", (double)s->stats.cycles);
    cJSON_AddNumberToObject(st, "overruns", s->stats.overruns);
    cJSON_AddNumberToObject(st, "frames_lost", s->stats.frames_lost);
    add_num(st, "latency_p50_us", s->stats.latency_p50_us);
    add_num(st, "latency_p99_us", s->stats.latency_p99_us);
    add_num(st, "latency_max_us", s->stats.latency_max_us);
    add_num(st, "compute_p50_us", s->stats.compute_p50_us);
    add_num(st, "compute_p99_us", s->stats.compute_p99_us);
    add_num(st, "exchange_p50_us", s->stats.exchange_p50_us);
    add_num(st, "exchange_p99_us", s->stats.exchange_p99_us);
    add_num(st, "latency_p999_us", s->stats.latency_p999_us);
    cJSON_AddNumberToObject(st, "wakeups", (double)s->stats.wakeups);
    cJSON_AddNumberToObject(st, "late_wakeups", (double)s->stats.late_wakeups);
    add_num(o, "lockstep_max_speed", s->lockstep_max_speed);
    cJSON_AddStringToObject(o, "timing", s->timing);
    cJSON *msgs = cJSON_AddArrayToObject(o, "alarm_messages");
    for (const char *p = s->alarm_messages; *p != '\0';) {
        size_t len = strcspn(p, "\n");
        char line[257];
        snprintf(line, sizeof line, "%.*s", (int)(len < 256 ? len : 256), p);
        cJSON_AddItemToArray(msgs, cJSON_CreateString(line));
        p += len;
        if (*p == '\n')
            p++;
    }
    cJSON_AddBoolToObject(o, "learn_on", s->learn_on);
    cJSON_AddNumberToObject(o, "learn_strokes", s->learn_strokes);
    add_num(o, "learn_update_rms_N", s->learn_update_rms_N);
    cJSON_AddBoolToObject(o, "diepro_armed", s->diepro_armed);
    cJSON_AddNumberToObject(o, "diepro_strokes", s->diepro_strokes);
    return o;
}

cJSON *press_json_state(const press_PressState *s, const char *axis_state_name)
{
    cJSON *o = cJSON_CreateObject();
    cJSON_AddStringToObject(o, "press_id", s->press_id);
    cJSON_AddNumberToObject(o, "cycle", (double)s->cycle);
    add_num(o, "time_s", s->time_s);
    add_num(o, "ram_height_cmd_m", s->ram_height_cmd_m);
    add_num(o, "ram_height_act_m", s->ram_height_act_m);
    add_num(o, "ram_speed_cmd_m_s", s->ram_speed_cmd_m_s);
    add_num(o, "crank_angle_cmd_rad", s->crank_angle_cmd_rad);
    add_num(o, "crank_angle_act_rad", s->crank_angle_act_rad);
    add_num(o, "crank_speed_cmd_rad_s", s->crank_speed_cmd_rad_s);
    add_num(o, "crank_speed_act_rad_s", s->crank_speed_act_rad_s);
    add_num(o, "motor_torque_ff_Nm", s->motor_torque_ff_Nm);
    add_num(o, "motor_torque_act_Nm", s->motor_torque_act_Nm);
    add_num(o, "force_est_N", s->force_est_N);
    add_num(o, "following_error_m", s->following_error_m);
    add_num(o, "following_error_motor_rad", s->following_error_motor_rad);
    if (axis_state_name != NULL)
        cJSON_AddStringToObject(o, "axis_state", axis_state_name);
    else
        cJSON_AddNumberToObject(o, "axis_state", (double)s->axis_state);
    cJSON_AddNumberToObject(o, "stroke_count", s->stroke_count);
    add_num(o, "stroke_phase", s->stroke_phase);
    cJSON_AddNumberToObject(o, "statusword", s->statusword);
    cJSON_AddBoolToObject(o, "in_touch", s->in_touch);
    add_num(o, "force_learned_N", s->force_learned_N);
    return o;
}
