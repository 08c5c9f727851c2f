/* The volume ray caster as an entry of the renderer table (render/renderer.h): prepare()
 * builds the min/max brick grid of the scene's volume once, render() casts one tile with
 * the scene's transfer function, step, shading, lights and speed knobs (termination
 * threshold, default VR_ENTRY_ERT; skipping; brick side; reference mode) and returns it as
 * a tile-sized premultiplied RGBA float image. */
#include "render/renderer.h"
#include "render/volume/vr_internal.h"
#include "core/log.h"
#include "core/mem.h"

#include <string.h>

typedef struct vstate {
    const renderer_input *in;
    vr_bricks            *bricks;
    double                step;      /* the scene's, or the one `step auto` chose */
} vstate;

static void scene_options(const scene *scn, vr_options *o)
{
    const scene_volume *sv = &scn->vol[0];
    vr_options_default(o);
    o->step = sv->step;
    o->shade = sv->shade;
    o->skip = sv->skip;
    o->reference = sv->reference;
    o->preint = sv->preint;
    o->nearest = sv->nearest;
    /* Early termination at 1 - 1/1024 unless the scene says otherwise.  A sort-last box stops
     * on its own alpha; the composite of the boxes then differs from the exact image by at
     * most (1 - ert) / ert per channel (doc/volume.md), and so does this single-node image:
     * under 1/1000, within the 1/255 that sort-last promises. */
    o->ert = sv->ert > 0 ? sv->ert : VR_ENTRY_ERT;
}

/* `step auto DB`: estimated on frame 0 of the whole volume.  A sort-last node holds only its
 * box, and every node must use the same lattice, so there it is refused. */
static int auto_step(const renderer_input *in, vstate *s, mural_error *e)
{
    const scene_volume *sv = &in->scn->vol[0];
    if (in->has_box)
        return err_set(e, MURAL_EUNSUP, "volume renderer: 'step auto' needs the whole volume; "
                       "for sort-last, run mural-render --step auto:%g on the scene and write "
                       "the step it reports into the scene", sv->step_auto_db);
    vr_view view;
    vr_view_from_scene(in->scn, 0, &view);
    vr_options o;
    scene_options(in->scn, &o);
    o.pool = in->pool;
    double est = 0;
    int rc = vr_step_auto(&in->vols[0], &sv->tf, &view, &o, s->bricks, sv->step_auto_db,
                          &s->step, &est, e);
    if (rc) return rc;
    double minsp = in->vols[0].spacing[0];
    for (int a = 1; a < 3; a++)
        minsp = in->vols[0].spacing[a] < minsp ? in->vols[0].spacing[a] : minsp;
    log_info("volume: step auto %g dB: step %.6g (%g voxel), estimated %.1f dB",
             sv->step_auto_db, s->step, s->step / minsp, est);
    return 0;
}

static int vprepare(const renderer_input *in, void **state, mural_error *e)
{
    *state = NULL;
    if (!in || !in->scn || in->scn->nvolumes < 1 || !in->vols)
        return err_set(e, MURAL_EUNSUP, "volume renderer: the scene has no volume");
    if (in->scn->vol[0].tet)
        return err_set(e, MURAL_EUNSUP, "volume renderer: '%s' is a tetrahedral mesh; use "
                       "the tet renderer", in->scn->vol[0].path);
    if (in->scn->nvolumes > 1)
        return err_set(e, MURAL_EUNSUP, "volume renderer: %d volumes, only one is supported",
                       in->scn->nvolumes);
    vstate *s = mem_calloc(1, sizeof *s);
    if (!s) return err_set(e, MURAL_ENOMEM, "volume renderer: out of memory");
    s->in = in;
    s->step = in->scn->vol[0].step;
    int rc = vr_bricks_create(&in->vols[0], in->scn->vol[0].brick, &s->bricks, e);
    if (!rc && in->scn->vol[0].step_auto_db > 0) rc = auto_step(in, s, e);
    if (rc) {
        vr_bricks_destroy(s->bricks);
        mem_free(s);
        return rc;
    }
    *state = s;
    return 0;
}

int vr_entry_render(void *state, const camera *cam, int width, int height, img_rect tile,
                    const float *zlim, image *out, mural_error *e)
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
    scene_options(scn, &o);
    o.step = s->step;
    o.pool = s->in->pool;
    o.zlim = zlim;
    o.zrect = tile;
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

static int vrender(void *state, const camera *cam, int width, int height, img_rect tile,
                   image *out, mural_error *e)
{
    return vr_entry_render(state, cam, width, height, tile, NULL, out, e);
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
