/* The daemon's tasks: spawning from the program directory, output forwarding, exit reports,
 * the session's process group.
 *
 * Process group: before the first task, the handler forks an anchor, a process that only
 * leads a new group and waits; every task joins that group, so one kill(-pgid) reaches every
 * task and everything they started.  While the anchor is not reaped its pid, and so the
 * group's id, cannot be reused by the system, so the final kill can never hit an unrelated
 * process group (tasks leading their own groups could: once the leader and its members are
 * gone the number is free).  The anchor exits when the handler's end of its pipe closes (the
 * handler died without killing the group); if it dies otherwise, the group is forgotten and
 * the next spawn makes a new one.  Exec failures come back through a close-on-exec pipe
 * (nothing read means exec succeeded).  A task starts with exactly descriptors 0 (/dev/null),
 * 1 and 2 (pipes to the handler) and those child_keep() names; everything the daemon had
 * open, inherited ones included, is closed in the child before exec.
 *
 * Keys: a task's keys (the session's peer key and its own, net/auth.h) are derived here from
 * the cluster secret and the SPAWN's session nonce and handed to the task through a pipe it
 * inherits as descriptor 3 (MURAL_KEYFD=3), never through argv or the environment. */
#include "net/daemon_int.h"

#include <dirent.h>
#include <errno.h>
#include <fcntl.h>
#include <signal.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/wait.h>
#include <unistd.h>

#include "core/log.h"
#include "core/mem.h"
#include "net/auth.h"
#include "net/sock.h"

extern char **environ;

static dtask *find(dsess *s, uint32_t tid)
{
    for (int i = 0; i < s->ntasks; i++)
        if (s->tasks[i].tid == tid && !s->tasks[i].reaped) return &s->tasks[i];
    return NULL;
}

static void emit(dsess *s, dtask *t, int k)
{
    wire_buf b;
    wire_buf_init(&b);
    wire_put_u32(&b, t->tid);
    wire_put_u8(&b, (uint8_t)(k + 1));
    wire_put_bytes(&b, t->line[k], t->nline[k]);
    if (!b.err) dsess_queue(s, FRAME_OUTPUT, 0, t->tid, b.data, b.len);
    wire_buf_fini(&b);
    t->nline[k] = 0;
}

static void close_stream(dsess *s, dtask *t, int k)
{
    if (t->fd[k] < 0) return;
    if (t->nline[k]) emit(s, t, k);
    ev_del_file(s->ev, t->fd[k], EV_READABLE);
    close(t->fd[k]);
    t->fd[k] = -1;
}

/* Reads what the pipe holds now, forwarding complete lines (and full buffers). */
static void drain(dsess *s, dtask *t, int k)
{
    char buf[4096];
    while (t->fd[k] >= 0) {
        ssize_t r = read(t->fd[k], buf, sizeof buf);
        if (r < 0 && errno == EINTR) continue;
        if (r < 0) { if (errno != EAGAIN && errno != EWOULDBLOCK) close_stream(s, t, k); return; }
        if (r == 0) { close_stream(s, t, k); return; }
        for (ssize_t i = 0; i < r; i++) {
            if (buf[i] == '\n') { emit(s, t, k); continue; }
            t->line[k][t->nline[k]++] = buf[i];
            if (t->nline[k] == DAEMON_LINE) emit(s, t, k);
        }
    }
}

static void on_pipe(ev_loop *l, int fd, void *ud, int mask)
{
    (void)l; (void)mask;
    dsess *s = ud;
    for (int i = 0; i < s->ntasks; i++)
        for (int k = 0; k < 2; k++)
            if (s->tasks[i].fd[k] == fd) { drain(s, &s->tasks[i], k); return; }
}

void dtask_watch(dsess *s, int on)
{
    for (int i = 0; i < s->ntasks; i++)
        for (int k = 0; k < 2; k++) {
            int fd = s->tasks[i].fd[k];
            if (fd < 0) continue;
            if (on) ev_add_file(s->ev, fd, EV_READABLE, on_pipe, s);
            else ev_del_file(s->ev, fd, EV_READABLE);
        }
}

static char **make_env(char **extra, int nextra, uint32_t tid)
{
    int n = 0;
    while (environ[n]) n++;
    char **env = mem_calloc((size_t)(n + nextra + 3), sizeof *env);
    static char tidvar[32];
    if (!env) return NULL;
    int k = 0;
    for (int i = 0; i < n; i++)
        if (strncmp(environ[i], "MURAL_", 6) != 0) env[k++] = environ[i];
    for (int i = 0; i < nextra; i++) env[k++] = extra[i];
    snprintf(tidvar, sizeof tidvar, "MURAL_TID=%lu", (unsigned long)tid);
    env[k++] = tidvar;
    env[k++] = (char *)"MURAL_KEYFD=3";   /* child_keep's first descriptor */
    env[k] = NULL;
    return env;
}

void dtask_close_from(int lowfd)
{
    /* /proc/self/fd lists what is open (the handler is single-threaded, so readdir after fork
     * is safe); without /proc, every number up to the limit (capped: it may be huge). */
    DIR *d = opendir("/proc/self/fd");
    if (d) {
        int self = dirfd(d), fds[256], n;
        do {   /* in rounds: closing while reading the directory may skip entries */
            n = 0;
            rewinddir(d);
            struct dirent *de;
            while ((de = readdir(d)) && n < 256) {
                char *end;
                long fd = strtol(de->d_name, &end, 10);
                if (*end || end == de->d_name || fd < lowfd || fd == self) continue;
                fds[n++] = (int)fd;
            }
            for (int i = 0; i < n; i++) close(fds[i]);
        } while (n > 0);
        closedir(d);
        return;
    }
    long max = sysconf(_SC_OPEN_MAX);
    if (max < 0 || max > 65536) max = 65536;
    for (long fd = lowfd; fd < max; fd++) close((int)fd);
}

/* Descriptors the task keeps besides 0, 1, 2: they become 3, 4, ... in the task, in this
 * order (at most DTASK_KEEP_MAX); start() closes them in the handler after the fork.  One: a
 * close-on-exec pipe holding task tid's two keys (peer, own), from the root of the SPAWN
 * being served.  Returns how many, or a negative code. */
static int child_keep(dsess *s, uint32_t tid, int *keep)
{
    int kp[2];
    uint8_t keys[2 * SEAL_KEY];
    if (pipe(kp) < 0) return MURAL_ESYS;
    sock_set_cloexec(kp[0]);
    sock_set_cloexec(kp[1]);
    auth_task_keys(s->root, tid, keys, keys + SEAL_KEY);
    ssize_t w = write(kp[1], keys, sizeof keys);   /* fits in any pipe buffer */
    memset(keys, 0, sizeof keys);
    close(kp[1]);
    if (w != (ssize_t)sizeof keys) { close(kp[0]); return MURAL_ESYS; }
    keep[0] = kp[0];
    return 1;
}

/* The group's anchor: leads the session's process group until it is killed or the handler
 * goes away.  0 or a negative code. */
static int anchor_start(dsess *s)
{
    int p[2];
    if (pipe(p) < 0) return MURAL_ESYS;
    sock_set_cloexec(p[0]);
    sock_set_cloexec(p[1]);
    pid_t pid = fork();
    if (pid < 0) { close(p[0]); close(p[1]); return MURAL_ESYS; }
    if (pid == 0) {
        setpgid(0, 0);
        if (p[0] != 3) { dup2(p[0], 3); }
        dtask_close_from(4);
        int nul = open("/dev/null", O_RDWR);
        if (nul >= 0) { dup2(nul, 0); dup2(nul, 1); dup2(nul, 2); if (nul > 3) close(nul); }
        char c;
        while (read(3, &c, 1) < 0 && errno == EINTR) {}
        _exit(0);
    }
    close(p[0]);
    setpgid(pid, pid);   /* both sides, so a task can join at once */
    s->anchor = pid;
    s->anchor_fd = p[1];
    log_debug("session process group %ld", (long)pid);
    return 0;
}

static void close_keep(const int *keep, int n)
{
    for (int i = 0; i < n; i++) close(keep[i]);
}

/* Forks and execs one task; returns its pid or a negative code. */
static long start(dsess *s, const char *path, char **argv, char **env, uint32_t tid)
{
    dtask *t = NULL;
    for (int i = 0; i < s->ntasks && !t; i++)   /* reuse the slot of a finished task */
        if (s->tasks[i].reaped && s->tasks[i].fd[0] < 0 && s->tasks[i].fd[1] < 0) t = &s->tasks[i];
    if (!t && s->ntasks == s->cap) {
        int cap = s->cap ? s->cap * 2 : 16;
        dtask *nt = mem_realloc(s->tasks, (size_t)cap * sizeof *nt);
        if (!nt) return MURAL_ENOMEM;
        s->tasks = nt;
        s->cap = cap;
    }
    if (!s->anchor && anchor_start(s) != 0) return MURAL_ESYS;
    pid_t pg = s->anchor;
    int keep[DTASK_KEEP_MAX];
    int nkeep = child_keep(s, tid, keep);
    if (nkeep < 0 || nkeep > DTASK_KEEP_MAX) return nkeep < 0 ? nkeep : MURAL_EINVAL;
    int out[2], err[2], ex[2];
    if (pipe(out) < 0) { close_keep(keep, nkeep); return MURAL_ESYS; }
    if (pipe(err) < 0) { close(out[0]); close(out[1]); close_keep(keep, nkeep); return MURAL_ESYS; }
    if (pipe(ex) < 0) {
        close(out[0]); close(out[1]); close(err[0]); close(err[1]); close_keep(keep, nkeep);
        return MURAL_ESYS;
    }
    sock_set_cloexec(out[0]); sock_set_cloexec(err[0]); sock_set_cloexec(ex[0]); sock_set_cloexec(ex[1]);
    pid_t pid = fork();
    if (pid == 0) {
        /* The child: never returns into the daemon's code.  First every descriptor it keeps
         * goes above the numbers it will have (3 + nkeep is the exec-failure pipe), then into
         * place, then everything else is closed. */
        int src[DTASK_KEEP_MAX + 3], hi[DTASK_KEEP_MAX + 3], n = 0, low = 3 + nkeep + 1;
        src[n++] = out[1]; src[n++] = err[1]; src[n++] = ex[1];
        for (int i = 0; i < nkeep; i++) src[n++] = keep[i];
        for (int i = 0; i < n; i++)
            if ((hi[i] = fcntl(src[i], F_DUPFD, low)) < 0) _exit(126);
        setpgid(0, pg);
        signal(SIGPIPE, SIG_DFL);
        int nul = open("/dev/null", O_RDONLY);
        if (nul < 0 || dup2(nul, 0) < 0) _exit(126);
        if (dup2(hi[0], 1) < 0 || dup2(hi[1], 2) < 0 || dup2(hi[2], 3 + nkeep) < 0) _exit(126);
        for (int i = 0; i < nkeep; i++) if (dup2(hi[3 + i], 3 + i) < 0) _exit(126);
        fcntl(3 + nkeep, F_SETFD, FD_CLOEXEC);
        dtask_close_from(low);
        execve(path, argv, env);
        int er = errno;
        ssize_t w = write(3 + nkeep, &er, sizeof er);
        (void)w;
        _exit(127);
    }
    close(out[1]); close(err[1]); close(ex[1]);
    close_keep(keep, nkeep);
    if (pid < 0) {
        close(out[0]); close(err[0]); close(ex[0]);
        return MURAL_ESYS;
    }
    setpgid(pid, pg);   /* both sides set it, so no race with a quick kill */
    int er = 0;
    ssize_t r;
    do r = read(ex[0], &er, sizeof er); while (r < 0 && errno == EINTR);
    close(ex[0]);
    if (!t) t = &s->tasks[s->ntasks++];
    memset(t, 0, sizeof *t);
    t->tid = tid;
    t->pid = pid;
    t->fd[0] = out[0];
    t->fd[1] = err[0];
    sock_set_nonblock(out[0], 1);
    sock_set_nonblock(err[0], 1);
    s->live++;
    s->spawned++;
    if (!s->paused) {
        ev_add_file(s->ev, out[0], EV_READABLE, on_pipe, s);
        ev_add_file(s->ev, err[0], EV_READABLE, on_pipe, s);
    }
    if (r > 0) {
        log_warn("exec %s: %s", path, strerror(er));
        return MURAL_ENOENT;   /* the child exits 127; its EXIT report follows on reaping */
    }
    return pid;
}

void dtask_spawn(dsess *s, int32_t tag, const uint8_t *p, size_t n)
{
    wire_reader r;
    wire_reader_init(&r, p, n);
    char prog[256] = "", *argv[DAEMON_MAX_ARGS + 2] = { 0 }, *envx[32] = { 0 };
    uint32_t argc = 0, ntid = 0, nenv = 0, tids[DAEMON_MAX_TASKS];
    int rc = wire_get_str(&r, prog, sizeof prog, NULL);
    if (rc) prog[0] = 0;   /* nothing of a name that did not parse is logged */
    if (!rc) rc = wire_get_u32(&r, &argc, NULL);
    if (!rc && argc > DAEMON_MAX_ARGS) rc = MURAL_ELIMIT;
    for (uint32_t i = 0; !rc && i < argc; i++) {
        const void *a; size_t len;
        rc = wire_get_bytes_ref(&r, &a, &len, NULL);
        if (!rc && !(argv[i + 1] = mem_alloc(len + 1))) rc = MURAL_ENOMEM;
        if (!rc) { memcpy(argv[i + 1], a, len); argv[i + 1][len] = 0; }
        if (!rc && memchr(a, 0, len)) rc = MURAL_EFORMAT;
    }
    if (!rc) rc = wire_get_u32(&r, &ntid, NULL);
    if (!rc && ntid > DAEMON_MAX_TASKS) rc = MURAL_ELIMIT;
    for (uint32_t i = 0; !rc && i < ntid; i++) rc = wire_get_u32(&r, &tids[i], NULL);
    if (!rc) rc = wire_get_u32(&r, &nenv, NULL);
    if (!rc && nenv > 32) rc = MURAL_ELIMIT;
    for (uint32_t i = 0; !rc && i < nenv; i++) {
        char tmp[1024];
        rc = wire_get_str(&r, tmp, sizeof tmp, NULL);
        if (!rc && (strncmp(tmp, "MURAL_", 6) != 0 || !strchr(tmp, '=') ||
                    !strncmp(tmp, "MURAL_KEY", 9) || !strncmp(tmp, "MURAL_TID=", 10)))
            rc = MURAL_EFORMAT;   /* keys never come by the environment; tids are ours */
        if (!rc && !(envx[i] = mem_strdup(tmp))) rc = MURAL_ENOMEM;
    }
    uint8_t nonce[AUTH_SESSION_NONCE];
    if (!rc) rc = wire_get_raw(&r, nonce, sizeof nonce, NULL);
    if (!rc) auth_session_root(s->cfg->secret, s->cfg->secret_len, nonce, s->root);
    int parsed = rc == 0;
    char path[4096];
    mural_error e = { 0 };
    if (!rc) rc = daemon_prog_resolve(s->cfg->programs, prog, path, sizeof path, &e);
    int maxt = s->cfg->max_tasks > 0 ? s->cfg->max_tasks : DAEMON_MAX_TASKS;
    if (!rc && s->spawned + (int)ntid > maxt) rc = err_set(&e, MURAL_ELIMIT, "%d tasks already", s->spawned);
    if (rc && !parsed) log_warn("malformed spawn request (%zu bytes) refused: %s", n, err_str(rc));
    else if (rc) log_warn("spawn of '%s' refused: %s", prog, err_text(&e, rc));
    wire_buf b;
    wire_buf_init(&b);
    wire_put_u32(&b, ntid);
    argv[0] = prog;
    for (uint32_t i = 0; i < ntid; i++) {
        long res = rc;
        if (!rc) {
            char **env = make_env(envx, (int)nenv, tids[i]);
            res = env ? start(s, path, argv, env, tids[i]) : MURAL_ENOMEM;
            mem_free(env);
            if (res > 0) log_info("started %s as t%lx, pid %ld", prog, (unsigned long)tids[i], res);
        }
        wire_put_u32(&b, tids[i]);
        wire_put_i32(&b, (int32_t)res);
    }
    if (!b.err) dsess_queue(s, FRAME_SPAWNED, tag, 0, b.data, b.len);
    wire_buf_fini(&b);
    for (int i = 1; i <= DAEMON_MAX_ARGS; i++) mem_free(argv[i]);
    for (int i = 0; i < 32; i++) mem_free(envx[i]);
    memset(s->root, 0, sizeof s->root);   /* held only while this SPAWN is served */
}

void dtask_kill(dsess *s, const uint8_t *p, size_t n)
{
    wire_reader r;
    wire_reader_init(&r, p, n);
    uint32_t tid;
    int32_t sig;
    if (wire_get_u32(&r, &tid, NULL) || wire_get_i32(&r, &sig, NULL)) return;
    dtask *t = find(s, tid);
    if (t && sig > 0 && sig < 65) kill(t->pid, sig);
}

static void report(dsess *s, dtask *t, int st)
{
    for (int k = 0; k < 2; k++) { drain(s, t, k); close_stream(s, t, k); }
    int kind = WIFSIGNALED(st) ? 1 : 0, code = WIFSIGNALED(st) ? WTERMSIG(st) : WEXITSTATUS(st);
    wire_buf b;
    wire_buf_init(&b);
    wire_put_u32(&b, t->tid);
    wire_put_i32(&b, kind);
    wire_put_i32(&b, code);
    if (!b.err) dsess_queue(s, FRAME_EXIT, 0, t->tid, b.data, b.len);
    wire_buf_fini(&b);
    log_info("t%lx (pid %ld) %s %d", (unsigned long)t->tid, (long)t->pid,
             kind ? "killed by signal" : "exited with", code);
    t->reaped = 1;
    s->live--;
}

void dtask_reap(dsess *s, int block)
{
    for (;;) {
        int st;
        pid_t p = waitpid(-1, &st, block ? 0 : WNOHANG);
        if (p < 0 && errno == EINTR) continue;
        if (p <= 0) return;
        if (p == s->anchor) {   /* the group's id is no longer reserved: forget the group */
            log_debug("process group %ld ended", (long)p);
            s->anchor = 0;
            close(s->anchor_fd);
            s->anchor_fd = -1;
            continue;
        }
        for (int i = 0; i < s->ntasks; i++)
            if (s->tasks[i].pid == p && !s->tasks[i].reaped) { report(s, &s->tasks[i], st); break; }
    }
}

void dtask_kill_all(dsess *s)
{
    /* the anchor is unreaped here, so the group is still ours */
    if (s->anchor) kill(-s->anchor, SIGKILL);
    for (int i = 0; i < s->ntasks; i++)
        if (!s->tasks[i].reaped) kill(s->tasks[i].pid, SIGKILL);
    while (s->live > 0 || s->anchor) {
        int before = s->live;
        pid_t anchor = s->anchor;
        dtask_reap(s, 1);
        if (s->live == before && s->anchor == anchor) break;   /* no children left (ECHILD) */
    }
    for (int i = 0; i < s->ntasks; i++)
        for (int k = 0; k < 2; k++) close_stream(s, &s->tasks[i], k);
    if (s->anchor_fd >= 0) close(s->anchor_fd);
    s->anchor_fd = -1;
}
