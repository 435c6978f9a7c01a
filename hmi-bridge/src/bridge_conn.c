/* bridge_conn: connections at once per client address. civetweb gives every accepted
 * connection a worker thread that then waits for the request head (up to request_timeout_ms), so
 * 48 half-sent requests, the worker count, held every worker and a POST /api/command (the stop
 * path) waited for them.
 *
 * civetweb's API tells nothing about a connection before its head has arrived (its request info
 * is NULL then), so the limit is kept from the kernel's view: when a worker picks up a new
 * connection (the init_connection callback, before any byte is read), the bridge lists its own
 * sockets connected to the listening port, groups them by client address, and for an address
 * over --max-conn-per-addr shuts down those that have not yet sent a request head, newest
 * (highest descriptor) first, down to the limit. Their workers then read end-of-file and are free
 * at once. Connections that sent a head (the page's WebSocket, an API call) are never cut. The
 * worker pool is --max-clients + --max-conn-per-addr + 16 (bridge_http.c), so one address can
 * neither starve the WebSocket clients nor the API; heads have a total deadline
 * (BRIDGE_REQUEST_TIMEOUT_MS) against many addresses. */
#include <arpa/inet.h>
#include <dirent.h>
#include <netinet/in.h>
#include <netinet/tcp.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/socket.h>
#include <time.h>

#include <civetweb.h>

#include "bridge.h"

#define POLICE_MAX 1024 /* sockets looked at per call */

void bridge_conns_init(bridge_conns_t *t, int max_per_addr)
{
    memset(t, 0, sizeof *t);
    t->max_per_addr = max_per_addr;
    pthread_mutex_init(&t->lock, NULL);
    pthread_mutex_init(&t->police, NULL);
}

void bridge_conns_fini(bridge_conns_t *t)
{
    pthread_mutex_destroy(&t->lock);
    pthread_mutex_destroy(&t->police);
}

void bridge_conns_active(bridge_conns_t *t, const char *addr, int port)
{
    pthread_mutex_lock(&t->lock);
    for (int i = 0; i < BRIDGE_CONN_ACTIVE_MAX; i++) {
        bridge_conn_peer_t *p = &t->active[i];
        if (p->addr[0] == '\0' || (p->port == port && strcmp(p->addr, addr) == 0)) {
            if (p->addr[0] == '\0')
                t->n_active++;
            pdds_strlcpy(p->addr, addr, sizeof p->addr);
            p->port = port;
            break;
        }
    }
    pthread_mutex_unlock(&t->lock);
}

void bridge_conns_closed(bridge_conns_t *t, const char *addr, int port)
{
    pthread_mutex_lock(&t->lock);
    for (int i = 0; i < BRIDGE_CONN_ACTIVE_MAX; i++) {
        bridge_conn_peer_t *p = &t->active[i];
        if (p->addr[0] != '\0' && p->port == port && strcmp(p->addr, addr) == 0) {
            p->addr[0] = '\0';
            t->n_active--;
            break;
        }
    }
    pthread_mutex_unlock(&t->lock);
}

typedef struct sock_rec {
    int fd;
    int port;
    char addr[INET6_ADDRSTRLEN];
    bool active;
    double since_s; /* first seen without a head */
} sock_rec_t;

/* The peer of fd when it is a TCP connection accepted on listen_port. */
static bool accepted_peer(int fd, int listen_port, sock_rec_t *r)
{
    struct sockaddr_storage ss;
    socklen_t len = sizeof ss;
    if (getsockname(fd, (struct sockaddr *)&ss, &len) != 0)
        return false;
    int lport = ss.ss_family == AF_INET    ? ntohs(((struct sockaddr_in *)&ss)->sin_port)
                : ss.ss_family == AF_INET6 ? ntohs(((struct sockaddr_in6 *)&ss)->sin6_port)
                                           : -1;
    if (lport != listen_port)
        return false;
    len = sizeof ss;
    if (getpeername(fd, (struct sockaddr *)&ss, &len) != 0)
        return false; /* the listening socket itself */
    /* Only established connections count: one already shut down here (FIN_WAIT) or closed by
     * its client (CLOSE_WAIT) is about to be closed by its worker. */
    struct tcp_info ti;
    socklen_t tl = sizeof ti;
    if (getsockopt(fd, IPPROTO_TCP, TCP_INFO, &ti, &tl) != 0 || ti.tcpi_state != TCP_ESTABLISHED)
        return false;
    r->fd = fd;
    if (ss.ss_family == AF_INET) {
        inet_ntop(AF_INET, &((struct sockaddr_in *)&ss)->sin_addr, r->addr, sizeof r->addr);
        r->port = ntohs(((struct sockaddr_in *)&ss)->sin_port);
    } else {
        inet_ntop(AF_INET6, &((struct sockaddr_in6 *)&ss)->sin6_addr, r->addr, sizeof r->addr);
        r->port = ntohs(((struct sockaddr_in6 *)&ss)->sin6_port);
    }
    return true;
}

int bridge_conns_fd(int listen_port, const char *addr, int port)
{
    DIR *d = opendir("/proc/self/fd");
    if (d == NULL)
        return -1;
    int found = -1;
    struct dirent *de;
    while (found < 0 && (de = readdir(d)) != NULL) {
        char *end = NULL;
        long fd = strtol(de->d_name, &end, 10);
        sock_rec_t r;
        if (end != de->d_name && *end == '\0' && fd != dirfd(d) &&
            accepted_peer((int)fd, listen_port, &r) && r.port == port && strcmp(r.addr, addr) == 0)
            found = (int)fd;
    }
    closedir(d);
    return found;
}

int bridge_conns_police(bridge_conns_t *t)
{
    /* On the heap: civetweb's worker threads have small stacks (and thread-local storage is
     * carved from them). */
    sock_rec_t *recs = malloc(POLICE_MAX * sizeof *recs);
    if (recs == NULL)
        return 0;
    int n = 0;
    /* One scan at a time: two workers scanning at once would both cut the same sockets. */
    pthread_mutex_lock(&t->police);
    DIR *d = opendir("/proc/self/fd");
    if (d == NULL) {
        pthread_mutex_unlock(&t->police);
        free(recs);
        return 0;
    }
    struct dirent *de;
    while (n < POLICE_MAX && (de = readdir(d)) != NULL) {
        char *end = NULL;
        long fd = strtol(de->d_name, &end, 10);
        if (end == de->d_name || *end != '\0' || fd == dirfd(d))
            continue;
        if (accepted_peer((int)fd, t->listen_port, &recs[n]))
            n++;
    }
    closedir(d);

    pthread_mutex_lock(&t->lock);
    double now = bridge_now_s();
    int n_seen = 0;
    static bridge_conn_seen_t seen[BRIDGE_CONN_ACTIVE_MAX]; /* under t->police */
    for (int i = 0; i < n; i++) {
        recs[i].active = false;
        for (int k = 0; k < BRIDGE_CONN_ACTIVE_MAX && !recs[i].active; k++)
            recs[i].active = t->active[k].addr[0] != '\0' && t->active[k].port == recs[i].port &&
                             strcmp(t->active[k].addr, recs[i].addr) == 0;
        /* How long a connection has been without a head: since the first scan that saw it. */
        recs[i].since_s = now;
        if (recs[i].active)
            continue;
        for (int k = 0; k < t->n_seen; k++)
            if (t->seen[k].port == recs[i].port && strcmp(t->seen[k].addr, recs[i].addr) == 0)
                recs[i].since_s = t->seen[k].since_s;
        if (n_seen < BRIDGE_CONN_ACTIVE_MAX) {
            pdds_strlcpy(seen[n_seen].addr, recs[i].addr, sizeof seen[n_seen].addr);
            seen[n_seen].port = recs[i].port;
            seen[n_seen++].since_s = recs[i].since_s;
        }
    }
    memcpy(t->seen, seen, (size_t)n_seen * sizeof seen[0]); /* the gone ones are forgotten */
    t->n_seen = n_seen;
    int cut = 0;
    for (int i = 0; i < n; i++) {
        /* The first socket of each address counts its address's connections. */
        int count = 0;
        bool first = true;
        for (int k = 0; k < n; k++) {
            if (strcmp(recs[k].addr, recs[i].addr) != 0)
                continue;
            first = first && k >= i;
            count++;
        }
        if (!first || count <= t->max_per_addr)
            continue;
        /* Only connections without a head for BRIDGE_CONN_GRACE_S (a client opening many at
         * once sends their heads within milliseconds), newest first. */
        int cut_here = 0;
        while (count > t->max_per_addr) {
            int pick = -1;
            for (int k = 0; k < n; k++)
                if (recs[k].fd >= 0 && !recs[k].active && strcmp(recs[k].addr, recs[i].addr) == 0 &&
                    now - recs[k].since_s >= BRIDGE_CONN_GRACE_S &&
                    (pick < 0 || recs[k].since_s > recs[pick].since_s))
                    pick = k;
            if (pick < 0)
                break;
            shutdown(recs[pick].fd, SHUT_RDWR);
            recs[pick].fd = -1;
            count--;
            cut_here++;
        }
        if (cut_here > 0)
            fprintf(stderr,
                    "press-hmi-bridge: %s holds more than %d connections (--max-conn-per-addr): "
                    "%d without a request head for %.1f s shut down\n",
                    recs[i].addr, t->max_per_addr, cut_here, BRIDGE_CONN_GRACE_S);
        cut += cut_here;
    }
    t->refused += (uint64_t)cut;
    pthread_mutex_unlock(&t->lock);
    pthread_mutex_unlock(&t->police);
    free(recs);
    return cut;
}

/* Scans every BRIDGE_CONN_SCAN_S as well, so that heads that never come are cut even when no
 * new connection arrives (or every worker is held and none picks a new one up). */
static void *police_thread(void *arg)
{
    bridge_conns_t *t = arg;
    const struct timespec step = {0, (long)(BRIDGE_CONN_SCAN_S * 1e9)};
    while (__atomic_load_n(&t->running, __ATOMIC_ACQUIRE)) {
        nanosleep(&step, NULL);
        bridge_conns_police(t);
    }
    return NULL;
}

bool bridge_conns_start(bridge_conns_t *t, int listen_port)
{
    t->listen_port = listen_port;
    t->running = true;
    if (pthread_create(&t->thread, NULL, police_thread, t) != 0) {
        t->running = false;
        return false;
    }
    return true;
}

void bridge_conns_stop(bridge_conns_t *t)
{
    if (__atomic_exchange_n(&t->running, false, __ATOMIC_ACQ_REL))
        pthread_join(t->thread, NULL);
}

/* civetweb callbacks (set in bridge_http.c). The context's user data is the bridge_http_t. */
int bridge_conn_on_init(const struct mg_connection *conn, void **conn_data)
{
    (void)conn_data;
    bridge_http_t *h = mg_get_user_data(mg_get_context(conn));
    if (__atomic_load_n(&h->guard_ready, __ATOMIC_ACQUIRE))
        bridge_conns_police(&h->conns);
    return 0;
}

void bridge_conn_on_close(const struct mg_connection *conn)
{
    bridge_http_t *h = mg_get_user_data(mg_get_context(conn));
    const struct mg_request_info *ri = mg_get_request_info(conn);
    if (ri != NULL)
        bridge_conns_closed(&h->conns, ri->remote_addr, ri->remote_port);
}
