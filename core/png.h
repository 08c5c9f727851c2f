/* PNG writer and reader (zlib for deflate/inflate and CRC-32).
 *
 * Writer: 8-bit RGBA (colour type 6) or RGB (type 2) from an image's RGBA8 plane, no
 * interlace, filter chosen per row.  Reader: 8-bit greyscale, grey+alpha, RGB, RGBA and
 * palette images (non-interlaced; 16-bit and interlaced give MURAL_EUNSUP) into an RGBA8
 * image.  Every chunk length, CRC and the decompressed size are checked against the header
 * before they are trusted; the size limit of core/image.h is checked before allocating. */
#ifndef MURAL_CORE_PNG_H
#define MURAL_CORE_PNG_H

#include <stddef.h>
#include <stdint.h>

#include "core/err.h"
#include "core/image.h"

/* Encodes im's RGBA8 plane (alpha dropped when keep_alpha is 0) at zlib `level` (0-9, or -1
 * for the default; 1 is the fast level: filter Up on every row and zlib's run-length
 * strategy, several times faster than choosing a filter per row) into a new buffer *out of *outlen bytes (free with mem_free).  Errors:
 * MURAL_EINVAL (no RGBA8 plane), MURAL_ENOMEM. */
int png_encode(const image *im, int keep_alpha, int level, uint8_t **out, size_t *outlen,
               mural_error *e);
/* Writes im as a PNG file (keeps alpha).  Errors as png_encode plus MURAL_EIO. */
int png_write(const char *path, const image *im, mural_error *e);
/* png_write at zlib `level` (0-9, -1 the default). */
int png_write_level(const char *path, const image *im, int level, mural_error *e);
/* Decodes a PNG in memory into *out (an RGBA8 image, caller finalises it).  Errors:
 * MURAL_EFORMAT / MURAL_ETRUNC with the byte offset in the message, MURAL_EUNSUP,
 * MURAL_ERANGE, MURAL_ENOMEM. */
int png_decode(const uint8_t *buf, size_t len, image *out, mural_error *e);
/* Reads a PNG file into *out.  Errors as png_decode plus MURAL_EIO. */
int png_read(const char *path, image *out, mural_error *e);

#endif
