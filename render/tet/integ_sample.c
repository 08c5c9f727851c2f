/* TR_SAMPLE (render/tet/tet.h): samples on the ray lattice t_k = k * step, each taken by the
 * one segment whose half-open range [t0, t1) holds it (so boxes of a sort-last run, and cells
 * sharing a face, never both take a sample), its value interpolated linearly along the
 * segment, its opacity corrected as the volume caster's: 1 - (1 - a)^(step / ref_step). */
#include "render/tet/tr_int.h"

#include <math.h>

void tr_integ_sample(const tr_ictx *c, const tr_seg *seg, int n, float out[4])
{
    double C[3] = { 0, 0, 0 }, A = 0, dt = c->step, ex = dt / c->tf->ref_step;
    for (int i = 0; i < n && A < c->ert; i++) {
        const tr_seg *s = &seg[i];
        double k = ceil(s->t0 / dt);   /* the first lattice point >= t0 (tr_render keeps
                                          t / step below 2^50, so k is exact) */
        if (k * dt < s->t0) k += 1;
        else if ((k - 1) * dt >= s->t0) k -= 1;
        double span = s->t1 - s->t0, ds = s->s1 - s->s0;
        for (; k * dt < s->t1; k += 1) {
            double t = k * dt, v = s->s0 + ds * ((t - s->t0) / span);
            float rgba[4];
            tf_lookup(c->tf, (float)v, rgba);
            if (!(rgba[3] > 0)) continue;
            double al = 1.0 - pow(1.0 - (double)rgba[3], ex), w = (1.0 - A) * al;
            for (int a = 0; a < 3; a++) C[a] += w * rgba[a];
            A += w;
            if (A >= c->ert) break;
        }
    }
    out[0] = (float)C[0];
    out[1] = (float)C[1];
    out[2] = (float)C[2];
    out[3] = (float)A;
}
