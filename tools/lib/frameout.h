/* Output file names for frame sequences: a pattern with one printf-style integer conversion
 * (%d, %4d, %04d ...; %% for a literal percent sign), e.g. "frames/%04d.png".  Only that
 * conversion is accepted, so a user's pattern can never be a format-string hole. */
#ifndef MURAL_TOOLS_LIB_FRAMEOUT_H
#define MURAL_TOOLS_LIB_FRAMEOUT_H

#include <stddef.h>

#include "core/err.h"

/* 0 if pattern has exactly one integer conversion (or none when single is 1: a single
 * frame's plain file name), else MURAL_EINVAL with what is wrong in e. */
int frameout_check(const char *pattern, int single, mural_error *e);
/* What a program checks of its -o before any work: frameout_check, an image type the
 * writers know (tools/lib/imgfile.h), and that the folders leading to the files are there
 * or can be made: the deepest folder of the pattern's path that exists (the path is cut
 * before any part holding the frame number) is a folder we may write in.  Creates nothing.
 * 0, or MURAL_EINVAL / MURAL_EUNSUP / MURAL_EIO with what is wrong in e. */
int frameout_check_output(const char *pattern, int single, mural_error *e);
/* Writes the name of frame `frame` into buf.  Errors: MURAL_EINVAL, MURAL_ERANGE (too long). */
int frameout_path(const char *pattern, int frame, char *buf, size_t size, mural_error *e);
/* Creates the folders leading to path (like mkdir -p of its dirname).  MURAL_EIO on failure. */
int frameout_mkdirs(const char *path, mural_error *e);

#endif
