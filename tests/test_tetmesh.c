/* Tests for the tetrahedral-mesh loaders (core/tetmesh.h): VTK legacy ASCII and BINARY
 * (written here from a mesh, read back identically), attribute skipping and choosing the
 * scalar by name, other cell types and the VTK 5 layout refused clearly, malformed input
 * with line and byte offset, counts larger than the file refused before allocating,
 * allocation failures, the TetGen pair (bases 0 and 1, 10-node rows, comments), the shipped
 * grids (the TetGen and VTK bunny agree), and sub-meshes. */
#include "core/err.h"
#include "core/fileio.h"
#include "core/mem.h"
#include "core/tetmesh.h"

#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "tests/test_main.h"

static int vtk(const char *s, tetmesh *m, mural_error *e)
{
    err_clear(e);
    return tetmesh_parse_vtk((const uint8_t *)s, strlen(s), "t.vtk", NULL, m, e);
}

static const char *HEAD = "# vtk DataFile Version 3.0\ntwo tets\nASCII\nDATASET UNSTRUCTURED_GRID\n";

static void test_vtk_ascii(void **state)
{
    (void)state;
    char s[2048];
    snprintf(s, sizeof s, "%sPOINTS 5 float\n0 0 0 1 0 0 0 1 0\n0 0 1 1 1 1\n"
             "CELLS 2 10\n4 0 1 2 3\n4 1 2 3 4\nCELL_TYPES 2\n10\n10\n"
             "CELL_DATA 2\nSCALARS id int 1\nLOOKUP_TABLE default\n7 8\n"
             "POINT_DATA 5\nVECTORS v float\n1 2 3 1 2 3 1 2 3 1 2 3 1 2 3\n"
             "SCALARS two float 2\n1 2 3 4 5 6 7 8 9 10\n"
             "SCALARS temp double\nLOOKUP_TABLE default\n0.5 1.5 2.5 3.5 4.5\n"
             "FIELD more 1\nx 1 5 float\n9 9 9 9 9\n", HEAD);
    tetmesh m;
    mural_error e;
    assert_int_equal(vtk(s, &m, &e), 0);
    assert_int_equal(m.nverts, 5);
    assert_int_equal(m.ncells, 2);
    assert_int_equal(tetmesh_validate(&m), 0);
    assert_true(m.cell[4] == 1 && m.cell[7] == 4);
    assert_true(m.pos[14] == 1.0f && m.pos[3] == 1.0f);
    for (int i = 0; i < 5; i++) assert_true(m.val[i] == 0.5f + i);
    tetmesh_fini(&m);
    /* choosing by name: the FIELD array */
    err_clear(&e);
    assert_int_equal(tetmesh_parse_vtk((const uint8_t *)s, strlen(s), "t.vtk", "x", &m, &e), 0);
    assert_true(m.val[0] == 9.0f);
    tetmesh_fini(&m);
    assert_int_equal(tetmesh_parse_vtk((const uint8_t *)s, strlen(s), "t.vtk", "nope", &m, &e),
                     MURAL_EFORMAT);
    assert_non_null(strstr(e.msg, "named POINT_DATA"));
    assert_null(m.pos);
}

static void put_be(uint8_t **p, uint32_t v)
{
    for (int i = 3; i >= 0; i--) *(*p)++ = (uint8_t)(v >> (8 * i));
}

/* A binary file of the same two cells, double points and float scalars. */
static size_t binary_file(uint8_t *buf)
{
    uint8_t *p = buf;
    const char *h = "# vtk DataFile Version 4.2\nbin\nBINARY\nDATASET UNSTRUCTURED_GRID\nPOINTS 5 double\n";
    memcpy(p, h, strlen(h));
    p += strlen(h);
    double pts[15] = { 0, 0, 0, 1, 0, 0, 0, 1, 0, 0, 0, 1, 1, 1, 1 };
    for (int i = 0; i < 15; i++) {
        uint64_t u;
        memcpy(&u, &pts[i], 8);
        put_be(&p, (uint32_t)(u >> 32));
        put_be(&p, (uint32_t)u);
    }
    const char *c = "\nCELLS 2 10\n";
    memcpy(p, c, strlen(c));
    p += strlen(c);
    uint32_t cells[10] = { 4, 0, 1, 2, 3, 4, 1, 2, 3, 4 };
    for (int i = 0; i < 10; i++) put_be(&p, cells[i]);
    const char *t = "\nCELL_TYPES 2\n";
    memcpy(p, t, strlen(t));
    p += strlen(t);
    put_be(&p, 10);
    put_be(&p, 10);
    const char *d = "\nPOINT_DATA 5\nSCALARS s float 1\nLOOKUP_TABLE default\n";
    memcpy(p, d, strlen(d));
    p += strlen(d);
    for (int i = 0; i < 5; i++) {
        float f = 0.25f * (float)i;
        uint32_t u;
        memcpy(&u, &f, 4);
        put_be(&p, u);
    }
    *p++ = '\n';
    return (size_t)(p - buf);
}

static void test_vtk_binary(void **state)
{
    (void)state;
    uint8_t buf[1024];
    size_t n = binary_file(buf);
    tetmesh m;
    mural_error e;
    err_clear(&e);
    assert_int_equal(tetmesh_parse_vtk(buf, n, "b.vtk", NULL, &m, &e), 0);
    assert_int_equal(m.nverts, 5);
    assert_int_equal(m.ncells, 2);
    assert_true(m.pos[12] == 1.0f && m.pos[13] == 1.0f && m.val[4] == 1.0f);
    assert_int_equal(m.cell[5], 2);
    tetmesh_fini(&m);
    /* every truncation fails cleanly (no crash, nothing held) */
    for (size_t k = 0; k + 1 < n; k++) {
        int rc = tetmesh_parse_vtk(buf, k, "b.vtk", NULL, &m, &e);
        assert_true(rc < 0);
        assert_null(m.pos);
    }
    /* allocation failures */
    for (long k = 0; k < 6; k++) {
        mem_fail_after(k);
        int rc = tetmesh_parse_vtk(buf, n, "b.vtk", NULL, &m, &e);
        mem_fail_after(-1);
        if (rc == 0) {
            tetmesh_fini(&m);
            break;
        }
        assert_int_equal(rc, MURAL_ENOMEM);
    }
}

static void expect_err(const char *body, int code, const char *needle)
{
    char s[2048];
    snprintf(s, sizeof s, "%s%s", HEAD, body);
    tetmesh m;
    mural_error e;
    int rc = vtk(s, &m, &e);
    if (rc != code || !strstr(e.msg, needle))
        fail_msg("%s -> %d '%s' (wanted %d, '%s')", body, rc, e.msg, code, needle);
    assert_null(m.pos);
}

static void test_vtk_errors(void **state)
{
    (void)state;
    const char *pts = "POINTS 4 float\n0 0 0 1 0 0 0 1 0 0 0 1\n";
    char b[1024];
    snprintf(b, sizeof b, "%sCELLS 1 5\n4 0 1 2 3\nCELL_TYPES 1\n12\nPOINT_DATA 4\n"
             "SCALARS s float\n1 2 3 4\n", pts);
    expect_err(b, MURAL_EUNSUP, "cell type 10");
    expect_err("POINTS 4 float\n0 0 0 1 0 0 0 1 0 0 0 1\nCELLS 1 9\n8 0 1 2 3 0 1 2 3\n",
               MURAL_EUNSUP, "tetrahedra only");
    snprintf(b, sizeof b, "%sCELLS 1 5\n3 0 1 2 3\n", pts);
    expect_err(b, MURAL_EUNSUP, "4 points a cell");
    snprintf(b, sizeof b, "%sCELLS 1 5\n4 0 1 2 9\nCELL_TYPES 1\n10\nPOINT_DATA 4\n"
             "SCALARS s float\n1 2 3 4\n", pts);
    expect_err(b, MURAL_EFORMAT, "indices < 4");
    snprintf(b, sizeof b, "%sCELLS 1 5\n4 0 1 2 3\nCELL_TYPES 1\n10\n", pts);
    expect_err(b, MURAL_EFORMAT, "POINT_DATA scalar");
    expect_err("POINTS 4 float\n0 0 0 1 0 0 0 1 0 0 0 x\n", MURAL_EFORMAT, "t.vtk:6 (byte");
    expect_err("POINTS 4 float\n0 0 0 1 0 0 0 1 0 0 0 x\n", MURAL_EFORMAT, "got x");
    expect_err("POINTS 100000000 float\n0 0 0\n", MURAL_ERANGE, "the file can hold");
    expect_err("POINTS 4 float\n0 0 0 1 0 0 0 1 0 0 0 1\nCELLS 100000000 500000000\n",
               MURAL_ERANGE, "the file can hold");
    expect_err("POINTS 4 quad\n", MURAL_EUNSUP, "data type");
    expect_err("POINTS 4 float\n0 0 0 1 0 0 0 1 0 0 0 1\nPOLYGONS 1 4\n", MURAL_EFORMAT, "POINTS, CELLS");
    tetmesh m;
    mural_error e;
    assert_int_equal(vtk("# vtk DataFile Version 5.1\nx\nASCII\nDATASET UNSTRUCTURED_GRID\n"
                         "POINTS 4 float\n0 0 0 1 0 0 0 1 0 0 0 1\nCELLS 2 4\nOFFSETS vtktypeint64\n",
                         &m, &e), MURAL_EUNSUP);
    assert_non_null(strstr(e.msg, "5.x"));
    assert_int_equal(vtk("# vtk DataFile Version 3.0\nx\nASCII\nDATASET STRUCTURED_POINTS\n", &m, &e),
                     MURAL_EUNSUP);
    assert_non_null(strstr(e.msg, "UNSTRUCTURED_GRID"));
    assert_int_equal(vtk("ply\n", &m, &e), MURAL_EFORMAT);
    assert_int_equal(vtk("# vtk DataFile Version 3.0\nx\nTEXT\n", &m, &e), MURAL_EFORMAT);
    assert_non_null(strstr(e.msg, "ASCII or BINARY"));
}

static int tg(const char *node, const char *ele, int attr, tetmesh *m, mural_error *e)
{
    err_clear(e);
    return tetmesh_parse_tetgen((const uint8_t *)node, strlen(node), (const uint8_t *)ele,
                                strlen(ele), "t.node", attr, m, e);
}

static void test_tetgen(void **state)
{
    (void)state;
    tetmesh m;
    mural_error e;
    const char *node1 = "# comment\n5 3 2 1\n1 0 0 0 10 100 1\n2 1 0 0 11 101 0\n3 0 1 0 12 102 1\n"
                        "4 0 0 1 13 103 0\n5 1 1 1 14 104 1 # last\n";
    const char *ele1 = "2 4 1\n1 1 2 3 4 7\n2 2 3 4 5 8\n";
    assert_int_equal(tg(node1, ele1, 1, &m, &e), 0);
    assert_int_equal(m.nverts, 5);
    assert_int_equal(m.ncells, 2);
    assert_true(m.val[0] == 100.0f && m.val[4] == 104.0f);
    assert_int_equal(m.cell[0], 0);
    assert_int_equal(m.cell[7], 4);
    assert_int_equal(tetmesh_validate(&m), 0);
    tetmesh_fini(&m);
    /* base 0, 10-node rows: the corners are the first 4 */
    const char *node0 = "4 3 1 0\n0 0 0 0 1\n1 1 0 0 2\n2 0 1 0 3\n3 0 0 1 4\n";
    assert_int_equal(tg(node0, "1 10 0\n0 3 2 1 0 0 1 2 3 0 1\n", 0, &m, &e), 0);
    assert_int_equal(m.cell[0], 3);
    assert_int_equal(m.cell[3], 0);
    tetmesh_fini(&m);
    /* errors */
    assert_int_equal(tg(node0, "1 4 0\n0 0 1 2 4\n", 0, &m, &e), MURAL_ERANGE);
    assert_non_null(strstr(e.msg, "t.ele:2"));
    assert_int_equal(tg(node0, "1 4 0\n0 0 1 2 3\n", 1, &m, &e), MURAL_EFORMAT);
    assert_non_null(strstr(e.msg, "vertex attribute"));
    assert_int_equal(tg("4 3 0 0\n0 0 0 0\n", "", 0, &m, &e), MURAL_EFORMAT);
    assert_int_equal(tg("4 2 1 0\n", "", 0, &m, &e), MURAL_ERANGE);
    assert_int_equal(tg("4 3 1 0\n0 0 0 0 1\n2 1 0 0 2\n3 0 1 0 3\n4 0 0 1 4\n", "", 0, &m, &e), MURAL_EFORMAT);
    assert_non_null(strstr(e.msg, "consecutive"));
    assert_int_equal(tg("90000000 3 1 0\n0 0 0 0 1\n", "", 0, &m, &e), MURAL_ERANGE);
    assert_int_equal(tg(node0, "1 5 0\n0 0 1 2 3 0\n", 0, &m, &e), MURAL_EFORMAT);
    assert_int_equal(tg(node0, "1 4 0\n0 0 1 2\n", 0, &m, &e), MURAL_ETRUNC);
    assert_null(m.pos);
}

static void test_shipped(void **state)
{
    (void)state;
    tetmesh a, b, c;
    mural_error e;
    err_clear(&e);
    assert_int_equal(tetmesh_load("tests/data/tet/bunny.node", 0, &a, &e), 0);
    assert_int_equal(tetmesh_load("tests/data/tet/bunny.vtk", 0, &b, &e), 0);
    assert_int_equal(tetmesh_load("tests/data/tet/bunny.ele", 0, &c, &e), 0);
    assert_true(a.ncells > 5000 && a.ncells < 20000);
    assert_int_equal(a.ncells, b.ncells);
    assert_int_equal(a.nverts, b.nverts);
    assert_int_equal(a.ncells, c.ncells);
    assert_memory_equal(a.cell, b.cell, 16 * a.ncells);
    for (size_t i = 0; i < 3 * a.nverts; i++) assert_true(fabsf(a.pos[i] - b.pos[i]) <= 1e-6f * (1 + fabsf(b.pos[i])));
    for (size_t i = 0; i < a.nverts; i++) assert_true(fabsf(a.val[i] - b.val[i]) <= 1e-6f);
    float lo, hi;
    tetmesh_range(&a, &lo, &hi);
    assert_true(lo >= 0.0f && lo < 1e-6f && hi > 0.01f);
    assert_true(tetmesh_mean_edge(&a) > 0);
    /* a sub-mesh of every other cell */
    uint8_t *keep = calloc(a.ncells, 1);
    for (size_t i = 0; i < a.ncells; i += 2) keep[i] = 1;
    tetmesh s;
    assert_int_equal(tetmesh_subset(&a, keep, &s), 0);
    assert_int_equal(s.ncells, (a.ncells + 1) / 2);
    assert_true(s.nverts <= a.nverts);
    assert_int_equal(tetmesh_validate(&s), 0);
    for (int k = 0; k < 4; k++) {
        size_t o = a.cell[4 * 2 + k], n = s.cell[4 * 1 + k];
        assert_true(a.pos[3 * o] == s.pos[3 * n] && a.val[o] == s.val[n]);
    }
    free(keep);
    tetmesh_fini(&s);
    tetmesh_fini(&a);
    tetmesh_fini(&b);
    tetmesh_fini(&c);
    assert_int_equal(tetmesh_load("tests/data/tet/box.vtk", 0, &a, &e), 0);
    assert_true(a.ncells > 100);
    assert_int_equal(tetmesh_validate(&a), 0);
    tetmesh_fini(&a);
    assert_int_equal(tetmesh_load("tests/data/tet/nothere.vtk", 0, &a, &e), MURAL_ENOENT);
    assert_int_equal(tetmesh_load("tests/data/bunny.ply", 0, &a, &e), MURAL_EUNSUP);
}

int main(int argc, char **argv)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_vtk_ascii),  cmocka_unit_test(test_vtk_binary),
        cmocka_unit_test(test_vtk_errors), cmocka_unit_test(test_tetgen),
        cmocka_unit_test(test_shipped),
    };
    if (argc > 1) cmocka_set_test_filter(argv[1]);
    return cmocka_run_group_tests_name("tetmesh", tests, NULL, NULL);
}
