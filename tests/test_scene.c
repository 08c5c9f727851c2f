/* Tests for core/scene.h: defaults, the example scenes in scenes/ (values, resolved paths
 * exist), transform composition, camera paths, path resolution, and malformed scene text
 * rejected with the right code and a "NAME:LINE: expected ..." message. */
#include "core/err.h"
#include "core/mem.h"
#include "core/scene.h"
#include "core/tf.h"

#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

#include "tests/test_main.h"

static int near_f(float a, float b) { return fabsf(a - b) < 1e-5f; }

static int parse(const char *text, scene *s, mural_error *e)
{
    return scene_parse(text, strlen(text), "t.scene", s, e);
}

static void test_default(void **state)
{
    (void)state;
    scene s;
    scene_default(&s);
    assert_int_equal(s.width, 512);
    assert_int_equal(s.height, 512);
    assert_true(s.background[0] == 0 && s.background[3] == 1);
    assert_int_equal(s.path.frames, 1);
    assert_true(near_f(s.ambient, 0.2f));
    assert_int_equal(s.nlights, 1);
    /* from the viewer's upper left: x < 0, y > 0, towards +z (the default eye side) */
    assert_true(s.light[0].dir.x < 0 && s.light[0].dir.y > 0 && s.light[0].dir.z > 0);
    assert_true(near_f(v3_len(s.light[0].dir), 1));
    assert_int_equal(s.nmeshes, 0);
    assert_int_equal(s.nvolumes, 0);
    /* an empty text is the default scene */
    mural_error e = { 0 };
    assert_int_equal(scene_parse("", 0, "empty", &s, &e), 0);
    assert_int_equal(s.width, 512);
}

static void test_bunny_scene(void **state)
{
    (void)state;
    scene s;
    mural_error e = { 0 };
    assert_int_equal(scene_load("scenes/bunny.scene", &s, &e), 0);
    assert_int_equal(s.width, 640);
    assert_int_equal(s.height, 480);
    assert_true(near_f(s.background[2], 0.15f));
    assert_true(near_f(s.cam.eye.z, 2.5f) && near_f(s.cam.fovy_deg, 40) && !s.cam.ortho);
    assert_true(near_f(s.cam.znear, 0.5f) && near_f(s.cam.zfar, 10));
    assert_int_equal(s.path.axis, 1);
    assert_int_equal(s.path.frames, 36);
    assert_true(near_f(s.path.end_deg, 350));
    assert_int_equal(s.nlights, 2);   /* the default light is replaced */
    assert_true(near_f(v3_len(s.light[1].dir), 1));
    assert_true(near_f(s.light[1].color.z, 0.4f));
    assert_int_equal(s.nmeshes, 1);
    assert_string_equal(s.mesh[0].path, "../tests/data/bunny.ply");
    assert_int_equal(s.mesh[0].shading, SHADE_GOURAUD);
    assert_int_equal(s.mesh[0].cull_back, 1);
    assert_true(near_f(s.mesh[0].color[3], 1));
    assert_string_equal(s.dir, "scenes");
    char path[1024];
    assert_int_equal(scene_resolve(&s, s.mesh[0].path, path, sizeof path), 0);
    assert_string_equal(path, "scenes/../tests/data/bunny.ply");
    assert_int_equal(access(path, R_OK), 0);
}

static void test_liver_scene(void **state)
{
    (void)state;
    scene s;
    mural_error e = { 0 };
    assert_int_equal(scene_load("scenes/liver.scene", &s, &e), 0);
    assert_int_equal(s.nvolumes, 1);
    assert_int_equal(s.nmeshes, 0);
    char path[1024];
    assert_int_equal(scene_resolve(&s, s.vol[0].path, path, sizeof path), 0);
    assert_int_equal(access(path, R_OK), 0);
    assert_int_equal(s.vol[0].shade, 1);
    assert_true(near_f(s.vol[0].step, 0.3f));
    /* control points from the file: value 127 -> 0.3 0.45 0.95 0.5, value 0 -> clear,
     * halfway between 230 (clear) and 255 (1 1 0.9 0.9) -> half of each */
    float c[4];
    tf_lookup(&s.vol[0].tf, 127, c);
    assert_true(near_f(c[0], 0.3f) && near_f(c[1], 0.45f) && near_f(c[2], 0.95f) &&
                near_f(c[3], 0.5f));
    tf_lookup(&s.vol[0].tf, 0, c);
    assert_true(c[3] == 0);
    tf_lookup(&s.vol[0].tf, 242.5f, c);
    assert_true(fabsf(c[3] - 0.45f) < 0.02f);
    assert_true(near_f(s.vol[0].tf.ref_step, 1));
    camera c0 = scene_camera(&s, 0), c6 = scene_camera(&s, 6);
    /* 6 of 24 frames over 0..360 about z: 360*6/23 degrees, the distance to center kept */
    float d0 = v3_len(v3_sub(c0.eye, c0.center)), d6 = v3_len(v3_sub(c6.eye, c6.center));
    assert_true(fabsf(d0 - d6) < 1e-3f * d0);
    assert_true(near_f(c6.eye.z, c0.eye.z));
}

static void test_transform_and_camera(void **state)
{
    (void)state;
    scene s;
    mural_error e = { 0 };
    const char *t = "mesh a.ply\ntranslate 1 0 0\nscale 2\nrotate 90 0 0 1\ncolor 1 0 0 1\n"
                    "shading flat\n\"mesh\" \"my file.obj\"  # quoted path\nscale 1 2 3\n"
                    "orbit y 0 90 2\northo 3\n";
    assert_int_equal(parse(t, &s, &e), 0);
    assert_int_equal(s.nmeshes, 2);
    /* applied in the order written: (1,0,0) -> (2,0,0) -> (4,0,0) -> rotated to (0,4,0) */
    vec3 p = mat4_mul_point(s.mesh[0].xform, v3(1, 0, 0));
    assert_true(fabsf(p.x) < 1e-5f && near_f(p.y, 4) && fabsf(p.z) < 1e-5f);
    assert_true(near_f(s.mesh[0].color[0], 1) && near_f(s.mesh[0].color[1], 0) &&
                near_f(s.mesh[0].color[3], 1) && s.mesh[0].shading == SHADE_FLAT);
    assert_string_equal(s.mesh[1].path, "my file.obj");
    p = mat4_mul_point(s.mesh[1].xform, v3(1, 1, 1));
    assert_true(near_f(p.x, 1) && near_f(p.y, 2) && near_f(p.z, 3));
    assert_true(s.cam.ortho && near_f(s.cam.ortho_height, 3));
    /* right-handed rotation of the default eye (0,0,3) by 90 degrees about y gives (3,0,0) */
    camera c = scene_camera(&s, 1);
    assert_true(near_f(c.eye.x, 3) && fabsf(c.eye.z) < 1e-5f);
    c = scene_camera(&s, 99);   /* clamped to the last frame */
    assert_true(near_f(c.eye.x, 3));
    assert_int_equal(parse("light none\nambient 1\n", &s, &e), 0);
    assert_int_equal(s.nlights, 0);
}

static void test_resolve(void **state)
{
    (void)state;
    scene s;
    scene_default(&s);
    char b[64];
    assert_int_equal(scene_resolve(&s, "x.ply", b, sizeof b), 0);
    assert_string_equal(b, "x.ply");
    strcpy(s.dir, "/data/");
    assert_int_equal(scene_resolve(&s, "x.ply", b, sizeof b), 0);
    assert_string_equal(b, "/data/x.ply");
    assert_int_equal(scene_resolve(&s, "/abs/y.ply", b, sizeof b), 0);
    assert_string_equal(b, "/abs/y.ply");
    assert_int_equal(scene_resolve(&s, "builtin:sphere", b, sizeof b), 0);
    assert_string_equal(b, "builtin:sphere");
    assert_int_equal(scene_resolve(&s, "x.ply", b, 11), MURAL_ERANGE);
    assert_int_equal(scene_resolve(&s, "x.ply", b, 12), 0);
    mural_error e = { 0 };
    assert_int_equal(scene_load("scenes/no-such.scene", &s, &e), MURAL_EIO);
    assert_non_null(strstr(e.msg, "no-such.scene"));
}

/* The volume speed knobs: scene lines, their defaults, their range checks, and
 * scene_volume_set applying one to every volume. */
static void test_volume_knobs(void **state)
{
    (void)state;
    static const char text[] =
        "volume builtin:blobs\ntf 0 0 0 0 0\ntf 1 1 1 1 1\n"
        "volume builtin:blobs8\ntf 0 0 0 0 0\ntf 255 1 1 1 1\n"
        "ert 0.5\nskip off\nbrick 8\nreference on\npreint on\nstep auto 40\n";
    static scene s;
    mural_error e = { 0 };
    assert_int_equal(scene_parse(text, sizeof text - 1, "k", &s, &e), 0);
    assert_true(s.vol[0].ert == 0 && s.vol[0].skip == 1 && s.vol[0].brick == 0 &&
                !s.vol[0].reference && !s.vol[0].preint && s.vol[0].step_auto_db == 0);
    assert_true(s.vol[1].ert == 0.5f && s.vol[1].skip == 0 && s.vol[1].brick == 8 &&
                s.vol[1].reference && s.vol[1].preint && s.vol[1].step_auto_db == 40.0f);
    assert_int_equal(scene_volume_set(&s, "step 0.25", "opt", &e), 0);
    assert_true(s.vol[0].step == 0.25f && s.vol[1].step == 0.25f && s.vol[1].step_auto_db == 0);
    assert_int_equal(scene_volume_set(&s, "brick 32", "opt", &e), 0);
    assert_true(s.vol[0].brick == 32 && s.vol[1].brick == 32);
    assert_int_equal(scene_volume_set(&s, "brick 5", "opt", &e), MURAL_EINVAL);
    assert_int_equal(scene_volume_set(&s, "ert 0", "opt", &e), MURAL_EINVAL);
    assert_int_equal(scene_volume_set(&s, "ert 1.5", "opt", &e), MURAL_EINVAL);
    assert_int_equal(scene_volume_set(&s, "step auto", "opt", &e), MURAL_EFORMAT);
    assert_int_equal(scene_volume_set(&s, "tf 0 0 0 0 0", "opt", &e), MURAL_EFORMAT);
    assert_int_equal(scene_volume_set(&s, "skip maybe", "opt", &e), MURAL_EFORMAT);
    assert_non_null(strstr(e.msg, "opt:1"));
    static const char bad[] = "volume builtin:blobs\ntf 0 0 0 0 0\ntf 1 1 1 1 1\nbrick 12\n";
    assert_int_equal(scene_parse(bad, sizeof bad - 1, "b", &s, &e), MURAL_EINVAL);
    assert_non_null(strstr(e.msg, "b:4"));
}

static void test_malformed(void **state)
{
    (void)state;
    char longpath[700];
    memset(longpath, 'p', sizeof longpath);
    memcpy(longpath, "mesh ", 5);
    longpath[sizeof longpath - 1] = '\0';
    static char many_meshes[2048], many_lights[2048], many_vols[2048];
    many_meshes[0] = many_lights[0] = many_vols[0] = '\0';
    for (int i = 0; i <= SCENE_MAX_MESHES; i++) strcat(many_meshes, "mesh m.ply\n");
    for (int i = 0; i <= SCENE_MAX_LIGHTS; i++) strcat(many_lights, "light 0 0 1 1 1 1\n");
    for (int i = 0; i <= SCENE_MAX_VOLUMES; i++)
        strcat(many_vols, "volume v.nrrd\ntf 0 0 0 0 0\ntf 1 1 1 1 1\n");
    const struct { const char *text; int code; const char *msg; } cases[] = {
        { "image 640 480\n# ok\n\n", 0, NULL },
        { "frobnicate 1\n", MURAL_EFORMAT, "t.scene:1: expected a scene keyword" },
        { "\nimage 640\n", MURAL_EFORMAT, "t.scene:2: expected width height, got end of line" },
        { "image 640 480 3\n", MURAL_EFORMAT, "t.scene:1: expected end of line, got 3" },
        { "image 640 x\n", MURAL_EFORMAT, "t.scene:1: expected a height" },
        { "image 0 480\n", MURAL_ERANGE, "t.scene:1:" },
        { "image 32768 32768\n", MURAL_ERANGE, "2^28" },
        { "image 99999999999999999999 2\n", MURAL_ERANGE, "t.scene:1:" },
        { "background 1 0 0 2\n", MURAL_EINVAL, "colour component in 0..1, got 2" },
        { "background 1 0\n", MURAL_EFORMAT, "t.scene:1:" },
        { "background nan 0 0\n", MURAL_EFORMAT, "finite" },
        { "eye 0 inf 1\n", MURAL_EFORMAT, "finite" },
        { "eye 0 1e39 1\n", MURAL_EFORMAT, "finite" },
        { "eye 0 1.5x 1\n", MURAL_EFORMAT, "expected a number, got 1.5x" },
        { "fov 180\n", MURAL_EINVAL, "(0, 180)" },
        { "fov 0\n", MURAL_EINVAL, "t.scene:1:" },
        { "ortho -1\n", MURAL_EINVAL, "t.scene:1:" },
        { "near 0\n", MURAL_EINVAL, "t.scene:1:" },
        { "near 5\n\nfar 4\n", MURAL_EINVAL, "t.scene:3: expected near < far" },
        { "eye 0 0 0\n", MURAL_EINVAL, "t.scene:1: expected eye != center" },
        { "up 0 0 5\n", MURAL_EINVAL, "t.scene:1:" },
        { "orbit w 0 1 2\n", MURAL_EFORMAT, "axis x, y or z" },
        { "orbit y 0 1 0\n", MURAL_ERANGE, "frames" },
        { "orbit y 0 1\n", MURAL_EFORMAT, "t.scene:1:" },
        { "ambient 1.5\n", MURAL_EINVAL, "t.scene:1:" },
        { "light 0 0 0 1 1 1\n", MURAL_EINVAL, "non-zero light direction" },
        { "light 0 0 1 1 1\n", MURAL_EFORMAT, "t.scene:1:" },
        { "translate 1 2 3\n", MURAL_EFORMAT, "t.scene:1: expected a 'mesh PATH' line before" },
        { "volume v.nrrd\ntranslate 1 2 3\n", MURAL_EFORMAT, "t.scene:2:" },
        { "mesh m.ply\ntf 0 0 0 0 0\n", MURAL_EFORMAT, "t.scene:2: expected a 'volume PATH'" },
        { "mesh\n", MURAL_EFORMAT, "expected a path" },
        { "mesh a b\n", MURAL_EFORMAT, "t.scene:1:" },
        { "mesh \"unterminated\n", MURAL_EFORMAT, "closing" },
        { "mesh m.ply\nscale 0\n", MURAL_EINVAL, "t.scene:2:" },
        { "mesh m.ply\nrotate 10 0 0 0\n", MURAL_EINVAL, "t.scene:2:" },
        { "mesh m.ply\nshading phong\n", MURAL_EFORMAT, "'gouraud' or 'flat', got phong" },
        { "mesh m.ply\ncull front\n", MURAL_EFORMAT, "t.scene:2:" },
        { "mesh m.ply\ncolor 0.5 0.5 -0.1\n", MURAL_EINVAL, "t.scene:2:" },
        /* translucent meshes are refused (issue 14 item 10), naming file and line */
        { "mesh m.ply\ncolor 1 0 0 0.5\n", MURAL_EUNSUP, "t.scene:2: expected alpha 1 "
          "(translucent meshes are not supported" },
        { "mesh m.ply\nscale 2\n\ncolor 1 1 1 0.999\n", MURAL_EUNSUP, "t.scene:4:" },
        { "mesh m.ply\ncolor 1 0 0 0\n", MURAL_EUNSUP, "got 0" },
        { "volume v.nrrd\ntf 0 0 0 0 0\n", MURAL_EFORMAT, "t.scene:1: expected at least 2" },
        { "volume v.nrrd\n", MURAL_EFORMAT, "t.scene:1: expected at least 2" },
        { "volume v.nrrd\ntf 5 0 0 0 0\ntf 4 1 1 1 1\n", MURAL_EINVAL, "t.scene:3: expected "
          "'tf' values in increasing order" },
        { "volume v.nrrd\ntf 5 0 0 0 0\ntf 5 1 1 1 1\n", MURAL_EINVAL, "t.scene:1:" },
        { "volume v.nrrd\ntf 0 0 0 0 1.5\n", MURAL_EINVAL, "t.scene:2:" },
        { "volume v.nrrd\ntf 0 0 0 0\n", MURAL_EFORMAT, "t.scene:2:" },
        { "volume v.nrrd\ntf 0 0 0 0 0\ntf 9 1 1 1 1\nstep -1\n", MURAL_EINVAL, "t.scene:4:" },
        { "volume v.nrrd\ntf 0 0 0 0 0\ntf 9 1 1 1 1\nshade maybe\n", MURAL_EFORMAT,
          "t.scene:4:" },
        { "volume v.nrrd\ntf 0 0 0 0 0\ntf 9 1 1 1 1\ntf_unit 0\n", MURAL_EINVAL,
          "t.scene:4:" },
        { "tf " "0 0 0 0 0 1 1 1 1 1 2 1 1 1 1 3 1 1 1 1 4 1 1 1 1 5 1 1 1 1 6 1 1 1 1 "
          "7 1 1 1 1 8 1 1 1 1 9 1 1 1 1 10 1 1 1 1 11 1 1 1 1 12 1 1 1 1\n", MURAL_EFORMAT,
          "t.scene:1: expected end" },             /* 66 tokens: more than a line takes */
        { "volume v.nrrd\ntf 0 0 0 0 0 1 1 1 1\n", MURAL_EFORMAT,
          "t.scene:2: expected value r g b a, once or repeated, got end of line" },
        { "volume v.nrrd\ntf 0 0 0 0 0 1 1 1 1 1 2\n", MURAL_EFORMAT,
          "t.scene:2: expected value r g b a, once or repeated, got end of line" },
        { "volume v.nrrd\ntf 0 0 0 0 0 9 1 1 1 1 5 1 1 1 1\n", MURAL_EINVAL,
          "t.scene:2: expected 'tf' values in increasing order, got 5" },
        { longpath, MURAL_ERANGE, "t.scene:1: expected a path under 512 bytes" },
        { many_meshes, MURAL_ERANGE, "t.scene:17: expected at most 16 meshes" },
        { many_lights, MURAL_ERANGE, "t.scene:9: expected at most 8 lights" },
        { many_vols, MURAL_ERANGE, "t.scene:13: expected at most 4 volumes" },
    };
    for (size_t i = 0; i < sizeof cases / sizeof cases[0]; i++) {
        scene s;
        mural_error e = { 0 };
        int r = parse(cases[i].text, &s, &e);
        if (r != cases[i].code)
            fail_msg("case %zu (%.30s): got %d (%s), want %d", i, cases[i].text, r, e.msg,
                     cases[i].code);
        if (cases[i].msg && !strstr(e.msg, cases[i].msg))
            fail_msg("case %zu: message '%s' lacks '%s'", i, e.msg, cases[i].msg);
        if (r != 0) assert_int_equal(s.nmeshes + s.nvolumes, 0);   /* reset to defaults */
    }
    /* NUL byte, over-long line, allocation failure */
    scene s;
    mural_error e = { 0 };
    assert_int_equal(scene_parse("image 1\0 2\n", 11, "n", &s, &e), MURAL_EFORMAT);
    char *big = malloc(5000);
    assert_non_null(big);
    memset(big, ' ', 5000);
    assert_int_equal(scene_parse(big, 5000, "n", &s, &e), MURAL_EFORMAT);
    assert_non_null(strstr(e.msg, "n:1: expected a line under"));
    free(big);
    mem_fail_after(0);
    int r = parse("image 2 2\n", &s, &e);
    mem_fail_after(-1);
    assert_int_equal(r, MURAL_ENOMEM);
}

/* A `tf` line of several points is a whole transfer function: it replaces the points before
 * it; a line of one point adds to them. */
static void test_tf_lines(void **state)
{
    (void)state;
    scene a, b;
    mural_error e = { 0 };
    assert_int_equal(parse("volume v.nrrd\ntf 0 0 0 0 0\ntf 9 1 1 1 1\n"
                           "tf 2 1 0 0 0.5 6 0 1 0 0.25 8 0 0 1 1\n", &a, &e), 0);
    assert_int_equal(parse("volume v.nrrd\ntf 2 1 0 0 0.5\ntf 6 0 1 0 0.25\ntf 8 0 0 1 1\n",
                           &b, &e), 0);
    assert_memory_equal(&a.vol[0].tf, &b.vol[0].tf, sizeof a.vol[0].tf);
    assert_int_equal(parse("volume v.nrrd\ntf 2 1 0 0 0.5 6 0 1 0 0.25\ntf 8 0 0 1 1\n", &a, &e), 0);
    assert_memory_equal(&a.vol[0].tf, &b.vol[0].tf, sizeof a.vol[0].tf);
}

/* scene_apply: lines after a finished scene act as its last lines. */
static void test_apply(void **state)
{
    (void)state;
    static const char base[] = "image 64 48\nmesh m.ply\n  color 1 0 0\nvolume v.nrrd\n"
                               "  tf 0 0 0 0 0\n  tf 9 1 1 1 1\n  tf_unit 2\n";
    static const char more[] = "image 32 16\neye 1 2 3\nfov 30\nstep 0.5\ntf 1 1 0 0 0 5 0 1 1 1\n";
    char joined[512];
    snprintf(joined, sizeof joined, "%s%s", base, more);
    scene a, b;
    mural_error e = { 0 };
    assert_int_equal(parse(joined, &b, &e), 0);
    assert_int_equal(parse(base, &a, &e), 0);
    assert_int_equal(scene_apply(&a, more, strlen(more), "option", &e), 0);
    assert_int_equal(a.width, 32);
    assert_int_equal(a.height, 16);
    assert_true(near_f(a.cam.eye.z, 3) && near_f(a.cam.fovy_deg, 30));
    assert_true(near_f(a.vol[0].step, 0.5f));
    assert_memory_equal(&a.vol[0].tf, &b.vol[0].tf, sizeof a.vol[0].tf);
    assert_memory_equal(&a.cam, &b.cam, sizeof a.cam);
    /* no tf points: the volume keeps its table; mesh lines need a mesh last */
    assert_int_equal(parse(base, &a, &e), 0);
    tf1d own = a.vol[0].tf;
    assert_int_equal(scene_apply(&a, "skip off\n", 9, "option", &e), 0);
    assert_memory_equal(&a.vol[0].tf, &own, sizeof own);
    assert_int_equal(a.vol[0].skip, 0);
    assert_int_equal(scene_apply(&a, "color 1 1 1\n", 12, "option", &e), MURAL_EFORMAT);
    assert_non_null(strstr(e.msg, "option:1: expected a 'mesh PATH' line before"));
    /* one point is not a transfer function; errors name the line */
    assert_int_equal(parse(base, &a, &e), 0);
    assert_int_equal(scene_apply(&a, "fov 20\ntf 3 1 1 1 1\n", 20, "option", &e), MURAL_EFORMAT);
    assert_non_null(strstr(e.msg, "expected at least 2 'tf' points"));
    assert_int_equal(parse(base, &a, &e), 0);
    assert_int_equal(scene_apply(&a, "fov 20\nfov 200\n", 15, "option", &e), MURAL_EINVAL);
    assert_non_null(strstr(e.msg, "option:2: expected a field of view"));
    assert_int_equal(parse(base, &a, &e), 0);
    assert_int_equal(scene_apply(&a, "eye 0 0 0\ncenter 0 0 0\n", 22, "option", &e), MURAL_EINVAL);
    assert_non_null(strstr(e.msg, "unusable camera"));
}

int main(int argc, char **argv)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_default),
        cmocka_unit_test(test_bunny_scene),
        cmocka_unit_test(test_liver_scene),
        cmocka_unit_test(test_transform_and_camera),
        cmocka_unit_test(test_resolve),
        cmocka_unit_test(test_malformed),
        cmocka_unit_test(test_volume_knobs),
        cmocka_unit_test(test_tf_lines),
        cmocka_unit_test(test_apply),
    };
    if (argc > 1) cmocka_set_test_filter(argv[1]);
    return cmocka_run_group_tests_name("scene", tests, NULL, NULL);
}
