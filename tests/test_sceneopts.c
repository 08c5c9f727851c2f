/* The scene options (tools/lib/sceneopts.h): each option's line, the values refused and what
 * the message says, and the lines applied to a scene file and to a built-in. */
#include "tools/lib/sceneopts.h"
#include "core/mem.h"
#include "render/scene/scenes.h"

#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

#include "tests/test_main.h"

static void test_lines(void **state)
{
    (void)state;
    static scene_opts so;
    memset(&so, 0, sizeof so);
    char why[160];
    assert_true(sceneopt_is("--size") && sceneopt_is("--set") && !sceneopt_is("--stats"));
    assert_int_equal(sceneopt_add(&so, "--size", "640x480", why, sizeof why), 0);
    assert_int_equal(sceneopt_add(&so, "--eye", "0,-2.5,1e-1", why, sizeof why), 0);
    assert_int_equal(sceneopt_add(&so, "--up", "0,0,1", why, sizeof why), 0);
    assert_int_equal(sceneopt_add(&so, "--fov", "30", why, sizeof why), 0);
    assert_int_equal(sceneopt_add(&so, "--set", "background=1,1,0.5", why, sizeof why), 0);
    assert_int_equal(sceneopt_add(&so, "--set", "mesh \"a,b.ply\"", why, sizeof why), 0);
    assert_string_equal(so.text, "image 640 480\neye 0 -2.5 1e-1\nup 0 0 1\nfov 30\n"
                                 "background 1 1 0.5\nmesh \"a,b.ply\"\n");
    assert_int_equal(so.n, 6);
    assert_string_equal(so.from[4], "--set 'background=1,1,0.5'");
    static const struct { const char *opt, *val, *why; } bad[] = {
        { "--size", "640", "expected WxH" }, { "--size", "0x10", "expected WxH" },
        { "--size", "40000x2", "expected WxH" }, { "--size", "20000x20000", "2^28" },
        { "--size", "64x48x", "expected WxH" }, { "--eye", "1,2", "expected X,Y,Z" },
        { "--eye", "1,2,3,", "expected X,Y,Z" }, { "--center", "nan,0,0", "expected X,Y,Z" },
        { "--up", "1;2;3", "expected X,Y,Z" }, { "--fov", "0", "0 < DEG < 180" },
        { "--fov", "180", "0 < DEG < 180" }, { "--fov", "30deg", "0 < DEG < 180" },
        { "--set", "", "expected a scene line" }, { "--set", "=1", "expected a scene line" },
        { "--set", "fov 3\nimage 1 1", "expected a scene line" },
    };
    for (size_t i = 0; i < sizeof bad / sizeof bad[0]; i++) {
        why[0] = '\0';
        if (sceneopt_add(&so, bad[i].opt, bad[i].val, why, sizeof why) != -1 ||
            !strstr(why, bad[i].why))
            fail_msg("%s '%s' accepted or said '%s'", bad[i].opt, bad[i].val, why);
    }
    assert_int_equal(so.n, 6);                            /* nothing added by the bad ones */
    for (int i = so.n; i < SCENEOPT_MAX_LINES; i++) assert_int_equal(sceneopt_line(&so, "fov 20", "x"), 0);
    assert_int_equal(sceneopt_line(&so, "fov 20", "x"), -1);
}

/* A scene file with the lines equals the file with them appended; an error in a line names
 * the option. */
static void test_load(void **state)
{
    (void)state;
    char dir[] = "/tmp/mural-sceneopts-XXXXXX";
    assert_non_null(mkdtemp(dir));
    char a[300], b[300];
    snprintf(a, sizeof a, "%s/a.scene", dir);
    snprintf(b, sizeof b, "%s/b.scene", dir);
    FILE *f = fopen(a, "w");
    assert_non_null(f);
    fputs("image 64 48\nvolume builtin:blobs\n tf 0 0 0 0 0\n tf 1 1 1 1 1", f);   /* no '\n' */
    fclose(f);
    f = fopen(b, "w");
    assert_non_null(f);
    fputs("image 64 48\nvolume builtin:blobs\n tf 0 0 0 0 0\n tf 1 1 1 1 1\nfov 25\n"
          "tf 0.2 1 0 0 0 0.8 0 0 1 1\nstep 0.01\n", f);
    fclose(f);
    static scene_opts so;
    memset(&so, 0, sizeof so);
    char why[160];
    assert_int_equal(sceneopt_add(&so, "--fov", "25", why, sizeof why), 0);
    assert_int_equal(sceneopt_add(&so, "--set", "tf 0.2 1 0 0 0 0.8 0 0 1 1", why, sizeof why), 0);
    assert_int_equal(sceneopt_line(&so, "step 0.01", "--step 0.01"), 0);
    static scene sa, sb;
    mural_error e = { 0 };
    assert_int_equal(sceneopt_load(&so, a, &sa, &e), 0);
    assert_int_equal(scene_load(b, &sb, &e), 0);
    assert_memory_equal(&sa, &sb, sizeof sa);
    assert_string_equal(sa.dir, dir);
    /* the run source gets the same text */
    run_source src;
    memset(&src, 0, sizeof src);
    char *text = mem_alloc(100);
    assert_non_null(text);
    snprintf(text, 100, "image 64 48\nvolume builtin:blobs\n tf 0 0 0 0 0\n tf 1 1 1 1 1");
    src.text = text;
    src.len = strlen(text);
    snprintf(src.name, sizeof src.name, "a.scene");
    assert_int_equal(sceneopt_source(&so, &src, &text, &e), 0);
    assert_string_equal(src.text, "image 64 48\nvolume builtin:blobs\n tf 0 0 0 0 0\n tf 1 1 1 1 1\n"
                                  "fov 25\ntf 0.2 1 0 0 0 0.8 0 0 1 1\nstep 0.01\n");
    mem_free(text);
    /* errors in the option lines name the option, errors in the file the file's line */
    assert_int_equal(sceneopt_line(&so, "color 1 1 1", "--set 'color 1 1 1'"), 0);
    assert_int_equal(sceneopt_load(&so, a, &sa, &e), MURAL_EFORMAT);
    assert_string_equal(e.msg, "--set 'color 1 1 1': expected a 'mesh PATH' line before, got color");
    f = fopen(b, "w");
    assert_non_null(f);
    fputs("image 64 48\nfov 200\n", f);
    fclose(f);
    assert_int_equal(sceneopt_load(&so, b, &sa, &e), MURAL_EINVAL);
    assert_non_null(strstr(e.msg, "b.scene:2: expected a field of view"));
    assert_int_equal(sceneopt_load(&so, "/no/such.scene", &sa, &e), MURAL_EIO);
    unlink(a);
    unlink(b);
    rmdir(dir);
}

/* A built-in with lines: the lines through scene_apply; the source carries them. */
static void test_builtin(void **state)
{
    (void)state;
    static scene_opts so;
    memset(&so, 0, sizeof so);
    char why[160];
    assert_int_equal(sceneopt_add(&so, "--size", "40x30", why, sizeof why), 0);
    assert_int_equal(sceneopt_add(&so, "--set", "shade on", why, sizeof why), 0);
    static scene s, ref;
    mural_error e = { 0 };
    assert_int_equal(sceneopt_load(&so, "volume", &s, &e), 0);
    assert_int_equal(scenes_get("volume", &ref), 0);
    assert_int_equal(s.width, 40);
    assert_int_equal(s.height, 30);
    assert_int_equal(s.vol[0].shade, 1);
    assert_memory_equal(&s.vol[0].tf, &ref.vol[0].tf, sizeof ref.vol[0].tf);
    run_source src;
    memset(&src, 0, sizeof src);
    snprintf(src.builtin, sizeof src.builtin, "volume");
    char *text = NULL;
    assert_int_equal(sceneopt_source(&so, &src, &text, &e), 0);
    assert_string_equal(src.text, "image 40 30\nshade on\n");
    mem_free(text);
    assert_int_equal(sceneopt_add(&so, "--set", "tf 0.5 1 1 1 1", why, sizeof why), 0);
    assert_int_equal(sceneopt_load(&so, "volume", &s, &e), MURAL_EFORMAT);
    assert_non_null(strstr(e.msg, "--set 'tf 0.5 1 1 1 1': expected at least 2 'tf' points"));
}

int main(int argc, char **argv)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_lines),
        cmocka_unit_test(test_load),
        cmocka_unit_test(test_builtin),
    };
    if (argc > 1) cmocka_set_test_filter(argv[1]);
    return cmocka_run_group_tests_name("sceneopts", tests, NULL, NULL);
}
