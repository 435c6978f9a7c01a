/* bridge_auth: tokens and roles on the bridge's HTTP side (see bridge_auth.h). */
#include "bridge_auth.h"

#include <dlfcn.h>
#include <errno.h>
#include <stdio.h>
#include <string.h>

static int token_char(char c)
{
    return (c >= 'A' && c <= 'Z') || (c >= 'a' && c <= 'z') || (c >= '0' && c <= '9') || c == '.' ||
           c == '_' || c == '~' || c == '-';
}

int bridge_auth_load(bridge_auth_t *a, const char *path, char *err, size_t n)
{
    memset(a, 0, sizeof *a);
    FILE *f = fopen(path, "r");
    if (f == NULL) {
        snprintf(err, n, "--auth-tokens %s: %s", path, strerror(errno));
        return -1;
    }
    char line[512];
    int lineno = 0;
    while (fgets(line, sizeof line, f) != NULL) {
        lineno++;
        char role[32] = "", tok[128] = "", name[64] = "";
        if (line[0] == '#' || sscanf(line, "%31s %127s %63s", role, tok, name) < 1)
            continue;
        bridge_role_t r = strcmp(role, "operator") == 0 ? BRIDGE_ROLE_OPERATOR
                          : strcmp(role, "viewer") == 0 ? BRIDGE_ROLE_VIEWER
                                                        : BRIDGE_ROLE_NONE;
        size_t len = strlen(tok);
        size_t bad =
            strspn(tok, "ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789._~-");
        const char *why = r == BRIDGE_ROLE_NONE  ? "role is not operator or viewer"
                          : len < 16 || len > 64 ? "token is not 16 to 64 characters"
                          : bad != len           ? "token has a character outside [A-Za-z0-9._~-]"
                          : a->n >= BRIDGE_AUTH_MAX_TOKENS ? "more tokens than the limit"
                                                           : NULL;
        if (why != NULL) {
            snprintf(err, n,
                     "--auth-tokens %s line %d: %s (expected ROLE TOKEN [NAME], at most %d)", path,
                     lineno, why, BRIDGE_AUTH_MAX_TOKENS);
            fclose(f);
            return -1;
        }
        /* The token's length is checked above; a longer display name is cut to 32. */
        snprintf(a->t[a->n].token, sizeof a->t[a->n].token, "%.64s", tok);
        snprintf(a->t[a->n].name, sizeof a->t[a->n].name, "%.32s", name[0] ? name : role);
        a->t[a->n].role = r;
        a->n++;
    }
    fclose(f);
    if (a->n == 0) {
        snprintf(err, n, "--auth-tokens %s: no token in it (ROLE TOKEN [NAME] per line)", path);
        return -1;
    }
    a->enabled = 1;
    return 0;
}

/* The token of the request: the Authorization header, else ?token= of the query string. */
static int request_token(const struct mg_connection *conn, char *out, size_t n)
{
    const char *h = mg_get_header(conn, "Authorization");
    if (h != NULL && strncmp(h, "Bearer ", 7) == 0) {
        snprintf(out, n, "%s", h + 7);
        return 1;
    }
    const char *q = mg_get_request_info(conn)->query_string;
    if (q != NULL && mg_get_var(q, strlen(q), "token", out, n) > 0)
        return 1;
    return 0;
}

/* Compares the whole length whatever the first difference, so that timing tells nothing. */
static int same(const char *a, const char *b)
{
    size_t la = strlen(a), lb = strlen(b);
    unsigned diff = (unsigned)(la ^ lb);
    for (size_t i = 0; i < la && i < lb; i++)
        diff |= (unsigned)(a[i] ^ b[i]);
    return diff == 0;
}

bridge_role_t bridge_auth_role(const bridge_auth_t *a, const struct mg_connection *conn)
{
    if (a == NULL || !a->enabled)
        return BRIDGE_ROLE_OPERATOR;
    char tok[128];
    if (!request_token(conn, tok, sizeof tok))
        return BRIDGE_ROLE_NONE;
    for (size_t i = 0; tok[i]; i++)
        if (!token_char(tok[i]))
            return BRIDGE_ROLE_NONE;
    bridge_role_t r = BRIDGE_ROLE_NONE;
    for (int i = 0; i < a->n; i++)
        if (same(tok, a->t[i].token))
            r = a->t[i].role;
    return r;
}

int bridge_tls_usable(char *why, size_t n)
{
    void *h = dlopen("libssl.so", RTLD_LAZY | RTLD_LOCAL);
    if (h == NULL) {
        snprintf(why, n, "civetweb's TLS loads libssl.so, which is not there (%s)", dlerror());
        return 0;
    }
    int ok = dlsym(h, "SSL_get_peer_certificate") != NULL;
    dlclose(h);
    if (!ok)
        snprintf(why, n,
                 "civetweb 1.15 looks up SSL_get_peer_certificate in libssl.so, which OpenSSL 3 "
                 "no longer exports, and crashes on the first TLS connection; this program was "
                 "not linked with bridge_tls_compat (hmi-bridge/src/bridge_tls_compat.c), which "
                 "adds it");
    return ok;
}

const char *bridge_role_str(bridge_role_t r)
{
    return r == BRIDGE_ROLE_OPERATOR ? "operator" : r == BRIDGE_ROLE_VIEWER ? "viewer" : "none";
}

int bridge_auth_check(const bridge_auth_t *a, const struct mg_connection *conn, int acting,
                      char *msg, size_t n)
{
    bridge_role_t r = bridge_auth_role(a, conn);
    if (r == BRIDGE_ROLE_NONE) {
        snprintf(msg, n,
                 "login required: a token of --auth-tokens (Authorization: Bearer TOKEN "
                 "or ?token=TOKEN)");
        return 401;
    }
    if (acting && r != BRIDGE_ROLE_OPERATOR) {
        snprintf(msg, n, "not permitted: role %s may not command", bridge_role_str(r));
        return 403;
    }
    return 0;
}
