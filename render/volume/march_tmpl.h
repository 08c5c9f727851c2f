/* The fast float marching loop, instantiated by march.c once per sample type and option set
 * (no include guard: included once per instance).  The includer defines
 *   VR_NAME                  the function's name
 *   VR_SAMPLE(g, u0, u1, u2) the trilinear value at voxel coordinates (u0, u1, u2)
 *   VR_SAMPLE_IN(g, u0, u1, u2) the same where no clamp acts (runs in interior bricks)
 *   VR_GRAD(g, u, out)       the world-space gradient at u[3]
 *   VR_SHADE(j)              whether to shade (a constant, or j->shade in the generic loop)
 *   VR_PREINT(j)             whether to use the pre-integrated table (likewise)
 * Every instance does the same float operations in the same order, so all give
 * bit-identical pixels (tested).
 *
 * Pre-integration: sample k stands for the segment from sample k-1 to k, looked up in the
 * 2D table by the values at both ends.  A run that follows skipped samples first evaluates
 * the value at k-1; the first sample of an empty run that follows a marched one is marched
 * too (its segment starts outside the empty brick); the others add exactly 0 (bricks.c
 * widens the empty test by a cell of the 2D table). */
static void VR_NAME(const vr_job *j, const vr_ray *r, float out[4], vr_stats *st)
{
    vr_seg s;
    out[0] = out[1] = out[2] = out[3] = 0.0f;
    if (!vr_seg_begin(j, r, &s)) return;
    st->rays++;
    const vr_grid *g = &j->g;
    const float *tab = j->tab, *ptab = j->ptab;
    const float tlo = j->tf->lo, scale = j->tab_scale, top = (float)(VR_TAB_N - 1);
    const float pscale = j->ptab_scale, ptop = (float)(VR_PI_N - 1);
    const float ert = j->ert;
    float C0 = 0, C1 = 0, C2 = 0, A = 0;
    long k = s.k0, looked = 0;
    int marched = 0;               /* sample k-1 was evaluated: pi, pf hold its table place */
    int pi = 0;
    float pf = 0;
    while (k <= s.k1) {
        long kb, kend;
        int flags = vr_seg_next(j, &s, k, &kb);
        kend = kb;
        if (flags == VR_BRICK_EMPTY) {
            if (!VR_PREINT(j) || !marched) {
                st->skipped += kb - k + 1;     /* an empty brick: these samples add exactly 0 */
                k = kb + 1;
                continue;
            }
            kend = k;                          /* march one, skip the rest next time round */
            flags = 0;
        }
        if (VR_PREINT(j) && !marched) {
            float kf = (float)(k - 1);
            float x = (VR_SAMPLE(g, s.uo[0] + kf * s.ud[0], s.uo[1] + kf * s.ud[1],
                                 s.uo[2] + kf * s.ud[2]) - tlo) * pscale;
            if (!(x > 0)) x = 0;
            if (x > ptop) x = ptop;
            pi = (int)x;
            if (pi > VR_PI_N - 2) pi = VR_PI_N - 2;
            pf = x - (float)pi;
        }
        looked += kend - k + 1;
        if (flags == VR_BRICK_INTERIOR) {
#define VR_SAMPLE_RUN VR_SAMPLE_IN
#include "render/volume/march_run.h"
#undef VR_SAMPLE_RUN
        } else {
#define VR_SAMPLE_RUN VR_SAMPLE
#include "render/volume/march_run.h"
#undef VR_SAMPLE_RUN
        }
        marched = 1;
        if (kend < kb) {                       /* the rest of an empty run */
            st->skipped += kb - k + 1;
            k = kb + 1;
            marched = 0;
        }
    }
done:
    st->samples += looked;
    out[0] = C0;
    out[1] = C1;
    out[2] = C2;
    out[3] = A;
}
