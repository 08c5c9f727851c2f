/* The table of single-node renderers, lookup by name, and the one checked door to their
 * render entries (renderer_render).  Adding a renderer is one line here
 * plus its own file defining a `const renderer`. */
#include "render/renderer.h"

#include <string.h>

static const renderer *const table[] = {
    &renderer_raster,
    &renderer_osmesa,
    &renderer_volume,
    &renderer_mixed,
    &renderer_tet,
};

#define NTABLE ((int)(sizeof table / sizeof table[0]))

const renderer *renderer_find(const char *name)
{
    if (!name) return NULL;
    for (int i = 0; i < NTABLE; i++)
        if (strcmp(table[i]->name, name) == 0) return table[i];
    return NULL;
}

const renderer *renderer_at(int i) { return i >= 0 && i < NTABLE ? table[i] : NULL; }

int renderer_check_args(const camera *cam, int width, int height, img_rect tile, mural_error *e)
{
    if (!cam || camera_check(cam)) return err_set(e, MURAL_EINVAL, "render: bad camera");
    if (image_check_size(width, height))
        return err_set(e, MURAL_ERANGE, "render: frame size %dx%d out of range", width, height);
    if (tile.w <= 0 || tile.h <= 0 || tile.x < 0 || tile.y < 0 || tile.x > width - tile.w ||
        tile.y > height - tile.h)
        return err_set(e, MURAL_EINVAL, "render: tile %d,%d %dx%d not inside the %dx%d frame",
                       tile.x, tile.y, tile.w, tile.h, width, height);
    return 0;
}

int renderer_render(const renderer *r, void *state, const camera *cam, int width, int height,
                    img_rect tile, image *out, mural_error *e)
{
    if (!out) return err_set(e, MURAL_EINVAL, "render: no output image");
    memset(out, 0, sizeof *out);
    if (!r || !state) return err_set(e, MURAL_EINVAL, "render: no renderer or no prepared state");
    int rc = renderer_check_args(cam, width, height, tile, e);
    if (!rc) rc = r->render(state, cam, width, height, tile, out, e);
    if (rc) image_fini(out);
    return rc;
}
