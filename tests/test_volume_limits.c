/* Where ray casting fails, tested (issue 14 item 9; doc/stability.md has the table):
 *  - a coarse step (2, 3 and 4 voxels) against the double-precision reference, with the
 *    bound stated in doc/volume.md;
 *  - a transfer-function spike narrower than the step on a ramp: point sampling takes at
 *    most one sample of it, so the error is bounded by one sample's opacity, and some lattice
 *    phases miss the spike entirely (the known failure pre-integration would remove);
 *  - rays lying in the planes of the domain's outer faces, along its edges and through its
 *    corners, against the sample count of the half-open region [face(0), face(dim));
 *  - a lone voxel at a brick corner (and at the grid's corners), skipping on and off;
 *  - single-slice volumes (zero thickness) and a two-slice one;
 *  - saturating opacity: alpha <= 1, 0 <= colour <= alpha, no NaN.
 * Expected values are computed here in double from the model in render/volume.h, never
 * from the caster's own output. */
#include "tests/volume_fixtures.h"

/* A float volume of dims d, spacing sp in every axis, origin 0, every sample `value`. */
static void const_volume(volume *v, int dx, int dy, int dz, double sp, float value)
{
    int d[3] = { dx, dy, dz }, z[3] = { 0, 0, 0 };
    assert_int_equal(volume_init(v, d, z, d, VOL_F32), 0);
    for (int a = 0; a < 3; a++) v->spacing[a] = sp;
    for (size_t i = 0; i < (size_t)dx * dy * dz; i++) ((float *)v->data)[i] = value;
}

/* An orthographic or perspective view of w x h pixels with no lights. */
static void plain_view(vr_view *view, int w, int h, vec3 eye, vec3 center, int ortho)
{
    view_init(view, w, h, eye, center, ortho);
    view->nlights = 0;
    view->ambient = 1;
    view->cam.ortho_height = 0.5f;
    view->cam.znear = 0.01f;
    view->cam.zfar = 50;
}

static double max_abs_diff(const image *a, const image *b)
{
    assert_int_equal(a->width, b->width);
    assert_int_equal(a->height, b->height);
    double worst = 0;
    for (size_t p = 0; p < (size_t)4 * a->width * a->height; p++)
        worst = fmax(worst, fabs((double)a->rgbaf[p] - b->rgbaf[p]));
    return worst;
}

/* Every pixel finite, 0 <= alpha <= 1, 0 <= colour <= alpha (premultiplied). */
static void check_sane(const image *im)
{
    for (size_t p = 0; p < (size_t)im->width * im->height; p++) {
        const float *c = im->rgbaf + 4 * p;
        for (int k = 0; k < 4; k++) assert_true(isfinite(c[k]) && c[k] >= 0.0f);
        assert_true(c[3] <= 1.0f);
        for (int k = 0; k < 3; k++)
            if (!(c[k] <= c[3] + 1e-6f))
                fail_msg("pixel %zu: colour %g above alpha %g", p, (double)c[k], (double)c[3]);
    }
}

/* ---- coarse steps against the reference --------------------------------------------------- */

/* Bound stated in doc/volume.md ("Sampling limits"): the largest per-channel difference from
 * the reference (1/8 voxel, double) of the shaded blobs at a step of 0.5, 2, 3 and 4 voxels,
 * measured 0.0006, 0.010, 0.018 and 0.035; the bound is 0.012 per voxel of step + 0.003. */
static void test_coarse_step_bound(void **state)
{
    (void)state;
    const volume *v = get_blobs();
    tf1d tf;
    blobs_tf(&tf, 1, 1);
    vr_view view;
    view_init(&view, 40, 40, v3(1.2f, 0.8f, 2.4f), v3(0, 0, 0), 0);
    vr_options o;
    opts(&o, 1, 1.0f);
    o.reference = 1;
    image ref;
    render_ok(v, NULL, NULL, &tf, &view, &o, &ref);
    check_sane(&ref);
    double prev = 0, vox = v->spacing[0];
    const double steps[] = { 0.5, 2, 3, 4 };
    for (int i = 0; i < 4; i++) {
        opts(&o, 1, 1.0f);
        o.step = steps[i] * vox;
        image im;
        render_ok(v, NULL, NULL, &tf, &view, &o, &im);
        check_sane(&im);
        double d = max_abs_diff(&im, &ref);
        print_message("step %.1f voxels: max difference from the reference %.4f\n", steps[i], d);
        assert_true(d <= 0.012 * steps[i] + 0.003);
        assert_true(d > prev);          /* coarser is worse: the test sees the step */
        prev = d;
        image_fini(&im);
    }
    image_fini(&ref);
}

/* ---- a transfer-function spike on a ramp ------------------------------------------------- */

#define SPIKE_LO 0.48
#define SPIKE_MID 0.50
#define SPIKE_HI 0.52
#define SPIKE_A 0.9

static double spike_a(double v)
{
    if (v <= SPIKE_LO || v >= SPIKE_HI) return 0;
    return v < SPIKE_MID ? SPIKE_A * (v - SPIKE_LO) / (SPIKE_MID - SPIKE_LO)
                         : SPIKE_A * (SPIKE_HI - v) / (SPIKE_HI - SPIKE_MID);
}

static void test_tf_spike_on_ramp(void **state)
{
    (void)state;
    /* 4 x 4 x 65 samples, value z along z (spacing 1/64 in z, 1 in x and y) */
    volume v;
    int d[3] = { 4, 4, 65 }, z[3] = { 0, 0, 0 };
    assert_int_equal(volume_init(&v, d, z, d, VOL_F32), 0);
    v.spacing[0] = v.spacing[1] = 1;
    v.spacing[2] = 1.0 / 64;
    for (int k = 0; k < 65; k++)
        for (int j = 0; j < 4; j++)
            for (int i = 0; i < 4; i++) volume_set(&v, i, j, k, (float)k / 64);
    const double ref_step = 1.0 / 64;
    tf_point p[] = { { 0, 1, 1, 1, 0 }, { (float)SPIKE_LO, 1, 1, 1, 0 },
                     { (float)SPIKE_MID, 1, 1, 1, (float)SPIKE_A },
                     { (float)SPIKE_HI, 1, 1, 1, 0 }, { 1, 1, 1, 1, 0 } };
    tf1d tf;
    assert_int_equal(tf_from_points(&tf, p, 5, 256, (float)ref_step), 0);
    /* exact: the ray along z sees value = z, so alpha = 1 - exp(-int -ln(1 - a(z)) dz / ref) */
    double tau = 0;
    const int n = 200000;
    for (int i = 0; i < n; i++) {
        double zz = SPIKE_LO + (SPIKE_HI - SPIKE_LO) * (i + 0.5) / n;
        tau += -log(1 - spike_a(zz)) * (SPIKE_HI - SPIKE_LO) / n;
    }
    double exact = 1 - exp(-tau / ref_step);
    /* a step of 4 voxels (1/16) is wider than the spike (0.04): at most one sample lands in
     * it, so alpha lies in [0, one sample at the peak] whatever the lattice phase */
    const double step = 4.0 / 64;
    double one = 1 - pow(1 - SPIKE_A, step / ref_step), worst = 0, lowest = 1;
    for (int ph = 0; ph < 16; ph++) {
        vr_view view;
        plain_view(&view, 3, 3, v3(1.5f, 1.5f, 2.0f + (float)(step * ph / 16)), v3(1.5f, 1.5f, 0), 1);
        vr_options o;
        opts(&o, 0, 1.0f);
        o.step = step;
        image im;
        render_ok(&v, NULL, NULL, &tf, &view, &o, &im);
        check_sane(&im);
        float c[4];
        pixel(&im, 1, 1, c);
        image_fini(&im);
        double err = fabs(c[3] - exact);
        assert_true(c[3] <= one + 1e-5);
        assert_true(err <= fmax(exact, one - exact) + 1e-5);
        worst = fmax(worst, err);
        lowest = fmin(lowest, c[3]);
    }
    print_message("spike: exact alpha %.4f, one sample %.4f; 4-voxel step: worst error %.4f, "
                  "lowest alpha %.4f\n", exact, one, worst, lowest);
    /* the known failure (no pre-integration): some phases miss the spike entirely */
    assert_true(lowest < 0.1 * exact);
    /* the remedy without pre-integration is a step well inside the spike: 1/4 voxel */
    vr_view view;
    plain_view(&view, 3, 3, v3(1.5f, 1.5f, 2.0f), v3(1.5f, 1.5f, 0), 1);
    vr_options o;
    opts(&o, 0, 1.0f);
    o.step = 0.25 / 64;
    image im;
    render_ok(&v, NULL, NULL, &tf, &view, &o, &im);
    float c[4];
    pixel(&im, 1, 1, c);
    print_message("spike: 1/4-voxel step alpha %.4f\n", c[3]);
    assert_true(fabs(c[3] - exact) <= 0.03);
    image_fini(&im);
    volume_fini(&v);
}

/* ---- rays in face planes, along edges, through corners ----------------------------------- */

/* Samples a ray (origin o, unit direction d, lattice t_k = k * step from the origin, t in
 * [tn, tf)) takes in the half-open box [0, 1)^3, counted in double. */
static int count_in_unit_box(const double o[3], const double dd[3], double step, double tn,
                             double tf)
{
    int n = 0;
    for (long k = 0; k * step < tf; k++) {
        double t = k * step;
        if (t < tn) continue;
        int in = 1;
        for (int a = 0; a < 3; a++) {
            double x = o[a] + t * dd[a];
            if (!(x >= 0 && x < 1)) in = 0;
        }
        n += in;
    }
    return n;
}

static void test_faces_edges_corners(void **state)
{
    (void)state;
    volume v;
    const_volume(&v, 5, 5, 5, 0.25, 1.0f);     /* domain [0, 1]^3, region [0, 1)^3 */
    assert_true(vr_face(&v, 0, 0) == 0 && vr_face(&v, 0, 5) == 1);
    tf1d tf;
    slab_tf(&tf, 0.3f);                          /* constant opacity 0.3 per 0.1 */
    const double step = 1.0 / 64, ref_step = 0.1, one = 1 - pow(0.7, step / ref_step);
    /* eye, centre, ortho; the centre pixel of a 3 x 3 frame looks exactly along eye->centre */
    struct { float e[3], c[3]; int ortho; const char *what; } cases[] = {
        { { 0.5f, 0.5f, 3 }, { 0.5f, 0.5f, 0 }, 1, "interior" },
        { { 0, 0.5f, 3 }, { 0, 0.5f, 0 }, 1, "in the face x = 0 (inside)" },
        { { 1, 0.5f, 3 }, { 1, 0.5f, 0 }, 1, "in the face x = 1 (outside)" },
        { { 0.5f, 0, 3 }, { 0.5f, 0, 0 }, 0, "in the face y = 0, perspective" },
        { { 0.5f, 1, 3 }, { 0.5f, 1, 0 }, 0, "in the face y = 1, perspective" },
        { { 0, 0, 3 }, { 0, 0, 0 }, 1, "along the edge x = y = 0" },
        { { 1, 1, 3 }, { 1, 1, 0 }, 1, "along the edge x = y = 1" },
        { { 0, 1, 3 }, { 0, 1, 0 }, 1, "along the edge x = 0, y = 1" },
        { { 3, 0, 0 }, { 0, 0, 0 }, 1, "along the edge y = z = 0, looking down -x" },
        { { 0.5f, 3, 1 }, { 0.5f, 0, 1 }, 1, "in the face z = 1, looking down -y" },
        { { 0, -0.5f, 3 }, { 0, 0.5f, 0 }, 0, "oblique in the face x = 0" },
        { { 2, 2, 2 }, { 0, 0, 0 }, 0, "the diagonal through corners (1,1,1) and (0,0,0)" },
        { { -1, -1, 1 }, { 0, 0, 0 }, 0, "touching the corner (0,0,0) from outside" },
        { { 2, 2, 1 }, { 1, 1, 0 }, 1, "touching the corner (1,1,0) from outside" },
        { { 2, 2, -1 }, { 1, 1, 0 }, 1, "the diagonal from corner (1,1,0) to (0,0,1)" },
    };
    for (size_t i = 0; i < sizeof cases / sizeof cases[0]; i++) {
        vr_view view;
        vec3 e = v3(cases[i].e[0], cases[i].e[1], cases[i].e[2]);
        vec3 c = v3(cases[i].c[0], cases[i].c[1], cases[i].c[2]);
        plain_view(&view, 3, 3, e, c, cases[i].ortho);
        if (fabsf(c.x - e.x) < 1e-6f && fabsf(c.z - e.z) < 1e-6f) view.cam.up = v3(0, 0, 1);
        /* the ray the model prescribes, in double */
        double o[3] = { e.x, e.y, e.z }, dd[3] = { c.x - e.x, c.y - e.y, c.z - e.z };
        double l = sqrt(dd[0] * dd[0] + dd[1] * dd[1] + dd[2] * dd[2]);
        for (int a = 0; a < 3; a++) dd[a] /= l;
        int n = count_in_unit_box(o, dd, step, view.cam.znear, view.cam.zfar);
        double want = 1 - pow(0.7, n * step / ref_step);
        float got[3][4];
        for (int mode = 0; mode < 3; mode++) {   /* skipping on, off, reference */
            vr_options op;
            opts(&op, 0, 1.0f);
            op.step = step;
            op.skip = mode == 0;
            op.reference = mode == 2;
            image im;
            render_ok(&v, NULL, NULL, &tf, &view, &op, &im);
            check_sane(&im);
            pixel(&im, 1, 1, got[mode]);
            image_fini(&im);
            if (!(fabs(got[mode][3] - want) <= one + 1e-5))
                fail_msg("%s (mode %d): alpha %g, want %g (%d samples) +- one sample %g",
                         cases[i].what, mode, (double)got[mode][3], want, n, one);
        }
        assert_memory_equal(got[0], got[1], sizeof got[0]);
        print_message("%-50s %2d samples, alpha %.4f\n", cases[i].what, n, (double)got[0][3]);
    }
    volume_fini(&v);
}

/* ---- a lone voxel at a brick corner ------------------------------------------------------ */

static void test_lone_voxel(void **state)
{
    (void)state;
    /* 33^3 zeros, spacing 1/32: index 16 is a brick boundary for bricks of 4, 8 and 16 */
    const int at[][3] = { { 16, 16, 16 }, { 8, 24, 16 }, { 0, 0, 0 }, { 32, 32, 32 },
                          { 32, 0, 16 } };
    /* clear up to 0.1 (so bricks of zeros are empty despite the rounding slop), then
     * opacity rising to 0.5 at 1 */
    tf_point p[] = { { 0, 1, 0.5f, 0.2f, 0 }, { 0.1f, 1, 0.5f, 0.2f, 0 },
                     { 1, 1, 0.5f, 0.2f, 0.5f } };
    tf1d tf;
    assert_int_equal(tf_from_points(&tf, p, 3, 256, 1.0f / 32), 0);
    for (size_t c = 0; c < sizeof at / sizeof at[0]; c++) {
        volume v;
        const_volume(&v, 33, 33, 33, 1.0 / 32, 0.0f);
        volume_set(&v, at[c][0], at[c][1], at[c][2], 1.0f);
        float vx = at[c][0] / 32.0f, vy = at[c][1] / 32.0f, vz = at[c][2] / 32.0f;
        /* the ray exactly through the voxel along -z (ortho) sees the tent 1 - |z - vz| * 32
         * over one voxel each side (clipped to the domain) */
        vr_view views[3];
        plain_view(&views[0], 3, 3, v3(vx, vy, 3), v3(vx, vy, 0), 1);
        /* odd frames: the centre pixel's ray heads straight at the voxel */
        view_init(&views[1], 47, 47, v3(1.3f, 0.9f, 2.1f), v3(vx, vy, vz), 0);
        view_init(&views[2], 41, 41, v3(0.45f, 0.6f, 0.55f), v3(vx, vy, vz), 0);  /* inside */
        for (int w = 0; w < 3; w++) {
            long long skipped = 0;
            for (int bs = 4; bs <= 16; bs *= 2) {
                vr_bricks *br;
                assert_int_equal(vr_bricks_create(&v, bs, &br, NULL), 0);
                for (int shade = 0; shade < 2; shade++) {
                    vr_options o;
                    vr_stats st;
                    opts(&o, shade, 0.99f);
                    o.stats = &st;
                    o.step = 1.0 / 128;
                    image on, off;
                    mural_error e = { 0 };
                    assert_int_equal(vr_render(&v, NULL, NULL, &tf, &views[w], &o, br, &on, &e), 0);
                    skipped += st.skipped;
                    o.skip = 0;
                    render_ok(&v, NULL, NULL, &tf, &views[w], &o, &off);
                    assert_int_equal(on.width, off.width);
                    assert_memory_equal(on.rgbaf, off.rgbaf,
                                        sizeof(float) * 4 * on.width * on.height);
                    check_sane(&on);
                    float px[4];
                    /* Is the voxel visible along the centre ray?  The field is the tent
                     * product prod(1 - 32 |p - voxel|); the ray sees it where that exceeds
                     * the clear band (0.1) inside the region [0, 1)^3.  Walk the ray in
                     * double at 1/4096 and require a clear margin either way. */
                    double peak = 0, eo[3] = { views[w].cam.eye.x, views[w].cam.eye.y,
                                               views[w].cam.eye.z };
                    double dv[3] = { vx - eo[0], vy - eo[1], vz - eo[2] };
                    double dl = sqrt(dv[0] * dv[0] + dv[1] * dv[1] + dv[2] * dv[2]);
                    for (double t = 0; t < dl + 0.1; t += 1.0 / 4096) {
                        double f = 1;
                        for (int a = 0; a < 3; a++) {
                            double x = eo[a] + t * dv[a] / dl, vc = at[c][a] / 32.0;
                            if (!(x >= 0 && x < 1)) f = 0;
                            f *= fmax(0, 1 - 32 * fabs(x - vc));
                        }
                        peak = fmax(peak, f);
                    }
                    pixel(&on, views[w].width / 2, views[w].height / 2, px);
                    if (peak > 0.3 && !(px[3] > 0))
                        fail_msg("voxel %d,%d,%d view %d: peak %g on the ray, alpha %g", at[c][0],
                                 at[c][1], at[c][2], w, peak, (double)px[3]);
                    if (peak < 0.1 - 1e-9 && px[3] != 0)
                        fail_msg("voxel %d,%d,%d view %d: nothing on the ray, alpha %g",
                                 at[c][0], at[c][1], at[c][2], w, (double)px[3]);
                    if (w == 0 && at[c][0] < 32 && at[c][1] < 32) {
                        /* analytic: tau = int -ln(1 - a(tent(z))) dz / ref over the part
                         * of the tent inside the region [0, 1) in z */
                        double tau = 0;
                        const int n = 20000;
                        for (int i = 0; i < n; i++) {
                            double s = -1.0 + 2.0 * (i + 0.5) / n, zz = vz + s / 32;
                            if (zz < 0 || zz >= 1) continue;
                            double val = 1 - fabs(s);
                            double a = val > 0.1 ? 0.5 * (val - 0.1) / 0.9 : 0;
                            tau += -log(1 - a) * (2.0 / 32 / n);
                        }
                        double want = 1 - exp(-tau * 32);
                        /* inside, the lattice sum matches the integral closely; a voxel on
                         * the face z = 0 has its peak sample at the face, which stands for
                         * half a step outside the domain: up to one sample of error there */
                        double tol = at[c][2] == 0 ? 1 - pow(0.5, (1.0 / 128) * 32) : 0.01;
                        pixel(&on, 1, 1, px);
                        if (!(fabs(px[3] - want) <= tol))
                            fail_msg("voxel %d,%d,%d: alpha %g, want %g", at[c][0], at[c][1],
                                     at[c][2], (double)px[3], want);
                    }
                    image_fini(&on);
                    image_fini(&off);
                }
                vr_bricks_destroy(br);
            }
            assert_true(skipped > 0);    /* bricks away from the voxel were stepped over */
        }
        volume_fini(&v);
    }
}

/* ---- single-slice volumes ---------------------------------------------------------------- */

static void test_single_slice(void **state)
{
    (void)state;
    tf1d tf;
    slab_tf(&tf, 0.5f);
    const int dims[][3] = { { 16, 16, 1 }, { 16, 1, 16 }, { 1, 16, 16 } };
    const vec3 eyes[] = { v3(0.2f, 0.3f, 3), v3(3, 0.2f, 0.1f), v3(0.1f, 3, 0.2f),
                          v3(1.5f, 1.2f, 1.9f) };
    for (int d = 0; d < 3; d++) {
        volume v;
        const_volume(&v, dims[d][0], dims[d][1], dims[d][2], 1.0 / 15, 1.0f);
        for (int i = 0; i < 4; i++)
            for (int ortho = 0; ortho < 2; ortho++)
                for (int ref = 0; ref < 2; ref++) {
                    vr_view view;
                    view_init(&view, 24, 24, eyes[i], v3(0.5f, 0.5f, 0.5f), ortho);
                    vr_options o;
                    opts(&o, 1, 0.99f);
                    o.reference = ref;
                    image im;
                    render_ok(&v, NULL, NULL, &tf, &view, &o, &im);
                    /* the domain has zero thickness: nothing to see, nothing NaN */
                    for (size_t q = 0; q < (size_t)4 * im.width * im.height; q++)
                        assert_true(im.rgbaf[q] == 0.0f);
                    image_fini(&im);
                }
        volume_fini(&v);
    }
    /* two slices, 1/15 apart: the ray along z takes the samples in [0, 1/15) */
    volume v;
    const_volume(&v, 16, 16, 2, 1.0 / 15, 1.0f);
    vr_view view;
    plain_view(&view, 3, 3, v3(0.5f, 0.5f, 2), v3(0.5f, 0.5f, 0), 1);
    vr_options o;
    opts(&o, 0, 1.0f);
    o.step = 1.0 / 256;
    image im;
    render_ok(&v, NULL, NULL, &tf, &view, &o, &im);
    double oo[3] = { 0.5, 0.5, 2 }, dd[3] = { 0, 0, -1 };
    int n = 0;
    for (long k = 0; k * o.step < 50; k++) {
        double zz = oo[2] + k * o.step * dd[2];
        n += zz >= 0 && zz < 1.0 / 15;
    }
    double want = 1 - pow(0.5, n * o.step / 0.1), one = 1 - pow(0.5, o.step / 0.1);
    float c[4];
    pixel(&im, 1, 1, c);
    assert_true(n == 17 || n == 18);
    assert_true(fabs(c[3] - want) <= one + 1e-5);
    image_fini(&im);
    volume_fini(&v);
}

/* ---- saturating opacity ------------------------------------------------------------------ */

static void test_saturation(void **state)
{
    (void)state;
    const volume *v = get_blobs();
    /* opacity 1 over most of the range, bright colours, lights summing past 1 */
    tf_point p[] = { { 0, 1, 1, 1, 0 }, { 0.1f, 1, 1, 1, 1 }, { 1, 1, 0.9f, 1, 1 } };
    const float refs[] = { 0.5f, 0.001f };      /* steps shorter and much longer than ref */
    for (int r = 0; r < 2; r++) {
        tf1d tf;
        assert_int_equal(tf_from_points(&tf, p, 3, 256, refs[r]), 0);
        vr_view view;
        view_init(&view, 40, 40, v3(1.2f, 0.8f, 2.4f), v3(0, 0, 0), 0);
        view.ambient = 1;
        view.light[0].color = v3(1, 1, 1);
        view.light[1].color = v3(1, 1, 1);
        for (int mode = 0; mode < 4; mode++) {
            vr_options o;
            opts(&o, mode & 1, (mode & 2) ? 0.99f : 1.0f);
            o.reference = mode == 3;
            o.step = mode == 3 ? 0.01 : 0;
            image im;
            render_ok(v, NULL, NULL, &tf, &view, &o, &im);
            check_sane(&im);
            long opaque = 0;
            for (size_t q = 0; q < (size_t)im.width * im.height; q++)
                opaque += im.rgbaf[4 * q + 3] >= 0.99f;
            assert_true(opaque > 100);        /* it does saturate */
            image_fini(&im);
        }
    }
}

int main(int argc, char **argv)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_coarse_step_bound),
        cmocka_unit_test(test_tf_spike_on_ramp),
        cmocka_unit_test(test_faces_edges_corners),
        cmocka_unit_test(test_lone_voxel),
        cmocka_unit_test(test_single_slice),
        cmocka_unit_test(test_saturation),
    };
    if (argc > 1) cmocka_set_test_filter(argv[1]);
    return cmocka_run_group_tests_name("volume_limits", tests, NULL, vol_teardown);
}
