/* Unit tests for core/ppm: P6 round trips on random images, headers written by hand (comments
 * in every legal place, every kind of whitespace), P5 and 16-bit samples scaled with the
 * rounding formula computed here in floating point, the depth writer, and malformed input:
 * truncation at every length, bad magic, bad numbers, absurd sizes, samples above maxval. */
#include "core/err.h"
#include "core/image.h"
#include "core/mem.h"
#include "core/ppm.h"

#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

#include "tests/test_main.h"

static uint32_t rng_state = 987654321u;
static uint32_t rnd(void)
{
    rng_state ^= rng_state << 13;
    rng_state ^= rng_state >> 17;
    rng_state ^= rng_state << 5;
    return rng_state;
}

/* header text followed by n raw bytes, as one malloc'd buffer */
static uint8_t *make(const char *hdr, const uint8_t *raster, size_t n, size_t *len)
{
    size_t h = strlen(hdr);
    uint8_t *b = malloc(h + n + 1);
    assert_non_null(b);
    memcpy(b, hdr, h);
    if (n) memcpy(b + h, raster, n);
    *len = h + n;
    return b;
}

static int decode_str(const char *hdr, const uint8_t *raster, size_t n, image *out,
                      mural_error *e)
{
    size_t len;
    uint8_t *b = make(hdr, raster, n, &len);
    err_clear(e);
    int rc = ppm_decode(b, len, out, e);
    if (rc) assert_null(out->rgba8);
    free(b);
    return rc;
}

static void test_roundtrip(void **state)
{
    (void)state;
    static const int sizes[][2] = { { 1, 1 }, { 1, 5 }, { 5, 1 }, { 3, 2 }, { 64, 17 } };
    for (size_t s = 0; s < sizeof sizes / sizeof sizes[0]; s++) {
        image im, back;
        assert_int_equal(image_init(&im, sizes[s][0], sizes[s][1], IMG_RGBA8), 0);
        size_t n = (size_t)im.width * (size_t)im.height;
        for (size_t i = 0; i < 4 * n; i++) im.rgba8[i] = (uint8_t)rnd();
        uint8_t *buf;
        size_t len;
        mural_error e = { 0 };
        assert_int_equal(ppm_encode(&im, &buf, &len, &e), 0);
        char hdr[64];
        int hn = snprintf(hdr, sizeof hdr, "P6\n%d %d\n255\n", im.width, im.height);
        assert_int_equal(len, (size_t)hn + 3 * n);
        assert_memory_equal(buf, hdr, (size_t)hn);
        assert_int_equal(ppm_decode(buf, len, &back, &e), 0);
        assert_int_equal(back.width, im.width);
        assert_int_equal(back.height, im.height);
        for (size_t i = 0; i < n; i++) {
            assert_memory_equal(back.rgba8 + 4 * i, im.rgba8 + 4 * i, 3);
            assert_int_equal(back.rgba8[4 * i + 3], 255);
        }
        mem_free(buf);
        image_fini(&back);
        image_fini(&im);
    }
}

static void test_file_roundtrip(void **state)
{
    (void)state;
    char path[] = "/tmp/mural-test-ppm-XXXXXX";
    int fd = mkstemp(path);
    assert_true(fd >= 0);
    close(fd);
    image im, back;
    assert_int_equal(image_init(&im, 7, 3, IMG_RGBA8), 0);
    for (int i = 0; i < 7 * 3 * 4; i++) im.rgba8[i] = (uint8_t)rnd();
    mural_error e = { 0 };
    assert_int_equal(ppm_write(path, &im, &e), 0);
    assert_int_equal(ppm_read(path, &back, &e), 0);
    for (int i = 0; i < 21; i++) assert_memory_equal(back.rgba8 + 4 * i, im.rgba8 + 4 * i, 3);
    image_fini(&back);
    unlink(path);
    assert_int_equal(ppm_read(path, &back, &e), MURAL_EIO);
    assert_int_equal(ppm_write("/nonexistent-dir/x.ppm", &im, &e), MURAL_EIO);
    image_fini(&im);
    assert_int_equal(image_init(&im, 2, 2, IMG_DEPTH), 0);
    assert_int_equal(ppm_write(path, &im, &e), MURAL_EINVAL);
    image_fini(&im);
    assert_int_equal(image_init(&im, 2, 2, IMG_RGBA8), 0);
    assert_int_equal(pgm_write_depth(path, &im, &e), MURAL_EINVAL);
    image_fini(&im);
}

static void test_headers(void **state)
{
    (void)state;
    const uint8_t rgb[6] = { 1, 2, 3, 250, 251, 252 };
    static const char *const ok[] = {
        "P6\n2 1\n255\n",
        "P6 2 1 255 ",
        "P6\t2\t1\t255\t",
        "P6\r\n2\r\n1\r\n255\r",
        "P6\v2\f1\n255\n",
        "P6\n# a comment\n2 1\n# another\n255\n",
        "P6#right after the magic\n2#after width\n1 #x\n255\n",
        "P6\n2 1\n255#comment ends the header\n",
        "P6\n2 1\n255#cr also ends it\r",
        "P6\n\n\n   2    1   \n\n255\n",
        "P6\n0002 01 0255\n",
    };
    for (size_t i = 0; i < sizeof ok / sizeof ok[0]; i++) {
        image im;
        mural_error e;
        int rc = decode_str(ok[i], rgb, 6, &im, &e);
        if (rc) fail_msg("header %zu: rc %d: %s", i, rc, e.msg);
        assert_int_equal(im.width, 2);
        assert_int_equal(im.height, 1);
        const uint8_t want[8] = { 1, 2, 3, 255, 250, 251, 252, 255 };
        assert_memory_equal(im.rgba8, want, 8);
        image_fini(&im);
    }
    /* "\r\n" after maxval: only the CR is the separator, the LF is the first sample */
    image im;
    mural_error e;
    assert_int_equal(decode_str("P5\n1 1\n255\r\n", NULL, 0, &im, &e), 0);
    assert_int_equal(im.rgba8[0], '\n');
    image_fini(&im);
    /* trailing bytes after the raster are ignored */
    assert_int_equal(decode_str("P5 1 1 255 xyz", NULL, 0, &im, &e), 0);
    assert_int_equal(im.rgba8[0], 'x');
    image_fini(&im);
}

static void test_grey_and_16bit(void **state)
{
    (void)state;
    image im;
    mural_error e;
    const uint8_t g[3] = { 0, 128, 255 };
    assert_int_equal(decode_str("P5\n3 1\n255\n", g, 3, &im, &e), 0);
    for (int i = 0; i < 3; i++) {
        assert_int_equal(im.rgba8[4 * i], g[i]);
        assert_int_equal(im.rgba8[4 * i + 1], g[i]);
        assert_int_equal(im.rgba8[4 * i + 2], g[i]);
        assert_int_equal(im.rgba8[4 * i + 3], 255);
    }
    image_fini(&im);
    /* Every sample value for several maxvals, expected = floor(255 v / maxval + 0.5). */
    static const unsigned maxvals[] = { 1, 2, 3, 15, 100, 254, 256, 257, 1000, 4095, 65535 };
    for (size_t m = 0; m < sizeof maxvals / sizeof maxvals[0]; m++) {
        /* values 0..mv laid out 256 per row (the width limit), padded with zeros */
        unsigned mv = maxvals[m], w = mv + 1 < 256 ? mv + 1 : 256, h = (mv + w) / w;
        unsigned n = w * h, bps = mv > 255 ? 2 : 1;
        uint8_t *raster = calloc((size_t)n * bps, 1);
        for (unsigned v = 0; v <= mv; v++) {
            if (bps == 2) { raster[2 * v] = (uint8_t)(v >> 8); raster[2 * v + 1] = (uint8_t)v; }
            else raster[v] = (uint8_t)v;
        }
        char hdr[64];
        snprintf(hdr, sizeof hdr, "P5\n%u %u\n%u\n", w, h, mv);
        assert_int_equal(decode_str(hdr, raster, (size_t)n * bps, &im, &e), 0);
        for (unsigned v = 0; v <= mv; v++) {
            int want = (int)floor(255.0 * v / mv + 0.5);
            if (im.rgba8[4 * v] != want)
                fail_msg("maxval %u sample %u: got %d want %d", mv, v, im.rgba8[4 * v], want);
        }
        image_fini(&im);
        free(raster);
    }
    /* 16-bit RGB, big-endian: 0x8000 -> 128, 0x0101 -> 1, 0xffff -> 255 */
    const uint8_t rgb16[6] = { 0x80, 0x00, 0x01, 0x01, 0xff, 0xff };
    assert_int_equal(decode_str("P6\n1 1\n65535\n", rgb16, 6, &im, &e), 0);
    assert_int_equal(im.rgba8[0], 128);
    assert_int_equal(im.rgba8[1], 1);
    assert_int_equal(im.rgba8[2], 255);
    image_fini(&im);
    /* a sample above maxval */
    const uint8_t big[2] = { 0x03, 0xe9 };
    assert_int_equal(decode_str("P5\n1 1\n1000\n", big, 2, &im, &e), MURAL_EFORMAT);
    assert_non_null(strstr(e.msg, "exceeds maxval"));
    const uint8_t b8[3] = { 5, 6, 7 };
    assert_int_equal(decode_str("P5\n3 1\n6\n", b8, 3, &im, &e), MURAL_EFORMAT);
    assert_non_null(strstr(e.msg, "byte 11"));
}

static void test_malformed(void **state)
{
    (void)state;
    image im;
    mural_error e;
    const uint8_t px[12] = { 0 };
    static const struct { const char *hdr; int rc; } cases[] = {
        { "P3\n1 1\n255\n", MURAL_EFORMAT },       /* ASCII variants are not supported */
        { "P7\n1 1\n255\n", MURAL_EFORMAT },
        { "XY\n1 1\n255\n", MURAL_EFORMAT },
        { "Q", MURAL_EFORMAT },
        { "P61 1 255\n", MURAL_EFORMAT },
        { "P6\n-1 1\n255\n", MURAL_EFORMAT },
        { "P6\n1x 1\n255\n", MURAL_EFORMAT },
        { "P6\n1 1\n2a5\n", MURAL_EFORMAT },
        { "P6\n1 1\n0\n", MURAL_EFORMAT },
        { "P6\n1 1\n65536\n", MURAL_EFORMAT },
        { "P6\n0 1\n255\n", MURAL_ERANGE },
        { "P6\n1 0\n255\n", MURAL_ERANGE },
        { "P6\n32769 1\n255\n", MURAL_ERANGE },
        { "P6\n100000 100000\n255\n", MURAL_ERANGE },
        { "P6\n32768 32768\n255\n", MURAL_ERANGE },
        { "P6\n99999999999999999999 1\n255\n", MURAL_ERANGE },
        { "P6\n1 1\n99999999999999999999\n", MURAL_ERANGE },
    };
    for (size_t i = 0; i < sizeof cases / sizeof cases[0]; i++) {
        mem_fail_after(0);   /* nothing may be allocated before the header is validated */
        int rc = decode_str(cases[i].hdr, px, sizeof px, &im, &e);
        mem_fail_after(-1);
        if (rc != cases[i].rc) fail_msg("case %zu: rc %d want %d (%s)", i, rc, cases[i].rc, e.msg);
        assert_true(e.msg[0] != '\0');
    }
    /* a good header gets as far as allocating */
    mem_fail_after(0);
    assert_int_equal(decode_str("P6\n2 2\n255\n", px, 12, &im, &e), MURAL_ENOMEM);
    mem_fail_after(-1);
    assert_int_equal(decode_str("P6\n1 1\n2a5\n", px, 3, &im, &e), MURAL_EFORMAT);
    assert_non_null(strstr(e.msg, "byte 8"));
}

static void test_truncated_everywhere(void **state)
{
    (void)state;
    static const char *const hdrs[] = { "P6\n# c\n3 2\n255\n", "P5 3 2 65535#x\n",
                                        "P6\r\n3\t2 #comment\n255\n" };
    for (size_t h = 0; h < 3; h++) {
        int ch = hdrs[h][1] == '6' ? 3 : 1, bps = strstr(hdrs[h], "65535") ? 2 : 1;
        size_t n = (size_t)(6 * ch * bps), len;
        uint8_t raster[36];
        for (size_t i = 0; i < n; i++) raster[i] = (uint8_t)(i * 7);
        uint8_t *b = make(hdrs[h], raster, n, &len);
        image im;
        mural_error e;
        assert_int_equal(ppm_decode(b, len, &im, &e), 0);
        image_fini(&im);
        for (size_t cut = 0; cut < len; cut++) {
            int rc = ppm_decode(b, cut, &im, &e);
            if (rc != MURAL_ETRUNC) fail_msg("hdr %zu cut %zu: rc %d (%s)", h, cut, rc, e.msg);
            assert_null(im.rgba8);
        }
        free(b);
    }
}

static void test_depth_writer(void **state)
{
    (void)state;
    char path[] = "/tmp/mural-test-pgm-XXXXXX";
    int fd = mkstemp(path);
    assert_true(fd >= 0);
    close(fd);
    image im, back;
    assert_int_equal(image_init(&im, 3, 2, IMG_DEPTH), 0);
    const float d[6] = { 0.0f, 1.0f, 0.25f, NAN, -3.0f, 7.0f };
    const int want[6] = { 0, 255, 64, 255, 0, 255 };   /* round(255 d), clamped, NaN far */
    memcpy(im.depth, d, sizeof d);
    mural_error e;
    assert_int_equal(pgm_write_depth(path, &im, &e), 0);
    FILE *f = fopen(path, "rb");
    char hdr[16] = { 0 };
    assert_int_equal(fread(hdr, 1, 11, f), 11);
    fclose(f);
    assert_string_equal(hdr, "P5\n3 2\n255\n");
    assert_int_equal(ppm_read(path, &back, &e), 0);
    for (int i = 0; i < 6; i++) assert_int_equal(back.rgba8[4 * i], want[i]);
    image_fini(&back);
    image_fini(&im);
    unlink(path);
}

static void test_nomem(void **state)
{
    (void)state;
    image im, back;
    assert_int_equal(image_init(&im, 9, 4, IMG_RGBA8), 0);
    uint8_t *buf;
    size_t len;
    mem_fail_after(0);
    assert_int_equal(ppm_encode(&im, &buf, &len, NULL), MURAL_ENOMEM);
    mem_fail_after(-1);
    assert_int_equal(ppm_encode(&im, &buf, &len, NULL), 0);
    mem_fail_after(0);
    assert_int_equal(ppm_decode(buf, len, &back, NULL), MURAL_ENOMEM);
    mem_fail_after(-1);
    assert_null(back.rgba8);
    mem_free(buf);
    image_fini(&im);
}

int main(int argc, char **argv)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_roundtrip),
        cmocka_unit_test(test_file_roundtrip),
        cmocka_unit_test(test_headers),
        cmocka_unit_test(test_grey_and_16bit),
        cmocka_unit_test(test_malformed),
        cmocka_unit_test(test_truncated_everywhere),
        cmocka_unit_test(test_depth_writer),
        cmocka_unit_test(test_nomem),
    };
    if (argc > 1) cmocka_set_test_filter(argv[1]);
    return cmocka_run_group_tests_name("ppm", tests, NULL, NULL);
}
