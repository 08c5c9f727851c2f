/* Tests for the PLY reader and writer: the real bunny, one small mesh in all three encodings
 * (built here byte by byte, independently of the writer), colours and normals, skipped
 * properties and elements, and malformed inputs that must be rejected with the right code and
 * a message naming the place. */
#include "core/clock.h"
#include "core/err.h"
#include "core/mem.h"
#include "core/mesh.h"
#include "core/ply.h"

#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <unistd.h>

#include "tests/test_main.h"

/* ---- a byte builder for fixtures ---- */
typedef struct { uint8_t b[8192]; size_t n; int fmt; } bld;

static void put_s(bld *o, const char *s)
{
    size_t k = strlen(s);
    assert_true(o->n + k <= sizeof o->b);
    memcpy(o->b + o->n, s, k);
    o->n += k;
}

/* Appends v as a value of PLY type t ("uchar", "int16", "float", ...) in o->fmt. */
static void put_v(bld *o, const char *t, double v, int last)
{
    if (o->fmt == PLY_ASCII) {
        char s[64];
        if (!strcmp(t, "float") || !strcmp(t, "double")) snprintf(s, sizeof s, "%.9g", v);
        else snprintf(s, sizeof s, "%lld", (long long)v);
        put_s(o, s);
        put_s(o, last ? "\n" : " ");
        return;
    }
    uint8_t raw[8];
    int n;
    uint64_t u;
    if (!strcmp(t, "float")) { float f = (float)v; uint32_t w; memcpy(&w, &f, 4); u = w; n = 4; }
    else if (!strcmp(t, "double")) { memcpy(&u, &v, 8); n = 8; }
    else {
        n = !strcmp(t, "uchar") || !strcmp(t, "char") ? 1 : !strcmp(t, "short") ||
            !strcmp(t, "ushort") ? 2 : 4;
        u = (uint64_t)(long long)v;
    }
    for (int i = 0; i < n; i++)   /* little endian by arithmetic, then flipped for big */
        raw[o->fmt == PLY_BINARY_BE ? n - 1 - i : i] = (uint8_t)(u >> (8 * i));
    assert_true(o->n + (size_t)n <= sizeof o->b);
    memcpy(o->b + o->n, raw, (size_t)n);
    o->n += (size_t)n;
}

/* Five vertices (x y z, a double "quality" to skip, nx ny nz, uchar colour), a quad, a
 * triangle, a 2-corner face (skipped), and an extra "edge" element with a list to skip. */
static const float FX[5][3] = { { 0, 0, 0 }, { 1, 0, 0 }, { 1, 1, 0 }, { 0, 1, 0 }, { 2, 0.5f, -1.25f } };
static const uint8_t FC[5][3] = { { 255, 0, 0 }, { 0, 255, 0 }, { 0, 0, 255 }, { 10, 20, 30 }, { 1, 2, 3 } };

static void fixture(bld *o, int fmt)
{
    static const char *const names[] = { "ascii", "binary_little_endian", "binary_big_endian" };
    o->n = 0;
    o->fmt = fmt;
    char h[128];
    put_s(o, "ply\n");
    snprintf(h, sizeof h, "format %s 1.0\n", names[fmt]);
    put_s(o, h);
    put_s(o, "comment test fixture\nelement vertex 5\nproperty float x\nproperty float32 y\n"
             "property double quality\nproperty float z\nproperty float nx\nproperty float ny\n"
             "property float nz\nproperty uchar red\nproperty uint8 green\nproperty uchar blue\n"
             "element edge 2\nproperty list uchar short things\nproperty int vertex1\n"
             "element face 3\nproperty ushort flags\nproperty list int uint vertex_index\n"
             "end_header\n");
    for (int i = 0; i < 5; i++) {
        put_v(o, "float", FX[i][0], 0);
        put_v(o, "float", FX[i][1], 0);
        put_v(o, "double", 0.5 * i, 0);
        put_v(o, "float", FX[i][2], 0);
        put_v(o, "float", 0, 0);
        put_v(o, "float", 0, 0);
        put_v(o, "float", i & 1 ? -1 : 1, 0);
        for (int k = 0; k < 3; k++) put_v(o, "uchar", FC[i][k], k == 2);
    }
    for (int i = 0; i < 2; i++) {
        put_v(o, "uchar", 2, 0);
        put_v(o, "short", -7, 0);
        put_v(o, "short", 300, 0);
        put_v(o, "int", i, 1);
    }
    static const int faces[3][5] = { { 4, 0, 1, 2, 3 }, { 3, 1, 4, 2, 0 }, { 2, 3, 4, 0, 0 } };
    for (int f = 0; f < 3; f++) {
        put_v(o, "ushort", 65535, 0);
        put_v(o, "int", faces[f][0], 0);
        for (int k = 0; k < faces[f][0]; k++) put_v(o, "uint", faces[f][1 + k], k == faces[f][0] - 1);
    }
}

static void check_fixture(const mesh *m)
{
    static const uint32_t tri[3][3] = { { 0, 1, 2 }, { 0, 2, 3 }, { 1, 4, 2 } };
    assert_int_equal(m->nverts, 5);
    assert_int_equal(m->ntris, 3);
    assert_non_null(m->nrm);
    assert_non_null(m->col);
    for (int i = 0; i < 5; i++) {
        for (int k = 0; k < 3; k++) assert_true(m->pos[3 * i + k] == FX[i][k]);
        assert_true(m->nrm[3 * i + 2] == (i & 1 ? -1.0f : 1.0f));
        for (int k = 0; k < 3; k++) assert_int_equal(m->col[4 * i + k], FC[i][k]);
        assert_int_equal(m->col[4 * i + 3], 255);
    }
    for (int t = 0; t < 3; t++)
        for (int k = 0; k < 3; k++) assert_int_equal(m->tri[3 * t + k], tri[t][k]);
}

static void test_three_encodings(void **state)
{
    (void)state;
    for (int fmt = 0; fmt < 3; fmt++) {
        bld o;
        fixture(&o, fmt);
        mesh m;
        mural_error e = { 0 };
        int rc = ply_parse(o.b, o.n, "fix.ply", &m, &e);
        if (rc) fprintf(stderr, "fmt %d: %s\n", fmt, e.msg);
        assert_int_equal(rc, 0);
        check_fixture(&m);
        mesh_fini(&m);
    }
}

/* Every sized type name, integer coordinates, lists skipped inside the vertex element and a
 * face list with int8 count and uint16 items, in ascii and big-endian binary. */
static void test_type_names(void **state)
{
    (void)state;
    for (int fmt = 0; fmt < 3; fmt += 2) {
        bld o;
        o.n = 0;
        o.fmt = fmt;
        put_s(&o, fmt ? "ply\nformat binary_big_endian 1.0\n" : "ply\nformat ascii 1.0\n");
        put_s(&o, "element vertex 3\nproperty int8 x\nproperty int16 y\nproperty uint16 skip1\n"
                  "property list uint8 float64 skiplist\nproperty int32 z\nproperty uint32 skip2\n"
                  "property float64 skip3\nelement face 1\n"
                  "property list int8 uint16 vertex_indices\nend_header\n");
        static const int xyz[3][3] = { { -5, -300, 70000 }, { 127, 32767, -2147483647 }, { 0, 1, 2 } };
        for (int i = 0; i < 3; i++) {
            put_v(&o, "char", xyz[i][0], 0);
            put_v(&o, "short", xyz[i][1], 0);
            put_v(&o, "ushort", 65535, 0);
            put_v(&o, "uchar", 2, 0);
            put_v(&o, "double", 1.5, 0);
            put_v(&o, "double", -2.5, 0);
            put_v(&o, "int", xyz[i][2], 0);
            put_v(&o, "uint", 4000000000.0, 0);
            put_v(&o, "double", 3.25, 1);
        }
        put_v(&o, "char", 3, 0);
        put_v(&o, "ushort", 2, 0);
        put_v(&o, "ushort", 0, 0);
        put_v(&o, "ushort", 1, 1);
        mesh m;
        mural_error e = { 0 };
        int rc = ply_parse(o.b, o.n, "types.ply", &m, &e);
        if (rc) fprintf(stderr, "%s\n", e.msg);
        assert_int_equal(rc, 0);
        assert_int_equal(m.nverts, 3);
        for (int i = 0; i < 3; i++)
            for (int k = 0; k < 3; k++) assert_true(m.pos[3 * i + k] == (float)xyz[i][k]);
        assert_int_equal(m.ntris, 1);
        assert_int_equal(m.tri[0], 2); assert_int_equal(m.tri[1], 0); assert_int_equal(m.tri[2], 1);
        mesh_fini(&m);
        /* the same file with an index past the vertices */
        o.b[o.n - 6] = fmt ? 0xff : '9';
        if (fmt) o.b[o.n - 5] = 0xff;
        rc = ply_parse(o.b, o.n, "types.ply", &m, &e);
        assert_int_equal(rc, MURAL_EFORMAT);
        assert_non_null(strstr(e.msg, fmt ? "vertex index 65535" : "vertex index 9"));
        assert_non_null(strstr(e.msg, fmt ? "byte" : "types.ply:17: vertex index 9"));
    }
}

static int parse_str(const char *s, mesh *m, mural_error *e)
{
    err_clear(e);
    return ply_parse((const uint8_t *)s, strlen(s), "t.ply", m, e);
}

static void test_float_colours_and_alpha(void **state)
{
    (void)state;
    mesh m;
    mural_error e;
    const char *s = "ply\r\nformat ascii 1.0\r\nelement vertex 3\r\nproperty double x\r\n"
                    "property double y\r\nproperty double z\r\nproperty float red\r\n"
                    "property float green\r\nproperty float blue\r\nproperty uchar alpha\r\n"
                    "element face 1\r\nproperty list uint8 int32 vertex_indices\r\nend_header\r\n"
                    "\r\n0 0 0 1 0.5 0 7\r\n1e0 0 0 2 -1 0.2 8\r\n0 1 0 0 0 1 9\r\n3 0 1 2";
    assert_int_equal(parse_str(s, &m, &e), 0);
    assert_int_equal(m.ntris, 1);
    assert_null(m.nrm);
    /* 0.5 * 255 = 127.5 rounds to 128; out-of-range values clamp */
    assert_int_equal(m.col[0], 255); assert_int_equal(m.col[1], 128); assert_int_equal(m.col[2], 0);
    assert_int_equal(m.col[3], 7);
    assert_int_equal(m.col[4], 255); assert_int_equal(m.col[5], 0); assert_int_equal(m.col[6], 51);
    assert_int_equal(m.col[11], 9);
    assert_true(m.pos[3] == 1.0f);
    mesh_fini(&m);
}

/* Faces before vertices, degenerate faces skipped, a second index list ignored. */
static void test_order_and_degenerate(void **state)
{
    (void)state;
    mesh m;
    mural_error e;
    const char *s = "ply\nformat ascii 1.0\nelement face 5\nproperty list uchar int vertex_indices\n"
                    "property list uchar int vertex_index\nelement vertex 4\nproperty float x\n"
                    "property float y\nproperty float z\nproperty float x\nend_header\n"
                    "0 0\n1 3 1 2\n2 0 1 3 9 9 9\n3 3 2 1 0\n4 0 1 2 3 1 0\n"
                    "1 0 0 7\n2 0 0 7\n3 0 0 7\n4 0 0 7\n";
    int rc = parse_str(s, &m, &e);
    if (rc) fprintf(stderr, "%s\n", e.msg);
    assert_int_equal(rc, 0);
    assert_int_equal(m.nverts, 4);
    static const uint32_t want[] = { 3, 2, 1, 0, 1, 2, 0, 2, 3 };
    assert_int_equal(m.ntris, 3);
    for (int i = 0; i < 9; i++) assert_int_equal(m.tri[i], want[i]);
    /* the first "x" is the one used */
    for (int i = 0; i < 4; i++) assert_true(m.pos[3 * i] == (float)(i + 1));
    mesh_fini(&m);
}

static void test_bunny(void **state)
{
    (void)state;
    const char *path = "tests/data/bunny.ply";
    mesh m;
    mural_error e = { 0 };
    int rc = ply_load(path, &m, &e);
    if (rc) fprintf(stderr, "%s\n", e.msg);
    assert_int_equal(rc, 0);
    assert_int_equal(m.nverts, 37706);
    assert_int_equal(m.ntris, 75408);
    /* the body is 12 bytes per vertex and 13 per triangle: the file size agrees */
    struct stat st;
    assert_int_equal(stat(path, &st), 0);
    assert_true((size_t)st.st_size > 37706u * 12 + 75408u * 13);
    assert_true((size_t)st.st_size - (37706u * 12 + 75408u * 13) < 400);
    for (size_t i = 0; i < 3 * m.ntris; i++) assert_true(m.tri[i] < m.nverts);
    assert_int_equal(mesh_validate(&m), 0);
    box3 b = mesh_bounds(&m);
    float dx = b.hi.x - b.lo.x, dy = b.hi.y - b.lo.y, dz = b.hi.z - b.lo.z;
    assert_true(dx > 0.01f && dy > 0.01f && dz > 0.01f);
    assert_true(dx < 100 && dy < 100 && dz < 100);
    /* a bunny is neither a needle nor a sheet */
    assert_true(dx < 4 * dy && dy < 4 * dx && dz < 4 * dx);
    /* every vertex is used by some triangle in this closed-ish scan */
    uint8_t *used = calloc(m.nverts, 1);
    assert_non_null(used);
    for (size_t i = 0; i < 3 * m.ntris; i++) used[m.tri[i]] = 1;
    size_t nused = 0;
    for (size_t i = 0; i < m.nverts; i++) nused += used[i];
    free(used);
    assert_true(nused > m.nverts * 99 / 100);
    mesh_fini(&m);
}

static void test_write_roundtrip(void **state)
{
    (void)state;
    bld o;
    fixture(&o, PLY_BINARY_LE);
    mesh m;
    mural_error e = { 0 };
    assert_int_equal(ply_parse(o.b, o.n, "fix.ply", &m, &e), 0);
    char path[] = "/tmp/mural_ply_XXXXXX";
    int fd = mkstemp(path);
    assert_true(fd >= 0);
    close(fd);
    for (int fmt = 0; fmt < 3; fmt++) {
        assert_int_equal(ply_write(path, &m, fmt, &e), 0);
        mesh r;
        int rc = ply_load(path, &r, &e);
        if (rc) fprintf(stderr, "%s\n", e.msg);
        assert_int_equal(rc, 0);
        check_fixture(&r);
        mesh_fini(&r);
    }
    assert_int_equal(ply_write(path, &m, 7, &e), MURAL_EINVAL);
    m.tri[4] = 5;
    assert_int_equal(ply_write(path, &m, PLY_ASCII, &e), MURAL_EINVAL);
    unlink(path);
    mesh_fini(&m);
}

static void test_truncated_everywhere(void **state)
{
    (void)state;
    for (int fmt = 0; fmt < 3; fmt++) {
        bld o;
        fixture(&o, fmt);
        const char *eh = strstr((const char *)o.b, "end_header\n");
        assert_non_null(eh);
        size_t body = (size_t)(eh - (const char *)o.b) + 11;
        for (size_t n = 0; n < o.n; n++) {
            mesh m;
            mural_error e = { 0 };
            int rc = ply_parse(o.b, n, "cut.ply", &m, &e);
            if (fmt == PLY_ASCII && n == o.n - 1) {   /* only the final newline is gone */
                assert_int_equal(rc, 0);
                mesh_fini(&m);
                continue;
            }
            if (rc != MURAL_ETRUNC && !(fmt == PLY_ASCII && rc == MURAL_EFORMAT) &&
                !(n < body && rc == MURAL_EFORMAT))
                fail_msg("fmt %d len %zu: rc %d %s", fmt, n, rc, e.msg);
            assert_null(m.pos);
            assert_true(strstr(e.msg, "cut.ply") != NULL);
            if (n >= body && fmt != PLY_ASCII) assert_int_equal(rc, MURAL_ETRUNC);
        }
    }
}

/* An element without properties holds empty records: a count of 2^32 - 1 of them in a tiny
 * file must not cost 2^32 steps (a share load parses the file six times); data after such
 * an element's records is still refused in ascii as before. */
static void test_empty_element_count(void **state)
{
    (void)state;
    mesh m;
    mural_error e;
    const char *bin = "ply\nformat binary_little_endian 1.0\nelement junk 4294967295\n"
                      "element vertex 1\nproperty float x\nproperty float y\nproperty float z\n"
                      "end_header\n\0\0\0\0\0\0\0\0\0\0\0\0";
    size_t blen = strlen(bin) + 12;
    const char *asc = "ply\nformat ascii 1.0\nelement vertex 1\nproperty float x\n"
                      "property float y\nproperty float z\nelement junk 4294967295\nend_header\n"
                      "1 2 3\n";
    double t0 = clock_now();
    assert_int_equal(ply_parse((const uint8_t *)bin, blen, "t.ply", &m, &e), 0);
    assert_int_equal(m.nverts, 1);
    mesh_fini(&m);
    assert_int_equal(parse_str(asc, &m, &e), 0);
    assert_int_equal(m.nverts, 1);
    assert_true(m.pos[2] == 3.0f);
    mesh_fini(&m);
    double dt = clock_now() - t0;
    if (dt > 1.0) fail_msg("empty records took %.2f s", dt);
    const char *before = "ply\nformat ascii 1.0\nelement junk 4294967295\nelement vertex 1\n"
                         "property float x\nproperty float y\nproperty float z\nend_header\n"
                         "1 2 3\n";
    assert_int_equal(parse_str(before, &m, &e), MURAL_EFORMAT);
    assert_non_null(strstr(e.msg, "junk"));
}

static void test_counts(void **state)
{
    (void)state;
    mesh m;
    mural_error e;
    /* 2^31 vertices in a tiny file: refused before allocating */
    const char *big = "ply\nformat binary_little_endian 1.0\nelement vertex 2147483648\n"
                      "property float x\nproperty float y\nproperty float z\nend_header\nabcdefgh";
    assert_int_equal(parse_str(big, &m, &e), MURAL_ETRUNC);
    assert_non_null(strstr(e.msg, "t.ply"));
    const char *huge = "ply\nformat ascii 1.0\nelement vertex 99999999999999999999999\n"
                       "property float x\nend_header\n";
    assert_int_equal(parse_str(huge, &m, &e), MURAL_ERANGE);
    assert_non_null(strstr(e.msg, "t.ply:3"));
    /* a list whose count runs past the end */
    const char *lst = "ply\nformat binary_big_endian 1.0\nelement vertex 0\nproperty float x\n"
                      "property float y\nproperty float z\nelement face 1\n"
                      "property list uint int vertex_indices\nend_header\n\x7f\xff\xff\xff\1\1\1\1";
    assert_int_equal(ply_parse((const uint8_t *)lst, strlen(lst), "t.ply", &m, &e), MURAL_ETRUNC);
    assert_non_null(strstr(e.msg, "byte"));
    /* fewer records than declared (ascii) */
    const char *few = "ply\nformat ascii 1.0\nelement vertex 3\nproperty float x\nproperty float y\n"
                      "property float z\nend_header\n0 0 0\n1 1 1\n";
    assert_int_equal(parse_str(few, &m, &e), MURAL_ETRUNC);
    /* more values than declared on a line */
    const char *more = "ply\nformat ascii 1.0\nelement vertex 2\nproperty float x\nproperty float y\n"
                       "property float z\nend_header\n0 0 0 5\n1 1 1\n";
    assert_int_equal(parse_str(more, &m, &e), MURAL_EFORMAT);
    assert_non_null(strstr(e.msg, "t.ply:8"));
    /* a record cut short by a newline */
    const char *split = "ply\nformat ascii 1.0\nelement vertex 2\nproperty float x\nproperty float y\n"
                        "property float z\nend_header\n0 0\n0 1 1 1\n";
    assert_int_equal(parse_str(split, &m, &e), MURAL_EFORMAT);
    assert_non_null(strstr(e.msg, "t.ply:8"));
    assert_non_null(strstr(e.msg, "\"z\""));
}

static void test_malformed(void **state)
{
    (void)state;
    mesh m;
    mural_error e;
    static const struct { const char *s; int rc; const char *where; } cases[] = {
        { "plx\nformat ascii 1.0\nend_header\n", MURAL_EFORMAT, "t.ply:1" },
        { "ply\nformat ascii 1.0\nelemnt vertex 1\nend_header\n", MURAL_EFORMAT, "t.ply:3" },
        { "ply\nformat ascii 1.0\nelement vertex 1\nproperty float x\n", MURAL_ETRUNC, "end_header" },
        { "ply\nformat binary_little_endian 1.0\nelement vertex 1\nproperty float x\n"
          "property float y\nproperty float z\n\1\2\3\4\5\6\7\10\11\12\13\14\n", MURAL_EFORMAT, "t.ply:7" },
        { "ply\nformat ebcdic 1.0\nend_header\n", MURAL_EFORMAT, "t.ply:2" },
        { "ply\nformat ascii 2.0\nend_header\n", MURAL_EUNSUP, "t.ply:2" },
        { "ply\nelement vertex 1\nend_header\n", MURAL_EFORMAT, "t.ply:2" },
        { "ply\nformat ascii 1.0\nend_header\n", 0, NULL },
        { "ply\nformat ascii 1.0\nelement vertex 1\nproperty floot x\nend_header\n", MURAL_EFORMAT, "t.ply:4" },
        { "ply\nformat ascii 1.0\nelement vertex 1\nproperty list float x\nend_header\n", MURAL_EFORMAT, "t.ply:4" },
        { "ply\nformat ascii 1.0\nelement vertex -1\nend_header\n", MURAL_EFORMAT, "t.ply:3" },
        { "ply\nformat ascii 1.0\nproperty float x\nend_header\n", MURAL_EFORMAT, "t.ply:3" },
        { "ply\nformat ascii 1.0\nelement vertex 1\nproperty float x\nproperty float y\nend_header\n1 2\n",
          MURAL_EFORMAT, "x, y or z" },
        { "ply\nformat ascii 1.0\nelement vertex 1\nproperty float x\nproperty float y\nproperty float z\n"
          "element face 1\nproperty uchar n\nend_header\n1 2 3\n4\n", MURAL_EFORMAT, "vertex_indices" },
        /* index out of range, negative, non-integer */
        { "ply\nformat ascii 1.0\nelement vertex 3\nproperty float x\nproperty float y\nproperty float z\n"
          "element face 2\nproperty list uchar int vertex_indices\nend_header\n0 0 0\n1 0 0\n0 1 0\n"
          "3 0 1 2\n3 0 1 3\n", MURAL_EFORMAT, "t.ply:14: vertex index 3" },
        { "ply\nformat ascii 1.0\nelement vertex 3\nproperty float x\nproperty float y\nproperty float z\n"
          "element face 1\nproperty list uchar int vertex_indices\nend_header\n0 0 0\n1 0 0\n0 1 0\n"
          "3 0 -1 2\n", MURAL_EFORMAT, "t.ply:13" },
        { "ply\nformat ascii 1.0\nelement vertex 3\nproperty float x\nproperty float y\nproperty float z\n"
          "element face 1\nproperty list uchar float vertex_indices\nend_header\n0 0 0\n1 0 0\n0 1 0\n"
          "3 0 1.5 2\n", MURAL_EFORMAT, "face 0" },
        /* non-numeric and out-of-type-range tokens */
        { "ply\nformat ascii 1.0\nelement vertex 1\nproperty float x\nproperty float y\nproperty float z\n"
          "end_header\n0 zero 0\n", MURAL_EFORMAT, "t.ply:8" },
        { "ply\nformat ascii 1.0\nelement vertex 1\nproperty float x\nproperty float y\nproperty float z\n"
          "property uchar red\nproperty uchar green\nproperty uchar blue\n"
          "end_header\n0 0 0 1 256 3\n", MURAL_EFORMAT, "\"green\"" },
        { "ply\nformat ascii 1.0\nelement vertex 1\nproperty float x\nproperty float y\nproperty float z\n"
          "end_header\n0 1e39 0\n", MURAL_EFORMAT, "t.ply:8" },
        { "ply\nformat ascii 1.0\nelement vertex 1\nproperty float x\nproperty float y\nproperty float z\n"
          "end_header\n0 nan 0\n", MURAL_EFORMAT, "t.ply:8" },
        { "ply\nformat ascii 1.0\nelement vertex 1\nproperty float x\nproperty float y\nproperty float z\n"
          "element vertex 1\nproperty float x\nend_header\n", MURAL_EFORMAT, "second" },
    };
    for (size_t i = 0; i < sizeof cases / sizeof cases[0]; i++) {
        int rc = parse_str(cases[i].s, &m, &e);
        if (rc != cases[i].rc || (cases[i].where && !strstr(e.msg, cases[i].where)))
            fail_msg("case %zu: rc %d (want %d) msg \"%s\"", i, rc, cases[i].rc, e.msg);
        if (rc == 0) mesh_fini(&m);
        else assert_null(m.pos);
    }
    assert_int_equal(ply_load("/nonexistent/x.ply", &m, &e), MURAL_ENOENT);
    assert_int_equal(ply_parse(NULL, 0, NULL, &m, &e), MURAL_EFORMAT);
    assert_non_null(strstr(e.msg, "<memory>"));
}

static void test_alloc_failures(void **state)
{
    (void)state;
    bld o;
    fixture(&o, PLY_BINARY_BE);
    int ok = 0;
    for (long k = 0; k < 20 && !ok; k++) {
        mesh m;
        mural_error e = { 0 };
        mem_fail_after(k);
        int rc = ply_parse(o.b, o.n, "f.ply", &m, &e);
        mem_fail_after(-1);
        if (rc == 0) { check_fixture(&m); mesh_fini(&m); ok = 1; }
        else { assert_int_equal(rc, MURAL_ENOMEM); assert_null(m.pos); }
    }
    assert_true(ok);
}

int main(int argc, char **argv)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_three_encodings),
        cmocka_unit_test(test_float_colours_and_alpha),
        cmocka_unit_test(test_type_names),
        cmocka_unit_test(test_order_and_degenerate),
        cmocka_unit_test(test_bunny),
        cmocka_unit_test(test_write_roundtrip),
        cmocka_unit_test(test_truncated_everywhere),
        cmocka_unit_test(test_counts),
        cmocka_unit_test(test_empty_element_count),
        cmocka_unit_test(test_malformed),
        cmocka_unit_test(test_alloc_failures),
    };
    if (argc > 1) cmocka_set_test_filter(argv[1]);
    return cmocka_run_group_tests_name("ply", tests, NULL, NULL);
}
