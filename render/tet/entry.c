/* The tetrahedral renderer as an entry of the renderer table (render/renderer.h), "tet":
 * prepare() builds the prepared mesh (face planes, gradients, vertex-to-cell lists) once;
 * render() casts one tile with LSRC and the scene's transfer function and knobs: `step`,
 * `preint on` (pre-integration per cell segment), `reference on` (the double reference
 * integrator; LSRC gives each ray the brute force's segments, so the traversal stays LSRC), `ert` (default VR_ENTRY_ERT as the volume caster's).  With
 * a pool the tile is cut into two bands of rows per thread, one sweep each; pixels do not depend on
 * the bands, so the image is the same for any thread count. */
#include "render/renderer.h"
#include "render/tet/tet.h"
#include "core/mem.h"
#include "core/pool.h"

#include <string.h>

#define BANDS_PER_THREAD 2   /* each band sweeps from the top: few, tall bands */

typedef struct tstate {
    const renderer_input *in;
    tr_mesh              *pm;
} tstate;

static int tprepare(const renderer_input *in, void **state, mural_error *e)
{
    *state = NULL;
    if (!in || !in->scn || in->scn->nvolumes < 1 || !in->scn->vol[0].tet || !in->tets)
        return err_set(e, MURAL_EUNSUP, "tet renderer: the scene has no tetrahedral mesh "
                       "(a 'tetmesh PATH' line)");
    if (in->scn->nvolumes > 1)
        return err_set(e, MURAL_EUNSUP, "tet renderer: %d volumes, only one is supported",
                       in->scn->nvolumes);
    tstate *s = mem_calloc(1, sizeof *s);
    if (!s) return err_set(e, MURAL_ENOMEM, "tet renderer: out of memory");
    s->in = in;
    int rc = tr_mesh_create(&in->tets[0], &s->pm, e);
    if (rc) {
        mem_free(s);
        return rc;
    }
    *state = s;
    return 0;
}

static void scene_options(const renderer_input *in, tr_options *o)
{
    const scene_volume *sv = &in->scn->vol[0];
    tr_options_default(o);
    o->step = sv->step;
    o->integ = sv->reference ? TR_REFERENCE : sv->preint ? TR_PREINT : TR_SAMPLE;
    o->method = TR_LSRC;   /* the same segments as the brute force (test_tet) */
    o->ert = sv->reference ? 1.0f : sv->ert > 0 ? sv->ert : VR_ENTRY_ERT;
    if (in->has_clip) {
        o->has_clip = 1;
        memcpy(o->clip_lo, in->clip_lo, sizeof o->clip_lo);
        memcpy(o->clip_hi, in->clip_hi, sizeof o->clip_hi);
    }
}

typedef struct band_job {
    tstate    *s;
    vr_view    view;
    tr_options opt;
    image     *out;
    int        rows;      /* per band */
    int        rc;
    mural_error e;
} band_job;

static void band(void *arg, int index, int worker)
{
    (void)worker;
    band_job *b = arg;
    vr_view v = b->view;
    img_rect t = b->view.tile;
    v.tile.y = t.y + index * b->rows;
    v.tile.h = t.y + t.h - v.tile.y < b->rows ? t.y + t.h - v.tile.y : b->rows;
    image part;
    mural_error e = { 0 };
    int rc = tr_render(b->s->pm, &b->s->in->scn->vol[0].tf, &v, &b->opt, &part, &e);
    if (rc) {
        b->rc = rc;   /* any failing band's code; the frame fails */
        b->e = e;
        return;
    }
    image_blit(b->out, &part);
    image_fini(&part);
}

static int trender(void *state, const camera *cam, int width, int height, img_rect tile,
                   image *out, mural_error *e)
{
    memset(out, 0, sizeof *out);
    tstate *s = state;
    const scene *scn = s->in->scn;
    band_job b;
    memset(&b, 0, sizeof b);
    b.s = s;
    b.view.cam = *cam;
    b.view.width = width;
    b.view.height = height;
    b.view.tile = tile;
    scene_options(s->in, &b.opt);
    int rc = image_init(out, tile.w, tile.h, IMG_RGBAF);
    if (rc) return err_set(e, rc, "tet renderer: cannot allocate a %dx%d tile", tile.w, tile.h);
    out->x = tile.x;
    out->y = tile.y;
    b.out = out;
    int want = pool_size(s->in->pool) * BANDS_PER_THREAD;
    b.rows = (tile.h + want - 1) / want;
    int nb = (tile.h + b.rows - 1) / b.rows;
    if (nb > 1) pool_for(s->in->pool, nb, band, &b);
    else for (int i = 0; i < nb; i++) band(&b, i, 0);
    (void)scn;
    if (b.rc) {
        image_fini(out);
        if (e) *e = b.e;
        return b.rc;
    }
    return 0;
}

static void tdestroy(void *state)
{
    tstate *s = state;
    if (!s) return;
    tr_mesh_destroy(s->pm);
    mem_free(s);
}

const renderer renderer_tet = {
    "tet", IMG_RGBAF, 1,
    "tetrahedral meshes: lazy sweep ray casting, sampled or pre-integrated per cell",
    tprepare, trender, tdestroy,
};
