/* Image files by extension: a thin switch over core/png.h and core/ppm.h. */
#include "render/imgfile.h"
#include "core/png.h"
#include "core/ppm.h"

#include <string.h>

static int has_ext(const char *path, const char *ext)
{
    size_t n = strlen(path), k = strlen(ext);
    if (n < k) return 0;
    for (size_t i = 0; i < k; i++) {
        char c = path[n - k + i];
        if (c >= 'A' && c <= 'Z') c = (char)(c - 'A' + 'a');
        if (c != ext[i]) return 0;
    }
    return 1;
}

int imgfile_write(const char *path, const image *im, mural_error *e)
{
    if (!im || !im->rgba8) return err_set(e, MURAL_EINVAL, "%s: image has no RGBA8 plane", path);
    if (has_ext(path, ".png")) return png_write(path, im, e);
    if (has_ext(path, ".ppm") || has_ext(path, ".pnm")) return ppm_write(path, im, e);
    return err_set(e, MURAL_EUNSUP, "%s: unknown image type (expected .png or .ppm)", path);
}

int imgfile_read(const char *path, image *out, mural_error *e)
{
    memset(out, 0, sizeof *out);
    if (has_ext(path, ".png")) return png_read(path, out, e);
    if (has_ext(path, ".ppm") || has_ext(path, ".pnm")) return ppm_read(path, out, e);
    return err_set(e, MURAL_EUNSUP, "%s: unknown image type (expected .png or .ppm)", path);
}
