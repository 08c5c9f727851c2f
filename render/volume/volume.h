/* The volume ray caster: one node's image of a regular-grid volume, whole or one sub-box.
 *
 * Model (doc/volume.md has the details and the measured figures):
 *  - The volume's domain is the box spanned by its sample positions,
 *    [origin, origin + (dim-1)*spacing] per axis; values are trilinear between samples.
 *  - Samples along a ray sit on ONE lattice that depends only on the ray: t_k = k * step,
 *    measured from the ray's origin (the eye, or for orthographic cameras the eye plane).
 *    Samples nearer than znear or at/after zfar are not taken.
 *  - A sub-box is given by sample indices [lo, hi) of the full grid (boxes that tile the
 *    index grid tile the domain).  It owns the world region [face(lo), face(hi)) per axis,
 *    where face(i) = origin + (i - 0.5) * spacing for 0 < i < dim, face(0) = origin and
 *    face(dim) = origin + (dim-1) * spacing: the boundary between two boxes lies half way
 *    between their sample layers.  A lattice sample belongs to the box whose half-open region
 *    contains its computed position (the same float/double expression in every box), so
 *    boxes that tile the volume take every sample exactly once, and compositing their images
 *    front to back gives the whole-volume image up to float rounding.
 *  - Interpolating inside the region [face(lo), face(hi)) reads samples lo-1 .. hi (clipped
 *    to the grid), and so do the gradients (central differences half a voxel apart): the
 *    volume passed in must hold at least [max(lo-1,0), min(hi+1,dim)) - one ghost layer.
 *  - Sampling: trilinear by default; opt->nearest takes the nearest sample instead (round
 *    to nearest voxel, ties up), which a box never needs a ghost layer for.
 *  - Transfer function: core/tf.h (a label table, tf->label, is looked up exactly at
 *    integer values, and turns pre-integration off); the opacity of each sample is corrected for the step,
 *    a' = 1 - (1 - a)^(step / ref_step); colour is premultiplied, compositing is front to
 *    back with the over operator: C += (1 - A) a' c, A += (1 - A) a'.
 *  - Early ray termination stops a ray once A >= ert (the alpha it misses is at most 1-ert).
 *  - Empty-space skipping: a min/max grid over bricks of cells; a brick whose value range
 *    the transfer function maps to zero opacity (tf_max_opacity) is stepped over in whole
 *    lattice steps.  Skipped samples would have added exactly zero, so the image is
 *    bit-identical with skipping on or off.
 *  - Optional Lambert shading with the gradient (two-sided), ambient + sum of lights.
 *  - Reference mode: double precision throughout, exact transfer-function lookups, no early
 *    termination, no skipping: the accuracy yardstick.
 *  - Pixels: ray through pixel centre (px + 0.5, py + 0.5) of the full frame, rows top-down
 *    (core/vmath.h).  A pixel's value depends only on the frame, camera, volume, box and
 *    options, never on the tile or the number of threads, so tiles are bit-identical to
 *    the full frame and output is the same for any thread count. */
#ifndef MURAL_RENDER_VOLUME_VOLUME_H
#define MURAL_RENDER_VOLUME_VOLUME_H

#include <stddef.h>   /* core/scene.h uses size_t */

#include "core/camera.h"
#include "core/err.h"
#include "core/image.h"
#include "core/pool.h"
#include "core/scene.h"
#include "core/tf.h"
#include "core/vmath.h"
#include "core/volume.h"

/* Counters of one render (summed over tiles; the same for any thread count). */
typedef struct vr_stats {
    long long rays;        /* rays that entered the box region */
    long long samples;     /* lattice samples looked up */
    long long skipped;     /* lattice samples stepped over in empty bricks */
    long long terminated;  /* rays stopped early by the threshold */
} vr_stats;

typedef struct vr_options {
    double    step;        /* world distance between samples; <= 0: half the smallest
                              spacing (an eighth in reference mode); NaN/inf: EINVAL */
    float     ert;         /* stop a ray once its alpha >= ert; >= 1 (or <= 0) turns it off */
    int       skip;        /* 1: empty-space skipping with a min/max brick grid */
    int       shade;       /* 1: gradient Lambert shading with the view's lights */
    int       reference;   /* 1: reference mode (double, no termination, no skipping) */
    pool     *pool;        /* threads to use; NULL: create `threads` workers for the call */
    int       threads;     /* used when pool is NULL: 1 = the caller only, 0 = all CPUs */
    int       tile;        /* side of the square pixel tiles handed to threads; 0 = 32 */
    int       brick;       /* brick side of the grid built when skipping and bricks == NULL:
                              4, 8, 16 or 32; 0 = 16 */
    int       preint;      /* 1: pre-integrated transfer function (a 2D table over the values
                              at both ends of each step; doc/volume.md) */
    int       nearest;     /* 1: nearest-neighbour sampling (the sample whose cell of the
                              box model contains the point; shading still uses the
                              trilinear gradient); runs the generic loop */
    int       generic;     /* 1: the generic loop (samplers through function pointers)
                              instead of the one specialised for the sample type; the same
                              pixels bit for bit, for tests */
    vr_stats *stats;       /* OUT, optional: counters of the call */
    /* Opaque surfaces (mixed scenes, render/volume/mixed.c): window depth (core/vmath.h,
     * 1.0 = no surface) per pixel of the frame rectangle zrect, rows top-down.  The ray of a
     * pixel inside zrect with depth d < 1 takes only the samples in front of the surface,
     * t_k < vr_depth_t(d) (see there).  NULL: no limit. */
    const float *zlim;
    img_rect     zrect;
} vr_options;

/* What is seen: the camera, the full frame, the part of it to render, the lights. */
typedef struct vr_view {
    camera      cam;
    int         width, height;     /* full frame */
    img_rect    tile;              /* frame pixels to render; w or h <= 0: the whole frame */
    float       ambient;
    int         nlights;
    scene_light light[SCENE_MAX_LIGHTS];
} vr_view;

/* The min/max brick grid of one volume (what it holds): opaque. */
typedef struct vr_bricks vr_bricks;

/* The termination threshold of the renderer entry (and so of mural-render and every node)
 * when the scene gives none: 1 - 1/1024.  Boxes composited in sort-last differ from the
 * single-node image by at most (1 - ert) / ert < 1/1000 per channel. */
#define VR_ENTRY_ERT (1.0f - 1.0f / 1024.0f)

/* Defaults: step 0 (automatic), ert 0.99, skipping on, no shading, not reference, caller
 * thread only, 32-pixel tiles, no stats. */
void vr_options_default(vr_options *o);

/* Fills *view from scene s for frame `frame`: scene_camera(), size, ambient and lights,
 * whole-frame tile. */
void vr_view_from_scene(const scene *s, int frame, vr_view *view);

/* World coordinate of the boundary before sample layer `index` (0..dim) on `axis` of v's
 * full grid (see face() above).  The same value for every box of the grid. */
double vr_face(const volume *v, int axis, int index);

/* World region [face(lo), face(hi)) owned by box [lo, hi) (NULL, NULL = whole grid). */
box3 vr_box_region(const volume *v, const int lo[3], const int hi[3]);

/* Frame rectangle (clipped to the frame, not to view->tile) that contains every pixel whose
 * ray can meet box [lo, hi) of v: the projection of the region's 8 corners, widened by a
 * pixel; the whole frame when a corner is at or behind the eye plane.  Empty if the box is
 * off-screen. */
img_rect vr_box_rect(const volume *v, const int lo[3], const int hi[3], const vr_view *view);

/* Builds the min/max grid of the samples v holds, bricks of `brick` cells per side (4, 8,
 * 16 or 32; 0 = 16).  *out is the caller's (vr_bricks_destroy).  It refers to v by its
 * box and data pointer and stays valid while v does.  Errors: MURAL_EINVAL, MURAL_ENOMEM. */
int  vr_bricks_create(const volume *v, int brick, vr_bricks **out, mural_error *e);
void vr_bricks_destroy(vr_bricks *b);     /* accepts NULL */

/* Renders box [lo, hi) of v's full grid (NULL, NULL = the whole grid) as seen by view.
 * v must hold the box plus its ghost layer (above).  tf maps sample values; opt NULL =
 * defaults.  bricks: a grid from vr_bricks_create for this v, or NULL (built for the call
 * when skipping is on).
 * *out receives an IMG_RGBAF image (premultiplied, clear = 0) of the rectangle
 * vr_box_rect() intersected with view->tile, with out->x, out->y its place in the frame;
 * when that rectangle is empty *out is zeroed (width 0) and 0 is returned.  The caller owns
 * *out (image_fini).  Thread-safe for distinct outputs; uses opt->pool exclusively during
 * the call.
 * Errors: MURAL_EINVAL (bad camera, frame or tile, box not inside the grid, ghost layer
 * missing, spacing not > 0 and finite, bad step, tf or bricks not for v), MURAL_ERANGE
 * (frame too big, over 2^24 samples per ray, or the volume so many steps from the eye -
 * 2^24, 2^50 in reference mode - that lattice indices would not be exact), MURAL_ENOMEM,
 * MURAL_ESYS (threads); e says which. */
int  vr_render(const volume *v, const int lo[3], const int hi[3], const tf1d *tf,
               const vr_view *view, const vr_options *opt, const vr_bricks *bricks,
               image *out, mural_error *e);

/* `step auto DB` (doc/volume.md): the largest of the steps 4, 2, 1, 1/2, 1/4, 1/8 voxel
 * (times the smallest spacing) whose estimated PSNR against the exact image is at least
 * target_db, estimated from renders of the whole volume on a reduced image (longer side 96
 * pixels) with opt's other settings; 1/8 voxel if none meets it.  *step gets the world
 * step, *est_db (optional) its estimate.  Errors: MURAL_EINVAL and those of vr_render. */
int  vr_step_auto(const volume *v, const tf1d *tf, const vr_view *view, const vr_options *opt,
                  const vr_bricks *bricks, double target_db, double *step, double *est_db,
                  mural_error *e);

#endif
