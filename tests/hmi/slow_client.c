/* slow_client: a WebSocket client of the bridge that reads slowly (a 4 KiB receive buffer and
 * at most BYTES_PER_S bytes a second), so that the bridge drops frames for it, and records the
 * trace rows it gets. For the per-client trace test: every trace point must still reach it.
 *
 * usage: slow_client PORT SECONDS BYTES_PER_S
 * Prints "slow_client: connected" after the handshake, then at the end one JSON line
 *   {"frames": n, "bytes": b, "trace_lost": k, "cycles": [cycle of every trace row, in order]} */
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/socket.h>
#include <time.h>
#include <unistd.h>

#include <cjson/cJSON.h>

#include "ws_client.h"

static double now_s(void)
{
    struct timespec ts;
    clock_gettime(CLOCK_MONOTONIC, &ts);
    return (double)ts.tv_sec + 1e-9 * (double)ts.tv_nsec;
}

int main(int argc, char **argv)
{
    if (argc != 4) {
        fprintf(stderr, "usage: slow_client PORT SECONDS BYTES_PER_S\n");
        return 2;
    }
    int port = atoi(argv[1]);
    double seconds = atof(argv[2]), rate = atof(argv[3]);
    int s = ws_client_open(port, 4096, "c2xvdy1jbGllbnQtMDAwMDE=", "slow_client");
    if (s < 0)
        return 1;
    size_t cap = 1 << 20, len = 0;
    unsigned char *buf = malloc(cap);
    printf("slow_client: connected\n");
    fflush(stdout);
    long frames = 0, bytes = 0, lost = 0;
    size_t ncyc = 0, capcyc = 1 << 16;
    double *cycles = malloc(capcyc * sizeof *cycles);
    double t_end = now_s() + seconds;
    const double tick_s = 0.02;
    while (now_s() < t_end) {
        /* At most rate * tick bytes per 20 ms tick. */
        size_t want = (size_t)(rate * tick_s);
        if (want < 1)
            want = 1;
        if (len + want > cap) {
            cap = 2 * (len + want);
            buf = realloc(buf, cap);
        }
        ssize_t r = recv(s, buf + len, want, MSG_DONTWAIT);
        if (r == 0)
            break;
        if (r > 0) {
            len += (size_t)r;
            bytes += r;
        }
        /* Whole frames (the server's are unmasked). */
        for (;;) {
            if (len < 2)
                break;
            size_t hl = 2, pl = buf[1] & 0x7f;
            if (pl == 126) {
                if (len < 4)
                    break;
                pl = (size_t)buf[2] << 8 | buf[3];
                hl = 4;
            } else if (pl == 127) {
                if (len < 10)
                    break;
                pl = 0;
                for (int i = 0; i < 8; i++)
                    pl = pl << 8 | buf[2 + i];
                hl = 10;
            }
            if (len < hl + pl)
                break;
            if ((buf[0] & 0x0f) == 1) {
                cJSON *m = cJSON_ParseWithLength((char *)buf + hl, pl);
                const cJSON *t = cJSON_GetObjectItemCaseSensitive(m, "type");
                if (cJSON_IsString(t) && strcmp(t->valuestring, "state") == 0) {
                    frames++;
                    const cJSON *tl = cJSON_GetObjectItemCaseSensitive(m, "trace_lost");
                    if (cJSON_IsNumber(tl))
                        lost += (long)tl->valuedouble;
                    const cJSON *row;
                    cJSON_ArrayForEach(row, cJSON_GetObjectItemCaseSensitive(m, "trace"))
                    {
                        if (ncyc == capcyc) {
                            capcyc *= 2;
                            cycles = realloc(cycles, capcyc * sizeof *cycles);
                        }
                        cycles[ncyc++] = cJSON_GetArrayItem(row, 0)->valuedouble;
                    }
                }
                cJSON_Delete(m);
            }
            memmove(buf, buf + hl + pl, len - hl - pl);
            len -= hl + pl;
        }
        usleep((useconds_t)(tick_s * 1e6));
    }
    printf("{\"frames\":%ld,\"bytes\":%ld,\"trace_lost\":%ld,\"cycles\":[", frames, bytes, lost);
    for (size_t i = 0; i < ncyc; i++)
        printf("%s%.0f", i ? "," : "", cycles[i]);
    printf("]}\n");
    close(s);
    free(buf);
    free(cycles);
    return 0;
}
