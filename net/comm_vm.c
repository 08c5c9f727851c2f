/* net/comm.h over net/task.h.  Payloads go with vm_sendv straight from the caller's buffer
 * (no copy); received messages for tags nobody waits for yet are parked in a FIFO. */
#include "net/comm_vm.h"
#include "core/clock.h"
#include "core/mem.h"
#include "net/task.h"

#include <string.h>

typedef struct parked { vm_msg *m; int rank; struct parked *next; } parked;

typedef struct vcomm {
    comm           base;
    vm            *ses;           /* the task library's session (not owned) */
    int           *tids;
    unsigned char *dead, *told, *drained;
    parked        *head, *tail;
    int            tag_base;      /* epoch: tags on the wire are tag + base (0: no epoch) */
} vcomm;

static int rank_of(const vcomm *v, int tid)
{
    for (int r = 0; r < v->base.size; r++)
        if (v->tids[r] == tid) return r;
    return -1;
}

static int vsend(comm *c, int dest, int tag, const void *buf, size_t len)
{
    vcomm *v = (vcomm *)c;
    if (v->dead[dest]) return MURAL_EPEER;
    vm_initsend(v->ses);
    return vm_sendv(v->ses, v->tids[dest], tag + v->tag_base, buf, len);
}

/* Takes the oldest parked message matching (src, tag). */
static vm_msg *unpark(vcomm *v, int src, int tag, int *from)
{
    for (parked **pp = &v->head, *prev = NULL; *pp; prev = *pp, pp = &(*pp)->next) {
        parked *p = *pp;
        if (p->m->tag != tag || (src != COMM_ANY && p->rank != src)) continue;
        *pp = p->next;
        if (v->tail == p) v->tail = prev;
        vm_msg *m = p->m;
        *from = p->rank;
        mem_free(p);
        return m;
    }
    return NULL;
}

static int park(vcomm *v, vm_msg *m, int rank)
{
    parked *p = mem_alloc(sizeof *p);
    if (!p) { vm_msg_free(v->ses, m); return MURAL_ENOMEM; }
    p->m = m; p->rank = rank; p->next = NULL;
    if (v->tail) v->tail->next = p;
    else v->head = p;
    v->tail = p;
    return 0;
}

static int dead_source(vcomm *v, int src)
{
    if (src != COMM_ANY) return v->dead[src] ? src : -1;
    for (int r = 0; r < v->base.size; r++)
        if (r != v->base.rank && v->dead[r] && !v->told[r]) {
            v->told[r] = 1;
            return r;
        }
    return -1;
}

static int deliver(vm *ses, vm_msg *m, void **buf, size_t *len)
{
    *len = m->len;
    *buf = NULL;
    if (m->len) {
        *buf = mem_alloc(m->len);
        if (!*buf) { vm_msg_free(ses, m); return MURAL_ENOMEM; }
        memcpy(*buf, m->rd.p, m->len);
    }
    vm_msg_free(ses, m);
    return 0;
}

/* Handles one message from the task library: a death notice marks its rank dead; a message
 * from one of our ranks is parked; anything else is dropped.  0 or MURAL_ENOMEM. */
static int take(vcomm *v, vm_msg *m)
{
    if (m->tag == COMM_VM_NOTIFY_TAG) {
        int32_t tid = 0;
        wire_get_i32(&m->rd, &tid, NULL);
        int r = rank_of(v, tid);
        if (r >= 0) v->dead[r] = 1;
        vm_msg_free(v->ses, m);
        return 0;
    }
    int r = rank_of(v, m->src);
    if (r < 0) { vm_msg_free(v->ses, m); return 0; }            /* not one of ours */
    if (v->tag_base) {                      /* an earlier epoch's (or no epoch's): stale */
        if (m->tag < v->tag_base || m->tag - v->tag_base >= COMM_VM_EPOCH_SPAN) {
            vm_msg_free(v->ses, m);
            return 0;
        }
        m->tag -= v->tag_base;
    }
    return park(v, m, r);
}

/* Reads and parks everything that arrives within a short grace period. */
static void drain(vcomm *v)
{
    double until = clock_now() + 0.2;
    for (;;) {
        double left = until - clock_now();
        vm_msg *m;
        if (left <= 0 || vm_recv(v->ses, VM_ANY, VM_ANY, left, &m) != 0) return;
        if (take(v, m) != 0) return;
    }
}

static int vrecv(comm *c, int src, int tag, double timeout, void **buf, size_t *len, int *from)
{
    vcomm *v = (vcomm *)c;
    double until = timeout >= 0 ? clock_now() + timeout : 0;
    for (;;) {
        vm_msg *m = unpark(v, src, tag, from);
        if (m) return deliver(v->ses, m, buf, len);
        int gone = dead_source(v, src);
        if (gone >= 0 && !v->drained[gone]) {
            /* The death notice comes through the daemon, the dead task's last messages over
             * its own connection: read what is already there before reporting the death,
             * so a task's final error message is not lost. */
            v->drained[gone] = 1;
            if (src == COMM_ANY) v->told[gone] = 0;
            drain(v);
            continue;
        }
        if (gone >= 0) { *from = gone; return MURAL_EPEER; }
        double left = -1;
        if (timeout >= 0) {
            left = until - clock_now();
            if (left <= 0) return MURAL_ETIMEDOUT;
        }
        int rc = vm_recv(v->ses, VM_ANY, VM_ANY, left, &m);
        if (rc == MURAL_ETIMEDOUT) return rc;
        if (rc) return rc;            /* the launcher is gone, or worse */
        if ((rc = take(v, m)) != 0) return rc;
    }
}

static int valive(comm *c, int rank) { return !((vcomm *)c)->dead[rank]; }

static void vdestroy(comm *c)
{
    vcomm *v = (vcomm *)c;
    for (parked *p = v->head, *n; p; p = n) {
        n = p->next;
        vm_msg_free(v->ses, p->m);
        mem_free(p);
    }
    mem_free(v->tids);
    mem_free(v->dead);
    mem_free(v->told);
    mem_free(v->drained);
    mem_free(v);
}

static const comm_ops vm_ops = { "vm", vsend, vrecv, vdestroy, valive };

int comm_vm_create(vm *ses, const int *tids, int n, int rank, double timeout, comm **out)
{
    return comm_vm_create_epoch(ses, tids, n, rank, timeout, 0, out);
}

int comm_vm_create_epoch(vm *ses, const int *tids, int n, int rank, double timeout, int epoch,
                         comm **out)
{
    *out = NULL;
    if (!ses || n < 1 || rank < 0 || rank >= n || !tids || epoch < 0 || epoch > COMM_VM_EPOCH_MAX)
        return MURAL_EINVAL;
    vcomm *v = mem_calloc(1, sizeof *v);
    if (!v) return MURAL_ENOMEM;
    v->ses = ses;
    v->tids = mem_alloc_array((size_t)n, sizeof *v->tids);
    v->dead = mem_calloc((size_t)n, 1);
    v->told = mem_calloc((size_t)n, 1);
    v->drained = mem_calloc((size_t)n, 1);
    if (!v->tids || !v->dead || !v->told || !v->drained) { vdestroy(&v->base); return MURAL_ENOMEM; }
    memcpy(v->tids, tids, (size_t)n * sizeof *tids);
    v->base.ops = &vm_ops;
    v->base.rank = rank;
    v->base.size = n;
    v->base.timeout = timeout;
    v->tag_base = epoch * COMM_VM_EPOCH_SPAN;
    int rc = vm_notify(v->ses, VM_NOTIFY_EXIT, COMM_VM_NOTIFY_TAG, tids, n);
    if (rc) { vdestroy(&v->base); return rc; }
    *out = &v->base;
    return 0;
}

int comm_vm_share(vm *ses, const int *tids, int n, int tag)
{
    for (int r = 1; r < n; r++) {
        wire_buf *b = vm_initsend(ses);
        wire_put_i32(b, n);
        for (int k = 0; k < n; k++) wire_put_i32(b, tids[k]);
        int rc = vm_send(ses, tids[r], tag);
        if (rc) return rc;
    }
    return 0;
}

int comm_vm_accept(vm *ses, int tag, double timeout, comm **out)
{
    *out = NULL;
    vm_msg *m;
    int rc = vm_recv(ses, VM_LAUNCHER_TID, tag, timeout, &m);
    if (rc) return rc;
    int32_t n = 0;
    rc = wire_get_i32(&m->rd, &n, NULL);
    if (rc || n < 1 || n > 65536) { vm_msg_free(ses, m); return MURAL_EPROTO; }
    int *tids = mem_alloc_array((size_t)n, sizeof *tids);
    if (!tids) { vm_msg_free(ses, m); return MURAL_ENOMEM; }
    int me = -1;
    for (int k = 0; k < n && !rc; k++) {
        int32_t t;
        rc = wire_get_i32(&m->rd, &t, NULL);
        tids[k] = t;
        if (t == vm_mytid(ses)) me = k;
    }
    vm_msg_free(ses, m);
    if (!rc && me < 0) rc = MURAL_EPROTO;
    if (!rc) rc = comm_vm_create(ses, tids, n, me, timeout, out);
    mem_free(tids);
    return rc ? (rc == MURAL_ETRUNC ? MURAL_EPROTO : rc) : 0;
}
