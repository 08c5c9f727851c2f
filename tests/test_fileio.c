/* Tests for whole-file reads (core/fileio.h). */
#include "core/fileio.h"
#include "core/mem.h"

#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

#include "tests/test_main.h"

static void test_read_all(void **state)
{
    (void)state;
    char path[] = "/tmp/mural-fileio-XXXXXX";
    int fd = mkstemp(path);
    assert_true(fd >= 0);
    const char text[] = "line one\nline two\n";
    assert_int_equal(write(fd, text, sizeof text - 1), (ssize_t)(sizeof text - 1));
    close(fd);
    uint8_t *b;
    size_t n;
    mural_error e = { 0, "" };
    assert_int_equal(file_read_all(path, 1024, &b, &n, &e), 0);
    assert_int_equal(n, sizeof text - 1);
    assert_memory_equal(b, text, n);
    assert_int_equal(b[n], 0);                         /* NUL after the end */
    mem_free(b);
    assert_int_equal(file_read_all(path, 5, &b, &n, &e), MURAL_ERANGE);
    assert_null(b);
    assert_non_null(strstr(e.msg, path));
    mem_fail_after(0);
    assert_int_equal(file_read_all(path, 1024, &b, &n, &e), MURAL_ENOMEM);
    mem_fail_after(-1);
    unlink(path);
    assert_int_equal(file_read_all(path, 1024, &b, &n, &e), MURAL_ENOENT);
    assert_int_equal(file_read_all("/tmp", 1024, &b, &n, &e), MURAL_EIO);
    assert_int_equal(file_read_all("/dev/null", 1024, &b, &n, &e), 0);   /* not a regular file */
    assert_int_equal(n, 0);
    mem_free(b);
}

/* Suffixes pick formats: case-insensitive on the path, the whole suffix, not a prefix. */
static void test_has_suffix(void **state)
{
    (void)state;
    assert_true(file_has_suffix("a/b.ply", ".ply"));
    assert_true(file_has_suffix("B.PLY", ".ply"));
    assert_true(file_has_suffix(".obj", ".obj"));
    assert_false(file_has_suffix("b.ply.gz", ".ply"));
    assert_false(file_has_suffix("ply", ".ply"));
    assert_false(file_has_suffix("", ".ply"));
    assert_false(file_has_suffix("x.plz", ".ply"));
}

int main(int argc, char **argv)
{
    const struct CMUnitTest tests[] = { cmocka_unit_test(test_read_all),
                                        cmocka_unit_test(test_has_suffix) };
    if (argc > 1) cmocka_set_test_filter(argv[1]);
    return cmocka_run_group_tests_name("fileio", tests, NULL, NULL);
}
