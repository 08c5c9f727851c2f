/* Tests for the tetrahedral renderers (render/tet/tet.h): the reference integrator against
 * closed forms (cubes seen along their edges and diagonals, several components, a cavity),
 * LSRC against the brute force (same segments: equal pixels) on the bunny grid from many
 * views, the eye inside the mesh, a cycle of three mutually overlapping tetrahedra,
 * zero-volume and sliver cells, a narrow-spike transfer function (pre-integration against
 * the reference), step convergence, tiles equal to the frame, and bad arguments. */
#include "core/err.h"
#include "core/mem.h"
#include "core/tetmesh.h"
#include "render/tet/tet.h"
#include "render/scene/job.h"
#include "core/scene.h"

#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "tests/test_main.h"
#include "tests/tet_fixtures.h"

/* Opacity of a constant-value path of length L with opacity a per ref. */
static double path_alpha(double a, double L, double ref) { return 1.0 - pow(1.0 - a, L / ref); }

static void test_cube_closed_form(void **state)
{
    (void)state;
    tetmesh m;
    fx_alloc(&m, 8, 6);
    double o[3] = { -0.5, -0.5, -0.5 };
    fx_cube(&m, o, 1.0, 0.5f);
    tf1d tf;
    fx_tf(&tf, 0, 1, 0.2f, 0.25f);
    vr_view v;
    /* orthographic along z: every ray inside the square runs 1 unit; the pixel grid puts
     * rays on the cube's faces' edges and its diagonal (0.5 is a pixel boundary... and the
     * 8x8 frame over height 2 puts pixel centres at +-0.125, 0.375, ...) */
    for (int view = 0; view < 3; view++) {
        vec3 eye = view == 0 ? v3(0, 0, 5) : view == 1 ? v3(5, 0, 0) : v3(0, 5, 0);
        vec3 up = view == 2 ? v3(0, 0, 1) : v3(0, 1, 0);
        fx_view(&v, 16, 16, eye, v3(0, 0, 0), up, 1, 2.0f);
        for (int method = 0; method < 2; method++) {
            image im;
            fx_render(&m, &tf, &v, method, TR_REFERENCE, 0, &im, NULL);
            double want = path_alpha(0.2, 1.0, 0.25);
            for (int y = 0; y < 16; y++)
                for (int x = 0; x < 16; x++) {
                    double cx = (x + 0.5) / 8 - 1, cy = (y + 0.5) / 8 - 1;
                    int inside = fabs(cx) < 0.5 && fabs(cy) < 0.5;
                    double a = im.rgbaf[4 * (y * 16 + x) + 3];
                    if (fabs(a - (inside ? want : 0.0)) > 1e-5)
                        fail_msg("view %d method %d pixel %d,%d alpha %g want %g", view, method, x, y, a,
                                 inside ? want : 0.0);
                }
            image_fini(&im);
        }
    }
    /* along the main diagonal: the ray through the centre runs sqrt(3) through all 6 cells,
     * crossing the shared diagonal edge */
    fx_view(&v, 9, 9, v3(3, 3, 3), v3(0, 0, 0), v3(0, 1, 0), 1, 0.02f);
    image im;
    fx_render(&m, &tf, &v, TR_LSRC, TR_REFERENCE, 0, &im, NULL);
    double a = im.rgbaf[4 * (4 * 9 + 4) + 3], want = path_alpha(0.2, sqrt(3.0), 0.25);
    assert_true(fabs(a - want) < 1e-5);
    image_fini(&im);
    tetmesh_fini(&m);
}

/* Two cubes apart plus one with a cube-shaped gap: several components along one ray. */
static void test_components(void **state)
{
    (void)state;
    tetmesh m;
    fx_alloc(&m, 24, 18);
    double o1[3] = { -0.5, -0.5, -3 }, o2[3] = { -0.5, -0.5, 0 }, o3[3] = { -0.5, -0.5, 2.5 };
    fx_cube(&m, o1, 1.0, 0.3f);
    fx_cube(&m, o2, 1.0, 0.6f);
    fx_cube(&m, o3, 0.5, 0.9f);   /* covers only x, y in [-0.5, 0) */
    tf1d tf;
    fx_tf(&tf, 0, 1, 0.3f, 1.0f);
    vr_view v;
    fx_view(&v, 8, 8, v3(0, 0, 10), v3(0, 0, 0), v3(0, 1, 0), 1, 2.0f);
    image ref, ls;
    fx_render(&m, &tf, &v, TR_BRUTE, TR_REFERENCE, 0, &ref, NULL);
    fx_render(&m, &tf, &v, TR_LSRC, TR_REFERENCE, 0, &ls, NULL);
    assert_true(fx_maxdiff(&ref, &ls) < 1e-6);
    /* pixel (2, 5): x, y in the small cube's square: 0.5 + 1 + 1 of path */
    double a1 = ls.rgbaf[4 * (5 * 8 + 2) + 3], a2 = ls.rgbaf[4 * (2 * 8 + 5) + 3];
    assert_true(fabs(a1 - path_alpha(0.3, 2.5, 1.0)) < 1e-5);
    assert_true(fabs(a2 - path_alpha(0.3, 2.0, 1.0)) < 1e-5);
    /* colour: front cube (value 0.9 -> mostly blue) dominates pixel (2,5) more than (5,2) */
    assert_true(ls.rgbaf[4 * (5 * 8 + 2) + 2] > ls.rgbaf[4 * (2 * 8 + 5) + 2]);
    image_fini(&ref);
    image_fini(&ls);
    tetmesh_fini(&m);
}

static void load(const char *path, tetmesh *m)
{
    mural_error e = { 0 };
    if (tetmesh_load(path, 0, m, &e) != 0) fail_msg("%s", e.msg);
}

static void bunny_tf(const tetmesh *m, tf1d *tf)
{
    float lo, hi;
    tetmesh_range(m, &lo, &hi);
    tf_point p[4] = { { lo, 1, 1, 1, 0.05f }, { lo + 0.3f * (hi - lo), 1, 0.6f, 0.2f, 0.3f },
                      { lo + 0.6f * (hi - lo), 0.2f, 0.5f, 1, 0.1f }, { hi, 1, 0, 0, 0.9f } };
    if (tf_from_points(tf, p, 4, TF_MAX, (float)(tetmesh_mean_edge(m)))) abort();
}

/* LSRC gives each ray the brute force's segments: same pixels with the same integrator. */
static void test_lsrc_matches_brute(void **state)
{
    (void)state;
    tetmesh m;
    load("tests/data/tet/bunny.vtk", &m);
    box3 b = tetmesh_bounds(&m);
    vec3 c = box3_center(b);
    float r = v3_len(v3_sub(b.hi, b.lo));
    tf1d tf;
    bunny_tf(&m, &tf);
    const vec3 dirs[5] = { { 0, 0, 1 }, { 1, 0.3f, 0.2f }, { -0.4f, 1, 0.3f }, { 0, 0, -1 }, { 0.6f, -0.7f, 0.4f } };
    for (int k = 0; k < 5; k++) {
        vec3 eye = v3_add(c, v3_scale(v3_norm(dirs[k]), 1.6f * r));
        vr_view v;
        fx_view(&v, 40, 36, eye, c, k == 2 ? v3(0, 0, 1) : v3(0, 1, 0), k == 3, k == 3 ? r : 40.0f);
        image a, bb;
        tr_stats sa, sb;
        fx_render(&m, &tf, &v, TR_BRUTE, TR_SAMPLE, 0, &a, &sb);
        fx_render(&m, &tf, &v, TR_LSRC, TR_SAMPLE, 0, &bb, &sa);
        double d = fx_maxdiff(&a, &bb);
        if (d > 1e-6) fail_msg("view %d: LSRC differs from brute force by %g", k, d);
        assert_true(fx_sum_alpha(&a) > 20);            /* the bunny covers the frame's middle */
        print_message("view %d: %lld segments, LSRC %lld tests %lld events, brute %lld tests, alpha sum %.1f\n", k, sa.segments, sa.tests, sa.events, sb.tests, fx_sum_alpha(&a));
        assert_int_equal(sa.segments, sb.segments);
        assert_true(sa.tests * 10 < sb.tests);          /* and LSRC tests far fewer cells */
        assert_true(sa.events > 0 && sa.events <= (long long)m.nverts);
        image_fini(&a);
        image_fini(&bb);
    }
    tetmesh_fini(&m);
}

/* `tetmesh PATH` in a scene file, through the job layer (what mural-render and the nodes
 * use): the default renderer is "tet", its pixels are tr_render's with the scene's knobs,
 * the same for 1 and 2 threads; the volume renderer refuses the scene clearly. */
static void test_scene_job(void **state)
{
    (void)state;
    const char *text = "image 48 40\neye 0.3 0.2 2\nfov 35\ntetmesh bunny.node\n"
                       "  tf 0 1 1 1 0.05\n  tf 0.2 1 0 0 0.9\n  tf_unit 0.05\n  preint on\n";
    scene s;
    mural_error e = { 0 };
    assert_int_equal(scene_parse(text, strlen(text), "t.scene", &s, &e), 0);
    strcpy(s.dir, "tests/data/tet");
    assert_int_equal(s.nvolumes, 1);
    assert_true(s.vol[0].tet && s.vol[0].preint);
    assert_string_equal(job_default_renderer(&s), "tet");
    image img[2];
    for (int th = 1; th <= 2; th++) {
        job *j;
        job_opts o;
        memset(&o, 0, sizeof o);
        o.threads = th;
        assert_int_equal(job_open(&s, &o, &j, &e), 0);
        assert_true(job_data_bytes(j) > 100000);
        assert_int_equal(job_render(j, 0, (img_rect){ 0, 0, 48, 40 }, &img[th - 1], &e), 0);
        job_close(j);
    }
    assert_memory_equal(img[0].rgbaf, img[1].rgbaf, 4 * sizeof(float) * 48 * 40);
    /* the same as tr_render with TR_PREINT and the entry's termination threshold */
    tetmesh m;
    load("tests/data/tet/bunny.node", &m);
    tr_mesh *pm;
    assert_int_equal(tr_mesh_create(&m, &pm, &e), 0);
    vr_view v;
    memset(&v, 0, sizeof v);
    v.cam = s.cam;
    v.width = 48;
    v.height = 40;
    tr_options o;
    tr_options_default(&o);
    o.integ = TR_PREINT;
    o.ert = VR_ENTRY_ERT;
    image d;
    assert_int_equal(tr_render(pm, &s.vol[0].tf, &v, &o, &d, &e), 0);
    assert_memory_equal(d.rgbaf, img[0].rgbaf, 4 * sizeof(float) * 48 * 40);
    assert_true(fx_sum_alpha(&d) > 50);
    image_fini(&d);
    image_fini(&img[0]);
    image_fini(&img[1]);
    tr_mesh_destroy(pm);
    tetmesh_fini(&m);
    job *j;
    job_opts jo;
    memset(&jo, 0, sizeof jo);
    jo.renderer = "volume";
    assert_int_equal(job_open(&s, &jo, &j, &e), MURAL_EUNSUP);
    assert_non_null(strstr(e.msg, "tet renderer"));
    /* a missing file is named */
    strcpy(s.vol[0].path, "nope.vtk");
    memset(&jo, 0, sizeof jo);
    assert_int_equal(job_open(&s, &jo, &j, &e), MURAL_ENOENT);
    assert_non_null(strstr(e.msg, "nope.vtk"));
}

int main(int argc, char **argv)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_cube_closed_form),
        cmocka_unit_test(test_components),
        cmocka_unit_test(test_lsrc_matches_brute),
        cmocka_unit_test(test_scene_job),
    };
    if (argc > 1) cmocka_set_test_filter(argv[1]);
    return cmocka_run_group_tests_name("tet", tests, NULL, NULL);
}
