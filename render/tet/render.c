/* tr_render (render/tet/tet.h): checks, the job (camera, integrator and its tables), the
 * traversal, the tile image. */
#include "render/tet/tr_int.h"
#include "core/mem.h"

#include <math.h>
#include <string.h>

void tr_options_default(tr_options *o)
{
    memset(o, 0, sizeof *o);
    o->method = TR_LSRC;
    o->integ = TR_SAMPLE;
    o->ert = 1.0f;
}

int tr_render(const tr_mesh *pm, const tf1d *tf, const vr_view *view, const tr_options *opt,
              image *out, mural_error *e)
{
    memset(out, 0, sizeof *out);
    tr_options def;
    if (!opt) {
        tr_options_default(&def);
        opt = &def;
    }
    if (!pm || !tf || !view || !(tf->hi > tf->lo) || !(tf->ref_step > 0))
        return err_set(e, MURAL_EINVAL, "tet renderer: missing mesh, view or transfer function");
    if (view->width < 1 || view->height < 1 || image_check_size(view->width, view->height))
        return err_set(e, MURAL_ERANGE, "tet renderer: bad frame size %dx%d", view->width, view->height);
    if (camera_check(&view->cam) != 0)
        return err_set(e, MURAL_EINVAL, "tet renderer: unusable camera");
    if (opt->method != TR_LSRC && opt->method != TR_BRUTE)
        return err_set(e, MURAL_EINVAL, "tet renderer: unknown method %d", opt->method);
    if (opt->integ < TR_SAMPLE || opt->integ > TR_REFERENCE || !isfinite(opt->step))
        return err_set(e, MURAL_EINVAL, "tet renderer: bad integrator or step");
    img_rect full = { 0, 0, view->width, view->height }, tile = view->tile;
    if (tile.w <= 0 || tile.h <= 0) tile = full;
    if (tile.x < 0 || tile.y < 0 || tile.x + tile.w > view->width || tile.y + tile.h > view->height)
        return err_set(e, MURAL_EINVAL, "tet renderer: tile outside the frame");
    tr_job j;
    memset(&j, 0, sizeof j);
    j.pm = pm;
    vr_cam_init(&j.cam, view);
    j.tile = tile;
    j.opt = opt;
    j.integ = tr_integ_table[opt->integ];
    j.ic.tf = tf;
    double me = pm->mean_edge > 0 ? pm->mean_edge : 1.0;
    j.ic.step = opt->step > 0 ? opt->step : opt->integ == TR_PREINT ? 0.0 : 0.5 * me;
    j.ic.ert = opt->ert > 0 && opt->ert < 1 && opt->integ != TR_REFERENCE ? opt->ert : 2.0;
    j.ic.ref_h = me / 128;
    j.ic.ref_dv = ((double)tf->hi - tf->lo) / (8.0 * (tf->n > 1 ? tf->n - 1 : 1));
    /* lattice indices t / step must stay exact and no ray may take absurdly many samples:
     * at most 2^40 steps from the eye to the far side of the mesh */
    if (opt->integ == TR_SAMPLE || (opt->integ == TR_PREINT && j.ic.step > 0)) {
        double far = pm->reach * 1.7320508 + fabs(view->cam.eye.x) + fabs(view->cam.eye.y) +
                     fabs(view->cam.eye.z);
        if (!(far / j.ic.step < 1099511627776.0))
            return err_set(e, MURAL_ERANGE, "tet renderer: step %g too small for a mesh reaching "
                           "%g from the eye (at most 2^40 steps)", j.ic.step, far);
    }
    double *tab = NULL;
    if (opt->integ == TR_PREINT) {
        tab = tr_preint_tables(tf);
        if (!tab) return err_set(e, MURAL_ENOMEM, "tet renderer: out of memory");
        j.ic.T = j.ic.K = tab;
    }
    int rc = image_init(out, tile.w, tile.h, IMG_RGBAF);
    if (rc) {
        mem_free(tab);
        return err_set(e, rc, "tet renderer: cannot allocate a %dx%d tile", tile.w, tile.h);
    }
    out->x = tile.x;
    out->y = tile.y;
    tr_stats st;
    memset(&st, 0, sizeof st);
    const tr_traversal *t = opt->method == TR_BRUTE ? &tr_brute : &tr_lsrc;
    rc = t->render(&j, out, &st, e);
    mem_free(tab);
    if (rc) {
        image_fini(out);
        return rc;
    }
    if (opt->stats) *opt->stats = st;
    return 0;
}
