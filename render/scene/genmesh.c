/* Procedural mesh generators.  Each shape knows its vertex and triangle counts up front;
 * a generator emits vertices and triangles in order into a sink, which either fills a mesh
 * allocated once (genmesh_build) or hands them to a visitor without building arrays
 * (genmesh_visit, for a sort-last node keeping its share).  The parametrised shapes
 * (sphere, torus, terrain) are one grid walker with a position function. */
#include "render/scene/genmesh.h"

#include <math.h>
#include <string.h>

#define PI 3.14159265358979323846

typedef struct grid_fn {
    /* position (and normal, colour) at grid parameters u, v in [0,1] */
    void (*at)(const struct grid_fn *g, double u, double v, float p[3], float n[3], uint8_t c[4]);
    double cx, cy, cz, scale;
    uint8_t rgba[4];
} grid_fn;

static void sphere_at(const grid_fn *g, double u, double v, float p[3], float n[3], uint8_t c[4])
{
    double th = v * PI, ph = u * 2.0 * PI;
    double x = sin(th) * cos(ph), y = cos(th), z = -sin(th) * sin(ph);
    n[0] = (float)x; n[1] = (float)y; n[2] = (float)z;
    p[0] = (float)(g->cx + g->scale * x);
    p[1] = (float)(g->cy + g->scale * y);
    p[2] = (float)(g->cz + g->scale * z);
    memcpy(c, g->rgba, 4);
}

static void torus_at(const grid_fn *g, double u, double v, float p[3], float n[3], uint8_t c[4])
{
    double a = u * 2.0 * PI, b = v * 2.0 * PI, R = 1.0, r = 0.35;
    double nx = cos(b) * cos(a), ny = sin(b), nz = -cos(b) * sin(a);
    n[0] = (float)nx; n[1] = (float)ny; n[2] = (float)nz;
    p[0] = (float)(g->cx + g->scale * (R * cos(a) + r * nx));
    p[1] = (float)(g->cy + g->scale * (r * ny));
    p[2] = (float)(g->cz + g->scale * (-R * sin(a) + r * nz));
    memcpy(c, g->rgba, 4);
}

static double height(double x, double z)
{
    return 0.25 * sin(2.1 * x) * cos(1.7 * z) + 0.12 * sin(4.3 * x + 1.0) * sin(3.9 * z) +
           0.05 * cos(9.0 * x - 7.0 * z);
}

static void terrain_at(const grid_fn *g, double u, double v, float p[3], float n[3], uint8_t c[4])
{
    (void)g;
    double x = -2.0 + 4.0 * u, z = -2.0 + 4.0 * v, h = height(x, z);
    p[0] = (float)x; p[1] = (float)h; p[2] = (float)z;
    n[0] = 0; n[1] = 1; n[2] = 0;
    double t = (h + 0.42) / 0.84;              /* about 0..1 */
    if (t < 0) t = 0;
    if (t > 1) t = 1;
    double r = t < 0.5 ? 0.15 + 0.7 * t : 0.5 + 0.9 * (t - 0.5);
    double gr = t < 0.5 ? 0.45 + 0.3 * t : 0.6 + 0.7 * (t - 0.5);
    double b = t < 0.5 ? 0.12 : 0.12 + 1.6 * (t - 0.5);
    c[0] = (uint8_t)(r * 255 + 0.5); c[1] = (uint8_t)(gr * 255 + 0.5);
    c[2] = (uint8_t)(b * 255 + 0.5); c[3] = 255;
}

/* Where a generator's vertices and triangles go, in order: into a mesh's arrays
 * (genmesh_build) or to a visitor (genmesh_visit). */
typedef struct gsink {
    mesh *m;                        /* or NULL: the visitor */
    const genmesh_visitor *v;
    int normals, colors;
    size_t nv, nt;                  /* emitted so far */
} gsink;

static int put_vertex(gsink *k, const float p[3], const float n[3], const uint8_t c[4])
{
    size_t i = k->nv++;
    if (k->m) {
        memcpy(k->m->pos + 3 * i, p, 3 * sizeof *p);
        if (k->m->nrm) memcpy(k->m->nrm + 3 * i, n, 3 * sizeof *n);
        if (k->m->col) memcpy(k->m->col + 4 * i, c, 4);
        return 0;
    }
    return k->v->vertex(k->v->ud, i, p, k->normals ? n : NULL, k->colors ? c : NULL);
}

static int put_tri(gsink *k, const uint32_t q[3])
{
    size_t t = k->nt++;
    if (k->m) { memcpy(k->m->tri + 3 * t, q, 3 * sizeof *q); return 0; }
    return k->v->tri(k->v->ud, q);
}

static int want_vertices(const gsink *k) { return k->m || k->v->vertex; }
static int want_tris(const gsink *k) { return k->m || k->v->tri; }

/* Emits an nu x nv quad grid (wrapping handled by duplicated seam vertices) after the
 * vertices and triangles emitted so far.  flip reverses the winding (the torus is
 * parametrised the other way). */
static int grid(gsink *k, const grid_fn *g, int nu, int nv, int flip)
{
    size_t base = k->nv;
    int rc = 0;
    if (!want_vertices(k)) k->nv += (size_t)(nu + 1) * (size_t)(nv + 1);
    else
        for (int j = 0; j <= nv && !rc; j++)
            for (int i = 0; i <= nu && !rc; i++) {
                uint8_t c[4];
                float p[3], n[3];
                g->at(g, (double)i / nu, (double)j / nv, p, n, c);
                rc = put_vertex(k, p, n, c);
            }
    if (!want_tris(k)) { k->nt += 2 * (size_t)nu * (size_t)nv; return rc; }
    for (int j = 0; j < nv && !rc; j++)
        for (int i = 0; i < nu && !rc; i++) {
            uint32_t a = (uint32_t)(base + (size_t)j * (size_t)(nu + 1) + (size_t)i);
            uint32_t b = a + 1, c = a + (uint32_t)(nu + 1), d = c + 1;
            uint32_t q[6] = { a, c, b, b, c, d };
            if (flip) { q[1] = b; q[2] = c; q[4] = d; q[5] = c; }
            if (!(rc = put_tri(k, q))) rc = put_tri(k, q + 3);
        }
    return rc;
}

static size_t gv(int nu, int nv) { return (size_t)(nu + 1) * (size_t)(nv + 1); }
static size_t gt(int nu, int nv) { return 2 * (size_t)nu * (size_t)nv; }

static int gen_cube(gsink *k)
{
    int rc = 0;
    for (int f = 0; f < 6 && !rc; f++) {
        int ax = f / 2;
        float s = f % 2 ? 1.0f : -1.0f;
        int u = (ax + 1) % 3, v = (ax + 2) % 3;
        /* corners in an order that is counter-clockwise seen from outside */
        static const float cu[4] = { -1, 1, 1, -1 }, cv[4] = { -1, -1, 1, 1 };
        static const uint8_t white[4] = { 255, 255, 255, 255 };
        size_t base = k->nv;
        for (int c = 0; c < 4 && !rc; c++) {
            float p[3], n[3] = { 0, 0, 0 };
            p[ax] = 0.5f * s;
            p[u] = 0.5f * cu[c] * (s > 0 ? 1.0f : -1.0f);
            p[v] = 0.5f * cv[c];
            n[ax] = s;
            if (want_vertices(k)) rc = put_vertex(k, p, n, white);
            else k->nv++;
        }
        uint32_t b = (uint32_t)base;
        uint32_t q[6] = { b, b + 1, b + 2, b, b + 2, b + 3 };
        if (!want_tris(k)) k->nt += 2;
        else if (!rc && !(rc = put_tri(k, q))) rc = put_tri(k, q + 3);
    }
    return rc;
}

static int gen_skewed(gsink *k)
{
    const int nu = 48, nv = 24, n = 4;
    int rc = 0;
    for (int j = 0; j < n && !rc; j++)
        for (int i = 0; i < n && !rc; i++) {
            grid_fn g = { sphere_at, 0.6 + 0.12 * i, 0.6 + 0.12 * j, -0.1 * ((i + j) % 3),
                          0.055, { 0 } };
            g.rgba[0] = (uint8_t)(80 + 50 * i);
            g.rgba[1] = (uint8_t)(80 + 50 * j);
            g.rgba[2] = (uint8_t)(230 - 30 * (i + j));
            g.rgba[3] = 255;
            rc = grid(k, &g, nu, nv, 0);
        }
    return rc;
}

/* The shapes: grid size (nu 0: a special generator), attributes, position function. */
typedef struct shape {
    const char *name;
    int nu, nv, normals, colors, flip;
    void (*at)(const grid_fn *, double, double, float *, float *, uint8_t *);
} shape;

static const shape shapes[] = {
    { "sphere", 192, 96, 1, 0, 0, sphere_at },
    { "torus", 128, 64, 1, 0, 1, torus_at },
    { "terrain", 128, 128, 0, 1, 0, terrain_at },
    { "cube", 0, 0, 1, 0, 0, NULL },
    { "skewed", 0, 0, 1, 1, 0, NULL },
    { "big", 2000, 1000, 1, 0, 0, sphere_at },
};

static const char *const names[] = { "sphere", "torus", "terrain", "cube", "skewed", "big", NULL };

const char *const *genmesh_names(void) { return names; }

static const shape *find(const char *name, mural_error *e)
{
    for (size_t i = 0; name && i < sizeof shapes / sizeof shapes[0]; i++)
        if (strcmp(name, shapes[i].name) == 0) return &shapes[i];
    err_set(e, MURAL_ENOENT, "no built-in mesh \"%s\" (known: sphere, torus, terrain, "
            "cube, skewed, big)", name ? name : "");
    return NULL;
}

int genmesh_info(const char *name, genmesh_counts *out, mural_error *e)
{
    memset(out, 0, sizeof *out);
    const shape *sh = find(name, e);
    if (!sh) return MURAL_ENOENT;
    out->normals = sh->normals;
    out->colors = sh->colors;
    if (sh->nu) {
        out->nverts = gv(sh->nu, sh->nv);
        out->ntris = gt(sh->nu, sh->nv);
    } else if (sh->name[0] == 'c') {
        out->nverts = 24;
        out->ntris = 12;
    } else {
        out->nverts = gv(48, 24) * 16;
        out->ntris = gt(48, 24) * 16;
    }
    return 0;
}

static int generate(const shape *sh, gsink *k)
{
    grid_fn g = { sh->at, 0, 0, 0, 1.0, { 255, 255, 255, 255 } };
    if (sh->nu) return grid(k, &g, sh->nu, sh->nv, sh->flip);
    return sh->name[0] == 'c' ? gen_cube(k) : gen_skewed(k);
}

int genmesh_visit(const char *name, const genmesh_visitor *v, mural_error *e)
{
    const shape *sh = find(name, e);
    if (!sh) return MURAL_ENOENT;
    gsink k = { NULL, v, sh->normals, sh->colors, 0, 0 };
    return generate(sh, &k);
}

int genmesh_build(const char *name, mesh *out, mural_error *e)
{
    memset(out, 0, sizeof *out);
    genmesh_counts n;
    int rc = genmesh_info(name, &n, e);
    if (rc) return rc;
    if ((rc = mesh_init(out, n.nverts, n.ntris, n.normals, n.colors)) != 0)
        return err_set(e, rc, "builtin:%s: %s", name, err_str(rc));
    gsink k = { out, NULL, n.normals, n.colors, 0, 0 };
    return generate(find(name, e), &k);
}
