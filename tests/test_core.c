/* Unit tests for the small core modules: err, mem, vmath, camera, image, pool, tf, clock. */
#include "core/camera.h"
#include "core/clock.h"
#include "core/err.h"
#include "core/image.h"
#include "core/mem.h"
#include "core/pool.h"
#include "core/tf.h"
#include "core/vmath.h"
#include "core/volume.h"
#include "core/mesh.h"

#include <math.h>
#include <string.h>

#include "tests/test_main.h"

static void test_err(void **state)
{
    (void)state;
    mural_error e = { 0 };
    assert_string_equal(err_str(MURAL_EFORMAT), "malformed input");
    assert_string_equal(err_str(-999), "unknown error");
    assert_string_equal(err_str(5), "unknown error");
    assert_int_equal(err_set(&e, MURAL_ETRUNC, "x.ply:%d: expected %s", 7, "face"), MURAL_ETRUNC);
    assert_string_equal(e.msg, "x.ply:7: expected face");
    err_prefix(&e, "load");
    assert_string_equal(e.msg, "load: x.ply:7: expected face");
    assert_int_equal(err_set(NULL, MURAL_EIO, "ignored"), MURAL_EIO);
    err_clear(&e);
    assert_string_equal(err_text(&e, MURAL_ENOMEM), "out of memory");
}

static void test_mem_countdown(void **state)
{
    (void)state;
    mem_fail_after(2);
    void *a = mem_alloc(8), *b = mem_alloc(8), *c = mem_alloc(8);
    mem_fail_after(-1);
    assert_non_null(a);
    assert_non_null(b);
    assert_null(c);
    mem_free(a);
    mem_free(b);
    size_t out;
    assert_int_equal(mem_mul_ok((size_t)-1, 2, &out), 0);
    assert_null(mem_calloc((size_t)-1 / 2, 4));
    assert_int_equal(mem_mul_ok(3, 5, &out), 1);
    assert_int_equal(out, 15);
}

static void test_vmath(void **state)
{
    (void)state;
    mat4 r = mat4_rotate(90, v3(0, 0, 1));
    vec3 p = mat4_mul_point(r, v3(1, 0, 0));
    assert_true(fabsf(p.x) < 1e-6f && fabsf(p.y - 1) < 1e-6f);
    mat4 m = mat4_mul(mat4_translate(v3(1, 2, 3)), mat4_scale(v3(2, 2, 2))), inv;
    assert_int_equal(mat4_invert(m, &inv), 0);
    mat4 id = mat4_mul(m, inv);
    for (int i = 0; i < 16; i++) assert_true(fabsf(id.m[i] - (i % 5 == 0)) < 1e-6f);
    mat4 z = { { 0 } };
    assert_int_equal(mat4_invert(z, &inv), MURAL_EINVAL);
    /* the look-at maps the eye to the origin and the center onto -z */
    mat4 v = mat4_look_at(v3(0, 0, 5), v3(0, 0, 0), v3(0, 1, 0));
    vec3 c = mat4_mul_point(v, v3(0, 0, 0));
    assert_true(fabsf(c.z + 5) < 1e-6f);
    /* perspective: near plane -> ndc z -1, far plane -> +1 */
    mat4 pr = mat4_perspective(60, 1, 1, 10);
    assert_true(fabsf(mat4_mul_point(pr, v3(0, 0, -1)).z + 1) < 1e-5f);
    assert_true(fabsf(mat4_mul_point(pr, v3(0, 0, -10)).z - 1) < 1e-5f);
    /* viewport: ndc (-1, 1) is the top-left corner; a sub-viewport shifts by the tile origin */
    viewport vp = { 100, 50, 0, 0 }, tile = { 100, 50, 30, 20 };
    vec3 w = viewport_apply(&vp, v3(-1, 1, -1));
    assert_true(w.x == 0 && w.y == 0 && w.z == 0);
    vec3 a = viewport_apply(&vp, v3(0.25f, -0.5f, 0)), b = viewport_apply(&tile, v3(0.25f, -0.5f, 0));
    assert_true(a.x - 30 == b.x && a.y - 20 == b.y);
    box3 bx = box3_add(box3_add(box3_empty(), v3(1, 1, 1)), v3(-1, 2, 0));
    assert_false(box3_is_empty(bx));
    assert_true(box3_is_empty(box3_empty()));
    assert_true(bx.lo.x == -1 && bx.hi.y == 2);
}

static void test_camera(void **state)
{
    (void)state;
    camera c;
    camera_default(&c);
    assert_int_equal(camera_check(&c), 0);
    camera_path path = { 1, 0, 180, 3 };
    camera mid = camera_at(&c, &path, 1), end = camera_at(&c, &path, 99);
    assert_true(fabsf(mid.eye.x - 3) < 1e-5f && fabsf(mid.eye.z) < 1e-5f);
    assert_true(fabsf(end.eye.z + 3) < 1e-5f);
    c.znear = 0;
    assert_int_equal(camera_check(&c), MURAL_EINVAL);
    camera_default(&c);
    c.center = c.eye;
    assert_int_equal(camera_check(&c), MURAL_EINVAL);
}

static void test_image(void **state)
{
    (void)state;
    image a, b, c;
    assert_int_equal(image_init(&a, 0, 5, IMG_RGBA8), MURAL_ERANGE);
    assert_int_equal(image_init(&a, 40000, 5, IMG_RGBA8), MURAL_ERANGE);
    assert_int_equal(image_init(&a, 30000, 30000, IMG_RGBA8), MURAL_ERANGE);
    assert_int_equal(image_init(&a, 4, 4, 0), MURAL_EINVAL);
    assert_int_equal(image_init(&a, 8, 6, IMG_RGBA8 | IMG_DEPTH), 0);
    assert_true(a.depth[47] == 1.0f && a.rgba8[0] == 0);
    img_rect none = image_active_rect(&a);
    assert_true(rect_empty(none));
    a.rgba8[4 * (2 * 8 + 3)] = 200;          /* pixel (3,2) */
    a.depth[4 * 8 + 5] = 0.5f;               /* pixel (5,4) */
    img_rect act = image_active_rect(&a);
    assert_int_equal(act.x, 3); assert_int_equal(act.y, 2);
    assert_int_equal(act.w, 3); assert_int_equal(act.h, 3);
    assert_int_equal(image_crop(&a, act, &b), 0);
    assert_int_equal(b.x, 3); assert_int_equal(b.width, 3);
    assert_int_equal(b.rgba8[0], 200);
    assert_true(b.depth[2 * 3 + 2] == 0.5f);
    img_rect far = { 100, 100, 5, 5 };
    assert_int_equal(image_crop(&a, far, &c), MURAL_ERANGE);
    image_clear(&a);
    assert_int_equal(image_blit(&a, &b), 9);
    assert_int_equal(a.rgba8[4 * (2 * 8 + 3)], 200);
    image_fini(&b);
    /* mem failure leaves a zeroed image */
    mem_fail_after(1);
    assert_int_equal(image_init(&b, 4, 4, IMG_RGBA8 | IMG_DEPTH), MURAL_ENOMEM);
    mem_fail_after(-1);
    assert_null(b.rgba8);
    image_fini(&a);
    /* premultiplied float to RGBA8 over a background */
    image f, o;
    assert_int_equal(image_init(&f, 2, 1, IMG_RGBAF), 0);
    assert_int_equal(image_init(&o, 2, 1, IMG_RGBA8), 0);
    f.rgbaf[0] = 0.5f; f.rgbaf[3] = 0.5f;    /* half-transparent red */
    float bg[4] = { 0, 0, 1, 1 };
    assert_int_equal(image_rgbaf_to_rgba8(&f, bg, &o), 0);
    assert_int_equal(o.rgba8[0], 128); assert_int_equal(o.rgba8[2], 128);
    assert_int_equal(o.rgba8[3], 255);
    assert_int_equal(o.rgba8[4 + 2], 255);   /* empty pixel shows the background */
    image_fini(&f);
    image_fini(&o);
}

typedef struct sq_job { long *out; } sq_job;
static void sq(void *arg, int i, int worker)
{
    (void)worker;
    sq_job *j = arg;
    long s = 0;
    for (int k = 0; k <= i * 100; k++) s += k % 7;
    j->out[i] = s;
}

static void test_pool(void **state)
{
    (void)state;
    long ref[200], got[200];
    sq_job j = { ref };
    pool_for(NULL, 200, sq, &j);
    for (int t = 1; t <= 4; t++) {
        pool *p;
        assert_int_equal(pool_create(t, &p), 0);
        assert_int_equal(pool_size(p), t);
        for (int rep = 0; rep < 3; rep++) {
            memset(got, 0, sizeof got);
            j.out = got;
            pool_for(p, 200, sq, &j);
            assert_memory_equal(got, ref, sizeof ref);
        }
        pool_destroy(p);
    }
    pool *p;
    assert_int_equal(pool_create(-3, &p), MURAL_EINVAL);
}

static void test_tf(void **state)
{
    (void)state;
    tf_point pts[3] = { { 0, 0, 0, 0, 0 }, { 100, 1, 0, 0, 0.5f }, { 200, 1, 1, 1, 1 } };
    tf1d t;
    assert_int_equal(tf_from_points(&t, pts, 3, 201, 1.0f), 0);
    float out[4];
    tf_lookup(&t, 50, out);
    assert_true(fabsf(out[0] - 0.5f) < 1e-5f && fabsf(out[3] - 0.25f) < 1e-5f);
    tf_lookup(&t, -10, out);
    assert_true(out[3] == 0.0f);
    tf_lookup(&t, 1e9f, out);
    assert_true(out[3] == 1.0f);
    assert_true(tf_max_opacity(&t, 0, 0) == 0.0f);
    assert_true(tf_max_opacity(&t, 0, 10) > 0.0f);
    assert_true(tf_max_opacity(&t, 90, 150) >= 0.75f - 1e-5f);
    /* a range wholly outside [lo, hi] sees the end entry, as lookups there do */
    assert_true(tf_max_opacity(&t, 500, 900) == 1.0f);
    assert_true(tf_max_opacity(&t, -900, -500) == 0.0f);
    tf_point bad[2] = { { 10, 0, 0, 0, 0 }, { 5, 0, 0, 0, 1 } };
    assert_int_equal(tf_from_points(&t, bad, 2, 16, 1.0f), MURAL_EINVAL);
    tf_point bad2[2] = { { 0, 0, 0, 0, 0 }, { 5, 0, 0, 0, 1.5f } };
    assert_int_equal(tf_from_points(&t, bad2, 2, 16, 1.0f), MURAL_EINVAL);
}

static void test_volume_mesh(void **state)
{
    (void)state;
    volume v;
    int dim[3] = { 10, 10, 10 }, lo[3] = { 2, 3, 4 }, hi[3] = { 5, 6, 7 };
    assert_int_equal(volume_init(&v, dim, lo, hi, VOL_U16), 0);
    assert_int_equal(volume_bytes(&v), 27 * 2);
    volume_set(&v, 4, 5, 6, 1234);
    assert_true(volume_get(&v, 4, 5, 6) == 1234.0f);
    assert_true(volume_get(&v, 2, 3, 4) == 0.0f);
    volume_fini(&v);
    int big[3] = { 65536, 65536, 65536 }, z[3] = { 0, 0, 0 };
    assert_int_equal(volume_init(&v, big, z, big, VOL_F32), MURAL_ERANGE);
    int bad_hi[3] = { 11, 10, 10 };
    assert_int_equal(volume_init(&v, dim, z, bad_hi, VOL_U8), MURAL_EINVAL);
    mesh m;
    assert_int_equal(mesh_init(&m, 3, 1, 0, 0), 0);
    float pos[9] = { 0, 0, 0, 1, 0, 0, 0, 1, 0 };
    memcpy(m.pos, pos, sizeof pos);
    m.tri[0] = 0; m.tri[1] = 1; m.tri[2] = 2;
    assert_int_equal(mesh_validate(&m), 0);
    assert_int_equal(mesh_compute_normals(&m), 0);
    assert_true(m.nrm[2] == 1.0f);
    m.tri[2] = 3;
    assert_int_equal(mesh_validate(&m), MURAL_EFORMAT);
    mesh_fini(&m);
}

static void test_clock(void **state)
{
    (void)state;
    phase_timers st;
    phase_init(&st);
    phase_begin(&st, "spin");
    double t0 = clock_now(), c0 = clock_thread_cpu();
    volatile double x = 0;
    /* spin until both 20 ms of wall and 10 ms of CPU time passed (a busy machine may
     * deschedule us, so CPU time is the bound that matters) */
    while (clock_now() - t0 < 0.02 || clock_thread_cpu() - c0 < 0.01) x += 1;
    phase_begin(&st, "sleep");
    clock_sleep(0.02);
    phase_end(&st);
    assert_true(phase_wall(&st, "spin") >= 0.019);
    assert_true(phase_cpu(&st, "spin") >= 0.0099);
    assert_true(phase_wall(&st, "sleep") >= 0.019);
    assert_true(phase_cpu(&st, "sleep") < phase_wall(&st, "sleep"));
    assert_true(phase_wall(&st, "nothing") == 0.0);
}

int main(int argc, char **argv)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_err),    cmocka_unit_test(test_mem_countdown),
        cmocka_unit_test(test_vmath),  cmocka_unit_test(test_camera),
        cmocka_unit_test(test_image),  cmocka_unit_test(test_pool),
        cmocka_unit_test(test_tf),     cmocka_unit_test(test_volume_mesh),
        cmocka_unit_test(test_clock),
    };
    if (argc > 1) cmocka_set_test_filter(argv[1]);
    return cmocka_run_group_tests_name("core", tests, NULL, NULL);
}
