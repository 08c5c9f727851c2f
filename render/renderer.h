/* The renderer interface: every single-node renderer (software rasterizer, OSMesa, volume ray
 * caster) is one const table of function pointers, IceT-strategy / nginx-module style, so the
 * frame loop, mural-render and the parallel modes pick one by name and drive them the same way.
 *
 * Life cycle, on one thread at a time per state:
 *
 *     const renderer *r = renderer_find("raster");
 *     void *st;
 *     r->prepare(&input, &st, &e);              once per scene and loaded data
 *     renderer_render(r, st, &cam, W, H, tile, &img, &e);   per frame and tile (any number)
 *     image_fini(&img);
 *     r->destroy(st);
 *
 * Contract shared by every entry:
 *  - prepare() keeps pointers into *input (the scene, the meshes, the volumes, the pool): they
 *    must stay alive and unchanged until destroy().  It may precompute per-data state (vertex
 *    normals, min/max bricks).  Errors: MURAL_EUNSUP (renderer not built / data it cannot
 *    draw), MURAL_EINVAL, MURAL_ENOMEM; detail in e.
 *  - render() draws the full frame of width x height pixels seen by cam, but only the pixels of
 *    `tile` (frame coordinates, top-left origin, clipped to the frame; an empty tile is
 *    MURAL_EINVAL).  It allocates *out (caller image_fini()s it) with out->x,y = tile.x,y and
 *    the planes named in r->planes.  Pixels of a tile are bit-identical to the same pixels of
 *    the full frame: renderers use the full-frame projection and viewport and only scissor.
 *    Uncovered pixels are exactly the clear pixel of core/image.h (rgba 0, depth 1.0).
 *  - Mesh renderers (planes IMG_RGBA8 | IMG_DEPTH) write straight RGBA8 (alpha 255 where a
 *    surface was drawn) and window depth in [0,1] (core/vmath.h convention); the volume
 *    and mixed renderers write premultiplied RGBA float (IMG_RGBAF).
 *  - destroy() accepts NULL.
 * The output of render() depends only on its arguments and the prepared input, never on the
 * number of threads in the pool. */
#ifndef MURAL_RENDER_RENDERER_H
#define MURAL_RENDER_RENDERER_H

#include <stddef.h>   /* core/scene.h uses size_t */

#include "core/camera.h"
#include "core/err.h"
#include "core/image.h"
#include "core/mesh.h"
#include "core/tetmesh.h"
#include "core/pool.h"
#include "core/scene.h"
#include "core/volume.h"

/* What a renderer draws: a scene plus the data it names, already loaded by the caller. */
typedef struct renderer_input {
    const scene  *scn;
    const mesh   *meshes;     /* scn->nmeshes meshes, meshes[i] is scn->mesh[i]; NULL if none */
    const volume *vols;       /* scn->nvolumes volumes, vols[i] is scn->vol[i]; NULL if none */
    pool         *pool;       /* threads to use inside render(); NULL = the calling thread */
    /* Sort-last share of volume 0: render only samples [box_lo, box_hi) of its full grid
     * (vols[0] holds that box plus the ghost layer).  has_box 0 = the whole volume. */
    int           has_box;
    int           box_lo[3], box_hi[3];
    /* Tetrahedral meshes: tets[i] is the data of scn->vol[i] where scn->vol[i].tet (other
     * entries zeroed); NULL if the scene has none. */
    const tetmesh *tets;
    /* Sort-last share clipped to the world box [clip_lo, clip_hi) (infinite bounds allowed;
     * has_clip 0 = no clip).  Mixed scenes (render/volume/mixed.c): keep only the mesh
     * fragments whose world point lies in the box; the mixed renderer then also accepts
     * vols == NULL (a share with no volume content draws its surfaces alone).  Tetrahedral
     * meshes (render/tet/): keep only the part of each ray inside the box. */
    int           has_clip;
    double        clip_lo[3], clip_hi[3];
} renderer_input;

typedef struct renderer {
    const char *name;         /* "raster", "osmesa", "volume", "mixed", "tet" */
    unsigned    planes;       /* IMG_* planes render() fills */
    int         available;    /* 0 when not compiled in (prepare gives MURAL_EUNSUP) */
    const char *about;        /* one line for --help */
    int  (*prepare)(const renderer_input *in, void **state, mural_error *e);
    int  (*render)(void *state, const camera *cam, int width, int height, img_rect tile,
                   image *out, mural_error *e);
    void (*destroy)(void *state);
} renderer;

/* The renderer called `name`, or NULL if there is none (compiled-out ones are found, with
 * available = 0). */
const renderer *renderer_find(const char *name);
/* The i-th renderer of the table (0-based) or NULL past the end: for listing. */
const renderer *renderer_at(int i);

/* The one door to r->render(): checks the arguments (renderer_check_args; state and out
 * not NULL) and only then calls the entry, so entries may assume them.  *out is zeroed
 * first and left empty on any error.  Errors: as renderer_check_args, the entry's. */
int renderer_render(const renderer *r, void *state, const camera *cam, int width, int height,
                    img_rect tile, image *out, mural_error *e);

/* Shared argument check for render(): camera sane (camera_check), 1 <= width, height within
 * core/image.h limits, tile non-empty and inside the frame.  0 or MURAL_EINVAL / MURAL_ERANGE
 * with detail in e. */
int renderer_check_args(const camera *cam, int width, int height, img_rect tile, mural_error *e);

/* The entries, defined one per file (render/raster/raster.c, render/osmesa/osmesa.c, ...). */
extern const renderer renderer_raster;
extern const renderer renderer_osmesa;
extern const renderer renderer_volume;     /* render/volume/entry.c */
extern const renderer renderer_mixed;      /* render/volume/mixed.c: meshes + a volume */
extern const renderer renderer_tet;        /* render/tet/entry.c */

#endif
