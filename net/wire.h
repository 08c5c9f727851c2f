/* Typed packing in network byte order (big-endian) and checked unpacking.
 *
 * A wire_buf is a growable send buffer: wire_put_* append one value each.  Errors are sticky:
 * the first failure (out of memory, buffer over WIRE_MAX_BUF) is kept in buf->err, later puts
 * do nothing and return it, so a caller may pack many values and check once.  Floats travel as
 * their IEEE-754 bit patterns.  Byte strings and strings are a uint32 length then the bytes
 * (strings without their NUL).
 *
 * A wire_reader walks a received payload: every wire_get_* checks the remaining length first and
 * never reads past the end (MURAL_ETRUNC); inconsistent lengths or embedded NULs give
 * MURAL_EFORMAT; the error detail says the byte offset.  Nothing is allocated while reading. */
#ifndef MURAL_NET_WIRE_H
#define MURAL_NET_WIRE_H

#include <stddef.h>
#include <stdint.h>

#include "core/err.h"

#define WIRE_MAX_BUF ((size_t)1 << 30)   /* largest send buffer, bytes */

typedef struct wire_buf {
    uint8_t *data;      /* packed bytes (owned; allocated with mem_alloc) */
    size_t   len;       /* bytes packed */
    size_t   cap;       /* bytes allocated */
    int      err;       /* first error, 0 if none */
} wire_buf;

typedef struct wire_reader {
    const uint8_t *p;   /* payload (not owned) */
    size_t len;         /* payload bytes */
    size_t pos;         /* next byte to read */
} wire_reader;

/* Makes b empty (no allocation yet). */
void wire_buf_init(wire_buf *b);
/* Frees b's storage; b may be zeroed or already finalised. */
void wire_buf_fini(wire_buf *b);
/* Empties b and clears its error, keeping the storage. */
void wire_buf_reset(wire_buf *b);
/* Makes room for n more bytes; returns 0, MURAL_ENOMEM or MURAL_ERANGE (sticky). */
int  wire_buf_reserve(wire_buf *b, size_t n);

/* Append one value; each returns 0 or b's sticky error. */
int wire_put_i32(wire_buf *b, int32_t v);
int wire_put_u32(wire_buf *b, uint32_t v);
int wire_put_i64(wire_buf *b, int64_t v);
int wire_put_u8(wire_buf *b, uint8_t v);
int wire_put_u16(wire_buf *b, uint16_t v);
int wire_put_float(wire_buf *b, float v);
int wire_put_double(wire_buf *b, double v);
int wire_put_bytes(wire_buf *b, const void *p, size_t n);   /* u32 length + bytes */
int wire_put_str(wire_buf *b, const char *s);               /* u32 length + chars */
int wire_put_raw(wire_buf *b, const void *p, size_t n);     /* bytes only, no length */

/* Starts reading n bytes at p (which must outlive r). */
void   wire_reader_init(wire_reader *r, const void *p, size_t n);
size_t wire_remaining(const wire_reader *r);

/* Read one value into *out; 0, MURAL_ETRUNC (too few bytes left; r unchanged) or
 * MURAL_EFORMAT, with detail in e (may be NULL). */
int wire_get_i32(wire_reader *r, int32_t *out, mural_error *e);
int wire_get_u32(wire_reader *r, uint32_t *out, mural_error *e);
int wire_get_i64(wire_reader *r, int64_t *out, mural_error *e);
int wire_get_u8(wire_reader *r, uint8_t *out, mural_error *e);
int wire_get_u16(wire_reader *r, uint16_t *out, mural_error *e);
int wire_get_float(wire_reader *r, float *out, mural_error *e);
int wire_get_double(wire_reader *r, double *out, mural_error *e);
/* Length-prefixed bytes copied into dst (cap bytes); *n gets the length.  A length over cap is
 * MURAL_EFORMAT. */
int wire_get_bytes(wire_reader *r, void *dst, size_t cap, size_t *n, mural_error *e);
/* Length-prefixed bytes without copying: *p points into the payload, *n is the length. */
int wire_get_bytes_ref(wire_reader *r, const void **p, size_t *n, mural_error *e);
/* A string into dst (cap bytes, NUL-terminated); too long or containing NUL: MURAL_EFORMAT. */
int wire_get_str(wire_reader *r, char *dst, size_t cap, mural_error *e);
/* Exactly n raw bytes into dst. */
int wire_get_raw(wire_reader *r, void *dst, size_t n, mural_error *e);

/* Big-endian helpers for fixed layouts (frame headers). */
void     wire_be32_store(uint8_t *p, uint32_t v);
uint32_t wire_be32_load(const uint8_t *p);
void     wire_be16_store(uint8_t *p, uint16_t v);
uint16_t wire_be16_load(const uint8_t *p);

#endif
