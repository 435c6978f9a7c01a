/* fx: the harness of the cell-level fault tests (tests/test_fault_cell.c). It starts the real
 * processes (press-plant, press-runtime) on a DDS domain of its own, kills them by pid, watches
 * the cell over DDS (DriveInputs, PlantTruth, PressState, Alarm, RuntimeStatus) from a
 * thread that logs every sample it receives, and gives the scenarios small blocking helpers
 * (send a command, wait for a state, read the runtime's --record CSV).
 *
 * Everything here is test code: it allocates, blocks and prints. One context object (fx_t) holds
 * all of it; the only file-scope state is the list of started pids, which the exit and signal
 * handlers need so that no child outlives the test. */
#ifndef FAULTS_FX_H
#define FAULTS_FX_H

#include <pthread.h>
#include <stdatomic.h>
#include <stdbool.h>
#include <stddef.h>
#include <sys/types.h>

#include "client.h"
#include "press/cfg.h"
#include "press_dds.h"

#define FX_LOG_CAP   240000 /* samples kept per topic: 4 minutes at 1 kHz */
#define FX_ALARM_CAP 256
#define FX_ATTEMPTS  3

/* A log of samples of one topic, appended by the observer thread. n is published with release
 * after the sample is written, so the main thread may read entries [0, n) without a lock. */
typedef struct fx_log {
    void *v;
    size_t size;
    _Atomic size_t n;
} fx_log_t;

typedef struct fx {
    const char *bin, *src, *work;
    char scenario[64];
    int domain, domain_fd;
    cfg_press_t cfg;

    /* Observer (its own participant). */
    dds_entity_t pp;
    dds_entity_t rd_in, rd_truth, rd_state, rd_alarm, rd_result, rd_pstatus;
    dds_entity_t wr_ctl, wr_cmd, wr_upload;
    fx_log_t in, truth, state, alarm, result;
    pthread_t thread;
    atomic_int stop;
    atomic_int process_data; /* the process-data readers exist (fx_observe_process_data) */
    uint32_t ctl_seq;

    /* Client (the shared client library, as pressctl uses it). */
    client_t cl;
    bool cl_open;

    pid_t plant, runtime;

    /* Retry of a set-up that failed before the fault was injected (see fx_fail). */
    bool injected;
    int attempt;
    int n_deferred;
    char deferred[1024];
    void *retry_jmp; /* sigjmp_buf * of main, or NULL */
} fx_t;

/* Sets up: domain reservation, PRESS_DOMAIN / PRESS_DDS_CONFIG, WORK cleaned, config loaded,
 * observer started. Exits the test (status 2) when anything fails. */
void fx_init(fx_t *fx, const char *scenario, const char *bin, const char *src, const char *work);
/* Starts observing the drive's process data (DriveInputs, PlantTruth) and waits until the
 * readers match. Not from the start: on a loaded machine every extra reader of the 1 kHz data
 * costs the realtime exchange. Call it with the plant (and runtime) running. */
void fx_observe_process_data(fx_t *fx);
/* Kills every started process (SIGTERM, then SIGKILL), stops the observer. */
void fx_fini(fx_t *fx);
/* For a retry: kills the children, empties the logs, moves WORK to WORK-attempt<N>. */
void fx_restart(fx_t *fx);

/* Prints "FAIL: ..." with the scenario and exits 1 (the exit handler kills the children).
 * Before the scenario has injected its fault (fx->injected false), a failure is the set-up's -
 * typically a realtime link that lost frames on a loaded machine before anything was done to
 * it - and the scenario starts again from scratch, at most FX_ATTEMPTS times in all; every
 * retry is printed with its reason. */
void fx_fail(fx_t *fx, const char *fmt, ...) __attribute__((format(printf, 2, 3), noreturn));
/* A check whose failure does not end the scenario: printed at once, the scenario goes on (so
 * that the later steps are measured too) and fails at its end (fx_deferred). */
void fx_defer(fx_t *fx, bool ok, const char *fmt, ...) __attribute__((format(printf, 3, 4)));
/* Fails the scenario when a deferred check failed. */
void fx_deferred(fx_t *fx);
#define FX_CHECK(fx, cond, ...)                                                                    \
    do {                                                                                           \
        if (!(cond))                                                                               \
            fx_fail((fx), __VA_ARGS__);                                                            \
    } while (0)

/* Starts BIN/prog with the arguments (NULL-terminated), stdout and stderr appended to
 * WORK/<log>.log; --domain is added. The child dies with the test (PR_SET_PDEATHSIG). */
pid_t fx_spawn(fx_t *fx, const char *log, const char *prog, const char *const *args);
/* SIGKILL and reap one started process. */
void fx_kill(fx_t *fx, pid_t pid);
/* SIGTERM, wait up to 5 s, then SIGKILL; returns the exit status (or 128 + signal). */
int fx_stop(fx_t *fx, pid_t pid);
bool fx_alive(pid_t pid);

/* The link thresholds of a realtime scenario (both processes on 1 kHz clocks). On a PREEMPT_RT
 * kernel (/sys/kernel/realtime reads 1) the config's ([runtime] watchdog_cycles, [drive]
 * pd_loss_cycles); on any other kernel the widened ones press-cell chooses there
 * (cli/press_cell.c: CELL_RT_WATCHDOG_CYCLES 50, CELL_RT_PD_LOSS_CYCLES 60), because single
 * scheduling stalls of several milliseconds would trip the 3- and 5-cycle ones without any
 * fault. A scenario passes the arguments to the processes and checks against the figures. */
typedef struct fx_rt_limits {
    bool widened;
    unsigned watchdog_cycles, pd_loss_cycles;
    char watchdog_arg[16], pd_loss_arg[16]; /* for --watchdog-cycles, --pd-loss-cycles */
} fx_rt_limits_t;
void fx_rt_limits(fx_t *fx, fx_rt_limits_t *l);

/* Opens the client (once the runtime is up) and waits for its first RuntimeStatus. */
void fx_client(fx_t *fx, double timeout_s);
/* Sends a command; fails the test unless accepted (or refused, when want_accept is false). The
 * CommandResult is returned in *res when res != NULL. */
void fx_cmd(fx_t *fx, press_CommandKind k, uint32_t count, bool continuous, const char *name,
            bool want_accept, press_CommandResult *res);
/* Uploads a profile file of the source tree (e.g. "profiles/soft-motion.json"). */
void fx_upload(fx_t *fx, const char *rel_path, bool activate);

/* Polls RuntimeStatus until pred(status, arg) holds; fails after timeout_s with `what`. */
typedef bool (*fx_status_pred_t)(const press_RuntimeStatus *s, const void *arg);
const press_RuntimeStatus *fx_wait_status(fx_t *fx, fx_status_pred_t pred, const void *arg,
                                          double timeout_s, const char *what);
/* Waits for the axis state (and, with homed >= 0, the homed flag). */
void fx_wait_axis(fx_t *fx, press_AxisState st, int homed, double timeout_s);
/* Powers on and homes; returns when Standstill and homed. */
void fx_power_home(fx_t *fx);

/* The newest PressState seen (NULL when none). */
const press_PressState *fx_last_state(fx_t *fx);
/* Waits until the newest PressState satisfies pred; returns it. */
typedef bool (*fx_state_pred_t)(const press_PressState *s, const void *arg);
const press_PressState *fx_wait_press_state(fx_t *fx, fx_state_pred_t pred, const void *arg,
                                            double timeout_s, const char *what);
/* Waits for an active Alarm with `code` at index >= from in the alarm log; returns it. */
const press_Alarm *fx_wait_alarm(fx_t *fx, uint32_t code, size_t from, double timeout_s);
/* Index of the first active alarm with `code` at or after `from`, or -1. */
long fx_find_alarm(fx_t *fx, uint32_t code, size_t from);
/* Prints every alarm logged so far (diagnostics). */
void fx_print_alarms(fx_t *fx);

/* Publishes a PlantControl sample (whole injection state, new seq). */
void fx_plant_control(fx_t *fx, const press_PlantControl *c);
/* A PlantControl with no faults (force_scale 1). */
press_PlantControl fx_plant_control_none(void);

/* The log's entries (typed views). */
static inline size_t fx_n(fx_log_t *l)
{
    return atomic_load_explicit(&l->n, memory_order_acquire);
}
#define FX_AT(l, T, i) (&((const T *)(l)->v)[(i)])

/* The runtime's --record CSV, columns by name. */
typedef struct fx_record {
    size_t n;
    unsigned long long *cycle;
    double *ram_cmd, *ram_act, *crank_cmd, *crank_act, *w_cmd, *w_act, *fe_m, *phase;
    int *axis, *in_touch;
    unsigned long *strokes;
    unsigned *statusword;
} fx_record_t;
void fx_record_load(fx_t *fx, const char *path, fx_record_t *r);
void fx_record_free(fx_record_t *r);
/* Index of the record of `cycle`, or -1. */
long fx_record_find(const fx_record_t *r, unsigned long long cycle);

double fx_now_s(void);
void fx_sleep_ms(int ms);
/* Path in the work folder. */
const char *fx_path(fx_t *fx, const char *name, char *buf, size_t n);

/* CiA 402 statusword state decode (motion-control-anchors.md). */
bool fx_sw_fault_reaction(unsigned sw);
bool fx_sw_fault(unsigned sw);
bool fx_sw_operation_enabled(unsigned sw);

#endif
