/* The hostile-input scenario of test_fault_cell (issue 10, item 5): while the cell runs the soft
 * motion continuously in realtime mode, a client sends every kind of bad input it can:
 *   - each file of tests/faults/corpus/profiles/ (wrong types, NaN and Infinity, numbers that
 *     overflow, negative and enormous values, unterminated strings, deep nesting, embedded NUL,
 *     invalid UTF-8, trailing garbage...), uploaded with activate set;
 *   - generated ones: 100,000 levels of nesting, 200,000-element and 120,000-number arrays, a
 *     text just over the 1 MiB limit and one of 8 MiB;
 *   - valid profiles under hostile names (path traversal, '/', a leading dot, empty, 64 chars);
 *   - an invalid upload under the name of a stored profile;
 *   - commands in the wrong state, unknown command kinds, absurd stroke counts, unknown names;
 *   - commands and uploads for another press id;
 *   - a flood of 3000 commands as fast as the writer takes them.
 * Every upload and command must be refused with a reason, the runtime must stay up and
 * answering, the axis must stay in SynchronizedMotion with no alarm, strokes must keep
 * completing at the profile's rate, the active profile and the store must be unchanged, and the
 * cycle must not stall (frames lost and overruns over the phase are printed; a stall of three
 * cycles would trip the watchdog). */
#include <dirent.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <unistd.h>

#include "faults/fx.h"
#include "press/fileio.h"

#define MAX_TEXT (9 * 1024 * 1024)

/* The cycle counter over the hostile phase, sampled from RuntimeStatus (10 Hz) between the
 * hostile requests: the lowest cycle rate over any window of at least 0.5 s. */
typedef struct pace {
    double t0;
    unsigned long long c0;
    double min_rate; /* cycles per second */
    int windows;
} pace_t;

static void pace_sample(pace_t *p, fx_t *fx)
{
    client_poll_status(&fx->cl);
    double t = fx_now_s();
    unsigned long long c = fx->cl.status.stats.cycles;
    if (p->t0 == 0.0) {
        p->t0 = t, p->c0 = c, p->min_rate = 1e300;
        return;
    }
    if (t - p->t0 >= 0.5) {
        double rate = (double)(c - p->c0) / (t - p->t0);
        if (rate < p->min_rate)
            p->min_rate = rate;
        p->windows++;
        p->t0 = t, p->c0 = c;
    }
}

typedef struct hostile {
    fx_t *fx;
    pace_t pace;
    int sent, refused;
    int wrongly_accepted;
    char accepted_list[2048];
} hostile_t;

static char *read_source(fx_t *fx, const char *rel, size_t *len)
{
    char path[1024], err[512], *text = NULL;
    snprintf(path, sizeof path, "%s/%s", fx->src, rel);
    FX_CHECK(fx, fio_read_file(path, MAX_TEXT, &text, len, err, sizeof err) == 0, "%s", err);
    return text;
}

/* Uploads text under name (activate set) and expects a refusal with a reason. */
static void expect_rejected(hostile_t *h, const char *what, const char *name, const char *text)
{
    static client_upload_result_t r;
    memset(&r, 0, sizeof r);
    pace_sample(&h->pace, h->fx);
    client_rc_t rc = client_upload_text(&h->fx->cl, name, text, true, &r);
    h->sent++;
    char first[160];
    size_t fl = strcspn(r.reasons, "\n");
    fl = fl < sizeof first - 1 ? fl : sizeof first - 1;
    memcpy(first, r.reasons, fl);
    first[fl] = '\0';
    printf("  upload %-36s -> %-8s %s\n", what,
           rc == CLIENT_REFUSED ? "rejected" : client_rc_str(rc), first);
    FX_CHECK(h->fx, rc == CLIENT_OK || rc == CLIENT_REFUSED,
             "upload %s: %s (the runtime did not answer)", what, client_rc_str(rc));
    if (rc == CLIENT_OK) {
        h->wrongly_accepted++;
        size_t k = strlen(h->accepted_list);
        snprintf(h->accepted_list + k, sizeof h->accepted_list - k, "%s%s", k ? ", " : "", what);
        return;
    }
    h->refused++;
    FX_CHECK(h->fx, strlen(r.reasons) > 0, "upload %s rejected without a reason", what);
}

static void corpus(hostile_t *h)
{
    char dir[1024];
    snprintf(dir, sizeof dir, "%s/tests/faults/corpus/profiles", h->fx->src);
    struct dirent **list = NULL;
    int n = scandir(dir, &list, NULL, alphasort);
    FX_CHECK(h->fx, n > 2, "%s: no corpus", dir);
    for (int i = 0; i < n; i++) {
        const char *f = list[i]->d_name;
        size_t l = strlen(f);
        if (l > 5 && strcmp(f + l - 5, ".json") == 0) {
            char rel[512], name[64];
            snprintf(rel, sizeof rel, "tests/faults/corpus/profiles/%s", f);
            size_t len;
            char *text = read_source(h->fx, rel, &len);
            snprintf(name, sizeof name, "hostile-%d", i);
            expect_rejected(h, f, name, text);
            free(text);
        }
        free(list[i]);
    }
    free(list);
}

static void generated(hostile_t *h, const char *valid)
{
    size_t n = 100000;
    char *t = malloc(MAX_TEXT);
    FX_CHECK(h->fx, t != NULL, "out of memory");
    /* 100,000 levels of nesting (cJSON's limit is 1000). */
    size_t k = (size_t)sprintf(t, "{\"format_version\": 1, \"name\": \"deep\", \"points\": ");
    memset(t + k, '[', n);
    memset(t + k + n, ']', n);
    strcpy(t + k + 2 * n, "}");
    expect_rejected(h, "(100000 levels of nesting)", "hostile-deep", t);
    /* A points array of 200,000 empty objects (the limit is 10,000 points). */
    k = (size_t)sprintf(t, "{\"format_version\": 1, \"name\": \"wide\", \"mode\": \"rotary\", "
                           "\"cycle_time_s\": 3.0, \"points\": [");
    for (size_t i = 0; i < 200000; i++)
        k += (size_t)sprintf(t + k, "%s{}", i ? "," : "");
    strcpy(t + k, "]}");
    expect_rejected(h, "(200000 points)", "hostile-wide", t);
    /* A force scenario of 2 x 60,000 numbers. */
    const char *force = strstr(valid, "\"force\"");
    FX_CHECK(h->fx, force != NULL, "soft-motion has no force");
    k = (size_t)(force - valid);
    memcpy(t, valid, k);
    k += (size_t)sprintf(t + k, "\"force\": {\"heights_m\": [");
    for (int i = 0; i < 60000; i++)
        k += (size_t)sprintf(t + k, "%s%.6f", i ? "," : "", 0.04 - 0.04 * i / 60000.0);
    k += (size_t)sprintf(t + k, "], \"forces_N\": [");
    for (int i = 0; i < 60000; i++)
        k += (size_t)sprintf(t + k, "%s%d", i ? "," : "", 1000 + i);
    strcpy(t + k, "]}}");
    expect_rejected(h, "(force arrays of 60000 numbers)", "hostile-force", t);
    /* Just over the 1 MiB limit: a valid profile padded with whitespace. */
    size_t vl = strlen(valid);
    memcpy(t, valid, vl);
    memset(t + vl, ' ', 1024 * 1024 + 1 - vl);
    t[1024 * 1024 + 1] = '\0';
    expect_rejected(h, "(valid profile padded to 1 MiB + 1)", "hostile-big", t);
    /* 8 MiB of digits. */
    memset(t, '7', 8 * 1024 * 1024);
    t[8 * 1024 * 1024] = '\0';
    expect_rejected(h, "(8 MiB of digits)", "hostile-huge", t);
    free(t);
    /* Valid text under names that must never become file names. */
    const char *names[] = {"../escape",
                           "a/b",
                           ".hidden",
                           "",
                           "with space",
                           "semi;colon",
                           "nnnnnnnnnnnnnnnnnnnnnnnnnnnnnnnnnnnnnnnnnnnnnnnnnnnnnnnnnnnnnnnn"};
    for (size_t i = 0; i < sizeof names / sizeof names[0]; i++) {
        char what[96];
        snprintf(what, sizeof what, "(valid, named '%.20s%s')", names[i],
                 strlen(names[i]) > 20 ? "..." : "");
        expect_rejected(h, what, names[i], valid);
    }
}

/* A command written directly (press id, kind and fields as given). Returns the write's result
 * (contract v2: kind is an integer, so any value is written and must be answered). */
static dds_return_t raw_command(fx_t *fx, const char *press, int kind, uint32_t count,
                                const char *name, const char *client, uint32_t seq)
{
    press_PressCommand c;
    memset(&c, 0, sizeof c);
    pdds_strlcpy(c.press_id, press, sizeof c.press_id);
    pdds_strlcpy(c.client_id, client, sizeof c.client_id);
    c.seq = seq;
    c.kind = (press_CommandKind)kind;
    c.count = count;
    pdds_strlcpy(c.name, name != NULL ? name : "", sizeof c.name);
    dds_return_t rc = dds_write(fx->wr_cmd, &c);
    FX_CHECK(fx, rc == 0 || rc == DDS_RETCODE_BAD_PARAMETER, "command write: %s",
             dds_strretcode(rc));
    return rc;
}

/* Waits for the CommandResult of (client, seq) in the observer's log. */
static const press_CommandResult *wait_result(fx_t *fx, const char *client, uint32_t seq,
                                              double timeout_s)
{
    double t_end = fx_now_s() + timeout_s;
    for (;;) {
        size_t n = fx_n(&fx->result);
        for (size_t i = 0; i < n; i++) {
            const press_CommandResult *r = FX_AT(&fx->result, press_CommandResult, i);
            if (r->seq == seq && strcmp(r->client_id, client) == 0)
                return r;
        }
        if (fx_now_s() > t_end)
            return NULL;
        fx_sleep_ms(2);
    }
}

/* The motion must still run when the next batch starts (else its refusals would mean nothing). */
static void still_running(fx_t *fx, const char *before)
{
    client_poll_status(&fx->cl);
    size_t na = fx_n(&fx->alarm);
    const press_Alarm *a = na > 0 ? FX_AT(&fx->alarm, press_Alarm, na - 1) : NULL;
    FX_CHECK(fx, fx->cl.status.axis_state == press_AXIS_SYNCHRONIZED_MOTION,
             "the motion stopped before %s: axis %s, last alarm: %s", before,
             client_axis_state_str(fx->cl.status.axis_state), a != NULL ? a->message : "none");
}

static void commands(hostile_t *h)
{
    fx_t *fx = h->fx;
    press_CommandResult r;
    still_running(fx, "the wrong-state commands");
    /* Refused in SynchronizedMotion, each with its reason. */
    fx_cmd(fx, press_CMD_HOME, 0, false, NULL, false, &r);
    fx_cmd(fx, press_CMD_RESET, 0, false, NULL, false, &r);
    fx_cmd(fx, press_CMD_POWER_OFF, 0, false, NULL, false, &r);
    fx_cmd(fx, press_CMD_START, 3, false, NULL, false, &r);
    fx_cmd(fx, press_CMD_START, 4000000000u, false, NULL, false, &r);
    fx_cmd(fx, press_CMD_SELECT, 0, false, "no-such-profile", false, &r);
    fx_cmd(fx, press_CMD_SELECT, 0, false, "../crank", false, &r);
    h->sent += 7;
    /* Unknown kinds, straight onto the topic. */
    const int kinds[] = {99, -1, press_CMD_DELETE, 0x7FFFFFFF};
    for (size_t i = 0; i < sizeof kinds / sizeof kinds[0]; i++) {
        if (raw_command(fx, "press-1", kinds[i], 0, NULL, "hostile", (uint32_t)(100 + i)) != 0) {
            printf("  cmd kind %-10d -> refused by DDS at the writer (not a CommandKind)\n",
                   kinds[i]);
            continue;
        }
        const press_CommandResult *cr = wait_result(fx, "hostile", (uint32_t)(100 + i), 5.0);
        FX_CHECK(fx, cr != NULL, "no answer to command kind %d", kinds[i]);
        printf("  cmd kind %-10d -> %s: %s\n", kinds[i], cr->accepted ? "accepted" : "refused",
               cr->reason);
        FX_CHECK(fx, !cr->accepted && strlen(cr->reason) > 0,
                 "command kind %d accepted or refused without a reason", kinds[i]);
        h->sent++;
    }
    /* Another press's commands and uploads: this press must not react (an emergency stop for
     * press-2 that stopped press-1 would be as bad as one that is lost). */
    (void)raw_command(fx, "press-2", press_CMD_ESTOP, 0, NULL, "hostile", 200);
    (void)raw_command(fx, "press-1 ", press_CMD_ESTOP, 0, NULL, "hostile", 201);
    (void)raw_command(fx, "PRESS-1", press_CMD_QUICK_STOP, 0, NULL, "hostile", 202);
    (void)raw_command(fx, "", press_CMD_ESTOP, 0, NULL, "hostile", 203);
    press_ProfileUpload u;
    memset(&u, 0, sizeof u);
    pdds_strlcpy(u.press_id, "press-2", sizeof u.press_id);
    pdds_strlcpy(u.name, "crank", sizeof u.name);
    pdds_strlcpy(u.client_id, "hostile", sizeof u.client_id);
    u.seq = 1;
    u.activate = true;
    size_t len;
    u.text = read_source(fx, "profiles/crank.json", &len);
    FX_CHECK(fx, dds_write(fx->wr_upload, &u) == 0, "upload write");
    free(u.text);
    h->sent += 5;
    fx_sleep_ms(500);
    for (uint32_t s = 200; s <= 203; s++)
        FX_CHECK(fx, wait_result(fx, "hostile", s, 0.0) == NULL,
                 "press-1 answered a command addressed to another press id (seq %u)", (unsigned)s);

    pace_sample(&h->pace, fx);
    /* The flood: 3000 resets (each refused: nothing to reset) as fast as DDS takes them. */
    double t0 = fx_now_s();
    enum { FLOOD = 3000 };
    for (uint32_t s = 1; s <= FLOOD; s++)
        (void)raw_command(fx, "press-1", press_CMD_RESET, 0, NULL, "flood", s);
    double t1 = fx_now_s();
    (void)wait_result(fx, "flood", FLOOD, 5.0);
    int answered = 0, accepted = 0, full = 0;
    size_t n = fx_n(&fx->result);
    for (size_t i = 0; i < n; i++) {
        const press_CommandResult *cr = FX_AT(&fx->result, press_CommandResult, i);
        if (strcmp(cr->client_id, "flood") != 0)
            continue;
        answered++;
        accepted += cr->accepted;
        full += strstr(cr->reason, "queue full") != NULL;
    }
    h->sent += FLOOD;
    printf("measured: hostile: flood of %d commands written in %.3f s: %d answers seen (%d "
           "'queue full'), %d accepted\n",
           FLOOD, t1 - t0, answered, full, accepted);
    FX_CHECK(fx, accepted == 0, "%d flood resets were accepted", accepted);
    FX_CHECK(fx, answered > 0, "no flood command was answered");
    pace_sample(&h->pace, fx);
    /* Still answering promptly after the flood. */
    fx_cmd(fx, press_CMD_HOME, 0, false, NULL, false, &r);
}

static bool file_same(fx_t *fx, const char *stored, const char *source_rel)
{
    char p[1100], err[512], *a = NULL, *b = NULL;
    size_t la = 0, lb = 0;
    if (fio_read_file(fx_path(fx, stored, p, sizeof p), MAX_TEXT, &a, &la, err, sizeof err) != 0)
        return false;
    b = read_source(fx, source_rel, &lb);
    bool same = la == lb && memcmp(a, b, la) == 0;
    free(a);
    free(b);
    return same;
}

int fault_hostile(fx_t *fx, const char *mode);
int fault_hostile(fx_t *fx, const char *mode)
{
    /* lockstep: plant and runtime in lockstep; realtime: both on their 1 kHz clocks, the plant
     * answering every frame as it comes and running the cycles whose frames do not come
     * extrapolated, as a drive does. (A plant in lockstep behind a realtime runtime stops its
     * simulated time whenever it is not scheduled: the frames pile up in the KEEP_LAST 1 reader,
     * it then runs only the newest, and its position loop catches the skipped cycles up at the
     * torque limit in one, a following error and torque saturation of the simulation's own.) */
    int rt = strcmp(mode, "realtime") == 0;
    /* The runtime's watchdog is not this test's subject: in realtime, the one for the kernel
     * (fx_rt_limits: widened as press-cell does on a kernel without PREEMPT_RT). */
    fx_rt_limits_t lim = {.watchdog_cycles = (unsigned)fx->cfg.runtime.watchdog_cycles};
    if (rt)
        fx_rt_limits(fx, &lim);
    else
        snprintf(lim.watchdog_arg, sizeof lim.watchdog_arg, "%u", lim.watchdog_cycles);
    char state[1024], rec[1024];
    fx_path(fx, "state", state, sizeof state);
    fx_path(fx, "runtime.csv", rec, sizeof rec);
    fx->plant = fx_spawn(fx, "plant", "press-plant",
                         rt ? (const char *[]){"--mode", "realtime", "--quiet", "--pd-loss-cycles",
                                               lim.pd_loss_arg, NULL}
                            : (const char *[]){"--mode", "lockstep", "--quiet", NULL});
    fx->runtime = fx_spawn(fx, "runtime", "press-runtime",
                           (const char *[]){"--mode", rt ? "realtime" : "lockstep", "--state-dir",
                                            state, "--record", rec, "--quiet", "--watchdog-cycles",
                                            lim.watchdog_arg, NULL});
    fx_client(fx, 15.0);
    fx_upload(fx, "profiles/crank.json", false);
    fx_upload(fx, "profiles/soft-motion.json", true);
    press_CommandResult r;
    /* Wrong state before the run: not powered, not homed, nothing to reset. */
    fx_cmd(fx, press_CMD_HOME, 0, false, NULL, false, &r);
    fx_cmd(fx, press_CMD_RESET, 0, false, NULL, false, &r);
    fx_cmd(fx, press_CMD_POWER_ON, 0, false, NULL, true, NULL);
    fx_wait_axis(fx, press_AXIS_STANDSTILL, -1, 10.0);
    fx_cmd(fx, press_CMD_START, 0, false, NULL, false, &r);
    FX_CHECK(fx, strstr(r.reason, "homed") != NULL, "start before homing: reason '%s'", r.reason);
    fx_cmd(fx, press_CMD_HOME, 0, false, NULL, true, NULL);
    fx_wait_axis(fx, press_AXIS_STANDSTILL, 1, 20.0);
    fx_cmd(fx, press_CMD_START, 0, true, NULL, true, NULL);
    fx_wait_axis(fx, press_AXIS_SYNCHRONIZED_MOTION, -1, 10.0);
    fx_sleep_ms(1000);

    client_poll_status(&fx->cl);
    press_RuntimeStatus s0 = fx->cl.status;
    size_t state_from = fx_n(&fx->state), alarm_from = fx_n(&fx->alarm);
    double t0 = fx_now_s();
    fx->injected = true;
    hostile_t h = {.fx = fx};
    size_t vlen;
    char *valid = read_source(fx, "profiles/soft-motion.json", &vlen);
    corpus(&h);
    still_running(fx, "the generated uploads");
    generated(&h, valid);
    /* An invalid upload under the name of a stored profile replaces nothing. */
    expect_rejected(&h, "(invalid text under the name 'crank')", "crank",
                    "{\"format_version\": 1, \"name\": \"crank\"}");
    free(valid);
    commands(&h);
    pace_sample(&h.pace, fx);
    double t1 = fx_now_s();
    fx_sleep_ms(300);
    /* In realtime the hostile input takes about 1.5 s of the 3 s stroke: the phase is watched
     * on until it spans 4 s of cycles, so that a stroke must have ended in it. */
    for (double t_end = fx_now_s() + 15.0; rt && fx_now_s() < t_end; fx_sleep_ms(50)) {
        client_poll_status(&fx->cl);
        if ((double)(fx->cl.status.stats.cycles - s0.stats.cycles) * fx->cfg.runtime.period_s >=
            4.0)
            break;
    }
    client_poll_status(&fx->cl);
    press_RuntimeStatus s1 = fx->cl.status;

    /* The motion: SynchronizedMotion all along, no alarm, strokes at the profile's rate. */
    size_t ns = fx_n(&fx->state), left = 0;
    for (size_t i = state_from; i < ns; i++)
        left +=
            FX_AT(&fx->state, press_PressState, i)->axis_state != press_AXIS_SYNCHRONIZED_MOTION;
    unsigned long strokes = (unsigned long)(s1.stroke_count - s0.stroke_count);
    double secs = t1 - t0;
    unsigned long long cycles = s1.stats.cycles - s0.stats.cycles;
    unsigned long lost = (unsigned long)(s1.stats.frames_lost - s0.stats.frames_lost);
    unsigned long over = (unsigned long)(s1.stats.overruns - s0.stats.overruns);
    double sim_s = (double)cycles * fx->cfg.runtime.period_s;
    printf("measured: hostile (%s): %d bad inputs in %.1f s (%d refused with a reason, %d wrongly "
           "accepted); meanwhile %lu strokes (3 s each), %llu cycles (%.1f s simulated, lowest "
           "rate %.0f cycles/s over %d windows), %lu frames lost, %lu overruns, compute p99 %.1f "
           "us, %zu PressState samples outside SynchronizedMotion\n",
           mode, h.sent, secs, h.refused, h.wrongly_accepted, strokes, cycles, sim_s,
           h.pace.min_rate, h.pace.windows, lost, over, s1.stats.compute_p99_us, left);
    if (h.wrongly_accepted > 0)
        printf("  wrongly accepted: %s\n", h.accepted_list);
    FX_CHECK(fx, fx_alive(fx->runtime) && fx_alive(fx->plant), "a process died");
    FX_CHECK(fx, left == 0 && s1.axis_state == press_AXIS_SYNCHRONIZED_MOTION,
             "the motion was disturbed (%zu samples outside SynchronizedMotion)", left);
    FX_CHECK(fx, fx_find_alarm(fx, 6, alarm_from) < 0 && s1.n_alarms == 0,
             "alarms during the hostile phase (%u active)", s1.n_alarms);
    /* The strokes kept coming: the phase's simulated time in 3 s strokes, less one for the
     * partial ones at its ends. */
    FX_CHECK(fx, (double)strokes >= floor(sim_s / 3.0) - 1.0 && strokes >= 1,
             "only %lu strokes in %.1f s (simulated) of 3 s strokes", strokes, sim_s);
    if (rt) {
        /* A stall of the cycle shows as lost frames (the plant answers every frame at once);
         * allow the scheduling noise of a shared 2-core machine (1 % of the cycles), far below
         * what a cycle that waited on the parser would lose. */
        FX_CHECK(fx, (double)lost <= 0.01 * (double)cycles, "%lu frames lost in %llu cycles", lost,
                 cycles);
    } else {
        /* Lockstep: the cycle is paced by the plant alone; it never stopped (every window of
         * the phase advanced), and no answer was ever late by the 100 ms timeout. */
        FX_CHECK(fx, lost == 0 && h.pace.windows > 0 && h.pace.min_rate > 0,
                 "the lockstep cycle stalled: %lu frames lost, lowest rate %.0f cycles/s", lost,
                 h.pace.min_rate);
    }
    FX_CHECK(fx, strcmp(s1.active_profile, "soft-motion") == 0 && s1.queued_profile[0] == '\0',
             "active profile '%s', queued '%s' after the hostile input", s1.active_profile,
             s1.queued_profile);
    /* The store: the two accepted profiles, byte for byte, and nothing outside it. */
    FX_CHECK(fx,
             file_same(fx, "state/profiles/crank.json", "profiles/crank.json") &&
                 file_same(fx, "state/profiles/soft-motion.json", "profiles/soft-motion.json"),
             "a stored profile changed");
    struct stat st;
    char p[1100];
    FX_CHECK(fx,
             stat(fx_path(fx, "state/escape.json", p, sizeof p), &st) != 0 &&
                 stat(fx_path(fx, "escape.json", p, sizeof p), &st) != 0,
             "a hostile name escaped the store");
    fx_cmd(fx, press_CMD_STOP, 0, false, NULL, true, NULL);
    fx_wait_axis(fx, press_AXIS_STANDSTILL, -1, 10.0);
    FX_CHECK(fx, h.wrongly_accepted == 0,
             "%d hostile profiles were ACCEPTED (should be rejected): %s (parser: "
             "model/src/profile_parse.c)",
             h.wrongly_accepted, h.accepted_list);
    return 0;
}
