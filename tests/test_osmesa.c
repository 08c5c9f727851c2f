/* Tests of the OSMesa backend (render/osmesa/osmesa.c): its tiles against its own full frame, the
 * clear-pixel and depth conventions, and agreement with the software rasterizer on lit test
 * meshes (at least 99% of pixels within 2/255).  Skipped when OSMesa was not built. */
#include "render/renderer.h"
#include "render/osmesa/osmesa.h"
#include "render/scene/scenes.h"
#include "render/scene/load.h"
#include "tools/lib/imgdiff.h"

#include <math.h>
#include <string.h>

#include "tests/test_main.h"

static unsigned long rng = 777;
static double frand(void)
{
    rng = rng * 6364136223846793005UL + 1442695040888963407UL;
    return (double)((rng >> 11) & ((1UL << 53) - 1)) / (double)(1UL << 53);
}

typedef struct run { scene s; mesh *m; void *st; const renderer *r; } run;

static void run_open(run *x, const char *rname, const char *scn, int w, int h)
{
    mural_error e = { 0 };
    if (scenes_get(scn, &x->s) != 0) assert_int_equal(scene_load(scn, &x->s, &e), 0);
    x->s.width = w;
    x->s.height = h;
    assert_int_equal(load_meshes(&x->s, &x->m, &e), 0);
    x->r = renderer_find(rname);
    assert_non_null(x->r);
    renderer_input in = { &x->s, x->m, NULL, NULL, 0, { 0, 0, 0 }, { 0, 0, 0 }, NULL, 0, { 0, 0, 0 }, { 0, 0, 0 } };
    assert_int_equal(x->r->prepare(&in, &x->st, &e), 0);
}

static void run_close(run *x)
{
    x->r->destroy(x->st);
    load_free_meshes(x->m, x->s.nmeshes);
}

static int draw(run *x, img_rect t, image *out)
{
    mural_error e = { 0 };
    camera cam = camera_at(&x->s.cam, &x->s.path, 3);
    return renderer_render(x->r, x->st, &cam, x->s.width, x->s.height, t, out, &e);
}

static img_rect full(const run *x) { img_rect r = { 0, 0, x->s.width, x->s.height }; return r; }

static void need_osmesa(void)
{
    const renderer *r = renderer_find("osmesa");
    assert_non_null(r);
    if (!r->available) MURAL_SKIP("osmesa: not built (no OSMesa found by pkg-config)");
}

static void test_unavailable_or_driver(void **state)
{
    (void)state;
    const renderer *r = renderer_find("osmesa");
    assert_non_null(r);
    if (!r->available) {
        scene s;
        assert_int_equal(scenes_get("sphere", &s), 0);
        renderer_input in = { &s, NULL, NULL, NULL, 0, { 0, 0, 0 }, { 0, 0, 0 }, NULL, 0, { 0, 0, 0 }, { 0, 0, 0 } };
        void *st;
        mural_error e = { 0 };
        assert_int_equal(r->prepare(&in, &st, &e), MURAL_EUNSUP);
        return;
    }
    run x;
    run_open(&x, "osmesa", "sphere", 64, 64);
    image im;
    assert_int_equal(draw(&x, full(&x), &im), 0);
    char buf[256];
    osmesa_driver(x.st, buf, sizeof buf);
    assert_true(strlen(buf) > 3);
    print_message("OSMesa driver: %s\n", buf);
    image_fini(&im);
    run_close(&x);
}

static void test_tiles_match_full_frame(void **state)
{
    (void)state;
    need_osmesa();
    run x;
    run_open(&x, "osmesa", "mesh", 211, 163);
    image f;
    assert_int_equal(draw(&x, full(&x), &f), 0);
    long bad = 0, total = 0;
    for (int i = 0; i < 30; i++) {
        img_rect t;
        t.w = 1 + (int)(frand() * 120);
        t.h = 1 + (int)(frand() * 100);
        t.x = (int)(frand() * (x.s.width - t.w + 1));
        t.y = (int)(frand() * (x.s.height - t.h + 1));
        image ti;
        assert_int_equal(draw(&x, t, &ti), 0);
        for (int y = 0; y < t.h; y++)
            for (int xx = 0; xx < t.w; xx++) {
                size_t a = (size_t)(y + t.y) * (size_t)f.width + (size_t)(xx + t.x);
                size_t b = (size_t)y * (size_t)t.w + (size_t)xx;
                total++;
                if (memcmp(f.rgba8 + 4 * a, ti.rgba8 + 4 * b, 4) ||
                    memcmp(&f.depth[a], &ti.depth[b], sizeof(float))) {
                    bad++;
                }
            }
        image_fini(&ti);
    }
    print_message("osmesa tiles: %ld of %ld pixels differ from the full frame\n", bad, total);
    assert_int_equal(bad, 0);
    image_fini(&f);
    run_close(&x);
}

static void agree(const char *scn, int w, int h)
{
    run g, r;
    run_open(&g, "osmesa", scn, w, h);
    run_open(&r, "raster", scn, w, h);
    image a, b;
    assert_int_equal(draw(&g, full(&g), &a), 0);
    assert_int_equal(draw(&r, full(&r), &b), 0);
    imgdiff_stats st;
    mural_error e = { 0 };
    assert_int_equal(imgdiff_compare(&a, &b, 2, &st, &e), 0);
    print_message("%s: %ld of %ld pixels within 2/255, max %d, psnr %.1f\n", scn, st.nwithin,
                  st.npixels, st.max_abs, st.psnr);
    assert_true(st.nwithin >= st.npixels * 99 / 100);
    /* the depth conventions agree: where both drew, depths match to 24-bit precision;
     * where neither did, both hold exactly the clear pixel */
    long both = 0, close = 0, active = 0;
    for (long i = 0; i < st.npixels; i++) {
        int da = a.depth[i] < 1.0f, db = b.depth[i] < 1.0f;
        active += da;
        if (!da) {
            assert_true(a.depth[i] == 1.0f);
            assert_int_equal(a.rgba8[4 * i] | a.rgba8[4 * i + 1] | a.rgba8[4 * i + 2] | a.rgba8[4 * i + 3], 0);
        } else {
            assert_int_equal(a.rgba8[4 * i + 3], 255);
        }
        if (da && db) {
            both++;
            close += fabsf(a.depth[i] - b.depth[i]) < 1e-5f;
        }
    }
    assert_true(active > st.npixels / 100);
    assert_true(close >= both * 99 / 100);
    image_fini(&a);
    image_fini(&b);
    run_close(&g);
    run_close(&r);
}

static void test_agrees_with_raster(void **state)
{
    (void)state;
    need_osmesa();
    agree("sphere", 256, 256);
    agree("mesh", 320, 240);
    agree("skewed", 200, 200);
    agree("scenes/bunny.scene", 320, 240);       /* real data: the Stanford bunny */
}

/* Renders triangles (camera at the origin looking down -z, fov 90, 64 x 64, unlit) with the
 * renderer `rname`; returns the number of pixels drawn. */
static int draw_tris(const char *rname, const float *pos, int ntris, image *im)
{
    scene s;
    assert_int_equal(scenes_get("sphere", &s), 0);
    s.width = s.height = 64;
    s.cam.eye = v3(0, 0, 0);
    s.cam.center = v3(0, 0, -1);
    s.cam.up = v3(0, 1, 0);
    s.cam.ortho = 0;
    s.cam.fovy_deg = 90;
    s.cam.znear = 0.5f;
    s.cam.zfar = 20;
    s.ambient = 1;
    s.nlights = 0;
    s.nmeshes = 1;
    s.mesh[0].xform = mat4_identity();
    mesh m;
    assert_int_equal(mesh_init(&m, (size_t)ntris * 3, (size_t)ntris, 0, 0), 0);
    memcpy(m.pos, pos, (size_t)ntris * 9 * sizeof(float));
    for (int i = 0; i < 3 * ntris; i++) m.tri[i] = (uint32_t)i;
    assert_int_equal(mesh_compute_normals(&m), 0);
    const renderer *r = renderer_find(rname);
    renderer_input in = { &s, &m, NULL, NULL, 0, { 0, 0, 0 }, { 0, 0, 0 }, NULL, 0, { 0, 0, 0 }, { 0, 0, 0 } };
    void *st;
    mural_error e = { 0 };
    assert_int_equal(r->prepare(&in, &st, &e), 0);
    img_rect t = { 0, 0, 64, 64 };
    assert_int_equal(r->render(st, &s.cam, 64, 64, t, im, &e), 0);
    r->destroy(st);
    mesh_fini(&m);
    int drawn = 0;
    for (size_t i = 0; i < 64 * 64; i++) {
        assert_true(im->depth[i] >= 0.0f && im->depth[i] <= 1.0f);   /* also no NaN */
        drawn += im->depth[i] < 1.0f;
    }
    return drawn;
}

/* Issue 14 item 11 for OSMesa: a vertex exactly at the eye (w = 0) and triangles whose plane
 * holds the eye cover no pixel (their image has no area) and leave an ordinary triangle
 * beside them bit-identical; a floor reaching behind the eye agrees with the software
 * rasterizer (which tests/test_raster.c checks against a ray cast). */
static void test_eye_vertex(void **state)
{
    (void)state;
    need_osmesa();
    const float ref[9] = { -1, -1, -2, 1, -1, -2, 0, 1, -2 };
    const float eye_tris[][9] = {
        { 0, 0, 0, -1, -1, -3, 1, -1, -3 },
        { -1, 1, 3, 0, 0, 0, 1, 1, 3 },
        { 0, 0, 0, 0, 0, 0, 0, 0, 0 },
        { -2, 0, 2, 2, 0, 2, 0, 0, -5 },
        { -3, -3, -3, 3, 3, 3, 3, 3, -9 },
    };
    image want, im;
    int nref = draw_tris("osmesa", ref, 1, &want);
    assert_true(nref > 300);
    for (size_t c = 0; c < sizeof eye_tris / sizeof eye_tris[0]; c++) {
        assert_int_equal(draw_tris("osmesa", eye_tris[c], 1, &im), 0);
        image_fini(&im);
        float both[18];
        memcpy(both, eye_tris[c], sizeof eye_tris[c]);
        memcpy(both + 9, ref, sizeof ref);
        assert_int_equal(draw_tris("osmesa", both, 2, &im), nref);
        assert_memory_equal(im.rgba8, want.rgba8, 64 * 64 * 4);
        assert_memory_equal(im.depth, want.depth, 64 * 64 * sizeof(float));
        image_fini(&im);
    }
    image_fini(&want);
    const float floor_tri[9] = { -4, -1, 2, 4, -1, 2, 0, -1, -15 };
    image a, b;
    int na = draw_tris("osmesa", floor_tri, 1, &a), nb = draw_tris("raster", floor_tri, 1, &b);
    assert_true(nb > 300);
    long differ = 0;
    for (size_t i = 0; i < 64 * 64; i++) differ += (a.depth[i] < 1.0f) != (b.depth[i] < 1.0f);
    print_message("floor behind the eye: osmesa %d, raster %d pixels, %ld differ\n", na, nb,
                  differ);
    assert_true(differ <= 16);   /* a few edge pixels where fill rules may differ (0 seen) */
    image_fini(&a);
    image_fini(&b);
}

int main(int argc, char **argv)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_unavailable_or_driver),
        cmocka_unit_test(test_tiles_match_full_frame),
        cmocka_unit_test(test_agrees_with_raster),
        cmocka_unit_test(test_eye_vertex),
    };
    if (argc > 1) cmocka_set_test_filter(argv[1]);
    return cmocka_run_group_tests_name("osmesa", tests, NULL, NULL);
}
