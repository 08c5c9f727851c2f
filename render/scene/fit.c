/* Scene bounds and the fitted camera (render/scene/fit.h). */
#include "render/scene/fit.h"
#include "render/scene/loadvol.h"
#include "render/scene/meshvisit.h"

#include <math.h>
#include <string.h>

int fit_volume_box(const scene *s, int i, box3 *out, mural_error *e)
{
    volume info;
    int rc = load_volume_info(s, i, &info, e);
    if (rc) return rc;
    vec3 lo, hi;
    for (int a = 0; a < 3; a++) {
        v3_set(&lo, a, (float)info.origin[a]);
        v3_set(&hi, a, (float)(info.origin[a] + (info.dim[a] - 1) * info.spacing[a]));
    }
    out->lo = v3_min(lo, hi);       /* a negative spacing is refused, but stay safe */
    out->hi = v3_max(lo, hi);
    return 0;
}

typedef struct mbox { mat4 xf; box3 b; } mbox;

static int add_vertex(void *ud, size_t i, const float pos[3], const float *nrm, const uint8_t *col)
{
    (void)i; (void)nrm; (void)col;
    mbox *m = ud;
    m->b = box3_add(m->b, mat4_mul_point(m->xf, v3(pos[0], pos[1], pos[2])));
    return 0;
}

int fit_mesh_box(const scene *s, int i, box3 *out, mural_error *e)
{
    mv_src *src = NULL;
    int rc = mv_open(s, i, &src, e);
    if (rc) return rc;
    mbox m = { s->mesh[i].xform, box3_empty() };
    mv_visitor v = { &m, add_vertex, NULL, NULL };
    rc = mv_pass(src, &v, e);
    mv_close(src);
    if (!rc) *out = m.b;
    return rc;
}

int fit_scene_box(const scene *s, box3 *out, mural_error *e)
{
    box3 all = box3_empty(), b;
    int rc;
    for (int i = 0; i < s->nmeshes; i++) {
        if ((rc = fit_mesh_box(s, i, &b, e)) != 0) return rc;
        if (!box3_is_empty(b)) all = box3_union(all, b);
    }
    for (int i = 0; i < s->nvolumes; i++) {
        if ((rc = fit_volume_box(s, i, &b, e)) != 0) return rc;
        all = box3_union(all, b);
    }
    *out = all;
    return 0;
}

camera fit_camera_box(const camera *base, vec3 view_dir, int fit, box3 b, int width, int height)
{
    camera c = *base;
    if (box3_is_empty(b)) return c;
    double cx = 0.5 * ((double)b.lo.x + b.hi.x), cy = 0.5 * ((double)b.lo.y + b.hi.y),
           cz = 0.5 * ((double)b.lo.z + b.hi.z);
    double dx = (double)b.hi.x - b.lo.x, dy = (double)b.hi.y - b.lo.y, dz = (double)b.hi.z - b.lo.z;
    double r = 0.5 * sqrt(dx * dx + dy * dy + dz * dz);
    if (!(r > 0)) r = 1.0;
    if (!(fit & SCENE_FIT_CENTER)) {
        /* aim at the scene's centre: the sphere about it that holds the data's sphere */
        double ox = c.center.x - cx, oy = c.center.y - cy, oz = c.center.z - cz;
        r += sqrt(ox * ox + oy * oy + oz * oz);
        cx = c.center.x; cy = c.center.y; cz = c.center.z;
    }
    double aspect = height > 0 ? (double)width / (double)height : 1.0;
    double dist;
    if (!c.ortho) {
        double half = 0.5 * c.fovy_deg * 3.14159265358979323846 / 180.0;
        double halfx = atan(tan(half) * aspect);
        if (halfx < half) half = halfx;
        dist = r / sin(half);
    } else {
        c.ortho_height = (float)(2.0 * r * (aspect < 1.0 ? 1.0 / aspect : 1.0));
        dist = 2.0 * r;
    }
    vec3 d = v3_norm(view_dir);
    c.center = v3((float)cx, (float)cy, (float)cz);
    c.eye = v3((float)(cx - d.x * dist), (float)(cy - d.y * dist), (float)(cz - d.z * dist));
    if (fit & SCENE_FIT_NEAR) c.znear = (float)((dist - r) * 0.99 > dist * 1e-4 ? (dist - r) * 0.99 : dist * 1e-4);
    if (fit & SCENE_FIT_FAR) c.zfar = (float)((dist + r) * 1.01);
    if (!(c.zfar > c.znear)) c.zfar = c.znear * 2.0f;
    return c;
}

int fit_scene_camera(scene *s, mural_error *e)
{
    if (!(s->fit & SCENE_FIT_EYE)) return 0;
    box3 b;
    int rc = fit_scene_box(s, &b, e);
    if (rc) return rc;
    s->cam = fit_camera_box(&s->cam, s->view_dir, s->fit, b, s->width, s->height);
    s->fit = 0;
    return 0;
}
