/* Small tetrahedral meshes and render helpers shared by the tetrahedral-renderer tests. */
#ifndef MURAL_TESTS_TET_FIXTURES_H
#define MURAL_TESTS_TET_FIXTURES_H

#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "core/tetmesh.h"
#include "render/tet/tet.h"

/* Appends the unit cube [o, o + side]^3 as 6 tetrahedra around its main diagonal, scalar
 * value `val` at every vertex (capacity is the caller's). */
static inline void fx_cube(tetmesh *m, const double o[3], double side, float val)
{
    static const int perm[6][3] = { { 0, 1, 2 }, { 0, 2, 1 }, { 1, 0, 2 },
                                    { 1, 2, 0 }, { 2, 0, 1 }, { 2, 1, 0 } };
    uint32_t base = (uint32_t)m->nverts;
    for (int i = 0; i < 8; i++) {
        for (int a = 0; a < 3; a++) m->pos[3 * (base + i) + a] = (float)(o[a] + side * ((i >> a) & 1));
        m->val[base + i] = val;
    }
    m->nverts += 8;
    for (int t = 0; t < 6; t++) {
        int v = 0;
        uint32_t *c = m->cell + 4 * m->ncells++;
        c[0] = base;
        for (int k = 0; k < 3; k++) {
            v |= 1 << perm[t][k];
            c[k + 1] = base + (uint32_t)v;
        }
    }
}

/* A mesh with room for nv vertices and nc cells, counts zero (to be appended to). */
static inline void fx_alloc(tetmesh *m, size_t nv, size_t nc)
{
    if (tetmesh_init(m, nv, nc) != 0) abort();
    m->nverts = m->ncells = 0;
}

static inline void fx_tf(tf1d *tf, float lo, float hi, float alpha, float ref)
{
    tf_point p[2] = { { lo, 1, 0.5f, 0.25f, alpha }, { hi, 0.25f, 0.5f, 1, alpha } };
    if (tf_from_points(tf, p, 2, TF_MAX, ref) != 0) abort();
}

static inline void fx_view(vr_view *v, int w, int h, vec3 eye, vec3 center, vec3 up, int ortho,
                    float size)
{
    memset(v, 0, sizeof *v);
    v->cam.eye = eye;
    v->cam.center = center;
    v->cam.up = up;
    v->cam.ortho = ortho;
    v->cam.fovy_deg = size;
    v->cam.ortho_height = size;
    v->cam.znear = 0.01f;
    v->cam.zfar = 100.0f;
    v->width = w;
    v->height = h;
}

/* Renders m with method and integrator; aborts on error. */
static inline void fx_render(const tetmesh *m, const tf1d *tf, const vr_view *v, int method,
                      int integ, double step, image *out, tr_stats *st)
{
    tr_mesh *pm;
    mural_error e = { 0 };
    if (tr_mesh_create(m, &pm, &e) != 0) abort();
    tr_options o;
    tr_options_default(&o);
    o.method = method;
    o.integ = integ;
    o.step = step;
    o.stats = st;
    if (tr_render(pm, tf, v, &o, out, &e) != 0) {
        fprintf(stderr, "tr_render: %s\n", e.msg);
        abort();
    }
    tr_mesh_destroy(pm);
}

/* Largest channel difference between two images of the same size. */
static inline double fx_maxdiff(const image *a, const image *b)
{
    double d = 0;
    size_t n = 4 * (size_t)a->width * (size_t)a->height;
    for (size_t i = 0; i < n; i++) d = fmax(d, fabs((double)a->rgbaf[i] - b->rgbaf[i]));
    return d;
}

static inline double fx_sum_alpha(const image *a)
{
    double s = 0;
    for (size_t i = 0; i < (size_t)a->width * (size_t)a->height; i++) s += a->rgbaf[4 * i + 3];
    return s;
}

#endif
