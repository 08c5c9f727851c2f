/* The mixed renderer (render/volume/mixed.c): opaque meshes inside a volume.
 *
 * Analytic: a homogeneous slab (builtin:slab, z in [-0.5, 0.5], constant colour and opacity)
 * with an opaque quad (a flattened builtin:cube) at a known depth, seen orthographically
 * down -z: the ray takes the lattice samples in front of the quad only, so the pixel is
 * c A + (1 - A) m with A = 1 - (1 - a')^N, N the number of lattice samples between the slab's
 * front face and the quad (counted here with the caster's rule), a' the step-corrected
 * opacity; and, within one sample's opacity, the continuous 1 - (1 - a)^(L / tf_unit) for the
 * path length L in front of the quad.  Perspective: off-axis pixels through the quad, path
 * length over the cosine.  Then: pixels without a surface are the volume renderer's bit for
 * bit, pixels without volume the rasterizer's; tiles and thread counts change no bit; a
 * sort-last split of the scene into kd boxes (fragments clipped to each box) composited over
 * in visibility order gives the whole image; a share without volume content draws its
 * clipped surfaces alone; a scene with a mesh and a volume defaults to this renderer. */
#include "tests/test_main.h"
#include "render/scene/job.h"
#include "render/scene/scenes.h"
#include "render/scene/loadvol.h"
#include "render/volume/mixed.h"
#include "render/volume/volume.h"
#include "render/partition/partition.h"
#include "core/mem.h"

#include <math.h>
#include <stdlib.h>
#include <stdio.h>
#include <string.h>

#define SLAB_C0 0.8
#define SLAB_C1 0.4
#define SLAB_C2 0.2
#define SLAB_A 0.05
#define QUAD_R 0.2f
#define QUAD_G 0.6f
#define QUAD_B 0.9f

/* Slab plus a quad whose front face is at z = zq; orthographic (ortho 1) or perspective. */
static void slab_scene(double zq, int ortho, const char *extra, scene *s)
{
    char text[2048];
    snprintf(text, sizeof text,
             "image 32 32\n"
             "eye 0 0 3\ncenter 0 0 0\nup 0 1 0\n%s\nnear 0.1\nfar 10\n"
             "ambient 1\nlight none\n"
             "mesh builtin:cube\n  scale 20 20 0.01\n  translate 0 0 %.17g\n"
             "  color %g %g %g\n  shading flat\n"
             "volume builtin:slab\n  tf 0 %g %g %g %g\n  tf 1 %g %g %g %g\n  tf_unit 0.1\n%s",
             ortho ? "ortho 2" : "fov 30", zq - 0.005, QUAD_R, QUAD_G, QUAD_B, SLAB_C0,
             SLAB_C1, SLAB_C2, SLAB_A, SLAB_C0, SLAB_C1, SLAB_C2, SLAB_A, extra);
    mural_error e = { 0 };
    int rc = scene_parse(text, strlen(text), "slab", s, &e);
    if (rc) fail_msg("scene: %s", e.msg);
}

static void render_job(const scene *s, const char *rname, int threads, img_rect tile,
                       image *out)
{
    job_opts o;
    memset(&o, 0, sizeof o);
    o.renderer = rname;
    o.threads = threads;
    job *j;
    mural_error e = { 0 };
    if (job_open(s, &o, &j, &e)) fail_msg("job_open: %s", e.msg);
    if (tile.w == 0) { tile.w = s->width; tile.h = s->height; }
    if (job_render(j, 0, tile, out, &e)) fail_msg("job_render: %s", e.msg);
    job_close(j);
}

static const img_rect FULL = { 0, 0, 0, 0 };

static float q8(float v) { return (float)(uint8_t)(v * 255.0f + 0.5f) / 255.0f; }

/* The lattice samples an orthographic ray from the eye plane z = 3 takes in the slab's
 * region z in [-0.5, 0.5) in front of the surface at zq (the caster's rule in double). */
static int lattice_count(double dt, double zq)
{
    int n = 0;
    for (long k = 0; k * dt < 10; k++) {
        double t = k * dt, z = 3.0 - t;
        if (z >= -0.5 && z < 0.5 && t < 3.0 - zq) n++;
    }
    return n;
}

/* m: the rasterizer's colour of the quad at the pixel */
static void expect_pixel(const image *im, const image *ras, int x, int y, double A,
                         const char *what)
{
    size_t i = (size_t)y * (size_t)im->width + (size_t)x;
    const float *p = im->rgbaf + 4 * i;
    double m[3], c[3] = { SLAB_C0, SLAB_C1, SLAB_C2 }, base[3] = { QUAD_R, QUAD_G, QUAD_B };
    assert_int_equal(ras->rgba8[4 * i + 3], 255);
    for (int q = 0; q < 3; q++) {
        m[q] = ras->rgba8[4 * i + (size_t)q] / 255.0;
        assert_true(fabs(m[q] - base[q]) < 1.5 / 255);
    }
    for (int q = 0; q < 3; q++) {
        double want = c[q] * A + (1.0 - A) * m[q];
        if (fabs(p[q] - want) > 2e-5)
            fail_msg("%s: channel %d is %.7f, closed form %.7f (A %.6f)", what, q, p[q], want, A);
    }
    if (fabs(p[3] - 1.0) > 1e-6) fail_msg("%s: alpha %.7f, not 1", what, p[3]);
}

static void test_slab_quad_ortho(void **state)
{
    (void)state;
    const double zqs[] = { 0.8, 0.27, 0.03, -0.2, -0.43, -1.0 };
    for (size_t i = 0; i < sizeof zqs / sizeof *zqs; i++) {
        double zq = zqs[i];
        for (int ref = 0; ref < 2; ref++) {
            scene s;
            slab_scene(zq, 1, ref ? "  reference on\n" : "", &s);
            image im, ras;
            render_job(&s, "mixed", 1, FULL, &im);
            render_job(&s, "raster", 1, FULL, &ras);
            assert_true(im.planes & IMG_RGBAF);
            /* default steps: half (fast) or an eighth (reference) of the smallest spacing */
            double dt = ref ? 0.125 / 8 : 0.125 / 2;
            double ap = 1.0 - pow(1.0 - SLAB_A, dt / 0.1);
            int n = lattice_count(dt, zq);
            double A = 1.0 - pow(1.0 - ap, n);
            char what[96];
            snprintf(what, sizeof what, "quad at z = %g, %s, %d samples", zq,
                     ref ? "reference" : "fast", n);
            for (int y = 4; y < 32; y += 9)
                for (int x = 3; x < 32; x += 9) expect_pixel(&im, &ras, x, y, A, what);
            /* the continuous law, within one sample of the lattice */
            double L = zq > 0.5 ? 0 : zq < -0.5 ? 1.0 : 0.5 - zq;
            double Ac = 1.0 - pow(1.0 - SLAB_A, L / 0.1);
            assert_true(fabs(A - Ac) <= ap + 1e-9);
            image_fini(&im);
            image_fini(&ras);
        }
    }
}

/* Perspective from (0,0,3): the ray through pixel x of row 16 crosses the slab front at
 * z = 0.5 and meets the quad at zq; path length (0.5 - zq) / cos.  Reference mode, compared
 * with the continuous law within a sample's opacity (the lattice starts at the eye). */
static void test_slab_quad_perspective(void **state)
{
    (void)state;
    const double zq = -0.1;
    scene s;
    slab_scene(zq, 0, "  reference on\n", &s);
    image im;
    render_job(&s, "mixed", 2, FULL, &im);
    double dt = 0.125 / 8, ap = 1.0 - pow(1.0 - SLAB_A, dt / 0.1);
    double th = tan(30.0 * 3.14159265358979323846 / 360.0);
    for (int x = 16; x < 32; x += 5) {
        double nx = 2.0 * (x + 0.5) / 32 - 1.0, ny = 1.0 - 2.0 * (16 + 0.5) / 32;
        double len = sqrt(1 + nx * th * nx * th + ny * th * ny * th);
        double A = 1.0 - pow(1.0 - SLAB_A, (0.5 - zq) * len / 0.1);
        const float *p = im.rgbaf + 4 * ((size_t)16 * 32 + (size_t)x);
        double want = SLAB_C0 * A + (1.0 - A) * q8(QUAD_R);
        double tol = ap * fabs(SLAB_C0 - q8(QUAD_R)) + 1e-5;
        if (fabs(p[0] - want) > tol)
            fail_msg("pixel %d: red %.6f, closed form %.6f (tolerance %.6f)", x, p[0], want, tol);
        assert_true(fabs(p[3] - 1.0) < 1e-6);
    }
    image_fini(&im);
}

/* A perspective scene where the mesh and the volume overlap only in part. */
static const char *blob_text =
    "image 64 48\neye 0.8 0.9 3.6\nfov 40\n"
    "mesh builtin:sphere\n  scale 0.45\n  color 0.9 0.3 0.2\n"
    "mesh builtin:cube\n  scale 0.4\n  translate 1.1 -0.6 0.3\n  color 0.3 0.8 0.3\n  shading flat\n"
    "volume builtin:blobs\n  tf 0 0 0 0 0\n  tf 0.2 0.9 0.4 0.1 0\n  tf 0.4 0.2 0.5 1 0.3\n"
    "  tf 1 1 1 1 0.9\n";

static void blob_scene(scene *s)
{
    mural_error e = { 0 };
    if (scene_parse(blob_text, strlen(blob_text), "blobs", s, &e)) fail_msg("scene: %s", e.msg);
}

static void test_parts_match_renderers(void **state)
{
    (void)state;
    scene s;
    blob_scene(&s);
    image mx, ms, vol;
    render_job(&s, "mixed", 2, FULL, &mx);
    render_job(&s, "raster", 2, FULL, &ms);
    render_job(&s, "volume", 2, FULL, &vol);
    int nsurf = 0, nvol = 0, nboth = 0;
    for (size_t i = 0; i < (size_t)64 * 48; i++) {
        const float *m = mx.rgbaf + 4 * i, *v = vol.rgbaf + 4 * i;
        const uint8_t *c = ms.rgba8 + 4 * i;
        if (!c[3]) {                                  /* no surface: the volume's pixel */
            assert_memory_equal(m, v, 4 * sizeof *m);
            nvol += v[3] > 0;
        } else if (v[3] == 0) {                       /* no volume anywhere on the ray */
            for (int q = 0; q < 3; q++) assert_true(m[q] == (float)c[q] / 255.0f);
            assert_true(m[3] == 1.0f);
            nsurf++;
        } else {                                      /* volume in front of the surface */
            assert_true(m[3] >= 0.999999f);
            nboth++;
        }
    }
    /* each kind is really there */
    assert_true(nsurf > 20 && nvol > 20 && nboth > 20);
    image_fini(&mx);
    image_fini(&ms);
    image_fini(&vol);
}

static void test_tiles_threads_exact(void **state)
{
    (void)state;
    scene s;
    blob_scene(&s);
    image full;
    render_job(&s, NULL, 1, FULL, &full);             /* the default renderer is mixed */
    assert_true(full.planes & IMG_RGBAF);
    const img_rect tiles[] = { { 0, 0, 17, 13 }, { 17, 0, 47, 13 }, { 0, 13, 64, 35 },
                               { 30, 20, 5, 7 } };
    for (size_t k = 0; k < sizeof tiles / sizeof *tiles; k++) {
        image t;
        render_job(&s, "mixed", (int)k + 1, tiles[k], &t);
        for (int y = 0; y < t.height; y++)
            assert_memory_equal(t.rgbaf + 4 * (size_t)y * (size_t)t.width,
                                full.rgbaf + 4 * ((size_t)(y + t.y) * 64 + (size_t)t.x),
                                4 * sizeof(float) * (size_t)t.width);
        image_fini(&t);
    }
    image_fini(&full);
}

/* Sort-last in one process: kd boxes of the volume's grid, each job rendering its box (its
 * volume samples and the fragments in its region), composited over in the kd tree's
 * visibility order from the eye, against the whole image.  Two trees: two boxes split on x,
 * and four boxes (x then z, then y) so the sphere and the cube cross cuts. */
static void test_boxes_compose(void **state)
{
    (void)state;
    scene s;
    blob_scene(&s);
    image full;
    render_job(&s, "mixed", 2, FULL, &full);
    /* blobs is 128^3 on [-1, 1]^3: boxes in samples */
    const int boxes[2][4][6] = {
        { { 0, 0, 0, 64, 128, 128 }, { 64, 0, 0, 128, 128, 128 } },
        { { 0, 0, 0, 64, 128, 70 }, { 0, 0, 70, 64, 128, 128 }, { 64, 0, 0, 128, 50, 128 },
          { 64, 50, 0, 128, 128, 128 } },
    };
    const int nbox[2] = { 2, 4 };
    camera cam = scene_camera(&s, 0);
    double eye[3] = { (cam.eye.x + 1.0) / (2.0 / 127), (cam.eye.y + 1.0) / (2.0 / 127),
                      (cam.eye.z + 1.0) / (2.0 / 127) };   /* index space */
    for (int c = 0; c < 2; c++) {
        int order[4];
        if (c == 0) {
            order[0] = eye[0] < 63.5 ? 0 : 1;
            order[1] = 1 - order[0];
        } else {  /* x at 63.5, then z at 69.5 (low x) and y at 49.5 (high x) */
            int lowx[2] = { eye[2] < 69.5 ? 0 : 1, eye[2] < 69.5 ? 1 : 0 };
            int highx[2] = { eye[1] < 49.5 ? 2 : 3, eye[1] < 49.5 ? 3 : 2 };
            int *first = eye[0] < 63.5 ? lowx : highx, *second = eye[0] < 63.5 ? highx : lowx;
            order[0] = first[0]; order[1] = first[1]; order[2] = second[0]; order[3] = second[1];
        }
        float *acc = calloc((size_t)64 * 48 * 4, sizeof *acc);
        assert_non_null(acc);
        for (int k = 0; k < nbox[c]; k++) {
            const int *b = boxes[c][order[k]];
            job_opts o;
            memset(&o, 0, sizeof o);
            o.renderer = "mixed";
            o.threads = 2;
            o.has_box = 1;
            memcpy(o.box_lo, b, 3 * sizeof *b);
            memcpy(o.box_hi, b + 3, 3 * sizeof *b);
            volume info;
            mural_error e = { 0 };
            assert_int_equal(load_volume_info(&s, 0, &info, &e), 0);
            o.has_clip = 1;
            mixed_box_region(&info, b, b + 3, o.clip_lo, o.clip_hi);
            job *j;
            if (job_open(&s, &o, &j, &e)) fail_msg("job_open: %s", e.msg);
            img_rect all = { 0, 0, 64, 48 };
            image im;
            if (job_render(j, 0, all, &im, &e)) fail_msg("job_render: %s", e.msg);
            for (size_t i = 0; i < (size_t)64 * 48; i++) {
                float *a = acc + 4 * i, t = 1.0f - a[3];
                for (int q = 0; q < 4; q++) a[q] += t * im.rgbaf[4 * i + (size_t)q];
            }
            image_fini(&im);
            job_close(j);
        }
        double worst = 0;
        for (size_t i = 0; i < (size_t)64 * 48 * 4; i++) {
            double d = fabs(acc[i] - full.rgbaf[i]);
            if (d > worst) worst = d;
        }
        free(acc);
        if (worst > 1.0 / 1000) fail_msg("%d boxes: max difference %g", nbox[c], worst);
        print_message("%d boxes: largest difference %.3g\n", nbox[c], worst);
    }
    image_fini(&full);
}

/* A share without volume content (job_opts.no_volume): the surfaces alone, clipped; with
 * an unbounded region exactly the rasterizer's pixels as premultiplied float; with a
 * half-space region only the fragments on its side (where the nearest one is dropped a
 * farther one on the kept side shows, as it should). */
static void test_share_without_volume(void **state)
{
    (void)state;
    scene s;
    blob_scene(&s);
    image ras;
    render_job(&s, "raster", 1, FULL, &ras);
    for (int half = 0; half < 2; half++) {
        job_opts o;
        memset(&o, 0, sizeof o);
        o.renderer = "mixed";
        o.threads = 1;
        o.no_volume = 1;
        o.has_clip = 1;
        for (int a = 0; a < 3; a++) {
            o.clip_lo[a] = -INFINITY;
            o.clip_hi[a] = INFINITY;
        }
        if (half) o.clip_hi[0] = 0.0;              /* x < 0 only */
        job *j;
        mural_error e = { 0 };
        if (job_open(&s, &o, &j, &e)) fail_msg("job_open: %s", e.msg);
        assert_int_equal(job_data_bytes(j) > 0, 1);
        img_rect all = { 0, 0, 64, 48 };
        image im;
        if (job_render(j, 0, all, &im, &e)) fail_msg("job_render: %s", e.msg);
        int kept = 0, dropped = 0;
        for (size_t i = 0; i < (size_t)64 * 48; i++) {
            const uint8_t *c = ras.rgba8 + 4 * i;
            const float *m = im.rgbaf + 4 * i;
            if (m[3] == 0) {
                assert_true(m[0] == 0 && m[1] == 0 && m[2] == 0);
                dropped += c[3] != 0;
                continue;
            }
            assert_true(m[3] == 1.0f);
            kept++;
            if (half) continue;     /* a farther fragment on the kept side may show */
            assert_int_equal(c[3], 255);
            for (int q = 0; q < 3; q++) assert_true(m[q] == (float)c[q] / 255.0f);
        }
        assert_true(kept > 100);
        if (!half) assert_int_equal(dropped, 0);
        else assert_true(dropped > 100);           /* the cube and part of the sphere */
        image_fini(&im);
        job_close(j);
    }
    image_fini(&ras);
}

static void test_default_and_errors(void **state)
{
    (void)state;
    scene s;
    blob_scene(&s);
    assert_string_equal(job_default_renderer(&s), "mixed");
    s.nmeshes = 0;
    assert_string_equal(job_default_renderer(&s), "volume");
    /* mixed needs both */
    job_opts o;
    memset(&o, 0, sizeof o);
    o.renderer = "mixed";
    job *j = NULL;
    mural_error e = { 0 };
    assert_int_equal(job_open(&s, &o, &j, &e), MURAL_EUNSUP);
    assert_null(j);
    blob_scene(&s);
    s.nvolumes = 0;
    assert_int_equal(job_open(&s, &o, &j, &e), MURAL_EUNSUP);
    assert_null(j);
}

int main(int argc, char **argv)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_slab_quad_ortho),
        cmocka_unit_test(test_slab_quad_perspective),
        cmocka_unit_test(test_parts_match_renderers),
        cmocka_unit_test(test_tiles_threads_exact),
        cmocka_unit_test(test_boxes_compose),
        cmocka_unit_test(test_share_without_volume),
        cmocka_unit_test(test_default_and_errors),
    };
    if (argc > 1) cmocka_set_test_filter(argv[1]);
    return cmocka_run_group_tests_name("mixed", tests, NULL, NULL);
}
