/* Unit tests for the pipelined compositing tree (render/compose/pipe.c, comp_pipe_*): six
 * frames through trees with 1..3 compositors, every frame against the per-pixel reference,
 * and the token flow control (a renderer gets exactly `depth` frames ahead). */
#include "render/compose/compose.h"

#include "core/clock.h"
#include "core/err.h"
#include "core/image.h"
#include "net/comm.h"
#include "net/comm_local.h"

#include <string.h>

#include "tests/test_main.h"
#include "tests/compose_fixture.h"

/* ---- the pipelined tree ---- */

#define FRAMES 6

typedef struct pjob {
    comp_params p;
    int         depth, frames;
    image       pieces[FRAMES][MAXP];
    image       out[FRAMES];
    mural_error err[MAXP];
    int         submitted[MAXP];
    const int  *forder[FRAMES];   /* per frame order for comp_pipe_compose (NULL: creation's) */
    int         ford[FRAMES][MAXP];
} pjob;

static pjob *pcur;

static int pipe_body(comm *c, void *arg)
{
    (void)arg;
    pjob *j = pcur;
    int r = comm_rank(c);
    comp_pipe *pp;
    int rc = comp_pipe_create(c, &j->p, j->depth, &pp, &j->err[r]);
    if (rc) return rc;
    unsigned roles = comp_pipe_roles(pp);
    for (int f = 0; f < j->frames && !rc; f++) {
        if (roles & COMP_ROLE_RENDER) {
            rc = comp_pipe_submit(pp, f, &j->pieces[f][r], &j->err[r]);
            if (!rc) j->submitted[r]++;
        }
        if (!rc && (roles & COMP_ROLE_COMPOSE)) rc = comp_pipe_compose(pp, f, j->forder[f], &j->err[r]);
        if (!rc && (roles & COMP_ROLE_ROOT)) rc = comp_pipe_collect(pp, f, &j->out[f], &j->err[r]);
    }
    comp_pipe_destroy(pp);
    return rc;
}

static void test_pipeline(void **state)
{
    (void)state;
    static pjob j;
    /* P, compositors, K, root, depth */
    const int cfg[][5] = { { 2, 1, 0, 1, 1 }, { 3, 1, 0, 2, 2 }, { 3, 1, 0, 0, 1 },
                           { 6, 2, 0, 5, 2 }, { 8, 3, 2, 0, 3 }, { 8, 3, 2, 7, 1 } };
    for (size_t ci = 0; ci < sizeof cfg / sizeof cfg[0]; ci++)
        for (int op = COMP_DEPTH; op <= COMP_OVER; op++) {
            int P = cfg[ci][0], R = P - cfg[ci][1];
            memset(&j, 0, sizeof j);
            int order[MAXP];
            /* (3i + 1) mod R: a shuffled order when 3 does not divide R, else rank order */
            for (int i = 0; i < R; i++) order[i] = (i * 3 + 1) % R;
            int ok = 1, seen[MAXP] = { 0 };
            for (int i = 0; i < R; i++) ok &= !seen[order[i]]++;
            j.p = (comp_params){ op, W, H, cfg[ci][3], ok ? order : NULL, 10, cfg[ci][1],
                                 cfg[ci][2], (int)(ci % 2), 0, 0 };
            j.depth = cfg[ci][4];
            j.frames = FRAMES;
            rng = (unsigned)(ci * 17 + op);
            for (int f = 0; f < FRAMES; f++)
                for (int r = 0; r < P; r++) make_piece(&j.pieces[f][r], op, r);
            comm_local_world *w;
            assert_int_equal(comm_local_create(P, 10.0, &w), 0);
            pcur = &j;
            int rcs[MAXP];
            assert_int_equal(comm_local_run(w, pipe_body, NULL, rcs), 0);
            comm_local_destroy(w);
            for (int r = 0; r < P; r++) {
                if (rcs[r]) print_message("pipe cfg %zu rank %d: %s\n", ci, r, err_text(&j.err[r], rcs[r]));
                assert_int_equal(rcs[r], 0);
            }
            for (int f = 0; f < FRAMES; f++) {
                image want;
                expected(op, j.pieces[f], R, j.p.order, &want);
                assert_true(max_diff(&j.out[f], &want, op) <= (op == COMP_DEPTH ? 0 : 1e-6));
                image_fini(&want);
                image_fini(&j.out[f]);
                for (int r = 0; r < P; r++) image_fini(&j.pieces[f][r]);
            }
        }
}

/* A visibility order of ranks a..b-1 that keeps every subtree of the balanced tree
 * contiguous (floor(k/2) ranks on the low side, as the kd tree of render/partition): at
 * each split a coin says which side comes first, like an eye on one side of a cut. */
static int gen_order(int a, int b, int *out, int k)
{
    if (b - a == 1) {
        out[k] = a;
        return k + 1;
    }
    int mid = a + (b - a) / 2;
    if (next_rand() & 1) {
        k = gen_order(mid, b, out, k);
        return gen_order(a, mid, out, k);
    }
    k = gen_order(a, mid, out, k);
    return gen_order(mid, b, out, k);
}

/* Orders that change every frame (a camera orbiting a kd-partitioned volume): the tree
 * built over rank order, each frame composited in its own order, against the serial
 * reference in that order; every frame must differ from at least one other (the test is
 * not vacuous).  Both operators (depth ties follow the order-free rule of core/image.h). */
static void test_pipeline_frame_orders(void **state)
{
    (void)state;
    static pjob j;
    /* P, compositors, K, depth */
    const int cfg[][4] = { { 3, 1, 0, 1 }, { 4, 1, 0, 3 }, { 5, 2, 0, 2 }, { 6, 1, 0, 1 },
                           { 7, 2, 0, 3 }, { 8, 3, 2, 2 }, { 8, 1, 0, 3 } };
    for (size_t ci = 0; ci < sizeof cfg / sizeof cfg[0]; ci++)
        for (int op = COMP_DEPTH; op <= COMP_OVER; op++) {
            int P = cfg[ci][0], C = cfg[ci][1], R = P - C;
            memset(&j, 0, sizeof j);
            j.p = (comp_params){ op, W, H, 0, NULL, 20, C, cfg[ci][2], 0, 0, 0 };
            j.p.root = comp_pipe_top_rank(&j.p, P);
            assert_true(j.p.root >= R && j.p.root < P);
            j.depth = cfg[ci][3];
            j.frames = FRAMES;
            rng = (unsigned)(ci * 31 + op + 5);
            int changed = 0;
            for (int f = 0; f < FRAMES; f++) {
                assert_int_equal(gen_order(0, R, j.ford[f], 0), R);
                j.forder[f] = j.ford[f];
                if (f > 0 && memcmp(j.ford[f], j.ford[0], (size_t)R * sizeof(int)) != 0) changed = 1;
                for (int r = 0; r < P; r++) make_piece(&j.pieces[f][r], op, r);
            }
            assert_true(changed);
            comm_local_world *w;
            assert_int_equal(comm_local_create(P, 10.0, &w), 0);
            pcur = &j;
            int rcs[MAXP];
            assert_int_equal(comm_local_run(w, pipe_body, NULL, rcs), 0);
            comm_local_destroy(w);
            for (int r = 0; r < P; r++) {
                if (rcs[r]) print_message("orders cfg %zu rank %d: %s\n", ci, r, err_text(&j.err[r], rcs[r]));
                assert_int_equal(rcs[r], 0);
            }
            for (int f = 0; f < FRAMES; f++) {
                image want;
                expected(op, j.pieces[f], R, j.ford[f], &want);
                double d = max_diff(&j.out[f], &want, op);
                if (d > (op == COMP_DEPTH ? 0 : 1e-6))
                    fail_msg("orders cfg %zu op %d frame %d: max diff %g", ci, op, f, d);
                image_fini(&want);
                image_fini(&j.out[f]);
                for (int r = 0; r < P; r++) image_fini(&j.pieces[f][r]);
            }
        }
}

/* A frame order that splits a subtree, or is no permutation, is refused (MURAL_EINVAL) on
 * the compositor; the root then gives up instead of hanging. */
static int bad_order_body(comm *c, void *arg)
{
    (void)arg;
    pjob *j = pcur;
    int r = comm_rank(c);
    comp_pipe *pp;
    int rc = comp_pipe_create(c, &j->p, 1, &pp, &j->err[r]);
    if (rc) return rc;
    unsigned roles = comp_pipe_roles(pp);
    if (roles & COMP_ROLE_RENDER) rc = comp_pipe_submit(pp, 0, &j->pieces[0][r], &j->err[r]);
    if (!rc && (roles & COMP_ROLE_COMPOSE)) rc = comp_pipe_compose(pp, 0, j->forder[0], &j->err[r]);
    if (!rc && (roles & COMP_ROLE_ROOT)) rc = comp_pipe_collect(pp, 0, &j->out[0], &j->err[r]);
    comp_pipe_destroy(pp);
    return rc;
}

static void test_pipeline_bad_frame_order(void **state)
{
    (void)state;
    static pjob j;
    /* R = 4: the tree is ((0 1) (2 3)); 0 2 1 3 splits both halves; 0 1 1 3 repeats */
    const int bad[2][4] = { { 0, 2, 1, 3 }, { 0, 1, 1, 3 } };
    for (int b = 0; b < 2; b++) {
        memset(&j, 0, sizeof j);
        j.p = (comp_params){ COMP_OVER, W, H, 4, NULL, 0, 1, 0, 0, 0, 0 };
        memcpy(j.ford[0], bad[b], sizeof bad[b]);
        j.forder[0] = j.ford[0];
        rng = 3;
        for (int r = 0; r < 5; r++) make_piece(&j.pieces[0][r], COMP_OVER, r);
        comm_local_world *w;
        assert_int_equal(comm_local_create(5, 2.0, &w), 0);
        pcur = &j;
        int rcs[5];
        double t0 = clock_now();
        assert_int_equal(comm_local_run(w, bad_order_body, NULL, rcs), 0);
        assert_true(clock_now() - t0 < 5.0);
        comm_local_destroy(w);
        assert_int_equal(rcs[4], MURAL_EINVAL);
        assert_non_null(strstr(j.err[4].msg, b == 0 ? "splits" : "permutation"));
        assert_int_equal(j.out[0].width, 0);
        for (int r = 0; r < 5; r++) image_fini(&j.pieces[0][r]);
    }
}

/* Flow control: with nobody compositing, a renderer gets exactly `depth` frames out, then
 * waits for a token (here until the 0.2 s timeout). */
static int stall_body(comm *c, void *arg)
{
    (void)arg;
    pjob *j = pcur;
    int r = comm_rank(c);
    comp_pipe *pp;
    int rc = comp_pipe_create(c, &j->p, j->depth, &pp, &j->err[r]);
    if (rc) return rc;
    int render = (comp_pipe_roles(pp) & COMP_ROLE_RENDER) != 0;
    for (int f = 0; render && f < 5 && !rc; f++) {
        rc = comp_pipe_submit(pp, f, &j->pieces[0][r], &j->err[r]);
        if (!rc) j->submitted[r]++;
    }
    comp_pipe_destroy(pp);
    if (!render) return 0;                 /* the idle compositor */
    return rc == MURAL_ETIMEDOUT ? 0 : (rc ? rc : -100);
}

static void test_pipeline_flow_control(void **state)
{
    (void)state;
    static pjob j;
    for (int depth = 1; depth <= 3; depth++) {
        memset(&j, 0, sizeof j);
        j.p = (comp_params){ COMP_DEPTH, W, H, 2, NULL, 0, 1, 0, 0, 0, 0 };
        j.depth = depth;
        rng = 99;
        for (int r = 0; r < 3; r++) make_piece(&j.pieces[0][r], COMP_DEPTH, r);
        comm_local_world *w;
        assert_int_equal(comm_local_create(3, 0.2, &w), 0);
        pcur = &j;
        int rcs[3];
        assert_int_equal(comm_local_run(w, stall_body, NULL, rcs), 0);
        comm_local_destroy(w);
        for (int r = 0; r < 3; r++) assert_int_equal(rcs[r], 0);
        assert_int_equal(j.submitted[0], depth);
        assert_int_equal(j.submitted[1], depth);
        for (int r = 0; r < 3; r++) image_fini(&j.pieces[0][r]);
    }
    /* bad parameters: no compositors, frames out of order */
    comm_local_world *w;
    assert_int_equal(comm_local_create(2, 1.0, &w), 0);
    comp_pipe *pp;
    comp_params p = { COMP_DEPTH, W, H, 0, NULL, 0, 0, 0, 0, 0, 0 };
    assert_int_equal(comp_pipe_create(comm_local_get(w, 0), &p, 1, &pp, NULL), MURAL_EINVAL);
    p.compositors = 1;
    assert_int_equal(comp_pipe_create(comm_local_get(w, 0), &p, 0, &pp, NULL), MURAL_EINVAL);
    assert_int_equal(comp_pipe_create(comm_local_get(w, 0), &p, 1, &pp, NULL), 0);
    image none = { 0 }, o;
    assert_int_equal(comp_pipe_submit(pp, 1, &none, NULL), MURAL_EINVAL);   /* frame 0 first */
    assert_int_equal(comp_pipe_compose(pp, 0, NULL, NULL), MURAL_EINVAL);        /* not its role */
    assert_int_equal(comp_pipe_submit(pp, 0, &none, NULL), 0);              /* R = 1: kept at the root */
    assert_int_equal(comp_pipe_submit(pp, 1, &none, NULL), MURAL_EINVAL);   /* collect 0 first */
    assert_int_equal(comp_pipe_collect(pp, 0, &o, NULL), 0);
    assert_int_equal(o.width, W);
    image_fini(&o);
    comp_pipe_destroy(pp);
    comm_local_destroy(w);
}

/* A rank that dies, at the start or after two frames: nobody hangs, the root does not
 * deliver the frames that cannot be complete. */
static comm_local_world *dworld;
static int dying, die_after;

static int dying_body(comm *c, void *arg)
{
    if (comm_rank(c) == dying && die_after == 0) {
        comm_local_kill(dworld, dying);
        return 0;
    }
    if (comm_rank(c) != dying) return pipe_body(c, arg);
    /* run two frames, then die */
    pjob *j = pcur;
    comp_pipe *pp;
    int rc = comp_pipe_create(c, &j->p, j->depth, &pp, NULL);
    unsigned roles = rc ? 0 : comp_pipe_roles(pp);
    for (int f = 0; !rc && f < die_after; f++) {
        if (roles & COMP_ROLE_RENDER)
            rc = comp_pipe_submit(pp, f, &j->pieces[f][comm_rank(c)], NULL);
        if (!rc && (roles & COMP_ROLE_COMPOSE)) rc = comp_pipe_compose(pp, f, NULL, NULL);
        if (!rc && (roles & COMP_ROLE_ROOT)) rc = comp_pipe_collect(pp, f, &j->out[f], NULL);
    }
    comp_pipe_destroy(pp);
    comm_local_kill(dworld, dying);
    return 0;
}

static void test_pipeline_dead_rank(void **state)
{
    (void)state;
    static pjob j;
    const int P = 5, root = 4;
    for (die_after = 0; die_after <= 2; die_after += 2)
        for (dying = 0; dying < P; dying++) {
            if (dying == root) continue;
            memset(&j, 0, sizeof j);
            j.p = (comp_params){ COMP_DEPTH, W, H, root, NULL, 0, 2, 0, 0, 0, 0 };
            j.depth = 1;
            j.frames = FRAMES;
            rng = (unsigned)(dying + 1);
            for (int f = 0; f < FRAMES; f++)
                for (int r = 0; r < P; r++) make_piece(&j.pieces[f][r], COMP_DEPTH, r);
            assert_int_equal(comm_local_create(P, 10.0, &dworld), 0);
            pcur = &j;
            int rcs[MAXP];
            double t0 = clock_now();
            assert_int_equal(comm_local_run(dworld, dying_body, NULL, rcs), 0);
            assert_true(clock_now() - t0 < 8.0);
            comm_local_destroy(dworld);
            assert_int_not_equal(rcs[root], 0);
            /* frames after the death never reach the root */
            for (int f = die_after; f < FRAMES; f++) assert_int_equal(j.out[f].width, 0);
            for (int f = 0; f < FRAMES; f++) {
                image_fini(&j.out[f]);
                for (int r = 0; r < P; r++) image_fini(&j.pieces[f][r]);
            }
        }
}

static const struct CMUnitTest tests[] = {
    cmocka_unit_test(test_pipeline),
    cmocka_unit_test(test_pipeline_frame_orders),
    cmocka_unit_test(test_pipeline_bad_frame_order),
    cmocka_unit_test(test_pipeline_flow_control),
    cmocka_unit_test(test_pipeline_dead_rank),
};
MURAL_TEST_MAIN("compose_pipe", tests)
