/* The launcher's side of the session: connecting to the daemons, spawning and killing, and
 * the services tasks rely on: name lookups (answered late if the task has not connected yet),
 * death reports (DEAD to every task, notifications to those who asked), groups and barriers.
 * Group and notify state is kept here only; tasks ask by control frames. */
#include "net/task_int.h"

#include <stdio.h>
#include <string.h>
#include <unistd.h>

#include "core/log.h"
#include "core/mem.h"
#include "net/auth.h"
#include "net/daemon.h"
#include "net/sock.h"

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

/* A spawn a task asked for, run later by vms_idle (it needs the loop, so not from a frame
 * handler inside it). */
typedef struct vspawn {
    struct vspawn *next;
    uint32_t tid;
    int32_t id, host;
    uint32_t n, argc;
    char prog[256];
    char *argv[DAEMON_MAX_ARGS + 1];
} vspawn;

typedef struct vsrv {
    vspawn *sp, *sp_tail;
    int busy;
    vlookup *lk; int nlk, clk;
    vnotify *nt; int nnt, cnt;
    vgroup **gr; int ngr;
    int *placed;                   /* per host: tasks placed by vm_spawn */
} vsrv;

#define GROW(arr, n, cap) ((n) < (cap) || grow((void **)&(arr), &(cap), sizeof *(arr)) == 0)
static int grow(void **arr, int *cap, size_t sz)
{
    int nc = *cap ? *cap * 2 : 8;
    void *p = mem_realloc(*arr, (size_t)nc * sz);
    if (!p) return -1;
    *arr = p;
    *cap = nc;
    return 0;
}

int vms_init(void)
{
    vm_g.srv = mem_calloc(1, sizeof *vm_g.srv);
    if (!vm_g.srv) return MURAL_ENOMEM;
    vm_g.srv->placed = mem_calloc((size_t)vm_g.nhosts + 1, sizeof(int));
    return vm_g.srv->placed ? 0 : MURAL_ENOMEM;
}

void vms_free(void)
{
    vsrv *s = vm_g.srv;
    if (!s) return;
    for (vspawn *q = s->sp, *nx; q; q = nx) {
        nx = q->next;
        for (uint32_t i = 0; i < q->argc; i++) mem_free(q->argv[i]);
        mem_free(q);
    }
    for (int i = 0; i < s->ngr; i++) mem_free(s->gr[i]);
    mem_free(s->gr);
    mem_free(s->lk);
    mem_free(s->nt);
    mem_free(s->placed);
    mem_free(s);
    vm_g.srv = NULL;
}

/* Queues a control frame to task tid over its connection (copying p). */
static void to_task(uint32_t tid, int type, int32_t tag, uint32_t src, const void *p, size_t n)
{
    vpeer *pe = vm_peer(tid, 0);
    if (!pe || pe->send_conn < 0) return;
    vmc_queue(pe->send_conn, type, tag, src, tid, p, n, NULL, 0, 1, NULL);
}

static void deliver(uint32_t watcher, int tag, uint32_t src, int32_t who, int kind, int code)
{
    wire_buf b;
    wire_buf_init(&b);
    wire_put_i32(&b, who);
    wire_put_i32(&b, kind);
    wire_put_i32(&b, code);
    if (!b.err) {
        if (watcher == vm_g.tid) {
            uint8_t *d = mem_alloc(b.len);
            if (d) { memcpy(d, b.data, b.len); vm_enqueue_msg(src, tag, d, b.len, b.len); }
        } else {
            to_task(watcher, FRAME_MSG, tag, src, b.data, b.len);
        }
    }
    wire_buf_fini(&b);
}

static void answer_lookup(int ci, int32_t id, uint32_t tid)
{
    vpeer *p = vm_peer(tid, 0);
    int32_t st = !p || p->host < 0 ? MURAL_ENOENT : p->announced ? MURAL_EPEER : 0;
    wire_buf b;
    wire_buf_init(&b);
    wire_put_u32(&b, tid);
    wire_put_i32(&b, st);
    wire_put_str(&b, st ? "" : p->ip);
    wire_put_u32(&b, st ? 0 : (uint32_t)p->port);
    if (!b.err && !vm_g.conns[ci].closed)
        vmc_queue(ci, FRAME_ADDR, id, vm_g.tid, vm_g.conns[ci].peer, b.data, b.len, NULL, 0, 1, NULL);
    wire_buf_fini(&b);
}

static void lookups_for(uint32_t tid)
{
    vsrv *s = vm_g.srv;
    for (int i = 0; i < s->nlk;) {
        if (s->lk[i].tid == tid) {
            answer_lookup(s->lk[i].ci, s->lk[i].id, tid);
            s->lk[i] = s->lk[--s->nlk];
        } else {
            i++;
        }
    }
}

void vms_registered(uint32_t tid) { if (vm_g.srv) lookups_for(tid); }

static void group_reply(uint32_t tid, int32_t id, int32_t result, const vgroup *g)
{
    wire_buf b;
    wire_buf_init(&b);
    wire_put_i32(&b, result);
    int n = 0;
    if (g) for (int i = 0; i < SRV_MAX_GROUP; i++) n += g->mem[i] != 0;
    wire_put_u32(&b, (uint32_t)n);
    if (g) for (int i = 0; i < SRV_MAX_GROUP; i++) if (g->mem[i]) wire_put_u32(&b, g->mem[i]);
    if (!b.err) {
        if (tid == vm_g.tid) {
            uint8_t *d = mem_alloc(b.len);
            if (d) { memcpy(d, b.data, b.len); vm_store_reply(id, FRAME_GREPLY, d, b.len); }
        } else {
            to_task(tid, FRAME_GREPLY, id, vm_g.tid, b.data, b.len);
        }
    }
    wire_buf_fini(&b);
}

static void fail_barrier(vgroup *g)
{
    for (int i = 0; i < g->nwait; i++) group_reply(g->wait[i].tid, g->wait[i].id, MURAL_EPEER, NULL);
    g->nwait = 0;
}

void vms_death(uint32_t tid, int kind, int code)
{
    vsrv *s = vm_g.srv;
    vpeer *p = vm_peer(tid, 1);
    if (!p || p->announced) return;
    p->announced = 1;
    p->kind = kind;
    p->code = code;
    log_debug("t%x died (kind %d, code %d)", tid, kind, code);
    uint8_t d[12];
    wire_be32_store(d, tid);
    wire_be32_store(d + 4, (uint32_t)kind);
    wire_be32_store(d + 8, (uint32_t)code);
    for (int i = 0; i < vm_g.npeer; i++) {
        vpeer *q = &vm_g.peers[i];
        if (q->tid != tid && !q->announced && q->send_conn >= 0)
            vmc_queue(q->send_conn, FRAME_DEAD, 0, vm_g.tid, q->tid, d, sizeof d, NULL, 0, 1, NULL);
    }
    lookups_for(tid);
    for (int i = 0; i < s->ngr; i++) {
        vgroup *g = s->gr[i];
        int member = 0;
        for (int k = 0; k < SRV_MAX_GROUP; k++)
            if (g->mem[k] == tid) { g->mem[k] = 0; member = 1; }
        if (member && g->nwait) fail_barrier(g);
    }
    for (int i = 0; i < s->nnt;) {
        vnotify *n = &s->nt[i];
        if (n->what == VM_NOTIFY_EXIT && n->target == tid) {
            deliver(n->watcher, n->tag, tid, (int32_t)tid, kind, code);
            *n = s->nt[--s->nnt];
        } else {
            i++;
        }
    }
}

void vms_host_lost(int host)
{
    vsrv *s = vm_g.srv;
    if (host < 0 || host >= vm_g.nhosts || !s) return;
    vm_g.hosts[host].alive = 0;
    vm_g.daemon_conn[host] = -1;
    log_info("lost the daemon of host %d (%s)", host, vm_g.hosts[host].name);
    for (int i = 0; i < vm_g.npeer; i++)
        if (vm_g.peers[i].host == host && !vm_g.peers[i].announced)
            vms_death(vm_g.peers[i].tid, VM_DEATH_HOST, 0);
    for (int i = 0; i < s->nnt;) {
        vnotify *n = &s->nt[i];
        if (n->what == VM_NOTIFY_HOST && n->target == (uint32_t)host) {
            deliver(n->watcher, n->tag, 0, host, VM_DEATH_HOST, 0);
            *n = s->nt[--s->nnt];
        } else {
            i++;
        }
    }
}

int vms_notify_local(uint32_t watcher, int what, int tag, const int *list, int n)
{
    vsrv *s = vm_g.srv;
    for (int i = 0; i < n; i++) {
        uint32_t t = (uint32_t)list[i];
        if (what == VM_NOTIFY_EXIT && vm_peer(t, 0) && vm_peer(t, 0)->announced) {
            vpeer *p = vm_peer(t, 0);
            deliver(watcher, tag, t, (int32_t)t, p->kind, p->code);
            continue;
        }
        if (what == VM_NOTIFY_HOST && (list[i] < 0 || list[i] >= vm_g.nhosts)) continue;
        if (what == VM_NOTIFY_HOST && !vm_g.hosts[list[i]].alive) {
            deliver(watcher, tag, 0, list[i], VM_DEATH_HOST, 0);
            continue;
        }
        if (!GROW(s->nt, s->nnt, s->cnt)) return MURAL_ENOMEM;
        s->nt[s->nnt++] = (vnotify){ watcher, t, what, tag };
    }
    return 0;
}

static vgroup *group(const char *name, int create)
{
    vsrv *s = vm_g.srv;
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
static void group_op(uint32_t tid, int32_t id, int op, const char *name, int count)
{
    vgroup *g = group(name, op == 1);
    int n = 0, inst = -1;
    if (!g) { group_reply(tid, id, op == 1 ? MURAL_ENOMEM : op == 3 ? 0 : MURAL_ENOENT, NULL); return; }
    for (int i = 0; i < SRV_MAX_GROUP; i++) {
        n += g->mem[i] != 0;
        if (g->mem[i] == tid) inst = i;
    }
    switch (op) {
    case 1:
        if (inst < 0)
            for (int i = 0; i < SRV_MAX_GROUP && inst < 0; i++)
                if (!g->mem[i]) { g->mem[i] = tid; inst = i; }
        group_reply(tid, id, inst < 0 ? MURAL_ELIMIT : inst, NULL);
        break;
    case 2:
        if (inst >= 0) g->mem[inst] = 0;
        group_reply(tid, id, inst < 0 ? MURAL_ENOENT : 0, NULL);
        break;
    case 3: group_reply(tid, id, n, NULL); break;
    case 4:
        if (count <= 0 || count > SRV_MAX_GROUP || g->nwait >= SRV_MAX_GROUP) {
            group_reply(tid, id, MURAL_EINVAL, NULL);
            break;
        }
        g->wait[g->nwait++] = (vwait){ tid, id };
        if (g->nwait >= count) {
            for (int i = 0; i < g->nwait; i++) group_reply(g->wait[i].tid, g->wait[i].id, 0, NULL);
            g->nwait = 0;
        }
        break;
    case 5: group_reply(tid, id, n, g); break;
    default: group_reply(tid, id, MURAL_EINVAL, NULL);
    }
}

int vms_group_local(int op, const char *name, int count, int32_t id)
{
    group_op(vm_g.tid, id, op, name, count);
    return 0;
}

void vms_frame(int ci, const frame_hdr *h, const uint8_t *p)
{
    vsrv *s = vm_g.srv;
    vconn *c = &vm_g.conns[ci];
    wire_reader r;
    wire_reader_init(&r, p, h->len);
    uint32_t tid, n;
    int32_t a, b;
    if (c->kind == CK_DAEMON && h->type == FRAME_EXIT) {
        if (!wire_get_u32(&r, &tid, NULL) && !wire_get_i32(&r, &a, NULL) && !wire_get_i32(&r, &b, NULL))
            vms_death(tid, a, b);
    } else if (c->kind == CK_DAEMON && h->type == FRAME_OUTPUT) {
        uint8_t stream;
        const void *line;
        size_t len;
        if (!wire_get_u32(&r, &tid, NULL) && !wire_get_u8(&r, &stream, NULL) &&
            !wire_get_bytes_ref(&r, &line, &len, NULL) && vm_g.out_fn)
            vm_g.out_fn((int)tid, stream, line, len, vm_g.out_ud);
    } else if (c->kind == CK_PEER && h->type == FRAME_LOOKUP) {
        if (wire_get_u32(&r, &tid, NULL)) return;
        vpeer *pe = vm_peer(tid, 0);
        if (pe && pe->host >= 0 && !pe->announced && !pe->registered) {
            if (!GROW(s->lk, s->nlk, s->clk)) return;
            s->lk[s->nlk++] = (vlookup){ ci, h->tag, tid };
        } else {
            answer_lookup(ci, h->tag, tid);
        }
    } else if (c->kind == CK_PEER && h->type == FRAME_SPAWN) {
        vspawn *q = mem_calloc(1, sizeof *q);
        if (!q) return;
        q->tid = c->peer;
        q->id = h->tag;
        int bad = wire_get_str(&r, q->prog, sizeof q->prog, NULL) || wire_get_i32(&r, &q->host, NULL) ||
                  wire_get_u32(&r, &q->n, NULL) || wire_get_u32(&r, &q->argc, NULL) ||
                  q->argc > DAEMON_MAX_ARGS || q->n == 0 || q->n > DAEMON_MAX_TASKS;
        for (uint32_t i = 0; !bad && i < q->argc; i++) {
            char tmp[4096];
            bad = wire_get_str(&r, tmp, sizeof tmp, NULL) || !(q->argv[i] = mem_strdup(tmp));
        }
        if (bad) q->n = 0;   /* answered with MURAL_EFORMAT by vms_idle */
        if (s->sp_tail) s->sp_tail->next = q; else s->sp = q;
        s->sp_tail = q;
    } else if (c->kind == CK_PEER && h->type == FRAME_KILL) {
        if (!wire_get_u32(&r, &tid, NULL) && !wire_get_i32(&r, &a, NULL)) vm_kill((int)tid, a);
    } else if (c->kind == CK_PEER && h->type == FRAME_NOTIFY) {
        int list[256];
        if (wire_get_i32(&r, &a, NULL) || wire_get_i32(&r, &b, NULL) || wire_get_u32(&r, &n, NULL) || n > 256) return;
        for (uint32_t i = 0; i < n; i++) {
            uint32_t v;
            if (wire_get_u32(&r, &v, NULL)) return;
            list[i] = (int)v;
        }
        vms_notify_local(c->peer, a, b, list, (int)n);
    } else if (c->kind == CK_PEER && h->type == FRAME_GROUP) {
        uint8_t op;
        char name[64];
        if (wire_get_u8(&r, &op, NULL) || wire_get_str(&r, name, sizeof name, NULL) ||
            wire_get_i32(&r, &a, NULL))
            group_reply(c->peer, h->tag, MURAL_EFORMAT, NULL);
        else
            group_op(c->peer, h->tag, op, name, a);
    } else {
        log_debug("launcher: ignoring %s frame", frame_type_name(h->type));
    }
}

int *vms_placed(void) { return vm_g.srv->placed; }

void vms_idle(void)
{
    vsrv *s = vm_g.srv;
    if (s->busy) return;
    s->busy = 1;
    while (s->sp) {
        vspawn *q = s->sp;
        s->sp = q->next;
        if (!s->sp) s->sp_tail = NULL;
        int tids[DAEMON_MAX_TASKS];
        int count = q->n ? vms_spawn_for(q->tid, q->prog, q->argv, q->host, (int)q->n, tids)
                         : MURAL_EFORMAT;
        wire_buf b;
        wire_buf_init(&b);
        wire_put_i32(&b, count);
        wire_put_u32(&b, count >= 0 ? q->n : 0);
        for (uint32_t i = 0; count >= 0 && i < q->n; i++) wire_put_i32(&b, tids[i]);
        if (!b.err) to_task(q->tid, FRAME_SPAWNED, q->id, vm_g.tid, b.data, b.len);
        wire_buf_fini(&b);
        for (uint32_t i = 0; i < q->argc; i++) mem_free(q->argv[i]);
        mem_free(q);
    }
    s->busy = 0;
}
