/* Tests for core/nrrd.h: the real liver data set (header, label histogram, sub-box equals
 * the same region of the whole load, bytes equal an independent zlib gzread of the data
 * file), committed fixtures (attached raw, detached big-endian with line/byte skip), files
 * written here byte by byte (gzip, big-endian float, space directions), nrrd_write round
 * trips, and malformed input rejected with the right code. */
#include "core/err.h"
#include "core/mem.h"
#include "core/nrrd.h"
#include "core/volume.h"

#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>
#include <zlib.h>

#include "tests/test_main.h"

#define LIVER "tests/data/liver.nhdr"
#define LIVER_RAW "tests/data/cgal_liver_labels_438x353x165_uint8.raw.gz"
#define FIX "tests/data/fixtures/nrrd/"

static char tmpdir[64];

static int setup(void **state)
{
    (void)state;
    strcpy(tmpdir, "/tmp/mural_nrrd_XXXXXX");
    return mkdtemp(tmpdir) ? 0 : -1;
}

static int teardown(void **state)
{
    (void)state;
    char cmd[128];
    snprintf(cmd, sizeof cmd, "rm -rf '%s'", tmpdir);
    return system(cmd) == 0 ? 0 : -1;
}

static const char *tmp(const char *name)
{
    static char buf[4][256];
    static int i;
    i = (i + 1) % 4;
    snprintf(buf[i], sizeof buf[i], "%s/%s", tmpdir, name);
    return buf[i];
}

static void put(const char *path, const void *a, size_t na, const void *b, size_t nb)
{
    FILE *f = fopen(path, "wb");
    assert_non_null(f);
    assert_int_equal(fwrite(a, 1, na, f), na);
    if (nb) assert_int_equal(fwrite(b, 1, nb, f), nb);
    assert_int_equal(fclose(f), 0);
}

static void put_text(const char *path, const char *text) { put(path, text, strlen(text), NULL, 0); }

/* ---- real data ---- */

static void test_liver_header(void **state)
{
    (void)state;
    nrrd_info in;
    mural_error e = { 0 };
    assert_int_equal(nrrd_read_header(LIVER, &in, &e), 0);
    assert_int_equal(in.dim[0], 438);
    assert_int_equal(in.dim[1], 353);
    assert_int_equal(in.dim[2], 165);
    assert_int_equal(in.type, VOL_U8);
    assert_int_equal(in.gzip, 1);
    assert_int_equal(in.version, 4);
    assert_string_equal(in.data_file, "cgal_liver_labels_438x353x165_uint8.raw.gz");
    assert_true(fabs(in.spacing[0] - 0.617188) < 1e-9);
    assert_true(fabs(in.spacing[1] - 0.617188) < 1e-9);
    assert_true(fabs(in.spacing[2] - 1.33333) < 1e-9);
}

static void test_liver_whole(void **state)
{
    (void)state;
    volume v;
    mural_error e = { 0 };
    assert_int_equal(nrrd_load(LIVER, &v, &e), 0);
    assert_int_equal(volume_bytes(&v), 438 * 353 * 165);
    long hist[256] = { 0 };
    const unsigned char *p = v.data;
    for (size_t i = 0; i < volume_bytes(&v); i++) hist[p[i]]++;
    for (int i = 0; i < 256; i++) {
        int label = i == 0 || i == 84 || i == 85 || i == 127 || i == 255;
        if (label) assert_true(hist[i] > 0);
        else assert_int_equal(hist[i], 0);
    }
    /* Independent decode of the data file with zlib's gz* interface. */
    gzFile g = gzopen(LIVER_RAW, "rb");
    assert_non_null(g);
    unsigned char *ref = malloc(volume_bytes(&v) + 1);
    assert_non_null(ref);
    assert_int_equal(gzread(g, ref, (unsigned)volume_bytes(&v) + 1), (int)volume_bytes(&v));
    gzclose(g);
    assert_memory_equal(ref, v.data, volume_bytes(&v));
    free(ref);
    volume_fini(&v);
}

static void check_box_of(const char *path, const volume *whole, const int lo[3],
                         const int hi[3])
{
    volume b;
    mural_error e = { 0 };
    assert_int_equal(nrrd_load_box(path, lo, hi, &b, &e), 0);
    for (int a = 0; a < 3; a++) {
        assert_int_equal(b.lo[a], lo[a]);
        assert_int_equal(b.hi[a], hi[a]);
        assert_int_equal(b.dim[a], whole->dim[a]);
    }
    long nonzero = 0;
    for (int k = lo[2]; k < hi[2]; k++)
        for (int j = lo[1]; j < hi[1]; j++)
            for (int i = lo[0]; i < hi[0]; i++) {
                float x = volume_get(&b, i, j, k);
                if (x != volume_get(whole, i, j, k)) fail_msg("mismatch at %d %d %d", i, j, k);
                nonzero += x != 0;
            }
    assert_true(nonzero > 0);
    volume_fini(&b);
}

static void check_box(const volume *whole, const int lo[3], const int hi[3])
{
    check_box_of(LIVER, whole, lo, hi);
}

static void test_liver_box(void **state)
{
    (void)state;
    volume w;
    mural_error e = { 0 };
    assert_int_equal(nrrd_load(LIVER, &w, &e), 0);
    const int lo1[3] = { 150, 100, 40 }, hi1[3] = { 300, 250, 120 };   /* inner box */
    const int lo2[3] = { 0, 120, 60 }, hi2[3] = { 438, 200, 100 };     /* whole rows */
    const int lo3[3] = { 0, 0, 70 }, hi3[3] = { 438, 353, 75 };        /* whole slabs */
    const int lo4[3] = { 437, 352, 164 }, hi4[3] = { 438, 353, 165 };  /* last sample */
    check_box(&w, lo1, hi1);
    check_box(&w, lo2, hi2);
    check_box(&w, lo3, hi3);
    /* the same boxes from a raw copy (pread paths: grouped rows, whole rows, whole slabs) */
    assert_int_equal(nrrd_write(tmp("liver.nrrd"), &w, 0, &e), 0);
    check_box_of(tmp("liver.nrrd"), &w, lo1, hi1);
    check_box_of(tmp("liver.nrrd"), &w, lo2, hi2);
    check_box_of(tmp("liver.nrrd"), &w, lo3, hi3);
    volume b;
    assert_int_equal(nrrd_load_box(LIVER, lo4, hi4, &b, &e), 0);
    assert_true(volume_get(&b, 437, 352, 164) == volume_get(&w, 437, 352, 164));
    volume_fini(&b);
    const int bad[3] = { 0, 0, 166 };
    assert_int_equal(nrrd_load_box(LIVER, lo1, bad, &b, &e), MURAL_EINVAL);
    assert_null(b.data);
    volume_fini(&w);
}

/* ---- committed fixtures ---- */

static void test_fixture_ramp(void **state)
{
    (void)state;
    volume v;
    mural_error e = { 0 };
    assert_int_equal(nrrd_load(FIX "ramp.nrrd", &v, &e), 0);
    for (int k = 0; k < 2; k++)
        for (int j = 0; j < 3; j++)
            for (int i = 0; i < 4; i++)
                assert_true(volume_get(&v, i, j, k) == (float)(i + 4 * j + 12 * k));
    assert_true(v.spacing[0] == 0.5 && v.spacing[1] == 1.0 && v.spacing[2] == 2.0);
    volume_fini(&v);
    const int lo[3] = { 1, 1, 1 }, hi[3] = { 3, 3, 2 };
    assert_int_equal(nrrd_load_box(FIX "ramp.nrrd", lo, hi, &v, &e), 0);
    assert_true(volume_get(&v, 1, 1, 1) == 17.0f);
    assert_true(volume_get(&v, 2, 2, 1) == 22.0f);
    volume_fini(&v);
}

static void test_fixture_be16(void **state)
{
    (void)state;
    volume v;
    mural_error e = { 0 };
    assert_int_equal(nrrd_load(FIX "be16.nhdr", &v, &e), 0);
    assert_int_equal(v.type, VOL_U16);
    for (int k = 0; k < 2; k++)
        for (int j = 0; j < 2; j++)
            for (int i = 0; i < 2; i++)
                assert_true(volume_get(&v, i, j, k) == 1000.0f * (float)(1 + i + 2 * j + 4 * k));
    /* spacing = lengths of the direction vectors (0,0,3) (0,4,0) (1,0,0) */
    assert_true(v.spacing[0] == 3.0 && v.spacing[1] == 4.0 && v.spacing[2] == 1.0);
    assert_true(v.origin[0] == 10.0 && v.origin[1] == 20.0 && v.origin[2] == 30.0);
    volume_fini(&v);
}

static void test_fixture_bad(void **state)
{
    (void)state;
    volume v;
    mural_error e = { 0 };
    assert_int_equal(nrrd_load(FIX "bad_dimension.nrrd", &v, &e), MURAL_EUNSUP);
    assert_non_null(strstr(e.msg, "bad_dimension.nrrd:3"));
    assert_int_equal(nrrd_load(FIX "truncated.nrrd", &v, &e), MURAL_ETRUNC);
    assert_non_null(strstr(e.msg, "truncated.nrrd"));
    assert_int_equal(nrrd_load(FIX "no_such_file.nrrd", &v, &e), MURAL_EIO);
    assert_null(v.data);
}

/* ---- files written here ---- */

/* Reference values: a function of the index no code under test computes. */
static float val(int i, int j, int k) { return (float)(7 * i + 13 * j + 31 * k) + 0.25f; }

static void be32(unsigned char *p, float f)
{
    uint32_t u;
    memcpy(&u, &f, 4);
    p[0] = (unsigned char)(u >> 24); p[1] = (unsigned char)(u >> 16);
    p[2] = (unsigned char)(u >> 8); p[3] = (unsigned char)u;
}

static void test_bigendian_float_attached(void **state)
{
    (void)state;
    enum { NX = 5, NY = 4, NZ = 3 };
    unsigned char data[NX * NY * NZ * 4];
    for (int k = 0; k < NZ; k++)
        for (int j = 0; j < NY; j++)
            for (int i = 0; i < NX; i++) be32(data + 4 * (i + NX * (j + NY * k)), val(i, j, k));
    const char *h = "NRRD0003\r\ntype: float\r\ndimension: 3\r\nsizes: 5 4 3\r\n"
                    "space dimension: 3\r\nspace directions: (0.5, 0, 0) (0,0.25,0) (0,0,2)\r\n"
                    "space origin: (1,2,3)\r\nendian: big\r\nencoding: raw\r\n\r\n";
    put(tmp("f.nrrd"), h, strlen(h), data, sizeof data);
    volume v;
    mural_error e = { 0 };
    assert_int_equal(nrrd_load(tmp("f.nrrd"), &v, &e), 0);
    assert_true(v.spacing[0] == 0.5 && v.spacing[1] == 0.25 && v.spacing[2] == 2.0);
    assert_true(v.origin[2] == 3.0);
    for (int k = 0; k < NZ; k++)
        for (int j = 0; j < NY; j++)
            for (int i = 0; i < NX; i++) assert_true(volume_get(&v, i, j, k) == val(i, j, k));
    volume_fini(&v);
    const int lo[3] = { 1, 2, 1 }, hi[3] = { 4, 4, 3 };
    assert_int_equal(nrrd_load_box(tmp("f.nrrd"), lo, hi, &v, &e), 0);
    assert_true(volume_get(&v, 3, 3, 2) == val(3, 3, 2));
    assert_true(volume_get(&v, 1, 2, 1) == val(1, 2, 1));
    volume_fini(&v);
    /* Cut the data short: ETRUNC naming the file. */
    put(tmp("f.nrrd"), h, strlen(h), data, sizeof data - 1);
    assert_int_equal(nrrd_load(tmp("f.nrrd"), &v, &e), MURAL_ETRUNC);
    assert_non_null(strstr(e.msg, "f.nrrd"));
}

static void test_gzip_detached_u16(void **state)
{
    (void)state;
    enum { NX = 9, NY = 7, NZ = 6 };
    unsigned char data[NX * NY * NZ * 2];
    for (int k = 0; k < NZ; k++)
        for (int j = 0; j < NY; j++)
            for (int i = 0; i < NX; i++) {
                unsigned u = (unsigned)val(i, j, k) * 100u;   /* > 255: both bytes matter */
                unsigned char *p = data + 2 * (i + NX * (j + NY * k));
                p[0] = (unsigned char)(u >> 8);
                p[1] = (unsigned char)u;
            }
    /* gzip with 5 leading junk bytes inside the stream (byte skip applies after decoding) */
    gzFile g = gzopen(tmp("d.raw.gz"), "wb");
    assert_non_null(g);
    assert_int_equal(gzwrite(g, "JUNK!", 5), 5);
    assert_int_equal(gzwrite(g, data, sizeof data), (int)sizeof data);
    assert_int_equal(gzclose(g), Z_OK);
    put_text(tmp("d.nhdr"), "NRRD0004\ntype: ushort\ndimension: 3\nsizes: 9 7 6\n"
             "endian: big\nencoding: gzip\nbyte skip: 5\ndata file: d.raw.gz\n");
    volume v;
    mural_error e = { 0 };
    assert_int_equal(nrrd_load(tmp("d.nhdr"), &v, &e), 0);
    for (int k = 0; k < NZ; k++)
        for (int j = 0; j < NY; j++)
            for (int i = 0; i < NX; i++)
                assert_true(volume_get(&v, i, j, k) == (float)((unsigned)val(i, j, k) * 100u));
    volume_fini(&v);
    const int lo[3] = { 2, 3, 1 }, hi[3] = { 8, 5, 5 };
    assert_int_equal(nrrd_load_box(tmp("d.nhdr"), lo, hi, &v, &e), 0);
    for (int k = 1; k < 5; k++)
        for (int j = 3; j < 5; j++)
            for (int i = 2; i < 8; i++)
                assert_true(volume_get(&v, i, j, k) == (float)((unsigned)val(i, j, k) * 100u));
    volume_fini(&v);

    /* A stream holding only slabs 0..2: a box inside them loads (decoding stops after the
     * box's last row), the whole grid is ETRUNC. */
    g = gzopen(tmp("d.raw.gz"), "wb");
    assert_non_null(g);
    assert_int_equal(gzwrite(g, "JUNK!", 5), 5);
    assert_int_equal(gzwrite(g, data, NX * NY * 3 * 2), NX * NY * 3 * 2);
    assert_int_equal(gzclose(g), Z_OK);
    const int lo2[3] = { 0, 1, 0 }, hi2[3] = { 5, 7, 3 };
    assert_int_equal(nrrd_load_box(tmp("d.nhdr"), lo2, hi2, &v, &e), 0);
    assert_true(volume_get(&v, 4, 6, 2) == (float)((unsigned)val(4, 6, 2) * 100u));
    volume_fini(&v);
    assert_int_equal(nrrd_load(tmp("d.nhdr"), &v, &e), MURAL_ETRUNC);

    /* Truncated gzip stream: ETRUNC; garbage: EFORMAT. */
    g = gzopen(tmp("d.raw.gz"), "wb");
    assert_non_null(g);
    assert_int_equal(gzwrite(g, "JUNK!", 5), 5);
    assert_int_equal(gzwrite(g, data, sizeof data), (int)sizeof data);
    assert_int_equal(gzclose(g), Z_OK);
    FILE *f = fopen(tmp("d.raw.gz"), "rb");
    assert_non_null(f);
    unsigned char gz[4096];
    size_t n = fread(gz, 1, sizeof gz, f);
    fclose(f);
    assert_true(n > 20 && n < sizeof gz);
    put(tmp("d.raw.gz"), gz, n / 2, NULL, 0);
    assert_int_equal(nrrd_load(tmp("d.nhdr"), &v, &e), MURAL_ETRUNC);
    assert_null(v.data);
    for (size_t i = 12; i < n; i++) gz[i] ^= 0x5a;
    put(tmp("d.raw.gz"), gz, n, NULL, 0);
    assert_int_equal(nrrd_load(tmp("d.nhdr"), &v, &e), MURAL_EFORMAT);
    assert_non_null(strstr(e.msg, "d.raw.gz"));
    put_text(tmp("d.raw.gz"), "this is not gzip at all, just text");
    assert_int_equal(nrrd_load(tmp("d.nhdr"), &v, &e), MURAL_EFORMAT);
}

static void roundtrip(vol_type t, int gzip)
{
    const int dim[3] = { 11, 6, 5 }, lo[3] = { 0, 0, 0 };
    volume v, r;
    mural_error e = { 0 };
    assert_int_equal(volume_init(&v, dim, lo, dim, t), 0);
    for (int a = 0; a < 3; a++) v.spacing[a] = 0.5 + a;
    for (int k = 0; k < 5; k++)
        for (int j = 0; j < 6; j++)
            for (int i = 0; i < 11; i++)
                volume_set(&v, i, j, k, t == VOL_U8 ? (float)((i * 37 + j * 11 + k) % 256)
                                                    : val(i, j, k) * (t == VOL_U16 ? 4 : 1));
    assert_int_equal(nrrd_write(tmp("w.nrrd"), &v, gzip, &e), 0);
    assert_int_equal(nrrd_load(tmp("w.nrrd"), &r, &e), 0);
    assert_int_equal(r.type, t);
    assert_int_equal(volume_bytes(&r), volume_bytes(&v));
    assert_memory_equal(r.data, v.data, volume_bytes(&v));
    assert_true(r.spacing[2] == 2.5);
    volume_fini(&r);
    /* A sub-box written becomes its own grid with a shifted origin. */
    const int blo[3] = { 3, 1, 2 }, bhi[3] = { 9, 5, 5 };
    assert_int_equal(nrrd_load_box(tmp("w.nrrd"), blo, bhi, &r, &e), 0);
    assert_int_equal(nrrd_write(tmp("b.nrrd"), &r, gzip, &e), 0);
    volume s;
    assert_int_equal(nrrd_load(tmp("b.nrrd"), &s, &e), 0);
    assert_int_equal(s.dim[0], 6);
    assert_true(fabs(s.origin[0] - 3 * 0.5) < 1e-12 && fabs(s.origin[2] - 2 * 2.5) < 1e-12);
    for (int k = 0; k < 3; k++)
        for (int j = 0; j < 4; j++)
            for (int i = 0; i < 6; i++)
                assert_true(volume_get(&s, i, j, k) == volume_get(&v, i + 3, j + 1, k + 2));
    volume_fini(&s);
    volume_fini(&r);
    volume_fini(&v);
}

/* Rows far apart (gap over 16 KiB): one pread per row instead of grouped reads. */
static void test_raw_wide_rows(void **state)
{
    (void)state;
    const int dim[3] = { 6000, 3, 2 }, lo[3] = { 0, 0, 0 };
    volume v, b;
    mural_error e = { 0 };
    assert_int_equal(volume_init(&v, dim, lo, dim, VOL_F32), 0);
    for (int k = 0; k < 2; k++)
        for (int j = 0; j < 3; j++)
            for (int i = 0; i < 6000; i++) volume_set(&v, i, j, k, val(i, j, k));
    assert_int_equal(nrrd_write(tmp("wide.nrrd"), &v, 0, &e), 0);
    volume_fini(&v);
    const int blo[3] = { 10, 0, 0 }, bhi[3] = { 20, 3, 2 };
    assert_int_equal(nrrd_load_box(tmp("wide.nrrd"), blo, bhi, &b, &e), 0);
    for (int k = 0; k < 2; k++)
        for (int j = 0; j < 3; j++)
            for (int i = 10; i < 20; i++) assert_true(volume_get(&b, i, j, k) == val(i, j, k));
    volume_fini(&b);
}

static void test_write_roundtrip(void **state)
{
    (void)state;
    roundtrip(VOL_U8, 0);
    roundtrip(VOL_U8, 1);
    roundtrip(VOL_U16, 0);
    roundtrip(VOL_U16, 1);
    roundtrip(VOL_F32, 0);
    roundtrip(VOL_F32, 1);
    mural_error e = { 0 };
    volume z;
    memset(&z, 0, sizeof z);
    assert_int_equal(nrrd_write(tmp("z.nrrd"), &z, 0, &e), MURAL_EINVAL);
}

/* ---- malformed headers ---- */

static int parse(const char *text, mural_error *e)
{
    nrrd_info in;
    return nrrd_parse_header(text, strlen(text), "t.nhdr", &in, e);
}

#define HDR(x) "NRRD0004\n" x
#define GOOD "type: uint8\ndimension: 3\nsizes: 2 2 2\nencoding: raw\n"

static void test_malformed(void **state)
{
    (void)state;
    static const struct { const char *text; int code; const char *msg; } cases[] = {
        { HDR(GOOD), 0, NULL },
        { HDR("# c\nk:=v\n" GOOD "kinds: domain domain domain\n"), 0, NULL },
        { "NRRD0006\n" GOOD, MURAL_EFORMAT, "t.nhdr:1: expected magic" },
        { "P5\n" GOOD, MURAL_EFORMAT, "t.nhdr:1:" },
        { "", MURAL_EFORMAT, "t.nhdr:1:" },
        { HDR("type: uint8\ndimension: 3\nencoding: raw\n"), MURAL_EFORMAT, "'sizes'" },
        { HDR("type: uint8\nsizes: 2 2 2\n"), MURAL_EFORMAT, "t.nhdr:3: expected 'dimension'" },
        { HDR("type: uint8\ndimension: 4\nsizes: 2 2 2 2\nencoding: raw\n"), MURAL_EUNSUP,
          "t.nhdr:3: expected dimension 3" },
        { HDR("type: uint8\ndimension: x\n"), MURAL_EFORMAT, "t.nhdr:3:" },
        { HDR("type: int64\n"), MURAL_EUNSUP, "t.nhdr:2: expected type" },
        { HDR("type: uint64\n"), MURAL_EUNSUP, "got 'uint64'" },
        { HDR("type: quaternion\n"), MURAL_EFORMAT, "t.nhdr:2:" },
        { HDR("type: uint8\ndimension: 3\nsizes: 2 2 2\nencoding: bzip2\n"), MURAL_EUNSUP,
          "t.nhdr:5: expected encoding raw or gzip" },
        { HDR("type: uint8\ndimension: 3\nsizes: 2 2 2\nencoding: zip\n"), MURAL_EFORMAT,
          "t.nhdr:5:" },
        { HDR("type: uint8\ndimension: 3\nsizes: 2 2 2\n"), MURAL_EFORMAT, "'encoding'" },
        { HDR("type: uint16\ndimension: 3\nsizes: 2 2 2\nencoding: raw\n"), MURAL_EFORMAT,
          "'endian'" },
        { HDR("type: uint8\ndimension: 3\nsizes: 2 0 2\n"), MURAL_EFORMAT, "t.nhdr:4:" },
        { HDR("type: uint8\ndimension: 3\nsizes: 2 2\n"), MURAL_EFORMAT, "t.nhdr:4:" },
        { HDR("type: uint8\ndimension: 3\nsizes: 2 2 2 2\n"), MURAL_EFORMAT, "t.nhdr:4:" },
        { HDR("type: uint8\ndimension: 3\nsizes: 2 99999999999999999999 2\n"), MURAL_EFORMAT,
          "t.nhdr:4:" },
        { HDR("type: uint8\ndimension: 3\nsizes: 2 65537 2\n"), MURAL_ERANGE, "t.nhdr:4:" },
        { HDR("type: float\ndimension: 3\nsizes: 65536 65536 2\nendian: little\n"
              "encoding: raw\n"), MURAL_ERANGE, "t.nhdr:4: expected at most" },
        { HDR(GOOD "spacings: 1 0 1\n"), MURAL_EFORMAT, "t.nhdr:6:" },
        { HDR(GOOD "spacings: 1 inf 1\n"), MURAL_EFORMAT, "t.nhdr:6:" },
        { HDR(GOOD "space directions: (1,0,0) (0,1,0)\n"), MURAL_EFORMAT, "t.nhdr:6:" },
        { HDR(GOOD "space directions: (1,0,0) (0,1,0) (0,0,0)\n"), MURAL_EFORMAT, "t.nhdr:6:" },
        { HDR(GOOD "spacings: 1 1 1\nspace directions: (1,0,0) (0,1,0) (0,0,1)\n"),
          MURAL_EFORMAT, "t.nhdr:7:" },
        { HDR(GOOD "space origin: (1,2\n"), MURAL_EFORMAT, "t.nhdr:6:" },
        { HDR(GOOD "endian: middle\n"), MURAL_EFORMAT, "t.nhdr:6:" },
        { HDR(GOOD "type: uint8\n"), MURAL_EFORMAT, "t.nhdr:6: expected each field once" },
        { HDR(GOOD "frobnicate: yes\n"), MURAL_EFORMAT, "t.nhdr:6: expected a known" },
        { HDR(GOOD "no colon here\n"), MURAL_EFORMAT, "t.nhdr:6:" },
        { HDR(GOOD "data file: LIST\n"), MURAL_EUNSUP, "t.nhdr:6:" },
        { HDR(GOOD "byte skip: -2\n"), MURAL_EFORMAT, "t.nhdr:6:" },
        { HDR("type: uint8\ndimension: 3\nsizes: 2 2 2\nencoding: gzip\nbyte skip: -1\n"),
          MURAL_EFORMAT, "byte skip" },
    };
    for (size_t i = 0; i < sizeof cases / sizeof cases[0]; i++) {
        mural_error e = { 0 };
        int r = parse(cases[i].text, &e);
        if (r != cases[i].code)
            fail_msg("case %zu: got %d (%s), want %d", i, r, e.msg, cases[i].code);
        if (cases[i].msg && !strstr(e.msg, cases[i].msg))
            fail_msg("case %zu: message '%s' lacks '%s'", i, e.msg, cases[i].msg);
    }
    /* A NUL byte inside a line and an over-long line. */
    mural_error e = { 0 };
    nrrd_info in;
    const char nul[] = "NRRD0004\ntype: ui\0nt8\n";
    assert_int_equal(nrrd_parse_header(nul, sizeof nul - 1, "t", &in, &e), MURAL_EFORMAT);
    char *big = malloc(10000);
    assert_non_null(big);
    memset(big, '#', 10000);
    memcpy(big, "NRRD0004\n", 9);
    assert_int_equal(nrrd_parse_header(big, 10000, "t", &in, &e), MURAL_EFORMAT);
    free(big);
}

static void test_raw_byteskip_end_and_alloc_failure(void **state)
{
    (void)state;
    unsigned char d[2 * 3 * 4];
    for (int i = 0; i < 24; i++) d[i] = (unsigned char)(200 - i);
    /* byte skip -1: the samples are the last bytes of the file */
    put(tmp("e.raw"), "garbage-prefix", 14, d, sizeof d);
    put_text(tmp("e.nhdr"), "NRRD0004\ntype: uint8\ndimension: 3\nsizes: 2 3 4\n"
             "encoding: raw\nbyte skip: -1\ndata file: e.raw\n");
    volume v;
    mural_error e = { 0 };
    assert_int_equal(nrrd_load(tmp("e.nhdr"), &v, &e), 0);
    assert_true(volume_get(&v, 1, 2, 3) == (float)(200 - 23));
    assert_true(volume_get(&v, 0, 0, 0) == 200.0f);
    volume_fini(&v);
    /* allocation failure anywhere gives ENOMEM and leaks nothing (ASan checks) */
    for (long k = 0; k < 3; k++) {
        mem_fail_after(k);
        int r = nrrd_load(LIVER, &v, &e);
        mem_fail_after(-1);
        if (r == 0) { volume_fini(&v); break; }
        assert_int_equal(r, MURAL_ENOMEM);
        assert_null(v.data);
    }
}

/* Issue 14 item 7: a header declaring 4096 x 2048 x 2048 uint8 (16 GiB, just inside
 * VOLUME_MAX_BYTES) over a 100-byte data file is ETRUNC before anything is allocated: with
 * every allocation failing, the answer is still ETRUNC, not ENOMEM (raw, gzip, attached,
 * detached, whole and box loads). */
static void test_allocation_bomb(void **state)
{
    (void)state;
    unsigned char junk[100];
    for (int i = 0; i < 100; i++) junk[i] = (unsigned char)(i * 7);
    put(tmp("bomb.raw"), junk, sizeof junk, NULL, 0);
    put_text(tmp("bomb.nhdr"), "NRRD0004\ntype: uint8\ndimension: 3\nsizes: 4096 2048 2048\n"
             "encoding: raw\ndata file: bomb.raw\n");
    /* a real gzip stream of 100 zero bytes: far too short for 16 GiB at deflate's ratio */
    unsigned char zeros[100] = { 0 }, gz[256];
    z_stream z;
    memset(&z, 0, sizeof z);
    assert_int_equal(deflateInit2(&z, 9, Z_DEFLATED, 16 + MAX_WBITS, 8, Z_DEFAULT_STRATEGY), Z_OK);
    z.next_in = zeros; z.avail_in = sizeof zeros; z.next_out = gz; z.avail_out = sizeof gz;
    assert_int_equal(deflate(&z, Z_FINISH), Z_STREAM_END);
    size_t gzn = sizeof gz - z.avail_out;
    deflateEnd(&z);
    put(tmp("bomb.raw.gz"), gz, gzn, NULL, 0);
    put_text(tmp("bombz.nhdr"), "NRRD0004\ntype: uint8\ndimension: 3\nsizes: 4096 2048 2048\n"
             "encoding: gzip\ndata file: bomb.raw.gz\n");
    const char *hdr = "NRRD0004\ntype: uint8\ndimension: 3\nsizes: 4096 2048 2048\n"
                      "encoding: raw\n\n";
    put(tmp("bomb.nrrd"), hdr, strlen(hdr), junk, sizeof junk);
    const char *files[] = { tmp("bomb.nhdr"), tmp("bombz.nhdr"), tmp("bomb.nrrd") };
    const int lo[3] = { 0, 0, 1024 }, hi[3] = { 4096, 2048, 2048 };   /* an 8 GiB box */
    for (int f = 0; f < 3; f++)
        for (int box = 0; box < 2; box++) {
            volume v;
            mural_error e = { 0 };
            mem_fail_after(0);
            int r = box ? nrrd_load_box(files[f], lo, hi, &v, &e) : nrrd_load(files[f], &v, &e);
            mem_fail_after(-1);
            assert_int_equal(r, MURAL_ETRUNC);
            assert_null(v.data);
            assert_non_null(strstr(e.msg, "bomb"));      /* names the data file */
            assert_non_null(strstr(e.msg, "got a file of"));
        }
    /* The gzip bound is not too tight: a real stream of 1 MiB of zeros (about 1 KiB
     * compressed, near deflate's best ratio) passes the check and loads. */
    size_t big = 1u << 20;
    unsigned char *zin = calloc(big, 1), *zout = malloc(big);
    assert_non_null(zin); assert_non_null(zout);
    memset(&z, 0, sizeof z);
    assert_int_equal(deflateInit2(&z, 9, Z_DEFLATED, 16 + MAX_WBITS, 9, Z_DEFAULT_STRATEGY), Z_OK);
    z.next_in = zin; z.avail_in = (uInt)big; z.next_out = zout; z.avail_out = (uInt)big;
    assert_int_equal(deflate(&z, Z_FINISH), Z_STREAM_END);
    gzn = big - z.avail_out;
    deflateEnd(&z);
    assert_true(gzn * 900 < big);   /* ratio above 900:1, within 1040:1 */
    put(tmp("zeros.raw.gz"), zout, gzn, NULL, 0);
    put_text(tmp("zeros.nhdr"), "NRRD0004\ntype: uint8\ndimension: 3\nsizes: 128 128 64\n"
             "encoding: gzip\ndata file: zeros.raw.gz\n");
    volume v;
    mural_error e = { 0 };
    assert_int_equal(nrrd_load(tmp("zeros.nhdr"), &v, &e), 0);
    assert_true(volume_get(&v, 127, 127, 63) == 0.0f);
    volume_fini(&v);
    free(zin);
    free(zout);
}

int main(int argc, char **argv)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_liver_header),
        cmocka_unit_test(test_liver_whole),
        cmocka_unit_test(test_liver_box),
        cmocka_unit_test(test_fixture_ramp),
        cmocka_unit_test(test_fixture_be16),
        cmocka_unit_test(test_fixture_bad),
        cmocka_unit_test(test_bigendian_float_attached),
        cmocka_unit_test(test_gzip_detached_u16),
        cmocka_unit_test(test_write_roundtrip),
        cmocka_unit_test(test_raw_wide_rows),
        cmocka_unit_test(test_malformed),
        cmocka_unit_test(test_raw_byteskip_end_and_alloc_failure),
        cmocka_unit_test(test_allocation_bomb),
    };
    if (argc > 1) cmocka_set_test_filter(argv[1]);
    return cmocka_run_group_tests_name("nrrd", tests, setup, teardown);
}
