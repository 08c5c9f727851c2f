/* Anti-aliasing by supersampling: the box filter that turns an image rendered at n times the
 * resolution into the image at 1x (render/scene/job.h renders with it; the sort-last
 * collector applies it to the composited frame).
 *
 * Pixel (x, y) of the result is the mean of the n x n samples (n x .. n x + n - 1, likewise
 * y) of the input, plane by plane:
 *  - RGBAF (premultiplied): the float sum of the n^2 samples in row order, divided by n^2;
 *  - RGBA8 (straight): the mean is taken premultiplied, in integers: alpha = round(sum a /
 *    n^2), colour = round(sum (c a) / sum a) (0 where sum a = 0), so flattening the result
 *    over a background equals (to rounding) averaging the flattened samples;
 *  - depth: the nearest (smallest) sample's.  No mode composites a downsampled depth plane
 *    (sort-last composites at n x first); it is kept for --depth output only.
 * See doc/antialiasing.md. */
#ifndef MURAL_CORE_AA_H
#define MURAL_CORE_AA_H

#include "core/image.h"

#define AA_MAX 16   /* largest n accepted */

/* Allocates *out (same planes as in) as the box-filtered in: in->width, in->height, in->x and
 * in->y must be multiples of n; out is (in->width / n) x (in->height / n) at (in->x / n,
 * in->y / n).  n = 1 copies.  Errors: MURAL_EINVAL (n outside 1..AA_MAX, sizes or offsets not
 * multiples of n), MURAL_ENOMEM; on error *out is zeroed. */
int aa_downsample(const image *in, int n, image *out);

#endif
