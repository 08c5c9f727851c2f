/* Packing and unpacking of typed values in network byte order.  Byte order is done with shifts,
 * not htonl, so the code is the same on every host; floats are copied bit for bit through
 * memcpy into an integer of the same width (C99 guarantees no trap representation for the
 * unsigned integer). */
#include "net/wire.h"

#include <string.h>

#include "core/mem.h"

void wire_be32_store(uint8_t *p, uint32_t v)
{
    p[0] = (uint8_t)(v >> 24); p[1] = (uint8_t)(v >> 16); p[2] = (uint8_t)(v >> 8); p[3] = (uint8_t)v;
}

uint32_t wire_be32_load(const uint8_t *p)
{
    return (uint32_t)p[0] << 24 | (uint32_t)p[1] << 16 | (uint32_t)p[2] << 8 | p[3];
}

void wire_be16_store(uint8_t *p, uint16_t v) { p[0] = (uint8_t)(v >> 8); p[1] = (uint8_t)v; }
uint16_t wire_be16_load(const uint8_t *p) { return (uint16_t)(p[0] << 8 | p[1]); }

void wire_buf_init(wire_buf *b) { memset(b, 0, sizeof *b); }

void wire_buf_fini(wire_buf *b)
{
    if (!b) return;
    mem_free(b->data);
    memset(b, 0, sizeof *b);
}

void wire_buf_reset(wire_buf *b) { b->len = 0; b->err = 0; }

int wire_buf_reserve(wire_buf *b, size_t n)
{
    if (b->err) return b->err;
    if (n > WIRE_MAX_BUF - b->len) return b->err = MURAL_ERANGE;
    if (b->len + n <= b->cap) return 0;
    size_t cap = b->cap ? b->cap : 256;
    while (cap < b->len + n) cap *= 2;
    if (cap > WIRE_MAX_BUF) cap = WIRE_MAX_BUF;
    uint8_t *d = mem_realloc(b->data, cap);
    if (!d) return b->err = MURAL_ENOMEM;
    b->data = d;
    b->cap = cap;
    return 0;
}

int wire_put_raw(wire_buf *b, const void *p, size_t n)
{
    int rc = wire_buf_reserve(b, n);
    if (rc) return rc;
    if (n) memcpy(b->data + b->len, p, n);
    b->len += n;
    return 0;
}

int wire_put_u32(wire_buf *b, uint32_t v)
{
    uint8_t t[4];
    wire_be32_store(t, v);
    return wire_put_raw(b, t, 4);
}

int wire_put_i32(wire_buf *b, int32_t v) { return wire_put_u32(b, (uint32_t)v); }
int wire_put_u8(wire_buf *b, uint8_t v) { return wire_put_raw(b, &v, 1); }

int wire_put_u16(wire_buf *b, uint16_t v)
{
    uint8_t t[2];
    wire_be16_store(t, v);
    return wire_put_raw(b, t, 2);
}

int wire_put_i64(wire_buf *b, int64_t v)
{
    uint64_t u = (uint64_t)v;
    uint8_t t[8];
    wire_be32_store(t, (uint32_t)(u >> 32));
    wire_be32_store(t + 4, (uint32_t)u);
    return wire_put_raw(b, t, 8);
}

int wire_put_float(wire_buf *b, float v)
{
    uint32_t u;
    memcpy(&u, &v, 4);
    return wire_put_u32(b, u);
}

int wire_put_double(wire_buf *b, double v)
{
    uint64_t u;
    memcpy(&u, &v, 8);
    return wire_put_i64(b, (int64_t)u);
}

int wire_put_bytes(wire_buf *b, const void *p, size_t n)
{
    if (b->err) return b->err;
    if (n > UINT32_MAX) return b->err = MURAL_ERANGE;
    int rc = wire_buf_reserve(b, 4 + n);
    if (rc) return rc;
    wire_put_u32(b, (uint32_t)n);
    return wire_put_raw(b, p, n);
}

int wire_put_str(wire_buf *b, const char *s) { return wire_put_bytes(b, s, s ? strlen(s) : 0); }

void wire_reader_init(wire_reader *r, const void *p, size_t n)
{
    r->p = p;
    r->len = p ? n : 0;
    r->pos = 0;
}

size_t wire_remaining(const wire_reader *r) { return r->len - r->pos; }

static int need(wire_reader *r, size_t n, mural_error *e)
{
    if (n > r->len - r->pos)
        return err_set(e, MURAL_ETRUNC, "byte %zu: need %zu bytes, %zu left", r->pos, n,
                       r->len - r->pos);
    return 0;
}

/* The next n bytes (checked with need) at *at, and the reader moved past them. */
static int take(wire_reader *r, size_t n, const uint8_t **at, mural_error *e)
{
    int rc = need(r, n, e);
    if (rc) return rc;
    *at = r->p + r->pos;
    r->pos += n;
    return 0;
}

int wire_get_raw(wire_reader *r, void *dst, size_t n, mural_error *e)
{
    int rc = need(r, n, e);
    if (rc) return rc;
    if (n) memcpy(dst, r->p + r->pos, n);
    r->pos += n;
    return 0;
}

int wire_get_u32(wire_reader *r, uint32_t *out, mural_error *e)
{
    const uint8_t *at;
    int rc = take(r, 4, &at, e);
    if (!rc) *out = wire_be32_load(at);
    return rc;
}

int wire_get_i32(wire_reader *r, int32_t *out, mural_error *e)
{
    uint32_t u;
    int rc = wire_get_u32(r, &u, e);
    if (rc) return rc;
    /* Two's complement conversion without implementation-defined behaviour. */
    *out = u <= INT32_MAX ? (int32_t)u : (int32_t)(u - 0x80000000u) - INT32_MAX - 1;
    return 0;
}

int wire_get_u8(wire_reader *r, uint8_t *out, mural_error *e) { return wire_get_raw(r, out, 1, e); }

int wire_get_u16(wire_reader *r, uint16_t *out, mural_error *e)
{
    uint8_t b[2];
    int rc = wire_get_raw(r, b, 2, e);
    if (!rc) *out = wire_be16_load(b);
    return rc;
}

int wire_get_i64(wire_reader *r, int64_t *out, mural_error *e)
{
    const uint8_t *at;
    int rc = take(r, 8, &at, e);
    if (rc) return rc;
    uint64_t u = (uint64_t)wire_be32_load(at) << 32 | wire_be32_load(at + 4);
    *out = u <= INT64_MAX ? (int64_t)u : (int64_t)(u - 0x8000000000000000u) - INT64_MAX - 1;
    return 0;
}

int wire_get_float(wire_reader *r, float *out, mural_error *e)
{
    uint32_t u;
    int rc = wire_get_u32(r, &u, e);
    if (!rc) memcpy(out, &u, 4);   /* the bit pattern (doc/protocol.md) */
    return rc;
}

int wire_get_double(wire_reader *r, double *out, mural_error *e)
{
    int64_t v;
    int rc = wire_get_i64(r, &v, e);
    if (rc) return rc;
    uint64_t u = (uint64_t)v;
    memcpy(out, &u, 8);
    return 0;
}

int wire_get_bytes_ref(wire_reader *r, const void **p, size_t *n, mural_error *e)
{
    size_t at = r->pos;
    uint32_t len;
    int rc = wire_get_u32(r, &len, e);
    if (rc) return rc;
    if (len > r->len - r->pos) {
        r->pos = at;
        return err_set(e, MURAL_ETRUNC, "byte %zu: length %u but %zu bytes left", at,
                       (unsigned)len, r->len - r->pos - 4);
    }
    *p = r->p + r->pos;
    *n = len;
    r->pos += len;
    return 0;
}

int wire_get_bytes(wire_reader *r, void *dst, size_t cap, size_t *n, mural_error *e)
{
    size_t at = r->pos;
    const void *p;
    size_t len = 0;
    int rc = wire_get_bytes_ref(r, &p, &len, e);
    if (rc) return rc;
    if (len > cap) {
        r->pos = at;
        return err_set(e, MURAL_EFORMAT, "byte %zu: %zu bytes do not fit in %zu", at, len, cap);
    }
    if (len) memcpy(dst, p, len);
    *n = len;
    return 0;
}

int wire_get_str(wire_reader *r, char *dst, size_t cap, mural_error *e)
{
    size_t at = r->pos;
    const void *p;
    size_t len;
    int rc = wire_get_bytes_ref(r, &p, &len, e);
    if (rc) return rc;
    if (cap == 0 || len > cap - 1 || memchr(p, 0, len)) {
        r->pos = at;
        return err_set(e, MURAL_EFORMAT, "byte %zu: string of %zu bytes too long or has NUL",
                       at, len);
    }
    memcpy(dst, p, len);
    dst[len] = 0;
    return 0;
}
