/* The session's command language (render/session/lang.h), the scene text of a render, the
 * kept job of a worker (render/run/cache.h: a camera change keeps the prepared job, a tf
 * change re-prepares it, other data loads anew) and the bytes-read counter (core/fileio.h). */
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

#include "core/fileio.h"
#include "core/mem.h"
#include "core/scene.h"
#include "render/run/cache.h"
#include "render/session/lang.h"
#include "tests/test_main.h"

static void test_split(void **st)
{
    (void)st;
    char line[] = "  load \"a b.scene\"  x\t# comment";
    char *argv[8];
    mural_error e = { 0, "" };
    assert_int_equal(sess_split(line, argv, 8, &e), 3);
    assert_string_equal(argv[0], "load");
    assert_string_equal(argv[1], "a b.scene");
    assert_string_equal(argv[2], "x");
    char blank[] = "   # only";
    assert_int_equal(sess_split(blank, argv, 8, &e), 0);
    char open[] = "load \"abc";
    assert_int_equal(sess_split(open, argv, 8, &e), MURAL_EFORMAT);
    char many[] = "a b c d";
    assert_int_equal(sess_split(many, argv, 3, &e), MURAL_EFORMAT);
}

static void test_words(void **st)
{
    (void)st;
    mural_error e = { 0, "" };
    char ax;
    double a, b;
    int n, w, h;
    assert_int_equal(sess_rotation("y", "0,360:36", &ax, &a, &b, &n, &e), 0);
    assert_int_equal(ax, 'y');
    assert_true(a == 0 && b == 360 && n == 36);
    assert_int_equal(sess_rotation("z", "-10.5,20:1", &ax, &a, &b, &n, &e), 0);
    assert_true(a == -10.5 && b == 20 && n == 1);
    assert_int_not_equal(sess_rotation("w", "0,1:2", &ax, &a, &b, &n, &e), 0);
    assert_int_not_equal(sess_rotation("x", "0:1,2", &ax, &a, &b, &n, &e), 0);
    assert_int_not_equal(sess_rotation("x", "0,1:0", &ax, &a, &b, &n, &e), 0);
    assert_int_not_equal(sess_rotation("x", "a,1:3", &ax, &a, &b, &n, &e), 0);
    assert_int_equal(sess_size("1024x768", &w, &h, &e), 0);
    assert_true(w == 1024 && h == 768);
    assert_int_not_equal(sess_size("0x5", &w, &h, &e), 0);
    assert_int_not_equal(sess_size("12", &w, &h, &e), 0);
    assert_int_not_equal(sess_size("12x", &w, &h, &e), 0);
    double d;
    assert_int_not_equal(sess_number("nan", &d, &e), 0);
    assert_int_not_equal(sess_number("1e40", &d, &e), 0);
    assert_int_equal(sess_number("-2.5", &d, &e), 0);
}

static void test_camera_tf(void **st)
{
    (void)st;
    mural_error e = { 0, "" };
    sess_camera c;
    memset(&c, 0, sizeof c);
    char a1b[] = "camera eye 1 2 3 fov 30";
    char *a1[16];
    assert_int_equal(sess_split(a1b, a1, 16, &e), 7);
    assert_int_equal(sess_camera_parse(7, a1, &c, &e), 0);
    assert_true(c.have_eye && c.have_fov && !c.have_up && c.eye[2] == 3 && c.fov == 30);
    char a2b[] = "camera up 0 1";
    char *a2[16];
    assert_int_equal(sess_split(a2b, a2, 16, &e), 4);
    assert_int_not_equal(sess_camera_parse(4, a2, &c, &e), 0);
    assert_false(c.have_up);                                      /* unchanged on error */
    char a3b[] = "camera fov 200";
    char *a3[16];
    assert_int_equal(sess_split(a3b, a3, 16, &e), 3);
    assert_int_not_equal(sess_camera_parse(3, a3, &c, &e), 0);
    char a4b[] = "camera";
    char *a4[16];
    assert_int_equal(sess_split(a4b, a4, 16, &e), 1);
    assert_int_not_equal(sess_camera_parse(1, a4, &c, &e), 0);
    double pts[5 * SESS_TF_MAX];
    int v, n;
    char t1b[] = "tf 0 0 0 0 0 0 1 1 1 1 1";
    char *t1[16];
    assert_int_equal(sess_split(t1b, t1, 16, &e), 12);
    assert_int_equal(sess_tf_parse(12, t1, &v, pts, &n, &e), 0);
    assert_true(v == 0 && n == 2 && pts[5] == 1);
    char t2b[] = "tf 0 1 0 0 0 0 0 1 1 1 1";
    char *t2[16];
    assert_int_equal(sess_split(t2b, t2, 16, &e), 12);
    assert_int_not_equal(sess_tf_parse(12, t2, &v, pts, &n, &e), 0);   /* decreasing */
    char t3b[] = "tf 0 0 0 0 0 2 1 1 1 1 1";
    char *t3[16];
    assert_int_equal(sess_split(t3b, t3, 16, &e), 12);
    assert_int_not_equal(sess_tf_parse(12, t3, &v, pts, &n, &e), 0);   /* colour > 1 */
    char t4b[] = "tf 0 0 0 0 0 0";
    char *t4[16];
    assert_int_equal(sess_split(t4b, t4, 16, &e), 7);
    assert_int_not_equal(sess_tf_parse(7, t4, &v, pts, &n, &e), 0);    /* one point */
}

static void test_scene_text(void **st)
{
    (void)st;
    const char *base = "image 8 8\nvolume builtin:sphere\n  tf 0 0 0 0 0\n  tf 1 1 1 1 1\n"
                       "  step 0.1\nmesh builtin:cube\n  color 1 0 0";
    double p0[10] = { 0, 0, 0, 0, 0, 0.5, 1, 0, 0, 0.5 };
    const double *tf[1] = { p0 };
    int ntf[1] = { 2 };
    char *out;
    size_t len;
    mural_error e = { 0, "" };
    assert_int_equal(sess_scene_text(base, strlen(base), 1, ntf, tf, "eye 0 0 5\norbit y 0 0 1\n",
                                     &out, &len, &e), 0);
    assert_int_equal(strlen(out), len);
    assert_null(strstr(out, "tf 1 1 1 1 1"));
    assert_non_null(strstr(out, "volume builtin:sphere\n  tf 0 0 0 0 0\n  tf 0.5 1 0 0 0.5\n  step 0.1"));
    assert_non_null(strstr(out, "color 1 0 0\neye 0 0 5\n"));
    scene s;
    assert_int_equal(scene_parse(out, len, "t", &s, &e), 0);        /* still a scene */
    assert_true(s.cam.eye.z == 5 && s.nvolumes == 1 && s.nmeshes == 1);
    mem_free(out);
    ntf[0] = 0;                                                      /* nothing replaced */
    assert_int_equal(sess_scene_text(base, strlen(base), 1, ntf, tf, NULL, &out, &len, &e), 0);
    assert_non_null(strstr(out, "tf 1 1 1 1 1"));
    mem_free(out);
}

/* A kept job: same data -> reused (camera: not re-prepared; tf: re-prepared), other data or
 * share -> loaded anew.  Built-in volumes read no file: the counter stays. */
static void test_cache(void **st)
{
    (void)st;
    const char *t = "image 16 16\nvolume builtin:slab\n tf 0 0 0 0 0\n tf 1 1 1 1 1\n";
    scene a, b;
    mural_error e = { 0, "" };
    assert_int_equal(scene_parse(t, strlen(t), "a", &a, &e), 0);
    run_cache *k;
    assert_int_equal(run_cache_create(&k), 0);
    job_opts o;
    memset(&o, 0, sizeof o);
    o.threads = 1;
    job *j = NULL, *j2 = NULL;
    assert_int_equal(run_cache_find(k, &a, &o, NULL, 0, &j, &e), 0);
    assert_int_equal(run_cache_open(k, &a, &o, NULL, 0, &j, &e), 0);
    run_cache_release(k, j);                                         /* kept */
    b = a;
    b.cam.eye.x += 0.5f;
    assert_int_equal(run_cache_find(k, &b, &o, NULL, 0, &j2, &e), 1);
    assert_ptr_equal(j2, j);
    assert_true(job_scene(j2)->cam.eye.x == b.cam.eye.x);
    run_cache_stats s;
    run_cache_get_stats(k, &s);
    assert_true(s.loads == 1 && s.reuses == 1 && s.reprepares == 0 && s.data_bytes > 0);
    b.vol[0].tf.rgba[10][3] = 0.75f;                                 /* a tf change */
    assert_int_equal(run_cache_find(k, &b, &o, NULL, 0, &j2, &e), 1);
    run_cache_get_stats(k, &s);
    assert_true(s.reuses == 2 && s.reprepares == 1);
    assert_int_equal(run_cache_find(k, &b, &o, "x", 1, &j2, &e), 0);   /* another share */
    run_cache_get_stats(k, &s);
    assert_true(s.data_bytes == 0);
    assert_int_equal(run_cache_open(k, &b, &o, "x", 1, &j2, &e), 0);
    snprintf(b.vol[0].path, sizeof b.vol[0].path, "builtin:blobs8");  /* other data */
    job *j3;
    assert_int_equal(run_cache_find(k, &b, &o, "x", 1, &j3, &e), 0);
    run_cache_destroy(k);
    run_cache_release(NULL, NULL);
}

static void test_bytes_read(void **st)
{
    (void)st;
    char path[] = "/tmp/mural-test-session-XXXXXX";
    int fd = mkstemp(path);
    assert_true(fd >= 0);
    assert_int_equal(write(fd, "hello world", 11), 11);
    close(fd);
    uint64_t before = file_bytes_read();
    uint8_t *buf;
    size_t len;
    assert_int_equal(file_read_all(path, 1000, &buf, &len, NULL), 0);
    assert_true(file_bytes_read() - before == 11);
    mem_free(buf);
    unlink(path);
}

int main(int argc, char **argv)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_split), cmocka_unit_test(test_words),
        cmocka_unit_test(test_camera_tf), cmocka_unit_test(test_scene_text),
        cmocka_unit_test(test_cache), cmocka_unit_test(test_bytes_read),
    };
    if (argc > 1) cmocka_set_test_filter(argv[1]);
    return cmocka_run_group_tests_name("session", tests, NULL, NULL);
}
