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
            for (int li = 0; li < 4; li++) {
                static const int levels[4] = { -1, 0, 1, 9 };   /* 1: the fast path */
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

/* ------------------------------------------------------------ hand-built PNGs */

typedef struct bytes { uint8_t *p; size_t n; } bytes;

static void put(bytes *b, const void *d, size_t n)
{
    b->p = realloc(b->p, b->n + n + 1);
    assert_non_null(b->p);
    if (n) memcpy(b->p + b->n, d, n);
    b->n += n;
}

static void chunk(bytes *b, const char *type, const uint8_t *d, uint32_t n)
{
    uint8_t hdr[8], crc[4];
    hdr[0] = (uint8_t)(n >> 24); hdr[1] = (uint8_t)(n >> 16); hdr[2] = (uint8_t)(n >> 8);
    hdr[3] = (uint8_t)n;
    memcpy(hdr + 4, type, 4);
    uLong c = crc32(0, (const Bytef *)type, 4);
    if (n) c = crc32(c, d, n);
    crc[0] = (uint8_t)(c >> 24); crc[1] = (uint8_t)(c >> 16); crc[2] = (uint8_t)(c >> 8);
    crc[3] = (uint8_t)c;
    put(b, hdr, 8);
    put(b, d, n);
    put(b, crc, 4);
}

static void start(bytes *b, uint32_t w, uint32_t h, int depth, int ctype, int comp, int filt,
                  int il)
{
    static const uint8_t sig[8] = { 137, 80, 78, 71, 13, 10, 26, 10 };
    b->p = NULL;
    b->n = 0;
    put(b, sig, 8);
    uint8_t d[13];
    d[0] = (uint8_t)(w >> 24); d[1] = (uint8_t)(w >> 16); d[2] = (uint8_t)(w >> 8); d[3] = (uint8_t)w;
    d[4] = (uint8_t)(h >> 24); d[5] = (uint8_t)(h >> 16); d[6] = (uint8_t)(h >> 8); d[7] = (uint8_t)h;
    d[8] = (uint8_t)depth; d[9] = (uint8_t)ctype; d[10] = (uint8_t)comp; d[11] = (uint8_t)filt;
    d[12] = (uint8_t)il;
    chunk(b, "IHDR", d, 13);
}

/* Filters samples (w*h pixels of ch bytes) into scanlines; row y uses filter
 * (filter < 5 ? filter : y % 5).  Returns a malloc'd buffer of *n bytes. */
static uint8_t *scanlines(const uint8_t *s, int w, int h, int ch, int filter, size_t *n)
{
    size_t rl = (size_t)w * (size_t)ch;
    uint8_t *out = malloc((rl + 1) * (size_t)h);
    assert_non_null(out);
    for (int y = 0; y < h; y++) {
        int f = filter < 5 ? filter : y % 5;
        uint8_t *o = out + (size_t)y * (rl + 1);
        const uint8_t *cur = s + (size_t)y * rl, *up = y ? cur - rl : NULL;
        o[0] = (uint8_t)f;
        for (size_t i = 0; i < rl; i++) {
            int a = i >= (size_t)ch ? cur[i - (size_t)ch] : 0;
            int b = up ? up[i] : 0, c = (up && i >= (size_t)ch) ? up[i - (size_t)ch] : 0;
            o[1 + i] = (uint8_t)(cur[i] - predict(f, a, b, c));
        }
    }
    *n = (rl + 1) * (size_t)h;
    return out;
}

static void idat_of(bytes *b, const uint8_t *raw, size_t n)
{
    uLongf zn = compressBound((uLong)n);
    uint8_t *z = malloc(zn);
    assert_int_equal(compress2(z, &zn, raw, (uLong)n, 9), Z_OK);
    chunk(b, "IDAT", z, (uint32_t)zn);
    free(z);
}

static void iend(bytes *b) { chunk(b, "IEND", NULL, 0); }

static int decode(const bytes *b, image *out, mural_error *e)
{
    err_clear(e);
    int rc = png_decode(b->p, b->n, out, e);
    if (rc == 0) assert_true(out->rgba8 != NULL);
    else assert_null(out->rgba8);
    return rc;
}

static void test_decode_handmade(void **state)
{
    (void)state;
    static const int ctypes[5] = { 0, 2, 3, 4, 6 }, chans[7] = { 1, 0, 3, 1, 2, 0, 4 };
    const int w = 7, h = 6, npal = 13, ntrns = 5;
    uint8_t pal[3 * 13], trns[5];
    for (int i = 0; i < 3 * npal; i++) pal[i] = (uint8_t)rnd();
    for (int i = 0; i < ntrns; i++) trns[i] = (uint8_t)(i * 50);
    for (int ci = 0; ci < 5; ci++)
        for (int filter = 0; filter <= 5; filter++) {
            int ct = ctypes[ci], ch = chans[ct];
            uint8_t s[7 * 6 * 4], want[7 * 6 * 4];
            for (int i = 0; i < w * h; i++) {
                uint8_t *p = s + i * ch, *q = want + 4 * i;
                for (int c = 0; c < ch; c++)
                    p[c] = (uint8_t)(ct == 3 ? rnd() % npal : (i % 3 ? rnd() : (uint32_t)i * 9));
                switch (ct) {
                case 0: q[0] = q[1] = q[2] = p[0]; q[3] = 255; break;
                case 2: q[0] = p[0]; q[1] = p[1]; q[2] = p[2]; q[3] = 255; break;
                case 3:
                    memcpy(q, pal + 3 * p[0], 3);
                    q[3] = p[0] < ntrns ? trns[p[0]] : 255;
                    break;
                case 4: q[0] = q[1] = q[2] = p[0]; q[3] = p[1]; break;
                default: memcpy(q, p, 4); break;
                }
            }
            bytes b;
            start(&b, (uint32_t)w, (uint32_t)h, 8, ct, 0, 0, 0);
            chunk(&b, "tEXt", (const uint8_t *)"Comment\0hand made", 17);
            if (ct == 3) {
                chunk(&b, "PLTE", pal, 3 * npal);
                chunk(&b, "tRNS", trns, ntrns);
            }
            size_t n;
            uint8_t *raw = scanlines(s, w, h, ch, filter, &n);
            idat_of(&b, raw, n);
            iend(&b);
            image im;
            mural_error e;
            assert_int_equal(decode(&b, &im, &e), 0);
            assert_int_equal(im.width, w);
            assert_int_equal(im.height, h);
            assert_memory_equal(im.rgba8, want, (size_t)w * h * 4);
            image_fini(&im);
            free(raw);
            free(b.p);
        }
}

static void test_decode_colour_key_and_split_idat(void **state)
{
    (void)state;
    /* RGB with a tRNS colour key: exactly the key colour becomes transparent. */
    uint8_t s[4 * 3] = { 10, 20, 30, 10, 20, 31, 10, 20, 30, 0, 0, 0 };
    bytes b;
    start(&b, 2, 2, 8, 2, 0, 0, 0);
    uint8_t key[6] = { 0, 10, 0, 20, 0, 30 };
    chunk(&b, "tRNS", key, 6);
    size_t n;
    uint8_t *raw = scanlines(s, 2, 2, 3, 5, &n);
    /* zlib stream split over one IDAT per byte */
    uLongf zn = compressBound((uLong)n);
    uint8_t *z = malloc(zn);
    assert_int_equal(compress2(z, &zn, raw, (uLong)n, 9), Z_OK);
    for (uLongf i = 0; i < zn; i++) chunk(&b, "IDAT", z + i, 1);
    iend(&b);
    image im;
    mural_error e;
    assert_int_equal(decode(&b, &im, &e), 0);
    assert_int_equal(im.rgba8[3], 0);
    assert_int_equal(im.rgba8[7], 255);
    assert_int_equal(im.rgba8[11], 0);
    assert_int_equal(im.rgba8[15], 255);
    assert_int_equal(im.rgba8[4], 10);
    assert_int_equal(im.rgba8[5], 20);
    assert_int_equal(im.rgba8[6], 31);
    image_fini(&im);
    free(b.p);
    /* Grey with a key of 7 */
    uint8_t g[3] = { 7, 8, 7 };
    start(&b, 3, 1, 8, 0, 0, 0, 0);
    chunk(&b, "tRNS", (const uint8_t[]){ 0, 7 }, 2);
    free(raw);
    raw = scanlines(g, 3, 1, 1, 0, &n);
    idat_of(&b, raw, n);
    iend(&b);
    assert_int_equal(decode(&b, &im, &e), 0);
    assert_int_equal(im.rgba8[3], 0);
    assert_int_equal(im.rgba8[7], 255);
    assert_int_equal(im.rgba8[8], 7);
    image_fini(&im);
    free(b.p);
    free(raw);
    free(z);
}

/* A small valid palette PNG, used as the base for the malformed-input tests. */
static void valid_png(bytes *b)
{
    uint8_t s[5 * 4];
    for (int i = 0; i < 20; i++) s[i] = (uint8_t)(i % 3);
    start(b, 5, 4, 8, 3, 0, 0, 0);
    chunk(b, "PLTE", (const uint8_t[]){ 255, 0, 0, 0, 255, 0, 0, 0, 255 }, 9);
    size_t n;
    uint8_t *raw = scanlines(s, 5, 4, 1, 5, &n);
    idat_of(b, raw, n);
    free(raw);
    iend(b);
}

static void test_truncated_everywhere(void **state)
{
    (void)state;
    bytes b;
    valid_png(&b);
    image im;
    mural_error e;
    assert_int_equal(decode(&b, &im, &e), 0);
    image_fini(&im);
    size_t full = b.n;
    for (size_t len = 0; len < full; len++) {
        b.n = len;
        int rc = decode(&b, &im, &e);
        if (rc != MURAL_ETRUNC) fail_msg("length %zu: rc %d (%s)", len, rc, e.msg);
    }
    free(b.p);
    /* The encoder's output too (RGBA, several IDATs are not needed for this) */
    image src;
    random_image(&src, 9, 7, 0);
    uint8_t *buf;
    size_t n;
    assert_int_equal(png_encode(&src, 1, -1, &buf, &n, NULL), 0);
    for (size_t len = 0; len < n; len++)
        assert_int_equal(png_decode(buf, len, &im, &e), MURAL_ETRUNC);
    mem_free(buf);
    image_fini(&src);
}

static void test_bad_crc(void **state)
{
    (void)state;
    bytes b;
    valid_png(&b);
    image im;
    mural_error e;
    /* Walk the chunks; corrupt each CRC and one byte of each chunk's type/data. */
    size_t off = 8;
    int chunks = 0;
    while (off < b.n) {
        uint32_t len = rd32(b.p + off);
        size_t at[2] = { off + 8 + len, off + 4 + (len ? 4 + len / 2 : 1) };
        for (int k = 0; k < 2; k++) {
            b.p[at[k]] ^= 0x01;
            assert_int_equal(decode(&b, &im, &e), MURAL_EFORMAT);
            assert_non_null(strstr(e.msg, "CRC"));
            b.p[at[k]] ^= 0x01;
        }
        chunks++;
        off += 12 + len;
    }
    assert_int_equal(chunks, 4);
    assert_int_equal(decode(&b, &im, &e), 0);
    image_fini(&im);
    /* Not a PNG at all */
    b.p[1] = 'Q';
    assert_int_equal(decode(&b, &im, &e), MURAL_EFORMAT);
    assert_non_null(strstr(e.msg, "byte 0"));
    free(b.p);
}

static int ihdr_only(uint32_t w, uint32_t h, int depth, int ct, int comp, int filt, int il,
                     mural_error *e)
{
    bytes b;
    start(&b, w, h, depth, ct, comp, filt, il);
    /* a tiny plausible IDAT and IEND so only IHDR can be at fault */
    uint8_t raw[2] = { 0, 0 };
    idat_of(&b, raw, 2);
    iend(&b);
    image im;
    mem_fail_after(0);    /* nothing may be allocated before IHDR is validated */
    int rc = decode(&b, &im, e);
    mem_fail_after(-1);
    free(b.p);
    return rc;
}

static void test_bad_ihdr(void **state)
{
    (void)state;
    mural_error e;
    assert_int_equal(ihdr_only(1, 1, 16, 6, 0, 0, 0, &e), MURAL_EUNSUP);
    assert_int_equal(ihdr_only(1, 1, 16, 0, 0, 0, 0, &e), MURAL_EUNSUP);
    assert_int_equal(ihdr_only(1, 1, 4, 3, 0, 0, 0, &e), MURAL_EUNSUP);
    assert_int_equal(ihdr_only(1, 1, 1, 0, 0, 0, 0, &e), MURAL_EUNSUP);
    assert_int_equal(ihdr_only(1, 1, 16, 3, 0, 0, 0, &e), MURAL_EFORMAT);  /* not a PNG depth */
    assert_int_equal(ihdr_only(1, 1, 4, 2, 0, 0, 0, &e), MURAL_EFORMAT);
    assert_int_equal(ihdr_only(1, 1, 3, 0, 0, 0, 0, &e), MURAL_EFORMAT);
    assert_int_equal(ihdr_only(1, 1, 8, 1, 0, 0, 0, &e), MURAL_EFORMAT);
    assert_int_equal(ihdr_only(1, 1, 8, 5, 0, 0, 0, &e), MURAL_EFORMAT);
    assert_int_equal(ihdr_only(1, 1, 8, 7, 0, 0, 0, &e), MURAL_EFORMAT);
    assert_int_equal(ihdr_only(1, 1, 8, 6, 1, 0, 0, &e), MURAL_EUNSUP);
    assert_int_equal(ihdr_only(1, 1, 8, 6, 0, 1, 0, &e), MURAL_EUNSUP);
    assert_int_equal(ihdr_only(1, 1, 8, 6, 0, 0, 1, &e), MURAL_EUNSUP);
    assert_non_null(strstr(e.msg, "interlace"));
    assert_int_equal(ihdr_only(0, 1, 8, 6, 0, 0, 0, &e), MURAL_EFORMAT);
    assert_int_equal(ihdr_only(1, 0, 8, 6, 0, 0, 0, &e), MURAL_EFORMAT);
    assert_int_equal(ihdr_only(0x80000000u, 1, 8, 6, 0, 0, 0, &e), MURAL_EFORMAT);
    /* Absurd but well-formed sizes are refused before anything is allocated (the
     * countdown allocator is at 0 inside ihdr_only, so an allocation would give ENOMEM). */
    assert_int_equal(ihdr_only(100000, 100000, 8, 6, 0, 0, 0, &e), MURAL_ERANGE);
    assert_int_equal(ihdr_only(32768, 32768, 8, 2, 0, 0, 0, &e), MURAL_ERANGE);
    assert_int_equal(ihdr_only(0x7fffffffu, 0x7fffffffu, 8, 0, 0, 0, 0, &e), MURAL_ERANGE);
    /* ... whereas a fine size gets as far as allocating */
    assert_int_equal(ihdr_only(1, 1, 8, 0, 0, 0, 0, &e), MURAL_ENOMEM);
    /* IHDR of the wrong length */
    bytes b;
    start(&b, 1, 1, 8, 0, 0, 0, 0);
    b.n -= 25;
    chunk(&b, "IHDR", (const uint8_t[14]){ 0, 0, 0, 1, 0, 0, 0, 1, 8 }, 14);
    iend(&b);
    image im;
    assert_int_equal(decode(&b, &im, &e), MURAL_EFORMAT);
    free(b.p);
}

/* A w x h RGB image whose IDAT holds `rows` rows of scanlines plus `extra` bytes. */
static int wrong_size(int w, int h, int rows, int extra, mural_error *e)
{
    size_t rl = (size_t)w * 3 + 1, n = rl * (size_t)rows + (size_t)(extra > 0 ? extra : 0);
    if (extra < 0) n -= (size_t)-extra;
    uint8_t *raw = calloc(n + 1, 1);
    bytes b;
    start(&b, (uint32_t)w, (uint32_t)h, 8, 2, 0, 0, 0);
    idat_of(&b, raw, n);
    iend(&b);
    image im;
    int rc = decode(&b, &im, e);
    if (rc == 0) image_fini(&im);
    free(raw);
    free(b.p);
    return rc;
}

static void test_wrong_idat_size(void **state)
{
    (void)state;
    mural_error e;
    assert_int_equal(wrong_size(6, 5, 5, 0, &e), 0);
    assert_int_equal(wrong_size(6, 5, 4, 0, &e), MURAL_EFORMAT);
    assert_int_equal(wrong_size(6, 5, 5, -1, &e), MURAL_EFORMAT);
    assert_int_equal(wrong_size(6, 5, 5, 1, &e), MURAL_EFORMAT);
    assert_non_null(strstr(e.msg, "more than"));
    assert_int_equal(wrong_size(6, 5, 6, 0, &e), MURAL_EFORMAT);
    assert_int_equal(wrong_size(6, 5, 500, 0, &e), MURAL_EFORMAT);
    assert_int_equal(wrong_size(1, 1, 1, -4, &e), MURAL_EFORMAT);   /* empty zlib stream */

    /* A zlib stream cut short (no end marker) inside a complete file */
    uint8_t raw[16] = { 0 };
    bytes b;
    start(&b, 5, 1, 8, 2, 0, 0, 0);
    uLongf zn = compressBound(16);
    uint8_t z[64];
    assert_int_equal(compress2(z, &zn, raw, 16, 0), Z_OK);
    chunk(&b, "IDAT", z, (uint32_t)zn - 6);
    iend(&b);
    image im;
    assert_int_equal(decode(&b, &im, &e), MURAL_EFORMAT);
    free(b.p);
    /* Garbage instead of zlib data */
    start(&b, 5, 1, 8, 2, 0, 0, 0);
    chunk(&b, "IDAT", (const uint8_t *)"not zlib data", 13);
    iend(&b);
    assert_int_equal(decode(&b, &im, &e), MURAL_EFORMAT);
    free(b.p);
}

static void test_bad_structure(void **state)
{
    (void)state;
    mural_error e;
    image im;
    bytes b;
    uint8_t row[4] = { 0, 1, 2, 3 };          /* one 3x1 palette/grey row, filter 0 */
    const uint8_t pal[9] = { 1, 2, 3, 4, 5, 6, 7, 8, 9 };

    /* filter type 5 */
    start(&b, 3, 1, 8, 0, 0, 0, 0);
    uint8_t bad_row[4] = { 5, 1, 2, 3 };
    idat_of(&b, bad_row, 4);
    iend(&b);
    assert_int_equal(decode(&b, &im, &e), MURAL_EFORMAT);
    assert_non_null(strstr(e.msg, "filter"));
    free(b.p);
    /* palette index out of range (index 3, palette of 3) */
    start(&b, 3, 1, 8, 3, 0, 0, 0);
    chunk(&b, "PLTE", pal, 9);
    uint8_t idx_row[4] = { 0, 0, 2, 3 };
    idat_of(&b, idx_row, 4);
    iend(&b);
    assert_int_equal(decode(&b, &im, &e), MURAL_EFORMAT);
    free(b.p);
    /* palette image without PLTE */
    start(&b, 3, 1, 8, 3, 0, 0, 0);
    idat_of(&b, row, 4);
    iend(&b);
    assert_int_equal(decode(&b, &im, &e), MURAL_EFORMAT);
    free(b.p);
    /* PLTE in a greyscale image; PLTE of bad length; PLTE after IDAT */
    start(&b, 3, 1, 8, 0, 0, 0, 0);
    chunk(&b, "PLTE", pal, 9);
    idat_of(&b, row, 4);
    iend(&b);
    assert_int_equal(decode(&b, &im, &e), MURAL_EFORMAT);
    free(b.p);
    start(&b, 3, 1, 8, 3, 0, 0, 0);
    chunk(&b, "PLTE", pal, 8);
    idat_of(&b, row, 4);
    iend(&b);
    assert_int_equal(decode(&b, &im, &e), MURAL_EFORMAT);
    free(b.p);
    start(&b, 3, 1, 8, 3, 0, 0, 0);
    chunk(&b, "PLTE", pal, 9);
    idat_of(&b, (const uint8_t[]){ 0, 0, 1, 2 }, 4);
    chunk(&b, "PLTE", pal, 9);
    iend(&b);
    assert_int_equal(decode(&b, &im, &e), MURAL_EFORMAT);
    free(b.p);
    /* tRNS longer than the palette; tRNS with an alpha channel */
    start(&b, 3, 1, 8, 3, 0, 0, 0);
    chunk(&b, "PLTE", pal, 9);
    chunk(&b, "tRNS", pal, 4);
    idat_of(&b, (const uint8_t[]){ 0, 0, 1, 2 }, 4);
    iend(&b);
    assert_int_equal(decode(&b, &im, &e), MURAL_EFORMAT);
    free(b.p);
    start(&b, 1, 1, 8, 4, 0, 0, 0);
    chunk(&b, "tRNS", pal, 2);
    idat_of(&b, row, 3);
    iend(&b);
    assert_int_equal(decode(&b, &im, &e), MURAL_EFORMAT);
    free(b.p);
    /* IDAT chunks interrupted by another chunk */
    start(&b, 3, 1, 8, 0, 0, 0, 0);
    uLongf zn = 64;
    uint8_t z[64];
    assert_int_equal(compress2(z, &zn, row, 4, 9), Z_OK);
    chunk(&b, "IDAT", z, 3);
    chunk(&b, "tEXt", (const uint8_t *)"a\0b", 3);
    chunk(&b, "IDAT", z + 3, (uint32_t)zn - 3);
    iend(&b);
    assert_int_equal(decode(&b, &im, &e), MURAL_EFORMAT);
    free(b.p);
    /* no IDAT at all */
    start(&b, 3, 1, 8, 0, 0, 0, 0);
    iend(&b);
    assert_int_equal(decode(&b, &im, &e), MURAL_EFORMAT);
    free(b.p);
    /* first chunk not IHDR */
    b.p = NULL; b.n = 0;
    put(&b, (const uint8_t[]){ 137, 80, 78, 71, 13, 10, 26, 10 }, 8);
    chunk(&b, "tEXt", (const uint8_t *)"a\0b", 3);
    iend(&b);
    assert_int_equal(decode(&b, &im, &e), MURAL_EFORMAT);
    assert_non_null(strstr(e.msg, "IHDR"));
    free(b.p);
    /* unknown critical chunk: unsupported; unknown ancillary chunk: skipped */
    start(&b, 3, 1, 8, 0, 0, 0, 0);
    chunk(&b, "ABCD", row, 4);
    idat_of(&b, row, 4);
    iend(&b);
    assert_int_equal(decode(&b, &im, &e), MURAL_EUNSUP);
    free(b.p);
    start(&b, 3, 1, 8, 0, 0, 0, 0);
    chunk(&b, "abCD", row, 4);
    idat_of(&b, row, 4);
    iend(&b);
    assert_int_equal(decode(&b, &im, &e), 0);
    assert_memory_equal(im.rgba8, ((const uint8_t[]){ 1, 1, 1, 255, 2, 2, 2, 255 }), 8);
    image_fini(&im);
    free(b.p);
    /* chunk type with a non-letter; chunk length above 2^31-1 */
    start(&b, 3, 1, 8, 0, 0, 0, 0);
    chunk(&b, "ab1D", row, 4);
    iend(&b);
    assert_int_equal(decode(&b, &im, &e), MURAL_EFORMAT);
    free(b.p);
    start(&b, 3, 1, 8, 0, 0, 0, 0);
    put(&b, (const uint8_t[]){ 0x80, 0, 0, 0, 'I', 'D', 'A', 'T', 0, 0, 0, 0 }, 12);
    assert_int_equal(decode(&b, &im, &e), MURAL_EFORMAT);
    assert_non_null(strstr(e.msg, "byte 33"));
    free(b.p);
}

static void test_decode_nomem(void **state)
{
    (void)state;
    image src, im;
    random_image(&src, 20, 10, 0);
    uint8_t *buf;
    size_t n;
    assert_int_equal(png_encode(&src, 1, -1, &buf, &n, NULL), 0);
    int ok = 0;
    for (long k = 0; k < 40 && !ok; k++) {
        mem_fail_after(k);
        int rc = png_decode(buf, n, &im, NULL);
        mem_fail_after(-1);
        if (rc == 0) {
            ok = 1;
            assert_memory_equal(im.rgba8, src.rgba8, 20 * 10 * 4);
            image_fini(&im);
        } else {
            assert_int_equal(rc, MURAL_ENOMEM);
            assert_null(im.rgba8);
        }
    }
    assert_true(ok);
    mem_free(buf);
    image_fini(&src);
}

int main(int argc, char **argv)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_roundtrip),
        cmocka_unit_test(test_encoder_independent),
        cmocka_unit_test(test_encoder_compresses),
        cmocka_unit_test(test_encoder_errors),
        cmocka_unit_test(test_file_roundtrip),
        cmocka_unit_test(test_decode_handmade),
        cmocka_unit_test(test_decode_colour_key_and_split_idat),
        cmocka_unit_test(test_truncated_everywhere),
        cmocka_unit_test(test_bad_crc),
        cmocka_unit_test(test_bad_ihdr),
        cmocka_unit_test(test_wrong_idat_size),
        cmocka_unit_test(test_bad_structure),
        cmocka_unit_test(test_decode_nomem),
    };
    if (argc > 1) cmocka_set_test_filter(argv[1]);
    return cmocka_run_group_tests_name("png", tests, NULL, NULL);
}
