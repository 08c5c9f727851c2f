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

/* float -> binary16, round to nearest even, on the bit pattern.  Float exponent e (bias 127)
 * becomes half exponent e - 112 (bias 15); the 23-bit mantissa loses its low 13 bits.
 * Rounding adds just under half an output unit plus the output's low bit (ties go to even)
 * and lets a carry ripple into the exponent, which also turns 65520 and above into Inf. */
static inline uint16_t f2h(float f)
{
    uint32_t x = float_bits(f);
    uint32_t sign = (x >> 16) & 0x8000u;
    uint32_t ax = x & 0x7fffffffu;
    if (ax >= 0x7f800000u) {                   /* Inf or NaN */
        uint32_t m = (ax >> 13) & 0x3ffu;
        if (ax > 0x7f800000u && m == 0) m = 0x200u;   /* a NaN must not become Inf */
        return (uint16_t)(sign | 0x7c00u | m);
    }
    if (ax >= 0x38800000u) {                   /* |f| >= 2^-14: a normal half or Inf */
        uint32_t r = ax - 0x38000000u;
        r += 0x0fffu + ((r >> 13) & 1u);
        r >>= 13;
        return (uint16_t)(sign | (r > 0x7c00u ? 0x7c00u : r));
    }
    if (ax <= 0x33000000u) return (uint16_t)sign;   /* |f| <= 2^-25: rounds to zero */
    /* Subnormal half: value = m * 2^(e-150) with the implicit bit in m; in units of 2^-24
     * that is m >> (126 - e), shift 14..24. */
    uint32_t e = ax >> 23, m = (ax & 0x7fffffu) | 0x800000u, s = 126u - e;
    uint32_t h = (m + ((1u << (s - 1)) - 1u) + ((m >> s) & 1u)) >> s;
    return (uint16_t)(sign | h);
}

/* binary16 -> float, exact.  A subnormal half m * 2^-24 is formed by a float multiply, exact
 * because m < 2^10 and the product is a normal float. */
static inline float h2f(uint16_t h)
{
    uint32_t sign = (uint32_t)(h & 0x8000u) << 16;
    uint32_t e = (h >> 10) & 0x1fu, m = h & 0x3ffu;
    if (e == 0x1fu) return bits_float(sign | 0x7f800000u | (m << 13));
    if (e != 0) return bits_float(sign | ((e + 112u) << 23) | (m << 13));
    float v = (float)m * 0x1p-24f;
    return sign ? -v : v;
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

int prec_encode(int prec, const float *restrict rgba, size_t npixels, uint8_t *restrict out)
{
    size_t n = 4 * npixels;
    switch (prec) {
    case PREC_FLOAT:
        for (size_t i = 0; i < n; i++) {
            uint32_t u = float_bits(rgba[i]);
            out[4 * i]     = (uint8_t)(u >> 24);
            out[4 * i + 1] = (uint8_t)(u >> 16);
            out[4 * i + 2] = (uint8_t)(u >> 8);
            out[4 * i + 3] = (uint8_t)u;
        }
        return 0;
    case PREC_HALF:
        for (size_t i = 0; i < n; i++) {
            uint16_t h = f2h(rgba[i]);
            out[2 * i]     = (uint8_t)(h >> 8);
            out[2 * i + 1] = (uint8_t)h;
        }
        return 0;
    case PREC_U8:
        for (size_t i = 0; i < n; i++) out[i] = f2u8(rgba[i]);
        return 0;
    default:
        return MURAL_EINVAL;
    }
}

int prec_decode(int prec, const uint8_t *restrict in, size_t npixels, float *restrict rgba)
{
    size_t n = 4 * npixels;
    switch (prec) {
    case PREC_FLOAT:
        for (size_t i = 0; i < n; i++)
            rgba[i] = bits_float((uint32_t)in[4 * i] << 24 | (uint32_t)in[4 * i + 1] << 16 |
                                 (uint32_t)in[4 * i + 2] << 8 | in[4 * i + 3]);
        return 0;
    case PREC_HALF:
        for (size_t i = 0; i < n; i++)
            rgba[i] = h2f((uint16_t)(in[2 * i] << 8 | in[2 * i + 1]));
        return 0;
    case PREC_U8:
        for (size_t i = 0; i < n; i++) rgba[i] = (float)in[i] / 255.0f;
        return 0;
    default:
        return MURAL_EINVAL;
    }
}
