/* The sort-last kd tree on the wire (render/run/sl_part.c, M_SLPART master -> node): what
 * the master packs the node unpacks unchanged, and a malformed tree is refused; the same
 * for a mesh scene's cell grid and tree. */
#include "core/mem.h"
#include "core/scene.h"
#include "render/compose/compose.h"
#include "render/scene/meshshare.h"
#include "render/scene/loadvol.h"
#include "render/partition/partition.h"
#include "render/run/common.h"

#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "tests/test_main.h"

/* The built-in volume at a small size (the sort-last run tests' scene) */
static const char vol_scene[] =
    "image 40 32\n"
    "eye 0 0 3\nfov 50\nnear 0.05\nfar 10\n"
    "volume builtin:blobs\n"
    "  tf 0 0 0 0 0\n  tf 0.2 0.9 0.4 0.1 0\n  tf 0.4 1 0.5 0.1 0.05\n"
    "  tf 0.7 1 0.8 0.5 0.3\n  tf 1 1 1 1 0.8\n"
    "  tf_unit 0.02\n";

/* The kd tree on the wire (M_SLPART): a real tree packs and unpacks to the same boxes and
 * needs; a need outside its box, a child loop, a wrong leaf count and every truncation are
 * refused with MURAL_EPROTO and leave nothing allocated. */
static void test_sl_tree_wire(void **state)
{
    (void)state;
    scene s;
    mural_error e = { 0, "" };
    assert_int_equal(scene_parse(vol_scene, strlen(vol_scene), "t", &s, &e), 0);
    volume whole;
    assert_int_equal(load_volume(&s, 0, NULL, NULL, &whole, &e), 0);
    part_bricks b;
    assert_int_equal(part_bricks_init(&b, whole.dim, 8), 0);
    assert_int_equal(part_bricks_add_volume(&b, &whole), 0);
    const int P = 5;
    part_tree t, u;
    assert_int_equal(part_kd_volume_budget(&b, &s.vol[0].tf, P, 0.10, &t, &e), 0);
    wire_buf w;
    wire_buf_init(&w);
    assert_int_equal(run_sl_pack_tree(&w, &t), 0);
    wire_reader r;
    wire_reader_init(&r, w.data, w.len);
    assert_int_equal(run_sl_unpack_tree(&r, P, whole.dim, &u, &e), 0);
    for (int l = 0; l < P; l++) {
        assert_memory_equal(u.box[l], t.box[l], sizeof t.box[l]);
        assert_memory_equal(u.need[l], t.need[l], sizeof t.need[l]);
    }
    part_tree_fini(&u);
    /* a wrong part count */
    wire_reader_init(&r, w.data, w.len);
    assert_int_equal(run_sl_unpack_tree(&r, P + 1, whole.dim, &u, &e), MURAL_EPROTO);
    /* every truncation */
    for (size_t n = 0; n < w.len; n += 7) {
        wire_reader_init(&r, w.data, n);
        assert_int_equal(run_sl_unpack_tree(&r, P, whole.dim, &u, &e), MURAL_EPROTO);
        assert_null(u.nodes);
    }
    /* the last need grown past its box: the last i32 is the last leaf's need hi z */
    unsigned char *bad = malloc(w.len);
    assert_non_null(bad);
    memcpy(bad, w.data, w.len);
    int32_t big = t.box[P - 1][5] + 2;
    if (t.need[P - 1][5] == 0) big = 1;          /* an empty need: make it half empty */
    for (int k = 0; k < 4; k++) bad[w.len - 4 + k] = (unsigned char)((uint32_t)big >> (24 - 8 * k));
    wire_reader_init(&r, bad, w.len);
    assert_int_equal(run_sl_unpack_tree(&r, P, whole.dim, &u, &e), MURAL_EPROTO);
    /* the root's first child pointing back at the root: bytes 4.. are node 0 (i32 axis,
     * f64 cut, i32 child0) */
    memcpy(bad, w.data, w.len);
    memset(bad + 4 + 4 + 8, 0, 4);
    wire_reader_init(&r, bad, w.len);
    assert_int_equal(run_sl_unpack_tree(&r, P, whole.dim, &u, &e), MURAL_EPROTO);
    free(bad);
    wire_buf_fini(&w);
    part_tree_fini(&t);
    part_bricks_fini(&b);
    volume_fini(&whole);
}

/* The mesh partition on the wire: grid and tree come back exactly (the cell function on
 * the nodes must see the master's doubles bit for bit); truncations, a bad grid and a tree
 * whose boxes leave the grid are refused. */
static void test_sl_mesh_part_wire(void **state)
{
    (void)state;
    scene s;
    mural_error e = { 0, "" };
    const char *text = "mesh tests/data/bunny.ply\n  scale 3\n  translate 0.1 0.2 0.3\n";
    assert_int_equal(scene_parse(text, strlen(text), "t", &s, &e), 0);
    ms_grid g, h;
    double *w;
    assert_int_equal(ms_scan(&s, MS_GRID_MAX, &g, &w, &e), 0);
    const int P = 6;
    part_tree t, u;
    assert_int_equal(part_kd_cells(g.n, w, P, &t, &e), 0);
    mem_free(w);
    wire_buf b;
    wire_buf_init(&b);
    assert_int_equal(run_sl_pack_mesh_part(&b, &g, &t), 0);
    wire_reader r;
    wire_reader_init(&r, b.data, b.len);
    assert_int_equal(run_sl_unpack_mesh_part(&r, P, &h, &u, &e), 0);
    assert_memory_equal(&g, &h, sizeof g);
    for (int l = 0; l < P; l++) assert_memory_equal(u.box[l], t.box[l], sizeof t.box[l]);
    part_tree_fini(&u);
    for (size_t n = 0; n < b.len; n += 5) {
        wire_reader_init(&r, b.data, n);
        assert_int_equal(run_sl_unpack_mesh_part(&r, P, &h, &u, &e), MURAL_EPROTO);
        assert_null(u.nodes);
    }
    unsigned char *bad = malloc(b.len);
    assert_non_null(bad);
    /* bytes 0..47: lo, hi (f64), then n[0..2] (i32): n[0] = 0, n[1] = 65, hi[0] < lo[0] */
    const size_t at[3] = { 48, 52, 24 };
    const unsigned char val[3][8] = { { 0, 0, 0, 0 }, { 0, 0, 0, 65 },
                                      { 0xc0, 0x59, 0, 0, 0, 0, 0, 0 } };   /* -100.0 */
    for (int k = 0; k < 3; k++) {
        memcpy(bad, b.data, b.len);
        memcpy(bad + at[k], val[k], k == 2 ? 8 : 4);
        wire_reader_init(&r, bad, b.len);
        assert_int_equal(run_sl_unpack_mesh_part(&r, P, &h, &u, &e), MURAL_EPROTO);
        assert_non_null(strstr(e.msg, "grid"));
    }
    /* fewer cells on x than the boxes use: a box outside the grid */
    memcpy(bad, b.data, b.len);
    bad[51] = (unsigned char)(g.n[0] / 4);
    wire_reader_init(&r, bad, b.len);
    assert_int_equal(run_sl_unpack_mesh_part(&r, P, &h, &u, &e), MURAL_EPROTO);
    free(bad);
    wire_buf_fini(&b);
    part_tree_fini(&t);
}

/* The pipelined tree's parameters (--compositors) take --zlib on the pieces as the lockstep
 * path does (doc/sort-last.md: levels 1..9 compress every compositing piece; 0 and off
 * leave them plain). */
static void test_sl_pipe_params_zlib(void **state)
{
    (void)state;
    scene s;
    mural_error e = { 0, "" };
    assert_int_equal(scene_parse(vol_scene, strlen(vol_scene), "t", &s, &e), 0);
    const int level[] = { -1, 0, 1, 6, 9 }, want[] = { 0, 0, 1, 6, 9 };
    for (int k = 0; k < 5; k++) {
        run_params p;
        run_params_default(&p);
        p.mode = RUN_SORT_LAST;
        snprintf(p.compose, sizeof p.compose, "tree");
        p.compositors = 1;
        p.zlib = level[k];
        comp_params cp;
        run_sl_pipe_params(&p, &s, 3, 1, &cp);
        assert_int_equal(cp.zlib, want[k]);
        assert_int_equal(cp.op, COMP_OVER);
    }
}

/* The layout check runs on every node with the parameters as they came over the wire: a
 * negative compositor count is refused, not divided by. */
static void test_sl_compositors_check_negative(void **state)
{
    (void)state;
    mural_error e = { 0, "" };
    run_params p;
    run_params_default(&p);
    p.mode = RUN_SORT_LAST;
    snprintf(p.compose, sizeof p.compose, "tree");
    const int bad[] = { -1, -2, -3, -1000, -2147483647 - 1 };
    for (int k = 0; k < 5; k++)
        for (int P = 2; P <= 8; P++) {
            p.compositors = bad[k];
            assert_int_equal(run_sl_compositors_check(&p, P, &e), MURAL_EINVAL);
        }
    p.compositors = 1;
    assert_int_equal(run_sl_compositors_check(&p, 3, &e), 0);
}

static const struct CMUnitTest tests[] = {
    cmocka_unit_test(test_sl_tree_wire),
    cmocka_unit_test(test_sl_mesh_part_wire),
    cmocka_unit_test(test_sl_pipe_params_zlib),
    cmocka_unit_test(test_sl_compositors_check_negative),
};

MURAL_TEST_MAIN("sl_part", tests)
