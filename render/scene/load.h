/* Loading the data a scene names: meshes from "builtin:NAME" (render/scene/genmesh.h), .ply
 * (core/ply.h) and .obj (core/obj.h), relative paths resolved against the scene's folder. */
#ifndef MURAL_RENDER_SCENE_LOAD_H
#define MURAL_RENDER_SCENE_LOAD_H

#include <stddef.h>   /* core/scene.h uses size_t */

#include "core/err.h"
#include "core/mesh.h"
#include "core/volume.h"
#include "core/scene.h"

/* Loads mesh `index` of s into *out (caller mesh_fini()s it).  A Gouraud-shaded mesh without
 * normals gets area-weighted vertex normals here, from the whole mesh, so that a sort-last
 * node that keeps only part of the triangles still lights every vertex as one node would.
 * Errors: MURAL_EINVAL (index), MURAL_ENOENT (unknown builtin), MURAL_EUNSUP (file type not supported), the loaders' codes;
 * the message names the path. */
int  load_mesh(const scene *s, int index, mesh *out, mural_error *e);
/* Loads all s->nmeshes meshes into a new array *out (free with load_free_meshes).  On
 * failure nothing is left allocated. */
int  load_meshes(const scene *s, mesh **out, mural_error *e);
void load_free_meshes(mesh *meshes, int n);   /* accepts NULL */

/* Volumes: load_volume() and load_volume_info() live in render/scene/loadvol.h (whole grid or one
 * sub-box, "builtin:NAME" or .nhdr / .nrrd). */
#include "render/scene/loadvol.h"

#endif
