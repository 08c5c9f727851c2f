/* kd tree over triangle centroids, per triangle (the exact alternative to the cell grid of
 * kdcells.c, which the run uses because it needs no whole mesh in memory): each cut sorts
 * the node's triangles by centroid along the longest axis of their centroid bounds and splits
 * the sorted run where the low side's count (or summed cost) is closest to its share of the
 * parts.  Sorting ties are broken by triangle index so the partition is deterministic.  The
 * in-process sort-last tests (tests/test_sortlast.c) partition whole meshes with it. */
#include "render/partition/partition_int.h"

#include "core/mem.h"

#include <math.h>
#include <stdlib.h>
#include <string.h>

typedef struct keyed { double key; uint32_t tri; } keyed;

static int cmp_keyed(const void *pa, const void *pb)
{
    const keyed *a = pa, *b = pb;
    if (a->key < b->key) return -1;
    if (a->key > b->key) return 1;
    return (a->tri > b->tri) - (a->tri < b->tri);
}

typedef struct mbuild {
    const mesh  *m;
    const float *cost;
    double      *cen;       /* 3 per triangle */
    keyed       *k;         /* the current order of all triangles */
    part_tree   *t;
    int         *owner;
    int          next_leaf;
} mbuild;

static double tri_weight(const mbuild *c, uint32_t t)
{
    if (!c->cost) return 1.0;
    double w = c->cost[t];
    return isfinite(w) && w > 0 ? w : 0.0;
}

/* Node over k[first .. first+count). */
static int build_node(mbuild *c, size_t first, size_t count, int parts)
{
    part_tree *t = c->t;
    int me = part_tree_new_node(t);
    double w = 0;
    for (size_t i = 0; i < count; i++) w += tri_weight(c, c->k[first + i].tri);
    t->nodes[me].parts = parts;
    t->nodes[me].weight = w;
    if (parts == 1) {
        int leaf = c->next_leaf++;
        t->nodes[me].leaf = leaf;
        t->leaf_node[leaf] = me;
        box3 bx = box3_empty();
        for (size_t i = 0; i < count; i++) {
            uint32_t tr = c->k[first + i].tri;
            c->owner[tr] = leaf;
            for (int v = 0; v < 3; v++) {
                const float *p = c->m->pos + 3 * (size_t)c->m->tri[3 * (size_t)tr + v];
                bx = box3_add(bx, v3(p[0], p[1], p[2]));
            }
        }
        t->bounds[leaf] = bx;
        return me;
    }
    double lo[3] = { INFINITY, INFINITY, INFINITY }, hi[3] = { -INFINITY, -INFINITY, -INFINITY };
    for (size_t i = 0; i < count; i++)
        for (int a = 0; a < 3; a++) {
            double v = c->cen[3 * (size_t)c->k[first + i].tri + a];
            if (v < lo[a]) lo[a] = v;
            if (v > hi[a]) hi[a] = v;
        }
    int axis = 0;
    for (int a = 1; a < 3; a++)
        if (hi[a] - lo[a] > hi[axis] - lo[axis]) axis = a;
    for (size_t i = 0; i < count; i++)
        c->k[first + i].key = c->cen[3 * (size_t)c->k[first + i].tri + axis];
    qsort(c->k + first, count, sizeof *c->k, cmp_keyed);
    int pl = parts / 2;
    double target = w * pl / parts, left = 0, best = INFINITY;
    size_t pick = (size_t)pl;
    /* each side keeps at least as many triangles as parts */
    for (size_t s = 1; s < count; s++) {
        left += tri_weight(c, c->k[first + s - 1].tri);
        if (s < (size_t)pl || count - s < (size_t)(parts - pl)) continue;
        double d = fabs(left - target);
        if (d < best) {
            best = d;
            pick = s;
        }
    }
    t->nodes[me].axis = axis;
    t->nodes[me].cut = 0.5 * (c->k[first + pick - 1].key + c->k[first + pick].key);
    int c0 = build_node(c, first, pick, pl);
    int c1 = build_node(c, first + pick, count - pick, parts - pl);
    t->nodes[me].child[0] = c0;
    t->nodes[me].child[1] = c1;
    return me;
}

int part_kd_mesh(const mesh *m, const float *cost, int parts, part_tree *out, int *owner,
                 mural_error *e)
{
    memset(out, 0, sizeof *out);
    if (!m || !owner || parts < 1 || parts > PART_MAX_PARTS)
        return err_set(e, MURAL_EINVAL, "kd mesh: bad arguments (parts %d)", parts);
    if (m->ntris < (size_t)parts || m->ntris > MESH_MAX_TRIS)
        return err_set(e, MURAL_ERANGE, "kd mesh: %zu triangles for %d parts", m->ntris, parts);
    if (mesh_validate(m)) return err_set(e, MURAL_EFORMAT, "kd mesh: invalid mesh");
    mbuild c = { m, cost, NULL, NULL, out, owner, 0 };
    c.cen = mem_alloc_array(m->ntris, 3 * sizeof *c.cen);
    c.k = mem_alloc_array(m->ntris, sizeof *c.k);
    int rc = part_tree_alloc(out, parts);
    if (!rc) {
        out->bounds = mem_calloc((size_t)parts, sizeof *out->bounds);
        if (!out->bounds) rc = MURAL_ENOMEM;
    }
    if (!c.cen || !c.k || rc) {
        rc = err_set(e, MURAL_ENOMEM, "kd mesh: out of memory");
        part_tree_fini(out);
        goto done;
    }
    for (size_t t = 0; t < m->ntris; t++) {
        for (int a = 0; a < 3; a++) {
            double s = 0;
            for (int v = 0; v < 3; v++) s += m->pos[3 * (size_t)m->tri[3 * t + v] + a];
            c.cen[3 * t + a] = s / 3.0;
        }
        c.k[t].tri = (uint32_t)t;
        c.k[t].key = 0;
    }
    build_node(&c, 0, m->ntris, parts);
done:
    mem_free(c.cen);
    mem_free(c.k);
    return rc;
}
