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
    renderer_input in = { &x->s, x->m, NULL, NULL, 0, { 0, 0, 0 }, { 0, 0, 0 } };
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
    if (!r->available) skip();
}

static void test_unavailable_or_driver(void **state)
{
    (void)state;
    const renderer *r = renderer_find("osmesa");
    assert_non_null(r);
    if (!r->available) {
        scene s;
        assert_int_equal(scenes_get("sphere", &s), 0);
        renderer_input in = { &s, NULL, NULL, NULL, 0, { 0, 0, 0 }, { 0, 0, 0 } };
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

int main(int argc, char **argv)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_unavailable_or_driver),
        cmocka_unit_test(test_tiles_match_full_frame),
        cmocka_unit_test(test_agrees_with_raster),
    };
    if (argc > 1) cmocka_set_test_filter(argv[1]);
    return cmocka_run_group_tests_name("osmesa", tests, NULL, NULL);
}
