/* The volume caster's specialised marching loops against the generic one, and `step auto`.
 *
 * - Every specialised loop (uint8, uint16, float; shaded or not; skipping on or off; whole
 *   volume or a sub-box; early termination on or off) gives images bit-identical (memcmp)
 *   to the generic loop, which calls the samplers through function pointers.
 * - vr_step_auto: on the blobs and the liver, rendering at the step it picks meets the PSNR
 *   target against the reference within 1 dB; a stricter target never picks a larger step;
 *   the smooth blobs get a larger step than the label-valued liver. */
#include "tests/volume_fixtures.h"
#include "render/scene/loadvol.h"

static void same_image(const image *a, const image *b)
{
    assert_int_equal(a->width, b->width);
    assert_int_equal(a->height, b->height);
    assert_int_equal(a->x, b->x);
    assert_int_equal(a->y, b->y);
    assert_true(a->width > 0);
    assert_memory_equal(a->rgbaf, b->rgbaf, (size_t)a->width * a->height * 4 * sizeof(float));
}

static void check_paths(const volume *v, const tf1d *tf, const int *lo, const int *hi)
{
    vr_view view;
    view_init(&view, 40, 36, v3(1.6f, 1.1f, 2.6f), v3(0, 0, 0), 0);
    double sum = 0;
    for (int shade = 0; shade < 2; shade++)
        for (int skip = 0; skip < 2; skip++)
            for (int ert = 0; ert < 2; ert++) {
                vr_options o;
                opts(&o, shade, ert ? 0.95f : 1.0f);
                o.skip = skip;
                image a, b;
                vr_stats sa, sb;
                o.stats = &sa;
                render_ok(v, lo, hi, tf, &view, &o, &a);
                o.generic = 1;
                o.stats = &sb;
                render_ok(v, lo, hi, tf, &view, &o, &b);
                same_image(&a, &b);
                assert_memory_equal(&sa, &sb, sizeof sa);
                if (skip) assert_true(sa.skipped > 0);
                for (int i = 0; i < a.width * a.height * 4; i++) sum += a.rgbaf[i];
                image_fini(&a);
                image_fini(&b);
            }
    assert_true(sum > 1.0);
}

static void test_paths_bit_identical(void **state)
{
    (void)state;
    static const char *names[] = { "blobs", "blobs8", "blobs16" };
    static const float scale[] = { 1.0f, 255.0f, 65535.0f };
    int lo[3] = { 20, 40, 10 }, hi[3] = { 100, 128, 70 };
    for (int t = 0; t < 3; t++) {
        volume v;
        assert_int_equal(genvol_build(names[t], NULL, NULL, &v, NULL), 0);
        tf1d tf;
        blobs_tf(&tf, scale[t], 1.0f);
        check_paths(&v, &tf, NULL, NULL);
        check_paths(&v, &tf, lo, hi);
        volume_fini(&v);
    }
}

static double psnr(const image *a, const image *b, int w, int h)
{
    double se = 0;
    for (int y = 0; y < h; y++)
        for (int x = 0; x < w; x++) {
            float p[4], q[4];
            pixel(a, x, y, p);
            pixel(b, x, y, q);
            for (int k = 0; k < 4; k++) se += (double)(p[k] - q[k]) * (p[k] - q[k]);
        }
    double mse = se / (4.0 * w * h);
    return mse > 0 ? 10.0 * log10(1.0 / mse) : 999.0;
}

/* Picks the step for each target and checks it against the reference; returns the step
 * picked for targets[0]. */
static double check_auto(const volume *v, const tf1d *tf, const vr_view *view, int shade,
                         const double targets[3])
{
    vr_options o;
    opts(&o, shade, 1.0f);
    o.threads = 2;
    image ref;
    vr_options r = o;
    r.reference = 1;
    double minsp = fmin(v->spacing[0], fmin(v->spacing[1], v->spacing[2]));
    r.step = minsp / 16;
    render_ok(v, NULL, NULL, tf, view, &r, &ref);
    double prev = INFINITY, first = 0;
    for (int i = 0; i < 3; i++) {
        double step = 0, est = 0;
        mural_error e = { 0 };
        assert_int_equal(vr_step_auto(v, tf, view, &o, NULL, targets[i], &step, &est, &e), 0);
        assert_true(step > 0 && step <= prev);
        prev = step;
        if (i == 0) first = step;
        vr_options f = o;
        f.step = step;
        image im;
        render_ok(v, NULL, NULL, tf, view, &f, &im);
        double q = psnr(&im, &ref, view->width, view->height);
        fprintf(stderr, "target %g: step %g voxel, estimated %.1f, measured %.1f dB\n", targets[i], step / minsp, est, q);
        /* met within 1 dB, unless even the smallest candidate (1/8 voxel) was not enough */
        if (step > minsp / 8 * 1.01) assert_true(q >= targets[i] - 1.0);
        image_fini(&im);
    }
    image_fini(&ref);
    double s;
    assert_int_equal(vr_step_auto(v, tf, view, &o, NULL, 0, &s, NULL, NULL), MURAL_EINVAL);
    return first;
}

static void test_step_auto(void **state)
{
    (void)state;
    const volume *b = get_blobs();
    tf1d tf;
    blobs_tf(&tf, 1.0f, 1.0f);
    vr_view view;
    view_init(&view, 64, 64, v3(1.6f, 1.1f, 2.6f), v3(0, 0, 0), 0);
    static const double tb[3] = { 45, 60, 75 }, tl[3] = { 30, 36, 42 };
    double sb = check_auto(b, &tf, &view, 1, tb) / b->spacing[0];

    static scene s;
    mural_error e = { 0 };
    assert_int_equal(scene_load("scenes/liver.scene", &s, &e), 0);
    volume liver;
    assert_int_equal(load_volume(&s, 0, NULL, NULL, &liver, &e), 0);
    vr_view_from_scene(&s, 0, &view);
    view.width = view.height = 48;
    double sl = check_auto(&liver, &s.vol[0].tf, &view, 0, tl) / liver.spacing[0];
    assert_true(sb > sl);
    volume_fini(&liver);
}

/* A ramp along x (value 4 i at sample i, 64 x 16 x 16 float) under a transfer function
 * with one spike two value units wide at 128: the spike is half a voxel thick in space, a
 * quarter of a 2-voxel step. */
static void spike_setup(volume *v, tf1d *tf, vr_view *view)
{
    int dim[3] = { 64, 16, 16 }, lo[3] = { 0, 0, 0 };
    assert_int_equal(volume_init(v, dim, lo, dim, VOL_F32), 0);
    for (int k = 0; k < 16; k++)
        for (int j = 0; j < 16; j++)
            for (int i = 0; i < 64; i++) volume_set(v, i, j, k, 4.0f * i);
    for (int a = 0; a < 3; a++) {
        v->spacing[a] = 1.0;
        v->origin[a] = 0.0;
    }
    tf_point p[] = {
        { 0, 0, 0, 0, 0 }, { 127, 0, 0, 0, 0 }, { 128, 1.0f, 0.5f, 0.2f, 0.6f },
        { 129, 0, 0, 0, 0 }, { 255, 0, 0, 0, 0 },
    };
    assert_int_equal(tf_from_points(tf, p, 5, 256, 1.0f), 0);
    view_init(view, 32, 32, v3(-30.0f, 8.3f, 7.1f), v3(32.0f, 7.5f, 7.5f), 0);
    view->cam.fovy_deg = 20.0f;
}

static double max_diff(const image *a, const image *b, int w, int h)
{
    double m = 0;
    for (int y = 0; y < h; y++)
        for (int x = 0; x < w; x++) {
            float p[4], q[4];
            pixel(a, x, y, p);
            pixel(b, x, y, q);
            for (int k = 0; k < 4; k++) m = fmax(m, fabs(p[k] - q[k]));
        }
    return m;
}

/* The spike case of doc/volume.md: at a 2-voxel step plain sampling misses the spike on
 * some rays and hits it on others (error over 0.2 in alpha against the reference), the
 * pre-integrated table integrates it (error under 0.03: the bound this test holds it to).
 * The pre-integrated loops are bit-identical to the generic one and with skipping on or
 * off. */
static void test_preint_spike(void **state)
{
    (void)state;
    volume v;
    tf1d tf;
    vr_view view;
    spike_setup(&v, &tf, &view);
    vr_options o;
    opts(&o, 0, 1.0f);
    image ref, plain, pi, pg, pn;
    vr_options r = o;
    r.reference = 1;
    r.step = 1.0 / 16;
    render_ok(&v, NULL, NULL, &tf, &view, &r, &ref);
    o.step = 2.0;
    render_ok(&v, NULL, NULL, &tf, &view, &o, &plain);
    o.preint = 1;
    render_ok(&v, NULL, NULL, &tf, &view, &o, &pi);
    double ep = max_diff(&plain, &ref, 32, 32), ei = max_diff(&pi, &ref, 32, 32);
    fprintf(stderr, "spike at step 2 voxels: plain %.4f, pre-integrated %.4f (max abs error)\n", ep, ei);
    assert_true(ep > 0.2);
    assert_true(ei < 0.03);
    o.generic = 1;
    render_ok(&v, NULL, NULL, &tf, &view, &o, &pg);
    same_image(&pi, &pg);
    o.generic = 0;
    o.skip = 0;
    render_ok(&v, NULL, NULL, &tf, &view, &o, &pn);
    same_image(&pi, &pn);
    image_fini(&ref);
    image_fini(&plain);
    image_fini(&pi);
    image_fini(&pg);
    image_fini(&pn);
    volume_fini(&v);
}

/* Pre-integration on the blobs: bit-identical across loops and skipping, shaded or not,
 * and at a 1-voxel step over 65 dB against the reference (plain sampling reaches about
 * 80 dB here: the 256-entry table side costs a little on smooth data, doc/volume.md). */
static void test_preint_blobs(void **state)
{
    (void)state;
    volume v;
    assert_int_equal(genvol_build("blobs8", NULL, NULL, &v, NULL), 0);
    tf1d tf;
    blobs_tf(&tf, 255.0f, 1.0f);
    vr_view view;
    view_init(&view, 40, 36, v3(1.6f, 1.1f, 2.6f), v3(0, 0, 0), 0);
    for (int shade = 0; shade < 2; shade++) {
        vr_options o;
        opts(&o, shade, 1.0f);
        o.preint = 1;
        o.step = v.spacing[0];
        image a, b, c, ref, plain;
        render_ok(&v, NULL, NULL, &tf, &view, &o, &a);
        o.generic = 1;
        render_ok(&v, NULL, NULL, &tf, &view, &o, &b);
        same_image(&a, &b);
        o.generic = 0;
        o.skip = 0;
        render_ok(&v, NULL, NULL, &tf, &view, &o, &c);
        same_image(&a, &c);
        vr_options r = o;
        r.reference = 1;
        r.step = v.spacing[0] / 16;
        render_ok(&v, NULL, NULL, &tf, &view, &r, &ref);
        o.preint = 0;
        o.skip = 1;
        render_ok(&v, NULL, NULL, &tf, &view, &o, &plain);
        double qp = psnr(&plain, &ref, 40, 36), qi = psnr(&a, &ref, 40, 36);
        fprintf(stderr, "blobs8 step 1 voxel, shade %d: plain %.1f dB, pre-integrated %.1f dB\n", shade, qp, qi);
        assert_true(qi >= 65.0 && qp >= 65.0);
        image_fini(&a);
        image_fini(&b);
        image_fini(&c);
        image_fini(&ref);
        image_fini(&plain);
    }
    volume_fini(&v);
}

int main(int argc, char **argv)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_paths_bit_identical),
        cmocka_unit_test(test_step_auto),
        cmocka_unit_test(test_preint_spike),
        cmocka_unit_test(test_preint_blobs),
    };
    if (argc > 1) cmocka_set_test_filter(argv[1]);
    int rc = cmocka_run_group_tests_name("volume_paths", tests, NULL, NULL);
    volume_fini(&blobs);
    return rc;
}
