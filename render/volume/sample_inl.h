/* Trilinear interpolation and fused gradients as static inline functions, one per sample
 * type, so the specialised marching loops (march.c) inline them and the function-pointer
 * samplers of sample.c wrap the very same code: both give bit-identical values.
 *
 * Voxel coordinates u are (world - origin) / spacing on the FULL grid; they are clamped to
 * [0, dim-1] (the domain), and the cell (floor of u) to the held box so no read leaves the
 * held data. */
#ifndef MURAL_RENDER_VOLUME_SAMPLE_INL_H
#define MURAL_RENDER_VOLUME_SAMPLE_INL_H

#include "render/volume/vr_internal.h"

#include <stdint.h>

#if defined(__GNUC__)
#define VR_INLINE static inline __attribute__((always_inline))
#else
#define VR_INLINE static inline
#endif

/* Cell index and fraction of coordinate x on axis a (the clamps of the model). */
#define VR_CELL(R, g, a, x, ci, fr)                                                       \
    do {                                                                                  \
        R x_ = (x), top_ = (R)((g)->dim[a] - 1);                                          \
        if (!(x_ > 0)) x_ = 0;                                                            \
        if (x_ > top_) x_ = top_;                                                         \
        int c_ = (int)x_;                                                                 \
        if (c_ > (g)->hhi[a] - 2) c_ = (g)->hhi[a] - 2;                                   \
        if (c_ < (g)->hlo[a]) c_ = (g)->hlo[a];                                           \
        (fr) = x_ - (R)c_;                                                                \
        (ci) = c_ - (g)->hlo[a];                                                          \
    } while (0)

#define VR_DEF_TRILINEAR(NAME, T, R)                                                      \
    VR_INLINE R NAME(const vr_grid *g, R u, R v, R w)                                \
    {                                                                                     \
        int c0, c1, c2;                                                                   \
        R f0, f1, f2;                                                                     \
        VR_CELL(R, g, 0, u, c0, f0);                                                      \
        VR_CELL(R, g, 1, v, c1, f1);                                                      \
        VR_CELL(R, g, 2, w, c2, f2);                                                      \
        const long *o = g->off;                                                           \
        const T *p = (const T *)g->data + (c0 + (long)c1 * g->sy + (long)c2 * g->sz);     \
        R c00 = (R)p[0] + ((R)p[o[0]] - (R)p[0]) * f0;                                    \
        R c10 = (R)p[o[1]] + ((R)p[o[1] + o[0]] - (R)p[o[1]]) * f0;                       \
        R c01 = (R)p[o[2]] + ((R)p[o[2] + o[0]] - (R)p[o[2]]) * f0;                       \
        R c11 = (R)p[o[2] + o[1]] + ((R)p[o[2] + o[1] + o[0]] - (R)p[o[2] + o[1]]) * f0;  \
        R e0 = c00 + (c10 - c00) * f1;                                                    \
        R e1 = c01 + (c11 - c01) * f1;                                                    \
        return e0 + (e1 - e0) * f2;                                                       \
    }

/* The same arithmetic for points where no clamp acts (0 < u < dim-1 and the cell inside
 * the held box, below its top layer): bit-identical there, fewer operations. */
#define VR_DEF_TRILINEAR_IN(NAME, T)                                                      \
    VR_INLINE float NAME(const vr_grid *g, float u, float v, float w)                    \
    {                                                                                     \
        int i0 = (int)u, i1 = (int)v, i2 = (int)w;                                        \
        float f0 = u - (float)i0, f1 = v - (float)i1, f2 = w - (float)i2;                 \
        const long *o = g->off;                                                           \
        const T *p = (const T *)g->data + ((i0 - g->hlo[0]) + (long)(i1 - g->hlo[1]) * g->sy + \
                                          (long)(i2 - g->hlo[2]) * g->sz);                \
        float c00 = (float)p[0] + ((float)p[o[0]] - (float)p[0]) * f0;                    \
        float c10 = (float)p[o[1]] + ((float)p[o[1] + o[0]] - (float)p[o[1]]) * f0;       \
        float c01 = (float)p[o[2]] + ((float)p[o[2] + o[0]] - (float)p[o[2]]) * f0;       \
        float c11 = (float)p[o[2] + o[1]] +                                               \
                    ((float)p[o[2] + o[1] + o[0]] - (float)p[o[2] + o[1]]) * f0;          \
        float e0 = c00 + (c10 - c00) * f1;                                                \
        float e1 = c01 + (c11 - c01) * f1;                                                \
        return e0 + (e1 - e0) * f2;                                                       \
    }

VR_DEF_TRILINEAR_IN(vr_tri_u8_in, uint8_t)
VR_DEF_TRILINEAR_IN(vr_tri_u16_in, uint16_t)
VR_DEF_TRILINEAR_IN(vr_tri_f32_in, float)

VR_DEF_TRILINEAR(vr_tri_u8_f, uint8_t, float)
VR_DEF_TRILINEAR(vr_tri_u16_f, uint16_t, float)
VR_DEF_TRILINEAR(vr_tri_f32_f, float, float)
VR_DEF_TRILINEAR(vr_tri_u8_d, uint8_t, double)
VR_DEF_TRILINEAR(vr_tri_u16_d, uint16_t, double)
VR_DEF_TRILINEAR(vr_tri_f32_d, float, double)

/* World-space gradient by central differences half a voxel apart, six lookups. */
#define VR_DEF_GRADIENT6(NAME, TRI)                                                       \
    VR_INLINE void NAME(const vr_grid *g, const float u[3], float out[3])            \
    {                                                                                     \
        out[0] = (TRI(g, u[0] + 0.5f, u[1], u[2]) - TRI(g, u[0] - 0.5f, u[1], u[2])) *    \
                 g->invf[0];                                                              \
        out[1] = (TRI(g, u[0], u[1] + 0.5f, u[2]) - TRI(g, u[0], u[1] - 0.5f, u[2])) *    \
                 g->invf[1];                                                              \
        out[2] = (TRI(g, u[0], u[1], u[2] + 0.5f) - TRI(g, u[0], u[1], u[2] - 0.5f)) *    \
                 g->invf[2];                                                              \
    }

VR_DEF_GRADIENT6(vr_grad6_u8, vr_tri_u8_f)
VR_DEF_GRADIENT6(vr_grad6_u16, vr_tri_u16_f)
VR_DEF_GRADIENT6(vr_grad6_f32, vr_tri_f32_f)

/* The same central differences from one neighbourhood.  Along axis a the points u -+ 0.5
 * fall in cells c' and c'+1 with the same fraction q, so their difference is
 * (1-q)(s[c'+1]-s[c']) + q(s[c'+2]-s[c'+1]), interpolated bilinearly over the other two
 * axes at the centre's cell: equal to the six trilinear lookups up to rounding, but 36
 * reads and no clamping.  Near the held box's edges (where a lookup would clamp) it falls
 * back to the six lookups. */
#define VR_DEF_GRADIENT(NAME, T, SIX)                                                     \
    VR_INLINE void NAME(const vr_grid *g, const float u[3], float out[3])            \
    {                                                                                     \
        int c[3], cm[3];                                                                  \
        float f[3], q[3];                                                                 \
        for (int a = 0; a < 3; a++) {                                                     \
            float x = u[a];                                                               \
            if (!(x >= 0.5f) || x > g->maxu[a] - 0.5f) {                                   \
                SIX(g, u, out);                                                           \
                return;                                                                   \
            }                                                                             \
            int ci = (int)x;                                                              \
            if (ci > g->hhi[a] - 2) ci = g->hhi[a] - 2;                                   \
            int cl = (int)(x - 0.5f);                                                     \
            if (ci < g->hlo[a] || cl < g->hlo[a] || cl + 2 > g->hhi[a] - 1) {             \
                SIX(g, u, out);                                                           \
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

VR_DEF_GRADIENT(vr_grad_u8, uint8_t, vr_grad6_u8)
VR_DEF_GRADIENT(vr_grad_u16, uint16_t, vr_grad6_u16)
VR_DEF_GRADIENT(vr_grad_f32, float, vr_grad6_f32)

#endif
