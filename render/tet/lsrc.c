/* TR_LSRC (render/tet/tet.h): Lazy Sweep Ray Casting after the seed's section 6.7.
 *
 * 3D sweep: a plane through the eye and one scanline moves down the tile's rows.  Vertices
 * are ordered by their window row coordinate wy (ties by index).  The event queue (a binary
 * heap) starts with the extremal vertices only, those with no edge to an earlier vertex;
 * popping a vertex pushes the later endpoints of its edges that are not queued yet (the
 * "upper endpoints of crossed edges"), and starts every cell whose first vertex it is.  So
 * no full sort of the vertices is made and the queue holds only the sweep's frontier.
 * Before each row the queue is popped up to the row; cells whose last vertex lies above the
 * row are dropped from the active list.
 *
 * 2D sweep per row: each active cell's slice of the row (the x interval where the row's
 * line crosses the cell's projected hull, from the six projected edges) is an event of a
 * sweep along x; at each pixel the cells whose interval holds the ray's x are intersected
 * with the ray, and the segments sorted by depth.  The list of crossed cells is kept in the
 * previous ray's depth order, so the sort (insertion) is near-linear: the inter-ray
 * coherence the seed's ordered sweep-line status gives.  Sorting by each ray's own entry
 * parameter is what makes cycles of cells harmless.
 *
 * Cells crossing the near plane (perspective; the eye inside the mesh) project unboundedly:
 * they are not swept but kept in a list by the rows and columns of the projection of their
 * part in front of half the near distance (a conservative rectangle), tested by every ray
 * of that rectangle.  Cells wholly before the near plane or beyond the far plane are left
 * out.  All bounds are widened by TOL pixels, so a ray is never denied a cell it crosses;
 * the ray-cell test decides, and it is the brute force's test, so both give the same
 * segments. */
#include "render/tet/tr_int.h"
#include "core/mem.h"

#include <math.h>
#include <stdlib.h>
#include <string.h>

#define TOL 1e-6

enum { K_SWEPT = 0, K_NEAR = 1, K_OUT = 2 };

typedef struct item { double xl, xr; uint32_t cell; int mark; } item;
typedef struct nearc { double x0, x1, y0, y1; uint32_t cell; } nearc;

typedef struct ls {
    const tr_job *j;
    const tetmesh *m;
    double  *wx, *wy;
    uint8_t *kind, *state, *up;
    uint32_t *heap;
    size_t   nheap;
    uint32_t *act;           /* active swept cells */
    size_t   nact, capact;
    nearc   *nearl;
    size_t   nnear;
    item    *it;             /* this row's slices, sorted by xl */
    size_t   nit, capit;
    uint32_t *cur, *tmp;     /* the items crossed at this x (and scratch) */
    tr_seg  *seg;
    size_t   capcur;
} ls;

static int before(const ls *s, uint32_t a, uint32_t b)
{
    return s->wy[a] < s->wy[b] || (s->wy[a] == s->wy[b] && a < b);
}

static void push(ls *s, uint32_t v)
{
    size_t i = s->nheap++;
    while (i > 0) {
        size_t p = (i - 1) / 2;
        if (!before(s, v, s->heap[p])) break;
        s->heap[i] = s->heap[p];
        i = p;
    }
    s->heap[i] = v;
}

static uint32_t pop(ls *s)
{
    uint32_t top = s->heap[0], last = s->heap[--s->nheap];
    size_t i = 0, n = s->nheap;
    for (;;) {
        size_t c = 2 * i + 1;
        if (c >= n) break;
        if (c + 1 < n && before(s, s->heap[c + 1], s->heap[c])) c++;
        if (!before(s, s->heap[c], last)) break;
        s->heap[i] = s->heap[c];
        i = c;
    }
    if (n) s->heap[i] = last;
    return top;
}

static void view_coords(const vr_cam *c, const float *p, double *xs, double *ys, double *zf)
{
    double q[3] = { p[0] - c->eye[0], p[1] - c->eye[1], p[2] - c->eye[2] };
    *xs = q[0] * c->s[0] + q[1] * c->s[1] + q[2] * c->s[2];
    *ys = q[0] * c->u[0] + q[1] * c->u[1] + q[2] * c->u[2];
    *zf = q[0] * c->f[0] + q[1] * c->f[1] + q[2] * c->f[2];
}

static void to_window(const vr_cam *c, double xs, double ys, double zf, double *wx, double *wy)
{
    double nx = c->ortho ? xs / c->sx : xs / (zf * c->sx);
    double ny = c->ortho ? ys / c->sy : ys / (zf * c->sy);
    *wx = (nx + 1.0) * 0.5 * c->width;
    *wy = (1.0 - ny) * 0.5 * c->height;
}

/* The near list's rectangle of cell ci: its part with depth >= zc, projected. */
static void near_rect(const ls *s, uint32_t ci, double zc, nearc *nc)
{
    const vr_cam *c = &s->j->cam;
    double v[4][3];
    for (int k = 0; k < 4; k++)
        view_coords(c, s->m->pos + 3 * (size_t)s->m->cell[4 * (size_t)ci + k], &v[k][0], &v[k][1], &v[k][2]);
    nc->x0 = nc->y0 = INFINITY;
    nc->x1 = nc->y1 = -INFINITY;
    nc->cell = ci;
    for (int a = 0; a < 4; a++)
        for (int b = a; b < 4; b++) {
            double p[3];
            if (a == b) {
                if (v[a][2] < zc) continue;
                memcpy(p, v[a], sizeof p);
            } else {
                if ((v[a][2] - zc) * (v[b][2] - zc) >= 0) continue;
                double t = (zc - v[a][2]) / (v[b][2] - v[a][2]);
                for (int x = 0; x < 3; x++) p[x] = v[a][x] + t * (v[b][x] - v[a][x]);
                p[2] = zc;
            }
            double wx, wy;
            to_window(c, p[0], p[1], p[2], &wx, &wy);
            nc->x0 = fmin(nc->x0, wx);
            nc->x1 = fmax(nc->x1, wx);
            nc->y0 = fmin(nc->y0, wy);
            nc->y1 = fmax(nc->y1, wy);
        }
    double tx = TOL * (1 + fabs(nc->x0) + fabs(nc->x1)), ty = TOL * (1 + fabs(nc->y0) + fabs(nc->y1));
    nc->x0 -= tx;
    nc->x1 += tx;
    nc->y0 -= ty;
    nc->y1 += ty;
}

/* Projects the vertices, sorts the cells into swept / near / out, finds the extremal
 * vertices and queues them. */
static int setup(ls *s, mural_error *e)
{
    const tetmesh *m = s->m;
    const vr_cam *c = &s->j->cam;
    size_t nv = m->nverts, ncl = m->ncells;
    double *zf = mem_alloc_array(nv ? nv : 1, sizeof *zf);
    s->wx = mem_alloc_array(nv ? nv : 1, sizeof *s->wx);
    s->wy = mem_alloc_array(nv ? nv : 1, sizeof *s->wy);
    s->kind = mem_alloc(ncl ? ncl : 1);
    s->state = mem_calloc(nv ? nv : 1, 1);
    s->up = mem_calloc(nv ? nv : 1, 1);
    s->heap = mem_alloc_array(nv ? nv : 1, sizeof *s->heap);
    if (!zf || !s->wx || !s->wy || !s->kind || !s->state || !s->up || !s->heap) {
        mem_free(zf);
        return err_set(e, MURAL_ENOMEM, "tet renderer: out of memory for the sweep");
    }
    double zc = 0.5 * c->znear, lo = c->znear * (1 - 1e-9), hi = c->zfar * (1 + 1e-9);
    for (size_t v = 0; v < nv; v++) {
        double xs, ys;
        view_coords(c, m->pos + 3 * v, &xs, &ys, &zf[v]);
        if (c->ortho || zf[v] >= zc) to_window(c, xs, ys, zf[v], &s->wx[v], &s->wy[v]);
        else s->wx[v] = s->wy[v] = 0;
    }
    size_t nnear = 0;
    for (size_t ci = 0; ci < ncl; ci++) {
        const uint32_t *cv = m->cell + 4 * ci;
        double zmin = zf[cv[0]], zmax = zf[cv[0]];
        for (int k = 1; k < 4; k++) {
            zmin = fmin(zmin, zf[cv[k]]);
            zmax = fmax(zmax, zf[cv[k]]);
        }
        uint8_t k = K_SWEPT;
        if (s->j->pm->cell[ci].flat || zmax < lo || zmin > hi) k = K_OUT;
        else if (!c->ortho && zmin < zc) k = K_NEAR;
        s->kind[ci] = k;
        nnear += k == K_NEAR;
        if (k != K_SWEPT) continue;
        for (int a = 0; a < 4; a++)
            for (int b = 0; b < 4; b++)
                if (cv[a] != cv[b] && before(s, cv[a], cv[b])) s->up[cv[b]] = 1;
    }
    mem_free(zf);
    s->nearl = mem_alloc_array(nnear ? nnear : 1, sizeof *s->nearl);
    if (!s->nearl) return err_set(e, MURAL_ENOMEM, "tet renderer: out of memory");
    for (size_t ci = 0; ci < ncl; ci++) {
        if (s->kind[ci] == K_NEAR) near_rect(s, (uint32_t)ci, zc, &s->nearl[s->nnear++]);
        if (s->kind[ci] != K_SWEPT) continue;
        for (int k = 0; k < 4; k++) {   /* mark the swept cells' vertices: 1 = used */
            uint32_t v = m->cell[4 * ci + k];
            if (!s->up[v] && s->state[v] == 0) {
                s->state[v] = 1;
                push(s, v);
            }
        }
    }
    return 0;
}

static int grow(void **p, size_t *cap, size_t need, size_t size)
{
    if (need <= *cap) return 0;
    size_t nc = *cap < 64 ? 64 : *cap;
    while (nc < need) nc *= 2;
    void *q = mem_realloc(*p, nc * size);
    if (!q) return MURAL_ENOMEM;
    *p = q;
    *cap = nc;
    return 0;
}

static int first_vertex(const ls *s, uint32_t ci, uint32_t v)
{
    const uint32_t *cv = s->m->cell + 4 * (size_t)ci;
    for (int k = 0; k < 4; k++)
        if (cv[k] != v && before(s, cv[k], v)) return 0;
    return 1;
}

/* Pops every event at or above row coordinate ry (widened by TOL). */
static int advance(ls *s, double ry, tr_stats *st)
{
    const tr_mesh *pm = s->j->pm;
    while (s->nheap && s->wy[s->heap[0]] <= ry + TOL * (1 + fabs(ry))) {
        uint32_t v = pop(s);
        st->events++;
        for (uint32_t i = pm->vc_off[v]; i < pm->vc_off[v + 1]; i++) {
            uint32_t ci = pm->vc[i];
            if (ci == UINT32_MAX || s->kind[ci] != K_SWEPT) continue;
            const uint32_t *cv = s->m->cell + 4 * (size_t)ci;
            for (int k = 0; k < 4; k++)
                if (s->state[cv[k]] == 0 && before(s, v, cv[k])) {
                    s->state[cv[k]] = 1;
                    push(s, cv[k]);
                }
            if (first_vertex(s, ci, v)) {
                if (grow((void **)&s->act, &s->capact, s->nact + 1, sizeof *s->act)) return MURAL_ENOMEM;
                s->act[s->nact++] = ci;
            }
        }
    }
    return 0;
}

/* The x interval of cell ci's projected hull on row ry; 0 if the row misses it. */
static int slice(const ls *s, uint32_t ci, double ry, double *xl, double *xr)
{
    const uint32_t *cv = s->m->cell + 4 * (size_t)ci;
    double a = INFINITY, b = -INFINITY, ymax = -INFINITY, tol = TOL * (1 + fabs(ry));
    for (int k = 0; k < 4; k++) {
        double y = s->wy[cv[k]];
        ymax = fmax(ymax, y);
        if (fabs(y - ry) <= tol) {
            a = fmin(a, s->wx[cv[k]]);
            b = fmax(b, s->wx[cv[k]]);
        }
        for (int l = k + 1; l < 4; l++) {
            double y2 = s->wy[cv[l]];
            if ((y - ry) * (y2 - ry) >= 0) continue;
            double x = s->wx[cv[k]] + (s->wx[cv[l]] - s->wx[cv[k]]) * ((ry - y) / (y2 - y));
            a = fmin(a, x);
            b = fmax(b, x);
        }
    }
    if (ymax < ry - tol) return -1;   /* above the row for good */
    if (!(a <= b)) return 0;
    double tx = TOL * (1 + fabs(a) + fabs(b));
    *xl = a - tx;
    *xr = b + tx;
    return 1;
}

static int cmp_item(const void *pa, const void *pb)
{
    const item *a = pa, *b = pb;
    return a->xl < b->xl ? -1 : a->xl > b->xl ? 1 : (a->cell > b->cell) - (a->cell < b->cell);
}

static int row(ls *s, int py, image *out, tr_stats *st)
{
    const tr_job *j = s->j;
    double ry = py + 0.5 + TR_JY;
    s->nit = 0;
    size_t keep = 0;
    for (size_t i = 0; i < s->nact; i++) {
        double xl, xr;
        int r = slice(s, s->act[i], ry, &xl, &xr);
        if (r < 0) continue;
        s->act[keep++] = s->act[i];
        if (r == 0) continue;
        if (grow((void **)&s->it, &s->capit, s->nit + 1, sizeof *s->it)) return MURAL_ENOMEM;
        s->it[s->nit++] = (item){ xl, xr, s->act[i], 0 };
    }
    s->nact = keep;
    for (size_t i = 0; i < s->nnear; i++) {
        const nearc *n = &s->nearl[i];
        if (ry < n->y0 || ry > n->y1) continue;
        if (grow((void **)&s->it, &s->capit, s->nit + 1, sizeof *s->it)) return MURAL_ENOMEM;
        s->it[s->nit++] = (item){ n->x0, n->x1, n->cell, 0 };
    }
    if (s->nit > 1) qsort(s->it, s->nit, sizeof *s->it, cmp_item);
    size_t capc = s->capcur;
    if (grow((void **)&s->cur, &s->capcur, s->nit + 1, sizeof *s->cur)) return MURAL_ENOMEM;
    if (grow((void **)&s->tmp, &capc, s->nit + 1, sizeof *s->tmp)) return MURAL_ENOMEM;
    tr_seg *sg = mem_realloc(s->seg, (s->capcur + 1) * sizeof *sg);
    if (!sg) return MURAL_ENOMEM;
    s->seg = sg;
    size_t next = 0, ncur = 0;
    for (int px = j->tile.x; px < j->tile.x + j->tile.w; px++) {
        double rx = px + 0.5 + TR_JX;
        while (next < s->nit && s->it[next].xl <= rx) s->cur[ncur++] = (uint32_t)next++;
        tr_ray r;
        if (!tr_ray_at(j, rx, ry, &r)) continue;
        size_t k = 0, nseg = 0;
        for (size_t i = 0; i < ncur; i++) {
            const item *it = &s->it[s->cur[i]];
            if (it->xr < rx) continue;   /* passed for good: dropped */
            s->cur[k++] = s->cur[i];
            st->tests++;
            if (tr_cell_seg(j->pm, it->cell, &r, &s->seg[nseg])) {
                s->seg[nseg].cell = s->cur[k - 1];   /* item index, for the reorder */
                nseg++;
            }
        }
        ncur = k;
        tr_seg_sort(s->seg, (int)nseg);
        /* the crossed items first, in this ray's depth order; then the others, so the next
         * ray's segments come out nearly sorted */
        size_t w = 0;
        for (size_t i = 0; i < nseg; i++) {
            uint32_t ix = s->seg[i].cell;
            s->seg[i].cell = s->it[ix].cell;
            s->it[ix].mark = 1;
            s->tmp[w++] = ix;
        }
        for (size_t i = 0; i < ncur; i++) {
            if (!s->it[s->cur[i]].mark) s->tmp[w++] = s->cur[i];
            s->it[s->cur[i]].mark = 0;
        }
        memcpy(s->cur, s->tmp, ncur * sizeof *s->cur);
        tr_put(j, out, px, py, s->seg, (int)nseg, st);
    }
    return 0;
}

static void fini(ls *s)
{
    mem_free(s->wx);
    mem_free(s->wy);
    mem_free(s->kind);
    mem_free(s->state);
    mem_free(s->up);
    mem_free(s->heap);
    mem_free(s->act);
    mem_free(s->nearl);
    mem_free(s->it);
    mem_free(s->cur);
    mem_free(s->tmp);
    mem_free(s->seg);
}

static int lsrc(const tr_job *j, image *out, tr_stats *st, mural_error *e)
{
    ls s;
    memset(&s, 0, sizeof s);
    s.j = j;
    s.m = j->pm->m;
    int rc = setup(&s, e);
    for (int py = j->tile.y; !rc && py < j->tile.y + j->tile.h; py++) {
        rc = advance(&s, py + 0.5 + TR_JY, st);
        if (!rc) rc = row(&s, py, out, st);
        if (rc) rc = err_set(e, MURAL_ENOMEM, "tet renderer: out of memory in the sweep");
    }
    fini(&s);
    return rc;
}

const tr_traversal tr_lsrc = { "lsrc", lsrc };
