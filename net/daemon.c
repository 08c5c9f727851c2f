/* The daemon's accept loop.  The parent only accepts, counts and reaps handlers; everything a
 * session does happens in its own forked handler, so a misbehaving session cannot disturb the
 * others and all of its state disappears with the handler process.  The loop wakes at least
 * every 200 ms to look at the signal flags (the handlers only set flags).
 *
 * Connections still authenticating are counted apart from sessions, so they can never take a
 * session's place: at most max_preauth of them (preauth_per_addr from one source address),
 * each for at most the handshake timeout in total.  A new connection over either limit evicts
 * the oldest unauthenticated one (of its own address, else of the address holding the most),
 * so idle connections cannot keep a real client out, and one address cannot push out the
 * handshakes of others.  A handler that authenticated asks for a session slot over its
 * socket pair and is refused ("too many sessions") if there is none; it closes its end when
 * the session's connection is done, which frees the slot. */
#include "net/daemon.h"
#include "net/daemon_int.h"

#include <errno.h>
#include <poll.h>
#include <signal.h>
#include <stdio.h>
#include <string.h>
#include <sys/socket.h>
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

enum { KID_PREAUTH, KID_SESSION, KID_GONE };   /* GONE: refused or evicted, not yet reaped */

typedef struct kid {
    pid_t pid;
    int state;
    int ctl;            /* the accept loop's end of the socket pair, -1 once done */
    double t0;          /* accepted at (monotonic) */
    char addr[64];      /* source address, without the port */
} kid;

typedef struct kids {
    kid *k;
    int n, cap;
} kids;

static void kid_forget_ctl(kid *k)
{
    if (k->ctl >= 0) close(k->ctl);
    k->ctl = -1;
}

static void reap(kids *ks)
{
    int st;
    pid_t p;
    while ((p = waitpid(-1, &st, WNOHANG)) > 0) {
        for (int i = 0; i < ks->n; i++)
            if (ks->k[i].pid == p) {
                kid_forget_ctl(&ks->k[i]);
                ks->k[i] = ks->k[--ks->n];
                break;
            }
        log_info("session handler %ld ended", (long)p);
    }
}

static int count(const kids *ks, int state, const char *addr)
{
    int n = 0;
    for (int i = 0; i < ks->n; i++)
        if (ks->k[i].state == state && (!addr || !strcmp(ks->k[i].addr, addr))) n++;
    return n;
}

static void evict(kid *k, const char *why)
{
    log_warn("dropping unauthenticated connection from %s after %.1f s (%s)", k->addr,
             clock_now() - k->t0, why);
    kill(k->pid, SIGKILL);
    k->state = KID_GONE;
    kid_forget_ctl(k);
}

/* The oldest unauthenticated connection, of addr if given. */
static kid *oldest(kids *ks, const char *addr)
{
    kid *o = NULL;
    for (int i = 0; i < ks->n; i++) {
        kid *k = &ks->k[i];
        if (k->state != KID_PREAUTH || (addr && strcmp(k->addr, addr))) continue;
        if (!o || k->t0 < o->t0) o = k;
    }
    return o;
}

/* Makes room for one more unauthenticated connection from addr. */
static void make_room(kids *ks, const char *addr, int max_pre, int max_addr)
{
    if (count(ks, KID_PREAUTH, addr) >= max_addr) evict(oldest(ks, addr), "too many from its address");
    if (count(ks, KID_PREAUTH, NULL) < max_pre) return;
    const char *most = NULL;
    int nmost = 0;
    for (int i = 0; i < ks->n; i++) {
        if (ks->k[i].state != KID_PREAUTH) continue;
        int c = count(ks, KID_PREAUTH, ks->k[i].addr);
        if (c > nmost) { nmost = c; most = ks->k[i].addr; }
    }
    kid *o = oldest(ks, most);
    if (o) evict(o, "too many unauthenticated connections");
}

/* Answers handlers asking for a session slot and drops handshakes past the deadline. */
static void tend(kids *ks, const struct pollfd *pf, int npf, int max, double deadline)
{
    double now = clock_now();
    for (int j = 0; j < npf; j++) {
        if (!pf[j].revents) continue;
        for (int i = 0; i < ks->n; i++) {
            kid *k = &ks->k[i];
            if (k->ctl != pf[j].fd) continue;
            char c = 0;
            ssize_t r = read(k->ctl, &c, 1);
            if (r < 0 && (errno == EINTR || errno == EAGAIN)) break;
            if (r == 1 && c == 'A' && k->state == KID_PREAUTH) {
                int ok = count(ks, KID_SESSION, NULL) < max;
                char a = ok ? 'Y' : 'N';
                ssize_t w = write(k->ctl, &a, 1);
                (void)w;
                k->state = ok ? KID_SESSION : KID_GONE;
                if (!ok) log_warn("refusing %s: %d sessions already", k->addr, max);
                if (!ok) kid_forget_ctl(k);
            } else {
                /* EOF: the handshake failed, or the session is over (its connection closed;
                 * the handler is exiting): the slot is free now, not when it is reaped */
                k->state = KID_GONE;
                kid_forget_ctl(k);
            }
            break;
        }
    }
    for (int i = 0; i < ks->n; i++)
        if (ks->k[i].state == KID_PREAUTH && now - ks->k[i].t0 > deadline)
            evict(&ks->k[i], "handshake deadline");
}

void daemon_refuse_busy(int fd)
{
    wire_buf b;
    wire_buf_init(&b);
    wire_put_str(&b, "too many sessions");
    if (!b.err) link_send(fd, FRAME_REFUSE, 0, 0, 0, b.data, b.len, 0.5, NULL);
    wire_buf_fini(&b);
    close(fd);
}

static void stop_all(kids *ks)
{
    for (int i = 0; i < ks->n; i++) kill(ks->k[i].pid, SIGTERM);
    double end = clock_now() + 5.0;
    while (ks->n > 0 && clock_now() < end) {
        reap(ks);
        if (ks->n) clock_sleep(0.02);
    }
    for (int i = 0; i < ks->n; i++) kill(ks->k[i].pid, SIGKILL);
    while (ks->n > 0) {
        int st;
        pid_t p = waitpid(-1, &st, 0);
        if (p < 0 && errno != EINTR) break;
        for (int i = 0; i < ks->n; i++)
            if (ks->k[i].pid == p) { kid_forget_ctl(&ks->k[i]); ks->k[i] = ks->k[--ks->n]; break; }
    }
    for (int i = 0; i < ks->n; i++) kid_forget_ctl(&ks->k[i]);
}

int daemon_run(const daemon_cfg *cfg, int lfd, mural_error *e)
{
    int max = cfg->max_sessions > 0 ? cfg->max_sessions : DAEMON_MAX_SESSIONS;
    int max_pre = cfg->max_preauth > 0 ? cfg->max_preauth : DAEMON_MAX_PREAUTH;
    int max_addr = cfg->preauth_per_addr > 0 ? cfg->preauth_per_addr : DAEMON_PREAUTH_ADDR;
    double deadline = cfg->handshake_timeout > 0 ? cfg->handshake_timeout : 5.0;
    if (max_addr > max_pre) max_addr = max_pre;
    kids ks = { NULL, 0, 0 };
    /* every kid can be a session, authenticating, or gone but not yet reaped (twice the
     * authenticating limit: each eviction makes room for one more) */
    ks.cap = max + 3 * max_pre;
    ks.k = mem_calloc((size_t)ks.cap, sizeof *ks.k);
    struct pollfd *pf = mem_calloc((size_t)ks.cap + 1, sizeof *pf);
    int rc = 0;
    if (!ks.k || !pf) { mem_free(ks.k); mem_free(pf); return err_set(e, MURAL_ENOMEM, "daemon: out of memory"); }
    sock_set_nonblock(lfd, 1);
    while (!*cfg->stop) {
        if (*cfg->child) {
            *cfg->child = 0;
            reap(&ks);
        }
        int npf = 0;
        pf[npf++] = (struct pollfd){ lfd, POLLIN, 0 };
        for (int i = 0; i < ks.n; i++)
            if (ks.k[i].ctl >= 0) pf[npf++] = (struct pollfd){ ks.k[i].ctl, POLLIN, 0 };
        int n = poll(pf, (nfds_t)npf, npf > 1 ? 50 : 200);
        if (n < 0 && errno != EINTR) { rc = err_set(e, MURAL_ESYS, "poll: %s", strerror(errno)); break; }
        tend(&ks, pf + 1, n > 0 ? npf - 1 : 0, max, deadline);
        if (n <= 0 || !pf[0].revents) continue;
        int fd;
        char peer[64] = "";
        int arc = sock_accept(lfd, &fd, peer, sizeof peer, e);
        if (arc == MURAL_EAGAIN) continue;
        if (arc) { log_warn("accept: %s", err_text(e, arc)); clock_sleep(0.05); continue; }
        reap(&ks);
        if (count(&ks, KID_SESSION, NULL) >= max) {
            log_warn("refusing %s: %d sessions already", peer, max);
            daemon_refuse_busy(fd);
            continue;
        }
        char addr[64];
        snprintf(addr, sizeof addr, "%s", peer);
        char *colon = strrchr(addr, ':');
        if (colon) *colon = 0;
        make_room(&ks, addr, max_pre, max_addr);
        if (ks.n >= ks.cap) {   /* evicted handlers not reaped yet: wait for them */
            for (int w = 0; w < 50 && ks.n >= ks.cap; w++) { clock_sleep(0.002); reap(&ks); }
            if (ks.n >= ks.cap) { log_warn("refusing %s: handlers not gone yet", peer); close(fd); continue; }
        }
        int sp[2];
        if (socketpair(AF_UNIX, SOCK_STREAM, 0, sp) < 0) {
            log_warn("socketpair: %s", strerror(errno));
            close(fd);
            continue;
        }
        sock_set_cloexec(sp[0]);
        sock_set_cloexec(sp[1]);
        pid_t pid = fork();
        if (pid < 0) {
            log_warn("fork: %s", strerror(errno));
            close(fd); close(sp[0]); close(sp[1]);
            continue;
        }
        if (pid == 0) {
            daemon_parent_pid = getppid();
            close(lfd);
            close(sp[0]);
            for (int i = 0; i < ks.n; i++) kid_forget_ctl(&ks.k[i]);
            mem_free(ks.k);
            mem_free(pf);
            *cfg->child = 0;
            log_info("session from %s", peer);
            dsess_run(cfg, fd, sp[1]);
            return DAEMON_HANDLER_DONE;
        }
        close(fd);
        close(sp[1]);
        kid *k = &ks.k[ks.n++];
        k->pid = pid;
        k->state = KID_PREAUTH;
        k->ctl = sp[0];
        k->t0 = clock_now();
        snprintf(k->addr, sizeof k->addr, "%s", addr);
    }
    stop_all(&ks);
    mem_free(ks.k);
    mem_free(pf);
    return rc;
}
