/* The prepared mesh (render/tet/tr_int.h): per cell the four face planes, each computed
 * from its three vertices taken in increasing index order and then turned outward, so the
 * two cells sharing a face hold exactly opposite planes (one's exit parameter is bit for bit
 * the other's entry); the linear scalar's gradient; zero-volume cells flagged.  Per vertex
 * the cells around it (for the sweep's events). */
#include "render/tet/tr_int.h"
#include "core/mem.h"

#include <math.h>
#include <string.h>

static void load(const tetmesh *m, uint32_t v, double p[3])
{
    for (int a = 0; a < 3; a++) p[a] = m->pos[3 * (size_t)v + a];
}

static void cross(const double a[3], const double b[3], double o[3])
{
    o[0] = a[1] * b[2] - a[2] * b[1];
    o[1] = a[2] * b[0] - a[0] * b[2];
    o[2] = a[0] * b[1] - a[1] * b[0];
}

static double dot(const double a[3], const double b[3])
{
    return a[0] * b[0] + a[1] * b[1] + a[2] * b[2];
}

static void prep_cell(const tetmesh *m, size_t ci, tr_cell *c)
{
    const uint32_t *v = m->cell + 4 * ci;
    double p[4][3], e[3][3], len = 0;
    for (int k = 0; k < 4; k++) load(m, v[k], p[k]);
    for (int k = 0; k < 3; k++)
        for (int a = 0; a < 3; a++) e[k][a] = p[k + 1][a] - p[0][a];
    for (int k = 0; k < 3; k++) len = fmax(len, sqrt(dot(e[k], e[k])));
    double x[3];
    cross(e[1], e[2], x);
    double det = dot(e[0], x);
    memset(c, 0, sizeof *c);
    c->vmin = c->vmax = m->val[v[0]];
    for (int k = 1; k < 4; k++) {
        c->vmin = fminf(c->vmin, m->val[v[k]]);
        c->vmax = fmaxf(c->vmax, m->val[v[k]]);
    }
    if (!(fabs(det) > 1e-13 * len * len * len)) {
        c->flat = 1;
        return;
    }
    for (int f = 0; f < 4; f++) {
        int q[3], n = 0;
        for (int k = 0; k < 4; k++)
            if (k != f) q[n++] = k;
        /* increasing vertex index */
        for (int i = 0; i < 2; i++)
            for (int j = i + 1; j < 3; j++)
                if (v[q[j]] < v[q[i]]) { int t = q[i]; q[i] = q[j]; q[j] = t; }
        double a[3], b[3], nn[3];
        for (int k = 0; k < 3; k++) {
            a[k] = p[q[1]][k] - p[q[0]][k];
            b[k] = p[q[2]][k] - p[q[0]][k];
        }
        cross(a, b, nn);
        double h = dot(nn, p[q[0]]);
        if (dot(nn, p[f]) > h) {
            for (int k = 0; k < 3; k++) nn[k] = -nn[k];
            h = -h;
        }
        memcpy(c->n[f], nn, sizeof nn);
        c->h[f] = h;
    }
    /* gradient: e * g = ds by Cramer's rule */
    double ds[3];
    for (int k = 0; k < 3; k++) ds[k] = (double)m->val[v[k + 1]] - m->val[v[0]];
    double inv = 1.0 / det, c0[3], c1[3], c2[3];
    cross(e[1], e[2], c0);
    cross(e[2], e[0], c1);
    cross(e[0], e[1], c2);
    for (int a = 0; a < 3; a++) c->g[a] = (ds[0] * c0[a] + ds[1] * c1[a] + ds[2] * c2[a]) * inv;
    memcpy(c->p0, p[0], sizeof c->p0);
    c->s0 = m->val[v[0]];
}

int tr_mesh_create(const tetmesh *m, tr_mesh **out, mural_error *e)
{
    *out = NULL;
    if (!m || m->ncells > TETMESH_MAX_CELLS || m->nverts > TETMESH_MAX_VERTS)
        return err_set(e, MURAL_EINVAL, "tet renderer: no mesh or one over the limits");
    tr_mesh *pm = mem_calloc(1, sizeof *pm);
    if (!pm) return err_set(e, MURAL_ENOMEM, "tet renderer: out of memory");
    pm->m = m;
    pm->cell = mem_alloc_array(m->ncells ? m->ncells : 1, sizeof *pm->cell);
    pm->vc_off = mem_calloc(m->nverts + 1, sizeof *pm->vc_off);
    pm->vc = mem_alloc_array(m->ncells ? 4 * m->ncells : 1, sizeof *pm->vc);
    if (!pm->cell || !pm->vc_off || !pm->vc) {
        tr_mesh_destroy(pm);
        return err_set(e, MURAL_ENOMEM, "tet renderer: out of memory for %zu cells", m->ncells);
    }
    for (size_t c = 0; c < m->ncells; c++) {
        prep_cell(m, c, &pm->cell[c]);
        for (int k = 0; k < 4; k++) pm->vc_off[m->cell[4 * c + k] + 1]++;
    }
    for (size_t v = 0; v < m->nverts; v++) pm->vc_off[v + 1] += pm->vc_off[v];
    uint32_t *fill = mem_alloc_array(m->nverts ? m->nverts : 1, sizeof *fill);
    if (!fill) {
        tr_mesh_destroy(pm);
        return err_set(e, MURAL_ENOMEM, "tet renderer: out of memory");
    }
    memcpy(fill, pm->vc_off, m->nverts * sizeof *fill);
    for (size_t c = 0; c < m->ncells; c++)
        for (int k = 0; k < 4; k++) {
            uint32_t v = m->cell[4 * c + k];
            int dup = 0;   /* a cell naming a vertex twice is listed once */
            for (int j = 0; j < k; j++) dup |= m->cell[4 * c + j] == v;
            if (!dup) pm->vc[fill[v]++] = (uint32_t)c;
            else pm->vc[fill[v]++] = UINT32_MAX;
        }
    mem_free(fill);
    pm->mean_edge = tetmesh_mean_edge(m);
    for (size_t i = 0; i < 3 * m->nverts; i++)
        if (fabs(m->pos[i]) > pm->reach) pm->reach = fabs(m->pos[i]);
    *out = pm;
    return 0;
}

void tr_mesh_destroy(tr_mesh *pm)
{
    if (!pm) return;
    mem_free(pm->cell);
    mem_free(pm->vc_off);
    mem_free(pm->vc);
    mem_free(pm);
}

size_t tr_mesh_bytes(const tr_mesh *pm)
{
    return pm->m->ncells * (sizeof(tr_cell) + 4 * sizeof(uint32_t)) +
           (pm->m->nverts + 1) * sizeof(uint32_t);
}

double tr_mesh_mean_edge(const tr_mesh *pm) { return pm->mean_edge; }
