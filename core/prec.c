/* Wire precision converters for premultiplied RGBA float planes: float passthrough, IEEE 754
 * binary16 and 8-bit unorm, all big-endian on the wire (core/prec.h has the contract,
 * doc/precision.md the error bounds and figures).
 *
 * The converters are one tight loop per precision and direction over 4 * npixels values,
 * with the scalar conversion inlined: no per-pixel function pointer, no lookup table.  Byte
 * order is written with shifts so the code does not depend on the host's endianness. */
#include "core/prec.h"

#include "core/err.h"

#include <string.h>

static inline uint32_t float_bits(float f)
{
    uint32_t u;
    memcpy(&u, &f, sizeof u);
    return u;
}

static inline float bits_float(uint32_t u)
{
    float f;
    memcpy(&f, &u, sizeof f);
    return f;
}

/* float -> binary16, round to nearest even, on the bit pattern, as three candidates and a
 * select (gcc turns the select into well-predicted branches; doc/precision.md says why not
 * masks).  The candidates:
 *  - normal: float exponent e (bias 127) becomes e - 112 (bias 15) and the 23-bit mantissa
 *    loses its low 13 bits; adding just under half an output unit plus the output's low bit
 *    rounds ties to even, and a carry ripples into the exponent, which also turns 65520 and
 *    above into Inf (clamped there so huge floats stay Inf);
 *  - subnormal (|f| < 2^-14): |f| + 0.5f is computed in float, whose ulp at 0.5 is 2^-24,
 *    the half subnormal unit, so the FPU's round-to-nearest-even (the C default rounding
 *    mode) does the rounding; the bits above those of 0.5f count units of 2^-24;
 *  - NaN: the top 10 payload bits, or the quiet bit if those are all zero (never Inf). */
static inline uint16_t f2h(float f)
{
    uint32_t x = float_bits(f);
    uint32_t sign = (x >> 16) & 0x8000u;
    uint32_t ax = x & 0x7fffffffu;
    uint32_t r = ax - 0x38000000u;
    r = (r + 0x0fffu + ((r >> 13) & 1u)) >> 13;
    r = r > 0x7c00u ? 0x7c00u : r;
    uint32_t sub = float_bits(bits_float(ax) + 0.5f) - 0x3f000000u;
    uint32_t m = (ax >> 13) & 0x3ffu;
    uint32_t nan = 0x7c00u | m | (m ? 0u : 0x200u);
    uint32_t h = ax < 0x38800000u ? sub : ax > 0x7f800000u ? nan : r;
    return (uint16_t)(sign | h);
}

/* binary16 -> float, exact, without branches.  Shifting exponent and mantissa up by 13 and
 * adding 112 << 23 rebiases a normal half; a second 112 << 23 turns exponent 31 into 255
 * (Inf/NaN, payload kept).  A subnormal half m * 2^-24 comes from a float multiply, exact
 * because m < 2^10 and the product is a normal float. */
static inline float h2f(uint16_t h)
{
    uint32_t sign = (uint32_t)(h & 0x8000u) << 16;
    uint32_t em = (uint32_t)(h & 0x7fffu);
    uint32_t norm = (em << 13) + 0x38000000u;
    uint32_t is_inf = 0u - (uint32_t)(em >= 0x7c00u);
    uint32_t is_sub = 0u - (uint32_t)(em < 0x0400u);
    uint32_t sub = float_bits((float)em * 0x1p-24f);
    norm += 0x38000000u & is_inf;
    return bits_float(sign | (sub & is_sub) | (norm & ~is_sub));
}

/* round(clamp(v,0,1) * 255).  The product of a float by 255 is exact in double, so adding
 * 0.5 and truncating rounds halves up exactly like round() does; NaN fails both compares
 * and gives 0. */
static inline uint8_t f2u8(float v)
{
    float c = v > 0.0f ? (v < 1.0f ? v : 1.0f) : 0.0f;
    return (uint8_t)((double)c * 255.0 + 0.5);
}

uint16_t prec_float_to_half(float f) { return f2h(f); }
float    prec_half_to_float(uint16_t h) { return h2f(h); }

size_t prec_pixel_size(int prec)
{
    switch (prec) {
    case PREC_FLOAT: return 16;
    case PREC_HALF:  return 8;
    case PREC_U8:    return 4;
    default:         return 0;
    }
}

static const char *const NAMES[4] = { NULL, "float", "half", "u8" };

int prec_parse(const char *name)
{
    if (!name) return MURAL_EINVAL;
    for (int p = PREC_FLOAT; p <= PREC_U8; p++)
        if (strcmp(name, NAMES[p]) == 0) return p;
    return MURAL_EINVAL;
}

const char *prec_name(int prec)
{
    return prec >= PREC_FLOAT && prec <= PREC_U8 ? NAMES[prec] : "unknown";
}

/* Host-to-big-endian swaps.  The host test folds to a constant; the shift forms compile to
 * bswap (or vector shifts) on little-endian machines. */
static inline int host_is_le(void)
{
    const uint16_t one = 1;
    uint8_t b;
    memcpy(&b, &one, 1);
    return b;
}
static inline uint32_t be32(uint32_t x)
{
    if (!host_is_le()) return x;
    return x << 24 | (x << 8 & 0xff0000u) | (x >> 8 & 0xff00u) | x >> 24;
}
static inline uint16_t be16(uint16_t x)
{
    if (!host_is_le()) return x;
    return (uint16_t)(x << 8 | x >> 8);
}

/* Each loop handles one pixel (four channels) per iteration, the channels written out one by
 * one (EACH4): a shape the compiler's basic-block vectoriser can turn into one 16-byte
 * vector per pixel even at -O2, where it does not unroll a 4-trip inner loop itself. */
#define EACH4(k, stmt) do { { const int k = 0; stmt; } { const int k = 1; stmt; } \
                            { const int k = 2; stmt; } { const int k = 3; stmt; } } while (0)
/* npixels RGBA float pixels between host order and the wire's big-endian order (the same
 * swap both ways): 16 bytes a pixel from src to dst. */
static void be32_pixels(void *restrict dst, const void *restrict src, size_t npixels)
{
    const unsigned char *s = src;
    unsigned char *d = dst;
    for (size_t i = 0; i < npixels; i++) {
        uint32_t w[4];
        memcpy(w, s + 16 * i, sizeof w);
        EACH4(k, w[k] = be32(w[k]));
        memcpy(d + 16 * i, w, sizeof w);
    }
}

static void enc_float(const float *restrict rgba, size_t n, uint8_t *restrict out)
{
    be32_pixels(out, rgba, n);
}

static void dec_float(const uint8_t *restrict in, size_t n, float *restrict rgba)
{
    be32_pixels(rgba, in, n);
}

static void enc_half(const float *restrict rgba, size_t n, uint8_t *restrict out)
{
    for (size_t i = 0; i < n; i++) {
        uint16_t h[4];
        EACH4(k, h[k] = be16(f2h(rgba[4 * i + k])));
        memcpy(out + 8 * i, h, sizeof h);
    }
}

static void dec_half(const uint8_t *restrict in, size_t n, float *restrict rgba)
{
    for (size_t i = 0; i < n; i++) {
        uint16_t h[4];
        memcpy(h, in + 8 * i, sizeof h);
        EACH4(k, rgba[4 * i + k] = h2f(be16(h[k])));
    }
}

static void enc_u8(const float *restrict rgba, size_t n, uint8_t *restrict out)
{
    for (size_t i = 0; i < n; i++) EACH4(k, out[4 * i + k] = f2u8(rgba[4 * i + k]));
}

static void dec_u8(const uint8_t *restrict in, size_t n, float *restrict rgba)
{
    for (size_t i = 0; i < n; i++) EACH4(k, rgba[4 * i + k] = (float)in[4 * i + k] / 255.0f);
}

/* The codec pair of each precision, indexed by PREC_* - 1. */
static const struct {
    void (*enc)(const float *restrict, size_t, uint8_t *restrict);
    void (*dec)(const uint8_t *restrict, size_t, float *restrict);
} codecs[] = { { enc_float, dec_float }, { enc_half, dec_half }, { enc_u8, dec_u8 } };

static int known(int prec) { return prec >= PREC_FLOAT && prec <= PREC_U8; }

int prec_encode(int prec, const float *restrict rgba, size_t npixels, uint8_t *restrict out)
{
    if (!known(prec)) return MURAL_EINVAL;
    codecs[prec - 1].enc(rgba, npixels, out);
    return 0;
}

int prec_decode(int prec, const uint8_t *restrict in, size_t npixels, float *restrict rgba)
{
    if (!known(prec)) return MURAL_EINVAL;
    codecs[prec - 1].dec(in, npixels, rgba);
    return 0;
}
