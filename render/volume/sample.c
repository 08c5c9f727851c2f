/* Sampling for the ray caster behind function pointers: trilinear interpolation of uint8,
 * uint16 and float grids in float (the generic fast path) and double (reference), and
 * gradients by central differences.  The arithmetic is in sample_inl.h, shared with the
 * specialised loops of march.c.
 *
 * Voxel coordinates u are (world - origin) / spacing on the FULL grid; they are clamped to
 * [0, dim-1] (the domain), and the cell (floor of u) to the held box so no read leaves the
 * held data.  Inside a box's owned region plus ghost layer the cell clamp never changes a
 * value except by a rounding-sized extrapolation at the box faces. */
#include "render/volume/sample_inl.h"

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

static float tri_u8_f(const vr_grid *g, float u, float v, float w) { return vr_tri_u8_f(g, u, v, w); }
static float tri_u16_f(const vr_grid *g, float u, float v, float w) { return vr_tri_u16_f(g, u, v, w); }
static float tri_f32_f(const vr_grid *g, float u, float v, float w) { return vr_tri_f32_f(g, u, v, w); }
static double tri_u8_d(const vr_grid *g, double u, double v, double w) { return vr_tri_u8_d(g, u, v, w); }
static double tri_u16_d(const vr_grid *g, double u, double v, double w) { return vr_tri_u16_d(g, u, v, w); }
static double tri_f32_d(const vr_grid *g, double u, double v, double w) { return vr_tri_f32_d(g, u, v, w); }

vr_sample_f vr_sampler_f(vol_type t)
{
    return t == VOL_U8 ? tri_u8_f : t == VOL_U16 ? tri_u16_f : t == VOL_F32 ? tri_f32_f : NULL;
}

vr_sample_d vr_sampler_d(vol_type t)
{
    return t == VOL_U8 ? tri_u8_d : t == VOL_U16 ? tri_u16_d : t == VOL_F32 ? tri_f32_d : NULL;
}

/* Nearest neighbour: round each coordinate (clamped to [0, dim-1]) half up, clamp the index
 * to the held box.  A box's owned region [face(lo), face(hi)) rounds to [lo, hi-1]. */
#define VR_DEF_NEAREST(NAME, T, R)                                                        \
    static R NAME(const vr_grid *g, R u, R v, R w)                                        \
    {                                                                                     \
        const R x[3] = { u, v, w };                                                       \
        long off = 0;                                                                     \
        for (int a = 0; a < 3; a++) {                                                     \
            R t = x[a], top = (R)(g->dim[a] - 1);                                         \
            if (!(t > 0)) t = 0;                                                          \
            if (t > top) t = top;                                                         \
            int c = (int)(t + (R)0.5);                                                    \
            if (c > g->hhi[a] - 1) c = g->hhi[a] - 1;                                     \
            if (c < g->hlo[a]) c = g->hlo[a];                                             \
            off += (long)(c - g->hlo[a]) * g->stride[a];                                  \
        }                                                                                 \
        return (R)((const T *)g->data)[off];                                              \
    }

VR_DEF_NEAREST(near_u8_f, uint8_t, float)
VR_DEF_NEAREST(near_u16_f, uint16_t, float)
VR_DEF_NEAREST(near_f32_f, float, float)
VR_DEF_NEAREST(near_u8_d, uint8_t, double)
VR_DEF_NEAREST(near_u16_d, uint16_t, double)
VR_DEF_NEAREST(near_f32_d, float, double)

vr_sample_f vr_nearest_f(vol_type t)
{
    return t == VOL_U8 ? near_u8_f : t == VOL_U16 ? near_u16_f : t == VOL_F32 ? near_f32_f : NULL;
}

vr_sample_d vr_nearest_d(vol_type t)
{
    return t == VOL_U8 ? near_u8_d : t == VOL_U16 ? near_u16_d : t == VOL_F32 ? near_f32_d : NULL;
}

static void grad_u8_f(const vr_grid *g, const float u[3], float out[3]) { vr_grad_u8(g, u, out); }
static void grad_u16_f(const vr_grid *g, const float u[3], float out[3]) { vr_grad_u16(g, u, out); }
static void grad_f32_f(const vr_grid *g, const float u[3], float out[3]) { vr_grad_f32(g, u, out); }

vr_gradient_fn vr_gradient_f(vol_type t)
{
    return t == VOL_U8 ? grad_u8_f : t == VOL_U16 ? grad_u16_f : t == VOL_F32 ? grad_f32_f : NULL;
}

void vr_gradient_d(const vr_grid *g, vr_sample_d s, const double u[3], double out[3])
{
    out[0] = (s(g, u[0] + 0.5, u[1], u[2]) - s(g, u[0] - 0.5, u[1], u[2])) * g->inv[0];
    out[1] = (s(g, u[0], u[1] + 0.5, u[2]) - s(g, u[0], u[1] - 0.5, u[2])) * g->inv[1];
    out[2] = (s(g, u[0], u[1], u[2] + 0.5) - s(g, u[0], u[1], u[2] - 0.5)) * g->inv[2];
}
