/* Wire precision and compression of compositing pieces (comp_params.precision and .zlib,
 * render/compose/piece.c): every strategy at half and u8 precision stays within the
 * per-hop rounding bound of the exact composite, sends fewer bytes than float, leaves depth
 * compositing exact, and a reduced-precision piece that is truncated, padded or whose runs
 * lie is rejected; with zlib every strategy at every precision gives the frame of the
 * uncompressed run bit for bit in fewer bytes, and compressed pieces of every codec that are
 * truncated, padded, corrupted, bombs or empty are rejected with the output untouched. */
#include "render/compose/compose.h"
#include "render/compose/compose_int.h"

#include "core/err.h"
#include "core/mem.h"
#include "core/prec.h"
#include "core/zstage.h"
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

/* Precision x zlib: the frame of the zlib run equals the uncompressed run's at the same
 * precision bit for bit, in fewer bytes. */
static void test_prec_zlib(void **state)
{
    (void)state;
    const int ps[] = { 2, 4, 5 };
    for (int si = 0; si < comp_strategy_count(); si++)
        for (int pi = 0; pi < 3; pi++) {
            int P = ps[pi];
            job *j = calloc(1, sizeof *j);
            j->s = comp_strategy_at(si);
            for (int r = 0; r < P; r++) make_smooth(&j->in[r], COMP_OVER, r);
            int order[MAXP];
            for (int i = 0; i < P; i++) order[i] = (i + 1) % P;
            for (int prec = PREC_FLOAT; prec <= PREC_U8; prec++) {
                j->p = (comp_params){ COMP_OVER, W, H, 0, order, 0, 0, 0, COMP_WIRE_RLE, prec, 0 };
                uint64_t plain = run(j, P);
                image base = j->out[0];
                memset(&j->out[0], 0, sizeof base);
                for (int r = 1; r < P; r++) image_fini(&j->out[r]);
                for (int z = 1; z <= 6; z += 5) {
                    j->p.zlib = z;
                    uint64_t zb = run(j, P);
                    assert_memory_equal(j->out[0].rgbaf, base.rgbaf, 16 * (size_t)W * H);
                    if (!(zb * 2 < plain))
                        fail_msg("%s P=%d %s zlib %d: %llu bytes against %llu", j->s->name, P,
                                 prec_name(prec), z, (unsigned long long)zb,
                                 (unsigned long long)plain);
                    for (int r = 0; r < P; r++) image_fini(&j->out[r]);
                }
                image_fini(&base);
            }
            for (int r = 0; r < P; r++) image_fini(&j->in[r]);
            free(j);
        }
}

static void put_be32(uint8_t *p, uint32_t v)
{
    p[0] = (uint8_t)(v >> 24); p[1] = (uint8_t)(v >> 16); p[2] = (uint8_t)(v >> 8); p[3] = (uint8_t)v;
}
static uint32_t get_be32(const uint8_t *p)
{
    return (uint32_t)p[0] << 24 | (uint32_t)p[1] << 16 | (uint32_t)p[2] << 8 | p[3];
}

/* A piece with the 28-byte header of `hdr` (codec | COMP_WIRE_ZLIB) whose payload is the
 * zlib stage of n bytes of `fill`. */
static uint8_t *fake_zpiece(const uint8_t *hdr, size_t n, int fill, size_t *len)
{
    uint8_t *src = mem_alloc(n ? n : 1), *b = mem_alloc(28 + zstage_bound(n));
    assert_non_null(src);
    assert_non_null(b);
    memset(src, fill, n);
    size_t zn;
    assert_int_equal(zstage_encode(src, n, 9, b + 28, zstage_bound(n), &zn, NULL), 0);
    memcpy(b, hdr, 28);
    put_be32(b + 8, get_be32(hdr + 8) | COMP_WIRE_ZLIB);
    mem_free(src);
    *len = 28 + zn;
    return b;
}

static void assert_rejected(const void *buf, size_t len, int op, int want)
{
    img_rect all = { 0, 0, W, H };
    image out;
    mural_error e = { 0, "" };
    int rc = comp_piece_decode(buf, len, op, all, 3, &out, &e);
    if (want ? rc != want : rc != MURAL_EPROTO && rc != MURAL_ETRUNC)
        fail_msg("len %zu: got %s (%s)", len, err_str(rc), e.msg);
    assert_int_equal(out.width, 0);
    assert_null(out.rgbaf);
    assert_null(out.rgba8);
    assert_non_null(strstr(e.msg, "rank 3"));
}

/* One compressed piece of every codec: it decodes to the plain piece's pixels; every
 * prefix, a padded copy, every single corrupted byte, a bomb, garbage that inflates fine and
 * an empty piece marked compressed are refused (or, for a corrupted byte zlib does not read,
 * decode to the same pixels), the output untouched. */
static void test_zlib_piece_checks(void **state)
{
    (void)state;
    img_rect all = { 0, 0, W, H };
    struct { int op, codec, prec; } cases[] = {
        { COMP_DEPTH, COMP_WIRE_RLE, 0 }, { COMP_DEPTH, COMP_WIRE_RAW, 0 },
        { COMP_OVER, COMP_WIRE_RLE, 0 }, { COMP_OVER, COMP_WIRE_RAW, 0 },
        { COMP_OVER, COMP_WIRE_RLE, PREC_HALF }, { COMP_OVER, COMP_WIRE_RLE, PREC_U8 },
    };
    uint8_t zero_hdr[28] = { 0 };
    size_t bomb_len;
    uint8_t *bomb_z = fake_zpiece(zero_hdr, (size_t)4 << 20, 0, &bomb_len);
    for (size_t ci = 0; ci < sizeof cases / sizeof *cases; ci++) {
        int op = cases[ci].op;
        image im;
        make_smooth(&im, op, 2);
        void *plain, *buf;
        size_t plen, len;
        assert_int_equal(comp_piece_encode_prec(&im, image_rect(&im), op, cases[ci].codec,
                                                cases[ci].prec, &plain, &plen), 0);
        image want;
        assert_int_equal(comp_piece_decode(plain, plen, op, all, 3, &want, NULL), 0);
        buf = mem_alloc(plen);
        memcpy(buf, plain, plen);
        len = plen;
        void *before = buf;
        assert_int_equal(comp_piece_compress(&buf, &len, 0), 0);     /* level 0: unchanged */
        assert_ptr_equal(buf, before);
        assert_int_equal(len, plen);
        assert_int_equal(comp_piece_compress(&buf, &len, 6), 0);
        uint8_t *b = buf;
        assert_true(len * 2 < plen);
        assert_int_equal(get_be32(b + 8), get_be32((uint8_t *)plain + 8) | COMP_WIRE_ZLIB);
        assert_memory_equal(b + 12, (uint8_t *)plain + 12, 16);       /* rectangle */
        size_t zlen = len;
        assert_int_equal(comp_piece_compress(&buf, &len, 6), 0);      /* already compressed */
        assert_int_equal(len, zlen);
        image got;
        mural_error e = { 0, "" };
        assert_int_equal(comp_piece_decode(buf, len, op, all, 3, &got, &e), 0);
        size_t n = (size_t)im.width * im.height;
        assert_int_equal(got.x, im.x);
        assert_int_equal(got.width, im.width);
        if (op == COMP_DEPTH) {
            assert_memory_equal(got.rgba8, want.rgba8, 4 * n);
            assert_memory_equal(got.depth, want.depth, 4 * n);
        } else {
            assert_memory_equal(got.rgbaf, want.rgbaf, 16 * n);
        }
        image_fini(&got);
        for (size_t k = 28; k < len; k++) assert_rejected(buf, k, op, MURAL_ETRUNC);
        uint8_t *big = mem_alloc(len + 1);
        memcpy(big, buf, len);
        big[len] = 0;
        assert_rejected(big, len + 1, op, MURAL_EPROTO);
        mem_free(big);
        int refused = 0;
        for (size_t k = 28; k < len; k++) {
            b[k] ^= 0x5a;
            {
                image o;
                int rc = comp_piece_decode(buf, len, op, all, 3, &o, &e);
                if (rc == 0) {                  /* e.g. the informational level byte */
                    assert_memory_equal(op == COMP_DEPTH ? (void *)o.rgba8 : (void *)o.rgbaf,
                                        op == COMP_DEPTH ? (void *)want.rgba8 : (void *)want.rgbaf,
                                        (op == COMP_DEPTH ? 4 : 16) * n);
                    image_fini(&o);
                } else {
                    assert_rejected(buf, len, op, rc);
                    refused++;
                }
            }
            b[k] ^= 0x5a;
        }
        assert_true(refused > (int)(len - 28) * 9 / 10);
        /* a bomb: 4 MiB of zeros behind this rectangle; refused by the rectangle's bound
         * before anything is allocated */
        size_t bl;
        uint8_t *bomb = mem_alloc(bomb_len);
        memcpy(bomb, bomb_z, bomb_len);
        memcpy(bomb, b, 28);
        mem_fail_after(0);
        assert_rejected(bomb, bomb_len, op, MURAL_EPROTO);
        mem_fail_after(-1);
        assert_int_equal(comp_piece_decode(bomb, bomb_len, op, all, 3, &got, &e), MURAL_EPROTO);
        assert_non_null(strstr(e.msg, "at most"));
        mem_free(bomb);
        /* garbage that inflates within bounds but is no valid plain payload */
        uint8_t *junk = fake_zpiece(b, 100, 0xab, &bl);
        assert_rejected(junk, bl, op, 0);
        mem_free(junk);
        /* an empty piece marked compressed */
        uint8_t hdr[28];
        memcpy(hdr, b, 28);
        memset(hdr + 12, 0, 16);
        uint8_t *empty = fake_zpiece(hdr, 8, 1, &bl);
        assert_rejected(empty, bl, op, MURAL_EPROTO);
        mem_free(empty);
        mem_free(buf);
        mem_free(plain);
        image_fini(&want);
        image_fini(&im);
    }
    mem_free(bomb_z);
    /* incompressible pixels (random bits) go plain */
    image noise;
    assert_int_equal(image_init(&noise, 16, 16, IMG_RGBAF), 0);
    unsigned x = 12345;
    for (size_t i = 0; i < 4 * 256; i++) {
        uint32_t bits = 0;
        for (int k = 0; k < 4; k++) {
            x = x * 1103515245u + 12345u;
            bits = bits << 8 | (x >> 16 & 0xff);
        }
        memcpy(&noise.rgbaf[i], &bits, 4);
    }
    void *nb;
    size_t nl;
    assert_int_equal(comp_piece_encode(&noise, image_rect(&noise), COMP_OVER, COMP_WIRE_RAW, &nb, &nl), 0);
    size_t nl0 = nl;
    assert_int_equal(comp_piece_compress(&nb, &nl, 9), 0);
    assert_int_equal(nl, nl0);
    assert_int_equal(get_be32((uint8_t *)nb + 8), COMP_WIRE_RAW);
    mem_free(nb);
    image_fini(&noise);
    /* bad levels in the params */
    comm_local_world *w;
    assert_int_equal(comm_local_create(1, 1.0, &w), 0);
    image im, out;
    make_smooth(&im, COMP_OVER, 0);
    mural_error e = { 0, "" };
    for (int z = -1; z <= 10; z += 11) {
        comp_params p = { COMP_OVER, W, H, 0, NULL, 0, 0, 0, COMP_WIRE_RLE, 0, z };
        assert_int_equal(comp_run(comp_strategy_find("bswap"), comm_local_get(w, 0), &p, &im,
                                  &out, NULL, &e), MURAL_EINVAL);
    }
    comm_local_destroy(w);
    image_fini(&im);
}

int main(int argc, char **argv)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_prec_strategies),
        cmocka_unit_test(test_prec_ignored_for_depth),
        cmocka_unit_test(test_prec_piece_checks),
        cmocka_unit_test(test_prec_zlib),
        cmocka_unit_test(test_zlib_piece_checks),
    };
    if (argc > 1) cmocka_set_test_filter(argv[1]);
    return cmocka_run_group_tests_name("compose_prec", tests, NULL, NULL);
}
