/* press-plant: the simulated drive, motor, reducer, mechanism and workpiece (plantsim) as its own
 * process on DDS. A thin shell: it loads the config, opens the process-data topics, and runs one
 * plantsim cycle per DriveOutputs sample (lockstep) or per tick of its own 1 kHz clock
 * (realtime), with link-level fault injection (drop, delay, freeze) that the library does not
 * model because it happens on the bus, not in the drive.
 *
 *   press-plant [--config FILE] [--press ID] [--domain N] [--mode lockstep|realtime]
 *               [--profile FILE] [--drop-pct P] [--delay-pct P --delay-cycles N]
 *               [--freeze-after N] [--fault-at-cycle N [--fault-code X]]
 *               [--encoder-noise-counts N] [--ram-noise-nm N] [--mismatch-pct P]
 *               [--force-scale K] [--no-blank] [--scatter-pct P] [--seed N]
 *               [--double-blank-at-stroke N] [--tonnage-gain-error-pct P]
 *               [--tonnage-noise-N N] [--no-tonnage]
 *               [--initial-angle RAD] [--encoder-offset COUNTS] [--max-cycles N] [--quiet]
 *               [--dds-config FILE] [--security DIR/ROLE]
 *               [--wait listener|waitset] [--cpu N] [--ideal] [--without WHAT]...
 *               [--workpiece NAME|FILE]
 *
 * The plant is the realistic one of the config (plant.h, Physics: compliance, backlash, frame
 * stretch, friction, drive delay and voltage limit, quantised feedback, ram scale); --ideal turns
 * all of it off (the runtime's own model), --without one part. The blank is what --profile
 * declares (its force table), or --workpiece; none without either.
 *
 * Lockstep answers inside the DriveOutputs reader's data-available listener by default (on
 * Cyclone's receive thread), which saves one thread wake-up per exchange against --wait waitset
 * (measured 13-16x instead of 10-12x real time on the 2-vCPU test machine, press-runtime waiting
 * on a waitset). Everything the exchange touches then runs on that one thread; the main thread only
 * waits for a signal.
 *
 * --cpu N puts every thread on CPU N (pinned before the participant, whose threads inherit it):
 * with press-runtime --cpu N in lockstep the exchange then stays on one CPU (press-cell).
 *
 * Run-time fault injection: the PlantControl topic (press.idl). SIGINT/SIGTERM exit cleanly. */
#include <math.h>
#include <pthread.h>
#include <sched.h>
#include <signal.h>
#include <stdatomic.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/mman.h>
#include <time.h>

#include "plant/plant.h"
#include "press_dds.h"
#include "press/opt.h"
#include "press/profile.h"

#define DELAY_RING 64 /* answers held back at most (delay_cycles is capped to this) */

typedef struct opts {
    const char *config, *press, *profile, *mode, *wait;
    int domain, quiet, no_blank;
    unsigned without;      /* non-idealities turned off (plant_real_bit_t); --ideal: all */
    const char *workpiece; /* --workpiece NAME|FILE */
    int cpu;               /* -1: where the kernel puts it */
    double drop_pct, delay_pct, encoder_noise, ram_noise, mismatch_pct, force_scale, scatter_pct;
    double pd_loss_cycles; /* 0: the config's [drive] pd_loss_cycles */
    double initial_angle;
    int have_initial_angle;
    long long encoder_offset;
    unsigned long delay_cycles;
    unsigned long long freeze_after, fault_at_cycle, max_cycles, seed;
    unsigned fault_code;
    unsigned long double_blank_at_stroke;
    double tonnage_gain_pct, tonnage_noise_N; /* NAN: the plant's defaults */
    int no_tonnage;
} opts_t;

/* Link-level injection state of the shell (drop, delay, freeze). */
typedef struct link {
    double drop_pct, delay_pct;
    unsigned long delay_cycles;
    int freeze;
    uint64_t rng;
    struct {
        press_DriveInputs di;
        unsigned long due;
    } ring[DELAY_RING];
    int n_ring;
    unsigned long ticks; /* frames handled (lockstep) or clock ticks (realtime) */
    unsigned long dropped, delayed;
} link_t;

static volatile sig_atomic_t g_stop; /* the only global: set by the signal handler */

static void on_signal(int sig)
{
    (void)sig;
    g_stop = 1;
}

enum {
    O_HELP,
    O_CONFIG,
    O_PRESS,
    O_DOMAIN,
    O_MODE,
    O_PROFILE,
    O_DROP_PCT,
    O_DELAY_PCT,
    O_DELAY_CYCLES,
    O_FREEZE_AFTER,
    O_FAULT_AT_CYCLE,
    O_FAULT_CODE,
    O_ENCODER_NOISE_COUNTS,
    O_RAM_NOISE_NM,
    O_MISMATCH_PCT,
    O_FORCE_SCALE,
    O_NO_BLANK,
    O_SCATTER_PCT,
    O_SEED,
    O_DOUBLE_BLANK_AT_STROKE,
    O_TONNAGE_GAIN_ERROR_PCT,
    O_TONNAGE_NOISE_N,
    O_NO_TONNAGE,
    O_PD_LOSS_CYCLES,
    O_INITIAL_ANGLE,
    O_ENCODER_OFFSET,
    O_MAX_CYCLES,
    O_QUIET,
    O_WAIT,
    O_CPU,
    O_IDEAL,
    O_WITHOUT,
    O_WORKPIECE,
    O_DDS_CONFIG,
    O_SECURITY,
};

/* Every option and its --help entry; the ranges are in parse(). */
static const opt_t options[] = {
    OPT_HELP_ROW(O_HELP),
    {O_CONFIG, "config", OPT_ARG, 0, "FILE",
     "the press (default config/press-50t.ini, $PRESS_CONFIG)"},
    {O_PRESS, "press", OPT_ARG, 0, "ID", "press id of every topic (default press-1)"},
    {O_DOMAIN, "domain", OPT_ARG, 0, "N", "DDS domain, 0..230 (default $PRESS_DOMAIN or 0)"},
    {O_MODE, "mode", OPT_ARG, 0, "M",
     "lockstep (default: one cycle per DriveOutputs frame) or\nrealtime (its own 1 kHz clock)"},
    {O_PROFILE, "profile", OPT_ARG, 0, "FILE",
     "the blank is what this profile declares (its force table)"},
    {O_DROP_PCT, "drop-pct", OPT_ARG, 0, "P", "frames lost on the bus both ways, 0..100 %"},
    {O_DELAY_PCT, "delay-pct", OPT_ARG, 0, "P",
     "answers held back, 0..100 % (with --delay-cycles)"},
    {O_DELAY_CYCLES, "delay-cycles", OPT_ARG, 0, "N", "by N frames, 0..63"},
    {O_FREEZE_AFTER, "freeze-after", OPT_ARG, 0, "N",
     "no answer at all once the plant ran N cycles"},
    {O_FAULT_AT_CYCLE, "fault-at-cycle", OPT_ARG, 0, "N", "the drive faults in cycle N (0: never)"},
    {O_FAULT_CODE, "fault-code", OPT_ARG, 0, "X",
     "its error code, 0..0xFFFF, hex with 0x (default\n0xFF00, PLANT_ERR_INJECTED)"},
    {O_ENCODER_NOISE_COUNTS, "encoder-noise-counts", OPT_ARG, 0, "N",
     "uniform +- noise on the motor encoder"},
    {O_RAM_NOISE_NM, "ram-noise-nm", OPT_ARG, 0, "N", "uniform +- noise on the ram linear encoder"},
    {O_MISMATCH_PCT, "mismatch-pct", OPT_ARG, 0, "P",
     "true masses and inertias = config x (1 + P/100),\n-90..900"},
    {O_FORCE_SCALE, "force-scale", OPT_ARG, 0, "K", "workpiece force factor, 0..100 (default 1)"},
    {O_NO_BLANK, "no-blank", OPT_FLAG, 0, NULL, "no workpiece, no force"},
    {O_SCATTER_PCT, "scatter-pct", OPT_ARG, 0, "P",
     "per-blank material scatter, uniform +- P %, 0..100"},
    {O_SEED, "seed", OPT_ARG, 0, "N", "random seed of the noise and the link faults (default 1)"},
    {O_DOUBLE_BLANK_AT_STROKE, "double-blank-at-stroke", OPT_ARG, 0, "N",
     "the workpiece force doubles in stroke N (counted\n"
     "from the first blank the ram meets, 1 = the first)"},
    {O_TONNAGE_GAIN_ERROR_PCT, "tonnage-gain-error-pct", OPT_ARG, 0, "P",
     "the tonnage channel (frame strain gauges): gain\nerror, -50..50 % (default -1 %)"},
    {O_TONNAGE_NOISE_N, "tonnage-noise-N", OPT_ARG, 0, "N",
     "the tonnage channel's uniform noise (default +-1000 N)"},
    {O_NO_TONNAGE, "no-tonnage", OPT_FLAG, 0, NULL, "a press without the tonnage channel"},
    {O_PD_LOSS_CYCLES, "pd-loss-cycles", OPT_ARG, 0, "N", "override [drive] pd_loss_cycles"},
    {O_INITIAL_ANGLE, "initial-angle", OPT_ARG, 0, "RAD",
     "the crank angle at start (default -pi, TDC)"},
    {O_ENCODER_OFFSET, "encoder-offset", OPT_ARG, 0, "COUNTS",
     "the motor encoder's offset (default 0)"},
    {O_MAX_CYCLES, "max-cycles", OPT_ARG, 0, "N", "stop after N cycles"},
    {O_QUIET, "quiet", OPT_FLAG, 0, NULL, "fewer log lines"},
    {O_WAIT, "wait", OPT_ARG, 0, "W",
     "lockstep: answer inside Cyclone's data-available\n"
     "listener (default) or wake on a waitset"},
    {O_CPU, "cpu", OPT_ARG, 0, "N", "every thread of the process on CPU N"},
    {O_IDEAL, "ideal", OPT_FLAG, 0, NULL,
     "the ideal plant (the runtime's model): every\nnon-ideality of the config off"},
    {O_WITHOUT, "without", OPT_ARG, 0, "WHAT",
     "one non-ideality off (repeatable): one of\n" PLANT_REAL_NAMES},
    {O_WORKPIECE, "workpiece", OPT_ARG, 0, "NAME|FILE",
     "the blank to press: the config's named [workpiece]\n"
     "scenario, or a JSON file {\"heights_m\": [...],\n"
     "\"forces_N\": [...], \"unloading_stiffness_N_m\": K};\n"
     "default: what --profile declares, else none"},
    PDDS_OPT_ROWS(O_DDS_CONFIG, O_SECURITY),
    OPT_END_ROW,
};

static const opt_spec_t spec = {
    "press-plant",
    "[options]",
    "The simulated drive, motor, reducer, mechanism and workpiece on DDS, with link-level\n"
    "fault injection (drop, delay, freeze).",
    options,
    "exit codes: 0 ok, 1 start-up failed, 2 bad options",
    0};

static int parse(int argc, char **argv, opts_t *o)
{
    memset(o, 0, sizeof *o);
    o->press = "press-1";
    o->mode = "lockstep";
    o->wait = "listener";
    o->domain = -1;
    o->cpu = -1;
    o->force_scale = 1.0;
    o->seed = 1;
    o->tonnage_gain_pct = o->tonnage_noise_N = NAN;
    opt_parser_t p;
    if (opt_init(&p, &spec) != OPT_OK) {
        fprintf(stderr, "%s\n", p.err);
        return -1;
    }
    const char *v;
    for (int id; (id = opt_next(&p, argc, argv, &v)) != OPT_END;) {
        long long n = 0;
        opt_err_t e = OPT_OK;
        switch (id) {
        case O_HELP:
            opt_print_help(&spec, stdout);
            exit(0);
        case O_CONFIG:
            o->config = v;
            break;
        case O_PRESS:
            o->press = v;
            break;
        case O_PROFILE:
            o->profile = v;
            break;
        case O_MODE:
            o->mode = v;
            break;
        case O_WAIT:
            o->wait = v;
            break;
        case O_DOMAIN:
            e = opt_arg_integer(&p, v, 0, 230, &n), o->domain = (int)n;
            break;
        case O_CPU:
            e = opt_arg_integer(&p, v, 0, 1023, &n), o->cpu = (int)n;
            break;
        case O_DROP_PCT:
            e = opt_arg_number(&p, v, 0, 100, &o->drop_pct);
            break;
        case O_DELAY_PCT:
            e = opt_arg_number(&p, v, 0, 100, &o->delay_pct);
            break;
        case O_DELAY_CYCLES:
            e = opt_arg_integer(&p, v, 0, DELAY_RING - 1, &n), o->delay_cycles = (unsigned long)n;
            break;
        case O_FREEZE_AFTER:
            e = opt_arg_integer(&p, v, 0, 1000000000000000LL, &n);
            o->freeze_after = (unsigned long long)n;
            break;
        case O_FAULT_AT_CYCLE:
            e = opt_arg_integer(&p, v, 0, 1000000000000000LL, &n);
            o->fault_at_cycle = (unsigned long long)n;
            break;
        case O_FAULT_CODE:
            e = opt_arg_integer(&p, v, 0, 0xFFFF, &n), o->fault_code = (unsigned)n;
            break;
        case O_ENCODER_NOISE_COUNTS:
            e = opt_arg_number(&p, v, 0, 1e6, &o->encoder_noise);
            break;
        case O_RAM_NOISE_NM:
            e = opt_arg_number(&p, v, 0, 1e7, &o->ram_noise);
            break;
        case O_MISMATCH_PCT:
            e = opt_arg_number(&p, v, -90, 900, &o->mismatch_pct);
            break;
        case O_FORCE_SCALE:
            e = opt_arg_number(&p, v, 0, 100, &o->force_scale);
            break;
        case O_SCATTER_PCT:
            e = opt_arg_number(&p, v, 0, 100, &o->scatter_pct);
            break;
        case O_DOUBLE_BLANK_AT_STROKE:
            e = opt_arg_integer(&p, v, 1, 1000000000, &n);
            o->double_blank_at_stroke = (unsigned long)n;
            break;
        case O_TONNAGE_GAIN_ERROR_PCT:
            e = opt_arg_number(&p, v, -50, 50, &o->tonnage_gain_pct);
            break;
        case O_TONNAGE_NOISE_N:
            e = opt_arg_number(&p, v, 0, 1e6, &o->tonnage_noise_N);
            break;
        case O_NO_TONNAGE:
            o->no_tonnage = 1;
            break;
        case O_SEED:
            e = opt_arg_integer(&p, v, 0, 1000000000000000000LL, &n),
            o->seed = (unsigned long long)n;
            break;
        case O_INITIAL_ANGLE:
            e = opt_arg_number(&p, v, -1e6, 1e6, &o->initial_angle), o->have_initial_angle = 1;
            break;
        case O_ENCODER_OFFSET:
            e = opt_arg_integer(&p, v, INT32_MIN, INT32_MAX, &o->encoder_offset);
            break;
        case O_MAX_CYCLES:
            e = opt_arg_integer(&p, v, 0, 1000000000000000LL, &n);
            o->max_cycles = (unsigned long long)n;
            break;
        case O_PD_LOSS_CYCLES:
            e = opt_arg_number(&p, v, 1, 100000, &o->pd_loss_cycles);
            break;
        case O_WORKPIECE:
            o->workpiece = v;
            break;
        case O_WITHOUT: {
            unsigned b = plant_real_bit(v);
            if (b == 0) {
                fprintf(stderr, "press-plant: --without %s: expected one of %s\n", v,
                        PLANT_REAL_NAMES);
                return -1;
            }
            o->without |= b;
            break;
        }
        case O_IDEAL:
            o->without = PLANT_REAL_ALL;
            break;
        case O_NO_BLANK:
            o->no_blank = 1;
            break;
        case O_QUIET:
            o->quiet = 1;
            break;
        case O_DDS_CONFIG:
            if (pdds_set_config("press-plant", v) != 0)
                return -1;
            break;
        case O_SECURITY:
            if (pdds_set_security("press-plant", v) != 0)
                return -1;
            break;
        default: /* OPT_ERROR */
            e = p.e;
            break;
        }
        if (e != OPT_OK) {
            fprintf(stderr, "%s\n", p.err);
            return -1;
        }
    }
    if (strcmp(o->wait, "waitset") != 0 && strcmp(o->wait, "listener") != 0) {
        fprintf(stderr, "press-plant: --wait %s: expected waitset or listener\n", o->wait);
        return -1;
    }
    if (strcmp(o->mode, "lockstep") != 0 && strcmp(o->mode, "realtime") != 0) {
        fprintf(stderr, "press-plant: --mode %s: expected lockstep or realtime\n", o->mode);
        return -1;
    }
    return 0;
}

/* --workpiece: the config's named scenario, or a file with a force object. */
static int set_workpiece(const opts_t *o, const cfg_press_t *cfg, plant_config_t *pc)
{
    const cfg_workpiece_t *w = &cfg->workpiece;
    if (strcmp(o->workpiece, w->name) == 0) {
        if (plant_config_set_force(pc, w->n_points, w->height_m, w->force_N) != PLANT_OK)
            return -1;
        pc->workpiece_stiffness_N_m = PROF_UNLOADING_STIFFNESS_N_M;
        return 0;
    }
    prof_force_t f;
    diag_t d;
    diag_init(&d);
    int n = prof_load_force(o->workpiece, cfg, &f, &d);
    for (int i = 0; i < d.n_msgs; i++)
        fprintf(stderr, "press-plant: --workpiece %s\n", d.msgs[i]);
    diag_fini(&d);
    if (n != 0) {
        fprintf(stderr,
                "press-plant: --workpiece %s: neither the config's scenario '%s' nor a workpiece "
                "file\n",
                o->workpiece, w->name);
        return -1;
    }
    if (plant_config_set_force(pc, f.n, f.h_m, f.F_N) != PLANT_OK)
        return -1;
    pc->workpiece_stiffness_N_m = f.unloading_stiffness_N_m;
    return 0;
}

/* Loads the config (and the profile's force scenario) into a plant configuration. */
static int setup_plant(const opts_t *o, cfg_press_t *cfg, plant_config_t *pc)
{
    const char *path = o->config != NULL ? o->config : cfg_default_path();
    diag_t d;
    diag_init(&d);
    int n = cfg_load(path, cfg, &d);
    for (int i = 0; i < d.n_msgs; i++)
        fprintf(stderr, "press-plant: %s\n", d.msgs[i]);
    diag_fini(&d);
    if (n != 0)
        return -1;
    plant_err_t e = plant_config_from_cfg(pc, cfg);
    if (e != PLANT_OK) {
        fprintf(stderr, "press-plant: %s: %s\n", path, plant_strerror(e));
        return -1;
    }
    if (o->profile != NULL) {
        prof_profile_t prof;
        prof_init(&prof);
        diag_init(&d);
        n = prof_load(o->profile, cfg, &prof, &d);
        for (int i = 0; i < d.n_msgs; i++)
            fprintf(stderr, "press-plant: %s\n", d.msgs[i]);
        diag_fini(&d);
        if (n == 0 && prof.n_force > 0 &&
            plant_config_set_force(pc, prof.n_force, prof.force_h_m, prof.force_N) != PLANT_OK) {
            fprintf(stderr, "press-plant: %s: force scenario: %d points, heights must decrease\n",
                    o->profile, prof.n_force);
            n = 1;
        }
        if (n == 0 && prof.n_force > 0)
            pc->workpiece_stiffness_N_m = prof.force_unloading_N_m;
        prof_fini(&prof);
        if (n != 0)
            return -1;
    }
    if (o->workpiece != NULL && set_workpiece(o, cfg, pc) != 0)
        return -1;
    plant_config_without(pc, o->without);
    if (o->pd_loss_cycles > 0)
        pc->drive.pd_loss_cycles = floor(o->pd_loss_cycles);
    if (o->have_initial_angle)
        pc->initial_crank_angle_rad = o->initial_angle;
    pc->encoder_offset_counts = (int32_t)o->encoder_offset;
    plant_faults_t *f = &pc->faults;
    f->mismatch_pct = o->mismatch_pct;
    f->encoder_noise_counts = o->encoder_noise;
    f->ram_noise_nm = o->ram_noise;
    f->force_scale = o->force_scale;
    f->no_blank = o->no_blank;
    f->scatter_pct = o->scatter_pct;
    f->seed = o->seed;
    f->fault_at_cycle = o->fault_at_cycle;
    f->fault_code = (uint16_t)o->fault_code;
    f->double_blank_at_stroke = o->double_blank_at_stroke;
    if (!isnan(o->tonnage_gain_pct))
        f->tonnage_gain_error_pct = o->tonnage_gain_pct;
    if (!isnan(o->tonnage_noise_N))
        f->tonnage_noise_N = o->tonnage_noise_N;
    f->no_tonnage = o->no_tonnage;
    return 0;
}

/* Uniform in [0, 1) for the link faults (a stream of its own, apart from the plant's). */
static double link_u01(link_t *l)
{
    return (double)(plant_rng_next(&l->rng) >> 11) / 9007199254740992.0;
}

typedef struct shell {
    const opts_t *o;
    plant_t *plant;
    link_t link;
    dds_entity_t pp, rd_out, rd_ctl, wr_in, wr_truth;
    uint32_t last_ctl_seq;
    int have_ctl;
    atomic_int finished;       /* listener mode: max cycles reached */
    unsigned long overruns;    /* realtime: the plant itself woke more than a period late */
    unsigned long stale;       /* realtime: frames for a cycle already given up on */
    unsigned long new_masters; /* realtime: frames from a master other than the last one's */
    /* Lockstep: the last frame run (cycle, master) and the inputs it was answered with, for the
     * master's heartbeat while its axis rests (handle_outputs). */
    int have_run;
    uint64_t run_cycle, run_master;
    press_DriveInputs last_di;
    unsigned long heartbeats;
} shell_t;

static void to_rx(const press_DriveOutputs *s, plant_rx_t *rx)
{
    rx->cycle = s->cycle;
    rx->controlword = s->controlword;
    rx->modes_of_operation = s->modes_of_operation;
    rx->target_position = s->target_position;
    rx->target_velocity = s->target_velocity;
    rx->target_torque = s->target_torque;
    rx->velocity_offset = s->velocity_offset;
    rx->torque_offset = s->torque_offset;
}

static void publish(shell_t *sh, const plant_tx_t *tx, const plant_truth_t *tr)
{
    press_DriveInputs di;
    memset(&di, 0, sizeof di);
    pdds_strlcpy(di.press_id, sh->o->press, sizeof di.press_id);
    di.cycle_echo = tx->cycle_echo;
    di.statusword = tx->statusword;
    di.modes_display = tx->modes_display;
    di.error_code = tx->error_code;
    di.position_actual = tx->position_actual;
    di.velocity_actual = tx->velocity_actual;
    di.torque_actual = tx->torque_actual;
    di.following_error_actual = tx->following_error_actual;
    di.ram_encoder_nm = tx->ram_encoder_nm;
    di.drive_time_ns = tx->drive_time_ns;
    di.frames_missed = tx->frames_missed;
    di.tonnage_N = tx->tonnage_N;
    di.tonnage_status = tx->tonnage_status;
    sh->last_di = di;
    link_t *l = &sh->link;
    /* Delayed answers go to the ring and leave delay_cycles frames later. */
    if (l->delay_pct > 0.0 && l->delay_cycles > 0 && link_u01(l) * 100.0 < l->delay_pct &&
        l->n_ring < DELAY_RING) {
        l->ring[l->n_ring].di = di;
        l->ring[l->n_ring].due = l->ticks + l->delay_cycles;
        l->n_ring++;
        l->delayed++;
    } else {
        dds_write(sh->wr_in, &di);
    }
    press_PlantTruth pt;
    memset(&pt, 0, sizeof pt);
    pdds_strlcpy(pt.press_id, sh->o->press, sizeof pt.press_id);
    pt.cycle = tr->cycle;
    pt.sim_time_s = tr->sim_time_s;
    pt.ram_height_m = tr->ram_height_m;
    pt.crank_angle_rad = tr->crank_angle_rad;
    pt.crank_speed_rad_s = tr->crank_speed_rad_s;
    pt.forming_force_N = tr->forming_force_N;
    pt.motor_torque_Nm = tr->motor_torque_Nm;
    pt.motor_current_A = tr->motor_current_A;
    pt.motor_speed_rpm = tr->motor_speed_rpm;
    pt.i2t_ratio = tr->i2t_ratio;
    pt.bus_power_W = tr->bus_power_W;
    dds_write(sh->wr_truth, &pt);
}

/* Sends the delayed answers that are due (in the order they were held). */
static void flush_delayed(shell_t *sh)
{
    link_t *l = &sh->link;
    int k = 0;
    for (int i = 0; i < l->n_ring; i++) {
        if (l->ring[i].due <= l->ticks)
            dds_write(sh->wr_in, &l->ring[i].di);
        else
            l->ring[k++] = l->ring[i];
    }
    l->n_ring = k;
}

/* Applies new PlantControl samples for this press (non-blocking). */
static void poll_control(shell_t *sh)
{
    press_PlantControl c;
    void *ptr = &c;
    dds_sample_info_t si;
    while (dds_take(sh->rd_ctl, &ptr, &si, 1, 1) > 0) {
        if (!si.valid_data || strcmp(c.press_id, sh->o->press) != 0)
            continue;
        if (sh->have_ctl && c.seq == sh->last_ctl_seq)
            continue;
        sh->have_ctl = 1;
        sh->last_ctl_seq = c.seq;
        link_t *l = &sh->link;
        l->drop_pct = c.drop_pct;
        l->delay_pct = c.delay_pct;
        l->delay_cycles = c.delay_cycles < DELAY_RING ? c.delay_cycles : DELAY_RING - 1;
        l->freeze = c.freeze;
        plant_faults_t f = sh->plant->cfg.faults;
        f.encoder_noise_counts = c.encoder_noise_counts;
        f.ram_noise_nm = c.ram_noise_nm;
        f.mismatch_pct = c.mismatch_pct;
        f.force_scale = c.force_scale;
        f.no_blank = c.no_blank;
        f.scatter_pct = c.scatter_pct;
        plant_set_faults(sh->plant, &f);
        if (c.raise_fault != 0)
            plant_raise_fault(sh->plant, c.raise_fault);
        if (!sh->o->quiet)
            fprintf(stderr, "press-plant: PlantControl seq %u applied\n", (unsigned)c.seq);
    }
}

static int frozen(const shell_t *sh)
{
    return sh->link.freeze ||
           (sh->o->freeze_after != 0 && sh->plant->cycles >= sh->o->freeze_after);
}

/* One exchange: a simulated cycle with fresh outputs (or none), answered unless dropped. */
static void exchange(shell_t *sh, const plant_rx_t *rx)
{
    plant_tx_t tx;
    plant_truth_t tr;
    link_t *l = &sh->link;
    l->ticks++;
    if (frozen(sh))
        return;
    if (rx == NULL) {
        /* No frame came: the drive runs its cycle on the extrapolated setpoint. Its inputs still
         * go out (answering the last frame's cycle again, which a master does not take as fresh
         * feedback), so that an observer sees the missed frames and the drive's reaction. */
        plant_missing_frame(sh->plant, &tx, &tr);
        publish(sh, &tx, &tr);
    } else if (l->drop_pct > 0.0 && link_u01(l) * 100.0 < l->drop_pct) {
        plant_missing_frame(sh->plant, &tx, &tr); /* lost on the bus both ways */
        l->dropped++;
    } else {
        plant_step(sh->plant, rx, &tx, &tr);
        publish(sh, &tx, &tr);
    }
    flush_delayed(sh);
}

/* Takes the oldest DriveOutputs of this press waiting (realtime keeps several, in order);
 * returns 1 when one was taken, with the identity of the writer (the master) that sent it in
 * *master. */
static int take_outputs(shell_t *sh, press_DriveOutputs *out, uint64_t *master)
{
    press_DriveOutputs s;
    void *ptr = &s;
    dds_sample_info_t si;
    while (dds_take(sh->rd_out, &ptr, &si, 1, 1) > 0) {
        if (si.valid_data && strcmp(s.press_id, sh->o->press) == 0) {
            *out = s;
            *master = si.publication_handle;
            return 1;
        }
    }
    return 0;
}

static int done(const shell_t *sh)
{
    return g_stop || (sh->o->max_cycles != 0 && sh->plant->cycles >= sh->o->max_cycles);
}

/* Handles every DriveOutputs sample waiting in the reader: one exchange each. */
static void handle_outputs(shell_t *sh)
{
    press_DriveOutputs s;
    void *ptr = &s;
    dds_sample_info_t si;
    while (!done(sh) && dds_take(sh->rd_out, &ptr, &si, 1, 1) > 0) {
        if (!si.valid_data || strcmp(s.press_id, sh->o->press) != 0)
            continue;
        if (sh->have_run && s.cycle == sh->run_cycle && si.publication_handle == sh->run_master) {
            /* The frame run last, again from its master: its heartbeat while the axis rests (or
             * a frame sent again before the link was up). Answered with the same inputs, without
             * a simulated cycle: simulated time stands still, the master sees the drive alive. */
            if (!frozen(sh)) {
                dds_write(sh->wr_in, &sh->last_di);
                sh->heartbeats++;
            }
            continue;
        }
        plant_rx_t rx;
        to_rx(&s, &rx);
        exchange(sh, &rx);
        /* Only a frame the drive saw and answered (not one lost on the bus by --drop-pct). */
        sh->have_run = sh->last_di.cycle_echo == s.cycle;
        sh->run_cycle = s.cycle;
        sh->run_master = si.publication_handle;
    }
}

/* Lockstep: one simulated cycle per DriveOutputs sample, answered at once. Waits on a waitset
 * (100 ms timeout only to notice signals). */
static void run_lockstep(shell_t *sh)
{
    dds_entity_t ws = dds_create_waitset(sh->pp);
    dds_entity_t rc = dds_create_readcondition(sh->rd_out, DDS_ANY_STATE);
    dds_waitset_attach(ws, rc, sh->rd_out);
    while (!done(sh)) {
        dds_waitset_wait(ws, NULL, 0, DDS_MSECS(100));
        handle_outputs(sh); /* first: the master waits for the answer */
        poll_control(sh);
    }
    dds_delete(rc);
    dds_delete(ws);
}

/* Lockstep with --wait listener: the exchange runs in the data-available callback. */
static void on_outputs(dds_entity_t rd, void *arg)
{
    shell_t *sh = arg;
    (void)rd;
    if (atomic_load(&sh->finished))
        return;
    poll_control(sh);
    handle_outputs(sh);
    if (done(sh))
        atomic_store(&sh->finished, 1);
}

static void wait_for_stop(shell_t *sh)
{
    while (!g_stop && !atomic_load(&sh->finished))
        dds_sleepfor(DDS_MSECS(50)); /* not in the data path: only notices the end */
}

static int64_t mono_ns(void)
{
    struct timespec t;
    clock_gettime(CLOCK_MONOTONIC, &t);
    return (int64_t)t.tv_sec * 1000000000LL + t.tv_nsec;
}

/* Realtime, synchronised to the frames like an EtherCAT slave: each DriveOutputs frame that
 * arrives runs one cycle and is answered at once, so the plant's simulated cycles stay aligned
 * with the master's cycle numbers (plant_sync_frame in plant.h decides which frames run). The
 * drive's own clock only notices frames that do not come: when no frame has arrived two periods
 * after the previous cycle, that master cycle counts as lost and runs with the extrapolated
 * setpoint (plant_missing_frame), and each further period without a frame loses one more
 * (pd_loss_cycles of them in a row quick-stop the drive). A stale frame (for a cycle already
 * given up on) is dropped but re-arms the deadline: the master is alive. A frame from a new
 * master (a restarted runtime counts its cycles from 0 again) is run at once. A wake-up of the
 * plant itself more than a period past its deadline (the machine stalled this process, not the
 * master) is a plant overrun: the deadline is re-armed instead of inventing lost frames, and
 * the frames that arrived meanwhile (the reader keeps RT_FRAME_DEPTH of them) run in order, each
 * one cycle: the stall of the simulator is not one of the drive, whose physics must not jump to
 * the newest setpoint at the torque limit. */
#define RT_FRAME_DEPTH 64
static void run_realtime(shell_t *sh)
{
    const int64_t period = (int64_t)llround(sh->plant->cfg.period_s * 1e9);
    dds_entity_t ws = dds_create_waitset(sh->pp);
    dds_entity_t rc = dds_create_readcondition(sh->rd_out, DDS_ANY_STATE);
    dds_waitset_attach(ws, rc, sh->rd_out);
    plant_sync_t sync;
    plant_sync_init(&sync);
    int64_t deadline = mono_ns() + 2 * period; /* the drive's cycle runs with no master too */
    while (!done(sh)) {
        int64_t now = mono_ns();
        if (deadline > now)
            dds_waitset_wait(ws, NULL, 0, deadline - now);
        now = mono_ns();
        press_DriveOutputs s;
        memset(&s, 0, sizeof s);
        uint64_t master = 0;
        unsigned n_missing = 0;
        int got = 0;
        while (!done(sh) && take_outputs(sh, &s, &master)) {
            got = 1;
            if (plant_sync_frame(&sync, s.cycle, master, &n_missing) == PLANT_SYNC_RUN) {
                for (unsigned k = 0; k < n_missing; k++)
                    exchange(sh, NULL); /* cycles the master sent that never arrived */
                plant_rx_t rx;
                to_rx(&s, &rx);
                exchange(sh, &rx);
            }
        }
        if (got) {
            deadline = mono_ns() + 2 * period;
        } else if (now >= deadline) {
            if (now - deadline > period) {
                sh->overruns++;
                deadline = now + period;
            } else {
                exchange(sh, NULL);
                plant_sync_missing(&sync);
                deadline += period;
            }
        }
        poll_control(sh);
    }
    sh->stale = sync.stale;
    sh->new_masters = sync.new_masters;
    dds_delete(rc);
    dds_delete(ws);
}

/* Realtime mode asks for SCHED_FIFO just below the runtime's cycle (49) and puts DDS's receive
 * thread one below; where that is not permitted the plant runs at normal priority and says so. */
#define PLANT_RT_PRIO   48
#define PLANT_RECV_PRIO 47

static void go_realtime(int quiet)
{
    struct sched_param sp = {.sched_priority = PLANT_RT_PRIO};
    int e = pthread_setschedparam(pthread_self(), SCHED_FIFO, &sp);
    if (e != 0)
        fprintf(stderr, "press-plant: warning: SCHED_FIFO %d not permitted (%s); normal priority\n",
                PLANT_RT_PRIO, strerror(e));
    else if (!quiet)
        fprintf(stderr, "press-plant: cycle at SCHED_FIFO %d\n", PLANT_RT_PRIO);
}

int main(int argc, char **argv)
{
    opts_t o;
    if (parse(argc, argv, &o) != 0)
        return 2;
    static cfg_press_t cfg;
    static plant_config_t pc;
    static plant_t plant;
    if (setup_plant(&o, &cfg, &pc) != 0)
        return 1;
    if (plant_init(&plant, &pc) != PLANT_OK) {
        fprintf(stderr, "press-plant: plant configuration rejected\n");
        return 1;
    }
    int rt = strcmp(o.mode, "realtime") == 0;
    if (rt)
        (void)mlockall(MCL_CURRENT | MCL_FUTURE); /* best effort: needs privileges */

    struct sigaction sa;
    memset(&sa, 0, sizeof sa);
    sa.sa_handler = on_signal;
    sigaction(SIGINT, &sa, NULL);
    sigaction(SIGTERM, &sa, NULL);

    static shell_t sh;
    sh.o = &o;
    sh.plant = &plant;
    sh.link.drop_pct = o.drop_pct;
    sh.link.delay_pct = o.delay_pct;
    sh.link.delay_cycles = o.delay_cycles;
    sh.link.rng = o.seed ^ 0xA5A5A5A5u;
    int domain = pdds_domain_from_env(o.domain);
    pdds_set_press(o.press);
    int rc = 1;
    cpu_set_t others;
    if (o.cpu >= 0 && pdds_pin_threads("press-plant", o.cpu, &others) != 0)
        goto err_pp;
    sh.pp = rt ? pdds_participant_rt(domain, PLANT_RECV_PRIO) : pdds_participant(domain);
    if (sh.pp < 0) {
        fprintf(stderr, "press-plant: participant on domain %d: %s\n", domain,
                dds_strretcode(sh.pp));
        goto err_pp;
    }
    int listen = !rt && strcmp(o.wait, "listener") == 0;
    sh.rd_ctl = pdds_reader(sh.pp, PDDS_PLANT_CONTROL);
    sh.wr_in = pdds_writer(sh.pp, PDDS_DRIVE_INPUTS);
    sh.wr_truth = pdds_writer(sh.pp, PDDS_PLANT_TRUTH);
    if (listen) {
        /* The listener goes on at reader creation (Cyclone 0.10.2 misses data that arrived
         * before a listener set later), after the writers it uses exist. */
        dds_listener_t *l = dds_create_listener(&sh);
        dds_lset_data_available(l, on_outputs);
        sh.rd_out = pdds_reader_listener(sh.pp, PDDS_DRIVE_OUTPUTS, l);
        dds_delete_listener(l);
    } else {
        sh.rd_out = rt ? pdds_reader_depth(sh.pp, PDDS_DRIVE_OUTPUTS, RT_FRAME_DEPTH)
                       : pdds_reader(sh.pp, PDDS_DRIVE_OUTPUTS);
    }
    if (sh.rd_out < 0 || sh.rd_ctl < 0 || sh.wr_in < 0 || sh.wr_truth < 0) {
        fprintf(stderr, "press-plant: readers/writers: %s\n",
                dds_strretcode(sh.rd_out < 0 ? sh.rd_out : sh.wr_in));
        goto err_entities;
    }
    if (!o.quiet)
        fprintf(stderr, "press-plant: %s on domain %d, %s mode%s, %d sub-steps per %.3f ms; %s\n",
                o.press, domain, o.mode, listen ? " (listener)" : "", pc.substeps,
                pc.period_s * 1e3, pdds_security_banner());
    if (rt) {
        go_realtime(o.quiet);
        run_realtime(&sh);
    } else if (listen) {
        wait_for_stop(&sh);
        dds_delete(sh.rd_out); /* returns once a running callback has finished */
    } else
        run_lockstep(&sh);
    if (!o.quiet)
        fprintf(stderr,
                "press-plant: %s: %llu cycles, %u frames missed, %lu dropped, %lu delayed, "
                "%lu stale, %lu plant overruns, %lu new masters, state %s, error 0x%04X\n",
                o.press, (unsigned long long)plant.cycles, (unsigned)plant.frames_missed,
                sh.link.dropped, sh.link.delayed, sh.stale, sh.overruns, sh.new_masters,
                plant_cia402_state_name(plant.state), (unsigned)plant.error_code);
    rc = 0;
err_entities:
    dds_delete(sh.pp);
err_pp:
    plant_fini(&plant);
    return rc;
}
