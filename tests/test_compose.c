/* Unit tests for render/compose/: every strategy, over the in-process communicator, for
 * P = 1, 2, 3, 4, 5, 8, both operators, rank and shuffled visibility orders and two root
 * ranks, against a per-pixel reference written here; bytes sent against the formula of
 * binary swap; malformed pieces and dead ranks. */
#include "render/compose/compose.h"

#include "core/clock.h"
#include "core/err.h"
#include "core/image.h"
#include "core/mem.h"
#include "net/comm.h"
#include "net/comm_local.h"

#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "tests/test_main.h"

#define W 37
#define H 29
#define MAXP 8

static unsigned rng = 1;
static unsigned next_rand(void)
{
    rng = rng * 1103515245u + 12345u;
    return (rng >> 8) & 0xffffff;
}

/* A sub-image on a random rectangle (sometimes none, sometimes the whole frame), with
 * random pixels of which about a quarter are clear.  Depths take only 6 values so equal
 * depths from different ranks are common and the tie rule is exercised. */
static void make_piece(image *im, int op, int r)
{
    memset(im, 0, sizeof *im);
    unsigned k = next_rand() % 10;
    if (k == 0 && r != 0) return;                       /* empty */
    int x0 = (int)(next_rand() % W), y0 = (int)(next_rand() % H);
    int x1 = x0 + 1 + (int)(next_rand() % (W - x0)), y1 = y0 + 1 + (int)(next_rand() % (H - y0));
    if (k == 1) { x0 = y0 = 0; x1 = W; y1 = H; }
    unsigned planes = op == COMP_DEPTH ? IMG_RGBA8 | IMG_DEPTH : IMG_RGBAF;
    assert_int_equal(image_init(im, x1 - x0, y1 - y0, planes), 0);
    im->x = x0;
    im->y = y0;
    size_t n = (size_t)im->width * im->height;
    for (size_t i = 0; i < n; i++) {
        if (next_rand() % 4 == 0) continue;             /* stays clear */
        if (op == COMP_DEPTH) {
            im->depth[i] = (float)(next_rand() % 6) / 6.0f;
            for (int c = 0; c < 4; c++) im->rgba8[4 * i + c] = (uint8_t)next_rand();
        } else {
            float a = (float)(next_rand() % 1000) / 999.0f;
            for (int c = 0; c < 3; c++) im->rgbaf[4 * i + c] = a * (float)(next_rand() % 1000) / 999.0f;
            im->rgbaf[4 * i + 3] = a;
        }
    }
}

/* The per-pixel definition of the result: depth, the first piece in order with the
 * smallest depth below 1; over, front-to-back accumulation. */
static void expected(int op, const image *pieces, int P, const int *order, image *out)
{
    unsigned planes = op == COMP_DEPTH ? IMG_RGBA8 | IMG_DEPTH : IMG_RGBAF;
    assert_int_equal(image_init(out, W, H, planes), 0);
    for (int y = 0; y < H; y++)
        for (int x = 0; x < W; x++) {
            size_t o = (size_t)y * W + x;
            float best = 1.0f, acc[4] = { 0, 0, 0, 0 };
            for (int v = 0; v < P; v++) {
                const image *im = &pieces[order ? order[v] : v];
                if (im->width == 0 || x < im->x || y < im->y || x >= im->x + im->width ||
                    y >= im->y + im->height)
                    continue;
                size_t i = (size_t)(y - im->y) * im->width + (x - im->x);
                if (op == COMP_DEPTH) {
                    if (im->depth[i] < best) {
                        best = im->depth[i];
                        out->depth[o] = best;
                        memcpy(out->rgba8 + 4 * o, im->rgba8 + 4 * i, 4);
                    }
                } else {
                    float t = 1.0f - acc[3];
                    for (int c = 0; c < 4; c++) acc[c] += t * im->rgbaf[4 * i + c];
                }
            }
            if (op == COMP_OVER) memcpy(out->rgbaf + 4 * o, acc, sizeof acc);
        }
}

static double max_diff(const image *a, const image *b, int op)
{
    size_t n = (size_t)W * H;
    if (op == COMP_DEPTH)
        return memcmp(a->rgba8, b->rgba8, 4 * n) || memcmp(a->depth, b->depth, 4 * n) ? 1.0 : 0.0;
    double m = 0;
    for (size_t i = 0; i < 4 * n; i++) {
        double d = fabs((double)a->rgbaf[i] - b->rgbaf[i]);
        if (!(d <= m)) m = d;
    }
    return m;
}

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
                for (int variant = 0; variant < 4; variant++) {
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
                                         variant & 1 ? order : NULL, 100, 0, 0 };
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

/* Binary swap of P = 4 full-frame opaque images of 32 x 16: a non-root rank sends half,
 * then a quarter of the frame, then its quarter to the root, each with a 24-byte header:
 * 8 bytes a pixel * 512 * (1/2 + 1/4 + 1/4) + 3 * 24. */
static void test_bswap_bytes(void **state)
{
    (void)state;
    static job j;
    image pieces[4];
    for (int r = 0; r < 4; r++) {
        assert_int_equal(image_init(&pieces[r], 32, 16, IMG_RGBA8 | IMG_DEPTH), 0);
        for (int i = 0; i < 512; i++) pieces[r].depth[i] = 0.5f;
    }
    memset(&j, 0, sizeof j);
    j.s = comp_strategy_find("bswap");
    assert_non_null(j.s);
    j.die = -1;
    j.pieces = pieces;
    j.p = (comp_params){ COMP_DEPTH, 32, 16, 0, NULL, 0, 0, 0 };
    int rcs[4];
    run_job(&j, 4, rcs);
    for (int r = 0; r < 4; r++) assert_int_equal(rcs[r], 0);
    assert_int_equal(j.st[1].bytes_sent, 8 * 512 + 3 * 24);
    assert_int_equal(j.st[0].bytes_sent, 8 * 512 * 3 / 4 + 2 * 24);   /* root keeps its quarter */
    assert_int_equal(j.st[1].msgs_sent, 3);
    /* direct send: each rank sends 3 bands of 4 rows (512/4 pixels each) plus its own band */
    job_free(&j, 4);
    memset(&j, 0, sizeof j);
    j.s = comp_strategy_find("direct");
    j.die = -1;
    j.pieces = pieces;
    j.p = (comp_params){ COMP_DEPTH, 32, 16, 0, NULL, 0, 0, 0 };
    run_job(&j, 4, rcs);
    for (int r = 0; r < 4; r++) assert_int_equal(rcs[r], 0);
    assert_int_equal(j.st[2].bytes_sent, 4 * (8 * 128 + 24));
    job_free(&j, 4);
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
            for (size_t di = 0; di < sizeof deltas / sizeof *deltas; di++) {
                rng = (unsigned)(7 * P + (int)di);
                for (int r = 0; r < P; r++) {
                    make_piece(&pieces[r], COMP_OVER, 0);   /* never empty */
                }
                memset(&j, 0, sizeof j);
                j.s = s;
                j.die = -1;
                j.pieces = pieces;
                j.p = (comp_params){ COMP_OVER, W, H, 0, NULL, 0, 0, 0 };
                j.faults[P - 1] = (fault){ 1, deltas[di] };  /* its first message */
                int rcs[MAXP];
                double t0 = clock_now();
                run_job(&j, P, rcs);
                assert_true(clock_now() - t0 < 8.0);
                int bad = 0;
                for (int r = 0; r < P; r++) {
                    if (rcs[r] == MURAL_ETRUNC || rcs[r] == MURAL_EPROTO) bad++;
                    if (rcs[r]) assert_int_equal(j.out[r].width, 0);
                }
                if (bad != 1) print_message("%s P=%d delta=%d: %d rejections\n", s->name, P, deltas[di], bad);
                assert_int_equal(bad, 1);
                assert_int_not_equal(rcs[0], 0);
                assert_int_equal(j.out[0].width, 0);
                job_free(&j, P);
                for (int r = 0; r < P; r++) image_fini(&pieces[r]);
            }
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
                j.p = (comp_params){ COMP_DEPTH, W, H, 0, NULL, 0, 0, 0 };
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
                    j.p = (comp_params){ op, W, H, P - 1, order, 40, C, K };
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
    j.p = (comp_params){ COMP_DEPTH, W, H, 0, NULL, 0, 1, 2 };   /* R = 4: 3 ops > 1 x 2 */
    int rcs[MAXP];
    run_job(&j, 5, rcs);
    for (int r = 0; r < 5; r++) assert_int_equal(rcs[r], MURAL_EINVAL);
    job_free(&j, 5);
    for (int r = 0; r < 5; r++) image_fini(&pieces[r]);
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
    comp_params p = { COMP_DEPTH, W, H, 0, NULL, 0, 0, 0 };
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
    cmocka_unit_test(test_bswap_bytes),
    cmocka_unit_test(test_bad_piece_rejected),
    cmocka_unit_test(test_dead_rank),
    cmocka_unit_test(test_tree_compositors),
    cmocka_unit_test(test_bad_arguments),
};
MURAL_TEST_MAIN("compose", tests)
