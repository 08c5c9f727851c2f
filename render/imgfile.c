/* Image files by extension.  Until core/png.c and core/ppm.c land, PNG is reported as
 * unsupported and PPM is handled by the small P6 code below. */
#include "render/imgfile.h"
#include "core/mem.h"

#include <errno.h>
#include <stdio.h>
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

static int ppm_out(const char *path, const image *im, mural_error *e)
{
    FILE *f = fopen(path, "wb");
    if (!f) return err_set(e, MURAL_EIO, "%s: %s", path, strerror(errno));
    fprintf(f, "P6\n%d %d\n255\n", im->width, im->height);
    size_t n = (size_t)im->width * (size_t)im->height;
    int ok = 1;
    for (size_t i = 0; i < n && ok; i++) ok = fwrite(im->rgba8 + 4 * i, 1, 3, f) == 3;
    if (fclose(f) != 0) ok = 0;
    return ok ? 0 : err_set(e, MURAL_EIO, "%s: write failed", path);
}

static int read_int(FILE *f, long *v)
{
    int c;
    for (;;) {
        c = fgetc(f);
        if (c == '#') { while (c != '\n' && c != EOF) c = fgetc(f); continue; }
        if (c == ' ' || c == '\t' || c == '\n' || c == '\r') continue;
        break;
    }
    if (c < '0' || c > '9') return -1;
    long x = 0;
    while (c >= '0' && c <= '9') {
        if (x > 100000000) return -1;
        x = x * 10 + (c - '0');
        c = fgetc(f);
    }
    *v = x;
    return 0;
}

static int ppm_in(const char *path, image *out, mural_error *e)
{
    FILE *f = fopen(path, "rb");
    if (!f) return err_set(e, MURAL_EIO, "%s: %s", path, strerror(errno));
    long w, h, mx;
    int rc = 0;
    if (fgetc(f) != 'P' || fgetc(f) != '6' || read_int(f, &w) || read_int(f, &h) ||
        read_int(f, &mx) || mx != 255)
        rc = err_set(e, MURAL_EFORMAT, "%s: expected a binary P6 header with maxval 255", path);
    else if (image_check_size(w, h))
        rc = err_set(e, MURAL_ERANGE, "%s: size %ldx%ld out of range", path, w, h);
    else if ((rc = image_init(out, (int)w, (int)h, IMG_RGBA8)) != 0)
        rc = err_set(e, rc, "%s: cannot allocate", path);
    else {
        size_t n = (size_t)w * (size_t)h;
        for (size_t i = 0; i < n; i++) {
            if (fread(out->rgba8 + 4 * i, 1, 3, f) != 3) {
                image_fini(out);
                rc = err_set(e, MURAL_ETRUNC, "%s: pixel data ends at pixel %zu of %zu", path, i, n);
                break;
            }
            out->rgba8[4 * i + 3] = 255;
        }
    }
    fclose(f);
    return rc;
}

int imgfile_write(const char *path, const image *im, mural_error *e)
{
    if (!im || !im->rgba8) return err_set(e, MURAL_EINVAL, "%s: image has no RGBA8 plane", path);
    if (has_ext(path, ".ppm") || has_ext(path, ".pnm")) return ppm_out(path, im, e);
    if (has_ext(path, ".png")) return err_set(e, MURAL_EUNSUP, "%s: PNG not available yet", path);
    return err_set(e, MURAL_EUNSUP, "%s: unknown image type (expected .png or .ppm)", path);
}

int imgfile_read(const char *path, image *out, mural_error *e)
{
    memset(out, 0, sizeof *out);
    if (has_ext(path, ".ppm") || has_ext(path, ".pnm")) return ppm_in(path, out, e);
    if (has_ext(path, ".png")) return err_set(e, MURAL_EUNSUP, "%s: PNG not available yet", path);
    return err_set(e, MURAL_EUNSUP, "%s: unknown image type (expected .png or .ppm)", path);
}
