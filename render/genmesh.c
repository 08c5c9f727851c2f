/* Procedural mesh generators.  Each builder knows its vertex and triangle counts up front,
 * allocates once and fills; the parametrised shapes (sphere, torus, terrain) are one grid
 * walker with a position function. */
#include "render/genmesh.h"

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

/* Appends an nu x nv quad grid (wrapping handled by duplicated seam vertices) at vertex
 * *vb / triangle *tb.  flip reverses the winding (the torus is parametrised the other way). */
static void grid(mesh *m, size_t *vb, size_t *tb, const grid_fn *g, int nu, int nv, int flip)
{
    size_t base = *vb;
    for (int j = 0; j <= nv; j++)
        for (int i = 0; i <= nu; i++) {
            size_t k = (*vb)++;
            uint8_t c[4];
            float n[3];
            g->at(g, (double)i / nu, (double)j / nv, m->pos + 3 * k, n, c);
            if (m->nrm) memcpy(m->nrm + 3 * k, n, sizeof n);
            if (m->col) memcpy(m->col + 4 * k, c, 4);
        }
    for (int j = 0; j < nv; j++)
        for (int i = 0; i < nu; i++) {
            uint32_t a = (uint32_t)(base + (size_t)j * (size_t)(nu + 1) + (size_t)i);
            uint32_t b = a + 1, c = a + (uint32_t)(nu + 1), d = c + 1;
            uint32_t q[6] = { a, c, b, b, c, d };
            if (flip) { q[1] = b; q[2] = c; q[4] = d; q[5] = c; }
            memcpy(m->tri + 3 * (*tb), q, sizeof q);
            *tb += 2;
        }
}

static size_t gv(int nu, int nv) { return (size_t)(nu + 1) * (size_t)(nv + 1); }
static size_t gt(int nu, int nv) { return 2 * (size_t)nu * (size_t)nv; }

static int build_grid(mesh *m, const grid_fn *g, int nu, int nv, int normals, int colors, int flip)
{
    int rc = mesh_init(m, gv(nu, nv), gt(nu, nv), normals, colors);
    if (rc) return rc;
    size_t vb = 0, tb = 0;
    grid(m, &vb, &tb, g, nu, nv, flip);
    return 0;
}

static int build_cube(mesh *m)
{
    int rc = mesh_init(m, 24, 12, 1, 0);
    if (rc) return rc;
    for (int f = 0; f < 6; f++) {
        int ax = f / 2;
        float s = f % 2 ? 1.0f : -1.0f;
        int u = (ax + 1) % 3, v = (ax + 2) % 3;
        /* corners in an order that is counter-clockwise seen from outside */
        static const float cu[4] = { -1, 1, 1, -1 }, cv[4] = { -1, -1, 1, 1 };
        for (int k = 0; k < 4; k++) {
            float *p = m->pos + 3 * (4 * f + k), *n = m->nrm + 3 * (4 * f + k);
            p[ax] = 0.5f * s;
            p[u] = 0.5f * cu[k] * (s > 0 ? 1.0f : -1.0f);
            p[v] = 0.5f * cv[k];
            n[0] = n[1] = n[2] = 0;
            n[ax] = s;
        }
        uint32_t b = (uint32_t)(4 * f);
        uint32_t q[6] = { b, b + 1, b + 2, b, b + 2, b + 3 };
        memcpy(m->tri + 6 * f, q, sizeof q);
    }
    return 0;
}

static int build_skewed(mesh *m)
{
    const int nu = 48, nv = 24, n = 4;
    int rc = mesh_init(m, gv(nu, nv) * n * n, gt(nu, nv) * n * n, 1, 1);
    if (rc) return rc;
    size_t vb = 0, tb = 0;
    for (int j = 0; j < n; j++)
        for (int i = 0; i < n; i++) {
            grid_fn g = { sphere_at, 0.6 + 0.12 * i, 0.6 + 0.12 * j, -0.1 * ((i + j) % 3),
                          0.055, { 0 } };
            g.rgba[0] = (uint8_t)(80 + 50 * i);
            g.rgba[1] = (uint8_t)(80 + 50 * j);
            g.rgba[2] = (uint8_t)(230 - 30 * (i + j));
            g.rgba[3] = 255;
            grid(m, &vb, &tb, &g, nu, nv, 0);
        }
    return 0;
}

static const char *const names[] = { "sphere", "torus", "terrain", "cube", "skewed", "big", NULL };

const char *const *genmesh_names(void) { return names; }

int genmesh_build(const char *name, mesh *out, mural_error *e)
{
    memset(out, 0, sizeof *out);
    int rc;
    grid_fn g = { sphere_at, 0, 0, 0, 1.0, { 255, 255, 255, 255 } };
    if (!name) name = "";
    if (strcmp(name, "sphere") == 0) rc = build_grid(out, &g, 192, 96, 1, 0, 0);
    else if (strcmp(name, "big") == 0) rc = build_grid(out, &g, 2000, 1000, 1, 0, 0);
    else if (strcmp(name, "torus") == 0) { g.at = torus_at; rc = build_grid(out, &g, 128, 64, 1, 0, 1); }
    else if (strcmp(name, "terrain") == 0) { g.at = terrain_at; rc = build_grid(out, &g, 128, 128, 0, 1, 0); }
    else if (strcmp(name, "cube") == 0) rc = build_cube(out);
    else if (strcmp(name, "skewed") == 0) rc = build_skewed(out);
    else
        return err_set(e, MURAL_ENOENT, "no built-in mesh \"%s\" (known: sphere, torus, terrain, "
                       "cube, skewed, big)", name);
    if (rc) return err_set(e, rc, "builtin:%s: %s", name, err_str(rc));
    return 0;
}
