/* Unit tests for net/comm_sub.h over net/comm_local: rank and tag translation, isolation
 * from the parent's other traffic, any-source receives among members only, deaths of
 * members and non-members, byte counts, bad arguments, and a compositing strategy run over
 * a sub communicator of parent ranks that do not start at 0. */
#include "net/comm_local.h"
#include "net/comm_sub.h"
#include "render/compose/compose.h"

#include "core/clock.h"
#include "core/err.h"
#include "core/mem.h"

#include <string.h>

#include "tests/test_main.h"

#define NR 6
static const int members[4] = { 5, 2, 4, 3 };   /* sub rank i = parent rank members[i] */

static int sub_rank_of(int parent_rank)
{
    for (int i = 0; i < 4; i++)
        if (members[i] == parent_rank) return i;
    return -1;
}

/* Parent ranks 0 and 1 send parent-tag traffic with the very tags the sub comm uses
 * (before the offset) to every member; members exchange a ring in the sub comm and a
 * gather at sub rank 0 with COMM_ANY; then they read the parent traffic, which must be
 * intact and in order. */
static int iso_body(comm *c, void *arg)
{
    (void)arg;
    int me = comm_rank(c);
    if (me < 2) {
        for (int r = 2; r < NR; r++)
            for (int t = 0; t < 3; t++) {
                int v = me * 100 + r * 10 + t;
                if (comm_send(c, r, t, &v, sizeof v)) return 1;
            }
        return 0;
    }
    comm *s;
    if (comm_sub_create(c, members, 4, 100, &s)) return 2;
    int sr = comm_rank(s), n = comm_size(s);
    if (sr != sub_rank_of(me) || n != 4 || comm_sub_parent_rank(s, sr) != me) return 3;
    int next = (sr + 1) % n, prev = (sr + n - 1) % n;
    for (int t = 0; t < 3; t++) {
        int v = sr * 1000 + t;
        if (comm_send(s, next, t, &v, sizeof v)) return 4;
    }
    for (int t = 0; t < 3; t++) {
        int v = -1, from = -1;
        if (comm_recv_exact(s, prev, t, &v, sizeof v, &from)) return 5;
        if (from != prev || v != prev * 1000 + t) return 6;
    }
    if (sr != 0) {
        int v = sr;
        if (comm_send(s, 0, 1, &v, sizeof v)) return 7;
    } else {
        int seen = 0;
        for (int k = 1; k < n; k++) {
            int v = -1, from = -1;
            if (comm_recv_exact(s, COMM_ANY, 1, &v, sizeof v, &from)) return 8;
            if (from < 1 || from >= n || v != from || (seen & (1 << from))) return 9;
            seen |= 1 << from;
        }
    }
    /* the parent traffic is untouched */
    for (int src = 0; src < 2; src++)
        for (int t = 0; t < 3; t++) {
            int v = -1;
            if (comm_recv_exact(c, src, t, &v, sizeof v, NULL)) return 10;
            if (v != src * 100 + me * 10 + t) return 11;
        }
    uint64_t sent = comm_bytes_sent(s);
    uint64_t want = 3 * sizeof(int) + (sr ? sizeof(int) : 0);
    if (sent != want || comm_bytes_sent(c) != want) return 12;
    comm_destroy(s);
    return 0;
}

static void test_isolation(void **state)
{
    (void)state;
    comm_local_world *w;
    assert_int_equal(comm_local_create(NR, 5.0, &w), 0);
    int rcs[NR];
    assert_int_equal(comm_local_run(w, iso_body, NULL, rcs), 0);
    for (int r = 0; r < NR; r++) assert_int_equal(rcs[r], 0);
    comm_local_destroy(w);
}

/* Rank 0 (a non-member) dies at once; parent rank 4 (sub rank 2) dies after one message.
 * Sub rank 0's any-source receives get the message, then exactly one MURAL_EPEER naming sub
 * rank 2, and never hear of rank 0; a receive naming sub rank 2 fails with MURAL_EPEER. */
static int death_body(comm *c, void *arg)
{
    comm_local_world *w = arg;
    int me = comm_rank(c);
    if (me == 0) return 1;                       /* marked dead by comm_local_run */
    if (me == 1) return 0;
    comm *s;
    if (comm_sub_create(c, members, 4, 7, &s)) return 2;
    int sr = comm_rank(s), rc = 0;
    /* wait until the non-member is gone, with a deadline: a regression fails, not hangs */
    double t0 = clock_now();
    while (!comm_local_is_dead(w, 0))
        if (clock_now() - t0 > 10.0) {
            comm_destroy(s);
            return 10;
        }
    if (sr == 2) {
        int v = 42;
        rc = comm_send(s, 0, 0, &v, sizeof v) ? 3 : 0;
        comm_destroy(s);
        return rc ? rc : 99;                     /* dies */
    }
    if (sr == 0) {
        int v = 0, from = -1;
        comm_set_timeout(s, 2.0);
        if (comm_recv_exact(s, COMM_ANY, 0, &v, sizeof v, &from) || v != 42 || from != 2) rc = 4;
        void *buf;
        size_t len;
        from = -1;
        if (!rc && (comm_recv(s, COMM_ANY, 0, &buf, &len, &from) != MURAL_EPEER || from != 2)) rc = 5;
        if (!rc && comm_recv(s, COMM_ANY, 0, &buf, &len, &from) != MURAL_ETIMEDOUT) rc = 6;
        if (!rc && comm_recv(s, 2, 0, &buf, &len, &from) != MURAL_EPEER) rc = 7;
        if (!rc && comm_peer_alive(s, 2)) rc = 8;
        if (!rc && !comm_peer_alive(s, 1)) rc = 9;
    }
    comm_destroy(s);
    return rc;
}

static void test_deaths(void **state)
{
    (void)state;
    comm_local_world *w;
    assert_int_equal(comm_local_create(NR, 5.0, &w), 0);
    void *args[NR];
    for (int i = 0; i < NR; i++) args[i] = w;
    int rcs[NR];
    assert_int_equal(comm_local_run(w, death_body, args, rcs), 0);
    assert_int_equal(rcs[members[0]], 0);
    assert_int_equal(rcs[members[2]], 99);
    comm_local_destroy(w);
}

static void test_bad_args(void **state)
{
    (void)state;
    comm_local_world *w;
    assert_int_equal(comm_local_create(4, 1.0, &w), 0);
    comm *c = comm_local_get(w, 2), *s = NULL;
    int ok[2] = { 3, 2 }, dup[2] = { 2, 2 }, out[2] = { 2, 4 }, other[2] = { 0, 1 };
    assert_int_equal(comm_sub_create(c, dup, 2, 0, &s), MURAL_EINVAL);
    assert_int_equal(comm_sub_create(c, out, 2, 0, &s), MURAL_EINVAL);
    assert_int_equal(comm_sub_create(c, other, 2, 0, &s), MURAL_EINVAL);   /* not a member */
    assert_int_equal(comm_sub_create(c, ok, 2, -1, &s), MURAL_EINVAL);
    assert_int_equal(comm_sub_create(c, ok, 0, 0, &s), MURAL_EINVAL);
    assert_null(s);
    assert_int_equal(comm_sub_create(c, ok, 2, COMM_TAG_MAX - 10, &s), 0);
    assert_int_equal(comm_rank(s), 1);
    int v = 1;
    assert_int_equal(comm_send(s, 0, 10, &v, sizeof v), 0);
    assert_int_equal(comm_send(s, 0, 11, &v, sizeof v), MURAL_EINVAL);    /* tag overflows */
    assert_int_equal(comm_send(s, 1, 0, &v, sizeof v), MURAL_EINVAL);     /* self */
    assert_int_equal(comm_send(s, 2, 0, &v, sizeof v), MURAL_EINVAL);     /* no such rank */
    void *buf;
    size_t len;
    /* parent rank 3 got it with the shifted tag */
    assert_int_equal(comm_recv(comm_local_get(w, 3), 2, COMM_TAG_MAX, &buf, &len, NULL), 0);
    assert_int_equal(len, sizeof v);
    mem_free(buf);
    assert_int_equal(comm_sub_parent_rank(s, 0), 3);
    assert_int_equal(comm_sub_parent_rank(s, 2), -1);
    assert_int_equal(comm_sub_parent_rank(c, 0), -1);
    comm_destroy(s);
    comm_local_destroy(w);
}

/* Direct send and binary swap over the members (parent ranks 5,2,4,3) composite depth
 * pieces to exactly comp_reference while rank 0 floods them with parent traffic. */
#define FW 24
#define FH 16
static void make_piece(int r, image *im)
{
    image_init(im, FW, FH, IMG_RGBA8 | IMG_DEPTH);
    for (int i = 0; i < FW * FH; i++) {
        int x = i % FW, y = i / FW;
        float d = (float)((x * 7 + y * 3 + r * 11) % 17) / 20.0f;
        if ((x + y + r) % 5 == 0) d = 1.0f;
        im->depth[i] = d;
        for (int k = 0; k < 3; k++) im->rgba8[4 * i + k] = (uint8_t)(r * 50 + k * 20 + x);
        im->rgba8[4 * i + 3] = d < 1.0f ? 255 : 0;
    }
}

typedef struct cargs { const comp_strategy *st; image out; } cargs;

static int comp_body(comm *c, void *arg)
{
    cargs *a = arg;
    int me = comm_rank(c);
    if (me < 2) {
        for (int r = 2; r < NR; r++) {
            int v = me;
            for (int t = 0; t < 20; t++) comm_send(c, r, t, &v, sizeof v);
        }
        return 0;
    }
    comm *s;
    if (comm_sub_create(c, members, 4, 64, &s)) return 1;
    image in;
    make_piece(comm_rank(s), &in);
    comp_params p;
    memset(&p, 0, sizeof p);
    p.op = COMP_DEPTH;
    p.width = FW;
    p.height = FH;
    p.root = 0;
    mural_error e = { 0, "" };
    int rc = comp_run(a->st, s, &p, &in, &a->out, NULL, &e);
    image_fini(&in);
    comm_destroy(s);
    return rc ? 2 : 0;
}

static void test_compose_over_sub(void **state)
{
    (void)state;
    image pieces[4], ref;
    for (int r = 0; r < 4; r++) make_piece(r, &pieces[r]);
    comp_params p;
    memset(&p, 0, sizeof p);
    p.op = COMP_DEPTH;
    p.width = FW;
    p.height = FH;
    assert_int_equal(comp_reference(&p, pieces, 4, &ref), 0);
    const char *names[] = { "direct", "bswap", "tree" };
    for (int k = 0; k < 3; k++) {
        comm_local_world *w;
        assert_int_equal(comm_local_create(NR, 5.0, &w), 0);
        cargs a[NR];
        void *args[NR];
        memset(a, 0, sizeof a);
        for (int i = 0; i < NR; i++) {
            a[i].st = comp_strategy_find(names[k]);
            args[i] = &a[i];
        }
        int rcs[NR];
        assert_int_equal(comm_local_run(w, comp_body, args, rcs), 0);
        for (int r = 0; r < NR; r++) assert_int_equal(rcs[r], 0);
        image *out = &a[members[0]].out;
        assert_int_equal(out->width, FW);
        assert_memory_equal(out->rgba8, ref.rgba8, FW * FH * 4);
        for (int r = 0; r < NR; r++) image_fini(&a[r].out);
        comm_local_destroy(w);
    }
    image_fini(&ref);
    for (int r = 0; r < 4; r++) image_fini(&pieces[r]);
}

int main(int argc, char **argv)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_isolation),
        cmocka_unit_test(test_deaths),
        cmocka_unit_test(test_bad_args),
        cmocka_unit_test(test_compose_over_sub),
    };
    if (argc > 1) cmocka_set_test_filter(argv[1]);
    return cmocka_run_group_tests_name("comm_sub", tests, NULL, NULL);
}
