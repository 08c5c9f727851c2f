/* Image files by extension: a thin switch over core/png.h and core/ppm.h.  A regular file is
 * written under a temporary name beside it and renamed into place, so a launcher killed
 * while writing (an MPI job aborted by mpirun, doc/mpi.md) leaves no truncated frame. */
#include "tools/lib/imgfile.h"
#include "core/fileio.h"
#include "core/png.h"
#include "core/ppm.h"

#include <errno.h>
#include <stdio.h>
#include <string.h>
#include <sys/stat.h>
#include <unistd.h>

int imgfile_write(const char *path, const image *im, mural_error *e)
{
    return imgfile_write_level(path, im, -1, e);
}

static int write_as(int png, const char *path, const image *im, int png_level, mural_error *e)
{
    return png ? png_write_level(path, im, png_level, e) : ppm_write(path, im, e);
}

int imgfile_check_name(const char *path, mural_error *e)
{
    if (!file_has_suffix(path, ".png") && !file_has_suffix(path, ".ppm") &&
        !file_has_suffix(path, ".pnm"))
        return err_set(e, MURAL_EUNSUP, "%s: unknown image type (expected .png or .ppm)", path);
    return 0;
}

int imgfile_write_level(const char *path, const image *im, int png_level, mural_error *e)
{
    if (!im || !im->rgba8) return err_set(e, MURAL_EINVAL, "%s: image has no RGBA8 plane", path);
    int png = file_has_suffix(path, ".png");
    int rc0 = imgfile_check_name(path, e);
    if (rc0) return rc0;
    struct stat st;
    if (lstat(path, &st) == 0 && !S_ISREG(st.st_mode)) return write_as(png, path, im, png_level, e);
    const char *slash = strrchr(path, '/');
    int dl = slash ? (int)(slash - path) + 1 : 0;
    char tmp[4096];
    int n = snprintf(tmp, sizeof tmp, "%.*s.%s.part-%ld", dl, path, path + dl, (long)getpid());
    if (n < 0 || (size_t)n >= sizeof tmp) return write_as(png, path, im, png_level, e);
    int rc = write_as(png, tmp, im, png_level, e);
    if (!rc && rename(tmp, path) != 0)
        rc = err_set(e, MURAL_EIO, "%s: cannot rename into place: %s", path, strerror(errno));
    if (rc) unlink(tmp);
    return rc;
}

int imgfile_read(const char *path, image *out, mural_error *e)
{
    memset(out, 0, sizeof *out);
    if (file_has_suffix(path, ".png")) return png_read(path, out, e);
    if (file_has_suffix(path, ".ppm") || file_has_suffix(path, ".pnm")) return ppm_read(path, out, e);
    return err_set(e, MURAL_EUNSUP, "%s: unknown image type (expected .png or .ppm)", path);
}
