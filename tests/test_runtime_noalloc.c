/* The cycle never allocates: malloc, calloc, realloc and free are wrapped at link time
 * (-Wl,--wrap=...) with counters, and the core runs against the plant library for more than
 * 10,000 cycles after start: homing, a run-up, soft-motion strokes, a profile swap at TDC, a
 * halt on the path, a quick stop and the restart, every command through the rings. Set-up
 * (profile compilation, rt_init, plant_init) happens before counting starts. */
#include "press_test.h"

#include "test_runtime_sim.h"

void *__real_malloc(size_t n);
void *__real_calloc(size_t n, size_t m);
void *__real_realloc(void *p, size_t n);
void __real_free(void *p);

static unsigned counting;
static unsigned long n_alloc, n_free;

void *__wrap_malloc(size_t n)
{
    n_alloc += counting;
    return __real_malloc(n);
}

void *__wrap_calloc(size_t n, size_t m)
{
    n_alloc += counting;
    return __real_calloc(n, m);
}

void *__wrap_realloc(void *p, size_t n)
{
    n_alloc += counting;
    return __real_realloc(p, n);
}

void __wrap_free(void *p)
{
    n_free += counting && p != NULL ? 1u : 0u;
    __real_free(p);
}

/* Posts a command without waiting (the wait helper asserts, and cmocka may allocate). */
static void post(sim_t *s, plc_cmd_t c, uint32_t count)
{
    rt_command_t cmd;
    memset(&cmd, 0, sizeof cmd);
    cmd.cmd = c;
    cmd.count = count;
    (void)rt_post_command(&s->rt, &cmd);
}

static int run_until(sim_t *s, plc_state_t st, int max)
{
    for (int i = 0; i < max; i++) {
        sim_step(s);
        if (s->last.axis_state == st)
            return i + 1;
    }
    return -1;
}

static void test_runtime_cycle_allocates_nothing_over_ten_thousand_cycles(void **state)
{
    (void)state;
    cfg_press_t cfg;
    sim_load_cfg(&cfg);
    sim_t *s = calloc(1, sizeof *s);
    sim_init_at(s, &cfg, -2.0, 777);
    rt_profile_t *a = sim_profile(&cfg, "soft-motion.json");
    rt_profile_t *b = sim_profile(&cfg, "soft-motion.json");
    rt_post_profile(&s->rt, a);

    counting = 1;
    unsigned long long c0 = s->rt.cycle;
    int ok = 1;
    post(s, PLC_CMD_POWER_ON, 0);
    ok &= run_until(s, PLC_STANDSTILL, 300) > 0;
    post(s, PLC_CMD_HOME, 0);
    sim_run(s, 5);
    ok &= run_until(s, PLC_STANDSTILL, 20000) > 0;
    post(s, PLC_CMD_START, 2);
    sim_run(s, 3000);
    rt_post_profile(&s->rt, b); /* swapped at the next TDC */
    ok &= run_until(s, PLC_STANDSTILL, 10000) > 0;
    post(s, PLC_CMD_START, 1);
    sim_run(s, 2500);
    post(s, PLC_CMD_HALT, 0);
    ok &= run_until(s, PLC_STANDSTILL, 5000) > 0;
    post(s, PLC_CMD_START, 1);
    sim_run(s, 1500);
    post(s, PLC_CMD_QUICK_STOP, 0);
    ok &= run_until(s, PLC_STANDSTILL, 5000) > 0;
    unsigned long long cycles = s->rt.cycle - c0;
    counting = 0;

    print_message("%llu cycles: %lu allocations, %lu frees in the cycle\n", cycles, n_alloc,
                  n_free);
    assert_true(ok);
    assert_true(cycles >= 10000);
    assert_int_equal(n_alloc, 0);
    assert_int_equal(n_free, 0);
    /* The wrappers do count: set-up allocates. */
    counting = 1;
    rt_profile_t *p = sim_profile(&cfg, "soft-motion.json");
    counting = 0;
    assert_true(n_alloc > 0);
    rt_profile_free(p);
    sim_fini(s);
    free(s);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_runtime_cycle_allocates_nothing_over_ten_thousand_cycles),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
