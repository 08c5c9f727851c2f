/* Helpers of the mixed renderer (render/volume/mixed.c) for sort-last shares of scenes with
 * meshes inside a volume (doc/sort-last.md, "Mixed scenes"). */
#ifndef MURAL_RENDER_VOLUME_MIXED_H
#define MURAL_RENDER_VOLUME_MIXED_H

#include <stddef.h>   /* core/scene.h uses size_t */

#include "core/mesh.h"
#include "core/scene.h"
#include "core/vmath.h"
#include "core/volume.h"

/* The world region sort-last box [lo, hi) of v's grid owns for mesh fragments: per axis
 * [face(lo), face(hi)) (render/volume/volume.h), with a face on the grid's outer boundary
 * (lo = 0, hi = dim) moved to -inf / +inf, so the boxes of a kd tree tile all of space.
 * The mixed renderer keeps a fragment when its world point lies in it. */
void mixed_box_region(const volume *v, const int lo[3], const int hi[3], double rlo[3],
                      double rhi[3]);

/* Drops in place (keeping the order) the triangles of meshes[0..n) (placed by s->mesh[i].xform)
 * whose world bounding box misses the region [rlo, rhi) widened by a small margin: what
 * is dropped cannot give a fragment inside it, what is kept is clipped by the renderer.
 * Vertices stay.  OUT: *bounds, the world bounds of the kept triangles clipped to the
 * region (an empty box, lo > hi, when none is kept). */
void mixed_keep_region(const scene *s, mesh *meshes, int n, const double rlo[3],
                       const double rhi[3], box3 *bounds);

#endif
