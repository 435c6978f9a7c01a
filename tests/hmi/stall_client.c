/* stall_client: a WebSocket client that completes the handshake with the bridge and then never
 * reads, with a 4 KiB receive buffer so that the bridge's socket fills quickly (Node cannot set
 * SO_RCVBUF). For the slow-client test.
 *
 * usage: stall_client PORT SECONDS   (prints "stall_client: stalled" after the handshake) */
#include <arpa/inet.h>
#include <netinet/in.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/socket.h>
#include <unistd.h>

int main(int argc, char **argv)
{
    if (argc != 3) {
        fprintf(stderr, "usage: stall_client PORT SECONDS\n");
        return 2;
    }
    int port = atoi(argv[1]);
    unsigned seconds = (unsigned)atoi(argv[2]);
    int s = socket(AF_INET, SOCK_STREAM, 0);
    int rcvbuf = 4096;
    setsockopt(s, SOL_SOCKET, SO_RCVBUF, &rcvbuf, sizeof rcvbuf);
    struct sockaddr_in a;
    memset(&a, 0, sizeof a);
    a.sin_family = AF_INET;
    a.sin_port = htons((uint16_t)port);
    a.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
    if (connect(s, (struct sockaddr *)&a, sizeof a) != 0) {
        perror("stall_client: connect");
        return 1;
    }
    char req[512];
    int n = snprintf(req, sizeof req,
                     "GET /ws HTTP/1.1\r\nHost: 127.0.0.1:%d\r\nUpgrade: websocket\r\n"
                     "Connection: Upgrade\r\nSec-WebSocket-Key: c3RhbGxlZC1jbGllbnQtMDE=\r\n"
                     "Sec-WebSocket-Version: 13\r\n\r\n",
                     port);
    if (write(s, req, (size_t)n) != n)
        return 1;
    /* Byte by byte up to the end of the response head: nothing after it is ever read. */
    char head[1024];
    size_t len = 0;
    while (len + 1 < sizeof head && read(s, head + len, 1) == 1) {
        head[++len] = '\0';
        if (len >= 4 && memcmp(head + len - 4, "\r\n\r\n", 4) == 0)
            break;
    }
    head[len] = '\0';
    if (strncmp(head, "HTTP/1.1 101", 12) != 0) {
        fprintf(stderr, "stall_client: handshake refused: %.60s\n", head);
        return 1;
    }
    printf("stall_client: stalled\n");
    fflush(stdout);
    sleep(seconds);
    close(s);
    return 0;
}
