/* The session node's action table (render/session/node.h). */
#include "render/session/node.h"
#include "core/fileio.h"
#include "core/mem.h"
#include "net/comm_vm.h"
#include "render/run/cache.h"
#include "render/run/run.h"

#include <stdio.h>
#include <string.h>
#include <unistd.h>

typedef struct snode {
    run_cache   *k;
    int          last_code;
    char         last_msg[256];
    mural_error *e;
} snode;

void sess_put_figures(wire_buf *b, const sess_figures *f)
{
    wire_put_i32(b, f->code);
    wire_put_str(b, f->msg);
    wire_put_i64(b, (int64_t)f->bytes_read);
    wire_put_i64(b, (int64_t)f->data_bytes);
    wire_put_i32(b, f->loads);
    wire_put_i32(b, f->reuses);
    wire_put_i32(b, f->reprepares);
    wire_put_i32(b, f->pid);
}

int sess_get_figures(wire_reader *r, sess_figures *f)
{
    int64_t br = 0, db = 0;
    memset(f, 0, sizeof *f);
    if (wire_get_i32(r, &f->code, NULL) || wire_get_str(r, f->msg, sizeof f->msg, NULL) ||
        wire_get_i64(r, &br, NULL) || wire_get_i64(r, &db, NULL) ||
        wire_get_i32(r, &f->loads, NULL) || wire_get_i32(r, &f->reuses, NULL) ||
        wire_get_i32(r, &f->reprepares, NULL) || wire_get_i32(r, &f->pid, NULL) || br < 0 || db < 0)
        return MURAL_EPROTO;
    f->bytes_read = (uint64_t)br;
    f->data_bytes = (uint64_t)db;
    return 0;
}

static void figures(const snode *n, sess_figures *f)
{
    run_cache_stats st;
    run_cache_get_stats(n->k, &st);
    memset(f, 0, sizeof *f);
    f->code = n->last_code;
    snprintf(f->msg, sizeof f->msg, "%s", n->last_msg);
    f->bytes_read = file_bytes_read();
    f->data_bytes = st.data_bytes;
    f->loads = st.loads;
    f->reuses = st.reuses;
    f->reprepares = st.reprepares;
    f->pid = (int32_t)getpid();
}

static int from_launcher(const vm_msg *m) { return m->src == VM_LAUNCHER_TID; }

static int reply(vm *v, const snode *n)
{
    sess_figures f;
    figures(n, &f);
    sess_put_figures(vm_initsend(v), &f);
    return vm_send(v, VM_LAUNCHER_TID, SESS_REPLY_TAG);
}

/* SESS_A_RENDER: one run on a new communicator of the message's epoch. */
static int act_render(vm *v, vm_msg *m, void *ud)
{
    snode *n = ud;
    if (!from_launcher(m)) return 0;
    int32_t epoch = 0, count = 0;
    if (wire_get_i32(&m->rd, &epoch, NULL) || wire_get_i32(&m->rd, &count, NULL) ||
        count < 3 || count > 65536)
        return 0;                                   /* malformed: nothing to join */
    int *tids = mem_alloc_array((size_t)count, sizeof *tids);
    if (!tids) return 0;
    int me = -1;
    for (int32_t i = 0; i < count; i++) {
        int32_t t = 0;
        if (wire_get_i32(&m->rd, &t, NULL)) { mem_free(tids); return 0; }
        tids[i] = t;
        if (t == vm_mytid(v)) me = i;
    }
    comm *c = NULL;
    if (me <= 0 || comm_vm_create_epoch(v, tids, count, me, 1.0, epoch, &c) != 0) {
        mem_free(tids);
        return 0;
    }
    mem_free(tids);
    mural_error e = { 0, "" };
    int rc = run_worker_ex(c, n->k, &e);
    n->last_code = rc;
    snprintf(n->last_msg, sizeof n->last_msg, "%s", rc ? err_text(&e, rc) : "");
    sess_figures f;
    figures(n, &f);
    wire_buf b;
    wire_buf_init(&b);
    sess_put_figures(&b, &f);
    comm_send(c, RUN_MASTER, SESS_ACK_TAG, b.data, b.len);
    wire_buf_fini(&b);
    comm_destroy(c);
    return 0;
}

static int act_stats(vm *v, vm_msg *m, void *ud)
{
    if (!from_launcher(m)) return 0;
    reply(v, ud);
    return 0;
}

static int act_drop(vm *v, vm_msg *m, void *ud)
{
    snode *n = ud;
    if (!from_launcher(m)) return 0;
    run_cache_drop(n->k);
    reply(v, n);
    return 0;
}

static int act_quit(vm *v, vm_msg *m, void *ud)
{
    (void)v; (void)ud;
    return from_launcher(m) ? 1 : 0;
}

int sess_node_main(vm *ses, mural_error *e)
{
    snode n;
    memset(&n, 0, sizeof n);
    n.e = e;
    if (run_cache_create(&n.k) != 0) return err_set(e, MURAL_ENOMEM, "out of memory");
    static const struct { int id; vm_action_fn *fn; } table[] = {
        { SESS_A_RENDER, act_render }, { SESS_A_STATS, act_stats },
        { SESS_A_DROP, act_drop }, { SESS_A_QUIT, act_quit },
    };
    int rc = 0;
    for (size_t i = 0; !rc && i < sizeof table / sizeof table[0]; i++)
        rc = vm_action_set(ses, table[i].id, table[i].fn, &n);
    if (!rc) rc = vm_dispatch_loop(ses, -1);
    if (rc == 1) rc = 0;
    else if (rc) err_set(e, rc, "the session's action loop ended: %s", err_str(rc));
    run_cache_destroy(n.k);
    return rc;
}
