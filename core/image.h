/* Image buffers: RGBA8, premultiplied RGBA float and float depth planes, tightly packed,
 * row 0 at the top, x fastest.
 *
 * An image may be a sub-image of a larger frame: (x, y) is where its pixel (0,0) sits in the
 * full frame.  The clear ("background") pixel is rgba8 = 0,0,0,0, rgbaf = 0,0,0,0 and
 * depth = 1.0f (the far plane).  Renderers write clear pixels exactly so; the scene's
 * background colour is applied only when a finished frame is flattened for output
 * (image_flatten), so compositing and the active-pixel RLE can treat "clear" as empty.
 *
 * Sizes are limited to IMAGE_MAX_DIM per side and IMAGE_MAX_PIXELS in all, checked before
 * anything is allocated. */
#ifndef MURAL_CORE_IMAGE_H
#define MURAL_CORE_IMAGE_H

#include <stddef.h>
#include <stdint.h>

#define IMAGE_MAX_DIM    32768
#define IMAGE_MAX_PIXELS (1L << 28)

enum { IMG_RGBA8 = 1u, IMG_RGBAF = 2u, IMG_DEPTH = 4u };

typedef struct img_rect { int x, y, w, h; } img_rect;   /* w or h <= 0: empty */

typedef struct image {
    int      width, height;
    int      x, y;          /* offset of pixel (0,0) in the full frame */
    unsigned planes;        /* IMG_* bits: which of the pointers below are valid */
    uint8_t *rgba8;         /* 4 * width * height bytes, straight (non-premultiplied) */
    float   *rgbaf;         /* 4 * width * height floats, premultiplied by alpha */
    float   *depth;         /* width * height floats, window depth in [0,1] */
} image;

/* 0 if w x h is allowed (1..IMAGE_MAX_DIM each, product <= IMAGE_MAX_PIXELS), else
 * MURAL_ERANGE. */
int  image_check_size(long w, long h);

/* Allocates the planes named in `planes` for a w x h image at frame offset (0,0) and clears
 * them.  On failure im is left zeroed.  Errors: MURAL_ERANGE, MURAL_EINVAL (no plane),
 * MURAL_ENOMEM. */
int  image_init(image *im, int w, int h, unsigned planes);
/* Frees the planes; im is zeroed.  Accepts a zeroed image. */
void image_fini(image *im);
/* Sets every pixel to the clear pixel. */
void image_clear(image *im);
/* Bytes one pixel takes across the given planes. */
size_t image_pixel_bytes(unsigned planes);

/* The depth test of every Mural rasterizer path and depth compositor: fragment (z, c)
 * replaces pixel (zp, cp) when it is nearer, or exactly as near with a smaller colour key
 * (r, g, b, a read as one big-endian number).  That is a total order on (depth, colour), so
 * the surviving fragment of a pixel does not depend on the order fragments arrive in: draw
 * order, tiles, threads, how sort-last spreads triangles over nodes, or the compositing
 * strategy (doc/sort-last.md, "Depth ties").  A fragment at depth >= 1 or NaN never wins
 * over the clear pixel (depth 1, colour 0). */
static inline int img_depth_wins(float z, const uint8_t *c, float zp, const uint8_t *cp)
{
    if (z < zp) return 1;
    if (!(z == zp)) return 0;
    uint32_t a = (uint32_t)c[0] << 24 | (uint32_t)c[1] << 16 | (uint32_t)c[2] << 8 | c[3];
    uint32_t b = (uint32_t)cp[0] << 24 | (uint32_t)cp[1] << 16 | (uint32_t)cp[2] << 8 | cp[3];
    return a < b;
}

/* The image's own rectangle in frame coordinates. */
img_rect image_rect(const image *im);
img_rect rect_intersect(img_rect a, img_rect b);
int      rect_empty(img_rect r);

/* Copies the pixels of src that fall inside dst (both placed by their x,y) into dst, for the
 * planes both have.  Returns the number of pixels copied. */
long image_blit(image *dst, const image *src);
/* Allocates *out as the part of src inside frame rectangle r (clipped to src), same planes.
 * An empty intersection gives MURAL_ERANGE. */
int  image_crop(const image *src, img_rect r, image *out);
/* Bounding rectangle (frame coordinates) of the non-clear pixels; empty if none. */
img_rect image_active_rect(const image *im);

/* Writes an RGBA8 plane from a premultiplied float plane: colour c/a over the given
 * straight background (r,g,b,a in [0,1]), rounded to nearest.  dst must have IMG_RGBA8 and
 * the same size; src must have IMG_RGBAF. */
int  image_rgbaf_to_rgba8(const image *src, const float background[4], image *dst);
/* Composites the RGBA8 plane over an opaque background colour in place (alpha becomes 255
 * where bg alpha is 1): what the collector does before writing a frame. */
void image_flatten(image *im, const float background[4]);

#endif
