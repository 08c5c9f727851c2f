/* Straightforward float implementations.  Nothing here is clever on purpose: the renderers'
 * exactness rests on every node computing the same expressions in the same order. */
#include "core/vmath.h"
#include "core/err.h"

#include <math.h>

vec3 v3(float x, float y, float z) { vec3 r = { x, y, z }; return r; }
vec4 v4(float x, float y, float z, float w) { vec4 r = { x, y, z, w }; return r; }
vec3 v3_add(vec3 a, vec3 b) { return v3(a.x + b.x, a.y + b.y, a.z + b.z); }
vec3 v3_sub(vec3 a, vec3 b) { return v3(a.x - b.x, a.y - b.y, a.z - b.z); }
vec3 v3_scale(vec3 a, float s) { return v3(a.x * s, a.y * s, a.z * s); }
vec3 v3_mul(vec3 a, vec3 b) { return v3(a.x * b.x, a.y * b.y, a.z * b.z); }
float v3_dot(vec3 a, vec3 b) { return a.x * b.x + a.y * b.y + a.z * b.z; }
vec3 v3_cross(vec3 a, vec3 b)
{
    return v3(a.y * b.z - a.z * b.y, a.z * b.x - a.x * b.z, a.x * b.y - a.y * b.x);
}
float v3_len(vec3 a) { return sqrtf(v3_dot(a, a)); }
vec3 v3_norm(vec3 a)
{
    float l = v3_len(a);
    return l > 0 ? v3_scale(a, 1.0f / l) : a;
}
vec3 v3_min(vec3 a, vec3 b) { return v3(fminf(a.x, b.x), fminf(a.y, b.y), fminf(a.z, b.z)); }
vec3 v3_max(vec3 a, vec3 b) { return v3(fmaxf(a.x, b.x), fmaxf(a.y, b.y), fmaxf(a.z, b.z)); }
float v3_get(vec3 a, int axis) { return axis == 0 ? a.x : axis == 1 ? a.y : a.z; }
void v3_set(vec3 *a, int axis, float v)
{
    if (axis == 0) a->x = v;
    else if (axis == 1) a->y = v;
    else a->z = v;
}

#define M(a, r, c) ((a).m[(c) * 4 + (r)])

mat4 mat4_identity(void)
{
    mat4 r = { { 0 } };
    r.m[0] = r.m[5] = r.m[10] = r.m[15] = 1.0f;
    return r;
}

mat4 mat4_mul(mat4 a, mat4 b)
{
    mat4 r;
    for (int c = 0; c < 4; c++)
        for (int row = 0; row < 4; row++) {
            float s = 0;
            for (int k = 0; k < 4; k++) s += M(a, row, k) * M(b, k, c);
            M(r, row, c) = s;
        }
    return r;
}

vec4 mat4_mul_v4(mat4 a, vec4 v)
{
    vec4 r;
    r.x = M(a, 0, 0) * v.x + M(a, 0, 1) * v.y + M(a, 0, 2) * v.z + M(a, 0, 3) * v.w;
    r.y = M(a, 1, 0) * v.x + M(a, 1, 1) * v.y + M(a, 1, 2) * v.z + M(a, 1, 3) * v.w;
    r.z = M(a, 2, 0) * v.x + M(a, 2, 1) * v.y + M(a, 2, 2) * v.z + M(a, 2, 3) * v.w;
    r.w = M(a, 3, 0) * v.x + M(a, 3, 1) * v.y + M(a, 3, 2) * v.z + M(a, 3, 3) * v.w;
    return r;
}

vec3 mat4_mul_point(mat4 a, vec3 p)
{
    vec4 r = mat4_mul_v4(a, v4(p.x, p.y, p.z, 1.0f));
    if (r.w != 0.0f && r.w != 1.0f) return v3(r.x / r.w, r.y / r.w, r.z / r.w);
    return v3(r.x, r.y, r.z);
}

vec3 mat4_mul_dir(mat4 a, vec3 d)
{
    vec4 r = mat4_mul_v4(a, v4(d.x, d.y, d.z, 0.0f));
    return v3(r.x, r.y, r.z);
}

mat4 mat4_transpose(mat4 a)
{
    mat4 r;
    for (int row = 0; row < 4; row++)
        for (int c = 0; c < 4; c++) M(r, row, c) = M(a, c, row);
    return r;
}

int mat4_invert(mat4 a, mat4 *out)
{
    /* Gauss-Jordan with partial pivoting, in double for stability. */
    double w[4][8];
    for (int r = 0; r < 4; r++)
        for (int c = 0; c < 4; c++) {
            w[r][c] = M(a, r, c);
            w[r][c + 4] = r == c;
        }
    for (int c = 0; c < 4; c++) {
        int p = c;
        for (int r = c + 1; r < 4; r++)
            if (fabs(w[r][c]) > fabs(w[p][c])) p = r;
        if (fabs(w[p][c]) < 1e-30) return MURAL_EINVAL;
        if (p != c)
            for (int k = 0; k < 8; k++) { double t = w[c][k]; w[c][k] = w[p][k]; w[p][k] = t; }
        double inv = 1.0 / w[c][c];
        for (int k = 0; k < 8; k++) w[c][k] *= inv;
        for (int r = 0; r < 4; r++) {
            if (r == c || w[r][c] == 0.0) continue;
            double f = w[r][c];
            for (int k = 0; k < 8; k++) w[r][k] -= f * w[c][k];
        }
    }
    for (int r = 0; r < 4; r++)
        for (int c = 0; c < 4; c++) M(*out, r, c) = (float)w[r][c + 4];
    return 0;
}

mat4 mat4_translate(vec3 t)
{
    mat4 r = mat4_identity();
    M(r, 0, 3) = t.x; M(r, 1, 3) = t.y; M(r, 2, 3) = t.z;
    return r;
}

mat4 mat4_scale(vec3 s)
{
    mat4 r = mat4_identity();
    M(r, 0, 0) = s.x; M(r, 1, 1) = s.y; M(r, 2, 2) = s.z;
    return r;
}

mat4 mat4_rotate(float angle_deg, vec3 axis)
{
    vec3 u = v3_norm(axis);
    double a = angle_deg * 3.14159265358979323846 / 180.0;
    float c = (float)cos(a), s = (float)sin(a), t = 1.0f - c;
    mat4 r = mat4_identity();
    M(r, 0, 0) = t * u.x * u.x + c;       M(r, 0, 1) = t * u.x * u.y - s * u.z; M(r, 0, 2) = t * u.x * u.z + s * u.y;
    M(r, 1, 0) = t * u.x * u.y + s * u.z; M(r, 1, 1) = t * u.y * u.y + c;       M(r, 1, 2) = t * u.y * u.z - s * u.x;
    M(r, 2, 0) = t * u.x * u.z - s * u.y; M(r, 2, 1) = t * u.y * u.z + s * u.x; M(r, 2, 2) = t * u.z * u.z + c;
    return r;
}

mat4 mat4_look_at(vec3 eye, vec3 center, vec3 up)
{
    vec3 f = v3_norm(v3_sub(center, eye));
    vec3 s = v3_norm(v3_cross(f, up));
    vec3 u = v3_cross(s, f);
    mat4 r = mat4_identity();
    M(r, 0, 0) = s.x;  M(r, 0, 1) = s.y;  M(r, 0, 2) = s.z;
    M(r, 1, 0) = u.x;  M(r, 1, 1) = u.y;  M(r, 1, 2) = u.z;
    M(r, 2, 0) = -f.x; M(r, 2, 1) = -f.y; M(r, 2, 2) = -f.z;
    M(r, 0, 3) = -v3_dot(s, eye);
    M(r, 1, 3) = -v3_dot(u, eye);
    M(r, 2, 3) = v3_dot(f, eye);
    return r;
}

mat4 mat4_perspective(float fovy_deg, float aspect, float znear, float zfar)
{
    double f = 1.0 / tan(fovy_deg * 3.14159265358979323846 / 360.0);
    mat4 r = { { 0 } };
    M(r, 0, 0) = (float)(f / aspect);
    M(r, 1, 1) = (float)f;
    M(r, 2, 2) = (zfar + znear) / (znear - zfar);
    M(r, 2, 3) = 2.0f * zfar * znear / (znear - zfar);
    M(r, 3, 2) = -1.0f;
    return r;
}

mat4 mat4_ortho(float l, float r_, float b, float t, float n, float f)
{
    mat4 r = mat4_identity();
    M(r, 0, 0) = 2.0f / (r_ - l);
    M(r, 1, 1) = 2.0f / (t - b);
    M(r, 2, 2) = -2.0f / (f - n);
    M(r, 0, 3) = -(r_ + l) / (r_ - l);
    M(r, 1, 3) = -(t + b) / (t - b);
    M(r, 2, 3) = -(f + n) / (f - n);
    return r;
}

vec3 viewport_apply(const viewport *vp, vec3 ndc)
{
    float x = (ndc.x + 1.0f) * 0.5f * (float)vp->width;
    float y = (1.0f - ndc.y) * 0.5f * (float)vp->height;
    float z = (ndc.z + 1.0f) * 0.5f;
    return v3(x - (float)vp->x0, y - (float)vp->y0, z);
}

box3 box3_empty(void)
{
    box3 b = { { INFINITY, INFINITY, INFINITY }, { -INFINITY, -INFINITY, -INFINITY } };
    return b;
}
box3 box3_add(box3 b, vec3 p) { b.lo = v3_min(b.lo, p); b.hi = v3_max(b.hi, p); return b; }
box3 box3_union(box3 a, box3 b) { a.lo = v3_min(a.lo, b.lo); a.hi = v3_max(a.hi, b.hi); return a; }
int box3_is_empty(box3 b) { return !(b.lo.x <= b.hi.x && b.lo.y <= b.hi.y && b.lo.z <= b.hi.z); }
vec3 box3_center(box3 b) { return v3_scale(v3_add(b.lo, b.hi), 0.5f); }
vec3 box3_corner(box3 b, int i)
{
    return v3(i & 1 ? b.hi.x : b.lo.x, i & 2 ? b.hi.y : b.lo.y, i & 4 ? b.hi.z : b.lo.z);
}
box3 box3_transform(box3 b, mat4 m)
{
    box3 r = box3_empty();
    if (box3_is_empty(b)) return r;
    for (int i = 0; i < 8; i++) r = box3_add(r, mat4_mul_point(m, box3_corner(b, i)));
    return r;
}
