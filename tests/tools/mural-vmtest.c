/* mural-vmtest: exercises the virtual machine for the integration tests (tests/integration).
 *
 * As launcher:  mural-vmtest --hosts FILE --secret FILE [--pids FILE] [--n N] TEST
 *   TEST = ring | alltoall | group | notify | linger | stophost | killsend | spawnbad | tree
 *   (N: 1..256 tasks, default 8; more is refused with the usage message)
 * Raw clients (no session): mural-vmtest --raw KIND HOST PORT [SECRET]
 * A proxy relaying one byte at a time: mural-vmtest --dribble HOST PORT
 *   KIND = garbage | oversize | silent | replay | busy
 * As a task (started by murald, MURAL_TID set) argv[1] names the role.
 * Exit status 0 when the test passed; messages say what failed. */
#include <netinet/in.h>
#include <netinet/tcp.h>
#include <poll.h>
#include <signal.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>
#include <unistd.h>

#include "core/clock.h"
#include "core/mem.h"
#include "net/auth.h"
#include "net/frame.h"
#include "net/hmac.h"
#include "net/link.h"
#include "net/sock.h"
#include "net/task.h"

#define T_LIST 1
#define T_RING 2
#define T_DONE 3
#define T_BIG  4
#define T_BC   5
#define T_PID  6
#define T_NOTE 8
#define T_WAKE 7
#define BIG    (1u << 20)
#define VMT_MAX 256         /* most tasks one test spawns (--n); arrays are sized by it */

static int fails;
static vm *ses;                 /* this process's session */
static mural_error ses_err;
#define CHECK(c, ...) do { if (!(c)) { fprintf(stderr, "FAIL: " __VA_ARGS__); fputc('\n', stderr); fails++; } } while (0)

static uint32_t fnv(const uint8_t *p, size_t n)
{
    uint32_t h = 2166136261u;
    for (size_t i = 0; i < n; i++) h = (h ^ p[i]) * 16777619u;
    return h;
}

static void fill(uint8_t *p, size_t n, int from, int to)
{
    uint32_t x = (uint32_t)(from * 7919 + to * 104729 + 1);
    for (size_t i = 0; i < n; i++) { x = x * 1103515245u + 12345u; p[i] = (uint8_t)(x >> 16); }
}

/* ---- task side ---- */

static int get_list(int *tids, int *n, int *me)
{
    vm_msg *m;
    int rc = vm_recv(ses, VM_LAUNCHER_TID, T_LIST, 60, &m);
    if (rc) return rc;
    int32_t k, idx;
    wire_get_i32(&m->rd, &k, NULL);
    wire_get_i32(&m->rd, &idx, NULL);
    if (k < 1 || k > VMT_MAX || idx < 0 || idx >= k) {
        vm_msg_free(ses, m);
        return MURAL_EFORMAT;
    }
    for (int i = 0; i < k; i++) wire_get_i32(&m->rd, &tids[i], NULL);
    *n = k;
    *me = idx;
    vm_msg_free(ses, m);
    return 0;
}

static int report(int tag, int32_t a, int32_t b)
{
    wire_buf *s = vm_initsend(ses);
    wire_put_i32(s, a);
    wire_put_i32(s, b);
    wire_put_i32(s, (int32_t)getpid());
    return vm_send(ses, VM_LAUNCHER_TID, tag);
}

static int task_ring(void)
{
    int tids[VMT_MAX], n, me;
    if (get_list(tids, &n, &me)) return 1;
    int next = tids[(me + 1) % n], prev = tids[(me + n - 1) % n];
    int32_t hops = 0, sum = 0;
    for (int round = 0; round < 3; round++) {
        if (me == 0) {
            wire_buf *s = vm_initsend(ses);
            wire_put_i32(s, 1);
            wire_put_i32(s, tids[0]);
            vm_send(ses, next, T_RING);
        }
        vm_msg *m;
        if (vm_recv(ses, prev, T_RING, 60, &m)) return 2;
        wire_get_i32(&m->rd, &hops, NULL);
        wire_get_i32(&m->rd, &sum, NULL);
        vm_msg_free(ses, m);
        if (me != 0) {
            wire_buf *s = vm_initsend(ses);
            wire_put_i32(s, hops + 1);
            wire_put_i32(s, sum + vm_mytid(ses));
            vm_send(ses, next, T_RING);
        }
    }
    printf("ring ok index %d\n", me);
    fflush(stdout);
    fprintf(stderr, "stderr line from index %d\n", me);
    return report(T_DONE, hops, sum) ? 3 : 0;
}

static int task_alltoall(void)
{
    int tids[VMT_MAX], n, me;
    if (get_list(tids, &n, &me)) return 1;
    uint8_t *buf = mem_alloc(BIG), *want = mem_alloc(BIG);
    int good = 0;
    for (int k = 1; k < n; k++) {   /* staggered order so everybody sends and receives at once */
        int to = (me + k) % n;
        fill(buf, BIG, me, to);
        wire_buf *s = vm_initsend(ses);
        wire_put_i32(s, me);
        wire_put_u32(s, fnv(buf, BIG));
        wire_put_u32(s, BIG);
        if (vm_sendv(ses, tids[to], T_BIG, buf, BIG)) return 2;
    }
    for (int k = 1; k < n; k++) {
        vm_msg *m;
        if (vm_recv(ses, VM_ANY, T_BIG, 120, &m)) return 3;
        int32_t from;
        uint32_t sum, len;
        wire_get_i32(&m->rd, &from, NULL);
        wire_get_u32(&m->rd, &sum, NULL);
        wire_get_u32(&m->rd, &len, NULL);
        if (len == BIG && wire_remaining(&m->rd) == BIG && from >= 0 && from < n &&
            m->src == tids[from]) {
            const uint8_t *p = m->rd.p + m->rd.pos;
            fill(want, BIG, from, me);
            if (fnv(p, BIG) == sum && !memcmp(p, want, BIG)) good++;
        }
        vm_msg_free(ses, m);
    }
    mem_free(buf);
    mem_free(want);
    return report(T_DONE, good, n - 1) ? 4 : 0;
}

static int task_group(void)
{
    int tids[VMT_MAX], n, me;
    if (get_list(tids, &n, &me)) return 1;
    int inst = vm_joingroup(ses, "render");
    if (inst < 0) return 2;
    if (vm_barrier(ses, "render", n) != 0) return 3;
    int size = vm_gsize(ses, "render");
    int32_t val = -1;
    if (inst == 0) {
        wire_buf *s = vm_initsend(ses);
        wire_put_i32(s, 4242);
        if (vm_bcast(ses, "render", T_BC)) return 4;
        val = 4242;
    } else {
        vm_msg *m;
        if (vm_recv(ses, VM_ANY, T_BC, 60, &m)) return 5;
        wire_get_i32(&m->rd, &val, NULL);
        vm_msg_free(ses, m);
    }
    if (vm_barrier(ses, "render", n) != 0) return 6;
    report(T_DONE, val, size);
    vm_lvgroup(ses, "render");
    return 0;
}

/* killsend (issue 14 item 2): list = { receiver, sender }.  The sender says hello (so the
 * peer connection is up), waits for the receiver's go, reports its pid and starts a 64 MiB
 * vm_sendv, during which the launcher SIGKILLs it.  The receiver stops reading for 1.5 s (so
 * the sender is stuck mid-message), then receives: it must get MURAL_EPEER and no message. */
#define KILLSEND_BYTES (64u << 20)

static int task_bigsend(void)
{
    int tids[VMT_MAX], n, me;
    if (get_list(tids, &n, &me) || n != 2) return 1;
    wire_buf *s = vm_initsend(ses);
    wire_put_i32(s, 1);
    if (vm_send(ses, tids[0], T_RING)) return 2;
    vm_msg *m;
    if (vm_recv(ses, tids[0], T_WAKE, 60, &m)) return 3;
    vm_msg_free(ses, m);
    uint8_t *big = mem_alloc(KILLSEND_BYTES);
    if (!big) return 4;
    memset(big, 0xa5, KILLSEND_BYTES);
    if (report(T_PID, 0, 0)) return 5;
    vm_initsend(ses);
    int rc = vm_sendv(ses, tids[0], T_BIG, big, KILLSEND_BYTES);   /* killed in here */
    mem_free(big);
    return rc ? 6 : 7;                     /* reaching this line at all means no kill */
}

static int task_bigrecv(void)
{
    int tids[VMT_MAX], n, me;
    if (get_list(tids, &n, &me) || n != 2) return 1;
    vm_msg *m;
    if (vm_recv(ses, tids[1], T_RING, 60, &m)) return 2;
    vm_msg_free(ses, m);
    vm_initsend(ses);
    if (vm_send(ses, tids[1], T_WAKE)) return 3;
    struct timespec ts = { 1, 500000000 };
    nanosleep(&ts, NULL);                  /* not reading: the sender blocks mid-message */
    int rc = vm_recv(ses, tids[1], T_BIG, 30, &m);
    long long len = -1;
    if (rc == 0) { len = (long long)m->len; vm_msg_free(ses, m); }
    return report(T_DONE, rc, (int32_t)(len < 0 ? -1 : len >> 10)) ? 4 : 0;
}

static int task_sleeper(void)
{
    report(T_PID, 0, 0);
    vm_msg *m;
    vm_recv(ses, VM_LAUNCHER_TID, T_WAKE, 120, &m);
    return 0;
}

static int task_waiter(void)
{
    vm_msg *m;
    if (vm_recv(ses, VM_LAUNCHER_TID, T_LIST, 60, &m)) return 1;
    int32_t victim;
    wire_get_i32(&m->rd, &victim, NULL);
    vm_msg_free(ses, m);
    vm_notify(ses, VM_NOTIFY_EXIT, T_NOTE, &victim, 1);
    report(T_PID, 0, 0);
    /* Blocked on the victim: must come back with MURAL_EPEER once it is killed. */
    int rc = vm_recv(ses, victim, T_RING, 60, &m);
    int32_t kind = -1, code = -1, who = 0;
    vm_msg *nt;
    if (vm_recv(ses, VM_ANY, T_NOTE, 30, &nt) == 0) {
        wire_get_i32(&nt->rd, &who, NULL);
        wire_get_i32(&nt->rd, &kind, NULL);
        wire_get_i32(&nt->rd, &code, NULL);
        vm_msg_free(ses, nt);
    }
    return report(T_DONE, rc, who == victim ? kind * 100 + code : -1) ? 2 : 0;
}

/* tree: a task spawns its own children (through the launcher) and kills one. */
static int task_child(void)
{
    wire_buf *s = vm_initsend(ses);
    wire_put_i32(s, vm_parent(ses));
    if (vm_send(ses, vm_parent(ses), T_DONE)) return 1;
    vm_msg *m;
    if (vm_recv(ses, vm_parent(ses), T_WAKE, 60, &m)) return 2;
    vm_msg_free(ses, m);
    return 0;
}

static int task_parent(void)
{
    int kids[3], ok = 1;
    char *args[] = { (char *)"child", NULL };
    const vm_host *hosts;
    int nh = 0;
    vm_config(ses, &hosts, &nh);
    if (nh < 1 || !hosts || hosts[0].name != NULL) ok = 0;
    if (vm_spawn(ses, "mural-vmtest", args, -1, 3, kids) != 3) return 1;
    for (int k = 0; k < 3; k++) {
        vm_msg *m;
        if (vm_recv(ses, VM_ANY, T_DONE, 60, &m)) return 2;
        int32_t par = 0, known = 0;
        wire_get_i32(&m->rd, &par, NULL);
        for (int i = 0; i < 3; i++) known |= m->src == kids[i];
        if (par != vm_mytid(ses) || !known) ok = 0;
        vm_msg_free(ses, m);
    }
    vm_notify(ses, VM_NOTIFY_EXIT, T_NOTE, &kids[0], 1);
    vm_kill(ses, kids[0], 9);
    vm_msg *m;
    int32_t who = 0, kind = -1, code = -1;
    /* from any source: the notify comes through the launcher, while the child's death can
     * reach us first over its own connection, and a receive from a dead tid with nothing of
     * it queued returns MURAL_EPEER at once */
    if (vm_recv(ses, VM_ANY, T_NOTE, 60, &m) == 0) {
        wire_get_i32(&m->rd, &who, NULL);
        wire_get_i32(&m->rd, &kind, NULL);
        wire_get_i32(&m->rd, &code, NULL);
        vm_msg_free(ses, m);
    }
    if (who != kids[0] || kind != VM_DEATH_SIGNAL || code != 9) ok = 0;
    vm_initsend(ses);
    vm_mcast(ses, kids + 1, 2, T_WAKE);
    char *bad[] = { NULL };
    int t;
    if (vm_spawn(ses, "../x", bad, 0, 1, &t) >= 0) ok = 0;   /* the launcher's checks apply */
    return report(T_DONE, ok, 3) ? 3 : 0;
}

static int run_task(int argc, char **argv)
{
    if (vm_attach(&ses, &ses_err) != 0) { fprintf(stderr, "attach: %s\n", ses_err.msg); return 10; }
    const char *role = argc > 1 ? argv[1] : "";
    int rc = !strcmp(role, "ring") ? task_ring() : !strcmp(role, "alltoall") ? task_alltoall()
           : !strcmp(role, "group") ? task_group() : !strcmp(role, "sleeper") ? task_sleeper()
           : !strcmp(role, "waiter") ? task_waiter() : !strcmp(role, "parent") ? task_parent()
           : !strcmp(role, "child") ? task_child() : !strcmp(role, "bigsend") ? task_bigsend()
           : !strcmp(role, "bigrecv") ? task_bigrecv() : 11;
    if (rc) fprintf(stderr, "role %s failed (%d): %s\n", role, rc, vm_error(ses));
    vm_exit(ses);
    return rc;
}

/* ---- launcher side ---- */

static FILE *pidf;

static void on_output(int tid, int stream, const char *line, size_t len, void *ud)
{
    (void)ud;
    printf("[t%x%s] %.*s\n", (unsigned)tid, stream == 2 ? " err" : "", (int)len, line);
    fflush(stdout);
}

static void send_list(const int *tids, int n)
{
    for (int i = 0; i < n; i++) {
        wire_buf *s = vm_initsend(ses);
        wire_put_i32(s, n);
        wire_put_i32(s, i);
        for (int k = 0; k < n; k++) wire_put_i32(s, tids[k]);
        CHECK(vm_send(ses, tids[i], T_LIST) == 0, "send list to t%x: %s", tids[i], vm_error(ses));
    }
}

/* Collects n T_DONE (or tag) reports: a[i], b[i] by sender index. */
static int collect(const int *tids, int n, int tag, int32_t *a, int32_t *b, double timeout)
{
    int got = 0;
    while (got < n) {
        vm_msg *m;
        int rc = vm_recv(ses, VM_ANY, tag, timeout, &m);
        if (rc) { fprintf(stderr, "FAIL: waiting for reports: %s\n", vm_error(ses)); return got; }
        int32_t x, y, pid;
        wire_get_i32(&m->rd, &x, NULL);
        wire_get_i32(&m->rd, &y, NULL);
        wire_get_i32(&m->rd, &pid, NULL);
        for (int i = 0; i < n; i++)
            if (tids[i] == m->src) { a[i] = x; b[i] = y; got++; }
        if (pidf) { fprintf(pidf, "%d\n", pid); fflush(pidf); }
        vm_msg_free(ses, m);
    }
    return got;
}

static int spawn_n(const char *role, int n, int *tids)
{
    char *args[] = { (char *)role, NULL };
    int k = vm_spawn(ses, "mural-vmtest", args, -1, n, tids);
    CHECK(k == n, "spawned %d of %d %s tasks: %s", k, n, role, vm_error(ses));
    return k == n;
}

static int launcher(const char *test, int n)
{
    int tids[VMT_MAX];
    int32_t a[VMT_MAX], b[VMT_MAX];
    if (!strcmp(test, "ring") || !strcmp(test, "alltoall") || !strcmp(test, "group")) {
        if (!spawn_n(test, n, tids)) return 1;
        const vm_host *hosts;
        int nh;
        vm_config(ses, &hosts, &nh);
        int used[256] = { 0 };
        for (int i = 0; i < n; i++) used[((tids[i] >> 16) - 1) & 255]++;
        for (int h = 0; h < nh; h++) CHECK(used[h] > 0, "no task on host %d", h);
        send_list(tids, n);
        double t0 = clock_now();
        int got = collect(tids, n, T_DONE, a, b, 180);
        CHECK(got == n, "%d of %d reports", got, n);
        long tidsum = 0;
        for (int i = 1; i < n; i++) tidsum += tids[i];
        for (int i = 0; i < got; i++) {
            if (!strcmp(test, "ring") && i == 0)
                CHECK(a[0] == n && b[0] == tids[0] + tidsum, "ring: hops %d sum %d", a[0], b[0]);
            if (!strcmp(test, "alltoall"))
                CHECK(a[i] == b[i] && a[i] == n - 1, "alltoall: task %d verified %d of %d", i, a[i], b[i]);
            if (!strcmp(test, "group"))
                CHECK(a[i] == 4242 && b[i] == n, "group: task %d got %d, size %d", i, a[i], b[i]);
        }
        printf("%s: %d tasks on %d hosts, %.2f s\n", test, n, nh, clock_now() - t0);
        vm_serve(ses, 0.3);   /* let the last output lines and exits arrive */
        return 0;
    }
    if (!strcmp(test, "notify")) {
        int s[1], w[1];
        if (!spawn_n("sleeper", 1, s) || !spawn_n("waiter", 1, w)) return 1;
        int both[2] = { s[0], w[0] };
        vm_notify(ses, VM_NOTIFY_EXIT, T_NOTE, both, 2);
        wire_buf *sb = vm_initsend(ses);
        wire_put_i32(sb, s[0]);
        vm_send(ses, w[0], T_LIST);
        int32_t pid_s = 0;
        for (int k = 0; k < 2; k++) {
            vm_msg *m;
            if (vm_recv(ses, VM_ANY, T_PID, 60, &m)) { CHECK(0, "no pid report"); return 1; }
            int32_t x, y, pid;
            wire_get_i32(&m->rd, &x, NULL); wire_get_i32(&m->rd, &y, NULL); wire_get_i32(&m->rd, &pid, NULL);
            if (m->src == s[0]) pid_s = pid;
            if (pidf) fprintf(pidf, "%d\n", pid);
            vm_msg_free(ses, m);
        }
        if (pidf) fflush(pidf);
        CHECK(pid_s > 1, "sleeper pid");
        if (pid_s > 1) kill((pid_t)pid_s, SIGKILL);          /* kill -9 from outside */
        vm_msg *m;
        int rc = vm_recv(ses, s[0], T_NOTE, 60, &m);
        CHECK(rc == 0, "no notify for the killed task: %s", vm_error(ses));
        if (!rc) {
            int32_t who, kind, code;
            wire_get_i32(&m->rd, &who, NULL); wire_get_i32(&m->rd, &kind, NULL); wire_get_i32(&m->rd, &code, NULL);
            CHECK(who == s[0] && kind == VM_DEATH_SIGNAL && code == 9, "notify: t%x kind %d code %d", who, kind, code);
            vm_msg_free(ses, m);
        }
        int got = collect(w, 1, T_DONE, a, b, 60);
        CHECK(got == 1 && a[0] == MURAL_EPEER && b[0] == 109,
              "waiter: recv gave %d, notify %d (want %d, 109)", a[0], b[0], MURAL_EPEER);
        rc = vm_recv(ses, w[0], T_NOTE, 30, &m);
        CHECK(rc == 0, "no notify for the waiter's normal exit");
        if (!rc) vm_msg_free(ses, m);
        printf("notify: ok\n");
        return 0;
    }
    if (!strcmp(test, "tree")) {
        if (!spawn_n("parent", 1, tids)) return 1;
        int got = collect(tids, 1, T_DONE, a, b, 120);
        CHECK(got == 1 && a[0] == 1 && b[0] == 3, "tree: parent reported %d", a[0]);
        int nt = tids[0];
        vm_notify(ses, VM_NOTIFY_EXIT, T_NOTE, &nt, 1);
        vm_msg *m;
        CHECK(vm_recv(ses, nt, T_NOTE, 30, &m) == 0, "tree: parent did not exit");
        vm_msg_free(ses, m);
        printf("tree: ok\n");
        return 0;
    }
    if (!strcmp(test, "linger")) {
        /* Tasks still running when the launcher leaves must be killed by their daemons. */
        if (!spawn_n("sleeper", n, tids)) return 1;
        collect(tids, n, T_PID, a, b, 60);
        printf("linger: %d sleepers running, leaving\n", n);
        return 0;
    }
    if (!strcmp(test, "stophost")) {
        /* n sleepers; then the test stops host 0's daemon: the launcher must hear that the
         * host is lost and that every sleeper on it died, and keep the others. */
        if (!spawn_n("sleeper", n, tids)) return 1;
        int on0 = 0, hosts[1] = { 0 };
        for (int i = 0; i < n; i++) on0 += ((tids[i] >> 16) - 1) == 0;
        CHECK(on0 > 0 && on0 < n, "stophost: %d of %d sleepers on host 0", on0, n);
        vm_notify(ses, VM_NOTIFY_HOST, T_NOTE, hosts, 1);
        vm_notify(ses, VM_NOTIFY_EXIT, T_NOTE, tids, n);
        if (collect(tids, n, T_PID, a, b, 60) != n) return 1;
        printf("stophost: %d sleepers running, %d on host 0\n", n, on0);
        fflush(stdout);
        int host_lost = 0, dead0 = 0, dead_other = 0;
        double end = clock_now() + 60;
        while ((!host_lost || dead0 < on0) && clock_now() < end) {
            vm_msg *m;
            if (vm_recv(ses, VM_ANY, T_NOTE, end - clock_now(), &m)) break;
            int32_t who, kind, code;
            wire_get_i32(&m->rd, &who, NULL); wire_get_i32(&m->rd, &kind, NULL);
            wire_get_i32(&m->rd, &code, NULL);
            if (m->src == 0) host_lost += who == 0 && kind == VM_DEATH_HOST;
            else if (((who >> 16) - 1) == 0) dead0++;
            else dead_other++;
            vm_msg_free(ses, m);
        }
        CHECK(host_lost == 1, "stophost: no notify that host 0 was lost");
        CHECK(dead0 == on0, "stophost: %d of %d sleepers on host 0 reported dead", dead0, on0);
        CHECK(dead_other == 0, "stophost: %d sleepers on other hosts reported dead", dead_other);
        if (!fails) printf("stophost: host 0 lost, its %d sleepers dead, %d others alive\n", on0,
                           n - on0);
        return 0;
    }
    if (!strcmp(test, "killsend")) {
        int t[2];
        if (!spawn_n("bigrecv", 1, t) || !spawn_n("bigsend", 1, t + 1)) return 1;
        send_list(t, 2);
        vm_msg *m;
        if (vm_recv(ses, t[1], T_PID, 60, &m)) { CHECK(0, "killsend: sender never started"); return 1; }
        int32_t x, y, pid;
        wire_get_i32(&m->rd, &x, NULL); wire_get_i32(&m->rd, &y, NULL); wire_get_i32(&m->rd, &pid, NULL);
        vm_msg_free(ses, m);
        if (pidf) { fprintf(pidf, "%d\n", pid); fflush(pidf); }
        vm_serve(ses, 0.5);                        /* the sender is now inside its 64 MiB send */
        CHECK(pid > 1 && kill((pid_t)pid, SIGKILL) == 0, "killsend: cannot kill pid %d", pid);
        int got = collect(t, 1, T_DONE, a, b, 60);
        CHECK(got == 1, "killsend: no report from the receiver");
        if (got == 1) {
            CHECK(a[0] == MURAL_EPEER && b[0] == -1,
                  "killsend: receiver got rc %d and a message of %d KiB (want EPEER, none)",
                  a[0], b[0]);
            if (a[0] == MURAL_EPEER && b[0] == -1)
                printf("killsend: sender killed mid-way through 64 MiB, receiver got EPEER and "
                       "no message\n");
        }
        return 0;
    }
    if (!strcmp(test, "spawnbad")) {
        char *args[] = { NULL };
        int t[1];
        CHECK(vm_spawn(ses, "../../bin/sh", args, 0, 1, t) == MURAL_EINVAL, "path accepted");
        CHECK(vm_spawn(ses, "no-such-program", args, 0, 1, t) == 0 && t[0] == MURAL_ENOENT,
              "missing program: %d", t[0]);
        printf("spawnbad: ok\n");
        return 0;
    }
    fprintf(stderr, "unknown test %s\n", test);
    return 2;
}

/* ---- a proxy that forwards one byte at a time ---- */

/* mural-vmtest --dribble TOHOST TOPORT: listens on 127.0.0.1 (a free port, printed as
 * "port N"), and relays every accepted connection to TOHOST:TOPORT one byte per write, 50 us
 * apart, both ways, so whoever reads sees frames arrive a byte at a time.  Runs until
 * killed, at most 300 s. */
#define DRIB_MAX 32

static int dribble(const char *host, int port)
{
    int lfd, lport, a[DRIB_MAX], b[DRIB_MAX], np = 0;
    mural_error e = { 0 };
    if (sock_listen("127.0.0.1", 0, 8, &lfd, &e) || sock_local(lfd, NULL, 0, &lport, &e)) {
        fprintf(stderr, "dribble: %s\n", e.msg);
        return 1;
    }
    printf("port %d\n", lport);
    fflush(stdout);
    double end = clock_now() + 300;
    long bytes = 0;
    while (clock_now() < end) {
        struct pollfd pf[1 + 2 * DRIB_MAX];
        pf[0] = (struct pollfd){ lfd, POLLIN, 0 };
        for (int i = 0; i < np; i++) {
            pf[1 + 2 * i] = (struct pollfd){ a[i], POLLIN, 0 };
            pf[2 + 2 * i] = (struct pollfd){ b[i], POLLIN, 0 };
        }
        int polled = np;
        if (poll(pf, (nfds_t)(1 + 2 * polled), 200) < 0) continue;
        for (int i = 0; i < polled; i++)
            for (int k = 0; k < 2 && a[i] >= 0; k++) {
                if (!(pf[1 + 2 * i + k].revents & (POLLIN | POLLHUP | POLLERR))) continue;
                int from = k ? b[i] : a[i], to = k ? a[i] : b[i];
                uint8_t c;
                ssize_t r = read(from, &c, 1);
                if (r == 1 && write(to, &c, 1) == 1) {
                    bytes++;
                    struct timespec ts = { 0, 50000 };
                    nanosleep(&ts, NULL);
                    continue;
                }
                /* one side ended: close the pair */
                fprintf(stderr, "dribble: a connection closed, %ld bytes relayed so far\n",
                        bytes);
                close(a[i]);
                close(b[i]);
                a[i] = b[i] = -1;
            }
        int k = 0;                            /* drop the closed pairs */
        for (int i = 0; i < np; i++)
            if (a[i] >= 0) { a[k] = a[i]; b[k] = b[i]; k++; }
        np = k;
        if ((pf[0].revents & POLLIN) && np < DRIB_MAX) {
            int c, d;
            if (sock_accept(lfd, &c, NULL, 0, NULL) == 0) {
                if (sock_connect(host, port, 5, &d, NULL) == 0) {
                    int one = 1;      /* every 1-byte write its own segment (no Nagle) */
                    setsockopt(c, IPPROTO_TCP, TCP_NODELAY, &one, sizeof one);
                    setsockopt(d, IPPROTO_TCP, TCP_NODELAY, &one, sizeof one);
                    a[np] = c; b[np] = d; np++;
                } else {
                    close(c);
                }
            }
        }
    }
    fprintf(stderr, "dribble: relayed %ld bytes\n", bytes);
    return 0;
}

/* ---- raw clients against a daemon ---- */

/* Waits for the daemon to end the connection (EOF or a REFUSE then EOF) within limit s. */
static int expect_closed(int fd, double limit, char *why, size_t cap)
{
    double end = clock_now() + limit;
    why[0] = 0;
    for (;;) {
        uint8_t b[4096];
        double left = end - clock_now();
        if (left <= 0 || sock_wait(fd, POLLIN, left, NULL)) return 0;
        ssize_t r = read(fd, b, sizeof b);
        if (r <= 0) return 1;
        frame_hdr h;
        if (r >= FRAME_HDR && frame_decode(b, &h, NULL) == 0 && h.type == FRAME_REFUSE &&
            r >= FRAME_HDR + 4) {
            wire_reader rd;
            wire_reader_init(&rd, b + FRAME_HDR, (size_t)r - FRAME_HDR);
            wire_get_str(&rd, why, cap, NULL);
        }
    }
}

static int raw(const char *kind, const char *host, int port, const char *secret)
{
    int fd;
    mural_error e = { 0 };
    char why[256] = "";
    if (sock_connect(host, port, 5, &fd, &e)) { fprintf(stderr, "FAIL: %s\n", e.msg); return 1; }
    if (!strcmp(kind, "garbage")) {
        const char junk[] = "GET / HTTP/1.0\r\nHost: x\r\n\r\nthis is not a mural frame";
        sock_write_full(fd, junk, sizeof junk, 5, NULL);
        CHECK(expect_closed(fd, 10, why, sizeof why), "daemon kept a garbage connection open");
    } else if (!strcmp(kind, "oversize")) {
        frame_hdr h;
        uint8_t b[FRAME_HDR];
        frame_make(&h, FRAME_HELLO, 0, 0, 0, 100u << 20);
        h.len = 100u << 20;   /* encode by hand: frame_make does not validate */
        frame_encode(&h, b);
        sock_write_full(fd, b, sizeof b, 5, NULL);
        CHECK(expect_closed(fd, 10, why, sizeof why), "daemon accepted a 100 MiB HELLO");
    } else if (!strcmp(kind, "silent")) {
        double t0 = clock_now();
        CHECK(expect_closed(fd, 30, why, sizeof why), "silent client not timed out");
        printf("silent client dropped after %.1f s\n", clock_now() - t0);
    } else if (!strcmp(kind, "busy")) {
        /* Opens many idle connections: the daemon keeps only a few unauthenticated ones and
         * drops the others (the oldest first), long before the handshake timeout. */
        int fds[32], dropped = 0;
        fds[0] = fd;
        for (int i = 1; i < 32; i++) if (sock_connect(host, port, 5, &fds[i], NULL)) fds[i] = -1;
        for (int i = 0; i < 32; i++) {
            if (fds[i] < 0) continue;
            if (!sock_wait(fds[i], POLLIN, 0.5, NULL) && expect_closed(fds[i], 0.5, why, sizeof why)) dropped++;
        }
        for (int i = 1; i < 32; i++) if (fds[i] >= 0) close(fds[i]);
        CHECK(dropped >= 16, "only %d of 32 idle connections dropped", dropped);
        printf("busy: %d of 32 idle connections dropped\n", dropped);
    } else if (!strcmp(kind, "replay")) {
        /* Capture a genuine handshake's client frames, then replay them on a new connection. */
        uint8_t key[AUTH_SECRET_MAX], nc[AUTH_NONCE], buf[FRAME_MAX_AUTH], mac[32];
        size_t kl;
        if (!secret || auth_load_secret(secret, key, sizeof key, &kl, &e)) {
            fprintf(stderr, "FAIL: secret: %s\n", e.msg);
            return 1;
        }
        auth_random(nc, sizeof nc, NULL);
        wire_buf hello;
        wire_buf_init(&hello);
        wire_put_u32(&hello, FRAME_VERSION);
        wire_put_raw(&hello, nc, sizeof nc);
        wire_put_str(&hello, "replayer");
        frame_hdr h;
        link_send(fd, FRAME_HELLO, 0, 0, 0, hello.data, hello.len, 5, NULL);
        CHECK(link_recv(fd, &h, buf, sizeof buf, 5, &e) == 0 && h.type == FRAME_CHALLENGE, "no challenge");
        /* Client MAC as auth.c computes it: HMAC(K, "mural-client" || Ns || Nc). */
        hmac_ctx c;
        hmac_init(&c, key, kl);
        hmac_update(&c, "mural-client", 12);
        hmac_update(&c, buf, AUTH_NONCE);
        hmac_update(&c, nc, AUTH_NONCE);
        hmac_final(&c, mac);
        link_send(fd, FRAME_AUTH, 0, 0, 0, mac, 32, 5, NULL);
        int ok = link_recv(fd, &h, buf, sizeof buf, 5, &e) == 0 && h.type == FRAME_WELCOME;
        CHECK(ok, "the genuine handshake failed");
        close(fd);
        if (sock_connect(host, port, 5, &fd, &e)) return 1;
        link_send(fd, FRAME_HELLO, 0, 0, 0, hello.data, hello.len, 5, NULL);
        CHECK(link_recv(fd, &h, buf, sizeof buf, 5, &e) == 0 && h.type == FRAME_CHALLENGE, "no challenge on replay");
        link_send(fd, FRAME_AUTH, 0, 0, 0, mac, 32, 5, NULL);
        int welcomed = link_recv(fd, &h, buf, sizeof buf, 5, &e) == 0 && h.type == FRAME_WELCOME;
        CHECK(!welcomed, "replayed handshake was accepted");
        if (!welcomed) printf("replay refused\n");
        wire_buf_fini(&hello);
    } else {
        fprintf(stderr, "unknown raw kind %s\n", kind);
        return 2;
    }
    if (why[0]) printf("%s: daemon said: %s\n", kind, why);
    close(fd);
    return fails ? 1 : 0;
}

int main(int argc, char **argv)
{
    if (getenv("MURAL_TID")) return run_task(argc, argv);
    signal(SIGPIPE, SIG_IGN);
    const char *hosts = NULL, *secret = NULL, *test = NULL, *pids = NULL;
    int n = 8;
    for (int i = 1; i < argc; i++) {
        if (!strcmp(argv[i], "--dribble") && i + 2 < argc)
            return dribble(argv[i + 1], atoi(argv[i + 2]));
        if (!strcmp(argv[i], "--raw") && i + 3 < argc)
            return raw(argv[i + 1], argv[i + 2], atoi(argv[i + 3]), i + 4 < argc ? argv[i + 4] : NULL);
        else if (!strcmp(argv[i], "--hosts") && i + 1 < argc) hosts = argv[++i];
        else if (!strcmp(argv[i], "--secret") && i + 1 < argc) secret = argv[++i];
        else if (!strcmp(argv[i], "--pids") && i + 1 < argc) pids = argv[++i];
        else if (!strcmp(argv[i], "--n") && i + 1 < argc) n = atoi(argv[++i]);
        else test = argv[i];
    }
    if (!hosts || !secret || !test || n < 1 || n > VMT_MAX) {
        fprintf(stderr, "usage: mural-vmtest --hosts FILE --secret FILE [--pids FILE] [--n N] TEST\n"
                        "       mural-vmtest --raw garbage|oversize|silent|busy|replay HOST PORT [SECRET]\n");
        return 2;
    }
    if (pids) pidf = fopen(pids, "w");
    if (vm_launch(hosts, secret, 10, &ses, &ses_err) != 0) {
        fprintf(stderr, "launch: %s\n", ses_err.msg);
        return 3;
    }
    vm_set_output(ses, on_output, NULL);
    int rc = launcher(test, n);
    vm_exit(ses);
    if (pidf) fclose(pidf);
    if (rc || fails) { fprintf(stderr, "%s: FAILED (%d checks)\n", test, fails); return 1; }
    return 0;
}
