/* The pre-integrated transfer function: for a segment of one step whose value runs linearly
 * from sf (front) to sb (back), its premultiplied colour and opacity, tabulated over
 * VR_PI_N x VR_PI_N values on [tf->lo, tf->hi] (the loop interpolates bilinearly).
 *
 * With the extinction tau(v) = -ln(1 - a(v)) per ref_step (a the function's opacity) and
 * the integral functions T(v) = int tau, K(v) = int c tau from tf->lo (c the straight
 * colour), a segment of length dt has
 *     opacity  A = 1 - exp(-(dt / ref_step) (T(sb) - T(sf)) / (sb - sf))      exact,
 *     colour   C = A (K(sb) - K(sf)) / (T(sb) - T(sf))                         the
 * opacity-weighted mean colour over the segment (exact when the colour is constant along it;
 * it ignores which end is nearer the eye inside one segment).  For sf = sb both reduce to
 * the plain sample, 1 - (1 - a)^(dt / ref_step) and c.  T and K are summed in double by the
 * trapezoid rule over 16 sub-intervals per table cell of the function's own piecewise-linear
 * lookup; where the opacity is 0 over [sf, sb] every term added is 0, so T(sb) = T(sf)
 * exactly and the entry is exactly 0 (what empty-space skipping relies on). */
#include "render/volume/vr_internal.h"
#include "core/mem.h"

#include <math.h>

#define SUB 16

static void tau_c(const tf1d *tf, double v, double out[4])
{
    float rgba[4];
    tf_lookup(tf, (float)v, rgba);
    double a = rgba[3] < 1.0f - 1e-7f ? rgba[3] : 1.0 - 1e-7;
    double tau = a > 0 ? -log1p(-a) : 0.0;
    for (int c = 0; c < 3; c++) out[c] = rgba[c] * tau;
    out[3] = tau;
}

float *vr_preint_table(const tf1d *tf, double dt)
{
    int n = VR_PI_N, m = (VR_PI_N - 1) * SUB;
    double *I = mem_alloc_array((size_t)n, 4 * sizeof *I);   /* K r, g, b and T at entries */
    float *tab = mem_alloc_array((size_t)n * n, 4 * sizeof *tab);
    if (!I || !tab) {
        mem_free(I);
        mem_free(tab);
        return NULL;
    }
    double h = ((double)tf->hi - tf->lo) / m, acc[4] = { 0, 0, 0, 0 }, prev[4];
    tau_c(tf, tf->lo, prev);
    for (int c = 0; c < 4; c++) I[c] = 0;
    for (int i = 1; i <= m; i++) {
        double cur[4];
        tau_c(tf, tf->lo + h * i, cur);
        for (int c = 0; c < 4; c++) {
            acc[c] += 0.5 * h * (prev[c] + cur[c]);
            prev[c] = cur[c];
        }
        if (i % SUB == 0)
            for (int c = 0; c < 4; c++) I[4 * (i / SUB) + c] = acc[c];
    }
    double ex = dt / tf->ref_step, dv = ((double)tf->hi - tf->lo) / (n - 1);
    for (int f = 0; f < n; f++)
        for (int b = 0; b < n; b++) {
            float *e = tab + 4 * ((size_t)f * n + b);
            double A, col[3];
            if (f == b) {
                double p[4];
                tau_c(tf, tf->lo + dv * f, p);
                A = -expm1(-p[3] * ex);
                for (int c = 0; c < 3; c++) col[c] = p[3] > 0 ? p[c] / p[3] : 0.0;
            } else {
                double dT = I[4 * b + 3] - I[4 * f + 3];
                A = dT == 0 ? 0.0 : -expm1(-ex * dT / ((b - f) * dv));
                for (int c = 0; c < 3; c++) col[c] = dT == 0 ? 0.0 : (I[4 * b + c] - I[4 * f + c]) / dT;
            }
            for (int c = 0; c < 3; c++) e[c] = (float)(A * col[c]);
            e[3] = (float)A;
        }
    mem_free(I);
    return tab;
}
