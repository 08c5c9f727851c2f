/* The volume ray caster as an entry of the renderer table (render/renderer.h): prepare()
 * builds the min/max brick grid of the scene's volume once, render() casts one tile with
 * the scene's transfer function, step, shading, lights and speed knobs (termination
 * threshold, default VR_ENTRY_ERT; skipping; brick side; reference mode) and returns it as
 * a tile-sized premultiplied RGBA float image. */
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
    int rc = vr_bricks_create(&in->vols[0], in->scn->vol[0].brick, &s->bricks, e);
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
    const scene_volume *sv = &scn->vol[0];
    vr_options o;
    vr_options_default(&o);
    o.step = sv->step;
    o.shade = sv->shade;
    o.pool = s->in->pool;
    o.skip = sv->skip;
    o.reference = sv->reference;
    /* Early termination at 1 - 1/1024 unless the scene says otherwise.  A sort-last box stops
     * on its own alpha; the composite of the boxes then differs from the exact image by at
     * most (1 - ert) / ert per channel (doc/volume.md), and so does this single-node image:
     * under 1/1000, within the 1/255 that sort-last promises. */
    o.ert = sv->ert > 0 ? sv->ert : VR_ENTRY_ERT;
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
