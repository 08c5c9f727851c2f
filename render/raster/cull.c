/* Object-space culling of triangle groups: what lets a render call cost in proportion to the
 * geometry of its tile rather than to the whole scene.
 *
 * At create time every mesh's triangles are cut, in their stored order (never reordered, so
 * the order in which overlapping triangles reach a pixel, and with it every depth tie, is
 * unchanged), into groups of RASTER_GROUP_TRIS.  A group keeps the bounding box of the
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
    memset(c, 0, sizeof *c);
}

int raster_cull_build(const mesh *m, rcull *c)
{
    memset(c, 0, sizeof *c);
    c->ngroups = (m->ntris + RASTER_GROUP_TRIS - 1) / RASTER_GROUP_TRIS;
    c->nblocks = (m->nverts + RASTER_VBLOCK - 1) / RASTER_VBLOCK;
    if (!c->ngroups) return 0;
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
        g->finite = 1;
        g->blk0 = nb;
        for (int k = 0; k < 3; k++) { g->lo[k] = INFINITY; g->hi[k] = -INFINITY; }
        for (size_t i = 3 * t0; i < 3 * t1; i++) {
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
    raster_cull_fini(c);
    return MURAL_ENOMEM;
}

/* f(p) = f[0..3] . p + f[4]: is it negative at every vertex the corners bound? */
static int all_below(double C[8][4], const double E[4], double mag, const double f[5])
{
    double mx = -INFINITY;
    for (int k = 0; k < 8; k++) {
        double v = f[4] + f[0] * C[k][0] + f[1] * C[k][1] + f[2] * C[k][2] + f[3] * C[k][3];
        if (v != v) return 0;
        if (v > mx) mx = v;
    }
    double margin = 0;
    for (int i = 0; i < 4; i++) margin += fabs(f[i]) * (E[i] + 1e-12 * mag);
    return mx + margin < 0;
}

int raster_cull_group(const rgroup *g, mat4 mvp, const rsetup *su)
{
    if (!g->finite) return 0;
    double C[8][4], E[4], mag = 0;
    double A[3];
    for (int j = 0; j < 3; j++) A[j] = fmax(fabs((double)g->lo[j]), fabs((double)g->hi[j]));
    for (int i = 0; i < 4; i++) {
        double s = fabs((double)mvp.m[12 + i]);
        for (int j = 0; j < 3; j++) s += fabs((double)mvp.m[4 * j + i]) * A[j];
        E[i] = 5e-7 * s + 1e-30;
    }
    for (int k = 0; k < 8; k++) {
        double p[3] = { k & 1 ? g->hi[0] : g->lo[0], k & 2 ? g->hi[1] : g->lo[1],
                        k & 4 ? g->hi[2] : g->lo[2] };
        for (int i = 0; i < 4; i++) {
            double s = mvp.m[12 + i];
            for (int j = 0; j < 3; j++) s += (double)mvp.m[4 * j + i] * p[j];
            C[k][i] = s;
            if (fabs(s) + E[i] > mag) mag = fabs(s) + E[i];
        }
    }
    if (!isfinite(mag)) return 0;
    /* setup's clip planes (render/raster/setup.c plane_dist; outside when negative) */
    const double planes[7][5] = {
        { 0, 0, 1, 1, 0 }, { 0, 0, -1, 1, 0 }, { 0, 0, 0, 1, -1e-30 },
        { -1, 0, 0, su->gx, 0 }, { 1, 0, 0, su->gx, 0 },
        { 0, -1, 0, su->gy, 0 }, { 0, 1, 0, su->gy, 0 } };
    for (int k = 0; k < 7; k++)
        if (all_below(C, E, mag, planes[k])) return 1;
    /* the tile's edges, one pixel out, only when every vertex is in front of the eye */
    const double front[5] = { 0, 0, 0, -1, 0 };       /* -w < 0 */
    if (!all_below(C, E, mag, front)) return 0;
    double W = su->vp.width, H = su->vp.height;
    double aL = 2.0 * (su->tile.x - 1) / W - 1, aR = 2.0 * (su->tile.x + su->tile.w + 1) / W - 1;
    double bT = 1 - 2.0 * (su->tile.y - 1) / H, bB = 1 - 2.0 * (su->tile.y + su->tile.h + 1) / H;
    const double edges[4][5] = {
        { 1, 0, 0, -aL, 0 },      /* window x < tile.x - 1:       x/w < aL */
        { -1, 0, 0, aR, 0 },      /* window x > tile right + 1:   x/w > aR */
        { 0, -1, 0, bT, 0 },      /* window y < tile.y - 1:       y/w > bT */
        { 0, 1, 0, -bB, 0 } };    /* window y > tile bottom + 1:  y/w < bB */
    for (int k = 0; k < 4; k++)
        if (all_below(C, E, mag, edges[k])) return 1;
    return 0;
}
