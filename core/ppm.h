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

int ppm_write(const char *path, const image *im, mural_error *e);
int pgm_write_depth(const char *path, const image *im, mural_error *e);
/* Decodes P5 or P6 from memory into an RGBA8 image.  Errors: MURAL_EFORMAT (byte offset and
 * what was expected), MURAL_ETRUNC, MURAL_ERANGE, MURAL_ENOMEM. */
int ppm_decode(const uint8_t *buf, size_t len, image *out, mural_error *e);
int ppm_read(const char *path, image *out, mural_error *e);

#endif
