/* Tests of the bridge's JSON formats and input checks (hmi-bridge/src/bridge_json.c). */
#include <math.h>
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <stdio.h>
#include <string.h>

#include <cmocka.h>
#include <cjson/cJSON.h>

#include "bridge.h"

static bridge_err_t parse(const char *body, bridge_cmd_t *c, char *msg)
{
    return bridge_parse_command(body, strlen(body), c, msg, 256);
}

static void test_bridge_parses_every_command_name(void **state)
{
    (void)state;
    static const struct {
        const char *body;
        press_CommandKind kind;
        uint32_t count;
        bool continuous;
    } rows[] = {
        {"{\"command\":\"power-on\"}", press_CMD_POWER_ON, 0, false},
        {"{\"command\":\"power-off\"}", press_CMD_POWER_OFF, 0, false},
        {"{\"command\":\"home\"}", press_CMD_HOME, 0, false},
        {"{\"command\":\"start\"}", press_CMD_START, 0, false},
        {"{\"command\":\"start\",\"strokes\":12}", press_CMD_START, 12, false},
        {"{\"command\":\"start\",\"continuous\":true}", press_CMD_START, 0, true},
        {"{\"command\":\"stop\"}", press_CMD_STOP, 0, false},
        {"{\"command\":\"halt\"}", press_CMD_HALT, 0, false},
        {"{\"command\":\"quick-stop\"}", press_CMD_QUICK_STOP, 0, false},
        {"{\"command\":\"estop\"}", press_CMD_ESTOP, 0, false},
        {"{\"command\":\"reset\"}  \n", press_CMD_RESET, 0, false},
        {"{\"command\":\"reset-stats\"}", press_CMD_RESET_STATS, 0, false},
    };
    for (size_t i = 0; i < sizeof rows / sizeof rows[0]; i++) {
        bridge_cmd_t c;
        char msg[256];
        assert_int_equal(parse(rows[i].body, &c, msg), BRIDGE_OK);
        assert_int_equal(c.kind, rows[i].kind);
        assert_int_equal(c.count, rows[i].count);
        assert_int_equal(c.continuous, rows[i].continuous);
        /* The name maps back to the same text. */
        char quoted[48];
        snprintf(quoted, sizeof quoted, "\"%s\"", bridge_command_name(c.kind));
        assert_non_null(strstr(rows[i].body, quoted));
    }
    bridge_cmd_t c;
    char msg[256];
    assert_int_equal(parse("{\"command\":\"select\",\"name\":\"deep-draw_2.v1\"}", &c, msg),
                     BRIDGE_OK);
    assert_int_equal(c.kind, press_CMD_SELECT);
    assert_string_equal(c.name, "deep-draw_2.v1");
}

static void test_bridge_refuses_bad_commands_with_a_message(void **state)
{
    (void)state;
    /* Each body must be refused, and the message must name the problem (the substring). */
    static const struct {
        const char *body;
        const char *says;
    } rows[] = {
        {"{\"command\":\"start\"", "malformed JSON"},
        {"", "malformed JSON"},
        {"{\"command\":\"start\"} x", "trailing data"},
        {"[\"start\"]", "JSON object"},
        {"{}", "'command'"},
        {"{\"command\":7}", "'command'"},
        {"{\"command\":\"launch\"}", "unknown command 'launch'"},
        {"{\"command\":\"start\",\"force\":1}", "unknown field 'force'"},
        {"{\"command\":\"start\",\"strokes\":-1}", "'strokes'"},
        {"{\"command\":\"start\",\"strokes\":2.5}", "'strokes'"},
        {"{\"command\":\"start\",\"strokes\":\"3\"}", "'strokes'"},
        {"{\"command\":\"start\",\"strokes\":1000001}", "'strokes'"},
        {"{\"command\":\"home\",\"strokes\":1}", "only goes with the start"},
        {"{\"command\":\"start\",\"continuous\":1}", "'continuous'"},
        {"{\"command\":\"start\",\"strokes\":3,\"continuous\":true}", "not both"},
        {"{\"command\":\"select\"}", "needs 'name'"},
        {"{\"command\":\"select\",\"name\":\"\"}", "1 to 64"},
        {"{\"command\":\"select\",\"name\":\"../etc/passwd\"}", "[A-Za-z0-9_.-]"},
        {"{\"command\":\"stop\",\"name\":\"x\"}", "only goes with the select"},
    };
    for (size_t i = 0; i < sizeof rows / sizeof rows[0]; i++) {
        bridge_cmd_t c;
        char msg[256] = "";
        assert_int_equal(parse(rows[i].body, &c, msg), BRIDGE_E_INPUT);
        if (strstr(msg, rows[i].says) == NULL)
            fail_msg("body %s: message '%s' does not say '%s'", rows[i].body, msg, rows[i].says);
    }
}

static void test_bridge_takes_profile_name_from_query_then_body(void **state)
{
    (void)state;
    char name[65], msg[256];
    const char *body = "{\"name\":\"from-body\",\"cycle_time_s\":2}";
    assert_int_equal(bridge_check_profile(body, strlen(body), NULL, name, msg, sizeof msg),
                     BRIDGE_OK);
    assert_string_equal(name, "from-body");
    assert_int_equal(bridge_check_profile(body, strlen(body), "from-query", name, msg, sizeof msg),
                     BRIDGE_OK);
    assert_string_equal(name, "from-query");
    const char *anon = "{\"cycle_time_s\":2}";
    assert_int_equal(bridge_check_profile(anon, strlen(anon), "", name, msg, sizeof msg),
                     BRIDGE_E_INPUT);
    assert_non_null(strstr(msg, "no name"));
    assert_int_equal(bridge_check_profile(anon, strlen(anon), "bad name", name, msg, sizeof msg),
                     BRIDGE_E_INPUT);
    const char *bad = "{\"name\":\"x\",";
    assert_int_equal(bridge_check_profile(bad, strlen(bad), NULL, name, msg, sizeof msg),
                     BRIDGE_E_INPUT);
    assert_non_null(strstr(msg, "malformed JSON"));
}

static void test_bridge_refuses_profile_over_the_format_limit(void **state)
{
    (void)state;
    char name[65], msg[256];
    /* The length check comes before parsing, so the bytes need not be valid JSON. */
    static char big[PROF_MAX_FILE_BYTES + 2];
    memset(big, ' ', sizeof big);
    assert_int_equal(bridge_check_profile(big, PROF_MAX_FILE_BYTES + 1, "x", name, msg, sizeof msg),
                     BRIDGE_E_INPUT);
    char expect[64];
    snprintf(expect, sizeof expect, "limit of %d bytes", PROF_MAX_FILE_BYTES);
    assert_non_null(strstr(msg, expect));
}

static void test_bridge_answers_ping_and_names_unknown_ops(void **state)
{
    (void)state;
    cJSON *reply = NULL;
    char msg[128];
    const char *ping = "{\"op\":\"ping\",\"id\":42}";
    assert_int_equal(bridge_ws_message(ping, strlen(ping), &reply, msg, sizeof msg), 1);
    assert_string_equal(cJSON_GetObjectItem(reply, "type")->valuestring, "pong");
    assert_int_equal(cJSON_GetObjectItem(reply, "id")->valueint, 42);
    cJSON_Delete(reply);
    const char *odd = "{\"op\":\"publish\"}";
    assert_int_equal(bridge_ws_message(odd, strlen(odd), &reply, msg, sizeof msg), 1);
    assert_string_equal(cJSON_GetObjectItem(reply, "type")->valuestring, "error");
    assert_non_null(strstr(cJSON_GetObjectItem(reply, "message")->valuestring, "publish"));
    cJSON_Delete(reply);
    const char *junk[] = {"hello", "{\"op\":1}", "[1,2]", "{\"op\":\"ping\""};
    for (size_t i = 0; i < sizeof junk / sizeof junk[0]; i++) {
        assert_int_equal(bridge_ws_message(junk[i], strlen(junk[i]), &reply, msg, sizeof msg), 0);
        assert_null(reply);
        assert_true(strlen(msg) > 0);
    }
}

static void test_bridge_view_json_keeps_recent_alarms_in_order_and_nulls_nonfinite(void **state)
{
    (void)state;
    static bridge_view_t v;
    memset(&v, 0, sizeof v);
    v.have_state = true;
    v.state.ram_height_act_m = 0.05;
    v.state.force_est_N = INFINITY;
    v.state.axis_state = press_AXIS_ERROR_STOP;
    /* 20 events: only the last BRIDGE_ALARMS_KEPT (16) are kept, oldest first. */
    for (uint32_t i = 0; i < 20; i++) {
        bridge_alarm_rec_t *a = &v.alarms[v.n_alarms % BRIDGE_ALARMS_KEPT];
        memset(a, 0, sizeof *a);
        a->seq = i + 1;
        snprintf(a->message, sizeof a->message, "alarm %u", i + 1);
        v.n_alarms++;
    }
    bridge_trace_point_t pt = {
        .cycle = 7, .t_s = 0.007, .h_act_m = 0.1, .force_act_N = NAN, .force_h_m = 0.05};
    cJSON *o = bridge_view_json(&v, &pt, 1);
    cJSON *st = cJSON_GetObjectItem(o, "state");
    assert_string_equal(cJSON_GetObjectItem(st, "axis_state")->valuestring, "ErrorStop");
    assert_true(cJSON_IsNull(cJSON_GetObjectItem(st, "force_est_N")));
    assert_true(cJSON_IsNull(cJSON_GetObjectItem(o, "status")));
    cJSON *recent = cJSON_GetObjectItem(cJSON_GetObjectItem(o, "alarms"), "recent");
    assert_int_equal(cJSON_GetArraySize(recent), BRIDGE_ALARMS_KEPT);
    assert_int_equal(cJSON_GetObjectItem(cJSON_GetArrayItem(recent, 0), "seq")->valueint, 5);
    assert_int_equal(cJSON_GetObjectItem(cJSON_GetArrayItem(recent, 15), "seq")->valueint, 20);
    cJSON *row = cJSON_GetArrayItem(cJSON_GetObjectItem(o, "trace"), 0);
    assert_int_equal(cJSON_GetArraySize(row), 9);
    assert_int_equal(cJSON_GetArrayItem(row, 0)->valueint, 7);
    assert_true(cJSON_IsNull(cJSON_GetArrayItem(row, 7)));
    assert_true(cJSON_GetArrayItem(row, 8)->valuedouble == 0.05);
    /* The text must be valid JSON even with infinities inside (JSON has none). */
    char *text = cJSON_PrintUnformatted(o);
    cJSON *back = cJSON_Parse(text);
    assert_non_null(back);
    cJSON_Delete(back);
    cJSON_free(text);
    cJSON_Delete(o);
}

static void test_bridge_profile_json_lists_one_reason_per_line(void **state)
{
    (void)state;
    static bridge_profile_rec_t p;
    memset(&p, 0, sizeof p);
    p.valid = true;
    pdds_strlcpy(p.name, "fast", sizeof p.name);
    pdds_strlcpy(p.reasons, "seg 1: too fast\n\nseg 2: too much torque\n", sizeof p.reasons);
    cJSON *o = bridge_profile_json(&p);
    cJSON *r = cJSON_GetObjectItem(o, "reasons");
    assert_int_equal(cJSON_GetArraySize(r), 2);
    assert_string_equal(cJSON_GetArrayItem(r, 1)->valuestring, "seg 2: too much torque");
    assert_false(cJSON_IsTrue(cJSON_GetObjectItem(o, "accepted")));
    cJSON_Delete(o);
}

static void test_bridge_capacity_envelope_is_the_lower_of_torque_and_rated_force(void **state)
{
    (void)state;
    static cfg_press_t c;
    diag_t d;
    diag_init(&d);
    char path[1024];
    snprintf(path, sizeof path, "%s/config/press-50t.ini", PRESS_SOURCE_DIR);
    assert_int_equal(cfg_load(path, &c, &d), 0);
    diag_fini(&d);
    cJSON *o = bridge_capacity_json(&c, path, 50);
    cJSON *pts = cJSON_GetObjectItem(o, "points");
    assert_int_equal(cJSON_GetArraySize(pts), 50);
    double prev_h = INFINITY;
    int below_rated = 0;
    for (int i = 0; i < 50; i++) {
        cJSON *row = cJSON_GetArrayItem(pts, i);
        double h = cJSON_GetArrayItem(row, 0)->valuedouble;
        cJSON *cap = cJSON_GetArrayItem(row, 1);
        double env = cJSON_GetArrayItem(row, 2)->valuedouble;
        assert_true(h < prev_h && h > 0.0 && h <= cfg_stroke_m(&c) + 1e-12);
        prev_h = h;
        /* The envelope equals min(capacity, rated) to the printed precision (relative 1e-12). */
        double capv = cJSON_IsNull(cap) ? INFINITY : cap->valuedouble;
        double expect = capv < c.nominal_force_N ? capv : c.nominal_force_N;
        assert_true(fabs(env - expect) <= 1e-12 * c.nominal_force_N);
        below_rated += capv < c.nominal_force_N;
    }
    /* The 50 t press's motor cannot hold the rated force mid-stroke (paper Fig. 6b), and it
     * can near BDC: both parts of the envelope must show. */
    assert_true(below_rated > 0 && below_rated < 50);
    cJSON_Delete(o);
}

static void test_bridge_refuses_control_characters_in_json_strings(void **state)
{
    (void)state;
    char msg[256];
    bridge_cmd_t c;
    /* cJSON would have cut "halt\u0000x" to "halt". */
    assert_int_equal(parse("{\"command\":\"halt\\u0000x\"}", &c, msg), BRIDGE_E_INPUT);
    assert_non_null(strstr(msg, "control character (\\u0000)"));
    static const char *const bad[] = {
        "{\"a\":\"\\u001f\"}", "{\"a\":\"\\n\"}",  "{\"a\":\"\\u007F\"}",
        "{\"a\":\"\\u0085\"}", "{\"a\":\"x\ty\"}", "{\"a\":\"\xc2\x85\"}",
    };
    for (size_t i = 0; i < sizeof bad / sizeof bad[0]; i++)
        assert_false(bridge_json_text_ok(bad[i], strlen(bad[i]), msg, sizeof msg));
    static const char nul[] = "{\"a\":1}\0";
    assert_false(bridge_json_text_ok(nul, sizeof nul - 1, msg, sizeof msg));
    /* White space between tokens, escaped quotes and backslashes, and other escapes pass. */
    static const char *const good[] = {
        "{\n\t\"a\" : \"b\\\"c\\\\\",\r\n \"d\": \"\\u00e9\\/\"}",
        "{\"a\":\"\xc3\xa9\"}",
    };
    for (size_t i = 0; i < sizeof good / sizeof good[0]; i++)
        assert_true(bridge_json_text_ok(good[i], strlen(good[i]), msg, sizeof msg));
}

/* The selector's list: one entry per press in the order given, null state without a status. */
static void test_bridge_presses_json_lists_each_press_with_its_state(void **state)
{
    (void)state;
    bridge_press_summary_t p[2];
    memset(p, 0, sizeof p);
    strcpy(p[0].id, "press-1");
    p[0].have_status = true;
    p[0].axis = press_AXIS_ERROR_STOP;
    p[0].stroke_count = 7;
    p[0].active_alarms = 2;
    p[0].status_age_s = 0.25;
    strcpy(p[1].id, "press-2");
    cJSON *a = bridge_presses_json(p, 2);
    char *t = cJSON_PrintUnformatted(a);
    assert_string_equal(t,
                        "[{\"press_id\":\"press-1\",\"axis_state\":\"ErrorStop\",\"homed\":false,"
                        "\"stroke_count\":7,\"active_alarms\":2,\"status_age_s\":0.25},"
                        "{\"press_id\":\"press-2\",\"axis_state\":null,\"homed\":false,"
                        "\"stroke_count\":null,\"active_alarms\":0,\"status_age_s\":null}]");
    cJSON_free(t);
    cJSON_Delete(a);
}

static void test_bridge_ws_select_takes_a_press_id_of_1_to_32_characters(void **state)
{
    (void)state;
    char press[33], msg[120];
    static const char ok[] = "{\"op\":\"select\",\"press\":\"press-2\"}";
    assert_int_equal(bridge_ws_select(ok, strlen(ok), press, msg, sizeof msg), 1);
    assert_string_equal(press, "press-2");
    static const char *const other[] = {"{\"op\":\"ping\"}", "not json", "[1]"};
    for (size_t i = 0; i < sizeof other / sizeof other[0]; i++)
        assert_int_equal(bridge_ws_select(other[i], strlen(other[i]), press, msg, sizeof msg), 0);
    static const char *const bad[] = {
        "{\"op\":\"select\"}", "{\"op\":\"select\",\"press\":\"\"}",
        "{\"op\":\"select\",\"press\":3}",
        "{\"op\":\"select\",\"press\":\"press-123456789012345678901234567890\"}"};
    for (size_t i = 0; i < sizeof bad / sizeof bad[0]; i++) {
        assert_int_equal(bridge_ws_select(bad[i], strlen(bad[i]), press, msg, sizeof msg), -1);
        assert_non_null(strstr(msg, "1 to 32 characters"));
    }
}

static void test_bridge_guard_accepts_only_its_own_names(void **state)
{
    (void)state;
    bridge_guard_t g;
    char msg[300];
    static const char allow[1][BRIDGE_ORIGIN_LEN] = {"http://press-hmi.local:8088"};
    assert_int_equal(bridge_guard_init(&g, "127.0.0.1:0", 8080, allow, 1, msg, sizeof msg),
                     BRIDGE_OK);
    assert_true(bridge_guard_host_ok(&g, "127.0.0.1:8080", msg, sizeof msg));
    assert_true(bridge_guard_host_ok(&g, "localhost:8080", msg, sizeof msg));
    assert_true(bridge_guard_host_ok(&g, "[::1]:8080", msg, sizeof msg));
    assert_true(bridge_guard_host_ok(&g, "press-hmi.local:8088", msg, sizeof msg));
    assert_false(bridge_guard_host_ok(&g, "press-hmi.attacker.example:8080", msg, sizeof msg));
    assert_non_null(strstr(msg, "is not this bridge"));
    assert_false(bridge_guard_host_ok(&g, "127.0.0.1:8081", msg, sizeof msg));
    assert_false(bridge_guard_host_ok(&g, "10.0.0.2:8080", msg, sizeof msg));
    assert_false(bridge_guard_host_ok(&g, NULL, msg, sizeof msg));
    assert_true(bridge_guard_origin_ok(&g, NULL, msg, sizeof msg));
    assert_true(bridge_guard_origin_ok(&g, "http://127.0.0.1:8080", msg, sizeof msg));
    assert_true(bridge_guard_origin_ok(&g, "http://press-hmi.local:8088", msg, sizeof msg));
    assert_false(
        bridge_guard_origin_ok(&g, "http://press-hmi.attacker.example:8080", msg, sizeof msg));
    assert_false(bridge_guard_origin_ok(&g, "null", msg, sizeof msg));
    /* Every address: any IP literal with the port, still no names. */
    assert_int_equal(bridge_guard_init(&g, "0.0.0.0:8080", 8080, NULL, 0, msg, sizeof msg),
                     BRIDGE_OK);
    assert_true(bridge_guard_host_ok(&g, "10.0.0.2:8080", msg, sizeof msg));
    assert_false(bridge_guard_host_ok(&g, "press.example:8080", msg, sizeof msg));
    static const char bad[1][BRIDGE_ORIGIN_LEN] = {"press-hmi.local"};
    assert_int_equal(bridge_guard_init(&g, "127.0.0.1:0", 8080, bad, 1, msg, sizeof msg),
                     BRIDGE_E_USAGE);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_bridge_parses_every_command_name),
        cmocka_unit_test(test_bridge_refuses_control_characters_in_json_strings),
        cmocka_unit_test(test_bridge_guard_accepts_only_its_own_names),
        cmocka_unit_test(test_bridge_presses_json_lists_each_press_with_its_state),
        cmocka_unit_test(test_bridge_ws_select_takes_a_press_id_of_1_to_32_characters),
        cmocka_unit_test(test_bridge_refuses_bad_commands_with_a_message),
        cmocka_unit_test(test_bridge_takes_profile_name_from_query_then_body),
        cmocka_unit_test(test_bridge_refuses_profile_over_the_format_limit),
        cmocka_unit_test(test_bridge_answers_ping_and_names_unknown_ops),
        cmocka_unit_test(test_bridge_view_json_keeps_recent_alarms_in_order_and_nulls_nonfinite),
        cmocka_unit_test(test_bridge_profile_json_lists_one_reason_per_line),
        cmocka_unit_test(test_bridge_capacity_envelope_is_the_lower_of_torque_and_rated_force),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
