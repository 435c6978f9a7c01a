/* bridge_auth: who may do what on the bridge's HTTP side (issue 18), so that binding it to a LAN
 * address is safe together with TLS (--tls-cert). With --auth-tokens FILE every API request and
 * the WebSocket need a token from that file, as `Authorization: Bearer TOKEN` or `?token=TOKEN`
 * (a browser's WebSocket cannot send headers; the page passes it on). Each token has a role:
 *   operator  reads and acts (POST /api/command, POST /api/profile)
 *   viewer    reads only: the page hides the command buttons and the bridge refuses its POSTs
 * The static page itself needs no token (it holds no data). Without --auth-tokens everyone is an
 * operator, as before. File format: one token a line, `ROLE TOKEN [NAME]`, '#' comments; tokens
 * of 16 to 64 characters [A-Za-z0-9._~-]. Set-up (load) allocates nothing later; the checks run
 * on civetweb's worker threads and only read. */
#ifndef BRIDGE_AUTH_H
#define BRIDGE_AUTH_H

#include <stddef.h>

#include <civetweb.h>

#define BRIDGE_AUTH_MAX_TOKENS 64

typedef enum bridge_role {
    BRIDGE_ROLE_NONE,
    BRIDGE_ROLE_VIEWER,
    BRIDGE_ROLE_OPERATOR
} bridge_role_t;

typedef struct bridge_auth {
    int enabled; /* 0: no --auth-tokens, everyone is an operator */
    int n;
    struct {
        char token[65];
        char name[33];
        bridge_role_t role;
    } t[BRIDGE_AUTH_MAX_TOKENS];
} bridge_auth_t;

/* Loads the token file. Returns 0, or -1 with what is wrong (file, line, limit) in err. */
int bridge_auth_load(bridge_auth_t *a, const char *path, char *err, size_t n);

/* The role of the request's token (operator for everyone when auth is off; NONE: no valid token).
 */
bridge_role_t bridge_auth_role(const bridge_auth_t *a, const struct mg_connection *conn);
const char *bridge_role_str(bridge_role_t r);

/* Whether civetweb's TLS can work here: civetweb loads libssl.so at run time and looks up its
 * functions by name; Debian's civetweb 1.15 asks for SSL_get_peer_certificate, which OpenSSL 3
 * no longer exports (only SSL_get1_peer_certificate), and then calls a NULL pointer on the first
 * TLS connection (seen: SIGSEGV in a civetweb worker). press-hmi-bridge is linked with
 * bridge_tls_compat (a libssl.so that adds the function), so this holds wherever the bridge
 * runs as built; the check stays for a program that links bridge_core without it. Returns 1
 * when the libssl.so civetweb would load has that function, else 0 with the reason in why. */
int bridge_tls_usable(char *why, size_t n);

/* Checks a request: 0 to go on, else the HTTP status (401 no or unknown token, 403 a viewer that
 * acts) with the message in msg. `acting`: the request changes the press (a POST). */
int bridge_auth_check(const bridge_auth_t *a, const struct mg_connection *conn, int acting,
                      char *msg, size_t n);

#endif
