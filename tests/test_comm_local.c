/* Unit tests for net/comm.h over the in-process implementation net/comm_local.h: ordering,
 * tag matching, COMM_ANY, timeouts, dead peers and byte counts. */
#include "net/comm.h"
#include "net/comm_local.h"

#include "core/clock.h"
#include "core/err.h"
#include "core/mem.h"

#include <string.h>

#include "tests/test_main.h"

/* Ring: every rank sends 50 numbered messages to the next rank and checks the previous
 * rank's arrive in order; tag 2 messages sent first must wait behind tag 1 receives. */
static int ring_body(comm *c, void *arg)
{
    (void)arg;
    int r = comm_rank(c), p = comm_size(c);
    if (p == 1) return 0;
    int next = (r + 1) % p, prev = (r + p - 1) % p;
    for (int i = 0; i < 50; i++) {
        int v = r * 1000 + i;
        if (comm_send(c, next, i % 2 ? 2 : 1, &v, sizeof v)) return 1;
    }
    /* all tag-1 messages first, then the tag-2 ones: FIFO within a tag */
    for (int t = 1; t <= 2; t++)
        for (int i = t == 1 ? 0 : 1; i < 50; i += 2) {
            int v = -1, from = -1;
            if (comm_recv_exact(c, prev, t, &v, sizeof v, &from)) return 2;
            if (from != prev || v != prev * 1000 + i) return 3;
        }
    return 0;
}

static void test_ring_order(void **state)
{
    (void)state;
    for (int p = 1; p <= 5; p++) {
        comm_local_world *w;
        assert_int_equal(comm_local_create(p, 5.0, &w), 0);
        int rcs[5];
        assert_int_equal(comm_local_run(w, ring_body, NULL, rcs), 0);
        for (int r = 0; r < p; r++) assert_int_equal(rcs[r], 0);
        if (p > 1) {
            assert_int_equal(comm_bytes_sent(comm_local_get(w, 0)), 50 * sizeof(int));
            assert_int_equal(comm_msgs_sent(comm_local_get(w, 0)), 50);
        }
        comm_local_destroy(w);
    }
}

/* Rank 0 gathers one message from every other rank with COMM_ANY. */
static int gather_body(comm *c, void *arg)
{
    (void)arg;
    int r = comm_rank(c), p = comm_size(c);
    if (r != 0) {
        int v = r * r;
        return comm_send(c, 0, 7, &v, sizeof v) ? 1 : 0;
    }
    int seen = 0;
    for (int i = 1; i < p; i++) {
        void *buf;
        size_t len;
        int from;
        if (comm_recv(c, COMM_ANY, 7, &buf, &len, &from)) return 2;
        int v;
        if (len != sizeof v) return 3;
        memcpy(&v, buf, sizeof v);
        mem_free(buf);
        if (from < 1 || from >= p || v != from * from || (seen & (1 << from))) return 4;
        seen |= 1 << from;
    }
    return seen == ((1 << p) - 2) ? 0 : 5;
}

static void test_any_source(void **state)
{
    (void)state;
    comm_local_world *w;
    assert_int_equal(comm_local_create(8, 5.0, &w), 0);
    int rcs[8];
    assert_int_equal(comm_local_run(w, gather_body, NULL, rcs), 0);
    for (int r = 0; r < 8; r++) assert_int_equal(rcs[r], 0);
    comm_local_destroy(w);
}

static void test_bad_args_and_sizes(void **state)
{
    (void)state;
    comm_local_world *w;
    assert_int_equal(comm_local_create(0, 1.0, &w), MURAL_EINVAL);
    assert_int_equal(comm_local_create(2, 1.0, &w), 0);
    comm *a = comm_local_get(w, 0), *b = comm_local_get(w, 1);
    assert_null(comm_local_get(w, 2));
    int v = 5;
    assert_int_equal(comm_send(a, 0, 1, &v, sizeof v), MURAL_EINVAL);   /* self */
    assert_int_equal(comm_send(a, 2, 1, &v, sizeof v), MURAL_EINVAL);
    assert_int_equal(comm_send(a, 1, -1, &v, sizeof v), MURAL_EINVAL);
    assert_int_equal(comm_send(a, 1, 1, &v, (size_t)COMM_MAX_MSG + 1), MURAL_ERANGE);
    /* an empty message is fine and arrives as NULL/0 */
    assert_int_equal(comm_send(a, 1, 3, NULL, 0), 0);
    void *buf = &v;
    size_t len = 9;
    assert_int_equal(comm_recv(b, 0, 3, &buf, &len, NULL), 0);
    assert_null(buf);
    assert_int_equal(len, 0);
    /* wrong size into an exact buffer is rejected and the buffer left alone */
    long long big = 77;
    assert_int_equal(comm_send(a, 1, 4, &big, sizeof big), 0);
    int small = 123;
    assert_int_equal(comm_recv_exact(b, 0, 4, &small, sizeof small, NULL), MURAL_EPROTO);
    assert_int_equal(small, 123);
    comm_local_destroy(w);
}

static void test_timeout(void **state)
{
    (void)state;
    comm_local_world *w;
    assert_int_equal(comm_local_create(2, 0.05, &w), 0);
    comm *b = comm_local_get(w, 1);
    void *buf;
    size_t len;
    double t0 = clock_now();
    assert_int_equal(comm_recv(b, 0, 1, &buf, &len, NULL), MURAL_ETIMEDOUT);
    double dt = clock_now() - t0;
    assert_true(dt >= 0.04 && dt < 2.0);
    comm_local_destroy(w);
}

/* Rank 1 sends one message then dies; rank 0 gets that message, then MURAL_EPEER instead of
 * waiting for the (long) timeout. */
static int die_body(comm *c, void *arg)
{
    comm_local_world *w = arg;
    if (comm_rank(c) == 1) {
        int v = 42;
        if (comm_send(c, 0, 1, &v, sizeof v)) return 10;
        clock_sleep(0.02);
        comm_local_kill(w, 1);
        return 0;
    }
    int v = 0;
    if (comm_recv_exact(c, 1, 1, &v, sizeof v, NULL) || v != 42) return 1;
    double t0 = clock_now();
    int rc = comm_recv_exact(c, 1, 1, &v, sizeof v, NULL);
    if (rc != MURAL_EPEER) return 2;
    if (clock_now() - t0 > 5.0) return 3;
    int from = -5;
    rc = comm_recv_exact(c, COMM_ANY, 1, &v, sizeof v, &from);
    if (rc != MURAL_EPEER || from != 1) return 4;
    if (comm_send(c, 1, 1, &v, sizeof v) != MURAL_EPEER) return 5;
    if (comm_peer_alive(c, 1) || !comm_peer_alive(c, 0)) return 6;
    /* a death is reported once to any-source receivers; then they just wait */
    comm_set_timeout(c, 0.05);
    if (comm_recv_exact(c, COMM_ANY, 1, &v, sizeof v, NULL) != MURAL_ETIMEDOUT) return 7;
    if (comm_recv_exact(c, 1, 1, &v, sizeof v, NULL) != MURAL_EPEER) return 8;
    return 0;
}

static void test_dead_peer(void **state)
{
    (void)state;
    comm_local_world *w;
    assert_int_equal(comm_local_create(2, 30.0, &w), 0);
    void *args[2] = { w, w };
    int rcs[2];
    double t0 = clock_now();
    assert_int_equal(comm_local_run(w, die_body, args, rcs), 0);
    assert_true(clock_now() - t0 < 10.0);
    assert_int_equal(rcs[0], 0);
    assert_int_equal(rcs[1], 0);
    assert_true(comm_local_is_dead(w, 1));
    assert_false(comm_local_is_dead(w, 0));
    comm_local_destroy(w);
}

/* A rank that fails (non-zero return) is marked dead by comm_local_run, so a peer waiting
 * for it does not hang. */
static int fail_body(comm *c, void *arg)
{
    (void)arg;
    if (comm_rank(c) == 0) return MURAL_EFORMAT;
    int v;
    return comm_recv_exact(c, 0, 1, &v, sizeof v, NULL);
}

static void test_failed_rank_wakes_peers(void **state)
{
    (void)state;
    comm_local_world *w;
    assert_int_equal(comm_local_create(3, 30.0, &w), 0);
    int rcs[3];
    double t0 = clock_now();
    assert_int_equal(comm_local_run(w, fail_body, NULL, rcs), 0);
    assert_true(clock_now() - t0 < 10.0);
    assert_int_equal(rcs[0], MURAL_EFORMAT);
    assert_int_equal(rcs[1], MURAL_EPEER);
    assert_int_equal(rcs[2], MURAL_EPEER);
    comm_local_destroy(w);
}

static void test_alloc_failure(void **state)
{
    (void)state;
    comm_local_world *w;
    mem_fail_after(0);
    int rc = comm_local_create(2, 1.0, &w);
    mem_fail_after(-1);
    assert_int_equal(rc, MURAL_ENOMEM);
    assert_int_equal(comm_local_create(2, 1.0, &w), 0);
    int v = 1;
    mem_fail_after(0);
    rc = comm_send(comm_local_get(w, 0), 1, 1, &v, sizeof v);
    mem_fail_after(-1);
    assert_int_equal(rc, MURAL_ENOMEM);
    assert_int_equal(comm_bytes_sent(comm_local_get(w, 0)), 0);
    /* undelivered messages are freed by destroy (ASan checks the leak) */
    assert_int_equal(comm_send(comm_local_get(w, 0), 1, 1, &v, sizeof v), 0);
    comm_local_destroy(w);
}

static const struct CMUnitTest tests[] = {
    cmocka_unit_test(test_ring_order),
    cmocka_unit_test(test_any_source),
    cmocka_unit_test(test_bad_args_and_sizes),
    cmocka_unit_test(test_timeout),
    cmocka_unit_test(test_dead_peer),
    cmocka_unit_test(test_failed_rank_wakes_peers),
    cmocka_unit_test(test_alloc_failure),
};
MURAL_TEST_MAIN("comm_local", tests)
