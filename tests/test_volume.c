/* Tests of the volume ray caster (render/volume.h), the procedural volumes (render/genvol.h)
 * and scene volume loading (render/loadvol.h).
 *
 * Expected values come from properties that hold independently of the implementation:
 * sub-boxes composited front to back must equal the whole volume; tiles and thread counts
 * must not change a bit; a homogeneous slab's opacity is 1 - (1 - a)^(L / ref_step) for
 * any step; early termination at T can miss at most 1 - T of alpha; skipped bricks add
 * nothing. */
#include "render/genvol.h"
#include "render/loadvol.h"
#include "render/renderer.h"
#include "render/scenes.h"
#include "render/volume.h"
#include "core/mem.h"

#include <math.h>
#include <stdio.h>
#include <string.h>

#include "tests/test_main.h"

/* ---- fixtures ---------------------------------------------------------------------------- */

static volume blobs;          /* whole builtin:blobs, built once */

static const volume *get_blobs(void)
{
    if (!blobs.data) assert_int_equal(genvol_build("blobs", NULL, NULL, &blobs, NULL), 0);
    return &blobs;
}

/* A transfer function for the blobs: transparent below 0.2 (so bricks are empty there),
 * then rising opacity with changing colour. */
static void blobs_tf(tf1d *tf, float scale, float opacity)
{
    tf_point p[] = {
        { 0.00f, 0, 0, 0, 0 },
        { 0.20f, 0.1f, 0.2f, 0.9f, 0 },
        { 0.35f, 0.2f, 0.5f, 1.0f, 0.05f * opacity },
        { 0.60f, 1.0f, 0.6f, 0.1f, 0.15f * opacity },
        { 1.00f, 1.0f, 1.0f, 1.0f, 0.6f * opacity },
    };
    for (int i = 0; i < 5; i++) {
        p[i].value *= scale;
        if (p[i].a > 1) p[i].a = 1;
    }
    assert_int_equal(tf_from_points(tf, p, 5, 256, 0.02f), 0);
}

static void view_init(vr_view *v, int w, int h, vec3 eye, vec3 center, int ortho)
{
    memset(v, 0, sizeof *v);
    camera_default(&v->cam);
    v->cam.eye = eye;
    v->cam.center = center;
    v->cam.ortho = ortho;
    v->cam.ortho_height = 2.4f;
    v->cam.znear = 0.05f;
    v->width = w;
    v->height = h;
    v->ambient = 0.25f;
    v->nlights = 2;
    v->light[0].dir = v3_norm(v3(-0.5f, 0.7f, 0.5f));
    v->light[0].color = v3(0.7f, 0.7f, 0.7f);
    v->light[1].dir = v3_norm(v3(0.6f, -0.2f, 0.3f));
    v->light[1].color = v3(0.2f, 0.3f, 0.2f);
}

static void opts(vr_options *o, int shade, float ert)
{
    vr_options_default(o);
    o->shade = shade;
    o->ert = ert;
}

static void render_ok(const volume *v, const int *lo, const int *hi, const tf1d *tf,
                      const vr_view *view, const vr_options *o, image *out)
{
    mural_error e = { 0 };
    int rc = vr_render(v, lo, hi, tf, view, o, NULL, out, &e);
    if (rc) fprintf(stderr, "vr_render: %d %s\n", rc, e.msg);
    assert_int_equal(rc, 0);
}

/* Pixel (x, y) of the frame from a sub-image (clear outside it). */
static void pixel(const image *im, int x, int y, float out[4])
{
    int ix = x - im->x, iy = y - im->y;
    if (im->width <= 0 || ix < 0 || iy < 0 || ix >= im->width || iy >= im->height) {
        out[0] = out[1] = out[2] = out[3] = 0;
        return;
    }
    memcpy(out, im->rgbaf + 4 * ((size_t)iy * im->width + ix), 4 * sizeof(float));
}

/* ---- sub-box decomposition (a kd split in visibility order) ------------------------------ */

typedef struct split {
    const float *frac;   /* split fraction per depth */
    int          depth;
    vec3         eye;    /* perspective eye, or for ortho ... */
    vec3         dir;    /* ... the view direction */
    int          ortho;
} split;

typedef struct boxes { int n; int lo[64][3], hi[64][3]; } boxes;

/* Leaves of the kd split of [lo,hi) in front-to-back order: at each level the child on the
 * eye's side of the plane comes first. */
static void kd(const volume *v, const split *s, int d, const int lo[3], const int hi[3],
               boxes *out)
{
    int a = d % 3;
    if (d == s->depth || hi[a] - lo[a] < 2) {
        assert_true(out->n < 64);
        memcpy(out->lo[out->n], lo, 3 * sizeof(int));
        memcpy(out->hi[out->n], hi, 3 * sizeof(int));
        out->n++;
        return;
    }
    int m = lo[a] + (int)((hi[a] - lo[a]) * s->frac[d]);
    if (m <= lo[a]) m = lo[a] + 1;
    if (m >= hi[a]) m = hi[a] - 1;
    int lo2[3], hi1[3];
    memcpy(lo2, lo, sizeof lo2);
    memcpy(hi1, hi, sizeof hi1);
    hi1[a] = m;
    lo2[a] = m;
    double plane = vr_face(v, a, m);
    int low_first = s->ortho ? v3_get(s->dir, a) > 0 : v3_get(s->eye, a) < plane;
    if (low_first) {
        kd(v, s, d + 1, lo, hi1, out);
        kd(v, s, d + 1, lo2, hi, out);
    } else {
        kd(v, s, d + 1, lo2, hi, out);
        kd(v, s, d + 1, lo, hi1, out);
    }
}

/* Renders each box from a volume holding only the box plus its ghost layer, composites them
 * front to back and returns the largest channel difference from the whole-volume image. */
static double composite_error(const char *name, const split *s, const vr_view *view,
                              const vr_options *o, const tf1d *tf)
{
    volume whole;
    assert_int_equal(genvol_build(name, NULL, NULL, &whole, NULL), 0);
    image ref;
    render_ok(&whole, NULL, NULL, tf, view, o, &ref);
    boxes b = { 0 };
    int zero[3] = { 0, 0, 0 };
    kd(&whole, s, 0, zero, whole.dim, &b);
    size_t np = (size_t)view->width * view->height;
    float *acc = mem_calloc(np * 4, sizeof(float));
    assert_non_null(acc);
    for (int i = 0; i < b.n; i++) {
        int glo[3], ghi[3];
        for (int a = 0; a < 3; a++) {
            glo[a] = b.lo[i][a] > 0 ? b.lo[i][a] - 1 : 0;
            ghi[a] = b.hi[i][a] < whole.dim[a] ? b.hi[i][a] + 1 : whole.dim[a];
        }
        volume part;
        assert_int_equal(genvol_build(name, glo, ghi, &part, NULL), 0);
        image im;
        render_ok(&part, b.lo[i], b.hi[i], tf, view, o, &im);
        for (int y = 0; y < im.height; y++)
            for (int x = 0; x < im.width; x++) {
                float *d = acc + 4 * ((size_t)(y + im.y) * view->width + (x + im.x));
                const float *c = im.rgbaf + 4 * ((size_t)y * im.width + x);
                float w = 1.0f - d[3];
                for (int k = 0; k < 4; k++) d[k] += w * c[k];
            }
        image_fini(&im);
        volume_fini(&part);
    }
    double worst = 0, sum = 0;
    for (int y = 0; y < view->height; y++)
        for (int x = 0; x < view->width; x++) {
            float r[4];
            pixel(&ref, x, y, r);
            for (int k = 0; k < 4; k++) {
                double dd = fabs(r[k] - acc[4 * ((size_t)y * view->width + x) + k]);
                if (dd > worst) worst = dd;
                sum += r[k];
            }
        }
    assert_true(sum > 10.0);       /* the image is not empty */
    mem_free(acc);
    image_fini(&ref);
    volume_fini(&whole);
    return worst;
}

static const float half[] = { 0.5f, 0.5f, 0.5f, 0.5f, 0.5f, 0.5f };
static const float uneven[] = { 0.3f, 0.7f, 0.55f, 0.2f, 0.8f, 0.4f };

static void test_subbox_perspective_outside(void **state)
{
    (void)state;
    tf1d tf;
    blobs_tf(&tf, 1, 1);
    vr_view view;
    view_init(&view, 64, 64, v3(1.6f, 1.1f, 2.6f), v3(0, 0, 0), 0);
    vr_options o;
    opts(&o, 0, 1.0f);
    split s2 = { half, 3, view.cam.eye, v3(0, 0, 0), 0 };
    double err = composite_error("blobs", &s2, &view, &o, &tf);
    assert_true(err <= 1e-5);
    split su = { uneven, 5, view.cam.eye, v3(0, 0, 0), 0 };
    o.shade = 1;
    err = composite_error("blobs", &su, &view, &o, &tf);
    assert_true(err <= 1e-5);
}

static void test_subbox_eye_inside(void **state)
{
    (void)state;
    tf1d tf;
    blobs_tf(&tf, 1, 1);
    vr_view view;
    /* the eye sits inside the volume, looking across it */
    view_init(&view, 64, 48, v3(0.13f, -0.07f, 0.31f), v3(-0.6f, -0.2f, -0.9f), 0);
    view.cam.fovy_deg = 70;
    vr_options o;
    opts(&o, 1, 1.0f);
    split su = { uneven, 6, view.cam.eye, v3(0, 0, 0), 0 };
    assert_true(composite_error("blobs", &su, &view, &o, &tf) <= 1e-5);
    split s2 = { half, 3, view.cam.eye, v3(0, 0, 0), 0 };
    assert_true(composite_error("blobs", &s2, &view, &o, &tf) <= 1e-5);
}

static void test_subbox_ortho_u8(void **state)
{
    (void)state;
    tf1d tf;
    blobs_tf(&tf, 255, 1);
    vr_view view;
    view_init(&view, 56, 64, v3(2.0f, -1.2f, 2.2f), v3(0, 0, 0), 1);
    vr_options o;
    opts(&o, 1, 1.0f);
    vec3 dir = v3_sub(view.cam.center, view.cam.eye);
    split su = { uneven, 4, view.cam.eye, dir, 1 };
    assert_true(composite_error("blobs8", &su, &view, &o, &tf) <= 1e-5);
}

/* Axis-aligned orthographic rays whose lattice samples land exactly on the box faces: the
 * half-open rule must give each of them to exactly one box. */
static void test_subbox_samples_on_faces(void **state)
{
    (void)state;
    tf1d tf;
    tf_point p[] = { { 0, 0.8f, 0.4f, 0.2f, 0.05f }, { 2, 0.8f, 0.4f, 0.2f, 0.05f } };
    assert_int_equal(tf_from_points(&tf, p, 2, 16, 0.1f), 0);
    vr_view view;
    view_init(&view, 16, 16, v3(0, 0, 4), v3(0, 0, 0), 1);
    vr_options o;
    opts(&o, 0, 1.0f);
    o.step = 1.0 / 64;
    /* the z split at index 4 is the plane z = -0.0625, sampled at t = 4.0625 = 260/64 */
    volume v;
    assert_int_equal(genvol_build("slab", NULL, NULL, &v, NULL), 0);
    assert_true(vr_face(&v, 2, 4) == -0.0625);
    volume_fini(&v);
    static const float f[] = { 0.5f, 0.5f, 0.5f, 0.3f, 0.6f, 0.7f };
    vec3 dir = v3(0, 0, -1);
    split s = { f, 6, view.cam.eye, dir, 1 };
    assert_true(composite_error("slab", &s, &view, &o, &tf) <= 1e-5);
}

static void test_subbox_eye_on_split_plane(void **state)
{
    (void)state;
    const volume *v = get_blobs();
    tf1d tf;
    blobs_tf(&tf, 1, 1);
    /* the first kd plane (z at index 64) goes through the eye */
    float z = (float)vr_face(v, 2, 64);
    assert_true(z == (float)vr_face(v, 2, 64));
    static const float f[] = { 0.5f, 0.5f, 0.5f };   /* depth 0 splits x; reorder below */
    vr_view view;
    view_init(&view, 48, 48, v3(0.05f, 0.02f, z), v3(-1.0f, 0.3f, z), 0);
    view.cam.fovy_deg = 80;
    vr_options o;
    opts(&o, 0, 1.0f);
    /* depth 2 of the split is z, at index 64 with fraction 0.5 */
    split s = { f, 3, view.cam.eye, v3(0, 0, 0), 0 };
    assert_true(composite_error("blobs", &s, &view, &o, &tf) <= 1e-5);
}

/* ---- tiles and threads ------------------------------------------------------------------- */

static void test_tiles_bit_exact(void **state)
{
    (void)state;
    const volume *v = get_blobs();
    tf1d tf;
    blobs_tf(&tf, 1, 1);
    vr_view view;
    view_init(&view, 80, 60, v3(1.2f, 0.8f, 2.4f), v3(0, 0, 0), 0);
    vr_options o;
    opts(&o, 1, 0.95f);
    image full;
    render_ok(v, NULL, NULL, &tf, &view, &o, &full);
    static const img_rect tiles[] = {
        { 0, 0, 80, 60 }, { 0, 0, 17, 13 }, { 31, 22, 1, 1 }, { 40, 30, 40, 30 }, { 5, 41, 70, 3 },
    };
    for (size_t t = 0; t < sizeof tiles / sizeof tiles[0]; t++) {
        vr_view tv = view;
        tv.tile = tiles[t];
        image im;
        render_ok(v, NULL, NULL, &tf, &tv, &o, &im);
        img_rect want = rect_intersect(tiles[t], image_rect(&full));
        assert_int_equal(im.x, want.x);
        assert_int_equal(im.y, want.y);
        assert_int_equal(im.width, want.w);
        assert_int_equal(im.height, want.h);
        for (int y = 0; y < im.height; y++)
            for (int x = 0; x < im.width; x++) {
                float a[4], b[4];
                pixel(&full, x + im.x, y + im.y, a);
                pixel(&im, x + im.x, y + im.y, b);
                assert_memory_equal(a, b, sizeof a);
            }
        image_fini(&im);
    }
    /* the same for a sub-box render and a reference render */
    int lo[3] = { 20, 40, 10 }, hi[3] = { 90, 128, 70 };
    o.reference = 1;
    o.step = 0.03;
    image boxfull, boxtile;
    render_ok(v, lo, hi, &tf, &view, &o, &boxfull);
    vr_view tv = view;
    tv.tile = (img_rect){ 33, 10, 19, 23 };
    render_ok(v, lo, hi, &tf, &tv, &o, &boxtile);
    assert_true(boxtile.width > 0);
    for (int y = 0; y < boxtile.height; y++)
        for (int x = 0; x < boxtile.width; x++) {
            float a[4], b[4];
            pixel(&boxfull, x + boxtile.x, y + boxtile.y, a);
            pixel(&boxtile, x + boxtile.x, y + boxtile.y, b);
            assert_memory_equal(a, b, sizeof a);
        }
    image_fini(&boxfull);
    image_fini(&boxtile);
    image_fini(&full);
}

static void test_thread_count_independent(void **state)
{
    (void)state;
    const volume *v = get_blobs();
    tf1d tf;
    blobs_tf(&tf, 1, 1);
    vr_view view;
    view_init(&view, 70, 50, v3(-1.0f, 1.5f, 2.2f), v3(0, 0, 0), 0);
    vr_options o;
    opts(&o, 1, 0.98f);
    image one;
    render_ok(v, NULL, NULL, &tf, &view, &o, &one);
    pool *p;
    assert_int_equal(pool_create(3, &p), 0);
    int threads[] = { 2, 4 }, tilesz[] = { 7, 64 };
    for (int i = 0; i < 2; i++) {
        vr_options ot = o;
        ot.threads = threads[i];
        ot.tile = tilesz[i];
        image im;
        render_ok(v, NULL, NULL, &tf, &view, &ot, &im);
        assert_int_equal(im.width, one.width);
        assert_int_equal(im.height, one.height);
        assert_memory_equal(im.rgbaf, one.rgbaf, sizeof(float) * 4 * one.width * one.height);
        image_fini(&im);
        ot.pool = p;
        render_ok(v, NULL, NULL, &tf, &view, &ot, &im);
        assert_memory_equal(im.rgbaf, one.rgbaf, sizeof(float) * 4 * one.width * one.height);
        image_fini(&im);
    }
    pool_destroy(p);
    image_fini(&one);
}

/* ---- opacity correction on a homogeneous slab -------------------------------------------- */

/* The slab's samples are 1.0 over z in [-0.5, 0.5]; the transfer function is constant, so a
 * ray crossing a thickness L ends with alpha 1 - (1 - a)^(L / ref_step). */
static void slab_tf(tf1d *tf, float a)
{
    tf_point p[] = { { 0, 0.8f, 0.4f, 0.2f, a }, { 2, 0.8f, 0.4f, 0.2f, a } };
    assert_int_equal(tf_from_points(tf, p, 2, 16, 0.1f), 0);
}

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
    o.step = NAN;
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
    /* allocation failure is reported, nothing leaks */
    for (long k = 0; k < 6; k++) {
        mem_fail_after(k);
        int rc = vr_render(&v, NULL, NULL, &tf, &view, NULL, NULL, &im, &e);
        mem_fail_after(-1);
        assert_true(rc == MURAL_ENOMEM || rc == 0);
        image_fini(&im);
    }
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

/* ---- procedural volumes and loading ------------------------------------------------------- */

static void test_genvol(void **state)
{
    (void)state;
    genvol_info gi;
    mural_error e = { 0 };
    assert_int_equal(genvol_query("blobs", &gi, &e), 0);
    assert_int_equal(gi.dim[0], 128);
    assert_true(fabs(gi.origin[0] + 1.0) < 1e-12);
    assert_true(fabs(gi.origin[0] + (gi.dim[0] - 1) * gi.spacing[0] - 1.0) < 1e-12);
    assert_int_equal(genvol_query("nosuch", &gi, &e), MURAL_ENOENT);
    assert_non_null(strstr(e.msg, "nosuch"));
    const volume *v = get_blobs();
    /* a sub-box holds exactly the whole grid's samples */
    int lo[3] = { 13, 60, 101 }, hi[3] = { 40, 61, 128 };
    volume part;
    assert_int_equal(genvol_build("blobs", lo, hi, &part, NULL), 0);
    float vmax = 0;
    for (int k = lo[2]; k < hi[2]; k++)
        for (int j = lo[1]; j < hi[1]; j++)
            for (int i = lo[0]; i < hi[0]; i++)
                assert_true(volume_get(&part, i, j, k) == volume_get(v, i, j, k));
    for (int i = 0; i < 128 * 128 * 128; i++) {
        float x = ((const float *)v->data)[i];
        assert_true(x >= 0 && x <= 1);
        if (x > vmax) vmax = x;
    }
    assert_true(vmax > 0.8f);
    volume_fini(&part);
    /* the blob at (-0.30, 0.30, -0.45), sigma 0.12 peaks near its centre */
    int ci = (int)lround((-0.30 + 1) / gi.spacing[0]), cj = (int)lround((0.30 + 1) / gi.spacing[1]);
    int ck = (int)lround((-0.45 + 1) / gi.spacing[2]);
    assert_true(volume_get(v, ci, cj, ck) > volume_get(v, ci + 8, cj, ck));
    assert_true(volume_get(v, ci, cj, ck) > 0.9f);
    int bad[3] = { 0, 0, 0 };
    assert_int_equal(genvol_build("blobs", bad, bad, &part, &e), MURAL_EINVAL);
    assert_int_equal(genvol_build("blobs", lo, NULL, &part, &e), MURAL_EINVAL);
    for (int i = 0; genvol_name(i); i++) assert_int_equal(genvol_query(genvol_name(i), &gi, NULL), 0);
}

static void test_loadvol(void **state)
{
    (void)state;
    static scene s;
    memset(&s, 0, sizeof s);
    s.nvolumes = 2;
    strcpy(s.vol[0].path, "builtin:slab");
    strcpy(s.vol[1].path, "volume.raw");
    volume v;
    mural_error e = { 0 };
    assert_int_equal(load_volume_info(&s, 0, &v, &e), 0);
    assert_int_equal(v.dim[2], 9);
    assert_null(v.data);
    int lo[3] = { 1, 2, 3 }, hi[3] = { 4, 5, 6 };
    assert_int_equal(load_volume(&s, 0, lo, hi, &v, &e), 0);
    assert_int_equal(v.hi[2], 6);
    assert_true(volume_get(&v, 3, 4, 5) == 1.0f);
    volume_fini(&v);
    assert_int_equal(load_volume(&s, 1, NULL, NULL, &v, &e), MURAL_EUNSUP);
    assert_int_equal(load_volume(&s, 2, NULL, NULL, &v, &e), MURAL_EINVAL);
    assert_int_equal(load_volume(&s, -1, NULL, NULL, &v, &e), MURAL_EINVAL);
    strcpy(s.vol[0].path, "builtin:none");
    assert_int_equal(load_volume(&s, 0, NULL, NULL, &v, &e), MURAL_ENOENT);
}

static void test_loadvol_nrrd(void **state)
{
    (void)state;
    static scene s;
    mural_error e = { 0 };
    int rc = scene_load("scenes/liver.scene", &s, &e);
    if (rc) fprintf(stderr, "%s\n", e.msg);
    assert_int_equal(rc, 0);
    volume info;
    assert_int_equal(load_volume_info(&s, 0, &info, &e), 0);
    assert_int_equal(info.dim[0], 438);
    assert_int_equal(info.dim[1], 353);
    assert_int_equal(info.dim[2], 165);
    assert_int_equal(info.type, VOL_U8);
    assert_true(fabs(info.spacing[2] - 1.33333) < 1e-9);
    assert_null(info.data);
    /* a box (what a sort-last node loads) holds the same samples as the whole grid */
    int lo[3] = { 150, 100, 50 }, hi[3] = { 170, 112, 58 };
    volume part, whole;
    assert_int_equal(load_volume(&s, 0, lo, hi, &part, &e), 0);
    assert_int_equal(load_volume(&s, 0, NULL, NULL, &whole, &e), 0);
    long labels[256] = { 0 };
    for (int k = lo[2]; k < hi[2]; k++)
        for (int j = lo[1]; j < hi[1]; j++)
            for (int i = lo[0]; i < hi[0]; i++) {
                float x = volume_get(&part, i, j, k);
                assert_true(x == volume_get(&whole, i, j, k));
                labels[(int)x]++;
            }
    for (int i = 0; i < 256; i++)   /* only the documented labels occur */
        if (labels[i]) assert_true(i == 0 || i == 84 || i == 85 || i == 127 || i == 255);
    volume_fini(&part);
    volume_fini(&whole);
    snprintf(s.vol[0].path, sizeof s.vol[0].path, "%s", "no-such-file.nhdr");
    assert_int_equal(load_volume(&s, 0, NULL, NULL, &part, &e), MURAL_EIO);
    assert_int_equal(load_volume_info(&s, 0, &part, &e), MURAL_EIO);
}

/* The renderer-table entry: the built-in "volume" scene through renderer_find("volume"). */
static void test_renderer_entry(void **state)
{
    (void)state;
    static scene s;
    assert_int_equal(scenes_get("volume", &s), 0);
    const renderer *r = renderer_find("volume");
    assert_non_null(r);
    assert_true(r->available && r->planes == IMG_RGBAF);
    volume v;
    mural_error e = { 0 };
    assert_int_equal(load_volume(&s, 0, NULL, NULL, &v, &e), 0);
    renderer_input in = { &s, NULL, &v, NULL, 0, { 0, 0, 0 }, { 0, 0, 0 } };
    void *st;
    assert_int_equal(r->prepare(&in, &st, &e), 0);
    img_rect full = { 0, 0, 64, 48 }, tile = { 20, 9, 30, 17 };
    image a, b;
    assert_int_equal(r->render(st, &s.cam, 64, 48, full, &a, &e), 0);
    assert_int_equal(r->render(st, &s.cam, 64, 48, tile, &b, &e), 0);
    assert_int_equal(a.width, 64);
    assert_int_equal(b.x, 20);
    assert_int_equal(b.width, 30);
    double sum = 0;
    for (int y = 0; y < b.height; y++)
        for (int x = 0; x < b.width; x++) {
            const float *p = a.rgbaf + 4 * ((size_t)(y + 9) * 64 + x + 20);
            assert_memory_equal(p, b.rgbaf + 4 * ((size_t)y * b.width + x), 4 * sizeof(float));
            sum += p[3];
        }
    assert_true(sum > 1.0);
    image_fini(&b);
    img_rect outside = { 60, 40, 8, 8 };
    assert_int_equal(r->render(st, &s.cam, 64, 48, outside, &b, &e), MURAL_EINVAL);
    assert_null(b.rgbaf);
    image_fini(&a);
    r->destroy(st);
    volume_fini(&v);
    renderer_input none = { &s, NULL, NULL, NULL, 0, { 0, 0, 0 }, { 0, 0, 0 } };
    assert_int_equal(r->prepare(&none, &st, &e), MURAL_EUNSUP);
}

static int teardown(void **state)
{
    (void)state;
    volume_fini(&blobs);
    return 0;
}

int main(int argc, char **argv)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_genvol),
        cmocka_unit_test(test_loadvol),
        cmocka_unit_test(test_loadvol_nrrd),
        cmocka_unit_test(test_renderer_entry),
        cmocka_unit_test(test_subbox_perspective_outside),
        cmocka_unit_test(test_subbox_eye_inside),
        cmocka_unit_test(test_subbox_ortho_u8),
        cmocka_unit_test(test_subbox_eye_on_split_plane),
        cmocka_unit_test(test_subbox_samples_on_faces),
        cmocka_unit_test(test_tiles_bit_exact),
        cmocka_unit_test(test_thread_count_independent),
        cmocka_unit_test(test_opacity_correction_slab),
        cmocka_unit_test(test_early_termination_bound),
        cmocka_unit_test(test_skipping_exact),
        cmocka_unit_test(test_types_agree),
        cmocka_unit_test(test_reference_close_to_fast),
        cmocka_unit_test(test_degenerate),
        cmocka_unit_test(test_box_rect_covers),
    };
    if (argc > 1) cmocka_set_test_filter(argv[1]);
    return cmocka_run_group_tests_name("volume", tests, NULL, teardown);
}
