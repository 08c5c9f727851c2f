/* Unit tests for core/prec (wire precision of premultiplied RGBA float pixels).
 *
 * Expected values come from outside the code under test: a slow float -> half reference
 * written here with double arithmetic and frexp/ldexp (scale to the half's quantum, round to
 * nearest even by hand, rebuild the bits from the rounded value), half values built with
 * ldexp from the field definitions of IEEE 754 binary16, a handful of well-known encodings
 * (1.0 = 0x3c00, 65504 = 0x7bff ...), and round() in double for the u8 rule. */
#include "core/err.h"
#include "core/prec.h"

#include <float.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "tests/test_main.h"

static uint32_t fbits(float f) { uint32_t u; memcpy(&u, &f, 4); return u; }
static float bitsf(uint32_t u) { float f; memcpy(&f, &u, 4); return f; }

static uint64_t rng_state = 0x2545F4914F6CDD1Dull;
static uint32_t rnd(void)
{
    rng_state ^= rng_state << 13;
    rng_state ^= rng_state >> 7;
    rng_state ^= rng_state << 17;
    return (uint32_t)(rng_state >> 16);
}
static float rndf(void) { return (float)(rnd() & 0xffffff) / 16777216.0f; }

/* The value of half bit pattern h from the binary16 field definitions (NaN for NaNs). */
static double ref_h2d(uint16_t h)
{
    int s = h >> 15, e = (h >> 10) & 31, m = h & 1023;
    double v;
    if (e == 31) v = m ? NAN : INFINITY;
    else if (e == 0) v = ldexp(m, -24);
    else v = ldexp(1024 + m, e - 25);
    return s ? -v : v;
}

/* Slow float -> half for non-NaN f: d = n * q with q the half quantum at d's binade, n
 * rounded to nearest even, then the bits rebuilt from the rounded value with frexp. */
static uint16_t ref_f2h(float f)
{
    uint16_t sign = signbit(f) ? 0x8000 : 0;
    double d = fabs((double)f);
    if (isinf(d)) return sign | 0x7c00;
    if (d == 0) return sign;
    int e;
    frexp(d, &e);                      /* d = fr * 2^e, fr in [0.5, 1): binade 2^(e-1) */
    int E = e - 1 < -14 ? -14 : e - 1;
    double q = ldexp(1.0, E - 10);
    double n = d / q, fl = floor(n), diff = n - fl;
    if (diff > 0.5 || (diff == 0.5 && fmod(fl, 2.0) == 1.0)) fl += 1;
    double v = fl * q;
    if (v > 65504.0) return sign | 0x7c00;
    if (v < ldexp(1.0, -14)) return (uint16_t)(sign | (uint16_t)fl);
    frexp(v, &e);
    int mant = (int)((ldexp(v, -(e - 1)) - 1.0) * 1024.0);
    return (uint16_t)(sign | (e - 1 + 15) << 10 | mant);
}

static void check_f2h(float f)
{
    uint16_t got = prec_float_to_half(f);
    if (isnan(f)) {
        if (!isnan(ref_h2d(got)) || (got >> 15) != (fbits(f) >> 31)) {
            fprintf(stderr, "NaN %08x -> %04x\n", fbits(f), got);
            fail();
        }
        return;
    }
    uint16_t want = ref_f2h(f);
    if (got != want) {
        fprintf(stderr, "float %a (%08x): got %04x want %04x\n", (double)f, fbits(f), got, want);
        fail();
    }
}

static void test_known_values(void **state)
{
    (void)state;
    assert_int_equal(prec_float_to_half(1.0f), 0x3c00);
    assert_int_equal(prec_float_to_half(-2.0f), 0xc000);
    assert_int_equal(prec_float_to_half(65504.0f), 0x7bff);
    assert_int_equal(prec_float_to_half(0x1p-24f), 0x0001);
    assert_int_equal(prec_float_to_half(0x1p-14f), 0x0400);
    assert_int_equal(prec_float_to_half(0.0f), 0x0000);
    assert_int_equal(prec_float_to_half(-0.0f), 0x8000);
    assert_int_equal(prec_float_to_half(1.0f / 3.0f), 0x3555);
    assert_int_equal(prec_float_to_half(INFINITY), 0x7c00);
    assert_int_equal(prec_float_to_half(-INFINITY), 0xfc00);
    assert_int_equal(prec_float_to_half(FLT_MAX), 0x7c00);
    assert_int_equal(prec_float_to_half(65520.0f), 0x7c00);         /* tie up to Inf */
    assert_int_equal(prec_float_to_half(nextafterf(65520.0f, 0)), 0x7bff);
    assert_int_equal(prec_float_to_half(0x1p-25f), 0x0000);          /* tie to even: 0 */
    assert_int_equal(prec_float_to_half(nextafterf(0x1p-25f, 1)), 0x0001);
    assert_int_equal(prec_float_to_half(0x1.8p-24f), 0x0002);        /* 1.5 units: to even */
    assert_int_equal(prec_float_to_half(0x1p-40f), 0x0000);
    assert_int_equal(prec_float_to_half(1.0f + 0x1p-11f), 0x3c00);   /* tie to even: down */
    assert_int_equal(prec_float_to_half(1.0f + 0x3p-11f), 0x3c02);   /* tie to even: up */
    assert_true(prec_half_to_float(0x7e00) != prec_half_to_float(0x7e00));
    assert_true(isnan(prec_half_to_float(prec_float_to_half(NAN))));
    assert_true(isnan(prec_half_to_float(prec_float_to_half(bitsf(0x7f800001u)))));
    assert_true(isnan(prec_half_to_float(prec_float_to_half(bitsf(0xff800001u)))));
    assert_true(prec_float_to_half(bitsf(0xff800001u)) & 0x8000);
    assert_true(prec_half_to_float(0x3c00) == 1.0f);
    assert_true(prec_half_to_float(0x0001) == 0x1p-24f);
    assert_true(fbits(prec_half_to_float(0x8000)) == 0x80000000u);
}

/* Every half: half -> float matches the field definitions, and half -> float -> half gives
 * the same 16 bits back (NaN payloads included). */
static void test_all_halves(void **state)
{
    (void)state;
    for (uint32_t h = 0; h < 65536; h++) {
        float f = prec_half_to_float((uint16_t)h);
        double want = ref_h2d((uint16_t)h);
        if (isnan(want)) assert_true(isnan(f));
        else {
            assert_true((double)f == want);
            assert_int_equal(signbit(f) != 0, (h >> 15) != 0);
        }
        assert_int_equal(prec_float_to_half(f), h);
    }
}

/* Floats on a grid over all 2^32 patterns, plus, for each pair of consecutive halves, the
 * midpoint and its float neighbours and the neighbours of each half itself. */
static void test_float_to_half_reference(void **state)
{
    (void)state;
    for (uint64_t u = 0; u < (1ull << 32); u += 4093) check_f2h(bitsf((uint32_t)u));
    for (uint32_t u = 0x33000000u - 4096; u < 0x33000000u + 4096; u++) check_f2h(bitsf(u));
    for (uint32_t u = 0x477fe000u - 8192; u < 0x47800000u + 4096; u++) check_f2h(bitsf(u));
    for (int s = 0; s < 2; s++)
        for (uint32_t h = 0; h < 0x7c00; h++) {
            double a = ref_h2d((uint16_t)h), b = h == 0x7bff ? 65536.0 : ref_h2d((uint16_t)(h + 1));
            float mid = (float)((a + b) / 2);          /* exact: needs 12 significant bits */
            assert_true((double)mid == (a + b) / 2);
            float pts[7] = { mid, nextafterf(mid, 0), nextafterf(mid, INFINITY), (float)a,
                             nextafterf((float)a, 0), nextafterf((float)a, INFINITY),
                             nextafterf(nextafterf(mid, 0), 0) };
            for (int k = 0; k < 7; k++) check_f2h(s ? -pts[k] : pts[k]);
        }
    check_f2h(bitsf(0x7fc00000u));
    check_f2h(bitsf(0x7f800001u));
    check_f2h(bitsf(0xffffffffu));
}

/* Relative error of half in its normal range is at most 2^-11 (half an ulp of an 11-bit
 * significand). */
static void test_half_error_bound(void **state)
{
    (void)state;
    double worst = 0;
    for (uint32_t u = 0x38800000u; u <= 0x477fe000u; u += 7) {
        float f = bitsf(u);
        double r = fabs((double)prec_half_to_float(prec_float_to_half(f)) - f) / f;
        if (r > worst) worst = r;
    }
    assert_true(worst <= ldexp(1.0, -11));
    assert_true(worst > ldexp(1.0, -12));     /* the grid does reach near-ties */
}

static size_t PRECS[3] = { PREC_FLOAT, PREC_HALF, PREC_U8 };

static void test_names(void **state)
{
    (void)state;
    assert_int_equal(prec_pixel_size(PREC_FLOAT), 16);
    assert_int_equal(prec_pixel_size(PREC_HALF), 8);
    assert_int_equal(prec_pixel_size(PREC_U8), 4);
    assert_int_equal(prec_pixel_size(0), 0);
    assert_int_equal(prec_pixel_size(4), 0);
    assert_int_equal(prec_pixel_size(-1), 0);
    for (int k = 0; k < 3; k++) assert_int_equal(prec_parse(prec_name((int)PRECS[k])), PRECS[k]);
    assert_string_equal(prec_name(PREC_HALF), "half");
    assert_string_equal(prec_name(PREC_U8), "u8");
    assert_string_equal(prec_name(PREC_FLOAT), "float");
    assert_string_equal(prec_name(0), "unknown");
    assert_string_equal(prec_name(99), "unknown");
    const char *bad[] = { "", "Half", "half ", "f", "u16", "floa", "float\n", "8" };
    for (size_t k = 0; k < sizeof bad / sizeof bad[0]; k++)
        assert_int_equal(prec_parse(bad[k]), MURAL_EINVAL);
    assert_int_equal(prec_parse(NULL), MURAL_EINVAL);

    float px[4] = { 1, 2, 3, 4 };
    uint8_t out[16];
    memset(out, 0xaa, sizeof out);
    assert_int_equal(prec_encode(0, px, 1, out), MURAL_EINVAL);
    assert_int_equal(prec_encode(7, px, 1, out), MURAL_EINVAL);
    for (int k = 0; k < 16; k++) assert_int_equal(out[k], 0xaa);
    assert_int_equal(prec_decode(-3, out, 1, px), MURAL_EINVAL);
    assert_true(px[0] == 1 && px[3] == 4);
    for (int k = 0; k < 3; k++) {           /* zero pixels: nothing written, success */
        assert_int_equal(prec_encode((int)PRECS[k], px, 0, out), 0);
        assert_int_equal(prec_decode((int)PRECS[k], out, 0, px), 0);
        assert_int_equal(out[0], 0xaa);
    }
}

/* The clear pixel is all-zero bytes on the wire and exactly +0.0f after decoding. */
static void test_clear_pixel(void **state)
{
    (void)state;
    float clear[4 * 3] = { 0 }, back[4 * 3];
    uint8_t out[64];
    for (int k = 0; k < 3; k++) {
        int p = (int)PRECS[k];
        memset(out, 0xff, sizeof out);
        memset(back, 0xff, sizeof back);
        assert_int_equal(prec_encode(p, clear, 3, out), 0);
        for (size_t i = 0; i < 3 * prec_pixel_size(p); i++) assert_int_equal(out[i], 0);
        assert_int_equal(out[3 * prec_pixel_size(p)], 0xff);       /* no overrun */
        assert_int_equal(prec_decode(p, out, 3, back), 0);
        for (int i = 0; i < 12; i++) assert_int_equal(fbits(back[i]), 0);
    }
}

#define NPIX 4096

static void random_pixels(float *px, size_t n)
{
    for (size_t i = 0; i < n; i++) {
        float a = rndf();
        float *p = px + 4 * i;
        p[0] = rndf() * a; p[1] = rndf() * a; p[2] = rndf() * a; p[3] = a;
        if (i % 17 == 0) p[0] = p[1] = p[2] = p[3] = 0.0f;
        if (i % 29 == 0) p[rnd() % 4] = (float)ldexp(rndf(), -(int)(rnd() % 30));
    }
}

/* Float passthrough: the bytes are each float's bits, most significant byte first, and the
 * round trip is bit exact (NaN, Inf, -0 and subnormals included). */
static void test_float_plane(void **state)
{
    (void)state;
    static float px[4 * NPIX], back[4 * NPIX];
    static uint8_t wire[16 * NPIX + 1];
    random_pixels(px, NPIX);
    px[0] = NAN; px[1] = -INFINITY; px[2] = -0.0f; px[3] = 1e-42f;
    uint8_t *out = wire + 1;                       /* odd address on purpose */
    assert_int_equal(prec_encode(PREC_FLOAT, px, NPIX, out), 0);
    for (size_t i = 0; i < 4 * NPIX; i++) {
        uint32_t u = fbits(px[i]);
        assert_int_equal(out[4 * i], u >> 24);
        assert_int_equal(out[4 * i + 1], (u >> 16) & 255);
        assert_int_equal(out[4 * i + 2], (u >> 8) & 255);
        assert_int_equal(out[4 * i + 3], u & 255);
    }
    assert_int_equal(prec_decode(PREC_FLOAT, out, NPIX, back), 0);
    assert_memory_equal(px, back, sizeof px);
    float one[4] = { 1.0f, 0, 0, 0 };
    assert_int_equal(prec_encode(PREC_FLOAT, one, 1, out), 0);
    assert_int_equal(out[0], 0x3f);
    assert_int_equal(out[1], 0x80);
}

/* Half plane: big-endian pairs equal to the reference conversion; decoding every one of the
 * 65536 byte pairs gives the binary16 value. */
static void test_half_plane(void **state)
{
    (void)state;
    static float px[4 * NPIX], back[4 * 16384];
    static uint8_t wire[8 * 16384 + 1];
    random_pixels(px, NPIX);
    px[4] = NAN; px[5] = 1e9f; px[6] = -3e-6f; px[7] = -0.0f;
    uint8_t *out = wire + 1;
    assert_int_equal(prec_encode(PREC_HALF, px, NPIX, out), 0);
    for (size_t i = 0; i < 4 * NPIX; i++) {
        uint16_t h = (uint16_t)(out[2 * i] << 8 | out[2 * i + 1]);
        if (isnan(px[i])) assert_true(isnan(ref_h2d(h)));
        else assert_int_equal(h, ref_f2h(px[i]));
    }
    assert_int_equal(prec_decode(PREC_HALF, out, NPIX, back), 0);
    for (size_t i = 0; i < 4 * NPIX; i++) {
        double v = px[i], r = back[i];
        if (isnan(v)) { assert_true(isnan(back[i])); continue; }
        if (fabs(v) >= ldexp(1.0, -14) && fabs(v) <= 65504.0)
            assert_true(fabs(r - v) <= ldexp(fabs(v), -11));
        else if (fabs(v) < ldexp(1.0, -14))
            assert_true(fabs(r - v) <= ldexp(1.0, -25));    /* half a subnormal unit */
    }
    assert_true(back[5] == INFINITY);
    for (uint32_t h = 0; h < 65536; h++) { out[2 * h] = (uint8_t)(h >> 8); out[2 * h + 1] = (uint8_t)h; }
    assert_int_equal(prec_decode(PREC_HALF, out, 16384, back), 0);
    for (uint32_t h = 0; h < 65536; h++) {
        double want = ref_h2d((uint16_t)h);
        if (isnan(want)) assert_true(isnan(back[h]));
        else assert_true((double)back[h] == want && !signbit(back[h]) == !(h & 0x8000));
    }
}

static uint8_t ref_u8(float v)
{
    double c = isnan(v) ? 0 : v < 0 ? 0 : v > 1 ? 1 : v;
    return (uint8_t)round(c * 255.0);
}

/* u8 plane: every byte is round(clamp(v,0,1)*255) (checked on a grid of all floats in [0,1]
 * and around every rounding boundary (k+0.5)/255); decode gives k/255 within 0.5/255 of the
 * original for values in [0,1]. */
static void test_u8_plane(void **state)
{
    (void)state;
    enum { CHUNK = 1024 };
    float px[4 * CHUNK], back[4 * CHUNK];
    uint8_t out[4 * CHUNK];
    size_t n = 0;
    double worst = 0;
    uint32_t u = 0;
    for (;;) {
        int last = 0;
        if (u <= 0x3f800000u) px[n++] = bitsf(u);
        else last = 1;
        if (u < 0x3f800000u) u = u + 61 > 0x3f800000u ? 0x3f800000u : u + 61;
        else u = 0x3f800001u;
        if (n == 4 * CHUNK || (last && n % 4 == 0)) {
            while (n % 4) px[n++] = 0;
            assert_int_equal(prec_encode(PREC_U8, px, n / 4, out), 0);
            assert_int_equal(prec_decode(PREC_U8, out, n / 4, back), 0);
            for (size_t i = 0; i < n; i++) {
                if (out[i] != ref_u8(px[i])) {
                    fprintf(stderr, "u8 %a: got %d want %d\n", (double)px[i], out[i], ref_u8(px[i]));
                    fail();
                }
                double e = fabs((double)back[i] - px[i]);
                if (e > worst) worst = e;
            }
            n = 0;
        }
        if (last) break;
    }
    /* Around every boundary (k + 0.5) / 255 and every k / 255, plus out-of-range values. */
    n = 0;
    for (int k = 0; k < 255; k++) {
        float m = (float)((k + 0.5) / 255.0), c = (float)(k / 255.0);
        float pts[8] = { m, nextafterf(m, 0), nextafterf(m, 2), nextafterf(nextafterf(m, 0), 0),
                         c, nextafterf(c, 0), nextafterf(c, 2), nextafterf(nextafterf(m, 2), 2) };
        for (int j = 0; j < 8; j++) px[n++] = pts[j];
    }
    float odd[8] = { -0.5f, 1.5f, NAN, INFINITY, -INFINITY, -0.0f, 1e-40f, nextafterf(1, 2) };
    for (int j = 0; j < 8; j++) px[n++] = odd[j];
    assert_true(n % 4 == 0 && n <= 4 * CHUNK);
    assert_int_equal(prec_encode(PREC_U8, px, n / 4, out), 0);
    assert_int_equal(prec_decode(PREC_U8, out, n / 4, back), 0);
    for (size_t i = 0; i < n; i++) {
        assert_int_equal(out[i], ref_u8(px[i]));
        if (px[i] >= 0 && px[i] <= 1) {
            double e = fabs((double)back[i] - px[i]);
            if (e > worst) worst = e;
        }
    }
    assert_int_equal(out[n - 8], 0);
    assert_int_equal(out[n - 7], 255);
    assert_int_equal(out[n - 6], 0);
    assert_int_equal(out[n - 5], 255);
    assert_int_equal(out[n - 4], 0);
    assert_int_equal(fbits(back[n - 3]), 0);                    /* -0 comes back as +0 */
    /* The decode's own float rounding of k/255 may add at most half a float ulp (2^-25). */
    assert_true(worst <= 0.5 / 255.0 + ldexp(1.0, -25));
    assert_true(worst >= 0.5 / 255.0 - 1e-6);
    /* Decoding: all 256 bytes give k/255 correctly rounded; 0 and 255 exactly 0 and 1. */
    for (int k = 0; k < 256; k++) out[k] = (uint8_t)k;
    assert_int_equal(prec_decode(PREC_U8, out, 64, back), 0);
    for (int k = 0; k < 256; k++) assert_true(back[k] == (float)(k / 255.0));
    assert_true(back[0] == 0.0f && back[255] == 1.0f);
}

int main(int argc, char **argv)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_known_values),
        cmocka_unit_test(test_all_halves),
        cmocka_unit_test(test_float_to_half_reference),
        cmocka_unit_test(test_half_error_bound),
        cmocka_unit_test(test_names),
        cmocka_unit_test(test_clear_pixel),
        cmocka_unit_test(test_float_plane),
        cmocka_unit_test(test_half_plane),
        cmocka_unit_test(test_u8_plane),
    };
    if (argc > 1) cmocka_set_test_filter(argv[1]);
    return cmocka_run_group_tests_name("prec", tests, NULL, NULL);
}
