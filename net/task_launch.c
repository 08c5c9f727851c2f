/* The launcher and its daemons: starting a session (authenticated connections to every
 * daemon, a session key, a listener for the tasks), placing and spawning tasks on the daemons
 * (for itself, or later for a task that asked), kills, the daemons' exit and output reports,
 * and halting.  vm_spawn, vm_kill and vm_notify are here for both sides: a task sends the
 * request to the launcher.  The state is kept here only (struct vlaunch); the services to
 * tasks are task_srv.c's, the transport task_conn.c's, and this file installs the transport's
 * hooks (task_int.h).  Nothing below calls back into it except through those hooks. */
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

/* A spawn a task asked for, run later by on_idle (it needs the loop, so not from a frame
 * handler inside it). */
typedef struct vspawn {
    struct vspawn *next;
    uint32_t tid;
    int32_t id, host;
    uint32_t n, argc;
    char prog[256];
    char *argv[DAEMON_MAX_ARGS + 1];
} vspawn;

struct vlaunch {
    hostfile hf;
    int *daemon_conn;             /* per host: conn index or -1 */
    int *next_local;              /* per host: next local task number */
    int *placed;                  /* per host: tasks placed by vm_spawn */
    char (*seen_ip)[64];          /* per host: our address as that daemon sees it */
    char (*why)[160];             /* per host: why its daemon is not up ("" when it is) */
    vspawn *sp, *sp_tail;
    int busy;
    vm_output_fn *out_fn;
    void *out_ud;
};

static void free_spawn(vspawn *q)
{
    for (uint32_t i = 0; i < q->argc; i++) mem_free(q->argv[i]);
    mem_free(q);
}

/* hooks.fini: BYE to every daemon (queued, flushed by the transport), then the state. */
static void on_fini(vm *v)
{
    vlaunch *L = v->lch;
    if (!L) return;
    for (int h = 0; h < v->nhosts; h++)
        if (L->daemon_conn[h] >= 0)
            vmc_queue(v, L->daemon_conn[h], FRAME_BYE, 0, v->tid, 0, NULL, 0, NULL, 0, 1, NULL);
    for (vspawn *q = L->sp, *nx; q; q = nx) { nx = q->next; free_spawn(q); }
    vms_free(v);
    hostfile_free(&L->hf);
    void *owned[] = { L->daemon_conn, L->next_local, L->placed, L->seen_ip, L->why, L };
    for (size_t i = 0; i < sizeof owned / sizeof *owned; i++) mem_free(owned[i]);
    v->lch = NULL;
}

static void on_host_lost(vm *v, int host)
{
    if (host < 0 || host >= v->nhosts) return;
    v->hosts[host].alive = 0;
    v->lch->daemon_conn[host] = -1;
    log_info("lost the daemon of host %d (%s)", host, v->hosts[host].name);
    vms_host_lost(v, host);
}

static int pick_host(const vm *v, const int *placed)
{
    int best = -1;
    for (int h = 0; h < v->nhosts; h++) {
        if (!v->hosts[h].alive) continue;
        /* least loaded relative to slots: placed/slots smallest, compared without division */
        if (best < 0 || (long)placed[h] * v->hosts[best].slots <
                            (long)placed[best] * v->hosts[h].slots)
            best = h;
    }
    return best;
}

static int spawn_on(vm *v, uint32_t parent, int h, const char *program, char *const argv[],
                    const int *tids, int k, int *res)
{
    vlaunch *L = v->lch;
    char env[4][160];
    const char *ip = strcmp(v->myip, "0.0.0.0") ? v->myip : L->seen_ip[h];
    snprintf(env[0], sizeof env[0], "MURAL_PARENT=%u", (unsigned)parent);
    snprintf(env[1], sizeof env[1], "MURAL_SESSION=%s:%d", ip, v->myport);
    snprintf(env[2], sizeof env[2], "MURAL_NHOSTS=%d", v->nhosts);
    snprintf(env[3], sizeof env[3], "MURAL_HOST=%d", h);
    wire_buf b;
    wire_buf_init(&b);
    wire_put_str(&b, program);
    uint32_t argc = 0;
    while (argv && argv[argc]) argc++;
    wire_put_u32(&b, argc);
    for (uint32_t i = 0; i < argc; i++) wire_put_str(&b, argv[i]);
    wire_put_u32(&b, (uint32_t)k);
    for (int i = 0; i < k; i++) wire_put_u32(&b, (uint32_t)tids[i]);
    wire_put_u32(&b, 4);
    for (int i = 0; i < 4; i++) wire_put_str(&b, env[i]);
    /* Not a key: the daemon derives the session's keys from it and the cluster secret. */
    wire_put_raw(&b, v->nonce, sizeof v->nonce);
    vreply *r = NULL;
    int rc = b.err ? b.err : vm_request(v, L->daemon_conn[h], FRAME_SPAWN, b.data, b.len,
                                        FRAME_SPAWNED, 60.0, &r);
    wire_buf_fini(&b);
    for (int i = 0; i < k; i++) res[i] = rc ? rc : MURAL_EPROTO;
    if (rc) return vm_set_err(v, rc, "spawn on %s failed: %s", v->hosts[h].name, err_str(rc));
    wire_reader rd;
    wire_reader_init(&rd, r->data, r->len);
    uint32_t n, tid;
    int32_t x;
    if (!wire_get_u32(&rd, &n, NULL) && n == (uint32_t)k)
        for (int i = 0; i < k; i++) {
            if (wire_get_u32(&rd, &tid, NULL) || wire_get_i32(&rd, &x, NULL)) break;
            res[i] = (tid == (uint32_t)tids[i]) ? (x > 0 ? 0 : x) : MURAL_EPROTO;
        }
    vm_reply_free(r);
    return 0;
}

/* Places and starts n tasks with the given parent; returns how many started. */
static int spawn_for(vm *v, uint32_t parent, const char *program, char *const argv[], int host,
                     int n, int *tids)
{
    vlaunch *L = v->lch;
    if (n <= 0 || n > DAEMON_MAX_TASKS || !daemon_program_ok(program))
        return vm_set_err(v, MURAL_EINVAL, "bad program name or count");
    if (host >= v->nhosts || (host >= 0 && !v->hosts[host].alive))
        return vm_set_err(v, MURAL_ENOENT, "no live host %d", host);
    int *where = mem_alloc_array((size_t)n, sizeof(int));
    int *sub = mem_alloc_array((size_t)n, sizeof(int)), *res = mem_alloc_array((size_t)n, sizeof(int));
    if (!where || !sub || !res) { mem_free(where); mem_free(sub); mem_free(res); return MURAL_ENOMEM; }
    for (int i = 0; i < n; i++) {
        int h = host >= 0 ? host : pick_host(v, L->placed);
        if (h < 0 || L->next_local[h] > 0xffff) { where[i] = -1; tids[i] = MURAL_ENOENT; continue; }
        where[i] = h;
        L->placed[h]++;
        tids[i] = (h + 1) << 16 | L->next_local[h]++;
    }
    int started = 0;
    for (int h = 0; h < v->nhosts; h++) {
        int k = 0;
        for (int i = 0; i < n; i++) if (where[i] == h) sub[k++] = tids[i];
        if (!k) continue;
        for (int i = 0; i < k; i++) {
            vpeer *p = vm_peer(v, (uint32_t)sub[i], 1);
            if (p) p->host = h;
        }
        spawn_on(v, parent, h, program, argv, sub, k, res);
        for (int i = 0, j = 0; i < n; i++) {
            if (where[i] != h) continue;
            if (res[j] == 0) started++;
            else {
                vms_death(v, (uint32_t)tids[i], VM_DEATH_NOSTART, res[j]);
                tids[i] = res[j];
            }
            j++;
        }
    }
    mem_free(where); mem_free(sub); mem_free(res);
    return started;
}

/* hooks.idle: the spawns tasks asked for, each answered with SPAWNED. */
static void on_idle(vm *v)
{
    vlaunch *L = v->lch;
    if (L->busy) return;
    L->busy = 1;
    while (L->sp) {
        vspawn *q = L->sp;
        L->sp = q->next;
        if (!L->sp) L->sp_tail = NULL;
        int tids[DAEMON_MAX_TASKS];
        int count = q->n ? spawn_for(v, q->tid, q->prog, q->argv, q->host, (int)q->n, tids)
                         : MURAL_EFORMAT;
        wire_buf b;
        wire_buf_init(&b);
        wire_put_i32(&b, count);
        wire_put_u32(&b, count >= 0 ? q->n : 0);
        for (uint32_t i = 0; count >= 0 && i < q->n; i++) wire_put_i32(&b, tids[i]);
        vpeer *pe = vm_peer(v, q->tid, 0);
        if (!b.err && pe && pe->send_conn >= 0)
            vmc_queue(v, pe->send_conn, FRAME_SPAWNED, q->id, v->tid, q->tid, b.data, b.len,
                      NULL, 0, 1, NULL);
        wire_buf_fini(&b);
        free_spawn(q);
    }
    L->busy = 0;
}

/* Queues KILL for tid to its daemon (no loop pass: callable from a frame handler). */
static int kill_local(vm *v, int tid, int sig)
{
    vpeer *p = vm_peer(v, (uint32_t)tid, 0);
    if (!p || p->host < 0) return vm_set_err(v, MURAL_ENOENT, "no task t%x", (unsigned)tid);
    if (p->announced) return 0;
    int ci = v->lch->daemon_conn[p->host];
    if (ci < 0) return vm_set_err(v, MURAL_EPEER, "host of t%x is lost", (unsigned)tid);
    uint8_t d[8];
    wire_be32_store(d, (uint32_t)tid);
    wire_be32_store(d + 4, (uint32_t)(sig > 0 ? sig : SIGKILL));
    return vmc_queue(v, ci, FRAME_KILL, 0, v->tid, 0, d, sizeof d, NULL, 0, 1, NULL);
}

static void queue_spawn(vm *v, vconn *c, const frame_hdr *h, wire_reader *r)
{
    vlaunch *L = v->lch;
    vspawn *q = mem_calloc(1, sizeof *q);
    if (!q) return;
    q->tid = c->peer;
    q->id = h->tag;
    int bad = wire_get_str(r, q->prog, sizeof q->prog, NULL) || wire_get_i32(r, &q->host, NULL) ||
              wire_get_u32(r, &q->n, NULL) || wire_get_u32(r, &q->argc, NULL) ||
              q->argc > DAEMON_MAX_ARGS || q->n == 0 || q->n > DAEMON_MAX_TASKS;
    if (bad) q->argc = 0;
    for (uint32_t i = 0; !bad && i < q->argc; i++) {
        char tmp[4096];
        bad = wire_get_str(r, tmp, sizeof tmp, NULL) || !(q->argv[i] = mem_strdup(tmp));
    }
    if (bad) q->n = 0;   /* answered with MURAL_EFORMAT by on_idle */
    if (L->sp_tail) L->sp_tail->next = q; else L->sp = q;
    L->sp_tail = q;
}

/* hooks.frame: the daemons' reports and the tasks' spawn and kill requests; the rest goes to
 * the services (task_srv.c). */
static void on_frame(vm *v, int ci, const frame_hdr *h, const uint8_t *p)
{
    vlaunch *L = v->lch;
    vconn *c = &v->conns[ci];
    wire_reader r;
    wire_reader_init(&r, p, h->len);
    uint32_t tid;
    int32_t a, b;
    if (c->kind == CK_DAEMON && h->type == FRAME_EXIT) {
        if (!wire_get_u32(&r, &tid, NULL) && !wire_get_i32(&r, &a, NULL) && !wire_get_i32(&r, &b, NULL))
            vms_death(v, tid, a, b);
    } else if (c->kind == CK_DAEMON && h->type == FRAME_OUTPUT) {
        uint8_t stream;
        const void *line;
        size_t len;
        if (!wire_get_u32(&r, &tid, NULL) && !wire_get_u8(&r, &stream, NULL) &&
            !wire_get_bytes_ref(&r, &line, &len, NULL) && L->out_fn)
            L->out_fn((int)tid, stream, line, len, L->out_ud);
    } else if (c->kind == CK_PEER && h->type == FRAME_SPAWN) {
        queue_spawn(v, c, h, &r);
    } else if (c->kind == CK_PEER && h->type == FRAME_KILL) {
        if (!wire_get_u32(&r, &tid, NULL) && !wire_get_i32(&r, &a, NULL)) kill_local(v, (int)tid, a);
    } else if (vms_frame(v, ci, h, p) == MURAL_ENOENT) {
        log_debug("launcher: ignoring %s frame", frame_type_name(h->type));
    }
}

/* Connects to and authenticates with the daemon of host h. */
static int connect_daemon(vm *v, int h, const uint8_t *secret, size_t slen, double timeout)
{
    vlaunch *L = v->lch;
    hostfile_entry *e = &L->hf.hosts[h];
    int fd;
    char dname[128];
    uint8_t ckey[SEAL_KEY];
    int rc = sock_connect(e->name, e->port, timeout, &fd, &v->err);
    if (!rc) {
        rc = auth_client(fd, secret, slen, "mural-launcher", timeout, dname, sizeof dname, ckey,
                         &v->err);
        if (!rc) rc = sock_local(fd, L->seen_ip[h], sizeof L->seen_ip[h], NULL, &v->err);
        if (rc) close(fd);
    }
    if (rc) { err_prefix(&v->err, e->name); return rc; }
    int ci = vmc_add(v, fd, CK_DAEMON, CS_READY, (uint32_t)h);
    if (ci < 0) { close(fd); return vm_set_err(v, ci, "out of memory"); }
    seal_start(&v->conns[ci].sl, ckey, 1);
    memset(ckey, 0, sizeof ckey);
    L->daemon_conn[h] = ci;
    v->hosts[h].alive = 1;
    log_debug("launcher: connected to %s:%d (%s)", e->name, e->port, dname);
    return 0;
}

/* Everything of vm_launch after the handle exists; on failure the caller ends the session. */
static int launch(vm *v, const char *hostfile_path, const char *secret_file, double timeout,
                  int min_up)
{
    uint8_t secret[AUTH_SECRET_MAX];
    size_t slen;
    vlaunch *L = v->lch = mem_calloc(1, sizeof *L);
    if (!L) return vm_set_err(v, MURAL_ENOMEM, "out of memory");
    v->hooks = (vm_hooks){ on_frame, vms_registered, on_host_lost, on_idle, on_fini };
    int rc = hostfile_load(hostfile_path, &L->hf, &v->err);
    if (rc) return rc;
    int n = L->hf.n;
    v->launcher = 1;
    v->tid = VM_LAUNCHER_TID;
    v->parent = 0;
    v->nhosts = n;
    v->hosts = mem_calloc((size_t)n, sizeof *v->hosts);
    L->daemon_conn = mem_alloc_array((size_t)n, sizeof(int));
    L->next_local = mem_calloc((size_t)n, sizeof(int));
    L->placed = mem_calloc((size_t)n, sizeof(int));
    L->seen_ip = mem_calloc((size_t)n, sizeof *L->seen_ip);
    L->why = mem_calloc((size_t)n, sizeof *L->why);
    if (!v->hosts || !L->daemon_conn || !L->next_local || !L->placed || !L->seen_ip || !L->why)
        return vm_set_err(v, MURAL_ENOMEM, "out of memory");
    for (int h = 0; h < n; h++) {
        hostfile_entry *e = &L->hf.hosts[h];
        v->hosts[h] = (vm_host){ e->name, e->port, e->slots, 0, L->why[h] };
        L->next_local[h] = 1;
        L->daemon_conn[h] = -1;
    }
    if ((rc = auth_random(v->nonce, sizeof v->nonce, &v->err)) != 0 || (rc = vms_init(v)) != 0)
        return rc;
    if ((rc = auth_load_secret(secret_file, secret, sizeof secret, &slen, &v->err)) != 0)
        return rc;
    auth_session_root(secret, slen, v->nonce, v->root);
    auth_task_keys(v->root, 0, v->key, NULL);
    /* Every host is tried; those that cannot be reached are marked down with the reason. */
    int up = 0, first_down = -1, first_rc = 0;
    for (int h = 0; h < n; h++) {
        err_clear(&v->err);
        int hr = connect_daemon(v, h, secret, slen, timeout);
        if (hr == MURAL_ENOMEM) { rc = hr; break; }
        if (hr) {
            snprintf(L->why[h], sizeof L->why[h], "%.159s", v->err.msg[0] ? v->err.msg : err_str(hr));
            if (first_down < 0) { first_down = h; first_rc = hr; }
            log_warn("launcher: %s:%d is down: %s", L->hf.hosts[h].name, L->hf.hosts[h].port, L->why[h]);
            continue;
        }
        up++;
    }
    memset(secret, 0, sizeof secret);
    if (rc) return rc;
    int need = min_up > 0 && min_up < n ? min_up : n;
    if (up < need)
        return vm_set_err(v, first_rc, "%d of %d host%s up, %d needed; first down: %s", up, n,
                          n == 1 ? "" : "s", need, L->why[first_down]);
    for (int h = 0; h < n; h++)
        if (!v->hosts[h].alive) vms_host_lost(v, h);
    /* One listener for the tasks: on the address the daemons see, or on all addresses when
     * they see different ones (a multi-homed launcher); hosts that are down do not count. */
    const char *bind = NULL;
    for (int h = 0; h < n; h++) {
        if (!v->hosts[h].alive) continue;
        if (!bind) bind = L->seen_ip[h];
        else if (strcmp(L->seen_ip[h], bind)) bind = "0.0.0.0";
    }
    snprintf(v->myip, sizeof v->myip, "%s", bind);
    return vmc_listen(v, bind, 128);
}

int vm_launch(const char *hostfile_path, const char *secret_file, double timeout, vm **out,
              mural_error *e)
{
    return vm_launch_some(hostfile_path, secret_file, timeout, 0, out, e);
}

int vm_launch_some(const char *hostfile_path, const char *secret_file, double timeout, int min_up,
                   vm **out, mural_error *e)
{
    *out = NULL;
    vm *v = vmc_create();
    if (!v) return err_set(e, MURAL_ENOMEM, "out of memory");
    int rc = launch(v, hostfile_path, secret_file, timeout, min_up);
    if (rc) {
        if (e) *e = v->err;
        if (e) e->code = rc;
        vm_exit(v);
        return rc;
    }
    *out = v;
    return 0;
}

int vm_halt(vm *v)
{
    if (!v) return MURAL_EINVAL;
    if (!v->launcher) return vm_set_err(v, MURAL_EUNSUP, "only the launcher can halt the daemons");
    for (int h = 0; h < v->nhosts; h++)
        if (v->lch->daemon_conn[h] >= 0)
            vmc_queue(v, v->lch->daemon_conn[h], FRAME_HALT, 0, v->tid, 0, NULL, 0, NULL, 0, 1, NULL);
    vm_exit(v);
    return 0;
}

void vm_set_output(vm *v, vm_output_fn *fn, void *ud)
{
    if (!v || !v->launcher) return;
    v->lch->out_fn = fn;
    v->lch->out_ud = ud;
}

/* A task's spawn: the launcher does it on the task's behalf (on_idle). */
static int spawn_remote(vm *v, const char *program, char *const argv[], int host, int n, int *tids)
{
    if (v->launcher_conn < 0) return vm_set_err(v, MURAL_EPEER, "the session ended");
    if (n <= 0 || n > DAEMON_MAX_TASKS) return vm_set_err(v, MURAL_EINVAL, "bad count");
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
    int rc = b.err ? b.err : vm_request(v, v->launcher_conn, FRAME_SPAWN, b.data, b.len,
                                        FRAME_SPAWNED, 120.0, &r);
    wire_buf_fini(&b);
    if (rc) return vm_set_err(v, rc, "spawn request failed: %s", err_str(rc));
    wire_reader rd;
    wire_reader_init(&rd, r->data, r->len);
    int32_t count, x;
    uint32_t k;
    if (wire_get_i32(&rd, &count, NULL) || wire_get_u32(&rd, &k, NULL) || (count >= 0 && k != (uint32_t)n))
        count = MURAL_EPROTO;
    for (int i = 0; count >= 0 && i < n; i++) {
        if (wire_get_i32(&rd, &x, NULL)) { count = MURAL_EPROTO; break; }
        tids[i] = x;
    }
    vm_reply_free(r);
    if (count < 0) return vm_set_err(v, count, "spawn of %s refused: %s", program, err_str(count));
    return count;
}

int vm_spawn(vm *v, const char *program, char *const argv[], int host, int n, int *tids)
{
    if (!v) return MURAL_EINVAL;
    if (!v->launcher) return spawn_remote(v, program, argv, host, n, tids);
    return spawn_for(v, v->tid, program, argv, host, n, tids);
}

/* Queues a control frame to the launcher (tasks) and starts writing it. */
static int to_launcher(vm *v, int type, const void *p, size_t n)
{
    if (v->launcher_conn < 0) return vm_set_err(v, MURAL_EPEER, "the session ended");
    int rc = vmc_queue(v, v->launcher_conn, type, 0, v->tid, VM_LAUNCHER_TID, p, n, NULL, 0, 1, NULL);
    if (!rc) rc = vmc_pump(v, 0);
    return rc;
}

int vm_kill(vm *v, int tid, int sig)
{
    if (!v) return MURAL_EINVAL;
    uint8_t d[8];
    wire_be32_store(d, (uint32_t)tid);
    wire_be32_store(d + 4, (uint32_t)sig);
    if (!v->launcher) return to_launcher(v, FRAME_KILL, d, sizeof d);
    int rc = kill_local(v, tid, sig);
    if (!rc) rc = vmc_pump(v, 0);
    return rc;
}

int vm_notify(vm *v, int what, int tag, const int *list, int n)
{
    if (!v) return MURAL_EINVAL;
    if ((what != VM_NOTIFY_EXIT && what != VM_NOTIFY_HOST) || tag < 0 || n < 0 || n > 256)
        return vm_set_err(v, MURAL_EINVAL, "bad notify request");
    if (v->launcher) return vms_notify_local(v, v->tid, what, tag, list, n);
    wire_buf b;
    wire_buf_init(&b);
    wire_put_i32(&b, what);
    wire_put_i32(&b, tag);
    wire_put_u32(&b, (uint32_t)n);
    for (int i = 0; i < n; i++) wire_put_u32(&b, (uint32_t)list[i]);
    int rc = b.err ? b.err : to_launcher(v, FRAME_NOTIFY, b.data, b.len);
    wire_buf_fini(&b);
    return rc;
}
