/* Tests of what a new user meets first (issue 15 item 2): the camera fitted to the data when a
 * scene has no eye (render/scene/fit.c) and the scene lines that start or end a fit, `mural
 * info`'s facts (render/scene/info.c) checked against values computed here from the fixtures'
 * definitions, the empty-frame check (job_frame_empty), and the fit in both parallel modes. */
#include "tests/frontdoor_harness.h"

static const char liver_tf[] =
    "volume tests/data/liver.nhdr\n"
    "tf 0 0 0 0 0\ntf 70 0 0 0 0\ntf 84 0.7 0.25 0.2 0.03\ntf 85 0.9 0.55 0.35 0.05\n"
    "tf 100 0 0 0 0\ntf 127 0.3 0.45 0.95 0.5\ntf 140 0 0 0 0\ntf 255 1 1 0.9 0.9\n";

static void test_parse_fit_bits(void **state)
{
    (void)state;
    scene s;
    parse("mesh builtin:cube\n", &s);
    assert_int_equal(s.fit, SCENE_FIT_EYE | SCENE_FIT_CENTER | SCENE_FIT_NEAR | SCENE_FIT_FAR);
    assert_true(s.view_dir.z == -1.0f && s.aa == 1);
    parse("eye 0 0 5\nmesh builtin:cube\n", &s);
    assert_int_equal(s.fit, 0);
    parse("center 1 0 0\nnear 2\nview 1 0 0\nmesh builtin:cube\n", &s);
    assert_int_equal(s.fit, SCENE_FIT_EYE | SCENE_FIT_FAR);
    assert_true(s.view_dir.x == 1.0f);
    mural_error e = { 0, "" };
    const char *bad[] = { "view 0 0 0\n", "view 0 1 0\n", "view 1 2\n" };
    for (int i = 0; i < 3; i++) {
        assert_int_not_equal(scene_parse(bad[i], strlen(bad[i]), "t.scene", &s, &e), 0);
        assert_non_null(strstr(e.msg, "t.scene:1:"));
    }
    scene d;
    scene_default(&d);
    assert_int_equal(d.fit, 0);
    /* lines on top (scene_apply, the command line's --fov/--eye/--set): a built-in is never
     * fitted; an eye line ends a file's fit; near/far lines keep their values */
    assert_int_equal(scenes_get("mesh", &d), 0);
    assert_int_equal(scene_apply(&d, "fov 30\nnear 0.2\n", 16, "option", &e), 0);
    assert_int_equal(d.fit, 0);
    parse("mesh builtin:cube\n", &s);
    assert_int_equal(scene_apply(&s, "near 2\n", 7, "option", &e), 0);
    assert_int_equal(s.fit, SCENE_FIT_EYE | SCENE_FIT_CENTER | SCENE_FIT_FAR);
    assert_int_equal(scene_apply(&s, "eye 0 0 9\n", 10, "option", &e), 0);
    assert_int_equal(s.fit, 0);
}

static void test_volume_box(void **state)
{
    (void)state;
    scene s;
    parse("volume " FIX "ramp.nrrd\ntf 0 0 0 0 0\ntf 1 1 1 1 1\n"
          "volume " FIX "be16.nhdr\ntf 0 0 0 0 0\ntf 1 1 1 1 1\n", &s);
    box3 b;
    mural_error e = { 0, "" };
    assert_int_equal(fit_volume_box(&s, 0, &b, &e), 0);
    /* 4 x 3 x 2 samples at spacing 0.5 1 2 from the origin */
    assert_true(b.lo.x == 0 && b.lo.y == 0 && b.lo.z == 0);
    assert_true(b.hi.x == 1.5f && b.hi.y == 2.0f && b.hi.z == 2.0f);
    assert_int_equal(fit_volume_box(&s, 1, &b, &e), 0);
    /* 2 x 2 x 2 samples, spacing 3 4 1 (lengths of the space directions), origin 10 20 30 */
    assert_true(b.lo.x == 10 && b.lo.y == 20 && b.lo.z == 30);
    assert_true(b.hi.x == 13 && b.hi.y == 24 && b.hi.z == 31);
    assert_int_equal(fit_scene_box(&s, &b, &e), 0);
    assert_true(b.lo.x == 0 && b.hi.x == 13 && b.hi.y == 24 && b.hi.z == 31);
}

/* Every point of the sphere (c, r) projects inside the frame, and (tight) the fit is tight:
 * some point comes within 2% of an edge. */
static void check_sphere_in(const camera *c, int w, int h, vec3 sc, double r, int tight)
{
    mat4 vp = mat4_mul(camera_proj(c, w, h), camera_view(c));
    double most = 0;
    for (int i = 0; i < 2000; i++) {
        double u = (i + 0.5) / 2000.0, z = 1 - 2 * u, phi = i * 2.39996322972865332;
        double q = sqrt(1 - z * z);
        vec3 p = v3((float)(sc.x + r * q * cos(phi)), (float)(sc.y + r * q * sin(phi)),
                    (float)(sc.z + r * z));
        vec4 k = mat4_mul_v4(vp, v4(p.x, p.y, p.z, 1));
        assert_true(k.w > 0);
        double x = fabs(k.x / k.w), y = fabs(k.y / k.w), d = k.z / k.w;
        assert_true(isfinite(x) && isfinite(y) && isfinite(d));
        if (x > 1.0005 || y > 1.0005 || d < -1 || d > 1)
            fail_msg("sphere point %d outside the view: ndc %g %g %g", i, x, y, d);
        if (x > most) most = x;
        if (y > most) most = y;
    }
    if (tight && !(most > 0.98)) fail_msg("loose fit: the sphere reaches %g of the half frame", most);
}

static void check_sphere_fits(const camera *c, int w, int h, vec3 sc, double r)
{
    check_sphere_in(c, w, h, sc, r, 1);
}

static void test_fit_camera_math(void **state)
{
    (void)state;
    camera base;
    camera_default(&base);
    box3 b = { { -1, -1, -1 }, { 1, 1, 1 } };
    int all = SCENE_FIT_CENTER | SCENE_FIT_NEAR | SCENE_FIT_FAR;
    double r = sqrt(3.0), pi = 3.14159265358979323846;
    camera c = fit_camera_box(&base, v3(0, 0, -1), all, b, 100, 100);
    /* distance r / sin(fov / 2) along +z from the centre */
    double d = r / sin(20 * pi / 180);
    assert_true(fabs(c.eye.z - d) < 1e-4 && c.eye.x == 0 && c.eye.y == 0);
    assert_true(c.center.x == 0 && c.center.y == 0 && c.center.z == 0);
    assert_true(c.znear > 0 && c.znear < d - r && c.zfar > d + r);
    check_sphere_fits(&c, 100, 100, v3(0, 0, 0), r);
    /* tall frame: the horizontal half angle atan(tan(20 deg) / 2) limits */
    c = fit_camera_box(&base, v3(0, 0, -1), all, b, 50, 100);
    d = r / sin(atan(tan(20 * pi / 180) * 0.5));
    assert_true(fabs(c.eye.z - d) < 1e-3);
    check_sphere_fits(&c, 50, 100, v3(0, 0, 0), r);
    /* another view direction and an off-centre box */
    box3 b2 = { { 10, 0, 5 }, { 14, 2, 6 } };
    base.up = v3(0, 0, 1);
    c = fit_camera_box(&base, v3_norm(v3(1, 1, -0.5f)), all, b2, 160, 90);
    check_sphere_fits(&c, 160, 90, v3(12, 1, 5.5f), sqrt(4 + 1 + 0.25));
    /* orthographic: the view height holds the diameter */
    base.up = v3(0, 1, 0);
    base.ortho = 1;
    c = fit_camera_box(&base, v3(0, 0, -1), all, b, 100, 100);
    assert_true(fabs(c.ortho_height - 2 * r) < 1e-4);
    check_sphere_fits(&c, 100, 100, v3(0, 0, 0), r);
    /* the scene's own centre is kept and the sphere about it holds the data */
    camera_default(&base);
    base.center = v3(1, 0, 0);
    c = fit_camera_box(&base, v3(0, 0, -1), SCENE_FIT_NEAR | SCENE_FIT_FAR, b, 100, 100);
    assert_true(c.center.x == 1);
    check_sphere_in(&c, 100, 100, v3(0, 0, 0), r, 0);
    check_sphere_fits(&c, 100, 100, v3(1, 0, 0), r + 1);
    /* an empty box changes nothing */
    camera_default(&base);
    c = fit_camera_box(&base, v3(0, 0, -1), all, box3_empty(), 100, 100);
    assert_memory_equal(&c, &base, sizeof c);
}

/* The case: the liver with no eye line renders something, and the fitted camera
 * holds its bounding sphere; the default camera (eye 0 0 3) shows nothing of it. */
static void test_fit_liver(void **state)
{
    (void)state;
    char text[1024];
    snprintf(text, sizeof text, "image 48 40\n%s", liver_tf);
    scene s;
    parse(text, &s);
    mural_error e = { 0, "" };
    box3 b;
    assert_int_equal(fit_scene_box(&s, &b, &e), 0);
    assert_int_equal(fit_scene_camera(&s, &e), 0);
    assert_int_equal(s.fit, 0);
    check_sphere_fits(&s.cam, 48, 40, box3_center(b), 0.5 * v3_len(v3_sub(b.hi, b.lo)));
    assert_true(info_box_on_screen(&s.cam, 48, 40, b) == 1.0);
    job_opts o;
    memset(&o, 0, sizeof o);
    o.threads = 1;
    job *j;
    assert_int_equal(job_open(&s, &o, &j, &e), 0);
    img_rect all = { 0, 0, 48, 40 };
    image im, out;
    assert_int_equal(job_render(j, 0, all, &im, &e), 0);
    assert_true(count_covered(&im) > 48 * 40 / 10);
    assert_int_equal(job_finish(&s, &im, 0, &out, &e), 0);
    assert_int_equal(job_frame_empty(&s, 0, &out), 0);
    image_fini(&im);
    image_fini(&out);
    job_close(j);
    /* the same scene with the default eye given: empty, and job_frame_empty says so */
    snprintf(text, sizeof text, "image 48 40\neye 0 0 3\n%s", liver_tf);
    parse(text, &s);
    assert_int_equal(job_open(&s, &o, &j, &e), 0);
    assert_int_equal(job_render(j, 0, all, &im, &e), 0);
    assert_int_equal(count_covered(&im), 0);
    assert_int_equal(job_finish(&s, &im, 0, &out, &e), 0);
    assert_int_equal(job_frame_empty(&s, 0, &out), 1);
    image_fini(&out);
    assert_int_equal(job_finish(&s, &im, 1, &out, &e), 0);
    assert_int_equal(job_frame_empty(&s, 1, &out), 1);
    out.rgba8[4 * 17 + 1] ^= 1;                       /* one pixel off the background */
    assert_int_equal(job_frame_empty(&s, 1, &out), 0);
    image_fini(&out);
    image_fini(&im);
    job_close(j);
}

static long long fsize(const char *p)
{
    struct stat st;
    assert_int_equal(stat(p, &st), 0);
    return (long long)st.st_size;
}

static void test_info_volume(void **state)
{
    (void)state;
    scene s;
    parse("volume " FIX "ramp.nrrd\ntf 0 0 0 0 0\ntf 11.5 0 0 0 0\ntf 12 1 1 1 1\ntf 30 1 1 1 1\n"
          "volume " FIX "be16.nhdr\ntf 0 0 0 0 0\ntf 1 1 1 1 1\n", &s);
    info_volume v;
    mural_error e = { 0, "" };
    assert_int_equal(info_volume_get(&s, 0, &v, &e), 0);
    /* value = i + 4j + 12k over 4 x 3 x 2: 0..23, mean 11.5 */
    assert_int_equal(v.nsamples, 24);
    assert_true(v.vmin == 0 && v.vmax == 23 && fabs(v.mean - 11.5) < 1e-12);
    assert_int_equal(v.grid.type, VOL_U8);
    assert_string_equal(info_type_name(v.grid.type), "uint8");
    assert_true(v.hist_lo == 0 && v.hist_hi == 256);   /* uint8: bins of 16 values */
    assert_int_equal(v.hist[0], 16);
    assert_int_equal(v.hist[1], 8);
    for (int b = 2; b < INFO_BINS; b++) assert_int_equal(v.hist[b], 0);
    assert_int_equal(v.mem_bytes, 24);
    assert_int_equal(v.ndistinct, 24);
    assert_int_equal(v.disk_bytes, fsize(FIX "ramp.nrrd"));
    /* opacity > 0 for values above 11.5: 12..23 */
    assert_true(fabs(v.visible - 12.0 / 24.0) < 1e-12);
    assert_true(v.tf_lo == 0 && v.tf_hi == 30);
    assert_true(v.world.hi.x == 1.5f && v.world.hi.z == 2.0f);
    /* the liver's labels (tests/data/README.md): 0, 84, 85, 127, 255 */
    scene l;
    parse(liver_tf, &l);
    assert_int_equal(info_volume_get(&l, 0, &v, &e), 0);
    assert_int_equal(v.ndistinct, 5);
    int labels[5] = { 0, 84, 85, 127, 255 };
    unsigned long long sum = 0;
    for (int k = 0; k < 5; k++) { assert_int_equal(v.distinct[k], labels[k]); sum += v.distinct_count[k]; }
    assert_int_equal(sum, 438ULL * 353 * 165);
    assert_int_equal(v.hist[0], v.distinct_count[0]);  /* bin [0, 16) holds only the zeros */
    /* be16: 1000 (1 + i + 2j + 4k), each of 1000..8000 once; 16 bins of 437.5 */
    assert_int_equal(info_volume_get(&s, 1, &v, &e), 0);
    assert_true(v.vmin == 1000 && v.vmax == 8000 && fabs(v.mean - 4500) < 1e-9);
    assert_string_equal(info_type_name(v.grid.type), "uint16");
    unsigned long long want[INFO_BINS] = { 0 };
    for (int m = 1; m <= 8; m++) {
        int b = (int)((1000.0 * m - 1000) / 437.5);
        want[b < INFO_BINS ? b : INFO_BINS - 1]++;
    }
    for (int b = 0; b < INFO_BINS; b++) assert_int_equal(v.hist[b], want[b]);
    assert_int_equal(v.hist[15], 1);
    assert_int_equal(v.mem_bytes, 16);
    assert_int_equal(v.ndistinct, 0);                  /* counted for uint8 only */
    assert_int_equal(v.disk_bytes, fsize(FIX "be16.nhdr") + fsize(FIX "be16.raw"));
    assert_true(v.grid.origin[0] == 10 && v.grid.spacing[1] == 4);
    assert_true(v.visible == 1.0);
    /* a missing file: the loader's message */
    parse("volume " FIX "none.nrrd\ntf 0 0 0 0 0\ntf 1 1 1 1 1\n", &s);
    assert_int_not_equal(info_volume_get(&s, 0, &v, &e), 0);
    assert_non_null(strstr(e.msg, "none.nrrd"));
}

static void test_info_mesh(void **state)
{
    (void)state;
    scene s;
    parse("mesh tests/data/bunny.ply\n  scale 2\n  translate 1 0 0\n", &s);
    info_mesh m;
    mural_error e = { 0, "" };
    assert_int_equal(info_mesh_get(&s, 0, &m, &e), 0);
    mesh ref;
    assert_int_equal(ply_load("tests/data/bunny.ply", &ref, &e), 0);
    assert_int_equal(m.nverts, ref.nverts);
    assert_int_equal(m.ntris, ref.ntris);
    assert_int_equal(m.ntris, 75408);                  /* tests/data/README.md */
    float lo[3] = { INFINITY, INFINITY, INFINITY }, hi[3] = { -INFINITY, -INFINITY, -INFINITY };
    for (size_t i = 0; i < ref.nverts; i++)
        for (int a = 0; a < 3; a++) {
            if (ref.pos[3 * i + a] < lo[a]) lo[a] = ref.pos[3 * i + a];
            if (ref.pos[3 * i + a] > hi[a]) hi[a] = ref.pos[3 * i + a];
        }
    assert_true(m.model.lo.x == lo[0] && m.model.hi.y == hi[1] && m.model.hi.z == hi[2]);
    assert_true(fabsf(m.world.lo.x - (2 * lo[0] + 1)) < 1e-5f);
    assert_true(fabsf(m.world.hi.x - (2 * hi[0] + 1)) < 1e-5f);
    assert_true(fabsf(m.world.hi.y - 2 * hi[1]) < 1e-5f);
    assert_int_equal(m.disk_bytes, fsize("tests/data/bunny.ply"));
    assert_true(m.mem_bytes >= ref.nverts * 12 + ref.ntris * 12);
    mesh_fini(&ref);
    /* the streamed world box of the fit is the same box */
    box3 b;
    assert_int_equal(fit_mesh_box(&s, 0, &b, &e), 0);
    assert_memory_equal(&b, &m.world, sizeof b);
    /* a built-in: the cube's 12 triangles, nothing on disk */
    parse("mesh builtin:cube\n", &s);
    assert_int_equal(info_mesh_get(&s, 0, &m, &e), 0);
    assert_int_equal(m.ntris, 12);
    assert_int_equal(m.disk_bytes, 0);
    /* the camera a render would use: fitted, the cube wholly in view */
    camera c;
    int fitted;
    assert_int_equal(info_camera(&s, &c, &fitted, &b, &e), 0);
    assert_int_equal(fitted, 1);
    assert_true(info_box_on_screen(&c, s.width, s.height, b) == 1.0);
    parse("eye 0 0 -5\ncenter 0 0 -10\nmesh builtin:cube\n", &s);   /* looking away */
    assert_int_equal(info_camera(&s, &c, &fitted, &b, &e), 0);
    assert_int_equal(fitted, 0);
    assert_true(info_box_on_screen(&c, s.width, s.height, b) == 0.0);
}

static void test_runs_fit_and_empty(void **state)
{
    (void)state;
    /* no eye: the master, the collector and every node fit the same camera */
    static const char mesh_t[] =
        "image 40 32\norbit y 0 90 2\n"
        "mesh builtin:sphere\n  scale 3\n  translate 10 4 0\n"
        "mesh builtin:torus\n  scale 2\n  translate 14 4 -2\n";
    static const char vol_t[] =
        "image 32 24\nview 1 -0.5 -1\n"
        "volume builtin:blobs\n  tf 0 0 0 0 0\n  tf 0.4 1 0.5 0.1 0.05\n  tf 1 1 1 1 0.8\n"
        "  tf_unit 0.02\n";
    image ref[MAXF];
    reference(mesh_t, 1, ref);
    assert_true(count_covered(&ref[0]) > 40 * 32 / 10);
    for (int f = 0; f < 2; f++) image_fini(&ref[f]);
    assert_int_equal(run_case(mesh_t, RUN_SORT_FIRST, NULL, 2, 1, 0), 0);
    assert_int_equal(run_case(mesh_t, RUN_SORT_LAST, "bswap", 3, 1, 0), 0);
    assert_int_equal(run_case(vol_t, RUN_SORT_FIRST, NULL, 2, 1, 0), 0);
    assert_int_equal(run_case(vol_t, RUN_SORT_LAST, "tree", 4, 2, 1), 0);
    /* looking away from the data: every frame empty, and the run says which */
    static const char away[] =
        "image 24 16\neye 0 0 5\ncenter 0 0 10\norbit y 0 10 3\nmesh builtin:cube\n";
    assert_int_equal(run_case(away, RUN_SORT_FIRST, NULL, 2, 1, 0), 3);
    assert_int_equal(run_case(away, RUN_SORT_LAST, "direct", 2, 2, 0), 3);
}

int main(int argc, char **argv)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_parse_fit_bits),
        cmocka_unit_test(test_volume_box),
        cmocka_unit_test(test_fit_camera_math),
        cmocka_unit_test(test_fit_liver),
        cmocka_unit_test(test_info_volume),
        cmocka_unit_test(test_info_mesh),
        cmocka_unit_test(test_runs_fit_and_empty),
    };
    if (argc > 1) cmocka_set_test_filter(argv[1]);
    return cmocka_run_group_tests_name("fit", tests, NULL, NULL);
}
