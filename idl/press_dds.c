#include "press_dds.h"

#include "press/axis_state.h"

#include <dirent.h>
#include <errno.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>
#include <fcntl.h>
#include <sys/file.h>
#include <unistd.h>
#include <pthread.h>
#include <sched.h>
#include <limits.h>

#ifndef PRESS_SOURCE_DIR
#define PRESS_SOURCE_DIR "."
#endif

static const struct {
    const char *name;
    const dds_topic_descriptor_t *desc;
} topics[PDDS_TOPIC_COUNT] = {
    [PDDS_DRIVE_OUTPUTS] = {"press_DriveOutputs", &press_DriveOutputs_desc},
    [PDDS_DRIVE_INPUTS] = {"press_DriveInputs", &press_DriveInputs_desc},
    [PDDS_PLANT_TRUTH] = {"press_PlantTruth_v3", &press_PlantTruth_desc},
    [PDDS_PRESS_STATE] = {"press_PressState_v2", &press_PressState_desc},
    [PDDS_RUNTIME_STATUS] = {"press_RuntimeStatus", &press_RuntimeStatus_desc},
    [PDDS_ALARM] = {"press_Alarm", &press_Alarm_desc},
    [PDDS_PRESS_COMMAND] = {"press_PressCommand_v2", &press_PressCommand_desc},
    [PDDS_COMMAND_RESULT] = {"press_CommandResult_v2", &press_CommandResult_desc},
    [PDDS_PROFILE_UPLOAD] = {"press_ProfileUpload", &press_ProfileUpload_desc},
    [PDDS_PROFILE_STATUS] = {"press_ProfileStatus", &press_ProfileStatus_desc},
    [PDDS_PLANT_CONTROL] = {"press_PlantControl", &press_PlantControl_desc},
    [PDDS_PROFILE_LIST] = {"press_ProfileList", &press_ProfileList_desc},
    [PDDS_CONTRACT] = {"press_Contract", &press_ContractInfo_desc},
};

/* The IDL type each topic carries (the type name without its module), for ContractInfo. */
static const char *const type_names[PDDS_TOPIC_COUNT] = {
    [PDDS_DRIVE_OUTPUTS] = "DriveOutputs",   [PDDS_DRIVE_INPUTS] = "DriveInputs",
    [PDDS_PLANT_TRUTH] = "PlantTruth",       [PDDS_PRESS_STATE] = "PressState",
    [PDDS_RUNTIME_STATUS] = "RuntimeStatus", [PDDS_ALARM] = "Alarm",
    [PDDS_PRESS_COMMAND] = "PressCommand",   [PDDS_COMMAND_RESULT] = "CommandResult",
    [PDDS_PROFILE_UPLOAD] = "ProfileUpload", [PDDS_PROFILE_STATUS] = "ProfileStatus",
    [PDDS_PLANT_CONTROL] = "PlantControl",   [PDDS_PROFILE_LIST] = "ProfileList",
    [PDDS_CONTRACT] = "ContractInfo",
};

void pdds_contract_topics(char *buf, size_t n)
{
    size_t k = 0;
    buf[0] = '\0';
    for (int t = 0; t < PDDS_TOPIC_COUNT; t++) {
        int w = snprintf(buf + k, n - k, "%s%s=%s", k ? " " : "", type_names[t], topics[t].name);
        if (w < 0 || (size_t)w >= n - k)
            break;
        k += (size_t)w;
    }
}

int pdds_domain_from_env(int cli_domain)
{
    if (cli_domain >= 0)
        return cli_domain;
    const char *e = getenv("PRESS_DOMAIN");
    if (e != NULL && *e != '\0') {
        char *end = NULL;
        long v = strtol(e, &end, 10);
        if (end != e && *end == '\0' && v >= 0 && v <= 230)
            return (int)v;
        fprintf(stderr, "PRESS_DOMAIN=%s is not a domain id in [0, 230]; using 0\n", e);
    }
    return 0;
}

/* ---- deployment: network configuration and security identity ------------------------------ */

/* The process's choices, set once from the command line before the participant is created. */
static struct {
    char config[4096];  /* --dds-config, absolute; "" when not given */
    char sec_dir[4096]; /* --security DIR, absolute; "" when open */
    char role[64];      /* --security .../ROLE */
    char presses[PDDS_MAX_PRESSES][33];
    int n_presses;
    char banner[4300];
} dep = {.presses = {"press-1"}, .n_presses = 1};

static int readable(const char *path)
{
    return access(path, R_OK) == 0;
}

int pdds_set_config(const char *prog, const char *file)
{
    char abs[PATH_MAX];
    if (file == NULL || *file == '\0') {
        fprintf(stderr, "%s: --dds-config needs a file\n", prog);
        return -1;
    }
    if (!readable(file) || realpath(file, abs) == NULL) {
        fprintf(stderr, "%s: --dds-config %s: %s\n", prog, file, strerror(errno));
        return -1;
    }
    if (strlen(abs) >= sizeof dep.config) {
        fprintf(stderr, "%s: --dds-config %s: path longer than %zu characters\n", prog, file,
                sizeof dep.config - 1);
        return -1;
    }
    pdds_strlcpy(dep.config, abs, sizeof dep.config);
    /* Also for the child processes (press-cell's), which inherit the environment. */
    char uri[sizeof dep.config + 8];
    snprintf(uri, sizeof uri, "file://%s", abs);
    setenv("CYCLONEDDS_URI", uri, 1);
    return 0;
}

int pdds_set_security(const char *prog, const char *dir_role)
{
    char abs[PATH_MAX];
    if (dir_role == NULL || *dir_role == '\0') {
        fprintf(stderr, "%s: --security needs DIR/ROLE (a folder made by make pki)\n", prog);
        return -1;
    }
    if (realpath(dir_role, abs) == NULL) {
        fprintf(stderr, "%s: --security %s: %s (expected DIR/ROLE, a folder made by make pki)\n",
                prog, dir_role, strerror(errno));
        return -1;
    }
    char *slash = strrchr(abs, '/');
    if (slash == NULL || slash == abs || strlen(slash + 1) >= sizeof dep.role ||
        strlen(abs) + 32 >= sizeof dep.sec_dir) {
        fprintf(stderr, "%s: --security %s: expected DIR/ROLE (role name at most %zu characters)\n",
                prog, dir_role, sizeof dep.role - 1);
        return -1;
    }
    static const char *const role_files[] = {"cert.pem", "key.pem", "permissions.p7s"};
    static const char *const dir_files[] = {"identity_ca.pem", "permissions_ca.pem",
                                            "governance.p7s"};
    char path[PATH_MAX + 64];
    for (size_t i = 0; i < sizeof role_files / sizeof role_files[0]; i++) {
        snprintf(path, sizeof path, "%s/%s", abs, role_files[i]);
        if (!readable(path)) {
            fprintf(stderr, "%s: --security %s: %s: %s (make pki DIR=... makes it)\n", prog,
                    dir_role, path, strerror(errno));
            return -1;
        }
    }
    pdds_strlcpy(dep.role, slash + 1, sizeof dep.role);
    *slash = '\0';
    for (size_t i = 0; i < sizeof dir_files / sizeof dir_files[0]; i++) {
        snprintf(path, sizeof path, "%s/%s", abs, dir_files[i]);
        if (!readable(path)) {
            fprintf(stderr, "%s: --security %s: %s: %s (make pki DIR=... makes it)\n", prog,
                    dir_role, path, strerror(errno));
            dep.role[0] = '\0';
            return -1;
        }
    }
    pdds_strlcpy(dep.sec_dir, abs, sizeof dep.sec_dir);
    return 0;
}

int pdds_option(const char *prog, const char *opt, const char *val)
{
    int dds_config = strcmp(opt, "--dds-config") == 0;
    if (!dds_config && strcmp(opt, "--security") != 0)
        return 0;
    if (val == NULL) {
        fprintf(stderr, "%s: %s needs a value\n", prog, opt);
        return -1;
    }
    int r = dds_config ? pdds_set_config(prog, val) : pdds_set_security(prog, val);
    return r == 0 ? 2 : -1;
}

void pdds_set_presses(const char *const *press_ids, int n)
{
    if (n > PDDS_MAX_PRESSES)
        n = PDDS_MAX_PRESSES;
    dep.n_presses = n > 0 ? n : 0;
    for (int i = 0; i < dep.n_presses; i++)
        pdds_strlcpy(dep.presses[i], press_ids[i], sizeof dep.presses[i]);
}

void pdds_set_press(const char *press_id)
{
    pdds_set_presses(&press_id, 1);
}

const char *pdds_security_role(void)
{
    return dep.role[0] ? dep.role : NULL;
}

const char *pdds_security_dir(void)
{
    return dep.role[0] ? dep.sec_dir : NULL;
}

const char *pdds_config_file(void)
{
    return dep.config[0] ? dep.config : NULL;
}

const char *pdds_security_banner(void)
{
    if (dep.role[0] == '\0')
        return "domain open: no --security, any participant on the domain may read and command";
    snprintf(dep.banner, sizeof dep.banner, "DDS Security as role %s (%s)", dep.role, dep.sec_dir);
    return dep.banner;
}

static void default_uri(void)
{
    if (getenv("CYCLONEDDS_URI") == NULL) {
        char uri[4096];
        const char *cfg = getenv("PRESS_DDS_CONFIG");
        if (cfg != NULL)
            snprintf(uri, sizeof uri, "file://%s", cfg);
        else
            snprintf(uri, sizeof uri, "file://%s/config/cyclonedds-local.xml", PRESS_SOURCE_DIR);
        setenv("CYCLONEDDS_URI", uri, 1);
    }
}

void pdds_cloexec_all(void)
{
    DIR *d = opendir("/proc/self/fd");
    if (d == NULL)
        return;
    int self = dirfd(d);
    for (struct dirent *e; (e = readdir(d)) != NULL;) {
        char *end = NULL;
        long fd = strtol(e->d_name, &end, 10);
        if (end == e->d_name || *end != '\0' || fd <= 2 || fd == self)
            continue;
        int fl = fcntl((int)fd, F_GETFD);
        if (fl >= 0 && !(fl & FD_CLOEXEC))
            fcntl((int)fd, F_SETFD, fl | FD_CLOEXEC);
    }
    closedir(d);
}

/* The Security element of the configuration for the chosen identity (see the notes on DDS
 * Security: file: URIs, the whole section in one fragment, AccessControl always given, because
 * without it Cyclone silently allows everything). */
static char *security_xml(void)
{
    const char *d = dep.sec_dir, *r = dep.role;
    size_t n = 6 * strlen(d) + 3 * strlen(r) + 1024;
    char *x = malloc(n);
    if (x == NULL)
        return NULL;
    snprintf(x, n,
             "<Domain Id=\"any\"><Security><Authentication>"
             "<IdentityCA>file:%s/identity_ca.pem</IdentityCA>"
             "<IdentityCertificate>file:%s/%s/cert.pem</IdentityCertificate>"
             "<PrivateKey>file:%s/%s/key.pem</PrivateKey></Authentication>"
             "<AccessControl><Governance>file:%s/governance.p7s</Governance>"
             "<PermissionsCA>file:%s/permissions_ca.pem</PermissionsCA>"
             "<Permissions>file:%s/%s/permissions.p7s</Permissions></AccessControl>"
             "</Security></Domain>",
             d, d, r, d, r, d, d, d, r);
    return x;
}

/* Creates the participant: with the environment's configuration alone when there is nothing to
 * add, else with that configuration plus the security section and `extra` (an XML fragment, may
 * be NULL) in CYCLONEDDS_URI for the creation only (child processes and later participants get
 * the plain one back). Not dds_create_domain: a domain created so outlives the participant, and
 * its threads (encrypting) would still run while exit() tears down OpenSSL (seen: SIGSEGV in
 * EVP_CipherInit_ex at exit); the implicit domain goes with the last participant. */
static dds_entity_t create(int domain_id, const char *extra)
{
    /* Cyclone 0.10.2 opens its sockets without close-on-exec: a child that press-cell starts
     * would inherit them (and keep the ports bound after the parent is gone). */
    if (dep.role[0] == '\0' && extra == NULL) {
        dds_entity_t pp = dds_create_participant((dds_domainid_t)domain_id, NULL, NULL);
        pdds_cloexec_all();
        return pp;
    }
    const char *base = getenv("CYCLONEDDS_URI");
    char *saved = strdup(base);
    char *sec = dep.role[0] ? security_xml() : NULL;
    size_t n = strlen(base) + (sec ? strlen(sec) : 0) + (extra ? strlen(extra) : 0) + 4;
    char *cfg = malloc(n);
    if (saved == NULL || cfg == NULL || (dep.role[0] && sec == NULL)) {
        free(saved);
        free(cfg);
        free(sec);
        return DDS_RETCODE_OUT_OF_RESOURCES;
    }
    snprintf(cfg, n, "%s%s%s%s%s", base, sec ? "," : "", sec ? sec : "", extra ? "," : "",
             extra ? extra : "");
    setenv("CYCLONEDDS_URI", cfg, 1);
    dds_entity_t pp = dds_create_participant((dds_domainid_t)domain_id, NULL, NULL);
    pdds_cloexec_all();
    setenv("CYCLONEDDS_URI", saved, 1);
    free(saved);
    free(cfg);
    free(sec);
    return pp;
}

dds_entity_t pdds_participant(int domain_id)
{
    default_uri();
    return create(domain_id, NULL);
}

dds_entity_t pdds_participant_rt(int domain_id, int recv_prio)
{
    default_uri();
    if (recv_prio <= 0)
        return pdds_participant(domain_id);
    struct sched_param sp = {.sched_priority = recv_prio};
    pthread_attr_t a;
    pthread_attr_init(&a);
    int permitted = pthread_attr_setschedpolicy(&a, SCHED_FIFO) == 0 &&
                    pthread_attr_setschedparam(&a, &sp) == 0;
    pthread_attr_destroy(&a);
    /* The attribute calls only validate; whether the process may use SCHED_FIFO shows when a
     * thread asks for it. */
    if (permitted) {
        struct sched_param old;
        int pol = 0;
        pthread_getschedparam(pthread_self(), &pol, &old);
        permitted = pthread_setschedparam(pthread_self(), SCHED_FIFO, &sp) == 0;
        if (permitted)
            pthread_setschedparam(pthread_self(), pol, &old);
    }
    if (!permitted) {
        fprintf(stderr,
                "press_dds: warning: realtime priority %d for DDS receive not permitted; "
                "normal priority\n",
                recv_prio);
        return pdds_participant(domain_id);
    }
    char threads[256];
    snprintf(threads, sizeof threads,
             "<Threads><Thread Name=\"recv\"><Scheduling><Class>realtime</Class>"
             "<Priority>%d</Priority></Scheduling></Thread></Threads>",
             recv_prio);
    dds_entity_t pp = create(domain_id, threads);
    if (pp < 0) {
        fprintf(stderr,
                "press_dds: warning: DDS receive thread at realtime priority failed "
                "(%s); normal priority\n",
                dds_strretcode(pp));
        pp = pdds_participant(domain_id);
    }
    return pp;
}

const char *pdds_topic_name(pdds_topic_t t)
{
    return topics[t].name;
}

const dds_topic_descriptor_t *pdds_descriptor(pdds_topic_t t)
{
    return topics[t].desc;
}

dds_qos_t *pdds_qos(pdds_topic_t t)
{
    dds_qos_t *q = dds_create_qos();
    switch (t) {
    case PDDS_DRIVE_OUTPUTS:
    case PDDS_DRIVE_INPUTS:
    case PDDS_PLANT_TRUTH:
    case PDDS_PRESS_STATE:
        /* Cyclic data: the newest value is all that matters; a write never blocks. */
        dds_qset_reliability(q, DDS_RELIABILITY_BEST_EFFORT, 0);
        dds_qset_history(q, DDS_HISTORY_KEEP_LAST, 1);
        dds_qset_durability(q, DDS_DURABILITY_VOLATILE);
        dds_qset_liveliness(q, DDS_LIVELINESS_AUTOMATIC, DDS_MSECS(PDDS_LIVELINESS_MS));
        /* A deadline only where the writer is not the realtime cycle (the runtime's main thread
         * writes PressState, the plant's loop PlantTruth): the drive exchange has its own
         * watchdog and its write path stays as it is. In lockstep nothing is written while the
         * axis rests, so a reader asking for the deadline is told then too (idl/README.md). */
        if (t == PDDS_PRESS_STATE || t == PDDS_PLANT_TRUTH)
            dds_qset_deadline(q, DDS_MSECS(PDDS_DEADLINE_CYCLIC_MS));
        break;
    case PDDS_RUNTIME_STATUS:
        dds_qset_reliability(q, DDS_RELIABILITY_RELIABLE, DDS_SECS(1));
        dds_qset_history(q, DDS_HISTORY_KEEP_LAST, 1);
        dds_qset_durability(q, DDS_DURABILITY_TRANSIENT_LOCAL);
        dds_qset_deadline(q, DDS_MSECS(PDDS_DEADLINE_STATUS_MS));
        dds_qset_liveliness(q, DDS_LIVELINESS_AUTOMATIC, DDS_MSECS(PDDS_LIVELINESS_MS));
        break;
    case PDDS_PROFILE_STATUS:
        /* Each upload's answer, to a client that waits for it: KEEP_LAST 1 (as the topics below)
         * let the next status of the same name replace one its reader had not acknowledged yet
         * (a sample lost on a loaded host's socket is sent again from the writer's history, and
         * the history held only the newer one). Measured: 2 clients x 500 fresh uploads of the
         * same two names, 1-4 answers lost per 600-1000 though the runtime answered every one.
         * PDDS_STATUS_DEPTH per instance keeps every status until it is acknowledged; late
         * joiners still get the last one per instance (durability service history 1). Readers
         * ask for the same depth: another client's status must not replace ours before it is
         * taken. */
        dds_qset_reliability(q, DDS_RELIABILITY_RELIABLE, DDS_SECS(1));
        dds_qset_history(q, DDS_HISTORY_KEEP_LAST, PDDS_STATUS_DEPTH);
        dds_qset_durability(q, DDS_DURABILITY_TRANSIENT_LOCAL);
        dds_qset_durability_service(q, 0, DDS_HISTORY_KEEP_LAST, 1, DDS_LENGTH_UNLIMITED,
                                    DDS_LENGTH_UNLIMITED, DDS_LENGTH_UNLIMITED);
        break;
    case PDDS_PLANT_CONTROL:
    case PDDS_PROFILE_LIST:
    case PDDS_CONTRACT:
        /* Last value per instance for late joiners. */
        dds_qset_reliability(q, DDS_RELIABILITY_RELIABLE, DDS_SECS(1));
        dds_qset_history(q, DDS_HISTORY_KEEP_LAST, 1);
        dds_qset_durability(q, DDS_DURABILITY_TRANSIENT_LOCAL);
        break;
    case PDDS_ALARM:
        dds_qset_reliability(q, DDS_RELIABILITY_RELIABLE, DDS_SECS(1));
        dds_qset_history(q, DDS_HISTORY_KEEP_LAST, 64);
        dds_qset_durability(q, DDS_DURABILITY_TRANSIENT_LOCAL);
        /* Late joiners get the durability service's history, which is KEEP_LAST 1 unless set:
         * without this a reader that joins late sees only the newest alarm. */
        dds_qset_durability_service(q, 0, DDS_HISTORY_KEEP_LAST, 64, DDS_LENGTH_UNLIMITED,
                                    DDS_LENGTH_UNLIMITED, DDS_LENGTH_UNLIMITED);
        break;
    case PDDS_PRESS_COMMAND:
    case PDDS_COMMAND_RESULT:
        dds_qset_reliability(q, DDS_RELIABILITY_RELIABLE, DDS_SECS(1));
        dds_qset_history(q, DDS_HISTORY_KEEP_LAST, 16);
        dds_qset_durability(q, DDS_DURABILITY_VOLATILE);
        break;
    case PDDS_PROFILE_UPLOAD:
        dds_qset_reliability(q, DDS_RELIABILITY_RELIABLE, DDS_SECS(1));
        dds_qset_history(q, DDS_HISTORY_KEEP_LAST, 1);
        dds_qset_durability(q, DDS_DURABILITY_VOLATILE);
        break;
    case PDDS_TOPIC_COUNT:
        break;
    }
    return q;
}

dds_entity_t pdds_topic(dds_entity_t pp, pdds_topic_t t)
{
    dds_qos_t *q = pdds_qos(t);
    dds_entity_t tp = dds_create_topic(pp, topics[t].desc, topics[t].name, q, NULL);
    dds_delete_qos(q);
    return tp;
}

/* Under security every reader and writer is in the partitions of its press ids: the roles'
 * permissions are scoped to them (an operator of press-1 may not write PressCommand in press-2).
 * On an open domain nothing changes: the default partition, as before. */
static void partition(dds_qos_t *q)
{
    if (dep.role[0] == '\0' || dep.n_presses == 0)
        return;
    const char *ps[PDDS_MAX_PRESSES];
    for (int i = 0; i < dep.n_presses; i++)
        ps[i] = dep.presses[i];
    dds_qset_partition(q, (uint32_t)dep.n_presses, ps);
}

static dds_entity_t reader_filtered(dds_entity_t pp, pdds_topic_t t, const dds_listener_t *l,
                                    int depth, dds_topic_filter_arg_fn filter, void *arg)
{
    dds_entity_t tp = pdds_topic(pp, t);
    if (tp < 0)
        return tp;
    /* A topic entity of this reader's own (pdds_topic creates one per call): its filter applies
     * to this reader only. */
    if (filter != NULL) {
        dds_return_t rc = dds_set_topic_filter_and_arg(tp, filter, arg);
        if (rc < 0)
            return rc;
    }
    dds_qos_t *q = pdds_qos(t);
    partition(q);
    if (depth > 0)
        dds_qset_history(q, DDS_HISTORY_KEEP_LAST, depth);
    dds_entity_t rd = dds_create_reader(pp, tp, q, l);
    dds_delete_qos(q);
    return rd;
}

static dds_entity_t reader(dds_entity_t pp, pdds_topic_t t, const dds_listener_t *l, int depth)
{
    return reader_filtered(pp, t, l, depth, NULL, NULL);
}

dds_entity_t pdds_reader_filtered(dds_entity_t pp, pdds_topic_t t, int depth,
                                  dds_topic_filter_arg_fn filter, void *arg)
{
    return reader_filtered(pp, t, NULL, depth, filter, arg);
}

dds_entity_t pdds_reader_listener(dds_entity_t pp, pdds_topic_t t, const dds_listener_t *l)
{
    return reader(pp, t, l, 0);
}

dds_entity_t pdds_reader_depth(dds_entity_t pp, pdds_topic_t t, int depth)
{
    return reader(pp, t, NULL, depth);
}

dds_entity_t pdds_reader(dds_entity_t pp, pdds_topic_t t)
{
    return reader(pp, t, NULL, 0);
}

dds_entity_t pdds_writer(dds_entity_t pp, pdds_topic_t t)
{
    dds_entity_t tp = pdds_topic(pp, t);
    if (tp < 0)
        return tp;
    dds_qos_t *q = pdds_qos(t);
    partition(q);
    dds_entity_t wr = dds_create_writer(pp, tp, q, NULL);
    dds_delete_qos(q);
    return wr;
}

int pdds_domain_reserve(int first, int last, int *lock_fd)
{
    int span = last - first + 1;
    if (span <= 0)
        return -1;
    int start = (int)(getpid() % span);
    for (int i = 0; i < span; i++) {
        int id = first + (start + i) % span;
        char path[64];
        snprintf(path, sizeof path, "/tmp/press-dds-domain-%d.lock", id);
        int fd = open(path, O_RDWR | O_CREAT | O_CLOEXEC, 0666);
        if (fd < 0)
            continue;
        if (flock(fd, LOCK_EX | LOCK_NB) == 0) {
            if (lock_fd)
                *lock_fd = fd;
            return id;
        }
        close(fd);
    }
    return -1;
}

void pdds_strlcpy(char *dst, const char *src, size_t n)
{
    if (n == 0)
        return;
    size_t i = 0;
    if (src != NULL)
        for (; i + 1 < n && src[i] != '\0'; i++)
            dst[i] = src[i];
    dst[i] = '\0';
}

static void sleep_ms(int ms)
{
    struct timespec ts = {ms / 1000, (long)(ms % 1000) * 1000000L};
    nanosleep(&ts, NULL);
}

int pdds_runtime_present(dds_entity_t pp, const char *press_id, int wait_ms)
{
    dds_entity_t rd = pdds_reader(pp, PDDS_RUNTIME_STATUS);
    if (rd < 0)
        return rd;
    int found = 0;
    for (int waited = 0; waited <= wait_ms && !found; waited += 10) {
        press_RuntimeStatus st;
        void *buf[1] = {&st};
        dds_sample_info_t si;
        while (dds_take(rd, buf, &si, 1, 1) > 0)
            if (si.valid_data && strcmp(st.press_id, press_id) == 0)
                found = 1;
        if (!found)
            sleep_ms(10);
    }
    dds_delete(rd);
    return found;
}

dds_return_t pdds_wait_matched_writer(dds_entity_t writer, uint32_t min_readers, int timeout_ms)
{
    for (int waited = 0; waited <= timeout_ms; waited += 5) {
        dds_publication_matched_status_t st;
        if (dds_get_publication_matched_status(writer, &st) == DDS_RETCODE_OK &&
            st.current_count >= min_readers)
            return DDS_RETCODE_OK;
        sleep_ms(5);
    }
    return DDS_RETCODE_TIMEOUT;
}

dds_return_t pdds_wait_matched_reader(dds_entity_t reader, uint32_t min_writers, int timeout_ms)
{
    for (int waited = 0; waited <= timeout_ms; waited += 5) {
        dds_subscription_matched_status_t st;
        if (dds_get_subscription_matched_status(reader, &st) == DDS_RETCODE_OK &&
            st.current_count >= min_writers)
            return DDS_RETCODE_OK;
        sleep_ms(5);
    }
    return DDS_RETCODE_TIMEOUT;
}

/* ---- thread placement ---------------------------------------------------------------------- */

const char *pdds_cpu_list(const cpu_set_t *set, char *buf, size_t n)
{
    size_t len = 0;
    buf[0] = '\0';
    for (int c = 0; c < CPU_SETSIZE; c++) {
        if (!CPU_ISSET((size_t)c, set))
            continue;
        int last = c;
        while (last + 1 < CPU_SETSIZE && CPU_ISSET((size_t)(last + 1), set))
            last++;
        int w = last > c ? snprintf(buf + len, n - len, "%s%d-%d", len ? "," : "", c, last)
                         : snprintf(buf + len, n - len, "%s%d", len ? "," : "", c);
        if (w < 0 || (size_t)w >= n - len)
            break; /* truncated: what fits */
        len += (size_t)w;
        c = last;
    }
    return buf;
}

int pdds_pin_threads(const char *prog, int cpu, cpu_set_t *others)
{
    cpu_set_t allowed;
    CPU_ZERO(others);
    if (sched_getaffinity(0, sizeof allowed, &allowed) != 0) {
        fprintf(stderr, "%s: --cpu %d: %s\n", prog, cpu, strerror(errno));
        return -1;
    }
    if (cpu < 0 || cpu >= CPU_SETSIZE || !CPU_ISSET((size_t)cpu, &allowed)) {
        char list[256];
        fprintf(stderr, "%s: --cpu %d: not one of the CPUs this process may use (%s)\n", prog, cpu,
                pdds_cpu_list(&allowed, list, sizeof list));
        return -1;
    }
    cpu_set_t one;
    CPU_ZERO(&one);
    CPU_SET((size_t)cpu, &one);
    if (sched_setaffinity(0, sizeof one, &one) != 0) {
        fprintf(stderr, "%s: --cpu %d: %s\n", prog, cpu, strerror(errno));
        return -1;
    }
    *others = allowed;
    CPU_CLR((size_t)cpu, others);
    return 0;
}

void pdds_move_thread(const char *prog, const cpu_set_t *set)
{
    if (CPU_COUNT(set) == 0)
        return;
    if (sched_setaffinity(0, sizeof *set, set) != 0)
        fprintf(stderr, "%s: warning: moving the main thread off the cycle's CPU: %s\n", prog,
                strerror(errno));
}

int pdds_kernel_is_rt(void)
{
    FILE *f = fopen("/sys/kernel/realtime", "r");
    int v = 0;
    if (f != NULL) {
        if (fscanf(f, "%d", &v) != 1)
            v = 0;
        fclose(f);
    }
    return v == 1;
}

/* The one table is press_axis_state_name's (model/axis_state); AxisState numbers the states as
 * it does. */
_Static_assert(press_AXIS_DISABLED == 0 && press_AXIS_STANDSTILL == 1 && press_AXIS_HOMING == 2 &&
                   press_AXIS_DISCRETE_MOTION == 3 && press_AXIS_SYNCHRONIZED_MOTION == 4 &&
                   press_AXIS_STOPPING == 5 && press_AXIS_ERROR_STOP == 6 &&
                   PRESS_AXIS_STATE_COUNT == 7,
               "AxisState (idl/press.idl) numbered as model/axis_state's table");

const char *pdds_axis_state_name(press_AxisState s)
{
    return press_axis_state_name((int)s);
}
