/* Cost estimate: project every triangle with the frame's camera, take its screen bounding
 * box and area, and add it to the cost map.  Triangles with a vertex at or behind the eye plane are
 * charged to the whole screen (rare, and the safe side).  Volumes get a uniform map. */
#include "render/run/estimate.h"
#include "core/camera.h"
#include "core/mem.h"
#include "render/scene/load.h"

#include <math.h>
#include <string.h>

int est_open(const scene *s, mesh **meshes, int *n, lb_costmap *m, mural_error *e)
{
    *meshes = NULL;
    *n = 0;
    int rc = lb_costmap_init(m, s->width, s->height, EST_CELL);
    if (rc) return err_set(e, rc, "cannot make the cost map");
    if (s->nmeshes > 0) {
        rc = load_meshes(s, meshes, e);
        if (rc) { lb_costmap_fini(m); return rc; }
        *n = s->nmeshes;
    }
    return 0;
}

void est_close(mesh *meshes, int n, lb_costmap *m)
{
    load_free_meshes(meshes, n);
    lb_costmap_fini(m);
}

/* Screen position of every vertex of me under mvp, as the per-triangle loop computed it
 * (the same arithmetic, so the same estimate), once per vertex instead of once per use:
 * sx, sy, and ok = 0 for a vertex at or behind the eye plane. */
static void project_vertices(const scene *s, const mesh *me, mat4 mvp, float *sx, float *sy,
                             unsigned char *ok)
{
    for (size_t v = 0; v < me->nverts; v++) {
        const float *p = me->pos + 3 * v;
        vec4 c = mat4_mul_v4(mvp, v4(p[0], p[1], p[2], 1.0f));
        ok[v] = c.w > 1e-6f;
        if (!ok[v]) continue;
        sx[v] = (c.x / c.w + 1.0f) * 0.5f * (float)s->width;
        sy[v] = (1.0f - c.y / c.w) * 0.5f * (float)s->height;
    }
}

int est_costmap(const scene *s, const mesh *meshes, int n, int frame, lb_costmap *m)
{
    lb_costmap_clear(m);
    img_rect all = { 0, 0, s->width, s->height };
    lb_costmap_add(m, all, 0.0, EST_BACKGROUND);
    camera cam = camera_at(&s->cam, &s->path, frame);
    mat4 vp = mat4_mul(camera_proj(&cam, s->width, s->height), camera_view(&cam));
    for (int i = 0; i < n; i++) {
        const mesh *me = &meshes[i];
        mat4 mvp = mat4_mul(vp, s->mesh[i].xform);
        float *vx = mem_alloc_array(me->nverts ? me->nverts : 1, 2 * sizeof(float));
        unsigned char *vok = mem_alloc(me->nverts ? me->nverts : 1);
        if (!vx || !vok) { mem_free(vx); mem_free(vok); return MURAL_ENOMEM; }
        float *vy = vx + me->nverts;
        project_vertices(s, me, mvp, vx, vy, vok);
        /* a large mesh is sampled: every k-th triangle, charged k times (stored order is
         * spatially even enough for an estimate, and the master's time per frame stays
         * bounded: it plans on the critical path) */
        size_t k_step = (me->ntris + EST_SAMPLE - 1) / EST_SAMPLE;
        if (k_step < 1) k_step = 1;
        double weight = (double)k_step;
        for (size_t t = 0; t < me->ntris; t += k_step) {
            float x0 = INFINITY, y0 = INFINITY, x1 = -INFINITY, y1 = -INFINITY;
            float px[3] = { 0, 0, 0 }, py[3] = { 0, 0, 0 };
            int behind = 0;
            for (int k = 0; k < 3; k++) {
                uint32_t v = me->tri[3 * t + (size_t)k];
                if (!vok[v]) { behind = 1; break; }
                float sx = vx[v], sy = vy[v];
                x0 = sx < x0 ? sx : x0; x1 = sx > x1 ? sx : x1;   /* NaN: kept out, */
                y0 = sy < y0 ? sy : y0; y1 = sy > y1 ? sy : y1;   /* as fminf/fmaxf */
                px[k] = sx;
                py[k] = sy;
            }
            img_rect r = all;
            if (!behind) {
                if (!(x1 >= 0 && y1 >= 0 && x0 < (float)s->width && y0 < (float)s->height))
                    continue;                             /* off screen (also NaN) */
                r.x = (int)floorf(fmaxf(x0, 0));
                r.y = (int)floorf(fmaxf(y0, 0));
                r.w = (int)floorf(fminf(x1, (float)s->width - 1)) - r.x + 1;
                r.h = (int)floorf(fminf(y1, (float)s->height - 1)) - r.y + 1;
            }
            /* fill cost: the pixels the triangle covers, spread over its bounding box */
            double fill = EST_PIXEL;
            if (!behind) {
                double area = 0.5 * fabs((double)(px[1] - px[0]) * (py[2] - py[0]) -
                                         (double)(px[2] - px[0]) * (py[1] - py[0]));
                double box = (double)r.w * (double)r.h;
                if (box > 0 && area < box) fill = EST_PIXEL * area / box;
            }
            lb_costmap_add(m, r, EST_PRIM * weight, fill * weight);
        }
        mem_free(vx);
        mem_free(vok);
    }
    lb_costmap_finish(m);
    return 0;
}
