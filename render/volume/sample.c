/* Sampling for the ray caster: trilinear interpolation of uint8, uint16 and float grids in
 * float (fast path) and double (reference), and gradients by central differences.
 *
 * Voxel coordinates u are (world - origin) / spacing on the FULL grid; they are clamped to
 * [0, dim-1] (the domain), and the cell (floor of u) to the held box so no read leaves the
 * held data.  Inside a box's owned region plus ghost layer the cell clamp never changes a
 * value except by a rounding-sized extrapolation at the box faces. */
#include "render/volume/vr_internal.h"

#include <math.h>

void vr_grid_init(vr_grid *g, const volume *v)
{
    g->data = v->data;
    g->type = v->type;
    long nx = v->hi[0] - v->lo[0], ny = v->hi[1] - v->lo[1];
    g->sy = nx;
    g->sz = nx * ny;
    g->stride[0] = 1;
    g->stride[1] = g->sy;
    g->stride[2] = g->sz;
    for (int a = 0; a < 3; a++) {
        g->dim[a] = v->dim[a];
        g->hlo[a] = v->lo[a];
        g->hhi[a] = v->hi[a];
        g->org[a] = v->origin[a];
        g->sp[a] = v->spacing[a];
        g->inv[a] = 1.0 / v->spacing[a];
        g->orgf[a] = (float)v->origin[a];
        g->invf[a] = (float)g->inv[a];
        g->maxu[a] = (float)(v->dim[a] - 1);
        g->off[a] = v->hi[a] - v->lo[a] > 1 ? g->stride[a] : 0;
    }
}

#define DEF_TRILINEAR(NAME, T, R)                                                         \
    static R NAME(const vr_grid *g, R u, R v, R w)                                       \
    {                                                                                     \
        R c[3] = { u, v, w }, f[3];                                                       \
        long idx = 0;                                                                     \
        const long *o = g->off;                                                           \
        for (int a = 0; a < 3; a++) {                                                     \
            R x = c[a], top = (R)(g->dim[a] - 1);                                         \
            if (!(x > 0)) x = 0;                                                          \
            if (x > top) x = top;                                                         \
            int ci = (int)x;                                                              \
            if (ci > g->hhi[a] - 2) ci = g->hhi[a] - 2;                                   \
            if (ci < g->hlo[a]) ci = g->hlo[a];                                           \
            f[a] = x - (R)ci;                                                             \
            idx += (long)(ci - g->hlo[a]) * g->stride[a];                                 \
        }                                                                                 \
        const T *p = (const T *)g->data + idx;                                            \
        R c00 = (R)p[0] + ((R)p[o[0]] - (R)p[0]) * f[0];                                  \
        R c10 = (R)p[o[1]] + ((R)p[o[1] + o[0]] - (R)p[o[1]]) * f[0];                     \
        R c01 = (R)p[o[2]] + ((R)p[o[2] + o[0]] - (R)p[o[2]]) * f[0];                     \
        R c11 = (R)p[o[2] + o[1]] + ((R)p[o[2] + o[1] + o[0]] - (R)p[o[2] + o[1]]) * f[0]; \
        R c0 = c00 + (c10 - c00) * f[1];                                                  \
        R c1 = c01 + (c11 - c01) * f[1];                                                  \
        return c0 + (c1 - c0) * f[2];                                                     \
    }

DEF_TRILINEAR(tri_u8_f, uint8_t, float)
DEF_TRILINEAR(tri_u16_f, uint16_t, float)
DEF_TRILINEAR(tri_f32_f, float, float)
DEF_TRILINEAR(tri_u8_d, uint8_t, double)
DEF_TRILINEAR(tri_u16_d, uint16_t, double)
DEF_TRILINEAR(tri_f32_d, float, double)

vr_sample_f vr_sampler_f(vol_type t)
{
    return t == VOL_U8 ? tri_u8_f : t == VOL_U16 ? tri_u16_f : t == VOL_F32 ? tri_f32_f : NULL;
}

vr_sample_d vr_sampler_d(vol_type t)
{
    return t == VOL_U8 ? tri_u8_d : t == VOL_U16 ? tri_u16_d : t == VOL_F32 ? tri_f32_d : NULL;
}

static void gradient6_f(const vr_grid *g, vr_sample_f s, const float u[3], float out[3])
{
    out[0] = (s(g, u[0] + 0.5f, u[1], u[2]) - s(g, u[0] - 0.5f, u[1], u[2])) * g->invf[0];
    out[1] = (s(g, u[0], u[1] + 0.5f, u[2]) - s(g, u[0], u[1] - 0.5f, u[2])) * g->invf[1];
    out[2] = (s(g, u[0], u[1], u[2] + 0.5f) - s(g, u[0], u[1], u[2] - 0.5f)) * g->invf[2];
}

/* The same central differences from one neighbourhood.  Along axis a the points u -+ 0.5
 * fall in cells c' and c'+1 with the same fraction q, so their difference is
 * (1-q)(s[c'+1]-s[c']) + q(s[c'+2]-s[c'+1]), interpolated bilinearly over the other two
 * axes at the centre's cell: equal to the six trilinear lookups up to rounding, but 36
 * reads and no clamping.  Near the held box's edges (where a lookup would clamp) it falls
 * back to the six lookups. */
#define DEF_GRADIENT(NAME, T)                                                             \
    static void NAME(const vr_grid *g, vr_sample_f s, const float u[3], float out[3])    \
    {                                                                                     \
        int c[3], cm[3];                                                                  \
        float f[3], q[3];                                                                 \
        for (int a = 0; a < 3; a++) {                                                     \
            float x = u[a];                                                               \
            if (!(x >= 0.5f) || x > g->maxu[a] - 0.5f) {                                   \
                gradient6_f(g, s, u, out);                                                \
                return;                                                                   \
            }                                                                             \
            int ci = (int)x;                                                              \
            if (ci > g->hhi[a] - 2) ci = g->hhi[a] - 2;                                   \
            int cl = (int)(x - 0.5f);                                                     \
            if (ci < g->hlo[a] || cl < g->hlo[a] || cl + 2 > g->hhi[a] - 1) {             \
                gradient6_f(g, s, u, out);                                                \
                return;                                                                   \
            }                                                                             \
            c[a] = ci - g->hlo[a];                                                        \
            f[a] = x - (float)ci;                                                         \
            cm[a] = cl - g->hlo[a];                                                       \
            q[a] = (x - 0.5f) - (float)cl;                                                \
        }                                                                                 \
        const T *d = (const T *)g->data;                                                  \
        for (int a = 0; a < 3; a++) {                                                     \
            int b1 = a == 0 ? 1 : 0, b2 = a == 2 ? 1 : 2;                                 \
            long sa = g->stride[a], s1 = g->stride[b1], s2 = g->stride[b2];               \
            long base = (long)cm[a] * sa + (long)c[b1] * s1 + (long)c[b2] * s2;            \
            float dd[4];                                                                  \
            for (int m = 0; m < 4; m++) {                                                 \
                const T *p = d + base + (m & 1 ? s1 : 0) + (m & 2 ? s2 : 0);              \
                float v0 = (float)p[0], v1 = (float)p[sa], v2 = (float)p[2 * sa];         \
                dd[m] = (1.0f - q[a]) * (v1 - v0) + q[a] * (v2 - v1);                     \
            }                                                                             \
            float e0 = dd[0] + (dd[1] - dd[0]) * f[b1];                                   \
            float e1 = dd[2] + (dd[3] - dd[2]) * f[b1];                                   \
            out[a] = (e0 + (e1 - e0) * f[b2]) * g->invf[a];                               \
        }                                                                                 \
    }

DEF_GRADIENT(grad_u8_f, uint8_t)
DEF_GRADIENT(grad_u16_f, uint16_t)
DEF_GRADIENT(grad_f32_f, float)

vr_gradient_fn vr_gradient_f(vol_type t)
{
    return t == VOL_U8 ? grad_u8_f : t == VOL_U16 ? grad_u16_f : t == VOL_F32 ? grad_f32_f
                                                                             : gradient6_f;
}

void vr_gradient_d(const vr_grid *g, vr_sample_d s, const double u[3], double out[3])
{
    out[0] = (s(g, u[0] + 0.5, u[1], u[2]) - s(g, u[0] - 0.5, u[1], u[2])) * g->inv[0];
    out[1] = (s(g, u[0], u[1] + 0.5, u[2]) - s(g, u[0], u[1] - 0.5, u[2])) * g->inv[1];
    out[2] = (s(g, u[0], u[1], u[2] + 0.5) - s(g, u[0], u[1], u[2] - 0.5)) * g->inv[2];
}
