/* `step auto DB`: the largest sample step whose estimated error stays under a PSNR target.
 *
 * The estimate renders the view on a reduced image (the same camera, the longer side
 * VR_AUTO_SIDE pixels) at steps of 4, 2, 1, 1/2 ... 1/16 voxel (times the smallest
 * spacing) with the fast loop and the caller's options.  The error of step s is taken as
 * the difference between the images at s and s/2, made twice as large: if the error falls
 * like s^p with p >= 1, then I(s) - exact = (I(s) - I(s/2)) * 2^p / (2^p - 1), at most twice
 * the difference (p = 1; smooth data converge faster, so this overestimates there).  PSNR is
 * 10 log10(1 / MSE) over premultiplied R, G, B, A of every pixel, as in the sweep.  The
 * chosen step is the largest candidate whose estimate, and that of every smaller candidate,
 * meets the target; if none does, 1/8 voxel (the smallest candidate with an estimate). */
#include "render/volume/vr_internal.h"
#include "core/mem.h"

#include <math.h>
#include <string.h>

#define VR_AUTO_SIDE 96
#define VR_AUTO_N 7          /* candidates 4 .. 1/16 voxel; the last is only a comparison */

static double psnr_rgbaf(const image *a, const image *b, int w, int h)
{
    static const float zero[4] = { 0, 0, 0, 0 };
    double se = 0;
    for (int y = 0; y < h; y++)
        for (int x = 0; x < w; x++) {
            const float *p = zero, *q = zero;
            int ax = x - a->x, ay = y - a->y, bx = x - b->x, by = y - b->y;
            if (a->width > 0 && ax >= 0 && ay >= 0 && ax < a->width && ay < a->height)
                p = a->rgbaf + 4 * ((size_t)ay * a->width + ax);
            if (b->width > 0 && bx >= 0 && by >= 0 && bx < b->width && by < b->height)
                q = b->rgbaf + 4 * ((size_t)by * b->width + bx);
            for (int k = 0; k < 4; k++) se += (double)(p[k] - q[k]) * (p[k] - q[k]);
        }
    double mse = se / (4.0 * w * h);
    return mse > 0 ? 10.0 * log10(1.0 / mse) : 999.0;
}

int vr_step_auto(const volume *v, const tf1d *tf, const vr_view *view, const vr_options *opt,
                 const vr_bricks *bricks, double target_db, double *step, double *est_db,
                 mural_error *e)
{
    if (!(target_db > 0) || !isfinite(target_db))
        return err_set(e, MURAL_EINVAL, "volume: step auto needs a PSNR target > 0, got %g",
                       target_db);
    if (!v || !view || view->width < 1 || view->height < 1)
        return err_set(e, MURAL_EINVAL, "volume: step auto: no volume or view");
    vr_view small = *view;
    int big = view->width > view->height ? view->width : view->height;
    double sc = big > VR_AUTO_SIDE ? (double)VR_AUTO_SIDE / big : 1.0;
    small.width = (int)ceil(view->width * sc);
    small.height = (int)ceil(view->height * sc);
    memset(&small.tile, 0, sizeof small.tile);
    vr_options o;
    if (opt) o = *opt;
    else vr_options_default(&o);
    o.reference = 0;
    o.stats = NULL;
    double minsp = v->spacing[0];
    for (int a = 1; a < 3; a++) minsp = v->spacing[a] < minsp ? v->spacing[a] : minsp;
    image im[VR_AUTO_N];
    memset(im, 0, sizeof im);
    int rc = 0;
    for (int i = 0; i < VR_AUTO_N && !rc; i++) {
        o.step = minsp * 4.0 / (double)(1 << i);
        rc = vr_render(v, NULL, NULL, tf, &small, &o, bricks, &im[i], e);
    }
    double est[VR_AUTO_N - 1];
    for (int i = 0; !rc && i < VR_AUTO_N - 1; i++)
        est[i] = psnr_rgbaf(&im[i], &im[i + 1], small.width, small.height) - 20.0 * log10(2.0);
    for (int i = 0; i < VR_AUTO_N; i++) image_fini(&im[i]);
    if (rc) return rc;
    int pick = 5;                                  /* 1/8 voxel when nothing meets it */
    for (int i = VR_AUTO_N - 2; i >= 0 && est[i] >= target_db; i--) pick = i;
    *step = minsp * 4.0 / (double)(1 << pick);
    if (est_db) *est_db = est[pick];
    return 0;
}
