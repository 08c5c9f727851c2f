/* TetGen's .node/.ele pair (core/tetmesh.h).
 *
 *   .node:  <points> <dimension 3> <attributes> <boundary markers 0|1>
 *           then per point: <index> <x> <y> <z> [attributes] [marker]
 *   .ele:   <tetrahedra> <nodes per tet 4|10> <region attribute 0|1>
 *           then per tet: <index> <node> x4 (or x10) [region]
 * '#' starts a comment.  Point numbers are consecutive from the first row's (0 or 1); the
 * .ele indices use the same base. */
#include "core/tetmesh.h"
#include "core/tetmesh_int.h"
#include "core/mem.h"

#include <math.h>
#include <stdio.h>
#include <string.h>

static int too_many(tmrd *r, long long n, long long per_row)
{
    /* a row of k numbers takes at least 2k bytes */
    if ((unsigned long long)n * (unsigned long long)per_row * 2 > (unsigned long long)tmrd_left(r) + 2) {
        char got[64];
        snprintf(got, sizeof got, "%lld rows in %zu bytes", n, tmrd_left(r));
        return tmrd_fail(r, MURAL_ERANGE, "a row count the file can hold", got);
    }
    return 0;
}

static int read_nodes(tmrd *r, int attr, tetmesh *m, long long *base)
{
    long long n, dim, na, nb;
    int rc;
    if ((rc = tmrd_int(r, 0, TETMESH_MAX_VERTS, &n, "a point count")) ||
        (rc = tmrd_int(r, 3, 3, &dim, "dimension 3")) ||
        (rc = tmrd_int(r, 0, 1 << 16, &na, "an attribute count")) ||
        (rc = tmrd_int(r, 0, 1, &nb, "a boundary-marker flag 0 or 1")))
        return rc;
    if (attr < 0 || attr >= na) {
        char got[64];
        snprintf(got, sizeof got, "%lld attributes", na);
        return tmrd_fail(r, MURAL_EFORMAT, attr < 0 ? "an attribute index >= 0"
                         : "a vertex attribute to use as the scalar", got);
    }
    if ((rc = too_many(r, n, 4 + na + nb))) return rc;
    m->pos = mem_alloc_array(n ? 3 * (size_t)n : 1, sizeof(float));
    m->val = mem_alloc_array(n ? (size_t)n : 1, sizeof(float));
    if (!m->pos || !m->val) return err_set(r->e, MURAL_ENOMEM, "%s: out of memory for %lld points", r->name, n);
    m->nverts = (size_t)n;
    for (long long i = 0; i < n; i++) {
        long long idx;
        if ((rc = tmrd_int(r, 0, (long long)TETMESH_MAX_VERTS + 1, &idx, "a point number"))) return rc;
        if (i == 0) {
            if (idx > 1) return tmrd_fail(r, MURAL_EFORMAT, "the first point numbered 0 or 1", "more");
            *base = idx;
        } else if (idx != *base + i) {
            char got[32];
            snprintf(got, sizeof got, "%lld", idx);
            return tmrd_fail(r, MURAL_EFORMAT, "consecutive point numbers", got);
        }
        for (int a = 0; a < 3; a++) {
            double v;
            if ((rc = tmrd_num(r, &v, "a coordinate"))) return rc;
            if (!(fabs(v) <= 3e38)) return tmrd_fail(r, MURAL_ERANGE, "a coordinate within float range", "more");
            m->pos[3 * i + a] = (float)v;
        }
        for (long long a = 0; a < na + nb; a++) {
            double v;
            if ((rc = tmrd_num(r, &v, a < na ? "an attribute" : "a boundary marker"))) return rc;
            if (a == attr) {
                if (!(fabs(v) <= 3e38)) return tmrd_fail(r, MURAL_ERANGE, "an attribute within float range", "more");
                m->val[i] = (float)v;
            }
        }
    }
    return 0;
}

static int read_eles(tmrd *r, long long base, tetmesh *m)
{
    long long n, per, reg;
    int rc;
    if ((rc = tmrd_int(r, 0, TETMESH_MAX_CELLS, &n, "a tetrahedron count")) ||
        (rc = tmrd_int(r, 4, 10, &per, "4 or 10 nodes per tetrahedron")) ||
        (rc = tmrd_int(r, 0, 1, &reg, "a region-attribute flag 0 or 1")))
        return rc;
    if (per != 4 && per != 10) return tmrd_fail(r, MURAL_EFORMAT, "4 or 10 nodes per tetrahedron", "other");
    if ((rc = too_many(r, n, 1 + per + reg))) return rc;
    m->cell = mem_alloc_array(n ? 4 * (size_t)n : 1, sizeof(uint32_t));
    if (!m->cell) return err_set(r->e, MURAL_ENOMEM, "%s: out of memory for %lld cells", r->name, n);
    m->ncells = (size_t)n;
    for (long long c = 0; c < n; c++) {
        long long idx, v;
        if ((rc = tmrd_int(r, 0, (long long)TETMESH_MAX_CELLS + 1, &idx, "a tetrahedron number")))
            return rc;
        for (long long k = 0; k < per; k++) {
            if ((rc = tmrd_int(r, base, base + (long long)m->nverts - 1, &v, "a point number of the .node file")))
                return rc;
            if (k < 4) m->cell[4 * c + k] = (uint32_t)(v - base);
        }
        if (reg) {
            double d;
            if ((rc = tmrd_num(r, &d, "a region attribute"))) return rc;
        }
    }
    return 0;
}

int tetmesh_parse_tetgen(const uint8_t *node, size_t nlen, const uint8_t *ele, size_t elen,
                         const char *name, int attr, tetmesh *out, mural_error *e)
{
    memset(out, 0, sizeof *out);
    char ename[600];
    const char *nm = name ? name : "input.node";
    size_t l = strlen(nm);
    if (l > 5 && !strcmp(nm + l - 5, ".node") && l < sizeof ename)
        snprintf(ename, sizeof ename, "%.*s.ele", (int)(l - 5), nm);
    else
        snprintf(ename, sizeof ename, "%.500s (.ele)", nm);
    tmrd r;
    long long base = 0;
    tmrd_init(&r, node, nlen, nm, 1, e);
    int rc = read_nodes(&r, attr, out, &base);
    if (!rc) {
        tmrd_init(&r, ele, elen, ename, 1, e);
        rc = read_eles(&r, base, out);
    }
    if (rc) tetmesh_fini(out);
    return rc;
}
