/* The daemon's tasks: spawning from the program directory, output forwarding, exit reports,
 * process groups.
 *
 * Process groups: the first task of a session leads a new group and later tasks join it, so
 * one kill(-pgid) reaches every task and everything they started.  A group can only be joined
 * while it has a member, so when every task of the current group has been reaped the next
 * spawn starts a new group; all groups ever used are remembered and all are killed when the
 * session ends.  Exec failures come back through a close-on-exec pipe (nothing read means exec
 * succeeded). */
#include "net/daemon_int.h"

#include <errno.h>
#include <fcntl.h>
#include <signal.h>
#include <stdio.h>
#include <string.h>
#include <sys/wait.h>
#include <unistd.h>

#include "core/log.h"
#include "core/mem.h"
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
    char **env = mem_calloc((size_t)(n + nextra + 2), sizeof *env);
    static char tidvar[32];
    if (!env) return NULL;
    int k = 0;
    for (int i = 0; i < n; i++)
        if (strncmp(environ[i], "MURAL_", 6) != 0) env[k++] = environ[i];
    for (int i = 0; i < nextra; i++) env[k++] = extra[i];
    snprintf(tidvar, sizeof tidvar, "MURAL_TID=%lu", (unsigned long)tid);
    env[k++] = tidvar;
    env[k] = NULL;
    return env;
}

/* Forks and execs one task; returns its pid or a negative code. */
static long start(dsess *s, const char *path, char **argv, char **env, uint32_t tid)
{
    if (s->ntasks == s->cap) {
        int cap = s->cap ? s->cap * 2 : 16;
        dtask *nt = mem_realloc(s->tasks, (size_t)cap * sizeof *nt);
        if (!nt) return MURAL_ENOMEM;
        s->tasks = nt;
        s->cap = cap;
    }
    int out[2], err[2], ex[2];
    if (pipe(out) < 0) return MURAL_ESYS;
    if (pipe(err) < 0) { close(out[0]); close(out[1]); return MURAL_ESYS; }
    if (pipe(ex) < 0) { close(out[0]); close(out[1]); close(err[0]); close(err[1]); return MURAL_ESYS; }
    sock_set_cloexec(out[0]); sock_set_cloexec(err[0]); sock_set_cloexec(ex[0]); sock_set_cloexec(ex[1]);
    pid_t pg = s->group_live > 0 ? s->pgids[s->npgid - 1] : 0;
    if (pg == 0 && s->npgid == DSESS_MAX_PGIDS) return MURAL_ELIMIT;
    pid_t pid = fork();
    if (pid == 0) {
        /* The child: never returns into the daemon's code. */
        setpgid(0, pg);
        signal(SIGPIPE, SIG_DFL);
        int nul = open("/dev/null", O_RDONLY);
        if (nul >= 0) { dup2(nul, 0); close(nul); }
        dup2(out[1], 1);
        dup2(err[1], 2);
        close(out[1]); close(err[1]); close(ex[0]);
        execve(path, argv, env);
        int er = errno;
        ssize_t w = write(ex[1], &er, sizeof er);
        (void)w;
        _exit(127);
    }
    close(out[1]); close(err[1]); close(ex[1]);
    if (pid < 0) {
        close(out[0]); close(err[0]); close(ex[0]);
        return MURAL_ESYS;
    }
    setpgid(pid, pg ? pg : pid);   /* both sides set it, so no race with a quick kill */
    int er = 0;
    ssize_t r;
    do r = read(ex[0], &er, sizeof er); while (r < 0 && errno == EINTR);
    close(ex[0]);
    dtask *t = &s->tasks[s->ntasks++];
    memset(t, 0, sizeof *t);
    t->tid = tid;
    t->pid = pid;
    t->pgid = pg ? pg : pid;
    t->fd[0] = out[0];
    t->fd[1] = err[0];
    sock_set_nonblock(out[0], 1);
    sock_set_nonblock(err[0], 1);
    if (!pg) s->pgids[s->npgid++] = pid;
    s->group_live++;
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
    char prog[256], *argv[DAEMON_MAX_ARGS + 2] = { 0 }, *envx[32] = { 0 };
    uint32_t argc = 0, ntid = 0, nenv = 0, tids[DAEMON_MAX_TASKS];
    int rc = wire_get_str(&r, prog, sizeof prog, NULL);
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
        if (!rc && (strncmp(tmp, "MURAL_", 6) != 0 || !strchr(tmp, '='))) rc = MURAL_EFORMAT;
        if (!rc && !(envx[i] = mem_strdup(tmp))) rc = MURAL_ENOMEM;
    }
    if (!rc && !daemon_program_ok(prog)) rc = MURAL_EINVAL;
    char path[4096];
    if (!rc && snprintf(path, sizeof path, "%s/%s", s->cfg->programs, prog) >= (int)sizeof path)
        rc = MURAL_ERANGE;
    if (!rc && access(path, X_OK) != 0) rc = MURAL_ENOENT;
    int maxt = s->cfg->max_tasks > 0 ? s->cfg->max_tasks : DAEMON_MAX_TASKS;
    if (!rc && s->spawned + (int)ntid > maxt) rc = MURAL_ELIMIT;
    if (rc) log_warn("spawn of '%s' refused: %s", prog, err_str(rc));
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
    if (s->npgid && t->pgid == s->pgids[s->npgid - 1]) s->group_live--;
}

void dtask_reap(dsess *s, int block)
{
    for (;;) {
        int st;
        pid_t p = waitpid(-1, &st, block ? 0 : WNOHANG);
        if (p < 0 && errno == EINTR) continue;
        if (p <= 0) return;
        for (int i = 0; i < s->ntasks; i++)
            if (s->tasks[i].pid == p && !s->tasks[i].reaped) { report(s, &s->tasks[i], st); break; }
    }
}

void dtask_kill_all(dsess *s)
{
    for (int i = 0; i < s->npgid; i++) kill(-s->pgids[i], SIGKILL);
    for (int i = 0; i < s->ntasks; i++)
        if (!s->tasks[i].reaped) kill(s->tasks[i].pid, SIGKILL);
    while (s->live > 0) {
        int before = s->live;
        dtask_reap(s, 1);
        if (s->live == before) break;   /* no children left (ECHILD) */
    }
    for (int i = 0; i < s->ntasks; i++)
        for (int k = 0; k < 2; k++) close_stream(s, &s->tasks[i], k);
}
