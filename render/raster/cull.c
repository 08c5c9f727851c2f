/* Object-space culling of triangle groups: what lets a render call cost in proportion to the
 * geometry of its tile rather than to the whole scene.
 *
 * At create time every mesh's triangles are sorted along a Morton (Z-order) curve of their
 * centroids in the mesh's box and cut into groups of RASTER_GROUP_TRIS consecutive ones, so
 * a group is compact in space whatever the stored order (an isosurface stores its triangles
 * scan line by scan line: 256 in stored order can span the whole object).  The groups only
 * choose which triangles a call sets up; setup visits them in stored order (never reordered,
 * so the order in which overlapping triangles reach a pixel, and with it every depth tie, is
 * unchanged).  A group keeps the bounding box of the
 * positions its triangles use and the list of vertex blocks (RASTER_VBLOCK vertices) they
 * index.  At render time the box's 8 corners are transformed by the mesh's model-view-
 * projection and the group is skipped when one linear test in clip space proves every vertex
 * of the group strictly outside the same half-space:
 *  - a clip plane (near, far, w > 0, guard band): then every triangle of the group has all
 *    three outcodes sharing that bit, and setup drops exactly such triangles;
 *  - when every vertex has w > 0, one of the four planes through the eye along the tile's
 *    edges pushed out by one pixel (for example x_clip - a w_clip < 0 with a = 2 (tile.x - 1) /
 *    width - 1, i.e. window x < tile.x - 1).  A triangle of the group is then inside that
 *    convex half-space, so are its pieces after homogeneous clipping (they are convex
 *    combinations of its vertices) and all their window coordinates lie more than a pixel
 *    left of the tile; their candidate-pixel box (render/raster/setup.c) is empty in the tile
 *    and setup emits nothing.
 * Exactness against rounding: the projected vertices are computed in float (render/raster/shade.c:
 * clip = mvp * p, four products and three sums); each component then differs from the exact
 * product by at most gamma * sum_j |mvp_ij| |p_j| (gamma = 5e-7 > 4u/(1-4u), u = 2^-24, plus
 * 1e-30 for underflow), bounded over the box by E_i.  A group is skipped only when
 *     max over corners f(corner) + sum_i |f_i| (E_i + 1e-12 mag) < 0,
 * where the corners are transformed in double and mag bounds every clip coordinate of the
 * box: the 1e-12 relative slack covers the double rounding of these tests, of setup's plane
 * distances and of clipping (a few 1e-16 per stage, seven stages).  The remaining float error
 * of projecting and snapping a vertex inside the guard band is below 0.02 pixel, well inside
 * the one-pixel margin.  A box with a non-finite coordinate is never skipped, and a NaN in any
 * test means "keep". */
#include "render/raster/internal.h"
#include "render/raster/raster.h"
#include "core/mem.h"

#include <math.h>
#include <string.h>

void raster_cull_fini(rcull *c)
{
    if (!c) return;
    mem_free(c->g);
    mem_free(c->blk);
    mem_free(c->tri);
    memset(c, 0, sizeof *c);
}

/* Spreads the low 10 bits of v to every third bit. */
static uint32_t spread3(uint32_t v)
{
    v &= 0x3ffu;
    v = (v | v << 16) & 0x030000ffu;
    v = (v | v << 8) & 0x0300f00fu;
    v = (v | v << 4) & 0x030c30c3u;
    v = (v | v << 2) & 0x09249249u;
    return v;
}

/* c->tri: the triangles sorted by the Morton code of their centroids (a triangle with a
 * non-finite vertex gets the last code), ties in stored order: a stable LSD radix sort of
 * (code << 32 | index), three passes of 10 bits.  0 or MURAL_ENOMEM. */
static int morton_order(const mesh *m, rcull *c)
{
    size_t n = m->ntris;
    uint64_t *a = mem_alloc_array(n, sizeof *a), *b = mem_alloc_array(n, sizeof *b);
    c->tri = mem_alloc_array(n, sizeof *c->tri);
    if (!a || !b || !c->tri) { mem_free(a); mem_free(b); return MURAL_ENOMEM; }
    box3 bb = mesh_bounds(m);
    float lo[3] = { bb.lo.x, bb.lo.y, bb.lo.z }, hi[3] = { bb.hi.x, bb.hi.y, bb.hi.z };
    for (size_t t = 0; t < n; t++) {
        uint32_t q[3];
        int ok = 1;
        for (int k = 0; k < 3; k++) {
            float sum = 0;
            for (int v = 0; v < 3; v++) sum += m->pos[3 * (size_t)m->tri[3 * t + (size_t)v] + (size_t)k];
            float span = hi[k] - lo[k];
            float u = span > 0 ? (sum / 3.0f - lo[k]) / span : 0.0f;
            if (!(u >= 0.0f)) u = 0.0f;               /* also NaN */
            if (!isfinite(sum)) ok = 0;
            q[k] = u >= 1.0f ? 1023u : (uint32_t)(u * 1023.0f);
        }
        uint32_t code = ok ? spread3(q[0]) | spread3(q[1]) << 1 | spread3(q[2]) << 2 : 0x3fffffffu;
        a[t] = (uint64_t)code << 32 | (uint64_t)t;
    }
    size_t cnt[1024];
    for (int pass = 0; pass < 3; pass++) {
        int sh = 32 + 10 * pass;
        memset(cnt, 0, sizeof cnt);
        for (size_t i = 0; i < n; i++) cnt[(a[i] >> sh) & 1023u]++;
        size_t sum = 0;
        for (int d = 0; d < 1024; d++) { size_t k = cnt[d]; cnt[d] = sum; sum += k; }
        for (size_t i = 0; i < n; i++) b[cnt[(a[i] >> sh) & 1023u]++] = a[i];
        uint64_t *t = a; a = b; b = t;
    }
    for (size_t i = 0; i < n; i++) c->tri[i] = (uint32_t)a[i];
    mem_free(a);
    mem_free(b);
    return 0;
}

int raster_cull_build(const mesh *m, rcull *c)
{
    memset(c, 0, sizeof *c);
    c->ngroups = (m->ntris + RASTER_GROUP_TRIS - 1) / RASTER_GROUP_TRIS;
    c->nblocks = (m->nverts + RASTER_VBLOCK - 1) / RASTER_VBLOCK;
    if (!c->ngroups) return 0;
    if (morton_order(m, c)) goto nomem_early;
    c->g = mem_alloc_array(c->ngroups, sizeof *c->g);
    uint32_t *seen = mem_alloc_array(c->nblocks ? c->nblocks : 1, sizeof *seen);
    size_t cap = 4 * c->ngroups;
    c->blk = mem_alloc_array(cap, sizeof *c->blk);
    if (!c->g || !seen || !c->blk) goto nomem;
    for (size_t b = 0; b < c->nblocks; b++) seen[b] = 0;
    size_t nb = 0;
    for (size_t gi = 0; gi < c->ngroups; gi++) {
        rgroup *g = &c->g[gi];
        size_t t0 = gi * RASTER_GROUP_TRIS;
        size_t t1 = t0 + RASTER_GROUP_TRIS < m->ntris ? t0 + RASTER_GROUP_TRIS : m->ntris;
        g->t0 = t0;
        g->t1 = t1;
        g->finite = 1;
        g->blk0 = nb;
        for (int k = 0; k < 3; k++) { g->lo[k] = INFINITY; g->hi[k] = -INFINITY; }
        for (size_t it = t0; it < t1; it++)
        for (size_t i = 3 * (size_t)c->tri[it]; i < 3 * (size_t)c->tri[it] + 3; i++) {
            uint32_t v = m->tri[i];
            const float *p = m->pos + 3 * (size_t)v;
            for (int k = 0; k < 3; k++) {
                if (!isfinite(p[k])) g->finite = 0;
                if (p[k] < g->lo[k]) g->lo[k] = p[k];
                if (p[k] > g->hi[k]) g->hi[k] = p[k];
            }
            uint32_t b = v / RASTER_VBLOCK;
            if (seen[b] == gi + 1) continue;          /* group ids + 1 fit: ngroups < 2^32 */
            seen[b] = (uint32_t)(gi + 1);
            if (nb == cap) {
                uint32_t *n2 = mem_realloc(c->blk, 2 * cap * sizeof *n2);
                if (!n2) goto nomem;
                c->blk = n2;
                cap *= 2;
            }
            c->blk[nb++] = b;
        }
        g->nblk = nb - g->blk0;
    }
    mem_free(seen);
    return 0;
nomem:
    mem_free(seen);
nomem_early:
    raster_cull_fini(c);
    return MURAL_ENOMEM;
}

/* f(p) = f[0..3] . p + f[4]: is it negative at every vertex the corners bound? */
static int all_below(const rcorner *c, const double f[5])
{
    double mx = -INFINITY;
    const double *E = c->E, mag = c->mag;
    for (int k = 0; k < 8; k++) {
        const double *C = c->C[k];
        double v = f[4] + f[0] * C[0] + f[1] * C[1] + f[2] * C[2] + f[3] * C[3];
        if (v != v) return 0;
        if (v > mx) mx = v;
    }
    double margin = 0;
    for (int i = 0; i < 4; i++) margin += fabs(f[i]) * (E[i] + 1e-12 * mag);
    return mx + margin < 0;
}

void raster_cull_prep(const rgroup *g, mat4 mvp, const rsetup *su, rcorner *c)
{
    c->state = 0;
    if (!g->finite) return;
    double A[3];
    c->mag = 0;
    for (int j = 0; j < 3; j++) A[j] = fmax(fabs((double)g->lo[j]), fabs((double)g->hi[j]));
    for (int i = 0; i < 4; i++) {
        double s = fabs((double)mvp.m[12 + i]);
        for (int j = 0; j < 3; j++) s += fabs((double)mvp.m[4 * j + i]) * A[j];
        c->E[i] = 5e-7 * s + 1e-30;
    }
    for (int k = 0; k < 8; k++) {
        double p[3] = { k & 1 ? g->hi[0] : g->lo[0], k & 2 ? g->hi[1] : g->lo[1],
                        k & 4 ? g->hi[2] : g->lo[2] };
        for (int i = 0; i < 4; i++) {
            double s = mvp.m[12 + i];
            for (int j = 0; j < 3; j++) s += (double)mvp.m[4 * j + i] * p[j];
            c->C[k][i] = s;
            if (fabs(s) + c->E[i] > c->mag) c->mag = fabs(s) + c->E[i];
        }
    }
    if (!isfinite(c->mag)) return;
    /* setup's clip planes (render/raster/setup.c plane_dist; outside when negative) */
    const double planes[7][5] = {
        { 0, 0, 1, 1, 0 }, { 0, 0, -1, 1, 0 }, { 0, 0, 0, 1, -1e-30 },
        { -1, 0, 0, su->gx, 0 }, { 1, 0, 0, su->gx, 0 },
        { 0, -1, 0, su->gy, 0 }, { 0, 1, 0, su->gy, 0 } };
    for (int k = 0; k < 7; k++)
        if (all_below(c, planes[k])) { c->state = 1; return; }
    /* the tile's edges (raster_cull_tile), only when every vertex is in front of the eye */
    const double front[5] = { 0, 0, 0, -1, 0 };       /* -w < 0 */
    if (all_below(c, front)) c->state = 2;
}

int raster_cull_tile(const rcorner *c, const rsetup *su)
{
    if (c->state != 2) return c->state == 1;
    double W = su->vp.width, H = su->vp.height;
    double aL = 2.0 * (su->tile.x - 1) / W - 1, aR = 2.0 * (su->tile.x + su->tile.w + 1) / W - 1;
    double bT = 1 - 2.0 * (su->tile.y - 1) / H, bB = 1 - 2.0 * (su->tile.y + su->tile.h + 1) / H;
    const double edges[4][5] = {
        { 1, 0, 0, -aL, 0 },      /* window x < tile.x - 1:       x/w < aL */
        { -1, 0, 0, aR, 0 },      /* window x > tile right + 1:   x/w > aR */
        { 0, -1, 0, bT, 0 },      /* window y < tile.y - 1:       y/w > bT */
        { 0, 1, 0, -bB, 0 } };    /* window y > tile bottom + 1:  y/w < bB */
    for (int k = 0; k < 4; k++)
        if (all_below(c, edges[k])) return 1;
    return 0;
}

int raster_cull_group(const rgroup *g, mat4 mvp, const rsetup *su)
{
    rcorner c;
    raster_cull_prep(g, mvp, su, &c);
    return raster_cull_tile(&c, su);
}
