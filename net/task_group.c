/* Group calls (join, leave, size, barrier, broadcast, members), answered by the launcher's
 * group server (task_srv.c) — locally when the caller is the launcher — and the action table
 * with its dispatch loop.  Below it: task_msg.c (receives), task_srv.c, task_conn.c. */
#include "net/task_int.h"

#include <string.h>

#include "core/clock.h"
#include "core/mem.h"

static int group_call(vm *v, int op, const char *name, int count, int *tids, int cap)
{
    if (!v) return MURAL_EINVAL;
    if (!name || !*name || strlen(name) >= 64) return vm_set_err(v, MURAL_EINVAL, "bad group name");
    vreply *r = NULL;
    int rc;
    if (v->launcher) {
        r = vm_reply_new(v, -1);
        if (!r) return MURAL_ENOMEM;
        vms_group_local(v, op, name, count, r->id);
        rc = vm_reply_wait(v, r, -1, FRAME_GREPLY, -1);
        if (rc) { vm_reply_free(r); return rc; }
    } else {
        if (v->launcher_conn < 0) return vm_set_err(v, MURAL_EPEER, "the session ended");
        wire_buf b;
        wire_buf_init(&b);
        wire_put_u8(&b, (uint8_t)op);
        wire_put_str(&b, name);
        wire_put_i32(&b, count);
        rc = b.err ? b.err : vm_request(v, v->launcher_conn, FRAME_GROUP, b.data, b.len,
                                        FRAME_GREPLY, -1, &r);
        wire_buf_fini(&b);
        if (rc) return vm_set_err(v, rc, "group %s: %s", name, err_str(rc));
    }
    wire_reader rd;
    wire_reader_init(&rd, r->data, r->len);
    int32_t res;
    uint32_t n = 0;
    if (wire_get_i32(&rd, &res, NULL) || wire_get_u32(&rd, &n, NULL)) res = MURAL_EPROTO;
    for (uint32_t i = 0; res >= 0 && tids && i < n && (int)i < cap; i++) {
        uint32_t t;
        if (wire_get_u32(&rd, &t, NULL)) { res = MURAL_EPROTO; break; }
        tids[i] = (int)t;
    }
    vm_reply_free(r);
    if (res < 0) return vm_set_err(v, res, "group %s: %s", name, err_str(res));
    return res;
}

int vm_joingroup(vm *v, const char *group) { return group_call(v, 1, group, 0, NULL, 0); }
int vm_lvgroup(vm *v, const char *group) { return group_call(v, 2, group, 0, NULL, 0); }
int vm_gsize(vm *v, const char *group) { return group_call(v, 3, group, 0, NULL, 0); }
int vm_barrier(vm *v, const char *group, int count) { return group_call(v, 4, group, count, NULL, 0); }
int vm_gmembers(vm *v, const char *group, int *tids, int cap) { return group_call(v, 5, group, 0, tids, cap); }

int vm_bcast(vm *v, const char *group, int tag)
{
    int tids[256];
    int n = vm_gmembers(v, group, tids, 256);
    if (n < 0) return n;
    return vm_mcast(v, tids, n < 256 ? n : 256, tag);
}

int vm_action_set(vm *v, int action, vm_action_fn *fn, void *ud)
{
    if (!v) return MURAL_EINVAL;
    if (action < 0 || action >= VM_MAX_ACTIONS)
        return vm_set_err(v, MURAL_EINVAL, "action %d outside 0..%d", action, VM_MAX_ACTIONS - 1);
    v->nactions += (fn != NULL) - (v->actions[action].fn != NULL);
    v->actions[action].fn = fn;
    v->actions[action].ud = fn ? ud : NULL;
    return 0;
}

static int has_handler(const vm_msg *m, const void *arg)
{
    const vm *v = arg;
    return m->tag >= 0 && m->tag < VM_MAX_ACTIONS && v->actions[m->tag].fn;
}

int vm_dispatch(vm *v, double timeout)
{
    if (!v) return MURAL_EINVAL;
    if (!v->nactions) return vm_set_err(v, MURAL_ENOENT, "no action handler is set");
    vm_msg *m;
    int rc = vm_wait_msg(v, has_handler, v, VM_ANY, timeout, &m);
    if (rc) return rc;
    /* Copied before the call: the handler may change the table. */
    vm_action_fn *fn = v->actions[m->tag].fn;
    void *ud = v->actions[m->tag].ud;
    rc = fn(v, m, ud);
    vm_msg_free(v, m);
    return rc;
}

int vm_dispatch_loop(vm *v, double timeout)
{
    if (!v) return MURAL_EINVAL;
    double end = clock_now() + timeout;
    for (;;) {
        double left = timeout < 0 ? -1 : end - clock_now();
        if (timeout >= 0 && left <= 0) return vm_set_err(v, MURAL_ETIMEDOUT, "dispatch loop timed out");
        int rc = vm_dispatch(v, left);
        if (rc) return rc;
    }
}
