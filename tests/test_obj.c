/* Tests for the OBJ reader: corner forms, negative indices, polygon triangulation, splitting
 * vertices by normal (checked against the geometry of a cube), colours, ignored statements and
 * line continuations, malformed input with line numbers, and the bunny converted to OBJ text
 * here (from the PLY reader's mesh) read back identically. */
#include "core/err.h"
#include "core/mem.h"
#include "core/mesh.h"
#include "core/obj.h"
#include "core/ply.h"

#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "tests/test_main.h"

static int parse(const char *s, mesh *m, mural_error *e)
{
    err_clear(e);
    return obj_parse((const uint8_t *)s, strlen(s), "t.obj", m, e);
}

static void expect_tris(const mesh *m, const uint32_t *t, size_t n)
{
    assert_int_equal(m->ntris, n);
    for (size_t i = 0; i < 3 * n; i++) assert_int_equal(m->tri[i], t[i]);
}

static void test_forms_and_polygons(void **state)
{
    (void)state;
    mesh m;
    mural_error e;
    const char *s = "# a comment\n\nmtllib x.mtl\no thing\ng grp\ns 1\nusemtl red\r\n"
                    "v 0 0 0\nv 1 0 0 1.0\nv 1 1 0\nv 0 1 0\nv 2 2 2\n"
                    "vt 0 0\nvt 1 0\nvt 1 1\n"
                    "vn 0 0 1\n"
                    "f 1 2 3 4\n"                  /* quad: 2 triangles */
                    "f 1/1 3/3 5/2   # trailing comment\n"
                    "f 2/1/1 3/2/1 5/3/1\n"       /* normals, but not on every corner: ignored */
                    "f 5//1 \\\n 4//1 1//1\n";    /* continued line */
    int rc = parse(s, &m, &e);
    if (rc) fprintf(stderr, "%s\n", e.msg);
    assert_int_equal(rc, 0);
    assert_int_equal(m.nverts, 5);
    assert_null(m.nrm);
    assert_null(m.col);
    static const uint32_t t[] = { 0, 1, 2, 0, 2, 3, 0, 2, 4, 1, 2, 4, 4, 3, 0 };
    expect_tris(&m, t, 5);
    assert_true(m.pos[3 * 4 + 2] == 2.0f && m.pos[3 * 1] == 1.0f);
    mesh_fini(&m);
    /* a pentagon fans from its first corner */
    s = "v 0 0 0\nv 1 0 0\nv 2 1 0\nv 1 2 0\nv 0 1 0\nf 1 2 3 4 5\n";
    assert_int_equal(parse(s, &m, &e), 0);
    static const uint32_t p[] = { 0, 1, 2, 0, 2, 3, 0, 3, 4 };
    expect_tris(&m, p, 3);
    mesh_fini(&m);
}

static void test_negative_indices(void **state)
{
    (void)state;
    mesh m;
    mural_error e;
    /* -1 is the latest vertex at the point of the face statement */
    const char *s = "v 0 0 0\nv 1 0 0\nv 1 1 0\nf -3 -2 -1\nv 0 1 0\nv 5 5 5\n"
                    "f -5 -3 -2\nf 1 -4 +3\n";
    int rc = parse(s, &m, &e);
    if (rc) fprintf(stderr, "%s\n", e.msg);
    assert_int_equal(rc, 0);
    static const uint32_t t[] = { 0, 1, 2, 0, 2, 3, 0, 1, 2 };
    expect_tris(&m, t, 3);
    assert_int_equal(m.nverts, 5);
    mesh_fini(&m);
    /* negative normal indices too */
    s = "v 0 0 0\nv 1 0 0\nv 0 1 0\nvn 1 0 0\nvn 0 0 1\nf 1//-1 2//-1 3//-1\n";
    assert_int_equal(parse(s, &m, &e), 0);
    assert_non_null(m.nrm);
    for (int i = 0; i < 3; i++) assert_true(m.nrm[3 * i + 2] == 1.0f && m.nrm[3 * i] == 0.0f);
    mesh_fini(&m);
}

static vec3 P(const mesh *m, uint32_t i) { return v3(m->pos[3 * i], m->pos[3 * i + 1], m->pos[3 * i + 2]); }

static void test_split_by_normal(void **state)
{
    (void)state;
    /* a unit cube with one normal per side: each corner position is used with 3 normals, so 24
     * vertices; every vertex normal must equal its triangles' geometric normal */
    const char *s =
        "v 0 0 0\nv 1 0 0\nv 1 1 0\nv 0 1 0\nv 0 0 1\nv 1 0 1\nv 1 1 1\nv 0 1 1\n"
        "vn 0 0 -1\nvn 0 0 1\nvn 0 -1 0\nvn 0 1 0\nvn -1 0 0\nvn 1 0 0\n"
        "f 1//1 4//1 3//1 2//1\nf 5//2 6//2 7//2 8//2\nf 1//3 2//3 6//3 5//3\n"
        "f 4//4 8//4 7//4 3//4\nf 1//5 5//5 8//5 4//5\nf 2//6 3//6 7//6 6//6\n";
    mesh m;
    mural_error e;
    int rc = parse(s, &m, &e);
    if (rc) fprintf(stderr, "%s\n", e.msg);
    assert_int_equal(rc, 0);
    assert_int_equal(m.nverts, 24);
    assert_int_equal(m.ntris, 12);
    assert_non_null(m.nrm);
    assert_int_equal(mesh_validate(&m), 0);
    for (size_t t = 0; t < m.ntris; t++) {
        const uint32_t *ix = m.tri + 3 * t;
        vec3 g = v3_norm(v3_cross(v3_sub(P(&m, ix[1]), P(&m, ix[0])), v3_sub(P(&m, ix[2]), P(&m, ix[0]))));
        for (int k = 0; k < 3; k++) {
            const float *n = m.nrm + 3 * ix[k];
            assert_true(fabsf(n[0] - g.x) < 1e-6f && fabsf(n[1] - g.y) < 1e-6f &&
                        fabsf(n[2] - g.z) < 1e-6f);
        }
    }
    /* each (position, normal) pair occurs once */
    for (size_t i = 0; i < m.nverts; i++)
        for (size_t j = i + 1; j < m.nverts; j++)
            assert_false(!memcmp(m.pos + 3 * i, m.pos + 3 * j, 12) &&
                         !memcmp(m.nrm + 3 * i, m.nrm + 3 * j, 12));
    mesh_fini(&m);
    /* two triangles sharing an edge and a normal: 4 vertices, not 6 */
    s = "v 0 0 0\nv 1 0 0\nv 1 1 0\nv 0 1 0\nvn 0 0 1\nf 1//1 2//1 3//1\nf 1//1 3//1 4//1\n";
    assert_int_equal(parse(s, &m, &e), 0);
    assert_int_equal(m.nverts, 4);
    mesh_fini(&m);
}

static void test_colours(void **state)
{
    (void)state;
    mesh m;
    mural_error e;
    assert_int_equal(parse("v 0 0 0 1 0.5 0\nv 1 0 0\nv 0 1 0 2 -1 0.2\nf 1 2 3\n", &m, &e), 0);
    assert_non_null(m.col);
    static const uint8_t want[12] = { 255, 128, 0, 255, 255, 255, 255, 255, 255, 0, 51, 255 };
    assert_memory_equal(m.col, want, 12);
    mesh_fini(&m);
}

static void test_malformed(void **state)
{
    (void)state;
    static const struct { const char *s; const char *where; } cases[] = {
        { "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 0 1 2\n", "t.obj:4: vertex index 0" },
        { "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 4\n", "t.obj:4: vertex index 4" },
        { "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 -4\n", "t.obj:4: vertex index -4" },
        { "v 0 0 0\nf 1 2 3\nv 1 0 0\nv 0 1 0\n", "t.obj:2" },        /* forward reference */
        { "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1/1 2/1 3/1\n", "t.obj:4: texture index 1" },
        { "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1//1 2//1 3//1\n", "t.obj:4: normal index 1" },
        { "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2\n", "t.obj:4: expected at least 3" },
        { "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 x\n", "t.obj:4" },
        { "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3/\n", "t.obj:4" },
        { "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3/1/1/1\n", "t.obj:4" },
        { "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3x\n", "t.obj:4" },
        { "\n\nv 1 zwei 3\n", "t.obj:3: expected 3, 4 or 6 numbers after v, got \"zwei\"" },
        { "v 1 2\n", "t.obj:1: expected 3, 4 or 6 numbers after v, got 2" },
        { "v 1 2 3 4 5\n", "t.obj:1" },
        { "v 1 2 3 4 5 6 7\n", "t.obj:1" },
        { "v 1 2 1e39\n", "t.obj:1" },
        { "v 1 2 nan\n", "t.obj:1" },
        { "vn 1 2\n", "t.obj:1" },
        { "vt\n", "t.obj:1" },
        { "# ok\nfrobnicate 1 2\n", "t.obj:2: expected an OBJ statement" },
        { "v 0 0 0 \\\n\\\nzz\n", "t.obj:3" },   /* continuations count lines */
        { "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 99999999999999999999999\n", "t.obj:4" },
    };
    for (size_t i = 0; i < sizeof cases / sizeof cases[0]; i++) {
        mesh m;
        mural_error e;
        int rc = parse(cases[i].s, &m, &e);
        if (rc != MURAL_EFORMAT || !strstr(e.msg, cases[i].where))
            fail_msg("case %zu: rc %d msg \"%s\" (want \"%s\")", i, rc, e.msg, cases[i].where);
        assert_null(m.pos);
    }
    mesh m;
    mural_error e;
    assert_int_equal(obj_load("/nonexistent/x.obj", &m, &e), MURAL_ENOENT);
    assert_int_equal(obj_parse(NULL, 0, NULL, &m, &e), 0);   /* empty file: empty mesh */
    assert_int_equal(m.nverts, 0);
    mesh_fini(&m);
}

/* Writes m as OBJ text (positions with %.9g round-trip exactly through float). */
static char *to_obj(const mesh *m, size_t *len, int negative)
{
    size_t cap = 64 * (m->nverts + m->ntris) + 64, n = 0;
    char *b = malloc(cap);
    assert_non_null(b);
    n += (size_t)snprintf(b + n, cap - n, "# converted in test_obj\ng bunny\n");
    for (size_t i = 0; i < m->nverts; i++)
        n += (size_t)snprintf(b + n, cap - n, "v %.9g %.9g %.9g\n", m->pos[3 * i],
                              m->pos[3 * i + 1], m->pos[3 * i + 2]);
    for (size_t t = 0; t < m->ntris; t++) {
        const uint32_t *ix = m->tri + 3 * t;
        if (negative)
            n += (size_t)snprintf(b + n, cap - n, "f %lld %lld %lld\n",
                                  (long long)ix[0] - (long long)m->nverts,
                                  (long long)ix[1] - (long long)m->nverts,
                                  (long long)ix[2] - (long long)m->nverts);
        else
            n += (size_t)snprintf(b + n, cap - n, "f %u %u %u\n", ix[0] + 1, ix[1] + 1, ix[2] + 1);
    }
    *len = n;
    return b;
}

static void test_bunny_as_obj(void **state)
{
    (void)state;
    mesh ply, obj;
    mural_error e = { 0 };
    assert_int_equal(ply_load("tests/data/bunny.ply", &ply, &e), 0);
    for (int neg = 0; neg < 2; neg++) {
        size_t n;
        char *txt = to_obj(&ply, &n, neg);
        int rc = obj_parse((const uint8_t *)txt, n, "bunny.obj", &obj, &e);
        if (rc) fprintf(stderr, "%s\n", e.msg);
        assert_int_equal(rc, 0);
        assert_int_equal(obj.nverts, 37706);
        assert_int_equal(obj.ntris, 75408);
        assert_memory_equal(obj.pos, ply.pos, 37706 * 12);
        assert_memory_equal(obj.tri, ply.tri, 75408 * 12);
        mesh_fini(&obj);
        free(txt);
    }
    mesh_fini(&ply);
}

/* Every prefix of an OBJ file (a file cut short anywhere) parses to exactly what its
 * complete lines say, or, when the cut leaves a partial "v" or "f" line, either adds that
 * line (a number cut short is still a number) or fails with EFORMAT naming the line.  The
 * file: a 9 x 9 vertex grid written as to_obj writes the bunny, positive and negative
 * indices; every byte offset is a cut. */
static void test_truncated_prefixes(void **state)
{
    (void)state;
    mesh sm;
    mural_error e = { 0 };
    const int G = 9;                    /* a 9 x 9 grid of vertices, 128 triangles */
    assert_int_equal(mesh_init(&sm, (size_t)G * G, (size_t)2 * (G - 1) * (G - 1), 0, 0), 0);
    for (int j = 0; j < G; j++)
        for (int i = 0; i < G; i++) {
            float *q = sm.pos + 3 * (j * G + i);
            q[0] = (float)(i * 0.137 - 0.5);
            q[1] = (float)(j * 0.0911 + 0.25);
            q[2] = (float)((i * j) % 7 * -0.0123);
        }
    size_t nt = 0;
    for (int j = 0; j + 1 < G; j++)
        for (int i = 0; i + 1 < G; i++) {
            uint32_t v = (uint32_t)(j * G + i), q[6] = { v, v + 1, v + (uint32_t)G + 1,
                                                         v, v + (uint32_t)G + 1, v + (uint32_t)G };
            memcpy(sm.tri + 3 * nt, q, sizeof q);
            nt += 2;
        }
    long exact = 0, partial_ok = 0, partial_bad = 0;
    for (int neg = 0; neg < 2; neg++) {
        size_t n;
        char *txt = to_obj(&sm, &n, neg);
        for (size_t cut = 0; cut <= n; cut++) {
            /* what the prefix says: complete v and f lines, and the partial last line */
            size_t cv = 0, cf = 0, ls = 0;
            for (size_t i = 0; i < cut; i++)
                if (txt[i] == '\n') {
                    cv += txt[ls] == 'v';
                    cf += txt[ls] == 'f';
                    ls = i + 1;
                }
            char kind = ls < cut ? txt[ls] : 0;         /* 0: the cut is at a line end */
            mesh m;
            int rc = obj_parse((const uint8_t *)txt, cut, "cut.obj", &m, &e);
            if (kind != 'v' && kind != 'f') {           /* nothing or a comment / group */
                if (rc) fail_msg("cut %zu of %zu: %s", cut, n, e.msg);
                assert_int_equal(m.nverts, cv);
                assert_int_equal(m.ntris, cf);
                exact++;
            } else if (rc == 0) {
                assert_int_equal(m.nverts, cv + (kind == 'v'));
                assert_int_equal(m.ntris, cf + (kind == 'f'));
                partial_ok++;
            } else {
                assert_int_equal(rc, MURAL_EFORMAT);
                assert_non_null(strstr(e.msg, "cut.obj:"));
                partial_bad++;
                continue;
            }
            if (cv) assert_memory_equal(m.pos, sm.pos, cv * 12);
            if (cf) assert_memory_equal(m.tri, sm.tri, cf * 12);
            mesh_fini(&m);
        }
        free(txt);
    }
    print_message("prefixes: %ld exact, %ld with a partial line kept, %ld refused\n", exact,
                  partial_ok, partial_bad);
    assert_true(exact > 300 && partial_ok > 500 && partial_bad > 500);
    mesh_fini(&sm);
}

static void test_alloc_failures(void **state)
{
    (void)state;
    const char *s = "v 0 0 0\nv 1 0 0\nv 1 1 0\nv 0 1 0\nvn 0 0 1\nvn 0 0 -1\n"
                    "f 1//1 2//1 3//1 4//1\nf 1//2 3//2 2//2\n";
    int ok = 0;
    for (long k = 0; k < 40 && !ok; k++) {
        mesh m;
        mural_error e;
        mem_fail_after(k);
        int rc = parse(s, &m, &e);
        mem_fail_after(-1);
        if (rc == 0) {
            assert_int_equal(m.nverts, 7);
            assert_int_equal(m.ntris, 3);
            mesh_fini(&m);
            ok = 1;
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
        cmocka_unit_test(test_forms_and_polygons),
        cmocka_unit_test(test_negative_indices),
        cmocka_unit_test(test_split_by_normal),
        cmocka_unit_test(test_colours),
        cmocka_unit_test(test_malformed),
        cmocka_unit_test(test_bunny_as_obj),
        cmocka_unit_test(test_truncated_prefixes),
        cmocka_unit_test(test_alloc_failures),
    };
    if (argc > 1) cmocka_set_test_filter(argv[1]);
    return cmocka_run_group_tests_name("obj", tests, NULL, NULL);
}
