/* Rays of the volume caster: camera basis, one ray per pixel centre, box faces, the owned
 * region, its screen rectangle, and the slab test.
 *
 * Rays are built in double from the pixel's full-frame coordinates only, so a pixel gets the
 * same ray in every tile and every box.  The basis is that of mat4_look_at and the image
 * plane that of mat4_perspective / mat4_ortho (core/vmath.h), so the caster sees what the
 * rasterizer sees. */
#include "render/volume/vr_internal.h"

#include <math.h>

static void basis(const camera *c, double s[3], double u[3], double f[3])
{
    double e[3] = { c->eye.x, c->eye.y, c->eye.z };
    double t[3] = { c->center.x - e[0], c->center.y - e[1], c->center.z - e[2] };
    double up[3] = { c->up.x, c->up.y, c->up.z };
    double l = sqrt(t[0] * t[0] + t[1] * t[1] + t[2] * t[2]);
    for (int a = 0; a < 3; a++) f[a] = l > 0 ? t[a] / l : 0;
    s[0] = f[1] * up[2] - f[2] * up[1];
    s[1] = f[2] * up[0] - f[0] * up[2];
    s[2] = f[0] * up[1] - f[1] * up[0];
    l = sqrt(s[0] * s[0] + s[1] * s[1] + s[2] * s[2]);
    for (int a = 0; a < 3; a++) s[a] = l > 0 ? s[a] / l : 0;
    u[0] = s[1] * f[2] - s[2] * f[1];
    u[1] = s[2] * f[0] - s[0] * f[2];
    u[2] = s[0] * f[1] - s[1] * f[0];
}

void vr_cam_init(vr_cam *c, const vr_view *view)
{
    const camera *cam = &view->cam;
    basis(cam, c->s, c->u, c->f);
    c->eye[0] = cam->eye.x;
    c->eye[1] = cam->eye.y;
    c->eye[2] = cam->eye.z;
    c->ortho = cam->ortho;
    double aspect = (double)view->width / (double)view->height;
    if (cam->ortho) {
        c->sy = 0.5 * cam->ortho_height;
    } else {
        c->sy = tan(cam->fovy_deg * 3.14159265358979323846 / 360.0);
    }
    c->sx = c->sy * aspect;
    c->znear = cam->znear;
    c->zfar = cam->zfar;
    c->width = view->width;
    c->height = view->height;
}

void vr_cam_ray(const vr_cam *c, int px, int py, vr_ray *r)
{
    vr_cam_ray_at(c, px + 0.5, py + 0.5, r);
}

void vr_cam_ray_at(const vr_cam *c, double wx, double wy, vr_ray *r)
{
    double nx = 2.0 * wx / c->width - 1.0;
    double ny = 1.0 - 2.0 * wy / c->height;
    double x = nx * c->sx, y = ny * c->sy;
    if (c->ortho) {
        for (int a = 0; a < 3; a++) {
            r->o[a] = c->eye[a] + x * c->s[a] + y * c->u[a];
            r->d[a] = c->f[a];
        }
        r->tnear = c->znear;
        r->tfar = c->zfar;
        return;
    }
    double d[3], l2 = 0;
    for (int a = 0; a < 3; a++) {
        d[a] = x * c->s[a] + y * c->u[a] + c->f[a];
        l2 += d[a] * d[a];
    }
    double l = sqrt(l2);
    for (int a = 0; a < 3; a++) {
        r->o[a] = c->eye[a];
        r->d[a] = d[a] / l;
    }
    /* view depth along the ray is t / l */
    r->tnear = c->znear * l;
    r->tfar = c->zfar * l;
}

double vr_depth_t(const vr_cam *c, const vr_ray *r, float depth)
{
    double n = c->znear, f = c->zfar, d = depth, ze;
    if (c->ortho) ze = n + d * (f - n);
    else ze = 2.0 * f * n / ((f + n) - (2.0 * d - 1.0) * (f - n));
    double cosv = r->d[0] * c->f[0] + r->d[1] * c->f[1] + r->d[2] * c->f[2];
    return ze / cosv;
}

int vr_ray_box(const vr_ray *r, const double lo[3], const double hi[3], double *t0, double *t1)
{
    double a = -INFINITY, b = INFINITY;
    for (int k = 0; k < 3; k++) {
        if (r->d[k] == 0.0) {
            if (r->o[k] < lo[k] || r->o[k] > hi[k]) return 0;
            continue;
        }
        double inv = 1.0 / r->d[k];
        double ta = (lo[k] - r->o[k]) * inv, tb = (hi[k] - r->o[k]) * inv;
        if (ta > tb) { double t = ta; ta = tb; tb = t; }
        if (ta > a) a = ta;
        if (tb < b) b = tb;
    }
    *t0 = a;
    *t1 = b;
    return a <= b;
}

double vr_face(const volume *v, int axis, int index)
{
    if (index <= 0) return v->origin[axis];
    if (index >= v->dim[axis]) return v->origin[axis] + (v->dim[axis] - 1) * v->spacing[axis];
    return v->origin[axis] + (index - 0.5) * v->spacing[axis];
}

box3 vr_box_region(const volume *v, const int lo[3], const int hi[3])
{
    box3 b;
    int l[3] = { 0, 0, 0 };
    const int *h = hi ? hi : v->dim;
    if (lo) { l[0] = lo[0]; l[1] = lo[1]; l[2] = lo[2]; }
    b.lo = v3((float)vr_face(v, 0, l[0]), (float)vr_face(v, 1, l[1]), (float)vr_face(v, 2, l[2]));
    b.hi = v3((float)vr_face(v, 0, h[0]), (float)vr_face(v, 1, h[1]), (float)vr_face(v, 2, h[2]));
    return b;
}

img_rect vr_box_rect(const volume *v, const int lo[3], const int hi[3], const vr_view *view)
{
    img_rect full = { 0, 0, view->width, view->height }, none = { 0, 0, 0, 0 };
    int l[3] = { 0, 0, 0 };
    const int *h = hi ? hi : v->dim;
    if (lo) { l[0] = lo[0]; l[1] = lo[1]; l[2] = lo[2]; }
    vr_cam c;
    vr_cam_init(&c, view);
    double xmin = INFINITY, xmax = -INFINITY, ymin = INFINITY, ymax = -INFINITY;
    for (int i = 0; i < 8; i++) {
        double p[3], q[3];
        p[0] = vr_face(v, 0, i & 1 ? h[0] : l[0]);
        p[1] = vr_face(v, 1, i & 2 ? h[1] : l[1]);
        p[2] = vr_face(v, 2, i & 4 ? h[2] : l[2]);
        for (int a = 0; a < 3; a++) q[a] = p[a] - c.eye[a];
        double xs = q[0] * c.s[0] + q[1] * c.s[1] + q[2] * c.s[2];
        double ys = q[0] * c.u[0] + q[1] * c.u[1] + q[2] * c.u[2];
        double zf = q[0] * c.f[0] + q[1] * c.f[1] + q[2] * c.f[2];
        double nx, ny;
        if (c.ortho) {
            nx = xs / c.sx;
            ny = ys / c.sy;
        } else {
            if (!(zf > 1e-9 * (fabs(xs) + fabs(ys) + 1e-30))) return full;  /* at/behind eye */
            nx = xs / (zf * c.sx);
            ny = ys / (zf * c.sy);
        }
        double wx = (nx + 1.0) * 0.5 * view->width, wy = (1.0 - ny) * 0.5 * view->height;
        if (wx < xmin) xmin = wx;
        if (wx > xmax) xmax = wx;
        if (wy < ymin) ymin = wy;
        if (wy > ymax) ymax = wy;
    }
    if (!(xmax >= -2.0 && ymax >= -2.0 && xmin <= view->width + 2.0 &&
          ymin <= view->height + 2.0))
        return none;
    img_rect r;
    double x0 = floor(xmin) - 1, y0 = floor(ymin) - 1, x1 = ceil(xmax) + 1, y1 = ceil(ymax) + 1;
    if (x0 < 0) x0 = 0;
    if (y0 < 0) y0 = 0;
    if (x1 > view->width) x1 = view->width;
    if (y1 > view->height) y1 = view->height;
    r.x = (int)x0;
    r.y = (int)y0;
    r.w = (int)(x1 - x0);
    r.h = (int)(y1 - y0);
    if (r.w <= 0 || r.h <= 0) return none;
    return rect_intersect(r, full);
}
