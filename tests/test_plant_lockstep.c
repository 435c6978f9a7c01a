/* press-plant over DDS with a minimal master: starts the real press-plant process (lockstep mode,
 * and once in realtime mode)
 * on a domain reserved with pdds_domain_reserve(), brings the drive to Operation enabled through
 * the CiA 402 sequence, moves the crank in CSP, checks the echo protocol and the plant's truth,
 * raises a drive fault at run time through PlantControl and resets it, and finally checks that
 * frame drops by option show up as unanswered cycles and frames_missed. */
#include "press_test.h"

#include <signal.h>
#include <stdlib.h>
#include <string.h>
#include <sys/wait.h>
#include <time.h>
#include <unistd.h>

#include "press_dds.h"

#ifndef PLANT_BIN
#define PLANT_BIN "press-plant"
#endif

#define PRESS_ID       "lockstep-test"
#define COUNTS_PER_RAD (1048576.0 / (2.0 * M_PI))
#define RATIO          52.05 /* 10.41 x 5, config/press-50t.ini */

typedef struct master {
    int domain, lock_fd;
    pid_t plant;
    dds_entity_t pp, wr, rd, rd_truth, wr_ctl, ws;
    uint64_t cycle;
    press_DriveOutputs out;
    press_DriveInputs in;
    press_PlantTruth truth;
    unsigned late; /* answers that came after exchange() had given up on their cycle */
} master_t;

static master_t M;

static double now_s(void)
{
    struct timespec t;
    clock_gettime(CLOCK_MONOTONIC, &t);
    return (double)t.tv_sec + (double)t.tv_nsec * 1e-9;
}

/* Starts press-plant in lockstep on `domain` with up to 6 extra arguments (NULL-terminated).
 * The ideal plant (--ideal): these tests are about the process data protocol (echo, drops,
 * delays, faults, modes), and their position checks compare the crank angle with the motor's
 * through the ratio, which the realistic train's twist and backlash (0.5 mrad at the crank) and
 * the quantised feedback would blur; the realistic plant has its own tests (test_plant). */
static pid_t start_plant(int domain, const char *const *extra)
{
    char dom[16];
    snprintf(dom, sizeof dom, "%d", domain);
    const char *argv[24] = {PLANT_BIN, "--config", PRESS_SOURCE_DIR "/config/press-50t.ini",
                            "--press", PRESS_ID,   "--domain",
                            dom,       "--mode",   "lockstep",
                            "--quiet", "--ideal"};
    int n = 11;
    for (int i = 0; extra != NULL && extra[i] != NULL && n < 22; i++)
        argv[n++] = extra[i];
    argv[n] = NULL;
    pid_t pid = fork();
    if (pid == 0) {
        execv(PLANT_BIN, (char *const *)argv);
        _exit(127);
    }
    return pid;
}

static int stop_plant(pid_t pid)
{
    int st = 0;
    kill(pid, SIGTERM);
    waitpid(pid, &st, 0);
    return WIFEXITED(st) ? WEXITSTATUS(st) : -1;
}

/* Opens the master's side and starts the plant; waits until both directions are matched. */
static void master_open(master_t *m, const char *const *extra)
{
    memset(m, 0, sizeof *m);
    m->domain = pdds_domain_reserve(1, 99, &m->lock_fd);
    assert_true(m->domain >= 0);
    m->pp = pdds_participant(m->domain);
    assert_true(m->pp > 0);
    m->wr = pdds_writer(m->pp, PDDS_DRIVE_OUTPUTS);
    m->rd = pdds_reader(m->pp, PDDS_DRIVE_INPUTS);
    m->rd_truth = pdds_reader(m->pp, PDDS_PLANT_TRUTH);
    m->wr_ctl = pdds_writer(m->pp, PDDS_PLANT_CONTROL);
    assert_true(m->wr > 0 && m->rd > 0 && m->rd_truth > 0 && m->wr_ctl > 0);
    m->ws = dds_create_waitset(m->pp);
    dds_entity_t rc = dds_create_readcondition(m->rd, DDS_ANY_STATE);
    assert_int_equal(dds_waitset_attach(m->ws, rc, m->rd), 0);
    m->plant = start_plant(m->domain, extra);
    assert_true(m->plant > 0);
    assert_int_equal(pdds_wait_matched_writer(m->wr, 1, 15000), 0);
    assert_int_equal(pdds_wait_matched_reader(m->rd, 1, 15000), 0);
    assert_int_equal(pdds_wait_matched_writer(m->wr_ctl, 1, 15000), 0);
    pdds_strlcpy(m->out.press_id, PRESS_ID, sizeof m->out.press_id);
    m->out.modes_of_operation = 8;
}

static void master_close(master_t *m)
{
    int rc = stop_plant(m->plant);
    m->plant = 0;
    assert_int_equal(rc, 0); /* SIGTERM: clean exit, status 0 */
    dds_delete(m->pp);
    close(m->lock_fd);
}

/* One lockstep exchange: writes DriveOutputs(cycle) and waits up to timeout_ms for the
 * DriveInputs that echoes it. Returns 1 when answered; an answer to an earlier cycle that comes
 * meanwhile (one given up on: slow, not dropped) is counted in m->late. */
static int exchange(master_t *m, int timeout_ms)
{
    m->out.cycle = ++m->cycle;
    m->out.master_time_ns = m->cycle * 1000000ull;
    assert_int_equal(dds_write(m->wr, &m->out), 0);
    double deadline = now_s() + timeout_ms * 1e-3;
    for (;;) {
        press_DriveInputs s;
        void *ptr = &s;
        dds_sample_info_t si;
        while (dds_take(m->rd, &ptr, &si, 1, 1) > 0) {
            if (si.valid_data && strcmp(s.press_id, PRESS_ID) == 0 && s.cycle_echo < m->cycle)
                m->late++;
            if (si.valid_data && strcmp(s.press_id, PRESS_ID) == 0 && s.cycle_echo == m->cycle) {
                m->in = s;
                press_PlantTruth t;
                void *tp = &t;
                while (dds_take(m->rd_truth, &tp, &si, 1, 1) > 0)
                    if (si.valid_data)
                        m->truth = t;
                return 1;
            }
        }
        double left = deadline - now_s();
        if (left <= 0.0)
            return 0;
        dds_waitset_wait(m->ws, NULL, 0, (dds_duration_t)(left * 1e9));
    }
}

/* Exchanges with retries: a best-effort sample may be lost on loopback (rarely). Each attempt
 * waits up to 3 s: a retry is a new cycle the plant also runs, so a retry after a merely late
 * answer (a loaded machine, seen at 0.5 s) would make the plant's cycle count run ahead. */
static void exchange_ok(master_t *m)
{
    for (int attempt = 0; attempt < 5; attempt++)
        if (exchange(m, 3000))
            return;
    fail_msg("no DriveInputs for cycle %llu", (unsigned long long)m->cycle);
}

static void enable_drive(master_t *m)
{
    m->out.controlword = 0x00;
    exchange_ok(m);
    assert_int_equal(m->in.statusword & 0x4F, 0x40); /* Switch on disabled */
    m->out.target_position = m->in.position_actual;
    m->out.controlword = 0x06;
    exchange_ok(m);
    assert_int_equal(m->in.statusword & 0x6F, 0x21); /* Ready to switch on */
    m->out.controlword = 0x0F;
    exchange_ok(m);
    assert_int_equal(m->in.statusword & 0x6F, 0x27); /* Operation enabled */
    assert_int_equal(m->in.modes_display, 8);
}

/* Enable, then a CSP move of the crank by +0.5 rad in 1 s (cycloidal), then hold: the drive's
 * position actual ends within 20 counts of the target (the loops settle on a 2^20-count encoder
 * well inside that), PlantTruth's crank angle moved 0.5 rad (within 1e-4 rad), drive time is
 * cycle x 1 ms, and every cycle was answered with its own echo. */
static void enable_and_move(master_t *m)
{
    enable_drive(m);
    double th0 = m->truth.crank_angle_rad;
    int32_t p0 = m->in.position_actual;
    const double dist = 0.5, T = 1.0;
    const int n = 1000;
    double t0 = now_s();
    for (int k = 1; k <= n + 200; k++) {
        double t = k <= n ? k * 1e-3 : T, u = t / T;
        double x = dist * (u - sin(2 * M_PI * u) / (2 * M_PI)); /* cycloidal rest to rest */
        double tm = (k - 0.5) * 1e-3, um = tm / T;
        double w = k <= n ? dist / T * (1 - cos(2 * M_PI * um)) : 0.0;
        m->out.target_position = p0 + (int32_t)lround(x * RATIO * COUNTS_PER_RAD);
        m->out.velocity_offset = (int32_t)lround(w * RATIO * COUNTS_PER_RAD);
        exchange_ok(m);
        assert_int_equal(m->in.cycle_echo, m->cycle);
        assert_int_equal(m->in.statusword & 0x6F, 0x27);
    }
    double rate = (double)(n + 200) * 1e-3 / (now_s() - t0);
    print_message("lockstep over DDS: %.1fx real time (%d cycles)\n", rate, n + 200);
    int32_t err = (int32_t)((uint32_t)m->out.target_position - (uint32_t)m->in.position_actual);
    assert_true(abs(err) <= 20);
    assert_near(m->truth.crank_angle_rad - th0, dist, 1e-4);
    /* Drive time counts the cycles the plant simulated: one per outputs sample it received, so
     * the master's cycle count less the (rare) best-effort samples lost on the way. */
    assert_int_equal(m->in.drive_time_ns % 1000000ull, 0);
    assert_true(m->in.drive_time_ns <= m->cycle * 1000000ull);
    assert_true(m->in.drive_time_ns + 5 * 1000000ull >= m->cycle * 1000000ull);
    assert_int_equal(m->in.error_code, 0);
    assert_int_equal(m->in.frames_missed, 0); /* lockstep: no cycle without fresh outputs */
}

static void test_plant_lockstep_enables_and_moves_over_dds(void **state)
{
    (void)state;
    master_t *m = &M;
    master_open(m, NULL);
    enable_and_move(m);

    /* Run-time fault injection: PlantControl raises a drive fault; the drive reacts and the
     * master resets it with a rising edge of bit 7. */
    press_PlantControl c;
    memset(&c, 0, sizeof c);
    pdds_strlcpy(c.press_id, PRESS_ID, sizeof c.press_id);
    c.seq = 1;
    c.force_scale = 1.0;
    c.raise_fault = 0xFF42;
    assert_int_equal(dds_write(m->wr_ctl, &c), 0);
    int k = 0;
    while ((m->in.statusword & 0x4F) != 0x08 && k++ < 500) {
        exchange_ok(m);
        struct timespec ts = {0, 1000000}; /* give the reliable control sample time to land */
        nanosleep(&ts, NULL);
    }
    assert_int_equal(m->in.statusword & 0x4F, 0x08);
    assert_int_equal(m->in.error_code, 0xFF42);
    m->out.controlword = 0x80;
    exchange_ok(m);
    assert_int_equal(m->in.statusword & 0x4F, 0x40);
    assert_int_equal(m->in.error_code, 0);
    master_close(m);
}

/* The same exchange with --wait listener (the plant answers inside Cyclone's data-available
 * callback instead of waking a waitset): same protocol, same motion. */
static void test_plant_lockstep_listener_mode_moves_the_same(void **state)
{
    (void)state;
    master_t *m = &M;
    master_open(m, (const char *const[]){"--wait", "listener", NULL});
    enable_and_move(m);
    master_close(m);
}

/* --drop-pct 30: about 30 % of the exchanges get no answer (the drive ran those cycles without
 * fresh outputs) and the drive's frames_missed counts exactly the unanswered ones. 300 exchanges:
 * the count is binomial (mean 90, sd 8), so 50..130 cannot fail by chance in practice (5 sd). */
static void test_plant_lockstep_drops_frames_by_option(void **state)
{
    (void)state;
    master_t *m = &M;
    master_open(m, (const char *const[]){"--drop-pct", "30", NULL});
    unsigned unanswered = 0;
    m->out.controlword = 0x00;
    for (int k = 0; k < 300; k++)
        unanswered += !exchange(m, 50);
    /* One more answered exchange to read the final count. */
    unsigned extra = 0;
    while (!exchange(m, 50))
        extra++;
    /* Answers that came after their 50 ms (a loaded machine) arrive before the last one (the
     * plant answers in cycle order): they were slow, not dropped. */
    unsigned never = unanswered + extra - m->late;
    print_message("drop 30 %%: %u of 300 unanswered in 50 ms (%u of them answered late), "
                  "frames_missed %u\n",
                  unanswered + extra, m->late, (unsigned)m->in.frames_missed);
    assert_true(unanswered >= 50 && unanswered <= 130);
    /* Every drop is an exchange never answered; one can also go unanswered because a
     * best-effort sample was lost (rare on loopback): allow 3 of those. */
    assert_true(m->in.frames_missed <= never);
    assert_true(m->in.frames_missed + 3 >= never);
    master_close(m);
}

/* --freeze-after 20: the drive answers 20 cycles, then stops simulating and answering. */
static void test_plant_lockstep_freezes_after_n_cycles(void **state)
{
    (void)state;
    master_t *m = &M;
    master_open(m, (const char *const[]){"--freeze-after", "20", NULL});
    /* The plant freezes after its own 20th cycle. A retry of exchange_ok is a new cycle the plant
     * also runs, so 20 calls of it could reach the freeze before 20 answers came (seen once on a
     * fresh clone: a lost answer early, then "no DriveInputs for cycle 25"). The plant's clock in
     * its answers tells how many cycles it ran: exchange until it says 20 (bounded). */
    for (int k = 0; k < 40 && m->in.drive_time_ns < 20 * 1000000ull; k++)
        (void)exchange(m, 3000);
    assert_int_equal(m->in.drive_time_ns, 20 * 1000000ull);
    for (int k = 0; k < 5; k++)
        assert_false(exchange(m, 50));
    master_close(m);
}

/* Writes the next cycle and collects every DriveInputs arriving within timeout_ms; returns the
 * newest echo seen (0 when none). */
static uint64_t send_collect(master_t *m, int timeout_ms)
{
    m->out.cycle = ++m->cycle;
    assert_int_equal(dds_write(m->wr, &m->out), 0);
    uint64_t echo = 0;
    double deadline = now_s() + timeout_ms * 1e-3;
    while (now_s() < deadline) {
        press_DriveInputs s;
        void *ptr = &s;
        dds_sample_info_t si;
        while (dds_take(m->rd, &ptr, &si, 1, 1) > 0)
            if (si.valid_data && s.cycle_echo > echo)
                echo = s.cycle_echo;
        dds_waitset_wait(m->ws, NULL, 0, DDS_MSECS(5));
    }
    return echo;
}

/* --delay-pct 100 --delay-cycles 2: every answer leaves two exchanges late, so after writing
 * cycle k the master sees the echo of cycle k - 2 (and never its own). */
static void test_plant_lockstep_delays_answers(void **state)
{
    (void)state;
    master_t *m = &M;
    master_open(m, (const char *const[]){"--delay-pct", "100", "--delay-cycles", "2", NULL});
    int lag2 = 0;
    for (int k = 0; k < 20; k++) {
        uint64_t echo = send_collect(m, 20);
        assert_true(echo != m->cycle);
        lag2 += m->cycle > 2 && echo == m->cycle - 2;
    }
    /* A best-effort sample may be lost now and then: 16 of 18 is plenty to show the lag. */
    assert_true(lag2 >= 16);
    master_close(m);
}

/* Realtime mode: the plant runs on its own 1 kHz clock. A master paced at 1 kHz enables the
 * drive, then falls silent for 200 ms: the drive counts the ticks without fresh outputs in
 * frames_missed (at least 100 of the 200; the plant's own clock may slip under load) and, being
 * enabled, quick-stops and faults with process-data loss 0x8130 after pd_loss_cycles. */
static void test_plant_realtime_counts_missed_frames_and_faults_on_loss(void **state)
{
    (void)state;
    master_t *m = &M;
    master_open(m, (const char *const[]){"--mode", "realtime", NULL});
    struct timespec next;
    clock_gettime(CLOCK_MONOTONIC, &next);
    int seen_enabled = 0;
    press_DriveInputs last;
    memset(&last, 0, sizeof last);
    for (int k = 0; k < 400 && !(seen_enabled && k > 300); k++) {
        m->out.cycle = ++m->cycle;
        m->out.controlword = k < 100 ? 0x00 : (k < 200 ? 0x06 : 0x0F);
        m->out.target_position = last.position_actual;
        dds_write(m->wr, &m->out);
        next.tv_nsec += 1000000;
        if (next.tv_nsec >= 1000000000) {
            next.tv_nsec -= 1000000000;
            next.tv_sec++;
        }
        clock_nanosleep(CLOCK_MONOTONIC, TIMER_ABSTIME, &next, NULL);
        press_DriveInputs s;
        void *ptr = &s;
        dds_sample_info_t si;
        while (dds_take(m->rd, &ptr, &si, 1, 1) > 0)
            if (si.valid_data && strcmp(s.press_id, PRESS_ID) == 0)
                last = s;
        seen_enabled |= (last.statusword & 0x6F) == 0x27;
    }
    assert_true(seen_enabled);
    assert_true(last.cycle_echo + 20 >= m->cycle); /* answers follow the master's cycles */
    uint32_t missed0 = last.frames_missed;
    struct timespec pause = {0, 200000000};
    nanosleep(&pause, NULL);
    press_DriveInputs s;
    void *ptr = &s;
    dds_sample_info_t si;
    for (int tries = 0; tries < 100; tries++) {
        while (dds_take(m->rd, &ptr, &si, 1, 1) > 0)
            if (si.valid_data && strcmp(s.press_id, PRESS_ID) == 0)
                last = s;
        if (last.frames_missed >= missed0 + 100)
            break;
        dds_waitset_wait(m->ws, NULL, 0, DDS_MSECS(10));
    }
    print_message("realtime: %u frames missed during a 200 ms silence, error 0x%04X\n",
                  (unsigned)(last.frames_missed - missed0), (unsigned)last.error_code);
    assert_true(last.frames_missed >= missed0 + 100);
    assert_int_equal(last.error_code, 0x8130);
    assert_int_equal(last.statusword & 0x4F, 0x08); /* Fault, after the quick stop */
    master_close(m);
}

/* Waits up to timeout_s for pid to exit; returns its exit status (-1 on a timeout or a signal). */
static int wait_exit(pid_t pid, double timeout_s)
{
    double deadline = now_s() + timeout_s;
    int st = 0;
    while (now_s() < deadline) {
        if (waitpid(pid, &st, WNOHANG) == pid)
            return WIFEXITED(st) ? WEXITSTATUS(st) : -1;
        struct timespec ts = {0, 10000000};
        nanosleep(&ts, NULL);
    }
    kill(pid, SIGKILL);
    waitpid(pid, NULL, 0);
    return -1;
}

/* --profile takes the workpiece force from a profile (prof_load); the process runs 50 realtime
 * cycles and exits 0 (--max-cycles). A missing profile or a bad option is refused at start with
 * exit status 1 or 2, before any DDS traffic. */
static void test_plant_profile_option_and_bad_arguments(void **state)
{
    (void)state;
    int fd = -1, domain = pdds_domain_reserve(1, 99, &fd);
    assert_true(domain >= 0);
    const char *ok[] = {"--mode", "realtime",  "--max-cycles",
                        "50",     "--profile", PRESS_SOURCE_DIR "/profiles/soft-motion.json",
                        NULL};
    M.plant = start_plant(domain, ok);
    assert_int_equal(wait_exit(M.plant, 20.0), 0);
    const char *missing[] = {"--profile", PRESS_SOURCE_DIR "/profiles/no-such-profile.json", NULL};
    M.plant = start_plant(domain, missing);
    assert_int_equal(wait_exit(M.plant, 20.0), 1);
    const char *bad[] = {"--drop-pct", "150", NULL};
    M.plant = start_plant(domain, bad);
    assert_int_equal(wait_exit(M.plant, 20.0), 2);
    M.plant = 0;
    close(fd);
}

/* A failed assertion leaves the plant running: stop it so that nothing outlives the test. */
static int teardown(void **state)
{
    (void)state;
    if (M.plant > 0 && waitpid(M.plant, NULL, WNOHANG) == 0) {
        kill(M.plant, SIGKILL);
        waitpid(M.plant, NULL, 0);
    }
    M.plant = 0;
    return 0;
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test_teardown(test_plant_lockstep_enables_and_moves_over_dds, teardown),
        cmocka_unit_test_teardown(test_plant_lockstep_listener_mode_moves_the_same, teardown),
        cmocka_unit_test_teardown(test_plant_lockstep_drops_frames_by_option, teardown),
        cmocka_unit_test_teardown(test_plant_lockstep_freezes_after_n_cycles, teardown),
        cmocka_unit_test_teardown(test_plant_lockstep_delays_answers, teardown),
        cmocka_unit_test_teardown(test_plant_realtime_counts_missed_frames_and_faults_on_loss,
                                  teardown),
        cmocka_unit_test_teardown(test_plant_profile_option_and_bad_arguments, teardown),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
