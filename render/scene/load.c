/* Mesh loading by path kind. */
#include "render/scene/load.h"
#include "core/fileio.h"
#include "render/scene/genmesh.h"
#include "core/mem.h"
#include "core/obj.h"
#include "core/ply.h"
#include "core/stl.h"


#include <string.h>

static int load_any(const scene *s, int index, mesh *out, mural_error *e);

int load_mesh(const scene *s, int index, mesh *out, mural_error *e)
{
    int rc = load_any(s, index, out, e);
    if (rc || s->mesh[index].shading != SHADE_GOURAUD || out->nrm) return rc;
    /* normals from the whole mesh, before any node keeps only its share of it */
    if ((rc = mesh_compute_normals(out)) != 0) {
        mesh_fini(out);
        return err_set(e, rc, "%s: out of memory computing normals", s->mesh[index].path);
    }
    return 0;
}

static int load_any(const scene *s, int index, mesh *out, mural_error *e)
{
    memset(out, 0, sizeof *out);
    if (!s || index < 0 || index >= s->nmeshes || index >= SCENE_MAX_MESHES)
        return err_set(e, MURAL_EINVAL, "load: no mesh %d in the scene", index);
    const char *path = s->mesh[index].path;
    if (strncmp(path, "builtin:", 8) == 0) return genmesh_build(path + 8, out, e);
    char full[2 * SCENE_PATH_MAX + 2];
    if (scene_resolve(s, path, full, sizeof full))
        return err_set(e, MURAL_ERANGE, "%s: path too long", path);
    if (file_has_suffix(path, ".ply")) return ply_load(full, out, e);
    if (file_has_suffix(path, ".obj")) return obj_load(full, out, e);
    if (file_has_suffix(path, ".stl")) return stl_load(full, out, e);
    return err_set(e, MURAL_EUNSUP, "%s: unknown mesh type (expected .ply, .obj, .stl or "
                   "builtin:)", path);
}

int load_meshes(const scene *s, mesh **out, mural_error *e)
{
    *out = NULL;
    if (s->nmeshes <= 0) return 0;
    mesh *m = mem_calloc((size_t)s->nmeshes, sizeof *m);
    if (!m) return err_set(e, MURAL_ENOMEM, "load: out of memory");
    for (int i = 0; i < s->nmeshes; i++) {
        int rc = load_mesh(s, i, &m[i], e);
        if (rc) { load_free_meshes(m, i); return rc; }
    }
    *out = m;
    return 0;
}

void load_free_meshes(mesh *meshes, int n)
{
    if (!meshes) return;
    for (int i = 0; i < n; i++) mesh_fini(&meshes[i]);
    mem_free(meshes);
}
