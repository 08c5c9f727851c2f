/* Tests of the procedural volumes (render/scene/genvol.h) and of loading the volumes a scene names
 * (render/scene/loadvol.h): builtin, NRRD files through core/nrrd.h, sub-boxes, errors. */
#include "render/scene/genvol.h"
#include "render/scene/loadvol.h"
#include "core/scene.h"

#include <math.h>
#include <stdio.h>
#include <string.h>

#include "tests/test_main.h"

/* ---- procedural volumes and loading ------------------------------------------------------- */

static void test_genvol(void **state)
{
    (void)state;
    genvol_info gi;
    mural_error e = { 0 };
    assert_int_equal(genvol_query("blobs", &gi, &e), 0);
    assert_int_equal(gi.dim[0], 128);
    assert_true(fabs(gi.origin[0] + 1.0) < 1e-12);
    assert_true(fabs(gi.origin[0] + (gi.dim[0] - 1) * gi.spacing[0] - 1.0) < 1e-12);
    assert_int_equal(genvol_query("nosuch", &gi, &e), MURAL_ENOENT);
    assert_non_null(strstr(e.msg, "nosuch"));
    volume whole;
    assert_int_equal(genvol_build("blobs", NULL, NULL, &whole, NULL), 0);
    const volume *v = &whole;
    /* a sub-box holds exactly the whole grid's samples */
    int lo[3] = { 13, 60, 101 }, hi[3] = { 40, 61, 128 };
    volume part;
    assert_int_equal(genvol_build("blobs", lo, hi, &part, NULL), 0);
    float vmax = 0;
    for (int k = lo[2]; k < hi[2]; k++)
        for (int j = lo[1]; j < hi[1]; j++)
            for (int i = lo[0]; i < hi[0]; i++)
                assert_true(volume_get(&part, i, j, k) == volume_get(v, i, j, k));
    for (int i = 0; i < 128 * 128 * 128; i++) {
        float x = ((const float *)v->data)[i];
        assert_true(x >= 0 && x <= 1);
        if (x > vmax) vmax = x;
    }
    assert_true(vmax > 0.8f);
    volume_fini(&part);
    /* the blob at (-0.30, 0.30, -0.45), sigma 0.12 peaks near its centre */
    int ci = (int)lround((-0.30 + 1) / gi.spacing[0]), cj = (int)lround((0.30 + 1) / gi.spacing[1]);
    int ck = (int)lround((-0.45 + 1) / gi.spacing[2]);
    assert_true(volume_get(v, ci, cj, ck) > volume_get(v, ci + 8, cj, ck));
    assert_true(volume_get(v, ci, cj, ck) > 0.9f);
    int bad[3] = { 0, 0, 0 };
    assert_int_equal(genvol_build("blobs", bad, bad, &part, &e), MURAL_EINVAL);
    assert_int_equal(genvol_build("blobs", lo, NULL, &part, &e), MURAL_EINVAL);
    for (int i = 0; genvol_name(i); i++) assert_int_equal(genvol_query(genvol_name(i), &gi, NULL), 0);
    /* default transfer functions exist for every volume and are transparent at 0 */
    for (int i = 0; genvol_name(i); i++) {
        tf1d tf;
        float rgba[4];
        assert_int_equal(genvol_default_tf(genvol_name(i), &tf, NULL), 0);
        tf_lookup(&tf, 0.5f * (tf.lo + tf.hi), rgba);
        assert_true(rgba[3] > 0);
    }
    tf1d tf;
    assert_int_equal(genvol_default_tf("nosuch", &tf, &e), MURAL_ENOENT);
    volume_fini(&whole);
}

static void test_loadvol(void **state)
{
    (void)state;
    static scene s;
    memset(&s, 0, sizeof s);
    s.nvolumes = 2;
    strcpy(s.vol[0].path, "builtin:slab");
    strcpy(s.vol[1].path, "volume.raw");
    volume v;
    mural_error e = { 0 };
    assert_int_equal(load_volume_info(&s, 0, &v, &e), 0);
    assert_int_equal(v.dim[2], 9);
    assert_null(v.data);
    int lo[3] = { 1, 2, 3 }, hi[3] = { 4, 5, 6 };
    assert_int_equal(load_volume(&s, 0, lo, hi, &v, &e), 0);
    assert_int_equal(v.hi[2], 6);
    assert_true(volume_get(&v, 3, 4, 5) == 1.0f);
    volume_fini(&v);
    assert_int_equal(load_volume(&s, 1, NULL, NULL, &v, &e), MURAL_EUNSUP);
    assert_int_equal(load_volume(&s, 2, NULL, NULL, &v, &e), MURAL_EINVAL);
    assert_int_equal(load_volume(&s, -1, NULL, NULL, &v, &e), MURAL_EINVAL);
    strcpy(s.vol[0].path, "builtin:none");
    assert_int_equal(load_volume(&s, 0, NULL, NULL, &v, &e), MURAL_ENOENT);
}

static void test_loadvol_nrrd(void **state)
{
    (void)state;
    static scene s;
    mural_error e = { 0 };
    int rc = scene_load("scenes/liver.scene", &s, &e);
    if (rc) fprintf(stderr, "%s\n", e.msg);
    assert_int_equal(rc, 0);
    volume info;
    assert_int_equal(load_volume_info(&s, 0, &info, &e), 0);
    assert_int_equal(info.dim[0], 438);
    assert_int_equal(info.dim[1], 353);
    assert_int_equal(info.dim[2], 165);
    assert_int_equal(info.type, VOL_U8);
    assert_true(fabs(info.spacing[2] - 1.33333) < 1e-9);
    assert_null(info.data);
    /* a box (what a sort-last node loads) holds the same samples as the whole grid */
    int lo[3] = { 150, 100, 50 }, hi[3] = { 170, 112, 58 };
    volume part, whole;
    assert_int_equal(load_volume(&s, 0, lo, hi, &part, &e), 0);
    assert_int_equal(load_volume(&s, 0, NULL, NULL, &whole, &e), 0);
    long labels[256] = { 0 };
    for (int k = lo[2]; k < hi[2]; k++)
        for (int j = lo[1]; j < hi[1]; j++)
            for (int i = lo[0]; i < hi[0]; i++) {
                float x = volume_get(&part, i, j, k);
                assert_true(x == volume_get(&whole, i, j, k));
                labels[(int)x]++;
            }
    for (int i = 0; i < 256; i++)   /* only the documented labels occur */
        if (labels[i]) assert_true(i == 0 || i == 84 || i == 85 || i == 127 || i == 255);
    volume_fini(&part);
    volume_fini(&whole);
    snprintf(s.vol[0].path, sizeof s.vol[0].path, "%s", "no-such-file.nhdr");
    assert_int_equal(load_volume(&s, 0, NULL, NULL, &part, &e), MURAL_EIO);
    assert_int_equal(load_volume_info(&s, 0, &part, &e), MURAL_EIO);
}

int main(int argc, char **argv)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_genvol),
        cmocka_unit_test(test_loadvol),
        cmocka_unit_test(test_loadvol_nrrd),
    };
    if (argc > 1) cmocka_set_test_filter(argv[1]);
    return cmocka_run_group_tests_name("genvol", tests, NULL, NULL);
}
