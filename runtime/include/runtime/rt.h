/* rt: the press master's cycle, as a pure core that takes plain structs and returns plain structs
 * (no DDS, no clocks, no threads), so that tests run it in-process against the plant library and
 * press-runtime wraps it with a realtime thread and DDS.
 *
 * rt_cycle() is the whole cycle: a fixed list of phases (see rt.c): read inputs; working counter
 * and watchdog; CiA 402 master; axis state machine; setpoints; feedforward; supervision; write
 * outputs; push a state record.
 *
 * Timing (plant/include/plant/plant.h): cycle k runs from t = k T to (k+1) T. The inputs read in
 * cycle k answer the outputs of cycle k-1 in lockstep (of k-1 or k-2 with a plant on its own
 * clock, rt_set_feedback_age) and show the state at the end of the cycle they answer (speed and
 * torque are means over it). Cycle k sends the target position for t = (k+1) T and the velocity
 * and torque offsets for mid-cycle, (k + 1/2) T. Feedback is compared with what the cycle it
 * answers sent (a short history), and the record of cycle k is that pair: the command for the
 * instant measured beside the measurement, the feedforward sent for the cycle measured beside
 * the drive's mean torque over it. In lockstep that is the snapshot at t = k T.
 *
 * Threads: one thread calls rt_cycle(); one non-realtime thread posts commands and profiles and
 * drains records, events and retired profiles. Everything between them goes through fixed-size
 * lock-free SPSC rings (spsc.h).
 *
 * rt_init(), rt_fini(), rt_profile_init()/_fini() allocate: set-up only (rt_profile_* on the
 * non-realtime thread). rt_cycle() and rt_quiescent(): realtime-safe: no allocation, no locks,
 * no I/O. rt_post_*, rt_pop_*: non-blocking, from the non-realtime thread. */
#ifndef RUNTIME_RT_H
#define RUNTIME_RT_H

#include <stdint.h>

#include "press/cam.h"
#include "press/cfg.h"
#include "press/traj.h"
#include "runtime/bdc.h"
#include "runtime/cia402.h"
#include "runtime/comp.h"
#include "runtime/diepro.h"
#include "runtime/fbloop.h"
#include "runtime/learn.h"
#include "runtime/plc.h"
#include "runtime/spsc.h"
#include "runtime/sup.h"

#define RT_RECORD_RING      8192 /* 8 s of records at 1 kHz */
#define RT_EVENT_RING       256
#define RT_COMMAND_RING     64
#define RT_PROFILE_RING     8
#define RT_CMDS_PER_CYCLE   4    /* commands taken per cycle, the rest wait */
#define RT_NO_DRIVE_CYCLES  200  /* power on without any feedback for this long is a fault */
#define RT_SETTLE_CYCLES    20   /* hold after a homing move before using the encoder */
#define RT_HOME_PROBE_RAD   0.2  /* homing: crank probe move that resolves the branch */
#define RT_HOME_TOL_M       2e-4 /* homing: ram encoder against the kinematics after the probe */
#define RT_AT_START_RAD     1e-4 /* crank within this of the profile start: no move needed */
#define RT_STANDSTILL_RAD_S 1e-3 /* crank speed below this is standstill */
/* The force estimate waits this many position-loop time constants (1 / [drive] pos_kp_1_s)
 * after the drive skipped or extrapolated a setpoint (see phase 7 of rt.c). */
#define RT_FORCE_SETTLE_TC 4.0

/* DriveOutputs / DriveInputs of press.idl without the key (same fields, same units). */
typedef struct rt_drive_out {
    uint64_t cycle;
    uint16_t controlword;
    uint8_t modes_of_operation;
    int32_t target_position;
    int32_t target_velocity;
    int16_t target_torque;
    int32_t velocity_offset;
    int16_t torque_offset;
    uint64_t master_time_ns;
} rt_drive_out_t;

typedef struct rt_drive_in {
    uint64_t cycle_echo;
    uint16_t statusword;
    uint8_t modes_display;
    uint16_t error_code;
    int32_t position_actual;
    int32_t velocity_actual;
    int16_t torque_actual;
    int32_t following_error_actual;
    int32_t ram_encoder_nm;
    uint64_t drive_time_ns;
    uint32_t frames_missed;
    int32_t tonnage_N;      /* frame strain gauges, N */
    uint8_t tonnage_status; /* 0 none, 1 valid */
} rt_drive_in_t;

/* A compiled, validated profile as the cycle uses it. */
typedef struct rt_profile {
    cam_table_t cam;
    double w_max_rad_s; /* peak |crank speed| (for the halt ramp) */
    double spm;
} rt_profile_t;

typedef struct rt_command {
    plc_cmd_t cmd;
    uint32_t count; /* start: N strokes (0 = single) */
    int continuous; /* start: until stop */
    double jog_rad; /* jog: relative crank move */
    /* learn: count 0 off, 1 on, 2 reset */
    uint32_t seq;
    char client_id[33];
} rt_command_t;

typedef enum rt_event_kind {
    RT_EV_COMMAND,        /* a command was accepted or refused */
    RT_EV_ALARM,          /* an alarm was raised or cleared */
    RT_EV_PROFILE_ACTIVE, /* a profile became active (name) */
    RT_EV_PROFILE_QUEUED, /* a profile waits for the next TDC (name) */
} rt_event_kind_t;

typedef struct rt_event {
    rt_event_kind_t kind;
    uint64_t cycle;
    /* RT_EV_COMMAND */
    rt_command_t command;
    plc_reason_t reason;
    plc_view_t view; /* the axis when the command was checked */
    /* RT_EV_ALARM */
    sup_alarm_t alarm;
    int active;
    double value, limit, height_m;
    /* RT_EV_PROFILE_*: the name; value is its strokes per minute */
    char name[CAM_NAME_LEN];
    double limit_lo; /* RT_EV_ALARM with a band (SUP_DIE_PROTECTION): its lower edge */
} rt_event_t;

/* One cycle's snapshot (the fields of PressState, then the runtime's own). */
typedef struct rt_record {
    uint64_t cycle;
    double time_s;
    double ram_height_cmd_m;
    double ram_height_act_m;
    double ram_speed_m_s;
    double crank_angle_cmd_rad;
    double crank_angle_act_rad;
    double crank_speed_cmd_rad_s;
    double crank_speed_act_rad_s;
    double motor_torque_ff_Nm;
    double motor_torque_act_Nm;
    double force_est_N;
    double following_error_m;
    double following_error_motor_rad;
    plc_state_t axis_state;
    unsigned long stroke_count;
    double stroke_phase;
    uint16_t statusword;
    int in_touch;
    /* Not in PressState. */
    cia402_state_t drive_state;
    uint16_t drive_error_code;
    int homed;
    int continuous;
    unsigned long strokes_remaining;
    uint32_t alarms;      /* bit n: alarm code n active */
    int fresh;            /* this cycle's feedback arrived */
    uint64_t echo;        /* the cycle the newest feedback answers */
    uint16_t controlword; /* sent in this cycle */
    double force_meas_N;  /* force estimated from the drive's torque (supervision) */
    unsigned long frames_lost;
    unsigned long records_dropped; /* records the ring could not take so far */
    double force_learned_N; /* force feedforward sent: the table + the learned correction */
    int learn_on;
    unsigned long learn_strokes;
    double learn_update_rms_N;
    int diepro_armed;
    unsigned long diepro_strokes;
    double force_tonnage_N; /* the force the tonnage monitor checked (gauges or estimate), or 0 */
    double force_sensed_N;  /* the force die protection and learning took (rt.c), or 0 */

    /* What the runtime added to the target sent (crank rad): the compliance offset (comp.h) and
     * the ram scale's correction (fbloop.h); the BDC offset of this stroke (bdc.h, m). */
    double comp_offset_rad, fb_correction_rad, bdc_offset_m;
} rt_record_t;

typedef enum rt_motion {
    RT_M_NONE,    /* setpoint follows the actual position (drive not enabled or stopping alone) */
    RT_M_HOLD,    /* hold the setpoint at rest */
    RT_M_TRAJ,    /* a jerk-limited move or stop ramp */
    RT_M_CAM,     /* the cam table */
    RT_M_CAM_HALT /* the cam on a decelerating time scale */
} rt_motion_t;

typedef enum rt_move {
    RT_MV_NONE,
    RT_MV_HOME_PROBE,
    RT_MV_HOME_TDC,
    RT_MV_TO_START, /* to the start of the profile (or of its run-up) */
    RT_MV_RUNUP,    /* accelerate into a cam that starts moving (a stop ramp run backwards) */
    RT_MV_TO_TDC,   /* back to the profile start after a stop ramp from a moving cam end */
    RT_MV_JOG,
    RT_MV_STOP, /* stop ramp (MC_Stop of a move, or after the last stroke of a moving cam) */
    RT_MV_HALT  /* halt ramp of a move */
} rt_move_t;

/* A setpoint: crank angle, speed, acceleration. */
typedef struct rt_sp {
    double th, w, al;
} rt_sp_t;

/* Cycles of sent setpoints kept for late feedback, and through a realtime stall (the shell runs
 * up to 100 cycles without frames then). */
#define RT_HIST        128
#define RT_CALM_CYCLES 20 /* at rest this long before the core counts as quiescent */

/* What one cycle sent: its target, its mid-cycle state and offsets. */
typedef struct rt_hist {
    rt_sp_t end, mid;
    double tau_ff, force_ff;
    double force_learn; /* the force in the torque feedforward (force_ff + learned, bounded) */
    int controlled;     /* the master's setpoint with the drive enabled */
    int cam;        /* from the cam */

    double fb_rad;     /* the ram scale's correction in its target (fbloop.h) */
    double tau_comp;   /* the part of tau_ff that accelerates the motor side through comp */
} rt_hist_t;

typedef struct rt {
    cfg_press_t cfg;
    double period_s;
    double counts_per_rad; /* motor encoder counts per crank radian */
    double motor_rad_per_count;
    double per_mille_Nm; /* torque unit of 0x6071/0x6077/0x60B2 */
    traj_limits_t home_lim;
    cia402_master_t drive;
    sup_t sup;
    spsc_t cmds, events, records, prof_in, prof_out;

    /* Cycle and link. */
    uint64_t cycle;
    int link_up; /* feedback has been seen since the last watchdog trip */
    int fresh;
    unsigned long frames_lost;
    unsigned no_drive_cycles;
    rt_drive_in_t in;   /* newest feedback */
    int64_t pos_counts; /* unwrapped motor position */
    int32_t pos_raw;

    /* Axis. */
    plc_state_t state;
    int power_req;
    int homed;
    int angle_known; /* off_rad relates the encoder to the true crank angle (homing probe) */
    double off_rad;  /* crank angle = pos_counts / counts_per_rad + off_rad */
    uint32_t alarms;
    int qs_phase;          /* quick stop: 1 drive ramping, 2 powering up again */
    unsigned reset_cycles; /* cycles the drive has stayed in Fault since a reset */

    /* Measurements at t = k T. */
    double th_act, w_act, s_act, tau_act, fe_motor_rad, force_meas;
    int force_valid;
    double force_tonnage; /* what the tonnage monitor checked in this cycle (0: nothing) */
    /* The force estimate needs a drive that ran every setpoint: cycles left until it is used
     * again after one that did not, and that wait (from the config). */
    unsigned force_settle, force_settle_cycles;

    /* Setpoints of this cycle: end = at (k+1) T (the target), mid = at (k + 1/2) T. */
    rt_sp_t sp_end, sp_mid;
    double tau_ff, force_ff, force_learn;
    rt_motion_t motion;
    /* What the last RT_HIST cycles sent: feedback answering cycle e is compared with hist[e]. */
    rt_hist_t hist[RT_HIST];
    const rt_hist_t *ref; /* the entry the current feedback answers */
    uint64_t last_echo;
    uint64_t last_ref; /* the cycle the values in hand (in) were sampled at: last_echo + ahead */
    int have_echo;
    unsigned feedback_age; /* feedback answering cycle k - age or later is fresh (>= 1) */
    int feedback_reuse;    /* the same answer may count as fresh in two cycles */
    unsigned calm;         /* cycles at rest with nothing changing (for rt_quiescent) */

    /* Moves. */
    rt_move_t move;
    traj_t traj;
    double traj_t; /* time into the plan at t = k T */
    int traj_rev;  /* evaluate the plan backwards in time: p = anchor - S(D - t) */
    double rev_anchor;
    traj_t runup; /* the run-up's stop ramp (from 0 with the cam's start speed) */
    int need_runup;
    int after_stop; /* what follows a stop ramp: 0 standstill, 1 back to TDC, 2 resume */
    int settle;     /* cycles left to hold after a move */
    double home_phi0, home_s0;

    /* Cam. */
    rt_profile_t *active, *queued;
    double base_rad;         /* added to the cam's stroke angles */
    unsigned long k_run;     /* stroke index within the run (cam_eval_stroke) */
    double tau;              /* cam time within the stroke at t = k T */
    unsigned long cam_ticks; /* cycles into the stroke (tau = ticks T, no drift) */
    unsigned long strokes_left;
    int continuous;
    int stop_at_end;
    int start_after_move; /* a move to the profile start precedes the cam */
    unsigned long stroke_count;

    /* Learned from stroke to stroke (issue 16): the die protection's envelope (diepro.h), the
     * forming force (learn.h). */
    diepro_t diepro;
    learn_t learn;
    /* Compliance-aware feedforward (comp.h): the crank angle added to the target, slewed. */
    comp_t comp;
    double comp_rad;
    comp_shape_t comp_sh;
    double comp_want_rad; /* the offset the model asks for, slewed (input of comp_sh) */
    double comp_J_Nm_s2;  /* motor torque per crank rad/s^2 of the motor side alone */
    double tau_comp;      /* this cycle's part of tau_ff for it: comp_J_Nm_s2 x comp_sh.a_mean */
    /* The full closed loop on the ram scale (fbloop.h): the correction added to the target, and
     * what comp and it added to the last target sent (their change is fed forward as speed). */
    fbloop_t fb;
    double fb_rad, added_prev_rad;
    double ratio; /* motor rad per crank rad */
    /* BDC compensation (bdc.h): the height offset near the profile's lowest point. */
    bdc_t bdc;
} rt_t;

typedef enum rt_err {
    RT_OK = 0,
    RT_E_NOMEM = -1,
    RT_E_CONFIG = -2,
} rt_err_t;

const char *rt_strerror(rt_err_t e);

/* Copies the config; period_s overrides [runtime] period_s when > 0. Set-up only. */
rt_err_t rt_init(rt_t *rt, const cfg_press_t *cfg, double period_s);
/* Feedback that answers cycle k - age or later counts as fresh (default 1 and only new answers:
 * lockstep, where the plant answers every cycle before the next). A plant on its own clock
 * answers about one period later, so its answers land on either side of the next wake-up:
 * age 2 with reuse 1 counts a frame lost only when no answer to either of the last two cycles
 * has come (the newest answer may be used twice). Set-up only. */
void rt_set_feedback_age(rt_t *rt, unsigned age, int reuse);
/* Frees the rings and any profiles the core still holds. */
void rt_fini(rt_t *rt);

/* The cycle. `in` is the newest feedback taken since the last cycle, or NULL. The feedback is
 * fresh when in->cycle_echo is the previous cycle. `out` receives the outputs of this cycle. */
void rt_cycle(rt_t *rt, const rt_drive_in_t *in, rt_drive_out_t *out);

/* True when nothing moves or changes until a command or a profile arrives: Disabled with the
 * drive off, Standstill holding, ErrorStop with the drive off. In lockstep the shell does not
 * run cycles then, so that the simulated time does not depend on when a client's command
 * arrives (recordings of two lockstep runs are identical). */
int rt_quiescent(rt_t *rt);

/* Between cycles while quiescent: takes posted profiles (the cam is not engaged then, so they
 * become active at once) without running a cycle. Same thread as rt_cycle(). realtime-safe. */
void rt_idle(rt_t *rt);

/* Non-realtime side. A posted profile is owned by the core until it comes back through
 * rt_pop_retired(). Return 0, or -1 when the ring is full (nothing taken). */
int rt_post_command(rt_t *rt, const rt_command_t *c);
int rt_post_profile(rt_t *rt, rt_profile_t *p);
int rt_pop_record(rt_t *rt, rt_record_t *r);
int rt_pop_event(rt_t *rt, rt_event_t *e);
rt_profile_t *rt_pop_retired(rt_t *rt);

/* Builds an rt_profile_t around a compiled table (takes the table's arrays; *cam is emptied).
 * Set-up only. Returns NULL when out of memory. */
rt_profile_t *rt_profile_new(cam_table_t *cam);
void rt_profile_free(rt_profile_t *p);

#endif
