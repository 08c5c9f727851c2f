/* Rays, ray-cell segments, their depth sort, and one pixel's integration
 * (render/tet/tr_int.h).  Rays use the volume caster's camera (render/volume/rays.c): the
 * same basis and image plane, so meshes, volumes and tetrahedra line up. */
#include "render/tet/tr_int.h"

#include <math.h>

int tr_ray_at(const tr_job *j, double wx, double wy, tr_ray *r)
{
    vr_ray vr;
    vr_cam_ray_at(&j->cam, wx, wy, &vr);
    for (int a = 0; a < 3; a++) {
        r->o[a] = vr.o[a];
        r->d[a] = vr.d[a];
    }
    r->t0 = vr.tnear;
    r->t1 = vr.tfar;
    const tr_options *o = j->opt;
    if (o->has_clip) {
        for (int a = 0; a < 3; a++) {
            if (r->d[a] == 0.0) {
                if (!(r->o[a] >= o->clip_lo[a] && r->o[a] < o->clip_hi[a])) return 0;
                continue;
            }
            double ta = (o->clip_lo[a] - r->o[a]) / r->d[a];
            double tb = (o->clip_hi[a] - r->o[a]) / r->d[a];
            if (ta > tb) { double t = ta; ta = tb; tb = t; }
            if (ta > r->t0) r->t0 = ta;
            if (tb < r->t1) r->t1 = tb;
        }
    }
    return r->t0 < r->t1;
}

int tr_cell_seg(const tr_mesh *pm, uint32_t ci, const tr_ray *r, tr_seg *s)
{
    const tr_cell *c = &pm->cell[ci];
    if (c->flat) return 0;
    double a = r->t0, b = r->t1;
    for (int f = 0; f < 4; f++) {
        const double *n = c->n[f];
        double dn = n[0] * r->d[0] + n[1] * r->d[1] + n[2] * r->d[2];
        double dist = c->h[f] - (n[0] * r->o[0] + n[1] * r->o[1] + n[2] * r->o[2]);
        if (dn > 0) {
            double t = dist / dn;
            if (t < b) b = t;
        } else if (dn < 0) {
            double t = dist / dn;
            if (t > a) a = t;
        } else if (dist < 0) {
            return 0;
        }
    }
    if (!(a < b)) return 0;
    s->t0 = a;
    s->t1 = b;
    s->cell = ci;
    double v[2];
    for (int k = 0; k < 2; k++) {
        double t = k ? b : a, q = c->s0;
        for (int x = 0; x < 3; x++) q += c->g[x] * (r->o[x] + t * r->d[x] - c->p0[x]);
        v[k] = q < c->vmin ? c->vmin : q > c->vmax ? c->vmax : q;
    }
    s->s0 = v[0];
    s->s1 = v[1];
    return 1;
}

void tr_seg_sort(tr_seg *s, int n)
{
    for (int i = 1; i < n; i++) {
        tr_seg x = s[i];
        int k = i - 1;
        while (k >= 0 && (s[k].t0 > x.t0 || (s[k].t0 == x.t0 && s[k].cell > x.cell))) {
            s[k + 1] = s[k];
            k--;
        }
        s[k + 1] = x;
    }
}

void tr_put(const tr_job *j, image *out, int px, int py, const tr_seg *s, int n, tr_stats *st)
{
    float *p = out->rgbaf + 4 * ((size_t)(py - out->y) * (size_t)out->width + (size_t)(px - out->x));
    if (n <= 0) return;
    st->rays++;
    st->segments += n;
    j->integ(&j->ic, s, n, p);
}
