/* The runtime's core (rt.h) against the plant library (plant.h) in one process, cycle by cycle,
 * exactly as press-runtime and press-plant run in lockstep: rt_cycle() writes the outputs of
 * cycle k, plant_step() simulates [k T, (k+1) T] and answers, the answer is the next cycle's
 * input. Shared by the runtime and supervision tests. */
#ifndef TEST_RUNTIME_SIM_H
#define TEST_RUNTIME_SIM_H

#include <stdlib.h>
#include <string.h>

#include "plant/plant.h"
#include "press/cfg.h"
#include "press/profile.h"
#include "runtime/rt.h"

typedef void (*sim_record_fn)(void *ctx, const rt_record_t *r, const plant_truth_t *truth);

typedef struct sim {
    cfg_press_t cfg;
    plant_config_t pc;
    plant_t plant;
    rt_t rt;
    rt_drive_in_t in;
    int have_in;
    int drop; /* > 0: this many exchanges are lost (no plant step, no answer) */
    plant_truth_t truth;
    rt_record_t last;
    rt_drive_out_t out;
    sim_record_fn on_record;
    void *ctx;
    rt_event_t events[256];
    int n_events;
} sim_t;

static inline void sim_load_cfg(cfg_press_t *cfg)
{
    diag_t d;
    diag_init(&d);
    int n = cfg_load(cfg_default_path(), cfg, &d);
    diag_fini(&d);
    assert_int_equal(n, 0);
}

/* The plant at crank angle th0 (rad, 0 at BDC); encoder_offset moves the drive's count origin.
 * ideal: plant_config_ideal() (the runtime's own model; the runtime's [control] compliance_ff off),
 * else the config's realistic plant.
 * blank: a profile file in profiles/ whose force table the plant presses (press-cell gives the
 * plant the profile the same way), NULL for no workpiece. */
static inline void sim_init_plant(sim_t *s, const cfg_press_t *cfg, double th0, int32_t enc_offset,
                                  int ideal, const char *blank)
{
    memset(s, 0, sizeof *s);
    s->cfg = *cfg;
    assert_int_equal(plant_config_from_cfg(&s->pc, &s->cfg), PLANT_OK);
    if (ideal) {
        plant_config_ideal(&s->pc);
        /* The runtime is told the press is rigid: no wind-up or stretch to add (comp.h). */
        s->cfg.control.compliance_ff = 0;
        s->cfg.control.feedback = CFG_FEEDBACK_MOTOR;
        s->cfg.control.bdc_comp = 0;
    }
    if (blank != NULL) {
        char path[512];
        const char *src = getenv("PRESS_SOURCE_DIR");
        snprintf(path, sizeof path, "%s/profiles/%s", src ? src : PRESS_SOURCE_DIR, blank);
        prof_profile_t prof;
        diag_t d;
        diag_init(&d);
        assert_int_equal(prof_load(path, cfg, &prof, &d), 0);
        diag_fini(&d);
        assert_int_equal(plant_config_set_force(&s->pc, prof.n_force, prof.force_h_m, prof.force_N),
                         PLANT_OK);
        s->pc.workpiece_stiffness_N_m = prof.force_unloading_N_m;
        prof_fini(&prof);
    }
    s->pc.initial_crank_angle_rad = th0;
    s->pc.encoder_offset_counts = enc_offset;
    assert_int_equal(plant_init(&s->plant, &s->pc), PLANT_OK);
    assert_int_equal(rt_init(&s->rt, &s->cfg, 0.0), RT_OK);
}

/* The realistic plant without a workpiece. */
static inline void sim_init_at(sim_t *s, const cfg_press_t *cfg, double th0, int32_t enc_offset)
{
    sim_init_plant(s, cfg, th0, enc_offset, 0, NULL);
}

/* Restarts the plant with s->pc as changed since sim_init_at (its faults, say). */
static inline void sim_replant(sim_t *s)
{
    plant_fini(&s->plant);
    assert_int_equal(plant_init(&s->plant, &s->pc), PLANT_OK);
}

static inline void sim_fini(sim_t *s)
{
    rt_profile_t *p;
    while ((p = rt_pop_retired(&s->rt)) != NULL)
        rt_profile_free(p);
    rt_fini(&s->rt);
    plant_fini(&s->plant);
}

static inline void sim_copy_in(rt_drive_in_t *in, const plant_tx_t *tx)
{
    in->cycle_echo = tx->cycle_echo;
    in->statusword = tx->statusword;
    in->modes_display = tx->modes_display;
    in->error_code = tx->error_code;
    in->position_actual = tx->position_actual;
    in->velocity_actual = tx->velocity_actual;
    in->torque_actual = tx->torque_actual;
    in->following_error_actual = tx->following_error_actual;
    in->ram_encoder_nm = tx->ram_encoder_nm;
    in->drive_time_ns = tx->drive_time_ns;
    in->frames_missed = tx->frames_missed;
    in->tonnage_N = tx->tonnage_N;
    in->tonnage_status = tx->tonnage_status;
}

static inline void sim_copy_out(plant_rx_t *rx, const rt_drive_out_t *o)
{
    rx->cycle = o->cycle;
    rx->controlword = o->controlword;
    rx->modes_of_operation = o->modes_of_operation;
    rx->target_position = o->target_position;
    rx->target_velocity = o->target_velocity;
    rx->target_torque = o->target_torque;
    rx->velocity_offset = o->velocity_offset;
    rx->torque_offset = o->torque_offset;
}

/* Drains the rings: records to the callback (the last one kept), events kept (256 newest),
 * retired profiles freed. Not needed by the cycle; the test thread plays the non-RT thread. */
static inline void sim_drain(sim_t *s)
{
    rt_record_t r;
    while (rt_pop_record(&s->rt, &r) == 0) {
        if (s->on_record)
            s->on_record(s->ctx, &r, &s->truth);
        s->last = r;
    }
    rt_event_t e;
    while (rt_pop_event(&s->rt, &e) == 0) {
        if (s->n_events == 256) {
            memmove(s->events, s->events + 1, 255 * sizeof e);
            s->n_events--;
        }
        s->events[s->n_events++] = e;
    }
}

/* One cycle: the plant's truth passed to the callback is the state at t = k T, the instant the
 * record describes. */
static inline void sim_step(sim_t *s)
{
    rt_cycle(&s->rt, s->have_in ? &s->in : NULL, &s->out);
    sim_drain(s);
    if (s->drop > 0) {
        s->drop--;
        plant_missing_frame(&s->plant, NULL, &s->truth);
        return;
    }
    plant_rx_t rx;
    plant_tx_t tx;
    sim_copy_out(&rx, &s->out);
    plant_step(&s->plant, &rx, &tx, &s->truth);
    sim_copy_in(&s->in, &tx);
    s->have_in = 1;
}

static inline void sim_run(sim_t *s, int cycles)
{
    for (int i = 0; i < cycles; i++)
        sim_step(s);
}

/* Posts a command and runs until its result comes back; returns the reason. */
static inline plc_reason_t sim_cmd(sim_t *s, plc_cmd_t c, uint32_t count, int continuous)
{
    static uint32_t seq;
    rt_command_t cmd;
    memset(&cmd, 0, sizeof cmd);
    cmd.cmd = c;
    cmd.count = count;
    cmd.continuous = continuous;
    cmd.seq = ++seq;
    strcpy(cmd.client_id, "test");
    assert_int_equal(rt_post_command(&s->rt, &cmd), 0);
    for (int i = 0; i < 10; i++) {
        sim_step(s);
        for (int k = s->n_events - 1; k >= 0; k--)
            if (s->events[k].kind == RT_EV_COMMAND && s->events[k].command.seq == cmd.seq)
                return s->events[k].reason;
    }
    fail_msg("no result for command %d", (int)c);
    return PLC_R_BAD_ARGUMENT;
}

/* Runs until the axis is in `st` (record of the cycle), at most max cycles. Returns the cycles. */
static inline int sim_until_state(sim_t *s, plc_state_t st, int max)
{
    for (int i = 0; i < max; i++) {
        sim_step(s);
        if (s->last.axis_state == st)
            return i + 1;
    }
    return -1;
}

static inline rt_profile_t *sim_profile(const cfg_press_t *cfg, const char *file)
{
    char path[512];
    const char *src = getenv("PRESS_SOURCE_DIR");
    snprintf(path, sizeof path, "%s/profiles/%s", src ? src : PRESS_SOURCE_DIR, file);
    FILE *f = fopen(path, "rb");
    assert_non_null(f);
    static char text[PROF_MAX_FILE_BYTES];
    size_t n = fread(text, 1, sizeof text, f);
    fclose(f);
    cam_table_t cam;
    prof_figures_t fig;
    diag_t d;
    diag_init(&d);
    int np = prof_build(text, n, path, cfg, &cam, &fig, &d);
    if (np != 0) {
        char buf[2048];
        diag_join(&d, buf, sizeof buf);
        print_error("%s\n", buf);
    }
    diag_fini(&d);
    assert_int_equal(np, 0);
    rt_profile_t *p = rt_profile_new(&cam);
    assert_non_null(p);
    return p;
}

/* Powers on and homes; asserts both worked. */
static inline void sim_power_and_home(sim_t *s)
{
    assert_int_equal(sim_cmd(s, PLC_CMD_POWER_ON, 0, 0), PLC_ACCEPTED);
    assert_true(sim_until_state(s, PLC_STANDSTILL, 200) > 0);
    assert_int_equal(sim_cmd(s, PLC_CMD_HOME, 0, 0), PLC_ACCEPTED);
    int n = sim_until_state(s, PLC_STANDSTILL, 20000);
    if (n < 0)
        print_error("homing: state %s alarms 0x%x drive %s th %.4f\n",
                    plc_state_name(s->last.axis_state), (unsigned)s->last.alarms,
                    cia402_state_name(s->last.drive_state), s->truth.crank_angle_rad);
    assert_true(n > 0);
    assert_true(s->last.homed);
}

#endif
