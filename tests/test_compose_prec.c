/* Wire precision of volume compositing pieces (comp_params.precision, render/compose/
 * piece.c): every strategy at half and u8 precision stays within the per-hop rounding bound
 * of the exact composite, sends fewer bytes than float, leaves depth compositing exact, and
 * a reduced-precision piece that is truncated, padded or whose runs lie is rejected. */
#include "render/compose/compose.h"
#include "render/compose/compose_int.h"

#include "core/err.h"
#include "core/mem.h"
#include "core/prec.h"
#include "net/comm_local.h"

#include <stdlib.h>

#include "tests/test_main.h"
#include "tests/compose_fixture.h"

typedef struct job {
    const comp_strategy *s;
    comp_params          p;
    image                in[MAXP], out[MAXP];
    comp_stats           st[MAXP];
} job;

static int body(comm *c, void *arg)
{
    job *j = arg;
    int r = comm_rank(c);
    mural_error e = { 0, "" };
    return comp_run(j->s, c, &j->p, &j->in[r], &j->out[r], &j->st[r], &e);
}

static uint64_t run(job *j, int P)
{
    comm_local_world *w;
    assert_int_equal(comm_local_create(P, 10.0, &w), 0);
    void *args[MAXP];
    for (int i = 0; i < P; i++) args[i] = j;
    int rcs[MAXP];
    assert_int_equal(comm_local_run(w, body, args, rcs), 0);
    uint64_t bytes = 0;
    for (int i = 0; i < P; i++) {
        assert_int_equal(rcs[i], 0);
        bytes += j->st[i].bytes_sent;
    }
    comm_local_destroy(w);
    return bytes;
}

/* Bound on the error at precision prec of a composite whose pixels are rounded `hops`
 * times: u8 rounds to 1/255 (half a step each time), half to 11 significant bits (values
 * here are at most 1). */
static double bound(int prec, int hops)
{
    double one = prec == PREC_U8 ? 0.5 / 255.0 : 1.0 / 2048.0;
    return hops * one + 1e-5;
}

static void test_prec_strategies(void **state)
{
    (void)state;
    const int ps[] = { 2, 3, 4, 5, 8 };
    for (int si = 0; si < comp_strategy_count(); si++)
        for (int pi = 0; pi < 5; pi++) {
            int P = ps[pi];
            job *j = calloc(1, sizeof *j);
            j->s = comp_strategy_at(si);
            for (int r = 0; r < P; r++) make_piece(&j->in[r], COMP_OVER, r);
            int order[MAXP];
            for (int i = 0; i < P; i++) order[i] = P - 1 - i;
            image want;
            expected(COMP_OVER, j->in, P, order, &want);
            j->p = (comp_params){ COMP_OVER, W, H, P - 1, order, 0, 0, 0, COMP_WIRE_RLE, 0, 0 };
            uint64_t bytes[4];
            for (int prec = PREC_FLOAT; prec <= PREC_U8; prec++) {
                j->p.precision = prec;
                bytes[prec] = run(j, P);
                double d = max_diff(&j->out[P - 1], &want, COMP_OVER);
                /* a pixel is rounded at most once per piece it travels in: P - 1 blends
                 * plus the way to the root bound every strategy */
                double b = prec == PREC_FLOAT ? 1e-5 : bound(prec, P + 2);
                if (!(d <= b))
                    fail_msg("%s P=%d %s: max error %g over %g", j->s->name, P, prec_name(prec), d, b);
                for (int r = 0; r < P; r++) image_fini(&j->out[r]);
            }
            assert_true(bytes[PREC_HALF] < bytes[PREC_FLOAT]);
            assert_true(bytes[PREC_U8] < bytes[PREC_HALF]);
            image_fini(&want);
            for (int r = 0; r < P; r++) image_fini(&j->in[r]);
            free(j);
        }
}

/* Depth compositing ignores the knob: bit-identical at every precision. */
static void test_prec_ignored_for_depth(void **state)
{
    (void)state;
    const int P = 4;
    job *j = calloc(1, sizeof *j);
    j->s = comp_strategy_find("bswap");
    for (int r = 0; r < P; r++) make_piece(&j->in[r], COMP_DEPTH, r);
    image want;
    expected(COMP_DEPTH, j->in, P, NULL, &want);
    for (int prec = PREC_FLOAT; prec <= PREC_U8; prec++) {
        j->p = (comp_params){ COMP_DEPTH, W, H, 0, NULL, 0, 0, 0, COMP_WIRE_RLE, prec, 0 };
        run(j, P);
        assert_true(max_diff(&j->out[0], &want, COMP_DEPTH) == 0.0);
        for (int r = 0; r < P; r++) image_fini(&j->out[r]);
    }
    image_fini(&want);
    for (int r = 0; r < P; r++) image_fini(&j->in[r]);
    free(j);
}

/* Round trip of one piece, then malformed copies: each rejected with the right code and
 * the output left zeroed. */
static void test_prec_piece_checks(void **state)
{
    (void)state;
    image im;
    make_piece(&im, COMP_OVER, 0);
    while (im.width == 0) make_piece(&im, COMP_OVER, 0);
    img_rect all = { 0, 0, W, H };
    for (int prec = PREC_HALF; prec <= PREC_U8; prec++) {
        void *buf;
        size_t len;
        assert_int_equal(comp_piece_encode_prec(&im, image_rect(&im), COMP_OVER, COMP_WIRE_RLE,
                                                prec, &buf, &len), 0);
        /* smaller than the raw float planes */
        assert_true(len < 28 + (size_t)im.width * im.height * 16);
        image out;
        mural_error e = { 0, "" };
        assert_int_equal(comp_piece_decode(buf, len, COMP_OVER, all, 3, &out, &e), 0);
        assert_int_equal(out.width, im.width);
        assert_int_equal(out.x, im.x);
        size_t n = (size_t)im.width * im.height;
        double m = 0;
        for (size_t i = 0; i < 4 * n; i++) {
            double d = fabs((double)out.rgbaf[i] - im.rgbaf[i]);
            if (d > m) m = d;
            if (im.rgbaf[i] == 0.0f) assert_true(out.rgbaf[i] == 0.0f);   /* clear stays clear */
        }
        assert_true(m <= bound(prec, 1));
        image_fini(&out);
        uint8_t *b = buf;
        assert_int_equal(comp_piece_decode(buf, len - 1, COMP_OVER, all, 3, &out, &e), MURAL_ETRUNC);
        assert_null(out.rgbaf);
        uint8_t *big = mem_alloc(len + 4);
        memcpy(big, buf, len);
        memset(big + len, 0, 4);
        assert_int_equal(comp_piece_decode(big, len + 4, COMP_OVER, all, 3, &out, &e), MURAL_EPROTO);
        mem_free(big);
        /* first run claims more background than the piece has */
        uint8_t save[4];
        memcpy(save, b + 32, 4);
        b[32] = 0x7f;
        assert_int_equal(comp_piece_decode(buf, len, COMP_OVER, all, 3, &out, &e), MURAL_EPROTO);
        assert_non_null(strstr(e.msg, "rank 3"));
        memcpy(b + 32, save, 4);
        /* a reduced-precision codec on a depth piece, and an unknown precision */
        b[7] = COMP_DEPTH;
        assert_int_equal(comp_piece_decode(buf, len, COMP_DEPTH, all, 3, &out, &e), MURAL_EPROTO);
        b[7] = COMP_OVER;
        b[11] = 9;
        assert_int_equal(comp_piece_decode(buf, len, COMP_OVER, all, 3, &out, &e), MURAL_EPROTO);
        mem_free(buf);
    }
    /* bad precision in the params */
    comm_local_world *w;
    assert_int_equal(comm_local_create(1, 1.0, &w), 0);
    comp_params p = { COMP_OVER, W, H, 0, NULL, 0, 0, 0, COMP_WIRE_RLE, 7, 0 };
    image out;
    mural_error e = { 0, "" };
    assert_int_equal(comp_run(comp_strategy_find("direct"), comm_local_get(w, 0), &p, &im, &out,
                              NULL, &e), MURAL_EINVAL);
    comm_local_destroy(w);
    image_fini(&im);
}

int main(int argc, char **argv)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_prec_strategies),
        cmocka_unit_test(test_prec_ignored_for_depth),
        cmocka_unit_test(test_prec_piece_checks),
    };
    if (argc > 1) cmocka_set_test_filter(argv[1]);
    return cmocka_run_group_tests_name("compose_prec", tests, NULL, NULL);
}
