/* The task library's public core: joining a session as a task, identity, ending a session,
 * the send buffer, send/multicast/receive/probe, and finding (or opening) the direct
 * connection to a peer.  Below it: task_conn.c only. */
#include "net/task_int.h"

#include <errno.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

#include "core/clock.h"
#include "core/mem.h"
#include "net/sock.h"

#define VM_CONNECT_TIMEOUT 10.0

const char *vm_error(const vm *v)
{
    return !v ? "no session" : v->err.code ? err_text(&v->err, v->err.code) : "";
}
int vm_mytid(const vm *v) { return v ? (int)v->tid : MURAL_EINVAL; }
int vm_parent(const vm *v) { return v ? (int)v->parent : MURAL_EINVAL; }

int vm_address(const vm *v, char *ip, size_t cap, int *port)
{
    if (!v) return MURAL_EINVAL;
    if (ip && cap) snprintf(ip, cap, "%s", v->myip);
    if (port) *port = v->myport;
    return 0;
}

int vm_config(const vm *v, const vm_host **hosts, int *n)
{
    if (!v) return MURAL_EINVAL;
    if (hosts) *hosts = v->hosts;
    if (n) *n = v->nhosts;
    return 0;
}

/* Reads the task's two keys (peer, own) from the pipe its daemon left open at fd. */
static int read_keys(vm *v, const char *fdtext)
{
    char *end;
    long fd = strtol(fdtext, &end, 10);
    if (*fdtext == 0 || *end || fd < 0 || fd > 1 << 20)
        return vm_set_err(v, MURAL_EFORMAT, "MURAL_KEYFD malformed");
    uint8_t keys[2 * SEAL_KEY];
    size_t got = 0;
    while (got < sizeof keys) {
        ssize_t r = read((int)fd, keys + got, sizeof keys - got);
        if (r < 0 && errno == EINTR) continue;
        if (r <= 0) break;
        got += (size_t)r;
    }
    close((int)fd);
    if (got != sizeof keys) return vm_set_err(v, MURAL_EAUTH, "no keys from the daemon");
    memcpy(v->key, keys, SEAL_KEY);
    memcpy(v->own, keys + SEAL_KEY, SEAL_KEY);
    memset(keys, 0, sizeof keys);
    return 0;
}

/* Everything of vm_attach after the handle exists; on failure the caller ends the session. */
static int attach(vm *v)
{
    const char *tid = getenv("MURAL_TID"), *par = getenv("MURAL_PARENT");
    const char *ses = getenv("MURAL_SESSION"), *keyfd = getenv("MURAL_KEYFD");
    const char *nh = getenv("MURAL_NHOSTS");
    if (!tid || !ses || !keyfd) return vm_set_err(v, MURAL_ENOENT, "not started by murald (no MURAL_TID)");
    int rc = read_keys(v, keyfd);
    if (rc) return rc;
    v->tid = (uint32_t)strtoul(tid, NULL, 10);
    v->parent = par ? (uint32_t)strtoul(par, NULL, 10) : VM_LAUNCHER_TID;
    v->nhosts = nh ? atoi(nh) : 0;
    if (v->nhosts < 0 || v->nhosts > HOSTFILE_MAX_HOSTS) v->nhosts = 0;
    char host[64];
    const char *colon = strrchr(ses, ':');
    if (!colon || colon == ses || (size_t)(colon - ses) >= sizeof host || v->tid == 0)
        return vm_set_err(v, MURAL_EFORMAT, "MURAL_SESSION or MURAL_TID malformed");
    memcpy(host, ses, (size_t)(colon - ses));
    host[colon - ses] = 0;
    /* Tasks know how many hosts there are, not their names (vm_config). */
    if (v->nhosts && !(v->hosts = mem_calloc((size_t)v->nhosts, sizeof *v->hosts)))
        return vm_set_err(v, MURAL_ENOMEM, "out of memory");
    for (int h = 0; h < v->nhosts; h++) v->hosts[h].alive = 1;
    int fd;
    rc = sock_connect(host, atoi(colon + 1), VM_CONNECT_TIMEOUT, &fd, &v->err);
    if (rc) return rc;
    if ((rc = sock_local(fd, v->myip, sizeof v->myip, NULL, &v->err)) != 0 ||
        (rc = vmc_listen(v, v->myip, 64)) != 0) {
        close(fd);
        return rc;
    }
    int ci = vmc_add(v, fd, CK_PEER, CS_WAIT_CHAL, VM_LAUNCHER_TID);
    vpeer *p = ci >= 0 ? vm_peer(v, VM_LAUNCHER_TID, 1) : NULL;
    if (!p) { if (ci < 0) close(fd); return vm_set_err(v, MURAL_ENOMEM, "out of memory"); }
    p->nopen = 1;
    p->send_conn = ci;
    v->launcher_conn = ci;
    double end = clock_now() + VM_CONNECT_TIMEOUT;
    while (v->conns[ci].state != CS_READY) {
        if (v->conns[ci].closed || clock_now() > end)
            return vm_set_err(v, MURAL_EAUTH, "the launcher did not accept this task, or did "
                              "not prove it is the launcher");
        if ((rc = vmc_pump(v, 0.2)) != 0) return rc;
    }
    return 0;
}

int vm_attach(vm **out, mural_error *e)
{
    *out = NULL;
    vm *v = vmc_create();
    if (!v) return err_set(e, MURAL_ENOMEM, "out of memory");
    int rc = attach(v);
    if (rc) {
        if (e) { *e = v->err; e->code = rc; }
        vm_exit(v);
        return rc;
    }
    *out = v;
    return 0;
}

void vm_exit(vm *v)
{
    if (!v) return;
    wire_buf_fini(&v->sbuf);
    vmc_destroy(v, 2.0);
}

wire_buf *vm_initsend(vm *v)
{
    wire_buf_reset(&v->sbuf);
    return &v->sbuf;
}

/* The connection to send to tid on, opening one if needed (see task_int.h on FIFO order). */
static int conn_for(vm *v, uint32_t tid, int *out)
{
    vpeer *p = vm_peer(v, tid, 1);
    if (!p) return MURAL_ENOMEM;
    for (;;) {
        if (p->send_conn >= 0 && !v->conns[p->send_conn].closed) { *out = p->send_conn; return 0; }
        if (vm_peer_dead(v, tid)) return vm_set_err(v, MURAL_EPEER, "task t%x is dead", tid);
        if (!v->launcher) break;
        /* Launcher: every task connects to us; wait until this one has. */
        if (p->host < 0) return vm_set_err(v, MURAL_ENOENT, "no task t%x in this session", tid);
        int rc = vmc_pump(v, 0.5);
        if (rc) return rc;
        p = vm_peer(v, tid, 0);
    }
    wire_buf b;
    wire_buf_init(&b);
    wire_put_u32(&b, tid);
    vreply *r = NULL;
    int rc = b.err ? b.err : vm_request(v, v->launcher_conn, FRAME_LOOKUP, b.data, b.len,
                                        FRAME_ADDR, -1, &r);
    wire_buf_fini(&b);
    if (rc) return vm_set_err(v, rc == MURAL_EPEER ? MURAL_EPEER : rc, "lookup of t%x failed", tid);
    wire_reader rd;
    wire_reader_init(&rd, r->data, r->len);
    uint32_t t, port = 0;
    int32_t st;
    char ip[64];
    if (wire_get_u32(&rd, &t, NULL) || wire_get_i32(&rd, &st, NULL) ||
        wire_get_str(&rd, ip, sizeof ip, NULL) || wire_get_u32(&rd, &port, NULL))
        st = MURAL_EPROTO;
    vm_reply_free(r);
    p = vm_peer(v, tid, 1);
    if (st == MURAL_EPEER) p->announced = 1;
    if (st) return vm_set_err(v, st, "task t%x: %s", tid, err_str(st));
    if (p->send_conn >= 0 && !v->conns[p->send_conn].closed) { *out = p->send_conn; return 0; }
    int fd;
    if ((rc = sock_connect(ip, (int)port, VM_CONNECT_TIMEOUT, &fd, &v->err)) != 0) {
        return vm_set_err(v, vm_peer_dead(v, tid) ? MURAL_EPEER : rc, "connect to t%x: %s", tid,
                          v->err.msg);
    }
    int ci = vmc_add(v, fd, CK_PEER, CS_WAIT_CHAL, tid);
    if (ci < 0) { close(fd); return ci; }
    p = vm_peer(v, tid, 1);
    p->nopen++;
    p->send_conn = ci;
    *out = ci;
    return 0;
}

static int send_to(vm *v, uint32_t tid, int tag, const void *extra, size_t extra_len)
{
    if (tid == v->tid) {
        size_t n = v->sbuf.len + extra_len;
        uint8_t *d = mem_alloc(n);
        if (!d) return MURAL_ENOMEM;
        if (v->sbuf.len) memcpy(d, v->sbuf.data, v->sbuf.len);
        if (extra_len) memcpy(d + v->sbuf.len, extra, extra_len);
        vm_enqueue_msg(v, tid, tag, d, n, n);
        return 0;
    }
    int ci = -1, rc = conn_for(v, tid, &ci);
    if (rc) return rc;
    outitem *it;
    rc = vmc_queue(v, ci, FRAME_MSG, tag, v->tid, tid, v->sbuf.data, v->sbuf.len, extra,
                   extra_len, 0, &it);
    if (rc) return rc;
    rc = vmc_wait_item(v, ci, it);
    return rc == MURAL_ECLOSED ? vm_set_err(v, MURAL_EPEER, "t%x went away during send", tid) : rc;
}

int vm_sendv(vm *v, int tid, int tag, const void *extra, size_t extra_len)
{
    if (!v || tid <= 0 || tag < 0) return vm_set_err(v, MURAL_EINVAL, "bad tid or tag");
    if (v->sbuf.err) return v->sbuf.err;
    return send_to(v, (uint32_t)tid, tag, extra, extra_len);
}

int vm_send(vm *v, int tid, int tag) { return vm_sendv(v, tid, tag, NULL, 0); }

int vm_mcast(vm *v, const int *tids, int n, int tag)
{
    int first = 0;
    for (int i = 0; i < n; i++) {
        if (tids[i] == (int)v->tid) continue;
        int rc = vm_send(v, tids[i], tag);
        if (rc && !first) first = rc;
    }
    return first;
}

typedef struct srctag { int src, tag; } srctag;

static int match_srctag(const vm_msg *m, const void *arg)
{
    const srctag *st = arg;
    return (st->src == VM_ANY || m->src == st->src) && (st->tag == VM_ANY || m->tag == st->tag);
}

int vm_wait_msg(vm *v, vm_match_fn *match, const void *arg, int src, double timeout, vm_msg **out)
{
    double end = clock_now() + timeout;
    for (;;) {
        vm_msg *m = vmc_take(v, match, arg, 1);
        if (m) { *out = m; return 0; }
        if (src != VM_ANY && vm_peer_dead(v, (uint32_t)src))
            return vm_set_err(v, MURAL_EPEER, "task t%x died", (unsigned)src);
        if (src == VM_ANY && !v->launcher && v->launcher_conn < 0)
            return vm_set_err(v, MURAL_EPEER, "the session ended");
        if (vmq_full(v) && (v->launcher || src != VM_LAUNCHER_TID))
            return vm_set_err(v, MURAL_ELIMIT, "receive queue full: %zu bytes of messages "
                              "nobody has received (limit %zu)", vm_queued(v), v->qlimit);
        double left = end - clock_now();
        if (timeout >= 0 && left <= 0)
            return timeout == 0 ? MURAL_EAGAIN : vm_set_err(v, MURAL_ETIMEDOUT, "receive timed out");
        int rc = vmc_pump(v, timeout < 0 || left > 1 ? 1.0 : left);
        if (rc) return rc;
    }
}

int vm_recv(vm *v, int src, int tag, double timeout, vm_msg **out)
{
    if (!v) return MURAL_EINVAL;
    srctag st = { src, tag };
    return vm_wait_msg(v, match_srctag, &st, src, timeout, out);
}

int vm_nrecv(vm *v, int src, int tag, vm_msg **out)
{
    if (!v) return MURAL_EINVAL;
    vmc_pump(v, 0);
    return vm_recv(v, src, tag, 0, out);
}

int vm_probe(vm *v, int src, int tag)
{
    if (!v) return 0;
    vmc_pump(v, 0);
    srctag st = { src, tag };
    return vmc_take(v, match_srctag, &st, 0) != NULL;
}

int vm_serve(vm *v, double timeout)
{
    if (!v) return MURAL_EINVAL;
    double end = clock_now() + timeout;
    int rc = 0;
    do rc = vmc_pump(v, timeout < 0 ? 1.0 : end - clock_now() > 0 ? end - clock_now() : 0);
    while (!rc && (timeout < 0 || clock_now() < end));
    return rc;
}
