/* One ray's walk through the sample lattice and the brick grid (the fast float loops).
 *
 * The lattice rule (render/volume/volume.h): sample k is at t_k = k * step from the ray
 * origin, its world position p_k = o + t_k d evaluated by the one float expression in
 * taken(); it is taken iff znear <= t_k < zfar and p_k lies in the box's half-open region.
 * Each coordinate of p_k is monotone in k, so the taken k form one interval: a conservative
 * range from the double slab test is trimmed at both ends with the exact predicate.
 *
 * Empty-space skipping walks the bricks the ray crosses with a 3D DDA (Amanatides and Woo)
 * in double voxel coordinates: per axis the ray parameter of the next brick face and the
 * spacing of faces.  A run of lattice samples is given to the brick whose [entry, exit)
 * parameter interval holds their t.  A sample's float voxel position differs from the
 * double one by rounding, which can carry it one cell past the brick; the brick's min/max
 * apron (bricks.c) covers that cell, so a sample in an empty brick's run looks up opacity
 * exactly 0.  A ray whose float positions could be off by a quarter cell or more (absurdly
 * long rays) walks without skipping. */
#include "render/volume/vr_internal.h"

#include <math.h>

typedef struct fray { float o[3], d[3], tn, tf; } fray;

static int taken(const vr_job *j, const fray *r, long k)
{
    float t = (float)k * j->dtf, p[3];
    if (!(t >= r->tn && t < r->tf)) return 0;
    p[0] = r->o[0] + t * r->d[0];
    p[1] = r->o[1] + t * r->d[1];
    p[2] = r->o[2] + t * r->d[2];
    for (int a = 0; a < 3; a++)
        if (!(p[a] >= j->rlof[a] && p[a] < j->rhif[a])) return 0;
    return 1;
}

/* The k-interval of samples ray r takes in the job's region; 0 if none. */
static int lattice_range(const vr_job *j, const vr_ray *r, long *k0, long *k1)
{
    fray fr;
    for (int a = 0; a < 3; a++) {
        fr.o[a] = (float)r->o[a];
        fr.d[a] = (float)r->d[a];
    }
    fr.tn = (float)r->tnear;
    fr.tf = (float)r->tfar;
    double t0, t1;
    if (!vr_ray_box(r, j->rlo, j->rhi, &t0, &t1)) return 0;
    if (t0 < r->tnear) t0 = r->tnear;
    if (t1 > r->tfar) t1 = r->tfar;
    double slack = 2.0 + 1e-5 * (fabs(t1) + fabs(r->o[0]) + fabs(r->o[1]) + fabs(r->o[2])) / j->dt;
    if (t0 > t1 + slack * j->dt) return 0;
    double a = floor(t0 / j->dt - slack), b = ceil(t1 / j->dt + slack);
    if (a < 0) a = 0;
    long lo = (long)a, hi = (long)b;
    while (lo <= hi && !taken(j, &fr, lo)) lo++;
    while (hi >= lo && !taken(j, &fr, hi)) hi--;
    *k0 = lo;
    *k1 = hi;
    return lo <= hi;
}

/* Brick index on axis a of double voxel coordinate x, with the sampler's clamps. */
static int brick_of(const vr_job *j, int a, double x)
{
    const vr_grid *g = &j->g;
    if (!(x > 0)) x = 0;
    if (x > g->maxu[a]) x = g->maxu[a];
    int c = (int)x;
    if (c > g->hhi[a] - 2) c = g->hhi[a] - 2;
    if (c < g->hlo[a]) c = g->hlo[a];
    return (c - j->br->hlo[a]) >> j->br->shift;
}

static void dda_begin(const vr_job *j, const vr_ray *r, vr_seg *s)
{
    const vr_bricks *b = j->br;
    double t = (double)s->k0 * j->dt, err = 0;
    s->bidx = 0;
    for (int a = 2; a >= 0; a--) {
        double uo = (r->o[a] - j->g.org[a]) * j->g.inv[a], ud = r->d[a] * j->g.inv[a];
        /* rounding of uo + k * ud in float, a few ulps of the largest term */
        err += (fabs(uo) + (double)s->k1 * fabs(ud) * j->dt) * 0x1p-21;
        int bi = brick_of(j, a, uo + t * ud);
        s->bi[a] = bi;
        s->bidx = s->bidx * b->nb[a] + bi;
        if (ud > 0) {
            s->bs[a] = 1;
            s->tmax[a] = ((double)(b->hlo[a] + (bi + 1) * b->b) - uo) / ud / j->dt;
            s->tdel[a] = b->b / ud / j->dt;
        } else if (ud < 0) {
            s->bs[a] = -1;
            s->tmax[a] = ((double)(b->hlo[a] + bi * b->b) - uo) / ud / j->dt;
            s->tdel[a] = -b->b / ud / j->dt;
        } else {
            s->bs[a] = 0;
            s->tmax[a] = INFINITY;
            s->tdel[a] = 0;
        }
    }
    s->skip = err < 0.25;
}

int vr_seg_begin(const vr_job *j, const vr_ray *r, vr_seg *s)
{
    if (!lattice_range(j, r, &s->k0, &s->k1)) return 0;
    for (int a = 0; a < 3; a++) {
        s->uo[a] = (float)((r->o[a] - j->g.org[a]) * j->g.inv[a]);
        s->ud[a] = (float)(r->d[a] * j->dt * j->g.inv[a]);
    }
    s->skip = 0;
    if (j->br) dda_begin(j, r, s);
    return 1;
}

int vr_seg_next(const vr_job *j, vr_seg *s, long k, long *kb)
{
    if (!s->skip) {
        *kb = s->k1;
        return 0;
    }
    const vr_bricks *b = j->br;
    for (;;) {
        for (int a = 0; a < 3; a++)
            if (s->bi[a] < 0 || s->bi[a] >= b->nb[a]) {
                /* left the grid (only by rounding, at the region's faces): no more skipping */
                s->skip = 0;
                *kb = s->k1;
                return 0;
            }
        int a = s->tmax[0] <= s->tmax[1] ? (s->tmax[0] <= s->tmax[2] ? 0 : 2)
                                         : (s->tmax[1] <= s->tmax[2] ? 1 : 2);
        double kt = s->tmax[a];             /* samples k < kt lie before the exit face */
        long ke;
        if (!(kt > (double)k)) ke = k - 1;
        else if (kt < (double)s->k1 + 1) {
            ke = (long)kt;                  /* kt > 0: ceil(kt) - 1 */
            if ((double)ke == kt) ke--;
        } else ke = s->k1;
        int empty = j->empty[s->bidx];
        s->bi[a] += s->bs[a];
        s->tmax[a] += s->tdel[a];
        s->bidx += s->bs[a] * (a == 0 ? 1L : a == 1 ? (long)b->nb[0] : (long)b->nb[0] * b->nb[1]);
        if (ke < k) continue;               /* no sample in this brick */
        *kb = ke;
        return empty;
    }
}
