/* Internal to render/raster/: the set-up triangle record, the setup/fill entry points and the
 * triangle groups of render/raster/cull.c. */
#ifndef MURAL_RENDER_RASTER_INTERNAL_H
#define MURAL_RENDER_RASTER_INTERNAL_H

#include <stddef.h>
#include <stdint.h>

#include "core/image.h"
#include "core/mesh.h"
#include "core/vmath.h"

#if defined(__GNUC__)
#define RASTER_HIDDEN __attribute__((visibility("hidden")))
#else
#define RASTER_HIDDEN
#endif

/* A triangle ready to fill.  Invariants: vertices in fixed point (RASTER_SUBPIXEL_BITS) of the
 * full frame, ordered so that area > 0 (edge functions positive inside); bx0..by1 is the
 * inclusive pixel box of candidate pixel centres, already clipped to the tile. */
typedef struct rtri {
    int32_t x[3], y[3];
    float   z[3];          /* window depth in [0,1] */
    float   iw[3];         /* 1 / clip w */
    float   c[3][3];       /* straight rgb in [0,1] */
    int     flat;          /* 1: c[0] is the colour of every pixel */
    int     bx0, by0, bx1, by1;
    int64_t area;          /* twice the signed area in fixed units squared */
} rtri;

/* Clip-space vertex with its colour. */
typedef struct rvert { double p[4]; float c[3]; } rvert;

/* A projected vertex: snapped window position, window depth, 1/w, colour. */
typedef struct pvert { int32_t x, y; float z, iw; float c[3]; } pvert;

#define RASTER_OUT_NONFINITE 0x80u   /* outcode bit: a coordinate is NaN or infinite */

/* Fixed setup parameters of one render. */
typedef struct rsetup {
    viewport vp;           /* full frame, x0 = y0 = 0 */
    double   gx, gy;       /* guard band as a multiple of w in clip x / y */
    img_rect tile;         /* frame coordinates */
    int      cull_back;
    int      flat;
} rsetup;

/* Sink for set-up triangles: returns 0, or nonzero to report an allocation failure. */
typedef int (*rtri_emit)(void *ctx, const rtri *t);

/* Classifies clip-space vertex v: returns its outcode (bit k: outside clip plane k;
 * RASTER_OUT_NONFINITE) and, when that is 0, its projection in *out.  Done once per vertex
 * and shared by the triangles using it; a triangle that needs clipping projects its own
 * vertices with the same code, so both paths give the same bits. */
RASTER_HIDDEN unsigned raster_setup_vert(const rsetup *su, const rvert *v, pvert *out);
/* Sets up one triangle: oc[3] are its vertices' outcodes; when all are 0, pv[3] are their
 * projections and v is not read; otherwise v[3] are the clip-space vertices (clipped here).
 * flatc, if not NULL, is the colour of the whole triangle.  Calls emit for every piece that
 * covers at least one candidate pixel of the tile.  Returns emit's failure. */
RASTER_HIDDEN int raster_setup_tri(const rsetup *su, const unsigned oc[3],
                                   const pvert *const pv[3], const rvert *v,
                                   const float *flatc, rtri_emit emit, void *ctx);
/* Fills the pixels of t inside frame rectangle r (within the tile) of image im (placed at the
 * tile); count_hits selects the debug mode; keep (NULL: none) filters fragments
 * (raster_set_keep).  Returns the number of fragments. */
RASTER_HIDDEN long raster_fill(const rtri *t, img_rect r, image *im, int count_hits,
                               int (*keep)(const void *ctx, int px, int py, float z),
                               const void *keep_ctx);

#define RASTER_GROUP_TRIS 256    /* triangles per culling group */
#define RASTER_VBLOCK     64     /* vertex blocks per shading block */

/* A group: RASTER_GROUP_TRIS triangles of a mesh that lie close together (consecutive along
 * a Morton curve of their centroids, so a group's box is small and a tile keeps few groups it
 * does not need), listed as tri[t0 .. t1) of the mesh's rcull; the bounding box of the
 * positions they use (finite = 0 when one is NaN or infinite), and the vertex blocks they
 * index, blk[blk0 .. blk0 + nblk) (each listed once).  Groups only select which triangles a
 * call sets up: setup still visits the selected triangles in stored order. */
typedef struct rgroup {
    float  lo[3], hi[3];
    int    finite;
    size_t t0, t1;
    size_t blk0, nblk;
} rgroup;

typedef struct rcull {
    size_t    ngroups, nblocks;  /* nblocks = vertex blocks of the mesh */
    rgroup   *g;
    uint32_t *blk;
    uint32_t *tri;               /* triangle indices, grouped */
} rcull;

/* Builds the groups of m (indices already checked in range).  0 or MURAL_ENOMEM; *c is
 * finalisable either way. */
RASTER_HIDDEN int  raster_cull_build(const mesh *m, rcull *c);
RASTER_HIDDEN void raster_cull_fini(rcull *c);            /* accepts a zeroed rcull */
/* 1 when no triangle of g can produce a fragment in su->tile under the mesh's model-view-
 * projection mvp (the same matrix render/raster/shade.c uses), so the group may be skipped; 0 when
 * it may (the proof is in cull.c). */
RASTER_HIDDEN int  raster_cull_group(const rgroup *g, mat4 mvp, const rsetup *su);
/* raster_cull_group in two steps: the part that depends only on the camera and frame size
 * (the box corners in clip space, the clip-plane tests), kept for every tile of a frame,
 * and the tile-edge tests.  Same arithmetic, same decisions. */
typedef struct rcorner {
    double C[8][4], E[4], mag;
    int    state;             /* 0: keep (never skipped), 1: skipped, 2: test the tile edges */
} rcorner;
RASTER_HIDDEN void raster_cull_prep(const rgroup *g, mat4 mvp, const rsetup *su, rcorner *c);
RASTER_HIDDEN int  raster_cull_tile(const rcorner *c, const rsetup *su);

#endif
