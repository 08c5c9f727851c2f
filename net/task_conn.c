/* The task library's transport: its connections and its one event loop (net/ev, run one
 * pass at a time by vmc_pump): accepting peers and running their handshakes (the proofs are
 * task_hs.c's), assembling incoming frames (header validated before the payload is allocated;
 * the payload is read straight into the message's own buffer; the seal checked before the
 * frame is used), writing each connection's queue of outgoing frames with scatter/gather
 * (sealed as they go out), pausing reads while the receive queue (task_queue.c) is full,
 * request/reply matching, and dispatching what arrives. */
#include "net/task_int.h"

#include <errno.h>
#include <stdarg.h>
#include <sys/socket.h>
#include <stdio.h>
#include <string.h>
#include <unistd.h>

#include "core/clock.h"
#include "core/log.h"
#include "core/mem.h"
#include "net/auth.h"
#include "net/ev.h"
#include "net/sock.h"

#define VM_AUTH_TIMEOUT 10.0   /* seconds an accepted peer has to send its PAUTH */
/* Accepted peers still to authenticate, at most (as murald's pre-auth limits, but room for a
 * burst of tasks starting at once on one host: a session holds up to 256 a host): the oldest
 * is dropped for a new one, so idle connections can neither pile up nor lock tasks out (a
 * real peer authenticates within milliseconds of connecting, so it is the newest). */
#define VM_MAX_PREAUTH      512
#define VM_PREAUTH_PER_ADDR 256

static void on_accept(ev_loop *l, int fd, void *ud, int mask);
static void on_event(ev_loop *l, int fd, void *ud, int mask);
static void set_reading(vm *v, int on);

vm *vmc_create(void)
{
    vm *v = mem_calloc(1, sizeof *v);
    if (!v) return NULL;
    v->lfd = -1;
    v->launcher_conn = -1;
    v->auth_timer = -1;
    v->qlimit = VM_RECV_LIMIT;
    wire_buf_init(&v->sbuf);
    if (!(v->loop = ev_create(64))) { mem_free(v); return NULL; }
    return v;
}

int vmc_listen(vm *v, const char *ip, int backlog)
{
    int rc = sock_listen(ip, 0, backlog, &v->lfd, &v->err);
    if (!rc) rc = sock_local(v->lfd, NULL, 0, &v->myport, &v->err);
    if (!rc) rc = sock_set_nonblock(v->lfd, 1);
    if (!rc) rc = ev_add_file(v->loop, v->lfd, EV_READABLE, on_accept, v);
    return rc;
}

/* The connection index of fd (registered in vmc_add). */
static int conn_of(const vm *v, int fd)
{
    return fd >= 0 && fd < v->nfdci ? v->fdci[fd] : -1;
}

/* Asks the loop for writability exactly while the connection has something it may write. */
static void want_write(vm *v, int ci)
{
    vconn *c = &v->conns[ci];
    if (c->closed) return;
    if (c->qhead && (c->state == CS_READY || c->qhead->hs))
        ev_add_file(v->loop, c->fd, EV_WRITABLE, on_event, v);
    else ev_del_file(v->loop, c->fd, EV_WRITABLE);
}

int vm_set_err(vm *v, int code, const char *fmt, ...)
{
    if (!v) return code;
    va_list ap;
    va_start(ap, fmt);
    vsnprintf(v->err.msg, sizeof v->err.msg, fmt, ap);
    va_end(ap);
    v->err.code = code;
    return code;
}

int32_t vm_new_id(vm *v) { return ++v->next_id & 0x7fffffff; }

int vm_grow(void **arr, int n, int *cap, size_t sz)
{
    if (n < *cap) return 1;
    int nc = *cap ? *cap * 2 : 16;
    void *p = mem_realloc(*arr, (size_t)nc * sz);
    if (!p) return 0;
    *arr = p;
    *cap = nc;
    return 1;
}

vpeer *vm_peer(vm *v, uint32_t tid, int create)
{
    for (int i = 0; i < v->npeer; i++)
        if (v->peers[i].tid == tid) return &v->peers[i];
    if (!create) return NULL;
    if (!GROW(v->peers, v->npeer, v->cpeer)) return NULL;
    vpeer *p = &v->peers[v->npeer++];
    memset(p, 0, sizeof *p);
    p->tid = tid;
    p->send_conn = -1;
    p->host = -1;
    return p;
}

int vm_peer_dead(vm *v, uint32_t tid)
{
    if (tid == v->tid) return 0;
    if (!v->launcher && v->launcher_conn < 0) return 1;   /* session gone */
    vpeer *p = vm_peer(v, tid, 0);
    return p && p->announced && p->nopen == 0;
}

void vm_enqueue_msg(vm *v, uint32_t src, int32_t tag, uint8_t *data, size_t len, size_t cap)
{
    vmq_push(v, src, tag, data, len, cap);
    if (vmq_full(v)) set_reading(v, 0);   /* (also pauses connections added since) */
}

/* The receive queue's bound (doc/vm.md, "Receive queue"): while the queued payload bytes
 * reach the limit, peer connections are not read, so TCP flow control holds the senders
 * back.  Exempt: a task's connection to the launcher (the replies to its own requests travel
 * there) and daemon connections (control frames only).  A frame already being read is
 * finished, so the queue can pass the limit by one message per connection. */
static int pausable(const vm *v, int ci)
{
    const vconn *c = &v->conns[ci];
    return !c->closed && c->kind == CK_PEER && c->state == CS_READY &&
           !(!v->launcher && ci == v->launcher_conn);
}

static void set_reading(vm *v, int on)
{
    for (int i = 0; i < v->nconn; i++) {
        vconn *c = &v->conns[i];
        if (!pausable(v, i) || c->paused == !on) continue;
        c->paused = !on;
        if (on) ev_add_file(v->loop, c->fd, EV_READABLE, on_event, v);
        else ev_del_file(v->loop, c->fd, EV_READABLE);
    }
    v->rpaused = !on;
}

int vm_set_recv_limit(vm *v, size_t bytes)
{
    if (!v) return MURAL_EINVAL;
    v->qlimit = bytes ? bytes : VM_RECV_LIMIT;
    set_reading(v, !vmq_full(v));
    return 0;
}

vm_msg *vmc_take(vm *v, vm_match_fn *match, const void *arg, int remove)
{
    vm_msg *m = vmq_take(v, match, arg, remove);
    if (m && remove && v->rpaused && !vmq_full(v)) set_reading(v, 1);
    return m;
}

/* 1 if slot i can take a new connection: closed in an earlier pass (every waiter on it has
 * looked since) and named by no pending reply or launcher connection. */
static int reusable(const vm *v, int i)
{
    const vconn *c = &v->conns[i];
    if (!c->closed || c->closed_pass >= v->pass || i == v->launcher_conn) return 0;
    for (const vreply *r = v->replies; r; r = r->next)
        if (r->ci == i) return 0;
    return 1;
}

/* Drops reusable slots at the end of conns[] and gives memory back when it is mostly free,
 * so conns[] follows the connections open, not every connection ever made. */
static void trim(vm *v)
{
    while (v->nconn > 0 && reusable(v, v->nconn - 1)) v->nconn--;
    if (v->cconn > 64 && v->nconn < v->cconn / 4) {
        int cap = v->cconn / 2;
        vconn *n = mem_realloc(v->conns, (size_t)cap * sizeof *n);
        if (n) { v->conns = n; v->cconn = cap; }
    }
}

int vmc_add(vm *v, int fd, int kind, int state, uint32_t peer)
{
    int slot = -1;
    for (int i = 0; i < v->nconn && slot < 0; i++)
        if (reusable(v, i)) slot = i;
    if (slot < 0 && !GROW(v->conns, v->nconn, v->cconn)) return MURAL_ENOMEM;
    if (fd >= v->nfdci) {
        int n = v->nfdci ? v->nfdci : 64;
        while (n <= fd) n *= 2;
        int *m = mem_realloc(v->fdci, (size_t)n * sizeof *m);
        if (!m) return MURAL_ENOMEM;
        for (int i = v->nfdci; i < n; i++) m[i] = -1;
        v->fdci = m;
        v->nfdci = n;
    }
    int rc = ev_add_file(v->loop, fd, EV_READABLE, on_event, v);
    if (rc) return rc;
    if (slot < 0) slot = v->nconn++;
    vconn *c = &v->conns[slot];
    memset(c, 0, sizeof *c);
    c->fd = fd;
    c->kind = kind;
    c->state = state;
    c->peer = peer;
    sock_set_nonblock(fd, 1);
    v->fdci[fd] = slot;
    return slot;
}

static int is_handshake(int type)
{
    return type == FRAME_PCHAL || type == FRAME_PAUTH || type == FRAME_PACK;
}

int vmc_queue(vm *v, int ci, int type, int32_t tag, uint32_t src, uint32_t dst, const void *p,
              size_t n, const void *extra, size_t extra_len, int copy, outitem **out)
{
    vconn *c = &v->conns[ci];
    if (c->closed) return MURAL_ECLOSED;
    if (extra_len > frame_max_len(type) || n > frame_max_len(type) - extra_len)
        return vm_set_err(v, MURAL_ERANGE, "%s of %zu bytes exceeds the frame limit",
                          frame_type_name(type), n + extra_len);
    outitem *it = mem_calloc(1, sizeof *it);
    if (!it) return MURAL_ENOMEM;
    frame_hdr h;
    frame_make(&h, type, tag, src, dst, (uint32_t)(n + extra_len));
    it->hs = is_handshake(type);
    if (!it->hs) h.flags = seal_flags(type, n + extra_len);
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
    for (int i = 1; i < k; i++) { it->pl[i - 1] = it->iov[i].iov_base; it->npl[i - 1] = it->iov[i].iov_len; }
    if (!it->hs) {
        it->needmac = 1;
        it->iov[k].iov_base = it->mac;
        it->iov[k++].iov_len = SEAL_MAC;
    }
    it->cur = it->iov;
    it->ncur = k;
    it->autofree = copy;
    if (c->qtail) c->qtail->next = it; else c->qhead = it;
    c->qtail = it;
    if (out) *out = it;
    want_write(v, ci);
    return 0;
}

/* Moves item it (the last queued) to the front: a handshake frame overtakes what was queued
 * while the connection waited for it. */
static void to_front(vconn *c, outitem *it)
{
    if (c->qhead == it) return;
    outitem *q = c->qhead;
    while (q->next != it) q = q->next;
    q->next = NULL;
    c->qtail = q;
    it->next = c->qhead;
    c->qhead = it;
}

static void free_item(outitem *it)
{
    mem_free(it->owned);
    mem_free(it);
}

/* Marks a connection closed and updates what depended on it. */
static void conn_close(vm *v, int ci, const char *why)
{
    vconn *c = &v->conns[ci];
    if (c->closed) return;
    log_debug("t%x: connection %d (%s %x) closed: %s", v->tid, ci,
              c->kind == CK_DAEMON ? "daemon" : "peer", c->peer, why);
    ev_del_file(v->loop, c->fd, EV_READABLE | EV_WRITABLE);
    v->fdci[c->fd] = -1;
    close(c->fd);
    c->fd = -1;
    c->closed = 1;
    c->closed_pass = v->pass;
    vm_buf_put(v, c->pay, c->paycap);
    c->pay = NULL;
    for (outitem *it = c->qhead, *nx; it; it = nx) {
        nx = it->next;
        if (it->autofree) free_item(it); else it->done = MURAL_ECLOSED;   /* waiter frees it */
    }
    c->qhead = c->qtail = NULL;
    if (c->kind == CK_DAEMON) {
        if (v->hooks.host_lost) v->hooks.host_lost(v, (int)c->peer);
        return;
    }
    if (c->state == CS_WAIT_AUTH) return;   /* not attributed to anybody yet */
    vpeer *p = vm_peer(v, c->peer, 0);
    if (p) {
        p->nopen--;
        if (p->send_conn == ci) p->send_conn = -1;
    }
    if (!v->launcher && ci == v->launcher_conn) {
        v->launcher_conn = -1;   /* the session is over: every peer counts as dead */
        for (int i = 0; i < v->npeer; i++) v->peers[i].announced = 1;
    }
}

void vm_store_reply(vm *v, int ci, int32_t id, int type, uint8_t *data, size_t len)
{
    for (vreply *r = v->replies; r; r = r->next)
        if (r->id == id && r->ci == ci && !r->got) {
            r->got = 1; r->type = type; r->data = data; r->len = len;
            return;
        }
    mem_free(data);   /* nobody waits for it (timed out) */
}

/* Acceptor: a PAUTH whose proof holds registers the connector (the launcher: only a tid it
 * spawned, once: a second PAUTH for a registered tid must not move its address) and is
 * answered with PACK. */
static int on_peer_auth(vm *v, int ci, const frame_hdr *h, const uint8_t *p)
{
    vconn *c = &v->conns[ci];
    uint32_t from = h->src, port;
    char ip[64];
    uint8_t pack[32];
    vpeer *pe = vm_peer(v, from, 0);
    if (v->launcher && (!pe || pe->host < 0 || pe->announced || pe->registered)) return MURAL_EAUTH;
    int rc = vmh_check_pauth(v, c, h, p, ip, &port, pack);
    if (!rc) rc = vmc_queue(v, ci, FRAME_PACK, 0, v->tid, from, pack, sizeof pack, NULL, 0, 1, NULL);
    if (rc) return rc;
    if (!(pe = vm_peer(v, from, 1))) return MURAL_ENOMEM;
    c->peer = from;
    c->state = CS_READY;
    pe->nopen++;
    if (pe->send_conn < 0) pe->send_conn = ci;
    if (v->launcher) {
        snprintf(pe->ip, sizeof pe->ip, "%s", ip);
        pe->port = (int)port;
        pe->registered = 1;
        if (v->hooks.registered) v->hooks.registered(v, from);
    }
    want_write(v, ci);
    return 0;
}

/* Connector: PCHAL from the acceptor; PAUTH goes out ahead of what is queued, then PACK is
 * awaited before anything else is written. */
static int on_challenge(vm *v, int ci, const frame_hdr *h, const uint8_t *p)
{
    vconn *c = &v->conns[ci];
    if (h->type != FRAME_PCHAL || h->len != AUTH_PEER_NONCE) return MURAL_EPROTO;
    wire_buf b;
    wire_buf_init(&b);
    outitem *it = NULL;
    int rc = vmh_make_pauth(v, c, p, &b);
    if (!rc) rc = vmc_queue(v, ci, FRAME_PAUTH, 0, v->tid, c->peer, b.data, b.len, NULL, 0, 1, &it);
    wire_buf_fini(&b);
    if (rc) return rc;
    to_front(c, it);
    c->state = CS_WAIT_ACK;
    want_write(v, ci);
    return 0;
}

/* Connector: PACK proves the acceptor is the task we meant; only then do our queued frames
 * go out, sealed. */
static int on_ack(vm *v, int ci, const frame_hdr *h, const uint8_t *p)
{
    vconn *c = &v->conns[ci];
    int rc = vmh_check_pack(v, c, h, p);
    if (rc) return rc;
    c->state = CS_READY;
    want_write(v, ci);
    return 0;
}

/* Handles one complete frame; takes ownership of the payload.  Returns non-zero to close. */
static int on_frame(vm *v, int ci, uint8_t *p)
{
    vconn *c = &v->conns[ci];
    frame_hdr h = c->h;
    int rc = 0;
    if (c->state == CS_WAIT_AUTH) { rc = on_peer_auth(v, ci, &h, p); mem_free(p); return rc; }
    if (c->state == CS_WAIT_CHAL) { rc = on_challenge(v, ci, &h, p); mem_free(p); return rc; }
    if (c->state == CS_WAIT_ACK) { rc = on_ack(v, ci, &h, p); mem_free(p); return rc; }
    /* Only the launcher may relay a frame on behalf of another task (notifications). */
    if (c->kind == CK_PEER && h.src != c->peer && c->peer != VM_LAUNCHER_TID) {
        mem_free(p);
        return MURAL_EPROTO;
    }
    switch (h.type) {
    case FRAME_MSG:
        if (h.dst != v->tid || h.tag < 0) { mem_free(p); return MURAL_EPROTO; }
        vm_enqueue_msg(v, h.src, h.tag, p, h.len, c->paycap);
        return 0;
    case FRAME_ADDR: case FRAME_GREPLY: case FRAME_SPAWNED:
        /* matched to its request by id and by the (authenticated) connection it came on */
        vm_store_reply(v, ci, h.tag, h.type, p, h.len);
        return 0;
    case FRAME_DEAD: {
        if (c->kind != CK_PEER || c->peer != VM_LAUNCHER_TID || v->launcher) {
            mem_free(p);
            return MURAL_EPROTO;   /* only the launcher announces deaths */
        }
        wire_reader r;
        uint32_t tid;
        int32_t kind, code;
        wire_reader_init(&r, p, h.len);
        if (!wire_get_u32(&r, &tid, NULL) && !wire_get_i32(&r, &kind, NULL) &&
            !wire_get_i32(&r, &code, NULL)) {
            vpeer *pe = vm_peer(v, tid, 1);
            if (pe) { pe->announced = 1; pe->kind = kind; pe->code = code; }
        } else {
            rc = MURAL_EPROTO;
        }
        break;
    }
    default:
        if (v->hooks.frame) v->hooks.frame(v, ci, &h, p);
        else if (c->kind != CK_DAEMON) rc = MURAL_EPROTO;   /* (daemons: ending the session) */
    }
    mem_free(p);
    return rc;
}

/* A complete header: checks it for the connection's state and allocates the payload.
 * 0 when the connection was closed. */
static int got_header(vm *v, int ci)
{
    vconn *c = &v->conns[ci];
    mural_error e = { 0 };
    int rc = frame_decode(c->hdr, &c->h, &e);
    if (!rc && c->state != CS_READY && c->h.len > FRAME_MAX_AUTH) rc = MURAL_ERANGE;
    /* Handshake frames before READY, sealed frames after it: nothing else. */
    if (!rc && (c->state == CS_READY ? !seal_flags_ok(&c->h) || is_handshake(c->h.type)
                                     : c->h.flags != 0))
        rc = err_set(&e, MURAL_EAUTH, "%s frame %s", frame_type_name(c->h.type),
                     c->state == CS_READY ? "not sealed" : "sealed before the handshake");
    if (rc) { conn_close(v, ci, err_text(&e, rc)); return 0; }
    c->npay = c->nmac = 0;
    c->pay = vm_buf_get(v, c->h.len, &c->paycap);
    if (!c->pay) { conn_close(v, ci, "out of memory"); return 0; }
    return 1;
}

static void on_readable(vm *v, int ci)
{
    for (int rounds = 0; rounds < 256; rounds++) {
        vconn *c = &v->conns[ci];
        if (c->closed || c->paused) return;
        ssize_t r;
        if (c->nhdr < FRAME_HDR) r = read(c->fd, c->hdr + c->nhdr, FRAME_HDR - c->nhdr);
        else if (c->npay < c->h.len) r = read(c->fd, c->pay + c->npay, c->h.len - c->npay);
        else r = read(c->fd, c->mac + c->nmac, SEAL_MAC - c->nmac);
        if (r == 0) { conn_close(v, ci, "end of file"); return; }
        if (r < 0) {
            if (errno == EINTR) continue;
            if (errno != EAGAIN && errno != EWOULDBLOCK) conn_close(v, ci, strerror(errno));
            return;
        }
        if (c->nhdr < FRAME_HDR) {
            if ((c->nhdr += (size_t)r) < FRAME_HDR) continue;
            if (!got_header(v, ci)) return;
        } else if (c->npay < c->h.len) {
            c->npay += (size_t)r;
        } else {
            c->nmac += (size_t)r;
        }
        int sealed = c->h.flags & FRAME_F_SEALED;
        if (c->npay == c->h.len && (!sealed || c->nmac == SEAL_MAC)) {
            if (sealed && !seal_check(&c->sl.rx, c->hdr, c->pay, c->h.len, c->mac)) {
                conn_close(v, ci, "a frame with a wrong MAC (forged, replayed or reordered)");
                return;
            }
            uint8_t *p = c->pay;
            c->pay = NULL;
            c->nhdr = 0;
            size_t len = c->h.len;
            int rc = on_frame(v, ci, p);
            if (rc) { conn_close(v, ci, err_str(rc)); return; }
            /* After a big frame let the receiver consume it, so its buffer is recycled
             * instead of the next big one needing fresh memory. */
            if (len >= VM_BUF_CACHE_MIN) return;
        }
    }
}

static void on_writable(vm *v, int ci)
{
    vconn *c = &v->conns[ci];
    if (c->closed) return;
    while (c->qhead && (c->state == CS_READY || c->qhead->hs)) {
        outitem *it = c->qhead;
        if (it->needmac) {   /* sealed in the order frames go out, which is the queue's */
            seal_mac(&c->sl.tx, it->hdr, it->pl[0], it->npl[0], it->pl[1], it->npl[1], it->mac);
            it->needmac = 0;
        }
        int rc = sock_writev_some(c->fd, &it->cur, &it->ncur, NULL);
        if (rc == MURAL_EAGAIN) return;
        if (rc) { conn_close(v, ci, err_str(rc)); return; }
        c->qhead = it->next;
        if (!c->qhead) c->qtail = NULL;
        if (it->autofree) free_item(it); else it->done = 1;
    }
    want_write(v, ci);
}

/* The auth timer: drops peers that did not authenticate in time; re-arms while any wait. */
static int on_auth_timer(ev_loop *l, long long id, void *ud)
{
    (void)l; (void)id;
    vm *v = ud;
    double now = clock_now(), next = -1;
    for (int i = 0; i < v->nconn; i++) {
        vconn *c = &v->conns[i];
        if (c->closed || c->state != CS_WAIT_AUTH) continue;
        double left = c->since + VM_AUTH_TIMEOUT - now;
        if (left <= 0) conn_close(v, i, "no authentication in time");
        else if (next < 0 || left < next) next = left;
    }
    if (next < 0) { v->auth_timer = -1; return EV_NOMORE; }
    return (int)(next * 1000) + 1;
}

/* The address part of an ip:port. */
static size_t addr_len(const char *from)
{
    const char *colon = strrchr(from, ':');
    return colon ? (size_t)(colon - from) : strlen(from);
}

/* Makes room for one more unauthenticated connection from `from`: the oldest of its address
 * goes beyond VM_PREAUTH_PER_ADDR, the oldest of all beyond VM_MAX_PREAUTH. */
static void preauth_room(vm *v, const char *from)
{
    size_t al = addr_len(from);
    for (int pass = 0; pass < 2; pass++) {
        int n = 0, oldest = -1;
        for (int i = 0; i < v->nconn; i++) {
            vconn *c = &v->conns[i];
            if (c->closed || c->state != CS_WAIT_AUTH) continue;
            if (pass == 0 && (addr_len(c->from) != al || strncmp(c->from, from, al) != 0)) continue;
            n++;
            if (oldest < 0 || c->since < v->conns[oldest].since) oldest = i;
        }
        int cap = pass == 0 ? (v->preauth_per_addr > 0 ? v->preauth_per_addr : VM_PREAUTH_PER_ADDR)
                            : (v->max_preauth > 0 ? v->max_preauth : VM_MAX_PREAUTH);
        if (n >= cap)
            conn_close(v, oldest, pass == 0
                                      ? "too many unauthenticated connections from its address"
                                      : "too many unauthenticated connections");
    }
}

static void on_accept(ev_loop *l, int lfd, void *ud, int mask)
{
    (void)l; (void)lfd; (void)mask;
    vm *v = ud;
    int fd;
    char from[48];
    if (sock_accept(v->lfd, &fd, from, sizeof from, NULL) != 0) return;
    preauth_room(v, from);
    int ci = vmc_add(v, fd, CK_PEER, CS_WAIT_AUTH, 0);
    if (ci < 0) { close(fd); return; }
    vconn *c = &v->conns[ci];
    c->since = clock_now();
    snprintf(c->from, sizeof c->from, "%s", from);
    if (v->auth_timer < 0)
        v->auth_timer = ev_add_timer(v->loop, (long long)(VM_AUTH_TIMEOUT * 1000), on_auth_timer, v);
    if (auth_random(c->na, sizeof c->na, NULL) != 0 ||
        vmc_queue(v, ci, FRAME_PCHAL, 0, v->tid, 0, c->na, sizeof c->na, NULL, 0, 1, NULL))
        conn_close(v, ci, "cannot challenge");
}

static void on_event(ev_loop *l, int fd, void *ud, int mask)
{
    (void)l;
    vm *v = ud;
    int ci = conn_of(v, fd);
    if (ci < 0) return;
    if (mask & EV_WRITABLE) on_writable(v, ci);
    else on_readable(v, ci);
}

int vmc_pump(vm *v, double timeout)
{
    int ms = timeout < 0 ? -1 : (int)(timeout * 1000 + 0.999);
    v->pass++;
    trim(v);
    int rc = ev_run_once(v->loop, ms);
    if (rc == MURAL_EINVAL)
        return vm_set_err(v, MURAL_EINVAL, "the task library was called from its own callback");
    if (rc < 0) return vm_set_err(v, rc, "poll failed");
    if (v->hooks.idle) v->hooks.idle(v);   /* the launcher: spawns asked for by tasks */
    return 0;
}

int vmc_wait_item(vm *v, int ci, outitem *it)
{
    /* Try to write straight away: most small frames go out without a poll. */
    on_writable(v, ci);
    while (!it->done) {
        int rc = vmc_pump(v, 1.0);
        if (rc) return rc;
    }
    int rc = it->done < 0 ? it->done : 0;
    mem_free(it);
    return rc;
}

vreply *vm_reply_new(vm *v, int ci)
{
    vreply *r = mem_calloc(1, sizeof *r);
    if (!r) return NULL;
    r->ci = ci;
    r->id = vm_new_id(v);
    r->next = v->replies;
    v->replies = r;
    return r;
}

int vm_reply_wait(vm *v, vreply *r, int ci, int reply_type, double timeout)
{
    double end = clock_now() + timeout;
    int rc = 0;
    while (!r->got) {
        if (ci >= 0 && v->conns[ci].closed) { rc = MURAL_EPEER; break; }
        /* A local reply (the launcher's own group call) waits on frames from the tasks,
         * which are not read while the receive queue is full. */
        if (ci < 0 && vmq_full(v)) {
            rc = vm_set_err(v, MURAL_ELIMIT, "receive queue full (%zu bytes)", v->qbytes);
            break;
        }
        double left = end - clock_now();
        if (timeout >= 0 && left <= 0) { rc = MURAL_ETIMEDOUT; break; }
        if ((rc = vmc_pump(v, timeout < 0 || left > 1 ? 1.0 : left)) != 0) break;
    }
    if (rc == 0 && r->type != reply_type) rc = MURAL_EPROTO;
    for (vreply **pp = &v->replies; *pp; pp = &(*pp)->next)
        if (*pp == r) { *pp = r->next; break; }
    return rc;
}

void vm_reply_free(vreply *r)
{
    if (!r) return;
    mem_free(r->data);
    mem_free(r);
}

int vm_request(vm *v, int ci, int type, const void *p, size_t n, int reply_type, double timeout,
               vreply **out)
{
    vreply *r = vm_reply_new(v, ci);
    if (!r) return MURAL_ENOMEM;
    int rc = vmc_queue(v, ci, type, r->id, v->tid, 0, p, n, NULL, 0, 1, NULL);
    if (!rc) {
        on_writable(v, ci);
        rc = vm_reply_wait(v, r, ci, reply_type, timeout);
    } else {
        vm_reply_wait(v, r, ci, reply_type, 0);   /* unlinks it */
    }
    if (rc) { vm_reply_free(r); return rc; }
    *out = r;
    return 0;
}

/* close_all's reader: drops what arrives until end of file, then closes. */
static void on_drain(ev_loop *l, int fd, void *ud, int mask)
{
    (void)mask;
    vm *v = ud;
    char junk[65536];
    ssize_t r = read(fd, junk, sizeof junk);
    if (r > 0 || (r < 0 && (errno == EAGAIN || errno == EINTR))) return;
    int ci = conn_of(v, fd);
    ev_del_file(l, fd, EV_READABLE | EV_WRITABLE);
    if (ci < 0) return;
    vconn *c = &v->conns[ci];
    v->fdci[fd] = -1;
    close(c->fd);
    c->fd = -1;
    c->closed = 1;
    mem_free(c->pay);
    c->pay = NULL;
    for (outitem *it = c->qhead, *nx; it; it = nx) { nx = it->next; free_item(it); }
    c->qhead = c->qtail = NULL;
    v->draining--;
}

static void close_all(vm *v, double flush_timeout)
{
    double end = clock_now() + flush_timeout;
    for (;;) {
        int pending = 0;
        for (int i = 0; i < v->nconn; i++)
            if (!v->conns[i].closed && v->conns[i].qhead) pending = 1;
        if (!pending || clock_now() >= end) break;
        vmc_pump(v, 0.05);
    }
    /* Graceful close: send FIN, then read (and drop) until the peer closes too.  Closing a
     * socket with unread data (a late DEAD notice, say) makes the kernel send RST, and an RST
     * can destroy our last message still unread in the peer's receive queue. */
    v->draining = 0;
    if (v->auth_timer >= 0) ev_del_timer(v->loop, v->auth_timer);
    v->auth_timer = -1;
    for (int i = 0; i < v->nconn; i++) {
        vconn *c = &v->conns[i];
        if (c->closed) continue;
        shutdown(c->fd, SHUT_WR);
        ev_del_file(v->loop, c->fd, EV_WRITABLE);
        ev_add_file(v->loop, c->fd, EV_READABLE, on_drain, v);
        v->draining++;
    }
    if (v->lfd >= 0) ev_del_file(v->loop, v->lfd, EV_READABLE);
    end = clock_now() + (v->launcher ? 0.5 : 2.0);
    for (double left; v->draining > 0 && (left = end - clock_now()) > 0;)
        if (ev_run_once(v->loop, (int)(left * 1000) + 1) < 0) break;
    for (int i = 0; i < v->nconn; i++) {
        vconn *c = &v->conns[i];
        if (c->closed) continue;
        close(c->fd);
        mem_free(c->pay);
        for (outitem *it = c->qhead, *nx; it; it = nx) { nx = it->next; free_item(it); }
    }
    mem_free(v->conns);
    v->conns = NULL;
    v->nconn = v->cconn = 0;
    if (v->lfd >= 0) close(v->lfd);
    v->lfd = -1;
}

void vmc_destroy(vm *v, double flush_timeout)
{
    if (v->hooks.fini) v->hooks.fini(v);   /* the launcher: BYE queued, its state freed */
    v->hooks = (vm_hooks){ 0 };
    close_all(v, flush_timeout);
    vmq_free_all(v);
    for (vreply *r = v->replies, *nx; r; r = nx) { nx = r->next; vm_reply_free(r); }
    ev_destroy(v->loop);
    void *owned[] = { v->peers, v->hosts, v->fdci, v };
    for (size_t i = 0; i < sizeof owned / sizeof *owned; i++) mem_free(owned[i]);
}
