/* Sort-last partition of a tetrahedral mesh (render/tet/tet.h), after the seed's section
 * 6.8.2: starting from the bounding box of all vertices, each node of a kd tree is cut on
 * the longest axis of its vertices' bounds so that the low side gets floor(k/2)/k of its
 * vertices (k = the parts below the node); each cell belongs to the leaf holding most of
 * its four vertices, ties to the lowest leaf number.  Leaves' regions are half-open boxes
 * (coordinate < cut: low side) and the outermost faces are at infinity, so the regions
 * tile space and a ray clipped to each of them is cut exactly once at every plane. */
#include "render/tet/tet.h"
#include "core/mem.h"

#include <math.h>
#include <stdlib.h>
#include <string.h>

typedef struct vkey { double x; uint32_t v; } vkey;

static int cmp_vkey(const void *a, const void *b)
{
    const vkey *p = a, *q = b;
    return p->x < q->x ? -1 : p->x > q->x ? 1 : (p->v > q->v) - (p->v < q->v);
}

typedef struct bld {
    const tetmesh *m;
    part_tree     *t;
    double       (*box)[6];
    vkey          *k;
    int            next_leaf;
} bld;

static int build(bld *b, uint32_t *ids, size_t n, int parts, const double lo[3],
                 const double hi[3])
{
    part_tree *t = b->t;
    int me = t->nnodes++;
    part_node *nd = &t->nodes[me];
    nd->parts = parts;
    nd->weight = (double)n;
    nd->child[0] = nd->child[1] = -1;
    if (parts == 1) {
        nd->axis = -1;
        nd->leaf = b->next_leaf++;
        nd->cut = 0;
        t->leaf_node[nd->leaf] = me;
        for (int a = 0; a < 3; a++) {
            b->box[nd->leaf][a] = lo[a];
            b->box[nd->leaf][3 + a] = hi[a];
        }
        return 0;
    }
    nd->leaf = -1;
    double mn[3] = { INFINITY, INFINITY, INFINITY }, mx[3] = { -INFINITY, -INFINITY, -INFINITY };
    for (size_t i = 0; i < n; i++)
        for (int a = 0; a < 3; a++) {
            double x = b->m->pos[3 * (size_t)ids[i] + a];
            mn[a] = fmin(mn[a], x);
            mx[a] = fmax(mx[a], x);
        }
    int axis = 0;
    for (int a = 1; a < 3; a++)
        if (mx[a] - mn[a] > mx[axis] - mn[axis]) axis = a;
    int lp = parts / 2;
    size_t want = (size_t)((double)n * lp / parts + 0.5);
    for (size_t i = 0; i < n; i++) b->k[i] = (vkey){ b->m->pos[3 * (size_t)ids[i] + axis], ids[i] };
    qsort(b->k, n, sizeof *b->k, cmp_vkey);
    double cut;
    if (n == 0) cut = 0.5 * (fmax(lo[axis], -1e30) + fmin(hi[axis], 1e30));
    else if (want == 0) cut = b->k[0].x;
    else if (want >= n) cut = nextafter(b->k[n - 1].x, INFINITY);
    else cut = b->k[want].x > b->k[want - 1].x ? 0.5 * (b->k[want - 1].x + b->k[want].x) : b->k[want].x;
    /* the low side: coordinate < cut (vertices on the plane go high, as rays do) */
    size_t nl = 0;
    while (nl < n && b->k[nl].x < cut) nl++;
    for (size_t i = 0; i < n; i++) ids[i] = b->k[i].v;
    t->nodes[me].axis = axis;
    t->nodes[me].cut = cut;
    double h0[3], l1[3];
    memcpy(h0, hi, sizeof h0);
    memcpy(l1, lo, sizeof l1);
    h0[axis] = cut;
    l1[axis] = cut;
    int c0 = t->nnodes, rc = build(b, ids, nl, lp, lo, h0);
    if (rc) return rc;
    int c1 = t->nnodes;
    rc = build(b, ids + nl, n - nl, parts - lp, l1, hi);
    t->nodes[me].child[0] = c0;
    t->nodes[me].child[1] = c1;
    return rc;
}

int tr_partition(const tetmesh *m, int parts, part_tree *out, double (*box)[6], mural_error *e)
{
    memset(out, 0, sizeof *out);
    if (!m || parts < 1 || parts > PART_MAX_PARTS)
        return err_set(e, MURAL_EINVAL, "tet partition: expected 1..%d parts, got %d", PART_MAX_PARTS, parts);
    out->nodes = mem_calloc(2 * (size_t)parts, sizeof *out->nodes);
    out->leaf_node = mem_calloc((size_t)parts, sizeof *out->leaf_node);
    uint32_t *ids = mem_alloc_array(m->nverts ? m->nverts : 1, sizeof *ids);
    vkey *k = mem_alloc_array(m->nverts ? m->nverts : 1, sizeof *k);
    if (!out->nodes || !out->leaf_node || !ids || !k) {
        mem_free(ids);
        mem_free(k);
        part_tree_fini(out);
        return err_set(e, MURAL_ENOMEM, "tet partition: out of memory");
    }
    for (size_t i = 0; i < m->nverts; i++) ids[i] = (uint32_t)i;
    bld b = { m, out, box, k, 0 };
    double lo[3] = { -INFINITY, -INFINITY, -INFINITY }, hi[3] = { INFINITY, INFINITY, INFINITY };
    int rc = build(&b, ids, m->nverts, parts, lo, hi);
    out->nleaves = parts;
    mem_free(ids);
    mem_free(k);
    if (rc) part_tree_fini(out);
    return rc;
}

static void boxes_at(const part_tree *t, int n, double lo[3], double hi[3], double (*box)[6])
{
    const part_node *nd = &t->nodes[n];
    if (nd->axis < 0) {
        for (int a = 0; a < 3; a++) {
            box[nd->leaf][a] = lo[a];
            box[nd->leaf][3 + a] = hi[a];
        }
        return;
    }
    double h[3], l[3];
    memcpy(h, hi, sizeof h);
    memcpy(l, lo, sizeof l);
    h[nd->axis] = nd->cut;
    l[nd->axis] = nd->cut;
    boxes_at(t, nd->child[0], lo, h, box);
    boxes_at(t, nd->child[1], l, hi, box);
}

void tr_tree_boxes(const part_tree *t, double (*box)[6])
{
    double lo[3] = { -INFINITY, -INFINITY, -INFINITY }, hi[3] = { INFINITY, INFINITY, INFINITY };
    if (t->nnodes > 0) boxes_at(t, 0, lo, hi, box);
}

int tr_leaf_of(const part_tree *t, const float p[3])
{
    int n = 0;
    while (t->nodes[n].axis >= 0) n = t->nodes[n].child[p[t->nodes[n].axis] < t->nodes[n].cut ? 0 : 1];
    return t->nodes[n].leaf;
}

int tr_owner(const part_tree *t, const tetmesh *m, size_t c)
{
    int leaf[4], best = -1, bestn = 0;
    for (int k = 0; k < 4; k++) leaf[k] = tr_leaf_of(t, m->pos + 3 * (size_t)m->cell[4 * c + k]);
    for (int k = 0; k < 4; k++) {
        int cnt = 0;
        for (int j = 0; j < 4; j++) cnt += leaf[j] == leaf[k];
        if (cnt > bestn || (cnt == bestn && leaf[k] < best)) {
            best = leaf[k];
            bestn = cnt;
        }
    }
    return best;
}

int tr_share(const tetmesh *m, const part_tree *t, const double box[6], int leaf,
             tetmesh *out, size_t *owned, mural_error *e)
{
    memset(out, 0, sizeof *out);
    uint8_t *keep = mem_calloc(m->ncells ? m->ncells : 1, 1);
    if (!keep) return err_set(e, MURAL_ENOMEM, "tet share: out of memory");
    size_t own = 0;
    for (size_t c = 0; c < m->ncells; c++) {
        if (tr_owner(t, m, c) == leaf) {
            keep[c] = 1;
            own++;
            continue;
        }
        /* a neighbour's cell reaching into this box (its bounds meet the box): a ghost */
        int in = 1;
        for (int a = 0; a < 3 && in; a++) {
            double lo = INFINITY, hi = -INFINITY;
            for (int k = 0; k < 4; k++) {
                double x = m->pos[3 * (size_t)m->cell[4 * c + k] + a];
                lo = fmin(lo, x);
                hi = fmax(hi, x);
            }
            in = hi >= box[a] && lo <= box[3 + a];
        }
        keep[c] = (uint8_t)in;
    }
    int rc = tetmesh_subset(m, keep, out);
    mem_free(keep);
    if (rc) return err_set(e, rc, "tet share: out of memory for leaf %d", leaf);
    if (owned) *owned = own;
    return 0;
}
