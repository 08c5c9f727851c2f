/* Reading and writing image files by extension, for the tools: ".png" through core/png.h,
 * ".ppm" / ".pnm" (binary P6, RGB) through core/ppm.h.  Reading gives an RGBA8 image. */
#ifndef MURAL_TOOLS_LIB_IMGFILE_H
#define MURAL_TOOLS_LIB_IMGFILE_H

#include "core/err.h"
#include "core/image.h"

/* 0 if path names an image type imgfile_write writes (.png, .ppm, .pnm), else MURAL_EUNSUP
 * with the path and the types in e. */
int imgfile_check_name(const char *path, mural_error *e);
/* Writes im's RGBA8 plane to path.  Errors: MURAL_EUNSUP (unknown extension), MURAL_EIO,
 * MURAL_EINVAL (no RGBA8 plane). */
int imgfile_write(const char *path, const image *im, mural_error *e);
/* imgfile_write with PNG files deflated at zlib `png_level` (0-9; -1 zlib's default). */
int imgfile_write_level(const char *path, const image *im, int png_level, mural_error *e);
/* Reads path into *out (RGBA8; caller image_fini()s it).  Errors: MURAL_EUNSUP, MURAL_EIO,
 * MURAL_EFORMAT, MURAL_ETRUNC, MURAL_ERANGE, MURAL_ENOMEM. */
int imgfile_read(const char *path, image *out, mural_error *e);

#endif
