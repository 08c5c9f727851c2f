/* Tests of image comparison (tools/lib/imgdiff.c) and image files by extension
 * (tools/lib/imgfile.c).  Expected statistics are worked out by hand from the planted
 * differences. */
#include "tools/lib/imgdiff.h"
#include "tools/lib/imgfile.h"

#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <dirent.h>
#include <string.h>
#include <unistd.h>

#include "tests/test_main.h"

static void test_stats(void **state)
{
    (void)state;
    image a, b;
    assert_int_equal(image_init(&a, 10, 10, IMG_RGBA8), 0);
    assert_int_equal(image_init(&b, 10, 10, IMG_RGBA8), 0);
    imgdiff_stats st;
    mural_error e = { 0 };
    assert_int_equal(imgdiff_compare(&a, &b, 0, &st, &e), 0);
    assert_true(st.rmse == 0 && isinf(st.psnr) && st.max_abs == 0 && st.ndiff == 0);
    assert_int_equal(st.npixels, 100);
    b.rgba8[4 * 7 + 1] = 10;          /* pixel 7, green +10 */
    b.rgba8[4 * 55 + 3] = 3;          /* pixel 55, alpha +3 */
    a.rgba8[4 * 90] = 2;              /* pixel 90, red -2 */
    assert_int_equal(imgdiff_compare(&a, &b, 3, &st, &e), 0);
    double rmse = sqrt((100.0 + 9.0 + 4.0) / 400.0);
    assert_true(fabs(st.rmse - rmse) < 1e-12);
    assert_true(fabs(st.psnr - 20 * log10(255 / rmse)) < 1e-9);
    assert_int_equal(st.max_abs, 10);
    assert_int_equal(st.ndiff, 3);
    assert_int_equal(st.nwithin, 99);
    image h;
    assert_int_equal(imgdiff_heatmap(&a, &b, &h, &e), 0);
    assert_int_equal(h.rgba8[0] | h.rgba8[1] | h.rgba8[2], 0);
    assert_int_equal(h.rgba8[3], 255);
    assert_true(h.rgba8[4 * 7] + h.rgba8[4 * 7 + 1] + h.rgba8[4 * 7 + 2] > 0);
    assert_true(h.rgba8[4 * 90] + h.rgba8[4 * 90 + 1] + h.rgba8[4 * 90 + 2] > 0);
    image_fini(&h);
    image c;
    assert_int_equal(image_init(&c, 10, 11, IMG_RGBA8), 0);
    assert_int_equal(imgdiff_compare(&a, &c, 0, &st, &e), MURAL_EINVAL);
    assert_non_null(strstr(e.msg, "10x11"));
    image d;
    assert_int_equal(image_init(&d, 10, 10, IMG_DEPTH), 0);
    assert_int_equal(imgdiff_compare(&a, &d, 0, &st, &e), MURAL_EINVAL);
    image_fini(&a);
    image_fini(&b);
    image_fini(&c);
    image_fini(&d);
}

static void write_bytes(const char *path, const char *bytes, size_t n)
{
    FILE *f = fopen(path, "wb");
    assert_non_null(f);
    assert_int_equal(fwrite(bytes, 1, n, f), n);
    fclose(f);
}

static void test_files(void **state)
{
    (void)state;
    char dir[] = "/tmp/mural-imgdiff-XXXXXX", path[128];
    assert_non_null(mkdtemp(dir));
    image a, b;
    mural_error e = { 0 };
    assert_int_equal(image_init(&a, 3, 2, IMG_RGBA8), 0);
    for (int i = 0; i < 24; i++) a.rgba8[i] = (uint8_t)(i * 10);
    for (int i = 0; i < 6; i++) a.rgba8[4 * i + 3] = 255;     /* PPM has no alpha */
    snprintf(path, sizeof path, "%s/a.ppm", dir);
    assert_int_equal(imgfile_write(path, &a, &e), 0);
    assert_int_equal(imgfile_read(path, &b, &e), 0);
    assert_int_equal(b.width, 3);
    assert_int_equal(b.height, 2);
    assert_memory_equal(a.rgba8, b.rgba8, 24);
    image_fini(&b);
    /* written under a temporary name and renamed: over an old file, and nothing else left */
    a.rgba8[0] = 77;
    assert_int_equal(imgfile_write(path, &a, &e), 0);
    assert_int_equal(imgfile_read(path, &b, &e), 0);
    assert_int_equal(b.rgba8[0], 77);
    image_fini(&b);
    DIR *d = opendir(dir);
    assert_non_null(d);
    int entries = 0;
    for (struct dirent *de; (de = readdir(d));) entries += de->d_name[0] != '.' || strstr(de->d_name, ".part");
    closedir(d);
    assert_int_equal(entries, 1);
    snprintf(path, sizeof path, "%s/no/such/dir.png", dir);
    assert_int_equal(imgfile_write(path, &a, &e), MURAL_EIO);
    snprintf(path, sizeof path, "%s/a.ppm", dir);
    unlink(path);
    snprintf(path, sizeof path, "%s/a.tif", dir);
    assert_int_equal(imgfile_write(path, &a, &e), MURAL_EUNSUP);
    assert_int_equal(imgfile_read(path, &b, &e), MURAL_EUNSUP);
    snprintf(path, sizeof path, "%s/missing.ppm", dir);
    assert_int_equal(imgfile_read(path, &b, &e), MURAL_EIO);
    snprintf(path, sizeof path, "%s/bad.ppm", dir);
    write_bytes(path, "P3\n1 1\n255\n0 0 0\n", 17);
    assert_int_equal(imgfile_read(path, &b, &e), MURAL_EFORMAT);
    write_bytes(path, "P6\n2 2\n255\nabcdef", 17);
    assert_int_equal(imgfile_read(path, &b, &e), MURAL_ETRUNC);
    write_bytes(path, "P6\n99999999 99999999\n255\n", 25);
    assert_int_equal(imgfile_read(path, &b, &e), MURAL_ERANGE);
    unlink(path);
    rmdir(dir);
    image_fini(&a);
}

int main(int argc, char **argv)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_stats),
        cmocka_unit_test(test_files),
    };
    if (argc > 1) cmocka_set_test_filter(argv[1]);
    return cmocka_run_group_tests_name("imgdiff", tests, NULL, NULL);
}
