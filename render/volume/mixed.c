/* Scenes with opaque meshes and a volume: the renderer entry "mixed" (render/renderer.h).
 *
 * One render: the software rasterizer draws the meshes (straight RGBA8 + window depth), the
 * volume ray caster (entry.c) casts every ray from the eye only up to the opaque depth of
 * its pixel (vr_options.zlim: samples t_k < vr_depth_t(depth)), and the volume is put over
 * the surface: C = C_vol + (1 - A_vol) * C_mesh, alpha 1 where a surface was drawn.  The
 * result is premultiplied RGBA float, like the volume renderer's (doc/volume.md, "Mixed
 * scenes").
 *
 * Sort-last share: the volume part renders only its box (renderer_input.has_box: the
 * tight box of the leaf's content; no volume at all when it has none), and the rasterizer
 * keeps only the fragments whose world point lies in the leaf box's region
 * (renderer_input.has_clip, mixed_box_region: the faces on the volume's outer boundary
 * moved to infinity, so the boxes of a kd tree tile all of space, not only the volume's
 * domain).  A fragment's world point is the
 * point at its window depth on its pixel's ray (vr_depth_t, the same conversion the depth
 * limit uses), computed from the fragment's (px, py, z) alone: every node that draws a
 * triangle computes the same point and exactly one box keeps the fragment.  A box's image
 * is then its own volume samples in front of its nearest kept surface, over that surface;
 * composited over in the kd tree's visibility order it gives the one-node image
 * (doc/sort-last.md, "Mixed scenes"). */
#include "render/volume/mixed.h"
#include "render/volume/vr_internal.h"
#include "render/raster/raster.h"
#include "core/mem.h"

#include <math.h>
#include <string.h>

typedef struct mstate {
    const renderer_input *in;
    raster               *ras;
    void                 *vol;        /* renderer_volume's state */
    int                   clip;       /* sort-last share: keep fragments in [lo, hi) */
    double                lo[3], hi[3];
} mstate;

typedef struct keep_ctx {
    const mstate *s;
    vr_cam        cam;
} keep_ctx;

static int keep_fragment(const void *ctx, int px, int py, float z)
{
    const keep_ctx *k = ctx;
    vr_ray r;
    vr_cam_ray(&k->cam, px, py, &r);
    double t = vr_depth_t(&k->cam, &r, z);
    for (int a = 0; a < 3; a++) {
        double p = r.o[a] + t * r.d[a];
        if (!(p >= k->s->lo[a] && p < k->s->hi[a])) return 0;
    }
    return 1;
}

static void mdestroy(void *state)
{
    mstate *s = state;
    if (!s) return;
    raster_destroy(s->ras);
    renderer_volume.destroy(s->vol);
    mem_free(s);
}

static int mprepare(const renderer_input *in, void **state, mural_error *e)
{
    *state = NULL;
    if (!in || !in->scn || in->scn->nmeshes < 1 || !in->meshes || in->scn->nvolumes < 1 ||
        (!in->vols && !in->has_clip))
        return err_set(e, MURAL_EUNSUP, "mixed renderer: the scene needs meshes and a volume");
    mstate *s = mem_calloc(1, sizeof *s);
    if (!s) return err_set(e, MURAL_ENOMEM, "mixed renderer: out of memory");
    s->in = in;
    int rc = raster_create(in, NULL, &s->ras, e);
    if (!rc && in->vols) rc = renderer_volume.prepare(in, &s->vol, e);
    if (rc) {
        mdestroy(s);
        return rc;
    }
    if (in->has_clip) {
        s->clip = 1;
        memcpy(s->lo, in->clip_lo, sizeof s->lo);
        memcpy(s->hi, in->clip_hi, sizeof s->hi);
    }
    *state = s;
    return 0;
}

static int mrender(void *state, const camera *cam, int width, int height, img_rect tile,
                   image *out, mural_error *e)
{
    memset(out, 0, sizeof *out);
    mstate *s = state;
    keep_ctx k;
    k.s = s;
    if (s->clip) {
        vr_view view;
        memset(&view, 0, sizeof view);
        view.cam = *cam;
        view.width = width;
        view.height = height;
        vr_cam_init(&k.cam, &view);
        raster_set_keep(s->ras, keep_fragment, &k);
    }
    image surf;
    int rc = raster_render(s->ras, cam, width, height, tile, &surf, e);
    raster_set_keep(s->ras, NULL, NULL);
    if (rc) return rc;
    if (s->vol) {
        rc = vr_entry_render(s->vol, cam, width, height, tile, surf.depth, out, e);
    } else if ((rc = image_init(out, tile.w, tile.h, IMG_RGBAF)) != 0) {
        err_set(e, rc, "mixed renderer: cannot allocate a %dx%d tile", tile.w, tile.h);
    } else {
        image_clear(out);                         /* the clear pixel: no volume */
        out->x = tile.x;
        out->y = tile.y;
    }
    if (rc) {
        image_fini(&surf);
        return rc;
    }
    size_t n = (size_t)tile.w * (size_t)tile.h;
    for (size_t i = 0; i < n; i++) {
        const uint8_t *c = surf.rgba8 + 4 * i;
        if (!c[3]) continue;
        float *o = out->rgbaf + 4 * i, t = 1.0f - o[3];
        for (int q = 0; q < 3; q++) o[q] += t * ((float)c[q] / 255.0f);
        o[3] += t;
    }
    image_fini(&surf);
    return 0;
}

void mixed_box_region(const volume *v, const int lo[3], const int hi[3], double rlo[3],
                      double rhi[3])
{
    for (int a = 0; a < 3; a++) {
        rlo[a] = lo[a] <= 0 ? -INFINITY : vr_face(v, a, lo[a]);
        rhi[a] = hi[a] >= v->dim[a] ? INFINITY : vr_face(v, a, hi[a]);
    }
}

void mixed_keep_region(const scene *s, mesh *meshes, int n, const double rlo[3],
                       const double rhi[3], box3 *bounds)
{
    double blo[3] = { INFINITY, INFINITY, INFINITY }, bhi[3] = { -INFINITY, -INFINITY, -INFINITY };
    for (int i = 0; i < n; i++) {
        mesh *m = &meshes[i];
        mat4 x = s->mesh[i].xform;
        size_t kept = 0;
        for (size_t t = 0; t < m->ntris; t++) {
            const uint32_t *v = m->tri + 3 * t;
            double lo[3] = { INFINITY, INFINITY, INFINITY }, hi[3] = { -INFINITY, -INFINITY, -INFINITY };
            for (int c = 0; c < 3; c++) {
                const float *p = m->pos + 3 * (size_t)v[c];
                vec3 w = mat4_mul_point(x, v3(p[0], p[1], p[2]));
                double q[3] = { w.x, w.y, w.z };
                for (int a = 0; a < 3; a++) {
                    if (q[a] < lo[a]) lo[a] = q[a];
                    if (q[a] > hi[a]) hi[a] = q[a];
                }
            }
            int keep = 1;
            for (int a = 0; a < 3; a++) {
                /* float transforms and the renderer's depth-to-point conversion differ
                 * from these bounds by rounding: a margin keeps every triangle that could
                 * put a fragment inside (keeping one more is harmless) */
                double mg = 1e-4 * (fabs(lo[a]) + fabs(hi[a]) + (hi[a] - lo[a])) + 1e-6;
                if (!(hi[a] + mg >= rlo[a] && lo[a] - mg < rhi[a])) keep = 0;
            }
            if (!keep) continue;
            memmove(m->tri + 3 * kept, v, 3 * sizeof *v);
            kept++;
            for (int a = 0; a < 3; a++) {
                double l = lo[a] > rlo[a] ? lo[a] : rlo[a], h = hi[a] < rhi[a] ? hi[a] : rhi[a];
                if (l < blo[a]) blo[a] = l;
                if (h > bhi[a]) bhi[a] = h;
            }
        }
        m->ntris = kept;
    }
    bounds->lo = v3((float)blo[0], (float)blo[1], (float)blo[2]);
    bounds->hi = v3((float)bhi[0], (float)bhi[1], (float)bhi[2]);
}

const renderer renderer_mixed = {
    "mixed", IMG_RGBAF, 1,
    "opaque meshes in a volume: rasterizer, then rays from the eye up to the surfaces' depth",
    mprepare, mrender, mdestroy,
};
