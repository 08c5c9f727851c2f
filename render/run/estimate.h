/* The adaptive balancer's cost estimate for sort-first: per screen cell, the primitives
 * that overlap it weighted by inverse size (Mueller's MAHD estimate, through
 * render/balance's cost map), plus a small cost per covered pixel and per pixel of the
 * screen.  The master holds the meshes for this (doc/sort-first.md says why). */
#ifndef MURAL_RENDER_RUN_ESTIMATE_H
#define MURAL_RENDER_RUN_ESTIMATE_H

#include "core/mesh.h"
#include "core/scene.h"
#include "render/balance/balance.h"

#define EST_CELL       16       /* pixels per cost-map cell side */
#define EST_PRIM       1.0      /* cost of one triangle's setup */
#define EST_PIXEL      (1.0 / 64) /* cost of one pixel of a triangle's bounding box */
#define EST_BACKGROUND (1.0 / 256) /* cost of any pixel (clear, encode) */

/* Loads the scene's meshes (none for a volume scene) and sets up the cost map.  OUT. */
int  est_open(const scene *s, mesh **meshes, int *n, lb_costmap *m, mural_error *e);
void est_close(mesh *meshes, int n, lb_costmap *m);
/* Fills and finishes m for frame `frame` of s's camera path. */
int  est_costmap(const scene *s, const mesh *meshes, int n, int frame, lb_costmap *m);

#endif
