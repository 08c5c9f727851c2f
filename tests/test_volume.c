/* Tests of the volume ray caster (render/volume/volume.h): sub-boxes composited front to back equal
 * the whole volume (the lattice rule), tiles and thread counts change no bit, and the
 * renderer-table entry.  Expected values come from properties that hold independently of
 * the implementation.  Accuracy tests are in tests/test_volume_accuracy.c. */
#include "render/renderer.h"
#include "render/scene/scenes.h"
#include "render/scene/loadvol.h"

#include "tests/volume_fixtures.h"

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
/* The samples [lo, hi) of src (which must hold them) as a volume of their own. */
static void crop(const volume *src, const int lo[3], const int hi[3], volume *out)
{
    assert_int_equal(volume_init(out, src->dim, lo, hi, src->type), 0);
    memcpy(out->spacing, src->spacing, sizeof out->spacing);
    memcpy(out->origin, src->origin, sizeof out->origin);
    for (int k = lo[2]; k < hi[2]; k++)
        for (int j = lo[1]; j < hi[1]; j++)
            for (int i = lo[0]; i < hi[0]; i++) volume_set(out, i, j, k, volume_get(src, i, j, k));
}

/* As composite_error, on an existing whole volume; each box's volume is generated from
 * `name` (as a node would) or, with name NULL, cropped from `whole`. */
static double composite_on(const volume *wv, const char *name, const split *s,
                           const vr_view *view, const vr_options *o, const tf1d *tf)
{
    const volume whole = *wv;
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
        if (name) assert_int_equal(genvol_build(name, glo, ghi, &part, NULL), 0);
        else crop(&whole, glo, ghi, &part);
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
    return worst;
}

static double composite_error(const char *name, const split *s, const vr_view *view,
                              const vr_options *o, const tf1d *tf)
{
    volume whole;
    assert_int_equal(genvol_build(name, NULL, NULL, &whole, NULL), 0);
    double err = composite_on(&whole, name, s, view, o, tf);
    volume_fini(&whole);
    return err;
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

/* Random eyes (inside and outside), targets, projections, shading and uneven kd splits of
 * random depth, from a fixed seed. */
static void test_subbox_random(void **state)
{
    (void)state;
    const volume *v = get_blobs();
    tf1d tf;
    blobs_tf(&tf, 1, 2);
    unsigned long seed = 12345;
    for (int it = 0; it < 10; it++) {
        float r[12];
        for (int i = 0; i < 12; i++) {
            seed = seed * 6364136223846793005UL + 1442695040888963407UL;
            r[i] = (float)((seed >> 33) & 0xffffff) / (float)0x1000000;
        }
        float dist = it % 3 == 0 ? 0.3f + 0.4f * r[0] : 1.8f + 1.5f * r[0];
        vec3 dir = v3_norm(v3(r[1] - 0.5f, r[2] - 0.5f, r[3] - 0.5f));
        vec3 eye = v3_scale(dir, dist);
        vec3 center = v3(0.4f * (r[4] - 0.5f), 0.4f * (r[5] - 0.5f), 0.4f * (r[6] - 0.5f));
        int ortho = r[7] < 0.3f && dist > 1.0f;
        vr_view view;
        view_init(&view, 24, 20, eye, center, ortho);
        view.cam.fovy_deg = dist < 1 ? 90 : 40;
        vr_options o;
        opts(&o, r[8] < 0.5f, 1.0f);
        float fr[6];
        for (int i = 0; i < 6; i++) fr[i] = 0.15f + 0.7f * r[(i + 9) % 12];
        split s = { fr, 3 + (int)(r[11] * 3), eye, v3_sub(center, eye), ortho };
        double err = composite_on(v, NULL, &s, &view, &o, &tf);
        if (err > 1e-5) fail_msg("case %d: error %g", it, err);
    }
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
    renderer_input in = { &s, NULL, &v, NULL, 0, { 0, 0, 0 }, { 0, 0, 0 }, NULL, 0, { 0, 0, 0 }, { 0, 0, 0 } };
    void *st;
    assert_int_equal(r->prepare(&in, &st, &e), 0);
    img_rect full = { 0, 0, 64, 48 }, tile = { 20, 9, 30, 17 };
    image a, b;
    assert_int_equal(renderer_render(r, st, &s.cam, 64, 48, full, &a, &e), 0);
    assert_int_equal(renderer_render(r, st, &s.cam, 64, 48, tile, &b, &e), 0);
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
    assert_int_equal(renderer_render(r, st, &s.cam, 64, 48, outside, &b, &e), MURAL_EINVAL);
    assert_null(b.rgbaf);
    image_fini(&a);
    r->destroy(st);
    volume_fini(&v);
    renderer_input none = { &s, NULL, NULL, NULL, 0, { 0, 0, 0 }, { 0, 0, 0 }, NULL, 0, { 0, 0, 0 }, { 0, 0, 0 } };
    assert_int_equal(r->prepare(&none, &st, &e), MURAL_EUNSUP);
}

/* The entry's sort-last share (renderer_input.has_box): two halves split at x index 64,
 * each from a volume holding the half plus its ghost layer, composite to the whole. */
/* Whole-volume image through the renderer entry and the composite of two sort-last boxes
 * (the front one first); *worst = largest channel difference, *diff_off = largest
 * difference of the whole image against the same scene without termination. */
static void entry_boxes(scene *sp, double *worst, double *diff_off)
{
    static scene s;
    s = *sp;
    const renderer *r = renderer_find("volume");
    mural_error e = { 0 };
    img_rect full = { 0, 0, 48, 40 };
    volume whole;
    assert_int_equal(load_volume(&s, 0, NULL, NULL, &whole, &e), 0);
    renderer_input in = { &s, NULL, &whole, NULL, 0, { 0, 0, 0 }, { 0, 0, 0 }, NULL, 0, { 0, 0, 0 }, { 0, 0, 0 } };
    void *st;
    image ref, off;
    assert_int_equal(r->prepare(&in, &st, &e), 0);
    assert_int_equal(renderer_render(r, st, &s.cam, 48, 40, full, &ref, &e), 0);
    r->destroy(st);
    float ert = s.vol[0].ert;
    s.vol[0].ert = 1.0f;
    assert_int_equal(r->prepare(&in, &st, &e), 0);
    assert_int_equal(r->render(st, &s.cam, 48, 40, full, &off, &e), 0);
    r->destroy(st);
    s.vol[0].ert = ert;
    /* the eye is on the high-x side of the plane, so the high half is in front */
    assert_true(s.cam.eye.x > vr_face(&whole, 0, 64));
    int los[2][3] = { { 64, 0, 0 }, { 0, 0, 0 } }, his[2][3] = { { 128, 128, 128 }, { 64, 128, 128 } };
    static float acc[48 * 40 * 4];
    memset(acc, 0, sizeof acc);
    for (int b = 0; b < 2; b++) {
        int glo[3], ghi[3];
        for (int a = 0; a < 3; a++) {
            glo[a] = los[b][a] > 0 ? los[b][a] - 1 : 0;
            ghi[a] = his[b][a] < 128 ? his[b][a] + 1 : 128;
        }
        volume part;
        assert_int_equal(load_volume(&s, 0, glo, ghi, &part, &e), 0);
        renderer_input bin = { &s, NULL, &part, NULL, 1, { los[b][0], los[b][1], los[b][2] },
                               { his[b][0], his[b][1], his[b][2] }, NULL, 0, { 0, 0, 0 }, { 0, 0, 0 } };
        image im;
        assert_int_equal(r->prepare(&bin, &st, &e), 0);
        assert_int_equal(renderer_render(r, st, &s.cam, 48, 40, full, &im, &e), 0);
        for (int i = 0; i < 48 * 40; i++) {
            float w = 1.0f - acc[4 * i + 3];
            for (int k = 0; k < 4; k++) acc[4 * i + k] += w * im.rgbaf[4 * i + k];
        }
        image_fini(&im);
        r->destroy(st);
        volume_fini(&part);
    }
    double sum = 0;
    *worst = *diff_off = 0;
    for (int i = 0; i < 48 * 40 * 4; i++) {
        *worst = fmax(*worst, fabs(acc[i] - ref.rgbaf[i]));
        *diff_off = fmax(*diff_off, fabs(off.rgbaf[i] - ref.rgbaf[i]));
        sum += ref.rgbaf[i];
    }
    assert_true(sum > 1.0);
    image_fini(&ref);
    image_fini(&off);
    volume_fini(&whole);
}

/* Sort-last through the entry: without termination the boxes composite to the single-node
 * image up to float rounding; with the entry's default threshold E = 1 - 1/1024 both lose
 * at most (1 - E) / E per channel (doc/volume.md), so they agree within that, which is under
 * 1/255; and termination does change the image (it is on). */
static void test_renderer_entry_boxes(void **state)
{
    (void)state;
    static scene s;
    assert_int_equal(scenes_get("volume", &s), 0);
    double worst, doff;
    s.vol[0].ert = 1.0f;
    entry_boxes(&s, &worst, &doff);
    assert_true(worst <= 1e-5);
    assert_true(doff == 0);
    s.vol[0].ert = 0.0f;          /* the entry's default */
    entry_boxes(&s, &worst, &doff);
    double bound = (1.0 - VR_ENTRY_ERT) / VR_ENTRY_ERT;
    assert_true(doff > 0 && doff <= 1.0 - VR_ENTRY_ERT + 1e-6);
    assert_true(worst <= bound + 1e-5);
    assert_true(bound < 1.0 / 255);
}

int main(int argc, char **argv)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_renderer_entry),
        cmocka_unit_test(test_renderer_entry_boxes),
        cmocka_unit_test(test_subbox_perspective_outside),
        cmocka_unit_test(test_subbox_eye_inside),
        cmocka_unit_test(test_subbox_ortho_u8),
        cmocka_unit_test(test_subbox_eye_on_split_plane),
        cmocka_unit_test(test_subbox_samples_on_faces),
        cmocka_unit_test(test_subbox_random),
        cmocka_unit_test(test_tiles_bit_exact),
        cmocka_unit_test(test_thread_count_independent),
    };
    if (argc > 1) cmocka_set_test_filter(argv[1]);
    return cmocka_run_group_tests_name("volume", tests, NULL, vol_teardown);
}
