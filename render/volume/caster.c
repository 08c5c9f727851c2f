/* The volume ray caster's entry point, vr_render, in four steps: check the inputs, prepare
 * one vr_job (grid view, step and lattice limits, owned region, the step-corrected transfer
 * table, the brick flags), pick the marching loop, and hand square pixel tiles of the
 * box's screen rectangle to the thread pool.  Each pixel is computed from its full-frame
 * coordinates alone, so the tiling and the thread count never change a value.  The lattice
 * walk is lattice.c, the loops march.c and reference.c. */
#include "render/volume/vr_internal.h"
#include "core/mem.h"

#include <math.h>
#include <string.h>

void vr_options_default(vr_options *o)
{
    memset(o, 0, sizeof *o);
    o->ert = 0.99f;
    o->skip = 1;
    o->threads = 1;
}

void vr_light(const vr_job *j, const double n[3], double out[3])
{
    if (n[0] == 0 && n[1] == 0 && n[2] == 0) {
        out[0] = out[1] = out[2] = 1.0;    /* no gradient: unshaded */
        return;
    }
    for (int c = 0; c < 3; c++) out[c] = j->ambient;
    for (int i = 0; i < j->view->nlights; i++) {
        const scene_light *l = &j->view->light[i];
        double d = fabs(n[0] * l->dir.x + n[1] * l->dir.y + n[2] * l->dir.z);
        out[0] += d * l->color.x;
        out[1] += d * l->color.y;
        out[2] += d * l->color.z;
    }
    for (int c = 0; c < 3; c++) out[c] = out[c] < 0 ? 0 : out[c] > 1 ? 1 : out[c];
}

/* ---- vr_render -------------------------------------------------------------------------- */

typedef struct tile_job {
    const vr_job *j;
    vr_march_fn   march;
    img_rect      rect;         /* frame rectangle of the output */
    int           ts, ntx;      /* tile side, tiles per row */
    image        *out;
    vr_stats     *st;           /* per tile */
} tile_job;

static void run_tile(void *arg, int index, int worker)
{
    (void)worker;
    tile_job *t = arg;
    int tx = index % t->ntx, ty = index / t->ntx;
    int x0 = tx * t->ts, y0 = ty * t->ts;
    int x1 = x0 + t->ts < t->rect.w ? x0 + t->ts : t->rect.w;
    int y1 = y0 + t->ts < t->rect.h ? y0 + t->ts : t->rect.h;
    vr_stats st = { 0, 0, 0, 0 };   /* local: tiles' counters share cache lines */
    for (int y = y0; y < y1; y++)
        for (int x = x0; x < x1; x++) {
            vr_ray r;
            int fx = t->rect.x + x, fy = t->rect.y + y;
            vr_cam_ray(&t->j->cam, fx, fy, &r);
            const img_rect *zr = &t->j->zrect;
            if (t->j->zlim && fx >= zr->x && fy >= zr->y && fx < zr->x + zr->w &&
                fy < zr->y + zr->h) {
                float d = t->j->zlim[(size_t)(fy - zr->y) * (size_t)zr->w + (size_t)(fx - zr->x)];
                if (d < 1.0f) {
                    double tl = vr_depth_t(&t->j->cam, &r, d);
                    if (tl < r.tfar) r.tfar = tl;
                }
            }
            float *px = t->out->rgbaf + 4 * ((size_t)y * (size_t)t->rect.w + (size_t)x);
            t->march(t->j, &r, px, &st);
        }
    t->st[index] = st;
}

static int check_inputs(const volume *v, const int l[3], const int h[3], const tf1d *tf,
                        const vr_view *view, const vr_options *opt, mural_error *e)
{
    if (!v || !v->data || !volume_type_size(v->type))
        return err_set(e, MURAL_EINVAL, "volume: no data");
    for (int a = 0; a < 3; a++) {
        if (!(v->spacing[a] > 0) || !isfinite(v->spacing[a]) || !isfinite(v->origin[a]))
            return err_set(e, MURAL_EINVAL, "volume: spacing %g / origin %g on axis %d (spacing "
                           "must be > 0, both finite)", v->spacing[a], v->origin[a], a);
        if (v->dim[a] < 1 || v->lo[a] < 0 || v->hi[a] > v->dim[a] || v->lo[a] >= v->hi[a])
            return err_set(e, MURAL_EINVAL, "volume: held box [%d,%d) of %d on axis %d", v->lo[a],
                           v->hi[a], v->dim[a], a);
        if (l[a] < 0 || h[a] > v->dim[a] || l[a] >= h[a])
            return err_set(e, MURAL_EINVAL, "volume: box [%d,%d) not inside 0..%d on axis %d",
                           l[a], h[a], v->dim[a], a);
        int need_lo = l[a] > 0 ? l[a] - 1 : 0, need_hi = h[a] < v->dim[a] ? h[a] + 1 : h[a];
        if (v->lo[a] > need_lo || v->hi[a] < need_hi)
            return err_set(e, MURAL_EINVAL, "volume: box [%d,%d) on axis %d needs samples "
                           "[%d,%d) (ghost layer), volume holds [%d,%d)", l[a], h[a], a,
                           need_lo, need_hi, v->lo[a], v->hi[a]);
    }
    if (!tf || tf->n < 2 || tf->n > TF_MAX || !(tf->hi > tf->lo) || !isfinite(tf->lo) ||
        !isfinite(tf->hi) || !(tf->ref_step > 0) || !isfinite(tf->ref_step))
        return err_set(e, MURAL_EINVAL, "volume: bad transfer function");
    if (!view || camera_check(&view->cam))
        return err_set(e, MURAL_EINVAL, "volume: bad camera");
    if (image_check_size(view->width, view->height))
        return err_set(e, MURAL_ERANGE, "volume: frame %dx%d out of range", view->width,
                       view->height);
    const img_rect *t = &view->tile;
    if (t->w > 0 && t->h > 0 &&
        (t->x < 0 || t->y < 0 || t->x > view->width - t->w || t->y > view->height - t->h))
        return err_set(e, MURAL_EINVAL, "volume: tile %d,%d %dx%d not inside the %dx%d frame",
                       t->x, t->y, t->w, t->h, view->width, view->height);
    if (view->nlights < 0 || view->nlights > SCENE_MAX_LIGHTS)
        return err_set(e, MURAL_EINVAL, "volume: %d lights", view->nlights);
    if (opt->skip && !opt->reference && opt->brick != 0 && opt->brick != 4 && opt->brick != 8 &&
        opt->brick != 16 && opt->brick != 32)
        return err_set(e, MURAL_EINVAL, "volume: brick side %d is not 4, 8, 16 or 32", opt->brick);
    return 0;
}

/* The step-corrected, premultiplied transfer table for step dt. */
static float *make_table(const tf1d *tf, double dt)
{
    float *tab = mem_alloc_array(VR_TAB_N, 4 * sizeof *tab);
    if (!tab) return NULL;
    double ex = dt / tf->ref_step;
    for (int i = 0; i < VR_TAB_N; i++) {
        float rgba[4] = { 0, 0, 0, 0 };
        float v = tf->lo + (tf->hi - tf->lo) * (float)i / (float)(VR_TAB_N - 1);
        if (tf->label) {   /* one entry per integer (tab_scale 1): exact at integer values */
            if (i < tf->n) memcpy(rgba, tf->rgba[i], sizeof rgba);
        } else {
            tf_lookup(tf, v, rgba);
        }
        double a = rgba[3] <= 0 ? 0.0 : 1.0 - pow(1.0 - (double)rgba[3], ex);
        for (int c = 0; c < 3; c++) tab[4 * i + c] = (float)(rgba[c] * a);
        tab[4 * i + 3] = (float)a;
    }
    return tab;
}

/* Step and lattice limits: the step is finite and > 0, a ray has at most 2^24 samples,
 * and the lattice index of the farthest domain corner stays exact (below 2^24 in the float
 * path, 2^50 in the double one). */
static int setup_step(vr_job *j, const volume *v, const vr_options *opt, mural_error *e)
{
    double minsp = v->spacing[0], diag2 = 0;
    for (int a = 0; a < 3; a++) {
        if (v->spacing[a] < minsp) minsp = v->spacing[a];
        double ext = (v->dim[a] - 1) * v->spacing[a];
        diag2 += ext * ext;
    }
    j->dt = opt->step > 0 ? opt->step : minsp * (opt->reference ? 0.125 : 0.5);
    j->dtf = (float)j->dt;
    if (!isfinite(opt->step) || !isfinite(j->dt) || !(j->dtf > 0))
        return err_set(e, MURAL_EINVAL, "volume: bad step %g", opt->step);
    if (sqrt(diag2) / j->dt > (double)(1 << 24))
        return err_set(e, MURAL_ERANGE, "volume: step %g gives over 2^24 samples per ray", j->dt);
    double far2 = 0;
    for (int c = 0; c < 8; c++) {
        double q = 0;
        for (int a = 0; a < 3; a++) {
            double x = vr_face(v, a, (c >> a) & 1 ? v->dim[a] : 0) - j->cam.eye[a];
            q += x * x;
        }
        if (q > far2) far2 = q;
    }
    double kmax = (sqrt(far2) + (j->cam.ortho ? j->cam.sx + j->cam.sy : 0.0)) / j->dt;
    if (!(kmax < (opt->reference ? 0x1p50 : 0x1p24)))
        return err_set(e, MURAL_ERANGE, "volume: the volume is %.3g steps of %g from the eye, "
                       "too far for exact lattice indices", kmax, j->dt);
    return 0;
}

/* What the fast loops need beyond the job's geometry: the transfer table (and the
 * pre-integrated one when asked) and, with skipping, the brick grid (bricks, or one built into *own) and its empty flags (*em). */
static int setup_fast(vr_job *j, const volume *v, const tf1d *tf, const vr_options *opt,
                      const vr_bricks *bricks, float **tab, float **ptab, vr_bricks **own,
                      unsigned char **em, mural_error *e)
{
    *tab = make_table(tf, j->dt);
    if (!*tab) return err_set(e, MURAL_ENOMEM, "volume: out of memory");
    j->tab = *tab;
    j->tab_scale = tf->label ? 1.0f : (float)(VR_TAB_N - 1) / (tf->hi - tf->lo);
    if (j->preint) {
        *ptab = vr_preint_table(tf, j->dt);
        if (!*ptab) return err_set(e, MURAL_ENOMEM, "volume: out of memory");
        j->ptab = *ptab;
        j->ptab_scale = (float)(VR_PI_N - 1) / (tf->hi - tf->lo);
    }
    if (!opt->skip) return 0;
    if (bricks) {
        int same = bricks->data == v->data;
        for (int a = 0; a < 3; a++)
            same &= bricks->hlo[a] == v->lo[a] && bricks->hhi[a] == v->hi[a];
        if (!same) return err_set(e, MURAL_EINVAL, "volume: brick grid built for another volume");
    } else {
        int rc = vr_bricks_create(v, opt->brick, own, e);
        if (rc) return rc;
        bricks = *own;
    }
    /* a cell and a half of the table the loop interpolates; none for a label table under
     * nearest sampling: every value looked up is a sample value, exactly in its brick's
     * range, and the table is exact there (so a brick of transparent labels is empty even
     * next to a visible label value) */
    float slop = 1.5f * (tf->hi - tf->lo) / (float)((j->preint ? VR_PI_N : VR_TAB_N) - 1);
    if (tf->label && opt->nearest) slop = 0.0f;
    if (vr_bricks_empty(bricks, tf, slop, em))
        return err_set(e, MURAL_ENOMEM, "volume: out of memory");
    j->br = bricks;
    j->empty = *em;
    return 0;
}

/* Casts every pixel of rect into *out (allocated here) on the pool. */
static int cast_tiles(const vr_job *j, const vr_options *opt, img_rect rect, image *out,
                      mural_error *e)
{
    int rc = image_init(out, rect.w, rect.h, IMG_RGBAF);
    if (rc) return err_set(e, rc, "volume: cannot allocate a %dx%d image", rect.w, rect.h);
    out->x = rect.x;
    out->y = rect.y;
    tile_job t;
    memset(&t, 0, sizeof t);
    t.j = j;
    t.march = opt->reference ? vr_march_ref : vr_march_pick(j);
    t.rect = rect;
    t.ts = opt->tile > 0 ? opt->tile : 32;
    /* at most about 2^20 tiles (the counters cost 32 bytes each); the tile size never
     * changes a pixel */
    while ((long)((rect.w + t.ts - 1) / t.ts) * (long)((rect.h + t.ts - 1) / t.ts) > (1L << 20))
        t.ts *= 2;
    t.ntx = (rect.w + t.ts - 1) / t.ts;
    int ntiles = t.ntx * ((rect.h + t.ts - 1) / t.ts);
    t.out = out;
    t.st = mem_calloc((size_t)ntiles, sizeof *t.st);
    if (!t.st) return err_set(e, MURAL_ENOMEM, "volume: out of memory");
    pool *p = opt->pool, *tmp_pool = NULL;
    if (!p && opt->threads != 1) {
        rc = pool_create(opt->threads, &tmp_pool);
        if (rc) {
            mem_free(t.st);
            return err_set(e, rc, "volume: cannot start %d threads", opt->threads);
        }
        p = tmp_pool;
    }
    pool_for(p, ntiles, run_tile, &t);
    pool_destroy(tmp_pool);
    if (opt->stats)
        for (int i = 0; i < ntiles; i++) {
            opt->stats->rays += t.st[i].rays;
            opt->stats->samples += t.st[i].samples;
            opt->stats->skipped += t.st[i].skipped;
            opt->stats->terminated += t.st[i].terminated;
        }
    mem_free(t.st);
    return 0;
}

int vr_render(const volume *v, const int lo[3], const int hi[3], const tf1d *tf,
              const vr_view *view, const vr_options *opt, const vr_bricks *bricks,
              image *out, mural_error *e)
{
    memset(out, 0, sizeof *out);
    vr_options defo;
    if (!opt) {
        vr_options_default(&defo);
        opt = &defo;
    }
    if ((lo == NULL) != (hi == NULL))
        return err_set(e, MURAL_EINVAL, "volume: give both box corners or neither");
    int l[3] = { 0, 0, 0 }, h[3] = { 0, 0, 0 };
    if (v) memcpy(h, v->dim, sizeof h);
    if (lo) {
        memcpy(l, lo, sizeof l);
        memcpy(h, hi, sizeof h);
    }
    int rc = check_inputs(v, l, h, tf, view, opt, e);
    if (rc) return rc;
    if (opt->stats) memset(opt->stats, 0, sizeof *opt->stats);

    vr_job *j = mem_calloc(1, sizeof *j);
    vr_bricks *own = NULL;
    unsigned char *em = NULL;
    float *tab = NULL, *ptab = NULL;
    if (!j) return err_set(e, MURAL_ENOMEM, "volume: out of memory");
    vr_grid_init(&j->g, v);
    j->sf = opt->nearest ? vr_nearest_f(v->type) : vr_sampler_f(v->type);
    j->sd = opt->nearest ? vr_nearest_d(v->type) : vr_sampler_d(v->type);
    j->gf = vr_gradient_f(v->type);
    j->tf = tf;
    j->view = view;
    vr_cam_init(&j->cam, view);
    for (int a = 0; a < 3; a++) {
        j->rlo[a] = vr_face(v, a, l[a]);
        j->rhi[a] = vr_face(v, a, h[a]);
        j->rlof[a] = (float)j->rlo[a];
        j->rhif[a] = (float)j->rhi[a];
    }
    j->ert = (opt->reference || !(opt->ert > 0) || opt->ert >= 1.0f) ? 2.0f : opt->ert;
    j->shade = opt->shade != 0;
    j->ambient = view->ambient;
    j->generic = opt->generic != 0 || opt->nearest != 0;
    j->preint = opt->preint != 0 && !opt->reference && !tf->label;
    j->zlim = opt->zlim;
    j->zrect = opt->zrect;

    img_rect full = { 0, 0, view->width, view->height };
    img_rect rect = vr_box_rect(v, l, h, view);
    if (view->tile.w > 0 && view->tile.h > 0) rect = rect_intersect(rect, view->tile);
    rect = rect_intersect(rect, full);
    rc = setup_step(j, v, opt, e);
    if (rc || rect_empty(rect)) goto done;
    if (!opt->reference) {
        rc = setup_fast(j, v, tf, opt, bricks, &tab, &ptab, &own, &em, e);
        if (rc) goto done;
    }
    rc = cast_tiles(j, opt, rect, out, e);

done:
    if (rc) image_fini(out);
    mem_free(tab);
    mem_free(ptab);
    mem_free(em);
    vr_bricks_destroy(own);
    mem_free(j);
    return rc;
}
