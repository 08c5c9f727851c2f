/* Unit tests for render/compose/: every strategy, over the in-process communicator, for
 * P = 1, 2, 3, 4, 5, 8, both operators, rank and shuffled visibility orders, two root ranks
 * and both wire codecs, against the per-pixel reference of tests/compose_fixture.h; bytes
 * sent against the formulas; zlib-compressed pieces (same frame, fewer bytes); malformed
 * pieces, plain and compressed, dead ranks, tiny frames, allocation failures.  The
 * pipelined tree has its own driver, test_compose_pipe.c. */
#include "render/compose/compose.h"

#include "core/clock.h"
#include "core/err.h"
#include "core/image.h"
#include "core/mem.h"
#include "net/comm.h"
#include "net/comm_local.h"

#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "tests/test_main.h"
#include "tests/compose_fixture.h"

/* ---- running a strategy on P threads ---- */

typedef struct fault { int nth_send, delta; } fault;   /* delta: bytes cut (<0) or added */

typedef struct job {
    const comp_strategy *s;
    comp_params          p;
    image               *pieces;
    image                out[MAXP];
    comp_stats           st[MAXP];
    mural_error          err[MAXP];
    fault                faults[MAXP];
    int                  die;              /* rank that dies at once, or -1 */
    comm_local_world    *w;
} job;

/* A communicator that forwards to another but damages one chosen message. */
typedef struct fcomm { comm base; comm *inner; fault f; int sent; } fcomm;

static int f_send(comm *c, int dest, int tag, const void *buf, size_t len)
{
    fcomm *fc = (fcomm *)c;
    if (++fc->sent == fc->f.nth_send) {
        size_t n = fc->f.delta < 0 ? (len > (size_t)-fc->f.delta ? len - (size_t)-fc->f.delta : 0)
                                   : len + (size_t)fc->f.delta;
        unsigned char *b = calloc(1, n + 1);
        memcpy(b, buf, n < len ? n : len);
        int rc = comm_send(fc->inner, dest, tag, b, n);
        free(b);
        return rc;
    }
    return comm_send(fc->inner, dest, tag, buf, len);
}

static int f_recv(comm *c, int src, int tag, double timeout, void **buf, size_t *len, int *from)
{
    (void)timeout;
    return comm_recv(((fcomm *)c)->inner, src, tag, buf, len, from);
}

static void f_destroy(comm *c) { (void)c; }
static const comm_ops fault_ops = { "fault", f_send, f_recv, f_destroy, NULL };

static job *cur;

static int body(comm *c, void *arg)
{
    (void)arg;
    job *j = cur;
    int r = comm_rank(c);
    if (r == j->die) {
        comm_local_kill(j->w, r);
        return 0;
    }
    fcomm fc = { { &fault_ops, r, comm_size(c), 10.0, 0, 0, 0, 0 }, c, j->faults[r], 0 };
    comm *use = j->faults[r].nth_send ? &fc.base : c;
    return comp_run(j->s, use, &j->p, &j->pieces[r], &j->out[r], &j->st[r], &j->err[r]);
}

static void run_job(job *j, int P, int *rcs)
{
    assert_int_equal(comm_local_create(P, 10.0, &j->w), 0);
    cur = j;
    assert_int_equal(comm_local_run(j->w, body, NULL, rcs), 0);
    comm_local_destroy(j->w);
}

static void job_free(job *j, int P)
{
    for (int r = 0; r < P; r++) image_fini(&j->out[r]);
}

static void test_strategies_match_reference(void **state)
{
    (void)state;
    const int ps[] = { 1, 2, 3, 4, 5, 8 };
    static job j;
    image pieces[MAXP];
    for (int si = 0; si < comp_strategy_count(); si++) {
        const comp_strategy *s = comp_strategy_at(si);
        for (size_t pi = 0; pi < sizeof ps / sizeof *ps; pi++) {
            int P = ps[pi];
            for (int op = COMP_DEPTH; op <= COMP_OVER; op++)
                for (int variant = 0; variant < 8; variant++) {
                    rng = (unsigned)(1000 * si + 100 * P + 10 * op + variant);
                    int order[MAXP];
                    for (int i = 0; i < P; i++) order[i] = i;
                    if (variant & 1)
                        for (int i = P - 1; i > 0; i--) {
                            int k = (int)(next_rand() % (unsigned)(i + 1)), t = order[i];
                            order[i] = order[k];
                            order[k] = t;
                        }
                    for (int r = 0; r < P; r++) make_piece(&pieces[r], op, r);
                    memset(&j, 0, sizeof j);
                    j.s = s;
                    j.die = -1;
                    j.pieces = pieces;
                    j.p = (comp_params){ op, W, H, variant & 2 ? P - 1 : 0,
                                         variant & 1 ? order : NULL, 100, 0, 0,
                                         variant & 4 ? COMP_WIRE_RAW : COMP_WIRE_RLE, 0, 0 };
                    int rcs[MAXP];
                    run_job(&j, P, rcs);
                    for (int r = 0; r < P; r++) {
                        if (rcs[r]) print_message("%s P=%d op=%d v=%d rank %d: %s\n", s->name, P,
                                                  op, variant, r, err_text(&j.err[r], rcs[r]));
                        assert_int_equal(rcs[r], 0);
                        if (r != j.p.root) assert_int_equal(j.out[r].width, 0);
                    }
                    image want, ref;
                    expected(op, pieces, P, j.p.order, &want);
                    assert_int_equal(comp_reference(&j.p, pieces, P, &ref), 0);
                    const image *got = &j.out[j.p.root];
                    assert_int_equal(got->width, W);
                    assert_int_equal(got->height, H);
                    double tol = op == COMP_DEPTH ? 0.0 : 1e-6;
                    assert_true(max_diff(&ref, &want, op) <= tol);
                    double d = max_diff(got, &want, op);
                    if (d > tol) print_message("%s P=%d op=%d variant=%d: diff %g\n", s->name, P, op, variant, d);
                    assert_true(d <= tol);
                    image_fini(&want);
                    image_fini(&ref);
                    job_free(&j, P);
                    for (int r = 0; r < P; r++) image_fini(&pieces[r]);
                }
        }
    }
}

static void run_bytes(job *j, image *pieces, const char *name, int wire, int w, int h)
{
    memset(j, 0, sizeof *j);
    j->s = comp_strategy_find(name);
    assert_non_null(j->s);
    j->die = -1;
    j->pieces = pieces;
    j->p = (comp_params){ COMP_DEPTH, w, h, 0, NULL, 0, 0, 0, wire, 0, 0 };
    int rcs[4];
    run_job(j, 4, rcs);
    for (int r = 0; r < 4; r++) assert_int_equal(rcs[r], 0);
}

/* Bytes sent, from the formulas.  Binary swap of P = 4 full-frame opaque 32 x 16 images: a
 * non-root rank sends half, then a quarter of the frame, then its quarter to the root, 8
 * bytes a pixel, each message with a 28-byte piece header: 8 * 512 * (1/2 + 1/4 + 1/4) +
 * 3 * 28.  With RLE each message also carries the 32-byte stream header and one 8-byte run
 * pair (every pixel is active).  Direct send: each rank sends 3 bands of 4 rows (128
 * pixels) plus its own band to the root. */
static void test_bytes_sent(void **state)
{
    (void)state;
    static job j;
    image pieces[4];
    for (int r = 0; r < 4; r++) {
        assert_int_equal(image_init(&pieces[r], 32, 16, IMG_RGBA8 | IMG_DEPTH), 0);
        for (int i = 0; i < 512; i++) pieces[r].depth[i] = 0.5f;
    }
    run_bytes(&j, pieces, "bswap", COMP_WIRE_RAW, 32, 16);
    assert_int_equal(j.st[1].bytes_sent, 8 * 512 + 3 * 28);
    assert_int_equal(j.st[0].bytes_sent, 8 * 512 * 3 / 4 + 2 * 28);   /* root keeps its quarter */
    assert_int_equal(j.st[1].msgs_sent, 3);
    job_free(&j, 4);
    run_bytes(&j, pieces, "bswap", COMP_WIRE_RLE, 32, 16);
    assert_int_equal(j.st[1].bytes_sent, 8 * 512 + 3 * (28 + 32 + 8));
    job_free(&j, 4);
    run_bytes(&j, pieces, "direct", COMP_WIRE_RAW, 32, 16);
    assert_int_equal(j.st[2].bytes_sent, 4 * (8 * 128 + 28));
    job_free(&j, 4);
    for (int r = 0; r < 4; r++) image_fini(&pieces[r]);

    /* sparse images (1 pixel in 16 active): RLE sends far less than raw planes, same frame */
    for (int r = 0; r < 4; r++) {
        assert_int_equal(image_init(&pieces[r], 64, 64, IMG_RGBA8 | IMG_DEPTH), 0);
        for (int i = r; i < 4096; i += 16) {
            pieces[r].depth[i] = 0.25f;
            pieces[r].rgba8[4 * i] = (uint8_t)(10 + r);
        }
    }
    for (int si = 0; si < comp_strategy_count(); si++) {
        const char *name = comp_strategy_at(si)->name;
        uint64_t raw = 0, rle = 0;
        image a;
        run_bytes(&j, pieces, name, COMP_WIRE_RAW, 64, 64);
        for (int r = 0; r < 4; r++) raw += j.st[r].bytes_sent;
        a = j.out[0];
        memset(&j.out[0], 0, sizeof a);
        job_free(&j, 4);
        run_bytes(&j, pieces, name, COMP_WIRE_RLE, 64, 64);
        for (int r = 0; r < 4; r++) rle += j.st[r].bytes_sent;
        assert_memory_equal(a.rgba8, j.out[0].rgba8, 4 * 4096);
        assert_memory_equal(a.depth, j.out[0].depth, 4 * 4096);
        assert_true(rle * 2 < raw);
        image_fini(&a);
        job_free(&j, 4);
    }
    for (int r = 0; r < 4; r++) image_fini(&pieces[r]);
}

/* One damaged message anywhere makes the call fail cleanly: no output at the root, the
 * receiver reports ETRUNC or EPROTO, nobody hangs. */
static void test_bad_piece_rejected(void **state)
{
    (void)state;
    static job j;
    image pieces[MAXP];
    const int deltas[] = { -1, -23, -1000000, 4, 1 };
    for (int si = 0; si < comp_strategy_count(); si++) {
        const comp_strategy *s = comp_strategy_at(si);
        for (int P = 2; P <= 5; P++)
            for (int z = 0; z <= 6; z += 6)           /* plain, then zlib-compressed pieces */
            for (size_t di = 0; di < sizeof deltas / sizeof *deltas; di++) {
                rng = (unsigned)(7 * P + (int)di);
                for (int r = 0; r < P; r++) {
                    if (z) make_smooth(&pieces[r], COMP_OVER, r);
                    else make_piece(&pieces[r], COMP_OVER, 0);   /* never empty */
                }
                memset(&j, 0, sizeof j);
                j.s = s;
                j.die = -1;
                j.pieces = pieces;
                j.p = (comp_params){ COMP_OVER, W, H, 0, NULL, 0, 0, 0, di % 2, 0, z };
                j.faults[P - 1] = (fault){ 1, deltas[di] };  /* its first message */
                int rcs[MAXP];
                double t0 = clock_now();
                run_job(&j, P, rcs);
                assert_true(clock_now() - t0 < 8.0);
                int bad = 0;
                char sender[32];
                snprintf(sender, sizeof sender, "from rank %d", P - 1);
                for (int r = 0; r < P; r++) {
                    if (rcs[r] == MURAL_ETRUNC || rcs[r] == MURAL_EPROTO) {
                        bad++;
                        assert_non_null(strstr(j.err[r].msg, sender));   /* names the sender */
                    }
                    if (rcs[r]) assert_int_equal(j.out[r].width, 0);
                }
                if (bad != 1) print_message("%s P=%d zlib %d delta=%d: %d rejections\n", s->name, P, z, deltas[di], bad);
                assert_int_equal(bad, 1);
                assert_int_not_equal(rcs[0], 0);
                assert_int_equal(j.out[0].width, 0);
                job_free(&j, P);
                for (int r = 0; r < P; r++) image_fini(&pieces[r]);
            }
    }
}

/* comp_params.zlib: every strategy (the tree also with a compositing rank), both
 * operators, both codecs, gives at levels 1 and 6 the frame of the uncompressed run bit for
 * bit; compressible images send far fewer bytes, random ones never more (a piece goes
 * compressed only when that is smaller). */
static uint64_t run_total(job *j, int P)
{
    int rcs[MAXP];
    run_job(j, P, rcs);
    uint64_t bytes = 0;
    for (int r = 0; r < P; r++) {
        if (rcs[r]) print_message("%s rank %d: %s\n", j->s->name, r, err_text(&j->err[r], rcs[r]));
        assert_int_equal(rcs[r], 0);
        bytes += j->st[r].bytes_sent;
    }
    return bytes;
}

static void test_zlib_same_frame(void **state)
{
    (void)state;
    static job j;
    image pieces[MAXP];
    const int ps[] = { 1, 2, 3, 4, 5, 8 };
    for (int si = 0; si < comp_strategy_count(); si++)
        for (size_t pi = 0; pi < sizeof ps / sizeof *ps; pi++)
            for (int op = COMP_DEPTH; op <= COMP_OVER; op++)
                for (int v = 0; v < 4; v++) {         /* bit 0: compressible; bit 1: compositor */
                    const comp_strategy *s = comp_strategy_at(si);
                    int P = ps[pi], C = (v & 2) ? 1 : 0;
                    if (C && (!(s->caps & COMP_CAP_COMPOSITORS) || P < 3)) continue;
                    rng = (unsigned)(500 * si + 10 * P + op + 3 * v);
                    for (int r = 0; r < P; r++) {
                        if (v & 1) make_smooth(&pieces[r], op, r);
                        else make_piece(&pieces[r], op, r);
                    }
                    memset(&j, 0, sizeof j);
                    j.s = s;
                    j.die = -1;
                    j.pieces = pieces;
                    j.p = (comp_params){ op, W, H, P - 1, NULL, 60, C, 0,
                                         pi % 2 ? COMP_WIRE_RAW : COMP_WIRE_RLE, 0, 0 };
                    uint64_t plain = run_total(&j, P);
                    image base = j.out[P - 1];
                    memset(&j.out[P - 1], 0, sizeof base);
                    assert_int_equal(base.width, W);
                    job_free(&j, P);
                    for (int z = 1; z <= 6; z += 5) {
                        j.p.zlib = z;
                        uint64_t zb = run_total(&j, P);
                        const image *got = &j.out[P - 1];
                        size_t n = (size_t)W * H;
                        if (op == COMP_DEPTH) {
                            assert_memory_equal(got->rgba8, base.rgba8, 4 * n);
                            assert_memory_equal(got->depth, base.depth, 4 * n);
                        } else {
                            assert_memory_equal(got->rgbaf, base.rgbaf, 16 * n);
                        }
                        assert_true(zb <= plain);
                        if ((v & 1) && P > 1 && !(zb * 3 < plain))
                            fail_msg("%s P=%d op=%d zlib %d: %llu bytes against %llu plain",
                                     s->name, P, op, z, (unsigned long long)zb,
                                     (unsigned long long)plain);
                        job_free(&j, P);
                    }
                    image_fini(&base);
                    for (int r = 0; r < P; r++) image_fini(&pieces[r]);
                }
}

static void test_dead_rank(void **state)
{
    (void)state;
    static job j;
    image pieces[MAXP];
    for (int si = 0; si < comp_strategy_count(); si++)
        for (int P = 2; P <= 5; P++)
            for (int dead = 0; dead < P; dead++) {
                rng = (unsigned)(P * 31 + dead);
                for (int r = 0; r < P; r++) make_piece(&pieces[r], COMP_DEPTH, r);
                memset(&j, 0, sizeof j);
                j.s = comp_strategy_at(si);
                j.die = dead;
                j.pieces = pieces;
                j.p = (comp_params){ COMP_DEPTH, W, H, 0, NULL, 0, 0, 0, 0, 0, 0 };
                int rcs[MAXP];
                double t0 = clock_now();
                run_job(&j, P, rcs);
                assert_true(clock_now() - t0 < 8.0);
                /* the root either died or failed: never a frame */
                if (dead != 0) assert_int_equal(rcs[0], MURAL_EPEER);
                assert_int_equal(j.out[0].width, 0);
                job_free(&j, P);
                for (int r = 0; r < P; r++) image_fini(&pieces[r]);
            }
}

/* The tree with separate compositing ranks: the last C ranks render nothing (their input,
 * deliberately non-empty here, must be ignored) and run K operations each. */
static void test_tree_compositors(void **state)
{
    (void)state;
    static job j;
    image pieces[MAXP];
    const comp_strategy *s = comp_strategy_find("tree");
    assert_non_null(s);
    assert_true(s->caps & COMP_CAP_COMPOSITORS);
    const int ps[] = { 2, 3, 4, 5, 8 };
    for (size_t pi = 0; pi < sizeof ps / sizeof *ps; pi++)
        for (int C = 1; C <= 3 && C < ps[pi]; C++)
            for (int K = 0; K <= 7; K += 7)
                for (int op = COMP_DEPTH; op <= COMP_OVER; op++) {
                    int P = ps[pi], R = P - C;
                    rng = (unsigned)(P * 100 + C * 10 + K + op);
                    int order[MAXP];
                    for (int i = 0; i < R; i++) order[i] = R - 1 - i;
                    for (int r = 0; r < P; r++) make_piece(&pieces[r], op, r);
                    memset(&j, 0, sizeof j);
                    j.s = s;
                    j.die = -1;
                    j.pieces = pieces;
                    j.p = (comp_params){ op, W, H, P - 1, order, 40, C, K, K ? COMP_WIRE_RAW : COMP_WIRE_RLE, 0, 0 };
                    int rcs[MAXP];
                    run_job(&j, P, rcs);
                    for (int r = 0; r < P; r++) assert_int_equal(rcs[r], 0);
                    image want;
                    expected(op, pieces, R, order, &want);
                    assert_true(max_diff(&j.out[P - 1], &want, op) <= (op == COMP_DEPTH ? 0 : 1e-6));
                    /* with K = 7 one compositor does every operation: the others send nothing */
                    if (K == 7 && C > 1) assert_int_equal(j.st[R + 1].bytes_sent, 0);
                    image_fini(&want);
                    job_free(&j, P);
                    for (int r = 0; r < P; r++) image_fini(&pieces[r]);
                }
    /* too few compositors for K: every rank refuses the same way, nobody hangs */
    for (int r = 0; r < 5; r++) make_piece(&pieces[r], COMP_DEPTH, r);
    memset(&j, 0, sizeof j);
    j.s = s;
    j.die = -1;
    j.pieces = pieces;
    j.p = (comp_params){ COMP_DEPTH, W, H, 0, NULL, 0, 1, 2, 0, 0, 0 };   /* R = 4: 3 ops > 1 x 2 */
    int rcs[MAXP];
    run_job(&j, 5, rcs);
    for (int r = 0; r < 5; r++) assert_int_equal(rcs[r], MURAL_EINVAL);
    job_free(&j, 5);
    for (int r = 0; r < 5; r++) image_fini(&pieces[r]);
}

/* Frames smaller than the rank count: some bands and swap regions are empty. */
static void test_tiny_frames(void **state)
{
    (void)state;
    static job j;
    image pieces[MAXP];
    const int sizes[][2] = { { 1, 1 }, { 3, 2 }, { 1, 7 } };
    for (int si = 0; si < comp_strategy_count(); si++)
        for (size_t zi = 0; zi < 3; zi++)
            for (int P = 5; P <= 8; P += 3) {
                int w = sizes[zi][0], h = sizes[zi][1];
                for (int r = 0; r < P; r++) {
                    assert_int_equal(image_init(&pieces[r], w, h, IMG_RGBA8 | IMG_DEPTH), 0);
                    for (int i = 0; i < w * h; i++) {
                        pieces[r].depth[i] = (float)((r * 7 + i * 3) % 5) / 5.0f;
                        pieces[r].rgba8[4 * i] = (uint8_t)(r + 1);
                    }
                }
                memset(&j, 0, sizeof j);
                j.s = comp_strategy_at(si);
                j.die = -1;
                j.pieces = pieces;
                j.p = (comp_params){ COMP_DEPTH, w, h, P - 1, NULL, 0, 0, 0, 0, 0, 0 };
                int rcs[MAXP];
                run_job(&j, P, rcs);
                for (int r = 0; r < P; r++) assert_int_equal(rcs[r], 0);
                /* per pixel: the lowest rank with the smallest depth */
                for (int i = 0; i < w * h; i++) {
                    int best = 0;
                    for (int r = 1; r < P; r++)
                        if (pieces[r].depth[i] < pieces[best].depth[i]) best = r;
                    assert_true(j.out[P - 1].depth[i] == pieces[best].depth[i]);
                    assert_int_equal(j.out[P - 1].rgba8[4 * i], best + 1);
                }
                job_free(&j, P);
                for (int r = 0; r < P; r++) image_fini(&pieces[r]);
            }
}

/* Allocation failures anywhere (strategy, codec, communicator): every rank returns, no
 * crash, no hang, and a root that reports success has the right frame. */
static void test_out_of_memory(void **state)
{
    (void)state;
    static job j;
    image pieces[MAXP];
    const int P = 3;
    for (int si = 0; si < comp_strategy_count(); si++)
        for (int op = COMP_DEPTH; op <= COMP_OVER; op++) {
            rng = (unsigned)(si * 10 + op);
            for (int r = 0; r < P; r++) make_piece(&pieces[r], op, 0);
            image want;
            expected(op, pieces, P, NULL, &want);
            int failures = 0;
            for (long k = 0; k < 60; k++) {
                memset(&j, 0, sizeof j);
                j.s = comp_strategy_at(si);
                j.die = -1;
                j.pieces = pieces;
                j.p = (comp_params){ op, W, H, 0, NULL, 0, 0, 0, (int)(k % 2), 0, 0 };
                assert_int_equal(comm_local_create(P, 5.0, &j.w), 0);
                cur = &j;
                int rcs[MAXP];
                mem_fail_after(k);
                int rc = comm_local_run(j.w, body, NULL, rcs);
                mem_fail_after(-1);
                comm_local_destroy(j.w);
                if (rc == 0) {
                    if (rcs[0] == 0) {
                        assert_true(max_diff(&j.out[0], &want, op) <= (op == COMP_DEPTH ? 0 : 1e-6));
                    } else {
                        failures++;
                        assert_int_equal(j.out[0].width, 0);
                    }
                }
                job_free(&j, P);
            }
            assert_true(failures > 0);
            image_fini(&want);
            for (int r = 0; r < P; r++) image_fini(&pieces[r]);
        }
}

static void test_bad_arguments(void **state)
{
    (void)state;
    comm_local_world *w;
    assert_int_equal(comm_local_create(1, 1.0, &w), 0);
    comm *c = comm_local_get(w, 0);
    const comp_strategy *s = comp_strategy_find("direct");
    assert_null(comp_strategy_find("nope"));
    assert_null(comp_strategy_get(99));
    assert_ptr_equal(comp_strategy_get(COMP_BSWAP), comp_strategy_find("bswap"));
    image in, out;
    mural_error e = { 0 };
    assert_int_equal(image_init(&in, 10, 10, IMG_RGBA8 | IMG_DEPTH), 0);
    in.x = 30;                                           /* sticks out of a 37-wide frame */
    comp_params p = { COMP_DEPTH, W, H, 0, NULL, 0, 0, 0, 0, 0, 0 };
    assert_int_equal(comp_run(s, c, &p, &in, &out, NULL, &e), MURAL_EINVAL);
    assert_int_equal(out.width, 0);
    in.x = 0;
    p.op = COMP_OVER;                                    /* no RGBAF plane */
    assert_int_equal(comp_run(s, c, &p, &in, &out, NULL, &e), MURAL_EINVAL);
    p.op = 7;
    assert_int_equal(comp_run(s, c, &p, &in, &out, NULL, &e), MURAL_EINVAL);
    p.op = COMP_DEPTH;
    int order[1] = { 1 };
    p.order = order;
    assert_int_equal(comp_run(s, c, &p, &in, &out, NULL, &e), MURAL_EINVAL);
    p.order = NULL;
    p.root = 1;
    assert_int_equal(comp_run(s, c, &p, &in, &out, NULL, &e), MURAL_EINVAL);
    p.root = 0;
    p.tag = COMM_TAG_MAX;
    assert_int_equal(comp_run(s, c, &p, &in, &out, NULL, &e), MURAL_EINVAL);
    p.tag = 0;
    assert_int_equal(comp_run(s, c, &p, &in, &out, NULL, &e), 0);
    assert_int_equal(out.width, W);
    image_fini(&out);
    image_fini(&in);
    comm_local_destroy(w);
}

static const struct CMUnitTest tests[] = {
    cmocka_unit_test(test_strategies_match_reference),
    cmocka_unit_test(test_bytes_sent),
    cmocka_unit_test(test_bad_piece_rejected),
    cmocka_unit_test(test_zlib_same_frame),
    cmocka_unit_test(test_dead_rank),
    cmocka_unit_test(test_tree_compositors),
    cmocka_unit_test(test_tiny_frames),
    cmocka_unit_test(test_out_of_memory),
    cmocka_unit_test(test_bad_arguments),
};
MURAL_TEST_MAIN("compose", tests)
