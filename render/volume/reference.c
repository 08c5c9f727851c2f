/* The reference marching loop: the accuracy yardstick for every speed setting.
 *
 * Same lattice rule as the fast loop (render/volume/volume.h) but everything in double: positions,
 * interpolation, the opacity correction 1 - (1 - a)^(dt / ref_step) evaluated per sample
 * from an exact transfer-function lookup (no table), compositing.  No early termination and
 * no empty-space skipping; the caller picks a small step (default an eighth of the smallest
 * spacing). */
#include "render/volume/vr_internal.h"

#include <math.h>

static int taken(const vr_job *j, const vr_ray *r, long k)
{
    double t = (double)k * j->dt;
    if (!(t >= r->tnear && t < r->tfar)) return 0;
    for (int a = 0; a < 3; a++) {
        double p = r->o[a] + t * r->d[a];
        if (!(p >= j->rlo[a] && p < j->rhi[a])) return 0;
    }
    return 1;
}

void vr_march_ref(const vr_job *j, const vr_ray *r, float out[4], vr_stats *st)
{
    out[0] = out[1] = out[2] = out[3] = 0.0f;
    double t0, t1;
    if (!vr_ray_box(r, j->rlo, j->rhi, &t0, &t1)) return;
    if (t0 < r->tnear) t0 = r->tnear;
    if (t1 > r->tfar) t1 = r->tfar;
    double slack = 2.0 + 1e-9 * (fabs(t1) + fabs(r->o[0]) + fabs(r->o[1]) + fabs(r->o[2])) / j->dt;
    if (t0 > t1 + slack * j->dt) return;
    double fa = floor(t0 / j->dt - slack), fb = ceil(t1 / j->dt + slack);
    if (fa < 0) fa = 0;
    long k0 = (long)fa, k1 = (long)fb;
    while (k0 <= k1 && !taken(j, r, k0)) k0++;
    while (k1 >= k0 && !taken(j, r, k1)) k1--;
    if (k0 > k1) return;
    st->rays++;
    double C[3] = { 0, 0, 0 }, A = 0, ex = j->dt / j->tf->ref_step;
    for (long k = k0; k <= k1; k++) {
        double t = (double)k * j->dt, u[3];
        for (int a = 0; a < 3; a++) u[a] = (r->o[a] + t * r->d[a] - j->g.org[a]) * j->g.inv[a];
        double v = j->sd(&j->g, u[0], u[1], u[2]);
        st->samples++;
        float rgba[4];
        tf_lookup(j->tf, (float)v, rgba);
        if (!(rgba[3] > 0)) continue;
        double al = 1.0 - pow(1.0 - (double)rgba[3], ex);
        double c[3] = { rgba[0] * al, rgba[1] * al, rgba[2] * al };
        if (j->shade) {
            double g[3], lf[3];
            vr_gradient_d(&j->g, j->sd, u, g);
            double l = sqrt(g[0] * g[0] + g[1] * g[1] + g[2] * g[2]);
            for (int a = 0; a < 3; a++) g[a] = l > 1e-12 ? g[a] / l : 0.0;
            vr_light(j, g, lf);
            for (int a = 0; a < 3; a++) c[a] *= lf[a];
        }
        double w = 1.0 - A;
        for (int a = 0; a < 3; a++) C[a] += w * c[a];
        A += w * al;
    }
    out[0] = (float)C[0];
    out[1] = (float)C[1];
    out[2] = (float)C[2];
    out[3] = (float)A;
}
