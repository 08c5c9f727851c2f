/* Camera matrices and orbit paths. */
#include "core/camera.h"
#include "core/err.h"

#include <math.h>

void camera_default(camera *c)
{
    c->eye = v3(0, 0, 3);
    c->center = v3(0, 0, 0);
    c->up = v3(0, 1, 0);
    c->ortho = 0;
    c->fovy_deg = 40.0f;
    c->ortho_height = 2.0f;
    c->znear = 0.1f;
    c->zfar = 100.0f;
}

mat4 camera_view(const camera *c) { return mat4_look_at(c->eye, c->center, c->up); }

mat4 camera_proj(const camera *c, int width, int height)
{
    float aspect = height > 0 ? (float)width / (float)height : 1.0f;
    if (!c->ortho) return mat4_perspective(c->fovy_deg, aspect, c->znear, c->zfar);
    float h = c->ortho_height * 0.5f, w = h * aspect;
    return mat4_ortho(-w, w, -h, h, c->znear, c->zfar);
}

camera camera_at(const camera *base, const camera_path *p, int frame)
{
    camera c = *base;
    if (!p || p->frames <= 1) {
        if (p && p->start_deg != 0.0f) {
            mat4 r = mat4_rotate(p->start_deg, v3(p->axis == 0, p->axis == 1, p->axis == 2));
            c.eye = v3_add(c.center, mat4_mul_dir(r, v3_sub(c.eye, c.center)));
            c.up = mat4_mul_dir(r, c.up);
        }
        return c;
    }
    if (frame < 0) frame = 0;
    if (frame > p->frames - 1) frame = p->frames - 1;
    float a = p->start_deg + (p->end_deg - p->start_deg) * (float)frame / (float)(p->frames - 1);
    mat4 r = mat4_rotate(a, v3(p->axis == 0, p->axis == 1, p->axis == 2));
    c.eye = v3_add(c.center, mat4_mul_dir(r, v3_sub(c.eye, c.center)));
    c.up = mat4_mul_dir(r, c.up);
    return c;
}

static int finite3(vec3 v) { return isfinite(v.x) && isfinite(v.y) && isfinite(v.z); }

int camera_check(const camera *c)
{
    if (!finite3(c->eye) || !finite3(c->center) || !finite3(c->up)) return MURAL_EINVAL;
    if (v3_len(v3_sub(c->center, c->eye)) <= 0) return MURAL_EINVAL;
    if (v3_len(v3_cross(v3_sub(c->center, c->eye), c->up)) <= 0) return MURAL_EINVAL;
    if (!(c->znear > 0) || !(c->zfar > c->znear) || !isfinite(c->zfar)) return MURAL_EINVAL;
    if (!c->ortho && !(c->fovy_deg > 0 && c->fovy_deg < 180)) return MURAL_EINVAL;
    if (c->ortho && !(c->ortho_height > 0 && isfinite(c->ortho_height))) return MURAL_EINVAL;
    return 0;
}
