/* Volume loading by scene path: dispatch on the "builtin:" prefix or the file extension
 * (.nrrd/.nhdr: core/nrrd.h; .vtk/.vti: core/vtk.h). */
#include "render/scene/loadvol.h"
#include "core/fileio.h"
#include "render/scene/genvol.h"
#include "core/nrrd.h"
#include "core/vtk.h"

#include <string.h>

#define BUILTIN "builtin:"

static int check_index(const scene *s, int index, mural_error *e)
{
    if (!s || index < 0 || index >= s->nvolumes || index >= SCENE_MAX_VOLUMES)
        return err_set(e, MURAL_EINVAL, "volume %d: scene has %d volume(s)", index,
                       s ? s->nvolumes : 0);
    return 0;
}

/* 1 for a VTK volume (.vtk legacy, .vti XML), 0 for NRRD. */
static int is_vtk(const char *path)
{
    return file_has_suffix(path, ".vtk") || file_has_suffix(path, ".vti");
}

/* Resolves the scene path of a volume file into buf; MURAL_EUNSUP for other extensions. */
static int nrrd_path(const scene *s, const char *path, char *buf, size_t n, mural_error *e)
{
    if (!file_has_suffix(path, ".nrrd") && !file_has_suffix(path, ".nhdr") && !is_vtk(path))
        return err_set(e, MURAL_EUNSUP, "%s: not a builtin:NAME, .nrrd, .nhdr, .vtk or .vti "
                       "volume", path);
    if (scene_resolve(s, path, buf, n))
        return err_set(e, MURAL_ERANGE, "%s: path too long with the scene folder", path);
    return 0;
}

int load_volume_info(const scene *s, int index, volume *out, mural_error *e)
{
    memset(out, 0, sizeof *out);
    int rc = check_index(s, index, e);
    if (rc) return rc;
    const char *path = s->vol[index].path;
    if (strncmp(path, BUILTIN, strlen(BUILTIN)) != 0) {
        char full[SCENE_PATH_MAX * 2];
        nrrd_info ni;
        rc = nrrd_path(s, path, full, sizeof full, e);
        if (!rc && is_vtk(path)) {
            vtk_info vi;
            if ((rc = vtk_read_info(full, &vi, e))) return rc;
            memset(&ni, 0, sizeof ni);
            for (int a = 0; a < 3; a++) {
                ni.dim[a] = vi.dim[a];
                ni.spacing[a] = vi.spacing[a];
                ni.origin[a] = vi.origin[a];
            }
            ni.type = vi.type;
        } else if (!rc) {
            rc = nrrd_read_header(full, &ni, e);
        }
        if (rc) return rc;
        for (int a = 0; a < 3; a++) {
            out->dim[a] = ni.dim[a];
            out->hi[a] = ni.dim[a];
            out->spacing[a] = ni.spacing[a];
            out->origin[a] = ni.origin[a];
        }
        out->type = ni.type;
        return 0;
    }
    genvol_info gi;
    rc = genvol_query(path + strlen(BUILTIN), &gi, e);
    if (rc) return rc;
    for (int a = 0; a < 3; a++) {
        out->dim[a] = gi.dim[a];
        out->hi[a] = gi.dim[a];
        out->spacing[a] = gi.spacing[a];
        out->origin[a] = gi.origin[a];
    }
    out->type = gi.type;
    return 0;
}

int load_volume(const scene *s, int index, const int lo[3], const int hi[3], volume *out,
                mural_error *e)
{
    memset(out, 0, sizeof *out);
    int rc = check_index(s, index, e);
    if (rc) return rc;
    const char *path = s->vol[index].path;
    if (strncmp(path, BUILTIN, strlen(BUILTIN)) == 0)
        return genvol_build(path + strlen(BUILTIN), lo, hi, out, e);
    char full[SCENE_PATH_MAX * 2];
    rc = nrrd_path(s, path, full, sizeof full, e);
    if (rc) return rc;
    if ((lo == NULL) != (hi == NULL))
        return err_set(e, MURAL_EINVAL, "%s: give both box corners or neither", path);
    if (is_vtk(path)) return lo ? vtk_load_box(full, lo, hi, out, e) : vtk_load(full, out, e);
    return lo ? nrrd_load_box(full, lo, hi, out, e) : nrrd_load(full, out, e);
}
