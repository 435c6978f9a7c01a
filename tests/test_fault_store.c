/* Profile storage survives a kill during a write (issue 10, item 6): press-runtime stores every
 * accepted profile with fio_write_atomic() (temporary file, fsync, rename, fsync of the folder).
 * A writer process that rewrites one stored profile in a loop, alternating two valid versions of
 * different sizes, is killed with SIGKILL at random moments, many times; a reader watches the file
 * all along. Every observed file (during the writes and after each kill) must be byte for byte
 * one of the two versions and must build with prof_build() - never a torn or empty file. The
 * temporary files a kill leaves behind do not end in ".json", which is how the runtime's store
 * tells them from profiles (test_fault_cell restart checks the runtime skips them).
 *
 * The kill times come from a fixed-seed generator, so a failure reproduces (up to scheduling). */
#include "press_test.h"

#include <dirent.h>
#include <errno.h>
#include <signal.h>
#include <stdlib.h>
#include <string.h>
#include <sys/wait.h>
#include <time.h>
#include <unistd.h>

#include "press/fileio.h"
#include "press/profile.h"

#define KILLS 60 /* each kill after 2-25 ms of writing: about 1 s in all */

static cfg_press_t cfg;
static char *small_text, *big_text;
static size_t small_len, big_len;
static char dir[64];

static int setup(void **state)
{
    (void)state;
    diag_t d;
    diag_init(&d);
    int bad = cfg_load(PRESS_SOURCE_DIR "/config/press-50t.ini", &cfg, &d);
    diag_fini(&d);
    char err[512];
    if (bad || fio_read_file(PRESS_SOURCE_DIR "/profiles/soft-motion.json", PROF_MAX_FILE_BYTES,
                             &small_text, &small_len, err, sizeof err) != 0)
        return -1;
    /* The big version: the same profile with a 600 KB description, so that one write takes long
     * enough (several write() calls and a longer fsync) for kills to land inside it. */
    const char *key = "\"description\": \"";
    const char *at = strstr(small_text, key);
    if (at == NULL)
        return -1;
    size_t head = (size_t)(at - small_text) + strlen(key), pad = 600 * 1024;
    big_len = small_len + pad;
    big_text = malloc(big_len + 1);
    memcpy(big_text, small_text, head);
    for (size_t i = 0; i < pad; i++)
        big_text[head + i] = (char)('a' + i % 26);
    memcpy(big_text + head + pad, small_text + head, small_len - head + 1);
    snprintf(dir, sizeof dir, "/tmp/test_fault_store.XXXXXX");
    return mkdtemp(dir) != NULL ? 0 : -1;
}

static int teardown(void **state)
{
    (void)state;
    DIR *dp = opendir(dir);
    struct dirent *de;
    char p[512];
    while (dp != NULL && (de = readdir(dp)) != NULL) {
        if (de->d_name[0] == '.')
            continue;
        snprintf(p, sizeof p, "%s/%s", dir, de->d_name);
        unlink(p);
    }
    if (dp != NULL)
        closedir(dp);
    rmdir(dir);
    free(small_text);
    free(big_text);
    return 0;
}

static uint64_t rng = 0x2545F4914F6CDD1Dull;
static unsigned next_u(unsigned n)
{
    rng ^= rng << 13;
    rng ^= rng >> 7;
    rng ^= rng << 17;
    return (unsigned)(rng % n);
}

static void sleep_us(long us)
{
    struct timespec ts = {us / 1000000, (us % 1000000) * 1000};
    while (nanosleep(&ts, &ts) != 0 && errno == EINTR)
        ;
}

/* 0 when the file is one of the two versions and builds; else a description in why. */
static int observe(const char *path, int *which, char *why, size_t n)
{
    char *text = NULL, err[512];
    size_t len = 0;
    if (fio_read_file(path, PROF_MAX_FILE_BYTES, &text, &len, err, sizeof err) != 0) {
        if (snprintf(why, n, "unreadable: %s", err) >= (int)n)
            why[n - 1] = '\0'; /* truncated message is fine: it is only shown */
        return -1;
    }
    int rc = 0;
    if (len == small_len && memcmp(text, small_text, len) == 0)
        *which = 0;
    else if (len == big_len && memcmp(text, big_text, len) == 0)
        *which = 1;
    else {
        snprintf(why, n, "torn: %zu bytes, neither version (%zu or %zu bytes)", len, small_len,
                 big_len);
        rc = -1;
    }
    if (rc == 0) {
        cam_table_t cam;
        prof_figures_t fig;
        diag_t d;
        diag_init(&d);
        int bad = prof_build(text, len, path, &cfg, &cam, &fig, &d);
        if (bad == 0)
            cam_fini(&cam);
        else {
            char msg[256];
            diag_join(&d, msg, sizeof msg);
            snprintf(why, n, "does not build: %s", msg);
            rc = -1;
        }
        diag_fini(&d);
    }
    free(text);
    return rc;
}

/* Counts files in the folder that are not the profile (temporary files left by a kill), and
 * checks none of them ends in ".json". */
static int leftovers(const char *profile_name)
{
    DIR *dp = opendir(dir);
    assert_non_null(dp);
    struct dirent *de;
    int n = 0;
    while ((de = readdir(dp)) != NULL) {
        if (de->d_name[0] == '.' || strcmp(de->d_name, profile_name) == 0)
            continue;
        size_t l = strlen(de->d_name);
        if (l >= 5 && strcmp(de->d_name + l - 5, ".json") == 0)
            fail_msg("a kill left %s, which a store would load as a profile", de->d_name);
        n++;
    }
    closedir(dp);
    return n;
}

static void test_store_kill_during_write_leaves_old_or_new_file(void **state)
{
    (void)state;
    char path[128];
    snprintf(path, sizeof path, "%s/soft-motion.json", dir);
    assert_int_equal(fio_write_atomic(path, small_text, small_len), 0);
    int seen[2] = {0, 0}, observations = 0, kills_mid_write = 0, bad = 0;
    char why[512];
    for (int k = 0; k < KILLS; k++) {
        pid_t pid = fork();
        assert_true(pid >= 0);
        if (pid == 0) {
            for (;;) {
                if (fio_write_atomic(path, big_text, big_len) != 0 ||
                    fio_write_atomic(path, small_text, small_len) != 0)
                    _exit(3);
            }
        }
        /* Watch the file while the writer runs, then kill it at a random moment. */
        long run_us = 2000 + (long)next_u(23000);
        struct timespec t0, now;
        clock_gettime(CLOCK_MONOTONIC, &t0);
        do {
            int which = -1;
            if (observe(path, &which, why, sizeof why) != 0) {
                print_error("during the writes: %s\n", why);
                bad++;
            } else
                seen[which]++;
            observations++;
            sleep_us(500);
            clock_gettime(CLOCK_MONOTONIC, &now);
        } while ((now.tv_sec - t0.tv_sec) * 1000000L + (now.tv_nsec - t0.tv_nsec) / 1000 < run_us);
        kill(pid, SIGKILL);
        int st = 0;
        while (waitpid(pid, &st, 0) < 0 && errno == EINTR)
            ;
        assert_true(WIFSIGNALED(st) && WTERMSIG(st) == SIGKILL); /* it was killed, not failing */
        int which = -1;
        if (observe(path, &which, why, sizeof why) != 0) {
            print_error("after kill %d: %s\n", k, why);
            bad++;
        } else
            seen[which]++;
        observations++;
        /* A temporary file left behind means the kill landed inside a write. */
        if (leftovers("soft-motion.json") > 0) {
            kills_mid_write++;
            DIR *dp = opendir(dir);
            struct dirent *de;
            while ((de = readdir(dp)) != NULL)
                if (strstr(de->d_name, ".tmp.") != NULL) {
                    char p[512];
                    snprintf(p, sizeof p, "%s/%s", dir, de->d_name);
                    unlink(p);
                }
            closedir(dp);
        }
    }
    printf("%d kills (%d inside a write), %d observations: %d small, %d big, %d torn\n", KILLS,
           kills_mid_write, observations, seen[0], seen[1], bad);
    assert_int_equal(bad, 0);
    /* The test means something only if kills landed inside writes and both versions were seen.
     * About half the kills land inside a write here (measured 28 of 60);
     * asking for a sixth leaves a wide margin for scheduling on a loaded machine. */
    assert_true(kills_mid_write >= KILLS / 6);
    assert_true(seen[0] > 0 && seen[1] > 0);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_store_kill_during_write_leaves_old_or_new_file),
    };
    return cmocka_run_group_tests(tests, setup, teardown);
}
