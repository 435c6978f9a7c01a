/* plc: every command in every axis state, against the table below (the PLCopen rules the
 * runtime follows), and the refusal text a client sees. */
#include "press/axis_state.h"
#include "press_test.h"

#include <string.h>

#include "runtime/plc.h"

#define OK PLC_ACCEPTED
#define NP PLC_R_NOT_POWERED
#define BY PLC_R_BUSY
#define ES PLC_R_ERROR_STOP
#define SG PLC_R_STOPPING
#define MV PLC_R_MOVING
#define NR PLC_R_NOTHING_TO_RESET

/* Rows: commands; columns: Disabled, Standstill, Homing, DiscreteMotion, SynchronizedMotion,
 * Stopping, ErrorStop. The axis is homed and has a profile (start's own conditions below). */
static const plc_reason_t expect[PLC_CMD_COUNT][PLC_STATE_COUNT] = {
    [PLC_CMD_POWER_ON] = {OK, OK, OK, OK, OK, OK, ES},
    [PLC_CMD_POWER_OFF] = {OK, OK, MV, MV, MV, MV, OK},
    [PLC_CMD_HOME] = {NP, OK, BY, BY, BY, SG, ES},
    [PLC_CMD_START] = {NP, OK, BY, BY, BY, SG, ES},
    [PLC_CMD_STOP] = {NP, OK, OK, OK, OK, OK, ES},
    [PLC_CMD_HALT] = {NP, OK, OK, OK, OK, SG, ES},
    [PLC_CMD_QUICK_STOP] = {OK, OK, OK, OK, OK, OK, OK},
    [PLC_CMD_ESTOP] = {OK, OK, OK, OK, OK, OK, OK},
    [PLC_CMD_RESET] = {NR, NR, NR, NR, NR, NR, OK},
    [PLC_CMD_SELECT] = {OK, OK, OK, OK, OK, OK, OK},
    [PLC_CMD_JOG] = {NP, OK, BY, BY, BY, SG, ES},
};

static void test_plc_every_command_in_every_state_follows_the_table(void **state)
{
    (void)state;
    for (int c = 0; c < PLC_CMD_COUNT; c++)
        for (int s = 0; s < PLC_STATE_COUNT; s++) {
            plc_view_t v = {.state = (plc_state_t)s, .homed = 1, .have_profile = 1};
            plc_reason_t r = plc_check(&v, (plc_cmd_t)c);
            if (r != expect[c][s])
                fail_msg("%s in %s: got '%s', expected '%s'", plc_cmd_name((plc_cmd_t)c),
                         plc_state_name((plc_state_t)s), plc_reason_text(r),
                         plc_reason_text(expect[c][s]));
        }
}

typedef struct start_case {
    int homed, have_profile;
    plc_reason_t expect;
} start_case_t;

/* Homing comes first: an axis that is neither homed nor has a profile is told to home. */
static const start_case_t starts[] = {
    {1, 1, PLC_ACCEPTED},
    {0, 1, PLC_R_NOT_HOMED},
    {1, 0, PLC_R_NO_PROFILE},
    {0, 0, PLC_R_NOT_HOMED},
};

static void test_plc_start_needs_homing_and_a_profile(void **state)
{
    (void)state;
    for (size_t i = 0; i < sizeof starts / sizeof starts[0]; i++) {
        plc_view_t v = {PLC_STANDSTILL, starts[i].homed, starts[i].have_profile};
        assert_int_equal(plc_check(&v, PLC_CMD_START), starts[i].expect);
    }
}

static void test_plc_refusal_names_command_reason_state_and_homing(void **state)
{
    (void)state;
    char buf[256];
    plc_view_t v = {PLC_STANDSTILL, 0, 1};
    plc_refusal(buf, sizeof buf, PLC_CMD_START, plc_check(&v, PLC_CMD_START), &v);
    assert_string_equal(buf, "start refused: axis not homed (state Standstill, homed=no)");
    plc_view_t e = {PLC_ERROR_STOP, 1, 1};
    plc_refusal(buf, sizeof buf, PLC_CMD_HOME, plc_check(&e, PLC_CMD_HOME), &e);
    assert_string_equal(buf, "home refused: axis in ErrorStop, reset first (state ErrorStop, "
                             "homed=yes)");
}

static void test_plc_names_cover_every_value(void **state)
{
    (void)state;
    for (int s = 0; s < PLC_STATE_COUNT; s++)
        assert_string_not_equal(plc_state_name((plc_state_t)s), "Unknown");
    for (int c = 0; c < PLC_CMD_COUNT; c++)
        assert_string_not_equal(plc_cmd_name((plc_cmd_t)c), "unknown");
    for (int r = 0; r < PLC_REASON_COUNT; r++)
        assert_string_not_equal(plc_reason_text((plc_reason_t)r), "unknown reason");
    assert_string_equal(plc_state_name(PLC_STATE_COUNT), "Unknown");
    /* The runtime's names are the one table's (model/axis_state), which pressctl, press-cell
     * and the bridge print through pdds_axis_state_name. */
    for (int s = 0; s <= PLC_STATE_COUNT; s++)
        assert_ptr_equal(plc_state_name((plc_state_t)s), press_axis_state_name(s));
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_plc_every_command_in_every_state_follows_the_table),
        cmocka_unit_test(test_plc_start_needs_homing_and_a_profile),
        cmocka_unit_test(test_plc_refusal_names_command_reason_state_and_homing),
        cmocka_unit_test(test_plc_names_cover_every_value),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
