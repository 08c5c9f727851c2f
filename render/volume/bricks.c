/* The min/max brick grid for empty-space skipping (presence acceleration).
 *
 * Brick (bx,by,bz) covers cells [hlo + b*B, hlo + (b+1)*B) of the held box on each axis (a
 * cell spans samples c..c+1).  Its min and max are taken over samples
 * hlo + b*B - 1 .. hlo + (b+1)*B + 1 (clipped): the brick's own samples plus an apron of one,
 * so they bound every trilinear value in the brick's cells AND in the cells next to it.  The
 * apron is what makes skipping exact: the marcher decides from the double-precision ray
 * that a run of samples lies in the brick, but each sample's cell comes from its float
 * position, which rounding can put one cell outside; that cell is still covered.  Per
 * transfer function a brick is empty when the function's largest opacity over the range
 * (tf_max_opacity, slightly widened against rounding) is zero; then every sample there
 * contributes exactly nothing and the marcher may step over it.  A brick holding a NaN gets
 * the range (-inf, inf), so it is never skipped (a NaN sample looks up the table's first
 * entry). */
#include "render/volume/vr_internal.h"
#include "core/mem.h"

#include <float.h>
#include <math.h>
#include <string.h>

#define DEF_MINMAX(NAME, T)                                                              \
    static void NAME(const volume *v, const int s0[3], const int s1[3], float *mn,       \
                     float *mx)                                                          \
    {                                                                                    \
        long nx = v->hi[0] - v->lo[0], ny = v->hi[1] - v->lo[1];                         \
        const T *d = (const T *)v->data;                                                 \
        T lo = d[((long)(s0[2] - v->lo[2]) * ny + (s0[1] - v->lo[1])) * nx +             \
                 (s0[0] - v->lo[0])], hi = lo;                                           \
        int bad = 0;                                                                     \
        for (int k = s0[2]; k <= s1[2]; k++)                                             \
            for (int j = s0[1]; j <= s1[1]; j++) {                                       \
                const T *row = d + ((long)(k - v->lo[2]) * ny + (j - v->lo[1])) * nx;    \
                for (int i = s0[0]; i <= s1[0]; i++) {                                   \
                    T x = row[i - v->lo[0]];                                             \
                    bad |= x != x;                                                       \
                    if (x < lo) lo = x;                                                  \
                    if (x > hi) hi = x;                                                  \
                }                                                                        \
            }                                                                            \
        *mn = bad ? -INFINITY : (float)lo;                                               \
        *mx = bad ? INFINITY : (float)hi;                                                \
    }

DEF_MINMAX(minmax_u8, uint8_t)
DEF_MINMAX(minmax_u16, uint16_t)
DEF_MINMAX(minmax_f32, float)

int vr_bricks_create(const volume *v, int brick, vr_bricks **out, mural_error *e)
{
    *out = NULL;
    if (brick == 0) brick = VR_BRICK_DEFAULT;
    int shift = brick == 4 ? 2 : brick == 8 ? 3 : brick == 16 ? 4 : brick == 32 ? 5 : -1;
    if (shift < 0) return err_set(e, MURAL_EINVAL, "bricks: side %d is not 4, 8, 16 or 32", brick);
    if (!v || !v->data || !volume_type_size(v->type))
        return err_set(e, MURAL_EINVAL, "bricks: no volume data");
    vr_bricks *b = mem_calloc(1, sizeof *b);
    if (!b) return err_set(e, MURAL_ENOMEM, "bricks: out of memory");
    b->b = brick;
    b->shift = shift;
    b->data = v->data;
    size_t n = 1;
    for (int a = 0; a < 3; a++) {
        if (v->lo[a] < 0 || v->hi[a] <= v->lo[a] || v->hi[a] > v->dim[a]) {
            mem_free(b);
            return err_set(e, MURAL_EINVAL, "bricks: bad held box on axis %d", a);
        }
        b->hlo[a] = v->lo[a];
        b->hhi[a] = v->hi[a];
        int cells = v->hi[a] - v->lo[a] - 1;
        if (cells < 1) cells = 1;
        b->nb[a] = (cells + brick - 1) / brick;
        n *= (size_t)b->nb[a];
    }
    b->mn = mem_alloc_array(n, sizeof *b->mn);
    b->mx = mem_alloc_array(n, sizeof *b->mx);
    if (!b->mn || !b->mx) {
        vr_bricks_destroy(b);
        return err_set(e, MURAL_ENOMEM, "bricks: out of memory for %zu bricks", n);
    }
    size_t ix = 0;
    for (int bz = 0; bz < b->nb[2]; bz++)
        for (int by = 0; by < b->nb[1]; by++)
            for (int bx = 0; bx < b->nb[0]; bx++, ix++) {
                int bi[3] = { bx, by, bz }, s0[3], s1[3];
                for (int a = 0; a < 3; a++) {
                    s0[a] = v->lo[a] + bi[a] * brick - 1;
                    s1[a] = s0[a] + brick + 2;
                    if (s0[a] < v->lo[a]) s0[a] = v->lo[a];
                    if (s1[a] > v->hi[a] - 1) s1[a] = v->hi[a] - 1;
                    if (s0[a] > s1[a]) s0[a] = s1[a];
                }
                if (v->type == VOL_U8) minmax_u8(v, s0, s1, &b->mn[ix], &b->mx[ix]);
                else if (v->type == VOL_U16) minmax_u16(v, s0, s1, &b->mn[ix], &b->mx[ix]);
                else minmax_f32(v, s0, s1, &b->mn[ix], &b->mx[ix]);
            }
    *out = b;
    return 0;
}

void vr_bricks_destroy(vr_bricks *b)
{
    if (!b) return;
    mem_free(b->mn);
    mem_free(b->mx);
    mem_free(b);
}

int vr_bricks_empty(const vr_bricks *b, const tf1d *tf, float slop, unsigned char **out)
{
    size_t n = (size_t)b->nb[0] * (size_t)b->nb[1] * (size_t)b->nb[2];
    unsigned char *f = mem_alloc(n);
    *out = f;
    if (!f) return MURAL_ENOMEM;
    for (size_t i = 0; i < n; i++) {
        float lo = b->mn[i], hi = b->mx[i];
        float s = slop + (fabsf(lo) > fabsf(hi) ? fabsf(lo) : fabsf(hi)) * 4 * FLT_EPSILON;
        if (!isfinite(s)) s = 0;
        lo -= s;
        hi += s;
        /* values outside [tf->lo, tf->hi] look up the end entries: clamp the range into the
         * table (tf_max_opacity clamps too; this keeps the brick test self-contained) */
        if (lo < tf->lo) lo = tf->lo;
        if (lo > tf->hi) lo = tf->hi;
        if (hi < tf->lo) hi = tf->lo;
        if (hi > tf->hi) hi = tf->hi;
        f[i] = tf_max_opacity(tf, lo, hi) == 0.0f ? VR_BRICK_EMPTY : 0;
    }
    /* interior bricks: every cell a sample of the brick's run can fall in (the brick's
     * cells widened by one, see lattice.c) lies inside the held box, away from its top
     * layer, so the sampler's clamps never change anything there */
    size_t ix = 0;
    for (int bz = 0; bz < b->nb[2]; bz++)
        for (int by = 0; by < b->nb[1]; by++)
            for (int bx = 0; bx < b->nb[0]; bx++, ix++) {
                int bi[3] = { bx, by, bz }, in = 1;
                for (int a = 0; a < 3; a++)
                    in &= bi[a] >= 1 && b->hlo[a] + (bi[a] + 1) * b->b + 2 <= b->hhi[a];
                if (in && !f[ix]) f[ix] = VR_BRICK_INTERIOR;
            }
    return 0;
}
