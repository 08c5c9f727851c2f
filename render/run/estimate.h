/* The adaptive balancer's cost estimate for sort-first: per screen cell, the primitives
 * that overlap it weighted by inverse size (Mueller's MAHD estimate, through
 * render/balance's cost map), plus a small cost per covered pixel and per pixel of the
 * screen.  The master holds the meshes for this (doc/sort-first.md says why). */
#ifndef MURAL_RENDER_RUN_ESTIMATE_H
#define MURAL_RENDER_RUN_ESTIMATE_H

#include "core/mesh.h"
#include "core/scene.h"
#include "render/balance/balance.h"

/* Weights fitted to the rasterizer with its per-tile economies (group culling, vertex cache;
 * doc/renderers.md, "Per-tile cost"): regions of adaptive plans rendered alone, best of 15
 * CPU times, against their estimates (doc/sort-first-balance.md, "Calibration").  A triangle
 * counts 1; its fill counts EST_PIXEL per pixel it really covers (its projected area, spread
 * evenly over its bounding box: the box alone overcharges the slivers near a sphere's poles,
 * which was the largest error); a pixel with no geometry only EST_BACKGROUND.  Only ratios
 * matter. */
#define EST_CELL       16       /* pixels per cost-map cell side */
#define EST_PRIM       1.0      /* one triangle */
#define EST_PIXEL      3.0      /* one covered pixel */
#define EST_BACKGROUND 0.005    /* any pixel of the screen */
#define EST_SAMPLE     65536    /* a mesh of more triangles is sampled down to about this many */

/* Loads the scene's meshes (none for a volume scene) and sets up the cost map.  OUT. */
int  est_open(const scene *s, mesh **meshes, int *n, lb_costmap *m, mural_error *e);
void est_close(mesh *meshes, int n, lb_costmap *m);
/* Fills and finishes m for frame `frame` of s's camera path.  0 or MURAL_ENOMEM. */
int  est_costmap(const scene *s, const mesh *meshes, int n, int frame, lb_costmap *m);

#endif
