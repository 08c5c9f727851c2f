/* The launcher's services to the tasks: name lookups (answered late if the task has not
 * connected yet), death reports (DEAD to every task, notifications to those who asked), and
 * groups with their barriers.  The state is kept here only (struct vsrv); tasks ask by
 * control frames, which task_launch.c hands to vms_frame.  Below it: task_conn.c only. */
#include "net/task_int.h"

#include <stdio.h>
#include <string.h>

#include "core/log.h"
#include "core/mem.h"

#define SRV_MAX_GROUP 256

typedef struct vlookup { int ci; int32_t id; uint32_t tid; } vlookup;
typedef struct vnotify { uint32_t watcher, target; int what, tag; } vnotify;
typedef struct vwait { uint32_t tid; int32_t id; } vwait;
typedef struct vgroup {
    char name[64];
    uint32_t mem[SRV_MAX_GROUP];   /* by instance; 0 = free */
    vwait wait[SRV_MAX_GROUP];
    int nwait;
} vgroup;

struct vsrv {
    vlookup *lk; int nlk, clk;
    vnotify *nt; int nnt, cnt;
    vgroup **gr; int ngr;
    int *host_alive;               /* per host: 0 once its daemon is lost */
};
typedef struct vsrv vsrv;

int vms_init(vm *v)
{
    v->srv = mem_calloc(1, sizeof *v->srv);
    if (!v->srv) return MURAL_ENOMEM;
    v->srv->host_alive = mem_alloc_array((size_t)v->nhosts + 1, sizeof(int));
    if (!v->srv->host_alive) return MURAL_ENOMEM;
    for (int h = 0; h < v->nhosts; h++) v->srv->host_alive[h] = 1;
    return 0;
}

void vms_free(vm *v)
{
    vsrv *s = v->srv;
    if (!s) return;
    for (int i = 0; i < s->ngr; i++) mem_free(s->gr[i]);
    void *owned[] = { s->gr, s->lk, s->nt, s->host_alive, s };
    for (size_t i = 0; i < sizeof owned / sizeof *owned; i++) mem_free(owned[i]);
    v->srv = NULL;
}

/* Queues a control frame to task tid over its connection (copying p). */
static void to_task(vm *v, uint32_t tid, int type, int32_t tag, uint32_t src, const void *p, size_t n)
{
    vpeer *pe = vm_peer(v, tid, 0);
    if (!pe || pe->send_conn < 0) return;
    vmc_queue(v, pe->send_conn, type, tag, src, tid, p, n, NULL, 0, 1, NULL);
}

static void deliver(vm *v, uint32_t watcher, int tag, uint32_t src, int32_t who, int kind, int code)
{
    wire_buf b;
    wire_buf_init(&b);
    wire_put_i32(&b, who);
    wire_put_i32(&b, kind);
    wire_put_i32(&b, code);
    if (!b.err) {
        if (watcher == v->tid) {
            uint8_t *d = mem_alloc(b.len);
            if (d) { memcpy(d, b.data, b.len); vm_enqueue_msg(v, src, tag, d, b.len, b.len); }
        } else {
            to_task(v, watcher, FRAME_MSG, tag, src, b.data, b.len);
        }
    }
    wire_buf_fini(&b);
}

static void answer_lookup(vm *v, int ci, int32_t id, uint32_t tid)
{
    vpeer *p = vm_peer(v, tid, 0);
    int32_t st = !p || p->host < 0 ? MURAL_ENOENT : p->announced ? MURAL_EPEER : 0;
    wire_buf b;
    wire_buf_init(&b);
    wire_put_u32(&b, tid);
    wire_put_i32(&b, st);
    wire_put_str(&b, st ? "" : p->ip);
    wire_put_u32(&b, st ? 0 : (uint32_t)p->port);
    if (!b.err && !v->conns[ci].closed)
        vmc_queue(v, ci, FRAME_ADDR, id, v->tid, v->conns[ci].peer, b.data, b.len, NULL, 0, 1, NULL);
    wire_buf_fini(&b);
}

static void lookups_for(vm *v, uint32_t tid)
{
    vsrv *s = v->srv;
    for (int i = 0; i < s->nlk;) {
        if (s->lk[i].tid == tid) {
            answer_lookup(v, s->lk[i].ci, s->lk[i].id, tid);
            s->lk[i] = s->lk[--s->nlk];
        } else {
            i++;
        }
    }
}

void vms_registered(vm *v, uint32_t tid) { if (v->srv) lookups_for(v, tid); }

static void group_reply(vm *v, uint32_t tid, int32_t id, int32_t result, const vgroup *g)
{
    wire_buf b;
    wire_buf_init(&b);
    wire_put_i32(&b, result);
    int n = 0;
    if (g) for (int i = 0; i < SRV_MAX_GROUP; i++) n += g->mem[i] != 0;
    wire_put_u32(&b, (uint32_t)n);
    if (g) for (int i = 0; i < SRV_MAX_GROUP; i++) if (g->mem[i]) wire_put_u32(&b, g->mem[i]);
    if (!b.err) {
        if (tid == v->tid) {
            uint8_t *d = mem_alloc(b.len);
            if (d) { memcpy(d, b.data, b.len); vm_store_reply(v, -1, id, FRAME_GREPLY, d, b.len); }
        } else {
            to_task(v, tid, FRAME_GREPLY, id, v->tid, b.data, b.len);
        }
    }
    wire_buf_fini(&b);
}

static void fail_barrier(vm *v, vgroup *g)
{
    for (int i = 0; i < g->nwait; i++) group_reply(v, g->wait[i].tid, g->wait[i].id, MURAL_EPEER, NULL);
    g->nwait = 0;
}

void vms_death(vm *v, uint32_t tid, int kind, int code)
{
    vsrv *s = v->srv;
    vpeer *p = vm_peer(v, tid, 1);
    if (!p || p->announced) return;
    p->announced = 1;
    p->kind = kind;
    p->code = code;
    log_debug("t%x died (kind %d, code %d)", tid, kind, code);
    uint8_t d[12];
    wire_be32_store(d, tid);
    wire_be32_store(d + 4, (uint32_t)kind);
    wire_be32_store(d + 8, (uint32_t)code);
    for (int i = 0; i < v->npeer; i++) {
        vpeer *q = &v->peers[i];
        if (q->tid != tid && !q->announced && q->send_conn >= 0)
            vmc_queue(v, q->send_conn, FRAME_DEAD, 0, v->tid, q->tid, d, sizeof d, NULL, 0, 1, NULL);
    }
    lookups_for(v, tid);
    for (int i = 0; i < s->ngr; i++) {
        vgroup *g = s->gr[i];
        int member = 0;
        for (int k = 0; k < SRV_MAX_GROUP; k++)
            if (g->mem[k] == tid) { g->mem[k] = 0; member = 1; }
        if (member && g->nwait) fail_barrier(v, g);
    }
    for (int i = 0; i < s->nnt;) {
        vnotify *n = &s->nt[i];
        if (n->what == VM_NOTIFY_EXIT && n->target == tid) {
            deliver(v, n->watcher, n->tag, tid, (int32_t)tid, kind, code);
            *n = s->nt[--s->nnt];
        } else {
            i++;
        }
    }
}

void vms_host_lost(vm *v, int host)
{
    vsrv *s = v->srv;
    if (host < 0 || host >= v->nhosts || !s) return;
    s->host_alive[host] = 0;
    for (int i = 0; i < v->npeer; i++)
        if (v->peers[i].host == host && !v->peers[i].announced)
            vms_death(v, v->peers[i].tid, VM_DEATH_HOST, 0);
    for (int i = 0; i < s->nnt;) {
        vnotify *n = &s->nt[i];
        if (n->what == VM_NOTIFY_HOST && n->target == (uint32_t)host) {
            deliver(v, n->watcher, n->tag, 0, host, VM_DEATH_HOST, 0);
            *n = s->nt[--s->nnt];
        } else {
            i++;
        }
    }
}

int vms_notify_local(vm *v, uint32_t watcher, int what, int tag, const int *list, int n)
{
    vsrv *s = v->srv;
    for (int i = 0; i < n; i++) {
        uint32_t t = (uint32_t)list[i];
        if (what == VM_NOTIFY_EXIT && vm_peer(v, t, 0) && vm_peer(v, t, 0)->announced) {
            vpeer *p = vm_peer(v, t, 0);
            deliver(v, watcher, tag, t, (int32_t)t, p->kind, p->code);
            continue;
        }
        if (what == VM_NOTIFY_HOST && (list[i] < 0 || list[i] >= v->nhosts)) continue;
        if (what == VM_NOTIFY_HOST && !s->host_alive[list[i]]) {
            deliver(v, watcher, tag, 0, list[i], VM_DEATH_HOST, 0);
            continue;
        }
        if (!GROW(s->nt, s->nnt, s->cnt)) return MURAL_ENOMEM;
        s->nt[s->nnt++] = (vnotify){ watcher, t, what, tag };
    }
    return 0;
}

static vgroup *group(vm *v, const char *name, int create)
{
    vsrv *s = v->srv;
    for (int i = 0; i < s->ngr; i++)
        if (!strcmp(s->gr[i]->name, name)) return s->gr[i];
    if (!create) return NULL;
    vgroup **ng = mem_realloc(s->gr, (size_t)(s->ngr + 1) * sizeof *ng);
    if (!ng) return NULL;
    s->gr = ng;
    vgroup *g = mem_calloc(1, sizeof *g);
    if (!g) return NULL;
    snprintf(g->name, sizeof g->name, "%s", name);
    s->gr[s->ngr++] = g;
    return g;
}

/* One group operation for task tid; the reply may come later (barrier). */
static void group_op(vm *v, uint32_t tid, int32_t id, int op, const char *name, int count)
{
    vgroup *g = group(v, name, op == 1);
    int n = 0, inst = -1;
    if (!g) { group_reply(v, tid, id, op == 1 ? MURAL_ENOMEM : op == 3 ? 0 : MURAL_ENOENT, NULL); return; }
    for (int i = 0; i < SRV_MAX_GROUP; i++) {
        n += g->mem[i] != 0;
        if (g->mem[i] == tid) inst = i;
    }
    switch (op) {
    case 1:
        if (inst < 0)
            for (int i = 0; i < SRV_MAX_GROUP && inst < 0; i++)
                if (!g->mem[i]) { g->mem[i] = tid; inst = i; }
        group_reply(v, tid, id, inst < 0 ? MURAL_ELIMIT : inst, NULL);
        break;
    case 2:
        if (inst >= 0) g->mem[inst] = 0;
        group_reply(v, tid, id, inst < 0 ? MURAL_ENOENT : 0, NULL);
        break;
    case 3: group_reply(v, tid, id, n, NULL); break;
    case 4:
        if (count <= 0 || count > SRV_MAX_GROUP || g->nwait >= SRV_MAX_GROUP) {
            group_reply(v, tid, id, MURAL_EINVAL, NULL);
            break;
        }
        g->wait[g->nwait++] = (vwait){ tid, id };
        if (g->nwait >= count) {
            for (int i = 0; i < g->nwait; i++) group_reply(v, g->wait[i].tid, g->wait[i].id, 0, NULL);
            g->nwait = 0;
        }
        break;
    case 5: group_reply(v, tid, id, n, g); break;
    default: group_reply(v, tid, id, MURAL_EINVAL, NULL);
    }
}

int vms_group_local(vm *v, int op, const char *name, int count, int32_t id)
{
    group_op(v, v->tid, id, op, name, count);
    return 0;
}

int vms_frame(vm *v, int ci, const frame_hdr *h, const uint8_t *p)
{
    vsrv *s = v->srv;
    vconn *c = &v->conns[ci];
    wire_reader r;
    wire_reader_init(&r, p, h->len);
    uint32_t tid, n;
    int32_t a, b;
    if (c->kind != CK_PEER) return MURAL_ENOENT;
    if (h->type == FRAME_LOOKUP) {
        if (wire_get_u32(&r, &tid, NULL)) return MURAL_EPROTO;
        vpeer *pe = vm_peer(v, tid, 0);
        if (pe && pe->host >= 0 && !pe->announced && !pe->registered) {
            if (!GROW(s->lk, s->nlk, s->clk)) return MURAL_ENOMEM;
            s->lk[s->nlk++] = (vlookup){ ci, h->tag, tid };
        } else {
            answer_lookup(v, ci, h->tag, tid);
        }
    } else if (h->type == FRAME_NOTIFY) {
        int list[256];
        if (wire_get_i32(&r, &a, NULL) || wire_get_i32(&r, &b, NULL) || wire_get_u32(&r, &n, NULL) || n > 256)
            return MURAL_EPROTO;
        for (uint32_t i = 0; i < n; i++) {
            uint32_t t;
            if (wire_get_u32(&r, &t, NULL)) return MURAL_EPROTO;
            list[i] = (int)t;
        }
        return vms_notify_local(v, c->peer, a, b, list, (int)n);
    } else if (h->type == FRAME_GROUP) {
        uint8_t op;
        char name[64];
        if (wire_get_u8(&r, &op, NULL) || wire_get_str(&r, name, sizeof name, NULL) ||
            wire_get_i32(&r, &a, NULL))
            group_reply(v, c->peer, h->tag, MURAL_EFORMAT, NULL);
        else
            group_op(v, c->peer, h->tag, op, name, a);
    } else {
        return MURAL_ENOENT;
    }
    return 0;
}
