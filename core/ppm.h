/* Binary PPM (P6, RGB) and PGM (P5, grey) reader and writer, maxval 255 (and 65535 for
 * reading).  Comments in headers are accepted.  The reader produces an RGBA8 image (alpha
 * 255); the writer takes the RGBA8 plane and drops alpha.  pgm_write_depth writes a depth
 * plane as 8-bit grey (0 = near plane, 255 = far), for looking at depth buffers. */
#ifndef MURAL_CORE_PPM_H
#define MURAL_CORE_PPM_H

#include <stddef.h>
#include <stdint.h>

#include "core/err.h"
#include "core/image.h"

/* Encodes im's RGBA8 plane as binary PPM (P6, maxval 255, alpha dropped) into a new buffer
 * *out of *outlen bytes (free with mem_free).  Errors: MURAL_EINVAL (no RGBA8 plane),
 * MURAL_ENOMEM. */
int ppm_encode(const image *im, uint8_t **out, size_t *outlen, mural_error *e);
/* Writes im's RGBA8 plane to path as P6 (alpha dropped).  Errors as ppm_encode plus
 * MURAL_EIO. */
int ppm_write(const char *path, const image *im, mural_error *e);
/* Writes im's depth plane to path as P5, maxval 255: round(255 * d) with d clamped to [0,1]
 * (NaN counts as far, 255).  Errors: MURAL_EINVAL (no depth plane), MURAL_ENOMEM, MURAL_EIO. */
int pgm_write_depth(const char *path, const image *im, mural_error *e);
/* Decodes P5 or P6 from memory into an RGBA8 image (*out, caller finalises it; zeroed on
 * failure).  Samples are scaled to 0..255 as round(255 * v / maxval).  Bytes after the first
 * image are ignored.  Errors: MURAL_EFORMAT (byte offset and
 * what was expected), MURAL_ETRUNC, MURAL_ERANGE, MURAL_ENOMEM. */
int ppm_decode(const uint8_t *buf, size_t len, image *out, mural_error *e);
/* Reads a P5 or P6 file into *out.  Errors as ppm_decode plus MURAL_EIO. */
int ppm_read(const char *path, image *out, mural_error *e);

#endif
