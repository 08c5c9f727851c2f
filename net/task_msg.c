/* The task library's public core: joining a session as a task, identity, the send buffer,
 * send/multicast/receive/probe, and finding (or opening) the direct connection to a peer. */
#include "net/task_int.h"

#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

#include "core/clock.h"
#include "core/mem.h"
#include "net/sock.h"

#define VM_CONNECT_TIMEOUT 10.0

const char *vm_last_error(void) { return err_text(&vm_g.err, vm_g.err.code); }
int vm_mytid(void) { return vm_g.up ? (int)vm_g.tid : MURAL_EINVAL; }
int vm_parent(void) { return vm_g.up ? (int)vm_g.parent : MURAL_EINVAL; }

int vm_config(const vm_host **hosts, int *n)
{
    if (!vm_g.up) return MURAL_EINVAL;
    if (hosts) *hosts = vm_g.hosts;
    if (n) *n = vm_g.nhosts;
    return 0;
}

static int hexval(int c)
{
    if (c >= '0' && c <= '9') return c - '0';
    if (c >= 'a' && c <= 'f') return c - 'a' + 10;
    if (c >= 'A' && c <= 'F') return c - 'A' + 10;
    return -1;
}

int vm_attach(void)
{
    const char *tid = getenv("MURAL_TID"), *par = getenv("MURAL_PARENT");
    const char *ses = getenv("MURAL_SESSION"), *key = getenv("MURAL_KEY");
    const char *nh = getenv("MURAL_NHOSTS");
    if (vm_g.up) return vm_set_err(MURAL_EINVAL, "already in a session");
    if (!tid || !ses || !key) return vm_set_err(MURAL_ENOENT, "not started by murald (no MURAL_TID)");
    size_t kl = strlen(key);
    if (kl == 0 || kl % 2 || kl / 2 > sizeof vm_g.key)
        return vm_set_err(MURAL_EFORMAT, "MURAL_KEY malformed");
    for (size_t i = 0; i < kl / 2; i++) {
        int hi = hexval(key[2 * i]), lo = hexval(key[2 * i + 1]);
        if (hi < 0 || lo < 0) return vm_set_err(MURAL_EFORMAT, "MURAL_KEY malformed");
        vm_g.key[i] = (uint8_t)(hi << 4 | lo);
    }
    vm_g.klen = kl / 2;
    vm_g.tid = (uint32_t)strtoul(tid, NULL, 10);
    vm_g.parent = par ? (uint32_t)strtoul(par, NULL, 10) : VM_LAUNCHER_TID;
    vm_g.nhosts = nh ? atoi(nh) : 0;
    if (vm_g.nhosts < 0 || vm_g.nhosts > HOSTFILE_MAX_HOSTS) vm_g.nhosts = 0;
    char host[64];
    const char *colon = strrchr(ses, ':');
    if (!colon || colon == ses || (size_t)(colon - ses) >= sizeof host || vm_g.tid == 0)
        return vm_set_err(MURAL_EFORMAT, "MURAL_SESSION or MURAL_TID malformed");
    memcpy(host, ses, (size_t)(colon - ses));
    host[colon - ses] = 0;
    int fd, rc = sock_connect(host, atoi(colon + 1), VM_CONNECT_TIMEOUT, &fd, &vm_g.err);
    if (rc) return rc;
    if ((rc = sock_local(fd, vm_g.myip, sizeof vm_g.myip, NULL, &vm_g.err)) != 0 ||
        (rc = sock_listen(vm_g.myip, 0, 64, &vm_g.lfd, &vm_g.err)) != 0 ||
        (rc = sock_local(vm_g.lfd, NULL, 0, &vm_g.myport, &vm_g.err)) != 0) {
        close(fd);
        return rc;
    }
    sock_set_nonblock(vm_g.lfd, 1);
    int ci = vmc_add(fd, CK_PEER, CS_WAIT_CHAL, VM_LAUNCHER_TID);
    vpeer *p = ci >= 0 ? vm_peer(VM_LAUNCHER_TID, 1) : NULL;
    if (!p) { close(fd); return vm_set_err(MURAL_ENOMEM, "out of memory"); }
    p->nopen = 1;
    p->send_conn = ci;
    vm_g.launcher_conn = ci;
    wire_buf_init(&vm_g.sbuf);
    vm_g.up = 1;
    /* Tasks know how many hosts there are, not their names (vm_config). */
    if (vm_g.nhosts && !(vm_g.hosts = mem_calloc((size_t)vm_g.nhosts, sizeof *vm_g.hosts))) {
        vm_exit();
        return vm_set_err(MURAL_ENOMEM, "out of memory");
    }
    for (int h = 0; h < vm_g.nhosts; h++) vm_g.hosts[h].alive = 1;
    double end = clock_now() + VM_CONNECT_TIMEOUT;
    while (vm_g.conns[ci].state != CS_READY) {
        if (vm_g.conns[ci].closed || clock_now() > end) {
            vm_exit();
            return vm_set_err(MURAL_EAUTH, "launcher did not accept this task");
        }
        vmc_pump(0.2);
    }
    return 0;
}

void vm_exit(void)
{
    if (!vm_g.up) return;
    if (vm_g.launcher)
        for (int h = 0; h < vm_g.nhosts; h++)
            if (vm_g.daemon_conn[h] >= 0)
                vmc_queue(vm_g.daemon_conn[h], FRAME_BYE, 0, vm_g.tid, 0, NULL, 0, NULL, 0, 1, NULL);
    vm_close_all(2.0);
    for (vm_msg *m = vm_g.qhead, *nx; m; m = nx) { nx = m->next; vm_msg_free(m); }
    for (vreply *r = vm_g.replies, *nx; r; r = nx) { nx = r->next; vm_reply_free(r); }
    vms_free();
    vm_buf_drop_all();
    mem_free(vm_g.peers);
    wire_buf_fini(&vm_g.sbuf);
    hostfile_free(&vm_g.hf);
    mem_free(vm_g.hosts);
    mem_free(vm_g.daemon_conn);
    mem_free(vm_g.next_local);
    mem_free(vm_g.seen_ip);
    memset(&vm_g, 0, sizeof vm_g);
    vm_g.lfd = -1;
    vm_g.launcher_conn = -1;
}

int vm_halt(void)
{
    if (!vm_g.up) return vm_set_err(MURAL_EINVAL, "no session");
    if (!vm_g.launcher) return vm_set_err(MURAL_EUNSUP, "only the launcher can halt the daemons");
    for (int h = 0; h < vm_g.nhosts; h++)
        if (vm_g.daemon_conn[h] >= 0)
            vmc_queue(vm_g.daemon_conn[h], FRAME_HALT, 0, vm_g.tid, 0, NULL, 0, NULL, 0, 1, NULL);
    vm_exit();
    return 0;
}

wire_buf *vm_initsend(void)
{
    wire_buf_reset(&vm_g.sbuf);
    return &vm_g.sbuf;
}

/* The connection to send to tid on, opening one if needed (see task_int.h on FIFO order). */
static int conn_for(uint32_t tid, int *out)
{
    vpeer *p = vm_peer(tid, 1);
    if (!p) return MURAL_ENOMEM;
    for (;;) {
        if (p->send_conn >= 0 && !vm_g.conns[p->send_conn].closed) { *out = p->send_conn; return 0; }
        if (vm_peer_dead(tid)) return vm_set_err(MURAL_EPEER, "task t%x is dead", tid);
        if (!vm_g.launcher) break;
        /* Launcher: every task connects to us; wait until this one has. */
        if (p->host < 0) return vm_set_err(MURAL_ENOENT, "no task t%x in this session", tid);
        int rc = vmc_pump(0.5);
        if (rc) return rc;
        p = vm_peer(tid, 0);
    }
    wire_buf b;
    wire_buf_init(&b);
    wire_put_u32(&b, tid);
    vreply *r = NULL;
    int rc = b.err ? b.err : vm_request(vm_g.launcher_conn, FRAME_LOOKUP, b.data, b.len,
                                        FRAME_ADDR, -1, &r);
    wire_buf_fini(&b);
    if (rc) return vm_set_err(rc == MURAL_EPEER ? MURAL_EPEER : rc, "lookup of t%x failed", tid);
    wire_reader rd;
    wire_reader_init(&rd, r->data, r->len);
    uint32_t t, port = 0;
    int32_t st;
    char ip[64];
    if (wire_get_u32(&rd, &t, NULL) || wire_get_i32(&rd, &st, NULL) ||
        wire_get_str(&rd, ip, sizeof ip, NULL) || wire_get_u32(&rd, &port, NULL))
        st = MURAL_EPROTO;
    vm_reply_free(r);
    p = vm_peer(tid, 1);
    if (st == MURAL_EPEER) p->announced = 1;
    if (st) return vm_set_err(st, "task t%x: %s", tid, err_str(st));
    if (p->send_conn >= 0 && !vm_g.conns[p->send_conn].closed) { *out = p->send_conn; return 0; }
    int fd;
    if ((rc = sock_connect(ip, (int)port, VM_CONNECT_TIMEOUT, &fd, &vm_g.err)) != 0) {
        return vm_set_err(vm_peer_dead(tid) ? MURAL_EPEER : rc, "connect to t%x: %s", tid,
                          vm_g.err.msg);
    }
    int ci = vmc_add(fd, CK_PEER, CS_WAIT_CHAL, tid);
    if (ci < 0) { close(fd); return ci; }
    p = vm_peer(tid, 1);
    p->nopen++;
    p->send_conn = ci;
    *out = ci;
    return 0;
}

static int send_to(uint32_t tid, int tag, const void *extra, size_t extra_len)
{
    if (tid == vm_g.tid) {
        size_t n = vm_g.sbuf.len + extra_len;
        uint8_t *d = mem_alloc(n);
        if (!d) return MURAL_ENOMEM;
        if (vm_g.sbuf.len) memcpy(d, vm_g.sbuf.data, vm_g.sbuf.len);
        if (extra_len) memcpy(d + vm_g.sbuf.len, extra, extra_len);
        vm_enqueue_msg(tid, tag, d, n, n);
        return 0;
    }
    int ci = -1, rc = conn_for(tid, &ci);
    if (rc) return rc;
    outitem *it;
    rc = vmc_queue(ci, FRAME_MSG, tag, vm_g.tid, tid, vm_g.sbuf.data, vm_g.sbuf.len, extra,
                   extra_len, 0, &it);
    if (rc) return rc;
    rc = vmc_wait_item(ci, it);
    return rc == MURAL_ECLOSED ? vm_set_err(MURAL_EPEER, "t%x went away during send", tid) : rc;
}

int vm_sendv(int tid, int tag, const void *extra, size_t extra_len)
{
    if (!vm_g.up || tid <= 0 || tag < 0) return vm_set_err(MURAL_EINVAL, "bad tid or tag");
    if (vm_g.sbuf.err) return vm_g.sbuf.err;
    return send_to((uint32_t)tid, tag, extra, extra_len);
}

int vm_send(int tid, int tag) { return vm_sendv(tid, tag, NULL, 0); }

int vm_mcast(const int *tids, int n, int tag)
{
    int first = 0;
    for (int i = 0; i < n; i++) {
        if (tids[i] == (int)vm_g.tid) continue;
        int rc = vm_send(tids[i], tag);
        if (rc && !first) first = rc;
    }
    return first;
}

static vm_msg *take(int src, int tag, int remove)
{
    for (vm_msg **pp = &vm_g.qhead, *prev = NULL; *pp; prev = *pp, pp = &(*pp)->next) {
        vm_msg *m = *pp;
        if ((src != VM_ANY && m->src != src) || (tag != VM_ANY && m->tag != tag)) continue;
        if (remove) {
            *pp = m->next;
            if (vm_g.qtail == m) vm_g.qtail = prev;
            m->next = NULL;
        }
        return m;
    }
    return NULL;
}

int vm_recv(int src, int tag, double timeout, vm_msg **out)
{
    if (!vm_g.up) return MURAL_EINVAL;
    double end = clock_now() + timeout;
    for (;;) {
        vm_msg *m = take(src, tag, 1);
        if (m) { *out = m; return 0; }
        if (src != VM_ANY && vm_peer_dead((uint32_t)src))
            return vm_set_err(MURAL_EPEER, "task t%x died", (unsigned)src);
        if (src == VM_ANY && !vm_g.launcher && vm_g.launcher_conn < 0)
            return vm_set_err(MURAL_EPEER, "the session ended");
        double left = end - clock_now();
        if (timeout >= 0 && left <= 0)
            return timeout == 0 ? MURAL_EAGAIN : vm_set_err(MURAL_ETIMEDOUT, "receive timed out");
        int rc = vmc_pump(timeout < 0 || left > 1 ? 1.0 : left);
        if (rc) return rc;
    }
}

int vm_nrecv(int src, int tag, vm_msg **out)
{
    if (!vm_g.up) return MURAL_EINVAL;
    vmc_pump(0);
    return vm_recv(src, tag, 0, out);
}

int vm_probe(int src, int tag)
{
    if (!vm_g.up) return 0;
    vmc_pump(0);
    return take(src, tag, 0) != NULL;
}

void vm_msg_free(vm_msg *m)
{
    if (!m) return;
    vm_buf_put(m->data, m->cap);
    mem_free(m);
}

int vm_serve(double timeout)
{
    if (!vm_g.up) return MURAL_EINVAL;
    double end = clock_now() + timeout;
    int rc = 0;
    do rc = vmc_pump(timeout < 0 ? 1.0 : end - clock_now() > 0 ? end - clock_now() : 0);
    while (!rc && (timeout < 0 || clock_now() < end));
    return rc;
}
