/* Group calls (join, leave, size, barrier, broadcast, members), answered by the launcher's
 * group server (task_srv.c) — locally when the caller is the launcher — and the action table
 * with its dispatch loop. */
#include "net/task_int.h"

#include <string.h>

#include "core/mem.h"

static int group_call(int op, const char *name, int count, int *tids, int cap)
{
    if (!vm_g.up) return MURAL_EINVAL;
    if (!name || !*name || strlen(name) >= 64) return vm_set_err(MURAL_EINVAL, "bad group name");
    vreply *r = NULL;
    int rc;
    if (vm_g.launcher) {
        r = vm_reply_new();
        if (!r) return MURAL_ENOMEM;
        vms_group_local(op, name, count, r->id);
        rc = vm_reply_wait(r, -1, FRAME_GREPLY, -1);
        if (rc) { vm_reply_free(r); return rc; }
    } else {
        if (vm_g.launcher_conn < 0) return vm_set_err(MURAL_EPEER, "the session ended");
        wire_buf b;
        wire_buf_init(&b);
        wire_put_u8(&b, (uint8_t)op);
        wire_put_str(&b, name);
        wire_put_i32(&b, count);
        rc = b.err ? b.err : vm_request(vm_g.launcher_conn, FRAME_GROUP, b.data, b.len,
                                        FRAME_GREPLY, -1, &r);
        wire_buf_fini(&b);
        if (rc) return vm_set_err(rc, "group %s: %s", name, err_str(rc));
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
    if (res < 0) return vm_set_err(res, "group %s: %s", name, err_str(res));
    return res;
}

int vm_joingroup(const char *group) { return group_call(1, group, 0, NULL, 0); }
int vm_lvgroup(const char *group) { return group_call(2, group, 0, NULL, 0); }
int vm_gsize(const char *group) { return group_call(3, group, 0, NULL, 0); }
int vm_barrier(const char *group, int count) { return group_call(4, group, count, NULL, 0); }
int vm_gmembers(const char *group, int *tids, int cap) { return group_call(5, group, 0, tids, cap); }

int vm_bcast(const char *group, int tag)
{
    int tids[256];
    int n = vm_gmembers(group, tids, 256);
    if (n < 0) return n;
    return vm_mcast(tids, n < 256 ? n : 256, tag);
}

static struct { vm_action_fn *fn; void *ud; } actions[VM_MAX_ACTIONS];

int vm_action_set(int action, vm_action_fn *fn, void *ud)
{
    if (action < 0 || action >= VM_MAX_ACTIONS) return MURAL_EINVAL;
    actions[action].fn = fn;
    actions[action].ud = ud;
    return 0;
}

int vm_dispatch(double timeout)
{
    vm_msg *m;
    int rc = vm_recv(VM_ANY, VM_ANY, timeout, &m);
    if (rc) return rc;
    int a = m->tag;
    if (a < 0 || a >= VM_MAX_ACTIONS || !actions[a].fn) {
        vm_msg_free(m);
        return vm_set_err(MURAL_ENOENT, "no handler for action %d", a);
    }
    rc = actions[a].fn(m, actions[a].ud);
    vm_msg_free(m);
    return rc;
}

int vm_dispatch_loop(void)
{
    for (;;) {
        int rc = vm_dispatch(-1);
        if (rc != 0 && rc != MURAL_ENOENT) return rc;
    }
}
