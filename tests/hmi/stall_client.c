/* stall_client: a WebSocket client that completes the handshake with the bridge and then never
 * reads, with a 4 KiB receive buffer so that the bridge's socket fills quickly (Node cannot set
 * SO_RCVBUF). For the slow-client test.
 *
 * usage: stall_client PORT SECONDS   (prints "stall_client: stalled" after the handshake) */
#include <stdio.h>
#include <stdlib.h>
#include <unistd.h>

#include "ws_client.h"

int main(int argc, char **argv)
{
    if (argc != 3) {
        fprintf(stderr, "usage: stall_client PORT SECONDS\n");
        return 2;
    }
    int port = atoi(argv[1]);
    unsigned seconds = (unsigned)atoi(argv[2]);
    int s = ws_client_open(port, 4096, "c3RhbGxlZC1jbGllbnQtMDE=", "stall_client");
    if (s < 0)
        return 1;
    printf("stall_client: stalled\n");
    fflush(stdout);
    sleep(seconds);
    close(s);
    return 0;
}
