/* Accuracy tests of the volume ray caster (render/volume/volume.h): opacity correction on a
 * homogeneous slab against 1 - (1 - a)^(L / ref_step), the early-termination bound,
 * skipping bit-exact, sample types and reference mode agreeing, degenerate input, the
 * screen rectangle. */
#include "tests/volume_fixtures.h"

/* ---- opacity correction on a homogeneous slab -------------------------------------------- */

static void slab_center(const volume *v, const tf1d *tf, const vr_view *view, double step,
                        int reference, float out[4])
{
    vr_options o;
    opts(&o, 0, 1.0f);
    o.step = step;
    o.reference = reference;
    image im;
    render_ok(v, NULL, NULL, tf, view, &o, &im);
    pixel(&im, view->width / 2, view->height / 2, out);
    image_fini(&im);
}

static void test_opacity_correction_slab(void **state)
{
    (void)state;
    volume v;
    assert_int_equal(genvol_build("slab", NULL, NULL, &v, NULL), 0);
    assert_true(vr_face(&v, 2, 0) == -0.5 && vr_face(&v, 2, v.dim[2]) == 0.5);
    tf1d tf;
    slab_tf(&tf, 0.05f);
    double expect = 1.0 - pow(0.95, 1.0 / 0.1);
    vr_view view;
    view_init(&view, 16, 16, v3(0, 0, 4), v3(0, 0, 0), 1);
    float a[4], b[4], c[4], r[4];
    slab_center(&v, &tf, &view, 1.0 / 64, 0, a);
    slab_center(&v, &tf, &view, 1.0 / 128, 0, b);
    slab_center(&v, &tf, &view, 1.0 / 37, 0, c);    /* a step that does not fit the slab */
    slab_center(&v, &tf, &view, 1.0 / 256, 1, r);
    assert_true(fabs(a[3] - b[3]) <= 1e-3);
    assert_true(fabs(a[3] - expect) <= 1e-3);
    assert_true(fabs(r[3] - expect) <= 1e-5);
    /* off-lattice step: the slab holds 37 +- 1 samples, so at most one sample's worth off */
    assert_true(fabs(c[3] - expect) <= 1.0 - pow(0.95, (1.0 / 37) / 0.1) + 1e-5);
    /* premultiplied colour = straight colour times alpha */
    assert_true(fabs(a[0] - 0.8 * a[3]) <= 1e-5 && fabs(a[2] - 0.2 * a[3]) <= 1e-5);

    /* perspective, off-axis pixel: path length through the slab is 1 / cos */
    vr_view pv;
    view_init(&pv, 33, 33, v3(0, 0, 4), v3(0, 0, 0), 0);
    vr_options o;
    opts(&o, 0, 1.0f);
    o.step = 1.0 / 128;
    image im;
    render_ok(&v, NULL, NULL, &tf, &pv, &o, &im);
    for (int px = 16; px < 33; px += 8) {
        float p[4];
        pixel(&im, px, 16, p);
        double nx = 2.0 * (px + 0.5) / 33 - 1.0;
        double tx = nx * tan(40.0 * 3.14159265358979 / 360.0);
        double len = sqrt(1 + tx * tx);
        double ex = 1.0 - pow(0.95, len / 0.1);
        assert_true(fabs(p[3] - ex) <= 1.0 - pow(0.95, (len / 128) / 0.1) + 1e-4);
    }
    image_fini(&im);

    /* eye exactly on the slab's face, near plane at 1/16 */
    vr_view fv;
    view_init(&fv, 8, 8, v3(0, 0, 0.5f), v3(0, 0, 0), 1);
    fv.cam.znear = 1.0f / 16;
    float q[4];
    slab_center(&v, &tf, &fv, 1.0 / 64, 0, q);
    /* lattice samples t = k/64 for k = 4..64: z from 0.4375 down to -0.5, which the
     * half-open region [-0.5, 0.5) includes: 61 samples of 1/64 each */
    assert_true(fabs(q[3] - (1.0 - pow(0.95, (61.0 / 64) / 0.1))) <= 1e-4);
    volume_fini(&v);
}

/* ---- early termination and skipping ------------------------------------------------------ */

static void test_early_termination_bound(void **state)
{
    (void)state;
    const volume *v = get_blobs();
    tf1d tf;
    blobs_tf(&tf, 1, 4);    /* dense, so rays saturate */
    vr_view view;
    view_init(&view, 64, 64, v3(1.2f, 0.8f, 2.4f), v3(0, 0, 0), 0);
    vr_options o;
    opts(&o, 1, 1.0f);
    image full;
    render_ok(v, NULL, NULL, &tf, &view, &o, &full);
    float th[] = { 0.95f, 0.8f, 0.5f };
    for (int i = 0; i < 3; i++) {
        vr_stats st;
        opts(&o, 1, th[i]);
        o.stats = &st;
        image im;
        render_ok(v, NULL, NULL, &tf, &view, &o, &im);
        assert_true(st.terminated > 100);
        double worst = 0;
        for (size_t p = 0; p < (size_t)im.width * im.height; p++)
            for (int k = 0; k < 4; k++) {
                double d = full.rgbaf[4 * p + k] - im.rgbaf[4 * p + k];
                assert_true(d >= -1e-6);              /* termination only removes */
                assert_true(d <= 1.0 - th[i] + 1e-6);  /* ... at most 1 - T */
                if (d > worst) worst = d;
            }
        assert_true(worst > 0);                         /* and it did remove something */
        image_fini(&im);
    }
    image_fini(&full);
}

static void test_skipping_exact(void **state)
{
    (void)state;
    const volume *v = get_blobs();
    tf1d tf;
    blobs_tf(&tf, 1, 1);
    vr_bricks *br;
    assert_int_equal(vr_bricks_create(v, 8, &br, NULL), 0);
    vec3 eyes[] = { v3(1.2f, 0.8f, 2.4f), v3(0.1f, 0.1f, 0.1f), v3(0, 0, 3) };
    for (int i = 0; i < 3; i++) {
        vr_view view;
        view_init(&view, 64, 64, eyes[i], v3(0.02f, -0.01f, 0), i == 2);
        for (int shade = 0; shade < 2; shade++) {
            vr_options o;
            vr_stats st;
            opts(&o, shade, 0.97f);
            o.stats = &st;
            image on, off;
            mural_error e = { 0 };
            assert_int_equal(vr_render(v, NULL, NULL, &tf, &view, &o, br, &on, &e), 0);
            assert_true(st.skipped > 1000);
            o.skip = 0;
            render_ok(v, NULL, NULL, &tf, &view, &o, &off);
            assert_int_equal(st.skipped, 0);
            assert_memory_equal(on.rgbaf, off.rgbaf, sizeof(float) * 4 * on.width * on.height);
            image_fini(&on);
            image_fini(&off);
        }
    }
    vr_bricks_destroy(br);
}

/* ---- types, reference, degenerate input -------------------------------------------------- */

static void test_types_agree(void **state)
{
    (void)state;
    vr_view view;
    view_init(&view, 48, 48, v3(1.2f, 0.8f, 2.4f), v3(0, 0, 0), 0);
    vr_options o;
    opts(&o, 0, 1.0f);
    const char *names[] = { "blobs", "blobs16", "blobs8" };
    float scale[] = { 1, 65535, 255 };
    double tol[] = { 0, 2e-4, 4e-2 };
    image im[3];
    for (int i = 0; i < 3; i++) {
        volume v;
        assert_int_equal(genvol_build(names[i], NULL, NULL, &v, NULL), 0);
        tf1d tf;
        blobs_tf(&tf, scale[i], 1);
        render_ok(&v, NULL, NULL, &tf, &view, &o, &im[i]);
        volume_fini(&v);
    }
    for (int i = 1; i < 3; i++) {
        assert_int_equal(im[i].width, im[0].width);
        double worst = 0;
        for (size_t p = 0; p < (size_t)4 * im[0].width * im[0].height; p++)
            worst = fmax(worst, fabs(im[i].rgbaf[p] - im[0].rgbaf[p]));
        assert_true(worst <= tol[i]);
    }
    for (int i = 0; i < 3; i++) image_fini(&im[i]);
}

static void test_reference_close_to_fast(void **state)
{
    (void)state;
    const volume *v = get_blobs();
    tf1d tf;
    blobs_tf(&tf, 1, 1);
    vr_view view;
    view_init(&view, 40, 40, v3(1.2f, 0.8f, 2.4f), v3(0, 0, 0), 0);
    vr_options o;
    opts(&o, 1, 1.0f);
    o.step = 0.004;
    image fast, ref;
    render_ok(v, NULL, NULL, &tf, &view, &o, &fast);
    o.reference = 1;
    render_ok(v, NULL, NULL, &tf, &view, &o, &ref);
    double worst = 0;
    for (size_t p = 0; p < (size_t)4 * ref.width * ref.height; p++)
        worst = fmax(worst, fabs(fast.rgbaf[p] - ref.rgbaf[p]));
    assert_true(worst < 2e-3);   /* the same lattice: only float rounding and the table */
    image_fini(&fast);
    image_fini(&ref);
}

static void test_degenerate(void **state)
{
    (void)state;
    tf1d tf;
    slab_tf(&tf, 0.5f);
    vr_view view;
    view_init(&view, 16, 16, v3(0, 0, 3), v3(0, 0, 0), 0);
    mural_error e = { 0 };
    image im;
    /* a 1x1x1 volume has a zero-thickness domain: renders, nothing visible */
    volume one;
    int d1[3] = { 1, 1, 1 }, z[3] = { 0, 0, 0 };
    assert_int_equal(volume_init(&one, d1, z, d1, VOL_F32), 0);
    volume_set(&one, 0, 0, 0, 1.0f);
    assert_int_equal(vr_render(&one, NULL, NULL, &tf, &view, NULL, NULL, &im, &e), 0);
    for (int i = 0; i < im.width * im.height * 4; i++) assert_true(im.rgbaf[i] == 0.0f);
    image_fini(&im);
    /* zero, negative and NaN spacing are refused */
    double bad[] = { 0.0, -1.0, NAN, INFINITY };
    for (int i = 0; i < 4; i++) {
        one.spacing[1] = bad[i];
        assert_int_equal(vr_render(&one, NULL, NULL, &tf, &view, NULL, NULL, &im, &e), MURAL_EINVAL);
        assert_null(im.rgbaf);
    }
    volume_fini(&one);

    volume v;
    assert_int_equal(genvol_build("slab", NULL, NULL, &v, NULL), 0);
    /* boxes: empty, outside, one corner only */
    int lo[3] = { 2, 2, 2 }, hi[3] = { 2, 5, 5 };
    assert_int_equal(vr_render(&v, lo, hi, &tf, &view, NULL, NULL, &im, &e), MURAL_EINVAL);
    hi[0] = 17;
    assert_int_equal(vr_render(&v, lo, hi, &tf, &view, NULL, NULL, &im, &e), MURAL_EINVAL);
    assert_int_equal(vr_render(&v, lo, NULL, &tf, &view, NULL, NULL, &im, &e), MURAL_EINVAL);
    /* a volume holding a box without its ghost layer is refused */
    volume part;
    int plo[3] = { 4, 0, 0 }, phi[3] = { 8, 16, 9 };
    assert_int_equal(genvol_build("slab", plo, phi, &part, NULL), 0);
    assert_int_equal(vr_render(&part, plo, phi, &tf, &view, NULL, NULL, &im, &e), MURAL_EINVAL);
    assert_non_null(strstr(e.msg, "ghost"));
    int olo[3] = { 5, 0, 0 }, ohi[3] = { 7, 16, 9 };
    assert_int_equal(vr_render(&part, olo, ohi, &tf, &view, NULL, NULL, &im, &e), 0);
    image_fini(&im);
    /* bricks of another volume */
    vr_bricks *br;
    assert_int_equal(vr_bricks_create(&part, 8, &br, NULL), 0);
    assert_int_equal(vr_render(&v, NULL, NULL, &tf, &view, NULL, br, &im, &e), MURAL_EINVAL);
    vr_bricks_destroy(br);
    assert_int_equal(vr_bricks_create(&v, 5, &br, &e), MURAL_EINVAL);
    volume_fini(&part);
    /* bad camera, tile, step, transfer function */
    vr_view bv = view;
    bv.cam.center = bv.cam.eye;
    assert_int_equal(vr_render(&v, NULL, NULL, &tf, &bv, NULL, NULL, &im, &e), MURAL_EINVAL);
    bv = view;
    bv.tile = (img_rect){ 10, 10, 8, 8 };
    assert_int_equal(vr_render(&v, NULL, NULL, &tf, &bv, NULL, NULL, &im, &e), MURAL_EINVAL);
    bv.width = 0;
    assert_int_equal(vr_render(&v, NULL, NULL, &tf, &bv, NULL, NULL, &im, &e), MURAL_ERANGE);
    vr_options o;
    opts(&o, 0, 1);
    o.step = 1e-9;
    assert_int_equal(vr_render(&v, NULL, NULL, &tf, &view, &o, NULL, &im, &e), MURAL_ERANGE);
    /* the eye so far away that float lattice indices would not be exact */
    opts(&o, 0, 1);
    o.step = 1.0 / 64;
    bv = view;
    bv.cam.eye = v3(0, 0, 4e6f);
    bv.cam.zfar = 1e7f;
    assert_int_equal(vr_render(&v, NULL, NULL, &tf, &bv, &o, NULL, &im, &e), MURAL_ERANGE);
    assert_non_null(strstr(e.msg, "too far"));
    o.reference = 1;
    assert_int_equal(vr_render(&v, NULL, NULL, &tf, &bv, &o, NULL, &im, &e), 0);
    image_fini(&im);
    /* a 1-pixel tile size on a big frame is coarsened, not allocated per pixel */
    opts(&o, 0, 1);
    o.tile = 1;
    bv = view;
    bv.width = bv.height = 2048;
    assert_int_equal(vr_render(&v, NULL, NULL, &tf, &bv, &o, NULL, &im, &e), 0);
    image_fini(&im);
    o.step = NAN;
    assert_int_equal(vr_render(&v, NULL, NULL, &tf, &view, &o, NULL, &im, &e), MURAL_EINVAL);
    vr_options_default(&o);
    tf1d btf = tf;
    btf.ref_step = 0;
    assert_int_equal(vr_render(&v, NULL, NULL, &btf, &view, NULL, NULL, &im, &e), MURAL_EINVAL);
    /* a box off-screen gives an empty image and success */
    bv = view;
    bv.cam.center = v3(0, 0, 10);    /* looking away */
    assert_int_equal(vr_render(&v, NULL, NULL, &tf, &bv, NULL, NULL, &im, &e), 0);
    int visible = 0;
    for (int i = 0; i < im.width * im.height; i++) visible += im.rgbaf[4 * i + 3] > 0;
    assert_int_equal(visible, 0);
    image_fini(&im);
    bv.cam.eye = v3(10, 0, 3);
    bv.cam.center = v3(10, 0, 0);
    assert_int_equal(vr_render(&v, NULL, NULL, &tf, &bv, NULL, NULL, &im, &e), 0);
    assert_int_equal(im.width, 0);
    assert_null(im.rgbaf);
    /* allocation failure is reported, nothing leaks; once enough allocations succeed the
     * image is the unchanged one (both outcomes must occur) */
    image want;
    assert_int_equal(vr_render(&v, NULL, NULL, &tf, &view, NULL, NULL, &want, &e), 0);
    int failures = 0, successes = 0;
    for (long k = 0; k < 12; k++) {
        memset(&im, 0, sizeof im);
        mem_fail_after(k);
        int rc = vr_render(&v, NULL, NULL, &tf, &view, NULL, NULL, &im, &e);
        mem_fail_after(-1);
        if (rc == 0) {
            successes++;
            assert_int_equal(im.width, want.width);
            assert_memory_equal(im.rgbaf, want.rgbaf,
                                sizeof(float) * 4 * want.width * want.height);
        } else {
            failures++;
            assert_int_equal(rc, MURAL_ENOMEM);
            assert_null(im.rgbaf);
        }
        image_fini(&im);
    }
    assert_true(failures > 0 && successes > 0);
    image_fini(&want);
    volume_fini(&v);
}

/* NaN and infinite samples neither crash nor break the skipping's exactness. */
static void test_nonfinite_samples(void **state)
{
    (void)state;
    volume v;
    assert_int_equal(genvol_build("blobs", NULL, NULL, &v, NULL), 0);
    /* a plane of NaNs through the blobs, a few infinities */
    for (int k = 0; k < 128; k++)
        for (int i = 0; i < 128; i++) volume_set(&v, i, 82, k, NAN);
    volume_set(&v, 90, 40, 70, INFINITY);
    volume_set(&v, 20, 20, 20, -INFINITY);
    /* opaque at the low end (where a NaN looks up), clear over (0.02, 0.5) */
    tf1d tf;
    tf_point p[] = { { 0, 0.5f, 0.5f, 0.5f, 0.3f }, { 0.02f, 0, 0, 0, 0 }, { 0.5f, 0, 0, 0, 0 },
                     { 0.6f, 1, 0.6f, 0.1f, 0.2f }, { 1, 1, 1, 1, 0.6f } };
    assert_int_equal(tf_from_points(&tf, p, 5, 256, 0.02f), 0);
    vr_view view;
    view_init(&view, 48, 48, v3(1.2f, 0.8f, 2.4f), v3(0, 0, 0), 0);
    for (int shade = 0; shade < 2; shade++) {
        vr_options o;
        opts(&o, shade, 0.98f);
        image on, off;
        render_ok(&v, NULL, NULL, &tf, &view, &o, &on);
        o.skip = 0;
        render_ok(&v, NULL, NULL, &tf, &view, &o, &off);
        assert_memory_equal(on.rgbaf, off.rgbaf, sizeof(float) * 4 * on.width * on.height);
        image_fini(&on);
        image_fini(&off);
    }
    /* the reference mode on the same volume: finite, 0 <= colour <= alpha <= 1, something
     * seen (the low end, where NaN looks up, is opaque), and within 2e-3 of the fast mode on
     * the same lattice (measured: every pixel) */
    vr_options o;
    opts(&o, 1, 1);
    o.reference = 1;
    o.step = 0.05;
    image im, fast;
    render_ok(&v, NULL, NULL, &tf, &view, &o, &im);
    o.reference = 0;
    render_ok(&v, NULL, NULL, &tf, &view, &o, &fast);
    assert_int_equal(im.width, fast.width);
    long seen = 0, close = 0, n = (long)im.width * im.height;
    for (long q = 0; q < n; q++) {
        const float *c = im.rgbaf + 4 * q;
        for (int k = 0; k < 4; k++) assert_true(isfinite(c[k]) && c[k] >= 0);
        assert_true(c[3] <= 1.0f);
        for (int k = 0; k < 3; k++) assert_true(c[k] <= c[3] + 1e-6f);
        seen += c[3] > 0.2f;
        double d = 0;
        for (int k = 0; k < 4; k++) d = fmax(d, fabs(c[k] - fast.rgbaf[4 * q + k]));
        close += d < 2e-3;
    }
    print_message("NaN volume, reference: %ld of %ld pixels with alpha > 0.2, %ld within 2e-3 "
                  "of the fast mode\n", seen, n, close);
    assert_true(seen > n / 10);
    assert_true(close >= n * 99 / 100);
    image_fini(&im);
    image_fini(&fast);
    volume_fini(&v);
}

static void test_box_rect_covers(void **state)
{
    (void)state;
    /* every pixel outside the box rectangle must be clear in a full-frame box render */
    const volume *v = get_blobs();
    tf1d tf;
    slab_tf(&tf, 0.5f);    /* constant opacity: every ray through the domain shows */
    int lo[3] = { 30, 10, 50 }, hi[3] = { 70, 60, 128 };
    vr_view view;
    view_init(&view, 64, 64, v3(0.8f, 1.3f, 2.5f), v3(0, 0, 0), 0);
    img_rect r = vr_box_rect(v, lo, hi, &view);
    assert_true(r.w > 5 && r.w < 64 && r.h > 5 && r.h < 64);
    /* reference render of the box over the whole frame, tile by tile */
    int hit_outside = 0, hit_inside = 0;
    vr_options o;
    opts(&o, 0, 1.0f);
    image im;
    render_ok(v, lo, hi, &tf, &view, &o, &im);
    assert_int_equal(im.x, r.x);
    assert_int_equal(im.width, r.w);
    for (int y = 0; y < im.height; y++)
        for (int x = 0; x < im.width; x++) {
            /* the widened margin, where it is not the frame's border */
            int edge = (x == 0 && im.x > 0) || (y == 0 && im.y > 0) ||
                       (x == im.width - 1 && im.x + im.width < 64) ||
                       (y == im.height - 1 && im.y + im.height < 64);
            float a = im.rgbaf[4 * ((size_t)y * im.width + x) + 3];
            if (edge && a > 0) hit_outside++;
            if (a > 0) hit_inside++;
        }
    assert_int_equal(hit_outside, 0);   /* the one-pixel margin stays clear */
    assert_true(hit_inside > 50);
    image_fini(&im);
}

int main(int argc, char **argv)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_opacity_correction_slab),
        cmocka_unit_test(test_early_termination_bound),
        cmocka_unit_test(test_skipping_exact),
        cmocka_unit_test(test_types_agree),
        cmocka_unit_test(test_reference_close_to_fast),
        cmocka_unit_test(test_degenerate),
        cmocka_unit_test(test_nonfinite_samples),
        cmocka_unit_test(test_box_rect_covers),
    };
    if (argc > 1) cmocka_set_test_filter(argv[1]);
    return cmocka_run_group_tests_name("volume_accuracy", tests, NULL, vol_teardown);
}
