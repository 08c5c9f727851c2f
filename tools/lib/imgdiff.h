/* Comparing two RGBA8 images: the numbers mural-imgdiff prints and the tests assert on.
 *
 * Over all four channels of every pixel (values 0..255): RMSE, PSNR = 20 log10(255 / RMSE)
 * (INFINITY when the images are equal), the largest absolute channel difference, and the
 * number of pixels where any channel differs.  Depth planes are not compared. */
#ifndef MURAL_TOOLS_LIB_IMGDIFF_H
#define MURAL_TOOLS_LIB_IMGDIFF_H

#include "core/err.h"
#include "core/image.h"

typedef struct imgdiff_stats {
    double rmse;
    double psnr;          /* dB, INFINITY if identical */
    int    max_abs;       /* 0..255 */
    long   ndiff;         /* pixels with any channel different */
    long   npixels;
    long   nwithin;       /* pixels whose every channel differs by <= the tolerance given */
} imgdiff_stats;

/* Compares a and b (both with an RGBA8 plane, same width and height); nwithin counts pixels
 * within `tol`.  Errors: MURAL_EINVAL (no RGBA8 plane, sizes differ: the message gives both). */
int imgdiff_compare(const image *a, const image *b, int tol, imgdiff_stats *out, mural_error *e);
/* Builds an RGBA8 heat map of |a - b| (per pixel the largest channel difference d): black
 * where equal, then blue (d = 1) through yellow to red (d = 255) on a log scale; opaque.
 * *out is allocated (caller image_fini()s it).  Errors as imgdiff_compare plus MURAL_ENOMEM. */
int imgdiff_heatmap(const image *a, const image *b, image *out, mural_error *e);

#endif
