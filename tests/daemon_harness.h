/* Shared by the daemon's test drivers (test_daemon.c, test_daemon_soak.c): a scratch program
 * directory, a launcher speaking the session protocol by hand (handshake, SPAWN, EXIT, BYE),
 * and counts read from /proc (descriptors, resident memory, descendants, zombies).
 * Everything here is a test helper: it asserts instead of returning errors.  Protocol
 * changes (doc/protocol.md) touch only dh_open, dh_spawn and dh_next (version 2: sealed
 * frames, a session nonce at the end of SPAWN). */
#ifndef MURAL_TESTS_DAEMON_HARNESS_H
#define MURAL_TESTS_DAEMON_HARNESS_H

#include <dirent.h>
#include <errno.h>
#include <fcntl.h>
#include <signal.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/socket.h>
#include <sys/stat.h>
#include <sys/wait.h>
#include <unistd.h>

#include "core/log.h"
#include "net/auth.h"
#include "net/daemon.h"
#include "net/frame.h"
#include "net/link.h"
#include "net/wire.h"
#include "tests/test_main.h"

#define DH_KEY "daemon-test-secret-0123456789"

static volatile sig_atomic_t dh_stop, dh_child;
static inline void dh_on_child(int sig) { (void)sig; dh_child = 1; }
static inline void dh_on_stop(int sig) { (void)sig; dh_stop = 1; }

/* Copies file from to dir/name with mode. */
static inline void dh_copy(const char *from, const char *dir, const char *name, mode_t mode)
{
    char to[4096];
    snprintf(to, sizeof to, "%s/%s", dir, name);
    int in = open(from, O_RDONLY), out = open(to, O_WRONLY | O_CREAT | O_TRUNC, 0700);
    assert_true(in >= 0 && out >= 0);
    char b[65536];
    ssize_t r;
    while ((r = read(in, b, sizeof b)) > 0) assert_int_equal(write(out, b, (size_t)r), r);
    close(in);
    close(out);
    assert_int_equal(chmod(to, mode), 0);
}

static inline void dh_script(const char *dir, const char *name, const char *text, mode_t mode)
{
    char to[4096];
    snprintf(to, sizeof to, "%s/%s", dir, name);
    FILE *f = fopen(to, "w");
    assert_non_null(f);
    fputs(text, f);
    fclose(f);
    assert_int_equal(chmod(to, mode), 0);
}

/* A private program directory: "true" (a copy of /bin/true) and "sleeper" (execs sleep 30). */
static inline void dh_progdir(char *dir, size_t cap)
{
    snprintf(dir, cap, "/tmp/mural-td-XXXXXX");
    assert_non_null(mkdtemp(dir));
    assert_int_equal(chmod(dir, 0755), 0);
    dh_copy("/bin/true", dir, "true", 0755);
    dh_script(dir, "sleeper", "#!/bin/sh\nexec sleep 30\n", 0755);
}

static inline void dh_rmdir(const char *dir)
{
    char cmd[4200];
    snprintf(cmd, sizeof cmd, "rm -rf '%s'", dir);
    assert_int_equal(system(cmd), 0);
}

static inline daemon_cfg dh_cfg(const char *programs)
{
    daemon_cfg c;
    memset(&c, 0, sizeof c);
    c.programs = programs;
    c.secret = (const uint8_t *)DH_KEY;
    c.secret_len = strlen(DH_KEY);
    c.name = "testd";
    c.max_sessions = 4;
    c.max_tasks = 100000;
    c.handshake_timeout = 5;
    c.stop = &dh_stop;
    c.child = &dh_child;
    return c;
}

static inline void dh_signals(void)
{
    struct sigaction sa;
    memset(&sa, 0, sizeof sa);
    sigemptyset(&sa.sa_mask);
    sa.sa_handler = dh_on_stop;
    sigaction(SIGTERM, &sa, NULL);
    sa.sa_handler = dh_on_child;
    sa.sa_flags = SA_NOCLDSTOP;
    sigaction(SIGCHLD, &sa, NULL);
    signal(SIGPIPE, SIG_IGN);
}

typedef struct dh_sess {
    int fd;
    pid_t handler;      /* the forked daemon_session (0 when talking to a daemon_run) */
    int exits;          /* EXIT frames seen */
    seal sl;            /* the session's frames are sealed after the handshake */
    int32_t tag;
} dh_sess;

/* A session handled by daemon_session in a forked child, authenticated. */
static inline void dh_open(dh_sess *s, const daemon_cfg *cfg)
{
    int sv[2];
    memset(s, 0, sizeof *s);
    assert_int_equal(socketpair(AF_UNIX, SOCK_STREAM, 0, sv), 0);
    pid_t pid = fork();
    assert_true(pid >= 0);
    if (pid == 0) {
        close(sv[0]);
        dh_signals();
        daemon_session(cfg, sv[1]);
        _exit(0);
    }
    close(sv[1]);
    s->fd = sv[0];
    s->handler = pid;
    mural_error e = { 0 };
    uint8_t ck[SEAL_KEY];
    assert_int_equal(auth_client(s->fd, (const uint8_t *)DH_KEY, strlen(DH_KEY), "tester", 5,
                                 NULL, 0, ck, &e), 0);
    seal_start(&s->sl, ck, 1);
}

/* The next frame other than OUTPUT (counting EXITs); its payload in buf. */
static inline frame_hdr dh_next(dh_sess *s, uint8_t *buf, size_t cap)
{
    frame_hdr h;
    mural_error e = { 0 };
    for (;;) {
        int rc = link_recv_sealed(s->fd, &s->sl.rx, &h, buf, cap, 20, &e);
        if (rc) fail_msg("link_recv: %s", err_text(&e, rc));
        if (h.type == FRAME_OUTPUT) continue;
        if (h.type == FRAME_EXIT) s->exits++;
        return h;
    }
}

/* Sends a SPAWN payload as given (raw) and returns the SPAWNED reply's results in res. */
static inline int dh_spawn_raw(dh_sess *s, const void *p, size_t n, int32_t *res, int cap)
{
    int32_t tag = ++s->tag;
    assert_int_equal(link_send_sealed(s->fd, &s->sl.tx, FRAME_SPAWN, tag, 0, 0, p, n, 5, NULL), 0);
    static uint8_t buf[FRAME_MAX_CTL];
    for (;;) {
        frame_hdr h = dh_next(s, buf, sizeof buf);
        if (h.type != FRAME_SPAWNED || h.tag != tag) continue;
        wire_reader r;
        wire_reader_init(&r, buf, h.len);
        uint32_t k = 0;
        assert_int_equal(wire_get_u32(&r, &k, NULL), 0);
        for (uint32_t i = 0; i < k && (int)i < cap; i++) {
            uint32_t tid;
            assert_int_equal(wire_get_u32(&r, &tid, NULL), 0);
            assert_int_equal(wire_get_i32(&r, &res[i], NULL), 0);
        }
        return (int)k;
    }
}

/* Spawns ntid copies of prog (no arguments); res gets the pids or codes. */
static inline int dh_spawn(dh_sess *s, const char *prog, int ntid, int32_t *res)
{
    static uint32_t next_tid = 0x10000;
    wire_buf b;
    wire_buf_init(&b);
    wire_put_str(&b, prog);
    wire_put_u32(&b, 0);
    wire_put_u32(&b, (uint32_t)ntid);
    for (int i = 0; i < ntid; i++) wire_put_u32(&b, ++next_tid);
    wire_put_u32(&b, 0);
    uint8_t nonce[AUTH_SESSION_NONCE] = { 7 };   /* the session nonce (public) */
    wire_put_raw(&b, nonce, sizeof nonce);
    assert_int_equal(b.err, 0);
    int k = dh_spawn_raw(s, b.data, b.len, res, ntid);
    wire_buf_fini(&b);
    return k;
}

/* Waits until n EXIT frames have been seen in total. */
static inline void dh_wait_exits(dh_sess *s, int n)
{
    static uint8_t buf[FRAME_MAX_CTL];
    while (s->exits < n) dh_next(s, buf, sizeof buf);
}

static inline void dh_close(dh_sess *s)
{
    link_send_sealed(s->fd, &s->sl.tx, FRAME_BYE, 0, 0, 0, NULL, 0, 5, NULL);
    /* drain until the handler closes (its last EXIT reports) */
    uint8_t buf[4096];
    frame_hdr h;
    while (link_recv_sealed(s->fd, &s->sl.rx, &h, buf, sizeof buf, 10, NULL) == 0) {}
    close(s->fd);
    if (s->handler > 0) {
        int st;
        assert_int_equal(waitpid(s->handler, &st, 0), s->handler);
        assert_true(WIFEXITED(st));
    }
}

/* ---- /proc ---- */

static inline int dh_count_fds(pid_t pid)
{
    char p[64];
    snprintf(p, sizeof p, "/proc/%ld/fd", (long)pid);
    DIR *d = opendir(p);
    assert_non_null(d);
    int n = 0;
    struct dirent *de;
    while ((de = readdir(d))) if (de->d_name[0] != '.') n++;
    closedir(d);
    return n;
}

/* Field 3 (state), 4 (ppid) and 5 (pgrp) of /proc/PID/stat; 0 if the process is gone. */
static inline int dh_stat(pid_t pid, char *state, long *ppid, long *pgrp)
{
    char p[64], b[1024];
    snprintf(p, sizeof p, "/proc/%ld/stat", (long)pid);
    FILE *f = fopen(p, "r");
    if (!f) return 0;
    size_t n = fread(b, 1, sizeof b - 1, f);
    fclose(f);
    b[n] = 0;
    char *rp = strrchr(b, ')');
    if (!rp) return 0;
    char st = 0;
    long pp = 0, pg = 0;
    if (sscanf(rp + 1, " %c %ld %ld", &st, &pp, &pg) != 3) return 0;
    if (state) *state = st;
    if (ppid) *ppid = pp;
    if (pgrp) *pgrp = pg;
    return 1;
}

/* Descendants of root (not root itself); *zombies gets how many of them are zombies. */
static inline int dh_descendants(pid_t root, int *zombies)
{
    enum { MAXP = 65536 };
    static long pids[MAXP], ppids[MAXP];
    static char states[MAXP];
    int n = 0;
    DIR *d = opendir("/proc");
    assert_non_null(d);
    struct dirent *de;
    while ((de = readdir(d)) && n < MAXP) {
        char *end;
        long pid = strtol(de->d_name, &end, 10);
        if (*end || pid <= 0) continue;
        if (dh_stat((pid_t)pid, &states[n], &ppids[n], NULL)) pids[n++] = pid;
    }
    closedir(d);
    int count = 0, z = 0, changed = 1;
    static char in[MAXP];
    memset(in, 0, (size_t)n);
    while (changed) {   /* transitive closure over the parent links */
        changed = 0;
        for (int i = 0; i < n; i++) {
            if (in[i]) continue;
            int up = ppids[i] == root;
            for (int j = 0; j < n && !up; j++) if (in[j] && pids[j] == ppids[i]) up = 1;
            if (up) { in[i] = 1; changed = 1; count++; if (states[i] == 'Z') z++; }
        }
    }
    if (zombies) *zombies = z;
    return count;
}

/* VmRSS of pid in KiB. */
static inline long dh_rss_kib(pid_t pid)
{
    char p[64], line[256];
    snprintf(p, sizeof p, "/proc/%ld/status", (long)pid);
    FILE *f = fopen(p, "r");
    assert_non_null(f);
    long kib = -1;
    while (fgets(line, sizeof line, f))
        if (!strncmp(line, "VmRSS:", 6)) kib = strtol(line + 6, NULL, 10);
    fclose(f);
    return kib;
}

#endif
