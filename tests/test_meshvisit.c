/* Tests for the mesh streams (render/scene/meshvisit.h) and the sort-last mesh shares
 * (render/scene/meshshare.h).
 *
 * Streams: the records a pass visits, put together here by the loaders' documented rules
 * (vertex records in order; for OBJ meshes with a normal on every corner, one vertex per
 * distinct (v, vn) pair in order of first use), must equal the whole-mesh loaders' meshes
 * byte for byte: the bunny, the bunny rewritten as ascii and big-endian PLY, OBJ files with
 * and without normals and with negative indices, every builtin.
 *
 * Shares: for P = 2..8 on the bunny (Gouraud, no normals in the file: normals computed), a
 * builtin with colours and no normals, a builtin with normals and an OBJ split by normal, the
 * nodes' triangles are every triangle of the whole mesh (render/scene/load.h, normals included)
 * exactly once, each in the leaf that holds its first vertex's cell, in order, every corner's
 * position, normal and colour bit-identical; every node holds less than the whole mesh.
 * Bad files fail the scan and the share load with the loaders' messages. */
#include "core/err.h"
#include "core/mem.h"
#include "core/mesh.h"
#include "core/obj.h"
#include "core/ply.h"
#include "core/stl.h"
#include "core/scene.h"
#include "render/scene/genmesh.h"
#include "render/scene/load.h"
#include "render/scene/meshshare.h"
#include "render/scene/meshvisit.h"
#include "render/partition/partition.h"

#include <fcntl.h>
#include <pthread.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>
#include <unistd.h>

#include "tests/test_main.h"

static char tmpdir[64];

static void make_tmp(void)
{
    if (tmpdir[0]) return;
    snprintf(tmpdir, sizeof tmpdir, "/tmp/mural-mv-XXXXXX");
    assert_non_null(mkdtemp(tmpdir));
}

static void tmp_path(char *buf, size_t cap, const char *name)
{
    make_tmp();
    snprintf(buf, cap, "%s/%s", tmpdir, name);
}

static void write_text(const char *path, const char *text, size_t n)
{
    FILE *f = fopen(path, "wb");
    assert_non_null(f);
    assert_int_equal(fwrite(text, 1, n, f), n);
    fclose(f);
}

/* A one-mesh scene of path with the given shading. */
static void one_mesh(scene *s, const char *path, int shading)
{
    char text[400];
    snprintf(text, sizeof text, "mesh %s\n  shading %s\n", path,
             shading == SHADE_FLAT ? "flat" : "gouraud");
    mural_error e = { 0, "" };
    int rc = scene_parse(text, strlen(text), "t.scene", s, &e);
    if (rc) fail_msg("%s", e.msg);
}

/* ---- streams against the loaders -------------------------------------------------------- */

typedef struct records {
    size_t nv, nn, nt;
    float *pos, *nrm, *nrec;
    uint8_t *col;
    uint32_t *tv, *tn;
    int has_nrm, has_col, split;
} records;

static int r_vertex(void *ud, size_t i, const float pos[3], const float *nrm, const uint8_t *col)
{
    records *r = ud;
    if (i != r->nv) return MURAL_EINVAL;          /* in order, each once */
    memcpy(r->pos + 3 * i, pos, 12);
    if (nrm) memcpy(r->nrm + 3 * i, nrm, 12);
    if (col) memcpy(r->col + 4 * i, col, 4);
    if (!!nrm != r->has_nrm || !!col != r->has_col) return MURAL_EINVAL;
    r->nv++;
    return 0;
}

static int r_normal(void *ud, size_t i, const float nrm[3])
{
    records *r = ud;
    if (i != r->nn) return MURAL_EINVAL;
    memcpy(r->nrec + 3 * i, nrm, 12);
    r->nn++;
    return 0;
}

static int r_tri(void *ud, size_t t, const uint32_t v[3], const uint32_t *vn)
{
    records *r = ud;
    if (t != r->nt || !!vn != r->split) return MURAL_EINVAL;
    memcpy(r->tv + 3 * t, v, 12);
    if (vn) memcpy(r->tn + 3 * t, vn, 12);
    r->nt++;
    return 0;
}

/* The visited records of mesh 0 of s, assembled into a mesh by the loaders' rules. */
static void assemble(const scene *s, mesh *out)
{
    mural_error e = { 0, "" };
    mv_src *src;
    int rc = mv_open(s, 0, &src, &e);
    if (rc) fail_msg("%s", e.msg);
    const mv_info *in = mv_get_info(src);
    records r;
    memset(&r, 0, sizeof r);
    r.has_nrm = in->has_nrm;
    r.has_col = in->has_col;
    r.split = in->corner_nrm;
    r.pos = malloc(12 * in->nverts + 12);
    r.nrm = malloc(12 * in->nverts + 12);
    r.col = malloc(4 * in->nverts + 4);
    r.nrec = malloc(12 * in->nnormals + 12);
    r.tv = malloc(12 * in->ntris + 12);
    r.tn = malloc(12 * in->ntris + 12);
    mv_visitor v = { &r, r_vertex, r_normal, r_tri };
    rc = mv_pass(src, &v, &e);
    assert_int_equal(rc, 0);
    assert_int_equal(r.nv, in->nverts);
    assert_int_equal(r.nn, in->nnormals);
    assert_int_equal(r.nt, in->ntris);
    /* a second pass visits the same again */
    memset(&r.nv, 0, 3 * sizeof r.nv);
    assert_int_equal(mv_pass(src, &v, &e), 0);
    assert_int_equal(r.nt, in->ntris);
    mv_close(src);
    if (!r.split) {
        assert_int_equal(mesh_init(out, r.nv, r.nt, r.has_nrm, r.has_col), 0);
        memcpy(out->pos, r.pos, 12 * r.nv);
        if (r.has_nrm) memcpy(out->nrm, r.nrm, 12 * r.nv);
        if (r.has_col) memcpy(out->col, r.col, 4 * r.nv);
        memcpy(out->tri, r.tv, 12 * r.nt);
    } else {
        /* per position, a chain of the pairs seen with it */
        size_t nc = 3 * r.nt, np = 0;
        uint32_t *head = malloc(4 * r.nv + 4), *next = malloc(4 * nc + 4);
        uint32_t *pv = malloc(4 * nc + 4), *pn = malloc(4 * nc + 4), *ix = malloc(4 * nc + 4);
        for (size_t i = 0; i < r.nv; i++) head[i] = UINT32_MAX;
        for (size_t c = 0; c < nc; c++) {
            uint32_t p = head[r.tv[c]];
            while (p != UINT32_MAX && pn[p] != r.tn[c]) p = next[p];
            if (p == UINT32_MAX) {
                p = (uint32_t)np++;
                pv[p] = r.tv[c]; pn[p] = r.tn[c];
                next[p] = head[r.tv[c]]; head[r.tv[c]] = p;
            }
            ix[c] = p;
        }
        assert_int_equal(mesh_init(out, np, r.nt, 1, r.has_col), 0);
        for (size_t p = 0; p < np; p++) {
            memcpy(out->pos + 3 * p, r.pos + 3 * pv[p], 12);
            memcpy(out->nrm + 3 * p, r.nrec + 3 * pn[p], 12);
            if (r.has_col) memcpy(out->col + 4 * p, r.col + 4 * pv[p], 4);
        }
        memcpy(out->tri, ix, 4 * nc);
        free(head); free(next); free(pv); free(pn); free(ix);
    }
    free(r.pos); free(r.nrm); free(r.col); free(r.nrec); free(r.tv); free(r.tn);
}

static void same_mesh(const mesh *a, const mesh *b, const char *what)
{
    if (a->nverts != b->nverts || a->ntris != b->ntris || !a->nrm != !b->nrm || !a->col != !b->col)
        fail_msg("%s: %zu/%zu vertices, %zu/%zu triangles, nrm %d/%d col %d/%d", what, a->nverts,
                 b->nverts, a->ntris, b->ntris, !!a->nrm, !!b->nrm, !!a->col, !!b->col);
    assert_memory_equal(a->pos, b->pos, 12 * a->nverts);
    if (a->nrm) assert_memory_equal(a->nrm, b->nrm, 12 * a->nverts);
    if (a->col) assert_memory_equal(a->col, b->col, 4 * a->nverts);
    if (a->ntris) assert_memory_equal(a->tri, b->tri, 12 * a->ntris);
}

/* Writes mesh m as OBJ: positions (with colours when m has them), then normals when
 * `normals` (1: one per vertex; 2: also one per face, used by every third face, so vertices
 * split), faces with 1-based or (neg) negative indices. */
static void write_obj(const char *path, const mesh *m, int normals, int neg)
{
    FILE *f = fopen(path, "w");
    assert_non_null(f);
    for (size_t i = 0; i < m->nverts; i++) {
        const float *p = m->pos + 3 * i;
        if (m->col)
            fprintf(f, "v %.9g %.9g %.9g %.6g %.6g %.6g\n", p[0], p[1], p[2], m->col[4 * i] / 255.0,
                    m->col[4 * i + 1] / 255.0, m->col[4 * i + 2] / 255.0);
        else
            fprintf(f, "v %.9g %.9g %.9g\n", p[0], p[1], p[2]);
    }
    size_t nn = 0;
    if (normals) {
        for (size_t i = 0; i < m->nverts; i++)
            fprintf(f, "vn %.6g %.6g %.6g\n", m->nrm[3 * i], m->nrm[3 * i + 1], m->nrm[3 * i + 2]);
        nn = m->nverts;
        if (normals == 2)
            for (size_t t = 0; t < m->ntris; t += 3) fprintf(f, "vn 0 %zu 1\n", t % 7);
    }
    for (size_t t = 0; t < m->ntris; t++) {
        fprintf(f, "f");
        for (int k = 0; k < 3; k++) {
            long long v = (long long)m->tri[3 * t + (size_t)k], n = v;
            if (normals == 2 && t % 3 == 0) n = (long long)(nn + t / 3);
            long long total_n = normals == 2 ? (long long)(nn + (m->ntris + 2) / 3) : (long long)nn;
            if (neg) fprintf(f, normals ? " %lld//%lld" : " %lld", v - (long long)m->nverts, n - total_n);
            else fprintf(f, normals ? " %lld//%lld" : " %lld", v + 1, n + 1);
        }
        fprintf(f, "\n");
    }
    fclose(f);
}

static void test_streams_match_loaders(void **state)
{
    (void)state;
    mural_error e = { 0, "" };
    scene s;
    mesh a, b, bunny;
    /* the bunny as it is (binary little-endian), then as ascii and big-endian PLY */
    assert_int_equal(ply_load("tests/data/bunny.ply", &bunny, &e), 0);
    one_mesh(&s, "tests/data/bunny.ply", SHADE_FLAT);
    assemble(&s, &a);
    same_mesh(&a, &bunny, "bunny.ply");
    mesh_fini(&a);
    /* with normals and colours, so the other attributes are streamed too */
    assert_int_equal(mesh_compute_normals(&bunny), 0);
    bunny.col = mem_alloc(4 * bunny.nverts);
    for (size_t i = 0; i < 4 * bunny.nverts; i++) bunny.col[i] = (uint8_t)(i * 37 % 251);
    const int fmts[] = { PLY_ASCII, PLY_BINARY_BE };
    for (int k = 0; k < 2; k++) {
        char path[128];
        tmp_path(path, sizeof path, k ? "be.ply" : "ascii.ply");
        assert_int_equal(ply_write(path, &bunny, fmts[k], &e), 0);
        assert_int_equal(ply_load(path, &b, &e), 0);
        one_mesh(&s, path, SHADE_FLAT);
        assemble(&s, &a);
        same_mesh(&a, &b, path);
        assert_non_null(a.nrm);
        assert_non_null(a.col);
        mesh_fini(&a);
        mesh_fini(&b);
        unlink(path);
    }
    /* OBJ: no normals (1-based, negative), normals per vertex, split normals (negative) */
    const int cases[][2] = { { 0, 0 }, { 0, 1 }, { 1, 0 }, { 2, 1 } };
    for (int k = 0; k < 4; k++) {
        char path[128];
        tmp_path(path, sizeof path, "t.obj");
        write_obj(path, &bunny, cases[k][0], cases[k][1]);
        assert_int_equal(obj_load(path, &b, &e), 0);
        one_mesh(&s, path, SHADE_FLAT);
        assemble(&s, &a);
        char what[64];
        snprintf(what, sizeof what, "obj normals %d neg %d", cases[k][0], cases[k][1]);
        same_mesh(&a, &b, what);
        assert_true(!!b.nrm == (cases[k][0] != 0));
        if (cases[k][0] == 2) assert_true(b.nverts > bunny.nverts);    /* it did split */
        mesh_fini(&a);
        mesh_fini(&b);
        unlink(path);
    }
    mesh_fini(&bunny);
    /* every builtin */
    for (const char *const *n = genmesh_names(); *n; n++) {
        if (!strcmp(*n, "big")) continue;                 /* 4M triangles: too slow here */
        char path[64];
        snprintf(path, sizeof path, "builtin:%s", *n);
        one_mesh(&s, path, SHADE_FLAT);
        assert_int_equal(genmesh_build(*n, &b, &e), 0);
        assemble(&s, &a);
        same_mesh(&a, &b, path);
        mesh_fini(&a);
        mesh_fini(&b);
    }
}

static void test_stream_errors(void **state)
{
    (void)state;
    mural_error e = { 0, "" };
    scene s;
    mv_src *src;
    one_mesh(&s, "builtin:nope", SHADE_FLAT);
    assert_int_equal(mv_open(&s, 0, &src, &e), MURAL_ENOENT);
    one_mesh(&s, "/nonexistent/x.ply", SHADE_FLAT);
    assert_int_equal(mv_open(&s, 0, &src, &e), MURAL_ENOENT);
    assert_non_null(strstr(e.msg, "/nonexistent/x.ply"));
    one_mesh(&s, "tests/data/liver.nhdr.ply", SHADE_FLAT);
    assert_int_equal(mv_open(&s, 0, &src, &e), MURAL_ENOENT);
    one_mesh(&s, "tests/data/liver.nhdr", SHADE_FLAT);
    assert_int_equal(mv_open(&s, 0, &src, &e), MURAL_EUNSUP);
    char path[128];
    tmp_path(path, sizeof path, "empty.obj");
    write_text(path, "", 0);
    one_mesh(&s, path, SHADE_FLAT);
    assert_int_equal(mv_open(&s, 0, &src, &e), 0);    /* empty file: empty mesh, as obj_parse */
    assert_int_equal(mv_get_info(src)->nverts, 0);
    mv_close(src);
    unlink(path);
}


/* Rewrites path in place (same inode, same length: the mapping sees it) with text. */
static void rewrite_in_place(const char *path, const char *text)
{
    FILE *f = fopen(path, "r+b");
    assert_non_null(f);
    assert_int_equal(fwrite(text, 1, strlen(text), f), strlen(text));
    fclose(f);
}

static int count_vertex(void *ud, size_t i, const float pos[3], const float *nrm,
                        const uint8_t *col)
{
    (void)pos; (void)nrm; (void)col;
    size_t *most = ud;
    if (i + 1 > *most) *most = i + 1;
    return 0;
}

static int max_index(void *ud, size_t t, const uint32_t v[3], const uint32_t *vn)
{
    (void)t; (void)vn;
    size_t *most = ud;
    for (int k = 0; k < 3; k++)
        if (v[k] + (size_t)1 > *most) *most = v[k] + (size_t)1;
    return 0;
}

/* A file rewritten between passes (same length, more records): a later pass must not hand
 * out indices past the counts of mv_open (the shares size their bit sets by them). */
/* A file cut short after mv_open: reading its lost pages through the mapping would raise
 * SIGBUS, so the next pass refuses with MURAL_EIO instead (PLY and OBJ). */
static void test_stream_truncated_file(void **state)
{
    (void)state;
    const char *ply = "ply\nformat ascii 1.0\nelement vertex 3\nproperty float x\nproperty float y\n"
                      "property float z\nelement face 1\nproperty list uchar int vertex_indices\n"
                      "end_header\n0 0 0\n1 0 0\n0 1 0\n3 0 1 2\n";
    const char *obj = "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n";
    const char *names[2] = { "cut.ply", "cut.obj" }, *text[2] = { ply, obj };
    for (int f = 0; f < 2; f++) {
        char path[128];
        tmp_path(path, sizeof path, names[f]);
        write_text(path, text[f], strlen(text[f]));
        scene s;
        one_mesh(&s, path, SHADE_FLAT);
        mural_error e = { 0, "" };
        mv_src *src;
        assert_int_equal(mv_open(&s, 0, &src, &e), 0);
        assert_int_equal(truncate(path, 5), 0);
        size_t most_v = 0;
        mv_visitor vv = { &most_v, count_vertex, NULL, NULL };
        assert_int_equal(mv_pass(src, &vv, &e), MURAL_EIO);
        assert_non_null(strstr(e.msg, "shorter"));
        assert_int_equal(most_v, 0);
        mv_close(src);
        unlink(path);
    }
}

static void test_stream_changed_file(void **state)
{
    (void)state;
    const char *hdr3 = "ply\nformat ascii 1.0\nelement vertex 3\nproperty float x\nproperty float y\n"
                       "property float z\nelement face 1\nproperty list uchar int vertex_indices\n"
                       "end_header\n";
    const char *hdr4 = "ply\nformat ascii 1.0\nelement vertex 4\nproperty float x\nproperty float y\n"
                       "property float z\nelement face 1\nproperty list uchar int vertex_indices\n"
                       "end_header\n";
    char a[400], b[400];
    snprintf(a, sizeof a, "%s0.00000 0 0\n1 0 0\n0 1 0\n3 0 1 2\n", hdr3);
    snprintf(b, sizeof b, "%s0 0 0\n1 0 0\n0 1 0\n1 1 0\n3 0 1 3\n", hdr4);
    assert_int_equal(strlen(a), strlen(b));
    const char *oa = "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n#pad567\n";
    const char *ob = "v 0 0 0\nv 1 0 0\nv 0 1 0\nv 1 1 1\nf 1 2 4\n";
    assert_int_equal(strlen(oa), strlen(ob));
    const char *names[2] = { "grow.ply", "grow.obj" }, *before[2] = { a, oa }, *after[2] = { b, ob };
    for (int f = 0; f < 2; f++) {
        char path[128];
        tmp_path(path, sizeof path, names[f]);
        write_text(path, before[f], strlen(before[f]));
        scene s;
        one_mesh(&s, path, SHADE_FLAT);
        mural_error e = { 0, "" };
        mv_src *src;
        assert_int_equal(mv_open(&s, 0, &src, &e), 0);
        assert_int_equal(mv_get_info(src)->nverts, 3);
        rewrite_in_place(path, after[f]);
        size_t most_v = 0, most_i = 0;
        mv_visitor vv = { &most_v, count_vertex, NULL, NULL }, vt = { &most_i, NULL, NULL, max_index };
        int rv = mv_pass(src, &vv, &e), rt = mv_pass(src, &vt, &e);
        assert_true(most_v <= 3);
        assert_true(most_i <= 3);
        assert_int_equal(rv, MURAL_EIO);
        assert_int_equal(rt, MURAL_EIO);
        assert_non_null(strstr(e.msg, "changed"));
        mv_close(src);
        unlink(path);
    }
}

/* ---- shares ----------------------------------------------------------------------------- */

typedef struct figures { size_t tris[8], bytes[8], peak[8], whole, nv; } figures;

/* Cuts mesh 0 of s into P shares and checks them against the whole mesh (load_mesh). */
static void check_shares(const scene *s, int P, figures *fig)
{
    mural_error e = { 0, "" };
    mesh whole;
    assert_int_equal(load_mesh(s, 0, &whole, &e), 0);
    ms_grid g;
    double *w;
    int rc = ms_scan(s, MS_GRID_MAX, &g, &w, &e);
    if (rc) fail_msg("%s", e.msg);
    double total = 0;
    for (int i = 0; i < g.n[0] * g.n[1] * g.n[2]; i++) total += w[i];
    mv_src *src;
    assert_int_equal(mv_open(s, 0, &src, &e), 0);
    assert_true(total == (double)mv_get_info(src)->ntris);   /* triangles by first vertex */
    mv_close(src);
    part_tree t;
    assert_int_equal(part_kd_cells(g.n, w, P, &t, &e), 0);
    mem_free(w);
    /* the owner of each whole-mesh triangle, from its first vertex's cell */
    int *owner = malloc(sizeof *owner * (whole.ntris + 1));
    for (size_t f = 0; f < whole.ntris; f++) {
        int c[3];
        ms_cell(&g, s->mesh[0].xform, whole.pos + 3 * whole.tri[3 * f], c);
        owner[f] = -1;
        for (int l = 0; l < P; l++) {
            const int *b = t.box[l];
            if (c[0] >= b[0] && c[0] < b[3] && c[1] >= b[1] && c[1] < b[4] && c[2] >= b[2] && c[2] < b[5]) {
                assert_int_equal(owner[f], -1);          /* leaves do not overlap */
                owner[f] = l;
            }
        }
        assert_true(owner[f] >= 0);
    }
    size_t seen = 0;
    for (int l = 0; l < P; l++) {
        mesh *sh;
        ms_stats st;
        rc = ms_load_share(s, &g, t.box[l], &sh, &st, &e);
        if (rc) fail_msg("leaf %d: %s", l, e.msg);
        const mesh *m = &sh[0];
        assert_true(!m->nrm == !whole.nrm && !m->col == !whole.col);
        size_t k = 0;
        for (size_t f = 0; f < whole.ntris; f++) {
            if (owner[f] != l) continue;
            if (k >= m->ntris) fail_msg("P=%d leaf %d: missing triangle %zu", P, l, f);
            for (int c = 0; c < 3; c++) {
                uint32_t a = whole.tri[3 * f + (size_t)c], b = m->tri[3 * k + (size_t)c];
                assert_true(b < m->nverts);
                if (memcmp(whole.pos + 3 * a, m->pos + 3 * b, 12) ||
                    (m->nrm && memcmp(whole.nrm + 3 * a, m->nrm + 3 * b, 12)) ||
                    (m->col && memcmp(whole.col + 4 * a, m->col + 4 * b, 4)))
                    fail_msg("P=%d leaf %d triangle %zu corner %d differs", P, l, f, c);
            }
            k++;
        }
        assert_int_equal(k, m->ntris);
        seen += k;
        /* every vertex held is used, at most 3 per triangle */
        assert_true(m->nverts <= 3 * m->ntris);
        assert_true(mesh_bytes(m) < mesh_bytes(&whole));
        assert_int_equal(st.tris, m->ntris);
        if (fig && l < 8) {
            fig->tris[l] = m->ntris;
            fig->bytes[l] = mesh_bytes(m);
            fig->peak[l] = st.peak_bytes;
        }
        load_free_meshes(sh, 1);
    }
    assert_int_equal(seen, whole.ntris);
    if (fig) { fig->whole = mesh_bytes(&whole); fig->nv = whole.nverts; }
    free(owner);
    part_tree_fini(&t);
    mesh_fini(&whole);
}

static void test_shares_bunny(void **state)
{
    (void)state;
    scene s;
    one_mesh(&s, "tests/data/bunny.ply", SHADE_GOURAUD);   /* no normals: computed */
    s.mesh[0].xform = mat4_mul(mat4_translate(v3(0.3f, -0.1f, 0.2f)), mat4_scale(v3(4, 4, 4)));
    for (int P = 2; P <= 8; P++) {
        figures fig;
        memset(&fig, 0, sizeof fig);
        check_shares(&s, P, &fig);
        size_t tsum = 0, tmax = 0;
        for (int l = 0; l < P; l++) {
            tsum += fig.tris[l];
            if (fig.tris[l] > tmax) tmax = fig.tris[l];
        }
        if (P == 2 || P == 4 || P == 8) {
            printf("bunny P=%d: whole %zu bytes\n", P, fig.whole);
            for (int l = 0; l < P; l++) {
                double part = (double)fig.tris[l] / (double)tsum;
                printf("  leaf %d: %zu triangles (%.3f of all), %zu bytes (%.3f of whole, %.3f "
                       "of its triangles' share), peak transient %zu bytes\n",
                       l, fig.tris[l], part, fig.bytes[l], (double)fig.bytes[l] / fig.whole,
                       (double)fig.bytes[l] / (part * fig.whole), fig.peak[l]);
                /* held bytes: its triangles' share of the whole plus the vertices it
                 * shares with neighbours */
                assert_true((double)fig.bytes[l] <= 1.15 * part * (double)fig.whole + 4096);
                assert_true(fig.bytes[l] < fig.whole);
                /* bit sets and the ring, not floats per vertex of the whole mesh */
                assert_true(fig.peak[l] < 2 * fig.nv);
            }
            printf("  triangle balance max/mean %.3f\n", (double)tmax * P / (double)tsum);
        }
    }
}

/* An STL (no vertex list: mv_open holds the merged mesh) gives the same shares as its
 * whole-mesh loader, and a pass visits exactly that mesh. */
static void test_shares_stl(void **state)
{
    (void)state;
    mesh bunny;
    mural_error e = { 0, "" };
    assert_int_equal(ply_load("tests/data/bunny.ply", &bunny, &e), 0);
    char path[128];
    tmp_path(path, sizeof path, "bunny.stl");
    assert_int_equal(stl_write(path, &bunny, 1, &e), 0);
    mesh_fini(&bunny);
    scene s;
    one_mesh(&s, path, SHADE_GOURAUD);
    for (int P = 2; P <= 5; P += 3) check_shares(&s, P, NULL);
    mesh whole;
    assert_int_equal(load_mesh(&s, 0, &whole, &e), 0);
    mv_src *src;
    assert_int_equal(mv_open(&s, 0, &src, &e), 0);
    assert_int_equal(mv_get_info(src)->nverts, whole.nverts);
    assert_int_equal(mv_get_info(src)->ntris, whole.ntris);
    size_t most_i = 0;
    mv_visitor vt = { &most_i, NULL, NULL, max_index };
    assert_int_equal(mv_pass(src, &vt, &e), 0);
    assert_int_equal(most_i, whole.nverts);   /* merged vertices are all used */
    mv_close(src);
    mesh_fini(&whole);
    /* a bad STL fails mv_open with the loader's message */
    const char *cut = "solid x\n facet normal 0 0 1\n outer loop\n";
    write_text(path, cut, strlen(cut));
    assert_int_not_equal(mv_open(&s, 0, &src, &e), 0);
    assert_non_null(strstr(e.msg, "bunny.stl:"));
    unlink(path);
}

static void test_shares_builtins_and_obj(void **state)
{
    (void)state;
    scene s;
    one_mesh(&s, "builtin:terrain", SHADE_GOURAUD);   /* colours, no normals */
    for (int P = 2; P <= 8; P++) check_shares(&s, P, NULL);
    one_mesh(&s, "builtin:torus", SHADE_FLAT);        /* normals */
    s.mesh[0].xform = mat4_rotate(40.0f, v3(1, 0.5f, 0));
    for (int P = 2; P <= 8; P += 3) check_shares(&s, P, NULL);
    one_mesh(&s, "builtin:cube", SHADE_FLAT);         /* 8 corners: some leaves get nothing */
    check_shares(&s, 8, NULL);
    /* OBJ split by normal, and OBJ without normals lit Gouraud (negative indices) */
    mural_error e = { 0, "" };
    mesh torus;                                       /* smaller than the bunny: OBJ is slow */
    assert_int_equal(genmesh_build("torus", &torus, &e), 0);
    char path[128];
    tmp_path(path, sizeof path, "share.obj");
    for (int k = 0; k < 2; k++) {
        write_obj(path, &torus, k ? 0 : 2, 1);
        one_mesh(&s, path, k ? SHADE_GOURAUD : SHADE_FLAT);
        for (int P = 3; P <= 8; P += 5) check_shares(&s, P, NULL);
    }
    unlink(path);
    mesh_fini(&torus);
}

static void test_share_errors(void **state)
{
    (void)state;
    mural_error e = { 0, "" };
    scene s;
    uint8_t *buf = NULL;
    size_t n = 0;
    FILE *f = fopen("tests/data/bunny.ply", "rb");
    assert_non_null(f);
    buf = malloc(1500000);
    n = fread(buf, 1, 1500000, f);
    fclose(f);
    char path[128];
    tmp_path(path, sizeof path, "cut.ply");
    /* binary: cut in the faces; the scan and the share both name the file and a byte */
    write_text(path, (const char *)buf, n - 1000);
    one_mesh(&s, path, SHADE_GOURAUD);
    ms_grid g;
    double *w;
    int rc = ms_scan(&s, MS_GRID_MAX, &g, &w, &e);
    assert_int_equal(rc, MURAL_ETRUNC);
    assert_non_null(strstr(e.msg, path));
    assert_non_null(strstr(e.msg, "byte"));
    /* the grid of the good file, then the share load of the bad one */
    one_mesh(&s, "tests/data/bunny.ply", SHADE_GOURAUD);
    assert_int_equal(ms_scan(&s, MS_GRID_MAX, &g, &w, &e), 0);
    mem_free(w);
    one_mesh(&s, path, SHADE_GOURAUD);
    int box[6] = { 0, 0, 0, g.n[0], g.n[1], g.n[2] };
    mesh *sh = NULL;
    assert_int_equal(ms_load_share(&s, &g, box, &sh, NULL, &e), MURAL_ETRUNC);
    assert_null(sh);
    assert_non_null(strstr(e.msg, "byte"));
    /* ascii: a bad number names the line */
    const char *bad = "ply\nformat ascii 1.0\nelement vertex 3\nproperty float x\nproperty float y\n"
                      "property float z\nelement face 1\nproperty list uchar int vertex_indices\n"
                      "end_header\n0 0 0\n1 0 0\n0 1 zz\n3 0 1 2\n";
    write_text(path, bad, strlen(bad));
    assert_int_equal(ms_scan(&s, MS_GRID_MAX, &g, &w, &e), MURAL_EFORMAT);
    assert_non_null(strstr(e.msg, ":12:"));
    /* OBJ: an index out of range names the line */
    tmp_path(path, sizeof path, "bad.obj");
    const char *obj = "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\nf 1 2 4\n";
    write_text(path, obj, strlen(obj));
    one_mesh(&s, path, SHADE_GOURAUD);
    assert_int_equal(ms_scan(&s, MS_GRID_MAX, &g, &w, &e), MURAL_EFORMAT);
    assert_non_null(strstr(e.msg, "bad.obj:5:"));
    unlink(path);
    tmp_path(path, sizeof path, "cut.ply");
    unlink(path);
    rmdir(tmpdir);
    free(buf);
    /* world positions that overflow float */
    one_mesh(&s, "builtin:cube", SHADE_FLAT);
    s.mesh[0].xform = mat4_mul(mat4_translate(v3(3e38f, 0, 0)), mat4_scale(v3(1e38f, 1, 1)));
    assert_int_equal(ms_scan(&s, MS_GRID_MAX, &g, &w, &e), MURAL_ERANGE);
    /* a grid that is not one */
    ms_grid bad_g = { { 0, 0, 0 }, { 1, 1, 1 }, { 0, 4, 4 } };
    assert_int_equal(ms_grid_check(&bad_g), MURAL_EINVAL);
    one_mesh(&s, "builtin:cube", SHADE_FLAT);
    assert_int_equal(ms_load_share(&s, &bad_g, box, &sh, NULL, &e), MURAL_EINVAL);
}


/* A thread flipping one byte of a file (a face index) until told to stop. */
typedef struct flipper { int fd; off_t at; volatile int stop; } flipper;

static void *flip_main(void *arg)
{
    flipper *f = arg;
    for (unsigned long k = 0; !f->stop; k++) {
        char ch = (k & 1) ? '3' : '2';
        if (pwrite(f->fd, &ch, 1, f->at) != 1) break;
    }
    return NULL;
}

/* The share load while the file's face changes under it (same counts, another vertex): every
 * load either fails with MURAL_EIO or gives a share whose indices are inside it; never a
 * triangle past the vertices the earlier passes marked (bounded: 0.7 s). */
static void test_share_changed_file(void **state)
{
    (void)state;
    const char *text = "ply\nformat ascii 1.0\nelement vertex 4\nproperty float x\n"
                       "property float y\nproperty float z\nelement face 1\n"
                       "property list uchar int vertex_indices\nend_header\n"
                       "0 0 0\n1 0 0\n0 1 0\n1 1 1\n3 0 1 2\n";
    char path[128];
    tmp_path(path, sizeof path, "flip.ply");
    write_text(path, text, strlen(text));
    scene s;
    one_mesh(&s, path, SHADE_GOURAUD);
    mural_error e = { 0, "" };
    ms_grid g;
    double *w;
    assert_int_equal(ms_scan(&s, 4, &g, &w, &e), 0);
    mem_free(w);
    int box[6] = { 0, 0, 0, 1, 1, 1 };                 /* vertex 0's cell only */
    flipper f = { open(path, O_WRONLY), (off_t)(strlen(text) - 2), 0 };
    assert_true(f.fd >= 0);
    pthread_t th;
    assert_int_equal(pthread_create(&th, NULL, flip_main, &f), 0);
    struct timespec t0, t;
    clock_gettime(CLOCK_MONOTONIC, &t0);
    int ok = 0, changed = 0;
    for (int it = 0; it < 20000; it++) {
        mesh *sh = NULL;
        int rc = ms_load_share(&s, &g, box, &sh, NULL, &e);
        if (rc == 0) {
            ok++;
            assert_int_equal(sh[0].ntris, 1);
            for (int k = 0; k < 3; k++) assert_true(sh[0].tri[k] < sh[0].nverts);
            load_free_meshes(sh, 1);
        } else {
            if (rc != MURAL_EIO) fail_msg("rc %d: %s", rc, e.msg);
            assert_non_null(strstr(e.msg, "changed"));
            changed++;
        }
        clock_gettime(CLOCK_MONOTONIC, &t);
        if ((double)(t.tv_sec - t0.tv_sec) + 1e-9 * (double)(t.tv_nsec - t0.tv_nsec) > 0.7) break;
    }
    f.stop = 1;
    pthread_join(th, NULL);
    close(f.fd);
    unlink(path);
    print_message("  %d loads whole, %d refused as changed\n", ok, changed);
    assert_true(ok > 0);
}

static void test_alloc_failures(void **state)
{
    (void)state;
    scene s;
    one_mesh(&s, "builtin:terrain", SHADE_GOURAUD);
    mural_error e = { 0, "" };
    ms_grid g;
    double *w;
    assert_int_equal(ms_scan(&s, 16, &g, &w, &e), 0);
    mem_free(w);
    int box[6] = { 0, 0, 0, g.n[0] / 2, g.n[1], g.n[2] };
    int ok = 0;
    for (long k = 0; k < 40 && !ok; k++) {
        mesh *sh = NULL;
        mem_fail_after(k);
        int rc = ms_load_share(&s, &g, box, &sh, NULL, &e);
        mem_fail_after(-1);
        if (rc == 0) { ok = 1; load_free_meshes(sh, 1); }
        else { assert_int_equal(rc, MURAL_ENOMEM); assert_null(sh); }
    }
    assert_true(ok);
}

int main(int argc, char **argv)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_streams_match_loaders),
        cmocka_unit_test(test_stream_errors),
        cmocka_unit_test(test_stream_changed_file),
    cmocka_unit_test(test_stream_truncated_file),
        cmocka_unit_test(test_shares_bunny),
        cmocka_unit_test(test_shares_builtins_and_obj),
        cmocka_unit_test(test_shares_stl),
        cmocka_unit_test(test_share_changed_file),
        cmocka_unit_test(test_share_errors),
        cmocka_unit_test(test_alloc_failures),
    };
    if (argc > 1) cmocka_set_test_filter(argv[1]);
    return cmocka_run_group_tests_name("meshvisit", tests, NULL, NULL);
}
