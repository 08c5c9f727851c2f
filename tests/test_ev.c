/* The event loop and socket helpers together: timers fire in order on the monotonic clock and
 * stop with EV_NOMORE, deleted timers never fire, a socket pair's readable event carries the
 * bytes written, masks can be changed from inside callbacks, and a TCP round trip over
 * loopback through sock_* moves a 1 MiB buffer intact with writev. */
#include "net/ev.h"
#include "net/sock.h"

#include <poll.h>
#include <string.h>
#include <sys/socket.h>
#include <unistd.h>

#include "core/clock.h"
#include "core/mem.h"
#include "tests/test_main.h"

typedef struct tstate { int fired[4]; int order[8]; int norder; } tstate;

static int tick(ev_loop *l, long long id, void *ud)
{
    (void)l;
    tstate *s = ud;
    s->fired[id]++;
    if (s->norder < 8) s->order[s->norder++] = (int)id;
    if (id == 0 && s->fired[0] < 3) return 10;   /* repeats three times */
    return EV_NOMORE;
}

static void test_ev_timers(void **state)
{
    (void)state;
    ev_loop *l = ev_create(64);
    assert_non_null(l);
    tstate s = { { 0 }, { 0 }, 0 };
    assert_int_equal(ev_add_timer(l, 5, tick, &s), 0);
    assert_int_equal(ev_add_timer(l, 60, tick, &s), 1);
    assert_int_equal(ev_add_timer(l, 1, tick, &s), 2);
    assert_int_equal(ev_del_timer(l, 2), 0);
    assert_int_equal(ev_del_timer(l, 77), MURAL_ENOENT);
    double t0 = clock_now();
    while (s.fired[1] == 0 && clock_now() - t0 < 5) ev_run_once(l, -1);
    assert_int_equal(s.fired[0], 3);
    assert_int_equal(s.fired[1], 1);
    assert_int_equal(s.fired[2], 0);
    assert_true(clock_now() - t0 >= 0.055);
    assert_int_equal(s.order[3], 1);          /* the 60 ms timer came after three 5/10 ms ticks */
    ev_destroy(l);
}

typedef struct fstate { int fds[2]; char got[64]; size_t n; int writes; } fstate;

static void on_read(ev_loop *l, int fd, void *ud, int mask)
{
    (void)l; (void)mask;
    fstate *s = ud;
    ssize_t r = read(fd, s->got + s->n, sizeof s->got - s->n);
    if (r > 0) s->n += (size_t)r;
}

static void on_write(ev_loop *l, int fd, void *ud, int mask)
{
    (void)mask;
    fstate *s = ud;
    assert_int_equal(write(fd, "ping", 4), 4);
    if (++s->writes == 2) ev_del_file(l, fd, EV_WRITABLE);   /* change mask from inside */
}

static int nested_rc = 1;
static void on_nested(ev_loop *l, int fd, void *ud, int mask)
{
    (void)fd; (void)ud; (void)mask;
    nested_rc = ev_run_once(l, 0);            /* refused: the loop is running */
    ev_del_file(l, fd, EV_WRITABLE);
}

static void test_ev_not_reentrant(void **state)
{
    (void)state;
    ev_loop *l = ev_create(8);
    int fds[2];
    assert_int_equal(socketpair(AF_UNIX, SOCK_STREAM, 0, fds), 0);
    assert_int_equal(ev_add_file(l, fds[1], EV_WRITABLE, on_nested, NULL), 0);
    assert_int_equal(ev_run_once(l, 1000), 1);
    assert_int_equal(nested_rc, MURAL_EINVAL);
    assert_int_equal(ev_run_once(l, 0), 0);   /* and the loop still works after it */
    close(fds[0]);
    close(fds[1]);
    ev_destroy(l);
}

static void test_ev_files(void **state)
{
    (void)state;
    ev_loop *l = ev_create(2);               /* too small: the set grows for the pair's fds */
    fstate s;
    memset(&s, 0, sizeof s);
    assert_int_equal(socketpair(AF_UNIX, SOCK_STREAM, 0, s.fds), 0);
    assert_int_equal(ev_add_file(l, s.fds[0], EV_READABLE, on_read, &s), 0);
    assert_int_equal(ev_add_file(l, s.fds[1], EV_WRITABLE, on_write, &s), 0);
    assert_int_equal(ev_get_mask(l, s.fds[1]), EV_WRITABLE);
    assert_int_equal(ev_add_file(l, -1, EV_READABLE, on_read, &s), MURAL_ERANGE);
    assert_int_equal(ev_get_mask(l, 5000), EV_NONE);
    for (int i = 0; i < 20 && s.n < 8; i++) ev_run_once(l, 100);
    assert_int_equal(s.writes, 2);
    assert_int_equal(s.n, 8);
    assert_memory_equal(s.got, "pingping", 8);
    assert_int_equal(ev_get_mask(l, s.fds[1]), EV_NONE);
    close(s.fds[0]);
    close(s.fds[1]);
    ev_destroy(l);
}

static void test_sock_loopback(void **state)
{
    (void)state;
    int lfd, port, cfd, sfd;
    mural_error e = { 0 };
    assert_int_equal(sock_listen("127.0.0.1", 0, 4, &lfd, &e), 0);
    assert_int_equal(sock_local(lfd, NULL, 0, &port, &e), 0);
    assert_true(port > 0);
    assert_int_equal(sock_connect("127.0.0.1", port, 5, &cfd, &e), 0);
    char peer[64];
    assert_int_equal(sock_accept(lfd, &sfd, peer, sizeof peer, &e), 0);
    assert_non_null(strstr(peer, "127.0.0.1:"));
    size_t n = 1 << 20;
    unsigned char *a = mem_alloc(n), *b = mem_alloc(n);
    for (size_t i = 0; i < n; i++) a[i] = (unsigned char)(i * 31 + (i >> 12));
    /* The writer is nonblocking with a small send buffer and is drained in between, so
     * partial writes happen, and the test counts them: a call that leaves data unwritten
     * (MURAL_EAGAIN with the iov advanced part way) must occur, and the bytes still arrive
     * in order. */
    int small = 4096;
    assert_int_equal(setsockopt(cfd, SOL_SOCKET, SO_SNDBUF, &small, sizeof small), 0);
    sock_set_nonblock(cfd, 1);
    sock_set_nonblock(sfd, 1);
    struct iovec v[2] = { { a, 100 }, { a + 100, n - 100 } }, *iv = v;
    int niov = 2, partial = 0, eagain = 0;
    size_t got = 0;
    double t0 = clock_now();
    while (got < n) {
        assert_true(clock_now() - t0 < 30);           /* a deadline, not a hang */
        size_t left0 = 0;
        for (int i = 0; i < niov; i++) left0 += iv[i].iov_len;
        int rc = sock_writev_some(cfd, &iv, &niov, &e);
        assert_true(rc == 0 || rc == MURAL_EAGAIN);
        size_t left1 = 0;
        for (int i = 0; i < niov; i++) left1 += iv[i].iov_len;
        if (rc == MURAL_EAGAIN) {
            eagain++;
            assert_true(left1 > 0);
            if (left1 < left0) partial++;             /* some went, some is left */
        } else {
            assert_int_equal(left1, 0);
        }
        struct pollfd pf = { sfd, POLLIN, 0 };
        if (poll(&pf, 1, 100) < 0) continue;
        ssize_t r = read(sfd, b + got, n - got);
        if (r > 0) got += (size_t)r;
    }
    print_message("1 MiB through a 4 KiB send buffer: %d partial writes, %d EAGAIN\n", partial,
                  eagain);
    assert_true(partial >= 1);       /* seen: 4 */
    assert_int_equal(niov, 0);
    assert_memory_equal(a, b, n);
    assert_int_equal(sock_read_full(sfd, b, 1, 0.05, &e), MURAL_ETIMEDOUT);
    close(cfd);
    assert_int_equal(sock_read_full(sfd, b, 1, 5, &e), MURAL_ECLOSED);
    close(sfd);
    /* Nothing listens on the closed port now: refused. */
    close(lfd);
    assert_int_equal(sock_connect("127.0.0.1", port, 5, &cfd, &e), MURAL_ECLOSED);
    mem_free(a);
    mem_free(b);
}

int main(int argc, char **argv)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_ev_timers),
        cmocka_unit_test(test_ev_not_reentrant),
        cmocka_unit_test(test_ev_files),
        cmocka_unit_test(test_sock_loopback),
    };
    if (argc > 1) cmocka_set_test_filter(argv[1]);
    return cmocka_run_group_tests_name("ev", tests, NULL, NULL);
}
