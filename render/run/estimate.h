/* The adaptive balancer's cost estimate for sort-first: per screen cell, the primitives
 * that overlap it weighted by inverse size (Mueller's MAHD estimate, through
 * render/balance's cost map), plus a small cost per covered pixel and per pixel of the
 * screen.  The master holds the meshes for this (doc/sort-first.md says why). */
#ifndef MURAL_RENDER_RUN_ESTIMATE_H
#define MURAL_RENDER_RUN_ESTIMATE_H

#include "core/mesh.h"
#include "core/scene.h"
#include "render/balance/balance.h"

/* Weights measured with the rasterizer's per-tile economies (group culling, vertex cache;
 * doc/renderers.md, "Per-tile cost", tools/mural-bench-tiles and render CPU of the test
 * suite's skewed scene): a triangle costs some 50-100 ns to shade, set up and bin, a covered
 * pixel some 20 ns more to fill, and a pixel with no geometry only about 0.5 ns (clear and
 * encode; a tile no group reaches skips all vertex and setup work).  The background weight
 * was 0.3 when every call shaded and set up the whole scene.  Only ratios matter. */
#define EST_CELL       16       /* pixels per cost-map cell side */
#define EST_PRIM       1.0      /* one triangle */
#define EST_PIXEL      0.2      /* one pixel of a triangle's bounding box */
#define EST_BACKGROUND 0.005    /* any pixel of the screen */

/* Loads the scene's meshes (none for a volume scene) and sets up the cost map.  OUT. */
int  est_open(const scene *s, mesh **meshes, int *n, lb_costmap *m, mural_error *e);
void est_close(mesh *meshes, int n, lb_costmap *m);
/* Fills and finishes m for frame `frame` of s's camera path. */
int  est_costmap(const scene *s, const mesh *meshes, int n, int frame, lb_costmap *m);

#endif
