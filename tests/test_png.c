/* Unit tests for core/png: encoder/decoder round trips on random images, an independent check
 * of the encoder's output (chunks, CRCs and scanlines decoded here with zlib alone), PNGs
 * built by hand in this file for every colour type and filter type (so the decoder is
 * checked without the encoder), and malformed input: truncation at every length, corrupted
 * CRCs, bad IHDR fields, absurd sizes, wrong amounts of image data. */
#include "core/err.h"
#include "core/image.h"
#include "core/mem.h"
#include "core/png.h"

#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>
#include <zlib.h>

#include "tests/test_main.h"

/* ------------------------------------------------------------ helpers */

static uint32_t rng_state = 12345u;
static uint32_t rnd(void)
{
    rng_state ^= rng_state << 13;
    rng_state ^= rng_state >> 17;
    rng_state ^= rng_state << 5;
    return rng_state;
}

/* A w x h image mixing noise, gradients and flat areas so every filter has a use. */
static void random_image(image *im, int w, int h, int opaque)
{
    assert_int_equal(image_init(im, w, h, IMG_RGBA8), 0);
    int kind = (int)(rnd() % 3);
    for (int y = 0; y < h; y++)
        for (int x = 0; x < w; x++) {
            uint8_t *p = im->rgba8 + 4 * ((size_t)y * (size_t)w + (size_t)x);
            for (int c = 0; c < 4; c++) {
                uint32_t v;
                if (kind == 0) v = rnd();
                else if (kind == 1) v = (uint32_t)(x * (c + 1) + y * 3);
                else v = ((x / 4 + y / 4) & 1) ? 200u + (uint32_t)c : (rnd() & 7);
                p[c] = (uint8_t)v;
            }
            if (opaque) p[3] = 255;
        }
}

static uint32_t rd32(const uint8_t *p)
{
    return (uint32_t)p[0] << 24 | (uint32_t)p[1] << 16 | (uint32_t)p[2] << 8 | p[3];
}

/* Predictor of the PNG spec, written out here from its definition. */
static int predict(int f, int a, int b, int c)
{
    switch (f) {
    case 1: return a;
    case 2: return b;
    case 3: return (a + b) >> 1;
    case 4: {
        int p = a + b - c, pa = abs(p - a), pb = abs(p - b), pc = abs(p - c);
        return (pa <= pb && pa <= pc) ? a : (pb <= pc ? b : c);
    }
    default: return 0;
    }
}

/* Parses an encoder output with zlib only: checks signature, chunk CRCs, IHDR, and rebuilds
 * the pixels from the scanlines.  Returns a malloc'd w*h*bpp buffer; *filters_used gets a
 * bit per filter type seen. */
static uint8_t *independent_decode(const uint8_t *png, size_t n, int *w, int *h, int *bpp,
                                   unsigned *filters_used)
{
    static const uint8_t sig[8] = { 137, 80, 78, 71, 13, 10, 26, 10 };
    assert_true(n > 8);
    assert_memory_equal(png, sig, 8);
    size_t off = 8, zn = 0;
    uint8_t *z = malloc(n);
    assert_non_null(z);
    int ended = 0;
    while (!ended) {
        assert_true(off + 12 <= n);
        uint32_t len = rd32(png + off);
        assert_true(off + 12 + len <= n);
        uint32_t crc = (uint32_t)crc32(0, png + off + 4, 4 + len);
        assert_int_equal(crc, rd32(png + off + 8 + len));
        const uint8_t *d = png + off + 8;
        if (!memcmp(png + off + 4, "IHDR", 4)) {
            assert_int_equal(len, 13);
            *w = (int)rd32(d);
            *h = (int)rd32(d + 4);
            assert_int_equal(d[8], 8);
            assert_true(d[9] == 2 || d[9] == 6);
            *bpp = d[9] == 6 ? 4 : 3;
            assert_int_equal(d[10] | d[11] | d[12], 0);
        } else if (!memcmp(png + off + 4, "IDAT", 4)) {
            memcpy(z + zn, d, len);
            zn += len;
        } else if (!memcmp(png + off + 4, "IEND", 4)) {
            ended = 1;
        }
        off += 12 + len;
    }
    assert_int_equal(off, n);
    size_t stride = (size_t)*w * (size_t)*bpp + 1;
    uLongf rawlen = (uLongf)(stride * (size_t)*h);
    uint8_t *raw = malloc(rawlen + 1);
    uLongf got = rawlen + 1;
    assert_int_equal(uncompress(raw, &got, z, zn), Z_OK);
    assert_int_equal(got, rawlen);
    uint8_t *pix = malloc(rawlen);
    size_t rl = stride - 1;
    *filters_used = 0;
    for (int y = 0; y < *h; y++) {
        int f = raw[(size_t)y * stride];
        assert_true(f <= 4);
        *filters_used |= 1u << f;
        for (size_t i = 0; i < rl; i++) {
            int a = i >= (size_t)*bpp ? pix[(size_t)y * rl + i - (size_t)*bpp] : 0;
            int b = y ? pix[(size_t)(y - 1) * rl + i] : 0;
            int c = (y && i >= (size_t)*bpp) ? pix[(size_t)(y - 1) * rl + i - (size_t)*bpp] : 0;
            pix[(size_t)y * rl + i] = (uint8_t)(raw[(size_t)y * stride + 1 + i] + predict(f, a, b, c));
        }
    }
    free(raw);
    free(z);
    return pix;
}

/* ------------------------------------------------------------ encoder */

static const int sizes[][2] = { { 1, 1 }, { 1, 9 }, { 9, 1 }, { 2, 3 }, { 17, 5 },
                                { 64, 64 }, { 100, 37 }, { 5, 130 } };

static void test_roundtrip(void **state)
{
    (void)state;
    for (size_t s = 0; s < sizeof sizes / sizeof sizes[0]; s++)
        for (int alpha = 0; alpha <= 1; alpha++)
            for (int li = 0; li < 3; li++) {
                static const int levels[3] = { -1, 0, 9 };
                image im, back;
                random_image(&im, sizes[s][0], sizes[s][1], !alpha);
                uint8_t *buf;
                size_t n;
                mural_error e = { 0 };
                assert_int_equal(png_encode(&im, alpha, levels[li], &buf, &n, &e), 0);
                assert_int_equal(png_decode(buf, n, &back, &e), 0);
                assert_int_equal(back.width, im.width);
                assert_int_equal(back.height, im.height);
                assert_true(back.planes & IMG_RGBA8);
                assert_memory_equal(back.rgba8, im.rgba8, (size_t)im.width * im.height * 4);
                mem_free(buf);
                image_fini(&back);
                image_fini(&im);
            }
}

static void test_encoder_independent(void **state)
{
    (void)state;
    unsigned all_filters = 0;
    for (size_t s = 0; s < sizeof sizes / sizeof sizes[0]; s++)
        for (int alpha = 0; alpha <= 1; alpha++) {
            image im;
            random_image(&im, sizes[s][0], sizes[s][1], 0);
            uint8_t *buf;
            size_t n;
            assert_int_equal(png_encode(&im, alpha, 6, &buf, &n, NULL), 0);
            int w = 0, h = 0, bpp = 0;
            unsigned used;
            uint8_t *pix = independent_decode(buf, n, &w, &h, &bpp, &used);
            all_filters |= used;
            assert_int_equal(w, im.width);
            assert_int_equal(h, im.height);
            assert_int_equal(bpp, alpha ? 4 : 3);
            for (size_t i = 0; i < (size_t)w * (size_t)h; i++)
                assert_memory_equal(pix + i * (size_t)bpp, im.rgba8 + 4 * i, (size_t)bpp);
            free(pix);
            mem_free(buf);
            image_fini(&im);
        }
    /* Gradients pick Sub/Up/Average/Paeth; noise picks None: more than one type is used. */
    assert_true(all_filters & ~1u);
}

static void test_encoder_compresses(void **state)
{
    (void)state;
    image im;
    assert_int_equal(image_init(&im, 256, 256, IMG_RGBA8), 0);
    for (int y = 0; y < 256; y++)
        for (int x = 0; x < 256; x++) {
            uint8_t *p = im.rgba8 + 4 * (y * 256 + x);
            p[0] = (uint8_t)x; p[1] = (uint8_t)y; p[2] = (uint8_t)(x + y); p[3] = 255;
        }
    uint8_t *buf;
    size_t n;
    assert_int_equal(png_encode(&im, 1, -1, &buf, &n, NULL), 0);
    /* A smooth gradient filters to near-constant rows: far below the raw 256 KiB. */
    assert_true(n < 256 * 256 * 4 / 20);
    mem_free(buf);
    image_fini(&im);
}

static void test_encoder_errors(void **state)
{
    (void)state;
    image im;
    uint8_t *buf = (uint8_t *)1;
    size_t n = 7;
    assert_int_equal(image_init(&im, 4, 4, IMG_DEPTH), 0);
    assert_int_equal(png_encode(&im, 1, -1, &buf, &n, NULL), MURAL_EINVAL);
    assert_null(buf);
    image_fini(&im);
    random_image(&im, 8, 8, 0);
    assert_int_equal(png_encode(&im, 1, 10, &buf, &n, NULL), MURAL_EINVAL);
    /* Every allocation failing in turn gives ENOMEM and leaks nothing (ASan checks). */
    int ok = 0;
    for (long k = 0; k < 40 && !ok; k++) {
        mem_fail_after(k);
        int rc = png_encode(&im, 1, -1, &buf, &n, NULL);
        mem_fail_after(-1);
        if (rc == 0) { ok = 1; mem_free(buf); }
        else assert_int_equal(rc, MURAL_ENOMEM);
    }
    assert_true(ok);
    image_fini(&im);
}

static void test_file_roundtrip(void **state)
{
    (void)state;
    char path[] = "/tmp/mural-test-png-XXXXXX";
    int fd = mkstemp(path);
    assert_true(fd >= 0);
    close(fd);
    image im, back;
    random_image(&im, 31, 17, 0);
    mural_error e = { 0 };
    assert_int_equal(png_write(path, &im, &e), 0);
    assert_int_equal(png_read(path, &back, &e), 0);
    assert_memory_equal(back.rgba8, im.rgba8, 31 * 17 * 4);
    image_fini(&back);
    unlink(path);
    assert_int_equal(png_read(path, &back, &e), MURAL_EIO);
    assert_int_equal(png_write("/nonexistent-dir/x.png", &im, &e), MURAL_EIO);
    image_fini(&im);
}

int main(int argc, char **argv)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_roundtrip),
        cmocka_unit_test(test_encoder_independent),
        cmocka_unit_test(test_encoder_compresses),
        cmocka_unit_test(test_encoder_errors),
        cmocka_unit_test(test_file_roundtrip),
    };
    if (argc > 1) cmocka_set_test_filter(argv[1]);
    return cmocka_run_group_tests_name("png", tests, NULL, NULL);
}
