/* Unit tests for core/rle (active-pixel RLE, byte RLE) and core/zstage (zlib stage).
 *
 * Expected values come from outside the code under test: a naive per-pixel reference
 * encoder written here from the stream description in doc/rle.md (compared byte for byte),
 * the original images (round trips), and sizes worked out by hand from the format. */
#include "core/err.h"
#include "core/image.h"
#include "core/mem.h"
#include "core/rle.h"
#include "core/zstage.h"

#include <limits.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "tests/test_main.h"

static const int FORMATS[3] = { RLE_RGBA8, RLE_RGBA8_DEPTH, RLE_RGBAF };

static uint64_t rng_state = 0x9E3779B97F4A7C15ull;
static uint32_t rnd(void)
{
    rng_state ^= rng_state << 13;
    rng_state ^= rng_state >> 7;
    rng_state ^= rng_state << 17;
    return (uint32_t)(rng_state >> 16);
}
static float rndf(void) { return (float)(rnd() % 10000) / 10000.0f; }

/* Sets pixel i active with random content, sometimes "nearly clear" ones that differ from
 * the clear pixel in one field only (zero colour with depth < 1, -0.0f, alpha only). */
static void set_active(image *im, size_t i)
{
    uint32_t kind = rnd() % 8;
    if (im->rgba8) {
        uint32_t v = rnd() | 1u;
        memcpy(im->rgba8 + 4 * i, &v, 4);
        if (kind == 0 && im->depth) memset(im->rgba8 + 4 * i, 0, 4);
        if (kind == 1) { memset(im->rgba8 + 4 * i, 0, 4); im->rgba8[4 * i + 3] = 1; }
    }
    if (im->depth) im->depth[i] = kind == 2 ? 1.0f : rndf() * 0.999f;
    if (im->depth && kind == 2 && im->rgba8 && !(im->rgba8[4 * i] | im->rgba8[4 * i + 1] |
                                                   im->rgba8[4 * i + 2] | im->rgba8[4 * i + 3]))
        im->rgba8[4 * i] = 7;
    if (im->rgbaf) {
        float *p = im->rgbaf + 4 * i;
        float a = rndf();
        p[0] = rndf() * a; p[1] = rndf() * a; p[2] = rndf() * a; p[3] = a;
        if (kind == 0) { p[0] = p[1] = p[2] = p[3] = 0.0f; p[rnd() % 4] = -0.0f; }
        if (kind == 1) { p[0] = p[1] = p[2] = 0.0f; p[3] = 1e-30f; }
    }
}

static void make_image(image *im, int w, int h, int format, double bg_fraction)
{
    assert_int_equal(image_init(im, w, h, rle_format_planes(format)), 0);
    im->x = (int)(rnd() % 200) - 100;
    im->y = (int)(rnd() % 200) - 100;
    size_t n = (size_t)w * (size_t)h;
    for (size_t i = 0; i < n; i++)
        if (rnd() % 1000 >= bg_fraction * 1000) set_active(im, i);
}

static int planes_equal(const image *a, const image *b, int format)
{
    size_t n = (size_t)a->width * (size_t)a->height;
    if (a->width != b->width || a->height != b->height || a->x != b->x || a->y != b->y) return 0;
    if (format != RLE_RGBAF && memcmp(a->rgba8, b->rgba8, 4 * n)) return 0;
    if (format == RLE_RGBA8_DEPTH && memcmp(a->depth, b->depth, 4 * n)) return 0;
    if (format == RLE_RGBAF && memcmp(a->rgbaf, b->rgbaf, 16 * n)) return 0;
    return 1;
}

/* ---- reference encoder: one pixel at a time, straight from doc/rle.md -------------- */

static void be32(uint8_t *p, uint32_t v)
{
    p[0] = (uint8_t)(v >> 24); p[1] = (uint8_t)(v >> 16); p[2] = (uint8_t)(v >> 8); p[3] = (uint8_t)v;
}
static uint32_t fbits(float f) { uint32_t u; memcpy(&u, &f, 4); return u; }

static int ref_is_clear(const image *im, int format, size_t i)
{
    int clear = 1;
    if (format != RLE_RGBAF)
        for (int k = 0; k < 4; k++) clear &= im->rgba8[4 * i + k] == 0;
    if (format == RLE_RGBA8_DEPTH) clear &= fbits(im->depth[i]) == fbits(1.0f);
    if (format == RLE_RGBAF)
        for (int k = 0; k < 4; k++) clear &= fbits(im->rgbaf[4 * i + k]) == 0;
    return clear;
}

static size_t ref_encode(const image *im, int format, uint8_t *out)
{
    size_t n = (size_t)im->width * (size_t)im->height, o = 32, i = 0;
    size_t ps = format == RLE_RGBA8 ? 4 : format == RLE_RGBA8_DEPTH ? 8 : 16;
    do {
        size_t b = 0, a = 0;
        while (i < n && ref_is_clear(im, format, i)) { b++; i++; }
        size_t first = i;
        while (i < n && !ref_is_clear(im, format, i)) { a++; i++; }
        be32(out + o, (uint32_t)b); be32(out + o + 4, (uint32_t)a);
        o += 8;
        for (size_t k = 0; k < a; k++) {
            size_t px = first + k;
            if (format == RLE_RGBAF) {
                for (int c = 0; c < 4; c++) be32(out + o + 16 * k + 4 * c, fbits(im->rgbaf[4 * px + c]));
            } else {
                memcpy(out + o + 4 * k, im->rgba8 + 4 * px, 4);
                if (format == RLE_RGBA8_DEPTH) be32(out + o + 4 * a + 4 * k, fbits(im->depth[px]));
            }
        }
        o += a * ps;
    } while (i < n);
    memcpy(out, "MRLE", 4);
    out[4] = 1; out[5] = (uint8_t)format; out[6] = out[7] = 0;
    be32(out + 8, (uint32_t)im->width); be32(out + 12, (uint32_t)im->height);
    be32(out + 16, (uint32_t)im->x); be32(out + 20, (uint32_t)im->y);
    be32(out + 24, 0); be32(out + 28, (uint32_t)(o - 32));
    return o;
}

/* Encodes im, checks the bound and the reference, returns a mem_alloc'd stream. */
static uint8_t *encode_checked(const image *im, int format, size_t *len)
{
    size_t bound;
    assert_int_equal(rle_bound(format, im->width, im->height, &bound), 0);
    uint8_t *buf = mem_alloc(bound), *ref = mem_alloc(bound);
    assert_non_null(buf);
    assert_non_null(ref);
    mural_error e = { 0 };
    assert_int_equal(rle_encode(im, format, buf, bound, len, &e), 0);
    assert_true(*len <= bound);
    size_t rlen = ref_encode(im, format, ref);
    assert_int_equal(rlen, *len);
    assert_memory_equal(ref, buf, rlen);
    mem_free(ref);
    return buf;
}

static void roundtrip(const image *im, int format)
{
    size_t len;
    uint8_t *buf = encode_checked(im, format, &len);
    image out;
    mural_error e = { 0 };
    assert_int_equal(rle_decode(buf, len, 0, &out, &e), 0);
    assert_int_equal(out.planes, rle_format_planes(format));
    assert_true(planes_equal(im, &out, format));
    image_fini(&out);
    mem_free(buf);
}

/* ---- active-pixel RLE ---------------------------------------------------------------- */

static void test_roundtrip_random(void **state)
{
    (void)state;
    static const int sizes[][2] = { { 1, 1 }, { 1, 9 }, { 9, 1 }, { 2, 2 }, { 13, 17 }, { 64, 48 } };
    static const double fractions[] = { 0.0, 0.3, 0.7, 0.95, 1.0 };
    for (int f = 0; f < 3; f++)
        for (size_t s = 0; s < sizeof sizes / sizeof sizes[0]; s++)
            for (size_t k = 0; k < sizeof fractions / sizeof fractions[0]; k++) {
                image im;
                make_image(&im, sizes[s][0], sizes[s][1], FORMATS[f], fractions[k]);
                roundtrip(&im, FORMATS[f]);
                image_fini(&im);
            }
}

/* A filled disk on background, as a renderer would leave it: about 70% background. */
static void draw_disk(image *im, int format)
{
    int w = im->width, h = im->height;
    double r = sqrt(0.3 * w * h / 3.14159265358979);
    for (int y = 0; y < h; y++)
        for (int x = 0; x < w; x++) {
            double dx = x + 0.5 - w / 2.0, dy = y + 0.5 - h / 2.0;
            if (dx * dx + dy * dy > r * r) continue;
            size_t i = (size_t)y * (size_t)w + (size_t)x;
            float shade = (float)(0.3 + 0.7 * (1.0 - sqrt(dx * dx + dy * dy) / r));
            if (format != RLE_RGBAF) {
                im->rgba8[4 * i] = (uint8_t)(255 * shade);
                im->rgba8[4 * i + 1] = (uint8_t)(128 * shade);
                im->rgba8[4 * i + 2] = 40;
                im->rgba8[4 * i + 3] = 255;
            }
            if (im->depth) im->depth[i] = 0.5f + 0.4f * (1.0f - shade);
            if (im->rgbaf) {
                im->rgbaf[4 * i] = shade * 0.8f; im->rgbaf[4 * i + 1] = shade * 0.4f;
                im->rgbaf[4 * i + 2] = 0.1f; im->rgbaf[4 * i + 3] = 0.8f;
            }
        }
}

static void test_sparse_disk(void **state)
{
    (void)state;
    for (int f = 0; f < 3; f++) {
        image im;
        assert_int_equal(image_init(&im, 160, 120, rle_format_planes(FORMATS[f])), 0);
        draw_disk(&im, FORMATS[f]);
        size_t n = 160 * 120, active = 0, rows = 0;
        for (int y = 0; y < 120; y++) {
            int row_has = 0;
            for (int x = 0; x < 160; x++)
                if (!ref_is_clear(&im, FORMATS[f], (size_t)y * 160 + (size_t)x)) { active++; row_has = 1; }
            rows += (size_t)row_has;
        }
        assert_true(active > n / 4 && active < n / 3);
        size_t len;
        uint8_t *buf = encode_checked(&im, FORMATS[f], &len);
        /* a convex shape gives one active run per row it touches, plus the final background */
        size_t ps = rle_pixel_size(FORMATS[f]);
        assert_int_equal(len, 32 + 8 * (rows + 1) + active * ps);
        rle_iter it;
        rle_run run;
        long covered = 0, runs = 0, act = 0;
        assert_int_equal(rle_iter_init(&it, buf, len, NULL), 0);
        int rc;
        while ((rc = rle_iter_next(&it, &run, NULL)) == 1) {
            assert_int_equal(run.start, covered);
            covered += run.background + run.active;
            act += run.active;
            runs++;
            if (FORMATS[f] == RLE_RGBA8_DEPTH && run.active) {
                /* the iterator's pixels are the image's: check the last depth of the run */
                size_t last = (size_t)(run.start + run.background + run.active - 1);
                assert_true(rle_get_f32(run.pixels + 4 * run.active + 4 * (run.active - 1)) ==
                            im.depth[last]);
                assert_memory_equal(run.pixels, im.rgba8 + 4 * (last + 1 - (size_t)run.active), 4);
            }
        }
        assert_int_equal(rc, 0);
        assert_int_equal(covered, (long)n);
        assert_int_equal(act, (long)active);
        assert_int_equal(runs, (long)rows + 1);
        roundtrip(&im, FORMATS[f]);
        mem_free(buf);
        image_fini(&im);
    }
}

static void test_all_background_and_all_active(void **state)
{
    (void)state;
    for (int f = 0; f < 3; f++) {
        size_t ps = rle_pixel_size(FORMATS[f]), len;
        image im;
        assert_int_equal(image_init(&im, 31, 7, rle_format_planes(FORMATS[f])), 0);
        uint8_t *buf = encode_checked(&im, FORMATS[f], &len);
        assert_int_equal(len, 32 + 8);              /* one pair (217, 0) */
        mem_free(buf);
        roundtrip(&im, FORMATS[f]);
        for (size_t i = 0; i < 31 * 7; i++) set_active(&im, i);
        buf = encode_checked(&im, FORMATS[f], &len);
        assert_int_equal(len, 32 + 8 + 217 * ps);   /* one pair (0, 217) */
        mem_free(buf);
        roundtrip(&im, FORMATS[f]);
        image_fini(&im);
    }
}

static void test_worst_case_bound(void **state)
{
    (void)state;
    static const int sizes[][2] = { { 1, 1 }, { 2, 1 }, { 3, 1 }, { 17, 9 }, { 64, 64 }, { 33, 1 } };
    for (int f = 0; f < 3; f++)
        for (size_t s = 0; s < sizeof sizes / sizeof sizes[0]; s++)
            for (int phase = 0; phase < 2; phase++) {
                int w = sizes[s][0], h = sizes[s][1];
                size_t n = (size_t)w * (size_t)h, ps = rle_pixel_size(FORMATS[f]), bound, len;
                image im;
                assert_int_equal(image_init(&im, w, h, rle_format_planes(FORMATS[f])), 0);
                size_t act = 0;
                for (size_t i = 0; i < n; i++)
                    if ((i + (size_t)phase) % 2 == 0) { set_active(&im, i); act++; }
                assert_int_equal(rle_bound(FORMATS[f], w, h, &bound), 0);
                assert_int_equal(bound, 32 + 8 * (n / 2 + 1) + n * ps);
                uint8_t *buf = encode_checked(&im, FORMATS[f], &len);
                /* alternating pixels: one pair per active pixel, plus a final background pair
                 * when the last pixel is background */
                size_t pairs = act + ((n - 1 + (size_t)phase) % 2 == 1);
                assert_int_equal(len, 32 + 8 * pairs + act * ps);
                assert_true(len <= bound);
                /* exactly enough room works, one byte less does not */
                uint8_t *tight = mem_alloc(len);
                size_t len2;
                assert_int_equal(rle_encode(&im, FORMATS[f], tight, len, &len2, NULL), 0);
                assert_int_equal(len2, len);
                assert_int_equal(rle_encode(&im, FORMATS[f], tight, len - 1, &len2, NULL), MURAL_ERANGE);
                mem_free(tight);
                mem_free(buf);
                roundtrip(&im, FORMATS[f]);
                image_fini(&im);
            }
    size_t b;
    assert_int_equal(rle_bound(9, 4, 4, &b), MURAL_EINVAL);
    assert_int_equal(rle_bound(RLE_RGBA8, 0, 4, &b), MURAL_ERANGE);
    assert_int_equal(rle_bound(RLE_RGBA8, IMAGE_MAX_DIM + 1, 1, &b), MURAL_ERANGE);
}

static void test_every_truncation_rejected(void **state)
{
    (void)state;
    for (int f = 0; f < 3; f++) {
        image im;
        make_image(&im, 9, 5, FORMATS[f], 0.5);
        size_t len;
        uint8_t *buf = encode_checked(&im, FORMATS[f], &len);
        for (size_t cut = 0; cut < len; cut++) {
            uint8_t *pre = mem_alloc(cut ? cut : 1);   /* exact size so ASan sees overreads */
            memcpy(pre, buf, cut);
            mural_error e = { 0 };
            image out;
            int rc = rle_decode(pre, cut, 0, &out, &e);
            assert_true(rc == MURAL_ETRUNC || rc == MURAL_EFORMAT);
            assert_non_null(strstr(e.msg, "offset"));
            assert_null(out.rgba8);
            assert_int_equal(rle_validate(pre, cut, NULL), rc);
            mem_free(pre);
        }
        mem_free(buf);
        image_fini(&im);
    }
}

static void test_random_corruption(void **state)
{
    (void)state;
    for (int f = 0; f < 3; f++) {
        image im;
        make_image(&im, 12, 10, FORMATS[f], 0.6);
        size_t len;
        uint8_t *buf = encode_checked(&im, FORMATS[f], &len);
        uint8_t *bad = mem_alloc(len);
        int ok = 0, failed = 0;
        for (int trial = 0; trial < 3000; trial++) {
            memcpy(bad, buf, len);
            int flips = 1 + (int)(rnd() % 4);
            for (int k = 0; k < flips; k++) bad[rnd() % len] ^= (uint8_t)(1u << (rnd() % 8));
            mural_error e = { 0 };
            image out;
            int rc = rle_decode(bad, len, 1 << 16, &out, &e);
            if (rc == 0) {
                rle_header h;
                assert_int_equal(rle_header_decode(bad, len, &h, NULL), 0);
                assert_int_equal(out.width, h.width);
                assert_int_equal(out.height, h.height);
                image_fini(&out);
                ok++;
            } else {
                assert_true(rc == MURAL_EFORMAT || rc == MURAL_ETRUNC || rc == MURAL_ERANGE);
                assert_true(e.msg[0] != '\0');
                failed++;
            }
        }
        assert_true(ok > 0 && failed > 0);      /* flips in pixel bytes decode, in counts fail */
        mem_free(bad);
        mem_free(buf);
        image_fini(&im);
    }
}

static void put32(uint8_t *p, uint32_t v) { be32(p, v); }

static int decode_code(const uint8_t *buf, size_t len)
{
    image out;
    int rc = rle_decode(buf, len, 0, &out, NULL);
    image_fini(&out);
    return rc;
}

static void test_header_lies(void **state)
{
    (void)state;
    image im;
    make_image(&im, 8, 6, RLE_RGBA8_DEPTH, 0.5);
    size_t len;
    uint8_t *good = encode_checked(&im, RLE_RGBA8_DEPTH, &len);
    image_fini(&im);
    image out;
    uint8_t *b = mem_alloc(len + 8);
    mural_error e = { 0 };
#define LIE(stmt, want)                                   \
    do {                                                  \
        memcpy(b, good, len);                             \
        stmt;                                             \
        assert_int_equal(decode_code(b, len), want);      \
    } while (0)
    /* fields the runs then contradict: either code, depending on where the walk breaks */
#define LIE2(stmt)                                                     \
    do {                                                               \
        memcpy(b, good, len);                                          \
        stmt;                                                          \
        int rc_ = decode_code(b, len);                                 \
        assert_true(rc_ == MURAL_EFORMAT || rc_ == MURAL_ETRUNC);      \
    } while (0)
    LIE(b[0] = 'X', MURAL_EFORMAT);                         /* magic */
    LIE(b[4] = 2, MURAL_EFORMAT);                           /* version */
    LIE(b[5] = 4, MURAL_EFORMAT);                           /* format */
    LIE2(b[5] = RLE_RGBA8);                                 /* pixel size changes: runs lie */
    LIE(b[7] = 1, MURAL_EFORMAT);                           /* reserved */
    LIE2(put32(b + 8, 9));                                  /* width larger than the runs */
    LIE2(put32(b + 12, 5));                                 /* height smaller */
    LIE2(put32(b + 12, 7));                                 /* height larger */
    LIE(put32(b + 8, 0), MURAL_EFORMAT);
    LIE(put32(b + 8, 40000), MURAL_EFORMAT);                /* > IMAGE_MAX_DIM */
    LIE(put32(b + 8, 0xFFFFFFFFu), MURAL_EFORMAT);
    LIE(put32(b + 16, (uint32_t)INT_MAX - 3), MURAL_EFORMAT);    /* x + width overflows */
    LIE(put32(b + 28, (uint32_t)(len - 32 + 1)), MURAL_ETRUNC);  /* payload longer than data */
    LIE(put32(b + 28, (uint32_t)(len - 32 - 1)), MURAL_EFORMAT); /* trailing byte */
    LIE(put32(b + 24, 1), MURAL_EFORMAT);                   /* payload > worst case */
    /* trailing garbage after a correct stream */
    memcpy(b, good, len);
    b[len] = 0;
    assert_int_equal(rle_decode(b, len + 1, 0, &out, &e), MURAL_EFORMAT);
    assert_non_null(strstr(e.msg, "offset"));
    /* a 40-byte stream claiming a 32768x8192 all-background image: refused by the limit */
    uint8_t big[40];
    memcpy(big, "MRLE", 4);
    big[4] = 1; big[5] = RLE_RGBAF; big[6] = big[7] = 0;
    put32(big + 8, 32768); put32(big + 12, 8192); put32(big + 16, 0); put32(big + 20, 0);
    put32(big + 24, 0); put32(big + 28, 8); put32(big + 32, 32768u * 8192u); put32(big + 36, 0);
    assert_int_equal(rle_validate(big, sizeof big, NULL), 0);
    assert_int_equal(rle_decode(big, sizeof big, 1 << 20, &out, &e), MURAL_ERANGE);
    assert_null(out.rgbaf);
    mem_free(b);
    mem_free(good);
#undef LIE
#undef LIE2
}

/* Hand-built payloads for a 4x1 RGBA8 image. */
static size_t build(uint8_t *s, const uint32_t *words, int nwords, size_t extra)
{
    memcpy(s, "MRLE", 4);
    s[4] = 1; s[5] = RLE_RGBA8; s[6] = s[7] = 0;
    put32(s + 8, 4); put32(s + 12, 1); put32(s + 16, 0); put32(s + 20, 0);
    for (int k = 0; k < nwords; k++) put32(s + 32 + 4 * k, words[k]);
    size_t payload = 4 * (size_t)nwords + extra;
    memset(s + 32 + 4 * nwords, 0x11, extra);
    put32(s + 24, 0); put32(s + 28, (uint32_t)payload);
    return 32 + payload;
}

static void test_run_lies(void **state)
{
    (void)state;
    uint8_t s[128];
    mural_error e = { 0 };
    const uint32_t ok1[] = { 1, 2 }, ok2[] = { 1, 2, 1, 0 };
    assert_int_equal(rle_validate(s, build(s, ok1, 2, 8), NULL), MURAL_ETRUNC);   /* 1 pixel short */
    assert_int_equal(rle_validate(s, build(s, ok2, 4, 0), NULL), MURAL_ETRUNC);   /* pixels missing */
    const uint32_t good[] = { 1, 2, 1, 0 };
    size_t len = build(s, good, 2, 8);
    put32(s + 40 + 8, 1); put32(s + 44 + 8, 0);
    len += 8; put32(s + 28, 24);
    assert_int_equal(rle_validate(s, len, &e), 0);
    image out;
    assert_int_equal(rle_decode(s, len, 0, &out, &e), 0);
    static const uint8_t want[16] = { 0, 0, 0, 0, 0x11, 0x11, 0x11, 0x11, 0x11, 0x11, 0x11, 0x11, 0, 0, 0, 0 };
    assert_memory_equal(out.rgba8, want, 16);
    image_fini(&out);
    const uint32_t past[] = { 3, 2 };          /* 5 pixels in a 4-pixel image */
    assert_int_equal(rle_validate(s, build(s, past, 2, 8), &e), MURAL_EFORMAT);
    assert_non_null(strstr(e.msg, "offset 32"));
    const uint32_t huge[] = { 0xFFFFFFFFu, 1 };
    assert_int_equal(rle_validate(s, build(s, huge, 2, 4), NULL), MURAL_EFORMAT);
    const uint32_t bigact[] = { 0, 0xFFFFFFFFu };
    assert_int_equal(rle_validate(s, build(s, bigact, 2, 4), NULL), MURAL_EFORMAT);
    const uint32_t empty[] = { 0, 0, 4, 0 };
    assert_int_equal(rle_validate(s, build(s, empty, 4, 0), NULL), MURAL_EFORMAT);
    const uint32_t early[] = { 2, 0, 2, 0 };   /* a pair without actives before the end */
    assert_int_equal(rle_validate(s, build(s, early, 4, 0), NULL), MURAL_EFORMAT);
    const uint32_t nobg[] = { 0, 1, 0, 3 };    /* second pair without background */
    uint8_t t[128];
    size_t tl = build(t, nobg, 2, 4);
    put32(t + 44, 0); put32(t + 48, 3); memset(t + 52, 0x22, 12);
    tl += 20; put32(t + 28, (uint32_t)(tl - 32));
    assert_int_equal(rle_validate(t, tl, &e), MURAL_EFORMAT);
    assert_non_null(strstr(e.msg, "offset 44"));
    const uint32_t after[] = { 4, 0, 1, 1 };   /* a pair after the image is complete */
    assert_int_equal(rle_validate(s, build(s, after, 4, 0), NULL), MURAL_EFORMAT);
    /* the iterator stays failed */
    rle_iter it;
    rle_run run;
    assert_int_equal(rle_iter_init(&it, s, build(s, past, 2, 8), NULL), 0);
    assert_int_equal(rle_iter_next(&it, &run, NULL), MURAL_EFORMAT);
    assert_true(rle_iter_next(&it, &run, NULL) < 0);
}

static void test_decode_into(void **state)
{
    (void)state;
    for (int f = 0; f < 3; f++) {
        int fmt = FORMATS[f];
        unsigned planes = rle_format_planes(fmt);
        image frame, copy, tile;
        assert_int_equal(image_init(&frame, 50, 40, planes | IMG_DEPTH), 0);
        frame.x = 10; frame.y = 5;
        for (size_t i = 0; i < 50 * 40; i++) set_active(&frame, i);
        assert_int_equal(image_init(&copy, 50, 40, planes | IMG_DEPTH), 0);
        copy.x = 10; copy.y = 5;
        image_blit(&copy, &frame);
        make_image(&tile, 13, 7, fmt, 0.5);
        tile.x = 20; tile.y = 9;
        size_t len;
        uint8_t *buf = encode_checked(&tile, fmt, &len);
        for (int keep = 0; keep < 2; keep++) {
            image_blit(&frame, &copy);
            assert_int_equal(rle_decode_into(&frame, buf, len, keep ? RLE_KEEP_BACKGROUND : 0, NULL), 0);
            for (int y = 0; y < 40; y++)
                for (int x = 0; x < 50; x++) {
                    size_t fi = (size_t)y * 50 + (size_t)x;
                    int tx = x + 10 - 20, ty = y + 5 - 9;
                    int inside = tx >= 0 && tx < 13 && ty >= 0 && ty < 7;
                    size_t ti = inside ? (size_t)ty * 13 + (size_t)tx : 0;
                    const image *want = inside && !(keep && ref_is_clear(&tile, fmt, ti)) ? &tile : &copy;
                    size_t wi = want == &tile ? ti : fi;
                    if (fmt != RLE_RGBAF) assert_memory_equal(frame.rgba8 + 4 * fi, want->rgba8 + 4 * wi, 4);
                    if (fmt == RLE_RGBAF) assert_memory_equal(frame.rgbaf + 4 * fi, want->rgbaf + 4 * wi, 16);
                    /* depth is only the stream's in RGBA8_DEPTH; otherwise untouched */
                    const float *wd = fmt == RLE_RGBA8_DEPTH ? want->depth : copy.depth;
                    size_t di = fmt == RLE_RGBA8_DEPTH ? wi : fi;
                    assert_memory_equal(frame.depth + fi, wd + di, 4);
                }
        }
        /* failures leave the frame alone */
        image_blit(&frame, &copy);
        tile.x = 50;               /* 50 + 13 > 10 + 50 */
        size_t len2;
        uint8_t *out2 = encode_checked(&tile, fmt, &len2);
        mural_error e = { 0 };
        assert_int_equal(rle_decode_into(&frame, out2, len2, 0, &e), MURAL_ERANGE);
        assert_true(rle_decode_into(&frame, buf, len - 1, 0, &e) < 0);
        assert_int_equal(rle_decode_into(&frame, buf, len, 8, NULL), MURAL_EINVAL);
        assert_int_equal(memcmp(frame.depth, copy.depth, 50 * 40 * 4), 0);
        if (fmt != RLE_RGBAF) assert_int_equal(memcmp(frame.rgba8, copy.rgba8, 50 * 40 * 4), 0);
        image other;
        assert_int_equal(image_init(&other, 50, 40, fmt == RLE_RGBAF ? IMG_RGBA8 : IMG_RGBAF), 0);
        other.x = 10; other.y = 5;
        assert_int_equal(rle_decode_into(&other, buf, len, 0, NULL), MURAL_EINVAL);
        image_fini(&other);
        mem_free(out2);
        mem_free(buf);
        image_fini(&tile);
        image_fini(&copy);
        image_fini(&frame);
    }
}

static void test_decode_out_of_memory(void **state)
{
    (void)state;
    image im, out;
    make_image(&im, 16, 16, RLE_RGBA8_DEPTH, 0.5);
    size_t len;
    uint8_t *buf = encode_checked(&im, RLE_RGBA8_DEPTH, &len);
    for (long k = 0; k < 2; k++) {
        mem_fail_after(k);
        int rc = rle_decode(buf, len, 0, &out, NULL);
        mem_fail_after(-1);
        assert_int_equal(rc, MURAL_ENOMEM);
        assert_null(out.rgba8);
        assert_null(out.depth);
    }
    mem_free(buf);
    image_fini(&im);
}

/* Every output capacity below the stream length fails cleanly and writes nothing past it
 * (each buffer is allocated at exactly that size, so ASan sees any overrun). */
static void test_encode_every_cap(void **state)
{
    (void)state;
    for (int f = 0; f < 3; f++) {
        image im;
        make_image(&im, 11, 5, FORMATS[f], 0.5);
        for (size_t i = 20; i < 33; i++) set_active(&im, i);      /* one run of 13 */
        size_t len, got;
        uint8_t *ref = encode_checked(&im, FORMATS[f], &len);
        for (size_t cap = 0; cap <= len; cap++) {
            uint8_t *b = mem_alloc(cap ? cap : 1);
            int rc = rle_encode(&im, FORMATS[f], b, cap, &got, NULL);
            assert_int_equal(rc, cap == len ? 0 : MURAL_ERANGE);
            if (!rc) assert_memory_equal(b, ref, len);
            mem_free(b);
        }
        mem_free(ref);
        image_fini(&im);
    }
}

static void test_encode_bad_args(void **state)
{
    (void)state;
    image im;
    uint8_t buf[256];
    size_t len;
    mural_error e = { 0 };
    assert_int_equal(image_init(&im, 4, 4, IMG_RGBA8), 0);
    assert_int_equal(rle_encode(&im, RLE_RGBA8_DEPTH, buf, sizeof buf, &len, &e), MURAL_EINVAL);
    assert_int_equal(rle_encode(&im, RLE_RGBAF, buf, sizeof buf, &len, &e), MURAL_EINVAL);
    assert_int_equal(rle_encode(&im, 0, buf, sizeof buf, &len, &e), MURAL_EINVAL);
    assert_int_equal(rle_encode(&im, RLE_RGBA8, buf, 39, &len, &e), MURAL_ERANGE);
    assert_int_equal(rle_encode(&im, RLE_RGBA8, buf, 40, &len, &e), 0);
    assert_int_equal(len, 40);
    im.x = INT_MAX - 3;            /* x + width would overflow: the decoder would refuse it */
    assert_int_equal(rle_encode(&im, RLE_RGBA8, buf, sizeof buf, &len, &e), MURAL_ERANGE);
    im.x = INT_MIN;                /* negative offsets are fine */
    assert_int_equal(rle_encode(&im, RLE_RGBA8, buf, sizeof buf, &len, &e), 0);
    image out;
    assert_int_equal(rle_decode(buf, len, 0, &out, &e), 0);
    assert_int_equal(out.x, INT_MIN);
    image_fini(&out);
    image_fini(&im);
}

/* ---- byte RLE ------------------------------------------------------------------------ */

static void bytes_roundtrip(const uint8_t *src, size_t n, size_t *enc_len)
{
    size_t cap = rle_bytes_bound(n), len, dlen;
    uint8_t *enc = mem_alloc(cap + 1), *dec = mem_alloc(n + 1);
    assert_int_equal(rle_bytes_encode(src, n, enc, cap, &len), 0);
    assert_true(len <= cap);
    assert_int_equal(rle_bytes_decode(enc, len, dec, n, &dlen, NULL), 0);
    assert_int_equal(dlen, n);
    if (n) assert_memory_equal(dec, src, n);
    if (n) assert_int_equal(rle_bytes_decode(enc, len, dec, n - 1, &dlen, NULL), MURAL_ERANGE);
    *enc_len = len;
    mem_free(enc);
    mem_free(dec);
}

static void test_byte_rle(void **state)
{
    (void)state;
    /* hand-worked example from the format: "aaaab" = repeat 4 'a' (257-4 = 0xFD), literal "b" */
    uint8_t out[16];
    size_t len;
    assert_int_equal(rle_bytes_encode("aaaab", 5, out, sizeof out, &len), 0);
    static const uint8_t want[] = { 0xFD, 'a', 0x00, 'b' };
    assert_int_equal(len, 4);
    assert_memory_equal(out, want, 4);
    assert_int_equal(rle_bytes_encode("ab", 2, out, sizeof out, &len), 0);
    assert_int_equal(len, 3);
    size_t n = 5000;
    uint8_t *src = mem_alloc(n);
    /* worst case: no run of 3 (pairs of equal bytes and alternations) is exactly n + ceil(n/128) */
    for (size_t i = 0; i < n; i++) src[i] = (uint8_t)((i / 2) % 2 ? 'x' : 'y');
    for (size_t m = 0; m <= n; m += (m < 300 ? 1 : 997)) {
        bytes_roundtrip(src, m, &len);
        assert_int_equal(len, m + (m + 127) / 128);
        assert_int_equal(rle_bytes_bound(m), m + (m + 127) / 128);
    }
    for (size_t i = 0; i < n; i++) src[i] = (uint8_t)(rnd() % 3 ? 0 : rnd());
    bytes_roundtrip(src, n, &len);
    assert_true(len <= rle_bytes_bound(n));
    memset(src, 7, n);                   /* 5000 equal bytes: 39 repeats of 128, one of 8 */
    bytes_roundtrip(src, n, &len);
    assert_int_equal(len, 2 * 40);
    /* malformed */
    mural_error e = { 0 };
    size_t dlen;
    uint8_t dst[64];
    static const uint8_t c128[] = { 0x01, 'a', 'b', 0x80, 'c' }, lit[] = { 0x05, 'a', 'b' },
                         rep[] = { 0xFE };
    assert_int_equal(rle_bytes_decode(c128, sizeof c128, dst, sizeof dst, &dlen, &e), MURAL_EFORMAT);
    assert_non_null(strstr(e.msg, "offset 3"));
    assert_int_equal(rle_bytes_decode(lit, sizeof lit, dst, sizeof dst, &dlen, &e), MURAL_ETRUNC);
    assert_int_equal(rle_bytes_decode(rep, sizeof rep, dst, sizeof dst, &dlen, &e), MURAL_ETRUNC);
    mem_free(src);
}

/* ---- zlib stage ---------------------------------------------------------------------- */

static void test_zstage_roundtrip(void **state)
{
    (void)state;
    image im;
    assert_int_equal(image_init(&im, 128, 96, IMG_RGBA8 | IMG_DEPTH), 0);
    draw_disk(&im, RLE_RGBA8_DEPTH);
    size_t len;
    uint8_t *rle = encode_checked(&im, RLE_RGBA8_DEPTH, &len);
    static const int levels[] = { 0, 1, 6, 9, -1 };
    for (size_t k = 0; k < 5; k++) {
        size_t cap = zstage_bound(len), zlen, dlen;
        uint8_t *z = mem_alloc(cap);
        mural_error e = { 0 };
        assert_int_equal(zstage_encode(rle, len, levels[k], z, cap, &zlen, &e), 0);
        if (levels[k] != 0) assert_true(zlen < len);
        void *back;
        assert_int_equal(zstage_decode_alloc(z, zlen, len, &back, &dlen, &e), 0);
        assert_int_equal(dlen, len);
        assert_memory_equal(back, rle, len);
        image out;
        assert_int_equal(rle_decode(back, dlen, 0, &out, NULL), 0);
        assert_true(planes_equal(&im, &out, RLE_RGBA8_DEPTH));
        image_fini(&out);
        mem_free(back);
        if (k == 1) {
            /* every truncation is rejected */
            for (size_t cut = 0; cut < zlen; cut++) {
                uint8_t *dst = mem_alloc(len);
                int rc = zstage_decode(z, cut, dst, len, &dlen, NULL);
                assert_true(rc == MURAL_ETRUNC || rc == MURAL_EFORMAT);
                mem_free(dst);
            }
            /* limit below the declared size: refused */
            assert_int_equal(zstage_decode_alloc(z, zlen, len - 1, &back, &dlen, &e), MURAL_ERANGE);
            assert_null(back);
            uint8_t small[8];
            assert_int_equal(zstage_encode(rle, len, 1, small, sizeof small, &zlen, NULL), MURAL_ERANGE);
        }
        mem_free(z);
    }
    size_t zl;
    uint8_t tiny[64];
    assert_int_equal(zstage_encode("x", 1, 10, tiny, sizeof tiny, &zl, NULL), MURAL_EINVAL);
    mem_free(rle);
    image_fini(&im);
}

static void test_zstage_bomb(void **state)
{
    (void)state;
    size_t n = 4 << 20, zlen, dlen;          /* 4 MiB of zeros deflate to a few KB */
    uint8_t *zeros = mem_calloc(n, 1);
    size_t cap = zstage_bound(n);
    uint8_t *z = mem_alloc(cap);
    assert_int_equal(zstage_encode(zeros, n, 9, z, cap, &zlen, NULL), 0);
    assert_true(zlen < n / 500);
    uint8_t *dst = mem_alloc(1 << 16);
    mural_error e = { 0 };
    /* header honest, limit small: refused before inflating */
    assert_int_equal(zstage_decode(z, zlen, dst, 1 << 16, &dlen, &e), MURAL_ERANGE);
    void *p;
    assert_int_equal(zstage_decode_alloc(z, zlen, 1 << 16, &p, &dlen, &e), MURAL_ERANGE);
    /* header lies low: inflating stops at the declared size */
    uint8_t hdr[8] = { 0, 0, 0, 0, 0, 0, 0x10, 0 };     /* 4096 */
    memcpy(z + 8, hdr, 8);
    assert_int_equal(zstage_decode(z, zlen, dst, 1 << 16, &dlen, &e), MURAL_EFORMAT);
    assert_non_null(strstr(e.msg, "past"));
    /* header claims more than deflate can expand to */
    uint8_t huge[8] = { 0, 0, 0, 2, 0, 0, 0, 0 };      /* 8 GiB from a few KB */
    memcpy(z + 8, huge, 8);
    assert_int_equal(zstage_decode_alloc(z, zlen, (size_t)-1, &p, &dlen, &e), MURAL_EFORMAT);
    /* header claims a little more than there is */
    uint64_t more = n + 1;
    for (int k = 7; k >= 0; k--) { z[8 + k] = (uint8_t)more; more >>= 8; }
    assert_int_equal(zstage_decode_alloc(z, zlen, n + 1, &p, &dlen, &e), MURAL_EFORMAT);
    /* corrupt deflate data */
    uint64_t exact = n;
    for (int k = 7; k >= 0; k--) { z[8 + k] = (uint8_t)exact; exact >>= 8; }
    z[ZSTAGE_HEADER_SIZE + 3] ^= 0x55;
    assert_true(zstage_decode_alloc(z, zlen, n, &p, &dlen, &e) == MURAL_EFORMAT);
    mem_free(dst);
    mem_free(z);
    mem_free(zeros);
}

int main(int argc, char **argv)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_roundtrip_random),
        cmocka_unit_test(test_sparse_disk),
        cmocka_unit_test(test_all_background_and_all_active),
        cmocka_unit_test(test_worst_case_bound),
        cmocka_unit_test(test_every_truncation_rejected),
        cmocka_unit_test(test_random_corruption),
        cmocka_unit_test(test_header_lies),
        cmocka_unit_test(test_run_lies),
        cmocka_unit_test(test_decode_into),
        cmocka_unit_test(test_decode_out_of_memory),
        cmocka_unit_test(test_encode_every_cap),
        cmocka_unit_test(test_encode_bad_args),
        cmocka_unit_test(test_byte_rle),
        cmocka_unit_test(test_zstage_roundtrip),
        cmocka_unit_test(test_zstage_bomb),
    };
    if (argc > 1) cmocka_set_test_filter(argv[1]);
    return cmocka_run_group_tests_name("rle", tests, NULL, NULL);
}
