/* Where a scene's data sits in world space, and a camera that fits it: what mural-render,
 * every rank of a parallel run (render/run/params.c run_load_scene) and `mural info` use
 * when a scene file gives no `eye` line (core/scene.h scene.fit).
 *
 * The fit is ParaView's "reset camera": keep the view direction (the scene's `view`, default
 * looking down -z) and `up`; aim at the centre of the bounding sphere of all objects (the
 * half diagonal of their world box), or at the scene's `center` when it gives one; and move
 * the eye back along the view direction until the sphere fits in both the vertical and the
 * horizontal field of view (perspective), or make the orthographic view height hold the
 * sphere's diameter.  Near and far (unless the scene gives them) enclose the sphere, so an
 * orbit about the centre keeps it inside the clip range on every frame.  Every rank computes
 * the same float camera from the same files, so the master need not send it. */
#ifndef MURAL_RENDER_SCENE_FIT_H
#define MURAL_RENDER_SCENE_FIT_H

#include <stddef.h>   /* core/scene.h uses size_t */

#include "core/camera.h"
#include "core/err.h"
#include "core/scene.h"

/* World box of volume i: the sample positions origin .. origin + (dim - 1) * spacing, read
 * from the header only.  Errors: those of load_volume_info (render/scene/loadvol.h). */
int  fit_volume_box(const scene *s, int i, box3 *out, mural_error *e);
/* World box of mesh i: every vertex record through the mesh's transform, streamed
 * (render/scene/meshvisit.h), so the mesh is never held.  Errors: those of mv_open/mv_pass. */
int  fit_mesh_box(const scene *s, int i, box3 *out, mural_error *e);
/* Union of the boxes of every mesh and volume (empty for a scene with no vertices). */
int  fit_scene_box(const scene *s, box3 *out, mural_error *e);

/* The camera `base` fitted to box b for a width x height frame: fit bits as scene.fit (only
 * SCENE_FIT_CENTER, _NEAR, _FAR matter here; the eye is always placed), view direction
 * view_dir.  An empty box gives base unchanged; a box of one point is fitted as a sphere of
 * radius 1. */
camera fit_camera_box(const camera *base, vec3 view_dir, int fit, box3 b, int width, int height);

/* When s->fit has SCENE_FIT_EYE: replaces s->cam by the fitted camera (fit_scene_box,
 * fit_camera_box) and clears s->fit.  Otherwise nothing.  Errors: fit_scene_box's. */
int  fit_scene_camera(scene *s, mural_error *e);

#endif
