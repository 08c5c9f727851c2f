/* TR_PREINT (render/tet/tet.h): each cell segment, cut into pieces of at most `step` when
 * step > 0, integrated with 1D integral tables of the transfer function.
 *
 * With extinction tau(v) = -ln(1 - a(v)) per ref_step and T(v) = int tau, K(v) = int c tau
 * from tf->lo, a piece of length L whose value runs linearly from s0 to s1 has
 *     opacity A = 1 - exp(-(L / ref_step) (T(s1) - T(s0)) / (s1 - s0))    (exact for the
 *                                                                        tabulated T),
 *     colour  C = A (K(s1) - K(s0)) / (T(s1) - T(s0)),
 * the opacity-weighted mean colour over the piece (it ignores the order inside the piece,
 * which is why pieces can be bounded by `step`).  Pieces whose value span is below one table
 * interval use the transfer function at their midpoint.  T and K are summed in double by
 * the trapezoid rule, TR_PI_M intervals over [lo, hi], 4 sub-steps each; outside [lo, hi]
 * the function is constant, so T and K continue linearly.  A piece of optical depth over
 * TAU_MAX is cut into equal parts of at most that depth, which bounds the colour's error
 * where the function is nearly opaque (a narrow spike) at little cost elsewhere. */
#include "render/tet/tr_int.h"
#include "core/mem.h"

#include <math.h>

#define SUB 4
#define TAU_MAX 0.25     /* optical depth of a piece before it is cut further */
#define MAX_SPLIT 256

static void tau_c(const tf1d *tf, double v, double o[4])
{
    float rgba[4];
    tf_lookup(tf, (float)v, rgba);
    double a = rgba[3] < 1.0f - 1e-7f ? rgba[3] : 1.0 - 1e-7;
    double tau = a > 0 ? -log1p(-a) : 0.0;
    for (int k = 0; k < 3; k++) o[k] = rgba[k] * tau;
    o[3] = tau;
}

double *tr_preint_tables(const tf1d *tf)
{
    double *t = mem_alloc_array(TR_PI_M + 1, 4 * sizeof *t);
    if (!t) return NULL;
    double h = ((double)tf->hi - tf->lo) / (TR_PI_M * SUB), acc[4] = { 0, 0, 0, 0 }, prev[4];
    tau_c(tf, tf->lo, prev);
    for (int k = 0; k < 4; k++) t[k] = 0;
    for (int i = 1; i <= TR_PI_M * SUB; i++) {
        double cur[4];
        tau_c(tf, tf->lo + h * i, cur);
        for (int k = 0; k < 4; k++) {
            acc[k] += 0.5 * h * (prev[k] + cur[k]);
            prev[k] = cur[k];
        }
        if (i % SUB == 0)
            for (int k = 0; k < 4; k++) t[4 * (i / SUB) + k] = acc[k];
    }
    return t;
}

/* T (k = 3) or K (k = 0..2) at value v. */
static double integral(const tr_ictx *c, double v, int k)
{
    const tf1d *tf = c->tf;
    double lo = tf->lo, hi = tf->hi, w = (hi - lo) / TR_PI_M;
    const double *t = c->T;
    if (v <= lo) {
        double s = (t[4 + k] - t[k]) / w;
        return t[k] + s * (v - lo);
    }
    if (v >= hi) {
        double s = (t[4 * TR_PI_M + k] - t[4 * (TR_PI_M - 1) + k]) / w;
        return t[4 * TR_PI_M + k] + s * (v - hi);
    }
    double u = (v - lo) / w;
    int i = (int)u;
    if (i >= TR_PI_M) i = TR_PI_M - 1;
    double f = u - i;
    return t[4 * i + k] * (1 - f) + t[4 * (i + 1) + k] * f;
}

/* One piece from value a to b over length dl: opacity and opacity-weighted mean colour. */
static double piece(const tr_ictx *c, double a, double b, double dl, double col[3])
{
    const tf1d *tf = c->tf;
    double w = ((double)tf->hi - tf->lo) / TR_PI_M;
    if (fabs(b - a) < w) {
        double p[4];
        tau_c(tf, 0.5 * (a + b), p);
        for (int x = 0; x < 3; x++) col[x] = p[3] > 0 ? p[x] / p[3] : 0;
        return p[3] * dl / tf->ref_step;
    }
    double dT = integral(c, b, 3) - integral(c, a, 3);
    for (int x = 0; x < 3; x++) col[x] = dT != 0 ? (integral(c, b, x) - integral(c, a, x)) / dT : 0;
    return (dl / tf->ref_step) * dT / (b - a);
}

void tr_integ_preint(const tr_ictx *c, const tr_seg *seg, int n, float out[4])
{
    double C[3] = { 0, 0, 0 }, A = 0;
    for (int i = 0; i < n && A < c->ert; i++) {
        const tr_seg *s = &seg[i];
        double len = s->t1 - s->t0, ds = s->s1 - s->s0;
        int m = 1;
        if (c->step > 0) {
            double np = ceil(len / c->step);
            m = np < 1 ? 1 : np > 65536 ? 65536 : (int)np;
        }
        double dl = len / m;
        for (int k = 0; k < m && A < c->ert; k++) {
            double a = s->s0 + ds * ((double)k / m), b = s->s0 + ds * ((double)(k + 1) / m);
            double col[3], depth = piece(c, a, b, dl, col);
            if (!(depth > 0)) continue;
            /* an optically thick piece is cut further, so the colour's neglect of the order
             * inside a piece stays small (the opacity is exact either way) */
            int q = depth > TAU_MAX ? (int)fmin(ceil(depth / TAU_MAX), MAX_SPLIT) : 1;
            for (int u = 0; u < q; u++) {
                if (q > 1) depth = piece(c, a + (b - a) * u / q, a + (b - a) * (u + 1) / q, dl / q, col);
                double wt = (1.0 - A) * -expm1(-depth);
                for (int x = 0; x < 3; x++) C[x] += wt * col[x];
                A += wt;
            }
        }
    }
    out[0] = (float)C[0];
    out[1] = (float)C[1];
    out[2] = (float)C[2];
    out[3] = (float)A;
}
