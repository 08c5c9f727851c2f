/* One session, inside its forked handler: the handshake (blocking, bounded by the handshake
 * timeout), then an event loop over the launcher's socket and the tasks' output pipes.
 * Frames from the launcher are parsed incrementally and validated before their payload is
 * read, and each must carry the MAC of its place in the session's sequence (net/seal.h), as
 * every frame sent back does; anything malformed or forged ends the session (TCP has no way
 * to resynchronise).  Output to the
 * launcher is queued and flushed when the socket is writable, so a slow launcher never blocks
 * the handler; above DSESS_OUT_HIGH the task pipes stop being read and the tasks block. */
#include "net/daemon_int.h"

#include <errno.h>
#include <poll.h>
#include <signal.h>
#include <sys/socket.h>
#include <string.h>
#include <unistd.h>

#include "core/clock.h"
#include "core/log.h"
#include "core/mem.h"
#include "net/auth.h"
#include "net/link.h"
#include "net/sock.h"

int dsess_queue(dsess *s, int type, int32_t tag, uint32_t src, const void *p, size_t n)
{
    if (s->ending && type != FRAME_EXIT && type != FRAME_OUTPUT) return 0;
    frame_hdr h;
    uint8_t b[FRAME_HDR];
    if (n > frame_max_len(type)) return MURAL_ERANGE;
    frame_make(&h, type, tag, src, 0, (uint32_t)n);
    h.flags = seal_flags(type, n);
    frame_encode(&h, b);
    uint8_t mac[SEAL_MAC];
    seal_mac(&s->sl.tx, b, p, n, NULL, 0, mac);
    wire_put_raw(&s->out, b, FRAME_HDR);
    wire_put_raw(&s->out, p, n);
    return wire_put_raw(&s->out, mac, SEAL_MAC);
}

static void flush(dsess *s)
{
    while (s->out_off < s->out.len) {
        ssize_t w = send(s->fd, s->out.data + s->out_off, s->out.len - s->out_off,
                         MSG_NOSIGNAL | MSG_DONTWAIT);
        if (w > 0) { s->out_off += (size_t)w; continue; }
        if (w < 0 && errno == EINTR) continue;
        if (w < 0 && (errno == EAGAIN || errno == EWOULDBLOCK)) break;
        if (!s->ending) s->ending = MURAL_ECLOSED;
        s->out_off = s->out.len;
    }
    if (s->out_off == s->out.len) {
        wire_buf_reset(&s->out);
        s->out_off = 0;
    }
    size_t backlog = s->out.len - s->out_off;
    if (!s->paused && backlog > DSESS_OUT_HIGH) { s->paused = 1; dtask_watch(s, 0); }
    else if (s->paused && backlog < DSESS_OUT_HIGH / 4) { s->paused = 0; dtask_watch(s, 1); }
}

static void dispatch(dsess *s)
{
    switch (s->h.type) {
    case FRAME_SPAWN: dtask_spawn(s, s->h.tag, s->pay, s->h.len); break;
    case FRAME_KILL:  dtask_kill(s, s->pay, s->h.len); break;
    case FRAME_BYE:   s->ending = MURAL_ECLOSED; break;
    case FRAME_HALT:
        /* an authenticated launcher asks the whole daemon to stop (mural halt): signal the
         * daemon process that forked us, and only if it is still our parent */
        log_info("session: halt requested, stopping the daemon");
        if (daemon_parent_pid > 1 && getppid() == daemon_parent_pid) kill(daemon_parent_pid, SIGTERM);
        s->ending = MURAL_ECLOSED;
        break;
    default:
        log_warn("session: unexpected %s frame, ending session", frame_type_name(s->h.type));
        s->ending = MURAL_EPROTO;
    }
}

static void on_sock_read(ev_loop *l, int fd, void *ud, int mask)
{
    (void)l; (void)mask;
    dsess *s = ud;
    for (int rounds = 0; rounds < 64 && !s->ending; rounds++) {
        ssize_t r;
        if (s->nhdr < FRAME_HDR) r = read(fd, s->hdr + s->nhdr, FRAME_HDR - s->nhdr);
        else if (s->npay < s->h.len) r = read(fd, s->pay + s->npay, s->h.len - s->npay);
        else r = read(fd, s->mac + s->nmac, SEAL_MAC - s->nmac);
        if (r == 0) { s->ending = MURAL_ECLOSED; return; }
        if (r < 0) {
            if (errno == EINTR) continue;
            if (errno != EAGAIN && errno != EWOULDBLOCK) s->ending = MURAL_EIO;
            return;
        }
        if (s->nhdr < FRAME_HDR) {
            s->nhdr += (size_t)r;
            if (s->nhdr < FRAME_HDR) continue;
            mural_error e = { 0 };
            int rc = frame_decode(s->hdr, &s->h, &e);
            if (rc == 0 && s->h.len > FRAME_MAX_CTL) rc = err_set(&e, MURAL_ERANGE, "oversize");
            if (rc == 0 && !seal_flags_ok(&s->h)) rc = err_set(&e, MURAL_EAUTH, "unsealed frame");
            if (rc) {
                log_warn("session: bad frame from launcher: %s", err_text(&e, rc));
                s->ending = rc;
                return;
            }
            s->npay = s->nmac = 0;
            s->pay = mem_alloc(s->h.len);
            if (!s->pay) { s->ending = MURAL_ENOMEM; return; }
            continue;
        } else if (s->npay < s->h.len) {
            s->npay += (size_t)r;
            continue;
        } else {
            s->nmac += (size_t)r;
        }
        if (s->nmac == SEAL_MAC) {
            if (!seal_check(&s->sl.rx, s->hdr, s->pay, s->h.len, s->mac)) {
                log_warn("session: %s frame with a wrong MAC, ending session",
                         frame_type_name(s->h.type));
                s->ending = MURAL_EAUTH;
                return;
            }
            dispatch(s);
            mem_free(s->pay);
            s->pay = NULL;
            s->nhdr = 0;
        }
    }
}

static void on_sock_write(ev_loop *l, int fd, void *ud, int mask)
{
    (void)l; (void)fd; (void)mask;
    flush(ud);
}

static void before_sleep(ev_loop *l, void *ud)
{
    dsess *s = ud;
    flush(s);
    if (s->out.len > s->out_off) ev_add_file(l, s->fd, EV_WRITABLE, on_sock_write, s);
    else ev_del_file(l, s->fd, EV_WRITABLE);
}

/* Asks the accept loop (over ctl) for a session slot now that the client authenticated:
 * 1 granted, 0 refused (the sessions are full), -1 no answer. */
static int ask_slot(int ctl, double timeout)
{
    char c = 'A';
    ssize_t w;
    do w = write(ctl, &c, 1); while (w < 0 && errno == EINTR);
    if (w != 1 || sock_wait(ctl, POLLIN, timeout, NULL) != 0) return -1;
    ssize_t r;
    do r = read(ctl, &c, 1); while (r < 0 && errno == EINTR);
    return r == 1 ? c == 'Y' : -1;
}

int daemon_session(const daemon_cfg *cfg, int fd)
{
    return dsess_run(cfg, fd, -1);
}

int dsess_run(const daemon_cfg *cfg, int fd, int ctl)
{
    mural_error e = { 0 };
    char client[128] = "";
    sock_set_nonblock(fd, 0);
    uint8_t ckey[SEAL_KEY];
    int rc = auth_server(fd, cfg->secret, cfg->secret_len, cfg->name, cfg->handshake_timeout,
                         client, sizeof client, ckey, &e);
    if (rc) {
        log_warn("handshake failed: %s", err_text(&e, rc));
        close(fd);
        if (ctl >= 0) close(ctl);
        return rc;
    }
    if (ctl >= 0) {
        int slot = ask_slot(ctl, 5.0);
        if (slot != 1) {
            close(ctl);
            log_warn("client %s authenticated but %s", client,
                     slot == 0 ? "the sessions are full" : "the daemon did not answer");
            daemon_refuse_busy(fd);
            return MURAL_ELIMIT;
        }
    }
    log_info("session authenticated (client %s)", client);
    dsess s;
    memset(&s, 0, sizeof s);
    s.anchor_fd = -1;
    s.cfg = cfg;
    s.fd = fd;
    seal_start(&s.sl, ckey, 0);
    memset(ckey, 0, sizeof ckey);
    wire_buf_init(&s.out);
    s.ev = ev_create(4096);
    if (!s.ev) { close(fd); if (ctl >= 0) close(ctl); return MURAL_ENOMEM; }
    sock_set_nonblock(fd, 1);
    ev_add_file(s.ev, fd, EV_READABLE, on_sock_read, &s);
    ev_set_before_sleep(s.ev, before_sleep, &s);
    while (!s.ending && !*cfg->stop) {
        ev_run_once(s.ev, 100);
        if (*cfg->child) {
            *cfg->child = 0;
            dtask_reap(&s, 0);
        }
    }
    if (!s.ending) s.ending = MURAL_ECLOSED;
    log_info("session ending (%s), killing %d live task(s)", err_str(s.ending), s.live);
    dtask_kill_all(&s);
    /* Give the launcher the last exit reports if it is still there (bounded). */
    double end = clock_now() + 1.0;
    sock_set_nonblock(fd, 1);
    while (s.out.len > s.out_off && clock_now() < end) {
        size_t before = s.out_off;
        flush(&s);
        if (s.out_off == before) sock_wait(fd, POLLOUT, 0.1, NULL);
    }
    mem_free(s.pay);
    wire_buf_fini(&s.out);
    mem_free(s.tasks);
    ev_destroy(s.ev);
    /* the slot first: a launcher that sees the connection close and comes back at once must
     * find it free */
    if (ctl >= 0) close(ctl);
    close(fd);
    return s.ending;
}
