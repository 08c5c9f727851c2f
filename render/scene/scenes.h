/* Built-in scenes: procedural, so mural-render and the tests run with no data files.
 *
 *   mesh     sphere, torus, cube and terrain, lit by two lights, Gouraud and flat shading,
 *            one back-face culled object; about 86,000 triangles, 512 x 512, 36-frame orbit
 *   skewed   16 small spheres all in the top-right corner of the frame (load-balance stress)
 *   sphere   one lit Gouraud sphere, the OSMesa-versus-rasterizer test mesh
 *   big      the 4-million-triangle sphere at 1024 x 1024 (benchmarks)
 *   volume   the "builtin:blobs" volume (render/scene/genvol.c) with an orange-to-white transfer
 *            function
 *   mixed    a sphere and a torus inside the blobs volume (the mixed renderer,
 *            render/volume/mixed.c), 36-frame orbit
 * Mesh scenes name meshes "builtin:NAME" (render/scene/genmesh.h); volumes "builtin:NAME"
 * (render/scene/genvol.h). */
#ifndef MURAL_RENDER_SCENE_SCENES_H
#define MURAL_RENDER_SCENE_SCENES_H

#include <stddef.h>   /* core/scene.h uses size_t */

#include "core/err.h"
#include "core/scene.h"

/* Fills *out with built-in scene `name`.  0, or MURAL_ENOENT for an unknown name. */
int scenes_get(const char *name, scene *out);
/* NULL-terminated list of the built-in scene names, in a fixed order. */
const char *const *scenes_list(void);
/* 1 if the scene draws volumes and no mesh (so wants the volume renderer), else 0. */
int scenes_is_volume(const scene *s);

#endif
