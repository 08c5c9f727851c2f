/* What a scene's data is, for `mural info` (tools/lib/cmd_info.c): per volume its grid and
 * where it sits in world space, sample type, value range, a histogram, how much of it the
 * transfer function makes visible, bytes in memory and on disk; per mesh its counts, model
 * and world bounds and bytes; and the camera the scene would render with (render/scene/fit.h).
 * Everything is computed here; the command only formats it. */
#ifndef MURAL_RENDER_SCENE_INFO_H
#define MURAL_RENDER_SCENE_INFO_H

#include <stddef.h>

#include "core/camera.h"
#include "core/err.h"
#include "core/scene.h"
#include "core/volume.h"

#define INFO_BINS 16

typedef struct info_volume {
    volume    grid;            /* dims, type, spacing, origin; data NULL */
    box3      world;           /* fit_volume_box */
    double    vmin, vmax, mean;
    double    hist_lo, hist_hi;           /* bins of equal width over [hist_lo, hist_hi]:
                                             [0, 256) for uint8, else [vmin, vmax] */
    unsigned long long hist[INFO_BINS];   /* samples per bin; the last bin holds hist_hi */
    unsigned long long nsamples;
    int       ndistinct;       /* uint8 only: distinct values (0 for other types) */
    int       distinct[INFO_BINS];        /* ascending, when ndistinct <= INFO_BINS */
    unsigned long long distinct_count[INFO_BINS];
    double    tf_lo, tf_hi;    /* the scene's transfer-function value range (raw values) */
    double    visible;         /* fraction of samples where the tf opacity is > 0 */
    size_t    mem_bytes;       /* samples held when loaded whole */
    long long disk_bytes;      /* header plus data file(s); 0 for built-ins */
} info_volume;

typedef struct info_mesh {
    size_t    nverts, ntris;
    int       has_nrm, has_col;
    box3      model, world;    /* vertex bounds before and after the scene's transform */
    size_t    mem_bytes;       /* mesh_bytes of the loaded mesh */
    long long disk_bytes;      /* 0 for built-ins */
} info_mesh;

/* Loads volume i of s whole and fills *out.  Errors: the loaders' (render/scene/loadvol.h). */
int  info_volume_get(const scene *s, int i, info_volume *out, mural_error *e);
/* Loads mesh i of s and fills *out.  Errors: the loaders' (render/scene/load.h). */
int  info_mesh_get(const scene *s, int i, info_mesh *out, mural_error *e);
/* The camera frame 0 would use (fitted when the scene has no eye), whether it was fitted,
 * and *world the box of every object (fit_scene_box; its bounding sphere is the one a fit
 * uses: centre box3_center, radius half the diagonal).  Errors: fit_scene_box's. */
int  info_camera(const scene *s, camera *cam, int *fitted, box3 *world, mural_error *e);
/* Fraction of the 8 corners of box b inside the view of cam for a width x height frame
 * (between near and far, inside the image): 1 means the box is wholly on screen. */
double info_box_on_screen(const camera *cam, int width, int height, box3 b);

/* Name of a sample type: "uint8", "uint16", "float32". */
const char *info_type_name(vol_type t);

#endif
