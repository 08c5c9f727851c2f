/* Image comparison statistics and heat map. */
#include "tools/lib/imgdiff.h"

#include <math.h>
#include <stdlib.h>

static int check(const image *a, const image *b, mural_error *e)
{
    if (!a || !b || !a->rgba8 || !b->rgba8)
        return err_set(e, MURAL_EINVAL, "imgdiff: both images need an RGBA8 plane");
    if (a->width != b->width || a->height != b->height)
        return err_set(e, MURAL_EINVAL, "imgdiff: sizes differ (%dx%d vs %dx%d)", a->width,
                       a->height, b->width, b->height);
    return 0;
}

int imgdiff_compare(const image *a, const image *b, int tol, imgdiff_stats *out, mural_error *e)
{
    int rc = check(a, b, e);
    if (rc) return rc;
    size_t n = (size_t)a->width * (size_t)a->height;
    double sq = 0;
    int mx = 0;
    long nd = 0, nw = 0;
    for (size_t i = 0; i < n; i++) {
        int pm = 0;
        for (int c = 0; c < 4; c++) {
            int d = abs((int)a->rgba8[4 * i + (size_t)c] - (int)b->rgba8[4 * i + (size_t)c]);
            sq += (double)d * d;
            if (d > pm) pm = d;
        }
        if (pm > mx) mx = pm;
        if (pm) nd++;
        if (pm <= tol) nw++;
    }
    out->npixels = (long)n;
    out->rmse = sqrt(sq / (4.0 * (double)n));
    out->psnr = out->rmse > 0 ? 20.0 * log10(255.0 / out->rmse) : INFINITY;
    out->max_abs = mx;
    out->ndiff = nd;
    out->nwithin = nw;
    return 0;
}

int imgdiff_heatmap(const image *a, const image *b, image *out, mural_error *e)
{
    int rc = check(a, b, e);
    if (rc) return rc;
    rc = image_init(out, a->width, a->height, IMG_RGBA8);
    if (rc) return err_set(e, rc, "imgdiff: cannot allocate the heat map");
    size_t n = (size_t)a->width * (size_t)a->height;
    for (size_t i = 0; i < n; i++) {
        int d = 0;
        for (int c = 0; c < 4; c++) {
            int v = abs((int)a->rgba8[4 * i + (size_t)c] - (int)b->rgba8[4 * i + (size_t)c]);
            if (v > d) d = v;
        }
        uint8_t *p = out->rgba8 + 4 * i;
        p[3] = 255;
        if (!d) continue;
        double t = log(1.0 + d) / log(256.0);        /* (0, 1] */
        double r, g, bl;
        if (t < 0.5) { r = 2 * t; g = 2 * t; bl = 1 - 2 * t; }
        else { r = 1; g = 2 - 2 * t; bl = 0; }
        p[0] = (uint8_t)(r * 255 + 0.5);
        p[1] = (uint8_t)(g * 255 + 0.5);
        p[2] = (uint8_t)(bl * 255 + 0.5);
        if (p[2] < 60 && p[0] < 60) p[2] = 60;          /* d = 1 stays visible */
    }
    return 0;
}
