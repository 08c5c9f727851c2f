/* Tests of the rasterizer's per-tile economies (render/raster/cull.c and the vertex cache in
 * render/raster/raster.c): they must change no bit and must actually save work.
 *  - one long-lived state rendering random tiles under changing cameras and frame sizes, on
 *    1 to 3 threads, gives every tile bit-identical to the crop of a full frame rendered by a
 *    fresh state (whose culling can drop nothing visible: its tile is the frame);
 *  - a pixel-aligned grid of tiny triangles (edges through pixel centres, where the top-left
 *    rule decides) rendered as every one-pixel column and row equals the full frame: tile
 *    edges cut through culling groups at their most delicate;
 *  - a camera inside the geometry (groups straddling the eye plane and the near plane);
 *  - the counters: a tile with no geometry sets up no triangle and shades no vertex, a second
 *    call with the same camera shades nothing, another camera shades every vertex again. */
#include "render/raster/raster.h"
#include "render/scene/scenes.h"
#include "render/scene/load.h"
#include "core/mem.h"

#include <math.h>
#include <string.h>

#include "tests/test_main.h"

static unsigned long rng = 777;
static double frand(void)          /* deterministic, [0,1) */
{
    rng = rng * 6364136223846793005UL + 1442695040888963407UL;
    return (double)((rng >> 11) & ((1UL << 53) - 1)) / (double)(1UL << 53);
}

static raster *make(const scene *s, const mesh *m, pool *p)
{
    renderer_input in = { s, m, NULL, p, 0, { 0, 0, 0 }, { 0, 0, 0 }, NULL, 0, { 0, 0, 0 }, { 0, 0, 0 } };
    raster *r;
    mural_error e = { 0 };
    assert_int_equal(raster_create(&in, NULL, &r, &e), 0);
    return r;
}

/* the full frame of (s, cam, w, h) from a fresh state */
static void reference(const scene *s, const mesh *m, const camera *cam, int w, int h, image *out)
{
    raster *r = make(s, m, NULL);
    mural_error e = { 0 };
    img_rect f = { 0, 0, w, h };
    assert_int_equal(raster_render(r, cam, w, h, f, out, &e), 0);
    raster_destroy(r);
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

static img_rect random_tile(int w, int h)
{
    img_rect t;
    t.w = 1 + (int)(frand() * (w / 2));
    t.h = 1 + (int)(frand() * (h / 2));
    t.x = (int)(frand() * (w - t.w + 1));
    t.y = (int)(frand() * (h - t.h + 1));
    return t;
}

static void test_cache_sequence(void **state)
{
    (void)state;
    scene s;
    mesh *m;
    mural_error e = { 0 };
    assert_int_equal(scenes_get("mesh", &s), 0);
    assert_int_equal(load_meshes(&s, &m, &e), 0);
    const int sizes[2][2] = { { 173, 131 }, { 346, 262 } };   /* same aspect: same matrices */
    enum { NCAM = 3 };
    camera cams[NCAM];
    camera_path path = { 1, 0, 90, NCAM };
    for (int c = 0; c < NCAM; c++) cams[c] = camera_at(&s.cam, &path, c);
    image ref[NCAM][2];
    for (int c = 0; c < NCAM; c++)
        for (int z = 0; z < 2; z++)
            reference(&s, m, &cams[c], sizes[z][0], sizes[z][1], &ref[c][z]);
    for (int nt = 0; nt <= 3; nt++) {
        pool *p = NULL;
        if (nt) assert_int_equal(pool_create(nt, &p), 0);
        raster *r = make(&s, m, p);
        int c = 0, z = 0;
        for (int i = 0; i < 60; i++) {
            double u = frand();                 /* mostly same camera, as a node's tiles */
            if (u < 0.2) c = (int)(frand() * NCAM);
            else if (u < 0.3) z = !z;
            int w = sizes[z][0], h = sizes[z][1];
            img_rect t = random_tile(w, h);
            image im;
            assert_int_equal(raster_render(r, &cams[c], w, h, t, &im, &e), 0);
            if (!same_pixels(&ref[c][z], &im))
                fail_msg("threads %d, call %d: camera %d size %dx%d tile %d,%d %dx%d differs", nt,
                         i, c, w, h, t.x, t.y, t.w, t.h);
            image_fini(&im);
        }
        raster_destroy(r);
        pool_destroy(p);
    }
    for (int c = 0; c < NCAM; c++)
        for (int z = 0; z < 2; z++) image_fini(&ref[c][z]);
    load_free_meshes(m, s.nmeshes);
}

/* An ortho camera where world (x, y) lands at window (x + W/2, H/2 - y): one unit a pixel;
 * a grid of n x n cells of 2 triangles each whose corners sit on pixel centres. */
static void test_pixel_grid_strips(void **state)
{
    (void)state;
    const int W = 48, H = 40, n = 32;
    scene s;
    assert_int_equal(scenes_get("sphere", &s), 0);
    s.width = W;
    s.height = H;
    s.cam.eye = v3(0, 0, 10);
    s.cam.center = v3(0, 0, 0);
    s.cam.up = v3(0, 1, 0);
    s.cam.ortho = 1;
    s.cam.ortho_height = (float)H;
    s.cam.znear = 1;
    s.cam.zfar = 20;
    s.mesh[0].shading = SHADE_FLAT;
    s.mesh[0].cull_back = 0;
    mesh m;
    assert_int_equal(mesh_init(&m, (size_t)(n + 1) * (n + 1), (size_t)2 * n * n, 0, 0), 0);
    for (int j = 0; j <= n; j++)
        for (int i = 0; i <= n; i++) {
            float *p = m.pos + 3 * (size_t)(j * (n + 1) + i);
            p[0] = (float)(i - n / 2) + 0.5f;          /* window x = i + W/2 - n/2 + 0.5 */
            p[1] = (float)(n / 2 - j) - 0.5f;
            p[2] = (float)(0.1 * ((i * 7 + j * 3) % 5));
        }
    /* cells in blocks of 8 x 16 (one culling group of 256 triangles each), so that strip
     * edges fall on group boundaries as well as inside groups */
    for (int t = 0; t < 2 * n * n; t += 2) {
        int cell = t / 2, blk = cell / 128, in = cell % 128;
        int i = (blk % (n / 8)) * 8 + in % 8, j = (blk / (n / 8)) * 16 + in / 8;
        uint32_t a = (uint32_t)(j * (n + 1) + i), b = a + 1, c = a + (uint32_t)(n + 1);
        uint32_t q[6] = { a, c, b, b, c, c + 1 };
        memcpy(m.tri + 3 * (size_t)t, q, sizeof q);
    }
    image ref;
    reference(&s, &m, &s.cam, W, H, &ref);
    raster *r = make(&s, &m, NULL);
    mural_error e = { 0 };
    long drawn = 0;
    for (int k = 0; k < W + H; k++) {
        img_rect t = k < W ? (img_rect){ k, 0, 1, H } : (img_rect){ 0, k - W, W, 1 };
        image im;
        assert_int_equal(raster_render(r, &s.cam, W, H, t, &im, &e), 0);
        if (!same_pixels(&ref, &im)) fail_msg("strip %d differs", k);
        raster_stats st;
        raster_get_stats(r, &st);
        if (k < W) drawn += (long)st.fragments;
        image_fini(&im);
    }
    /* the cells cover [W/2 - n/2 + 0.5, W/2 + n/2 + 0.5) x [H/2 - n/2 + 0.5, ...): n x n
     * pixel centres, each hit once by the top-left rule */
    assert_int_equal(drawn, (long)n * n);
    raster_destroy(r);
    image_fini(&ref);
    mesh_fini(&m);
}

/* The eye among the mesh scene's objects, looking across them: groups cross the near plane
 * and the eye plane. */
static void test_camera_inside(void **state)
{
    (void)state;
    scene s;
    mesh *m;
    mural_error e = { 0 };
    assert_int_equal(scenes_get("mesh", &s), 0);
    assert_int_equal(load_meshes(&s, &m, &e), 0);
    s.width = 120;
    s.height = 90;
    s.cam.eye = v3(-1.1f, 0.6f, 0.25f);         /* inside the sphere's neighbourhood */
    s.cam.center = v3(1.0f, 0.5f, -0.5f);
    s.cam.znear = 0.01f;
    image ref;
    reference(&s, m, &s.cam, s.width, s.height, &ref);
    assert_false(rect_empty(image_active_rect(&ref)));
    raster *r = make(&s, m, NULL);
    for (int i = 0; i < 30; i++) {
        img_rect t = random_tile(s.width, s.height);
        image im;
        assert_int_equal(raster_render(r, &s.cam, s.width, s.height, t, &im, &e), 0);
        assert_true(same_pixels(&ref, &im));
        image_fini(&im);
    }
    raster_destroy(r);
    image_fini(&ref);
    load_free_meshes(m, s.nmeshes);
}

/* The skewed test scene of tests/test_run.c: one sphere in the upper right. */
static const char corner_scene[] =
    "image 320 240\n"
    "eye 0 0 4\nfov 40\nnear 0.5\nfar 10\n"
    "mesh builtin:sphere\n  scale 0.35\n  translate 0.95 0.62 0\n";

static void test_counters(void **state)
{
    (void)state;
    scene s;
    mesh *m;
    mural_error e = { 0 };
    assert_int_equal(scene_parse(corner_scene, sizeof corner_scene - 1, "corner", &s, &e), 0);
    assert_int_equal(load_meshes(&s, &m, &e), 0);
    double nv = (double)m[0].nverts, nt = (double)m[0].ntris, used = 0;
    uint8_t *seen = test_calloc(m[0].nverts, 1);
    for (size_t i = 0; i < 3 * m[0].ntris; i++)
        if (!seen[m[0].tri[i]]++) used++;
    test_free(seen);
    raster *r = make(&s, m, NULL);
    raster_stats st;
    image im;
    img_rect ll = { 0, 120, 160, 120 }, full = { 0, 0, 320, 240 }, ur = { 160, 0, 160, 120 };
    /* a fresh state's full frame shades every vertex a triangle uses (whole blocks: F) */
    raster *fresh = make(&s, m, NULL);
    assert_int_equal(raster_render(fresh, &s.cam, 320, 240, full, &im, &e), 0);
    raster_get_stats(fresh, &st);
    image_fini(&im);
    raster_destroy(fresh);
    double F = st.verts_shaded;
    assert_true(F >= used && F <= nv);
    /* the lower left quadrant: the sphere (centre x 0.95, y 0.62, radius 0.35, at 4 units with
     * a 40 degree field) projects to window x > 180, y < 100 */
    assert_int_equal(raster_render(r, &s.cam, 320, 240, ll, &im, &e), 0);
    raster_get_stats(r, &st);
    assert_true(rect_empty(image_active_rect(&im)));
    image_fini(&im);
    assert_true(st.tris_in == nt);
    assert_true(st.tris_culled == nt);
    assert_true(st.tris_setup == 0 && st.verts_shaded == 0 && st.fragments == 0);
    /* the quadrant holding the sphere: every group survives, so every used vertex is shaded */
    assert_int_equal(raster_render(r, &s.cam, 320, 240, ur, &im, &e), 0);
    raster_get_stats(r, &st);
    assert_false(rect_empty(image_active_rect(&im)));
    image_fini(&im);
    assert_true(st.verts_shaded >= used && st.verts_shaded <= F);
    double first = st.verts_shaded;
    /* the full frame with the same camera: only what the quadrant did not need is shaded */
    assert_int_equal(raster_render(r, &s.cam, 320, 240, full, &im, &e), 0);
    raster_get_stats(r, &st);
    image_fini(&im);
    assert_true(st.verts_shaded + first == F);
    assert_int_equal(raster_render(r, &s.cam, 320, 240, full, &im, &e), 0);
    raster_get_stats(r, &st);
    image_fini(&im);
    assert_true(st.verts_shaded == 0 && st.tris_setup > 0);
    /* another camera, then another frame size: everything again */
    camera c2 = s.cam;
    c2.eye.x += 0.001f;
    assert_int_equal(raster_render(r, &c2, 320, 240, full, &im, &e), 0);
    raster_get_stats(r, &st);
    image_fini(&im);
    assert_true(st.verts_shaded == F);
    full.w = 300;
    assert_int_equal(raster_render(r, &c2, 300, 240, full, &im, &e), 0);
    raster_get_stats(r, &st);
    image_fini(&im);
    assert_true(st.verts_shaded == F);
    raster_destroy(r);
    load_free_meshes(m, s.nmeshes);
}

int main(int argc, char **argv)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_cache_sequence),
        cmocka_unit_test(test_pixel_grid_strips),
        cmocka_unit_test(test_camera_inside),
        cmocka_unit_test(test_counters),
    };
    if (argc > 1) cmocka_set_test_filter(argv[1]);
    return cmocka_run_group_tests_name("rastcull", tests, NULL, NULL);
}
