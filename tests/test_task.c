/* The task library (net/task.h) against a real murald on loopback.
 *
 * The group setup starts one murald (build/bin/murald) on a free loopback port with a fresh
 * secret and this driver's own directory as program directory, so the launcher (this process,
 * one session per test) spawns copies of this very binary as its tasks: started by murald with
 * MURAL_TID set, main() runs the role named in argv[1] instead of the tests.  Covered: sends
 * and receives with wildcard source and tag, probe and non-blocking receive, typed payloads,
 * direct task-to-task traffic, groups with barrier and broadcast, notify on exit and on kill,
 * spawning from a task, and errors (each call returns its code; the detail is the session's).
 * Every wait has a deadline; the teardown stops the daemon even when a test failed. */
#include <errno.h>
#include <fcntl.h>
#include <limits.h>
#include <signal.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <sys/wait.h>
#include <unistd.h>

#include <poll.h>

#include "core/clock.h"
#include "core/mem.h"
#include "net/auth.h"
#include "net/comm_vm.h"
#include "net/link.h"
#include "net/sock.h"
#include "net/task.h"
#include "net/task_int.h"   /* white box: the security tests look at the session's keys */
#include "tests/test_main.h"

#define PROG    "test_task"
#define T_GO    1
#define T_ECHO  20
#define T_QUIT  3
#define T_DONE  4
#define T_RING  5
#define T_BC    6
#define T_NOTE  7
#define T_DATA  8
#define T_NEVER 9
#define STREAM_MSG   ((size_t)384 << 10)   /* the streamer's message size */
#define STREAM_COUNT 256                   /* 96 MiB in all */
#define T_KEYS  10
#define T_ADDR  11
#define T_ECHOED 100     /* echo replies carry tag + T_ECHOED */

static char work[64], hostfile_path[128], secret[128];
static pid_t daemon_pid = -1;
static vm *ses;                  /* the session of this process (test or task) */

/* ---- the tasks (this binary started by murald) ---- */

static int report(int a, int b)
{
    wire_buf *s = vm_initsend(ses);
    wire_put_i32(s, a);
    wire_put_i32(s, b);
    return vm_send(ses, vm_parent(ses), T_DONE);
}

/* Echoes every message back to its sender with tag + T_ECHOED, until T_QUIT. */
static int role_echo(void)
{
    for (;;) {
        vm_msg *m;
        int rc = vm_recv(ses, VM_ANY, VM_ANY, 30, &m);
        if (rc) return 2;
        if (m->tag == T_QUIT) { vm_msg_free(ses, m); return 0; }
        wire_buf *s = vm_initsend(ses);
        wire_put_raw(s, m->rd.p, m->len);
        rc = vm_send(ses, m->src, m->tag + T_ECHOED);
        vm_msg_free(ses, m);
        if (rc) return 3;
    }
}

/* Receives the tids of the ring, passes a token around it three times, reports the sum. */
static int role_ring(void)
{
    vm_msg *m;
    if (vm_recv(ses, vm_parent(ses), T_GO, 30, &m)) return 2;
    int32_t n = 0, me = 0, tids[16];
    wire_get_i32(&m->rd, &n, NULL);
    wire_get_i32(&m->rd, &me, NULL);
    for (int i = 0; i < n && i < 16; i++) wire_get_i32(&m->rd, &tids[i], NULL);
    vm_msg_free(ses, m);
    if (n < 2 || n > 16) return 3;
    int next = tids[(me + 1) % n], prev = tids[(me + n - 1) % n];
    int32_t sum = 0;
    for (int round = 0; round < 3; round++) {
        if (me == 0) {
            wire_buf *s = vm_initsend(ses);
            wire_put_i32(s, vm_mytid(ses));
            if (vm_send(ses, next, T_RING)) return 4;
        }
        if (vm_recv(ses, prev, T_RING, 30, &m)) return 5;
        wire_get_i32(&m->rd, &sum, NULL);
        vm_msg_free(ses, m);
        if (me != 0) {
            wire_buf *s = vm_initsend(ses);
            wire_put_i32(s, sum + vm_mytid(ses));
            if (vm_send(ses, next, T_RING)) return 6;
        }
    }
    return report(sum, me) ? 7 : 0;
}

/* Joins "g" (the launcher is a member too), meets at a barrier of count argv[2], receives the
 * launcher's broadcast, reports (value, group size, member count as gmembers sees it). */
static int role_group(int count)
{
    int inst = vm_joingroup(ses, "g");
    if (inst < 0) return 2;
    if (vm_barrier(ses, "g", count)) return 3;
    int size = vm_gsize(ses, "g");
    int tids[16];
    int nm = vm_gmembers(ses, "g", tids, 16);
    vm_msg *m;
    if (vm_recv(ses, VM_ANY, T_BC, 30, &m)) return 4;
    int32_t v = 0;
    wire_get_i32(&m->rd, &v, NULL);
    int from_launcher = m->src == VM_LAUNCHER_TID;
    vm_msg_free(ses, m);
    if (vm_barrier(ses, "g", count)) return 5;
    if (vm_lvgroup(ses, "g")) return 6;
    return report(from_launcher ? v : -1, size * 100 + nm) ? 7 : 0;
}

/* Waits for T_GO and exits with the code it carries. */
static int role_exitcode(void)
{
    vm_msg *m;
    if (vm_recv(ses, vm_parent(ses), T_GO, 30, &m)) return 2;
    int32_t code = 0;
    wire_get_i32(&m->rd, &code, NULL);
    vm_msg_free(ses, m);
    printf("bye %d\n", (int)code);
    fflush(stdout);
    return code;
}

/* Spawns one echo child through the launcher, checks its parent, asks for its exit notice,
 * quits it, and reports (child's reply ok, notice kind * 100 + code). */
static int role_spawner(void)
{
    char *args[] = { (char *)"echo", NULL };
    int kid = 0;
    if (vm_spawn(ses, PROG, args, 0, 1, &kid) != 1) return 2;
    if (vm_notify(ses, VM_NOTIFY_EXIT, T_NOTE, &kid, 1)) return 3;
    wire_buf *s = vm_initsend(ses);
    wire_put_i32(s, 99);
    if (vm_send(ses, kid, T_ECHO)) return 4;
    vm_msg *m;
    if (vm_recv(ses, kid, T_ECHO + T_ECHOED, 30, &m)) return 5;
    int32_t v = 0;
    wire_get_i32(&m->rd, &v, NULL);
    vm_msg_free(ses, m);
    vm_initsend(ses);
    if (vm_send(ses, kid, T_QUIT)) return 6;
    int32_t who = 0, kind = -1, code = -1;
    if (vm_recv(ses, VM_ANY, T_NOTE, 30, &m)) return 7;
    wire_get_i32(&m->rd, &who, NULL);
    wire_get_i32(&m->rd, &kind, NULL);
    wire_get_i32(&m->rd, &code, NULL);
    vm_msg_free(ses, m);
    int bad = 0;
    if (vm_spawn(ses, "../x", NULL, 0, 1, &bad) >= 0) return 8;   /* the launcher's checks apply */
    return report(v == 99 && who == kid, kind * 100 + code) ? 9 : 0;
}

/* Streams STREAM_COUNT messages of STREAM_MSG bytes to its parent as fast as it can: each
 * carries its number and a pattern derived from it.  Reports the seconds it took. */
static int role_streamer(void)
{
    uint8_t *buf = mem_alloc(STREAM_MSG);
    if (!buf) return 2;
    double t0 = clock_now();
    for (int i = 0; i < STREAM_COUNT; i++) {
        memset(buf, (uint8_t)(i * 7 + 1), STREAM_MSG);
        wire_buf *s = vm_initsend(ses);
        wire_put_i32(s, i);
        if (vm_sendv(ses, vm_parent(ses), T_DATA, buf, STREAM_MSG)) { mem_free(buf); return 3; }
    }
    mem_free(buf);
    return report((int)((clock_now() - t0) * 1000), 0) ? 4 : 0;
}

/* 1 if the n bytes at key occur in the file at path, raw or as lower- or upper-case hex. */
static int file_has_key(const char *path, const uint8_t *key, size_t n)
{
    FILE *f = fopen(path, "rb");
    if (!f) return -1;
    size_t cap = 1 << 20, len = 0;
    uint8_t *buf = mem_alloc(cap);
    for (size_t r; buf && (r = fread(buf + len, 1, cap - len, f)) > 0;) {
        len += r;
        if (len == cap) {
            uint8_t *nb = mem_realloc(buf, cap * 2);
            if (!nb) break;
            buf = nb;
            cap *= 2;
        }
    }
    fclose(f);
    if (!buf) return -1;
    char lo[2 * SEAL_KEY + 1], up[2 * SEAL_KEY + 1];
    for (size_t i = 0; i < n; i++) {
        snprintf(lo + 2 * i, 3, "%02x", key[i]);
        snprintf(up + 2 * i, 3, "%02X", key[i]);
    }
    int found = 0;
    for (size_t i = 0; !found && i + n <= len; i++)
        found = !memcmp(buf + i, key, n) ||
                (i + 2 * n <= len && (!memcmp(buf + i, lo, 2 * n) || !memcmp(buf + i, up, 2 * n)));
    mem_free(buf);
    return found;
}

/* Looks for its keys where other local users could read them (its environment and command
 * line), checks the key pipe was closed, and sends the keys to the launcher (so the test can
 * search the recorded daemon traffic for them).  Reports (found anywhere, key fd still open). */
static int role_keycheck(void)
{
    int found = 0;
    const char *files[] = { "/proc/self/environ", "/proc/self/cmdline" };
    for (int i = 0; i < 2; i++)
        found |= file_has_key(files[i], ses->key, SEAL_KEY) | file_has_key(files[i], ses->own, SEAL_KEY);
    found |= getenv("MURAL_KEY") != NULL;
    /* The key pipe's number may have been reused since (by a socket): still a pipe = open. */
    const char *kfd = getenv("MURAL_KEYFD");
    char link[64], target[64] = "";
    snprintf(link, sizeof link, "/proc/self/fd/%s", kfd ? kfd : "x");
    ssize_t tn = readlink(link, target, sizeof target - 1);
    int fd_open = !kfd || (tn > 0 && !strncmp(target, "pipe:", 5));
    wire_buf *s = vm_initsend(ses);
    wire_put_raw(s, ses->key, SEAL_KEY);
    wire_put_raw(s, ses->own, SEAL_KEY);
    if (vm_send(ses, vm_parent(ses), T_KEYS)) return 2;
    return report(found, fd_open) ? 3 : 0;
}

/* A raw peer handshake to ip:port claiming tid `claim` towards acceptor `acc`, proven with
 * key and registering address (myip, myport): 1 if the acceptor answered with PACK, 0 if it
 * refused (closed the connection), negative on a local failure. */
static int raw_peer(const char *ip, int port, uint32_t claim, uint32_t acc, const uint8_t *key,
                    const char *myip, uint32_t myport)
{
    int fd;
    if (sock_connect(ip, port, 5, &fd, NULL)) return -1;
    uint8_t buf[FRAME_MAX_AUTH], nc[AUTH_PEER_NONCE], mac[32];
    frame_hdr h;
    int rc = link_recv(fd, &h, buf, sizeof buf, 5, NULL);
    if (rc || h.type != FRAME_PCHAL || h.len != AUTH_PEER_NONCE) { close(fd); return -2; }
    auth_random(nc, sizeof nc, NULL);
    auth_peer_proof(key, SEAL_KEY, 0, buf, nc, claim, acc, myip, myport, mac);
    wire_buf b;
    wire_buf_init(&b);
    wire_put_raw(&b, nc, sizeof nc);
    wire_put_raw(&b, mac, sizeof mac);
    wire_put_u32(&b, myport);
    wire_put_str(&b, myip);
    rc = link_send(fd, FRAME_PAUTH, 0, claim, acc, b.data, b.len, 5, NULL);
    wire_buf_fini(&b);
    if (rc) { close(fd); return -3; }
    rc = link_recv(fd, &h, buf, sizeof buf, 5, NULL);
    close(fd);
    return rc == 0 && h.type == FRAME_PACK;
}

/* Reports its listen address, then takes one T_QUIT from the launcher (its payload says who
 * wrote it), then sends to the forger (looking up its address at the launcher) and reports
 * (the quit was the launcher's, that send worked). */
static int role_victim(void)
{
    char ip[64];
    int port;
    if (vm_address(ses, ip, sizeof ip, &port)) return 2;
    wire_buf *s = vm_initsend(ses);
    wire_put_str(s, ip);
    wire_put_i32(s, port);
    if (vm_send(ses, vm_parent(ses), T_ADDR)) return 3;
    vm_msg *m;
    if (vm_recv(ses, VM_LAUNCHER_TID, T_QUIT, 30, &m)) return 4;
    char who[16] = "";
    wire_get_str(&m->rd, who, sizeof who, NULL);
    vm_msg_free(ses, m);
    if (vm_recv(ses, VM_LAUNCHER_TID, T_GO, 30, &m)) return 5;
    int32_t forger = 0;
    wire_get_i32(&m->rd, &forger, NULL);
    vm_msg_free(ses, m);
    s = vm_initsend(ses);
    wire_put_i32(s, 77);
    int rc = vm_send(ses, forger, T_RING);
    return report(!strcmp(who, "launcher"), rc == 0) ? 6 : 0;
}

/* Given the victim's tid and address: claims to be the launcher towards the victim, to be
 * the victim towards the launcher, and registers itself a second time at the launcher with
 * another address (each with the keys a task holds).  Reports which were accepted (bits), then
 * reports the victim's message. */
static int role_forger(void)
{
    vm_msg *m;
    if (vm_recv(ses, VM_LAUNCHER_TID, T_GO, 30, &m)) return 2;
    int32_t victim = 0, vport = 0;
    char vip[64] = "";
    wire_get_i32(&m->rd, &victim, NULL);
    wire_get_str(&m->rd, vip, sizeof vip, NULL);
    wire_get_i32(&m->rd, &vport, NULL);
    vm_msg_free(ses, m);
    const char *ses_env = getenv("MURAL_SESSION");
    char lip[64];
    snprintf(lip, sizeof lip, "%s", ses_env ? ses_env : "");
    char *colon = strrchr(lip, ':');
    if (!colon) return 3;
    *colon = 0;
    int lport = atoi(colon + 1);
    uint32_t me = (uint32_t)vm_mytid(ses);
    int accepted = 0;
    accepted |= (raw_peer(vip, vport, VM_LAUNCHER_TID, (uint32_t)victim, ses->key, ses->myip, 1) != 0) << 0;
    accepted |= (raw_peer(vip, vport, VM_LAUNCHER_TID, (uint32_t)victim, ses->own, ses->myip, 1) != 0) << 1;
    accepted |= (raw_peer(lip, lport, (uint32_t)victim, VM_LAUNCHER_TID, ses->key, ses->myip, 1) != 0) << 2;
    accepted |= (raw_peer(lip, lport, me, VM_LAUNCHER_TID, ses->own, "127.0.0.1", 1) != 0) << 3;
    if (report(accepted, 0)) return 4;
    int32_t v = 0;
    if (vm_recv(ses, victim, T_RING, 30, &m) == 0) {
        wire_get_i32(&m->rd, &v, NULL);
        vm_msg_free(ses, m);
    }
    return report(v, 1) ? 5 : 0;
}

static int run_role(int argc, char **argv)
{
    mural_error e = { 0, "" };
    if (vm_attach(&ses, &e)) { fprintf(stderr, "attach: %s\n", e.msg); return 10; }
    const char *role = argc > 1 ? argv[1] : "";
    int rc = !strcmp(role, "echo") ? role_echo() : !strcmp(role, "ring") ? role_ring()
           : !strcmp(role, "group") ? role_group(argc > 2 ? atoi(argv[2]) : 0)
           : !strcmp(role, "exitcode") ? role_exitcode() : !strcmp(role, "spawner") ? role_spawner()
           : !strcmp(role, "streamer") ? role_streamer() : !strcmp(role, "keycheck") ? role_keycheck()
           : !strcmp(role, "victim") ? role_victim() : !strcmp(role, "forger") ? role_forger()
           : 11;
    if (rc && strcmp(role, "exitcode")) fprintf(stderr, "role %s: %d (%s)\n", role, rc, vm_error(ses));
    vm_exit(ses);
    ses = NULL;
    return rc;
}

/* ---- the daemon ---- */

static int free_port(void)
{
    int fd, port = 0;
    if (sock_listen("127.0.0.1", 0, 1, &fd, NULL)) return -1;
    if (sock_local(fd, NULL, 0, &port, NULL)) port = -1;
    close(fd);
    return port;
}

static int write_file(const char *path, const char *text, mode_t mode)
{
    int fd = open(path, O_WRONLY | O_CREAT | O_TRUNC, mode);
    if (fd < 0) return -1;
    size_t n = strlen(text);
    int ok = write(fd, text, n) == (ssize_t)n;
    close(fd);
    return ok ? 0 : -1;
}

/* Starts murald on a free port (retrying a few ports) and writes the hostfile_path. */
static int start_daemon(void **state)
{
    (void)state;
    char exe[PATH_MAX], dir[PATH_MAX], murald[PATH_MAX + 16], log[128], portarg[16];
    ssize_t n = readlink("/proc/self/exe", exe, sizeof exe - 1);
    if (n <= 0) return -1;
    exe[n] = 0;
    snprintf(dir, sizeof dir, "%s", exe);
    *strrchr(dir, '/') = 0;
    snprintf(murald, sizeof murald, "%s/../bin/murald", dir);
    snprintf(work, sizeof work, "/tmp/mural-tt.XXXXXX");
    if (!mkdtemp(work)) return -1;
    snprintf(secret, sizeof secret, "%s/secret", work);
    snprintf(hostfile_path, sizeof hostfile_path, "%s/hosts", work);
    snprintf(log, sizeof log, "%s/murald.log", work);
    uint8_t r[16];
    char hex[33];
    int fd = open("/dev/urandom", O_RDONLY);
    if (fd < 0 || read(fd, r, sizeof r) != (ssize_t)sizeof r) return -1;
    close(fd);
    for (int i = 0; i < 16; i++) snprintf(hex + 2 * i, 3, "%02x", r[i]);
    if (write_file(secret, hex, 0600)) return -1;
    for (int attempt = 0; attempt < 5; attempt++) {
        int port = free_port();
        if (port <= 0) continue;
        snprintf(portarg, sizeof portarg, "%d", port);
        pid_t pid = fork();
        if (pid < 0) return -1;
        if (pid == 0) {
            setpgid(0, 0);
            execl(murald, "murald", "--foreground", "--bind", "127.0.0.1", "--port", portarg,
                  "--secret", secret, "--programs", dir, "--log", log, "--log-level", "debug",
                  (char *)NULL);
            _exit(127);
        }
        /* Up when it accepts a connection (within 5 s). */
        int up = 0;
        for (double t0 = clock_now(); !up && clock_now() - t0 < 5; ) {
            int c;
            if (sock_connect("127.0.0.1", port, 1, &c, NULL) == 0) { close(c); up = 1; break; }
            if (waitpid(pid, NULL, WNOHANG) == pid) break;
            clock_sleep(0.02);
        }
        if (!up) { kill(pid, SIGKILL); waitpid(pid, NULL, 0); continue; }
        daemon_pid = pid;
        char line[64];
        snprintf(line, sizeof line, "127.0.0.1:%d slots=4\n", port);
        return write_file(hostfile_path, line, 0600);
    }
    return -1;
}

static int stop_daemon(void **state)
{
    (void)state;
    if (daemon_pid > 0) {
        kill(daemon_pid, SIGTERM);
        int st, gone = 0;
        for (int i = 0; i < 100 && !gone; i++) {
            gone = waitpid(daemon_pid, &st, WNOHANG) == daemon_pid;
            if (!gone) clock_sleep(0.02);
        }
        if (!gone) { kill(-daemon_pid, SIGKILL); waitpid(daemon_pid, &st, 0); }
        daemon_pid = -1;
    }
    char path[192];
    const char *names[] = { "secret", "hosts", "murald.log", "badhosts", "recording", "relayhosts",
                            "mixedhosts" };
    for (size_t i = 0; i < sizeof names / sizeof *names; i++) {
        snprintf(path, sizeof path, "%s/%s", work, names[i]);
        if (!getenv("TEST_TASK_KEEP")) unlink(path);
    }
    if (!getenv("TEST_TASK_KEEP")) rmdir(work);
    return 0;
}

/* ---- launcher-side helpers ---- */

static int out_bye, out_reentry = 1;

static void on_output(int tid, int stream, const char *line, size_t len, void *ud)
{
    (void)ud;
    if (stream == 1 && len == 5 && !memcmp(line, "bye 7", 5)) {
        out_bye++;
        out_reentry = vm_serve(ses, 0);   /* inside the loop: refused, not run nested */
        return;
    }
    fprintf(stderr, "[t%x%s] %.*s\n", (unsigned)tid, stream == 2 ? " err" : "", (int)len, line);
}

static void launch(void)
{
    mural_error e = { 0, "" };
    int rc = vm_launch(hostfile_path, secret, 5, &ses, &e);
    if (rc) fprintf(stderr, "launch: %s\n", e.msg);
    assert_int_equal(rc, 0);
    vm_set_output(ses, on_output, NULL);
}

static void spawn(const char *role, const char *arg, int n, int *tids)
{
    char *args[] = { (char *)role, (char *)arg, NULL };
    int k = vm_spawn(ses, PROG, args, -1, n, tids);
    if (k != n) fprintf(stderr, "spawn: %s\n", vm_error(ses));
    assert_int_equal(k, n);
}

/* Receives a T_DONE report from src: (a, b). */
static void done_from(int src, int32_t *a, int32_t *b)
{
    vm_msg *m;
    int rc = vm_recv(ses, src, T_DONE, 30, &m);
    if (rc) fprintf(stderr, "report from t%x: %s\n", (unsigned)src, vm_error(ses));
    assert_int_equal(rc, 0);
    assert_int_equal(wire_get_i32(&m->rd, a, NULL), 0);
    assert_int_equal(wire_get_i32(&m->rd, b, NULL), 0);
    vm_msg_free(ses, m);
}

/* Waits for the exit notice (tag T_NOTE) of tid: kind * 100 + code. */
static int notice_of(int tid)
{
    vm_msg *m;
    assert_int_equal(vm_recv(ses, VM_ANY, T_NOTE, 30, &m), 0);
    int32_t who = 0, kind = -1, code = -1;
    wire_get_i32(&m->rd, &who, NULL);
    wire_get_i32(&m->rd, &kind, NULL);
    wire_get_i32(&m->rd, &code, NULL);
    assert_int_equal(m->src, tid);
    assert_int_equal(who, tid);
    vm_msg_free(ses, m);
    return kind * 100 + code;
}

static void send_i32(int tid, int tag, int32_t v)
{
    wire_buf *s = vm_initsend(ses);
    wire_put_i32(s, v);
    assert_int_equal(vm_send(ses, tid, tag), 0);
}

/* ---- the tests ---- */

static void test_errors_without_session(void **state)
{
    (void)state;
    vm_msg *m = NULL;
    int t;
    mural_error e = { 0, "" };
    vm *none = NULL;
    /* No session: every call says so (and none crashes). */
    assert_int_equal(vm_mytid(NULL), MURAL_EINVAL);
    assert_int_equal(vm_send(NULL, 2, 1), MURAL_EINVAL);
    assert_int_equal(vm_recv(NULL, VM_ANY, VM_ANY, 0.1, &m), MURAL_EINVAL);
    assert_int_equal(vm_spawn(NULL, PROG, NULL, -1, 1, &t), MURAL_EINVAL);
    assert_int_equal(vm_probe(NULL, VM_ANY, VM_ANY), 0);
    assert_int_equal(vm_joingroup(NULL, "g"), MURAL_EINVAL);
    assert_string_equal(vm_error(NULL), "no session");
    vm_exit(NULL);
    /* Not started by murald: attach says so, in the caller's error. */
    assert_int_equal(vm_attach(&none, &e), MURAL_ENOENT);
    assert_null(none);
    assert_non_null(strstr(e.msg, "murald"));
    /* A hostfile_path naming a port nobody listens on: the launch fails, the detail names it. */
    char bad[192], line[64];
    snprintf(bad, sizeof bad, "%s/badhosts", work);
    snprintf(line, sizeof line, "127.0.0.1:%d\n", free_port());
    assert_int_equal(write_file(bad, line, 0600), 0);
    assert_true(vm_launch(bad, secret, 2, &none, &e) < 0);
    assert_null(none);
    assert_non_null(strstr(e.msg, "127.0.0.1"));
    assert_true(vm_launch("/nonexistent/hosts", secret, 2, &none, NULL) < 0);
    /* Two sessions at once are independent handles; a failure on one leaves the other's
     * detail alone (no process-wide error). */
    launch();
    vm *second = NULL;
    assert_int_equal(vm_launch(hostfile_path, secret, 2, &second, &e), 0);
    assert_int_equal(vm_mytid(ses), VM_LAUNCHER_TID);
    assert_int_equal(vm_parent(ses), 0);
    assert_string_equal(vm_error(ses), "");
    assert_int_equal(vm_kill(second, 0x7777, 9), MURAL_ENOENT);
    assert_non_null(strstr(vm_error(second), "t7777"));
    assert_string_equal(vm_error(ses), "");
    vm_exit(second);
    vm_exit(ses);
    ses = NULL;
}

static void test_send_recv_wildcards(void **state)
{
    (void)state;
    launch();
    int tids[2];
    spawn("echo", NULL, 2, tids);
    /* Typed payload with several tags to both tasks. */
    for (int t = 0; t < 2; t++)
        for (int k = 0; k < 3; k++) {
            wire_buf *s = vm_initsend(ses);
            wire_put_i32(s, t * 10 + k);
            wire_put_str(s, "mural");
            wire_put_double(s, 0.25 * k);
            wire_put_u8(s, 200);
            assert_int_equal(vm_send(ses, tids[t], T_ECHO + k), 0);
        }
    /* A specific source, any tag: that sender's replies in the order they were sent. */
    for (int k = 0; k < 3; k++) {
        vm_msg *m;
        assert_int_equal(vm_recv(ses, tids[1], VM_ANY, 30, &m), 0);
        assert_int_equal(m->src, tids[1]);
        assert_int_equal(m->tag, T_ECHO + k + T_ECHOED);
        int32_t v;
        char str[16];
        double d;
        uint8_t u;
        assert_int_equal(wire_get_i32(&m->rd, &v, NULL), 0);
        assert_int_equal(wire_get_str(&m->rd, str, sizeof str, NULL), 0);
        assert_int_equal(wire_get_double(&m->rd, &d, NULL), 0);
        assert_int_equal(wire_get_u8(&m->rd, &u, NULL), 0);
        assert_int_equal(v, 10 + k);
        assert_string_equal(str, "mural");
        assert_true(d == 0.25 * k);
        assert_int_equal(u, 200);
        assert_int_equal(wire_remaining(&m->rd), 0);
        vm_msg_free(ses, m);
    }
    /* Any source, a specific tag: the third message of tids[0] first. */
    vm_msg *m;
    assert_int_equal(vm_recv(ses, VM_ANY, T_ECHO + 2 + T_ECHOED, 30, &m), 0);
    assert_int_equal(m->src, tids[0]);
    vm_msg_free(ses, m);
    /* Probe sees what is queued without taking it; nrecv takes it; nothing left then. */
    double t0 = clock_now();
    while (!vm_probe(ses, tids[0], T_ECHO + T_ECHOED) && clock_now() - t0 < 10) vm_serve(ses, 0.05);
    assert_int_equal(vm_probe(ses, tids[0], T_ECHO + T_ECHOED), 1);
    assert_int_equal(vm_probe(ses, tids[1], VM_ANY), 0);
    assert_int_equal(vm_probe(ses, VM_ANY, 77), 0);
    assert_int_equal(vm_nrecv(ses, tids[0], T_ECHO + T_ECHOED, &m), 0);
    vm_msg_free(ses, m);
    assert_int_equal(vm_recv(ses, VM_ANY, VM_ANY, 30, &m), 0);
    assert_int_equal(m->src, tids[0]);
    assert_int_equal(m->tag, T_ECHO + 1 + T_ECHOED);
    vm_msg_free(ses, m);
    assert_int_equal(vm_nrecv(ses, VM_ANY, VM_ANY, &m), MURAL_EAGAIN);
    /* A receive with nothing coming times out on time. */
    t0 = clock_now();
    assert_int_equal(vm_recv(ses, VM_ANY, VM_ANY, 0.3, &m), MURAL_ETIMEDOUT);
    assert_true(clock_now() - t0 >= 0.29 && clock_now() - t0 < 5);
    /* Big payload from caller memory (sendv) comes back intact. */
    size_t big = (size_t)3 << 20;
    uint8_t *buf = mem_alloc(big);
    assert_non_null(buf);
    for (size_t i = 0; i < big; i++) buf[i] = (uint8_t)(i * 31 + 7);
    vm_initsend(ses);
    assert_int_equal(vm_sendv(ses, tids[0], T_ECHO, buf, big), 0);
    assert_int_equal(vm_recv(ses, tids[0], T_ECHO + T_ECHOED, 30, &m), 0);
    assert_int_equal(m->len, big);
    assert_memory_equal(m->rd.p, buf, big);
    vm_msg_free(ses, m);
    mem_free(buf);
    /* A message to oneself is queued locally; bad arguments are refused. */
    send_i32(VM_LAUNCHER_TID, 9, 5);
    assert_int_equal(vm_recv(ses, VM_LAUNCHER_TID, 9, 1, &m), 0);
    vm_msg_free(ses, m);
    assert_int_equal(vm_send(ses, tids[0], -3), MURAL_EINVAL);
    assert_int_equal(vm_send(ses, 0, 1), MURAL_EINVAL);
    vm_initsend(ses);
    assert_int_equal(vm_mcast(ses, tids, 2, T_QUIT), 0);
    vm_exit(ses);
    ses = NULL;
}

static void test_task_to_task(void **state)
{
    (void)state;
    launch();
    int tids[3];
    spawn("ring", NULL, 3, tids);
    for (int i = 0; i < 3; i++) {
        wire_buf *s = vm_initsend(ses);
        wire_put_i32(s, 3);
        wire_put_i32(s, i);
        for (int k = 0; k < 3; k++) wire_put_i32(s, tids[k]);
        assert_int_equal(vm_send(ses, tids[i], T_GO), 0);
    }
    /* Index i receives the sum of the tids before it; index 0 gets the whole ring's. */
    for (int i = 0; i < 3; i++) {
        int32_t sum, me, want = 0;
        done_from(tids[i], &sum, &me);
        for (int k = 0; k < (i ? i : 3); k++) want += tids[k];
        assert_int_equal(me, i);
        assert_int_equal(sum, want);
    }
    vm_exit(ses);
    ses = NULL;
}

static void test_groups(void **state)
{
    (void)state;
    launch();
    assert_int_equal(vm_joingroup(ses, "g"), 0);          /* the launcher is instance 0 */
    assert_int_equal(vm_joingroup(ses, "g"), 0);          /* joining twice keeps the instance */
    assert_int_equal(vm_gsize(ses, "nosuch"), 0);
    assert_int_equal(vm_lvgroup(ses, "nosuch"), MURAL_ENOENT);
    assert_int_equal(vm_joingroup(ses, ""), MURAL_EINVAL);
    assert_int_equal(vm_barrier(ses, "g", 0), MURAL_EINVAL);
    int tids[3];
    spawn("group", "4", 3, tids);
    assert_int_equal(vm_barrier(ses, "g", 4), 0);
    assert_int_equal(vm_gsize(ses, "g"), 4);
    int mem[8];
    assert_int_equal(vm_gmembers(ses, "g", mem, 8), 4);
    int seen = 0;
    for (int i = 0; i < 4; i++) {
        if (mem[i] == VM_LAUNCHER_TID) seen |= 8;
        for (int k = 0; k < 3; k++) if (mem[i] == tids[k]) seen |= 1 << k;
    }
    assert_int_equal(seen, 15);
    wire_buf *s = vm_initsend(ses);
    wire_put_i32(s, 4242);
    assert_int_equal(vm_bcast(ses, "g", T_BC), 0);
    assert_int_equal(vm_barrier(ses, "g", 4), 0);
    for (int i = 0; i < 3; i++) {
        int32_t v, sz;
        done_from(tids[i], &v, &sz);
        assert_int_equal(v, 4242);
        assert_int_equal(sz, 404);
    }
    assert_int_equal(vm_lvgroup(ses, "g"), 0);
    assert_int_equal(vm_gsize(ses, "g"), 0);
    vm_exit(ses);
    ses = NULL;
}

static void test_notify_and_kill(void **state)
{
    (void)state;
    launch();
    int tids[2];
    spawn("exitcode", NULL, 1, &tids[0]);
    spawn("echo", NULL, 1, &tids[1]);
    assert_int_equal(vm_notify(ses, VM_NOTIFY_EXIT, T_NOTE, tids, 2), 0);
    send_i32(tids[0], T_GO, 7);
    assert_int_equal(notice_of(tids[0]), VM_DEATH_EXIT * 100 + 7);
    /* Its output line came first (the daemon forwards it before the exit report); the
     * callback, called from inside the loop, could not run the loop again. */
    assert_int_equal(out_bye, 1);
    assert_int_equal(out_reentry, MURAL_EINVAL);
    assert_int_equal(vm_kill(ses, tids[1], 9), 0);
    assert_int_equal(notice_of(tids[1]), VM_DEATH_SIGNAL * 100 + 9);
    /* Dead: receives and sends say so at once; a notify on the dead answers now. */
    vm_msg *m;
    double t0 = clock_now();
    assert_int_equal(vm_recv(ses, tids[0], VM_ANY, 10, &m), MURAL_EPEER);
    assert_true(clock_now() - t0 < 5);
    vm_initsend(ses);
    assert_int_equal(vm_send(ses, tids[1], 1), MURAL_EPEER);
    assert_int_equal(vm_notify(ses, VM_NOTIFY_EXIT, T_NOTE, &tids[1], 1), 0);
    assert_int_equal(notice_of(tids[1]), VM_DEATH_SIGNAL * 100 + 9);
    assert_int_equal(vm_notify(ses, 3, T_NOTE, tids, 1), MURAL_EINVAL);
    assert_int_equal(vm_kill(ses, 0x7777, 9), MURAL_ENOENT);
    vm_exit(ses);
    ses = NULL;
}

static void test_spawn_from_task_and_errors(void **state)
{
    (void)state;
    launch();
    int t[2];
    assert_int_equal(vm_spawn(ses, "../x", NULL, -1, 1, t), MURAL_EINVAL);
    assert_int_equal(vm_spawn(ses, PROG, NULL, 5, 1, t), MURAL_ENOENT);
    assert_int_equal(vm_spawn(ses, PROG, NULL, -1, 0, t), MURAL_EINVAL);
    /* A program that is not in the program directory starts nothing. */
    assert_int_equal(vm_spawn(ses, "no-such-program", NULL, 0, 2, t), 0);
    assert_true(t[0] < 0 && t[1] < 0);
    const vm_host *hosts;
    int nh = 0;
    assert_int_equal(vm_config(ses, &hosts, &nh), 0);
    assert_int_equal(nh, 1);
    assert_true(hosts[0].alive);
    int sp;
    spawn("spawner", NULL, 1, &sp);
    int32_t ok, note;
    done_from(sp, &ok, &note);
    assert_int_equal(ok, 1);
    assert_int_equal(note, VM_DEATH_EXIT * 100 + 0);
    vm_exit(ses);
    ses = NULL;
}

/* Action handlers for test_actions: count and sum int32 payloads of tag T_ECHO + T_ECHOED;
 * the T_ECHO + 1 reply removes that handler; the T_ECHO + 3 reply stops the loop with 42. */
typedef struct acts { int count, sum, removed; } acts;

static int act_sum(vm *v, vm_msg *m, void *ud)
{
    acts *a = ud;
    int32_t x = 0;
    assert_ptr_equal(v, ses);
    assert_int_equal(wire_get_i32(&m->rd, &x, NULL), 0);
    a->count++;
    a->sum += x;
    return 0;
}

static int act_remove(vm *v, vm_msg *m, void *ud)
{
    (void)m;
    acts *a = ud;
    a->removed++;
    return vm_action_set(v, T_ECHO + T_ECHOED, NULL, NULL);
}

static int act_stop(vm *v, vm_msg *m, void *ud)
{
    (void)v; (void)m; (void)ud;
    return 42;
}

static void test_actions(void **state)
{
    (void)state;
    launch();
    acts a = { 0, 0, 0 };
    assert_int_equal(vm_dispatch(ses, 0.1), MURAL_ENOENT);            /* no handler at all */
    assert_int_equal(vm_action_set(ses, VM_MAX_ACTIONS, act_sum, &a), MURAL_EINVAL);
    assert_int_equal(vm_action_set(ses, -1, act_sum, &a), MURAL_EINVAL);
    assert_int_equal(vm_action_set(ses, T_ECHO + T_ECHOED, act_sum, &a), 0);
    assert_int_equal(vm_action_set(ses, T_ECHO + 1 + T_ECHOED, act_remove, &a), 0);
    assert_int_equal(vm_action_set(ses, T_ECHO + 3 + T_ECHOED, act_stop, &a), 0);
    double t0 = clock_now();
    assert_int_equal(vm_dispatch(ses, 0.2), MURAL_ETIMEDOUT);        /* nothing came */
    assert_true(clock_now() - t0 < 5);
    int tid;
    spawn("echo", NULL, 1, &tid);
    /* 5 summed, one without a handler (kept for vm_recv), the remover, 2 more for the removed
     * handler (kept too), then the stopper. */
    for (int i = 1; i <= 5; i++) send_i32(tid, T_ECHO, i);
    send_i32(tid, T_ECHO + 2, 77);
    send_i32(tid, T_ECHO + 1, 0);
    send_i32(tid, T_ECHO, 1000);
    send_i32(tid, T_ECHO, 2000);
    send_i32(tid, T_ECHO + 3, 0);
    assert_int_equal(vm_dispatch_loop(ses, 30), 42);
    assert_int_equal(a.count, 5);
    assert_int_equal(a.sum, 15);
    assert_int_equal(a.removed, 1);
    vm_msg *m;
    int32_t x;
    assert_int_equal(vm_recv(ses, tid, VM_ANY, 1, &m), 0);           /* no handler: still there */
    assert_int_equal(m->tag, T_ECHO + 2 + T_ECHOED);
    vm_msg_free(ses, m);
    for (int k = 1; k <= 2; k++) {                                   /* after removal: still there */
        assert_int_equal(vm_recv(ses, tid, T_ECHO + T_ECHOED, 1, &m), 0);
        assert_int_equal(wire_get_i32(&m->rd, &x, NULL), 0);
        assert_int_equal(x, 1000 * k);
        vm_msg_free(ses, m);
    }
    /* The loop's deadline holds when nothing stops it. */
    t0 = clock_now();
    assert_int_equal(vm_dispatch_loop(ses, 0.3), MURAL_ETIMEDOUT);
    assert_true(clock_now() - t0 >= 0.29 && clock_now() - t0 < 5);
    vm_initsend(ses);
    assert_int_equal(vm_send(ses, tid, T_QUIT), 0);
    vm_exit(ses);
    ses = NULL;
}

/* Communicators of epochs (net/comm_vm.h), as a session's renders use them one after
 * another over the same tasks: a late message of an earlier epoch is dropped, one of this
 * epoch is received with its tag unshifted, and tags outside the span are refused. */
static void test_comm_epochs(void **state)
{
    (void)state;
    launch();
    int tid;
    spawn("echo", NULL, 1, &tid);
    int tids[2] = { vm_mytid(ses), tid };
    comm *c;
    assert_int_equal(comm_vm_create_epoch(ses, tids, 2, 0, 5.0, COMM_VM_EPOCH_MAX + 1, &c),
                     MURAL_EINVAL);
    assert_int_equal(comm_vm_create_epoch(ses, tids, 2, 0, 5.0, 3, &c), 0);
    /* the echo answers tag + T_ECHOED: a late answer of epoch 2, then one of epoch 3 */
    send_i32(tid, 2 * COMM_VM_EPOCH_SPAN + 7 - T_ECHOED, 111);
    send_i32(tid, 3 * COMM_VM_EPOCH_SPAN + 7 - T_ECHOED, 222);
    void *buf;
    size_t len;
    int from = -1;
    assert_int_equal(comm_recv(c, 1, 7, &buf, &len, &from), 0);
    assert_int_equal(from, 1);
    assert_int_equal(len, 4);
    wire_reader r;
    wire_reader_init(&r, buf, len);
    int32_t x = 0;
    assert_int_equal(wire_get_i32(&r, &x, NULL), 0);
    assert_int_equal(x, 222);                           /* not the stale 111 */
    mem_free(buf);
    /* what this side sends travels shifted: the echo's answer comes back to this epoch */
    int32_t v = 333;
    unsigned char be[4] = { 0, 0, (unsigned char)(v >> 8), (unsigned char)v };
    assert_int_equal(comm_send(c, 1, 9, be, 4), 0);
    vm_msg *m;
    assert_int_equal(vm_recv(ses, tid, 3 * COMM_VM_EPOCH_SPAN + 9 + T_ECHOED, 10, &m), 0);
    vm_msg_free(ses, m);
    comm_set_timeout(c, 0.2);
    assert_int_equal(comm_recv(c, 1, 7, &buf, &len, &from), MURAL_ETIMEDOUT);   /* 111 gone */
    comm_destroy(c);
    vm_initsend(ses);
    assert_int_equal(vm_send(ses, tid, T_QUIT), 0);
    vm_exit(ses);
    ses = NULL;
}

/* This process's resident set in KiB (from /proc/self/status), or -1. */
static long rss_kib(void)
{
    FILE *f = fopen("/proc/self/status", "r");
    char line[128];
    long kib = -1;
    while (f && fgets(line, sizeof line, f))
        if (!strncmp(line, "VmRSS:", 6)) kib = atol(line + 6);
    if (f) fclose(f);
    return kib;
}

/* A peer streams 96 MiB while the launcher keeps running its loop without receiving: with a
 * 1 MiB bound the queue stops at the bound plus one message, the resident set stays flat,
 * a receive for something else fails at once with MURAL_ELIMIT, and once the launcher
 * consumes, every message arrives complete and in order. */
static void test_recv_queue_bound(void **state)
{
    (void)state;
    launch();
    const size_t limit = (size_t)1 << 20;
    assert_int_equal(vm_set_recv_limit(ses, limit), 0);
    long rss0 = rss_kib();
    assert_true(rss0 > 0);
    int tid;
    spawn("streamer", NULL, 1, &tid);
    size_t most = 0;
    long rss_most = rss0;
    double t0 = clock_now();
    while (clock_now() - t0 < 1.5) {                    /* "sleeps" in the loop: reads ahead */
        assert_int_equal(vm_serve(ses, 0.05), 0);
        if (vm_queued(ses) > most) most = vm_queued(ses);
        long r = rss_kib();
        if (r > rss_most) rss_most = r;
    }
    fprintf(stderr, "queue bound: at most %zu bytes queued (limit %zu), resident set +%ld KiB "
                    "while 96 MiB were offered\n", most, limit, rss_most - rss0);
    assert_true(most >= limit);                         /* it did fill */
    assert_true(most <= limit + STREAM_MSG + 64);       /* and stopped there */
    assert_true(rss_most - rss0 < 24 * 1024);
    vm_msg *m;
    t0 = clock_now();
    assert_int_equal(vm_recv(ses, VM_ANY, T_NEVER, 10, &m), MURAL_ELIMIT);
    assert_true(clock_now() - t0 < 1);
    assert_non_null(strstr(vm_error(ses), "receive queue full"));
    assert_int_equal(vm_joingroup(ses, "g"), 0);    /* answered locally: needs no task's frame */
    for (int i = 0; i < STREAM_COUNT; i++) {
        assert_int_equal(vm_recv(ses, tid, T_DATA, 30, &m), 0);
        int32_t k = -1;
        assert_int_equal(wire_get_i32(&m->rd, &k, NULL), 0);
        assert_int_equal(k, i);
        assert_int_equal(wire_remaining(&m->rd), STREAM_MSG);
        const uint8_t *p = m->rd.p + m->rd.pos;
        assert_int_equal(p[0], (uint8_t)(i * 7 + 1));
        assert_int_equal(p[STREAM_MSG - 1], (uint8_t)(i * 7 + 1));
        vm_msg_free(ses, m);
        assert_true(vm_queued(ses) <= limit + STREAM_MSG + 64);
    }
    int32_t ms, zero;
    done_from(tid, &ms, &zero);
    assert_true(ms >= 1000);                            /* the sender was held back */
    assert_int_equal(vm_queued(ses), 0);
    assert_int_equal(vm_gsize(ses, "g"), 1);            /* and all works again */
    vm_exit(ses);
    ses = NULL;
}

/* Forwards one connection from a listener to 127.0.0.1:to, appending every byte of both
 * directions to the file at path; exits when either side closes (at most 60 s). */
static void relay(int lfd, int to, const char *path)
{
    int a, b, out = open(path, O_WRONLY | O_CREAT | O_TRUNC, 0600);
    if (out < 0 || sock_accept(lfd, &a, NULL, 0, NULL) || sock_connect("127.0.0.1", to, 5, &b, NULL))
        _exit(2);
    sock_set_nonblock(a, 0);
    double end = clock_now() + 60;
    while (clock_now() < end) {
        struct pollfd pf[2] = { { a, POLLIN, 0 }, { b, POLLIN, 0 } };
        if (poll(pf, 2, 1000) < 0) _exit(3);
        for (int k = 0; k < 2; k++) {
            if (!pf[k].revents) continue;
            char buf[65536];
            ssize_t r = read(k ? b : a, buf, sizeof buf);
            if (r <= 0) _exit(0);
            if (write(out, buf, (size_t)r) != r || write(k ? a : b, buf, (size_t)r) != r) _exit(4);
        }
    }
    _exit(5);
}

/* Issue 11, "the session key travels in clear": no key of the session crosses the launcher's
 * daemon connection (recorded by a relay), and no task has one in its environment or command
 * line; the key pipe is closed after reading. */
static void test_no_key_on_the_wire(void **state)
{
    (void)state;
    char rec[192], hosts2[192], line[64];
    snprintf(rec, sizeof rec, "%s/recording", work);
    snprintf(hosts2, sizeof hosts2, "%s/relayhosts", work);
    int lfd, rport, dport = 0;
    FILE *hf = fopen(hostfile_path, "r");
    assert_non_null(hf);
    assert_int_equal(fscanf(hf, "127.0.0.1:%d", &dport), 1);
    fclose(hf);
    assert_int_equal(sock_listen("127.0.0.1", 0, 1, &lfd, NULL), 0);
    assert_int_equal(sock_local(lfd, NULL, 0, &rport, NULL), 0);
    snprintf(line, sizeof line, "127.0.0.1:%d slots=4\n", rport);
    assert_int_equal(write_file(hosts2, line, 0600), 0);
    pid_t rp = fork();
    assert_true(rp >= 0);
    if (rp == 0) relay(lfd, dport, rec);
    close(lfd);
    mural_error e = { 0, "" };
    assert_int_equal(vm_launch(hosts2, secret, 5, &ses, &e), 0);
    int tids[2];
    spawn("keycheck", NULL, 2, tids);
    uint8_t keys[2][2][SEAL_KEY];
    for (int i = 0; i < 2; i++) {
        vm_msg *m;
        assert_int_equal(vm_recv(ses, tids[i], T_KEYS, 30, &m), 0);
        assert_int_equal(m->len, 2 * SEAL_KEY);
        memcpy(keys[i], m->rd.p, 2 * SEAL_KEY);
        vm_msg_free(ses, m);
        int32_t found, fd_open;
        done_from(tids[i], &found, &fd_open);
        assert_int_equal(found, 0);
        assert_int_equal(fd_open, 0);
    }
    /* What the tasks got is the session's: the common key, and each its own. */
    uint8_t own[SEAL_KEY];
    assert_memory_equal(keys[0][0], ses->key, SEAL_KEY);
    assert_memory_equal(keys[1][0], ses->key, SEAL_KEY);
    auth_task_keys(ses->root, (uint32_t)tids[1], NULL, own);
    assert_memory_equal(keys[1][1], own, SEAL_KEY);
    assert_memory_not_equal(keys[0][1], keys[1][1], SEAL_KEY);
    uint8_t root[SEAL_KEY], sec[256];
    memcpy(root, ses->root, SEAL_KEY);
    vm_exit(ses);
    ses = NULL;
    int st;
    assert_int_equal(waitpid(rp, &st, 0), rp);
    assert_true(WIFEXITED(st) && WEXITSTATUS(st) == 0);
    struct stat sb;
    assert_int_equal(stat(rec, &sb), 0);
    assert_true(sb.st_size > 200);                     /* it did record the session */
    assert_int_equal(file_has_key(rec, root, SEAL_KEY), 0);
    for (int i = 0; i < 2; i++)
        for (int k = 0; k < 2; k++) assert_int_equal(file_has_key(rec, keys[i][k], SEAL_KEY), 0);
    int sfd = open(secret, O_RDONLY);
    assert_true(sfd >= 0);
    ssize_t sn = read(sfd, sec, sizeof sec);
    close(sfd);
    assert_true(sn >= 16);
    assert_int_equal(file_has_key(rec, sec, 16), 0);   /* nor the cluster secret */
    unlink(rec);
    unlink(hosts2);
}

/* Issue 11, the launcher posed as and impersonation between tasks: a task that holds the
 * session's peer key cannot connect to another task as the launcher (so cannot forge its
 * quit), cannot connect to the launcher as another task, and cannot register itself a second
 * time with another address (a later lookup of it still works). */
static void test_forgeries_refused(void **state)
{
    (void)state;
    launch();
    int victim, forger;
    spawn("victim", NULL, 1, &victim);
    spawn("forger", NULL, 1, &forger);
    vm_msg *m;
    assert_int_equal(vm_recv(ses, victim, T_ADDR, 30, &m), 0);
    char ip[64] = "";
    int32_t port = 0;
    assert_int_equal(wire_get_str(&m->rd, ip, sizeof ip, NULL), 0);
    assert_int_equal(wire_get_i32(&m->rd, &port, NULL), 0);
    vm_msg_free(ses, m);
    wire_buf *s = vm_initsend(ses);
    wire_put_i32(s, victim);
    wire_put_str(s, ip);
    wire_put_i32(s, port);
    assert_int_equal(vm_send(ses, forger, T_GO), 0);
    int32_t accepted, zero;
    done_from(forger, &accepted, &zero);
    assert_int_equal(accepted, 0);                     /* all four refused */
    s = vm_initsend(ses);
    wire_put_str(s, "launcher");
    assert_int_equal(vm_send(ses, victim, T_QUIT), 0);
    send_i32(victim, T_GO, forger);
    int32_t real_quit, sent;
    done_from(victim, &real_quit, &sent);
    assert_int_equal(real_quit, 1);
    assert_int_equal(sent, 1);                         /* the forger's address was not moved */
    int32_t got, one;
    done_from(forger, &got, &one);
    assert_int_equal(got, 77);
    vm_exit(ses);
    ses = NULL;
}

/* Issue 11, one-way peer authentication: a task whose launcher address leads to an impostor
 * (which answers PCHAL but cannot prove the key) refuses it: attach fails and nothing but the
 * handshake reaches the impostor. */
static void test_connector_checks_answerer(void **state)
{
    (void)state;
    launch();
    int lfd, fport;
    assert_int_equal(sock_listen("127.0.0.1", 0, 1, &lfd, NULL), 0);
    assert_int_equal(sock_local(lfd, NULL, 0, &fport, NULL), 0);
    pid_t fp = fork();
    assert_true(fp >= 0);
    if (fp == 0) {
        /* The impostor: challenge, read PAUTH, answer a made-up PACK, then expect silence
         * and the task's close.  Exit 0 when nothing else arrived. */
        int fd;
        uint8_t buf[FRAME_MAX_AUTH], na[AUTH_PEER_NONCE] = { 3 }, mac[32] = { 4 };
        frame_hdr h;
        if (sock_accept(lfd, &fd, NULL, 0, NULL)) _exit(2);
        sock_set_nonblock(fd, 0);
        if (link_send(fd, FRAME_PCHAL, 0, VM_LAUNCHER_TID, 0, na, sizeof na, 5, NULL)) _exit(3);
        if (link_recv(fd, &h, buf, sizeof buf, 5, NULL) || h.type != FRAME_PAUTH) _exit(4);
        if (link_send(fd, FRAME_PACK, 0, VM_LAUNCHER_TID, h.src, mac, sizeof mac, 5, NULL)) _exit(5);
        char junk[64];
        struct pollfd pf = { fd, POLLIN, 0 };
        if (poll(&pf, 1, 10000) != 1) _exit(6);
        _exit(read(fd, junk, sizeof junk) == 0 ? 0 : 7);
    }
    close(lfd);
    int real = ses->myport, tid;
    ses->myport = fport;                               /* the next task is told the impostor */
    spawn("echo", NULL, 1, &tid);
    ses->myport = real;
    assert_int_equal(vm_notify(ses, VM_NOTIFY_EXIT, T_NOTE, &tid, 1), 0);
    assert_int_equal(notice_of(tid), VM_DEATH_EXIT * 100 + 10);   /* attach failed */
    int st;
    assert_int_equal(waitpid(fp, &st, 0), fp);
    assert_true(WIFEXITED(st));
    assert_int_equal(WEXITSTATUS(st), 0);
    vm_exit(ses);
    ses = NULL;
}

/* Issue 11, item 5 (task side): the launcher's conns[] follows the connections open, not
 * every connection ever made: 2000 connect/close cycles leave it a few slots long (it was
 * 2000 + before); and unauthenticated connections are capped per address, the oldest
 * dropped: 40 idle ones under a cap of 4 leave 4 waiting, and a real task still attaches
 * and echoes. */
static void test_conns_bounded(void **state)
{
    (void)state;
    launch();
    int port = ses->myport;
    for (int i = 0; i < 2000; i++) {
        int fd;
        assert_int_equal(sock_connect("127.0.0.1", port, 5, &fd, NULL), 0);
        close(fd);
        vmc_pump(ses, 0.05);                  /* accepts it (or sees it closed) */
        vmc_pump(ses, 0);
    }
    for (int k = 0; k < 40; k++) vmc_pump(ses, 0.01);
    print_message("after 2000 connect/close cycles: %d slots in use, %d allocated\n",
                  ses->nconn, ses->cconn);
    assert_true(ses->nconn <= 16);
    assert_true(ses->cconn <= 128);
    ses->preauth_per_addr = 4;
    int idle[40];
    for (int i = 0; i < 40; i++) {
        assert_int_equal(sock_connect("127.0.0.1", port, 5, &idle[i], NULL), 0);
        vmc_pump(ses, 0.01);
    }
    for (int k = 0; k < 20; k++) vmc_pump(ses, 0.01);
    int waiting = 0;
    for (int i = 0; i < ses->nconn; i++)
        waiting += !ses->conns[i].closed && ses->conns[i].state == CS_WAIT_AUTH;
    assert_int_equal(waiting, 4);
    int dropped = 0;                      /* the launcher closed the oldest 36 */
    for (int i = 0; i < 40; i++) {
        char b[256];
        sock_set_nonblock(idle[i], 1);
        ssize_t r;
        while ((r = read(idle[i], b, sizeof b)) > 0) {}
        dropped += r == 0;
    }
    assert_int_equal(dropped, 36);
    int tid;
    spawn("echo", NULL, 1, &tid);
    send_i32(tid, T_ECHO, 5);
    vm_msg *m;
    assert_int_equal(vm_recv(ses, tid, T_ECHO + T_ECHOED, 30, &m), 0);
    vm_msg_free(ses, m);
    send_i32(tid, T_QUIT, 0);
    for (int i = 0; i < 40; i++) close(idle[i]);
    vm_exit(ses);
    ses = NULL;
}

/* A failed assertion leaves its session open: end it so the next test can launch. */
/* A host down at the start (issue 11): vm_launch refuses the session, vm_launch_some starts
 * it on the hosts that are up, marks the down one with its reason, places every task on the
 * live host and still refuses when fewer than min_up answer. */
static void test_host_down_at_start(void **state)
{
    (void)state;
    char mixed[192], text[256];
    snprintf(mixed, sizeof mixed, "%s/mixedhosts", work);
    FILE *hf = fopen(hostfile_path, "r");
    assert_non_null(hf);
    char live[128] = "";
    assert_non_null(fgets(live, sizeof live, hf));
    fclose(hf);
    int dead = free_port();
    snprintf(text, sizeof text, "127.0.0.1:%d slots=4\n%s", dead, live);
    assert_int_equal(write_file(mixed, text, 0600), 0);
    mural_error e = { 0, "" };
    vm *v = NULL;
    assert_true(vm_launch(mixed, secret, 2, &v, &e) < 0);
    assert_null(v);
    assert_true(vm_launch_some(mixed, secret, 2, 2, &v, &e) < 0);
    assert_null(v);
    assert_non_null(strstr(e.msg, "1 of 2 hosts up"));
    assert_int_equal(vm_launch_some(mixed, secret, 2, 1, &ses, &e), 0);
    const vm_host *hosts;
    int nh = 0;
    assert_int_equal(vm_config(ses, &hosts, &nh), 0);
    assert_int_equal(nh, 2);
    assert_false(hosts[0].alive);
    assert_non_null(strstr(hosts[0].why, "127.0.0.1"));
    assert_true(hosts[1].alive);
    assert_string_equal(hosts[1].why, "");
    /* placement skips the down host though it offers more slots; a host-0 spawn fails */
    int t[3];
    assert_true(vm_spawn(ses, PROG, NULL, 0, 1, t) <= 0);
    spawn("echo", NULL, 3, t);
    for (int i = 0; i < 3; i++) {
        wire_buf *b = vm_initsend(ses);
        wire_put_i32(b, i);
        assert_int_equal(vm_send(ses, t[i], T_ECHO), 0);
        vm_msg *m;
        assert_int_equal(vm_recv(ses, t[i], T_ECHO + T_ECHOED, 10, &m), 0);
        vm_msg_free(ses, m);
        assert_int_equal(vm_send(ses, t[i], T_QUIT), 0);
    }
    vm_exit(ses);
    ses = NULL;
}

static int end_session(void **state)
{
    (void)state;
    vm_exit(ses);
    ses = NULL;
    return 0;
}

int main(int argc, char **argv)
{
    if (getenv("MURAL_TID")) return run_role(argc, argv);
    if (argc > 1) cmocka_set_test_filter(argv[1]);
    const struct CMUnitTest tests[] = {
        cmocka_unit_test_teardown(test_errors_without_session, end_session),
        cmocka_unit_test_teardown(test_send_recv_wildcards, end_session),
        cmocka_unit_test_teardown(test_task_to_task, end_session),
        cmocka_unit_test_teardown(test_groups, end_session),
        cmocka_unit_test_teardown(test_notify_and_kill, end_session),
        cmocka_unit_test_teardown(test_spawn_from_task_and_errors, end_session),
        cmocka_unit_test_teardown(test_actions, end_session),
        cmocka_unit_test_teardown(test_recv_queue_bound, end_session),
        cmocka_unit_test_teardown(test_no_key_on_the_wire, end_session),
        cmocka_unit_test_teardown(test_forgeries_refused, end_session),
        cmocka_unit_test_teardown(test_connector_checks_answerer, end_session),
        cmocka_unit_test_teardown(test_host_down_at_start, end_session),
        cmocka_unit_test_teardown(test_conns_bounded, end_session),
        cmocka_unit_test_teardown(test_comm_epochs, end_session),
    };
    return cmocka_run_group_tests_name("task", tests, start_daemon, stop_daemon);
}
