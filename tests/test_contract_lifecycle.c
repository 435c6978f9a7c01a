/* Bounded lifecycles of the contract (idl/README.md) against a real press-runtime:
 *   - 5000 rejected uploads under distinct names: the runtime's RSS grows by less than 2 MB
 *     (its memory is locked with mlockall as root, so RSS is every page it allocated);
 *   - a late joiner sees at most 32 rejected ProfileStatus instances (the kept ones) plus the
 *     stored profiles', and none of the rejected ones once the retention window has passed;
 *   - 64 stored profiles (the store's limit): RuntimeStatus.stored_profiles is cut with ",...",
 *     `pressctl profile list` lists all 64 (one line each); `pressctl profile delete` removes one
 * (its status is disposed), and deleting the active profile is refused;
 *   - an upload whose sender's status reader matches late still gets its own status when
 *     another client uploads the same name meanwhile.
 *
 *   test_contract_lifecycle BIN_DIR SOURCE_DIR WORK_DIR   (PRESS_DOMAIN from test_cell_tool)
 *
 * Prints "measured:" lines and PASS, or FAIL with the reason (exit 1). */
#include <errno.h>
#include <fcntl.h>
#include <signal.h>
#include <spawn.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <sys/wait.h>
#include <unistd.h>

#include "client.h"
#include "press/fileio.h"
#include "press/profile.h"

#define N_REJECTED   5000
#define WINDOW       8   /* uploads in flight at once */
#define RETENTION_S  8.0 /* --status-retention-s of the runtime under test */
#define RSS_LIMIT_KB 2048

extern char **environ;

static pid_t g_runtime;

static void die(const char *fmt, const char *a)
{
    fprintf(stderr, "FAIL [lifecycle]: ");
    fprintf(stderr, fmt, a);
    fprintf(stderr, "\n");
    if (g_runtime > 0)
        kill(g_runtime, SIGKILL);
    exit(1);
}

static long rss_kb(pid_t pid)
{
    char path[64], line[256];
    snprintf(path, sizeof path, "/proc/%d/status", (int)pid);
    FILE *f = fopen(path, "r");
    long kb = -1;
    if (f == NULL)
        return -1;
    while (fgets(line, sizeof line, f))
        if (sscanf(line, "VmRSS: %ld kB", &kb) == 1)
            break;
    fclose(f);
    return kb;
}

/* Runs a program to its end with stdout into out[n]; returns its exit code. */
static int run_capture(char *const argv[], char *out, size_t n)
{
    int fd[2];
    if (pipe(fd) != 0)
        return -1;
    posix_spawn_file_actions_t fa;
    posix_spawn_file_actions_init(&fa);
    posix_spawn_file_actions_adddup2(&fa, fd[1], 1);
    posix_spawn_file_actions_addclose(&fa, fd[0]);
    pid_t pid;
    int e = posix_spawn(&pid, argv[0], &fa, NULL, argv, environ);
    posix_spawn_file_actions_destroy(&fa);
    close(fd[1]);
    if (e != 0) {
        close(fd[0]);
        return -1;
    }
    size_t k = 0;
    ssize_t r;
    while ((r = read(fd[0], out + k, n - 1 - k)) > 0 && k + (size_t)r < n - 1)
        k += (size_t)r;
    out[k] = '\0';
    close(fd[0]);
    int st = 0;
    waitpid(pid, &st, 0);
    return WIFEXITED(st) ? WEXITSTATUS(st) : -1;
}

/* The ProfileStatus instances alive for a late joiner: a new participant's reader, read for
 * 2 s (transient-local history arrives on matching). */
static int late_joiner_statuses(const client_config_t *cc, int *rejected)
{
    client_t c;
    if (client_init(&c, cc) != CLIENT_OK)
        die("%s", "late joiner: client_init");
    client_wait_status(&c);
    client_sleep_ms(2000);
    int n = 0;
    *rejected = 0;
    void *buf[1] = {NULL};
    dds_sample_info_t si;
    int k;
    while ((k = dds_take(c.rd_pstatus, buf, &si, 1, 1)) > 0) {
        const press_ProfileStatus *ps = buf[0];
        if (si.valid_data && si.instance_state == DDS_IST_ALIVE) {
            n++;
            *rejected += !ps->accepted;
        }
        dds_return_loan(c.rd_pstatus, buf, k);
        buf[0] = NULL;
    }
    client_fini(&c);
    return n;
}

/* Uploads `total` texts named prefix-NNNNN, WINDOW at a time; returns how many were rejected. */
static int upload_many(client_t *c, const char *prefix, int total, const char *text)
{
    if (pdds_wait_matched_writer(c->wr_upload, 1, 10000) != 0 ||
        pdds_wait_matched_reader(c->rd_pstatus, 1, 10000) != 0)
        die("%s", "the upload writer or status reader never matched the runtime");
    int sent = 0, answered = 0, rejected = 0;
    uint32_t seq0 = c->seq + 1;
    double t_end = client_now_s() + 300.0;
    while (answered < total) {
        while (sent < total && sent - answered < WINDOW) {
            press_ProfileUpload u;
            memset(&u, 0, sizeof u);
            pdds_strlcpy(u.press_id, c->press_id, sizeof u.press_id);
            snprintf(u.name, sizeof u.name, "%s-%05d", prefix, sent);
            pdds_strlcpy(u.client_id, c->client_id, sizeof u.client_id);
            u.seq = seq0 + (uint32_t)sent;
            u.text = (char *)text;
            if (dds_write(c->wr_upload, &u) != 0)
                die("%s", "upload write failed");
            dds_unregister_instance(c->wr_upload, &u); /* as pressctl does once answered */
            sent++;
        }
        void *buf[1] = {NULL};
        dds_sample_info_t si;
        int k;
        int got = 0;
        while ((k = dds_take(c->rd_pstatus, buf, &si, 1, 1)) > 0) {
            const press_ProfileStatus *ps = buf[0];
            if (si.valid_data && strcmp(ps->client_id, c->client_id) == 0 && ps->seq >= seq0 &&
                ps->seq < seq0 + (uint32_t)total) {
                answered++;
                rejected += !ps->accepted;
                got = 1;
            }
            dds_return_loan(c->rd_pstatus, buf, k);
            buf[0] = NULL;
        }
        if (client_now_s() > t_end)
            die("%s", "uploads not all answered within 300 s");
        if (!got)
            client_sleep_ms(1);
    }
    c->seq = seq0 + (uint32_t)total;
    return rejected;
}

/* Takes from rd every ProfileStatus of (client_id, seq) for up to `ms`; 1 when one came. */
static int status_for(dds_entity_t rd, const char *client_id, uint32_t seq, int ms)
{
    double t_end = client_now_s() + ms / 1000.0;
    do {
        void *buf[1] = {NULL};
        dds_sample_info_t si;
        int k, got = 0;
        while ((k = dds_take(rd, buf, &si, 1, 1)) > 0) {
            const press_ProfileStatus *ps = buf[0];
            got |= si.valid_data && ps->seq == seq && strcmp(ps->client_id, client_id) == 0;
            dds_return_loan(rd, buf, k);
            buf[0] = NULL;
        }
        if (got)
            return 1;
        client_sleep_ms(5);
    } while (client_now_s() < t_end);
    return 0;
}

/* An upload whose sender's ProfileStatus reader the runtime has not matched yet, followed by
 * another client's upload of the same name: the first sender must still get its own status.
 * Discovery is not symmetric, so a status written before the match reaches the sender only as
 * the instance's last value (transient-local) once it matches; before the runtime held such an
 * upload (shell_req_upload_heard), the second client's status had replaced it by then and the
 * first sender waited its whole timeout (1 in 1000 uploads of the 30-minute soak). Here the
 * first sender creates its reader 500 ms after writing, which makes that order certain. */
static void late_reader_answered(client_t *c, int domain, const char *text)
{
    dds_entity_t pp = pdds_participant(domain);
    dds_entity_t wr = pdds_writer(pp, PDDS_PROFILE_UPLOAD);
    if (pp < 0 || wr < 0 || pdds_wait_matched_writer(wr, 1, 10000) != 0)
        die("%s", "late reader: the upload writer never matched the runtime");
    press_ProfileUpload u;
    memset(&u, 0, sizeof u);
    pdds_strlcpy(u.press_id, c->press_id, sizeof u.press_id);
    pdds_strlcpy(u.name, "late-reader", sizeof u.name);
    pdds_strlcpy(u.client_id, "late-reader-a", sizeof u.client_id);
    u.seq = 1;
    u.text = (char *)text;
    if (dds_write(wr, &u) != 0)
        die("%s", "late reader: upload write failed");
    client_sleep_ms(100);
    press_ProfileUpload v = u; /* the same name from the other client, answered at once */
    pdds_strlcpy(v.client_id, c->client_id, sizeof v.client_id);
    v.seq = ++c->seq;
    if (dds_write(c->wr_upload, &v) != 0)
        die("%s", "late reader: second upload write failed");
    client_sleep_ms(400);
    dds_entity_t rd = pdds_reader(pp, PDDS_PROFILE_STATUS);
    if (rd < 0 || pdds_wait_matched_reader(rd, 1, 10000) != 0)
        die("%s", "late reader: the status reader never matched the runtime");
    int a = status_for(rd, u.client_id, u.seq, 10000);
    int b = status_for(c->rd_pstatus, v.client_id, v.seq, 10000);
    printf("measured: lifecycle: an upload whose sender's status reader came 500 ms later, then "
           "another client's of the same name: first %s, second %s\n",
           a ? "answered" : "NOT answered", b ? "answered" : "NOT answered");
    if (!a || !b)
        die("%s", "an upload's status never reached its sender");
    dds_unregister_instance(wr, &u);
    dds_unregister_instance(c->wr_upload, &v);
    dds_delete(pp);
}

int main(int argc, char **argv)
{
    if (argc != 4) {
        fprintf(stderr, "usage: test_contract_lifecycle BIN_DIR SOURCE_DIR WORK_DIR\n");
        return 2;
    }
    const char *bin = argv[1], *src = argv[2], *work = argv[3];
    const char *dom = getenv("PRESS_DOMAIN");
    if (dom == NULL)
        die("%s", "PRESS_DOMAIN not set (run through test_cell_tool domain)");
    char cmd[4096];
    snprintf(cmd, sizeof cmd, "rm -rf '%s' && mkdir -p '%s'", work, work);
    if (system(cmd) != 0)
        die("cannot make %s", work);
    char rt_bin[1024], ctl[1024], state[1100], log[1100], ret[32];
    snprintf(rt_bin, sizeof rt_bin, "%s/press-runtime", bin);
    snprintf(ctl, sizeof ctl, "%s/pressctl", bin);
    snprintf(state, sizeof state, "%s/state", work);
    snprintf(log, sizeof log, "%s/runtime.log", work);
    snprintf(ret, sizeof ret, "%g", RETENTION_S);
    char cfgpath[1100];
    snprintf(cfgpath, sizeof cfgpath, "%s/config/cyclonedds-local.xml", src);
    setenv("PRESS_DDS_CONFIG", cfgpath, 1);

    /* The runtime alone (no plant needed for uploads), quiet: one log line per upload would be
     * 5000 lines. */
    char *rargv[] = {rt_bin,     "--domain",    (char *)dom, "--mode",
                     "lockstep", "--state-dir", state,       "--status-retention-s",
                     ret,        "--quiet",     NULL};
    posix_spawn_file_actions_t fa;
    posix_spawn_file_actions_init(&fa);
    posix_spawn_file_actions_addopen(&fa, 2, log, O_WRONLY | O_CREAT | O_TRUNC, 0644);
    if (posix_spawn(&g_runtime, rt_bin, &fa, NULL, rargv, environ) != 0)
        die("cannot start %s", rt_bin);
    posix_spawn_file_actions_destroy(&fa);

    client_config_t cc = {.domain = atoi(dom), .timeout_s = 20.0, .client_id = "lifecycle"};
    client_t c;
    if (client_init(&c, &cc) != CLIENT_OK || client_wait_status(&c) != CLIENT_OK)
        die("no RuntimeStatus (see %s)", log);

    const char *bad = "{\"format_version\": 1, \"name\": \"x\"}";
    /* Warm-up: DDS's and the allocator's pools reach their working size first. */
    upload_many(&c, "warm", 300, bad);
    client_sleep_ms(500);
    long rss0 = rss_kb(g_runtime);
    double t0 = client_now_s();
    int rej = upload_many(&c, "bad", N_REJECTED, bad);
    double secs = client_now_s() - t0;
    client_sleep_ms(500);
    long rss1 = rss_kb(g_runtime);
    printf("measured: lifecycle: %d uploads rejected (of %d) in %.1f s; runtime RSS %ld -> %ld kB "
           "(growth %ld kB, limit %d kB)\n",
           rej, N_REJECTED, secs, rss0, rss1, rss1 - rss0, RSS_LIMIT_KB);
    if (rej != N_REJECTED)
        die("%s", "not every bad upload was rejected");
    if (rss0 <= 0 || rss1 - rss0 >= RSS_LIMIT_KB)
        die("%s", "runtime RSS grew by 2 MB or more over the rejected uploads");

    int late_rej = 0;
    int late = late_joiner_statuses(&cc, &late_rej);
    printf("measured: lifecycle: a late joiner sees %d ProfileStatus instances (%d rejected; at "
           "most 32 rejected are kept)\n",
           late, late_rej);
    if (late_rej > 32 || late > 32 + 64)
        die("%s", "a late joiner sees more statuses than the bounds");
    client_sleep_ms((int)(RETENTION_S * 1000.0) + 500);
    late = late_joiner_statuses(&cc, &late_rej);
    printf("measured: lifecycle: after the %.0f s retention window a late joiner sees %d "
           "(%d rejected)\n",
           RETENTION_S, late, late_rej);
    if (late_rej != 0)
        die("%s", "rejected statuses outlived the retention window");

    late_reader_answered(&c, atoi(dom), bad);

    /* Fill the store: 64 profiles, the 65th refused. */
    char prof[1100], *text = NULL, err[512];
    size_t len = 0;
    snprintf(prof, sizeof prof, "%s/profiles/soft-motion.json", src);
    if (fio_read_file(prof, PROF_MAX_FILE_BYTES, &text, &len, err, sizeof err) != 0)
        die("%s", err);
    int stored = 0;
    for (int i = 0; i < 65; i++) {
        char name[64];
        snprintf(name, sizeof name, "stored-profile-with-a-long-name-%02d", i);
        static client_upload_result_t r;
        client_rc_t rc = client_upload_text(&c, name, text, i == 0, &r);
        if (rc == CLIENT_OK)
            stored++;
        else if (i < 64)
            die("upload of a valid profile refused: %s", r.reasons);
        else if (strstr(r.reasons, "64 profiles") == NULL)
            die("the 65th profile refused for another reason: %s", r.reasons);
    }
    free(text);
    client_sleep_ms(300);
    client_poll_status(&c);
    printf("measured: lifecycle: %d profiles stored; RuntimeStatus.stored_profiles has %zu "
           "characters and ends in '%s'\n",
           stored, strlen(c.status.stored_profiles),
           c.status.stored_profiles +
               (strlen(c.status.stored_profiles) > 12 ? strlen(c.status.stored_profiles) - 12 : 0));
    size_t sl = strlen(c.status.stored_profiles);
    if (sl < 4 || strcmp(c.status.stored_profiles + sl - 4, ",...") != 0)
        die("%s", "the cut stored_profiles string does not end in ',...'");

    static char out[1 << 16];
    char *largv[] = {ctl, "profile", "list", "--domain", (char *)dom, NULL};
    if (run_capture(largv, out, sizeof out) != 0)
        die("%s", "pressctl profile list failed");
    int listed = 0;
    for (const char *p = out; (p = strstr(p, "stored-profile-with-a-long-name-")) != NULL; p++)
        listed++;
    printf("measured: lifecycle: pressctl profile list lists %d of %d stored profiles\n", listed,
           stored);
    if (listed != 64)
        die("%s", "pressctl does not list every stored profile");

    char *dargv[] = {ctl,        "profile",   "delete", "stored-profile-with-a-long-name-05",
                     "--domain", (char *)dom, NULL};
    if (run_capture(dargv, out, sizeof out) != 0)
        die("pressctl profile delete failed: %s", out);
    char *aargv[] = {ctl,        "profile",   "delete", "stored-profile-with-a-long-name-00",
                     "--domain", (char *)dom, NULL};
    int arc = run_capture(aargv, out, sizeof out);
    printf("measured: lifecycle: delete of the active profile -> exit %d: %s", arc, out);
    if (arc != 1)
        die("%s", "deleting the active profile was not refused");
    if (run_capture(largv, out, sizeof out) != 0)
        die("%s", "pressctl profile list failed");
    listed = 0;
    for (const char *p = out; (p = strstr(p, "stored-profile-with-a-long-name-")) != NULL; p++)
        listed++;
    snprintf(state, sizeof state, "%s/state/profiles/stored-profile-with-a-long-name-05.json",
             work);
    struct stat st;
    printf("measured: lifecycle: after delete %d listed, file %s\n", listed,
           stat(state, &st) == 0 ? "still there" : "removed");
    if (listed != 63 || stat(state, &st) == 0)
        die("%s", "the deleted profile is still listed or stored");
    client_fini(&c);
    kill(g_runtime, SIGTERM);
    int wst = 0;
    waitpid(g_runtime, &wst, 0);
    printf("PASS [lifecycle]\n");
    return 0;
}
