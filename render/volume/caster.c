/* The volume ray caster's entry point (vr_render) and its fast float marching loop.
 *
 * vr_render checks its inputs, prepares one vr_job (grid view, camera, owned region, the
 * step-corrected transfer table, the brick flags), then hands square pixel tiles of the
 * box's screen rectangle to the thread pool.  Each pixel is computed from its full-frame
 * coordinates alone, so the tiling and the thread count never change a value.
 *
 * The lattice rule (render/volume/volume.h): sample k is at t_k = k * step from the ray origin, its
 * position p_k = o + t_k d evaluated by the one expression in sample_pos(); it is taken iff
 * znear <= t_k < zfar and p_k lies in the box's half-open region.  Each coordinate of p_k is
 * monotone in k, so the taken k form one interval: a conservative range from the double
 * slab test is trimmed at both ends with the exact predicate. */
#include "render/volume/vr_internal.h"
#include "core/mem.h"

#include <limits.h>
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

/* ---- the fast loop ---------------------------------------------------------------------- */

typedef struct fray { float o[3], d[3], tn, tf; } fray;

static void sample_pos(const fray *r, float t, float p[3])
{
    p[0] = r->o[0] + t * r->d[0];
    p[1] = r->o[1] + t * r->d[1];
    p[2] = r->o[2] + t * r->d[2];
}

static int taken(const vr_job *j, const fray *r, long k)
{
    float t = (float)k * j->dtf, p[3];
    if (!(t >= r->tn && t < r->tf)) return 0;
    sample_pos(r, t, p);
    for (int a = 0; a < 3; a++)
        if (!(p[a] >= j->rlof[a] && p[a] < j->rhif[a])) return 0;
    return 1;
}

/* The k-interval of samples ray r takes in the job's region; 0 if none. */
static int lattice_range(const vr_job *j, const vr_ray *r, const fray *fr, long *k0, long *k1)
{
    double t0, t1;
    if (!vr_ray_box(r, j->rlo, j->rhi, &t0, &t1)) return 0;
    if (t0 < r->tnear) t0 = r->tnear;
    if (t1 > r->tfar) t1 = r->tfar;
    double slack = 2.0 + 1e-5 * (fabs(t1) + fabs(r->o[0]) + fabs(r->o[1]) + fabs(r->o[2])) / j->dt;
    if (t0 > t1 + slack * j->dt) return 0;
    double a = floor(t0 / j->dt - slack), b = ceil(t1 / j->dt + slack);
    if (a < 0) a = 0;
    long lo = (long)a, hi = (long)b;
    while (lo <= hi && !taken(j, fr, lo)) lo++;
    while (hi >= lo && !taken(j, fr, hi)) hi--;
    *k0 = lo;
    *k1 = hi;
    return lo <= hi;
}

/* Brick stepping state of one ray: inverse direction for the exit test. */
typedef struct bstep { double inv[3]; int pos[3]; } bstep;

static void bstep_init(bstep *bs, const vr_ray *r)
{
    for (int a = 0; a < 3; a++) {
        bs->pos[a] = r->d[a] >= 0;
        bs->inv[a] = r->d[a] != 0 ? 1.0 / r->d[a] : INFINITY;
    }
}

/* Sample k (voxel coordinates u) lies in brick bi.  Sets *next to the first lattice index
 * at which the ray may have left the brick (one step early, so rounding never carries it
 * past a brick boundary) and returns 1 if the brick is skippable. */
static int brick_at(const vr_job *j, const vr_ray *r, const bstep *bs, const float u[3], long k,
                    long *next)
{
    const vr_bricks *b = j->br;
    int bi[3];
    double texit = INFINITY;
    for (int a = 0; a < 3; a++) {
        float x = u[a];
        if (!(x > 0)) x = 0;
        if (x > j->g.maxu[a]) x = j->g.maxu[a];
        int c = (int)x;
        if (c > j->g.hhi[a] - 2) c = j->g.hhi[a] - 2;
        if (c < j->g.hlo[a]) c = j->g.hlo[a];
        bi[a] = (c - b->hlo[a]) >> b->shift;
        if (bs->inv[a] == INFINITY) continue;
        double face = j->g.org[a] + (double)(b->hlo[a] + (bi[a] + bs->pos[a]) * b->b) * j->g.sp[a];
        double t = (face - r->o[a]) * bs->inv[a];
        if (t < texit) texit = t;
    }
    double kn = floor(texit / j->dt) - 1.0;
    *next = kn > (double)k + 1 ? (kn < 9e18 ? (long)kn : LONG_MAX) : k + 1;
    return j->empty[((long)bi[2] * b->nb[1] + bi[1]) * b->nb[0] + bi[0]];
}

void vr_march_fast(const vr_job *j, const vr_ray *r, float out[4], vr_stats *st)
{
    fray fr;
    for (int a = 0; a < 3; a++) {
        fr.o[a] = (float)r->o[a];
        fr.d[a] = (float)r->d[a];
    }
    fr.tn = (float)r->tnear;
    fr.tf = (float)r->tfar;
    out[0] = out[1] = out[2] = out[3] = 0.0f;
    long k0, k1;
    if (!lattice_range(j, r, &fr, &k0, &k1)) return;
    st->rays++;
    float C[3] = { 0, 0, 0 }, A = 0;
    bstep bs;
    long check = k0;           /* next k at which to look at the brick grid */
    if (j->br) bstep_init(&bs, r);
    const float *tab = j->tab;
    const float tlo = j->tf->lo, scale = j->tab_scale, top = (float)(VR_TAB_N - 1);
    for (long k = k0; k <= k1; k++) {
        float p[3], u[3];
        sample_pos(&fr, (float)k * j->dtf, p);
        for (int a = 0; a < 3; a++) u[a] = (p[a] - j->g.orgf[a]) * j->g.invf[a];
        if (j->br && k >= check) {
            long kn;
            int skippable = brick_at(j, r, &bs, u, k, &kn);
            check = kn;
            if (skippable) {
                /* samples k .. kn-1 lie in this empty brick (or, by rounding, one cell
                 * beyond it, which the brick's apron covers): they add nothing */
                long last = kn - 1 < k1 ? kn - 1 : k1;
                st->skipped += last - k + 1;
                k = last;
                continue;
            }
        }
        st->samples++;
        float v = j->sf(&j->g, u[0], u[1], u[2]);
        float x = (v - tlo) * scale;
        if (!(x > 0)) x = 0;
        if (x > top) x = top;
        int i = (int)x;
        if (i > VR_TAB_N - 2) i = VR_TAB_N - 2;
        float f = x - (float)i;
        const float *e0 = tab + 4 * i, *e1 = e0 + 4;
        float al = e0[3] + (e1[3] - e0[3]) * f;
        if (!(al > 0)) continue;
        float c[3];
        for (int a = 0; a < 3; a++) c[a] = e0[a] + (e1[a] - e0[a]) * f;
        if (j->shade) {
            float gr[3];
            j->gf(&j->g, j->sf, u, gr);
            double n[3] = { gr[0], gr[1], gr[2] }, lf[3];
            double l = sqrt(n[0] * n[0] + n[1] * n[1] + n[2] * n[2]);
            for (int a = 0; a < 3; a++) n[a] = l > 1e-12 ? n[a] / l : 0.0;
            vr_light(j, n, lf);
            for (int a = 0; a < 3; a++) c[a] *= (float)lf[a];
        }
        float w = 1.0f - A;
        C[0] += w * c[0];
        C[1] += w * c[1];
        C[2] += w * c[2];
        A += w * al;
        if (A >= j->ert) {
            st->terminated++;
            break;
        }
    }
    out[0] = C[0];
    out[1] = C[1];
    out[2] = C[2];
    out[3] = A;
}

/* ---- vr_render -------------------------------------------------------------------------- */

typedef struct tile_job {
    const vr_job *j;
    int           reference;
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
            vr_cam_ray(&t->j->cam, t->rect.x + x, t->rect.y + y, &r);
            float *px = t->out->rgbaf + 4 * ((size_t)y * (size_t)t->rect.w + (size_t)x);
            if (t->reference) vr_march_ref(t->j, &r, px, &st);
            else vr_march_fast(t->j, &r, px, &st);
        }
    t->st[index] = st;
}

static int check_inputs(const volume *v, const int l[3], const int h[3], const tf1d *tf,
                        const vr_view *view, mural_error *e)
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
    return 0;
}

/* The step-corrected, premultiplied transfer table for step dt. */
static float *make_table(const tf1d *tf, double dt)
{
    float *tab = mem_alloc_array(VR_TAB_N, 4 * sizeof *tab);
    if (!tab) return NULL;
    double ex = dt / tf->ref_step;
    for (int i = 0; i < VR_TAB_N; i++) {
        float rgba[4];
        float v = tf->lo + (tf->hi - tf->lo) * (float)i / (float)(VR_TAB_N - 1);
        tf_lookup(tf, v, rgba);
        double a = rgba[3] <= 0 ? 0.0 : 1.0 - pow(1.0 - (double)rgba[3], ex);
        for (int c = 0; c < 3; c++) tab[4 * i + c] = (float)(rgba[c] * a);
        tab[4 * i + 3] = (float)a;
    }
    return tab;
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
    int rc = check_inputs(v, l, h, tf, view, e);
    if (rc) return rc;
    if (opt->stats) memset(opt->stats, 0, sizeof *opt->stats);

    vr_job *j = mem_calloc(1, sizeof *j);
    if (!j) return err_set(e, MURAL_ENOMEM, "volume: out of memory");
    vr_grid_init(&j->g, v);
    j->sf = vr_sampler_f(v->type);
    j->sd = vr_sampler_d(v->type);
    j->gf = vr_gradient_f(v->type);
    j->tf = tf;
    j->view = view;
    vr_cam_init(&j->cam, view);
    double minsp = v->spacing[0], diag2 = 0;
    for (int a = 0; a < 3; a++) {
        if (v->spacing[a] < minsp) minsp = v->spacing[a];
        double ext = (v->dim[a] - 1) * v->spacing[a];
        diag2 += ext * ext;
    }
    j->dt = opt->step > 0 ? opt->step : minsp * (opt->reference ? 0.125 : 0.5);
    j->dtf = (float)j->dt;
    if (!isfinite(opt->step) || !isfinite(j->dt) || !(j->dtf > 0)) {
        mem_free(j);
        return err_set(e, MURAL_EINVAL, "volume: bad step %g", opt->step);
    }
    if (sqrt(diag2) / j->dt > (double)(1 << 24)) {
        double dt = j->dt;
        mem_free(j);
        return err_set(e, MURAL_ERANGE, "volume: step %g gives over 2^24 samples per ray", dt);
    }
    /* the lattice index of the farthest domain corner must stay exact: below 2^24 in the
     * float path (distinct float t_k), 2^50 in the double one */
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
    if (!(kmax < (opt->reference ? 0x1p50 : 0x1p24))) {
        double dt = j->dt;
        mem_free(j);
        return err_set(e, MURAL_ERANGE, "volume: the volume is %.3g steps of %g from the eye, "
                       "too far for exact lattice indices", kmax, dt);
    }
    for (int a = 0; a < 3; a++) {
        j->rlo[a] = vr_face(v, a, l[a]);
        j->rhi[a] = vr_face(v, a, h[a]);
        j->rlof[a] = (float)j->rlo[a];
        j->rhif[a] = (float)j->rhi[a];
    }
    j->ert = (opt->reference || !(opt->ert > 0) || opt->ert >= 1.0f) ? 2.0f : opt->ert;
    j->shade = opt->shade != 0;
    j->ambient = view->ambient;

    vr_bricks *own = NULL;
    unsigned char *em = NULL;
    float *tab = NULL;
    pool *tmp_pool = NULL;
    tile_job t;
    memset(&t, 0, sizeof t);

    img_rect full = { 0, 0, view->width, view->height };
    img_rect rect = vr_box_rect(v, l, h, view);
    if (view->tile.w > 0 && view->tile.h > 0) rect = rect_intersect(rect, view->tile);
    rect = rect_intersect(rect, full);
    if (rect_empty(rect)) goto done;

    if (!opt->reference) {
        tab = make_table(tf, j->dt);
        if (!tab) { rc = err_set(e, MURAL_ENOMEM, "volume: out of memory"); goto done; }
        j->tab = tab;
        j->tab_scale = (float)(VR_TAB_N - 1) / (tf->hi - tf->lo);
        if (opt->skip) {
            if (bricks) {
                int same = bricks->data == v->data;
                for (int a = 0; a < 3; a++)
                    same &= bricks->hlo[a] == v->lo[a] && bricks->hhi[a] == v->hi[a];
                if (!same) {
                    rc = err_set(e, MURAL_EINVAL, "volume: brick grid built for another volume");
                    goto done;
                }
            } else {
                rc = vr_bricks_create(v, 0, &own, e);
                if (rc) goto done;
                bricks = own;
            }
            float slop = 1.5f * (tf->hi - tf->lo) / (float)(VR_TAB_N - 1);
            if (vr_bricks_empty(bricks, tf, slop, &em)) {
                rc = err_set(e, MURAL_ENOMEM, "volume: out of memory");
                goto done;
            }
            j->br = bricks;
            j->empty = em;
        }
    }

    rc = image_init(out, rect.w, rect.h, IMG_RGBAF);
    if (rc) { rc = err_set(e, rc, "volume: cannot allocate a %dx%d image", rect.w, rect.h); goto done; }
    out->x = rect.x;
    out->y = rect.y;

    t.j = j;
    t.reference = opt->reference != 0;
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
    if (!t.st) { rc = err_set(e, MURAL_ENOMEM, "volume: out of memory"); goto done; }
    pool *p = opt->pool;
    if (!p && opt->threads != 1) {
        rc = pool_create(opt->threads, &tmp_pool);
        if (rc) { rc = err_set(e, rc, "volume: cannot start %d threads", opt->threads); goto done; }
        p = tmp_pool;
    }
    pool_for(p, ntiles, run_tile, &t);
    if (opt->stats)
        for (int i = 0; i < ntiles; i++) {
            opt->stats->rays += t.st[i].rays;
            opt->stats->samples += t.st[i].samples;
            opt->stats->skipped += t.st[i].skipped;
            opt->stats->terminated += t.st[i].terminated;
        }

done:
    if (rc) image_fini(out);
    pool_destroy(tmp_pool);
    mem_free(t.st);
    mem_free(tab);
    mem_free(em);
    vr_bricks_destroy(own);
    mem_free(j);
    return rc;
}
