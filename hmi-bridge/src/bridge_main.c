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
#include "press/opt.h"

#define BRIDGE_TRIM_S 10 /* seconds between two malloc_trim() of the heap */

#ifndef PRESS_SOURCE_DIR
#define PRESS_SOURCE_DIR "."
#endif

/* The bounds in the help text, as strings. */
#define BRIDGE_STR_(x)     #x
#define BRIDGE_STR(x)      BRIDGE_STR_(x)
#define ALLOW_ORIGIN_MAX_S BRIDGE_STR(BRIDGE_ALLOW_ORIGIN_MAX)
#define PRESSES_MAX_S      BRIDGE_STR(BRIDGE_PRESSES_MAX)

enum {
    O_HELP,
    O_CONFIG,
    O_PRESS,
    O_DOMAIN,
    O_LISTEN,
    O_WEB_ROOT,
    O_RATE_HZ,
    O_MAX_CLIENTS,
    O_CMD_TIMEOUT_MS,
    O_UPLOAD_TIMEOUT_MS,
    O_ALLOW_ORIGIN,
    O_MAX_CONN_PER_ADDR,
    O_STATE_TIMEOUT_MS,
    O_DDS_CONFIG,
    O_SECURITY,
    O_TLS_CERT,
    O_AUTH_TOKENS,
};

static const opt_t options[] = {
    OPT_HELP_ROW(O_HELP),
    {O_CONFIG, "config", OPT_ARG, 0, "FILE",
     "press configuration (default $PRESS_CONFIG or config/press-50t.ini)"},
    {O_PRESS, "press", OPT_ARG, 0, "ID",
     "press id on DDS, 1 to 32 characters (default press-1);\n"
     "repeatable, at most " PRESSES_MAX_S ": one bridge serves every press\n"
     "given, the first is the default of a request without ?press=ID"},
    {O_DOMAIN, "domain", OPT_ARG, 0, "N", "DDS domain, 0..230 (default $PRESS_DOMAIN or 0)"},
    {O_LISTEN, "listen", OPT_ARG, 0, "ADDR:PORT",
     "HTTP/WebSocket address (default 127.0.0.1:8080; port 0 = any)"},
    {O_WEB_ROOT, "web-root", OPT_ARG, 0, "DIR",
     "the page's folder (default $PRESS_HMI_WEB, else hmi-bridge/web\nof the source tree)"},
    {O_RATE_HZ, "rate-hz", OPT_ARG, 0, "HZ",
     "WebSocket snapshots per second, 20..200 (default 30)"},
    {O_MAX_CLIENTS, "max-clients", OPT_ARG, 0, "N",
     "WebSocket clients at once, 1.." BRIDGE_STR(BRIDGE_MAX_CLIENTS_LIMIT) " (default 32)"},
    {O_CMD_TIMEOUT_MS, "cmd-timeout-ms", OPT_ARG, 0, "MS",
     "wait for a CommandResult, 10..600000 (default 2000)"},
    {O_UPLOAD_TIMEOUT_MS, "upload-timeout-ms", OPT_ARG, 0, "MS",
     "wait for a ProfileStatus, 10..600000 (default 10000)"},
    {O_ALLOW_ORIGIN, "allow-origin", OPT_ARG, 0, "URL",
     "also accept this origin (scheme://host[:port], e.g.\n"
     "http://press-hmi.local:8080) and its host in Host headers;\n"
     "repeatable, at most " ALLOW_ORIGIN_MAX_S ". Without it only the\n"
     "listen address (and localhost on loopback) is accepted:\n"
     "DNS rebinding"},
    {O_MAX_CONN_PER_ADDR, "max-conn-per-addr", OPT_ARG, 0, "N",
     "connections at once from one client address, 1..256\n"
     "(default 16); more are closed at once"},
    {O_STATE_TIMEOUT_MS, "state-timeout-ms", OPT_ARG, 0, "MS",
     "an accepted command's answer waits this long for the\n"
     "state it leads to, 0..600000 (default 5000; 0 = answer at once)"},
    PDDS_OPT_ROWS(O_DDS_CONFIG, O_SECURITY),
    {O_TLS_CERT, "tls-cert", OPT_ARG, 0, "FILE",
     "HTTPS/WSS with this PEM (certificate and private key)"},
    {O_AUTH_TOKENS, "auth-tokens", OPT_ARG, 0, "FILE",
     "login: lines `operator|viewer TOKEN [NAME]`; every API call and\n"
     "the WebSocket need a token (Authorization: Bearer TOKEN or\n"
     "?token=TOKEN, the page takes it from its URL); a viewer sees\n"
     "no command buttons and its POSTs are refused (403)"},
    OPT_END_ROW,
};

static const opt_spec_t spec = {"press-hmi-bridge",
                                "[options]",
                                "The web HMI's server (hmi-bridge/README.md: the protocol).",
                                options,
                                "exit codes: 0 after SIGINT/SIGTERM, 1 cannot start, 2 usage",
                                0};

/* An integer option into an int. */
static bool take_int(opt_parser_t *p, const char *v, long long lo, long long hi, int *out)
{
    long long n = 0;
    if (opt_arg_integer(p, v, lo, hi, &n) != OPT_OK) {
        fprintf(stderr, "%s\n", p->err);
        return false;
    }
    *out = (int)n;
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

    opt_parser_t p;
    if (opt_init(&p, &spec) != OPT_OK) {
        fprintf(stderr, "%s\n", p.err);
        return BRIDGE_E_USAGE;
    }
    const char *v;
    for (int id; (id = opt_next(&p, argc, argv, &v)) != OPT_END;) {
        bool ok = true;
        switch (id) {
        case O_HELP:
            opt_print_help(&spec, stdout);
            exit(0);
        case O_CONFIG:
            pdds_strlcpy(c->config_path, v, sizeof c->config_path);
            break;
        case O_PRESS:
            ok = strlen(v) > 0 && strlen(v) <= 32;
            if (!ok)
                fprintf(stderr, "press-hmi-bridge: --press '%s': 1 to 32 characters\n", v);
            for (int k = 0; ok && k < c->n_presses; k++)
                if (strcmp(c->presses[k], v) == 0) {
                    fprintf(stderr, "press-hmi-bridge: --press %s given twice\n", v);
                    return BRIDGE_E_USAGE;
                }
            if (ok && c->n_presses == BRIDGE_PRESSES_MAX) {
                fprintf(stderr, "press-hmi-bridge: --press %s: at most %d presses\n", v,
                        BRIDGE_PRESSES_MAX);
                return BRIDGE_E_USAGE;
            }
            if (ok)
                pdds_strlcpy(c->presses[c->n_presses++], v, sizeof c->presses[0]);
            break;
        case O_DOMAIN:
            ok = take_int(&p, v, 0, 230, &domain);
            break;
        case O_LISTEN:
            ok = strlen(v) < sizeof c->listen && strchr(v, ':') != NULL;
            if (ok)
                pdds_strlcpy(c->listen, v, sizeof c->listen);
            else
                fprintf(stderr,
                        "press-hmi-bridge: --listen '%s': expected ADDR:PORT (at most %zu "
                        "characters)\n",
                        v, sizeof c->listen - 1);
            break;
        case O_WEB_ROOT:
            pdds_strlcpy(c->web_root, v, sizeof c->web_root);
            break;
        case O_RATE_HZ: {
            int hz = 0;
            ok = take_int(&p, v, 20, 200, &hz);
            c->rate_hz = hz;
            break;
        }
        case O_MAX_CLIENTS:
            ok = take_int(&p, v, 1, BRIDGE_MAX_CLIENTS_LIMIT, &c->max_clients);
            break;
        case O_CMD_TIMEOUT_MS:
            ok = take_int(&p, v, 10, 600000, &c->cmd_timeout_ms);
            break;
        case O_UPLOAD_TIMEOUT_MS:
            ok = take_int(&p, v, 10, 600000, &c->upload_timeout_ms);
            break;
        case O_ALLOW_ORIGIN:
            ok = c->n_allow_origin < BRIDGE_ALLOW_ORIGIN_MAX && strlen(v) < BRIDGE_ORIGIN_LEN;
            if (ok)
                pdds_strlcpy(c->allow_origin[c->n_allow_origin++], v, BRIDGE_ORIGIN_LEN);
            else
                fprintf(stderr,
                        "press-hmi-bridge: --allow-origin '%s': at most %d of them, each shorter "
                        "than %d bytes\n",
                        v, BRIDGE_ALLOW_ORIGIN_MAX, BRIDGE_ORIGIN_LEN);
            break;
        case O_STATE_TIMEOUT_MS:
            ok = take_int(&p, v, 0, 600000, &c->state_timeout_ms);
            break;
        case O_MAX_CONN_PER_ADDR:
            ok = take_int(&p, v, 1, 256, &c->max_conn_per_addr);
            break;
        case O_TLS_CERT: {
            char why[400];
            if (!bridge_tls_usable(why, sizeof why)) {
                fprintf(stderr, "press-hmi-bridge: --tls-cert: no TLS with this civetweb: %s\n",
                        why);
                return BRIDGE_E_USAGE;
            }
            ok = strlen(v) < sizeof c->tls_cert && access(v, R_OK) == 0;
            if (ok)
                pdds_strlcpy(c->tls_cert, v, sizeof c->tls_cert);
            else
                fprintf(stderr, "press-hmi-bridge: --tls-cert '%s': not a readable file\n", v);
            break;
        }
        case O_AUTH_TOKENS: {
            static bridge_auth_t auth; /* lives as long as the process */
            char err[1400];
            if (bridge_auth_load(&auth, v, err, sizeof err) != 0) {
                fprintf(stderr, "press-hmi-bridge: %s\n", err);
                return BRIDGE_E_USAGE;
            }
            c->auth = &auth;
            break;
        }
        case O_DDS_CONFIG:
            ok = pdds_set_config("press-hmi-bridge", v) == 0;
            break;
        case O_SECURITY:
            ok = pdds_set_security("press-hmi-bridge", v) == 0;
            break;
        default: /* OPT_ERROR */
            fprintf(stderr, "%s\n", p.err);
            ok = false;
            break;
        }
        if (!ok)
            return BRIDGE_E_USAGE;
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
    if (c->n_presses == 0)
        pdds_strlcpy(c->presses[c->n_presses++], "press-1", sizeof c->presses[0]);
    pdds_strlcpy(c->press_id, c->presses[0], sizeof c->press_id);
    /* Under DDS Security the readers are in every served press's partition (bridge_dds.c puts
     * each press's writers in its own). */
    const char *ids[BRIDGE_PRESSES_MAX];
    for (int k = 0; k < c->n_presses; k++)
        ids[k] = c->presses[k];
    pdds_set_presses(ids, c->n_presses);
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
    char list[BRIDGE_PRESSES_MAX * 34] = "";
    for (int k = 0; k < cfg.n_presses; k++)
        snprintf(list + strlen(list), sizeof list - strlen(list), "%s%s", k ? ", " : "",
                 cfg.presses[k]);
    printf("press-hmi-bridge: listening on http%s://%.*s:%d/ (press%s %s, domain %d, %g Hz, "
           "%d clients)\n",
           cfg.tls_cert[0] ? "s" : "", (int)(colon - host), colon == host ? "127.0.0.1" : host,
           http.port, cfg.n_presses > 1 ? "es" : "", list, cfg.domain, cfg.rate_hz,
           cfg.max_clients);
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
