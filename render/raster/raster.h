/* The software rasterizer: opaque triangles into RGBA8 + float depth, exact and parallel.
 *
 * Pipeline per render (each stage's output depends only on the full-frame camera and data,
 * so tiles and thread counts never change a bit):
 *   0. culling: groups of triangles whose transformed bounding box proves they cannot touch
 *      the tile are skipped (render/raster/cull.c);
 *   1. vertices: render/raster/shade.c transforms to clip space and lights the vertices the
 *      surviving groups use, unless the previous call with the same camera matrices and
 *      frame size already did (a per-state vertex cache);
 *   2. setup, in fixed chunks of triangles (in parallel): clip in homogeneous space against
 *      near, far, w > 0 and a guard band in x/y, project with the full-frame viewport, snap
 *      to 1/256 pixel, cull, and bin the result to square screen bins of the tile;
 *   3. fill, one bin per job (in parallel): every bin walks its triangles in submission order
 *      with the top-left rule and a depth test (less), writing only its own pixels.
 * Triangles with non-finite clip coordinates, zero snapped area, or no pixel centre inside
 * are dropped.  Colour is interpolated perspective-correctly, depth linearly in screen space
 * (it is affine there).  Alpha is written as 255 on every drawn pixel.
 *
 * renderer_raster (render/renderer.h) is this module with default options; the functions
 * below add options for tests and benchmarks. */
#ifndef MURAL_RENDER_RASTER_RASTER_H
#define MURAL_RENDER_RASTER_RASTER_H

#include "render/renderer.h"

#define RASTER_SUBPIXEL_BITS 8        /* fixed-point window coordinates: 1/256 pixel */
#define RASTER_GUARD         16384    /* guard band in pixels beyond each frame edge */

typedef struct raster_opts {
    int bin_size;      /* bin side in pixels, 8..1024; 0 = 64 */
    int chunk_tris;    /* triangles per setup job, 64..1<<20; 0 = 4096 */
    int count_hits;    /* debug: no depth test, red channel counts fragments (saturating),
                          g = b = 0, alpha 255: for coverage tests */
} raster_opts;

typedef struct raster_stats {
    double tris_in;        /* triangles submitted */
    double tris_setup;     /* triangles after clipping/culling that reached a bin */
    double fragments;      /* fragments that passed the coverage test */
    double tris_culled;    /* triangles skipped by group culling (cannot touch the tile) */
    double verts_shaded;   /* vertices transformed and lit (not found in the vertex cache) */
} raster_stats;

typedef struct raster raster;

/* Creates a rasterizer for the input (see renderer.h for lifetimes); opts may be NULL.
 * Errors as shade_init, plus MURAL_EINVAL for bad options. */
int  raster_create(const renderer_input *in, const raster_opts *opts, raster **out,
                   mural_error *e);
/* Renders tile of the width x height frame seen by cam into *out (allocated, IMG_RGBA8 |
 * IMG_DEPTH).  Errors: renderer_check_args codes, MURAL_ENOMEM. */
int  raster_render(raster *r, const camera *cam, int width, int height, img_rect tile,
                   image *out, mural_error *e);
/* A fragment filter (sort-last of mixed scenes, render/volume/mixed.c): called for every
 * covered pixel (frame px, py) with its window depth z before the depth test; a fragment
 * it answers 0 for is dropped as if the triangle did not cover the pixel.  Called from the
 * pool's threads at once: ctx must be read-only during raster_render.  fn NULL: none.
 * The filter sees only (px, py, z), which are the same bits in every tile and every node
 * that draws the triangle. */
typedef int (*raster_keep_fn)(const void *ctx, int px, int py, float z);
void raster_set_keep(raster *r, raster_keep_fn fn, const void *ctx);
/* Counters of the last raster_render. */
void raster_get_stats(const raster *r, raster_stats *out);
void raster_destroy(raster *r);       /* accepts NULL */

#endif
