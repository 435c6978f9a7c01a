/* cia402 (master side): statusword decoding, and the master walking the plant's drive state
 * machine (plant_cia402_next) to Operation enabled, through a quick stop and back, and out of a
 * fault with a rising edge of bit 7. */
#include "press_test.h"

#include "plant/plant.h"
#include "runtime/cia402.h"

typedef struct sw_case {
    uint16_t sw;
    cia402_state_t expect;
} sw_case_t;

/* The patterns of motion-control-anchors.md, with the extra bits a drive sets (remote 0x200,
 * target reached 0x400, voltage 0x10, following 0x1000, warning 0x80) that must not matter. */
static const sw_case_t sws[] = {
    {0x0000, CIA402_NOT_READY},
    {0x0040, CIA402_SWITCH_ON_DISABLED},
    {0x0250, CIA402_SWITCH_ON_DISABLED},
    {0x0021, CIA402_READY_TO_SWITCH_ON},
    {0x0231, CIA402_READY_TO_SWITCH_ON},
    {0x0023, CIA402_SWITCHED_ON},
    {0x0027, CIA402_OPERATION_ENABLED},
    {0x1637, CIA402_OPERATION_ENABLED},
    {0x06B7, CIA402_OPERATION_ENABLED},
    {0x0007, CIA402_QUICK_STOP_ACTIVE},
    {0x0217, CIA402_QUICK_STOP_ACTIVE},
    {0x000F, CIA402_FAULT_REACTION_ACTIVE},
    {0x021F, CIA402_FAULT_REACTION_ACTIVE},
    {0x0008, CIA402_FAULT},
    {0x0218, CIA402_FAULT},
    {0x0001, CIA402_UNKNOWN},
};

static void test_cia402_decodes_every_state_whatever_the_other_bits(void **state)
{
    (void)state;
    for (size_t i = 0; i < sizeof sws / sizeof sws[0]; i++)
        if (cia402_decode(sws[i].sw) != sws[i].expect)
            fail_msg("0x%04X: %s, expected %s", sws[i].sw,
                     cia402_state_name(cia402_decode(sws[i].sw)), cia402_state_name(sws[i].expect));
}

static void test_cia402_plant_state_bits_decode_to_the_same_state(void **state)
{
    (void)state;
    /* The plant's enum lists the states in the same order as ours. */
    for (int s = 0; s < PLANT_ST_COUNT; s++)
        assert_int_equal(cia402_decode(plant_cia402_state_bits((plant_cia402_state_t)s) | 0x0200),
                         s);
}

/* One cycle of master and drive: the master sees the drive's state, the drive the controlword. */
typedef struct pair {
    cia402_master_t m;
    plant_cia402_state_t s;
    uint16_t cw_prev;
    plant_cia402_events_t ev;
} pair_t;

static void cycle(pair_t *p, cia402_request_t req)
{
    uint16_t cw = cia402_step(&p->m, plant_cia402_state_bits(p->s) | 0x0200, req);
    p->s = plant_cia402_next(p->s, cw, p->cw_prev, &p->ev);
    p->cw_prev = cw;
}

static int cycles_to(pair_t *p, cia402_request_t req, plant_cia402_state_t target, int max)
{
    for (int i = 1; i <= max; i++) {
        cycle(p, req);
        if (p->s == target)
            return i;
    }
    return -1;
}

static void test_cia402_master_enables_a_drive_from_power_up(void **state)
{
    (void)state;
    pair_t p = {.s = PLANT_ST_NOT_READY};
    cia402_init(&p.m);
    /* Not ready -> Switch on disabled (automatic) -> Ready (0x06) -> Switched on (0x07) ->
     * Operation enabled (0x0F): at most four cycles (the drive may take 3+4 in one). */
    int n = cycles_to(&p, CIA402_REQ_ENABLE, PLANT_ST_OPERATION_ENABLED, 10);
    assert_true(n > 0 && n <= 4);
    /* And it stays there. */
    for (int i = 0; i < 10; i++)
        cycle(&p, CIA402_REQ_ENABLE);
    assert_int_equal(p.s, PLANT_ST_OPERATION_ENABLED);
    /* Disable: power off at once (transition 9). */
    assert_int_equal(cycles_to(&p, CIA402_REQ_DISABLE, PLANT_ST_SWITCH_ON_DISABLED, 3), 1);
}

static void test_cia402_quick_stop_is_held_until_done_then_reenables(void **state)
{
    (void)state;
    pair_t p = {.s = PLANT_ST_NOT_READY};
    cia402_init(&p.m);
    assert_true(cycles_to(&p, CIA402_REQ_ENABLE, PLANT_ST_OPERATION_ENABLED, 10) > 0);
    /* The first quick-stop cycle takes the drive to Quick stop active (transition 11). */
    assert_int_equal(cycles_to(&p, CIA402_REQ_QUICK_STOP, PLANT_ST_QUICK_STOP_ACTIVE, 1), 1);
    /* Asking to enable again while the ramp runs does not abort it. */
    for (int i = 0; i < 20; i++)
        cycle(&p, CIA402_REQ_ENABLE);
    assert_int_equal(p.s, PLANT_ST_QUICK_STOP_ACTIVE);
    p.ev.stopped = 1; /* the ramp reached standstill: transition 12 */
    cycle(&p, CIA402_REQ_ENABLE);
    p.ev.stopped = 0;
    assert_int_equal(p.s, PLANT_ST_SWITCH_ON_DISABLED);
    assert_true(cycles_to(&p, CIA402_REQ_ENABLE, PLANT_ST_OPERATION_ENABLED, 4) > 0);
}

static void test_cia402_fault_reset_needs_a_request_and_a_gone_cause(void **state)
{
    (void)state;
    pair_t p = {.s = PLANT_ST_NOT_READY};
    cia402_init(&p.m);
    assert_true(cycles_to(&p, CIA402_REQ_ENABLE, PLANT_ST_OPERATION_ENABLED, 10) > 0);
    p.ev.fault = 1;
    cycle(&p, CIA402_REQ_ENABLE);
    assert_int_equal(p.s, PLANT_ST_FAULT_REACTION);
    p.ev.reaction_done = 1;
    cycle(&p, CIA402_REQ_ENABLE);
    assert_int_equal(p.s, PLANT_ST_FAULT);
    p.ev.fault = 0;
    p.ev.reaction_done = 0;
    /* Without a reset request the master never sets bit 7. */
    for (int i = 0; i < 50; i++) {
        cycle(&p, CIA402_REQ_ENABLE);
        assert_int_equal(p.cw_prev & CIA402_CW_FAULT_RESET, 0);
    }
    assert_int_equal(p.s, PLANT_ST_FAULT);
    /* Requested while the cause is still there: the edges repeat, the drive stays in Fault. */
    cia402_fault_reset(&p.m);
    int edges = 0;
    uint16_t prev = 0;
    for (int i = 0; i < 40; i++) {
        cycle(&p, CIA402_REQ_ENABLE);
        edges += (p.cw_prev & 0x80) && !(prev & 0x80);
        prev = p.cw_prev;
    }
    assert_int_equal(p.s, PLANT_ST_FAULT);
    assert_true(edges >= 2);
    /* The cause has gone: the next edge resets, and the master enables the drive again. */
    p.ev.reset_allowed = 1;
    assert_true(cycles_to(&p, CIA402_REQ_ENABLE, PLANT_ST_SWITCH_ON_DISABLED,
                          CIA402_RESET_HOLD_CYCLES + 3) > 0);
    assert_true(cycles_to(&p, CIA402_REQ_ENABLE, PLANT_ST_OPERATION_ENABLED, 4) > 0);
    assert_int_equal(p.m.reset_requested, 0);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_cia402_decodes_every_state_whatever_the_other_bits),
        cmocka_unit_test(test_cia402_plant_state_bits_decode_to_the_same_state),
        cmocka_unit_test(test_cia402_master_enables_a_drive_from_power_up),
        cmocka_unit_test(test_cia402_quick_stop_is_held_until_done_then_reenables),
        cmocka_unit_test(test_cia402_fault_reset_needs_a_request_and_a_gone_cause),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
