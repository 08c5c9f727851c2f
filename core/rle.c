/* Active-pixel RLE: stream header, worst-case bound, encoder and the run iterator.  Decoding
 * into images is in rle_decode.c, the byte RLE in rle_byte.c.
 *
 * The encoder is the hot path of image streaming, so it scans pixels as machine words: two
 * RGBA8 pixels (one 64-bit load) are classified at a time, and active runs are copied with
 * memcpy (RGBA8) or a load/byte-swap/store loop (floats, which travel big-endian).  Loads go
 * through memcpy so that no pointer is cast to a wider type (no alignment or aliasing
 * assumptions); compilers turn those into single loads. */
#include "core/rle.h"

#include <limits.h>
#include <string.h>

/* On x86-64 (SSE2 is part of the base ISA) the RGBA8 scanners take 16 pixels a step with
 * 128-bit compares; elsewhere the portable 64-bit word code below does the same job. */
#if defined(__SSE2__)
#include <emmintrin.h>
#define RLE_SSE2 1
#else
#define RLE_SSE2 0
#endif

#define DEPTH_ONE_BITS 0x3F800000u   /* IEEE-754 single 1.0f */

static uint32_t ld32(const void *p) { uint32_t v; memcpy(&v, p, 4); return v; }
static uint64_t ld64(const void *p) { uint64_t v; memcpy(&v, p, 8); return v; }

static void put_be32(uint8_t *p, uint32_t v)
{
    p[0] = (uint8_t)(v >> 24); p[1] = (uint8_t)(v >> 16);
    p[2] = (uint8_t)(v >> 8);  p[3] = (uint8_t)v;
}
static uint32_t get_be32(const uint8_t *p)
{
    return (uint32_t)p[0] << 24 | (uint32_t)p[1] << 16 | (uint32_t)p[2] << 8 | p[3];
}

float rle_get_f32(const uint8_t *p)
{
    uint32_t u = get_be32(p);
    float f;
    memcpy(&f, &u, 4);
    return f;
}

size_t rle_pixel_size(int format)
{
    switch (format) {
    case RLE_RGBA8: return 4;
    case RLE_RGBA8_DEPTH: return 8;
    case RLE_RGBAF: return 16;
    default: return 0;
    }
}

unsigned rle_format_planes(int format)
{
    switch (format) {
    case RLE_RGBA8: return IMG_RGBA8;
    case RLE_RGBA8_DEPTH: return IMG_RGBA8 | IMG_DEPTH;
    case RLE_RGBAF: return IMG_RGBAF;
    default: return 0;
    }
}

/* Largest payload a w*h image can need (see rle_bound); n <= IMAGE_MAX_PIXELS, so no
 * overflow in 64 bits. */
static uint64_t payload_bound(size_t psize, uint64_t n) { return 8 * (n / 2 + 1) + n * psize; }

int rle_bound(int format, long w, long h, size_t *out)
{
    size_t ps = rle_pixel_size(format);
    if (!ps) return MURAL_EINVAL;
    if (image_check_size(w, h)) return MURAL_ERANGE;
    uint64_t b = RLE_HEADER_SIZE + payload_bound(ps, (uint64_t)w * (uint64_t)h);
    if (b > SIZE_MAX) return MURAL_ERANGE;
    *out = (size_t)b;
    return 0;
}

/* ---- encoder ---------------------------------------------------------------------- */

/* Each scanner returns the index one past the run of background (bg_*) or active (act_*)
 * pixels that starts at i. */
/* A 64-bit word holds two RGBA8 pixels.  zero_lanes(v) has the top bit of a 32-bit lane set
 * if that lane (pixel) is zero, and is nonzero exactly when some lane is: the usual
 * "has a zero byte" trick applied to 32-bit lanes (a borrow only starts in a zero lane). */
#define LANES_LO 0x0000000100000001ull
#define LANES_HI 0x8000000080000000ull
static uint64_t zero_lanes(uint64_t v) { return (v - LANES_LO) & ~v; }

static size_t bg_rgba8(const uint8_t *c, size_t i, size_t n)
{
#if RLE_SSE2
    while (i + 16 <= n) {
        const uint8_t *p = c + 4 * i;
        __m128i v = _mm_or_si128(_mm_or_si128(_mm_loadu_si128((const __m128i *)(const void *)p),
                                              _mm_loadu_si128((const __m128i *)(const void *)(p + 16))),
                                 _mm_or_si128(_mm_loadu_si128((const __m128i *)(const void *)(p + 32)),
                                              _mm_loadu_si128((const __m128i *)(const void *)(p + 48))));
        if (_mm_movemask_epi8(_mm_cmpeq_epi8(v, _mm_setzero_si128())) != 0xFFFF) break;
        i += 16;
    }
#endif
    while (i + 8 <= n) {           /* 8 pixels a step */
        const uint8_t *p = c + 4 * i;
        if (ld64(p) | ld64(p + 8) | ld64(p + 16) | ld64(p + 24)) break;
        i += 8;
    }
    while (i + 2 <= n && ld64(c + 4 * i) == 0) i += 2;
    while (i < n && ld32(c + 4 * i) == 0) i++;
    return i;
}
/* Scans the active run starting at i (stopping at lim) and copies it to out as it goes, so
 * each pixel is read once: 8 pixels are loaded, checked for a zero lane and stored. */
static size_t act_copy_rgba8(const uint8_t *c, size_t i, size_t lim, uint8_t *out)
{
    size_t start = i;
#if RLE_SSE2
    const __m128i zero = _mm_setzero_si128();
    while (i + 16 <= lim) {
        const __m128i *p = (const __m128i *)(const void *)(c + 4 * i);
        __m128i v0 = _mm_loadu_si128(p), v1 = _mm_loadu_si128(p + 1);
        __m128i v2 = _mm_loadu_si128(p + 2), v3 = _mm_loadu_si128(p + 3);
        __m128i z = _mm_or_si128(_mm_or_si128(_mm_cmpeq_epi32(v0, zero), _mm_cmpeq_epi32(v1, zero)),
                                 _mm_or_si128(_mm_cmpeq_epi32(v2, zero), _mm_cmpeq_epi32(v3, zero)));
        if (_mm_movemask_epi8(z)) break;
        __m128i *q = (__m128i *)(void *)(out + 4 * (i - start));
        _mm_storeu_si128(q, v0); _mm_storeu_si128(q + 1, v1);
        _mm_storeu_si128(q + 2, v2); _mm_storeu_si128(q + 3, v3);
        i += 16;
    }
#endif
    while (i + 8 <= lim) {
        const uint8_t *p = c + 4 * i;
        uint64_t v0 = ld64(p), v1 = ld64(p + 8), v2 = ld64(p + 16), v3 = ld64(p + 24);
        if ((zero_lanes(v0) | zero_lanes(v1) | zero_lanes(v2) | zero_lanes(v3)) & LANES_HI) break;
        uint8_t *q = out + 4 * (i - start);
        memcpy(q, &v0, 8); memcpy(q + 8, &v1, 8); memcpy(q + 16, &v2, 8); memcpy(q + 24, &v3, 8);
        i += 8;
    }
    while (i < lim && ld32(c + 4 * i) != 0) {
        memcpy(out + 4 * (i - start), c + 4 * i, 4);
        i++;
    }
    return i;
}

static int is_bg_cd(const uint8_t *c, const float *d, size_t i)
{
    return ld32(c + 4 * i) == 0 && ld32(d + i) == DEPTH_ONE_BITS;
}
static size_t bg_cd(const uint8_t *c, const float *d, size_t i, size_t n)
{
    const uint64_t one2 = (uint64_t)DEPTH_ONE_BITS << 32 | DEPTH_ONE_BITS;
    while (i + 2 <= n && ld64(c + 4 * i) == 0 && ld64(d + i) == one2) i += 2;
    while (i < n && is_bg_cd(c, d, i)) i++;
    return i;
}
static size_t act_cd(const uint8_t *c, const float *d, size_t i, size_t n)
{
    while (i < n && !is_bg_cd(c, d, i)) i++;
    return i;
}

static int is_bg_f(const float *f, size_t i) { return (ld64(f + 4 * i) | ld64(f + 4 * i + 2)) == 0; }
static size_t bg_f(const float *f, size_t i, size_t n)
{
    while (i < n && is_bg_f(f, i)) i++;
    return i;
}
static size_t act_f(const float *f, size_t i, size_t n)
{
    while (i < n && !is_bg_f(f, i)) i++;
    return i;
}

/* Stores `count` native floats (as bit patterns) big-endian at out. */
static void put_floats(uint8_t *out, const float *src, size_t count)
{
    for (size_t k = 0; k < count; k++) put_be32(out + 4 * k, ld32(src + k));
}

int rle_encode(const image *im, int format, void *buf, size_t cap, size_t *out_len,
               mural_error *e)
{
    size_t ps = rle_pixel_size(format);
    if (!ps) return err_set(e, MURAL_EINVAL, "rle: unknown format %d", format);
    unsigned need = rle_format_planes(format);
    if ((im->planes & need) != need || ((need & IMG_RGBA8) && !im->rgba8) ||
        ((need & IMG_DEPTH) && !im->depth) || ((need & IMG_RGBAF) && !im->rgbaf))
        return err_set(e, MURAL_EINVAL, "rle: image lacks the planes of format %d", format);
    if (image_check_size(im->width, im->height))
        return err_set(e, MURAL_ERANGE, "rle: bad image size %dx%d", im->width, im->height);
    if (im->x > INT_MAX - im->width || im->y > INT_MAX - im->height)
        return err_set(e, MURAL_ERANGE, "rle: frame offset %d,%d overflows", im->x, im->y);
    if (cap < RLE_HEADER_SIZE + 8)
        return err_set(e, MURAL_ERANGE, "rle: output buffer of %zu bytes too small", cap);

    uint8_t *out = buf, *o = out + RLE_HEADER_SIZE;
    size_t room = cap - RLE_HEADER_SIZE;
    size_t n = (size_t)im->width * (size_t)im->height, i = 0;
    const uint8_t *c = im->rgba8;
    const float *d = im->depth, *f = im->rgbaf;
    do {
        size_t b, a;
        switch (format) {
        case RLE_RGBA8: {
            b = bg_rgba8(c, i, n);
            if (room < 8) goto full;
            size_t fit = (room - 8) / 4, lim = n - b < fit ? n : b + fit;
            a = act_copy_rgba8(c, b, lim, o + 8);
            if (a == lim && lim < n && ld32(c + 4 * lim) != 0) goto full;
            break;
        }
        case RLE_RGBA8_DEPTH: b = bg_cd(c, d, i, n); a = act_cd(c, d, b, n); break;
        default: b = bg_f(f, i, n); a = act_f(f, b, n); break;
        }
        size_t na = a - b, bytes = 8 + na * ps;
        if (bytes > room) goto full;
        put_be32(o, (uint32_t)(b - i));
        put_be32(o + 4, (uint32_t)na);
        o += 8;
        if (format == RLE_RGBA8) {
            /* already copied by act_copy_rgba8 */
        } else if (format == RLE_RGBA8_DEPTH) {
            memcpy(o, c + 4 * b, 4 * na);
            put_floats(o + 4 * na, d + b, na);
        } else {
            put_floats(o, f + 4 * b, 4 * na);
        }
        o += na * ps;
        room -= bytes;
        i = a;
    } while (i < n);

    uint64_t payload = (uint64_t)(o - out - RLE_HEADER_SIZE);
    memcpy(out, RLE_MAGIC, 4);
    out[4] = RLE_VERSION;
    out[5] = (uint8_t)format;
    out[6] = out[7] = 0;
    put_be32(out + 8, (uint32_t)im->width);
    put_be32(out + 12, (uint32_t)im->height);
    put_be32(out + 16, (uint32_t)im->x);
    put_be32(out + 20, (uint32_t)im->y);
    put_be32(out + 24, (uint32_t)(payload >> 32));
    put_be32(out + 28, (uint32_t)payload);
    *out_len = (size_t)(o - out);
    return 0;
full:
    return err_set(e, MURAL_ERANGE, "rle: output buffer of %zu bytes too small", cap);
}

/* ---- header and iterator ------------------------------------------------------------ */

static int32_t to_i32(uint32_t u)
{
    /* two's complement without implementation-defined conversion */
    return u <= INT32_MAX ? (int32_t)u : (int32_t)(u - 0x80000000u) - INT32_MAX - 1;
}

int rle_header_decode(const void *buf, size_t len, rle_header *h, mural_error *e)
{
    const uint8_t *p = buf;
    if (len < RLE_HEADER_SIZE)
        return err_set(e, MURAL_ETRUNC, "rle: offset %zu: stream ends inside the %d-byte header",
                       len, RLE_HEADER_SIZE);
    if (memcmp(p, RLE_MAGIC, 4) != 0)
        return err_set(e, MURAL_EFORMAT, "rle: offset 0: expected magic \"MRLE\"");
    if (p[4] != RLE_VERSION)
        return err_set(e, MURAL_EFORMAT, "rle: offset 4: expected version %d, got %d",
                       RLE_VERSION, p[4]);
    size_t ps = rle_pixel_size(p[5]);
    if (!ps) return err_set(e, MURAL_EFORMAT, "rle: offset 5: unknown pixel format %d", p[5]);
    if (p[6] || p[7]) return err_set(e, MURAL_EFORMAT, "rle: offset 6: reserved bytes not zero");
    uint32_t w = get_be32(p + 8), hh = get_be32(p + 12);
    if (image_check_size(w, hh))
        return err_set(e, MURAL_EFORMAT, "rle: offset 8: image size %lux%lu out of range",
                       (unsigned long)w, (unsigned long)hh);
    int32_t x = to_i32(get_be32(p + 16)), y = to_i32(get_be32(p + 20));
    if (x > INT_MAX - (int32_t)w || y > INT_MAX - (int32_t)hh)
        return err_set(e, MURAL_EFORMAT, "rle: offset 16: frame offset %ld,%ld overflows",
                       (long)x, (long)y);
    uint64_t payload = (uint64_t)get_be32(p + 24) << 32 | get_be32(p + 28);
    uint64_t n = (uint64_t)w * hh;
    if (payload < 8 || payload > payload_bound(ps, n))
        return err_set(e, MURAL_EFORMAT,
                       "rle: offset 24: payload length %llu impossible for %lux%lu pixels",
                       (unsigned long long)payload, (unsigned long)w, (unsigned long)hh);
    if (payload > len - RLE_HEADER_SIZE)
        return err_set(e, MURAL_ETRUNC, "rle: offset %zu: stream ends before its %llu-byte payload",
                       len, (unsigned long long)payload);
    if (payload < len - RLE_HEADER_SIZE)
        return err_set(e, MURAL_EFORMAT, "rle: offset %llu: %llu bytes after the payload",
                       (unsigned long long)(payload + RLE_HEADER_SIZE),
                       (unsigned long long)(len - RLE_HEADER_SIZE - payload));
    h->format = p[5];
    h->width = (int)w;
    h->height = (int)hh;
    h->x = x;
    h->y = y;
    h->payload = payload;
    return 0;
}

int rle_iter_init(rle_iter *it, const void *buf, size_t len, mural_error *e)
{
    memset(it, 0, sizeof *it);
    int rc = rle_header_decode(buf, len, &it->hdr, e);
    if (rc) { it->pos = it->total = -1; return rc; }
    it->base = buf;
    it->p = it->base + RLE_HEADER_SIZE;
    it->end = it->base + len;
    it->total = (long)it->hdr.width * it->hdr.height;
    it->psize = rle_pixel_size(it->hdr.format);
    return 0;
}

static int iter_fail(rle_iter *it, mural_error *e, int code, const char *what)
{
    size_t off = it->base ? (size_t)(it->p - it->base) : 0;
    it->pos = it->total = -1;           /* poisoned: every later call fails */
    return err_set(e, code, "rle: offset %zu: %s", off, what);
}

int rle_iter_next(rle_iter *it, rle_run *run, mural_error *e)
{
    if (it->total < 0 || !it->base)
        return err_set(e, MURAL_EINVAL, "rle: iterator not initialised or failed");
    size_t left = (size_t)(it->end - it->p);
    if (it->pos == it->total) {
        if (left) return iter_fail(it, e, MURAL_EFORMAT, "bytes left after the last pixel");
        return 0;
    }
    if (left < 8) return iter_fail(it, e, MURAL_ETRUNC, "payload ends inside a run pair");
    uint32_t b = get_be32(it->p), a = get_be32(it->p + 4);
    unsigned long remain = (unsigned long)(it->total - it->pos);
    if (b == 0 && it->pos != 0)
        return iter_fail(it, e, MURAL_EFORMAT, "pair without background after the first");
    if (b > remain || a > remain - b)
        return iter_fail(it, e, MURAL_EFORMAT, "run pair passes the declared image size");
    if (a == 0 && b != remain)   /* also rejects the empty pair */
        return iter_fail(it, e, MURAL_EFORMAT, "pair without active pixels before the end");
    if ((uint64_t)a * it->psize > left - 8)
        return iter_fail(it, e, MURAL_ETRUNC, "active pixels run past the payload");
    run->start = it->pos;
    run->background = (long)b;
    run->active = (long)a;
    run->pixels = a ? it->p + 8 : NULL;
    it->p += 8 + (size_t)a * it->psize;
    it->pos += (long)b + (long)a;
    return 1;
}
