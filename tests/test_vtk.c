/* Tests for core/vtk.h: volumes of every sample type written as legacy ASCII and BINARY
 * .vtk and as .vti with appended raw and zlib-block data (UInt32 and UInt64 headers, small
 * blocks so boxes skip whole blocks) read back whole and as sub-boxes with every value
 * exact; inline base64 (raw and zlib), appended base64 (zlib) and inline ascii .vti built
 * here byte by byte; world
 * space (origin, spacing, a non-zero extent start); malformed headers and data rejected
 * with the line or byte offset and what was expected; size checks before allocating. */
#include "core/err.h"
#include "core/mem.h"
#include "core/sample.h"
#include "core/volume.h"
#include "core/vtk.h"

#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>
#include <zlib.h>

#include "tests/test_main.h"

enum { NX = 9, NY = 6, NZ = 5 };
static char dir[64];

static int setup(void **state)
{
    (void)state;
    strcpy(dir, "/tmp/mural_vtk_XXXXXX");
    return mkdtemp(dir) ? 0 : -1;
}

static int teardown(void **state)
{
    (void)state;
    char cmd[128];
    snprintf(cmd, sizeof cmd, "rm -rf '%s'", dir);
    return system(cmd) == 0 ? 0 : -1;
}

static const char *path(const char *n)
{
    static char b[2][256];
    static int i;
    i ^= 1;
    snprintf(b[i], sizeof b[i], "%s/%s", dir, n);
    return b[i];
}

/* a value representable in type t */
static float value(sample_type t, int i, int j, int k)
{
    int n = (i * 7 + j * 13 + k * 29) % 97;
    switch (t) {
    case SMP_U8: return (float)(n * 2);
    case SMP_I8: return (float)(n - 48);
    case SMP_U16: return (float)(n * 600);
    case SMP_I16: return (float)(n * 600 - 30000);
    case SMP_U32: return (float)n * 40000000.0f;     /* exact in float: multiples of 2^... */
    case SMP_I32: return (float)(n - 50) * 1024.0f;
    case SMP_F32: return (float)n / 7.0f - 3.0f;
    default: return (float)n * 0.25f - 10.0f;
    }
}

static void make(volume *v, sample_type t)
{
    const int dim[3] = { NX, NY, NZ }, lo[3] = { 0, 0, 0 };
    assert_int_equal(volume_init(v, dim, lo, dim, VOL_F32), 0);
    v->spacing[0] = 0.5;
    v->spacing[1] = 2.0;
    v->spacing[2] = 1.25;
    v->origin[0] = -3.0;
    v->origin[1] = 10.5;
    v->origin[2] = 0.125;
    for (int k = 0; k < NZ; k++)
        for (int j = 0; j < NY; j++)
            for (int i = 0; i < NX; i++) volume_set(v, i, j, k, value(t, i, j, k));
}

static void check_box(const char *file, sample_type t, const int lo[3], const int hi[3])
{
    volume v;
    mural_error e = { 0 };
    int rc = vtk_load_box(path(file), lo, hi, &v, &e);
    if (rc) print_message("%s %s: %s\n", file, sample_name(t), e.msg);
    assert_int_equal(rc, 0);
    assert_int_equal(v.type, sample_vol_type(t));
    assert_true(v.spacing[0] == 0.5 && v.spacing[1] == 2.0 && v.spacing[2] == 1.25);
    assert_true(v.origin[0] == -3.0 && v.origin[1] == 10.5 && v.origin[2] == 0.125);
    for (int a = 0; a < 3; a++) assert_true(v.lo[a] == lo[a] && v.hi[a] == hi[a]);
    for (int k = lo[2]; k < hi[2]; k++)
        for (int j = lo[1]; j < hi[1]; j++)
            for (int i = lo[0]; i < hi[0]; i++)
                if (volume_get(&v, i, j, k) != value(t, i, j, k)) {
                    print_message("%s %s (%d,%d,%d): %g != %g\n", file, sample_name(t), i, j, k,
                                  (double)volume_get(&v, i, j, k), (double)value(t, i, j, k));
                    fail();
                }
    volume_fini(&v);
}

static void check_all(const char *file, sample_type t)
{
    const int boxes[][6] = { { 0, 0, 0, NX, NY, NZ }, { 2, 1, 1, 7, 5, 4 }, { 0, 3, 0, NX, 4, NZ },
                             { 8, 5, 4, 9, 6, 5 }, { 0, 0, 3, NX, NY, 5 }, { 4, 0, 0, 5, 1, 1 } };
    for (size_t b = 0; b < sizeof boxes / sizeof boxes[0]; b++)
        check_box(file, t, boxes[b], boxes[b] + 3);
    volume v;
    mural_error e = { 0 };
    assert_int_equal(vtk_load(path(file), &v, &e), 0);
    assert_true(v.lo[0] == 0 && v.hi[2] == NZ);
    volume_fini(&v);
}

static void test_types_and_layouts(void **state)
{
    (void)state;
    for (sample_type t = SMP_U8; t < SMP_COUNT; t++) {
        volume v;
        mural_error e = { 0 };
        make(&v, t);
        assert_int_equal(vtk_write_legacy(path("a.vtk"), &v, t, 0, &e), 0);
        check_all("a.vtk", t);
        assert_int_equal(vtk_write_legacy(path("b.vtk"), &v, t, 1, &e), 0);
        check_all("b.vtk", t);
        for (int hb = 4; hb <= 8; hb += 4) {
            assert_int_equal(vtk_write_vti(path("r.vti"), &v, t, 0, hb, 0, &e), 0);
            check_all("r.vti", t);
            assert_int_equal(vtk_write_vti(path("z.vti"), &v, t, 1, hb, 37, &e), 0);
            check_all("z.vti", t);
            assert_int_equal(vtk_write_vti(path("z1.vti"), &v, t, 1, hb, 1 << 16, &e), 0);
            check_all("z1.vti", t);
        }
        vtk_info in;
        assert_int_equal(vtk_read_info(path("z.vti"), &in, &e), 0);
        assert_int_equal(in.stored, t);
        assert_int_equal(in.layout, VTK_ZLIB);
        volume_fini(&v);
    }
}

/* a .vti written from a sub-box keeps world space: the extent starts at lo */
static void test_extent_origin(void **state)
{
    (void)state;
    volume v, part, back;
    mural_error e = { 0 };
    make(&v, SMP_F32);
    const int lo[3] = { 2, 1, 3 }, hi[3] = { 6, 5, 5 };
    const int sz[3] = { 4, 4, 2 }, z[3] = { 0, 0, 0 };
    assert_int_equal(volume_init(&part, v.dim, lo, hi, VOL_F32), 0);
    for (int k = lo[2]; k < hi[2]; k++)
        for (int j = lo[1]; j < hi[1]; j++)
            for (int i = lo[0]; i < hi[0]; i++) volume_set(&part, i, j, k, volume_get(&v, i, j, k));
    memcpy(part.spacing, v.spacing, sizeof v.spacing);
    memcpy(part.origin, v.origin, sizeof v.origin);
    assert_int_equal(vtk_write_vti(path("p.vti"), &part, SMP_F32, 0, 4, 0, &e), 0);
    assert_int_equal(vtk_load(path("p.vti"), &back, &e), 0);
    for (int a = 0; a < 3; a++) {
        assert_int_equal(back.dim[a], sz[a]);
        assert_true(back.origin[a] == v.origin[a] + lo[a] * v.spacing[a]);
    }
    assert_true(volume_get(&back, 0, 0, 0) == volume_get(&v, 2, 1, 3));
    assert_true(volume_get(&back, 3, 3, 1) == volume_get(&v, 5, 4, 4));
    volume_fini(&back);
    assert_int_equal(vtk_write_legacy(path("p.vtk"), &part, SMP_F32, 1, &e), 0);
    assert_int_equal(vtk_load(path("p.vtk"), &back, &e), 0);
    for (int a = 0; a < 3; a++) assert_true(back.origin[a] == v.origin[a] + lo[a] * v.spacing[a]);
    (void)z;
    volume_fini(&back);
    volume_fini(&part);
    volume_fini(&v);
}

static void b64(const unsigned char *in, size_t n, char *out)
{
    static const char t[] = "ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789+/";
    size_t o = 0;
    for (size_t i = 0; i < n; i += 3) {
        unsigned u = (unsigned)in[i] << 16 | (i + 1 < n ? (unsigned)in[i + 1] << 8 : 0) |
                     (i + 2 < n ? in[i + 2] : 0);
        out[o++] = t[u >> 18 & 63];
        out[o++] = t[u >> 12 & 63];
        out[o++] = i + 1 < n ? t[u >> 6 & 63] : '=';
        out[o++] = i + 2 < n ? t[u & 63] : '=';
        if (i % 57 == 54) out[o++] = '\n';   /* line breaks are skipped */
    }
    out[o] = 0;
}

static void put_text(const char *p, const char *text)
{
    FILE *f = fopen(p, "wb");
    assert_non_null(f);
    assert_int_equal(fwrite(text, 1, strlen(text), f), strlen(text));
    fclose(f);
}

static void write_inline(const char *file, const char *attrs, const char *format,
                         const char *content)
{
    char *doc = malloc(strlen(content) + 2048);
    assert_non_null(doc);
    sprintf(doc, "<?xml version=\"1.0\"?>\n<!-- a comment <Piece> -->\n<VTKFile type=\"ImageData\" "
            "version=\"1.0\" byte_order=\"LittleEndian\" %s>\n<ImageData WholeExtent=\"0 %d 0 %d 0 "
            "%d\" Origin=\"-3 10.5 0.125\" Spacing=\"0.5 2 1.25\">\n<Piece Extent=\"0 %d 0 %d 0 %d\">"
            "\n<PointData Scalars=\"v\">\n<DataArray type=\"Float32\" Name=\"other\" format=\"ascii\">"
            "1 2 3</DataArray>\n<DataArray type=\"Int16\" Name=\"v\" format=\"%s\">%s"
            "</DataArray>\n</PointData>\n</Piece>\n</ImageData>\n</VTKFile>\n", attrs, NX - 1,
            NY - 1, NZ - 1, NX - 1, NY - 1, NZ - 1, format, content);
    put_text(path(file), doc);
    free(doc);
}

static void test_inline(void **state)
{
    (void)state;
    const size_t n = (size_t)NX * NY * NZ;
    int16_t *d = malloc(2 * n);
    char *txt = malloc(12 * n + 16);
    assert_non_null(d);
    assert_non_null(txt);
    size_t o = 0;
    for (int k = 0; k < NZ; k++)
        for (int j = 0; j < NY; j++)
            for (int i = 0; i < NX; i++) {
                d[i + NX * (j + NY * k)] = (int16_t)value(SMP_I16, i, j, k);
                o += (size_t)sprintf(txt + o, "%d%s", (int)value(SMP_I16, i, j, k),
                                     i == NX - 1 ? "\n" : " ");
            }
    write_inline("asc.vti", "", "ascii", txt);
    check_all("asc.vti", SMP_I16);
    /* raw base64: one stream of [UInt32 byte count][samples] */
    unsigned char *raw = malloc(2 * n + 8);
    uint32_t cnt = (uint32_t)(2 * n);
    memcpy(raw, &cnt, 4);
    memcpy(raw + 4, d, 2 * n);
    char *enc = malloc(4 * n + 64);
    b64(raw, 2 * n + 4, enc);
    write_inline("b64.vti", "header_type=\"UInt32\"", "binary", enc);
    check_all("b64.vti", SMP_I16);
    /* zlib base64: the header [blocks][size][last][sizes] and the blocks, two chunks */
    const size_t bs = 128, nb = (2 * n + bs - 1) / bs, last = 2 * n - (nb - 1) * bs;
    uint64_t *hdr = malloc(8 * (nb + 3));
    unsigned char *zb = malloc(nb * compressBound(bs)), *zp = zb;
    hdr[0] = nb;
    hdr[1] = bs;
    hdr[2] = last;
    for (size_t b = 0; b < nb; b++) {
        uLongf cl = compressBound(bs);
        assert_int_equal(compress((Bytef *)zp, &cl, (const Bytef *)d + b * bs,
                                  b + 1 == nb ? last : bs), Z_OK);
        hdr[3 + b] = cl;
        zp += cl;
    }
    char *e1 = malloc(16 * (nb + 3) + 8), *e2 = malloc(2 * (size_t)(zp - zb) + 64);
    b64((unsigned char *)hdr, 8 * (nb + 3), e1);
    b64(zb, (size_t)(zp - zb), e2);
    char *both = malloc(strlen(e1) + strlen(e2) + 8);
    sprintf(both, "\n  %s%s\n", e1, e2);
    write_inline("z64.vti", "header_type=\"UInt64\" compressor=\"vtkZLibDataCompressor\"",
                 "binary", both);
    check_all("z64.vti", SMP_I16);
    /* the same two chunks as appended base64 data, after another array's 8 characters */
    char *app = malloc(strlen(both) + 2048);
    sprintf(app, "<VTKFile type=\"ImageData\" header_type=\"UInt64\" compressor=\""
            "vtkZLibDataCompressor\">\n<ImageData WholeExtent=\"0 %d 0 %d 0 %d\" Origin=\"-3 "
            "10.5 0.125\" Spacing=\"0.5 2 1.25\">\n<Piece Extent=\"0 %d 0 %d 0 %d\">\n"
            "<PointData><DataArray type=\"Int16\" Name=\"v\" format=\"appended\" offset=\"8\"/>"
            "</PointData></Piece></ImageData>\n<AppendedData encoding=\"base64\">\n  _AAAAAAAA%s"
            "</AppendedData></VTKFile>\n", NX - 1, NY - 1, NZ - 1, NX - 1, NY - 1, NZ - 1, e1);
    {
        /* header chunk then data chunk directly after it */
        char *tail = strstr(app, "</AppendedData>");
        size_t keep = strlen(tail);
        char *t2 = malloc(keep + 1);
        memcpy(t2, tail, keep + 1);
        strcpy(tail, e2);
        strcat(app, t2);
        free(t2);
    }
    put_text(path("app64.vti"), app);
    check_all("app64.vti", SMP_I16);
    free(app);
    /* a bad character in the base64 text: the byte offset */
    both[40] = '*';
    write_inline("bad64.vti", "header_type=\"UInt64\" compressor=\"vtkZLibDataCompressor\"",
                 "binary", both);
    volume v;
    mural_error e = { 0 };
    assert_int_equal(vtk_load(path("bad64.vti"), &v, &e), MURAL_EFORMAT);
    assert_non_null(strstr(e.msg, "expected base64 data, got 0x2a"));
    /* ascii with a bad number and one that is short */
    txt[0] = 'x';
    write_inline("bada.vti", "", "ascii", txt);
    assert_int_equal(vtk_load(path("bada.vti"), &v, &e), MURAL_EFORMAT);
    assert_non_null(strstr(e.msg, "bada.vti:8: expected a int16 value (sample 0), got 'x"));
    write_inline("short.vti", "", "ascii", "1 2 3 4 5 6 7 8 9 10 11 12 13 14 15 16 17 18 19 20 "
                 "21 22 23 24 25 26 27 28 29 30 31 32 33 34 35 36 37 38 39 40 41 42 43 44 45 46 "
                 "47 48 49 50 51 52 53 54 55 56 57 58 59 60 61 62 63 64 65 66 67 68 69 70 71 72 "
                 "73 74 75 76 77 78 79 80 81 82 83 84 85 86 87 88 89 90 91 92 93 94 95 96 97 98 "
                 "99 100 101 102 103 104 105 106 107 108 109 110 111 112 113 114 115 116 117 118 "
                 "119 120 121 122 123 124 125 126 127 128 129 130 131 132 133 134 135 136 137 138"
                 "                                                                           "
                 "                                                                           "
                 "                                                                           "
                 "                                                                           "
                 "                                                                           ");
    assert_int_equal(vtk_load(path("short.vti"), &v, &e), MURAL_ETRUNC);
    assert_non_null(strstr(e.msg, "expected sample 138 of 270, got the end of the DataArray"));
    free(both); free(e1); free(e2); free(hdr); free(zb); free(enc); free(raw); free(txt); free(d);
}

static void test_malformed(void **state)
{
    (void)state;
#define LEG(x) "# vtk DataFile Version 3.0\ntitle\n" x
#define GOODL "ASCII\nDATASET STRUCTURED_POINTS\nDIMENSIONS 2 2 2\nSPACING 1 1 1\nORIGIN 0 0 0\n" \
              "POINT_DATA 8\nSCALARS v short\nLOOKUP_TABLE default\n"
    static const struct { const char *text; int code; const char *msg; } cases[] = {
        { LEG(GOODL "1 2 3 4 5 6 7 8\n"), 0, NULL },
        { "# vtk DataFile\n", MURAL_EFORMAT, "l.vtk:1: expected '# vtk DataFile Version" },
        { LEG("HEX\n"), MURAL_EFORMAT, "l.vtk:3: expected ASCII or BINARY" },
        { LEG("ASCII\nDATASET POLYDATA\n"), MURAL_EUNSUP, "l.vtk:4: expected DATASET STRUCTURED_POINTS" },
        { LEG("ASCII\nDATASET STRUCTURED_POINTS\nDIMENSIONS 2 2\n"), MURAL_EFORMAT, "l.vtk:5:" },
        { LEG("ASCII\nDATASET STRUCTURED_POINTS\nDIMENSIONS 2 2 2\nPOINT_DATA 9\n"), MURAL_EFORMAT,
          "l.vtk:6: expected POINT_DATA equal to the product" },
        { LEG("ASCII\nDATASET STRUCTURED_POINTS\nDIMENSIONS 2 2 2\nSPACING 1 0 1\nPOINT_DATA 8\n"
              "SCALARS v short\nLOOKUP_TABLE default\n1 2 3 4 5 6 7 8\n"), MURAL_EUNSUP,
          "l.vtk:6: expected SPACING with three numbers > 0" },
        { LEG("ASCII\nDATASET STRUCTURED_POINTS\nDIMENSIONS 2 2 2\nCELL_DATA 1\n"), MURAL_EUNSUP,
          "l.vtk:6:" },
        { LEG("ASCII\nDATASET STRUCTURED_POINTS\nDIMENSIONS 2 2 2\nPOINT_DATA 8\nSCALARS v long\n"),
          MURAL_EUNSUP, "l.vtk:7: expected a scalar type" },
        { LEG("ASCII\nDATASET STRUCTURED_POINTS\nDIMENSIONS 2 2 2\nPOINT_DATA 8\nSCALARS v quux\n"),
          MURAL_EFORMAT, "l.vtk:7:" },
        { LEG("ASCII\nDATASET STRUCTURED_POINTS\nDIMENSIONS 2 2 2\nPOINT_DATA 8\nSCALARS v short 3\n"),
          MURAL_EUNSUP, "l.vtk:7: expected one component" },
        { LEG("ASCII\nDATASET STRUCTURED_POINTS\nDIMENSIONS 2 2 2\nPOINT_DATA 8\nVECTORS v float\n"),
          MURAL_EUNSUP, "l.vtk:7:" },
        { LEG("ASCII\nDATASET STRUCTURED_POINTS\nDIMENSIONS 70000 2 2\nPOINT_DATA 280000\n"
              "SCALARS v short\nLOOKUP_TABLE default\n"), MURAL_ERANGE, "expected dimensions 1..65536" },
        { LEG("ASCII\nDATASET STRUCTURED_POINTS\nDIMENSIONS 2 2 2\nPOINT_DATA 8\nSCALARS v short\n"),
          MURAL_ETRUNC, "l.vtk:7: expected LOOKUP_TABLE name, got end of file" },
        { LEG(GOODL "1 2 3 4 5 6 7\n"), MURAL_ETRUNC, "" },
        { LEG(GOODL "1 2 3 4 70000 6 7 8\n"), MURAL_EFORMAT,
          "l.vtk:11: expected a int16 value (sample 4), got '70000'" },
        { LEG(GOODL "1 2 3 4\n5 6 7 1.5\n"), MURAL_EFORMAT, "l.vtk:12:" },
        { "<VTKFile type=\"PolyData\">", MURAL_EUNSUP, "l.vtk:1: expected VTKFile type=\"ImageData\"" },
        { "<VTKFile type=\"ImageData\" compressor=\"vtkLZ4DataCompressor\">", MURAL_EUNSUP,
          "compressor vtkZLibDataCompressor" },
        { "<VTKFile type=\"ImageData\"><ImageData WholeExtent=\"0 1 0 1\">", MURAL_EFORMAT,
          "expected an extent of 6 integers" },
        { "<VTKFile type=\"ImageData\">\n<ImageData WholeExtent=\"0 1 0 1 0 1\" Direction=\"0 1 0 1 0 0 0 0 1\">",
          MURAL_EUNSUP, "l.vtk:2: expected Direction the identity" },
        { "<VTKFile type=\"ImageData\"><ImageData WholeExtent=\"0 1 0 1 0 1\"><Piece Extent=\"0 0 0 1 0 1\">",
          MURAL_EUNSUP, "a Piece covering the WholeExtent" },
        { "<VTKFile type=\"ImageData\"><ImageData WholeExtent=\"0 1 0 1 0 1\"><Piece Extent=\"0 1 0 1 0 1\">"
          "<PointData></PointData><CellData><DataArray type=\"Int16\" format=\"ascii\">1</DataArray>"
          "</CellData></Piece>", MURAL_EFORMAT, "a DataArray in PointData" },
        { "<VTKFile type=\"ImageData\"><ImageData WholeExtent=\"0 1 0 1 0 1\"><Piece Extent=\"0 1 0 1 0 1\">"
          "<PointData><DataArray type=\"Int64\" format=\"ascii\">1</DataArray>", MURAL_EUNSUP,
          "a DataArray type" },
        { "<VTKFile type=\"ImageData\"><ImageData WholeExtent=\"0 1 0 1 0 1\"><Piece Extent=\"0 1 0 1 0 1\">"
          "<PointData><DataArray type=\"Int16\" NumberOfComponents=\"3\" format=\"ascii\">", MURAL_EUNSUP,
          "one component" },
        { "<VTKFile type=\"ImageData\"><ImageData WholeExtent=\"0 1 0 1 0 1\"><Piece Extent=\"0 1 0 1 0 1\">"
          "<PointData><DataArray type=\"Int16\" format=\"appended\" offset=\"0\"/></PointData></Piece>"
          "</ImageData><AppendedData encoding=\"ascii85\">_AAAA", MURAL_EUNSUP, "encoding=\"raw\"" },
        { "<VTKFile type=\"ImageData\"><ImageData WholeExtent=\"0 1 0 1 0 1\"><Piece Extent=\"0 1 0 1 0 1\">"
          "<PointData><DataArray type=\"Int16\" format=\"appended\" offset=\"0\"/></PointData></Piece>"
          "</ImageData><AppendedData encoding=\"raw\">\n _\x10\0\0\0abcdefgh", MURAL_ETRUNC, "" },
        { "<VTKFile type=\"ImageData\"><ImageData WholeExtent=\"0 1 0 1 0 1\"><Piece Extent=\"0 1 0 1 0 1\">"
          "<PointData><DataArray type=\"Int16\" format=\"appended\" offset=\"0\"/></PointData></Piece>"
          "</ImageData><AppendedData encoding=\"raw\">\n _\x11\0\0\0abcdefghabcdefgh", MURAL_EFORMAT,
          "expected the array's 16 bytes, got a count of 17" },
        { "<VTKFile type=\"ImageData\"><ImageData WholeExtent=\"0 1 0 1 0 1\"><Piece Extent=\"0 1 0 1 0 1\">"
          "<PointData><DataArray type=\"Int16\" format=\"appended\" offset=\"0\"/></PointData></Piece>"
          "</ImageData>", MURAL_ETRUNC, "expected <AppendedData>, got end of file" },
        { "plain text", MURAL_EFORMAT, "expected <VTKFile>" },
    };
    for (size_t i = 0; i < sizeof cases / sizeof cases[0]; i++) {
        size_t len = strlen(cases[i].text);
        if (strstr(cases[i].text, "_\x10") || strstr(cases[i].text, "_\x11"))
            len = (size_t)(strchr(cases[i].text, '_') - cases[i].text) + 5 +
                  (strstr(cases[i].text, "_\x11") ? 16 : 8);
        FILE *f = fopen(path("l.vtk"), "wb");
        assert_non_null(f);
        assert_int_equal(fwrite(cases[i].text, 1, len, f), len);
        fclose(f);
        volume v;
        mural_error e = { 0 };
        int rc = vtk_load(path("l.vtk"), &v, &e);
        if (rc != cases[i].code || (cases[i].msg && !strstr(e.msg, cases[i].msg)))
            print_message("case %zu: rc %d '%s'\n", i, rc, e.msg);
        assert_int_equal(rc, cases[i].code);
        if (rc) {
            assert_non_null(strstr(e.msg, cases[i].msg));
            assert_null(v.data);
        } else {
            volume_fini(&v);
        }
    }
}

/* zlib data: corrupt blocks, block sizes that do not add up, and a header declaring far
 * more than the file holds (refused before the volume is allocated) */
static void test_zlib_errors(void **state)
{
    (void)state;
    volume v;
    mural_error e = { 0 };
    make(&v, SMP_I16);
    assert_int_equal(vtk_write_vti(path("z.vti"), &v, SMP_I16, 1, 4, 64, &e), 0);
    volume_fini(&v);
    FILE *f = fopen(path("z.vti"), "r+b");
    assert_non_null(f);
    fseek(f, 0, SEEK_END);
    long size = ftell(f);
    char *b = malloc((size_t)size);
    fseek(f, 0, SEEK_SET);
    assert_int_equal(fread(b, 1, (size_t)size, f), (size_t)size);
    long us = (long)(strstr(b, "\n   _") - b) + 5;
    uint32_t nb;
    memcpy(&nb, b + us, 4);
    assert_true(nb > 4);
    /* corrupt the last block: a box of the first rows still loads (blocks after it are never read) */
    long data0 = us + 4 * (3 + (long)nb);
    fseek(f, size - 40, SEEK_SET);
    fputs("garbagegarbage", f);
    fclose(f);
    const int lo[3] = { 0, 0, 0 }, hi[3] = { NX, 2, 1 };
    assert_int_equal(vtk_load_box(path("z.vti"), lo, hi, &v, &e), 0);
    volume_fini(&v);
    assert_int_equal(vtk_load(path("z.vti"), &v, &e), MURAL_EFORMAT);
    assert_non_null(strstr(e.msg, "expected zlib block"));
    /* a block count that does not match the grid */
    memcpy(b + us, &(uint32_t){ nb + 1 }, 4);
    f = fopen(path("z2.vti"), "wb");
    fwrite(b, 1, (size_t)size, f);
    fclose(f);
    assert_int_equal(vtk_load(path("z2.vti"), &v, &e), MURAL_EFORMAT);
    assert_non_null(strstr(e.msg, "expected zlib blocks holding the grid's 540 bytes"));
    (void)data0;
    free(b);
    /* a legacy BINARY header for 2048^2 x 512 shorts over a few bytes: ETRUNC, nothing big
     * allocated (only the header buffer) */
    put_text(path("bomb.vtk"), LEG("BINARY\nDATASET STRUCTURED_POINTS\nDIMENSIONS 2048 2048 "
                                   "512\nPOINT_DATA 2147483648\nSCALARS v short\nLOOKUP_TABLE "
                                   "default\nabcd"));
    mem_fail_after(1);
    int rc = vtk_load(path("bomb.vtk"), &v, &e);
    mem_fail_after(-1);
    assert_int_equal(rc, MURAL_ETRUNC);
    put_text(path("bomb.vtk"), LEG("ASCII\nDATASET STRUCTURED_POINTS\nDIMENSIONS 2048 2048 "
                                   "512\nPOINT_DATA 2147483648\nSCALARS v short\nLOOKUP_TABLE "
                                   "default\n1 2 3\n"));
    mem_fail_after(1);
    rc = vtk_load(path("bomb.vtk"), &v, &e);
    mem_fail_after(-1);
    assert_int_equal(rc, MURAL_ETRUNC);
}

int main(int argc, char **argv)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_types_and_layouts),
        cmocka_unit_test(test_extent_origin),
        cmocka_unit_test(test_inline),
        cmocka_unit_test(test_malformed),
        cmocka_unit_test(test_zlib_errors),
    };
    if (argc > 1) cmocka_set_test_filter(argv[1]);
    return cmocka_run_group_tests_name("vtk", tests, setup, teardown);
}
