/* Tests for core/stl.h: the bunny written as binary and ASCII STL reads back as the PLY's
 * triangles with bit-identical corners, merged into exactly the distinct positions (counted
 * here independently by sorting), numbered in order of first use, and equal to the PLY's
 * mesh vertex for vertex after that renumbering; binary files that start with "solid";
 * files written byte by byte (several solids, CRLF, upper-case keywords, -0); malformed
 * files rejected with the line or byte offset and what was expected; allocation failures. */
#include "core/err.h"
#include "core/mem.h"
#include "core/mesh.h"
#include "core/ply.h"
#include "core/stl.h"

#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

#include "tests/test_main.h"

static char dir[64];

static int setup(void **state)
{
    (void)state;
    strcpy(dir, "/tmp/mural_stl_XXXXXX");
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
    static char b[256];
    snprintf(b, sizeof b, "%s/%s", dir, n);
    return b;
}

static int cmp12(const void *a, const void *b) { return memcmp(a, b, 12); }

/* distinct positions the triangles of m use (sorted copies of their bytes) */
static size_t distinct_used(const mesh *m)
{
    float *p = malloc(sizeof(float) * 9 * (m->ntris + 1));
    assert_non_null(p);
    for (size_t i = 0; i < 3 * m->ntris; i++) memcpy(p + 3 * i, m->pos + 3 * m->tri[i], 12);
    qsort(p, 3 * m->ntris, 12, cmp12);
    size_t n = 0;
    for (size_t i = 0; i < 3 * m->ntris; i++) n += i == 0 || memcmp(p + 3 * i, p + 3 * (i - 1), 12);
    free(p);
    return n;
}

static void check_like(const mesh *ply, const mesh *stl)
{
    assert_int_equal(stl->ntris, ply->ntris);
    assert_null(stl->nrm);
    assert_null(stl->col);
    assert_int_equal(stl->nverts, distinct_used(ply));
    uint32_t next = 0;
    for (size_t i = 0; i < 3 * ply->ntris; i++) {
        assert_memory_equal(stl->pos + 3 * stl->tri[i], ply->pos + 3 * ply->tri[i], 12);
        assert_true(stl->tri[i] <= next);   /* first use order */
        if (stl->tri[i] == next) next++;
    }
    assert_int_equal(next, stl->nverts);
}

static void test_bunny_roundtrip(void **state)
{
    (void)state;
    mesh ply, stl;
    mural_error e = { 0 };
    assert_int_equal(ply_load("tests/data/bunny.ply", &ply, &e), 0);
    for (int bin = 0; bin < 2; bin++) {
        assert_int_equal(stl_write(path("b.stl"), &ply, bin, &e), 0);
        int rc = stl_load(path("b.stl"), &stl, &e);
        if (rc) print_message("%s\n", e.msg);
        assert_int_equal(rc, 0);
        check_like(&ply, &stl);
        assert_int_equal(mesh_validate(&stl), 0);
        mesh_fini(&stl);
    }
    /* the bunny's vertices are all used and distinct: the STL is the PLY's mesh renumbered */
    assert_int_equal(distinct_used(&ply), ply.nverts);
    mesh_fini(&ply);
}

static void le32(unsigned char *p, uint32_t u)
{
    for (int i = 0; i < 4; i++) p[i] = (unsigned char)(u >> (8 * i));
}

static void lef(unsigned char *p, float f)
{
    uint32_t u;
    memcpy(&u, &f, 4);
    le32(p, u);
}

/* two triangles sharing an edge; the header starts with "solid" as some exporters write */
static size_t binary_quad(unsigned char *b, float zero)
{
    memset(b, 0, 184);
    memcpy(b, "solid but binary", 16);
    le32(b + 80, 2);
    const float c[2][9] = { { 0, 0, 0, 1, 0, 0, 1, 1, 0 }, { 0, 0, 0, 1, 1, 0, 0, 1, 0 } };
    for (int t = 0; t < 2; t++)
        for (int k = 0; k < 9; k++) lef(b + 84 + 50 * t + 12 + 4 * k, c[t][k] == 0 ? zero : c[t][k]);
    return 184;
}

static void test_small_files(void **state)
{
    (void)state;
    unsigned char b[200];
    mesh m;
    mural_error e = { 0 };
    size_t n = binary_quad(b, 0.0f);
    assert_int_equal(stl_parse(b, n, "q.stl", &m, &e), 0);
    assert_int_equal(m.ntris, 2);
    assert_int_equal(m.nverts, 4);
    const uint32_t want[6] = { 0, 1, 2, 0, 2, 3 };
    assert_memory_equal(m.tri, want, sizeof want);
    mesh_fini(&m);
    n = binary_quad(b, -0.0f);   /* -0 merges with +0 (here: all zeros are -0) */
    lef(b + 84 + 12, 0.0f);      /* the first corner's x is +0 */
    assert_int_equal(stl_parse(b, n, "q.stl", &m, &e), 0);
    assert_int_equal(m.nverts, 4);
    mesh_fini(&m);
    const char *a = "SOLID one\r\n FACET NORMAL 0 0 1\r\n  OUTER LOOP\r\n   VERTEX 0 0 0\r\n"
                    "   vertex 1 0 0\r\n   vertex 1 1 0\r\n  endloop\r\n endfacet\r\nendsolid one\r\n"
                    "solid two\nfacet normal 0 0 0 outer loop vertex 0 0 0 vertex 1 1 0 vertex "
                    "0 1e0 0 endloop endfacet endsolid\n";
    assert_int_equal(stl_parse((const uint8_t *)a, strlen(a), "a.stl", &m, &e), 0);
    assert_int_equal(m.ntris, 2);
    assert_int_equal(m.nverts, 4);
    assert_memory_equal(m.tri, want, sizeof want);
    mesh_fini(&m);
    const char *empty = "solid nothing\nendsolid nothing\n";
    assert_int_equal(stl_parse((const uint8_t *)empty, strlen(empty), "e.stl", &m, &e), 0);
    assert_int_equal(m.ntris, 0);
    mesh_fini(&m);
}

static void test_malformed(void **state)
{
    (void)state;
    static const struct { const char *text; int code; const char *msg; } cases[] = {
        { "", MURAL_ETRUNC, "e.stl: expected an STL file" },
        { "ply\nformat ascii 1.0\n", MURAL_EFORMAT, "e.stl: expected an STL file" },
        { "solid x\nfacet normal 0 0 1\nouter loop\nvertex 0 0 0\nvertex 1 0\n", MURAL_ETRUNC,
          "e.stl:5: expected a vertex z, got end of file" },
        { "solid x\nfacet normal 0 0 1\nouter loop\nvertex 0 0 0\nvertex 1 0 0\n", MURAL_ETRUNC,
          "e.stl:5: expected vertex, got end of file" },
        { "solid x\nfacet normal 0 0 1\nouter loop\nvertex 0 0 nan\n", MURAL_EFORMAT,
          "e.stl:4: expected a vertex z (a finite number), got 'nan'" },
        { "solid x\nfacet normal 0 0 1\nouter loop\nvertex 0 0 1e99\n", MURAL_EFORMAT, "e.stl:4:" },
        { "solid x\nfacet normal 0 0 1\nouter loop\nvertex 0 0 0\nvertex 0 0 0\nvertex 0 0 0\n"
          "vertex 1 1 1\nendloop\nendfacet\nendsolid\n", MURAL_EFORMAT,
          "e.stl:7: expected 'endloop', got 'vertex'" },
        { "solid x\nfacet normal 0 0 1\nouter loop\nvertex 0 0 0x\n", MURAL_EFORMAT, "e.stl:4:" },
        { "solid x\nfacet\n", MURAL_ETRUNC, "e.stl:2: expected normal" },
        { "solid x\nface normal 0 0 1\n", MURAL_EFORMAT,
          "e.stl:2: expected 'facet' or 'endsolid', got 'face'" },
        { "solid x\nendsolid\nhello\n", MURAL_EFORMAT, "e.stl:3: expected 'solid', got 'hello'" },
        { "solid x\n", MURAL_ETRUNC, "expected 'endsolid', got end of file" },
    };
    for (size_t i = 0; i < sizeof cases / sizeof cases[0]; i++) {
        mesh m;
        mural_error e = { 0 };
        int rc = stl_parse((const uint8_t *)cases[i].text, strlen(cases[i].text), "e.stl", &m, &e);
        if (rc != cases[i].code || !strstr(e.msg, cases[i].msg))
            print_message("case %zu: rc %d msg '%s'\n", i, rc, e.msg);
        assert_int_equal(rc, cases[i].code);
        assert_non_null(strstr(e.msg, cases[i].msg));
        assert_null(m.pos);
    }
    /* binary: a short file, a long one, a NaN with its byte offset, a count bomb */
    unsigned char b[260];
    size_t n = binary_quad(b, 0.0f);
    mesh m;
    mural_error e = { 0 };
    memcpy(b, "xxxxx", 5);   /* not "solid": binary by its look */
    assert_int_equal(stl_parse(b, n - 1, "b.stl", &m, &e), MURAL_ETRUNC);
    assert_non_null(strstr(e.msg, "b.stl: expected 184 bytes for the 2 triangles"));
    memset(b + n, 0, 10);
    assert_int_equal(stl_parse(b, n + 10, "b.stl", &m, &e), MURAL_EFORMAT);
    lef(b + 84 + 50 + 12 + 4 * 4, NAN);
    assert_int_equal(stl_parse(b, n, "b.stl", &m, &e), MURAL_EFORMAT);
    assert_non_null(strstr(e.msg, "b.stl: byte 162: expected a finite coordinate (triangle 1)"));
    le32(b + 80, 0xffffffffu);
    assert_int_equal(stl_parse(b, n, "b.stl", &m, &e), MURAL_ERANGE);
    le32(b + 80, 1u << 27);   /* within the limits but far more than the bytes */
    mem_fail_after(0);        /* refused before any allocation */
    int rc = stl_parse(b, n, "b.stl", &m, &e);
    mem_fail_after(-1);
    assert_int_equal(rc, MURAL_ETRUNC);
    assert_int_equal(stl_load(path("none.stl"), &m, &e) != 0, 1);
}

static void test_alloc_failures(void **state)
{
    (void)state;
    mesh ply;
    mural_error e = { 0 };
    assert_int_equal(ply_load("tests/data/bunny.ply", &ply, &e), 0);
    ply.ntris = 500;   /* a part of it is enough */
    assert_int_equal(stl_write(path("s.stl"), &ply, 0, &e), 0);
    mesh_fini(&ply);
    int ok = 0;
    for (long k = 0; k < 64 && !ok; k++) {
        mesh m;
        mem_fail_after(k);
        int rc = stl_load(path("s.stl"), &m, &e);
        mem_fail_after(-1);
        if (rc == 0) {
            ok = 1;
            assert_int_equal(m.ntris, 500);
            mesh_fini(&m);
        } else {
            assert_int_equal(rc, MURAL_ENOMEM);
            assert_null(m.pos);
        }
    }
    assert_true(ok);
}

int main(int argc, char **argv)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_bunny_roundtrip),
        cmocka_unit_test(test_small_files),
        cmocka_unit_test(test_malformed),
        cmocka_unit_test(test_alloc_failures),
    };
    if (argc > 1) cmocka_set_test_filter(argv[1]);
    return cmocka_run_group_tests_name("stl", tests, setup, teardown);
}
