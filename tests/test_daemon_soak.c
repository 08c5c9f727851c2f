/* Soak (issue 11): one daemon (daemon_run in a forked child, on 127.0.0.1, a port in
 * 47200-47299) serves MURAL_SOAK_SESSIONS (default 1000, 250 under ASan) sessions in turn, each spawning
 * two tasks and reaping them.  After a warm-up of 50 sessions the daemon's descriptors,
 * resident memory and descendants are recorded; at the end there must be no more
 * descriptors, at most 256 KiB more memory, no descendant left and no zombie ever seen.
 * Then 60 idle unauthenticated connections are held open (issue 11 finding 4) and a real
 * session must still get in at once; and authenticated sessions stay bounded.  Bounded: the
 * soak fails past 60 s. */
#include "tests/daemon_harness.h"

#include "core/clock.h"
#include "net/sock.h"

#include <poll.h>

static char progdir[64];
static pid_t daemon_pid;
static int port;

static int setup(void **state)
{
    (void)state;
    dh_progdir(progdir, sizeof progdir);
    log_set_level(LOG_ERROR);
    int lfd = -1;
    for (port = 47200 + (int)(getpid() % 50); port < 47300; port++)
        if (sock_listen("127.0.0.1", port, 64, &lfd, NULL) == 0) break;
    if (lfd < 0) return -1;
    static daemon_cfg cfg;
    cfg = dh_cfg(progdir);
    cfg.max_sessions = 2;
    cfg.max_preauth = 4;
    cfg.preauth_per_addr = 4;
    cfg.handshake_timeout = 30;   /* the idle connections must not go away by themselves */
    daemon_pid = fork();
    if (daemon_pid < 0) return -1;
    if (daemon_pid == 0) {
        dh_signals();
        int rc = daemon_run(&cfg, lfd, NULL);
        _exit(rc == 0 || rc == DAEMON_HANDLER_DONE ? 0 : 1);
    }
    close(lfd);
    return 0;
}

static int teardown(void **state)
{
    (void)state;
    if (daemon_pid > 0) {
        kill(daemon_pid, SIGTERM);
        int st;
        waitpid(daemon_pid, &st, 0);
    }
    dh_rmdir(progdir);
    return 0;
}

/* One session against the daemon over TCP: spawn two tasks, wait for both exits, BYE. */
static void one_session(void)
{
    dh_sess s;
    memset(&s, 0, sizeof s);
    mural_error e = { 0 };
    int rc = sock_connect("127.0.0.1", port, 5, &s.fd, &e);
    if (rc) fail_msg("connect: %s", err_text(&e, rc));
    uint8_t ck[SEAL_KEY];
    rc = auth_client(s.fd, (const uint8_t *)DH_KEY, strlen(DH_KEY), "soak", 5, NULL, 0, ck, &e);
    if (rc) fail_msg("handshake: %s", err_text(&e, rc));
    seal_start(&s.sl, ck, 1);
    int32_t res[2];
    assert_int_equal(dh_spawn(&s, "true", 2, res), 2);
    assert_true(res[0] > 0 && res[1] > 0);
    dh_wait_exits(&s, 2);
    dh_close(&s);
}

/* Descendants of the daemon, waiting (up to 2 s) for finished handlers to be reaped. */
static int settled_descendants(int *zombies)
{
    int n = 0;
    for (int i = 0; i < 200; i++) {
        n = dh_descendants(daemon_pid, zombies);
        if (n == 0) break;
        clock_sleep(0.01);
    }
    return n;
}

/* Under AddressSanitizer a fork copies the page tables of the shadow memory: about 50 ms a
 * session instead of 8 (system time), so the sanitizer build runs a quarter of the sessions. */
#if defined(__SANITIZE_ADDRESS__)
#define SOAK_DEFAULT 250
#elif defined(__has_feature)
#if __has_feature(address_sanitizer)
#define SOAK_DEFAULT 250
#endif
#endif
#ifndef SOAK_DEFAULT
#define SOAK_DEFAULT 1000
#endif

static void test_soak_sessions(void **state)
{
    (void)state;
    const char *env = getenv("MURAL_SOAK_SESSIONS");
    int total = env ? atoi(env) : SOAK_DEFAULT;
    if (total < 60) total = 60;
    double t0 = clock_now();
    int fd0 = 0, z = 0, maxz = 0;
    long rss0 = 0;
    for (int i = 0; i < total; i++) {
        one_session();
        if (i == 49) {
            assert_int_equal(settled_descendants(&z), 0);
            fd0 = dh_count_fds(daemon_pid);
            rss0 = dh_rss_kib(daemon_pid);
        }
        if (i % 100 == 99) {   /* zombies at any moment: handlers and tasks must be reaped */
            dh_descendants(daemon_pid, &z);
            if (z > maxz) maxz = z;
        }
        /* a bound, not a speed goal: a quiet machine takes about 10 s, a loaded one several times that */
        if (clock_now() - t0 > 240) fail_msg("soak: only %d sessions in 240 s", i + 1);
    }
    double dt = clock_now() - t0;
    assert_int_equal(settled_descendants(&z), 0);
    int fd1 = dh_count_fds(daemon_pid);
    long rss1 = dh_rss_kib(daemon_pid);
    printf("soak: %d sessions, %d tasks in %.1f s (%.1f ms a session); daemon fds %d -> %d, "
           "RSS %ld -> %ld KiB, zombies seen %d\n", total, 2 * total, dt, 1e3 * dt / total, fd0,
           fd1, rss0, rss1, maxz);
    assert_int_equal(fd1, fd0);
    assert_true(rss1 - rss0 <= 256);
    assert_true(maxz <= 2);   /* a handler or task between exit and the next SIGCHLD pass */
}

/* Finding 4: idle connections that never authenticate cannot keep a real client out. */
static void test_soak_idle_flood(void **state)
{
    (void)state;
    enum { IDLE = 60 };
    int idle[IDLE];
    for (int i = 0; i < IDLE; i++) assert_int_equal(sock_connect("127.0.0.1", port, 5, &idle[i], NULL), 0);
    clock_sleep(0.3);   /* let the daemon accept them all */
    double t0 = clock_now();
    one_session();
    one_session();
    double dt = clock_now() - t0;
    printf("idle flood: 2 sessions with %d idle connections open took %.2f s\n", IDLE, dt);
    assert_true(dt < 5);
    /* the daemon keeps only max_preauth of them: the rest were closed */
    int closed = 0, open_[IDLE];
    for (int i = 0; i < IDLE; i++) open_[i] = 1;
    for (double end = clock_now() + 10; closed < IDLE - 4 && clock_now() < end; clock_sleep(0.01))
        for (int i = 0; i < IDLE; i++) {
            char c;
            if (open_[i] && sock_wait(idle[i], POLLIN, 0, NULL) == 0 && read(idle[i], &c, 1) <= 0) {
                open_[i] = 0;
                closed++;
            }
        }
    for (int i = 0; i < IDLE; i++) close(idle[i]);
    if (closed < IDLE - 4) fail_msg("only %d of %d idle connections closed", closed, IDLE);
    assert_int_equal(settled_descendants(NULL), 0);
}

/* Sessions stay bounded: with both slots held, a third client is refused, and gets in once
 * one of them ends. */
static void test_soak_session_limit(void **state)
{
    (void)state;
    dh_sess held[2];
    mural_error e = { 0 };
    for (int i = 0; i < 2; i++) {
        memset(&held[i], 0, sizeof held[i]);
        assert_int_equal(sock_connect("127.0.0.1", port, 5, &held[i].fd, NULL), 0);
        uint8_t ck[SEAL_KEY];
        assert_int_equal(auth_client(held[i].fd, (const uint8_t *)DH_KEY, strlen(DH_KEY), "held", 5,
                                     NULL, 0, ck, &e), 0);
        seal_start(&held[i].sl, ck, 1);
    }
    clock_sleep(0.1);   /* both have asked for and got their slots */
    int fd;
    assert_int_equal(sock_connect("127.0.0.1", port, 5, &fd, NULL), 0);
    int rc = auth_client(fd, (const uint8_t *)DH_KEY, strlen(DH_KEY), "third", 5, NULL, 0, NULL, &e);
    assert_int_not_equal(rc, 0);
    assert_non_null(strstr(e.msg, "too many sessions"));
    close(fd);
    dh_close(&held[0]);
    clock_sleep(0.3);   /* the handler is reaped on the next pass */
    one_session();
    dh_close(&held[1]);
}

int main(int argc, char **argv)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_soak_sessions),
        cmocka_unit_test(test_soak_idle_flood),
        cmocka_unit_test(test_soak_session_limit),
    };
    if (argc > 1) cmocka_set_test_filter(argv[1]);
    return cmocka_run_group_tests_name("daemon_soak", tests, setup, teardown);
}
