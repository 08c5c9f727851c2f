/* Renderers of tetrahedral meshes (core/tetmesh.h): one node's image of the emission-
 * absorption integral along every pixel's ray (doc/irregular.md has the details).
 *
 * Model:
 *  - The scalar is linear inside each cell; along a ray a cell gives a segment [t0, t1) with
 *    the values at its ends.  Segments of one ray never overlap (cells do not), so sorting
 *    them by t0 is their visibility order, whatever cycles the cells' visibility has.
 *  - Optics as the regular-grid caster (render/volume/volume.h): transfer function tf,
 *    opacity a per tf->ref_step, extinction -ln(1 - a) per ref_step, front-to-back over.
 *  - Integrators (tr_options.integ):
 *      TR_SAMPLE     samples on the ray lattice t_k = k * step (the volume caster's rule),
 *                    opacity corrected to 1 - (1 - a)^(step / ref_step);
 *      TR_PREINT     each cell segment (cut into pieces of at most `step` when step > 0)
 *                    integrated exactly in opacity from 1D integral tables of the
 *                    extinction, its colour the opacity-weighted mean over the piece;
 *      TR_REFERENCE  double precision, midpoint rule on pieces short in length and in
 *                    value (at most mean edge / 256 and a quarter transfer-function entry):
 *                    the accuracy yardstick.
 *  - Strategies (tr_options.method): TR_LSRC, the lazy sweep (render/tet/lsrc.c), and
 *    TR_BRUTE, every ray against every cell (render/tet/brute.c, slow, for tests).  Both
 *    give each ray the same segments, so with the same integrator their pixels agree.
 *  - Rays: through the pixel centre moved by (TR_JX, TR_JY) pixels, a fixed offset far
 *    below what an image shows, so that rays of axis-aligned views do not run exactly along
 *    mesh edges, through vertices or in shared faces (where each cell on the boundary would
 *    claim the same segment).  Shared faces give bit-identical plane equations to both
 *    cells, so one cell's exit is its neighbour's entry exactly.
 *  - Clip box (sort-last): with has_clip, a ray keeps only its part inside the half-open
 *    box [lo, hi) (the same ray parameters in every box), so boxes that tile space take
 *    every segment once and composite to the one-node image.
 *  - Pixels depend only on the frame, camera, mesh and options, never on the tile. */
#ifndef MURAL_RENDER_TET_TET_H
#define MURAL_RENDER_TET_TET_H

#include <stddef.h>

#include "core/err.h"
#include "core/image.h"
#include "core/tetmesh.h"
#include "core/tf.h"
#include "render/partition/partition.h"
#include "render/volume/volume.h"

#define TR_JX 0.000123   /* ray offsets in pixels (see above) */
#define TR_JY 0.0000789

enum { TR_SAMPLE = 0, TR_PREINT = 1, TR_REFERENCE = 2 };
enum { TR_LSRC = 0, TR_BRUTE = 1 };

typedef struct tr_stats {
    long long rays;        /* rays that met at least one cell */
    long long segments;    /* cell segments integrated */
    long long tests;       /* ray-cell intersection tests */
    long long events;      /* sweep events (vertices popped) */
} tr_stats;

typedef struct tr_options {
    int       method;      /* TR_LSRC or TR_BRUTE */
    int       integ;       /* TR_SAMPLE, TR_PREINT, TR_REFERENCE */
    double    step;        /* world units; <= 0: half the mean edge length (TR_PREINT:
                              0 = one piece per cell segment) */
    float     ert;         /* stop a ray once alpha >= ert; >= 1 or <= 0: off */
    int       has_clip;
    double    clip_lo[3], clip_hi[3];
    tr_stats *stats;       /* OUT, optional */
} tr_options;

/* What a prepared mesh holds: per cell its face planes, scalar gradient and value range;
 * per vertex the cells around it.  Opaque. */
typedef struct tr_mesh tr_mesh;

/* Defaults: LSRC, sampled, automatic step, no termination, no clip, no stats. */
void tr_options_default(tr_options *o);

/* Prepares m (kept by pointer: it must outlive *out).  Errors: MURAL_ENOMEM, MURAL_ERANGE. */
int  tr_mesh_create(const tetmesh *m, tr_mesh **out, mural_error *e);
void tr_mesh_destroy(tr_mesh *pm);          /* accepts NULL */
size_t tr_mesh_bytes(const tr_mesh *pm);
double tr_mesh_mean_edge(const tr_mesh *pm);

/* Renders view->tile (w or h <= 0: the whole frame) into *out: IMG_RGBAF, premultiplied,
 * tile-sized, out->x, y its place in the frame.  Errors: MURAL_EINVAL (camera, frame, tile,
 * options), MURAL_ERANGE (frame size; a step so small that over 2^40 steps lie between the
 * eye and the far side of the mesh), MURAL_ENOMEM. */
int  tr_render(const tr_mesh *pm, const tf1d *tf, const vr_view *view, const tr_options *o,
               image *out, mural_error *e);

/* ---- sort-last (render/tet/split.c) ---- */
/* kd tree of `parts` leaves over m's vertices: each node cut on the longest axis of its
 * vertices' bounds so the low side (coordinate < cut) holds floor(k/2)/k of them (k = the
 * node's parts); leaves numbered low side first.  box[leaf] = lo[3], hi[3] of its half-open
 * region (outer faces infinite).  Errors: MURAL_EINVAL, MURAL_ENOMEM. */
int  tr_partition(const tetmesh *m, int parts, part_tree *out, double (*box)[6], mural_error *e);
/* box[leaf] of every leaf of a tree made by tr_partition (or received over the wire: the
 * regions follow from the cuts alone). */
void tr_tree_boxes(const part_tree *t, double (*box)[6]);
/* The leaf whose region holds point p. */
int  tr_leaf_of(const part_tree *t, const float p[3]);
/* The leaf cell c belongs to: the one holding most of its vertices, ties the lowest. */
int  tr_owner(const part_tree *t, const tetmesh *m, size_t c);
/* What leaf `leaf` (region box) renders: its own cells plus the cells of others whose
 * bounds meet its region (ghosts: rays clipped to the region take only their part), as a
 * new mesh *out; *owned (optional) = its own cells.  Errors: MURAL_ENOMEM. */
int  tr_share(const tetmesh *m, const part_tree *t, const double box[6], int leaf,
              tetmesh *out, size_t *owned, mural_error *e);

#endif
