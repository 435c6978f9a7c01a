/* diepro: the die protection's envelope learned from known strokes (mean and standard deviation
 * per height bin over the learning strokes, the minimum band), armed after learn_strokes good
 * strokes and not before, a stroke cut short not learned, a trip naming force, band and height,
 * nothing watched above height_max_m or where no stroke measured, reset forgets. */
#include "press_test.h"

#include <string.h>

#include "runtime/diepro.h"
#include "test_runtime_sim.h"

/* 4 strokes, 10 kN/mm below 40 mm, in bins of 0.25 mm (0.05 m / 200). */
static const cfg_diepro_t dcfg = {
    .enabled = 1,
    .learn_strokes = 4,
    .k_sigma = 4,
    .min_band_N = 1000,
    .min_band_ratio = 0.0,
    .height_max_m = 0.05,
};

/* The known stroke: F(h) = scale x 10 kN/mm x (40 mm - h) below 40 mm, sampled every 0.05 mm
 * from 49.975 mm down (5 samples per bin). */
static double known_force(double h, double scale)
{
    return h < 0.04 ? scale * 1e7 * (0.04 - h) : 0.0;
}

static int run_stroke(diepro_t *d, double scale, sup_trip_t *first)
{
    int trips = 0;
    diepro_stroke_begin(d);
    for (int i = 0; i < 1000; i++) {
        double h = 0.049975 - 5e-5 * i;
        sup_trip_t t;
        if (diepro_sample(d, h, known_force(h, scale), &t) && trips++ == 0 && first != NULL)
            *first = t;
    }
    return trips;
}

/* Strokes scaled 0.97, 0.99, 1.01, 1.03: per bin the mean is the 1.00 curve's bin mean, the
 * sample standard deviation sqrt((0.03^2 + 0.01^2) x 2 / 3) = 0.02582 of it. */
static void test_diepro_learns_mean_and_sigma_of_known_strokes(void **state)
{
    (void)state;
    diepro_t d;
    diepro_init(&d, &dcfg);
    const double scale[4] = {0.97, 0.99, 1.01, 1.03};
    for (int k = 0; k < 4; k++) {
        assert_false(d.armed);
        assert_int_equal(run_stroke(&d, scale[k], NULL), 0);
        diepro_stroke_end(&d, 1);
    }
    assert_true(d.armed);
    assert_int_equal(d.learned, 4);
    /* At 20 mm (between bin centres 19.875 and 20.125 mm, both of 5 samples whose mean is the
     * curve at the bin centre): mean 200 kN, sigma 0.02582 x 200 kN = 5.164 kN, band +- 4 sigma
     * = 20.66 kN. Tolerance 1 N: floating-point sums only. */
    double lo, hi, m;
    assert_true(diepro_band(&d, 0.020, &lo, &hi, &m));
    double sig = sqrt((0.03 * 0.03 + 0.01 * 0.01) * 2.0 / 3.0) * 200e3;
    assert_near(m, 200e3, 1.0);
    assert_near(hi - m, 4.0 * sig, 1.0);
    assert_near(m - lo, 4.0 * sig, 1.0);
    /* Above the workpiece the force is 0 in every stroke: sigma 0, the minimum band (1 kN). */
    assert_true(diepro_band(&d, 0.045, &lo, &hi, &m));
    assert_near(m, 0.0, 1e-9);
    assert_near(hi, 1000.0, 1e-9);
    /* Above height_max_m nothing was learned. */
    assert_false(diepro_band(&d, 0.06, &lo, &hi, &m));
}

static void test_diepro_trips_on_a_double_blank_not_on_scatter(void **state)
{
    (void)state;
    diepro_t d;
    diepro_init(&d, &dcfg);
    const double scale[4] = {0.97, 0.99, 1.01, 1.03};
    for (int k = 0; k < 4; k++) {
        run_stroke(&d, scale[k], NULL);
        diepro_stroke_end(&d, 1);
    }
    /* Within the learned scatter (+-3 %, inside 4 sigma = +-10.3 %): no trip. */
    assert_int_equal(run_stroke(&d, 1.05, NULL), 0);
    diepro_stroke_end(&d, 1);
    assert_int_equal(run_stroke(&d, 0.95, NULL), 0);
    diepro_stroke_end(&d, 1);
    /* A double blank: the first sample outside the band is a trip. Twice 10 kN/mm leaves the
     * mean + 1 kN (the minimum band) once 10 kN/mm x depth exceeds 1 kN plus the bin's
     * interpolation error: measured at 39.875 mm (2.5 kN against the band 0.25 .. 2.25 kN);
     * the bound allows one more bin of 0.25 mm. */
    sup_trip_t t;
    assert_true(run_stroke(&d, 2.0, &t) > 0);
    assert_int_equal(t.alarm, SUP_DIE_PROTECTION);
    assert_true(t.height_m < 0.04 && t.height_m > 0.0396);
    assert_true(t.value > t.limit && t.limit > t.limit_lo);
    char msg[256];
    sup_format_band(msg, sizeof msg, t.alarm, t.value, t.limit_lo, t.limit, t.height_m);
    assert_non_null(strstr(msg, "die protection"));
    char want[128];
    snprintf(want, sizeof want, "%.1f kN outside the band %.1f .. %.1f kN at ram height %.3f mm",
             t.value * 1e-3, t.limit_lo * 1e-3, t.limit * 1e-3, t.height_m * 1e3);
    assert_non_null(strstr(msg, want));
    /* A missing blank: below the band where the learned force is above the minimum band. */
    assert_true(run_stroke(&d, 0.0, &t) > 0);
    assert_true(t.value < t.limit_lo);
}

static void test_diepro_learns_good_strokes_only_and_resets(void **state)
{
    (void)state;
    diepro_t d;
    diepro_init(&d, &dcfg);
    /* A stroke cut short (ErrorStop: no stroke end, the next stroke begins) is not learned;
     * neither is one that ends bad. */
    run_stroke(&d, 5.0, NULL);
    run_stroke(&d, 1.0, NULL); /* begins again: the 5x samples are gone */
    diepro_stroke_end(&d, 1);
    run_stroke(&d, 5.0, NULL);
    diepro_stroke_end(&d, 0);
    assert_int_equal(d.learned, 1);
    for (int k = 0; k < 3; k++) {
        run_stroke(&d, 1.0, NULL);
        diepro_stroke_end(&d, 1);
    }
    assert_true(d.armed);
    double lo, hi, m;
    assert_true(diepro_band(&d, 0.020, &lo, &hi, &m));
    assert_near(m, 200e3, 1.0); /* the 5x strokes are not in it */
    diepro_reset(&d);
    assert_false(d.armed);
    assert_false(diepro_band(&d, 0.020, &lo, &hi, &m));
    /* Disabled: nothing is gathered, nothing trips. */
    cfg_diepro_t off = dcfg;
    off.enabled = 0;
    diepro_init(&d, &off);
    for (int k = 0; k < 4; k++) {
        run_stroke(&d, 1.0, NULL);
        diepro_stroke_end(&d, 1);
    }
    assert_int_equal(run_stroke(&d, 2.0, NULL), 0);
}

typedef struct db_watch {
    sim_t *s;
    int crossed;
    uint64_t cross_cycle;
    unsigned long cross_stroke;
    int trip_state_ok;
    uint16_t cw_at_cross;
} db_watch_t;

/* The first record whose force (the one die protection takes: the frame strain gauges) is
 * outside the armed envelope. */
static void on_band(void *ctx, const rt_record_t *r, const plant_truth_t *t)
{
    (void)t;
    db_watch_t *w = ctx;
    double lo, hi;
    if (w->crossed || r->force_sensed_N == 0.0 || !(r->ram_speed_m_s < 0.0) ||
        !(r->ram_height_act_m < w->s->cfg.diepro.height_max_m) ||
        !diepro_band(&w->s->rt.diepro, r->ram_height_act_m, &lo, &hi, NULL) ||
        (r->force_sensed_N >= lo && r->force_sensed_N <= hi))
        return;
    w->crossed = 1;
    w->cross_cycle = r->cycle;
    w->cross_stroke = r->stroke_count + 1;
    w->trip_state_ok = r->axis_state == PLC_ERROR_STOP && (r->alarms & (1u << SUP_DIE_PROTECTION));
    w->cw_at_cross = w->s->out.controlword;
}

/* The cycle against the plant: learned from strokes 1-2, a double blank in stroke 3 is ErrorStop
 * with a quick stop in the cycle whose force leaves the band, the alarm naming it. */
static void test_diepro_double_blank_stops_in_the_crossing_cycle(void **state)
{
    (void)state;
    cfg_press_t c;
    sim_load_cfg(&c);
    c.diepro.learn_strokes = 2;
    sim_t *s = calloc(1, sizeof *s);
    sim_init_plant(s, &c, -M_PI, 0, 0, "soft-motion.json");
    s->pc.faults.double_blank_at_stroke = 3;
    sim_replant(s);
    rt_post_profile(&s->rt, sim_profile(&c, "soft-motion.json"));
    sim_power_and_home(s);
    db_watch_t w = {.s = s};
    s->on_record = on_band;
    s->ctx = &w;
    assert_int_equal(sim_cmd(s, PLC_CMD_START, 5, 0), PLC_ACCEPTED);
    assert_true(sim_until_state(s, PLC_ERROR_STOP, 12000) > 0);
    assert_true(s->rt.diepro.armed);
    assert_int_equal(s->last.stroke_count, 2);
    assert_true(w.crossed);
    assert_int_equal(w.cross_stroke, 3);
    assert_true(w.trip_state_ok);
    assert_int_equal(w.cw_at_cross, CIA402_CW_QUICK_STOP);
    const rt_event_t *e = NULL;
    for (int i = 0; i < s->n_events; i++)
        if (s->events[i].kind == RT_EV_ALARM && s->events[i].alarm == SUP_DIE_PROTECTION)
            e = &s->events[i];
    assert_non_null(e);
    assert_int_equal(e->cycle, w.cross_cycle);
    assert_true(e->value > e->limit && e->limit > e->limit_lo);
    char msg[256];
    sup_format_band(msg, sizeof msg, e->alarm, e->value, e->limit_lo, e->limit, e->height_m);
    print_message("double blank in stroke 3, cycle %llu: %s\n", (unsigned long long)e->cycle, msg);
    /* Only the die protection tripped (the force was still far below the capacity). */
    assert_int_equal(s->last.alarms, 1u << SUP_DIE_PROTECTION);
    sim_fini(s);
    free(s);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_diepro_learns_mean_and_sigma_of_known_strokes),
        cmocka_unit_test(test_diepro_trips_on_a_double_blank_not_on_scatter),
        cmocka_unit_test(test_diepro_learns_good_strokes_only_and_resets),
        cmocka_unit_test(test_diepro_double_blank_stops_in_the_crossing_cycle),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
