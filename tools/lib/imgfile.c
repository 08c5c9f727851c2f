/* Image files by extension: a thin switch over core/png.h and core/ppm.h. */
#include "tools/lib/imgfile.h"
#include "core/fileio.h"
#include "core/png.h"
#include "core/ppm.h"

#include <string.h>

int imgfile_write(const char *path, const image *im, mural_error *e)
{
    return imgfile_write_level(path, im, -1, e);
}

int imgfile_write_level(const char *path, const image *im, int png_level, mural_error *e)
{
    if (!im || !im->rgba8) return err_set(e, MURAL_EINVAL, "%s: image has no RGBA8 plane", path);
    if (file_has_suffix(path, ".png")) return png_write_level(path, im, png_level, e);
    if (file_has_suffix(path, ".ppm") || file_has_suffix(path, ".pnm")) return ppm_write(path, im, e);
    return err_set(e, MURAL_EUNSUP, "%s: unknown image type (expected .png or .ppm)", path);
}

int imgfile_read(const char *path, image *out, mural_error *e)
{
    memset(out, 0, sizeof *out);
    if (file_has_suffix(path, ".png")) return png_read(path, out, e);
    if (file_has_suffix(path, ".ppm") || file_has_suffix(path, ".pnm")) return ppm_read(path, out, e);
    return err_set(e, MURAL_EUNSUP, "%s: unknown image type (expected .png or .ppm)", path);
}
