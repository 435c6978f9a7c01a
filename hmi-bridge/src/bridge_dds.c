/* bridge_dds: the bridge's DDS side. One thread waits on a waitset (no listeners: the data is
 * taken on this thread, never inside a writer's dds_write or on Cyclone's receive thread), takes
 * every sample, keeps the latest view and a short trace for the plots of each press it serves
 * (samples are sorted by their press_id; those of other presses are dropped), and completes the
 * commands and uploads that HTTP threads are waiting for.
 *
 * Several presses: the readers take every press's samples (under DDS Security they are in the
 * partitions of all the presses served); each press has its own PressCommand and ProfileUpload
 * writer, which under security is in that press's partition only, so a command for one press is
 * not even delivered to another press's runtime (on an open domain every runtime receives it and
 * ignores a press_id that is not its own). */
#include <errno.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>
#include <unistd.h>

#include "bridge.h"

/* The DDS thread sleeps this long after each round of takes, so that 1 kHz PressState wakes it
 * at most ~250 times a second (the trace's samples in between wait in its reader's history). */
#define BRIDGE_DDS_NAP_NS 4000000L

double bridge_now_s(void)
{
    struct timespec ts;
    clock_gettime(CLOCK_MONOTONIC, &ts);
    return (double)ts.tv_sec + 1e-9 * (double)ts.tv_nsec;
}

/* The served press a sample belongs to, or NULL. */
static bridge_press_t *ours(bridge_dds_t *d, const char *press_id)
{
    for (int k = 0; k < d->n_presses; k++)
        if (strcmp(press_id, d->press[k].id) == 0)
            return &d->press[k];
    return NULL;
}

int bridge_dds_press_index(const bridge_dds_t *d, const char *press_id)
{
    if (press_id == NULL || press_id[0] == '\0')
        return 0;
    for (int k = 0; k < d->n_presses; k++)
        if (strcmp(press_id, d->press[k].id) == 0)
            return k;
    return -1;
}

/* The trace reader's filter: the PressState of every BRIDGE_TRACE_EVERY_CYCLES-th cycle of the
 * runtime's own count, so that the trace is evenly spaced in the press's time whenever the
 * bridge's thread runs, and its history (BRIDGE_STATE_DEPTH samples) holds that many times as
 * long a stretch of the press. */
static bool trace_cycle(const void *sample, void *arg)
{
    (void)arg;
    return ((const press_PressState *)sample)->cycle % BRIDGE_TRACE_EVERY_CYCLES == 0;
}

/* The newest PressState (the view): the topic's own history, the last sample. */
static void take_state(bridge_dds_t *d)
{
    enum { N = 8 };
    press_PressState s[N];
    void *buf[N];
    dds_sample_info_t si[N];
    for (int i = 0; i < N; i++)
        buf[i] = &s[i];
    dds_return_t n = dds_take(d->rd_state, buf, si, N, N);
    for (int i = 0; i < n; i++) {
        bridge_press_t *pr = si[i].valid_data ? ours(d, s[i].press_id) : NULL;
        if (pr == NULL)
            continue;
        pthread_mutex_lock(&d->lock);
        pr->view.state = s[i];
        pr->view.have_state = true;
        pr->view.state_rx_s = bridge_now_s();
        pr->view.version++;
        pthread_mutex_unlock(&d->lock);
    }
}

/* The trace: every sample the trace reader holds (its history keeps BRIDGE_STATE_DEPTH of
 * them, BRIDGE_STATE_DEPTH x BRIDGE_TRACE_EVERY_CYCLES cycles of the press, 4.1 s at 1 kHz), so a
 * late wake-up of this thread loses no point (it used to keep the newest sample of each
 * wake-up: one late by 20 ms left a 20 ms hole in the plot). Taken in batches of N. */
static void take_trace(bridge_dds_t *d)
{
    enum { N = 64 };
    static press_PressState s[N]; /* one DDS thread; 64 samples are too large for its stack */
    void *buf[N];
    dds_sample_info_t si[N];
    for (int i = 0; i < N; i++)
        buf[i] = &s[i];
    dds_return_t n;
    while ((n = dds_take(d->rd_trace, buf, si, N, N)) > 0) {
        pthread_mutex_lock(&d->lock);
        for (int i = 0; i < n; i++) {
            bridge_press_t *pr = si[i].valid_data ? ours(d, s[i].press_id) : NULL;
            if (pr == NULL)
                continue;
            bridge_trace_point_t *p = &pr->trace[pr->trace_head % BRIDGE_TRACE_LEN];
            p->cycle = s[i].cycle;
            p->t_s = s[i].time_s;
            p->h_cmd_m = s[i].ram_height_cmd_m;
            p->h_act_m = s[i].ram_height_act_m;
            p->tau_ff_Nm = s[i].motor_torque_ff_Nm;
            p->tau_act_Nm = s[i].motor_torque_act_Nm;
            p->force_est_N = s[i].force_est_N;
            p->force_act_N = pr->view.have_truth ? pr->view.truth.forming_force_N : NAN;
            p->force_h_m = pr->view.have_truth ? pr->view.truth.ram_height_m : NAN;
            pr->trace_head++;
        }
        pthread_mutex_unlock(&d->lock);
        if (n < N)
            break;
    }
}

static void take_truth(bridge_dds_t *d)
{
    enum { N = 8 };
    press_PlantTruth s[N];
    void *buf[N];
    dds_sample_info_t si[N];
    for (int i = 0; i < N; i++)
        buf[i] = &s[i];
    dds_return_t n = dds_take(d->rd_truth, buf, si, N, N);
    for (int i = 0; i < n; i++) {
        bridge_press_t *pr = si[i].valid_data ? ours(d, s[i].press_id) : NULL;
        if (pr == NULL)
            continue;
        pthread_mutex_lock(&d->lock);
        pr->view.truth = s[i];
        pr->view.have_truth = true;
        pr->view.truth_rx_s = bridge_now_s();
        pthread_mutex_unlock(&d->lock);
    }
}

static void take_status(bridge_dds_t *d)
{
    enum { N = 4 };
    press_RuntimeStatus s[N];
    void *buf[N];
    dds_sample_info_t si[N];
    for (int i = 0; i < N; i++)
        buf[i] = &s[i];
    dds_return_t n = dds_take(d->rd_status, buf, si, N, N);
    for (int i = 0; i < n; i++) {
        bridge_press_t *pr = si[i].valid_data ? ours(d, s[i].press_id) : NULL;
        if (pr == NULL)
            continue;
        pthread_mutex_lock(&d->lock);
        pr->view.status = s[i];
        pr->view.have_status = true;
        pr->view.status_rx_s = bridge_now_s();
        pr->view.version++;
        pthread_mutex_unlock(&d->lock);
    }
}

static void take_alarms(bridge_dds_t *d)
{
    enum { N = 16 };
    press_Alarm s[N];
    void *buf[N];
    dds_sample_info_t si[N];
    for (int i = 0; i < N; i++)
        buf[i] = &s[i];
    dds_return_t n;
    while ((n = dds_take(d->rd_alarm, buf, si, N, N)) > 0) {
        pthread_mutex_lock(&d->lock);
        for (int i = 0; i < n; i++) {
            bridge_press_t *pr = si[i].valid_data ? ours(d, s[i].press_id) : NULL;
            if (pr == NULL)
                continue;
            bridge_alarm_rec_t *a = &pr->view.alarms[pr->view.n_alarms % BRIDGE_ALARMS_KEPT];
            a->seq = s[i].seq;
            a->cycle = s[i].cycle;
            a->code = s[i].code;
            a->severity = (int)s[i].severity;
            a->active = s[i].active;
            pdds_strlcpy(a->message, s[i].message, sizeof a->message);
            pr->view.n_alarms++;
            pr->view.version++;
        }
        pthread_mutex_unlock(&d->lock);
    }
}

static void copy_profile_status(bridge_profile_rec_t *r, const press_ProfileStatus *s)
{
    r->valid = true;
    pdds_strlcpy(r->name, s->name, sizeof r->name);
    pdds_strlcpy(r->client_id, s->client_id, sizeof r->client_id);
    r->seq = s->seq;
    r->accepted = s->accepted;
    pdds_strlcpy(r->reasons, s->reasons != NULL ? s->reasons : "", sizeof r->reasons);
    r->figures = s->figures;
}

static void take_profile_status(bridge_dds_t *d)
{
    void *buf[1] = {NULL};
    dds_sample_info_t si;
    dds_return_t n;
    /* ProfileStatus carries an unbounded string: take with a loan. */
    while ((n = dds_take(d->rd_pstatus, buf, &si, 1, 1)) > 0) {
        const press_ProfileStatus *s = buf[0];
        bridge_press_t *pr = si.valid_data ? ours(d, s->press_id) : NULL;
        if (pr != NULL) {
            pthread_mutex_lock(&d->lock);
            copy_profile_status(&pr->view.profile, s);
            pr->view.version++;
            if (strcmp(s->client_id, d->client_id) == 0) {
                for (int i = 0; i < BRIDGE_PENDING_MAX; i++) {
                    bridge_pending_t *p = &d->pending[i];
                    if (p->in_use && !p->done && p->is_upload && p->seq == s->seq &&
                        &d->press[p->press] == pr && strcmp(p->name, s->name) == 0) {
                        copy_profile_status(p->profile, s);
                        p->done = true;
                        pthread_cond_broadcast(&d->answered);
                    }
                }
            }
            pthread_mutex_unlock(&d->lock);
        }
        dds_return_loan(d->rd_pstatus, buf, n);
        buf[0] = NULL;
    }
}

static void take_results(bridge_dds_t *d)
{
    enum { N = 8 };
    press_CommandResult s[N];
    void *buf[N];
    dds_sample_info_t si[N];
    for (int i = 0; i < N; i++)
        buf[i] = &s[i];
    dds_return_t n;
    while ((n = dds_take(d->rd_result, buf, si, N, N)) > 0) {
        pthread_mutex_lock(&d->lock);
        for (int i = 0; i < n; i++) {
            bridge_press_t *pr = si[i].valid_data ? ours(d, s[i].press_id) : NULL;
            if (pr == NULL || strcmp(s[i].client_id, d->client_id) != 0)
                continue;
            /* Only the addressed press's runtime answers a request. */
            for (int k = 0; k < BRIDGE_PENDING_MAX; k++) {
                bridge_pending_t *p = &d->pending[k];
                if (p->in_use && !p->done && !p->is_upload && p->seq == s[i].seq &&
                    &d->press[p->press] == pr) {
                    p->cmd.seq = s[i].seq;
                    p->cmd.accepted = s[i].accepted;
                    pdds_strlcpy(p->cmd.reason, s[i].reason, sizeof p->cmd.reason);
                    p->cmd.axis_state = s[i].axis_state;
                    p->done = true;
                    pthread_cond_broadcast(&d->answered);
                }
            }
        }
        pthread_mutex_unlock(&d->lock);
    }
}

static void take_profile_list(bridge_dds_t *d)
{
    void *buf[1] = {NULL};
    dds_sample_info_t si;
    dds_return_t n;
    /* ProfileList carries a sequence: take with a loan. */
    while ((n = dds_take(d->rd_plist, buf, &si, 1, 1)) > 0) {
        const press_ProfileList *l = buf[0];
        bridge_press_t *pr = si.valid_data ? ours(d, l->press_id) : NULL;
        if (pr != NULL) {
            pthread_mutex_lock(&d->lock);
            uint32_t k = l->profiles._length < press_PROFILE_LIST_MAX ? l->profiles._length
                                                                      : press_PROFILE_LIST_MAX;
            for (uint32_t i = 0; i < k; i++)
                pdds_strlcpy(pr->view.plist[i], l->profiles._buffer[i].name,
                             sizeof pr->view.plist[i]);
            pr->view.n_plist = k;
            pr->view.have_plist = true;
            pr->view.version++;
            pthread_mutex_unlock(&d->lock);
        }
        dds_return_loan(d->rd_plist, buf, n);
        buf[0] = NULL;
    }
}

static void *dds_thread(void *arg)
{
    bridge_dds_t *d = arg;
    const struct timespec nap = {0, BRIDGE_DDS_NAP_NS};
    while (__atomic_load_n(&d->running, __ATOMIC_ACQUIRE)) {
        /* Wakes when any reader holds data, or after 100 ms to look at the stop flag. */
        dds_waitset_wait(d->waitset, NULL, 0, DDS_MSECS(100));
        take_truth(d);
        take_state(d);
        take_trace(d);
        take_status(d);
        take_alarms(d);
        take_profile_status(d);
        take_results(d);
        take_profile_list(d);
        nanosleep(&nap, NULL);
    }
    return NULL;
}

static dds_return_t attach(bridge_dds_t *d, dds_entity_t rd)
{
    dds_entity_t cond = dds_create_readcondition(rd, DDS_ANY_STATE);
    if (cond < 0)
        return cond;
    return dds_waitset_attach(d->waitset, cond, rd);
}

bridge_err_t bridge_dds_init(bridge_dds_t *d, const bridge_config_t *cfg)
{
    memset(d, 0, sizeof *d);
    d->cfg = cfg;
    d->n_presses = cfg->n_presses;
    for (int k = 0; k < d->n_presses; k++)
        pdds_strlcpy(d->press[k].id, cfg->presses[k], sizeof d->press[k].id);
    snprintf(d->client_id, sizeof d->client_id, "hmi-bridge-%ld", (long)getpid());
    d->pp = pdds_participant(cfg->domain);
    if (d->pp < 0) {
        fprintf(stderr, "press-hmi-bridge: DDS participant on domain %d: %s\n", cfg->domain,
                dds_strretcode(d->pp));
        return BRIDGE_E_DDS;
    }
    struct {
        dds_entity_t *e;
        pdds_topic_t t;
        bool reader;
    } ents[] = {
        {&d->rd_state, PDDS_PRESS_STATE, true}, {&d->rd_status, PDDS_RUNTIME_STATUS, true},
        {&d->rd_alarm, PDDS_ALARM, true},       {&d->rd_pstatus, PDDS_PROFILE_STATUS, true},
        {&d->rd_truth, PDDS_PLANT_TRUTH, true}, {&d->rd_result, PDDS_COMMAND_RESULT, true},
        {&d->rd_plist, PDDS_PROFILE_LIST, true},
    };
    d->waitset = dds_create_waitset(d->pp);
    if (d->waitset < 0)
        goto err_dds;
    for (size_t i = 0; i < sizeof ents / sizeof ents[0]; i++) {
        *ents[i].e = ents[i].reader ? pdds_reader(d->pp, ents[i].t) : pdds_writer(d->pp, ents[i].t);
        if (*ents[i].e < 0) {
            fprintf(stderr, "press-hmi-bridge: %s on %s: %s\n",
                    ents[i].reader ? "reader" : "writer", pdds_topic_name(ents[i].t),
                    dds_strretcode(*ents[i].e));
            goto err_dds;
        }
        if (ents[i].reader && attach(d, *ents[i].e) < 0)
            goto err_dds;
    }
    /* The readers above are in every served press's partition (pdds_set_presses); each press's
     * writers in its own, then the readers' set is restored for whatever is created later. */
    for (int k = 0; k < d->n_presses; k++) {
        const char *id = d->press[k].id;
        pdds_set_press(id);
        d->wr_cmd[k] = pdds_writer(d->pp, PDDS_PRESS_COMMAND);
        d->wr_upload[k] = d->wr_cmd[k] < 0 ? d->wr_cmd[k] : pdds_writer(d->pp, PDDS_PROFILE_UPLOAD);
        const char *ps[BRIDGE_PRESSES_MAX];
        for (int j = 0; j < d->n_presses; j++)
            ps[j] = d->press[j].id;
        pdds_set_presses(ps, d->n_presses);
        if (d->wr_cmd[k] < 0 || d->wr_upload[k] < 0) {
            dds_return_t e = d->wr_cmd[k] < 0 ? d->wr_cmd[k] : d->wr_upload[k];
            fprintf(stderr, "press-hmi-bridge: writer on %s for press %s: %s\n",
                    pdds_topic_name(d->wr_cmd[k] < 0 ? PDDS_PRESS_COMMAND : PDDS_PROFILE_UPLOAD),
                    id, dds_strretcode(e));
            goto err_dds;
        }
    }
    /* PressState again for the trace: a reader of its own with a deep history of every
     * BRIDGE_TRACE_EVERY_CYCLES-th cycle (take_trace says why). */
    d->rd_trace =
        pdds_reader_filtered(d->pp, PDDS_PRESS_STATE, BRIDGE_STATE_DEPTH, trace_cycle, NULL);
    if (d->rd_trace < 0) {
        fprintf(stderr, "press-hmi-bridge: trace reader on %s: %s\n",
                pdds_topic_name(PDDS_PRESS_STATE), dds_strretcode(d->rd_trace));
        goto err_dds;
    }
    if (attach(d, d->rd_trace) < 0)
        goto err_dds;
    pthread_condattr_t ca;
    pthread_condattr_init(&ca);
    pthread_condattr_setclock(&ca, CLOCK_MONOTONIC);
    pthread_cond_init(&d->answered, &ca);
    pthread_condattr_destroy(&ca);
    pthread_mutex_init(&d->lock, NULL);
    d->running = true;
    if (pthread_create(&d->thread, NULL, dds_thread, d) != 0) {
        d->running = false;
        goto err_thread;
    }
    return BRIDGE_OK;

err_thread:
    pthread_mutex_destroy(&d->lock);
    pthread_cond_destroy(&d->answered);
err_dds:
    dds_delete(d->pp);
    d->pp = 0;
    return BRIDGE_E_DDS;
}

void bridge_dds_fini(bridge_dds_t *d)
{
    if (d->pp <= 0)
        return;
    __atomic_store_n(&d->running, false, __ATOMIC_RELEASE);
    dds_waitset_set_trigger(d->waitset, true);
    pthread_join(d->thread, NULL);
    dds_delete(d->pp);
    d->pp = 0;
    pthread_mutex_destroy(&d->lock);
    pthread_cond_destroy(&d->answered);
}

int bridge_dds_snapshot(bridge_dds_t *d, int press, bridge_view_t *out,
                        bridge_trace_point_t *points, int max_points, uint64_t *trace_from)
{
    int n = 0;
    const bridge_press_t *pr = &d->press[press];
    pthread_mutex_lock(&d->lock);
    *out = pr->view;
    out->now_s = bridge_now_s();
    if (points != NULL && trace_from != NULL) {
        uint64_t from = *trace_from;
        /* Points overwritten in the ring are gone; so are those beyond max_points (the oldest
         * are skipped: the newest matter most). */
        if (pr->trace_head - from > BRIDGE_TRACE_LEN)
            from = pr->trace_head - BRIDGE_TRACE_LEN;
        if (pr->trace_head - from > (uint64_t)max_points)
            from = pr->trace_head - (uint64_t)max_points;
        for (uint64_t i = from; i < pr->trace_head; i++)
            points[n++] = pr->trace[i % BRIDGE_TRACE_LEN];
        *trace_from = pr->trace_head;
    }
    pthread_mutex_unlock(&d->lock);
    return n;
}

int bridge_dds_trace(bridge_dds_t *d, int press, bridge_trace_point_t *points, int max_points,
                     uint64_t *trace_from, uint64_t *lost)
{
    int n = 0;
    const bridge_press_t *pr = &d->press[press];
    pthread_mutex_lock(&d->lock);
    uint64_t from = *trace_from;
    *lost = 0;
    /* Oldest first, so that a client behind catches up in order; only points the ring has
     * overwritten are lost (counted, for the page to break its line there). */
    if (pr->trace_head - from > BRIDGE_TRACE_LEN) {
        *lost = pr->trace_head - BRIDGE_TRACE_LEN - from;
        from = pr->trace_head - BRIDGE_TRACE_LEN;
    }
    for (; from < pr->trace_head && n < max_points; from++)
        points[n++] = pr->trace[from % BRIDGE_TRACE_LEN];
    *trace_from = from;
    pthread_mutex_unlock(&d->lock);
    return n;
}

uint64_t bridge_dds_trace_head(bridge_dds_t *d, int press)
{
    pthread_mutex_lock(&d->lock);
    uint64_t h = d->press[press].trace_head;
    pthread_mutex_unlock(&d->lock);
    return h;
}

int bridge_dds_summaries(bridge_dds_t *d, bridge_press_summary_t out[BRIDGE_PRESSES_MAX])
{
    double now = bridge_now_s();
    pthread_mutex_lock(&d->lock);
    for (int k = 0; k < d->n_presses; k++) {
        const bridge_view_t *v = &d->press[k].view;
        bridge_press_summary_t *o = &out[k];
        memset(o, 0, sizeof *o);
        pdds_strlcpy(o->id, d->press[k].id, sizeof o->id);
        o->have_status = v->have_status;
        if (v->have_status) {
            o->status_age_s = now - v->status_rx_s;
            o->axis = v->status.axis_state;
            o->homed = v->status.homed;
            o->stroke_count = v->status.stroke_count;
            o->active_alarms = v->status.n_alarms;
        }
    }
    pthread_mutex_unlock(&d->lock);
    return d->n_presses;
}

/* Absolute CLOCK_MONOTONIC deadline timeout_ms from now. */
static struct timespec deadline_after(int timeout_ms)
{
    struct timespec ts;
    clock_gettime(CLOCK_MONOTONIC, &ts);
    long long ns = (long long)ts.tv_nsec + (long long)timeout_ms * 1000000LL;
    ts.tv_sec += (time_t)(ns / 1000000000LL);
    ts.tv_nsec = (long)(ns % 1000000000LL);
    return ts;
}

static int ms_left(const struct timespec *deadline)
{
    struct timespec now;
    clock_gettime(CLOCK_MONOTONIC, &now);
    long long ms = (long long)(deadline->tv_sec - now.tv_sec) * 1000LL +
                   (deadline->tv_nsec - now.tv_nsec) / 1000000LL;
    return ms > 0 ? (int)ms : 0;
}

/* Waits (up to the deadline) until the runtime's reader of `wr` and writer of the answer topic
 * are matched; an answer to a request sent earlier would be lost (both topics are volatile).
 * When the bridge serves several presses, matched endpoints may be another press's runtime (on
 * an open domain every runtime is in the default partition), so it also waits for a
 * RuntimeStatus of the addressed press: a press whose runtime is not up is told at once. */
static bridge_err_t wait_runtime(bridge_dds_t *d, int press, dds_entity_t wr,
                                 dds_entity_t rd_answer, const struct timespec *deadline)
{
    if (pdds_wait_matched_writer(wr, 1, ms_left(deadline)) != DDS_RETCODE_OK ||
        pdds_wait_matched_reader(rd_answer, 1, ms_left(deadline)) != DDS_RETCODE_OK)
        return BRIDGE_E_NO_RUNTIME;
    if (d->n_presses < 2)
        return BRIDGE_OK;
    const struct timespec step = {0, 20000000L}; /* 20 ms; RuntimeStatus comes at 10 Hz */
    for (;;) {
        pthread_mutex_lock(&d->lock);
        bool seen = d->press[press].view.have_status;
        pthread_mutex_unlock(&d->lock);
        if (seen)
            return BRIDGE_OK;
        if (ms_left(deadline) <= 0)
            return BRIDGE_E_NO_RUNTIME;
        nanosleep(&step, NULL);
    }
}

/* Takes a free pending slot (under the lock). */
static bridge_pending_t *claim(bridge_dds_t *d, int press, bool is_upload, const char *name)
{
    for (int i = 0; i < BRIDGE_PENDING_MAX; i++) {
        bridge_pending_t *p = &d->pending[i];
        if (!p->in_use) {
            memset(p, 0, sizeof *p);
            p->in_use = true;
            p->is_upload = is_upload;
            p->press = press;
            p->seq = ++d->next_seq;
            pdds_strlcpy(p->name, name, sizeof p->name);
            return p;
        }
    }
    return NULL;
}

/* Waits for the DDS thread to complete `p` (under the lock). */
static bridge_err_t await(bridge_dds_t *d, bridge_pending_t *p, const struct timespec *deadline)
{
    while (!p->done) {
        int rc = pthread_cond_timedwait(&d->answered, &d->lock, deadline);
        if (rc == ETIMEDOUT && !p->done)
            return BRIDGE_E_TIMEOUT;
    }
    return BRIDGE_OK;
}

bridge_err_t bridge_dds_command(bridge_dds_t *d, int press, const bridge_cmd_t *cmd, int timeout_ms,
                                bridge_cmd_result_t *out)
{
    memset(out, 0, sizeof *out);
    struct timespec deadline = deadline_after(timeout_ms);
    bridge_err_t rc = wait_runtime(d, press, d->wr_cmd[press], d->rd_result, &deadline);
    if (rc != BRIDGE_OK)
        return rc;
    pthread_mutex_lock(&d->lock);
    bridge_pending_t *p = claim(d, press, false, "");
    pthread_mutex_unlock(&d->lock);
    if (p == NULL)
        return BRIDGE_E_BUSY;

    press_PressCommand c;
    memset(&c, 0, sizeof c);
    pdds_strlcpy(c.press_id, d->press[press].id, sizeof c.press_id);
    pdds_strlcpy(c.client_id, d->client_id, sizeof c.client_id);
    c.seq = p->seq;
    c.kind = cmd->kind;
    c.count = cmd->count;
    c.continuous = cmd->continuous;
    pdds_strlcpy(c.name, cmd->name, sizeof c.name);
    out->seq = c.seq;
    dds_return_t w = dds_write(d->wr_cmd[press], &c);

    pthread_mutex_lock(&d->lock);
    rc = w < 0 ? BRIDGE_E_DDS : await(d, p, &deadline);
    if (rc == BRIDGE_OK)
        *out = p->cmd;
    p->in_use = false;
    pthread_mutex_unlock(&d->lock);
    return rc;
}

bridge_err_t bridge_dds_upload(bridge_dds_t *d, int press, const char *name, const char *text,
                               bool activate, int timeout_ms, bridge_profile_rec_t *out)
{
    memset(out, 0, sizeof *out);
    struct timespec deadline = deadline_after(timeout_ms);
    bridge_err_t rc = wait_runtime(d, press, d->wr_upload[press], d->rd_pstatus, &deadline);
    if (rc != BRIDGE_OK)
        return rc;
    pthread_mutex_lock(&d->lock);
    bridge_pending_t *p = claim(d, press, true, name);
    if (p != NULL)
        p->profile = out;
    pthread_mutex_unlock(&d->lock);
    if (p == NULL)
        return BRIDGE_E_BUSY;

    press_ProfileUpload u;
    memset(&u, 0, sizeof u);
    pdds_strlcpy(u.press_id, d->press[press].id, sizeof u.press_id);
    pdds_strlcpy(u.name, name, sizeof u.name);
    pdds_strlcpy(u.client_id, d->client_id, sizeof u.client_id);
    u.seq = p->seq;
    u.activate = activate;
    u.text = (char *)text; /* the writer serialises it; it is not modified */
    out->seq = u.seq;
    dds_return_t w = dds_write(d->wr_upload[press], &u);

    pthread_mutex_lock(&d->lock);
    rc = w < 0 ? BRIDGE_E_DDS : await(d, p, &deadline);
    p->in_use = false;
    p->profile = NULL;
    pthread_mutex_unlock(&d->lock);
    return rc;
}
