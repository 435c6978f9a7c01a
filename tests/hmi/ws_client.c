#include "ws_client.h"

#include <arpa/inet.h>
#include <netinet/in.h>
#include <stdint.h>
#include <stdio.h>
#include <string.h>
#include <sys/socket.h>
#include <unistd.h>

int ws_client_open(int port, int rcvbuf, const char *key, const char *who)
{
    int s = socket(AF_INET, SOCK_STREAM, 0);
    if (s < 0) {
        fprintf(stderr, "%s: socket: ", who);
        perror(NULL);
        return -1;
    }
    setsockopt(s, SOL_SOCKET, SO_RCVBUF, &rcvbuf, sizeof rcvbuf);
    struct sockaddr_in a;
    memset(&a, 0, sizeof a);
    a.sin_family = AF_INET;
    a.sin_port = htons((uint16_t)port);
    a.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
    if (connect(s, (struct sockaddr *)&a, sizeof a) != 0) {
        fprintf(stderr, "%s: connect: ", who);
        perror(NULL);
        close(s);
        return -1;
    }
    char req[512];
    int n = snprintf(req, sizeof req,
                     "GET /ws HTTP/1.1\r\nHost: 127.0.0.1:%d\r\nUpgrade: websocket\r\n"
                     "Connection: Upgrade\r\nSec-WebSocket-Key: %s\r\n"
                     "Sec-WebSocket-Version: 13\r\n\r\n",
                     port, key);
    if (n < 0 || n >= (int)sizeof req || write(s, req, (size_t)n) != n) {
        fprintf(stderr, "%s: the upgrade request could not be sent\n", who);
        close(s);
        return -1;
    }
    /* Byte by byte up to the end of the response head: the frames after it stay in the socket. */
    char head[1024];
    size_t len = 0;
    head[0] = '\0';
    while (len + 1 < sizeof head && read(s, head + len, 1) == 1) {
        head[++len] = '\0';
        if (len >= 4 && memcmp(head + len - 4, "\r\n\r\n", 4) == 0)
            break;
    }
    if (strncmp(head, "HTTP/1.1 101", 12) != 0) {
        fprintf(stderr, "%s: handshake refused: %.60s\n", who, head);
        close(s);
        return -1;
    }
    return s;
}
