/* Procedural meshes, so every built-in scene runs with no data files.  Scenes name them as
 * "builtin:NAME" (render/scene/load.c).
 *
 *   sphere   UV sphere, radius 1, 96 rings x 192 segments (36,864 triangles), normals
 *   torus    torus, radii 1 and 0.35, 64 x 128 (16,384 triangles), normals
 *   terrain  height field over [-2,2]^2 at y ~ 0, 128 x 128 cells (32,768 triangles), vertex
 *            colours by height, no normals
 *   cube     unit cube [-0.5,0.5]^3, 12 triangles, flat normals per face
 *   skewed   16 small spheres packed into x, y in [0.55, 1.0] (the top-right corner of the
 *            default camera's view), 4 x 4 x 2 x 24 x 48 = 36,864 triangles, vertex colours
 *   big      UV sphere, 1000 rings x 2000 segments: 4,000,000 triangles (benchmarks)
 * All triangles are counter-clockwise seen from outside (OpenGL front faces).  UV spheres
 * have zero-area triangles at the poles, on purpose: renderers must drop them. */
#ifndef MURAL_RENDER_SCENE_GENMESH_H
#define MURAL_RENDER_SCENE_GENMESH_H

#include "core/err.h"
#include "core/mesh.h"

/* Builds mesh `name` into *out (caller mesh_fini()s it).  Errors: MURAL_ENOENT for an unknown
 * name (the message lists the known ones), MURAL_ENOMEM. */
int genmesh_build(const char *name, mesh *out, mural_error *e);
/* Counts and attributes of mesh `name`, without generating it.  Errors: MURAL_ENOENT. */
typedef struct genmesh_counts { size_t nverts, ntris; int normals, colors; } genmesh_counts;
int genmesh_info(const char *name, genmesh_counts *out, mural_error *e);
/* Generates mesh `name` without holding it: vertex(i, ...) for every vertex in order (nrm /
 * col NULL when the shape has none), tri(v) for every triangle in order, exactly the data
 * genmesh_build stores; a NULL callback skips that part's work.  A callback's non-zero
 * return stops the walk and is returned.  Errors: MURAL_ENOENT. */
typedef struct genmesh_visitor {
    void *ud;
    int (*vertex)(void *ud, size_t i, const float pos[3], const float *nrm, const uint8_t *col);
    int (*tri)(void *ud, const uint32_t v[3]);
} genmesh_visitor;
int genmesh_visit(const char *name, const genmesh_visitor *v, mural_error *e);
/* NULL-terminated list of the names. */
const char *const *genmesh_names(void);

#endif
