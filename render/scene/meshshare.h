/* A sort-last mesh partition without any node holding the whole mesh (doc/sort-last.md).
 *
 * The master streams the scene's meshes (render/scene/meshvisit.h): world-space vertex positions
 * give the bounding box; then, mesh by mesh, the cell of every vertex on a grid of at most
 * MS_GRID_MAX cells per axis over it (4 bytes a vertex, one mesh at a time) and each
 * triangle counted in its first vertex's cell; a kd tree over the cells (part_kd_cells)
 * balances those triangle counts.  The nodes get the grid and the tree.  A triangle belongs to the leaf whose cells
 * hold its FIRST vertex (world space, ms_cell: the one function master and nodes use).
 *
 * A node loads its share in a few passes over each mesh, holding bit sets over the vertex
 * records plus its share: which vertices lie in its cells; the triangles it keeps and the
 * vertices they use; for a Gouraud mesh without normals also the ring of vertices of every
 * triangle touching a kept vertex, so each kept vertex's area-weighted normal sums exactly
 * the contributions mesh_compute_normals (core/mesh.c) would add over the whole mesh, in the
 * same order with the same arithmetic (bit-identical normals); then the data of the kept
 * vertices.  The result is the mesh the whole-mesh loader would give restricted to the kept
 * triangles (same triangle order; vertices renumbered: ascending record order, or for OBJ
 * meshes split by normal the order of first use). */
#ifndef MURAL_RENDER_SCENE_MESHSHARE_H
#define MURAL_RENDER_SCENE_MESHSHARE_H

#include <stddef.h>

#include "core/err.h"
#include "core/mesh.h"
#include "core/scene.h"
#include "core/vmath.h"

#define MS_GRID_MAX 64

typedef struct ms_grid {
    double lo[3], hi[3];   /* world bounding box of every vertex of the scene */
    int    n[3];           /* cells per axis, 1..MS_GRID_MAX */
} ms_grid;

/* The cell (c[0..2], each in [0, n)) of the world point of mesh-space position pos under
 * xform (mat4_mul_point): floor((w - lo) / (hi - lo) * n), clamped; NaN goes to cell 0. */
void ms_cell(const ms_grid *g, mat4 xform, const float pos[3], int c[3]);

/* Master: the grid over every mesh of s (cells per axis in proportion to the box's
 * extents, the longest getting max_cells, 1..MS_GRID_MAX) and the number of triangles
 * whose first vertex lies in each cell (so a kd tree over them balances the triangles each
 * leaf owns exactly, to the cell).  OUT: *g, *w (n[0]*n[1]*n[2] doubles, x fastest;
 * mem_free it).  Holds no mesh: the grid, and the cell index of every vertex of one mesh
 * (4 bytes each) while counting its triangles.  Errors: MURAL_EINVAL (no mesh, bad max_cells), the
 * streams' (render/scene/meshvisit.h), MURAL_ENOMEM. */
int  ms_scan(const scene *s, int max_cells, ms_grid *g, double **w, mural_error *e);

/* 0 if g is a grid ms_scan could have made (finite box, lo <= hi, 1..MS_GRID_MAX cells). */
int  ms_grid_check(const ms_grid *g);

typedef struct ms_stats {
    size_t tris;        /* triangles kept */
    size_t verts;       /* vertices kept */
    size_t ring;        /* vertices held only while computing normals */
    size_t peak_bytes;  /* most bytes of transient state held at once (bit sets, lists) */
} ms_stats;

/* Node: the share of the leaf with cell box box[6] (lo[3], hi[3], half-open): every
 * triangle of every mesh whose first vertex's cell lies in the box.  OUT: *out, an array of
 * s->nmeshes meshes (render/scene/load.h load_free_meshes), *st (NULL: not wanted).  Errors: the
 * streams', MURAL_ERANGE (over the mesh limits), MURAL_ENOMEM, MURAL_EIO (the file changed
 * between the passes); the message names the file. */
int  ms_load_share(const scene *s, const ms_grid *g, const int box[6], mesh **out,
                   ms_stats *st, mural_error *e);

#endif
