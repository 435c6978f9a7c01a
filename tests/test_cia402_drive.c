/* The drive's CiA 402 state machine (plant_cia402_next), table-driven: every controlword (all 256
 * values of the low byte, with and without the high byte set) in every state, against the command
 * coding and transition table of CiA 402 written out independently here
 * (../shared/notes/motion-control-anchors.md), plus the event transitions and the fault reset
 * edge. */
#include "press_test.h"

#include "plant/plant.h"

typedef enum cmd { C_NONE, C_SHUTDOWN, C_SWITCH_ON, C_ENABLE, C_DISABLE_V, C_QUICK_STOP } cmd_t;

/* CiA 402 command coding over bits 3..0 (bit 7, fault reset, only counts in Fault; bits 4-6 and
 * 8-15 are mode- or manufacturer-specific and do not select a command). The patterns are
 * mutually exclusive. */
static const struct {
    uint16_t mask, value;
    cmd_t cmd;
} coding[] = {
    {0x0007, 0x0006, C_SHUTDOWN},   /* 0xxx x110 */
    {0x000F, 0x0007, C_SWITCH_ON},  /* 0xxx 0111 (also Disable operation) */
    {0x000F, 0x000F, C_ENABLE},     /* 0xxx 1111 (also Switch on + Enable operation) */
    {0x0002, 0x0000, C_DISABLE_V},  /* 0xxx xx0x */
    {0x0006, 0x0002, C_QUICK_STOP}, /* 0xxx x01x */
};

static cmd_t classify(uint16_t cw)
{
    cmd_t found = C_NONE;
    int hits = 0;
    for (size_t i = 0; i < sizeof coding / sizeof coding[0]; i++)
        if ((cw & coding[i].mask) == coding[i].value)
            found = coding[i].cmd, hits++;
    assert_true(hits == 1); /* the coding covers every controlword exactly once */
    return found;
}

#define S_NR   PLANT_ST_NOT_READY
#define S_SOD  PLANT_ST_SWITCH_ON_DISABLED
#define S_RTSO PLANT_ST_READY_TO_SWITCH_ON
#define S_SO   PLANT_ST_SWITCHED_ON
#define S_OE   PLANT_ST_OPERATION_ENABLED
#define S_QSA  PLANT_ST_QUICK_STOP_ACTIVE
#define S_FRA  PLANT_ST_FAULT_REACTION
#define S_F    PLANT_ST_FAULT

/* Next state for each (state, command) without events: the CiA 402 transitions 1-12 with quick
 * stop option code 2 (no transition 16). Not ready goes to Switch on disabled by itself (1). */
static const plant_cia402_state_t table[PLANT_ST_COUNT][6] = {
    /*            NONE   SHUTDOWN SWITCH_ON ENABLE  DISABLE_V QUICK_STOP */
    [S_NR] = {S_SOD, S_SOD, S_SOD, S_SOD, S_SOD, S_SOD},
    [S_SOD] = {S_SOD, S_RTSO, S_SOD, S_SOD, S_SOD, S_SOD}, /* 2 */
    [S_RTSO] = {S_RTSO, S_RTSO, S_SO, S_OE, S_SOD, S_SOD}, /* 3, 3+4, 7 */
    [S_SO] = {S_SO, S_RTSO, S_SO, S_OE, S_SOD, S_SOD},     /* 6, 4, 10 */
    [S_OE] = {S_OE, S_RTSO, S_SO, S_OE, S_SOD, S_QSA},     /* 8, 5, 9, 11 */
    [S_QSA] = {S_QSA, S_QSA, S_QSA, S_QSA, S_SOD, S_QSA},  /* 12 on Disable voltage */
    [S_FRA] = {S_FRA, S_FRA, S_FRA, S_FRA, S_FRA, S_FRA},  /* commands ignored */
    [S_F] = {S_F, S_F, S_F, S_F, S_F, S_F},                /* only a fault reset */
};

static const plant_cia402_events_t no_events = {0, 0, 0, 1};

static void test_cia402_every_controlword_in_every_state(void **state)
{
    (void)state;
    static const uint16_t high[] = {0x0000, 0xFF00, 0x0070, 0x0100};
    int checked = 0;
    for (int s = 0; s < PLANT_ST_COUNT; s++) {
        for (size_t h = 0; h < sizeof high / sizeof high[0]; h++) {
            for (unsigned lo = 0; lo < 256; lo++) {
                uint16_t cw = (uint16_t)(high[h] | lo);
                /* cw_prev = cw: no rising edge of bit 7 in this sweep. */
                plant_cia402_state_t got =
                    plant_cia402_next((plant_cia402_state_t)s, cw, cw, &no_events);
                plant_cia402_state_t want = table[s][classify(cw)];
                if (got != want)
                    print_error("state %s, controlword 0x%04X: got %s, want %s\n",
                                plant_cia402_state_name((plant_cia402_state_t)s), cw,
                                plant_cia402_state_name(got), plant_cia402_state_name(want));
                assert_int_equal(got, want);
                checked++;
            }
        }
    }
    assert_int_equal(checked, PLANT_ST_COUNT * 4 * 256);
}

/* The anchors' named controlwords, spelled out (a readable subset of the sweep). */
static void test_cia402_named_commands(void **state)
{
    (void)state;
    static const struct {
        plant_cia402_state_t from;
        uint16_t cw;
        plant_cia402_state_t to;
    } rows[] = {
        {S_SOD, 0x06, S_RTSO}, {S_RTSO, 0x07, S_SO}, {S_SO, 0x0F, S_OE},   {S_RTSO, 0x0F, S_OE},
        {S_OE, 0x07, S_SO},    {S_OE, 0x06, S_RTSO}, {S_OE, 0x00, S_SOD},  {S_OE, 0x02, S_QSA},
        {S_SO, 0x06, S_RTSO},  {S_SO, 0x00, S_SOD},  {S_SO, 0x02, S_SOD},  {S_RTSO, 0x00, S_SOD},
        {S_RTSO, 0x02, S_SOD}, {S_QSA, 0x00, S_SOD}, {S_QSA, 0x0F, S_QSA}, {S_SOD, 0x07, S_SOD},
        {S_SOD, 0x0F, S_SOD},  {S_OE, 0x0F, S_OE},   {S_OE, 0x8F, S_OE},   {S_SOD, 0x86, S_RTSO},
    };
    for (size_t i = 0; i < sizeof rows / sizeof rows[0]; i++)
        assert_int_equal(plant_cia402_next(rows[i].from, rows[i].cw, rows[i].cw, &no_events),
                         rows[i].to);
}

/* 13: a fault takes every state but Fault (and Fault reaction) to Fault reaction active, whatever
 * the controlword; 14: reaction done -> Fault; 12: quick stop finished -> Switch on disabled. */
static void test_cia402_event_transitions(void **state)
{
    (void)state;
    plant_cia402_events_t fault = {1, 0, 0, 0};
    for (int s = 0; s < PLANT_ST_COUNT; s++) {
        for (unsigned cw = 0; cw < 256; cw++) {
            plant_cia402_state_t got =
                plant_cia402_next((plant_cia402_state_t)s, (uint16_t)cw, 0, &fault);
            plant_cia402_state_t want = s == S_F ? S_F : S_FRA;
            if (s == S_NR)
                want = S_SOD; /* the self-test transition comes first; the fault next time */
            assert_int_equal(got, want);
        }
    }
    plant_cia402_events_t done = {0, 1, 1, 0};
    assert_int_equal(plant_cia402_next(S_FRA, 0x0F, 0x0F, &done), S_F);
    assert_int_equal(plant_cia402_next(S_QSA, 0x02, 0x02, &done), S_SOD);
    assert_int_equal(plant_cia402_next(S_OE, 0x0F, 0x0F, &done), S_OE); /* no ramp running */
    assert_int_equal(plant_cia402_next(S_FRA, 0x0F, 0x0F, &no_events), S_FRA);
}

/* 15: Fault -> Switch on disabled on a rising edge of bit 7 only, and only when the cause has
 * gone; every controlword without an edge leaves Fault alone. */
static void test_cia402_fault_reset_on_rising_edge(void **state)
{
    (void)state;
    plant_cia402_events_t allowed = {0, 0, 0, 1}, refused = {0, 0, 0, 0};
    for (unsigned cw = 0; cw < 256; cw++) {
        uint16_t c = (uint16_t)cw;
        int edge = (c & 0x80) != 0;
        assert_int_equal(plant_cia402_next(S_F, c, 0x00, &allowed), edge ? S_SOD : S_F);
        assert_int_equal(plant_cia402_next(S_F, c, 0x80, &allowed), S_F); /* held high */
        assert_int_equal(plant_cia402_next(S_F, c, 0x00, &refused), S_F);
    }
    /* A rising edge outside Fault does nothing by itself. */
    assert_int_equal(plant_cia402_next(S_SOD, 0x80, 0x00, &allowed), S_SOD);
}

/* The statusword patterns of the anchors (masks 0x4F / 0x6F). */
static void test_cia402_statusword_patterns(void **state)
{
    (void)state;
    static const struct {
        plant_cia402_state_t s;
        uint16_t mask, value;
    } rows[] = {
        {S_NR, 0x4F, 0x00}, {S_SOD, 0x4F, 0x40}, {S_RTSO, 0x6F, 0x21}, {S_SO, 0x6F, 0x23},
        {S_OE, 0x6F, 0x27}, {S_QSA, 0x6F, 0x07}, {S_FRA, 0x4F, 0x0F},  {S_F, 0x4F, 0x08},
    };
    for (size_t i = 0; i < sizeof rows / sizeof rows[0]; i++)
        assert_int_equal(plant_cia402_state_bits(rows[i].s) & rows[i].mask, rows[i].value);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_cia402_every_controlword_in_every_state),
        cmocka_unit_test(test_cia402_named_commands),
        cmocka_unit_test(test_cia402_event_transitions),
        cmocka_unit_test(test_cia402_fault_reset_on_rising_edge),
        cmocka_unit_test(test_cia402_statusword_patterns),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
