/* cell_proc: press-cell's child processes: a failed exec is reported at spawn, an ended child is
 * seen by polling and described, a child that ignores SIGTERM is killed after the timeout, and
 * nothing a child leaves in its process group survives it. The children are /bin/sh scripts. */
#include <signal.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/wait.h>
#include <time.h>
#include <unistd.h>

#include "cell_proc.h"
#include "press_test.h"

static char log_path[] = "/tmp/test_cell_proc_XXXXXX";

static int setup(void **state)
{
    (void)state;
    int fd = mkstemp(log_path);
    close(fd);
    return 0;
}

static int teardown(void **state)
{
    (void)state;
    unlink(log_path);
    return 0;
}

static double now_s(void)
{
    struct timespec ts;
    clock_gettime(CLOCK_MONOTONIC, &ts);
    return (double)ts.tv_sec + 1e-9 * (double)ts.tv_nsec;
}

static void sleep_ms(int ms)
{
    struct timespec ts = {0, ms * 1000000L};
    nanosleep(&ts, NULL);
}

/* Running or sleeping; a zombie (dead, waiting for a reaper that may be slow in a container)
 * does not count. */
static bool alive(pid_t pid)
{
    char path[64], buf[256];
    snprintf(path, sizeof path, "/proc/%ld/stat", (long)pid);
    FILE *f = fopen(path, "r");
    if (f == NULL)
        return false;
    size_t n = fread(buf, 1, sizeof buf - 1, f);
    fclose(f);
    buf[n] = '\0';
    const char *paren = strrchr(buf, ')');
    return paren != NULL && paren[1] == ' ' && paren[2] != 'Z' && paren[2] != 'X';
}

static void test_proc_spawn_reports_a_missing_program(void **state)
{
    (void)state;
    proc_t p;
    char err[256] = "";
    char *argv[] = {"/nonexistent/press-plant", NULL};
    assert_int_equal(proc_spawn(&p, "press-plant", argv, log_path, err, sizeof err), -1);
    assert_non_null(strstr(err, "/nonexistent/press-plant"));
    assert_non_null(strstr(err, "No such file"));
    assert_false(p.running);
}

static void test_proc_poll_sees_a_crash_and_names_the_signal(void **state)
{
    (void)state;
    proc_t p;
    char err[256];
    char *argv[] = {"/bin/sh", "-c", "echo started; kill -SEGV $$", NULL};
    assert_int_equal(proc_spawn(&p, "press-runtime", argv, log_path, err, sizeof err), 0);
    double t0 = now_s();
    while (!proc_poll(&p) && now_s() - t0 < 5)
        sleep_ms(10);
    assert_false(p.running);
    char d[200];
    proc_describe(&p, d, sizeof d);
    assert_non_null(strstr(d, "press-runtime"));
    assert_non_null(strstr(d, "killed by signal 11"));
    /* The child's output went to its log. */
    FILE *f = fopen(log_path, "r");
    char line[64] = "";
    assert_non_null(fgets(line, sizeof line, f));
    fclose(f);
    assert_string_equal(line, "started\n");
}

static void test_proc_stop_kills_a_child_that_ignores_sigterm(void **state)
{
    (void)state;
    proc_t p;
    char err[256];
    char *argv[] = {"/bin/sh", "-c", "trap '' TERM; while :; do sleep 0.05; done", NULL};
    assert_int_equal(proc_spawn(&p, "stubborn", argv, log_path, err, sizeof err), 0);
    sleep_ms(100); /* let the shell install its trap */
    double t0 = now_s();
    assert_true(proc_stop(&p, 0.3));
    /* 0.3 s of SIGTERM grace, then SIGKILL: well under 2 s even on a busy machine. */
    assert_true(now_s() - t0 < 2.0);
    assert_false(p.running);
    assert_true(WIFSIGNALED(p.status) && WTERMSIG(p.status) == SIGKILL);
}

static void test_proc_stop_lets_a_polite_child_exit_on_sigterm(void **state)
{
    (void)state;
    proc_t p;
    char err[256];
    char *argv[] = {"/bin/sh", "-c", "trap 'exit 0' TERM; while :; do sleep 0.05; done", NULL};
    assert_int_equal(proc_spawn(&p, "polite", argv, log_path, err, sizeof err), 0);
    sleep_ms(100);
    assert_false(proc_stop(&p, 5.0));
    assert_true(WIFEXITED(p.status) && WEXITSTATUS(p.status) == 0);
}

static void test_proc_leaves_nothing_of_a_child_group_behind(void **state)
{
    (void)state;
    proc_t p;
    char err[256];
    /* The child starts a grandchild in its group, prints its pid and dies. */
    char *argv[] = {"/bin/sh", "-c", "sleep 30 & echo $!; exit 3", NULL};
    assert_int_equal(proc_spawn(&p, "parent", argv, log_path, err, sizeof err), 0);
    double t0 = now_s();
    while (!proc_poll(&p) && now_s() - t0 < 5)
        sleep_ms(10);
    assert_false(p.running);
    assert_true(WIFEXITED(p.status) && WEXITSTATUS(p.status) == 3);
    FILE *f = fopen(log_path, "r");
    long grandchild = 0;
    assert_int_equal(fscanf(f, "%ld", &grandchild), 1);
    fclose(f);
    /* SIGKILL is asynchronous: give the kernel a moment. */
    t0 = now_s();
    while (alive((pid_t)grandchild) && now_s() - t0 < 5)
        sleep_ms(10);
    assert_false(alive((pid_t)grandchild));
}

/* Two /proc/stat snapshots: idle + iowait grew by 50 on cpu0, 90 on cpu1, 200 on cpu10 (the
 * aggregate "cpu" line and cpu10 must not be read as cpu0 or cpu1). */
static const char *stat_before = "cpu  100 0 100 1000 10 0 0 0 0 0\n"
                                 "cpu0 50 0 50 500 5 0 0 0 0 0\n"
                                 "cpu1 50 0 50 500 5 0 0 0 0 0\n"
                                 "cpu10 1 0 1 100 0 0 0 0 0 0\n"
                                 "intr 12345\n";
static const char *stat_after = "cpu  400 0 100 1160 20 0 0 0 0 0\n"
                                "cpu0 100 0 50 540 15 0 0 0 0 0\n"
                                "cpu1 60 0 50 590 5 0 0 0 0 0\n"
                                "cpu10 1 0 1 300 0 0 0 0 0 0\n"
                                "intr 12399\n";

static void test_proc_cpu_idlest_picks_the_cpu_idle_longest(void **state)
{
    (void)state;
    cpu_set_t s;
    CPU_ZERO(&s);
    CPU_SET(0, &s);
    CPU_SET(1, &s);
    assert_int_equal(proc_cpu_idlest(stat_before, stat_after, &s), 1);
    CPU_SET(10, &s);
    assert_int_equal(proc_cpu_idlest(stat_before, stat_after, &s), 10);
    CPU_ZERO(&s);
    CPU_SET(0, &s); /* only the allowed ones count */
    assert_int_equal(proc_cpu_idlest(stat_before, stat_after, &s), 0);
    CPU_ZERO(&s);
    CPU_SET(5, &s); /* in neither snapshot */
    assert_int_equal(proc_cpu_idlest(stat_before, stat_after, &s), -1);
    CPU_SET(1, &s);
    assert_int_equal(proc_cpu_idlest(stat_before, stat_after, &s), 1);
    /* counters that went backwards (a CPU taken offline and back) are not a choice */
    CPU_ZERO(&s);
    CPU_SET(0, &s);
    CPU_SET(1, &s);
    assert_int_equal(proc_cpu_idlest(stat_after, stat_before, &s), -1);
}

static void test_proc_read_stat_has_this_machines_cpus(void **state)
{
    (void)state;
    static char buf[1 << 16];
    assert_int_equal(proc_read_stat(buf, sizeof buf), 0);
    cpu_set_t allowed;
    assert_int_equal(sched_getaffinity(0, sizeof allowed, &allowed), 0);
    int c = proc_cpu_idlest(buf, buf, &allowed); /* zero idle everywhere: the first allowed */
    assert_true(c >= 0);
    assert_true(CPU_ISSET((size_t)c, &allowed));
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_proc_spawn_reports_a_missing_program),
        cmocka_unit_test(test_proc_poll_sees_a_crash_and_names_the_signal),
        cmocka_unit_test(test_proc_stop_kills_a_child_that_ignores_sigterm),
        cmocka_unit_test(test_proc_stop_lets_a_polite_child_exit_on_sigterm),
        cmocka_unit_test(test_proc_leaves_nothing_of_a_child_group_behind),
        cmocka_unit_test(test_proc_cpu_idlest_picks_the_cpu_idle_longest),
        cmocka_unit_test(test_proc_read_stat_has_this_machines_cpus),
    };
    return cmocka_run_group_tests(tests, setup, teardown);
}
