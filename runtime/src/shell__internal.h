/* press-runtime's process shell (internal): options, the realtime thread (shell_rt.c), the
 * non-realtime side (shell_nrt.c: DDS clients, profile store, recording). The core (rt.h) is the
 * only thing both threads touch, through its SPSC rings, plus the statistics below (relaxed
 * atomics and histograms written by the realtime thread only). */
#ifndef RUNTIME_SHELL__INTERNAL_H
#define RUNTIME_SHELL__INTERNAL_H

#include <pthread.h>
#include <stdatomic.h>
#include <stdio.h>

#include "press/profile.h"
#include "press_dds.h"
#include "runtime/hist.h"
#include "runtime/rt.h"

#define SHELL_MAX_PROFILES        64
#define SHELL_LOCKSTEP_TIMEOUT_MS 200
#define SHELL_REJECTED_KEPT       32   /* rejected uploads' ProfileStatus kept at once */
#define SHELL_REJECTED_ROOM       64   /* ... and at most while a ProfileStatus writer retires */
#define SHELL_RETENTION_S         60.0 /* default --status-retention-s */
#define SHELL_CMDS_PER_PASS       16   /* commands taken per request-thread pass */
#define SHELL_RENEW_AFTER         64   /* disposed ProfileStatus instances before a new writer */
#define SHELL_HELD_MAX            64   /* commands held until their sender can hear the answer */
#define SHELL_HOLD_S              3.0  /* the longest a command is held (then served anyway) */
#define SHELL_HEARD_MAX           128  /* CommandResult readers told apart by participant */

typedef struct shell_opts {
    const char *config, *press, *mode, *state_dir, *record, *profile;
    const char *wait; /* lockstep: "listener" (default) or "waitset" */
    int domain;
    long period_us;   /* 0: the config's */
    int cpu;          /* -1: no affinity */
    int prio;         /* SCHED_FIFO priority */
    int request_prio; /* the request thread's SCHED_FIFO priority, 0: normal (shell_req.c) */
    long lockstep_timeout_ms;
    long lockstep_resend_ms;   /* lockstep: an unanswered frame sent again after this (0: never) */
    double lockstep_max_speed; /* lockstep: at most this many times real time (0: unlimited) */
    unsigned long long max_cycles; /* 0: unlimited (tests) */
    unsigned watchdog_cycles;      /* 0: the config's */
    int quiet;
    int rigid; /* --rigid: [control] compliance_ff off (the press has no compliance to feed) */
    double status_retention_s; /* a rejected upload's ProfileStatus is disposed this much later */
} shell_opts_t;

/* Statistics of the realtime thread. */
typedef struct shell_stats {
    hist_t latency;  /* wake-up latency (realtime mode) */
    hist_t compute;  /* rt_cycle() */
    hist_t exchange; /* outputs written -> matching inputs read */
    _Atomic unsigned long overruns;
    _Atomic long long write_max_ns, take_max_ns; /* the two DDS calls of the realtime cycle */
    _Atomic unsigned long echo_age[8]; /* realtime: cycles by age of the newest feedback (7+) */
    _Atomic unsigned long long cycles;
    _Atomic int rt_sched;        /* 1: SCHED_FIFO */
    _Atomic int reset_requested; /* set by the main thread (reset-stats), done by the cycle */
} shell_stats_t;

/* On the thread that runs the cycle, after the cycle's frame is out: when a reset was asked
 * for, clears the timing statistics above (three histograms of 80 KB each: tens of
 * microseconds, once per request, outside the compute time and before the next wake-up). */
void shell_stats_reset_if_requested(shell_stats_t *st);

typedef struct shell_profile {
    char name[CAM_NAME_LEN];
    char path[1024];
    int have_fig; /* fig is known (compiled once since start-up or accepted on upload) */
    prof_figures_t fig;
} shell_profile_t;

/* A rejected upload's ProfileStatus instance, disposed at `expire_s` (monotonic) or when
 * SHELL_REJECTED_KEPT newer ones push it out: a late joiner sees a bounded number of them. */
typedef struct shell_rejected {
    char name[CAM_NAME_LEN];
    double expire_s;
} shell_rejected_t;

/* The participants of the readers a writer has matched, listed again when its matched counts
 * change or the writer is another (a renewed wr_pstatus); all: more than SHELL_HEARD_MAX, every
 * sender counts as heard. */
typedef struct shell_heard {
    dds_entity_t wr;
    dds_guid_t pp[SHELL_HEARD_MAX];
    int n, valid, all;
    uint32_t total, current;
} shell_heard_t;

/* A command whose sender's CommandResult reader this runtime's writer has not matched yet
 * (shell_req.c): discovery is not symmetric, and an answer written before that match reaches
 * nobody (the topic is volatile). Held until the match or `expire_s` (monotonic). */
typedef struct shell_held {
    press_PressCommand pc;
    dds_guid_t from; /* the sender's participant */
    double expire_s;
} shell_held_t;

/* Lockstep exchange, shared by the cycle thread and (with --wait listener) Cyclone's receive
 * thread, which runs the next cycle inside the data-available callback as soon as the answer is
 * in (one thread wake-up less per exchange). mu serialises every use of the core's cycle side. */
#define SHELL_WRITE_RING 16
typedef struct shell_lockstep {
    pthread_mutex_t mu;
    pthread_cond_t cv; /* CLOCK_MONOTONIC; signalled when the chain of cycles comes to rest */
    int listener;
    int waiting;        /* a frame is out and its answer not yet in */
    uint64_t pending;   /* that frame's cycle */
    int64_t sent_ns;    /* when it was (last) sent, monotonic */
    int64_t first_ns;   /* when it was first sent (the answer timeout counts from here) */
    int64_t spacing_ns; /* --lockstep-max-speed: the least time between two frames (0: none) */
    press_DriveOutputs frame;
    rt_drive_in_t in;
    int have_in;
    int64_t written[SHELL_WRITE_RING]; /* wall-clock ns at which cycle k's frame was written */
    /* The link supervised at rest: while no cycle runs the last frame goes out again every
     * SHELL_HEARTBEAT_NS (the plant answers it without a simulated cycle); as many heartbeats in
     * a row as the watchdog's cycles, each unanswered within the lockstep timeout, are a lost
     * link: cycles run again, unanswered, until the watchdog trips. */
    int hb_waiting;   /* a heartbeat is out */
    int hb_answered;  /* an answer to the pending frame came (heartbeat or not) */
    unsigned hb_miss; /* heartbeats in a row not answered in time */
    int hb_lost;      /* hb_miss reached the watchdog's cycles */
    int64_t hb_sent_ns;
} shell_lockstep_t;
#define SHELL_HEARTBEAT_NS 100000000LL

typedef struct shell_truth shell_truth_t;

typedef struct shell {
    shell_opts_t o;
    cfg_press_t cfg;
    rt_t rt;
    shell_stats_t *stats;
    int lockstep;
    atomic_int stop;
    pthread_t rt_thread;
    shell_lockstep_t ls;

    dds_entity_t pp;
    dds_entity_t rd_in, wr_out; /* realtime thread */
    dds_entity_t wr_state, wr_status, wr_alarm, wr_result, wr_pstatus, rd_cmd, rd_upload;
    dds_entity_t wr_plist, wr_contract;

    /* The request thread (shell_req.c): commands, uploads, the core's events and the profile
     * store's lifecycle, on a thread of its own (SCHED_FIFO below the cycle, off its CPU), so that
     * neither the cycle nor the PressState stream (main thread) delays an answer. mu guards what
     * it changes and the main thread reads for RuntimeStatus: profiles, n_profiles, active,
     * queued, active_spm, active_alarms. */
    pthread_t req_thread;
    int req_started;
    pthread_mutex_t mu;
    dds_entity_t req_ws, req_guard;
    atomic_int last_axis; /* sh->last.axis_state, for the request thread's refusals */
    shell_rejected_t rejected[SHELL_REJECTED_ROOM];
    int n_rejected;
    int n_forgotten; /* instances disposed on wr_pstatus since it was created */
    int req_busy;    /* the last pass took SHELL_CMDS_PER_PASS commands: more may wait */
    uint32_t plist_seq;
    int plist_dirty;                   /* the store changed: ProfileList is written again */
    shell_held_t held[SHELL_HELD_MAX]; /* in the order taken */
    int n_held;
    shell_heard_t heard;    /* by wr_result: commands are answered there */
    shell_heard_t heard_ps; /* by wr_pstatus: uploads are answered there */
    double upload_wait_s;   /* since when the oldest upload waits for heard_ps (0: none) */
    /* A replaced ProfileStatus writer and the thread that deletes it once its readers
     * acknowledged what it wrote (shell_req.c, the reaper): so that neither the request thread
     * nor an upload waits for it. At most one at a time: the request thread hands one over only
     * when wr_pstatus_old is 0, the reaper sets it back to 0 once deleted (both under reap_mu). */
    dds_entity_t wr_pstatus_old;
    pthread_t reap_thread;
    pthread_mutex_t reap_mu;
    pthread_cond_t reap_cv;
    int reap_started, reap_stop;
    int req_fifo;     /* the request thread runs SCHED_FIFO at o.request_prio */
    int uploads_held; /* the last pass left uploads in their reader (shell_req_upload_may) */
    int trace_req;    /* $PRESS_TRACE_REQUESTS set: shell_req_trace lines on stderr */

    /* Non-realtime state. */
    char state_dir[1024];
    shell_profile_t profiles[SHELL_MAX_PROFILES];
    int n_profiles;
    char active[CAM_NAME_LEN], queued[CAM_NAME_LEN];
    double active_spm, queued_spm;
    uint32_t alarm_seq;
    uint32_t active_alarms; /* bit n: code n */
    rt_record_t last;
    int have_last;
    FILE *record;
    FILE *trace; /* $PRESS_RUNTIME_TRACE: cycle, echo, fresh, state per record (diagnosis) */
    unsigned long records_written;
    shell_truth_t *truth; /* the plant's truth joined into the recording (shell_truth.c) */
    char alarm_msg[SUP_ALARM_COUNT][256]; /* the raised message of each active alarm */
    char timing[96];                      /* RuntimeStatus.timing, made once */
} shell_t;

/* shell_rt.c: the lockstep exchange state (before the DDS entities: the DriveInputs reader is
 * created with the listener shell_rt_listener() returns, NULL when there is none to attach). */
int shell_rt_prepare(shell_t *sh);
dds_listener_t *shell_rt_listener(shell_t *sh);
void shell_rt_fini(shell_t *sh);
/* shell_rt.c: starts the realtime thread (SCHED_FIFO when permitted, else normal priority with a
 * warning; affinity; prefaulted stack) and joins it. */
int shell_rt_start(shell_t *sh);
void shell_rt_join(shell_t *sh);

/* shell_nrt.c */
int shell_store_open(shell_t *sh); /* state dir, reload profiles and the active one */
int shell_preload(shell_t *sh, const char *path); /* --profile FILE */
int shell_record_open(shell_t *sh);
/* Main thread, one pass: records (PressState, --record), at most SHELL_POLL_RECORDS; returns
 * how many (the caller sleeps only when fewer: the ring is empty). */
#define SHELL_POLL_RECORDS 256
int shell_nrt_poll(shell_t *sh);
void shell_nrt_requests(shell_t *sh); /* request thread, one pass: events, commands, uploads */
void shell_nrt_status(shell_t *sh);   /* RuntimeStatus (10 Hz) and the record flush */
/* RuntimeStatus.timing: how the cycle is paced (mode, --lockstep-max-speed) and the kernel. */
void shell_timing(const shell_t *sh, char *buf, size_t n);
void shell_nrt_fini(shell_t *sh);
/* shell_nrt.c, for shell_req.c: the store (the request thread's; callers change it under mu). */
shell_profile_t *shell_find_profile(shell_t *sh, const char *name);
int shell_profile_figures(shell_t *sh, shell_profile_t *sp); /* compiles once for its figures */

/* shell_req.c */
int shell_req_start(shell_t *sh); /* the request thread; writes ContractInfo and ProfileList */
void shell_req_stop(shell_t *sh); /* joins it; the caller then drains with shell_nrt_requests */
/* After an upload's status is written: accepted ones are kept while stored, rejected ones until
 * the retention window ends. */
void shell_req_status_written(shell_t *sh, const char *name, int accepted);
/* CMD_DELETE of `name`: refused for the active or queued profile or an unknown name; else the
 * file is removed, the ProfileStatus instance disposed, ProfileList rewritten. 0 when deleted;
 * the reason (refusal or confirmation) in reason[n]. */
int shell_req_delete(shell_t *sh, const char *name, char *reason, size_t n);
void shell_req_publish_list(shell_t *sh);
/* 1 when the next upload may be served now; 0 while the replaced ProfileStatus writer is still
 * being deleted and the current one has disposed an instance already (see shell_req.c: the
 * memory bound). Request thread. */
int shell_req_upload_may(shell_t *sh);
/* A command taken from PressCommand (writer: the sample's publication_handle): served at once
 * when its sender can hear the answer, else held (see shell_held_t); release serves the held
 * ones that can be heard now or waited SHELL_HOLD_S. Request thread. */
void shell_req_command(shell_t *sh, const press_PressCommand *pc, dds_instance_handle_t writer);
void shell_req_release(shell_t *sh);
/* The oldest upload in rd_upload (its writer: publication_handle) may be taken now: its
 * sender's participant has a ProfileStatus reader that wr_pstatus matched, the sender is gone,
 * or it waited SHELL_HOLD_S. Else it stays in the reader (1 when it may be taken). */
int shell_req_upload_heard(shell_t *sh, dds_instance_handle_t writer, const char *client_id,
                           uint32_t seq);
/* $PRESS_TRACE_REQUESTS: "press-trace runtime WHAT CLIENT SEQ T" on stderr, T the monotonic
 * clock in seconds (the client's trace uses the same clock): take, hold, serve, result; for an
 * accepted upload also profile-built and profile-stored (CLIENT the profile's name, SEQ 0). */
void shell_req_trace(const shell_t *sh, const char *what, const char *client_id, uint32_t seq);
/* shell_nrt.c: judges and answers one command (or posts it to the core). */
void shell_nrt_command(shell_t *sh, const press_PressCommand *pc);

/* One cycles.csv row: the record and, from the plant's truth, the true forming force, ram
 * height and bus power (NULL or NaN: none). */
void shell_record_row(shell_t *sh, const rt_record_t *r, const double *force_measured_N,
                      const double *ram_height_true_m, const double *bus_power_W);

/* shell_truth.c: the plant's truth joined into the recording by cycle (see there). open: the
 * PlantTruth reader (with --record only); record: queue a record for its row; flush: write the
 * queued rows whose truth is in (or waited for long enough; force_one: at least the oldest);
 * close: write what is left. */
int shell_truth_open(shell_t *sh);
void shell_truth_record(shell_t *sh, const rt_record_t *r);
void shell_truth_flush(shell_t *sh, int force_one);
void shell_truth_close(shell_t *sh);

#endif
