/* cell_proc: press-cell's child processes (press-plant, press-runtime, press-hmi-bridge).
 *
 * Each child runs in its own process group (so a Ctrl-C at the terminal reaches only press-cell,
 * which then stops the press at TDC and shuts the children down in order) and with
 * PR_SET_PDEATHSIG = SIGKILL (so no child outlives a crash of press-cell itself). Its stdout and
 * stderr go to a log file. A failed exec is reported to the parent through a close-on-exec pipe,
 * so proc_spawn() knows whether the program really started.
 *
 * Supervision is by polling (proc_poll, waitpid WNOHANG) from press-cell's main loop. set-up
 * only: none of this is for a realtime context. */
#ifndef PRESS_CELL_PROC_H
#define PRESS_CELL_PROC_H

#include <sched.h>
#include <stdbool.h>
#include <stddef.h>
#include <sys/types.h>

typedef struct proc {
    char name[32];
    pid_t pid;    /* > 0 once spawned */
    bool running; /* spawned and not yet reaped */
    int status;   /* waitpid status once reaped */
    char log_path[512];
} proc_t;

/* Starts argv[0] (a path) with argv, output to log_path (truncated first). Returns 0, or -1 with
 * the reason in err (exec failed: missing program, not executable, ...). */
int proc_spawn(proc_t *p, const char *name, char *const argv[], const char *log_path, char *err,
               size_t errlen);

/* Reaps the child if it has exited (killing first whatever it left in its process group).
 * Returns true when it is no longer running (now or before). */
bool proc_poll(proc_t *p);

/* "press-plant (pid 123) was killed by signal 9 (Killed)" or "... exited with status 1". */
void proc_describe(const proc_t *p, char *buf, size_t n);

/* Stops a child: SIGTERM to its process group, wait up to timeout_s, then SIGKILL and wait.
 * Returns true when it had to be killed. Safe on a child that is already gone. */
bool proc_stop(proc_t *p, double timeout_s);

/* The folder of the running program (for its sibling executables), without trailing slash. */
int proc_self_dir(char *buf, size_t n);

/* Prints the last `lines` lines of the child's log to stderr, indented. */
void proc_tail_log(const proc_t *p, int lines);

/* Lockstep placement: the exchange is one chain of work handed from process to process, so both
 * ends on one CPU save a wake-up across CPUs per hand-over. The CPU to use is the idlest one in
 * *allowed: the one that spent the most time idle (idle + iowait) between two /proc/stat
 * snapshots `before` and `after` (their text). Returns -1 when no allowed CPU appears in both. */
int proc_cpu_idlest(const char *before, const char *after, const cpu_set_t *allowed);

/* Reads /proc/stat into buf (NUL-terminated). Returns 0, or -1 when it cannot be read. */
int proc_read_stat(char *buf, size_t n);

#endif
