/* press_dds: opens the press cell's DDS contract (press.idl) with the QoS of each topic in one
 * place, on the loopback-only configuration in config/ unless `--dds-config FILE` names another
 * (config/cyclonedds-lan.xml, config/cyclonedds-peers.xml), with DDS Security when
 * `--security DIR/ROLE` names an identity made by `make pki`. Set-up only: none of these functions
 * may be called from the realtime cycle (they allocate and talk to the network stack). */
#ifndef PRESS_DDS_H
#define PRESS_DDS_H

#include <dds/dds.h>
#include <sched.h>

#include "press.h"

typedef enum pdds_topic {
    PDDS_DRIVE_OUTPUTS,
    PDDS_DRIVE_INPUTS,
    PDDS_PLANT_TRUTH,
    PDDS_PRESS_STATE,
    PDDS_RUNTIME_STATUS,
    PDDS_ALARM,
    PDDS_PRESS_COMMAND,
    PDDS_COMMAND_RESULT,
    PDDS_PROFILE_UPLOAD,
    PDDS_PROFILE_STATUS,
    PDDS_PLANT_CONTROL,
    PDDS_PROFILE_LIST,
    PDDS_CONTRACT,
    PDDS_TOPIC_COUNT
} pdds_topic_t;

/* The domain id to use: `--domain N` when given (>= 0), else $PRESS_DOMAIN, else 0. */
int pdds_domain_from_env(int cli_domain);

/* ---- deployment: network configuration and security identity (every program) ---------------
 *
 * pdds_option() handles the options every program takes, with the same words and messages:
 *   --dds-config FILE  the Cyclone DDS network configuration (default: config/cyclonedds-local.xml,
 *                      loopback only; or $PRESS_DDS_CONFIG; or a CYCLONEDDS_URI set by the caller).
 *                      It is also put into CYCLONEDDS_URI, so child processes inherit it.
 *   --security DIR/ROLE  DDS Security with the identity in DIR/ROLE (DIR made by `make pki`:
 *                      DIR/identity_ca.pem, DIR/permissions_ca.pem, DIR/governance.p7s and per role
 *                      DIR/ROLE/cert.pem, key.pem, permissions.p7s). Every reader and writer is
 * then in the partition named by the press id (pdds_set_press), to which the role's permissions are
 * scoped. Without it the domain is open: any participant on it may read and command (behaviour as
 * before). Returns 2 when it took `opt` and its value `val`, 0 when `opt` is not one of these, -1
 * (message on stderr naming `prog`) when the value is missing or names no readable file or
 * identity. */
#define PDDS_OPTIONS_HELP                                                                          \
    "  --dds-config FILE   Cyclone DDS network configuration (default "                            \
    "config/cyclonedds-local.xml:\n"                                                               \
    "                      loopback; config/cyclonedds-lan.xml, config/cyclonedds-peers.xml)\n"    \
    "  --security DIR/ROLE DDS Security with the identity DIR/ROLE made by `make pki` (default:\n" \
    "                      none, the domain is open)\n"
int pdds_option(const char *prog, const char *opt, const char *val);
/* The same two options as rows of a program's option table (press/opt.h), with the ids the
 * program gives them; it calls pdds_set_config / pdds_set_security with the value. */
#define PDDS_DDS_CONFIG_HELP                                                                       \
    "Cyclone DDS network configuration (default\n"                                                 \
    "config/cyclonedds-local.xml, loopback; config/cyclonedds-lan.xml,\n"                          \
    "config/cyclonedds-peers.xml)"
#define PDDS_SECURITY_HELP                                                                         \
    "DDS Security with the identity DIR/ROLE made by `make pki`\n"                                 \
    "(default: none, the domain is open)"
#define PDDS_OPT_ROWS(id_dds_config, id_security)                                                  \
    {(id_dds_config), "dds-config", OPT_ARG, 0, "FILE", PDDS_DDS_CONFIG_HELP},                     \
    {                                                                                              \
        (id_security), "security", OPT_ARG, 0, "DIR/ROLE", PDDS_SECURITY_HELP                      \
    }
/* The same as the options, for a program that has the values from elsewhere. */
int pdds_set_config(const char *prog, const char *file);
int pdds_set_security(const char *prog, const char *dir_role);
/* The press id whose partition this process's readers and writers join under security (default
 * press-1). A process that serves several presses gives them all (n <= PDDS_MAX_PRESSES). */
#define PDDS_MAX_PRESSES 8
void pdds_set_press(const char *press_id);
void pdds_set_presses(const char *const *press_ids, int n);
/* The role (the folder name of --security DIR/ROLE) and DIR; NULL when the domain is open. */
const char *pdds_security_role(void);
const char *pdds_security_dir(void);
/* The configuration file given with --dds-config, NULL when none. */
const char *pdds_config_file(void);
/* One line for a program's start-up banner: "DDS Security as role R (DIR)" or "domain open: no
 * --security, any participant on the domain may read and command". */
const char *pdds_security_banner(void);

/* Makes sure CYCLONEDDS_URI names the loopback configuration (config/cyclonedds-local.xml of the
 * source tree, or $PRESS_DDS_CONFIG) unless the caller set it already, then creates a participant
 * on `domain_id`. Returns the participant or a negative dds_return_t. */
dds_entity_t pdds_participant(int domain_id);

/* Sets close-on-exec on every open descriptor above stderr (pdds_participant* call it after
 * creating the participant: Cyclone's sockets must not reach a child press-cell starts). */
void pdds_cloexec_all(void);

/* As pdds_participant, for a process in realtime mode: Cyclone's receive thread (one `recv`
 * thread, config Internal/MultipleReceiveThreads=false) runs SCHED_FIFO at recv_prio, so that
 * process data is delivered without waiting behind normal-priority load. Where realtime
 * scheduling is not permitted it warns and falls back to pdds_participant(). recv_prio <= 0 is
 * pdds_participant(). */
dds_entity_t pdds_participant_rt(int domain_id, int recv_prio);

/* The topic's name and descriptor, and a new QoS object for it (caller deletes it). The names
 * and QoS are the published contract (idl/README.md): a change here is a change of the contract.
 * pdds_contract_topics() writes the "Type=topic_name ..." list of ContractInfo.topics. */
const char *pdds_topic_name(pdds_topic_t t);

/* The PLCopen name of an axis state (Disabled, Standstill, Homing, DiscreteMotion,
 * SynchronizedMotion, Stopping, ErrorStop; "Unknown" otherwise): the one spelling used by
 * pressctl, press-cell, the HMI bridge's JSON and the page. */
const char *pdds_axis_state_name(press_AxisState s);
const dds_topic_descriptor_t *pdds_descriptor(pdds_topic_t t);
dds_qos_t *pdds_qos(pdds_topic_t t);
void pdds_contract_topics(char *buf, size_t n);

/* Offered deadline and liveliness lease of the cyclic and status topics (idl/README.md): a
 * reader that requests a deadline of at least this is told (REQUESTED_DEADLINE_MISSED) when a
 * press's instance goes silent that long; the automatic liveliness lease tells it (LIVELINESS_
 * CHANGED) when the writing process is gone. */
#define PDDS_DEADLINE_CYCLIC_MS 100  /* PressState, PlantTruth: written every cycle */
#define PDDS_DEADLINE_STATUS_MS 500  /* RuntimeStatus: written at 10 Hz */
#define PDDS_LIVELINESS_MS      1000 /* automatic lease of every cyclic and status topic */
#define PDDS_STATUS_DEPTH       8    /* ProfileStatus history per instance (answers) */
#define PDDS_UPLOADS_KEPT       8    /* ProfileUpload reader history per name (runtime) */

/* Creates (or finds) the topic on `pp` and a reader or writer with the topic's QoS. */
dds_entity_t pdds_topic(dds_entity_t pp, pdds_topic_t t);
dds_entity_t pdds_reader(dds_entity_t pp, pdds_topic_t t);
/* The same with a listener (NULL: none), attached at creation: Cyclone 0.10.2 fires no
 * data-available callback for data that arrived before a listener set later. */
dds_entity_t pdds_reader_listener(dds_entity_t pp, pdds_topic_t t, const dds_listener_t *l);
/* A reader that keeps the last `depth` samples per instance instead of the topic's history (the
 * history is the reader's own affair: it matches the same writers). */
dds_entity_t pdds_reader_depth(dds_entity_t pp, pdds_topic_t t, int depth);
/* As pdds_reader_depth, with a filter on the samples (Cyclone's topic filter, on a topic entity
 * of this reader's own): a sample for which filter(sample, arg) is false is never stored in the
 * reader's history. */
dds_entity_t pdds_reader_filtered(dds_entity_t pp, pdds_topic_t t, int depth,
                                  dds_topic_filter_arg_fn filter, void *arg);
dds_entity_t pdds_writer(dds_entity_t pp, pdds_topic_t t);

/* Whether another press-runtime serves `press_id` on the participant's domain: a RuntimeStatus
 * reader (transient-local: the newest status of every runtime arrives on matching) looks for one
 * of that press id for up to wait_ms. Returns 1 when one came, 0 when none, a negative
 * dds_return_t when the reader cannot be made. A runtime not yet discovered within wait_ms is not
 * seen (discovery on loopback takes tens of ms, with DDS Security a few hundred). */
int pdds_runtime_present(dds_entity_t pp, const char *press_id, int wait_ms);

/* Reserves a DDS domain id in [first, last] that no other process on this machine holds, by
 * taking an exclusive flock on /tmp/press-dds-domain-<id>.lock (released when the process exits
 * or the fd is closed). The search starts at a pid-dependent id so that parallel runs spread out.
 * Returns the id (and the lock's fd in *lock_fd) or -1 when all are taken. This is how press-cell
 * and the integration tests give every run its own domain. */
int pdds_domain_reserve(int first, int last, int *lock_fd);

/* Where the DDS threads run. Cyclone 0.10.2 has no affinity setting; the threads it creates
 * inherit the affinity of the thread that creates the participant. pdds_pin_threads() pins the
 * calling thread to `cpu` (call it before the participant: the receive thread, on which a
 * listener runs the lockstep exchange, is then on `cpu` too) and puts into *others the CPUs the
 * process may use besides it (empty on a one-CPU machine). It fails, with a message on stderr
 * that names `prog`, the CPU and the CPUs allowed, when `cpu` is not among those. */
int pdds_pin_threads(const char *prog, int cpu, cpu_set_t *others);
/* Moves the calling thread to the CPUs in *set (nothing when it is empty). */
void pdds_move_thread(const char *prog, const cpu_set_t *set);
/* The CPUs in *set as a list ("0-3,6"), for messages; returns buf. */
const char *pdds_cpu_list(const cpu_set_t *set, char *buf, size_t n);

/* 1 on a PREEMPT_RT kernel (it says so in /sys/kernel/realtime), else 0. */
int pdds_kernel_is_rt(void);

/* Copies a C string into a bounded IDL string field (char[n]), always terminated. */
void pdds_strlcpy(char *dst, const char *src, size_t n);

/* Waits up to timeout_ms for `writer` to match at least `min_readers` readers (or `reader` to
 * match `min_writers` writers). Returns 0 when matched, DDS_RETCODE_TIMEOUT otherwise. */
dds_return_t pdds_wait_matched_writer(dds_entity_t writer, uint32_t min_readers, int timeout_ms);
dds_return_t pdds_wait_matched_reader(dds_entity_t reader, uint32_t min_writers, int timeout_ms);

#endif
