/* bridge_tls: the OpenSSL session of a TLS connection, for the bridge's own WebSocket reader
 * (bridge_ws.c), which must read the frames' plaintext from it.
 *
 * civetweb keeps the session (SSL *) to itself, but stores the connection as the session's app
 * data (SSL_set_app_data in its sslize), and lets the server's init_ssl callback see the SSL_CTX
 * before any connection. The info callback set here on that SSL_CTX (civetweb's own does
 * nothing) runs at the end of each handshake, on the civetweb worker thread that accepted the
 * connection and then serves it to its close, one connection at a time; it notes the session
 * and its connection for that thread. The WebSocket handler, on the same thread, takes the
 * session when the connection is the one noted and the session's socket is the connection's. */
#include <openssl/ssl.h>

#include "bridge.h"

static __thread struct {
    const void *conn; /* civetweb's connection (the session's app data) */
    SSL *ssl;
} served;

static void on_info(const SSL *ssl, int where, int ret)
{
    (void)ret;
    if ((where & SSL_CB_HANDSHAKE_DONE) != 0) {
        served.conn = SSL_get_app_data(ssl);
        served.ssl = (SSL *)ssl;
    }
}

int bridge_tls_init_ctx(void *ssl_ctx, void *user_data)
{
    (void)user_data;
    SSL_CTX_set_info_callback(ssl_ctx, on_info);
    return 0;
}

struct ssl_st *bridge_tls_session(const struct mg_connection *conn, int fd)
{
    if (served.ssl == NULL || served.conn != (const void *)conn || SSL_get_fd(served.ssl) != fd)
        return NULL;
    return served.ssl;
}
