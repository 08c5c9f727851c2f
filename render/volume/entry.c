/* The volume ray caster as an entry of the renderer table (render/renderer.h): prepare()
 * builds the min/max brick grid of the scene's volume once, render() casts one tile with
 * the scene's transfer function, step, shading and lights (skipping on, early termination
 * off) and returns it as a tile-sized premultiplied RGBA float image. */
#include "render/renderer.h"
#include "render/volume/volume.h"
#include "core/mem.h"

#include <string.h>

typedef struct vstate {
    const renderer_input *in;
    vr_bricks            *bricks;
} vstate;

static int vprepare(const renderer_input *in, void **state, mural_error *e)
{
    *state = NULL;
    if (!in || !in->scn || in->scn->nvolumes < 1 || !in->vols)
        return err_set(e, MURAL_EUNSUP, "volume renderer: the scene has no volume");
    if (in->scn->nvolumes > 1)
        return err_set(e, MURAL_EUNSUP, "volume renderer: %d volumes, only one is supported",
                       in->scn->nvolumes);
    vstate *s = mem_calloc(1, sizeof *s);
    if (!s) return err_set(e, MURAL_ENOMEM, "volume renderer: out of memory");
    s->in = in;
    int rc = vr_bricks_create(&in->vols[0], 0, &s->bricks, e);
    if (rc) {
        mem_free(s);
        return rc;
    }
    *state = s;
    return 0;
}

static int vrender(void *state, const camera *cam, int width, int height, img_rect tile,
                   image *out, mural_error *e)
{
    memset(out, 0, sizeof *out);
    int rc;   /* arguments checked by renderer_render */
    vstate *s = state;
    const scene *scn = s->in->scn;
    vr_view view;
    memset(&view, 0, sizeof view);
    view.cam = *cam;
    view.width = width;
    view.height = height;
    view.tile = tile;
    view.ambient = scn->ambient;
    view.nlights = scn->nlights < 0 ? 0 : scn->nlights > SCENE_MAX_LIGHTS ? SCENE_MAX_LIGHTS
                                                                          : scn->nlights;
    memcpy(view.light, scn->light, sizeof view.light);
    vr_options o;
    vr_options_default(&o);
    o.step = scn->vol[0].step;
    o.shade = scn->vol[0].shade;
    o.pool = s->in->pool;
    /* No early termination here: a sort-last box would stop on its own alpha, so its
     * composite would differ from this single-node image by up to 1 - ert, while the design
     * promises agreement up to float rounding.  Skipping is exact and stays on. */
    o.ert = 1.0f;
    image part;
    rc = vr_render(&s->in->vols[0], s->in->has_box ? s->in->box_lo : NULL,
                   s->in->has_box ? s->in->box_hi : NULL, &scn->vol[0].tf, &view, &o, s->bricks, &part, e);
    if (rc) return rc;
    rc = image_init(out, tile.w, tile.h, IMG_RGBAF);
    if (rc) {
        image_fini(&part);
        return err_set(e, rc, "volume renderer: cannot allocate a %dx%d tile", tile.w, tile.h);
    }
    out->x = tile.x;
    out->y = tile.y;
    if (part.width > 0) image_blit(out, &part);
    image_fini(&part);
    return 0;
}

static void vdestroy(void *state)
{
    vstate *s = state;
    if (!s) return;
    vr_bricks_destroy(s->bricks);
    mem_free(s);
}

const renderer renderer_volume = {
    "volume", IMG_RGBAF, 1,
    "ray caster: trilinear, 1D transfer function, early termination, empty-space skipping",
    vprepare, vrender, vdestroy,
};
