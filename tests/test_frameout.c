/* Tests for frame file names (tools/lib/frameout.h). */
#include "tools/lib/frameout.h"

#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <unistd.h>

#include "tests/test_main.h"

static void test_patterns(void **state)
{
    (void)state;
    char b[64];
    mural_error e = { 0 };
    assert_int_equal(frameout_path("f/%04d.png", 7, b, sizeof b, &e), 0);
    assert_string_equal(b, "f/0007.png");
    assert_int_equal(frameout_path("x%d-100%%.ppm", 123, b, sizeof b, &e), 0);
    assert_string_equal(b, "x123-100%.ppm");
    assert_int_equal(frameout_path("%5d", 42, b, sizeof b, &e), 0);
    assert_string_equal(b, "   42");
    assert_int_equal(frameout_check("plain.png", 1, &e), 0);
    assert_int_equal(frameout_check("plain.png", 0, &e), MURAL_EINVAL);
    assert_int_equal(frameout_check("%s.png", 0, &e), MURAL_EINVAL);
    assert_int_equal(frameout_check("%d%d.png", 0, &e), MURAL_EINVAL);
    assert_int_equal(frameout_check("%n.png", 0, &e), MURAL_EINVAL);
    assert_int_equal(frameout_check("%099d.png", 0, &e), MURAL_EINVAL);
    assert_int_equal(frameout_check("", 1, &e), MURAL_EINVAL);
    assert_int_equal(frameout_path("%s", 1, b, sizeof b, &e), MURAL_EINVAL);
    assert_int_equal(frameout_path("abcdefgh%019d", 1, b, 16, &e), MURAL_ERANGE);
}

static void test_mkdirs(void **state)
{
    (void)state;
    char dir[] = "/tmp/mural-frameout-XXXXXX";
    assert_non_null(mkdtemp(dir));
    char path[256];
    snprintf(path, sizeof path, "%s/a/b/0001.png", dir);
    assert_int_equal(frameout_mkdirs(path, NULL), 0);
    struct stat st;
    snprintf(path, sizeof path, "%s/a/b", dir);
    assert_int_equal(stat(path, &st), 0);
    assert_true(S_ISDIR(st.st_mode));
    assert_int_equal(frameout_mkdirs("nofolder.png", NULL), 0);
    rmdir(path);
    snprintf(path, sizeof path, "%s/a", dir);
    rmdir(path);
    rmdir(dir);
}

/* What the programs check of -o before any work: the name, the type, the folder; nothing is
 * created. */
static void test_check_output(void **state)
{
    (void)state;
    char dir[] = "/tmp/mural-frameout-XXXXXX";
    assert_non_null(mkdtemp(dir));
    char path[512], file[300];
    mural_error e = { 0 };
    snprintf(path, sizeof path, "%s/new/deeper/%%04d.png", dir);
    assert_int_equal(frameout_check_output(path, 0, &e), 0);
    snprintf(path, sizeof path, "%s/new/%%04d/f.ppm", dir);     /* a folder per frame */
    assert_int_equal(frameout_check_output(path, 0, &e), 0);
    assert_int_equal(frameout_check_output("x.png", 1, &e), 0);
    assert_int_equal(frameout_check_output("x.png", 0, &e), MURAL_EINVAL);
    snprintf(path, sizeof path, "%s/new/%%04d.jpg", dir);
    assert_int_equal(frameout_check_output(path, 0, &e), MURAL_EUNSUP);
    assert_non_null(strstr(e.msg, "expected .png or .ppm"));
    snprintf(path, sizeof path, "%s/new/%%d_%%d.png", dir);
    assert_int_equal(frameout_check_output(path, 0, &e), MURAL_EINVAL);
    snprintf(file, sizeof file, "%s/file", dir);
    FILE *f = fopen(file, "w");
    assert_non_null(f);
    fclose(f);
    snprintf(path, sizeof path, "%s/sub/%%04d.png", file);
    assert_int_equal(frameout_check_output(path, 0, &e), MURAL_EIO);
    assert_non_null(strstr(e.msg, "is not a folder"));
    snprintf(path, sizeof path, "%s/new", dir);
    struct stat st;
    assert_int_not_equal(stat(path, &st), 0);                  /* nothing was made */
    unlink(file);
    rmdir(dir);
}

int main(int argc, char **argv)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_patterns),
        cmocka_unit_test(test_mkdirs),
        cmocka_unit_test(test_check_output),
    };
    if (argc > 1) cmocka_set_test_filter(argv[1]);
    return cmocka_run_group_tests_name("frameout", tests, NULL, NULL);
}
