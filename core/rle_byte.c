/* Classic byte-oriented RLE (PackBits-like), the baseline the active-pixel RLE is compared
 * with.  A control byte c in 0..127 precedes c+1 literal bytes; c in 129..255 means the next
 * byte repeated 257-c times (2..128).  128 is never written and is rejected on decode.
 *
 * The encoder emits a repeat for any run of 3 or more equal bytes and otherwise grows a literal
 * to 128 bytes.  Worst case n + ceil(n/128): with L literal bytes and k repeats (each taking
 * >= 3 input bytes to 2 output bytes), there are at most ceil(L/128) + k control bytes for
 * literals, so the output is <= L + ceil(L/128) + 3k <= n + ceil(n/128). */
#include "core/rle.h"

#include <string.h>

size_t rle_bytes_bound(size_t n) { return n + (n + 127) / 128; }

/* Writes the literal s[lit, end) (at most 128 bytes) at d[*o]. */
static int put_literal(uint8_t *d, size_t cap, size_t *o, const uint8_t *s, size_t lit, size_t end)
{
    size_t m = end - lit;
    if (m == 0) return 0;
    if (cap - *o < m + 1) return MURAL_ERANGE;
    d[(*o)++] = (uint8_t)(m - 1);
    memcpy(d + *o, s + lit, m);
    *o += m;
    return 0;
}

int rle_bytes_encode(const void *src, size_t n, void *dst, size_t cap, size_t *out_len)
{
    const uint8_t *s = src;
    uint8_t *d = dst;
    size_t i = 0, o = 0, lit = 0;            /* lit: start of the pending literal */
    while (i < n) {
        size_t r = i + 1;
        while (r < n && r - i < 128 && s[r] == s[i]) r++;
        if (r - i >= 3) {
            if (put_literal(d, cap, &o, s, lit, i)) return MURAL_ERANGE;
            if (cap - o < 2) return MURAL_ERANGE;
            d[o++] = (uint8_t)(257 - (r - i));
            d[o++] = s[i];
            lit = i = r;
        } else if (++i - lit == 128) {        /* the byte joins the literal; full: flush */
            if (put_literal(d, cap, &o, s, lit, i)) return MURAL_ERANGE;
            lit = i;
        }
    }
    if (put_literal(d, cap, &o, s, lit, n)) return MURAL_ERANGE;
    *out_len = o;
    return 0;
}

int rle_bytes_decode(const void *src, size_t n, void *dst, size_t cap, size_t *out_len,
                     mural_error *e)
{
    const uint8_t *s = src;
    uint8_t *d = dst;
    size_t i = 0, o = 0;
    while (i < n) {
        uint8_t c = s[i];
        if (c < 128) {
            size_t m = (size_t)c + 1;
            if (n - i - 1 < m)
                return err_set(e, MURAL_ETRUNC, "byte rle: offset %zu: literal of %zu bytes cut short",
                               i, m);
            if (cap - o < m)
                return err_set(e, MURAL_ERANGE, "byte rle: offset %zu: output passes %zu bytes", i, cap);
            memcpy(d + o, s + i + 1, m);
            o += m;
            i += 1 + m;
        } else if (c > 128) {
            size_t m = 257 - (size_t)c;
            if (n - i < 2)
                return err_set(e, MURAL_ETRUNC, "byte rle: offset %zu: repeat without its byte", i);
            if (cap - o < m)
                return err_set(e, MURAL_ERANGE, "byte rle: offset %zu: output passes %zu bytes", i, cap);
            memset(d + o, s[i + 1], m);
            o += m;
            i += 2;
        } else {
            return err_set(e, MURAL_EFORMAT, "byte rle: offset %zu: invalid control byte 128", i);
        }
    }
    *out_len = o;
    return 0;
}
