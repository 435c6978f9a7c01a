/* press-hmi-bridge: the web HMI's server (see bridge.h for the threads and hmi-bridge/README.md
 * for the protocol). Exit codes: 0 after SIGINT/SIGTERM, 1 when it cannot start, 2 usage. */
#include <malloc.h>
#include <signal.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

#include "bridge.h"
#include "bridge_auth.h"

#define BRIDGE_TRIM_S 10 /* seconds between two malloc_trim() of the heap */

#ifndef PRESS_SOURCE_DIR
#define PRESS_SOURCE_DIR "."
#endif

static void usage(FILE *f)
{
    fprintf(f,
            "usage: press-hmi-bridge [--config FILE] [--press ID] [--domain N]\n"
            "                        [--listen ADDR:PORT] [--web-root DIR] [--rate-hz HZ]\n"
            "                        [--max-clients N] [--cmd-timeout-ms MS]\n"
            "                        [--upload-timeout-ms MS] [--allow-origin URL]...\n"
            "                        [--max-conn-per-addr N] [--state-timeout-ms MS]\n"
            "\n"
            "  --config FILE       press configuration (default $PRESS_CONFIG or "
            "config/press-50t.ini)\n"
            "  --press ID          press id on DDS (default press-1)\n"
            "  --domain N          DDS domain (default $PRESS_DOMAIN or 0)\n"
            "  --listen ADDR:PORT  HTTP/WebSocket address (default 127.0.0.1:8080; port 0 = any)\n"
            "  --web-root DIR      the page's folder (default hmi-bridge/web of the source tree)\n"
            "  --rate-hz HZ        WebSocket snapshots per second, 20..200 (default 30)\n"
            "  --max-clients N     WebSocket clients at once, 1..%d (default 32)\n"
            "  --cmd-timeout-ms MS    wait for a CommandResult (default 2000)\n"
            "  --upload-timeout-ms MS wait for a ProfileStatus (default 10000)\n"
            "  --allow-origin URL  also accept this origin (scheme://host[:port], e.g.\n"
            "                      http://press-hmi.local:8080) and its host in Host headers;\n"
            "                      repeatable, at most %d. Without it only the listen address\n"
            "                      (and localhost on loopback) is accepted: DNS rebinding\n"
            "  --max-conn-per-addr N  connections at once from one client address, 1..256\n"
            "                      (default 16); more are closed at once\n"
            "  --state-timeout-ms MS  an accepted command's answer waits this long for the\n"
            "                      state it leads to (default 5000; 0 = answer at "
            "once)\n" PDDS_OPTIONS_HELP,
            BRIDGE_MAX_CLIENTS_LIMIT, BRIDGE_ALLOW_ORIGIN_MAX);
    fputs("  --tls-cert FILE     HTTPS/WSS with this PEM (certificate and private key)\n"
          "  --auth-tokens FILE  login: lines `operator|viewer TOKEN [NAME]`; every API call and\n"
          "                      the WebSocket need a token (Authorization: Bearer TOKEN or\n"
          "                      ?token=TOKEN, the page takes it from its URL); a viewer sees\n"
          "                      no command buttons and its POSTs are refused (403)\n",
          f);
}

static bool parse_int(const char *s, long lo, long hi, int *out)
{
    char *end = NULL;
    long v = strtol(s, &end, 10);
    if (end == s || *end != '\0' || v < lo || v > hi)
        return false;
    *out = (int)v;
    return true;
}

static bridge_err_t parse_args(int argc, char **argv, bridge_config_t *c)
{
    memset(c, 0, sizeof *c);
    pdds_strlcpy(c->press_id, "press-1", sizeof c->press_id);
    pdds_strlcpy(c->listen, "127.0.0.1:8080", sizeof c->listen);
    const char *web = getenv("PRESS_HMI_WEB");
    if (web != NULL && *web != '\0')
        pdds_strlcpy(c->web_root, web, sizeof c->web_root);
    else
        snprintf(c->web_root, sizeof c->web_root, "%s/hmi-bridge/web", PRESS_SOURCE_DIR);
    pdds_strlcpy(c->config_path, cfg_default_path(), sizeof c->config_path);
    c->rate_hz = 30.0;
    c->max_clients = 32;
    c->cmd_timeout_ms = 2000;
    c->upload_timeout_ms = 10000;
    c->max_conn_per_addr = 16;
    c->state_timeout_ms = 5000;
    int domain = -1;

    for (int i = 1; i < argc; i++) {
        const char *a = argv[i];
        const char *v = i + 1 < argc ? argv[i + 1] : NULL;
        if (strcmp(a, "--help") == 0 || strcmp(a, "-h") == 0) {
            usage(stdout);
            exit(0);
        }
        if (v == NULL) {
            fprintf(stderr, "press-hmi-bridge: %s needs a value\n", a);
            return BRIDGE_E_USAGE;
        }
        bool ok = true;
        if (strcmp(a, "--config") == 0)
            pdds_strlcpy(c->config_path, v, sizeof c->config_path);
        else if (strcmp(a, "--press") == 0)
            ok = strlen(v) > 0 && strlen(v) <= 32 &&
                 (pdds_strlcpy(c->press_id, v, sizeof c->press_id), true);
        else if (strcmp(a, "--domain") == 0)
            ok = parse_int(v, 0, 230, &domain);
        else if (strcmp(a, "--listen") == 0)
            ok = strlen(v) < sizeof c->listen && strchr(v, ':') != NULL &&
                 (pdds_strlcpy(c->listen, v, sizeof c->listen), true);
        else if (strcmp(a, "--web-root") == 0)
            pdds_strlcpy(c->web_root, v, sizeof c->web_root);
        else if (strcmp(a, "--rate-hz") == 0) {
            int hz;
            ok = parse_int(v, 20, 200, &hz);
            c->rate_hz = hz;
        } else if (strcmp(a, "--max-clients") == 0)
            ok = parse_int(v, 1, BRIDGE_MAX_CLIENTS_LIMIT, &c->max_clients);
        else if (strcmp(a, "--cmd-timeout-ms") == 0)
            ok = parse_int(v, 10, 600000, &c->cmd_timeout_ms);
        else if (strcmp(a, "--upload-timeout-ms") == 0)
            ok = parse_int(v, 10, 600000, &c->upload_timeout_ms);
        else if (strcmp(a, "--allow-origin") == 0) {
            ok = c->n_allow_origin < BRIDGE_ALLOW_ORIGIN_MAX && strlen(v) < BRIDGE_ORIGIN_LEN;
            if (ok)
                pdds_strlcpy(c->allow_origin[c->n_allow_origin++], v, BRIDGE_ORIGIN_LEN);
        } else if (strcmp(a, "--state-timeout-ms") == 0)
            ok = parse_int(v, 0, 600000, &c->state_timeout_ms);
        else if (strcmp(a, "--max-conn-per-addr") == 0)
            ok = parse_int(v, 1, 256, &c->max_conn_per_addr);
        else if (strcmp(a, "--tls-cert") == 0) {
            char why[400];
            if (!bridge_tls_usable(why, sizeof why)) {
                fprintf(stderr, "press-hmi-bridge: --tls-cert: no TLS with this civetweb: %s\n",
                        why);
                return BRIDGE_E_USAGE;
            }
            ok = strlen(v) < sizeof c->tls_cert && access(v, R_OK) == 0 &&
                 (pdds_strlcpy(c->tls_cert, v, sizeof c->tls_cert), true);
        } else if (strcmp(a, "--auth-tokens") == 0) {
            static bridge_auth_t auth; /* lives as long as the process */
            char err[1400];
            if (bridge_auth_load(&auth, v, err, sizeof err) != 0) {
                fprintf(stderr, "press-hmi-bridge: %s\n", err);
                return BRIDGE_E_USAGE;
            }
            c->auth = &auth;
        } else if (strcmp(a, "--dds-config") == 0 || strcmp(a, "--security") == 0) {
            if (pdds_option("press-hmi-bridge", a, v) < 0)
                return BRIDGE_E_USAGE;
        } else {
            fprintf(stderr, "press-hmi-bridge: unknown option '%s'\n", a);
            usage(stderr);
            return BRIDGE_E_USAGE;
        }
        if (!ok) {
            fprintf(stderr, "press-hmi-bridge: bad value '%s' for %s\n", v, a);
            return BRIDGE_E_USAGE;
        }
        i++;
    }
    /* The --allow-origin entries and the listen address are checked now (usage error), the
     * rules are built again once the port is bound. */
    static bridge_guard_t probe;
    char msg[300];
    if (bridge_guard_init(&probe, c->listen, 1, (const char(*)[BRIDGE_ORIGIN_LEN])c->allow_origin,
                          c->n_allow_origin, msg, sizeof msg) != BRIDGE_OK) {
        fprintf(stderr, "press-hmi-bridge: %s\n", msg);
        return BRIDGE_E_USAGE;
    }
    c->domain = pdds_domain_from_env(domain);
    pdds_set_press(c->press_id);
    return BRIDGE_OK;
}

int main(int argc, char **argv)
{
    bridge_config_t cfg;
    if (parse_args(argc, argv, &cfg) != BRIDGE_OK)
        return 2;

    /* One malloc arena for every thread. glibc gives threads arenas of their own (up to 8 per
     * core), and the bridge has many threads that allocate now and then (civetweb's workers, a
     * sender per WebSocket client, the DDS and broadcast threads): each worker that served its
     * first request touched one more arena, so the RSS crept up for hours without a leak (the
     * soak: +1.7 MB, +12.7 %, in 5 minutes, in 3 then 4 arenas of 0.4-0.7 MB each). With one
     * arena what any thread frees is reused by all. Nothing here allocates on a path where the
     * arena's lock could matter. */
    mallopt(M_ARENA_MAX, 1);

    /* Signals are taken by sigwait below; every thread started from here on blocks them. */
    sigset_t sigs;
    sigemptyset(&sigs);
    sigaddset(&sigs, SIGINT);
    sigaddset(&sigs, SIGTERM);
    pthread_sigmask(SIG_BLOCK, &sigs, NULL);
    signal(SIGPIPE, SIG_IGN);

    static bridge_dds_t dds;
    static bridge_stream_t stream;
    static bridge_http_t http;
    bridge_err_t e;
    if ((e = bridge_dds_init(&dds, &cfg)) != BRIDGE_OK)
        goto err_dds;
    if ((e = bridge_stream_init(&stream, &dds, &cfg)) != BRIDGE_OK)
        goto err_stream;
    if ((e = bridge_http_init(&http, &cfg, &dds, &stream)) != BRIDGE_OK)
        goto err_http;

    const char *host = cfg.listen;
    const char *colon = strrchr(host, ':');
    printf("press-hmi-bridge: listening on http%s://%.*s:%d/ (press %s, domain %d, %g Hz, "
           "%d clients)\n",
           cfg.tls_cert[0] ? "s" : "", (int)(colon - host), colon == host ? "127.0.0.1" : host,
           http.port, cfg.press_id, cfg.domain, cfg.rate_hz, cfg.max_clients);
    fflush(stdout);
    fprintf(stderr, "press-hmi-bridge: %s; HTTP %s, %s\n", pdds_security_banner(),
            cfg.tls_cert[0] ? "TLS" : "plain (no --tls-cert)",
            cfg.auth ? "login by token (--auth-tokens)"
                     : "no login: anyone who reaches it commands");
    if (strncmp(host, "127.", 4) != 0 && strncmp(host, "localhost", 9) != 0 &&
        (!cfg.tls_cert[0] || cfg.auth == NULL))
        fprintf(stderr, "press-hmi-bridge: warning: listening beyond loopback (%s) without %s\n",
                cfg.listen, !cfg.tls_cert[0] ? "--tls-cert" : "--auth-tokens");

    /* Waits for SIGINT / SIGTERM; every BRIDGE_TRIM_S meanwhile the heap's free pages go back to
     * the system (malloc_trim). The bridge's memory in use is flat (heaptrack over 150 s against
     * the fake runtime: 2,844,251 -> 2,844,915 bytes), but its RSS crept up some 40-75 kB a
     * minute without clients as with the page (freed chunks inside the heap stay resident when
     * the next allocation lands elsewhere; glibc returns only the heap's top), which would pass
     * 5 % of its 11-13 MB within an hour. */
    int sig = 0;
    const struct timespec trim_every = {BRIDGE_TRIM_S, 0};
    while ((sig = sigtimedwait(&sigs, NULL, &trim_every)) < 0)
        malloc_trim(0);
    fprintf(stderr, "press-hmi-bridge: signal %d, stopping\n", sig);

    bridge_http_fini(&http); /* closes every WebSocket: their sender threads end */
    bridge_stream_fini(&stream);
    bridge_dds_fini(&dds);
    return 0;

err_http:
    bridge_stream_fini(&stream);
err_stream:
    bridge_dds_fini(&dds);
err_dds:
    fprintf(stderr, "press-hmi-bridge: %s\n", bridge_strerror(e));
    return 1;
}
