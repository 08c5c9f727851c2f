/* Tests of the software rasterizer (render/raster/) and the shared vertex stage
 * (render/raster/shade.c): shared-edge coverage, tiles against the full frame, depth,
 * thread-count independence, degenerate input, near-plane clipping with perspective-correct
 * colour, a vertex at the eye (w = 0) and triangles through the eye,
 * culling.  Expected values come from independent double-precision geometry (point-in-polygon,
 * ray casting, the projection formula), never from the rasterizer itself. */
#include "render/raster/raster.h"
#include "render/scene/scenes.h"
#include "render/scene/load.h"
#include "core/mem.h"

#include <math.h>
#include <string.h>

#include "tests/test_main.h"

static unsigned long rng = 12345;
static double frand(void)          /* deterministic, [0,1) */
{
    rng = rng * 6364136223846793005UL + 1442695040888963407UL;
    return (double)((rng >> 11) & ((1UL << 53) - 1)) / (double)(1UL << 53);
}

/* An ortho camera where world (x, y) lands at window (x + W/2, H/2 - y): one unit a pixel. */
static void ortho_scene(scene *s, int w, int h)
{
    assert_int_equal(scenes_get("sphere", s), 0);
    s->nmeshes = 0;
    s->width = w;
    s->height = h;
    s->cam.eye = v3(0, 0, 10);
    s->cam.center = v3(0, 0, 0);
    s->cam.up = v3(0, 1, 0);
    s->cam.ortho = 1;
    s->cam.ortho_height = (float)h;
    s->cam.znear = 1;
    s->cam.zfar = 20;
}

static void add(scene *s, int cull, int shading)
{
    scene_mesh *m = &s->mesh[s->nmeshes++];
    memset(m, 0, sizeof *m);
    m->xform = mat4_identity();
    m->color[0] = 1; m->color[1] = 0.5f; m->color[2] = 0.25f; m->color[3] = 1;
    m->cull_back = cull;
    m->shading = shading;
}

static raster_stats last_stats;

static int draw(const scene *s, const mesh *m, const raster_opts *o, pool *p, img_rect tile,
                image *out)
{
    renderer_input in = { s, m, NULL, p, 0, { 0, 0, 0 }, { 0, 0, 0 }, NULL, 0, { 0, 0, 0 }, { 0, 0, 0 } };
    raster *r;
    mural_error e = { 0 };
    int rc = raster_create(&in, o, &r, &e);
    if (rc) return rc;
    rc = raster_render(r, &s->cam, s->width, s->height, tile, out, &e);
    raster_get_stats(r, &last_stats);
    raster_destroy(r);
    return rc;
}

static img_rect full(const scene *s) { img_rect r = { 0, 0, s->width, s->height }; return r; }

/* Signed distance-like test of point q against a counter-clockwise convex polygon: the
 * minimum over edges of the distance to the edge line (positive inside). */
static double poly_inside(const double (*p)[2], int n, double qx, double qy)
{
    double best = 1e300;
    for (int i = 0; i < n; i++) {
        const double *a = p[i], *b = p[(i + 1) % n];
        double ex = b[0] - a[0], ey = b[1] - a[1], len = sqrt(ex * ex + ey * ey);
        double d = (ex * (qy - a[1]) - ey * (qx - a[0])) / len;
        if (d < best) best = d;
    }
    return best;
}

/* Every pixel has count <= 1; pixels clearly inside the polygon have 1, clearly outside 0. */
static void check_once(const image *im, const double (*poly)[2], int n)
{
    long inside = 0;
    for (int y = 0; y < im->height; y++)
        for (int x = 0; x < im->width; x++) {
            int c = im->rgba8[4 * ((size_t)y * (size_t)im->width + (size_t)x)];
            double wx = x + 0.5 - im->width / 2.0, wy = im->height / 2.0 - (y + 0.5);
            double d = poly_inside(poly, n, wx, wy);
            if (c > 1) fail_msg("pixel %d,%d hit %d times", x, y, c);
            if (d > 0.01 && c != 1) fail_msg("gap at pixel %d,%d", x, y);
            if (d < -0.01 && c != 0) fail_msg("stray hit at pixel %d,%d", x, y);
            inside += c;
        }
    assert_true(inside > 100);
}

static void fan(double cx, double cy, int n, double jitter)
{
    scene s;
    ortho_scene(&s, 64, 64);
    add(&s, 0, SHADE_FLAT);
    mesh m;
    assert_int_equal(mesh_init(&m, (size_t)n + 1, (size_t)n, 0, 0), 0);
    double poly[64][2];
    m.pos[0] = (float)cx; m.pos[1] = (float)cy; m.pos[2] = 0;
    for (int k = 0; k < n; k++) {
        double a = 2 * 3.14159265358979 * (k + jitter * (frand() - 0.5)) / n;
        float x = (float)(cx + 25 * cos(a)), y = (float)(cy + 25 * sin(a));
        m.pos[3 * (k + 1)] = x; m.pos[3 * (k + 1) + 1] = y; m.pos[3 * (k + 1) + 2] = 0;
        poly[k][0] = x; poly[k][1] = y;
        m.tri[3 * k] = 0;
        m.tri[3 * k + 1] = (uint32_t)(k + 1);
        m.tri[3 * k + 2] = (uint32_t)((k + 1) % n + 1);
    }
    raster_opts o = { 16, 64, 1 };
    image im;
    assert_int_equal(draw(&s, &m, &o, NULL, full(&s), &im), 0);
    check_once(&im, (const double (*)[2])poly, n);
    image_fini(&im);
    mesh_fini(&m);
}

static void test_fan_coverage(void **state)
{
    (void)state;
    fan(0.5, 0.5, 8, 0.0);          /* centre on a pixel centre, axis-aligned spokes */
    fan(0.5, 0.5, 32, 0.0);
    for (int i = 0; i < 20; i++) fan(frand() * 4 - 2, frand() * 4 - 2, 5 + (int)(frand() * 40), 0.8);
}

static void test_grid_coverage(void **state)
{
    (void)state;
    for (int round = 0; round < 10; round++) {
        scene s;
        ortho_scene(&s, 64, 64);
        add(&s, 0, SHADE_FLAT);
        const int n = 10;
        double x0 = -25 + frand(), y0 = -25 + frand(), cell = 5.0;
        mesh m;
        assert_int_equal(mesh_init(&m, (size_t)(n + 1) * (n + 1), 2 * (size_t)n * n, 0, 0), 0);
        for (int j = 0; j <= n; j++)
            for (int i = 0; i <= n; i++) {
                double x = x0 + i * cell, y = y0 + j * cell;
                if (i > 0 && i < n) x += (frand() - 0.5) * 2.4;
                if (j > 0 && j < n) y += (frand() - 0.5) * 2.4;
                if (round == 0) { x = -24.5 + i * cell; y = -24.5 + j * cell; } /* edges on centres */
                float *p = m.pos + 3 * (j * (n + 1) + i);
                p[0] = (float)x; p[1] = (float)y; p[2] = 0;
            }
        size_t t = 0;
        for (int j = 0; j < n; j++)
            for (int i = 0; i < n; i++) {
                uint32_t a = (uint32_t)(j * (n + 1) + i), b = a + 1, c = a + (uint32_t)(n + 1),
                         d = c + 1;
                uint32_t q[6] = { a, b, d, a, d, c };
                if (frand() < 0.5) { uint32_t r[6] = { a, b, c, b, d, c }; memcpy(q, r, sizeof q); }
                memcpy(m.tri + 3 * t, q, sizeof q);
                t += 2;
            }
        double poly[4][2];
        for (int k = 0; k < 4; k++) {
            int i = (k == 1 || k == 2) ? n : 0, j = k >= 2 ? n : 0;
            poly[k][0] = m.pos[3 * (j * (n + 1) + i)];
            poly[k][1] = m.pos[3 * (j * (n + 1) + i) + 1];
        }
        raster_opts o = { 8, 64, 1 };
        image im;
        assert_int_equal(draw(&s, &m, &o, NULL, full(&s), &im), 0);
        check_once(&im, (const double (*)[2])poly, 4);
        image_fini(&im);
        mesh_fini(&m);
    }
}

/* The built-in mesh scene at a small odd size, its meshes loaded. */
typedef struct demo { scene s; mesh *m; } demo;
static void demo_load(demo *d, int w, int h)
{
    mural_error e = { 0 };
    assert_int_equal(scenes_get("mesh", &d->s), 0);
    d->s.width = w;
    d->s.height = h;
    assert_int_equal(load_meshes(&d->s, &d->m, &e), 0);
}

static int same_pixels(const image *a, const image *b)   /* b inside a, both placed */
{
    for (int y = 0; y < b->height; y++)
        for (int x = 0; x < b->width; x++) {
            size_t ia = (size_t)(y + b->y - a->y) * (size_t)a->width + (size_t)(x + b->x - a->x);
            size_t ib = (size_t)y * (size_t)b->width + (size_t)x;
            if (memcmp(a->rgba8 + 4 * ia, b->rgba8 + 4 * ib, 4) ||
                memcmp(&a->depth[ia], &b->depth[ib], sizeof(float)))
                return 0;
        }
    return 1;
}

static void test_tiles_match_full_frame(void **state)
{
    (void)state;
    demo d;
    demo_load(&d, 203, 157);
    image fullim;
    assert_int_equal(draw(&d.s, d.m, NULL, NULL, full(&d.s), &fullim), 0);
    assert_false(rect_empty(image_active_rect(&fullim)));
    for (int i = 0; i < 40; i++) {
        img_rect t;
        t.w = 1 + (int)(frand() * 120);
        t.h = 1 + (int)(frand() * 100);
        t.x = (int)(frand() * (d.s.width - t.w + 1));
        t.y = (int)(frand() * (d.s.height - t.h + 1));
        image tim;
        raster_opts o = { 8 + 8 * (int)(frand() * 8), 64 + (int)(frand() * 2000), 0 };
        assert_int_equal(draw(&d.s, d.m, &o, NULL, t, &tim), 0);
        assert_int_equal(tim.x, t.x);
        assert_int_equal(tim.y, t.y);
        assert_true(same_pixels(&fullim, &tim));
        image_fini(&tim);
    }
    image_fini(&fullim);
    load_free_meshes(d.m, d.s.nmeshes);
}

static void test_threads_identical(void **state)
{
    (void)state;
    demo d;
    demo_load(&d, 160, 120);
    image ref;
    raster_opts o = { 16, 64, 0 };       /* many chunks and batches */
    assert_int_equal(draw(&d.s, d.m, &o, NULL, full(&d.s), &ref), 0);
    for (int n = 1; n <= 4; n++) {
        pool *p;
        assert_int_equal(pool_create(n, &p), 0);
        for (int rep = 0; rep < 2; rep++) {
            image im;
            assert_int_equal(draw(&d.s, d.m, rep ? NULL : &o, p, full(&d.s), &im), 0);
            assert_true(same_pixels(&ref, &im));
            image_fini(&im);
        }
        pool_destroy(p);
    }
    image_fini(&ref);
    load_free_meshes(d.m, d.s.nmeshes);
}

/* Sort-last: the triangles split at random between two "nodes" that hold the whole vertex
 * arrays, each rendered alone, then depth-composited (nearer wins, smaller colour on ties)
 * give the one-node image bit for bit.  The bunny (no normals in the file) checks that normals come
 * from the whole mesh. */
static void split_check(scene *s, mesh *m)
{
    mesh part[2][SCENE_MAX_MESHES];
    for (int i = 0; i < s->nmeshes; i++)
        for (int n = 0; n < 2; n++) {
            part[n][i] = m[i];
            part[n][i].tri = test_malloc(3 * m[i].ntris * sizeof(uint32_t) + 4);
            part[n][i].ntris = 0;
        }
    for (int i = 0; i < s->nmeshes; i++)
        for (size_t t = 0; t < m[i].ntris; t++) {
            mesh *d = &part[frand() < 0.5 ? 0 : 1][i];
            memcpy(d->tri + 3 * d->ntris++, m[i].tri + 3 * t, 3 * sizeof(uint32_t));
        }
    image one, im[2];
    assert_int_equal(draw(s, m, NULL, NULL, full(s), &one), 0);
    assert_int_equal(draw(s, part[0], NULL, NULL, full(s), &im[0]), 0);
    assert_int_equal(draw(s, part[1], NULL, NULL, full(s), &im[1]), 0);
    for (long i = 0; i < (long)s->width * s->height; i++) {
        /* nearer wins; equal depths: the smaller colour bytes (the tie rule) */
        int w = im[1].depth[i] < im[0].depth[i] ||
                (im[1].depth[i] == im[0].depth[i] &&
                 memcmp(im[1].rgba8 + 4 * i, im[0].rgba8 + 4 * i, 4) < 0);
        assert_memory_equal(one.rgba8 + 4 * i, im[w].rgba8 + 4 * i, 4);
        assert_true(one.depth[i] == im[w].depth[i]);
    }
    for (int n = 0; n < 2; n++) {
        image_fini(&im[n]);
        for (int i = 0; i < s->nmeshes; i++) test_free(part[n][i].tri);
    }
    image_fini(&one);
}

static void test_sort_last_split(void **state)
{
    (void)state;
    demo d;
    demo_load(&d, 192, 144);
    split_check(&d.s, d.m);
    load_free_meshes(d.m, d.s.nmeshes);
    scene s;
    mesh *m;
    mural_error e = { 0 };
    assert_int_equal(scene_load("scenes/bunny.scene", &s, &e), 0);
    s.width = 160;
    s.height = 120;
    assert_int_equal(load_meshes(&s, &m, &e), 0);
    assert_non_null(m[0].nrm);                      /* computed from the whole mesh */
    split_check(&s, m);
    load_free_meshes(m, s.nmeshes);
}

/* Perspective camera at the origin looking down -z, 90 degree fov, square frame. */
static void persp_scene(scene *s, int size, float n, float f)
{
    ortho_scene(s, size, size);
    s->cam.eye = v3(0, 0, 0);
    s->cam.center = v3(0, 0, -1);
    s->cam.ortho = 0;
    s->cam.fovy_deg = 90;
    s->cam.znear = n;
    s->cam.zfar = f;
    s->ambient = 1.0f;        /* unlit colour = base colour */
    s->nlights = 0;
}

static double window_depth(double ze, double n, double f)
{
    double zc = (f + n) / (n - f) * ze + 2 * f * n / (n - f), w = -ze;
    return (zc / w + 1) / 2;
}

static void quad(mesh *m, size_t v, size_t t, double x0, double y0, double x1, double y1, double z)
{
    float *p = m->pos + 3 * v;
    double c[4][2] = { { x0, y0 }, { x1, y0 }, { x1, y1 }, { x0, y1 } };
    for (int k = 0; k < 4; k++) { p[3 * k] = (float)c[k][0]; p[3 * k + 1] = (float)c[k][1]; p[3 * k + 2] = (float)z; }
    uint32_t b = (uint32_t)v, q[6] = { b, b + 1, b + 2, b, b + 2, b + 3 };
    memcpy(m->tri + 3 * t, q, sizeof q);
}

static void test_depth(void **state)
{
    (void)state;
    for (int order = 0; order < 2; order++) {
        scene s;
        persp_scene(&s, 64, 0.5f, 10.0f);
        add(&s, 0, SHADE_FLAT);
        add(&s, 0, SHADE_FLAT);
        s.mesh[order].color[0] = 1; s.mesh[order].color[1] = 0; s.mesh[order].color[2] = 0;
        s.mesh[1 - order].color[0] = 0; s.mesh[1 - order].color[1] = 1; s.mesh[1 - order].color[2] = 0;
        mesh m[2];
        assert_int_equal(mesh_init(&m[0], 4, 2, 0, 0), 0);
        assert_int_equal(mesh_init(&m[1], 4, 2, 0, 0), 0);
        /* mesh `order` (red) at z = -2 covering the left half; the other (green) at z = -3 */
        quad(&m[order], 0, 0, -4, -4, 0, 4, -2);
        quad(&m[1 - order], 0, 0, -6, -6, 6, 6, -3);
        image im;
        assert_int_equal(draw(&s, m, NULL, NULL, full(&s), &im), 0);
        double dr = window_depth(-2, 0.5, 10), dg = window_depth(-3, 0.5, 10);
        size_t left = 32 * 64 + 10, right = 32 * 64 + 50;
        assert_int_equal(im.rgba8[4 * left], 255);
        assert_int_equal(im.rgba8[4 * left + 1], 0);
        assert_int_equal(im.rgba8[4 * right + 1], 255);
        assert_int_equal(im.rgba8[4 * right], 0);
        assert_true(fabs(im.depth[left] - dr) < 1e-6);
        assert_true(fabs(im.depth[right] - dg) < 1e-6);
        assert_int_equal(im.rgba8[4 * left + 3], 255);
        /* the red quad covers columns 0..31 (its edge x = 0 maps to window x = 32, between
         * pixel centres), the green one every pixel: 2048 + 4096 fragments */
        assert_true(last_stats.tris_in == 4 && last_stats.tris_setup >= 4);
        assert_true(last_stats.fragments == 2048 + 4096);
        image_fini(&im);
        mesh_fini(&m[0]);
        mesh_fini(&m[1]);
    }
}

/* Triangle a, b, c (world, camera at origin looking down -z) rendered; compared against a
 * ray cast per pixel centre in double: coverage, depth and perspective-correct colour. */
static void ray_check(const double P[3][3], int size, float n, float f, int *covered)
{
    scene s;
    persp_scene(&s, size, n, f);
    add(&s, 0, SHADE_GOURAUD);
    mesh m;
    assert_int_equal(mesh_init(&m, 3, 1, 1, 1), 0);
    const uint8_t col[3][4] = { { 255, 0, 0, 255 }, { 0, 255, 0, 255 }, { 0, 0, 255, 255 } };
    for (int k = 0; k < 3; k++) {
        for (int q = 0; q < 3; q++) m.pos[3 * k + q] = (float)P[k][q];
        m.nrm[3 * k] = 0; m.nrm[3 * k + 1] = 0; m.nrm[3 * k + 2] = 1;
        memcpy(m.col + 4 * k, col[k], 4);
        m.tri[k] = (uint32_t)k;
    }
    image im;
    assert_int_equal(draw(&s, &m, NULL, NULL, full(&s), &im), 0);
    int mism = 0, cov = 0;
    for (int y = 0; y < size; y++)
        for (int x = 0; x < size; x++) {
            /* ray direction through the pixel centre (fov 90: ndc = eye-space x / -z) */
            double nx = (x + 0.5) / size * 2 - 1, ny = 1 - (y + 0.5) / size * 2;
            double d[3] = { nx, ny, -1 };
            /* Moller-Trumbore */
            double e1[3], e2[3], pv[3], tv[3], qv[3];
            for (int q = 0; q < 3; q++) { e1[q] = P[1][q] - P[0][q]; e2[q] = P[2][q] - P[0][q]; tv[q] = -P[0][q]; }
            pv[0] = d[1] * e2[2] - d[2] * e2[1]; pv[1] = d[2] * e2[0] - d[0] * e2[2]; pv[2] = d[0] * e2[1] - d[1] * e2[0];
            double det = e1[0] * pv[0] + e1[1] * pv[1] + e1[2] * pv[2];
            double u = (tv[0] * pv[0] + tv[1] * pv[1] + tv[2] * pv[2]) / det;
            qv[0] = tv[1] * e1[2] - tv[2] * e1[1]; qv[1] = tv[2] * e1[0] - tv[0] * e1[2]; qv[2] = tv[0] * e1[1] - tv[1] * e1[0];
            double v = (d[0] * qv[0] + d[1] * qv[1] + d[2] * qv[2]) / det;
            double t = (e2[0] * qv[0] + e2[1] * qv[1] + e2[2] * qv[2]) / det;   /* ze = -t */
            double margin = fmin(u, fmin(v, 1 - u - v));
            int in = margin >= 0 && t >= n && t <= f;
            int sure = fabs(margin) > 1e-3 && fabs(t - n) > 1e-3 && fabs(t - f) > 1e-3;
            size_t i = (size_t)y * (size_t)size + (size_t)x;
            int got = im.depth[i] < 1.0f;
            if (!sure) continue;
            if (got != in) { mism++; continue; }
            if (!in) {
                assert_int_equal(im.rgba8[4 * i + 3], 0);
                continue;
            }
            cov++;
            /* vertices snap to 1/256 pixel, which shifts a steep depth plane a little */
            assert_true(fabs(im.depth[i] - window_depth(-t, n, f)) < 1e-4);
            double w[3] = { 1 - u - v, u, v };
            for (int c = 0; c < 3; c++)
                assert_true(fabs(im.rgba8[4 * i + c] - 255.0 * w[c]) <= 2.0);
        }
    assert_int_equal(mism, 0);
    *covered = cov;
    image_fini(&im);
    mesh_fini(&m);
}

static void test_perspective_interpolation(void **state)
{
    (void)state;
    const double P[3][3] = { { -3, -2, -2 }, { 2, -1, -8 }, { 0, 3, -4 } };
    int cov;
    ray_check(P, 96, 0.5f, 20.0f, &cov);
    assert_true(cov > 500);
}

static void test_near_clipping(void **state)
{
    (void)state;
    /* one vertex behind the eye, two in front: the visible part is a quadrilateral */
    const double P[3][3] = { { -2, -1, -3 }, { 2, -1, -3 }, { 0, 0.5, 4 } };
    int cov;
    ray_check(P, 96, 0.5f, 20.0f, &cov);
    assert_true(cov > 300);
    /* crossing the far plane */
    const double Q[3][3] = { { -2, -2, -5 }, { 2, -2, -5 }, { 0, 2, -40 } };
    ray_check(Q, 64, 0.5f, 20.0f, &cov);
    assert_true(cov > 100);
}

/* Renders the given triangles (camera at the origin looking down -z, fov 90, 64 x 64) and
 * returns the number of pixels drawn (depth < 1); every depth and colour must be finite and
 * every drawn pixel opaque. */
static int draw_tris(const float *pos, int ntris, image *im)
{
    scene s;
    persp_scene(&s, 64, 0.5f, 20.0f);
    add(&s, 0, SHADE_GOURAUD);
    mesh m;
    assert_int_equal(mesh_init(&m, (size_t)ntris * 3, (size_t)ntris, 0, 0), 0);
    memcpy(m.pos, pos, (size_t)ntris * 9 * sizeof(float));
    for (int i = 0; i < 3 * ntris; i++) m.tri[i] = (uint32_t)i;
    assert_int_equal(mesh_compute_normals(&m), 0);
    assert_int_equal(draw(&s, &m, NULL, NULL, full(&s), im), 0);
    mesh_fini(&m);
    int drawn = 0;
    for (size_t i = 0; i < 64 * 64; i++) {
        assert_true(im->depth[i] >= 0.0f && im->depth[i] <= 1.0f);   /* also no NaN */
        if (im->depth[i] < 1.0f) {
            drawn++;
            assert_int_equal(im->rgba8[4 * i + 3], 255);
        } else {
            assert_int_equal(im->rgba8[4 * i + 3], 0);
        }
    }
    return drawn;
}

/* Issue 14 item 11: a vertex exactly at the eye (clip w = 0) and triangles whose plane holds
 * the eye.  Every point of such a triangle lies on a ray through the eye, so its image has no
 * area: the analytic answer is that it covers no pixel.  Near clipping must not turn the
 * w = 0 vertex into a division by zero, NaN or a huge sliver, and it must leave the pixels of
 * an ordinary triangle in the same mesh bit-identical. */
static void test_eye_vertex(void **state)
{
    (void)state;
    const float ref[9] = { -1, -1, -2, 1, -1, -2, 0, 1, -2 };   /* ordinary, facing the eye */
    image want, im;
    int nref = draw_tris(ref, 1, &want);
    assert_true(nref > 300);
    const float eye_tris[][9] = {
        { 0, 0, 0, -1, -1, -3, 1, -1, -3 },        /* vertex at the eye, two in front */
        { 0, 0, 0, 1, -1, -3, -1, -1, -3 },        /* the same, other winding */
        { -1, 1, 3, 0, 0, 0, 1, 1, 3 },            /* vertex at the eye, two behind */
        { 0, 0, 0, 0, 0, 0, 2, 1, -4 },            /* two vertices at the eye */
        { 0, 0, 0, 0, 0, 0, 0, 0, 0 },             /* all three */
        { -2, 0, 2, 2, 0, 2, 0, 0, -5 },           /* plane y = 0 through the eye, eye inside */
        { -3, -3, -3, 3, 3, 3, 3, 3, -9 },         /* plane x = y, eye inside, crosses w = 0 */
        { 5, 0, -1, -5, 0, 1, 0, 0, -19 },         /* plane y = 0, the eye on an edge */
    };
    const int ncase = (int)(sizeof eye_tris / sizeof eye_tris[0]);
    for (int c = 0; c < ncase; c++) {
        assert_int_equal(draw_tris(eye_tris[c], 1, &im), 0);
        image_fini(&im);
        /* next to the ordinary triangle the result is exactly the ordinary triangle */
        float both[18];
        memcpy(both, eye_tris[c], sizeof eye_tris[c]);
        memcpy(both + 9, ref, sizeof ref);
        assert_int_equal(draw_tris(both, 2, &im), nref);
        assert_memory_equal(im.rgba8, want.rgba8, 64 * 64 * 4);
        assert_memory_equal(im.depth, want.depth, 64 * 64 * sizeof(float));
        image_fini(&im);
    }
    image_fini(&want);
    /* A vertex in the eye's plane but off the eye (w = 0, a point at infinity in the image)
     * and triangles reaching behind the eye: coverage, depth and colour against a ray cast. */
    int cov;
    const double A[3][3] = { { 3, -1, 0 }, { -2, -1, -4 }, { 2, -1.5, -4 } };
    ray_check(A, 64, 0.5f, 20.0f, &cov);
    assert_true(cov > 100);
    const double B[3][3] = { { -4, -1, 2 }, { 4, -1, 2 }, { 0, -1, -15 } };   /* floor under
                                                                                the eye */
    ray_check(B, 64, 0.5f, 20.0f, &cov);
    assert_true(cov > 300);
    const double C[3][3] = { { -3, -2, 6 }, { 3, 2, 6 }, { 0.5, 0.5, -2 } };   /* two behind */
    ray_check(C, 64, 0.5f, 20.0f, &cov);
    assert_true(cov > 20);
}

/* Depth ties (doc/renderers.md): a triangle drawn twice in two colours, in either order and
 * in two meshes, leaves the smaller colour (bytes r, g, b, a in order), never the first or
 * last drawn; so do coplanar triangles triangulated the other way where depths are equal. */
static void test_depth_ties(void **state)
{
    (void)state;
    image im[2];
    for (int order = 0; order < 2; order++) {
        /* A: colour (200, 10, 10), one diagonal; B: colour (10, 200, 10), the other
         * diagonal; drawn A then B, or B then A */
        scene s;
        persp_scene(&s, 48, 0.5f, 10.0f);
        add(&s, 0, SHADE_FLAT);
        add(&s, 0, SHADE_FLAT);
        mesh m[2];
        for (int k = 0; k < 2; k++) {
            int isb = k != order;       /* order 0: m[0] = A; order 1: m[0] = B */
            s.mesh[k].color[0] = (isb ? 10.0f : 200.0f) / 255;
            s.mesh[k].color[1] = (isb ? 200.0f : 10.0f) / 255;
            s.mesh[k].color[2] = 10.0f / 255;
            assert_int_equal(mesh_init(&m[k], 4, 2, 0, 0), 0);
            quad(&m[k], 0, 0, -1, -1, 1, 1, -2);          /* the same square, z = -2 */
            if (isb) {
                uint32_t other[6] = { 0, 1, 3, 1, 2, 3 };
                memcpy(m[k].tri, other, sizeof other);
            }
        }
        assert_int_equal(draw(&s, m, NULL, NULL, full(&s), &im[order]), 0);
        mesh_fini(&m[0]);
        mesh_fini(&m[1]);
    }
    assert_memory_equal(im[0].rgba8, im[1].rgba8, 48 * 48 * 4);
    assert_memory_equal(im[0].depth, im[1].depth, 48 * 48 * sizeof(float));
    long ties = 0, drawn = 0;
    for (size_t i = 0; i < 48 * 48; i++) {
        if (!(im[0].depth[i] < 1.0f)) continue;
        drawn++;
        const uint8_t *c = im[0].rgba8 + 4 * i;
        ties += c[0] == 10 && c[1] == 200;                /* the smaller colour */
        assert_true((c[0] == 10 && c[1] == 200) || (c[0] == 200 && c[1] == 10));
    }
    print_message("depth ties: %ld of %ld drawn pixels tie and take the smaller colour\n",
                  ties, drawn);
    assert_true(drawn > 200 && ties > drawn / 2);
    image_fini(&im[0]);
    image_fini(&im[1]);
}

static void test_culling(void **state)
{
    (void)state;
    scene s;
    ortho_scene(&s, 32, 32);
    add(&s, 1, SHADE_FLAT);
    mesh m;
    assert_int_equal(mesh_init(&m, 3, 1, 0, 0), 0);
    const float ccw[9] = { -10, -10, 0, 10, -10, 0, 0, 10, 0 };
    memcpy(m.pos, ccw, sizeof ccw);
    m.tri[0] = 0; m.tri[1] = 1; m.tri[2] = 2;
    image im;
    assert_int_equal(draw(&s, &m, NULL, NULL, full(&s), &im), 0);
    assert_false(rect_empty(image_active_rect(&im)));
    image_fini(&im);
    m.tri[1] = 2; m.tri[2] = 1;                   /* clockwise: a back face */
    assert_int_equal(draw(&s, &m, NULL, NULL, full(&s), &im), 0);
    assert_true(rect_empty(image_active_rect(&im)));
    image_fini(&im);
    s.mesh[0].cull_back = 0;
    assert_int_equal(draw(&s, &m, NULL, NULL, full(&s), &im), 0);
    assert_false(rect_empty(image_active_rect(&im)));
    image_fini(&im);
    mesh_fini(&m);
}

static void expect_clear(const float *pos, int ntri)
{
    scene s;
    persp_scene(&s, 48, 0.5f, 20.0f);
    add(&s, 0, SHADE_FLAT);
    mesh m;
    assert_int_equal(mesh_init(&m, 3 * (size_t)ntri, (size_t)ntri, 0, 0), 0);
    memcpy(m.pos, pos, 9 * sizeof(float) * (size_t)ntri);
    for (int i = 0; i < 3 * ntri; i++) m.tri[i] = (uint32_t)i;
    image im;
    assert_int_equal(draw(&s, &m, NULL, NULL, full(&s), &im), 0);
    for (int i = 0; i < 48 * 48; i++) {
        assert_int_equal(im.depth[i], 1.0f);
        assert_int_equal(im.rgba8[4 * i] | im.rgba8[4 * i + 1] | im.rgba8[4 * i + 2] | im.rgba8[4 * i + 3], 0);
    }
    image_fini(&im);
    mesh_fini(&m);
}

static void test_degenerate(void **state)
{
    (void)state;
    float nan = NAN, inf = INFINITY;
    const float zero_area[9] = { -1, -1, -3, 1, 1, -3, 0.5f, 0.5f, -3 };   /* collinear */
    const float point[9] = { 0.1f, 0.1f, -3, 0.1f, 0.1f, -3, 0.1f, 0.1f, -3 };
    const float nans[9] = { nan, 0, -3, 1, 0, -3, 0, 1, -3 };
    const float infs[9] = { -1, -1, -3, inf, 0, -3, 0, 1, -3 };
    const float behind[9] = { -1, -1, 3, 1, -1, 3, 0, 1, 3 };
    const float beyond[9] = { -1, -1, -30, 1, -1, -30, 0, 1, -30 };
    const float huge_off[9] = { 1e30f, 1e30f, -3, 2e30f, 1e30f, -3, 1e30f, 2e30f, -3 };
    const float sliver_off[9] = { -1e30f, 5, -3, 1e30f, 5.0001f, -3, 1e30f, 5, -3 };
    expect_clear(zero_area, 1);
    expect_clear(point, 1);
    expect_clear(nans, 1);
    expect_clear(infs, 1);
    expect_clear(behind, 1);
    expect_clear(beyond, 1);
    expect_clear(huge_off, 1);
    expect_clear(sliver_off, 1);

    /* a huge wedge from the centre to x = 1e30 between y = 0 and y ~ 1 (world, z = -3):
     * only pixels whose ray hits that wedge may be drawn */
    scene s;
    persp_scene(&s, 64, 0.5f, 20.0f);
    add(&s, 0, SHADE_FLAT);
    mesh m;
    assert_int_equal(mesh_init(&m, 3, 1, 0, 0), 0);
    const float wedge[9] = { 0, 0, -3, 1e30f, 0, -3, 0, 1, -3 };
    memcpy(m.pos, wedge, sizeof wedge);
    m.tri[0] = 0; m.tri[1] = 1; m.tri[2] = 2;
    image im;
    assert_int_equal(draw(&s, &m, NULL, NULL, full(&s), &im), 0);
    int drawn = 0;
    for (int y = 0; y < 64; y++)
        for (int x = 0; x < 64; x++) {
            double wx = ((x + 0.5) / 32 - 1) * 3, wy = (1 - (y + 0.5) / 32) * 3;
            int got = im.depth[(size_t)y * 64 + (size_t)x] < 1.0f;
            drawn += got;
            if (wx < -0.05 || wy < -0.05 || wy > 1.05) assert_false(got);
            if (wx > 0.05 && wy > 0.05 && wy < 0.95) assert_true(got);
        }
    assert_true(drawn > 50);
    image_fini(&im);
    mesh_fini(&m);
}

static void test_bad_args(void **state)
{
    (void)state;
    scene s;
    ortho_scene(&s, 32, 32);
    add(&s, 0, SHADE_FLAT);
    mesh m;
    assert_int_equal(mesh_init(&m, 3, 1, 0, 0), 0);
    memset(m.pos, 0, 9 * sizeof(float));
    m.tri[0] = 0; m.tri[1] = 1; m.tri[2] = 3;             /* index out of range */
    image im;
    assert_int_equal(draw(&s, &m, NULL, NULL, full(&s), &im), MURAL_EFORMAT);
    m.tri[2] = 2;
    img_rect bad = { 30, 0, 5, 5 };
    assert_int_equal(draw(&s, &m, NULL, NULL, bad, &im), MURAL_EINVAL);
    raster_opts o = { 3, 0, 0 };
    assert_int_equal(draw(&s, &m, &o, NULL, full(&s), &im), MURAL_EINVAL);
    s.cam.znear = -1;
    assert_int_equal(draw(&s, &m, NULL, NULL, full(&s), &im), MURAL_EINVAL);
    mesh_fini(&m);
}

static void test_alloc_failure(void **state)
{
    (void)state;
    demo d;
    demo_load(&d, 64, 48);
    image want;
    assert_int_equal(draw(&d.s, d.m, NULL, NULL, full(&d.s), &want), 0);
    /* Allocation k fails: ENOMEM with no image, or (once k passes the allocations the render
     * needs, about 60) success with the unchanged frame.  Both outcomes must occur. */
    int failures = 0, successes = 0;
    for (long k = 0; k < 4000; k += 1 + k / 4) {
        image im;
        memset(&im, 0, sizeof im);
        mem_fail_after(k);
        int rc = draw(&d.s, d.m, NULL, NULL, full(&d.s), &im);
        mem_fail_after(-1);
        if (rc == 0) {
            successes++;
            assert_memory_equal(im.rgba8, want.rgba8, (size_t)64 * 48 * 4);
            assert_memory_equal(im.depth, want.depth, (size_t)64 * 48 * sizeof(float));
            image_fini(&im);
        } else {
            assert_int_equal(rc, MURAL_ENOMEM);
            assert_null(im.rgba8);
            failures++;
        }
    }
    assert_true(failures > 0 && successes > 0);
    image_fini(&want);
    load_free_meshes(d.m, d.s.nmeshes);
}

int main(int argc, char **argv)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_fan_coverage),
        cmocka_unit_test(test_grid_coverage),
        cmocka_unit_test(test_tiles_match_full_frame),
        cmocka_unit_test(test_threads_identical),
        cmocka_unit_test(test_sort_last_split),
        cmocka_unit_test(test_depth),
        cmocka_unit_test(test_perspective_interpolation),
        cmocka_unit_test(test_near_clipping),
        cmocka_unit_test(test_eye_vertex),
        cmocka_unit_test(test_depth_ties),
        cmocka_unit_test(test_culling),
        cmocka_unit_test(test_degenerate),
        cmocka_unit_test(test_bad_args),
        cmocka_unit_test(test_alloc_failure),
    };
    if (argc > 1) cmocka_set_test_filter(argv[1]);
    return cmocka_run_group_tests_name("raster", tests, NULL, NULL);
}
