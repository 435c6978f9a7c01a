/* bridge_guard: the bridge's checks on who is talking to it and on what text it forwards. Pure
 * functions over strings (no civetweb, no DDS), so tests link them directly.
 *
 * Host and Origin (DNS rebinding). A page at http://press-hmi.attacker.example:PORT/ whose name
 * the attacker's DNS later resolves to 127.0.0.1 is, to the operator's browser, same-origin with
 * itself: its Origin header equals its Host header, so comparing the two (as the bridge did)
 * lets it command the press. The bridge therefore accepts a Host only when it names the bridge
 * itself: the configured listen address (an IP literal; any IP literal when it listens on every
 * address), `localhost` when it listens on loopback (browsers resolve that name locally, never
 * through DNS), or the host of an `--allow-origin` entry; always with the bound port. An Origin,
 * when present, must be http:// plus such a host, or exactly an `--allow-origin` entry. A name
 * that DNS could rebind is refused unless the operator listed it.
 *
 * Control characters. cJSON decodes "\u0000" into a NUL that ends the C string, so
 * {"command":"halt\u0000x"} arrived as "halt". Every JSON text is scanned before it is parsed:
 * a string holding a C0 control (U+0000..U+001F, escaped or raw), DEL or a C1 control
 * (U+0080..U+009F) is refused, as is a NUL byte anywhere. */
#include <arpa/inet.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <strings.h>

#include "bridge.h"

/* Splits "host:port", "[v6]:port", "host" into the host (brackets kept off) and the port
 * (default_port when absent). Returns false when malformed. */
static bool split_host_port(const char *s, char *host, size_t host_len, int default_port, int *port)
{
    const char *h = s, *colon;
    size_t n;
    if (*s == '[') {
        const char *close = strchr(s, ']');
        if (close == NULL)
            return false;
        h = s + 1;
        n = (size_t)(close - h);
        colon = close[1] == ':' ? close + 1 : NULL;
        if (close[1] != '\0' && colon == NULL)
            return false;
    } else {
        colon = strrchr(s, ':');
        n = colon != NULL ? (size_t)(colon - s) : strlen(s);
        if (colon != NULL && strchr(s, ':') != colon)
            return false; /* a bare IPv6 address without brackets */
    }
    if (n == 0 || n >= host_len)
        return false;
    memcpy(host, h, n);
    host[n] = '\0';
    if (colon == NULL) {
        *port = default_port;
        return true;
    }
    char *end = NULL;
    long p = strtol(colon + 1, &end, 10);
    if (end == colon + 1 || *end != '\0' || p < 0 || p > 65535)
        return false;
    *port = (int)p;
    return true;
}

static bool is_ip_literal(const char *host)
{
    unsigned char buf[16];
    return inet_pton(AF_INET, host, buf) == 1 || inet_pton(AF_INET6, host, buf) == 1;
}

static bool is_loopback(const char *host)
{
    struct in_addr a4;
    struct in6_addr a6;
    if (inet_pton(AF_INET, host, &a4) == 1)
        return (ntohl(a4.s_addr) >> 24) == 127;
    if (inet_pton(AF_INET6, host, &a6) == 1)
        return IN6_IS_ADDR_LOOPBACK(&a6);
    return strcasecmp(host, "localhost") == 0;
}

bridge_err_t bridge_guard_init(bridge_guard_t *g, const char *listen, int port,
                               const char (*allow)[BRIDGE_ORIGIN_LEN], int n_allow, char *msg,
                               size_t msg_len)
{
    memset(g, 0, sizeof *g);
    g->port = port;
    int lport = 0;
    /* civetweb's listening_ports: "ADDR:PORT", ":PORT" / "PORT" (every address). */
    if (listen[0] == ':' || strchr(listen, ':') == NULL) {
        g->any_address = true;
    } else if (!split_host_port(listen, g->listen_host, sizeof g->listen_host, 0, &lport)) {
        snprintf(msg, msg_len, "listen address '%s' is not ADDR:PORT", listen);
        return BRIDGE_E_USAGE;
    } else if (strcmp(g->listen_host, "0.0.0.0") == 0 || strcmp(g->listen_host, "::") == 0) {
        g->any_address = true;
    }
    if (n_allow > BRIDGE_ALLOW_ORIGIN_MAX) {
        snprintf(msg, msg_len, "at most %d --allow-origin entries", BRIDGE_ALLOW_ORIGIN_MAX);
        return BRIDGE_E_USAGE;
    }
    for (int i = 0; i < n_allow; i++) {
        const char *o = allow[i];
        const char *rest = strncmp(o, "http://", 7) == 0    ? o + 7
                           : strncmp(o, "https://", 8) == 0 ? o + 8
                                                            : NULL;
        int p = 0;
        char host[BRIDGE_ORIGIN_LEN];
        if (rest == NULL || strchr(rest, '/') != NULL ||
            !split_host_port(rest, host, sizeof host, rest == o + 7 ? 80 : 443, &p)) {
            snprintf(msg, msg_len,
                     "--allow-origin '%.100s' is not scheme://host[:port] (scheme http or https, "
                     "no path)",
                     o);
            return BRIDGE_E_USAGE;
        }
        pdds_strlcpy(g->allow[i], o, sizeof g->allow[i]);
        pdds_strlcpy(g->allow_host[i], host, sizeof g->allow_host[i]);
        g->allow_port[i] = p;
    }
    g->n_allow = n_allow;
    msg[0] = '\0';
    return BRIDGE_OK;
}

/* Whether `host` (no port) names this bridge. */
static bool host_is_ours(const bridge_guard_t *g, const char *host)
{
    if (g->any_address ? is_ip_literal(host) : strcasecmp(host, g->listen_host) == 0)
        return true;
    /* localhost and the other loopback literal for a loopback listener. */
    if (!g->any_address && is_loopback(g->listen_host) && is_loopback(host))
        return true;
    return false;
}

bool bridge_guard_host_ok(const bridge_guard_t *g, const char *host_header, char *msg,
                          size_t msg_len)
{
    char host[BRIDGE_ORIGIN_LEN];
    int port = 0;
    if (host_header == NULL || host_header[0] == '\0') {
        snprintf(msg, msg_len, "request without a Host header refused");
        return false;
    }
    if (!split_host_port(host_header, host, sizeof host, 80, &port)) {
        snprintf(msg, msg_len, "malformed Host header '%.80s'", host_header);
        return false;
    }
    if (port == g->port && host_is_ours(g, host))
        return true;
    for (int i = 0; i < g->n_allow; i++)
        if (strcasecmp(host, g->allow_host[i]) == 0 && port == g->allow_port[i])
            return true;
    snprintf(msg, msg_len,
             "Host '%.80s' is not this bridge (listening on %s, port %d; other names need "
             "--allow-origin)",
             host_header, g->any_address ? "every address" : g->listen_host, g->port);
    return false;
}

bool bridge_guard_origin_ok(const bridge_guard_t *g, const char *origin, char *msg, size_t msg_len)
{
    if (origin == NULL)
        return true; /* not a browser: the Host check applies alone */
    for (int i = 0; i < g->n_allow; i++)
        if (strcmp(origin, g->allow[i]) == 0)
            return true;
    char host[BRIDGE_ORIGIN_LEN];
    int port = 0;
    /* http:// or, behind civetweb's TLS, https:// (default ports 80 and 443). */
    const char *rest = strncmp(origin, "http://", 7) == 0    ? origin + 7
                       : strncmp(origin, "https://", 8) == 0 ? origin + 8
                                                             : NULL;
    if (rest != NULL &&
        split_host_port(rest, host, sizeof host, rest == origin + 7 ? 80 : 443, &port) &&
        port == g->port && host_is_ours(g, host))
        return true;
    snprintf(msg, msg_len, "cross-origin request refused (Origin %.100s; allowed: this bridge%s)",
             origin, g->n_allow > 0 ? " and --allow-origin" : "");
    return false;
}

/* Reads 4 hex digits; -1 when not hex. */
static long hex4(const char *p, const char *end)
{
    if (end - p < 4)
        return -1;
    long v = 0;
    for (int i = 0; i < 4; i++) {
        char c = p[i];
        int d = c >= '0' && c <= '9'   ? c - '0'
                : c >= 'a' && c <= 'f' ? c - 'a' + 10
                : c >= 'A' && c <= 'F' ? c - 'A' + 10
                                       : -1;
        if (d < 0)
            return -1;
        v = v * 16 + d;
    }
    return v;
}

static bool is_control(long cp)
{
    return cp < 0x20 || cp == 0x7f || (cp >= 0x80 && cp <= 0x9f);
}

bool bridge_json_text_ok(const char *text, size_t len, char *msg, size_t msg_len)
{
    const char *p = text, *end = text + len;
    bool in_string = false;
    size_t string_start = 0;
    for (; p < end; p++) {
        unsigned char c = (unsigned char)*p;
        size_t at = (size_t)(p - text);
        if (c == 0) {
            snprintf(msg, msg_len, "NUL byte at byte %zu: refused", at);
            return false;
        }
        if (!in_string) {
            if (c == '"') {
                in_string = true;
                string_start = at;
            }
            continue;
        }
        if (c == '"') {
            in_string = false;
        } else if (c == '\\' && p + 1 < end) {
            char e = p[1];
            long cp = -1;
            if (e == 'u')
                cp = hex4(p + 2, end);
            else if (e == 'b' || e == 'f' || e == 'n' || e == 'r' || e == 't')
                cp = 0x08; /* every one of them is a C0 control */
            if (cp >= 0 && is_control(cp)) {
                snprintf(msg, msg_len,
                         "control character (\\%c%.*s) in the string at byte %zu: refused", e,
                         e == 'u' ? 4 : 0, p + 2, string_start);
                return false;
            }
            p += e == 'u' ? 5 : 1;
        } else if (c < 0x20 || c == 0x7f ||
                   (c == 0xc2 && p + 1 < end && (unsigned char)p[1] >= 0x80 &&
                    (unsigned char)p[1] <= 0x9f)) {
            snprintf(msg, msg_len, "control character 0x%02x in the string at byte %zu: refused",
                     c == 0xc2 ? (unsigned char)p[1] : c, string_start);
            return false;
        }
    }
    return true;
}
