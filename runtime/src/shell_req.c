/* press-runtime's request thread: serves PressCommand and ProfileUpload, publishes the core's
 * events (CommandResult, Alarm) and keeps the profile store's DDS lifecycle bounded
 * (ProfileStatus instances disposed, ProfileList, ContractInfo).
 *
 * Why a thread of its own: the main thread publishes one PressState per cycle, and in lockstep
 * the cycle runs as fast as the plant answers, so with subscribers it can spend all its time in
 * dds_write; an answer served from that loop waited seconds. This thread waits on a waitset
 * (commands and uploads wake it at once; the core's event ring is looked at every
 * REQ_EVENT_POLL_MS) and, with --cpu, runs off the cycle's CPU. It is non-realtime code: it
 * allocates, locks sh->mu and does file I/O.
 *
 * Its priority: SCHED_FIFO at --request-prio (default --prio minus 3; 0: normal priority), so
 * that processes at normal priority (state readers, the bridge, anything else on the machine)
 * do not delay an answer: measured with bench_answer and 0 or 10 PressState readers, the
 * request thread's part of a command (taken to answered) was up to 36-81 ms at normal priority
 * (load 5-6) and is at most 8.5 ms at SCHED_FIFO (load 8-12). Why it cannot disturb the cycle: it
 * is below the cycle's SCHED_FIFO priority (--prio) and below DDS's receive thread (--prio minus 2,
 * which delivers the drive's answers), so neither ever waits for it; with --cpu it is not even on
 * the cycle's CPU. (In lockstep faster than real time DDS's receive thread, which then runs the
 * exchange, stays at normal priority: there the exchange, which has no deadline, waits for the
 * request thread's short passes.) It shares nothing with the cycle but the lock-free rings (rt.h)
 * and never waits for the cycle. What it can delay are threads at normal priority (the main
 * thread's PressState, whose records wait in the 8192-deep ring); so a pass that used more than
 * REQ_FIFO_SLICE_S of CPU (large uploads back to back) is followed by as long a rest, and a flood
 * of commands by 5 ms.
 *
 * It is the only producer of the core's command and profile rings and the only consumer of its
 * event ring once started (before, and after shell_req_stop, the main thread). */
#include <errno.h>
#include <math.h>
#include <sched.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>
#include <unistd.h>

#include "shell__internal.h"

#define REQ_EVENT_POLL_MS   2 /* the longest a command's result waits in the core's event ring */
#define REQ_FIFO_SLICE_S    0.002 /* at SCHED_FIFO, a pass using more CPU is followed by a rest */
#define REQ_FIFO_REST_MAX_S 0.020

static double now_s(void)
{
    struct timespec ts;
    clock_gettime(CLOCK_MONOTONIC, &ts);
    return (double)ts.tv_sec + 1e-9 * (double)ts.tv_nsec;
}

/* The CPU time this thread used (not the time it waited for the CPU). */
static double thread_cpu_s(void)
{
    struct timespec ts;
    clock_gettime(CLOCK_THREAD_CPUTIME_ID, &ts);
    return (double)ts.tv_sec + 1e-9 * (double)ts.tv_nsec;
}

void shell_req_trace(const shell_t *sh, const char *what, const char *client_id, uint32_t seq)
{
    if (sh->trace_req)
        fprintf(stderr, "press-trace runtime %s %.32s %u %.6f\n", what, client_id, (unsigned)seq,
                now_s());
}

/* Disposes and unregisters the ProfileStatus instance (press_id, name): readers see it
 * NOT_ALIVE_DISPOSED and the writer's transient-local history lets go of it, so late joiners do
 * not get it and the runtime's memory does not keep it. */
static void status_forget(shell_t *sh, const char *name)
{
    press_ProfileStatus key;
    memset(&key, 0, sizeof key);
    pdds_strlcpy(key.press_id, sh->o.press, sizeof key.press_id);
    pdds_strlcpy(key.name, name, sizeof key.name);
    key.reasons = "";
    dds_writedispose(sh->wr_pstatus, &key);
    dds_unregister_instance(sh->wr_pstatus, &key);
    sh->n_forgotten++;
}

/* Cyclone 0.10.2's writer keeps about 1 KB for every instance it disposed and unregistered
 * (measured: 5000 distinct rejected names grew the runtime by 5-7 MB even so). Only deleting the
 * writer frees that; so after SHELL_RENEW_AFTER disposals a new ProfileStatus writer takes over:
 * it writes the accepted status of every stored profile again (client_id "press-runtime", seq
 * 0, their figures), and the old one goes to the reaper thread, which deletes it once its
 * readers acknowledged what it wrote (or, if they never do, RETIRE_S later); the rejected
 * statuses it still kept go with it (early, before their retention window ends). Measured: the
 * acknowledgements take 80-250 ms (the readers answer the writer's next heartbeat).
 *
 * Why a thread of its own for that: a dds_delete of a writer whose samples are not yet
 * acknowledged blocks (Cyclone 0.10.2 lingers until they are), and the old writer must live
 * until then, or the answer it wrote last could be lost. Before, the request thread kept the old
 * writer and held the uploads in their reader until it was acknowledged: every upload that came
 * in those 80-250 ms waited for it (bench_answer's upload p99 of 100-175 ms: it uploads a
 * rejected profile under a new name between its commands, a renewal every 64). Now the new
 * writer serves uploads at once and disposes nothing while the old one lives: a rejected
 * upload's status is kept past SHELL_REJECTED_KEPT (up to SHELL_REJECTED_ROOM, 64) and the
 * surplus is disposed once the old writer is gone (rejected_expire), so a late joiner sees at
 * most 64 rejected statuses while a writer retires (at most RETIRE_S after a renewal), 32
 * otherwise. Only a flood that fills that room waits in its reader for the reaper (and the next
 * renewal comes only once the old writer is gone: never more than one old writer). The rule
 * before this one (the new writer served uploads until it had disposed one instance, then they
 * waited) still made one upload in 64 of bench_answer wait 27-67 ms. Measured with
 * test_contract_lifecycle's 5000 rejected uploads, 8 in flight: letting the new writer dispose
 * too while the old one lived (up to 64, 96, 128 instances) grew the runtime's RSS by 2.2-2.5
 * MB (limit 2); the rule before this one 1.57-2.08 MB (about 20 runs); this one 1.52-1.81 MB
 * (6 runs); keeping
 * several old writers alive 3.0-3.4 MB. */
#define RETIRE_S         1.0
#define REAP_STACK_BYTES (256u * 1024u)

static void off_cycle_cpu(shell_t *sh, const char *what);

/* The reaper: normal priority, off the cycle's CPU; it only waits and deletes. */
static void *reap_main(void *arg)
{
    shell_t *sh = arg;
    off_cycle_cpu(sh, "press-runtime (status writer reaper)");
    pthread_mutex_lock(&sh->reap_mu);
    for (;;) {
        while (sh->wr_pstatus_old == 0 && !sh->reap_stop)
            pthread_cond_wait(&sh->reap_cv, &sh->reap_mu);
        if (sh->wr_pstatus_old == 0)
            break; /* stopped with nothing left to delete */
        dds_entity_t old = sh->wr_pstatus_old;
        pthread_mutex_unlock(&sh->reap_mu);
        dds_return_t rc = dds_wait_for_acks(old, DDS_SECS(RETIRE_S));
        shell_req_trace(sh, rc == DDS_RETCODE_OK ? "status-writer-retire" : "status-writer-drop",
                        "-", 0);
        dds_delete(old);
        pthread_mutex_lock(&sh->reap_mu);
        sh->wr_pstatus_old = 0;
    }
    pthread_mutex_unlock(&sh->reap_mu);
    return NULL;
}

/* 1 while a replaced writer waits for the reaper. */
static int status_writer_retiring(shell_t *sh)
{
    pthread_mutex_lock(&sh->reap_mu);
    int r = sh->wr_pstatus_old != 0;
    pthread_mutex_unlock(&sh->reap_mu);
    return r;
}

/* While a replaced writer retires, an upload's rejected status disposes nothing on the new
 * one: the kept list grows past SHELL_REJECTED_KEPT, up to SHELL_REJECTED_ROOM, and is trimmed
 * once the old writer is gone (rejected_trim). Only an upload that finds that room full (a
 * flood) waits in its reader for the reaper. */
int shell_req_upload_may(shell_t *sh)
{
    return sh->n_rejected < SHELL_REJECTED_ROOM || !status_writer_retiring(sh);
}

static void status_writer_renew(shell_t *sh)
{
    shell_req_trace(sh, "status-writer-renew", "-", 0);
    dds_entity_t nw = pdds_writer(sh->pp, PDDS_PROFILE_STATUS);
    if (nw < 0)
        return;
    for (int i = 0; i < sh->n_profiles; i++) {
        const shell_profile_t *p = &sh->profiles[i];
        press_ProfileStatus ps;
        memset(&ps, 0, sizeof ps);
        pdds_strlcpy(ps.press_id, sh->o.press, sizeof ps.press_id);
        pdds_strlcpy(ps.name, p->name, sizeof ps.name);
        pdds_strlcpy(ps.client_id, "press-runtime", sizeof ps.client_id);
        ps.accepted = true;
        ps.reasons = "";
        ps.figures.cycle_time_s = p->fig.cycle_time_s;
        ps.figures.spm = p->fig.spm;
        ps.figures.crank_speed_max_rad_s = p->fig.crank_speed_max_rad_s;
        ps.figures.motor_speed_max_rpm = p->fig.motor_speed_max_rpm;
        ps.figures.motor_torque_peak_Nm = p->fig.motor_torque_peak_Nm;
        ps.figures.motor_torque_rms_Nm = p->fig.motor_torque_rms_Nm;
        ps.figures.force_peak_N = p->fig.force_peak_N;
        ps.figures.force_capacity_ratio = p->fig.force_capacity_ratio;
        dds_write(nw, &ps);
    }
    pthread_mutex_lock(&sh->reap_mu);
    sh->wr_pstatus_old = sh->wr_pstatus;
    pthread_cond_signal(&sh->reap_cv);
    pthread_mutex_unlock(&sh->reap_mu);
    sh->wr_pstatus = nw;
    sh->n_rejected = 0;
    sh->n_forgotten = 0;
}

static int rejected_find(const shell_t *sh, const char *name)
{
    for (int i = 0; i < sh->n_rejected; i++)
        if (strcmp(sh->rejected[i].name, name) == 0)
            return i;
    return -1;
}

static void rejected_drop(shell_t *sh, int i, int forget)
{
    if (forget)
        status_forget(sh, sh->rejected[i].name);
    memmove(&sh->rejected[i], &sh->rejected[i + 1],
            (size_t)(sh->n_rejected - i - 1) * sizeof sh->rejected[0]);
    sh->n_rejected--;
}

void shell_req_status_written(shell_t *sh, const char *name, int accepted)
{
    int i = rejected_find(sh, name);
    if (accepted || shell_find_profile(sh, name) != NULL) {
        /* The instance now belongs to a stored profile: it lives until the profile is
         * deleted. */
        if (i >= 0)
            rejected_drop(sh, i, 0);
        return;
    }
    if (i >= 0)
        rejected_drop(sh, i, 0); /* renewed: moves to the end with a new expiry */
    else if (sh->n_rejected >= SHELL_REJECTED_KEPT &&
             (sh->n_rejected == SHELL_REJECTED_ROOM || !status_writer_retiring(sh)))
        rejected_drop(sh, 0, 1); /* the oldest makes room (shell_req_upload_may) */
    shell_rejected_t *r = &sh->rejected[sh->n_rejected++];
    pdds_strlcpy(r->name, name, sizeof r->name);
    r->expire_s = now_s() + sh->o.status_retention_s;
}

static void rejected_expire(shell_t *sh)
{
    double t = now_s();
    while (sh->n_rejected > 0 && sh->rejected[0].expire_s <= t)
        rejected_drop(sh, 0, 1); /* in order of expiry: the oldest first */
    /* Those kept past SHELL_REJECTED_KEPT while a writer retired, once it is gone. */
    while (sh->n_rejected > SHELL_REJECTED_KEPT && !status_writer_retiring(sh))
        rejected_drop(sh, 0, 1);
}

int shell_req_delete(shell_t *sh, const char *name, char *reason, size_t n)
{
    shell_profile_t *sp = name[0] != '\0' ? shell_find_profile(sh, name) : NULL;
    if (sp == NULL) {
        snprintf(reason, n, "delete refused: no stored profile '%.63s'", name);
        return -1;
    }
    pthread_mutex_lock(&sh->mu);
    int in_use = strcmp(sh->active, name) == 0 || strcmp(sh->queued, name) == 0;
    pthread_mutex_unlock(&sh->mu);
    if (in_use) {
        snprintf(reason, n,
                 "delete refused: '%.63s' is the active or queued profile (select another one "
                 "first)",
                 name);
        return -1;
    }
    if (unlink(sp->path) != 0 && errno != ENOENT) {
        snprintf(reason, n, "delete refused: removing %.120s: %s", sp->path, strerror(errno));
        return -1;
    }
    pthread_mutex_lock(&sh->mu);
    int i = (int)(sp - sh->profiles);
    memmove(&sh->profiles[i], &sh->profiles[i + 1],
            (size_t)(sh->n_profiles - i - 1) * sizeof sh->profiles[0]);
    sh->n_profiles--;
    sh->plist_dirty = 1;
    pthread_mutex_unlock(&sh->mu);
    status_forget(sh, name);
    snprintf(reason, n, "delete accepted: '%.63s' removed from the store", name);
    return 0;
}

void shell_req_publish_list(shell_t *sh)
{
    /* Figures of profiles reloaded at start-up are compiled here once, off the main thread. */
    for (int i = 0; i < sh->n_profiles; i++)
        shell_profile_figures(sh, &sh->profiles[i]);
    static press_ProfileEntry entries[SHELL_MAX_PROFILES];
    press_ProfileList l;
    memset(&l, 0, sizeof l);
    pdds_strlcpy(l.press_id, sh->o.press, sizeof l.press_id);
    pthread_mutex_lock(&sh->mu);
    l.seq = ++sh->plist_seq;
    pdds_strlcpy(l.active_profile, sh->active, sizeof l.active_profile);
    for (int i = 0; i < sh->n_profiles; i++) {
        const shell_profile_t *p = &sh->profiles[i];
        press_ProfileEntry *e = &entries[i];
        memset(e, 0, sizeof *e);
        pdds_strlcpy(e->name, p->name, sizeof e->name);
        e->figures.cycle_time_s = p->fig.cycle_time_s;
        e->figures.spm = p->fig.spm;
        e->figures.crank_speed_max_rad_s = p->fig.crank_speed_max_rad_s;
        e->figures.motor_speed_max_rpm = p->fig.motor_speed_max_rpm;
        e->figures.motor_torque_peak_Nm = p->fig.motor_torque_peak_Nm;
        e->figures.motor_torque_rms_Nm = p->fig.motor_torque_rms_Nm;
        e->figures.force_peak_N = p->fig.force_peak_N;
        e->figures.force_capacity_ratio = p->fig.force_capacity_ratio;
    }
    l.profiles._length = (uint32_t)sh->n_profiles;
    l.profiles._maximum = (uint32_t)sh->n_profiles;
    l.profiles._buffer = entries;
    l.profiles._release = false;
    sh->plist_dirty = 0;
    pthread_mutex_unlock(&sh->mu);
    dds_return_t rc = dds_write(sh->wr_plist, &l);
    if (rc != DDS_RETCODE_OK)
        fprintf(stderr, "press-runtime: ProfileList write: %s\n", dds_strretcode(rc));
}

static void publish_contract(shell_t *sh)
{
    press_ContractInfo c;
    memset(&c, 0, sizeof c);
    pdds_strlcpy(c.press_id, sh->o.press, sizeof c.press_id);
    c.version = press_CONTRACT_VERSION;
    pdds_contract_topics(c.topics, sizeof c.topics);
    dds_write(sh->wr_contract, &c);
}

/* ---- commands held until their sender can hear the answer ---------------------------------
 * A client waits until its PressCommand writer and its CommandResult reader are matched
 * (idl/README.md) and then writes. That the runtime's reader has the command does not mean the
 * runtime's CommandResult writer has matched the client's reader: the two endpoints are
 * announced separately, and under load the second announcement was measured to arrive after
 * the command had been judged and answered, with the writer matched to no reader at all; the
 * answer then reached nobody (volatile topic) and pressctl waited its whole timeout (1 fresh
 * pressctl in 100-600 here). So a command is served only once the writer has matched a
 * CommandResult reader of the sender's participant, or after SHELL_HOLD_S (a sender that
 * reads no answers); in the order taken, so that a sender's commands stay in its order. */

static int guid_eq(const dds_guid_t *a, const dds_guid_t *b)
{
    return memcmp(a->v, b->v, sizeof a->v) == 0;
}

/* Lists the participants of wr's matched readers again when its matched counts changed since
 * the last listing, or wr is another writer than the one listed. */
static void heard_refresh(shell_heard_t *hd, dds_entity_t wr)
{
    dds_publication_matched_status_t st;
    if (hd->wr != wr) {
        hd->wr = wr;
        hd->valid = 0;
    }
    if (dds_get_publication_matched_status(wr, &st) != DDS_RETCODE_OK)
        return;
    if (hd->valid && st.total_count == hd->total && st.current_count == hd->current)
        return;
    dds_instance_handle_t h[SHELL_HEARD_MAX];
    dds_return_t n = dds_get_matched_subscriptions(wr, h, SHELL_HEARD_MAX);
    if (n < 0)
        return;
    hd->all = n > SHELL_HEARD_MAX;
    hd->n = 0;
    for (int i = 0; i < n && i < SHELL_HEARD_MAX; i++) {
        dds_builtintopic_endpoint_t *ep = dds_get_matched_subscription_data(wr, h[i]);
        if (ep == NULL)
            continue;
        hd->pp[hd->n++] = ep->participant_key;
        dds_builtintopic_free_endpoint(ep);
    }
    hd->total = st.total_count;
    hd->current = st.current_count;
    hd->valid = 1;
}

static int heard_by(const shell_heard_t *hd, const dds_guid_t *pp)
{
    if (hd->all)
        return 1;
    for (int i = 0; i < hd->n; i++)
        if (guid_eq(&hd->pp[i], pp))
            return 1;
    return 0;
}

static int held_from(const shell_t *sh, const dds_guid_t *pp)
{
    for (int i = 0; i < sh->n_held; i++)
        if (guid_eq(&sh->held[i].from, pp))
            return 1;
    return 0;
}

void shell_req_command(shell_t *sh, const press_PressCommand *pc, dds_instance_handle_t writer)
{
    shell_req_trace(sh, "command-take", pc->client_id, pc->seq);
    dds_builtintopic_endpoint_t *ep = dds_get_matched_publication_data(sh->rd_cmd, writer);
    if (ep == NULL) {
        shell_nrt_command(sh, pc); /* the sender is gone already: nobody to hear it */
        return;
    }
    dds_guid_t from = ep->participant_key;
    dds_builtintopic_free_endpoint(ep);
    heard_refresh(&sh->heard, sh->wr_result);
    if ((heard_by(&sh->heard, &from) && !held_from(sh, &from)) || sh->n_held == SHELL_HELD_MAX) {
        shell_nrt_command(sh, pc); /* nearly always; or a flood that fills the queue */
        return;
    }
    shell_held_t *h = &sh->held[sh->n_held++];
    h->pc = *pc;
    h->from = from;
    h->expire_s = now_s() + SHELL_HOLD_S;
    shell_req_trace(sh, "command-hold", pc->client_id, pc->seq);
}

void shell_req_release(shell_t *sh)
{
    if (sh->n_held == 0)
        return;
    heard_refresh(&sh->heard, sh->wr_result);
    double t = now_s();
    int k = 0;
    for (int i = 0; i < sh->n_held; i++) {
        shell_held_t *h = &sh->held[i];
        int heard = heard_by(&sh->heard, &h->from);
        if (!heard && h->expire_s > t) {
            sh->held[k++] = *h;
            continue;
        }
        if (!heard && !sh->o.quiet)
            fprintf(stderr,
                    "press-runtime: command seq %u from %.32s served after %.1f s without a "
                    "CommandResult reader of its sender matched: its answer may be lost\n",
                    (unsigned)h->pc.seq, h->pc.client_id, SHELL_HOLD_S);
        shell_req_trace(sh, heard ? "command-heard" : "command-unheard", h->pc.client_id,
                        h->pc.seq);
        shell_nrt_command(sh, &h->pc);
    }
    sh->n_held = k;
}

/* Uploads are answered on ProfileStatus (transient-local, the last status per profile name):
 * a status written before wr_pstatus matched the sender's reader reaches it only as the
 * instance's last value when the match comes, and by then another client's upload of the same
 * name may have replaced it: the sender waits its whole timeout (1 in 500 fresh pressctl
 * uploads from two clients uploading the same two names, lockstep stroking). So an upload
 * stays in its reader, in order, until the sender can hear its status, as commands do. */
int shell_req_upload_heard(shell_t *sh, dds_instance_handle_t writer, const char *client_id,
                           uint32_t seq)
{
    dds_builtintopic_endpoint_t *ep = dds_get_matched_publication_data(sh->rd_upload, writer);
    if (ep == NULL) {
        sh->upload_wait_s = 0.0; /* the sender is gone already: nobody to hear it */
        return 1;
    }
    dds_guid_t from = ep->participant_key;
    dds_builtintopic_free_endpoint(ep);
    heard_refresh(&sh->heard_ps, sh->wr_pstatus);
    int heard = heard_by(&sh->heard_ps, &from);
    double t = now_s();
    if (!heard && sh->upload_wait_s == 0.0) {
        sh->upload_wait_s = t;
        shell_req_trace(sh, "upload-hold", client_id, seq);
    }
    if (!heard && t - sh->upload_wait_s < SHELL_HOLD_S)
        return 0;
    if (sh->upload_wait_s != 0.0)
        shell_req_trace(sh, heard ? "upload-heard" : "upload-unheard", client_id, seq);
    if (!heard && !sh->o.quiet)
        fprintf(stderr,
                "press-runtime: upload seq %u from %.32s served after %.1f s without a "
                "ProfileStatus reader of its sender matched: its answer may be lost\n",
                (unsigned)seq, client_id, SHELL_HOLD_S);
    sh->upload_wait_s = 0.0;
    return 1;
}

/* When the cycle is pinned (--cpu): the calling thread onto every other CPU the process may
 * use. `what` names it in the warning of a failure. */
static void off_cycle_cpu(shell_t *sh, const char *what)
{
    if (sh->o.cpu < 0)
        return;
    cpu_set_t set;
    if (sched_getaffinity(0, sizeof set, &set) != 0)
        return;
    /* The main thread may already be on the others (lockstep --cpu); ask the process's mask. */
    cpu_set_t all;
    CPU_ZERO(&all);
    for (int c = 0; c < CPU_SETSIZE && c < (int)sysconf(_SC_NPROCESSORS_CONF); c++)
        CPU_SET((size_t)c, &all);
    CPU_CLR((size_t)sh->o.cpu, &all);
    if (CPU_COUNT(&all) > 0)
        pdds_move_thread(what, &all);
}

/* SCHED_FIFO at --request-prio (else, or where not permitted, normal priority) and off the
 * cycle's CPU. */
static void req_placement(shell_t *sh)
{
    struct sched_param sp = {.sched_priority = sh->o.request_prio};
    sh->req_fifo =
        sp.sched_priority > 0 && pthread_setschedparam(pthread_self(), SCHED_FIFO, &sp) == 0;
    if (!sh->req_fifo) {
        if (sp.sched_priority > 0 && !sh->o.quiet)
            fprintf(stderr,
                    "press-runtime: warning: SCHED_FIFO priority %d for the request thread not "
                    "permitted; normal priority\n",
                    sp.sched_priority);
        sp.sched_priority = 0;
        pthread_setschedparam(pthread_self(), SCHED_OTHER, &sp);
    }
    off_cycle_cpu(sh, "press-runtime (requests)");
}

static void *req_main(void *arg)
{
    shell_t *sh = arg;
    req_placement(sh);
    publish_contract(sh);
    shell_req_publish_list(sh);
    while (!atomic_load(&sh->stop)) {
        dds_attach_t hit[4];
        dds_waitset_wait(sh->req_ws, hit, 4, DDS_MSECS(REQ_EVENT_POLL_MS));
        dds_take_guardcondition(sh->req_guard, &(bool){false});
        double cpu0 = thread_cpu_s();
        shell_nrt_requests(sh);
        rejected_expire(sh);
        /* Not while the previous one retires (one old writer at most): uploads, expiries and
         * deletes go on disposing on the current one meanwhile. */
        if (sh->n_forgotten >= SHELL_RENEW_AFTER && !status_writer_retiring(sh))
            status_writer_renew(sh);
        if (sh->plist_dirty)
            shell_req_publish_list(sh);
        if (sh->req_busy) {
            struct timespec ms = {0, 5000000L}; /* a flood: 16 commands per 5 ms at most */
            nanosleep(&ms, NULL);
        } else if (sh->uploads_held || sh->upload_wait_s != 0.0) {
            /* Uploads wait in their reader (its data keeps the waitset triggered): for the
             * reaper (a flood) or for their sender's reader to match. */
            struct timespec ms = {0, 1000000L};
            nanosleep(&ms, NULL);
        } else if (sh->req_fifo && thread_cpu_s() - cpu0 > REQ_FIFO_SLICE_S) {
            /* At SCHED_FIFO a pass that used much CPU (large uploads one after another) is
             * followed by as long a rest, up to REQ_FIFO_REST_MAX_S: normal-priority threads of
             * this CPU (the main thread's PressState) get at least half of it. CPU time, not
             * wall time: a pass the cycle or DDS's receive thread preempted rests no longer. */
            double rest = thread_cpu_s() - cpu0;
            rest = rest < REQ_FIFO_REST_MAX_S ? rest : REQ_FIFO_REST_MAX_S;
            struct timespec d = {0, (long)(rest * 1e9)};
            nanosleep(&d, NULL);
        }
    }
    return NULL;
}

int shell_req_start(shell_t *sh)
{
    sh->trace_req = getenv("PRESS_TRACE_REQUESTS") != NULL;
    sh->wr_plist = pdds_writer(sh->pp, PDDS_PROFILE_LIST);
    sh->wr_contract = pdds_writer(sh->pp, PDDS_CONTRACT);
    sh->req_ws = dds_create_waitset(sh->pp);
    sh->req_guard = dds_create_guardcondition(sh->pp);
    if (sh->wr_plist < 0 || sh->wr_contract < 0 || sh->req_ws < 0 || sh->req_guard < 0) {
        fprintf(stderr, "press-runtime: request thread's DDS entities: %s\n",
                dds_strretcode(sh->wr_plist < 0 ? sh->wr_plist : sh->wr_contract));
        return -1;
    }
    dds_set_status_mask(sh->rd_cmd, DDS_DATA_AVAILABLE_STATUS);
    dds_set_status_mask(sh->rd_upload, DDS_DATA_AVAILABLE_STATUS);
    dds_waitset_attach(sh->req_ws, sh->rd_cmd, sh->rd_cmd);
    dds_waitset_attach(sh->req_ws, sh->rd_upload, sh->rd_upload);
    dds_waitset_attach(sh->req_ws, sh->req_guard, sh->req_guard);
    pthread_attr_t a;
    pthread_attr_init(&a);
    pthread_attr_setinheritsched(&a, PTHREAD_EXPLICIT_SCHED);
    pthread_attr_setschedpolicy(&a, SCHED_OTHER);
    struct sched_param sp = {.sched_priority = 0};
    pthread_attr_setschedparam(&a, &sp);
    /* The reaper first, at start-up (a thread made later would map, and under mlockall lock,
     * its stack in the middle of the run), with a small stack: it only waits and deletes. */
    pthread_mutex_init(&sh->reap_mu, NULL);
    pthread_cond_init(&sh->reap_cv, NULL);
    pthread_attr_t ra;
    pthread_attr_init(&ra);
    pthread_attr_setinheritsched(&ra, PTHREAD_EXPLICIT_SCHED);
    pthread_attr_setschedpolicy(&ra, SCHED_OTHER);
    pthread_attr_setschedparam(&ra, &sp);
    pthread_attr_setstacksize(&ra, REAP_STACK_BYTES);
    int e = pthread_create(&sh->reap_thread, &ra, reap_main, sh);
    pthread_attr_destroy(&ra);
    if (e == 0) {
        sh->reap_started = 1;
        e = pthread_create(&sh->req_thread, &a, req_main, sh);
    }
    pthread_attr_destroy(&a);
    if (e != 0) {
        fprintf(stderr, "press-runtime: request thread: %s\n", strerror(e));
        return -1;
    }
    sh->req_started = 1;
    return 0;
}

void shell_req_stop(shell_t *sh)
{
    if (sh->req_started) {
        atomic_store(&sh->stop, 1);
        dds_set_guardcondition(sh->req_guard, true);
        pthread_join(sh->req_thread, NULL);
        sh->req_started = 0;
    }
    if (!sh->reap_started)
        return;
    /* The reaper deletes a writer it still has (waiting for its acknowledgements, up to
     * RETIRE_S), then ends. */
    pthread_mutex_lock(&sh->reap_mu);
    sh->reap_stop = 1;
    pthread_cond_signal(&sh->reap_cv);
    pthread_mutex_unlock(&sh->reap_mu);
    pthread_join(sh->reap_thread, NULL);
    sh->reap_started = 0;
}
