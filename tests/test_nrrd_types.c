/* Tests for the NRRD sample types beyond uint8/uint16/float (core/sample.h, core/nrrd.h):
 * int8, int16, uint32, int32 and double, each written here byte by byte in both byte orders,
 * raw and gzip (a detached gzip data file written with zlib), loaded whole and as sub-boxes;
 * every value must come back exactly as the float the documentation promises (the type's
 * value, rounded to float for large 32-bit integers and doubles), and the header limits
 * must account for the wider of the stored and the loaded sample. */
#include "core/err.h"
#include "core/mem.h"
#include "core/nrrd.h"
#include "core/sample.h"
#include "core/volume.h"

#include <float.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>
#include <zlib.h>

#include "tests/test_main.h"

enum { NX = 7, NY = 5, NZ = 4 };
static char dir[64];

static int setup(void **state)
{
    (void)state;
    strcpy(dir, "/tmp/mural_nrrdt_XXXXXX");
    return mkdtemp(dir) ? 0 : -1;
}

static int teardown(void **state)
{
    (void)state;
    char cmd[128];
    snprintf(cmd, sizeof cmd, "rm -rf '%s'", dir);
    return system(cmd) == 0 ? 0 : -1;
}

/* The value stored at (i,j,k) for type t: negative ones for signed types, the extremes of
 * the type at two corners, and for the 32-bit / double types values float must round. */
static double value(sample_type t, int i, int j, int k)
{
    int n = i + NX * (j + NY * k);
    if (n == 0) {
        switch (t) {
        case SMP_I8: return -128;
        case SMP_I16: return -32768;
        case SMP_I32: return -2147483648.0;
        case SMP_U32: return 4294967295.0;
        case SMP_F64: return 1e300;           /* beyond float: +inf */
        default: return 0;
        }
    }
    if (n == 1) {
        switch (t) {
        case SMP_I8: return 127;
        case SMP_I16: return 32767;
        case SMP_I32: return 16777217;        /* 2^24 + 1: rounds to 2^24 */
        case SMP_U32: return 16777219;        /* rounds to 2^24 + 4 */
        case SMP_F64: return 0.1;             /* rounds to the float nearest 0.1 */
        default: return 1;
        }
    }
    double v = (double)(n * 3 % 101);
    if (t == SMP_I8 || t == SMP_I16 || t == SMP_I32) v -= 50;
    if (t == SMP_I16) v *= 300;
    if (t == SMP_F64) v = v / 4 - 3.5;
    return v;
}

/* The float a load must give for value v of type t. */
static float expect(sample_type t, double v)
{
    if (t == SMP_F64 && v > FLT_MAX) return INFINITY;
    return (float)v;
}

static void encode(sample_type t, double v, int big, unsigned char *out)
{
    unsigned char b[8];
    size_t es = sample_size(t);
    switch (t) {
    case SMP_I8: { int8_t x = (int8_t)v; memcpy(b, &x, 1); break; }
    case SMP_I16: { int16_t x = (int16_t)v; memcpy(b, &x, 2); break; }
    case SMP_U32: { uint32_t x = (uint32_t)v; memcpy(b, &x, 4); break; }
    case SMP_I32: { int32_t x = (int32_t)v; memcpy(b, &x, 4); break; }
    case SMP_F64: memcpy(b, &v, 8); break;
    default: fail();
    }
    const uint16_t one = 1;
    unsigned char h[2];
    memcpy(h, &one, 2);
    int host_big = h[0] == 0;
    for (size_t i = 0; i < es; i++) out[i] = big == host_big ? b[i] : b[es - 1 - i];
}

static const char *path(const char *name)
{
    static char buf[2][256];
    static int n;
    n ^= 1;
    snprintf(buf[n], sizeof buf[n], "%s/%s", dir, name);
    return buf[n];
}

/* Writes a volume of type t: an attached raw .nrrd, or a .nhdr with a gzip data file. */
static void write_vol(const char *file, sample_type t, int big, int gzip)
{
    size_t es = sample_size(t), n = (size_t)NX * NY * NZ;
    unsigned char *d = mem_alloc(n * es);
    assert_non_null(d);
    for (int k = 0; k < NZ; k++)
        for (int j = 0; j < NY; j++)
            for (int i = 0; i < NX; i++)
                encode(t, value(t, i, j, k), big, d + es * (size_t)(i + NX * (j + NY * k)));
    FILE *f = fopen(path(file), "wb");
    assert_non_null(f);
    fprintf(f, "NRRD0004\ntype: %s\ndimension: 3\nsizes: %d %d %d\nspacings: 1 2 0.5\n"
            "endian: %s\nencoding: %s\n", sample_name(t), NX, NY, NZ, big ? "big" : "little",
            gzip ? "gzip" : "raw");
    if (gzip) {
        fprintf(f, "data file: %s.gz\n", file);
        char gz[300];
        snprintf(gz, sizeof gz, "%s.gz", path(file));
        gzFile z = gzopen(gz, "wb");
        assert_non_null(z);
        assert_int_equal(gzwrite(z, d, (unsigned)(n * es)), (int)(n * es));
        assert_int_equal(gzclose(z), Z_OK);
    } else {
        fprintf(f, "\n");
        assert_int_equal(fwrite(d, 1, n * es, f), n * es);
    }
    assert_int_equal(fclose(f), 0);
    mem_free(d);
}

static void check_box(const char *file, sample_type t, const int lo[3], const int hi[3])
{
    volume v;
    mural_error e = { 0 };
    int rc = nrrd_load_box(path(file), lo, hi, &v, &e);
    if (rc) print_message("%s\n", e.msg);
    assert_int_equal(rc, 0);
    assert_int_equal(v.type, VOL_F32);
    assert_true(v.spacing[1] == 2.0 && v.spacing[2] == 0.5);
    for (int k = lo[2]; k < hi[2]; k++)
        for (int j = lo[1]; j < hi[1]; j++)
            for (int i = lo[0]; i < hi[0]; i++) {
                float want = expect(t, value(t, i, j, k)), got = volume_get(&v, i, j, k);
                if (!(got == want)) {
                    print_message("%s (%d,%d,%d): got %.9g, want %.9g\n", sample_name(t), i, j,
                                  k, (double)got, (double)want);
                    fail();
                }
            }
    volume_fini(&v);
}

static void test_types(void **state)
{
    (void)state;
    const sample_type types[] = { SMP_I8, SMP_I16, SMP_U32, SMP_I32, SMP_F64 };
    const int whole_lo[3] = { 0, 0, 0 }, whole_hi[3] = { NX, NY, NZ };
    const int boxes[][6] = { { 1, 1, 1, 5, 4, 3 }, { 0, 2, 0, NX, 3, NZ }, { 3, 0, 2, 4, NY, 4 },
                             { 0, 0, 1, NX, NY, 2 } };
    for (size_t ti = 0; ti < sizeof types / sizeof types[0]; ti++)
        for (int big = 0; big < 2; big++)
            for (int gz = 0; gz < 2; gz++) {
                const char *f = gz ? "v.nhdr" : "v.nrrd";
                write_vol(f, types[ti], big, gz);
                nrrd_info in;
                mural_error e = { 0 };
                assert_int_equal(nrrd_read_header(path(f), &in, &e), 0);
                assert_int_equal(in.stored, types[ti]);
                assert_int_equal(in.type, VOL_F32);
                check_box(f, types[ti], whole_lo, whole_hi);
                for (size_t b = 0; b < sizeof boxes / sizeof boxes[0]; b++)
                    check_box(f, types[ti], boxes[b], boxes[b] + 3);
            }
}

/* int16 is the CT type: spot-check the exact values of the documented conversion. */
static void test_convert(void **state)
{
    (void)state;
    unsigned char buf[32];
    int16_t s[4] = { -32768, -1, 0, 32767 };
    memcpy(buf, s, sizeof s);
    const uint16_t one = 1;
    unsigned char h[2];
    memcpy(h, &one, 2);
    sample_convert(buf, 4, SMP_I16, h[0] == 0);
    float f[4];
    memcpy(f, buf, sizeof f);
    assert_true(f[0] == -32768.0f && f[1] == -1.0f && f[2] == 0.0f && f[3] == 32767.0f);
    double d[3] = { NAN, -1e300, 2.5 };
    memcpy(buf, d, sizeof d);
    sample_convert(buf, 3, SMP_F64, h[0] == 0);
    memcpy(f, buf, 3 * sizeof *f);
    assert_true(isnan(f[0]) && isinf(f[1]) && f[1] < 0 && f[2] == 2.5f);
    assert_int_equal(sample_vol_type(SMP_U8), VOL_U8);
    assert_int_equal(sample_vol_type(SMP_U16), VOL_U16);
    assert_int_equal(sample_vol_type(SMP_I8), VOL_F32);
    assert_int_equal(sample_size(SMP_F64), 8);
    assert_int_equal(sample_size(SMP_NONE), 0);
}

/* The limit counts the wider of stored and loaded samples: 2048 x 2048 x 1024 int16 is
 * 8 GiB stored, 16 GiB as float (accepted: exactly the limit); x 2048 is 16 GiB stored but
 * 32 GiB as float: refused. */
static void test_limits(void **state)
{
    (void)state;
    nrrd_info in;
    mural_error e = { 0 };
    const char *ok = "NRRD0004\ntype: int16\ndimension: 3\nsizes: 2048 2048 1024\n"
                     "endian: little\nencoding: raw\n";
    assert_int_equal(nrrd_parse_header(ok, strlen(ok), "t.nhdr", &in, &e), 0);
    const char *big = "NRRD0004\ntype: int16\ndimension: 3\nsizes: 2048 2048 2048\n"
                      "endian: little\nencoding: raw\n";
    assert_int_equal(nrrd_parse_header(big, strlen(big), "t.nhdr", &in, &e), MURAL_ERANGE);
    assert_non_null(strstr(e.msg, "t.nhdr:4:"));
    const char *dbl = "NRRD0004\ntype: double\ndimension: 3\nsizes: 2048 2048 512\n"
                      "endian: little\nencoding: raw\n";
    assert_int_equal(nrrd_parse_header(dbl, strlen(dbl), "t.nhdr", &in, &e), 0);
    const char *dbl2 = "NRRD0004\ntype: double\ndimension: 3\nsizes: 2048 2048 1024\n"
                       "endian: little\nencoding: raw\n";
    assert_int_equal(nrrd_parse_header(dbl2, strlen(dbl2), "t.nhdr", &in, &e), MURAL_ERANGE);
    /* a double box whose file is short: ETRUNC before allocating */
    write_vol("d.nrrd", SMP_F64, 0, 0);
    FILE *f = fopen(path("d.nrrd"), "r+b");
    assert_non_null(f);
    assert_int_equal(ftruncate(fileno(f), 150), 0);
    fclose(f);
    volume v;
    assert_int_equal(nrrd_load(path("d.nrrd"), &v, &e), MURAL_ETRUNC);
    assert_null(v.data);
}

/* Every allocation failing in turn while loading a double volume: an error, never a leak
 * or a crash (the widened read buffer is the extra allocation). */
static void test_alloc_failure(void **state)
{
    (void)state;
    write_vol("a.nrrd", SMP_F64, 1, 0);
    int ok = 0;
    for (long k = 0; k < 8 && !ok; k++) {
        volume v;
        mural_error e = { 0 };
        mem_fail_after(k);
        int rc = nrrd_load(path("a.nrrd"), &v, &e);
        mem_fail_after(-1);
        if (rc == 0) {
            ok = 1;
            assert_true(volume_get(&v, 2, 0, 0) == expect(SMP_F64, value(SMP_F64, 2, 0, 0)));
            volume_fini(&v);
        } else {
            assert_int_equal(rc, MURAL_ENOMEM);
            assert_null(v.data);
        }
    }
    assert_true(ok);
}

int main(int argc, char **argv)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_types),
        cmocka_unit_test(test_convert),
        cmocka_unit_test(test_limits),
        cmocka_unit_test(test_alloc_failure),
    };
    if (argc > 1) cmocka_set_test_filter(argv[1]);
    return cmocka_run_group_tests_name("nrrd_types", tests, setup, teardown);
}
