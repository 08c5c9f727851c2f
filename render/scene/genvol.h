/* Procedural volumes, so the volume renderer and its tests run with no data files.
 *
 * A scene names one as "builtin:NAME".  Each sample is a pure function of its full-grid
 * index, so a node of a sort-last run generates only its box [lo, hi) and gets exactly the
 * samples the whole grid would hold there.  The volumes:
 *   blobs    128^3 float in [0,1]: a sum of Gaussian blobs (the built-in "volume" scene)
 *   blobs8   the same field as uint8 (round(255 * value))
 *   blobs16  the same field as uint16 (round(65535 * value))
 *   slab     16 x 16 x 9 float, every sample 1.0: a homogeneous slab, 1 world unit thick in z
 *            (z in [-0.5, 0.5]), 3.75 x 3.75 in x and y, for opacity tests
 *   phantom  256^3 uint8: a 3D Shepp-Logan head phantom in [-1,1]^3 with smoothed edges and a
 *            faint texture, values round(255 * intensity) (skull 255, brain about 51)
 * Every volume is centred on the world origin. */
#ifndef MURAL_RENDER_SCENE_GENVOL_H
#define MURAL_RENDER_SCENE_GENVOL_H

#include "core/err.h"
#include "core/tf.h"
#include "core/volume.h"

/* Grid description of a procedural volume, without generating it. */
typedef struct genvol_info {
    int      dim[3];
    vol_type type;
    double   spacing[3];
    double   origin[3];
} genvol_info;

/* The i-th built-in volume's name (i from 0) or NULL past the end: for listing. */
const char *genvol_name(int i);

/* Fills *out for the volume called `name` (without the "builtin:" prefix).  Cheap.
 * Errors: MURAL_ENOENT (no such volume; e says which names exist). */
int genvol_query(const char *name, genvol_info *out, mural_error *e);

/* Generates samples [lo, hi) of volume `name` into *out (volume_init'ed here: out->dim is the
 * full grid, spacing and origin set).  lo and hi NULL = the whole grid.  The caller owns *out
 * (volume_fini).  On failure *out is zeroed.  Errors: MURAL_ENOENT, MURAL_EINVAL (box not
 * inside the grid or empty), MURAL_ENOMEM.  Thread-safe. */
int genvol_build(const char *name, const int lo[3], const int hi[3], volume *out,
                 mural_error *e);

/* A transfer function that shows volume `name` well (values scaled to its sample type):
 * blobs*: transparent below 0.2, blue to orange to white with rising opacity, ref_step
 * 0.02; slab: constant colour (0.8, 0.4, 0.2), opacity 0.05 per 0.1.  Errors: MURAL_ENOENT. */
int genvol_default_tf(const char *name, tf1d *out, mural_error *e);

#endif
