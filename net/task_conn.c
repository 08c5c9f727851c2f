/* The task library's connections and its one poll loop (vmc_pump): accepting and
 * authenticating peers, assembling incoming frames (header validated before the payload is
 * allocated; the payload is read straight into the message's own buffer), writing each
 * connection's queue of outgoing frames with scatter/gather, and dispatching what arrives. */
#include "net/task_int.h"

#include <errno.h>
#include <poll.h>
#include <stdarg.h>
#include <sys/socket.h>
#include <stdio.h>
#include <string.h>
#include <unistd.h>

#include "core/clock.h"
#include "core/log.h"
#include "core/mem.h"
#include "net/auth.h"
#include "net/hmac.h"
#include "net/sock.h"

#define VM_AUTH_TIMEOUT 10.0   /* seconds an accepted peer has to send its PAUTH */

vm_state vm_g = { .lfd = -1, .launcher_conn = -1 };

int vm_set_err(int code, const char *fmt, ...)
{
    va_list ap;
    va_start(ap, fmt);
    vsnprintf(vm_g.err.msg, sizeof vm_g.err.msg, fmt, ap);
    va_end(ap);
    vm_g.err.code = code;
    return code;
}

int32_t vm_new_id(void) { return ++vm_g.next_id & 0x7fffffff; }

vpeer *vm_peer(uint32_t tid, int create)
{
    for (int i = 0; i < vm_g.npeer; i++)
        if (vm_g.peers[i].tid == tid) return &vm_g.peers[i];
    if (!create) return NULL;
    if (vm_g.npeer == vm_g.cpeer) {
        int cap = vm_g.cpeer ? vm_g.cpeer * 2 : 16;
        vpeer *np = mem_realloc(vm_g.peers, (size_t)cap * sizeof *np);
        if (!np) return NULL;
        vm_g.peers = np;
        vm_g.cpeer = cap;
    }
    vpeer *p = &vm_g.peers[vm_g.npeer++];
    memset(p, 0, sizeof *p);
    p->tid = tid;
    p->send_conn = -1;
    p->host = -1;
    return p;
}

int vm_peer_dead(uint32_t tid)
{
    if (tid == vm_g.tid) return 0;
    if (!vm_g.launcher && vm_g.launcher_conn < 0) return 1;   /* session gone */
    vpeer *p = vm_peer(tid, 0);
    return p && p->announced && p->nopen == 0;
}

/* Large receive buffers are recycled: on some hosts (virtual machines especially) faulting
 * in fresh pages for every big message costs more than the copy from the socket. */
#define BUF_CACHE      4
#define BUF_CACHE_MIN  ((size_t)64 << 10)
#define BUF_CACHE_MAX  ((size_t)160 << 20)
static struct { uint8_t *p; size_t cap; } bcache[BUF_CACHE];

uint8_t *vm_buf_get(size_t len, size_t *cap)
{
    int best = -1;
    if (len >= BUF_CACHE_MIN)
        for (int i = 0; i < BUF_CACHE; i++)
            if (bcache[i].p && bcache[i].cap >= len && bcache[i].cap / 2 <= len &&
                (best < 0 || bcache[i].cap < bcache[best].cap))
                best = i;
    if (best >= 0) {
        uint8_t *p = bcache[best].p;
        *cap = bcache[best].cap;
        bcache[best].p = NULL;
        return p;
    }
    *cap = len;
    return mem_alloc(len);
}

void vm_buf_put(uint8_t *p, size_t cap)
{
    if (!p) return;
    size_t total = cap;
    int slot = -1;
    for (int i = 0; i < BUF_CACHE; i++) {
        if (bcache[i].p) total += bcache[i].cap;
        else if (slot < 0) slot = i;
    }
    if (cap < BUF_CACHE_MIN || slot < 0 || total > BUF_CACHE_MAX) { mem_free(p); return; }
    bcache[slot].p = p;
    bcache[slot].cap = cap;
}

void vm_buf_drop_all(void)
{
    for (int i = 0; i < BUF_CACHE; i++) { mem_free(bcache[i].p); bcache[i].p = NULL; }
}

void vm_enqueue_msg(uint32_t src, int32_t tag, uint8_t *data, size_t len, size_t cap)
{
    vm_msg *m = mem_calloc(1, sizeof *m);
    if (!m) { vm_buf_put(data, cap); return; }   /* out of memory: the message is lost */
    m->src = (int)src;
    m->tag = tag;
    m->len = len;
    m->data = data;
    m->cap = cap;
    wire_reader_init(&m->rd, data, len);
    if (vm_g.qtail) vm_g.qtail->next = m; else vm_g.qhead = m;
    vm_g.qtail = m;
}

int vmc_add(int fd, int kind, int state, uint32_t peer)
{
    if (vm_g.nconn == vm_g.cconn) {
        int cap = vm_g.cconn ? vm_g.cconn * 2 : 16;
        vconn *nc = mem_realloc(vm_g.conns, (size_t)cap * sizeof *nc);
        if (!nc) return MURAL_ENOMEM;
        vm_g.conns = nc;
        vm_g.cconn = cap;
    }
    vconn *c = &vm_g.conns[vm_g.nconn];
    memset(c, 0, sizeof *c);
    c->fd = fd;
    c->kind = kind;
    c->state = state;
    c->peer = peer;
    sock_set_nonblock(fd, 1);
    return vm_g.nconn++;
}

int vmc_queue(int ci, int type, int32_t tag, uint32_t src, uint32_t dst, const void *p,
              size_t n, const void *extra, size_t extra_len, int copy, outitem **out)
{
    vconn *c = &vm_g.conns[ci];
    if (c->closed) return MURAL_ECLOSED;
    if (extra_len > frame_max_len(type) || n > frame_max_len(type) - extra_len)
        return vm_set_err(MURAL_ERANGE, "%s of %zu bytes exceeds the frame limit",
                          frame_type_name(type), n + extra_len);
    outitem *it = mem_calloc(1, sizeof *it);
    if (!it) return MURAL_ENOMEM;
    frame_hdr h;
    frame_make(&h, type, tag, src, dst, (uint32_t)(n + extra_len));
    frame_encode(&h, it->hdr);
    it->iov[0].iov_base = it->hdr;
    it->iov[0].iov_len = FRAME_HDR;
    int k = 1;
    if (copy && n + extra_len) {
        it->owned = mem_alloc(n + extra_len);
        if (!it->owned) { mem_free(it); return MURAL_ENOMEM; }
        if (n) memcpy(it->owned, p, n);
        if (extra_len) memcpy(it->owned + n, extra, extra_len);
        it->iov[k].iov_base = it->owned;
        it->iov[k++].iov_len = n + extra_len;
    } else {
        if (n) { it->iov[k].iov_base = (void *)(uintptr_t)p; it->iov[k++].iov_len = n; }
        if (extra_len) { it->iov[k].iov_base = (void *)(uintptr_t)extra; it->iov[k++].iov_len = extra_len; }
    }
    it->cur = it->iov;
    it->ncur = k;
    it->autofree = copy;
    if (c->qtail) c->qtail->next = it; else c->qhead = it;
    c->qtail = it;
    if (out) *out = it;
    return 0;
}

static void free_item(outitem *it)
{
    mem_free(it->owned);
    mem_free(it);
}

/* Marks a connection closed and updates what depended on it. */
static void conn_close(int ci, const char *why)
{
    vconn *c = &vm_g.conns[ci];
    if (c->closed) return;
    log_debug("t%x: connection %d (%s %x) closed: %s", vm_g.tid, ci,
              c->kind == CK_DAEMON ? "daemon" : "peer", c->peer, why);
    close(c->fd);
    c->fd = -1;
    c->closed = 1;
    vm_buf_put(c->pay, c->paycap);
    c->pay = NULL;
    for (outitem *it = c->qhead, *nx; it; it = nx) {
        nx = it->next;
        if (it->autofree) free_item(it); else it->done = MURAL_ECLOSED;   /* waiter frees it */
    }
    c->qhead = c->qtail = NULL;
    if (c->kind == CK_DAEMON) {
        if (vm_g.launcher) vms_host_lost((int)c->peer);
        return;
    }
    if (c->state != CS_READY && c->state != CS_WAIT_CHAL) return;
    vpeer *p = vm_peer(c->peer, 0);
    if (p) {
        p->nopen--;
        if (p->send_conn == ci) p->send_conn = -1;
    }
    if (!vm_g.launcher && ci == vm_g.launcher_conn) {
        vm_g.launcher_conn = -1;   /* the session is over: every peer counts as dead */
        for (int i = 0; i < vm_g.npeer; i++) vm_g.peers[i].announced = 1;
    }
}

void vm_store_reply(int32_t id, int type, uint8_t *data, size_t len)
{
    for (vreply *r = vm_g.replies; r; r = r->next)
        if (r->id == id && !r->got) {
            r->got = 1; r->type = type; r->data = data; r->len = len;
            return;
        }
    mem_free(data);   /* nobody waits for it (timed out) */
}

static int on_peer_auth(int ci, const frame_hdr *h, const uint8_t *p)
{
    vconn *c = &vm_g.conns[ci];
    wire_reader r;
    wire_reader_init(&r, p, h->len);
    uint8_t mac[32], want[32];
    uint32_t port;
    char ip[64];
    if (h->type != FRAME_PAUTH || wire_get_raw(&r, mac, 32, NULL) ||
        wire_get_u32(&r, &port, NULL) || wire_get_str(&r, ip, sizeof ip, NULL) || h->src == 0)
        return MURAL_EPROTO;
    auth_peer_mac(vm_g.key, vm_g.klen, c->nonce, h->src, vm_g.tid, want);
    if (!hmac_equal(mac, want, 32)) return MURAL_EAUTH;
    vpeer *pe = vm_peer(h->src, 1);
    if (!pe) return MURAL_ENOMEM;
    c->peer = h->src;
    c->state = CS_READY;
    pe->nopen++;
    if (pe->send_conn < 0) pe->send_conn = ci;
    if (vm_g.launcher) {
        snprintf(pe->ip, sizeof pe->ip, "%s", ip);
        pe->port = (int)port;
        pe->registered = 1;
        vms_registered(h->src);
    }
    return 0;
}

static int on_challenge(int ci, const frame_hdr *h, const uint8_t *p)
{
    vconn *c = &vm_g.conns[ci];
    if (h->type != FRAME_PCHAL || h->len != AUTH_PEER_NONCE) return MURAL_EPROTO;
    wire_buf b;
    wire_buf_init(&b);
    uint8_t mac[32];
    auth_peer_mac(vm_g.key, vm_g.klen, p, vm_g.tid, c->peer, mac);
    wire_put_raw(&b, mac, 32);
    wire_put_u32(&b, (uint32_t)vm_g.myport);
    wire_put_str(&b, vm_g.myip);
    outitem *it = NULL;
    int rc = b.err ? b.err : vmc_queue(ci, FRAME_PAUTH, 0, vm_g.tid, c->peer, b.data, b.len,
                                       NULL, 0, 1, &it);
    wire_buf_fini(&b);
    if (rc) return rc;
    /* Move PAUTH in front of the frames queued while we waited for the challenge. */
    if (c->qhead != it) {
        outitem *q = c->qhead;
        while (q->next != it) q = q->next;
        q->next = NULL;
        c->qtail = q;
        it->next = c->qhead;
        c->qhead = it;
    }
    c->state = CS_READY;
    return 0;
}

/* Handles one complete frame; takes ownership of the payload.  Returns non-zero to close. */
static int on_frame(int ci, uint8_t *p)
{
    vconn *c = &vm_g.conns[ci];
    frame_hdr h = c->h;
    int rc = 0;
    if (c->state == CS_WAIT_AUTH) { rc = on_peer_auth(ci, &h, p); mem_free(p); return rc; }
    if (c->state == CS_WAIT_CHAL) { rc = on_challenge(ci, &h, p); mem_free(p); return rc; }
    /* Only the launcher may relay a frame on behalf of another task (notifications). */
    if (c->kind == CK_PEER && h.src != c->peer && c->peer != VM_LAUNCHER_TID) {
        mem_free(p);
        return MURAL_EPROTO;
    }
    switch (h.type) {
    case FRAME_MSG:
        if (h.dst != vm_g.tid || h.tag < 0) { mem_free(p); return MURAL_EPROTO; }
        vm_enqueue_msg(h.src, h.tag, p, h.len, c->paycap);
        return 0;
    case FRAME_ADDR: case FRAME_GREPLY: case FRAME_SPAWNED:
        vm_store_reply(h.tag, h.type, p, h.len);
        return 0;
    case FRAME_DEAD: {
        wire_reader r;
        uint32_t tid;
        int32_t kind, code;
        wire_reader_init(&r, p, h.len);
        if (!wire_get_u32(&r, &tid, NULL) && !wire_get_i32(&r, &kind, NULL) &&
            !wire_get_i32(&r, &code, NULL)) {
            vpeer *pe = vm_peer(tid, 1);
            if (pe) { pe->announced = 1; pe->kind = kind; pe->code = code; }
        } else {
            rc = MURAL_EPROTO;
        }
        break;
    }
    default:
        if (vm_g.launcher) vms_frame(ci, &h, p);
        else rc = MURAL_EPROTO;
    }
    mem_free(p);
    return rc;
}

static void on_readable(int ci)
{
    for (int rounds = 0; rounds < 256; rounds++) {
        vconn *c = &vm_g.conns[ci];
        if (c->closed) return;
        ssize_t r;
        if (c->nhdr < FRAME_HDR) r = read(c->fd, c->hdr + c->nhdr, FRAME_HDR - c->nhdr);
        else r = read(c->fd, c->pay + c->npay, c->h.len - c->npay);
        if (r == 0) { conn_close(ci, "end of file"); return; }
        if (r < 0) {
            if (errno == EINTR) continue;
            if (errno != EAGAIN && errno != EWOULDBLOCK) conn_close(ci, strerror(errno));
            return;
        }
        if (c->nhdr < FRAME_HDR) {
            c->nhdr += (size_t)r;
            if (c->nhdr < FRAME_HDR) continue;
            mural_error e = { 0 };
            int rc = frame_decode(c->hdr, &c->h, &e);
            if (!rc && c->state != CS_READY && c->h.len > FRAME_MAX_AUTH) rc = MURAL_ERANGE;
            if (rc) { conn_close(ci, err_text(&e, rc)); return; }
            c->npay = 0;
            c->pay = vm_buf_get(c->h.len, &c->paycap);
            if (!c->pay) { conn_close(ci, "out of memory"); return; }
        } else {
            c->npay += (size_t)r;
        }
        if (c->npay == c->h.len) {
            uint8_t *p = c->pay;
            c->pay = NULL;
            c->nhdr = 0;
            size_t len = c->h.len;
            int rc = on_frame(ci, p);
            if (rc) { conn_close(ci, err_str(rc)); return; }
            /* After a big frame let the receiver consume it, so its buffer is recycled
             * instead of the next big one needing fresh memory. */
            if (len >= BUF_CACHE_MIN) return;
        }
    }
}

static void on_writable(int ci)
{
    vconn *c = &vm_g.conns[ci];
    if (c->closed || c->state == CS_WAIT_CHAL) return;
    while (c->qhead) {
        outitem *it = c->qhead;
        int rc = sock_writev_some(c->fd, &it->cur, &it->ncur, NULL);
        if (rc == MURAL_EAGAIN) return;
        if (rc) { conn_close(ci, err_str(rc)); return; }
        c->qhead = it->next;
        if (!c->qhead) c->qtail = NULL;
        if (it->autofree) free_item(it); else it->done = 1;
    }
}

static void on_accept(void)
{
    int fd;
    if (sock_accept(vm_g.lfd, &fd, NULL, 0, NULL) != 0) return;
    int ci = vmc_add(fd, CK_PEER, CS_WAIT_AUTH, 0);
    if (ci < 0) { close(fd); return; }
    vconn *c = &vm_g.conns[ci];
    c->since = clock_now();
    if (auth_random(c->nonce, sizeof c->nonce, NULL) != 0 ||
        vmc_queue(ci, FRAME_PCHAL, 0, vm_g.tid, 0, c->nonce, sizeof c->nonce, NULL, 0, 1, NULL))
        conn_close(ci, "cannot challenge");
}

int vmc_pump(double timeout)
{
    int n = vm_g.nconn + 1, np = 0;
    struct pollfd *pf = mem_alloc_array((size_t)n, sizeof *pf);
    int *idx = mem_alloc_array((size_t)n, sizeof *idx);
    if (!pf || !idx) { mem_free(pf); mem_free(idx); return MURAL_ENOMEM; }
    if (vm_g.lfd >= 0) { pf[np].fd = vm_g.lfd; pf[np].events = POLLIN; idx[np++] = -1; }
    double now = clock_now();
    for (int i = 0; i < vm_g.nconn; i++) {
        vconn *c = &vm_g.conns[i];
        if (!c->closed && c->state == CS_WAIT_AUTH && now - c->since > VM_AUTH_TIMEOUT)
            conn_close(i, "no authentication in time");
        if (c->closed) continue;
        pf[np].fd = c->fd;
        pf[np].events = (short)(POLLIN | (c->qhead && c->state != CS_WAIT_CHAL ? POLLOUT : 0));
        idx[np++] = i;
    }
    if (timeout < 0 || timeout > 1.0) timeout = 1.0;   /* wake to enforce VM_AUTH_TIMEOUT */
    int ms = (int)(timeout * 1000 + 0.999);
    int r = poll(pf, (nfds_t)np, ms);
    if (r < 0 && errno != EINTR) { mem_free(pf); mem_free(idx); return MURAL_ESYS; }
    for (int k = 0; r > 0 && k < np; k++) {
        if (!pf[k].revents) continue;
        if (idx[k] < 0) { on_accept(); continue; }
        if (pf[k].revents & POLLOUT) on_writable(idx[k]);
        if (pf[k].revents & (POLLIN | POLLHUP | POLLERR)) on_readable(idx[k]);
    }
    mem_free(pf);
    mem_free(idx);
    if (vm_g.launcher && vm_g.srv) vms_idle();   /* spawns asked for by tasks */
    return 0;
}

int vmc_wait_item(int ci, outitem *it)
{
    /* Try to write straight away: most small frames go out without a poll. */
    on_writable(ci);
    while (!it->done) {
        int rc = vmc_pump(1.0);
        if (rc) return rc;
    }
    int rc = it->done < 0 ? it->done : 0;
    mem_free(it);
    return rc;
}

vreply *vm_reply_new(void)
{
    vreply *r = mem_calloc(1, sizeof *r);
    if (!r) return NULL;
    r->id = vm_new_id();
    r->next = vm_g.replies;
    vm_g.replies = r;
    return r;
}

int vm_reply_wait(vreply *r, int ci, int reply_type, double timeout)
{
    double end = clock_now() + timeout;
    int rc = 0;
    while (!r->got) {
        if (ci >= 0 && vm_g.conns[ci].closed) { rc = MURAL_EPEER; break; }
        double left = end - clock_now();
        if (timeout >= 0 && left <= 0) { rc = MURAL_ETIMEDOUT; break; }
        if ((rc = vmc_pump(timeout < 0 || left > 1 ? 1.0 : left)) != 0) break;
    }
    if (rc == 0 && r->type != reply_type) rc = MURAL_EPROTO;
    for (vreply **pp = &vm_g.replies; *pp; pp = &(*pp)->next)
        if (*pp == r) { *pp = r->next; break; }
    return rc;
}

void vm_reply_free(vreply *r)
{
    if (!r) return;
    mem_free(r->data);
    mem_free(r);
}

int vm_request(int ci, int type, const void *p, size_t n, int reply_type, double timeout,
               vreply **out)
{
    vreply *r = vm_reply_new();
    if (!r) return MURAL_ENOMEM;
    int rc = vmc_queue(ci, type, r->id, vm_g.tid, 0, p, n, NULL, 0, 1, NULL);
    if (!rc) {
        on_writable(ci);
        rc = vm_reply_wait(r, ci, reply_type, timeout);
    } else {
        vm_reply_wait(r, ci, reply_type, 0);   /* unlinks it */
    }
    if (rc) { vm_reply_free(r); return rc; }
    *out = r;
    return 0;
}

void vm_close_all(double flush_timeout)
{
    double end = clock_now() + flush_timeout;
    for (;;) {
        int pending = 0;
        for (int i = 0; i < vm_g.nconn; i++)
            if (!vm_g.conns[i].closed && vm_g.conns[i].qhead) pending = 1;
        if (!pending || clock_now() >= end) break;
        vmc_pump(0.05);
    }
    /* Graceful close: send FIN, then read (and drop) until the peer closes too.  Closing a
     * socket with unread data (a late DEAD notice, say) makes the kernel send RST, and an RST
     * can destroy our last message still unread in the peer's receive queue. */
    int open = 0;
    for (int i = 0; i < vm_g.nconn; i++)
        if (!vm_g.conns[i].closed) { shutdown(vm_g.conns[i].fd, SHUT_WR); open++; }
    end = clock_now() + (vm_g.launcher ? 0.5 : 2.0);
    while (open > 0 && clock_now() < end) {
        struct pollfd pf[64];
        int idx[64], np = 0;
        for (int i = 0; i < vm_g.nconn && np < 64; i++)
            if (!vm_g.conns[i].closed) { pf[np].fd = vm_g.conns[i].fd; pf[np].events = POLLIN; idx[np++] = i; }
        if (poll(pf, (nfds_t)np, 50) < 0 && errno != EINTR) break;
        for (int k = 0; k < np; k++) {
            if (!pf[k].revents) continue;
            char junk[65536];
            ssize_t r = read(pf[k].fd, junk, sizeof junk);
            if (r == 0 || (r < 0 && errno != EAGAIN && errno != EINTR)) {
                vconn *c = &vm_g.conns[idx[k]];
                close(c->fd);
                c->fd = -1;
                c->closed = 1;
                mem_free(c->pay);
                c->pay = NULL;
                for (outitem *it = c->qhead, *nx; it; it = nx) { nx = it->next; free_item(it); }
                c->qhead = c->qtail = NULL;
                open--;
            }
        }
    }
    for (int i = 0; i < vm_g.nconn; i++) {
        vconn *c = &vm_g.conns[i];
        if (c->closed) continue;
        close(c->fd);
        mem_free(c->pay);
        for (outitem *it = c->qhead, *nx; it; it = nx) { nx = it->next; free_item(it); }
    }
    mem_free(vm_g.conns);
    vm_g.conns = NULL;
    vm_g.nconn = vm_g.cconn = 0;
    if (vm_g.lfd >= 0) close(vm_g.lfd);
    vm_g.lfd = -1;
}
