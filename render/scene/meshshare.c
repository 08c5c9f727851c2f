/* Mesh shares: the master's grid scan and a node's filtering load (render/scene/meshshare.h).
 *
 * Memory of the filtering load, per mesh of V vertex records: bit sets of V bits (in my
 * cells, used by a kept triangle, in the ring) with a rank table of one 32-bit count per 64
 * bits, so a record index turns into its slot in the share without a V-word map; the kept
 * triangles; the ring vertices' positions (and normal sums); the kept vertices' data.  For
 * OBJ meshes split by normal also a bit set over the normal records and a hash of the kept
 * (v, vn) pairs.  Nothing is proportional to the whole mesh but the bit sets. */
#include "render/scene/meshshare.h"
#include "core/mem.h"
#include "render/scene/meshvisit.h"

#include <math.h>
#include <string.h>

/* ---- grid ------------------------------------------------------------------------------- */

static int axis_cell(double lo, double hi, int n, float x)
{
    double t = hi > lo ? ((double)x - lo) / (hi - lo) * n : 0.0;
    if (!(t >= 0)) return 0;
    if (t >= n) return n - 1;
    return (int)t;
}

void ms_cell(const ms_grid *g, mat4 xform, const float pos[3], int c[3])
{
    vec3 w = mat4_mul_point(xform, v3(pos[0], pos[1], pos[2]));
    c[0] = axis_cell(g->lo[0], g->hi[0], g->n[0], w.x);
    c[1] = axis_cell(g->lo[1], g->hi[1], g->n[1], w.y);
    c[2] = axis_cell(g->lo[2], g->hi[2], g->n[2], w.z);
}

int ms_grid_check(const ms_grid *g)
{
    for (int a = 0; a < 3; a++)
        if (!isfinite(g->lo[a]) || !isfinite(g->hi[a]) || !(g->lo[a] <= g->hi[a]) ||
            g->n[a] < 1 || g->n[a] > MS_GRID_MAX)
            return MURAL_EINVAL;
    return 0;
}

typedef struct scan {
    ms_grid  *g;
    mat4      x;
    uint32_t *cell;    /* NULL: the bounding box pass; else the cell of every vertex */
    double   *w;       /* triangles per cell */
    size_t    nv, nverts;
} scan;

static size_t cell_index(const ms_grid *g, const int k[3])
{
    return ((size_t)k[2] * (size_t)g->n[1] + (size_t)k[1]) * (size_t)g->n[0] + (size_t)k[0];
}

static int scan_vertex(void *ud, size_t i, const float pos[3], const float *nrm,
                       const uint8_t *col)
{
    scan *c = ud;
    (void)nrm; (void)col;
    if (!c->cell) {
        vec3 p = mat4_mul_point(c->x, v3(pos[0], pos[1], pos[2]));
        double q[3] = { p.x, p.y, p.z };
        for (int a = 0; a < 3; a++) {
            if (q[a] < c->g->lo[a]) c->g->lo[a] = q[a];
            if (q[a] > c->g->hi[a]) c->g->hi[a] = q[a];
        }
    } else if (i < c->nverts) {
        int k[3];
        ms_cell(c->g, c->x, pos, k);
        c->cell[i] = (uint32_t)cell_index(c->g, k);
    }
    c->nv++;
    return 0;
}

/* A triangle counts in the cell of its first vertex: the cell that decides its owner. */
static int scan_tri(void *ud, size_t t, const uint32_t v[3], const uint32_t *vn)
{
    scan *c = ud;
    (void)t; (void)vn;
    if (v[0] < c->nverts) c->w[c->cell[v[0]]] += 1;
    return 0;
}

int ms_scan(const scene *s, int max_cells, ms_grid *g, double **w, mural_error *e)
{
    *w = NULL;
    memset(g, 0, sizeof *g);
    if (!s || s->nmeshes < 1 || max_cells < 1 || max_cells > MS_GRID_MAX)
        return err_set(e, MURAL_EINVAL, "mesh grid: no meshes or bad cell count %d", max_cells);
    for (int a = 0; a < 3; a++) { g->lo[a] = INFINITY; g->hi[a] = -INFINITY; g->n[a] = 1; }
    int rc = 0;
    size_t nv = 0;
    for (int i = 0; i < s->nmeshes && !rc; i++) {          /* the bounding box */
        mv_src *src;
        if ((rc = mv_open(s, i, &src, e)) != 0) break;
        scan c = { g, s->mesh[i].xform, NULL, NULL, 0, 0 };
        mv_visitor v = { &c, scan_vertex, NULL, NULL };
        rc = mv_pass(src, &v, e);
        mv_close(src);
        nv += c.nv;
    }
    if (rc) return rc;
    if (!(nv > 0)) return err_set(e, MURAL_ERANGE, "mesh grid: the scene's meshes have no vertices");
    for (int a = 0; a < 3; a++)
        if (!isfinite(g->lo[a]) || !isfinite(g->hi[a]))
            return err_set(e, MURAL_ERANGE, "mesh grid: world positions overflow (axis %d)", a);
    double ext[3], m = 0;
    for (int a = 0; a < 3; a++) {
        ext[a] = g->hi[a] - g->lo[a];
        if (ext[a] > m) m = ext[a];
    }
    for (int a = 0; a < 3; a++) {
        int n = m > 0 ? (int)ceil(max_cells * (ext[a] / m)) : 1;
        g->n[a] = n < 1 ? 1 : n > max_cells ? max_cells : n;
    }
    *w = mem_calloc((size_t)g->n[0] * (size_t)g->n[1] * (size_t)g->n[2], sizeof **w);
    if (!*w) return err_set(e, MURAL_ENOMEM, "mesh grid: out of memory");
    /* per mesh: the cell of every vertex (4 bytes a vertex, this mesh only), then each
     * triangle into its first vertex's cell */
    for (int i = 0; i < s->nmeshes && !rc; i++) {
        mv_src *src;
        if ((rc = mv_open(s, i, &src, e)) != 0) break;
        size_t n = mv_get_info(src)->nverts;
        scan c = { g, s->mesh[i].xform, mem_alloc_array(n ? n : 1, sizeof(uint32_t)), *w, 0, n };
        if (!c.cell) rc = err_set(e, MURAL_ENOMEM, "mesh grid: out of memory");
        mv_visitor vv = { &c, scan_vertex, NULL, NULL }, vt = { &c, NULL, NULL, scan_tri };
        if (!rc) rc = mv_pass(src, &vv, e);
        if (!rc) rc = mv_pass(src, &vt, e);
        mem_free(c.cell);
        mv_close(src);
    }
    if (rc) { mem_free(*w); *w = NULL; }
    return rc;
}

/* ---- bit sets with rank ----------------------------------------------------------------- */

typedef struct bits { uint64_t *w; uint32_t *rank; size_t n, nw; } bits;

static int bits_init(bits *b, size_t n)
{
    memset(b, 0, sizeof *b);
    b->n = n;
    b->nw = (n + 63) / 64;
    b->w = mem_calloc(b->nw ? b->nw : 1, sizeof *b->w);
    return b->w ? 0 : MURAL_ENOMEM;
}

static void bits_fini(bits *b) { mem_free(b->w); mem_free(b->rank); memset(b, 0, sizeof *b); }
static size_t bits_bytes(const bits *b) { return b->nw * (sizeof *b->w + (b->rank ? sizeof *b->rank : 0)); }
static void bits_set(bits *b, size_t i) { b->w[i >> 6] |= (uint64_t)1 << (i & 63); }
static int bits_get(const bits *b, size_t i) { return (int)(b->w[i >> 6] >> (i & 63) & 1); }

static unsigned pop64(uint64_t x)
{
    x = x - ((x >> 1) & 0x5555555555555555ULL);
    x = (x & 0x3333333333333333ULL) + ((x >> 2) & 0x3333333333333333ULL);
    x = (x + (x >> 4)) & 0x0f0f0f0f0f0f0f0fULL;
    return (unsigned)((x * 0x0101010101010101ULL) >> 56);
}

/* Builds the rank table; returns the number of set bits, or (size_t)-1 without memory. */
static size_t bits_rank_build(bits *b)
{
    b->rank = mem_alloc_array(b->nw ? b->nw : 1, sizeof *b->rank);
    if (!b->rank) return (size_t)-1;
    size_t r = 0;
    for (size_t k = 0; k < b->nw; k++) { b->rank[k] = (uint32_t)r; r += pop64(b->w[k]); }
    return r;
}

/* Set bits below i (i must be set for a slot number). */
static size_t bits_rank(const bits *b, size_t i)
{
    uint64_t below = b->w[i >> 6] & (((uint64_t)1 << (i & 63)) - 1);
    return b->rank[i >> 6] + pop64(below);
}

/* ---- the filtering load of one mesh ----------------------------------------------------- */

typedef struct share {
    const ms_grid *g;
    const int     *box;
    mat4           x;
    const mv_info *in;
    int            normals;          /* compute area-weighted normals */
    int            split;            /* OBJ split by normal */
    bits           mine, need, ro, needn;   /* ro: ring vertices not kept */
    mesh          *out;              /* plain meshes: filled in place */
    uint32_t      *kt, *kn;          /* kept corners: out->tri (plain) or lists (split) */
    size_t         nk;               /* kept triangles counted / filled */
    size_t         kcap;             /* kept triangles counted (pass 3 may not pass it) */
    float         *rpos;             /* ro slots (plain) or kept-vertex slots (split) */
    uint8_t       *rcol;             /* split: kept-vertex slots */
    float         *nrec;             /* split: kept normal-record slots */
    size_t         nneed, nro, nneedn;
    size_t         bytes, peak;      /* transient bytes now / most */
    const char    *name;
    mural_error   *e;
} share;

static void held(share *c, size_t add) { c->bytes += add; if (c->bytes > c->peak) c->peak = c->bytes; }

static int nomem(share *c) { return err_set(c->e, MURAL_ENOMEM, "%s: out of memory for the share", c->name); }

static int in_box(const share *c, const float pos[3])
{
    int k[3];
    ms_cell(c->g, c->x, pos, k);
    for (int a = 0; a < 3; a++)
        if (k[a] < c->box[a] || k[a] >= c->box[3 + a]) return 0;
    return 1;
}

/* pass 1, vertices: which lie in my cells */
static int v_mine(void *ud, size_t i, const float pos[3], const float *nrm, const uint8_t *col)
{
    share *c = ud;
    (void)nrm; (void)col;
    if (in_box(c, pos)) bits_set(&c->mine, i);
    return 0;
}

/* pass 2, triangles: count the kept ones, mark the vertices (and normal records) they use */
static int t_count(void *ud, size_t t, const uint32_t v[3], const uint32_t *vn)
{
    share *c = ud;
    (void)t;
    if (!bits_get(&c->mine, v[0])) return 0;
    for (int k = 0; k < 3; k++) {
        bits_set(&c->need, v[k]);
        if (vn) bits_set(&c->needn, vn[k]);
    }
    c->nk++;
    return 0;
}

static int touches(const share *c, const uint32_t v[3])
{
    return bits_get(&c->need, v[0]) || bits_get(&c->need, v[1]) || bits_get(&c->need, v[2]);
}

/* pass 3, triangles: the kept ones, record indices (renumbered at the end); and when
 * computing normals the ring, the vertices of triangles touching a kept vertex */
static int t_fill(void *ud, size_t t, const uint32_t v[3], const uint32_t *vn)
{
    share *c = ud;
    (void)t;
    if (c->normals && touches(c, v))
        for (int k = 0; k < 3; k++)
            if (!bits_get(&c->need, v[k])) bits_set(&c->ro, v[k]);
    if (!bits_get(&c->mine, v[0])) return 0;
    /* the file rewritten since pass 2 (same counts, other faces): not what was counted */
    int same = c->nk < c->kcap;
    for (int k = 0; k < 3 && same; k++)
        same = bits_get(&c->need, v[k]) && (!vn || bits_get(&c->needn, vn[k]));
    if (!same) return err_set(c->e, MURAL_EIO, "%s: changed while being read", c->name);
    memcpy(c->kt + 3 * c->nk, v, 3 * sizeof *v);
    if (vn) memcpy(c->kn + 3 * c->nk, vn, 3 * sizeof *vn);
    c->nk++;
    return 0;
}

/* pass 4, vertices (and OBJ normal records): the data of the kept and ring vertices */
static int v_data(void *ud, size_t i, const float pos[3], const float *nrm, const uint8_t *col)
{
    share *c = ud;
    if (bits_get(&c->need, i)) {
        size_t r = bits_rank(&c->need, i);
        if (c->split) {
            memcpy(c->rpos + 3 * r, pos, 3 * sizeof *pos);
            if (c->rcol && col) memcpy(c->rcol + 4 * r, col, 4);
            return 0;
        }
        mesh *m = c->out;
        memcpy(m->pos + 3 * r, pos, 3 * sizeof *pos);
        if (nrm && m->nrm) memcpy(m->nrm + 3 * r, nrm, 3 * sizeof *nrm);
        if (col && m->col) memcpy(m->col + 4 * r, col, 4);
    } else if (c->nro && bits_get(&c->ro, i)) {
        memcpy(c->rpos + 3 * bits_rank(&c->ro, i), pos, 3 * sizeof *pos);
    }
    return 0;
}

static int n_data(void *ud, size_t i, const float nrm[3])
{
    share *c = ud;
    if (bits_get(&c->needn, i)) memcpy(c->nrec + 3 * bits_rank(&c->needn, i), nrm, 3 * sizeof *nrm);
    return 0;
}

/* pass 5 (normals only), triangles: mesh_compute_normals' sums restricted to the kept
 * vertices: the same triangles in the same order, the same vector operations. */
static int t_normals(void *ud, size_t t, const uint32_t ix[3], const uint32_t *vn)
{
    share *c = ud;
    (void)t; (void)vn;
    if (!touches(c, ix)) return 0;
    for (int k = 0; k < 3; k++)
        if (!bits_get(&c->need, ix[k]) && !bits_get(&c->ro, ix[k]))   /* not the ring of pass 3 */
            return err_set(c->e, MURAL_EIO, "%s: changed while being read", c->name);
    vec3 p[3];
    for (int k = 0; k < 3; k++) {
        const float *q = bits_get(&c->need, ix[k]) ? c->out->pos + 3 * bits_rank(&c->need, ix[k])
                                                   : c->rpos + 3 * bits_rank(&c->ro, ix[k]);
        p[k] = v3(q[0], q[1], q[2]);
    }
    vec3 n = v3_cross(v3_sub(p[1], p[0]), v3_sub(p[2], p[0]));
    for (int k = 0; k < 3; k++) {
        if (!bits_get(&c->need, ix[k])) continue;
        float *d = c->out->nrm + 3 * bits_rank(&c->need, ix[k]);
        d[0] += n.x; d[1] += n.y; d[2] += n.z;
    }
    return 0;
}

/* OBJ split by normal: the kept corners' distinct (v, vn) pairs in order of first use. */
static int build_split(share *c, mesh *out)
{
    size_t nc = 3 * c->nk, cap = 16;
    while (cap < 2 * nc) cap *= 2;
    uint64_t *key = mem_calloc(cap, sizeof *key);
    uint32_t *val = mem_alloc_array(cap, sizeof *val);
    uint32_t *pv = mem_alloc_array(nc ? nc : 1, sizeof *pv), *pn = mem_alloc_array(nc ? nc : 1, sizeof *pn);
    int rc = 0;
    if (!key || !val || !pv || !pn) { rc = nomem(c); goto done; }
    held(c, cap * (sizeof *key + sizeof *val) + 2 * nc * sizeof *pv);
    size_t np = 0;
    for (size_t i = 0; i < nc; i++) {
        uint64_t k = ((uint64_t)c->kt[i] << 32 | c->kn[i]) + 1;
        uint64_t h = k * 0x9e3779b97f4a7c15ULL;
        size_t j = (size_t)(h >> 20) & (cap - 1);
        while (key[j] && key[j] != k) j = (j + 1) & (cap - 1);
        if (!key[j]) { key[j] = k; val[j] = (uint32_t)np; pv[np] = c->kt[i]; pn[np] = c->kn[i]; np++; }
        c->kt[i] = val[j];
    }
    if ((rc = mesh_init(out, np, c->nk, 1, c->in->has_col)) != 0) {
        rc = err_set(c->e, rc, "%s: cannot hold a share of %zu vertices", c->name, np);
        goto done;
    }
    for (size_t i = 0; i < np; i++) {
        size_t r = bits_rank(&c->need, pv[i]);
        memcpy(out->pos + 3 * i, c->rpos + 3 * r, 3 * sizeof(float));
        memcpy(out->nrm + 3 * i, c->nrec + 3 * bits_rank(&c->needn, pn[i]), 3 * sizeof(float));
        if (out->col) memcpy(out->col + 4 * i, c->rcol + 4 * r, 4);
    }
    memcpy(out->tri, c->kt, nc * sizeof *c->kt);
done:
    mem_free(key); mem_free(val); mem_free(pv); mem_free(pn);
    return rc;
}

static int pass(mv_src *src, share *c, int (*vertex)(void *, size_t, const float *, const float *,
                const uint8_t *), int (*normal)(void *, size_t, const float *),
                int (*tri)(void *, size_t, const uint32_t *, const uint32_t *))
{
    mv_visitor v = { c, vertex, normal, tri };
    return mv_pass(src, &v, c->e);
}

static size_t rank_all(share *c)
{
    if ((c->nneed = bits_rank_build(&c->need)) == (size_t)-1) return 1;
    if ((c->nneedn = bits_rank_build(&c->needn)) == (size_t)-1) return 1;
    held(c, (c->need.nw + c->needn.nw) * sizeof(uint32_t));
    return 0;
}

static int share_one(const scene *s, int index, const ms_grid *g, const int box[6], mesh *out,
                     ms_stats *st, mural_error *e)
{
    memset(out, 0, sizeof *out);
    mv_src *src;
    int rc = mv_open(s, index, &src, e);
    if (rc) return rc;
    share c;
    memset(&c, 0, sizeof c);
    c.g = g; c.box = box; c.x = s->mesh[index].xform; c.in = mv_get_info(src);
    c.name = s->mesh[index].path; c.e = e; c.out = out;
    c.split = c.in->corner_nrm;
    c.normals = !c.split && !c.in->has_nrm && s->mesh[index].shading == SHADE_GOURAUD;
    size_t nv = c.in->nverts;
    if (bits_init(&c.mine, nv) || bits_init(&c.need, nv) || bits_init(&c.ro, c.normals ? nv : 0) ||
        bits_init(&c.needn, c.in->nnormals)) {
        rc = nomem(&c);
        goto done;
    }
    held(&c, bits_bytes(&c.mine) + bits_bytes(&c.need) + bits_bytes(&c.ro) + bits_bytes(&c.needn));
    if ((rc = pass(src, &c, v_mine, NULL, NULL)) || (rc = pass(src, &c, NULL, NULL, t_count)))
        goto done;
    if (rank_all(&c)) { rc = nomem(&c); goto done; }
    size_t nk = c.nk;
    if (c.split) {                          /* lists now, the mesh once the pairs are known */
        c.kt = mem_alloc_array(3 * (nk ? nk : 1), sizeof *c.kt);
        c.kn = mem_alloc_array(3 * (nk ? nk : 1), sizeof *c.kn);
        c.rpos = mem_alloc_array(3 * (c.nneed ? c.nneed : 1), sizeof *c.rpos);
        c.nrec = mem_alloc_array(3 * (c.nneedn ? c.nneedn : 1), sizeof *c.nrec);
        if (c.in->has_col) c.rcol = mem_alloc_array(c.nneed ? c.nneed : 1, 4);
        if (!c.kt || !c.kn || !c.rpos || !c.nrec || (c.in->has_col && !c.rcol)) { rc = nomem(&c); goto done; }
        held(&c, 24 * nk + 12 * c.nneed + 12 * c.nneedn + (c.rcol ? 4 * c.nneed : 0));
    } else {                                /* the mesh itself, filled in place */
        if ((rc = mesh_init(out, c.nneed, nk, c.in->has_nrm || c.normals, c.in->has_col)) != 0) {
            rc = err_set(e, rc, "%s: cannot hold a share of %zu vertices", c.name, c.nneed);
            goto done;
        }
        if (c.normals) memset(out->nrm, 0, 3 * c.nneed * sizeof *out->nrm);
        c.kt = out->tri;
    }
    c.nk = 0;
    c.kcap = nk;
    if ((rc = pass(src, &c, NULL, NULL, t_fill))) goto done;
    if (c.normals) {
        if ((c.nro = bits_rank_build(&c.ro)) == (size_t)-1) { rc = nomem(&c); goto done; }
        held(&c, c.ro.nw * sizeof(uint32_t));
        if (c.nro) {
            c.rpos = mem_alloc_array(3 * c.nro, sizeof *c.rpos);
            if (!c.rpos) { rc = nomem(&c); goto done; }
            held(&c, 12 * c.nro);
        }
    }
    if ((rc = pass(src, &c, v_data, n_data, NULL))) goto done;
    if (c.nk != nk) { rc = err_set(e, MURAL_EIO, "%s: changed while being read", c.name); goto done; }
    if (c.normals && (rc = pass(src, &c, NULL, NULL, t_normals))) goto done;
    if (c.split) {
        rc = build_split(&c, out);
    } else {
        for (size_t i = 0; i < 3 * nk; i++) out->tri[i] = (uint32_t)bits_rank(&c.need, out->tri[i]);
        for (size_t i = 0; c.normals && i < c.nneed; i++) {
            float *d = out->nrm + 3 * i;
            vec3 n = v3_norm(v3(d[0], d[1], d[2]));
            d[0] = n.x; d[1] = n.y; d[2] = n.z;
        }
    }
    if (!rc && st) {
        st->tris += out->ntris;
        st->verts += out->nverts;
        st->ring += c.nro;
        if (c.peak > st->peak_bytes) st->peak_bytes = c.peak;
    }
done:
    if (rc) mesh_fini(out);
    bits_fini(&c.mine); bits_fini(&c.need); bits_fini(&c.ro); bits_fini(&c.needn);
    if (c.split) { mem_free(c.kt); mem_free(c.kn); }
    mem_free(c.rpos); mem_free(c.rcol); mem_free(c.nrec);
    mv_close(src);
    return rc;
}

int ms_load_share(const scene *s, const ms_grid *g, const int box[6], mesh **out,
                  ms_stats *st, mural_error *e)
{
    *out = NULL;
    if (st) memset(st, 0, sizeof *st);
    if (!s || s->nmeshes < 1 || !g || !box || ms_grid_check(g))
        return err_set(e, MURAL_EINVAL, "mesh share: bad arguments");
    mesh *m = mem_calloc((size_t)s->nmeshes, sizeof *m);
    if (!m) return err_set(e, MURAL_ENOMEM, "mesh share: out of memory");
    for (int i = 0; i < s->nmeshes; i++) {
        int rc = share_one(s, i, g, box, &m[i], st, e);
        if (rc) {
            for (int k = 0; k < i; k++) mesh_fini(&m[k]);
            mem_free(m);
            return rc;
        }
    }
    *out = m;
    return 0;
}
