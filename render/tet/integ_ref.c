/* TR_REFERENCE (render/tet/tet.h): the accuracy yardstick.  Each segment is cut into pieces
 * no longer than ref_h and spanning at most ref_dv in value; each piece takes the exact
 * transfer-function lookup at its midpoint with opacity 1 - (1 - a)^(dl / ref_step), all in
 * double, no early termination.  Converges to the emission-absorption integral as the
 * pieces shrink (midpoint rule, second order). */
#include "render/tet/tr_int.h"

#include <math.h>

#define MAX_PIECES (1 << 16)

void tr_integ_ref(const tr_ictx *c, const tr_seg *seg, int n, float out[4])
{
    double C[3] = { 0, 0, 0 }, A = 0;
    for (int i = 0; i < n; i++) {
        const tr_seg *s = &seg[i];
        double len = s->t1 - s->t0, ds = s->s1 - s->s0;
        double np = fmax(ceil(len / c->ref_h), ceil(fabs(ds) / c->ref_dv));
        if (!(np >= 1)) np = 1;
        if (np > MAX_PIECES) np = MAX_PIECES;
        int m = (int)np;
        double dl = len / m, ex = dl / c->tf->ref_step;
        for (int k = 0; k < m; k++) {
            double v = s->s0 + ds * ((k + 0.5) / m);
            float rgba[4];
            tf_lookup(c->tf, (float)v, rgba);
            if (!(rgba[3] > 0)) continue;
            double al = 1.0 - pow(1.0 - (double)rgba[3], ex), w = (1.0 - A) * al;
            for (int a = 0; a < 3; a++) C[a] += w * rgba[a];
            A += w;
        }
    }
    out[0] = (float)C[0];
    out[1] = (float)C[1];
    out[2] = (float)C[2];
    out[3] = (float)A;
}

const tr_integ_fn tr_integ_table[3] = { tr_integ_sample, tr_integ_preint, tr_integ_ref };
