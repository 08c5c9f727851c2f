/* The fast float marching loop, instantiated by march.c once per sample type and option set
 * (no include guard: included once per instance).  The includer defines
 *   VR_NAME                  the function's name
 *   VR_SAMPLE(g, u0, u1, u2) the trilinear value at voxel coordinates (u0, u1, u2)
 *   VR_SAMPLE_IN(g, u0, u1, u2) the same where no clamp acts (runs in interior bricks)
 *   VR_GRAD(g, u, out)       the world-space gradient at u[3]
 *   VR_SHADE(j)              whether to shade (a constant, or j->shade in the generic loop)
 * Every instance does the same float operations in the same order, so all give
 * bit-identical pixels (tested). */
static void VR_NAME(const vr_job *j, const vr_ray *r, float out[4], vr_stats *st)
{
    vr_seg s;
    out[0] = out[1] = out[2] = out[3] = 0.0f;
    if (!vr_seg_begin(j, r, &s)) return;
    st->rays++;
    const vr_grid *g = &j->g;
    const float *tab = j->tab;
    const float tlo = j->tf->lo, scale = j->tab_scale, top = (float)(VR_TAB_N - 1);
    const float ert = j->ert;
    float C0 = 0, C1 = 0, C2 = 0, A = 0;
    long k = s.k0, looked = 0;
    while (k <= s.k1) {
        long kb;
        int flags = vr_seg_next(j, &s, k, &kb);
        if (flags == VR_BRICK_EMPTY) {
            st->skipped += kb - k + 1;     /* an empty brick: these samples add exactly 0 */
            k = kb + 1;
            continue;
        }
        looked += kb - k + 1;
        if (flags == VR_BRICK_INTERIOR) {
#define VR_SAMPLE_RUN VR_SAMPLE_IN
#include "render/volume/march_run.h"
#undef VR_SAMPLE_RUN
        } else {
#define VR_SAMPLE_RUN VR_SAMPLE
#include "render/volume/march_run.h"
#undef VR_SAMPLE_RUN
        }
    }
done:
    st->samples += looked;
    out[0] = C0;
    out[1] = C1;
    out[2] = C2;
    out[3] = A;
}
