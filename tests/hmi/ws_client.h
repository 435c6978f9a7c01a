/* ws_client: the opening of a test WebSocket client to the bridge's /ws on 127.0.0.1, shared by
 * stall_client and slow_client: a socket with a small receive buffer (so that the bridge's side
 * fills quickly; Node cannot set SO_RCVBUF), the upgrade request, and the response head read byte
 * by byte, so that not one byte after it is taken from the socket. */
#ifndef TESTS_HMI_WS_CLIENT_H
#define TESTS_HMI_WS_CLIENT_H

/* Connects to `port` with a receive buffer of rcvbuf bytes and completes the handshake with the
 * key given (base64 of 16 bytes). Returns the socket after "HTTP/1.1 101", or -1 with the reason
 * on stderr, prefixed with `who`. */
int ws_client_open(int port, int rcvbuf, const char *key, const char *who);

#endif
