/* The supervised comparisons against the cycle the actual value was sampled at, on a realtime
 * link where the drive runs ahead of (extrapolates past) or behind (skips) the frames it
 * answers. The drive is the plant library, run here one drive cycle per master cycle with a link
 * between the two that loses frames (the drive extrapolates) and delivers answers late (the
 * master takes the newest one delivered), exactly as press-plant's realtime loop does: the test
 * knows at every answer which master cycle the drive's setpoint belonged to when it sampled the
 * values (its slot), and checks that the core compared them with what that cycle sent. */
#include "press_test.h"

#include "test_runtime_sim.h"

static cfg_press_t cfg;

static int setup(void **state)
{
    (void)state;
    sim_load_cfg(&cfg);
    return 0;
}

#define SENT_RING 4096
#define ANSWERS   64

typedef struct answer {
    rt_drive_in_t in;
    uint64_t slot;    /* the master cycle the drive's last cycle ran for (frame or extrapolated) */
    uint64_t due;     /* the master cycle at whose start it has been delivered */
    double truth_ram; /* the plant's true ram height at the sample (m) */
} answer_t;

typedef struct link {
    sim_t *s;
    double sent_th[SENT_RING]; /* the crank angle target each master cycle sent */
    answer_t q[ANSWERS];       /* answers on the way, in the order the drive sent them */
    int nq;
    rt_drive_in_t in; /* the newest answer delivered (what the master holds) */
    uint64_t in_slot;
    double in_truth;
    int have_in;
    uint64_t slot;   /* the drive's slot (master cycle of its last cycle) */
    int checked;     /* cycles whose fresh answer was checked */
    int max_ahead;   /* the largest slot - echo seen in a checked answer */
    double fe_max_m; /* the largest |following error| of a checked answer */
    int trips_true;  /* ram following-error trips the truth confirms */
    int trips_false; /* ... and ones it does not */
} link_t;

/* The drive's cycle for master cycle m: the frame if `lost` is 0 (else its extrapolation); its
 * answer is delivered at the start of master cycle m + 1 + delay. `run` 0: the drive's clock
 * does not run this period at all (it falls behind: the next frame it runs skips this one). */
static void drive_cycle(link_t *l, int lost, int run, unsigned delay)
{
    sim_t *s = l->s;
    if (!run)
        return;
    plant_tx_t tx;
    if (lost) {
        plant_missing_frame(&s->plant, &tx, &s->truth);
        l->slot++;
    } else {
        plant_rx_t rx;
        sim_copy_out(&rx, &s->out);
        plant_step(&s->plant, &rx, &tx, &s->truth);
        l->slot = s->out.cycle;
    }
    assert_true(l->nq < ANSWERS);
    answer_t *a = &l->q[l->nq++];
    sim_copy_in(&a->in, &tx);
    a->slot = l->slot;
    a->due = s->out.cycle + 1 + delay;
    a->truth_ram = s->truth.ram_height_m;
}

/* One master cycle: the answers delivered by now (the newest one is taken), the core's cycle,
 * and the check of its comparison when the answer was fresh. */
static void master_cycle(link_t *l)
{
    sim_t *s = l->s;
    uint64_t m = s->rt.cycle;
    int k = 0;
    for (int i = 0; i < l->nq; i++) {
        if (l->q[i].due <= m) {
            l->in = l->q[i].in;
            l->in_slot = l->q[i].slot;
            l->in_truth = l->q[i].truth_ram;
            l->have_in = 1;
        } else {
            l->q[k++] = l->q[i];
        }
    }
    l->nq = k;
    uint32_t alarms_before = s->rt.alarms;
    rt_cycle(&s->rt, l->have_in ? &l->in : NULL, &s->out);
    l->sent_th[m % SENT_RING] = s->rt.hist[m % RT_HIST].end.th;
    sim_drain(s);
    const rt_record_t *r = &s->last;
    if (r->fresh && r->axis_state == PLC_SYNCHRONIZED_MOTION && m >= l->in_slot &&
        m - l->in_slot < SENT_RING) {
        /* The command the core compared the actual with is the one of the sampled cycle, to
         * the last bit (it is a copy of what that cycle sent). */
        double want = l->sent_th[l->in_slot % SENT_RING];
        if (fabs(r->crank_angle_cmd_rad - want) > 1e-12)
            fail_msg("cycle %llu: answer echoing %llu sampled at slot %llu: compared with the "
                     "command %.9f rad, the sampled cycle sent %.9f rad (%.3f mm of ram off)",
                     (unsigned long long)m, (unsigned long long)l->in.cycle_echo,
                     (unsigned long long)l->in_slot, r->crank_angle_cmd_rad, want,
                     1e3 * fabs(r->following_error_m));
        l->checked++;
        int ahead = (int)(l->in_slot - l->in.cycle_echo);
        if (ahead > l->max_ahead)
            l->max_ahead = ahead;
        if (fabs(r->following_error_m) > l->fe_max_m)
            l->fe_max_m = fabs(r->following_error_m);
    }
    uint32_t fe_bit = 1u << SUP_FE_RAM;
    if ((s->rt.alarms & fe_bit) && !(alarms_before & fe_bit)) {
        /* A trip is a real deviation when the plant's true ram height at the sample is off the
         * command of that sample's cycle by more than the window. */
        double dev = fabs(r->ram_height_cmd_m - l->in_truth);
        if (dev > s->rt.sup.lim.fe_ram_m)
            l->trips_true++;
        else
            l->trips_false++;
    }
}

static sim_t *stroking(unsigned feedback_age)
{
    sim_t *s = calloc(1, sizeof *s);
    assert_non_null(s);
    /* The ideal plant (the runtime's own model): what is tested is the link and the comparison;
     * the realistic drive's voltage-limited torque makes its catch-up after 6-10 extrapolated
     * cycles a real torque saturation (the drive's internal limit), which is not the point. */
    sim_init_plant(s, &cfg, -M_PI, 0, 1, NULL);
    rt_set_feedback_age(&s->rt, feedback_age, 0);
    /* The watchdog press-cell gives a realtime runtime on a kernel without PREEMPT_RT. */
    s->rt.sup.lim.watchdog_cycles = 50;
    s->plant.cfg.drive.pd_loss_cycles = 60; /* and the drive's process-data-loss limit */
    rt_post_profile(&s->rt, sim_profile(&cfg, "soft-motion.json"));
    sim_power_and_home(s);
    assert_int_equal(sim_cmd(s, PLC_CMD_START, 0, 1), PLC_ACCEPTED);
    /* Into the stroke, where the ram moves fast (one cycle of motion > the 0.5 mm window). */
    int n = 0;
    while (n < 5000 &&
           !(s->last.axis_state == PLC_SYNCHRONIZED_MOTION && fabs(s->last.ram_speed_m_s) > 0.3)) {
        sim_step(s);
        n++;
    }
    assert_true(fabs(s->last.ram_speed_m_s) > 0.3);
    return s;
}

static void link_init(link_t *l, sim_t *s)
{
    memset(l, 0, sizeof *l);
    l->s = s;
    l->in = s->in;
    l->have_in = 1;
    l->slot = s->in.cycle_echo;
    l->in_slot = l->slot;
    l->in_truth = s->truth.ram_height_m;
    /* What the cycles before sent (sim_step ran them): the core's history holds them. */
    for (uint64_t c = s->rt.cycle - RT_HIST + 1; c < s->rt.cycle; c++)
        l->sent_th[c % SENT_RING] = s->rt.hist[c % RT_HIST].end.th;
}

/* Frame c runs and its answer is late; the next n frames are lost (the drive extrapolates n
 * cycles, answering the echo of c each time) and the answer after the n-th is delivered with
 * them: the master takes an answer echoing c whose values were sampled n cycles later. Done
 * twice in a row, so that the second answer's echo advanced as many cycles as the drive's clock
 * did, while it is n cycles ahead all the same. */
static void ahead_burst(link_t *l, int n)
{
    for (int rep = 0; rep < 2; rep++) {
        master_cycle(l);
        drive_cycle(l, 0, 1, (unsigned)n + 1); /* frame c: answered, late */
        for (int j = 1; j <= n; j++) {
            master_cycle(l);
            drive_cycle(l, 1, 1, (unsigned)(n - j)); /* lost: extrapolated, delivered by c+n+1 */
        }
    }
}

/* The drive's clock stops for n periods and then runs the newest frame: its setpoint jumps n+1
 * cycles, and the values it samples belong to that frame's cycle (the echo). */
static void behind_burst(link_t *l, int n)
{
    for (int j = 0; j < n; j++) {
        master_cycle(l);
        drive_cycle(l, 0, 0, 0);
    }
    master_cycle(l);
    drive_cycle(l, 0, 1, 0);
}

static void steady(link_t *l, int cycles)
{
    for (int i = 0; i < cycles; i++) {
        master_cycle(l);
        drive_cycle(l, 0, 1, 0);
    }
}

static void test_ahead_1_to_10_cycles_compared_with_the_sampled_cycle(void **state)
{
    (void)state;
    for (int n = 1; n <= 10; n++) {
        /* The answers here are up to 2n+1 cycles old when taken: accepted as fresh. */
        sim_t *s = stroking((unsigned)(2 * n + 2));
        link_t *l = calloc(1, sizeof *l);
        assert_non_null(l);
        link_init(l, s);
        steady(l, 5);
        ahead_burst(l, n);
        steady(l, 200);
        print_message("ahead %2d: %d answers checked, largest ahead seen %d, |fe| max %.1f um, "
                      "trips %d\n",
                      n, l->checked, l->max_ahead, 1e6 * l->fe_max_m,
                      l->trips_true + l->trips_false);
        for (int i = 0; i < s->n_events; i++)
            if (s->events[i].kind == RT_EV_ALARM)
                print_message("  alarm %d at cycle %llu: value %g limit %g\n",
                              (int)s->events[i].alarm, (unsigned long long)s->events[i].cycle,
                              s->events[i].value, s->events[i].limit);
        assert_int_equal(l->max_ahead, n);
        /* On the path: the extrapolation's own error over n cycles is the setpoint's second
         * difference times n^2/2, well inside the 0.5 mm window for n <= 10. */
        assert_int_equal(l->trips_false + l->trips_true, 0);
        assert_int_equal(s->last.alarms, 0);
        assert_int_equal(s->last.axis_state, PLC_SYNCHRONIZED_MOTION);
        free(l);
        sim_fini(s);
        free(s);
    }
}

static void test_behind_1_to_10_cycles_compared_with_the_echo(void **state)
{
    (void)state;
    for (int n = 1; n <= 10; n++) {
        sim_t *s = stroking(2);
        link_t *l = calloc(1, sizeof *l);
        assert_non_null(l);
        link_init(l, s);
        steady(l, 5);
        behind_burst(l, n);
        steady(l, 200);
        /* A setpoint that jumps n+1 cycles leaves the ram really behind (0.6 mm per cycle at
         * full speed): the trips this causes are deviations the plant's truth confirms. */
        print_message("behind %2d: %d answers checked, trips confirmed %d, unconfirmed %d\n", n,
                      l->checked, l->trips_true, l->trips_false);
        assert_true(l->checked > 0);
        assert_int_equal(l->trips_false, 0);
        free(l);
        sim_fini(s);
        free(s);
    }
}

/* A realtime link as it behaves on this VM, over two strokes: 5 % of frames lost (extrapolated),
 * answers delivered 0-1 cycles late (the newest one delivered is taken), the realtime feedback
 * age (2). No trip, and every fresh answer compared with the command of its sampled cycle. */
static void test_jittery_link_never_trips_and_compares_every_answer_aligned(void **state)
{
    (void)state;
    sim_t *s = stroking(2);
    link_t *l = calloc(1, sizeof *l);
    assert_non_null(l);
    link_init(l, s);
    uint32_t rng = 12345u;
    for (int i = 0; i < 2200; i++) {
        rng = rng * 1664525u + 1013904223u;
        int lost = (rng >> 8) % 100 < 5;
        unsigned delay = (rng >> 16) % 2;
        master_cycle(l);
        drive_cycle(l, lost, 1, delay);
    }
    print_message("jittery: %d answers checked, largest ahead %d, |fe| max %.1f um, trips %d\n",
                  l->checked, l->max_ahead, 1e6 * l->fe_max_m, l->trips_true + l->trips_false);
    assert_true(l->checked > 500);
    assert_true(l->max_ahead >= 1);
    assert_int_equal(l->trips_true + l->trips_false, 0);
    assert_int_equal(s->last.alarms, 0);
    free(l);
    sim_fini(s);
    free(s);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_ahead_1_to_10_cycles_compared_with_the_sampled_cycle),
        cmocka_unit_test(test_behind_1_to_10_cycles_compared_with_the_echo),
        cmocka_unit_test(test_jittery_link_never_trips_and_compares_every_answer_aligned),
    };
    return cmocka_run_group_tests(tests, setup, NULL);
}
