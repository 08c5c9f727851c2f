/* The daemon's accept loop.  The parent only accepts, counts and reaps handlers; everything a
 * session does happens in its own forked handler, so a misbehaving session cannot disturb the
 * others and all of its state disappears with the handler process.  The loop wakes at least
 * every 200 ms to look at the signal flags (the handlers only set flags). */
#include "net/daemon.h"

#include <errno.h>
#include <poll.h>
#include <string.h>
#include <sys/wait.h>
#include <unistd.h>

#include "core/clock.h"
#include "core/log.h"
#include "core/mem.h"
#include "net/frame.h"
#include "net/link.h"
#include "net/sock.h"
#include "net/wire.h"

pid_t daemon_parent_pid;

int daemon_program_ok(const char *name)
{
    size_t n = name ? strlen(name) : 0;
    if (n == 0 || n > 255 || name[0] == '.' || strchr(name, '/')) return 0;
    return 1;
}

static void reap(pid_t *kids, int *nkids)
{
    int st;
    pid_t p;
    while ((p = waitpid(-1, &st, WNOHANG)) > 0) {
        for (int i = 0; i < *nkids; i++)
            if (kids[i] == p) { kids[i] = kids[--*nkids]; break; }
        log_info("session handler %ld ended", (long)p);
    }
}

static void refuse_busy(int fd)
{
    wire_buf b;
    wire_buf_init(&b);
    wire_put_str(&b, "too many sessions");
    if (!b.err) link_send(fd, FRAME_REFUSE, 0, 0, 0, b.data, b.len, 0.5, NULL);
    wire_buf_fini(&b);
    close(fd);
}

static void stop_all(pid_t *kids, int *nkids)
{
    for (int i = 0; i < *nkids; i++) kill(kids[i], SIGTERM);
    double end = clock_now() + 5.0;
    while (*nkids > 0 && clock_now() < end) {
        reap(kids, nkids);
        if (*nkids) clock_sleep(0.02);
    }
    for (int i = 0; i < *nkids; i++) kill(kids[i], SIGKILL);
    while (*nkids > 0) {
        int st;
        pid_t p = waitpid(-1, &st, 0);
        if (p < 0 && errno != EINTR) break;
        for (int i = 0; i < *nkids; i++)
            if (kids[i] == p) { kids[i] = kids[--*nkids]; break; }
    }
}

int daemon_run(const daemon_cfg *cfg, int lfd, mural_error *e)
{
    int max = cfg->max_sessions > 0 ? cfg->max_sessions : DAEMON_MAX_SESSIONS;
    pid_t *kids = mem_calloc((size_t)max, sizeof *kids);
    int nkids = 0, rc = 0;
    if (!kids) return err_set(e, MURAL_ENOMEM, "daemon: out of memory");
    sock_set_nonblock(lfd, 1);
    while (!*cfg->stop) {
        if (*cfg->child) {
            *cfg->child = 0;
            reap(kids, &nkids);
        }
        struct pollfd p = { lfd, POLLIN, 0 };
        int n = poll(&p, 1, 200);
        if (n < 0 && errno != EINTR) { rc = err_set(e, MURAL_ESYS, "poll: %s", strerror(errno)); break; }
        if (n <= 0) continue;
        int fd;
        char peer[64] = "";
        int arc = sock_accept(lfd, &fd, peer, sizeof peer, e);
        if (arc == MURAL_EAGAIN) continue;
        if (arc) { log_warn("accept: %s", err_text(e, arc)); clock_sleep(0.05); continue; }
        reap(kids, &nkids);
        if (nkids >= max) {
            log_warn("refusing %s: %d sessions already", peer, nkids);
            refuse_busy(fd);
            continue;
        }
        pid_t pid = fork();
        if (pid < 0) {
            log_warn("fork: %s", strerror(errno));
            close(fd);
            continue;
        }
        if (pid == 0) {
            daemon_parent_pid = getppid();
            close(lfd);
            mem_free(kids);
            *cfg->child = 0;
            log_info("session from %s", peer);
            daemon_session(cfg, fd);
            return DAEMON_HANDLER_DONE;
        }
        close(fd);
        kids[nkids++] = pid;
    }
    stop_all(kids, &nkids);
    mem_free(kids);
    return rc;
}
