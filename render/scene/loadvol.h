/* Loading the volumes a scene names: "builtin:NAME" (render/scene/genvol.h) or a .nrrd/.nhdr file
 * (core/nrrd.h), whole or one sub-box (a sort-last node's share plus its ghost layer). */
#ifndef MURAL_RENDER_SCENE_LOADVOL_H
#define MURAL_RENDER_SCENE_LOADVOL_H

#include <stddef.h>   /* core/scene.h uses size_t */

#include "core/err.h"
#include "core/scene.h"
#include "core/volume.h"

/* Grid of volume `index` of scene s without loading samples: full dims, sample type,
 * spacing and origin (out->data NULL, out->lo = 0, out->hi = dim).  Errors: MURAL_EINVAL
 * (index out of range), MURAL_ENOENT (unknown built-in), those of the file reader. */
int load_volume_info(const scene *s, int index, volume *out, mural_error *e);

/* Loads samples [lo, hi) (NULL, NULL = all) of volume `index` of scene s into *out, which the
 * caller owns and frees with volume_fini.  File paths are resolved against s->dir.  On
 * failure *out is zeroed.  Errors: MURAL_EINVAL (index or box), MURAL_ENOENT (unknown
 * built-in), MURAL_EUNSUP (not a builtin:, .nrrd or .nhdr path), MURAL_ENOMEM and those of
 * core/nrrd.h (MURAL_EIO, MURAL_EFORMAT, MURAL_ETRUNC ...), detail in e. */
int load_volume(const scene *s, int index, const int lo[3], const int hi[3], volume *out,
                mural_error *e);

#endif
