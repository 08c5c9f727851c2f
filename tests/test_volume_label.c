/* Tests for label volumes (issue 14): the categorical transfer function (tf_from_labels,
 * the scene's `label VALUE R G B A`) and nearest sampling (`sample nearest`,
 * vr_options.nearest).  A label image seen through opaque labels must show only colours of
 * the label table under nearest sampling (and does not under trilinear sampling, which
 * blends labels at their boundaries), bricks holding only transparent labels must be
 * skipped even next to a visible label, skipping must not change a pixel, and sub-boxes
 * composited front to back must give the whole volume's image. */
#include "core/scene.h"
#include "core/tf.h"
#include "core/volume.h"
#include "render/partition/partition.h"

#include <stdlib.h>

#include "tests/volume_fixtures.h"

enum { NX = 32, NY = 32, NZ = 16 };

/* Labels constant along z: the left half (x < 12) is 0 (unlabelled), the right a pattern of
 * labels 1, 2, 3 and 0 in 5 x 6 blocks, so label 1 touches 0 and other labels. */
static int label_at(int i, int j)
{
    if (i < 12) return 0;
    static const int pat[4] = { 1, 2, 0, 3 };
    return pat[((i - 12) / 5 + (j / 6) * 3) % 4];
}

static void make_labels(volume *v)
{
    const int dim[3] = { NX, NY, NZ }, lo[3] = { 0, 0, 0 };
    assert_int_equal(volume_init(v, dim, lo, dim, VOL_U8), 0);
    for (int k = 0; k < NZ; k++)
        for (int j = 0; j < NY; j++)
            for (int i = 0; i < NX; i++) volume_set(v, i, j, k, (float)label_at(i, j));
}

static const float colours[4][3] = { { 0, 0, 0 }, { 1, 0, 0 }, { 0, 1, 0 }, { 0, 0, 1 } };

static void label_tf(tf1d *tf, float alpha)
{
    tf_point p[4];
    for (int l = 0; l < 4; l++) {
        p[l].value = (float)(3 - l);   /* any order */
        p[l].r = colours[3 - l][0];
        p[l].g = colours[3 - l][1];
        p[l].b = colours[3 - l][2];
        p[l].a = l == 3 ? 0.0f : alpha;   /* label 0 transparent */
    }
    assert_int_equal(tf_from_labels(tf, p, 4, 1.0f), 0);
}

static void ortho_view(vr_view *v)
{
    view_init(v, 80, 80, v3(15.5f, 15.5f, 60.0f), v3(15.5f, 15.5f, 0.0f), 1);
    v->cam.ortho_height = 34.0f;
    v->cam.zfar = 200.0f;
}

/* 1 if rgba is the background or (premultiplied, alpha 1) one label colour */
static int in_palette(const float *px)
{
    if (px[3] == 0 && px[0] == 0 && px[1] == 0 && px[2] == 0) return 1;
    for (int l = 1; l < 4; l++) {
        int same = fabsf(px[3] - 1.0f) < 1e-6f;
        for (int c = 0; c < 3; c++) same &= fabsf(px[c] - colours[l][c]) < 1e-6f;
        if (same) return 1;
    }
    return 0;
}

static int count_off_palette(const image *im, int *labelled)
{
    int off = 0;
    *labelled = 0;
    for (int i = 0; i < im->width * im->height; i++) {
        const float *px = im->rgbaf + 4 * (size_t)i;
        off += !in_palette(px);
        *labelled += px[3] > 0;
    }
    return off;
}

static void test_table(void **state)
{
    (void)state;
    tf1d t;
    label_tf(&t, 0.5f);
    assert_true(t.label);
    float o[4];
    for (int l = 0; l < 4; l++) {
        tf_lookup(&t, (float)l, o);
        for (int c = 0; c < 3; c++) assert_true(o[c] == (l ? colours[l][c] : 0.0f));
        assert_true(o[3] == (l ? 0.5f : 0.0f));
    }
    const float outside[] = { -5.0f, 4.0f, 1000.0f, NAN };
    for (size_t i = 0; i < sizeof outside / sizeof outside[0]; i++) {
        tf_lookup(&t, outside[i], o);
        assert_true(o[3] == 0.0f);
    }
    /* bricks: only 0s is empty even though 1 is visible next to it; 0..1 is not */
    assert_true(tf_max_opacity(&t, 0.0f, 0.0f) == 0.0f);
    assert_true(tf_max_opacity(&t, 0.0f, 1.0f) == 0.5f);
    assert_true(tf_max_opacity(&t, 4.0f, 200.0f) == 0.0f);
    /* errors */
    tf_point bad[2] = { { 1.5f, 1, 0, 0, 1 }, { 2, 1, 0, 0, 1 } };
    assert_int_equal(tf_from_labels(&t, bad, 2, 1.0f), MURAL_EINVAL);
    tf_point dup[2] = { { 2, 1, 0, 0, 1 }, { 2, 0, 1, 0, 1 } };
    assert_int_equal(tf_from_labels(&t, dup, 2, 1.0f), MURAL_EINVAL);
    tf_point wide[2] = { { 0, 1, 0, 0, 1 }, { 254, 0, 1, 0, 1 } };
    assert_int_equal(tf_from_labels(&t, wide, 2, 1.0f), MURAL_ERANGE);
    wide[1].value = 253;
    assert_int_equal(tf_from_labels(&t, wide, 2, 1.0f), 0);
    /* a transparent label does not count towards the span (0 and 255 with 0 invisible) */
    tf_point liver[2] = { { 0, 0, 0, 0, 0 }, { 255, 1, 1, 1, 1 } };
    assert_int_equal(tf_from_labels(&t, liver, 2, 1.0f), 0);
    tf_lookup(&t, 255.0f, o);
    assert_true(o[3] == 1.0f);
    tf_lookup(&t, 0.0f, o);
    assert_true(o[3] == 0.0f);
}

/* Opaque labels seen straight down: each pixel is the first labelled sample's colour. */
static void test_nearest_palette(void **state)
{
    (void)state;
    volume v;
    make_labels(&v);
    tf1d tf;
    label_tf(&tf, 1.0f);
    vr_view view;
    ortho_view(&view);
    vr_options o;
    opts(&o, 0, 0.99f);
    o.nearest = 1;
    image im;
    render_ok(&v, NULL, NULL, &tf, &view, &o, &im);
    int labelled = 0;
    assert_int_equal(count_off_palette(&im, &labelled), 0);
    assert_true(labelled > 80 * 80 / 4);
    /* reference mode and the shaded path too */
    image ref;
    o.reference = 1;
    render_ok(&v, NULL, NULL, &tf, &view, &o, &ref);
    assert_int_equal(count_off_palette(&ref, &labelled), 0);
    image_fini(&ref);
    /* trilinear: the same view shows blends at label boundaries (what nearest removes) */
    image tri;
    opts(&o, 0, 0.99f);
    render_ok(&v, NULL, NULL, &tf, &view, &o, &tri);
    assert_true(count_off_palette(&tri, &labelled) > 10);
    image_fini(&tri);
    image_fini(&im);
    volume_fini(&v);
}

/* Skipping: bricks of label 0 are stepped over under nearest sampling, and the image is
 * bit-identical with skipping off; the specialised and generic loops agree. */
static void test_nearest_skip(void **state)
{
    (void)state;
    volume v;
    make_labels(&v);
    tf1d tf;
    label_tf(&tf, 0.2f);
    vr_view view;
    view_init(&view, 64, 48, v3(40.0f, 30.0f, 50.0f), v3(15.5f, 15.5f, 8.0f), 0);
    view.cam.zfar = 200.0f;
    vr_stats st;
    vr_options o;
    opts(&o, 1, 0.99f);
    o.nearest = 1;
    o.brick = 4;
    o.stats = &st;
    image a, b;
    render_ok(&v, NULL, NULL, &tf, &view, &o, &a);
    assert_true(st.skipped > 0);
    long long skipped = st.skipped;
    o.skip = 0;
    render_ok(&v, NULL, NULL, &tf, &view, &o, &b);
    assert_true(st.skipped == 0);
    assert_int_equal(a.width, b.width);
    assert_memory_equal(a.rgbaf, b.rgbaf, sizeof(float) * 4 * (size_t)a.width * a.height);
    image_fini(&b);
    /* the slop a trilinear brick test needs would keep the 0-bricks next to label 1 */
    o.skip = 1;
    o.nearest = 0;
    render_ok(&v, NULL, NULL, &tf, &view, &o, &b);
    assert_true(st.skipped < skipped);
    image_fini(&b);
    image_fini(&a);
    volume_fini(&v);
}

/* Boxes composited front to back (x then... the eye is on +x +y +z, so the far boxes come
 * first from the back): the whole image within float rounding. */
static void test_nearest_boxes(void **state)
{
    (void)state;
    volume v;
    make_labels(&v);
    tf1d tf;
    label_tf(&tf, 0.3f);
    vr_view view;
    view_init(&view, 48, 48, v3(15.5f, 15.5f, 60.0f), v3(15.5f, 15.5f, 0.0f), 1);
    view.cam.ortho_height = 34.0f;
    view.cam.zfar = 200.0f;
    vr_options o;
    opts(&o, 0, 1.0f);
    o.nearest = 1;
    image whole;
    render_ok(&v, NULL, NULL, &tf, &view, &o, &whole);
    /* two boxes split on z: the eye looks down -z, so z >= 7 is in front */
    const int lo0[3] = { 0, 0, 7 }, hi0[3] = { NX, NY, NZ };
    const int lo1[3] = { 0, 0, 0 }, hi1[3] = { NX, NY, 7 };
    image f, bk;
    render_ok(&v, lo0, hi0, &tf, &view, &o, &f);
    render_ok(&v, lo1, hi1, &tf, &view, &o, &bk);
    double worst = 0;
    for (int y = 0; y < 48; y++)
        for (int x = 0; x < 48; x++) {
            float a[4], b[4], w[4];
            pixel(&f, x, y, a);
            pixel(&bk, x, y, b);
            pixel(&whole, x, y, w);
            for (int c = 0; c < 4; c++) {
                double comp = a[c] + (1.0 - a[3]) * b[c];
                if (fabs(comp - w[c]) > worst) worst = fabs(comp - w[c]);
            }
        }
    assert_true(worst < 1e-5);
    image_fini(&f);
    image_fini(&bk);
    image_fini(&whole);
    volume_fini(&v);
}

/* The sort-last partition's bricks: a brick of label 0 only is empty under the label table
 * (it would not be under a piecewise-linear tf through the same colours), and a brick with a
 * visible label is not. */
static void test_partition_bricks(void **state)
{
    (void)state;
    volume v;
    make_labels(&v);
    tf1d tf;
    label_tf(&tf, 0.2f);
    part_bricks b;
    assert_int_equal(part_bricks_init(&b, v.dim, 4), 0);
    assert_int_equal(part_bricks_add_volume(&b, &v), 0);
    int empty = 0, full = 0;
    for (int bk = 0; bk < b.n[2]; bk++)
        for (int bj = 0; bj < b.n[1]; bj++)
            for (int bi = 0; bi < b.n[0]; bi++) {
                /* does the brick hold a non-zero label? (cells bi*4 .. bi*4+4 inclusive) */
                int any = 0;
                for (int j = bj * 4; j <= bj * 4 + 4 && j < NY; j++)
                    for (int i = bi * 4; i <= bi * 4 + 4 && i < NX; i++) any |= label_at(i, j) != 0;
                int ne = part_brick_nonempty(&b, &tf, bi, bj, bk);
                assert_int_equal(ne, any);
                empty += !ne;
                full += ne;
            }
    assert_true(empty > 0 && full > 0);
    /* the same colours as a piecewise-linear tf: label 0's bricks touch label 1's ramp */
    tf_point p[] = { { 0, 0, 0, 0, 0 }, { 1, 1, 0, 0, 0.2f }, { 3, 0, 0, 1, 0.2f } };
    tf1d lin;
    assert_int_equal(tf_from_points(&lin, p, 3, 256, 1.0f), 0);
    assert_true(tf_max_opacity(&lin, 0.0f, 0.0f) == 0.0f);
    assert_true(tf_max_opacity(&lin, 0.0f, 0.01f) > 0.0f);
    part_bricks_fini(&b);
    volume_fini(&v);
}

static void test_scene(void **state)
{
    (void)state;
    scene s;
    mural_error e = { 0 };
    const char *ok = "volume x.nrrd\n  sample nearest\n  label 84 0.7 0.2 0.2 0.05\n"
                     "  label 127 0.3 0.4 0.9 0.5\n  label 0 0 0 0 0\n  label 255 1 1 1 0.9\n";
    int rc = scene_parse(ok, strlen(ok), "t.scene", &s, &e);
    if (rc) print_message("%s\n", e.msg);
    assert_int_equal(rc, 0);
    assert_int_equal(s.vol[0].nearest, 1);
    assert_true(s.vol[0].tf.label);
    float o[4];
    tf_lookup(&s.vol[0].tf, 127.0f, o);
    assert_true(o[2] == 0.9f && o[3] == 0.5f);
    tf_lookup(&s.vol[0].tf, 100.0f, o);
    assert_true(o[3] == 0.0f);
    const char *lin = "volume x.nrrd\n  sample linear\n  tf 0 0 0 0 0\n  tf 1 1 1 1 1\n";
    assert_int_equal(scene_parse(lin, strlen(lin), "t.scene", &s, &e), 0);
    assert_int_equal(s.vol[0].nearest, 0);
    assert_false(s.vol[0].tf.label);
    static const struct { const char *text, *msg; } bad[] = {
        { "volume x.nrrd\n  label 1 1 1 1 1\n  tf 0 0 0 0 0\n", "t.scene:1: expected at least 2 'tf'" },
        { "volume x.nrrd\n  label 1.5 1 1 1 1\n", "t.scene:2: expected an integer label" },
        { "volume x.nrrd\n  label 1 1 1 1 1\n  label 1 0 1 1 1\n", "t.scene:3:" },
        { "volume x.nrrd\n  label 1 1 1 1 2\n", "t.scene:2:" },
        { "volume x.nrrd\n  label 0 1 1 1 1\n  label 300 1 1 1 1\n", "t.scene:1: expected "
          "visible 'label' values" },
        { "volume x.nrrd\n  sample cubic\n  tf 0 0 0 0 0\n  tf 1 1 1 1 1\n", "t.scene:2:" },
        { "label 1 1 1 1 1\n", "t.scene:1:" },
    };
    for (size_t i = 0; i < sizeof bad / sizeof bad[0]; i++) {
        rc = scene_parse(bad[i].text, strlen(bad[i].text), "t.scene", &s, &e);
        if (rc == 0 || !strstr(e.msg, bad[i].msg))
            print_message("case %zu: rc %d, '%s'\n", i, rc, e.msg);
        assert_int_not_equal(rc, 0);
        assert_non_null(strstr(e.msg, bad[i].msg));
    }
    /* label lines after tf points replace them (what --set 'label ...' does), a whole tf
     * line replaces labels */
    const char *sw = "volume x.nrrd\n  tf 0 0 0 0 0\n  tf 300 1 1 1 1\n  label 7 1 0 0 1\n";
    assert_int_equal(scene_parse(sw, strlen(sw), "t.scene", &s, &e), 0);
    assert_true(s.vol[0].tf.label);
    tf_lookup(&s.vol[0].tf, 7.0f, o);
    assert_true(o[0] == 1.0f && o[1] == 0.0f && o[3] == 1.0f);
    tf_lookup(&s.vol[0].tf, 150.0f, o);
    assert_true(o[3] == 0.0f);
    const char *sw2 = "volume x.nrrd\n  label 7 1 0 0 1\n  tf 0 0 0 0 0 300 1 1 1 1\n";
    assert_int_equal(scene_parse(sw2, strlen(sw2), "t.scene", &s, &e), 0);
    assert_false(s.vol[0].tf.label);
    /* the example scene */
    assert_int_equal(scene_load("scenes/liver-labels.scene", &s, &e), 0);
    assert_true(s.vol[0].nearest && s.vol[0].tf.label);
    tf_lookup(&s.vol[0].tf, 127.0f, o);
    assert_true(o[2] == 0.95f && o[3] == 0.5f);
    tf_lookup(&s.vol[0].tf, 126.0f, o);
    assert_true(o[3] == 0.0f);
    /* the knob applies to every volume */
    assert_int_equal(scene_parse(lin, strlen(lin), "t.scene", &s, &e), 0);
    assert_int_equal(scene_volume_set(&s, "sample nearest", "--set", &e), 0);
    assert_int_equal(s.vol[0].nearest, 1);
}

int main(int argc, char **argv)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_table),
        cmocka_unit_test(test_nearest_palette),
        cmocka_unit_test(test_nearest_skip),
        cmocka_unit_test(test_nearest_boxes),
        cmocka_unit_test(test_partition_bricks),
        cmocka_unit_test(test_scene),
    };
    if (argc > 1) cmocka_set_test_filter(argv[1]);
    return cmocka_run_group_tests_name("volume_label", tests, NULL, vol_teardown);
}
