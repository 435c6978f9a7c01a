/* The DDS tool chain from end to end: press.idl compiled by idlc, a participant on the
 * loopback-only configuration with a domain id reserved for this run, one sample written and read
 * back on the transient-local RuntimeStatus topic and on the best-effort DriveOutputs topic. */
#include <dirent.h>
#include <fcntl.h>
#include "press_test.h"

#include <stdlib.h>
#include <string.h>
#include <time.h>
#include <unistd.h>

#include "press_dds.h"

static int domain = -1;

static int reserve(void **state)
{
    (void)state;
    int fd;
    domain = pdds_domain_reserve(1, 99, &fd);
    return domain < 0 ? -1 : 0;
}

static void sleep_ms(int ms)
{
    struct timespec ts = {0, ms * 1000000L};
    nanosleep(&ts, NULL);
}

/* Every descriptor the participant opened (Cyclone's sockets) is close-on-exec: a child that
 * press-cell starts must not inherit them. */
static void test_dds_sockets_close_on_exec(void **state)
{
    (void)state;
    dds_entity_t pp = pdds_participant(domain);
    assert_true(pp > 0);
    DIR *d = opendir("/proc/self/fd");
    assert_non_null(d);
    int checked = 0;
    for (struct dirent *e; (e = readdir(d)) != NULL;) {
        int fd = atoi(e->d_name);
        if (e->d_name[0] < '0' || e->d_name[0] > '9' || fd <= 2 || fd == dirfd(d))
            continue;
        int fl = fcntl(fd, F_GETFD);
        if (fl < 0)
            continue;
        if (!(fl & FD_CLOEXEC))
            print_error("fd %d is not close-on-exec\n", fd);
        assert_true(fl & FD_CLOEXEC);
        checked++;
    }
    closedir(d);
    assert_true(checked >= 2); /* at least Cyclone's discovery and data sockets */
    dds_delete(pp);
}

static void test_dds_runtime_status_round_trip_on_loopback(void **state)
{
    (void)state;
    dds_entity_t pp = pdds_participant(domain);
    assert_true(pp > 0);
    /* The loopback configuration is what the participant runs with. */
    assert_non_null(strstr(getenv("CYCLONEDDS_URI"), "cyclonedds-local.xml"));
    dds_entity_t wr = pdds_writer(pp, PDDS_RUNTIME_STATUS);
    dds_entity_t rd = pdds_reader(pp, PDDS_RUNTIME_STATUS);
    assert_true(wr > 0 && rd > 0);
    assert_int_equal(pdds_wait_matched_writer(wr, 1, 5000), DDS_RETCODE_OK);

    press_RuntimeStatus out;
    memset(&out, 0, sizeof out);
    pdds_strlcpy(out.press_id, "smoke-1", sizeof out.press_id);
    pdds_strlcpy(out.active_profile, "soft-motion", sizeof out.active_profile);
    out.cycle = 4242;
    out.axis_state = press_AXIS_STANDSTILL;
    out.stats.latency_p99_us = 12.5;
    assert_int_equal(dds_write(wr, &out), DDS_RETCODE_OK);

    press_RuntimeStatus in;
    void *samples[1] = {&in};
    dds_sample_info_t info;
    int got = 0;
    for (int i = 0; i < 500 && !got; i++) {
        if (dds_take(rd, samples, &info, 1, 1) == 1 && info.valid_data)
            got = 1;
        else
            sleep_ms(10);
    }
    assert_true(got);
    assert_string_equal(in.press_id, "smoke-1");
    assert_string_equal(in.active_profile, "soft-motion");
    assert_int_equal(in.cycle, 4242);
    assert_int_equal(in.axis_state, press_AXIS_STANDSTILL);
    assert_near(in.stats.latency_p99_us, 12.5, 0);
    dds_delete(pp);
}

static void test_dds_drive_outputs_best_effort_round_trip(void **state)
{
    (void)state;
    dds_entity_t pp = pdds_participant(domain);
    dds_entity_t wr = pdds_writer(pp, PDDS_DRIVE_OUTPUTS);
    dds_entity_t rd = pdds_reader(pp, PDDS_DRIVE_OUTPUTS);
    assert_int_equal(pdds_wait_matched_reader(rd, 1, 5000), DDS_RETCODE_OK);
    press_DriveOutputs o;
    memset(&o, 0, sizeof o);
    pdds_strlcpy(o.press_id, "smoke-1", sizeof o.press_id);
    o.cycle = 7;
    o.controlword = 0x0F;
    o.modes_of_operation = 8;
    o.target_position = -123456;
    o.torque_offset = -321;
    press_DriveOutputs in;
    void *samples[1] = {&in};
    dds_sample_info_t info;
    int got = 0;
    /* Best effort: write again until one arrives (loopback loses none in practice). */
    for (int i = 0; i < 200 && !got; i++) {
        dds_write(wr, &o);
        sleep_ms(5);
        got = dds_take(rd, samples, &info, 1, 1) == 1 && info.valid_data;
    }
    assert_true(got);
    assert_int_equal(in.cycle, 7);
    assert_int_equal(in.controlword, 0x0F);
    assert_int_equal(in.modes_of_operation, 8);
    assert_int_equal(in.target_position, -123456);
    assert_int_equal(in.torque_offset, -321);
    dds_delete(pp);
}

/* ProfileStatus answers every upload: statuses of one name for three clients, written one after
 * the other, all reach a reader that takes them only afterwards (its history keeps each
 * client's own; with the topic's former KEEP_LAST 1 the reader held only the last one and the
 * first two clients never got their answers: the soak's lost uploads). A late joiner still
 * gets one status per name (durability service history 1): the bound of idl/README.md. */
static void test_dds_profile_status_every_answer_kept_late_joiner_one(void **state)
{
    (void)state;
    dds_entity_t pp_rt = pdds_participant(domain);
    dds_entity_t pp_cl = pdds_participant(domain);
    assert_true(pp_rt > 0 && pp_cl > 0);
    dds_entity_t wr = pdds_writer(pp_rt, PDDS_PROFILE_STATUS);
    dds_entity_t rd = pdds_reader(pp_cl, PDDS_PROFILE_STATUS);
    assert_true(wr > 0 && rd > 0);
    assert_int_equal(pdds_wait_matched_writer(wr, 1, 5000), DDS_RETCODE_OK);
    assert_int_equal(pdds_wait_matched_reader(rd, 1, 5000), DDS_RETCODE_OK);
    const char *clients[] = {"client-a", "client-b", "client-c"};
    for (uint32_t i = 0; i < 3; i++) {
        press_ProfileStatus ps;
        memset(&ps, 0, sizeof ps);
        pdds_strlcpy(ps.press_id, "smoke-1", sizeof ps.press_id);
        pdds_strlcpy(ps.name, "soft-motion", sizeof ps.name);
        pdds_strlcpy(ps.client_id, clients[i], sizeof ps.client_id);
        ps.seq = 100 + i;
        ps.accepted = true;
        ps.reasons = "";
        assert_int_equal(dds_write(wr, &ps), DDS_RETCODE_OK);
    }
    /* Reliable, so all three are acknowledged once dds_wait_for_acks returns. */
    assert_int_equal(dds_wait_for_acks(wr, DDS_SECS(5)), DDS_RETCODE_OK);
    int seen[3] = {0, 0, 0};
    void *buf[1] = {NULL};
    dds_sample_info_t si;
    int n;
    while ((n = dds_take(rd, buf, &si, 1, 1)) > 0) {
        const press_ProfileStatus *ps = buf[0];
        if (si.valid_data && ps->seq >= 100 && ps->seq < 103)
            seen[ps->seq - 100]++;
        dds_return_loan(rd, buf, n);
        buf[0] = NULL;
    }
    for (int i = 0; i < 3; i++) {
        if (seen[i] != 1)
            print_error("%s's status taken %d times (expected once)\n", clients[i], seen[i]);
        assert_int_equal(seen[i], 1);
    }
    /* The late joiner. */
    dds_entity_t pp_late = pdds_participant(domain);
    dds_entity_t late = pdds_reader(pp_late, PDDS_PROFILE_STATUS);
    assert_int_equal(pdds_wait_matched_reader(late, 1, 5000), DDS_RETCODE_OK);
    int got = 0;
    uint32_t last_seq = 0;
    for (int i = 0; i < 100; i++) {
        sleep_ms(10);
        while ((n = dds_take(late, buf, &si, 1, 1)) > 0) {
            if (si.valid_data) {
                got++;
                last_seq = ((const press_ProfileStatus *)buf[0])->seq;
            }
            dds_return_loan(late, buf, n);
            buf[0] = NULL;
        }
        if (got > 0 && i >= 20) /* 200 ms after the first: more would have come by then */
            break;
    }
    assert_int_equal(got, 1);
    assert_int_equal(last_seq, 102);
    dds_delete(pp_late);
    dds_delete(pp_cl);
    dds_delete(pp_rt);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_dds_runtime_status_round_trip_on_loopback),
        cmocka_unit_test(test_dds_drive_outputs_best_effort_round_trip),
        cmocka_unit_test(test_dds_sockets_close_on_exec),
        cmocka_unit_test(test_dds_profile_status_every_answer_kept_late_joiner_one),
    };
    return cmocka_run_group_tests(tests, reserve, NULL);
}
