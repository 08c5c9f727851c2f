/* mural-bench-net: the virtual machine against a raw TCP socket pair doing the same work, in
 * one run on the same machine (the baseline is measured right before Mural).
 *   round trip of 8 B and 1 KiB messages, bandwidth for 64 KiB .. 64 MiB messages,
 *   spawn latency (spawn until the task's first message) for 1 and 16 tasks.
 * It starts its own murald on 127.0.0.1 (a free port, a generated secret) from the directory
 * it was run from and stops it at the end.  Not a test: it prints figures and ratios.
 * Usage: mural-bench-net [--quick] [--kv]   (--kv adds "mural KEY VALUE" lines for scripts) */
#include <signal.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <sys/wait.h>
#include <unistd.h>

#include "core/clock.h"
#include "core/mem.h"
#include "net/sock.h"
#include "net/task.h"

#define T_GO 1
#define T_PING 2
#define T_DATA 3
#define T_ACK 4
#define T_RES 5
#define T_HI 6

static const size_t bw_sizes[] = { 64u << 10, 1u << 20, 16u << 20, 64u << 20 };
#define NBW 4
static int quick;
static vm *ses;                 /* this process's session */
static mural_error ses_err;

static int reps_for(size_t size)
{
    size_t budget = quick ? (64u << 20) : (512u << 20);
    int r = (int)(budget / size);
    return r < 4 ? 4 : r > 2000 ? 2000 : r;
}

/* ---- raw TCP baseline (parent sends, forked child echoes / acks) ---- */

static void raw_child(int fd)
{
    char *buf = malloc(64u << 20);
    if (!buf) _exit(1);
    memset(buf, 1, 64u << 20);   /* pre-fault, as the Mural side recycles its buffers */
    for (;;) {
        uint32_t hdr[2];
        if (sock_read_full(fd, hdr, 8, -1, NULL)) break;
        size_t n = hdr[1];
        if (n > (64u << 20) || sock_read_full(fd, buf, n, -1, NULL)) break;
        if (hdr[0] == 1) sock_write_full(fd, hdr, 8, -1, NULL), sock_write_full(fd, buf, n, -1, NULL);
        if (hdr[0] == 3) sock_write_full(fd, "k", 1, -1, NULL);
    }
    free(buf);
    _exit(0);
}

static pid_t raw_pid;
static char *raw_buf;

static int raw_setup(void)
{
    int lfd, port, cfd, sfd;
    if (sock_listen("127.0.0.1", 0, 1, &lfd, NULL) || sock_local(lfd, NULL, 0, &port, NULL)) return -1;
    raw_pid = fork();
    if (raw_pid == 0) {
        if (sock_accept(lfd, &sfd, NULL, 0, NULL) == 0) raw_child(sfd);
        _exit(1);
    }
    if (sock_connect("127.0.0.1", port, 5, &cfd, NULL)) return -1;
    close(lfd);
    raw_buf = calloc(1, 64u << 20);
    if (!raw_buf) return -1;
    memset(raw_buf, 1, 64u << 20);
    return cfd;
}

static void raw_round(int cfd, double *rtt, double *bw)
{
    char *buf = raw_buf;
    size_t sizes[2] = { 8, 1024 };
    for (int s = 0; s < 2; s++) {
        int n = quick ? 500 : 2000;
        double t0 = clock_now();
        for (int i = 0; i < n; i++) {
            uint32_t hdr[2] = { 1, (uint32_t)sizes[s] };
            struct iovec v[2] = { { hdr, 8 }, { buf, sizes[s] } };
            sock_writev_full(cfd, v, 2, -1, NULL);
            sock_read_full(cfd, hdr, 8, -1, NULL);
            sock_read_full(cfd, buf, sizes[s], -1, NULL);
        }
        rtt[s] = (clock_now() - t0) / n;
    }
    for (int s = 0; s < NBW; s++) {
        int r = reps_for(bw_sizes[s]);
        double t0 = clock_now();
        for (int i = 0; i < r; i++) {
            uint32_t hdr[2] = { i == r - 1 ? 3 : 2, (uint32_t)bw_sizes[s] };
            struct iovec v[2] = { { hdr, 8 }, { buf, bw_sizes[s] } };
            sock_writev_full(cfd, v, 2, -1, NULL);
        }
        char k;
        sock_read_full(cfd, &k, 1, -1, NULL);
        bw[s] = (double)bw_sizes[s] * r / (clock_now() - t0);
    }
}

/* ---- tasks ---- */

static int task_main(int argc, char **argv)
{
    if (vm_attach(&ses, &ses_err)) { fprintf(stderr, "attach: %s\n", ses_err.msg); return 1; }
    const char *role = argc > 1 ? argv[1] : "hi";
    vm_initsend(ses);
    vm_send(ses, VM_LAUNCHER_TID, T_HI);
    vm_msg *m;
    if (!strcmp(role, "hi")) { vm_recv(ses, VM_LAUNCHER_TID, T_GO, 60, &m); vm_msg_free(ses, m); vm_exit(ses); return 0; }
    if (vm_recv(ses, VM_LAUNCHER_TID, T_GO, 60, &m)) return 2;
    int32_t peer;
    wire_get_i32(&m->rd, &peer, NULL);
    vm_msg_free(ses, m);
    char *buf = mem_calloc(1, 64u << 20);
    if (!buf) return 5;
    memset(buf, 1, 64u << 20);
    if (!strcmp(role, "echo")) {
        for (;;) {
            if (vm_recv(ses, peer, VM_ANY, -1, &m)) break;
            int tag = m->tag;
            if (tag == T_PING) { vm_initsend(ses); vm_sendv(ses, peer, T_PING, m->rd.p, m->len); }
            vm_msg_free(ses, m);
            if (tag == T_ACK) { vm_initsend(ses); vm_send(ses, peer, T_ACK); }
            if (tag == T_GO) break;
        }
    } else {   /* "lead": measures on each T_GO from the launcher and reports */
        for (;;) {
            if (vm_recv(ses, VM_LAUNCHER_TID, T_GO, 600, &m)) return 6;
            int32_t cmd = 0;
            wire_get_i32(&m->rd, &cmd, NULL);
            vm_msg_free(ses, m);
            if (!cmd) break;
            double res[2 + NBW];
            size_t sizes[2] = { 8, 1024 };
            for (int s = 0; s < 2; s++) {
                int n = quick ? 500 : 2000;
                double t0 = clock_now();
                for (int i = 0; i < n; i++) {
                    vm_initsend(ses);
                    vm_sendv(ses, peer, T_PING, buf, sizes[s]);
                    if (vm_recv(ses, peer, T_PING, 30, &m)) return 3;
                    vm_msg_free(ses, m);
                }
                res[s] = (clock_now() - t0) / n;
            }
            for (int s = 0; s < NBW; s++) {
                int r = reps_for(bw_sizes[s]);
                double t0 = clock_now();
                for (int i = 0; i < r; i++) { vm_initsend(ses); vm_sendv(ses, peer, T_DATA, buf, bw_sizes[s]); }
                vm_initsend(ses);
                vm_send(ses, peer, T_ACK);
                if (vm_recv(ses, peer, T_ACK, 120, &m)) return 4;
                vm_msg_free(ses, m);
                res[2 + s] = (double)bw_sizes[s] * r / (clock_now() - t0);
            }
            wire_buf *b = vm_initsend(ses);
            for (int i = 0; i < 2 + NBW; i++) wire_put_double(b, res[i]);
            vm_send(ses, VM_LAUNCHER_TID, T_RES);
        }
        vm_initsend(ses);
        vm_send(ses, peer, T_GO);
    }
    mem_free(buf);
    vm_exit(ses);
    return 0;
}

/* ---- launcher ---- */

static pid_t daemon_pid;
static char dir[64] = "/tmp/mural-bench-XXXXXX";

static int start_daemon(const char *bindir, char *hosts, char *secret)
{
    if (!mkdtemp(dir)) return -1;
    snprintf(secret, 128, "%s/secret", dir);
    snprintf(hosts, 128, "%s/hosts", dir);
    FILE *f = fopen(secret, "w");
    if (!f) return -1;
    fprintf(f, "bench-secret-%ld-%f\n", (long)getpid(), clock_now());
    fclose(f);
    chmod(secret, 0600);
    int lfd, port;
    sock_listen("127.0.0.1", 0, 1, &lfd, NULL);   /* find a free port */
    sock_local(lfd, NULL, 0, &port, NULL);
    close(lfd);
    f = fopen(hosts, "w");
    fprintf(f, "127.0.0.1:%d slots=16\n", port);
    fclose(f);
    char exe[4200], ps[16];
    snprintf(exe, sizeof exe, "%s/murald", bindir);
    if (access(exe, X_OK) != 0) snprintf(exe, sizeof exe, "%s/../bin/murald", bindir);  /* build/bench */
    snprintf(ps, sizeof ps, "%d", port);
    daemon_pid = fork();
    if (daemon_pid == 0) {
        execl(exe, "murald", "--foreground", "--bind", "127.0.0.1", "--port", ps, "--secret",
              secret, "--programs", bindir, "--log-level", "warn", (char *)NULL);
        _exit(127);
    }
    clock_sleep(0.3);
    return 0;
}

static void stop_daemon(void)
{
    if (daemon_pid > 0) { kill(daemon_pid, SIGTERM); waitpid(daemon_pid, NULL, 0); }
    char p[200];
    snprintf(p, sizeof p, "%s/secret", dir); unlink(p);
    snprintf(p, sizeof p, "%s/hosts", dir); unlink(p);
    rmdir(dir);
}

static double spawn_latency(int n)
{
    int tids[16];
    char *args[] = { (char *)"hi", NULL };
    double t0 = clock_now();
    if (vm_spawn(ses, "mural-bench-net", args, 0, n, tids) != n) return -1;
    for (int i = 0; i < n; i++) {
        vm_msg *m;
        if (vm_recv(ses, VM_ANY, T_HI, 30, &m)) return -1;
        vm_msg_free(ses, m);
    }
    double t = clock_now() - t0;
    vm_initsend(ses);
    vm_mcast(ses, tids, n, T_GO);
    int dead = 0;
    vm_notify(ses, VM_NOTIFY_EXIT, 99, tids, n);
    while (dead < n) { vm_msg *m; if (vm_recv(ses, VM_ANY, 99, 30, &m)) break; vm_msg_free(ses, m); dead++; }
    return t;
}

int main(int argc, char **argv)
{
    if (getenv("MURAL_TID")) return task_main(argc, argv);
    int kv = 0;
    for (int i = 1; i < argc; i++) {
        if (!strcmp(argv[i], "--quick")) quick = 1;
        else if (!strcmp(argv[i], "--kv")) kv = 1;
    }
    signal(SIGPIPE, SIG_IGN);
    char bindir[4096] = ".", hosts[128], secret[128];
    const char *slash = strrchr(argv[0], '/');
    if (slash) snprintf(bindir, sizeof bindir, "%.*s", (int)(slash - argv[0]), argv[0]);
    char cwd[2000];
    if (bindir[0] != '/' && strlen(bindir) < 2000 && getcwd(cwd, sizeof cwd)) {
        char tmp[4096];
        snprintf(tmp, sizeof tmp, "%.2000s/%.2000s", cwd, bindir);
        memcpy(bindir, tmp, strlen(tmp) + 1);
    }
    double rrtt[2] = { 1e9, 1e9 }, rbw[NBW] = { 0 }, res[2 + NBW], best[2 + NBW] = { 1e9, 1e9 };
    int cfd = raw_setup();
    if (cfd < 0) { fprintf(stderr, "mural-bench-net: raw baseline failed\n"); return 1; }
    if (start_daemon(bindir, hosts, secret) || vm_launch(hosts, secret, 10, &ses, &ses_err)) {
        fprintf(stderr, "mural-bench-net: cannot start a session: %s\n", ses_err.msg);
        stop_daemon();
        return 1;
    }
    int t[2];
    char *lead[] = { (char *)"lead", NULL }, *echo[] = { (char *)"echo", NULL };
    int ok = vm_spawn(ses, "mural-bench-net", lead, 0, 1, &t[0]) == 1 &&
             vm_spawn(ses, "mural-bench-net", echo, 0, 1, &t[1]) == 1;
    for (int i = 0; ok && i < 2; i++) {
        vm_msg *m;
        ok = vm_recv(ses, VM_ANY, T_HI, 30, &m) == 0;
        if (ok) vm_msg_free(ses, m);
    }
    for (int i = 0; ok && i < 2; i++) {
        wire_buf *b = vm_initsend(ses);
        wire_put_i32(b, t[1 - i]);
        vm_send(ses, t[i], T_GO);
    }
    /* Rounds alternate raw and Mural so both see the same machine load; best of each kept. */
    int rounds = quick ? 2 : 5;
    for (int k = 0; ok && k < rounds; k++) {
        double rt[2], bw[NBW];
        raw_round(cfd, rt, bw);
        for (int s = 0; s < 2; s++) if (rt[s] < rrtt[s]) rrtt[s] = rt[s];
        for (int s = 0; s < NBW; s++) if (bw[s] > rbw[s]) rbw[s] = bw[s];
        wire_buf *b = vm_initsend(ses);
        wire_put_i32(b, 1);
        vm_send(ses, t[0], T_GO);
        vm_msg *m;
        if (vm_recv(ses, t[0], T_RES, 600, &m)) { ok = 0; break; }
        for (int i = 0; i < 2 + NBW; i++) wire_get_double(&m->rd, &res[i], NULL);
        vm_msg_free(ses, m);
        for (int s = 0; s < 2; s++) if (res[s] < best[s]) best[s] = res[s];
        for (int s = 2; s < 2 + NBW; s++) if (res[s] > best[s]) best[s] = res[s];
    }
    close(cfd);
    waitpid(raw_pid, NULL, 0);
    free(raw_buf);
    if (!ok) {
        fprintf(stderr, "mural-bench-net: tasks failed: %s\n", vm_error(ses));
        vm_exit(ses);
        stop_daemon();
        return 1;
    }
    wire_buf *qb = vm_initsend(ses);
    wire_put_i32(qb, 0);
    vm_send(ses, t[0], T_GO);
    memcpy(res, best, sizeof res);
    double s1 = spawn_latency(1), s16 = spawn_latency(16);
    vm_exit(ses);
    stop_daemon();
    printf("mural-bench-net%s: task to task on 127.0.0.1, baseline raw TCP in the same run\n"
           "  (best of %d alternating rounds each)\n", quick ? " --quick" : "", rounds);
    printf("  %-22s %12s %12s %8s\n", "measure", "raw TCP", "mural", "ratio");
    const char *rn[2] = { "round trip 8 B", "round trip 1 KiB" };
    for (int s = 0; s < 2; s++)
        printf("  %-22s %9.1f us %9.1f us %7.2fx\n", rn[s], rrtt[s] * 1e6, res[s] * 1e6, res[s] / rrtt[s]);
    for (int s = 0; s < NBW; s++) {
        char name[40];
        snprintf(name, sizeof name, "bandwidth %zu KiB", bw_sizes[s] >> 10);
        printf("  %-22s %7.0f MB/s %7.0f MB/s %7.2fx\n", name, rbw[s] / 1e6, res[2 + s] / 1e6,
               res[2 + s] / rbw[s]);
    }
    printf("  %-22s %12s %9.1f ms\n", "spawn 1 task", "-", s1 * 1e3);
    printf("  %-22s %12s %9.1f ms\n", "spawn 16 tasks", "-", s16 * 1e3);
    if (kv) {
        printf("mural rtt8 %.2f\nmural rtt1k %.2f\n", res[0] * 1e6, res[1] * 1e6);
        for (int s = 0; s < NBW; s++) printf("mural bw%zu %.0f\n", bw_sizes[s] >> 10, res[2 + s] / 1e6);
        printf("mural spawn1 %.1f\nmural spawn16 %.1f\n", s1 * 1e3, s16 * 1e3);
    }
    return 0;
}
