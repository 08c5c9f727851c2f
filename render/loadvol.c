/* Volume loading by scene path: dispatch on the "builtin:" prefix or the file extension. */
#include "render/loadvol.h"
#include "render/genvol.h"

#include <string.h>

#define BUILTIN "builtin:"

static int ends_with(const char *s, const char *suffix)
{
    size_t n = strlen(s), m = strlen(suffix);
    return n >= m && strcmp(s + n - m, suffix) == 0;
}

static int check_index(const scene *s, int index, mural_error *e)
{
    if (!s || index < 0 || index >= s->nvolumes || index >= SCENE_MAX_VOLUMES)
        return err_set(e, MURAL_EINVAL, "volume %d: scene has %d volume(s)", index,
                       s ? s->nvolumes : 0);
    return 0;
}

static int file_kind(const char *path, mural_error *e)
{
    if (ends_with(path, ".nrrd") || ends_with(path, ".nhdr")) {
        /* core/nrrd.h is not in this tree yet */
        return err_set(e, MURAL_EUNSUP, "%s: NRRD reading is not built in", path);
    }
    return err_set(e, MURAL_EUNSUP, "%s: not a builtin:NAME, .nrrd or .nhdr volume", path);
}

int load_volume_info(const scene *s, int index, volume *out, mural_error *e)
{
    memset(out, 0, sizeof *out);
    int rc = check_index(s, index, e);
    if (rc) return rc;
    const char *path = s->vol[index].path;
    if (strncmp(path, BUILTIN, strlen(BUILTIN)) != 0) return file_kind(path, e);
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
    return file_kind(path, e);
}
