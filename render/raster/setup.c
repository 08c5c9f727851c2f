/* Triangle setup: homogeneous clipping, projection, snapping, culling.
 *
 * Clipping runs in double on clip-space coordinates (Sutherland-Hodgman) against seven planes:
 * near (z >= -w), far (z <= w), w > 0, and a guard band |x| <= gx w, |y| <= gy w that keeps
 * every window coordinate within RASTER_GUARD pixels of the frame, so snapped coordinates fit
 * in 24 bits and edge functions in 64-bit integers never overflow.  Triangles entirely inside
 * skip clipping.  The intersection of an edge with a plane is computed from its two endpoints
 * in a canonical order (lexicographically smaller first), so two triangles sharing an edge get
 * the same new vertex and stay watertight where they cross the near plane.
 *
 * Every number here is computed from the full-frame projection and viewport only; the tile
 * enters only through the candidate-pixel box at the end. */
#include "render/raster/internal.h"
#include "render/raster/raster.h"

#include <math.h>
#include <string.h>

#define NPLANES 7
#define MAXPOLY 16
#define FIX     (1 << RASTER_SUBPIXEL_BITS)

static double plane_dist(const rsetup *su, int k, const double *p)
{
    switch (k) {
    case 0: return p[3] + p[2];
    case 1: return p[3] - p[2];
    case 2: return p[3] - 1e-30;
    case 3: return su->gx * p[3] - p[0];
    case 4: return su->gx * p[3] + p[0];
    case 5: return su->gy * p[3] - p[1];
    default: return su->gy * p[3] + p[1];
    }
}

static int vert_less(const rvert *a, const rvert *b)
{
    for (int i = 0; i < 4; i++)
        if (a->p[i] != b->p[i]) return a->p[i] < b->p[i];
    return 0;
}

/* Point where edge (a,b) crosses the plane, da and db its signed distances (opposite signs). */
static rvert intersect(const rvert *a, const rvert *b, double da, double db)
{
    if (vert_less(b, a)) {
        const rvert *tv = a; a = b; b = tv;
        double td = da; da = db; db = td;
    }
    double t = da / (da - db);
    rvert r;
    for (int i = 0; i < 4; i++) r.p[i] = a->p[i] + t * (b->p[i] - a->p[i]);
    for (int i = 0; i < 3; i++) r.c[i] = (float)(a->c[i] + t * (b->c[i] - a->c[i]));
    return r;
}

static int clip_poly(const rsetup *su, rvert *poly, int n, unsigned planes)
{
    rvert tmp[MAXPOLY];
    double d[MAXPOLY];
    for (int k = 0; k < NPLANES && n > 0; k++) {
        if (!(planes & (1u << k))) continue;
        for (int i = 0; i < n; i++) d[i] = plane_dist(su, k, poly[i].p);
        int m = 0;
        for (int i = 0; i < n; i++) {
            int j = (i + 1) % n;
            if (m + 2 > MAXPOLY) return 0;     /* cannot happen for a convex polygon */
            if (d[i] >= 0) tmp[m++] = poly[i];
            if ((d[i] >= 0) != (d[j] >= 0)) tmp[m++] = intersect(&poly[i], &poly[j], d[i], d[j]);
        }
        memcpy(poly, tmp, (size_t)m * sizeof *poly);
        n = m;
    }
    return n;
}

static int32_t snap(float w, double lo, double hi)
{
    double v = (double)w * FIX;
    if (!(v >= lo)) v = lo;           /* also catches NaN */
    if (v > hi) v = hi;
    return (int32_t)lrint(v);
}

static void project(const rsetup *su, const rvert *v, pvert *o)
{
    double iw = 1.0 / v->p[3];
    vec3 ndc = v3((float)(v->p[0] * iw), (float)(v->p[1] * iw), (float)(v->p[2] * iw));
    vec3 win = viewport_apply(&su->vp, ndc);
    double gb = (double)(RASTER_GUARD + 2) * FIX;
    o->x = snap(win.x, -gb, (double)su->vp.width * FIX + gb);
    o->y = snap(win.y, -gb, (double)su->vp.height * FIX + gb);
    o->z = win.z > 0.0f ? (win.z < 1.0f ? win.z : 1.0f) : 0.0f;
    o->iw = (float)iw;
    memcpy(o->c, v->c, sizeof o->c);
}

/* floor(a / FIX) for any sign */
static int32_t fdiv(int64_t a)
{
    int64_t q = a / FIX;
    if (a % FIX != 0 && a < 0) q--;
    return (int32_t)q;
}

static int emit_tri(const rsetup *su, const pvert *a, const pvert *b, const pvert *c,
                    const float *flatc, rtri_emit emit, void *ctx)
{
    int64_t area = (int64_t)(b->x - a->x) * (c->y - a->y) - (int64_t)(b->y - a->y) * (c->x - a->x);
    if (area == 0) return 0;
    /* window y points down, so a counter-clockwise (front) triangle has area < 0 here */
    if (su->cull_back && area > 0) return 0;
    if (area < 0) { const pvert *t = b; b = c; c = t; area = -area; }
    int32_t minx = a->x, maxx = a->x, miny = a->y, maxy = a->y;
    const pvert *v[3] = { a, b, c };
    for (int i = 1; i < 3; i++) {
        if (v[i]->x < minx) minx = v[i]->x;
        if (v[i]->x > maxx) maxx = v[i]->x;
        if (v[i]->y < miny) miny = v[i]->y;
        if (v[i]->y > maxy) maxy = v[i]->y;
    }
    /* pixel px is a candidate when its centre px*FIX + FIX/2 lies in [min, max] */
    int bx0 = -fdiv(-(int64_t)minx + FIX / 2), bx1 = fdiv((int64_t)maxx - FIX / 2);
    int by0 = -fdiv(-(int64_t)miny + FIX / 2), by1 = fdiv((int64_t)maxy - FIX / 2);
    if (bx0 < su->tile.x) bx0 = su->tile.x;
    if (by0 < su->tile.y) by0 = su->tile.y;
    if (bx1 > su->tile.x + su->tile.w - 1) bx1 = su->tile.x + su->tile.w - 1;
    if (by1 > su->tile.y + su->tile.h - 1) by1 = su->tile.y + su->tile.h - 1;
    if (bx0 > bx1 || by0 > by1) return 0;
    rtri t;
    for (int i = 0; i < 3; i++) {
        t.x[i] = v[i]->x;
        t.y[i] = v[i]->y;
        t.z[i] = v[i]->z;
        t.iw[i] = v[i]->iw;
        memcpy(t.c[i], flatc ? flatc : v[i]->c, sizeof t.c[i]);
    }
    t.flat = su->flat;
    t.bx0 = bx0; t.by0 = by0; t.bx1 = bx1; t.by1 = by1;
    t.area = area;
    return emit(ctx, &t);
}

static unsigned outcode(const rsetup *su, const double *p)
{
    unsigned oc = 0;
    for (int k = 0; k < 4; k++)
        if (!isfinite(p[k])) return RASTER_OUT_NONFINITE;
    for (int k = 0; k < NPLANES; k++)
        if (!(plane_dist(su, k, p) >= 0)) oc |= 1u << k;
    return oc;
}

unsigned raster_setup_vert(const rsetup *su, const rvert *v, pvert *out)
{
    unsigned oc = outcode(su, v->p);
    if (!oc) project(su, v, out);
    return oc;
}

int raster_setup_tri(const rsetup *su, const unsigned oc[3], const pvert *const pv[3],
                     const rvert *v, const float *flatc, rtri_emit emit, void *ctx)
{
    unsigned any = oc[0] | oc[1] | oc[2];
    if (!any) return emit_tri(su, pv[0], pv[1], pv[2], flatc, emit, ctx);
    if ((oc[0] & oc[1] & oc[2]) || (any & RASTER_OUT_NONFINITE)) return 0;
    rvert poly[MAXPOLY];
    memcpy(poly, v, 3 * sizeof *poly);
    int n = clip_poly(su, poly, 3, any);
    if (n < 3) return 0;
    pvert q[MAXPOLY];
    for (int i = 0; i < n; i++) project(su, &poly[i], &q[i]);
    for (int i = 1; i + 1 < n; i++) {
        int rc = emit_tri(su, &q[0], &q[i], &q[i + 1], flatc, emit, ctx);
        if (rc) return rc;
    }
    return 0;
}
