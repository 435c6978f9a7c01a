/* fileio: the library's only file access, kept apart so that everything else stays pure.
 * set-up only. */
#ifndef PRESS_FILEIO_H
#define PRESS_FILEIO_H

#include <stddef.h>

/* Reads a whole file into a new NUL-terminated buffer (*text, caller frees). A file larger than
 * max_bytes, missing or unreadable is refused with a message naming the path and the limit.
 * Returns 0 or -1. */
int fio_read_file(const char *path, size_t max_bytes, char **text, size_t *len, char *err,
                  size_t errlen);

/* Writes data to path atomically: a temporary file in the same folder, fsync, rename, fsync of the
 * folder. A reader sees the old file or the new one, never a torn one. Returns 0 or -1 (errno). */
int fio_write_atomic(const char *path, const void *data, size_t len);

#endif
