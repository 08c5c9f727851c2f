/* The task library's receive queue and its buffers: messages read ahead of the receiver,
 * in arrival order, with their payload bytes counted for the bound (the transport,
 * task_conn.c, pauses and resumes reading around these calls), and the cache of large
 * receive buffers.  Below it: nothing of the library. */
#include "net/task_int.h"

#include "core/mem.h"

/* Large receive buffers are recycled: on some hosts (virtual machines especially) faulting
 * in fresh pages for every big message costs more than the copy from the socket. */
#define BUF_CACHE      VM_BUF_CACHE
#define BUF_CACHE_MIN  VM_BUF_CACHE_MIN
#define BUF_CACHE_MAX  ((size_t)160 << 20)

uint8_t *vm_buf_get(vm *v, size_t len, size_t *cap)
{
    int best = -1;
    if (len >= BUF_CACHE_MIN)
        for (int i = 0; i < BUF_CACHE; i++)
            if (v->bcache[i].p && v->bcache[i].cap >= len && v->bcache[i].cap / 2 <= len &&
                (best < 0 || v->bcache[i].cap < v->bcache[best].cap))
                best = i;
    if (best >= 0) {
        uint8_t *p = v->bcache[best].p;
        *cap = v->bcache[best].cap;
        v->bcache[best].p = NULL;
        return p;
    }
    *cap = len;
    return mem_alloc(len);
}

void vm_buf_put(vm *v, uint8_t *p, size_t cap)
{
    if (!p) return;
    if (!v) { mem_free(p); return; }
    size_t total = cap;
    int slot = -1;
    for (int i = 0; i < BUF_CACHE; i++) {
        if (v->bcache[i].p) total += v->bcache[i].cap;
        else if (slot < 0) slot = i;
    }
    if (cap < BUF_CACHE_MIN || slot < 0 || total > BUF_CACHE_MAX) { mem_free(p); return; }
    v->bcache[slot].p = p;
    v->bcache[slot].cap = cap;
}

void vm_buf_drop_all(vm *v)
{
    for (int i = 0; i < BUF_CACHE; i++) { mem_free(v->bcache[i].p); v->bcache[i].p = NULL; }
}

void vmq_push(vm *v, uint32_t src, int32_t tag, uint8_t *data, size_t len, size_t cap)
{
    vm_msg *m = mem_calloc(1, sizeof *m);
    if (!m) { vm_buf_put(v, data, cap); return; }   /* out of memory: the message is lost */
    m->src = (int)src;
    m->tag = tag;
    m->len = len;
    m->data = data;
    m->cap = cap;
    wire_reader_init(&m->rd, data, len);
    if (v->qtail) v->qtail->next = m; else v->qhead = m;
    v->qtail = m;
    v->qbytes += len;
}

vm_msg *vmq_take(vm *v, vm_match_fn *match, const void *arg, int remove)
{
    for (vm_msg **pp = &v->qhead, *prev = NULL; *pp; prev = *pp, pp = &(*pp)->next) {
        vm_msg *m = *pp;
        if (!match(m, arg)) continue;
        if (remove) {
            *pp = m->next;
            if (v->qtail == m) v->qtail = prev;
            m->next = NULL;
            v->qbytes -= m->len;
        }
        return m;
    }
    return NULL;
}

int vmq_full(const vm *v) { return v->qbytes >= v->qlimit; }

size_t vm_queued(const vm *v) { return v ? v->qbytes : 0; }

void vmq_free_all(vm *v)
{
    for (vm_msg *m = v->qhead, *nx; m; m = nx) { nx = m->next; vm_msg_free(v, m); }
    v->qhead = v->qtail = NULL;
    v->qbytes = 0;
    vm_buf_drop_all(v);
}

void vm_msg_free(vm *v, vm_msg *m)
{
    if (!m) return;
    vm_buf_put(v, m->data, m->cap);
    mem_free(m);
}
