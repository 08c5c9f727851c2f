/* Tests of anti-aliasing by supersampling (issue 15 item 15): the box filter (core/aa.c)
 * against its definition written out here, job_render with scene.aa against the same scene
 * rendered at N x and filtered (raster, volume, OSMesa; tiles; bands), refused values,
 * allocation failure, and both parallel modes against mural-render at the same --aa. */
#include "tests/frontdoor_harness.h"

static unsigned rnd_state = 12345;
static unsigned rnd(void) { rnd_state = rnd_state * 1103515245u + 12345u; return rnd_state >> 8; }

static void test_aa_downsample(void **state)
{
    (void)state;
    image in, out;
    assert_int_equal(image_init(&in, 6, 4, IMG_RGBA8 | IMG_DEPTH), 0);
    for (int i = 0; i < 24; i++) {
        int covered = rnd() % 3 != 0;
        for (int c = 0; c < 3; c++) in.rgba8[4 * i + c] = covered ? (uint8_t)(rnd() & 255) : 0;
        in.rgba8[4 * i + 3] = covered ? (uint8_t)(rnd() % 2 ? 255 : rnd() & 255) : 0;
        in.depth[i] = covered ? (float)(rnd() % 1000) / 1000.0f : 1.0f;
    }
    in.x = 4; in.y = 2;
    assert_int_equal(aa_downsample(&in, 2, &out), 0);
    assert_int_equal(out.width, 3);
    assert_int_equal(out.height, 2);
    assert_int_equal(out.x, 2);
    assert_int_equal(out.y, 1);
    for (int y = 0; y < 2; y++)
        for (int x = 0; x < 3; x++) {
            double sa = 0, sc[3] = { 0, 0, 0 }, z = 1;
            for (int j = 0; j < 2; j++)
                for (int i = 0; i < 2; i++) {
                    const uint8_t *p = in.rgba8 + 4 * ((y * 2 + j) * 6 + x * 2 + i);
                    sa += p[3];
                    for (int c = 0; c < 3; c++) sc[c] += (double)p[c] * p[3];
                    z = fmin(z, in.depth[(y * 2 + j) * 6 + x * 2 + i]);
                }
            const uint8_t *o = out.rgba8 + 4 * (y * 3 + x);
            assert_int_equal(o[3], (int)floor(sa / 4 + 0.5));
            for (int c = 0; c < 3; c++)
                assert_int_equal(o[c], sa > 0 ? (int)floor(sc[c] / sa + 0.5) : 0);
            assert_true(out.depth[y * 3 + x] == (float)z);
        }
    image_fini(&out);
    /* n = 1 is a copy */
    assert_int_equal(aa_downsample(&in, 1, &out), 0);
    assert_memory_equal(out.rgba8, in.rgba8, 24 * 4);
    image_fini(&out);
    /* refused: n out of range, sizes or offsets not multiples of n */
    assert_int_equal(aa_downsample(&in, 0, &out), MURAL_EINVAL);
    assert_int_equal(aa_downsample(&in, AA_MAX + 1, &out), MURAL_EINVAL);
    assert_int_equal(aa_downsample(&in, 4, &out), MURAL_EINVAL);
    in.x = 3;
    assert_int_equal(aa_downsample(&in, 2, &out), MURAL_EINVAL);
    assert_null(out.rgba8);
    image_fini(&in);
    /* premultiplied float: the mean */
    assert_int_equal(image_init(&in, 9, 3, IMG_RGBAF), 0);
    for (int i = 0; i < 27 * 4; i++) in.rgbaf[i] = (float)(rnd() % 10000) / 10000.0f;
    assert_int_equal(aa_downsample(&in, 3, &out), 0);
    for (int x = 0; x < 3; x++)
        for (int c = 0; c < 4; c++) {
            double s = 0;
            for (int j = 0; j < 3; j++)
                for (int i = 0; i < 3; i++) s += in.rgbaf[4 * (j * 9 + x * 3 + i) + c];
            assert_true(fabs(out.rgbaf[4 * x + c] - s / 9) < 1e-6);
        }
    image_fini(&out);
    image_fini(&in);
}

static const char aa_mesh_fmt[] =
    "image %d %d\n"
    "background 0.1 0.2 0.3\n"
    "eye 0 0.3 3.2\nfov 40\nnear 0.5\nfar 10\n"
    "orbit y 0 60 2\n"
    "mesh builtin:sphere\n  scale 0.5\n  translate -0.6 0 0\n  color 0.9 0.3 0.2\n"
    "mesh builtin:torus\n  scale 0.45\n  translate 0.6 0.1 0\n  shading flat\n"
    "mesh builtin:cube\n  scale 0.3\n  translate 0 -0.7 0.2\n  cull back\n";

static const char aa_vol_fmt[] =
    "image %d %d\n"
    "background 0.05 0.05 0.1\n"
    "eye 0.8 0.9 3.6\nfov 50\nnear 0.05\nfar 10\n"
    "orbit y 0 90 2\n"
    "volume builtin:blobs\n"
    "  tf 0 0 0 0 0\n  tf 0.2 0.9 0.4 0.1 0\n  tf 0.4 1 0.5 0.1 0.05\n"
    "  tf 0.7 1 0.8 0.5 0.3\n  tf 1 1 1 1 0.8\n"
    "  tf_unit 0.02\n  shade on\n";

/* Frame `frame` of the scene fmt at w x h with supersampling aa (renderer rname, NULL:
 * default), through the job as mural-render takes it; *out in the renderer's planes. */
static void job_frame(const char *fmt, int w, int h, int aa, const char *rname, int frame,
                      image *out)
{
    char text[2048];
    snprintf(text, sizeof text, fmt, w, h);
    scene s;
    parse(text, &s);
    s.aa = aa;
    job_opts o;
    memset(&o, 0, sizeof o);
    o.threads = 2;
    o.renderer = rname;
    job *j;
    mural_error e = { 0, "" };
    if (job_open(&s, &o, &j, &e) != 0) fail_msg("job_open: %s", e.msg);
    img_rect all = { 0, 0, w, h };
    if (job_render(j, frame, all, out, &e) != 0) fail_msg("job_render: %s", e.msg);
    job_close(j);
}

/* The box filter written out again here: in at n x, out at 1 x, same planes. */
static void check_is_box_filter(const image *big, const image *small, int n)
{
    assert_int_equal(big->width, small->width * n);
    assert_int_equal(big->height, small->height * n);
    double nn = n * n;
    for (int y = 0; y < small->height; y++)
        for (int x = 0; x < small->width; x++) {
            double sa = 0, sc[4] = { 0, 0, 0, 0 };
            for (int j = 0; j < n; j++)
                for (int i = 0; i < n; i++) {
                    size_t k = 4 * ((size_t)(y * n + j) * big->width + (size_t)(x * n + i));
                    if (big->rgba8) {
                        sa += big->rgba8[k + 3];
                        for (int c = 0; c < 3; c++) sc[c] += (double)big->rgba8[k + c] * big->rgba8[k + 3];
                    } else {
                        for (int c = 0; c < 4; c++) sc[c] += big->rgbaf[k + c];
                    }
                }
            size_t o = 4 * ((size_t)y * small->width + (size_t)x);
            if (small->rgba8) {
                if (small->rgba8[o + 3] != (int)floor(sa / nn + 0.5))
                    fail_msg("pixel %d,%d: alpha %d, expected %g", x, y, small->rgba8[o + 3], sa / nn);
                for (int c = 0; c < 3; c++)
                    assert_int_equal(small->rgba8[o + c], sa > 0 ? (int)floor(sc[c] / sa + 0.5) : 0);
            } else {
                for (int c = 0; c < 4; c++)
                    if (fabs(small->rgbaf[o + c] - sc[c] / nn) > 1e-6)
                        fail_msg("pixel %d,%d channel %d: %g, expected %g", x, y, c,
                                 (double)small->rgbaf[o + c], sc[c] / nn);
            }
        }
}

static void aa_case(const char *fmt, const char *rname, int w, int h, int n)
{
    image big, small, plain, one;
    job_frame(fmt, w * n, h * n, 1, rname, 1, &big);
    job_frame(fmt, w, h, n, rname, 1, &small);
    check_is_box_filter(&big, &small, n);
    assert_true(count_covered(&small) > 0);
    /* aa 1 is the plain render, bit for bit */
    job_frame(fmt, w, h, 1, rname, 1, &one);
    job_frame(fmt, w, h, 0, rname, 1, &plain);
    size_t bytes = (size_t)w * h * (plain.rgba8 ? 4 : 16);
    assert_memory_equal(plain.rgba8 ? (void *)plain.rgba8 : (void *)plain.rgbaf,
                        one.rgba8 ? (void *)one.rgba8 : (void *)one.rgbaf, bytes);
    image_fini(&big);
    image_fini(&small);
    image_fini(&plain);
    image_fini(&one);
}

static void test_aa_raster(void **state)
{
    (void)state;
    aa_case(aa_mesh_fmt, "raster", 40, 30, 2);
    aa_case(aa_mesh_fmt, "raster", 24, 18, 3);
    /* 16 x 16 samples of a 128 x 200 frame: the job renders it in two bands */
    aa_case(aa_mesh_fmt, "raster", 128, 200, 16);
}

static void test_aa_volume(void **state)
{
    (void)state;
    aa_case(aa_vol_fmt, "volume", 32, 24, 2);
    aa_case(aa_vol_fmt, "volume", 20, 16, 3);
}

static void test_aa_osmesa(void **state)
{
    (void)state;
    const renderer *r = renderer_find("osmesa");
    if (!r || !r->available) MURAL_SKIP("osmesa: not built (no OSMesa found by pkg-config)");
    aa_case(aa_mesh_fmt, "osmesa", 40, 30, 2);
}

/* A tile rendered supersampled equals the same pixels of the whole supersampled frame
 * (what makes sort-first exact). */
static void test_aa_tiles(void **state)
{
    (void)state;
    char text[2048];
    snprintf(text, sizeof text, aa_mesh_fmt, 50, 40);
    scene s;
    parse(text, &s);
    s.aa = 3;
    job *j;
    mural_error e = { 0, "" };
    assert_int_equal(job_open(&s, NULL, &j, &e), 0);
    img_rect all = { 0, 0, 50, 40 }, t = { 13, 7, 21, 17 };
    image full, tile;
    assert_int_equal(job_render(j, 0, all, &full, &e), 0);
    assert_int_equal(job_render(j, 0, t, &tile, &e), 0);
    assert_int_equal(tile.x, 13);
    assert_int_equal(tile.y, 7);
    for (int y = 0; y < t.h; y++)
        assert_memory_equal(tile.rgba8 + 4 * y * t.w, full.rgba8 + 4 * ((y + t.y) * 50 + t.x), 4 * (size_t)t.w);
    image_fini(&full);
    image_fini(&tile);
    job_close(j);
    /* bad values refused */
    s.aa = AA_MAX + 1;
    assert_int_equal(job_open(&s, NULL, &j, &e), MURAL_EINVAL);
    assert_non_null(strstr(e.msg, "supersampling"));
    s.aa = -1;
    assert_int_equal(job_open(&s, NULL, &j, &e), MURAL_EINVAL);
    s.aa = 16;
    s.width = s.height = 4096;                  /* 65536^2 samples: over the image limits */
    assert_int_equal(job_open(&s, NULL, &j, &e), 0);
    assert_int_equal(job_render(j, 0, all, &full, &e), MURAL_ERANGE);
    assert_non_null(strstr(e.msg, "--aa 16"));
    job_close(j);
}

static void test_runs_aa(void **state)
{
    (void)state;
    char mesh_t[2048], vol_t[2048];
    snprintf(mesh_t, sizeof mesh_t, aa_mesh_fmt, 48, 36);
    snprintf(vol_t, sizeof vol_t, aa_vol_fmt, 32, 24);
    /* sort-first: nodes filter their tiles; bit-identical */
    for (int aa = 1; aa <= 3; aa++) assert_int_equal(run_case(mesh_t, RUN_SORT_FIRST, NULL, 3, aa, 0), 0);
    assert_int_equal(run_case(vol_t, RUN_SORT_FIRST, NULL, 2, 2, 0), 0);
    /* sort-last: composited at n x, filtered by the collector; meshes exact, volumes within
     * the 1/255 the unsupersampled sort-last volumes keep */
    const char *comp[] = { "direct", "bswap", "tree" };
    for (int k = 0; k < 3; k++) {
        assert_int_equal(run_case(mesh_t, RUN_SORT_LAST, comp[k], 3, 2, 0), 0);
        assert_int_equal(run_case(vol_t, RUN_SORT_LAST, comp[k], 3, 2, 1), 0);
    }
    /* refused */
    run_params p;
    run_params_default(&p);
    mural_error e = { 0, "" };
    p.aa = AA_MAX + 1;
    assert_int_equal(run_check_params(&p, &e), MURAL_EINVAL);
    assert_non_null(strstr(e.msg, "--aa"));
    p.aa = -2;
    assert_int_equal(run_check_params(&p, &e), MURAL_EINVAL);
}

/* Allocation failure anywhere in a supersampled render, a downsample or mural info's loads:
 * an error, never a crash or a leak (make asan-test). */
static void test_alloc_failures(void **state)
{
    (void)state;
    char text[2048];
    snprintf(text, sizeof text, aa_mesh_fmt, 20, 16);
    scene s;
    parse(text, &s);
    s.aa = 2;
    job *j;
    mural_error e = { 0, "" };
    assert_int_equal(job_open(&s, NULL, &j, &e), 0);
    img_rect all = { 0, 0, 20, 16 };
    int ok = 0;
    for (long k = 0; k < 5000 && !ok; k += k < 64 ? 1 : 7) {
        image im;
        mem_fail_after(k);
        int rc = job_render(j, 0, all, &im, &e);
        mem_fail_after(-1);
        if (rc == 0) { ok = 1; image_fini(&im); }
        else { assert_int_equal(rc, MURAL_ENOMEM); assert_null(im.rgba8); }
    }
    assert_true(ok);
    job_close(j);
    image in, out;
    assert_int_equal(image_init(&in, 4, 4, IMG_RGBAF), 0);
    mem_fail_after(0);
    assert_int_equal(aa_downsample(&in, 2, &out), MURAL_ENOMEM);
    mem_fail_after(-1);
    assert_null(out.rgbaf);
    image_fini(&in);
    parse("volume " FIX "ramp.nrrd\ntf 0 0 0 0 0\ntf 1 1 1 1 1\nmesh builtin:cube\n", &s);
    for (long k = 0; k < 20; k++) {
        info_volume v;
        info_mesh m;
        mem_fail_after(k);
        int a = info_volume_get(&s, 0, &v, &e), b = info_mesh_get(&s, 0, &m, &e);
        int c = fit_scene_camera(&s, &e);
        mem_fail_after(-1);
        assert_true(a == 0 || a == MURAL_ENOMEM);
        assert_true(b == 0 || b == MURAL_ENOMEM);
        assert_true(c == 0 || c == MURAL_ENOMEM);
    }
}

int main(int argc, char **argv)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_aa_downsample),
        cmocka_unit_test(test_aa_raster),
        cmocka_unit_test(test_aa_volume),
        cmocka_unit_test(test_aa_osmesa),
        cmocka_unit_test(test_aa_tiles),
        cmocka_unit_test(test_runs_aa),
        cmocka_unit_test(test_alloc_failures),
    };
    if (argc > 1) cmocka_set_test_filter(argv[1]);
    return cmocka_run_group_tests_name("aa", tests, NULL, NULL);
}
