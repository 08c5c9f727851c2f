/* The stability cases of the tetrahedral renderers (doc/irregular.md), each held against the
 * brute force with the same integrator (equal pixels) and against the double reference or a
 * closed form: the eye inside the mesh (in the solid and in the cavity of the box grid, and
 * inside the bunny), a cycle of three mutually overlapping tetrahedra, zero-volume and
 * sliver cells, a closed cavity (hole), a narrow-spike transfer function (pre-integration),
 * step convergence, tiles equal to the frame, bad arguments. */
#include "core/err.h"
#include "core/mem.h"
#include "core/tetmesh.h"
#include "render/tet/tet.h"

#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "tests/test_main.h"
#include "tests/tet_fixtures.h"

static void load(const char *path, tetmesh *m)
{
    mural_error e = { 0 };
    if (tetmesh_load(path, 0, m, &e) != 0) fail_msg("%s", e.msg);
}

/* LSRC == brute (same integrator), and LSRC within tol of the brute-force reference. */
static void agree(const tetmesh *m, const tf1d *tf, const vr_view *v, int integ, double step,
                  double tol, const char *what)
{
    image a, b, r;
    fx_render(m, tf, v, TR_BRUTE, integ, step, &a, NULL);
    fx_render(m, tf, v, TR_LSRC, integ, step, &b, NULL);
    fx_render(m, tf, v, TR_BRUTE, TR_REFERENCE, 0, &r, NULL);
    double d = fx_maxdiff(&a, &b), dr = fx_maxdiff(&b, &r);
    print_message("%s: LSRC vs brute %.2g, vs reference %.2g, alpha sum %.1f\n", what, d, dr,
                  fx_sum_alpha(&r));
    if (d > 1e-6) fail_msg("%s: LSRC differs from the brute force by %g", what, d);
    if (dr > tol) fail_msg("%s: LSRC differs from the reference by %g > %g", what, dr, tol);
    assert_true(fx_sum_alpha(&r) > 1.0);
    image_fini(&a);
    image_fini(&b);
    image_fini(&r);
}

static void box_tf(tf1d *tf)
{
    tf_point p[3] = { { 0, 1, 0.2f, 0.1f, 0.4f }, { 0.5f, 0.2f, 1, 0.2f, 0.1f }, { 0.9f, 0.1f, 0.2f, 1, 0.6f } };
    if (tf_from_points(tf, p, 3, TF_MAX, 0.1f)) abort();
}

static void test_eye_inside(void **state)
{
    (void)state;
    tetmesh m;
    load("tests/data/tet/box.vtk", &m);
    tf1d tf;
    box_tf(&tf);
    vr_view v;
    /* in the solid part, looking across the cavity; then in the cavity itself */
    fx_view(&v, 32, 32, v3(0.15f, 0.45f, 0.5f), v3(1, 0.5f, 0.55f), v3(0, 0, 1), 0, 100.0f);
    agree(&m, &tf, &v, TR_SAMPLE, 0.004, 0.02, "eye in the solid");
    fx_view(&v, 32, 32, v3(0.5f, 0.52f, 0.48f), v3(0.5f, 1, 0.5f), v3(1, 0, 0), 0, 120.0f);
    agree(&m, &tf, &v, TR_PREINT, 0, 0.02, "eye in the cavity");
    /* the near plane cuts cells: the eye just outside a face, looking in */
    fx_view(&v, 24, 24, v3(0.5f, 0.5f, -0.005f), v3(0.5f, 0.5f, 1), v3(0, 1, 0), 0, 90.0f);
    v.cam.znear = 0.02f;
    agree(&m, &tf, &v, TR_SAMPLE, 0.004, 0.02, "near plane inside the box");
    tetmesh_fini(&m);
    load("tests/data/tet/bunny.node", &m);
    float lo, hi;
    tetmesh_range(&m, &lo, &hi);
    tf_point p[2] = { { lo, 1, 1, 0, 0.02f }, { hi, 0, 1, 1, 0.5f } };
    assert_int_equal(tf_from_points(&tf, p, 2, TF_MAX, (float)tetmesh_mean_edge(&m)), 0);
    box3 b = tetmesh_bounds(&m);
    vec3 c = box3_center(b);
    fx_view(&v, 32, 32, c, v3_add(c, v3(0.3f, 0.1f, 1)), v3(0, 1, 0), 0, 100.0f);
    agree(&m, &tf, &v, TR_SAMPLE, 0, 0.05, "eye inside the bunny");
    tetmesh_fini(&m);
}

/* Three thin tetrahedra in a pinwheel, each over the next where they cross: no depth order
 * of the cells exists; per-ray sorting still gives the right answer. */
static void test_cycle(void **state)
{
    (void)state;
    tetmesh m;
    fx_alloc(&m, 12, 3);
    for (int k = 0; k < 3; k++) {
        double th = 2.0943951023931953 * k, d[2] = { cos(th), sin(th) }, n[2] = { -sin(th), cos(th) };
        double c[2] = { 0.35 * n[0], 0.35 * n[1] }, w = 0.12, h = 0.25;
        double P[4][3] = { { c[0] - d[0], c[1] - d[1], -1 }, { c[0] + d[0], c[1] + d[1], 1 },
                           { c[0] + w * n[0], c[1] + w * n[1], -h }, { c[0] + 0.3 * d[0] - w * n[0], c[1] + 0.3 * d[1] - w * n[1], h } };
        for (int i = 0; i < 4; i++) {
            for (int a = 0; a < 3; a++) m.pos[3 * (4 * k + i) + a] = (float)P[i][a];
            m.val[4 * k + i] = 0.5f * (float)k;
            m.cell[4 * k + i] = (uint32_t)(4 * k + i);
        }
    }
    m.nverts = 12;
    m.ncells = 3;
    tf1d tf;
    tf_point p[3] = { { 0, 1, 0, 0, 0.6f }, { 0.5f, 0, 1, 0, 0.6f }, { 1, 0, 0, 1, 0.6f } };
    assert_int_equal(tf_from_points(&tf, p, 3, TF_MAX, 0.05f), 0);
    vr_view v;
    fx_view(&v, 48, 48, v3(0, 0, 5), v3(0, 0, 0), v3(0, 1, 0), 1, 2.4f);
    agree(&m, &tf, &v, TR_PREINT, 0, 0.01, "cycle of three");
    /* at the crossing of sticks 0 and 1 (x = -0.606, y = 0.35) stick 1 (green) is in front */
    image im;
    fx_render(&m, &tf, &v, TR_LSRC, TR_REFERENCE, 0, &im, NULL);
    int px = (int)((-0.606 / 2.4 + 0.5) * 48), py = (int)((0.5 - 0.35 / 2.4) * 48);
    const float *q = im.rgbaf + 4 * (py * 48 + px);
    print_message("crossing pixel %d,%d: %g %g %g %g\n", px, py, q[0], q[1], q[2], q[3]);
    assert_true(q[3] > 0.05f && q[1] > q[0]);
    image_fini(&im);
    tetmesh_fini(&m);
}

static void test_flat_and_sliver(void **state)
{
    (void)state;
    tetmesh a, b;
    fx_alloc(&a, 8, 6);
    fx_alloc(&b, 16, 9);
    double o[3] = { -0.5, -0.5, -0.5 };
    fx_cube(&a, o, 1.0, 0.5f);
    fx_cube(&b, o, 1.0, 0.5f);
    /* b: a flat cell (coplanar), a cell naming a vertex twice, and a sliver 1e-6 thick with
     * an extreme value, inside the cube */
    float extra[8][3] = { { -0.3f, -0.3f, 0 }, { 0.3f, -0.3f, 0 }, { 0, 0.3f, 0 }, { 0.1f, 0, 0 },
                          { -0.2f, -0.2f, 0.1f }, { 0.2f, -0.2f, 0.1f }, { 0, 0.25f, 0.1f }, { 0, 0, 0.100001f } };
    for (int i = 0; i < 8; i++) {
        memcpy(b.pos + 3 * (8 + i), extra[i], sizeof extra[i]);
        b.val[8 + i] = i < 4 ? 1.0f : 50.0f;
    }
    uint32_t cells[3][4] = { { 8, 9, 10, 11 }, { 8, 8, 9, 10 }, { 12, 13, 14, 15 } };
    memcpy(b.cell + 4 * 6, cells, sizeof cells);
    b.nverts = 16;
    b.ncells = 9;
    tf1d tf;
    fx_tf(&tf, 0, 1, 0.3f, 0.2f);
    vr_view v;
    for (int k = 0; k < 2; k++) {
        fx_view(&v, 24, 24, k ? v3(2, 1.5f, 3) : v3(0, 0, 4), v3(0, 0, 0), v3(0, 1, 0), !k, k ? 40.0f : 2.0f);
        image ia, ib;
        for (int method = 0; method < 2; method++) {
            fx_render(&a, &tf, &v, method, TR_REFERENCE, 0, &ia, NULL);
            fx_render(&b, &tf, &v, method, TR_REFERENCE, 0, &ib, NULL);
            double d = fx_maxdiff(&ia, &ib);
            if (d > 1e-4) fail_msg("view %d method %d: degenerate cells changed the image by %g", k, method, d);
            image_fini(&ia);
            image_fini(&ib);
        }
        agree(&b, &tf, &v, TR_PREINT, 0.05, 0.01, "flat and sliver cells");
    }
    tetmesh_fini(&a);
    tetmesh_fini(&b);
}

/* The box's cavity: a ray through the middle crosses 0.7 of solid, one beside it 1. */
static void test_hole(void **state)
{
    (void)state;
    tetmesh m;
    load("tests/data/tet/box.vtk", &m);
    tf1d tf;
    fx_tf(&tf, 0, 1, 0.25f, 0.5f);   /* the same opacity at every value */
    vr_view v;
    fx_view(&v, 12, 12, v3(0.5f, 0.5f, 3), v3(0.5f, 0.5f, 0), v3(0, 1, 0), 1, 1.2f);
    image im;
    fx_render(&m, &tf, &v, TR_LSRC, TR_REFERENCE, 0, &im, NULL);
    double mid = im.rgbaf[4 * (6 * 12 + 6) + 3], side = im.rgbaf[4 * (6 * 12 + 1) + 3];
    double want_mid = 1 - pow(0.75, 0.7 / 0.5), want_side = 1 - pow(0.75, 1.0 / 0.5);
    print_message("hole: %g (want %g), beside %g (want %g)\n", mid, want_mid, side, want_side);
    assert_true(fabs(mid - want_mid) < 1e-4);
    assert_true(fabs(side - want_side) < 1e-4);
    image_fini(&im);
    box_tf(&tf);
    agree(&m, &tf, &v, TR_PREINT, 0, 0.01, "hole, ortho");
    tetmesh_fini(&m);
}

/* A spike a hundredth of the value range wide: pre-integration finds it, wide sampling
 * mostly misses it. */
static void test_spike(void **state)
{
    (void)state;
    tetmesh m;
    load("tests/data/tet/bunny.vtk", &m);
    float lo, hi;
    tetmesh_range(&m, &lo, &hi);
    float mid = lo + 0.4f * (hi - lo), w = 0.005f * (hi - lo);
    tf_point p[5] = { { lo, 0, 0, 0, 0 }, { mid - w, 1, 1, 0, 0 }, { mid, 1, 0.5f, 0, 0.95f },
                      { mid + w, 1, 1, 0, 0 }, { hi, 0, 0, 0, 0 } };
    tf1d tf;
    assert_int_equal(tf_from_points(&tf, p, 5, TF_MAX, (float)(0.2 * tetmesh_mean_edge(&m))), 0);
    box3 b = tetmesh_bounds(&m);
    vec3 c = box3_center(b);
    vr_view v;
    fx_view(&v, 32, 32, v3_add(c, v3(0, 0, 2.5f * (b.hi.z - b.lo.z) + 0.3f)), c, v3(0, 1, 0), 0, 40.0f);
    image r, pi, pq, sm;
    double me = tetmesh_mean_edge(&m);
    fx_render(&m, &tf, &v, TR_BRUTE, TR_REFERENCE, 0, &r, NULL);
    fx_render(&m, &tf, &v, TR_LSRC, TR_PREINT, 0, &pi, NULL);
    fx_render(&m, &tf, &v, TR_LSRC, TR_PREINT, me / 4, &pq, NULL);
    fx_render(&m, &tf, &v, TR_LSRC, TR_SAMPLE, me / 4, &sm, NULL);
    double ep = fx_maxdiff(&pi, &r), eq = fx_maxdiff(&pq, &r), es = fx_maxdiff(&sm, &r);
    print_message("spike: reference alpha sum %.2f; pre-integrated error %.3g (one piece a "
                  "cell), %.3g (pieces <= mean edge / 4); sampled at mean edge / 4 %.3g\n",
                  fx_sum_alpha(&r), ep, eq, es);
    assert_true(fx_sum_alpha(&r) > 5);
    assert_true(ep < 0.03);
    assert_true(eq < 0.01);
    assert_true(10 * eq < es);
    image_fini(&pq);
    image_fini(&r);
    image_fini(&pi);
    image_fini(&sm);
    tetmesh_fini(&m);
}

/* Smaller steps converge to the reference; tiles are the frame's pixels. */
static void test_step_and_tiles(void **state)
{
    (void)state;
    tetmesh m;
    load("tests/data/tet/bunny.vtk", &m);
    tf1d tf;
    box_tf(&tf);
    float lo, hi;
    tetmesh_range(&m, &lo, &hi);
    tf.lo = lo;
    tf.hi = hi;
    tf.ref_step = (float)tetmesh_mean_edge(&m);
    box3 b = tetmesh_bounds(&m);
    vec3 c = box3_center(b);
    vr_view v;
    fx_view(&v, 40, 40, v3_add(c, v3(0.4f, 0.2f, 1.5f)), c, v3(0, 1, 0), 0, 35.0f);
    image r;
    fx_render(&m, &tf, &v, TR_BRUTE, TR_REFERENCE, 0, &r, NULL);
    double me = tetmesh_mean_edge(&m), prev = 1e9;
    for (int k = 1; k <= 256; k *= 4) {
        image s;
        fx_render(&m, &tf, &v, TR_LSRC, TR_SAMPLE, me / k, &s, NULL);
        double d = fx_maxdiff(&s, &r);
        print_message("step mean edge / %d: max error %.4g\n", k, d);
        assert_true(d < prev);
        prev = d;
        image_fini(&s);
    }
    assert_true(prev < 1.0 / 255);
    /* pre-integration, one piece a cell, is as good as a 256 times finer step here */
    /* tiles */
    image full;
    fx_render(&m, &tf, &v, TR_LSRC, TR_PREINT, 0, &full, NULL);
    print_message("pre-integrated, one piece a cell: max error %.4g\n", fx_maxdiff(&full, &r));
    assert_true(fx_maxdiff(&full, &r) < 1.0 / 255);
    tr_mesh *pm;
    mural_error e = { 0 };
    assert_int_equal(tr_mesh_create(&m, &pm, &e), 0);
    tr_options o;
    tr_options_default(&o);
    o.integ = TR_PREINT;
    for (int ty = 0; ty < 40; ty += 13)
        for (int tx = 0; tx < 40; tx += 17) {
            vr_view tv = v;
            tv.tile = (img_rect){ tx, ty, tx + 17 > 40 ? 40 - tx : 17, ty + 13 > 40 ? 40 - ty : 13 };
            image t;
            assert_int_equal(tr_render(pm, &tf, &tv, &o, &t, &e), 0);
            assert_int_equal(t.x, tx);
            for (int y = 0; y < t.height; y++)
                assert_memory_equal(t.rgbaf + 4 * y * t.width,
                                    full.rgbaf + 4 * ((ty + y) * 40 + tx), 16 * (size_t)t.width);
            image_fini(&t);
        }
    /* bad arguments */
    image t;
    vr_view bad = v;
    bad.tile = (img_rect){ 30, 30, 20, 20 };
    assert_int_equal(tr_render(pm, &tf, &bad, &o, &t, &e), MURAL_EINVAL);
    assert_int_equal(tr_render(pm, NULL, &v, &o, &t, &e), MURAL_EINVAL);
    o.integ = 7;
    assert_int_equal(tr_render(pm, &tf, &v, &o, &t, &e), MURAL_EINVAL);
    o.integ = TR_SAMPLE;
    o.step = NAN;
    assert_int_equal(tr_render(pm, &tf, &v, &o, &t, &e), MURAL_EINVAL);
    o.step = 1e-14;
    assert_int_equal(tr_render(pm, &tf, &v, &o, &t, &e), MURAL_ERANGE);
    o.step = 0;
    for (long k = 0; k < 12; k++) {   /* allocation failures fail cleanly */
        mem_fail_after(k);
        int rc = tr_render(pm, &tf, &v, &o, &t, &e);
        mem_fail_after(-1);
        if (rc == 0) {
            image_fini(&t);
            break;
        }
        assert_int_equal(rc, MURAL_ENOMEM);
        assert_null(t.rgbaf);
    }
    tr_mesh_destroy(pm);
    image_fini(&full);
    image_fini(&r);
    tetmesh_fini(&m);
}

int main(int argc, char **argv)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_eye_inside),     cmocka_unit_test(test_cycle),
        cmocka_unit_test(test_flat_and_sliver), cmocka_unit_test(test_hole),
        cmocka_unit_test(test_spike),          cmocka_unit_test(test_step_and_tiles),
    };
    if (argc > 1) cmocka_set_test_filter(argv[1]);
    return cmocka_run_group_tests_name("tet_cases", tests, NULL, NULL);
}
