/* Starting a session as launcher (authenticated connections to every daemon, a session key,
 * a listener for the tasks) and the launcher's spawn/kill/notify/output calls. */
#include "net/task_int.h"

#include <signal.h>
#include <stdio.h>
#include <string.h>
#include <unistd.h>

#include "core/log.h"
#include "core/mem.h"
#include "net/auth.h"
#include "net/daemon.h"
#include "net/sock.h"

static int launch_fail(int rc)
{
    char keep[sizeof vm_g.err.msg];
    memcpy(keep, vm_g.err.msg, sizeof keep);
    vm_g.up = 1;
    vm_exit();
    memcpy(vm_g.err.msg, keep, sizeof keep);
    vm_g.err.code = rc;
    return rc;
}

int vm_launch(const char *hostfile_path, const char *secret_file, double timeout)
{
    if (vm_g.up) return vm_set_err(MURAL_EINVAL, "already in a session");
    uint8_t secret[AUTH_SECRET_MAX];
    size_t slen;
    int rc = hostfile_load(hostfile_path, &vm_g.hf, &vm_g.err);
    if (rc) return rc;
    if ((rc = auth_load_secret(secret_file, secret, sizeof secret, &slen, &vm_g.err)) != 0) {
        hostfile_free(&vm_g.hf);
        return rc;
    }
    int n = vm_g.hf.n;
    vm_g.launcher = 1;
    vm_g.tid = VM_LAUNCHER_TID;
    vm_g.parent = 0;
    vm_g.nhosts = n;
    vm_g.klen = 32;
    wire_buf_init(&vm_g.sbuf);
    vm_g.hosts = mem_calloc((size_t)n, sizeof *vm_g.hosts);
    vm_g.daemon_conn = mem_alloc_array((size_t)n, sizeof(int));
    vm_g.next_local = mem_calloc((size_t)n, sizeof(int));
    vm_g.seen_ip = mem_calloc((size_t)n, sizeof *vm_g.seen_ip);
    if (!vm_g.hosts || !vm_g.daemon_conn || !vm_g.next_local || !vm_g.seen_ip)
        return launch_fail(vm_set_err(MURAL_ENOMEM, "out of memory"));
    for (int h = 0; h < n; h++) vm_g.daemon_conn[h] = -1;
    if ((rc = auth_random(vm_g.key, vm_g.klen, &vm_g.err)) != 0 || (rc = vms_init()) != 0)
        return launch_fail(rc);
    for (int h = 0; h < n; h++) {
        hostfile_entry *e = &vm_g.hf.hosts[h];
        vm_g.hosts[h] = (vm_host){ e->name, e->port, e->slots, 0 };
        vm_g.next_local[h] = 1;
        int fd;
        char dname[128];
        rc = sock_connect(e->name, e->port, timeout, &fd, &vm_g.err);
        if (!rc) {
            rc = auth_client(fd, secret, slen, "mural-launcher", timeout, dname, sizeof dname,
                             &vm_g.err);
            if (!rc) rc = sock_local(fd, vm_g.seen_ip[h], sizeof vm_g.seen_ip[h], NULL, &vm_g.err);
            if (rc) close(fd);
        }
        if (rc) {
            err_prefix(&vm_g.err, e->name);
            memset(secret, 0, sizeof secret);
            return launch_fail(rc);
        }
        int ci = vmc_add(fd, CK_DAEMON, CS_READY, (uint32_t)h);
        if (ci < 0) { close(fd); return launch_fail(ci); }
        vm_g.daemon_conn[h] = ci;
        vm_g.hosts[h].alive = 1;
        log_debug("launcher: connected to %s:%d (%s)", e->name, e->port, dname);
    }
    memset(secret, 0, sizeof secret);
    /* One listener for the tasks: on the address the daemons see, or on all addresses when
     * they see different ones (a multi-homed launcher). */
    const char *bind = vm_g.seen_ip[0];
    for (int h = 1; h < n; h++)
        if (strcmp(vm_g.seen_ip[h], bind)) bind = "0.0.0.0";
    snprintf(vm_g.myip, sizeof vm_g.myip, "%s", bind);
    if ((rc = sock_listen(bind, 0, 128, &vm_g.lfd, &vm_g.err)) != 0 ||
        (rc = sock_local(vm_g.lfd, NULL, 0, &vm_g.myport, &vm_g.err)) != 0)
        return launch_fail(rc);
    sock_set_nonblock(vm_g.lfd, 1);
    vm_g.up = 1;
    return 0;
}

void vm_set_output(vm_output_fn *fn, void *ud)
{
    vm_g.out_fn = fn;
    vm_g.out_ud = ud;
}

static int pick_host(const int *placed)
{
    int best = -1;
    for (int h = 0; h < vm_g.nhosts; h++) {
        if (!vm_g.hosts[h].alive) continue;
        /* least loaded relative to slots: placed/slots smallest, compared without division */
        if (best < 0 || (long)placed[h] * vm_g.hosts[best].slots <
                            (long)placed[best] * vm_g.hosts[h].slots)
            best = h;
    }
    return best;
}

static int spawn_on(uint32_t parent, int h, const char *program, char *const argv[],
                    const int *tids, int k, int *res)
{
    char env[5][160];
    char hex[2 * sizeof vm_g.key + 1];
    for (size_t i = 0; i < vm_g.klen; i++) snprintf(hex + 2 * i, 3, "%02x", vm_g.key[i]);
    const char *ip = strcmp(vm_g.myip, "0.0.0.0") ? vm_g.myip : vm_g.seen_ip[h];
    snprintf(env[0], sizeof env[0], "MURAL_PARENT=%u", (unsigned)parent);
    snprintf(env[1], sizeof env[1], "MURAL_SESSION=%s:%d", ip, vm_g.myport);
    snprintf(env[2], sizeof env[2], "MURAL_KEY=%s", hex);
    snprintf(env[3], sizeof env[3], "MURAL_NHOSTS=%d", vm_g.nhosts);
    snprintf(env[4], sizeof env[4], "MURAL_HOST=%d", h);
    wire_buf b;
    wire_buf_init(&b);
    wire_put_str(&b, program);
    uint32_t argc = 0;
    while (argv && argv[argc]) argc++;
    wire_put_u32(&b, argc);
    for (uint32_t i = 0; i < argc; i++) wire_put_str(&b, argv[i]);
    wire_put_u32(&b, (uint32_t)k);
    for (int i = 0; i < k; i++) wire_put_u32(&b, (uint32_t)tids[i]);
    wire_put_u32(&b, 5);
    for (int i = 0; i < 5; i++) wire_put_str(&b, env[i]);
    vreply *r = NULL;
    int rc = b.err ? b.err : vm_request(vm_g.daemon_conn[h], FRAME_SPAWN, b.data, b.len,
                                        FRAME_SPAWNED, 60.0, &r);
    wire_buf_fini(&b);
    for (int i = 0; i < k; i++) res[i] = rc ? rc : MURAL_EPROTO;
    if (rc) return vm_set_err(rc, "spawn on %s failed: %s", vm_g.hosts[h].name, err_str(rc));
    wire_reader rd;
    wire_reader_init(&rd, r->data, r->len);
    uint32_t n, tid;
    int32_t v;
    if (!wire_get_u32(&rd, &n, NULL) && n == (uint32_t)k)
        for (int i = 0; i < k; i++) {
            if (wire_get_u32(&rd, &tid, NULL) || wire_get_i32(&rd, &v, NULL)) break;
            res[i] = (tid == (uint32_t)tids[i]) ? (v > 0 ? 0 : v) : MURAL_EPROTO;
        }
    vm_reply_free(r);
    return 0;
}

/* A task's spawn: the launcher does it on the task's behalf (task_srv.c, vms_idle). */
static int spawn_remote(const char *program, char *const argv[], int host, int n, int *tids)
{
    if (vm_g.launcher_conn < 0) return vm_set_err(MURAL_EPEER, "the session ended");
    if (n <= 0 || n > DAEMON_MAX_TASKS) return vm_set_err(MURAL_EINVAL, "bad count");
    wire_buf b;
    wire_buf_init(&b);
    wire_put_str(&b, program);
    wire_put_i32(&b, host);
    wire_put_u32(&b, (uint32_t)n);
    uint32_t argc = 0;
    while (argv && argv[argc]) argc++;
    wire_put_u32(&b, argc);
    for (uint32_t i = 0; i < argc; i++) wire_put_str(&b, argv[i]);
    vreply *r = NULL;
    int rc = b.err ? b.err : vm_request(vm_g.launcher_conn, FRAME_SPAWN, b.data, b.len,
                                        FRAME_SPAWNED, 120.0, &r);
    wire_buf_fini(&b);
    if (rc) return vm_set_err(rc, "spawn request failed: %s", err_str(rc));
    wire_reader rd;
    wire_reader_init(&rd, r->data, r->len);
    int32_t count, v;
    uint32_t k;
    if (wire_get_i32(&rd, &count, NULL) || wire_get_u32(&rd, &k, NULL) || (count >= 0 && k != (uint32_t)n))
        count = MURAL_EPROTO;
    for (int i = 0; count >= 0 && i < n; i++) {
        if (wire_get_i32(&rd, &v, NULL)) { count = MURAL_EPROTO; break; }
        tids[i] = v;
    }
    vm_reply_free(r);
    if (count < 0) return vm_set_err(count, "spawn of %s refused: %s", program, err_str(count));
    return count;
}

int vm_spawn(const char *program, char *const argv[], int host, int n, int *tids)
{
    if (!vm_g.up) return MURAL_EINVAL;
    if (!vm_g.launcher) return spawn_remote(program, argv, host, n, tids);
    return vms_spawn_for(vm_g.tid, program, argv, host, n, tids);
}

int vms_spawn_for(uint32_t parent, const char *program, char *const argv[], int host, int n,
                  int *tids)
{
    if (n <= 0 || n > DAEMON_MAX_TASKS || !daemon_program_ok(program))
        return vm_set_err(MURAL_EINVAL, "bad program name or count");
    if (host >= vm_g.nhosts || (host >= 0 && !vm_g.hosts[host].alive))
        return vm_set_err(MURAL_ENOENT, "no live host %d", host);
    int *where = mem_alloc_array((size_t)n, sizeof(int));
    int *sub = mem_alloc_array((size_t)n, sizeof(int)), *res = mem_alloc_array((size_t)n, sizeof(int));
    if (!where || !sub || !res) { mem_free(where); mem_free(sub); mem_free(res); return MURAL_ENOMEM; }
    for (int i = 0; i < n; i++) {
        int h = host >= 0 ? host : pick_host(vms_placed());
        if (h < 0 || vm_g.next_local[h] > 0xffff) { where[i] = -1; tids[i] = MURAL_ENOENT; continue; }
        where[i] = h;
        vms_placed()[h]++;
        tids[i] = (h + 1) << 16 | vm_g.next_local[h]++;
    }
    int started = 0;
    for (int h = 0; h < vm_g.nhosts; h++) {
        int k = 0;
        for (int i = 0; i < n; i++) if (where[i] == h) sub[k++] = tids[i];
        if (!k) continue;
        for (int i = 0; i < k; i++) {
            vpeer *p = vm_peer((uint32_t)sub[i], 1);
            if (p) p->host = h;
        }
        spawn_on(parent, h, program, argv, sub, k, res);
        for (int i = 0, j = 0; i < n; i++) {
            if (where[i] != h) continue;
            if (res[j] == 0) started++;
            else {
                vms_death((uint32_t)tids[i], VM_DEATH_NOSTART, res[j]);
                tids[i] = res[j];
            }
            j++;
        }
    }
    mem_free(where); mem_free(sub); mem_free(res);
    return started;
}

int vm_kill(int tid, int sig)
{
    if (!vm_g.up) return MURAL_EINVAL;
    if (!vm_g.launcher) {
        if (vm_g.launcher_conn < 0) return vm_set_err(MURAL_EPEER, "the session ended");
        uint8_t d[8];
        wire_be32_store(d, (uint32_t)tid);
        wire_be32_store(d + 4, (uint32_t)sig);
        int rc = vmc_queue(vm_g.launcher_conn, FRAME_KILL, 0, vm_g.tid, VM_LAUNCHER_TID, d,
                           sizeof d, NULL, 0, 1, NULL);
        if (!rc) vmc_pump(0);
        return rc;
    }
    vpeer *p = vm_peer((uint32_t)tid, 0);
    if (!p || p->host < 0) return vm_set_err(MURAL_ENOENT, "no task t%x", (unsigned)tid);
    if (p->announced) return 0;
    int ci = vm_g.daemon_conn[p->host];
    if (ci < 0) return vm_set_err(MURAL_EPEER, "host of t%x is lost", (unsigned)tid);
    uint8_t d[8];
    wire_be32_store(d, (uint32_t)tid);
    wire_be32_store(d + 4, (uint32_t)(sig > 0 ? sig : SIGKILL));
    int rc = vmc_queue(ci, FRAME_KILL, 0, vm_g.tid, 0, d, sizeof d, NULL, 0, 1, NULL);
    if (!rc) vmc_pump(0);
    return rc;
}

int vm_notify(int what, int tag, const int *list, int n)
{
    if (!vm_g.up) return MURAL_EINVAL;
    if ((what != VM_NOTIFY_EXIT && what != VM_NOTIFY_HOST) || tag < 0 || n < 0 || n > 256)
        return vm_set_err(MURAL_EINVAL, "bad notify request");
    if (vm_g.launcher) return vms_notify_local(vm_g.tid, what, tag, list, n);
    if (vm_g.launcher_conn < 0) return vm_set_err(MURAL_EPEER, "the session ended");
    wire_buf b;
    wire_buf_init(&b);
    wire_put_i32(&b, what);
    wire_put_i32(&b, tag);
    wire_put_u32(&b, (uint32_t)n);
    for (int i = 0; i < n; i++) wire_put_u32(&b, (uint32_t)list[i]);
    int rc = b.err ? b.err : vmc_queue(vm_g.launcher_conn, FRAME_NOTIFY, 0, vm_g.tid,
                                       VM_LAUNCHER_TID, b.data, b.len, NULL, 0, 1, NULL);
    wire_buf_fini(&b);
    if (!rc) vmc_pump(0);
    return rc;
}
