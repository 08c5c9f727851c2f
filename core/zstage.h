/* The optional zlib stage: deflates any encoded stream (active-pixel RLE, byte RLE, raw
 * pixels) behind a small header, and inflates it back with the output size limited by the
 * header, so a decompression bomb is refused before or while inflating.
 *
 * Stream: 24 bytes of header in network byte order, then a zlib (RFC 1950) stream:
 *   0  magic "MRLZ"      4  version (1)    5  level used (0..9)   6  reserved (0, 2 bytes)
 *   8  decoded length (u64)                16 compressed length (u64, bytes after header)
 * Thread-safe on distinct buffers; allocates only inside zlib, through core/mem.h. */
#ifndef MURAL_CORE_ZSTAGE_H
#define MURAL_CORE_ZSTAGE_H

#include <stddef.h>
#include <stdint.h>

#include "core/err.h"

#define ZSTAGE_HEADER_SIZE 24
#define ZSTAGE_MAGIC       "MRLZ"
#define ZSTAGE_VERSION     1
/* Deflate never expands more than about 1032:1; a header claiming more is a lie. */
#define ZSTAGE_MAX_RATIO   1032u

/* Worst-case size of the stage's output for n input bytes (header + zlib's compressBound),
 * or 0 if n is too large for zlib's interface. */
size_t zstage_bound(size_t n);

/* Deflates src[0..n) at `level` (0..9, or -1 for zlib's default) into dst[0..cap);
 * *out_len (OUT) gets the length.  Errors: MURAL_EINVAL (level), MURAL_ERANGE (cap too
 * small, n too large), MURAL_ENOMEM. */
int zstage_encode(const void *src, size_t n, int level, void *dst, size_t cap, size_t *out_len,
                  mural_error *e);

/* Reads the header of buf[0..len): *decoded (OUT) is the declared decoded length.  Checks
 * magic, version, reserved bytes, that the compressed length equals len - header, and that
 * the declared ratio is possible for deflate.  Errors: MURAL_ETRUNC, MURAL_EFORMAT. */
int zstage_header(const void *buf, size_t len, uint64_t *decoded, mural_error *e);

/* Inflates buf[0..len) into dst[0..cap).  The declared decoded length must be <= cap
 * (else MURAL_ERANGE before inflating); inflating stops with MURAL_EFORMAT as soon as the
 * data would pass it, and fails with MURAL_EFORMAT if it ends short of it, if the zlib
 * stream is corrupt, or if bytes follow it.  *out_len (OUT) gets the decoded length. */
int zstage_decode(const void *buf, size_t len, void *dst, size_t cap, size_t *out_len,
                  mural_error *e);

/* As zstage_decode, into a new buffer *out (OUT, free with mem_free) of the declared size,
 * refused with MURAL_ERANGE before allocating if that size exceeds max_out. */
int zstage_decode_alloc(const void *buf, size_t len, size_t max_out, void **out, size_t *out_len,
                        mural_error *e);

#endif
