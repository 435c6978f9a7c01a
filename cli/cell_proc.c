/* cell_proc: spawning, supervising and stopping press-cell's children (see cell_proc.h). */
#include "cell_proc.h"

#include <errno.h>
#include <fcntl.h>
#include <signal.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/prctl.h>
#include <sys/wait.h>
#include <time.h>
#include <unistd.h>

static void sleep_ms(int ms)
{
    struct timespec ts = {ms / 1000, (long)(ms % 1000) * 1000000L};
    nanosleep(&ts, NULL);
}

/* Runs in the forked child: only async-signal-safe calls until exec. */
static void child_exec(char *const argv[], const char *log_path, int err_fd, pid_t parent)
{
    setpgid(0, 0);
    prctl(PR_SET_PDEATHSIG, SIGKILL);
    if (getppid() != parent) /* the parent died before prctl took effect */
        _exit(127);
    /* Default dispositions and an empty mask: the child must not inherit press-cell's. */
    struct sigaction sa;
    memset(&sa, 0, sizeof sa);
    sa.sa_handler = SIG_DFL;
    for (int s = 1; s < NSIG; s++)
        sigaction(s, &sa, NULL);
    sigset_t none;
    sigemptyset(&none);
    sigprocmask(SIG_SETMASK, &none, NULL);
    int fd = open(log_path, O_WRONLY | O_CREAT | O_TRUNC, 0644);
    if (fd >= 0) {
        dup2(fd, STDOUT_FILENO);
        dup2(fd, STDERR_FILENO);
        close(fd);
    }
    int devnull = open("/dev/null", O_RDONLY);
    if (devnull >= 0) {
        dup2(devnull, STDIN_FILENO);
        close(devnull);
    }
    execv(argv[0], argv);
    int e = errno;
    ssize_t w = write(err_fd, &e, sizeof e);
    (void)w;
    _exit(127);
}

int proc_spawn(proc_t *p, const char *name, char *const argv[], const char *log_path, char *err,
               size_t errlen)
{
    memset(p, 0, sizeof *p);
    snprintf(p->name, sizeof p->name, "%s", name);
    snprintf(p->log_path, sizeof p->log_path, "%s", log_path);
    int pipefd[2];
    if (pipe2(pipefd, O_CLOEXEC) != 0) {
        snprintf(err, errlen, "%s: pipe: %s", name, strerror(errno));
        return -1;
    }
    pid_t parent = getpid();
    pid_t pid = fork();
    if (pid < 0) {
        snprintf(err, errlen, "%s: fork: %s", name, strerror(errno));
        close(pipefd[0]);
        close(pipefd[1]);
        return -1;
    }
    if (pid == 0) {
        close(pipefd[0]);
        child_exec(argv, log_path, pipefd[1], parent);
    }
    /* Also from the parent, so that the group exists before anyone signals it. */
    setpgid(pid, pid);
    close(pipefd[1]);
    int child_errno = 0;
    ssize_t r;
    do
        r = read(pipefd[0], &child_errno, sizeof child_errno);
    while (r < 0 && errno == EINTR);
    close(pipefd[0]);
    p->pid = pid;
    p->running = true;
    if (r == (ssize_t)sizeof child_errno) {
        waitpid(pid, &p->status, 0);
        p->running = false;
        snprintf(err, errlen, "%s: cannot run %s: %s", name, argv[0], strerror(child_errno));
        return -1;
    }
    return 0;
}

bool proc_poll(proc_t *p)
{
    if (!p->running)
        return true;
    /* Look first without reaping: while the child is an unreaped zombie its pid (and so its
     * process group id) cannot be reused, so anything it left in its group can be killed
     * safely before the reap. */
    siginfo_t si;
    memset(&si, 0, sizeof si);
    if (waitid(P_PID, (id_t)p->pid, &si, WEXITED | WNOHANG | WNOWAIT) == 0 && si.si_pid == 0)
        return false;
    kill(-p->pid, SIGKILL);
    pid_t r = waitpid(p->pid, &p->status, 0);
    if (r == p->pid || (r < 0 && errno == ECHILD))
        p->running = false;
    return !p->running;
}

void proc_describe(const proc_t *p, char *buf, size_t n)
{
    if (p->running)
        snprintf(buf, n, "%s (pid %ld) is running", p->name, (long)p->pid);
    else if (WIFSIGNALED(p->status))
        snprintf(buf, n, "%s (pid %ld) was killed by signal %d (%s)", p->name, (long)p->pid,
                 WTERMSIG(p->status), strsignal(WTERMSIG(p->status)));
    else if (WIFEXITED(p->status))
        snprintf(buf, n, "%s (pid %ld) exited with status %d", p->name, (long)p->pid,
                 WEXITSTATUS(p->status));
    else
        snprintf(buf, n, "%s (pid %ld) ended", p->name, (long)p->pid);
}

static bool wait_gone(proc_t *p, double timeout_s)
{
    for (double waited = 0; waited <= timeout_s; waited += 0.01) {
        if (proc_poll(p))
            return true;
        sleep_ms(10);
    }
    return proc_poll(p);
}

bool proc_stop(proc_t *p, double timeout_s)
{
    if (p->pid <= 0)
        return false;
    bool killed = false;
    if (!proc_poll(p)) {
        kill(-p->pid, SIGTERM);
        if (!wait_gone(p, timeout_s)) {
            kill(-p->pid, SIGKILL);
            wait_gone(p, 5.0);
            killed = true;
        }
    }
    return killed;
}

int proc_self_dir(char *buf, size_t n)
{
    ssize_t len = readlink("/proc/self/exe", buf, n - 1);
    if (len <= 0)
        return -1;
    buf[len] = '\0';
    char *slash = strrchr(buf, '/');
    if (slash == NULL)
        return -1;
    *slash = '\0';
    return 0;
}

void proc_tail_log(const proc_t *p, int lines)
{
    FILE *f = fopen(p->log_path, "r");
    if (f == NULL)
        return;
    char ring[16][512];
    int n = 0;
    if (lines > 16)
        lines = 16;
    while (fgets(ring[n % lines], sizeof ring[0], f) != NULL)
        n++;
    fclose(f);
    int first = n > lines ? n - lines : 0;
    if (n > 0)
        fprintf(stderr, "  last lines of %s:\n", p->log_path);
    for (int i = first; i < n; i++) {
        const char *l = ring[i % lines];
        fprintf(stderr, "    %s%s", l, l[strlen(l) - 1] == '\n' ? "" : "\n");
    }
}

/* ---- placement ----------------------------------------------------------------------------- */

/* Idle time (idle + iowait, in USER_HZ ticks) of CPU `cpu` in /proc/stat text, or -1. */
static long long stat_idle(const char *stat, int cpu)
{
    char key[24];
    int k = snprintf(key, sizeof key, "cpu%d ", cpu);
    for (const char *l = stat; l != NULL && *l != '\0';) {
        if (strncmp(l, key, (size_t)k) == 0) {
            unsigned long long v[5] = {0};
            if (sscanf(l + k, "%llu %llu %llu %llu %llu", &v[0], &v[1], &v[2], &v[3], &v[4]) != 5)
                return -1;
            return (long long)(v[3] + v[4]);
        }
        l = strchr(l, '\n');
        if (l != NULL)
            l++;
    }
    return -1;
}

int proc_cpu_idlest(const char *before, const char *after, const cpu_set_t *allowed)
{
    int best = -1;
    long long best_idle = -1;
    for (int c = 0; c < CPU_SETSIZE; c++) {
        if (!CPU_ISSET((size_t)c, allowed))
            continue;
        long long a = stat_idle(before, c), b = stat_idle(after, c);
        if (a < 0 || b < a)
            continue;
        if (b - a > best_idle) {
            best_idle = b - a;
            best = c;
        }
    }
    return best;
}

int proc_read_stat(char *buf, size_t n)
{
    FILE *f = fopen("/proc/stat", "r");
    if (f == NULL)
        return -1;
    size_t got = fread(buf, 1, n - 1, f);
    fclose(f);
    buf[got] = '\0';
    return got > 0 ? 0 : -1;
}
