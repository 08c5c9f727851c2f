/* Several commands at once, each with a few bytes on stdin and its output collected
 * (tools/lib/sshrun.h). */
#include <errno.h>
#include <fcntl.h>
#include <poll.h>
#include <signal.h>
#include <stdio.h>
#include <string.h>
#include <sys/types.h>
#include <sys/wait.h>
#include <unistd.h>

#include "core/clock.h"
#include "core/mem.h"
#include "tools/lib/sshrun.h"

typedef struct proc {
    pid_t pid;
    int in, out;   /* our ends: its stdin (until written), its stdout+stderr (until EOF) */
    size_t sent;
    int exited;
} proc;

static int cloexec_pipe(int p[2])
{
    if (pipe(p) != 0) return -1;
    fcntl(p[0], F_SETFD, FD_CLOEXEC);
    fcntl(p[1], F_SETFD, FD_CLOEXEC);
    return 0;
}

/* Forks job j with its stdin and stdout+stderr on fresh pipes, in a process group of its own
 * (so a timeout kills ssh and whatever it started).  0 or -1 with errno. */
static int start(sshrun_job *j, proc *p)
{
    int in[2], out[2];
    if (cloexec_pipe(in) != 0) return -1;
    if (cloexec_pipe(out) != 0) { close(in[0]); close(in[1]); return -1; }
    pid_t pid = fork();
    if (pid < 0) {
        int err = errno;
        close(in[0]); close(in[1]); close(out[0]); close(out[1]);
        errno = err;
        return -1;
    }
    if (pid == 0) {
        setpgid(0, 0);
        dup2(in[0], 0);
        dup2(out[1], 1);
        dup2(out[1], 2);
        execvp(j->argv[0], j->argv);
        fprintf(stderr, "cannot run %s: %s\n", j->argv[0], strerror(errno));
        _exit(127);
    }
    setpgid(pid, pid);   /* both sides, so the group exists before we may signal it */
    close(in[0]);
    close(out[1]);
    fcntl(in[1], F_SETFL, fcntl(in[1], F_GETFL) | O_NONBLOCK);
    fcntl(out[0], F_SETFL, fcntl(out[0], F_GETFL) | O_NONBLOCK);
    p->pid = pid;
    p->in = in[1];
    p->out = out[0];
    if (!j->in || !j->inlen) { close(p->in); p->in = -1; }
    return 0;
}

/* Writes what the job's stdin can take now; closes it when all is written or it failed. */
static void feed(sshrun_job *j, proc *p)
{
    while (p->in >= 0 && p->sent < j->inlen) {
        ssize_t w = write(p->in, (const char *)j->in + p->sent, j->inlen - p->sent);
        if (w < 0 && errno == EINTR) continue;
        if (w < 0 && errno == EAGAIN) return;
        if (w <= 0) break;   /* EPIPE: the job did not read it; its output says why */
        p->sent += (size_t)w;
    }
    if (p->in >= 0) { close(p->in); p->in = -1; }
}

/* Reads what the job's output holds now; closes it at EOF, or once the job has exited and
 * nothing more is there (a process it left behind may hold the pipe open). */
static void drain(sshrun_job *j, proc *p)
{
    char buf[4096];
    for (;;) {
        ssize_t r = read(p->out, buf, sizeof buf);
        if (r < 0 && errno == EINTR) continue;
        if (r < 0 && errno == EAGAIN && !p->exited) return;
        if (r <= 0) { close(p->out); p->out = -1; return; }
        size_t room = SSHRUN_OUT_MAX - j->outlen, k = (size_t)r < room ? (size_t)r : room;
        memcpy(j->out + j->outlen, buf, k);
        j->outlen += k;
        j->out[j->outlen] = 0;
    }
}

static void reap(sshrun_job *j, proc *p, int block)
{
    int st;
    if (p->exited || p->pid <= 0) return;
    pid_t r;
    do r = waitpid(p->pid, &st, block ? 0 : WNOHANG); while (r < 0 && errno == EINTR);
    if (r != p->pid) return;
    p->exited = 1;
    j->status = WIFEXITED(st) ? WEXITSTATUS(st) : WIFSIGNALED(st) ? 128 + WTERMSIG(st) : 1;
}

static void kill_all(sshrun_job *jobs, proc *ps, int n, int mark)
{
    for (int i = 0; i < n; i++) {
        if (ps[i].pid <= 0 || ps[i].exited) continue;
        kill(-ps[i].pid, SIGKILL);
        kill(ps[i].pid, SIGKILL);
        if (mark) jobs[i].timed_out = 1;
    }
    for (int i = 0; i < n; i++) {
        reap(&jobs[i], &ps[i], 1);
        if (ps[i].in >= 0) close(ps[i].in);
        if (ps[i].out >= 0) close(ps[i].out);
        ps[i].in = ps[i].out = -1;
    }
}

int sshrun_all(sshrun_job *jobs, int n, double timeout, mural_error *e)
{
    if (n <= 0) return 0;
    proc *ps = mem_calloc((size_t)n, sizeof *ps);
    struct pollfd *pf = mem_calloc((size_t)n * 2, sizeof *pf);
    if (!ps || !pf) { mem_free(ps); mem_free(pf); return err_set(e, MURAL_ENOMEM, "out of memory"); }
    for (int i = 0; i < n; i++) {
        jobs[i].outlen = 0;
        jobs[i].out[0] = 0;
        jobs[i].status = -1;
        jobs[i].timed_out = 0;
        ps[i].in = ps[i].out = -1;
    }
    int rc = 0;
    for (int i = 0; i < n && !rc; i++)
        if (start(&jobs[i], &ps[i]) != 0)
            rc = err_set(e, MURAL_ESYS, "cannot start %s: %s", jobs[i].argv[0], strerror(errno));
    double end = clock_now() + timeout;
    while (!rc) {
        int k = 0, busy = 0;
        for (int i = 0; i < n; i++) {
            reap(&jobs[i], &ps[i], 0);
            if (ps[i].exited && ps[i].out >= 0) drain(&jobs[i], &ps[i]);
            busy += !ps[i].exited || ps[i].out >= 0;
            if (ps[i].in >= 0) { pf[k].fd = ps[i].in; pf[k].events = POLLOUT; pf[k++].revents = 0; }
            if (ps[i].out >= 0) { pf[k].fd = ps[i].out; pf[k].events = POLLIN; pf[k++].revents = 0; }
        }
        if (!busy) break;
        double left = end - clock_now();
        if (left <= 0) { kill_all(jobs, ps, n, 1); break; }
        /* a job that exited may leave its output pipe open (a daemon it started): poll briefly */
        int ms = left > 0.1 ? 100 : (int)(left * 1000) + 1;
        if (poll(pf, (nfds_t)k, ms) < 0 && errno != EINTR) {
            rc = err_set(e, MURAL_ESYS, "poll: %s", strerror(errno));
            break;
        }
        for (int i = 0; i < n; i++) {
            if (ps[i].in >= 0) feed(&jobs[i], &ps[i]);
            if (ps[i].out >= 0) drain(&jobs[i], &ps[i]);
        }
    }
    if (rc) kill_all(jobs, ps, n, 0);
    for (int i = 0; i < n; i++) {
        if (ps[i].in >= 0) close(ps[i].in);
        if (ps[i].out >= 0) close(ps[i].out);
    }
    mem_free(ps);
    mem_free(pf);
    return rc;
}
