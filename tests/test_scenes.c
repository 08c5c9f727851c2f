/* Tests of the built-in data: procedural meshes (render/scene/genmesh.c), built-in scenes
 * (render/scene/scenes.c), mesh loading by path (render/scene/load.c) and the renderer table
 * (render/renderer.c). */
#include "render/scene/genmesh.h"
#include "render/scene/scenes.h"
#include "render/scene/load.h"
#include "render/renderer.h"

#include <math.h>
#include <stdio.h>
#include <string.h>

#include "tests/test_main.h"

static vec3 vtx(const mesh *m, uint32_t i) { return v3(m->pos[3 * i], m->pos[3 * i + 1], m->pos[3 * i + 2]); }

static void check_mesh(const char *name, size_t ntris)
{
    mesh m;
    mural_error e = { 0 };
    assert_int_equal(genmesh_build(name, &m, &e), 0);
    assert_int_equal(m.ntris, ntris);
    assert_int_equal(mesh_validate(&m), 0);
    long good = 0;
    for (size_t t = 0; t < m.ntris; t++) {
        const uint32_t *ix = m.tri + 3 * t;
        vec3 a = vtx(&m, ix[0]), b = vtx(&m, ix[1]), c = vtx(&m, ix[2]);
        vec3 n = v3_cross(v3_sub(b, a), v3_sub(c, a));
        if (v3_len(n) < 1e-9f) continue;               /* pole triangles */
        vec3 ref;
        if (m.nrm) {                                    /* outward vertex normals */
            ref = v3(0, 0, 0);
            for (int k = 0; k < 3; k++)
                ref = v3_add(ref, v3(m.nrm[3 * ix[k]], m.nrm[3 * ix[k] + 1], m.nrm[3 * ix[k] + 2]));
        } else {
            ref = v3(0, 1, 0);                          /* the terrain faces up */
        }
        if (!(v3_dot(n, ref) > 0)) fail_msg("%s: triangle %zu is wound inwards", name, t);
        good++;
    }
    assert_true(good > (long)ntris * 9 / 10);
    mesh_fini(&m);
}

static void test_genmesh(void **state)
{
    (void)state;
    check_mesh("sphere", 36864);
    check_mesh("torus", 16384);
    check_mesh("terrain", 32768);
    check_mesh("cube", 12);
    check_mesh("skewed", 36864);
    mesh m;
    mural_error e = { 0 };
    assert_int_equal(genmesh_build("nope", &m, &e), MURAL_ENOENT);
    assert_non_null(strstr(e.msg, "sphere"));
    assert_int_equal(genmesh_build(NULL, &m, &e), MURAL_ENOENT);
    /* the skewed mesh sits in the top-right quarter of the default view */
    assert_int_equal(genmesh_build("skewed", &m, &e), 0);
    box3 b = mesh_bounds(&m);
    assert_true(b.lo.x > 0.5f && b.lo.y > 0.5f && b.hi.x < 1.05f && b.hi.y < 1.05f);
    mesh_fini(&m);
    int n = 0;
    for (const char *const *p = genmesh_names(); *p; p++) n++;
    assert_int_equal(n, 6);
}

static void test_big_mesh(void **state)
{
    (void)state;
    mesh m;
    mural_error e = { 0 };
    assert_int_equal(genmesh_build("big", &m, &e), 0);
    assert_int_equal(m.ntris, 4000000);
    assert_int_equal(mesh_validate(&m), 0);
    mesh_fini(&m);
}

static void test_scenes(void **state)
{
    (void)state;
    int n = 0, have_mesh = 0, have_vol = 0, have_skewed = 0, have_mixed = 0;
    for (const char *const *p = scenes_list(); *p; p++, n++) {
        scene s;
        assert_int_equal(scenes_get(*p, &s), 0);
        assert_int_equal(image_check_size(s.width, s.height), 0);
        assert_true(s.path.frames >= 1);
        for (int f = 0; f < s.path.frames; f++) {
            camera c = camera_at(&s.cam, &s.path, f);
            assert_int_equal(camera_check(&c), 0);
        }
        for (int i = 0; i < s.nmeshes; i++) {
            assert_int_equal(strncmp(s.mesh[i].path, "builtin:", 8), 0);
            mat4 inv;
            assert_int_equal(mat4_invert(s.mesh[i].xform, &inv), 0);
        }
        if (!strcmp(*p, "mesh")) have_mesh = 1;
        if (!strcmp(*p, "skewed")) have_skewed = 1;
        if (!strcmp(*p, "volume")) {
            have_vol = 1;
            assert_int_equal(s.nvolumes, 1);
            assert_int_equal(s.nmeshes, 0);
            assert_string_equal(s.vol[0].path, "builtin:blobs");
            assert_true(s.vol[0].tf.n >= 2);
            assert_true(tf_max_opacity(&s.vol[0].tf, 0.0f, 1.0f) > 0.5f);
            assert_true(tf_max_opacity(&s.vol[0].tf, 0.0f, 0.15f) == 0.0f);
            assert_true(scenes_is_volume(&s));
        } else {
            assert_false(scenes_is_volume(&s));
        }
        if (!strcmp(*p, "mixed")) {             /* meshes inside a volume */
            have_mixed = 1;
            assert_int_equal(s.nvolumes, 1);
            assert_true(s.nmeshes >= 1);
        }
        if (!strcmp(*p, "mesh") || !strcmp(*p, "skewed") || !strcmp(*p, "sphere")) {
            mesh *m;
            mural_error e = { 0 };
            assert_int_equal(load_meshes(&s, &m, &e), 0);
            size_t tris = 0;
            for (int i = 0; i < s.nmeshes; i++) tris += m[i].ntris;
            assert_true(tris >= 10000);
            load_free_meshes(m, s.nmeshes);
        }
    }
    assert_true(n >= 3 && have_mesh && have_vol && have_skewed && have_mixed);
    scene s;
    assert_int_equal(scenes_get("no-such-scene", &s), MURAL_ENOENT);
    assert_int_equal(scenes_get(NULL, &s), MURAL_ENOENT);
}

static void test_load_errors(void **state)
{
    (void)state;
    scene s;
    mural_error e = { 0 };
    mesh m;
    assert_int_equal(scenes_get("sphere", &s), 0);
    assert_int_equal(load_mesh(&s, 1, &m, &e), MURAL_EINVAL);
    assert_int_equal(load_mesh(&s, -1, &m, &e), MURAL_EINVAL);
    snprintf(s.mesh[0].path, sizeof s.mesh[0].path, "builtin:teapot");
    assert_int_equal(load_mesh(&s, 0, &m, &e), MURAL_ENOENT);
    snprintf(s.mesh[0].path, sizeof s.mesh[0].path, "model.off");
    assert_int_equal(load_mesh(&s, 0, &m, &e), MURAL_EUNSUP);
    assert_non_null(strstr(e.msg, "model.off"));
    mesh *all;
    assert_int_equal(load_meshes(&s, &all, &e), MURAL_EUNSUP);
    assert_null(all);
    /* files: relative to the scene's folder */
    snprintf(s.dir, sizeof s.dir, "tests/data");
    snprintf(s.mesh[0].path, sizeof s.mesh[0].path, "bunny.ply");
    assert_int_equal(load_mesh(&s, 0, &m, &e), 0);
    assert_true(m.ntris > 60000 && m.nverts > 30000);
    mesh_fini(&m);
    snprintf(s.mesh[0].path, sizeof s.mesh[0].path, "missing.obj");
    int rc = load_mesh(&s, 0, &m, &e);
    assert_true(rc == MURAL_ENOENT || rc == MURAL_EIO);
    volume v;
    assert_int_equal(load_volume(&s, 0, NULL, NULL, &v, &e), MURAL_EINVAL);
}

static void test_renderer_table(void **state)
{
    (void)state;
    const renderer *r = renderer_find("raster");
    assert_non_null(r);
    assert_true(r->available);
    assert_int_equal(r->planes, IMG_RGBA8 | IMG_DEPTH);
    assert_non_null(renderer_find("osmesa"));
    assert_null(renderer_find("nope"));
    assert_null(renderer_find(NULL));
    int n = 0;
    for (; renderer_at(n); n++)
        for (int k = 0; k < n; k++) assert_string_not_equal(renderer_at(k)->name, renderer_at(n)->name);
    assert_true(n >= 2);
    assert_null(renderer_at(-1));
    camera c;
    camera_default(&c);
    mural_error e = { 0 };
    img_rect ok = { 0, 0, 10, 10 }, bad = { 5, 5, 10, 10 }, empty = { 0, 0, 0, 3 };
    assert_int_equal(renderer_check_args(&c, 10, 10, ok, &e), 0);
    assert_int_equal(renderer_check_args(&c, 10, 10, bad, &e), MURAL_EINVAL);
    assert_int_equal(renderer_check_args(&c, 10, 10, empty, &e), MURAL_EINVAL);
    assert_int_equal(renderer_check_args(&c, 0, 10, ok, &e), MURAL_ERANGE);
}

int main(int argc, char **argv)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_genmesh),
        cmocka_unit_test(test_big_mesh),
        cmocka_unit_test(test_scenes),
        cmocka_unit_test(test_load_errors),
        cmocka_unit_test(test_renderer_table),
    };
    if (argc > 1) cmocka_set_test_filter(argv[1]);
    return cmocka_run_group_tests_name("scenes", tests, NULL, NULL);
}
