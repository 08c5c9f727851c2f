/* Sort-last for tetrahedral meshes (render/tet/split.c): the seed's partition (vertex counts
 * halved by longest-axis cuts, every cell to one leaf by majority, ties consistent), each
 * leaf's share (own cells plus ghosts reaching into its region), and the leaves' images,
 * each rendered from its share only with rays clipped to its region and composited front to
 * back in the kd tree's visibility order, within 1/255 of the one-node image for P = 2, 3,
 * 4, 8, with the eye outside and inside the mesh, sampled and pre-integrated. */
#include "core/err.h"
#include "core/mem.h"
#include "core/tetmesh.h"
#include "render/partition/partition.h"
#include "render/tet/tet.h"

#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "tests/test_main.h"
#include "tests/tet_fixtures.h"

static void load(const char *path, tetmesh *m)
{
    mural_error e = { 0 };
    if (tetmesh_load(path, 0, m, &e) != 0) fail_msg("%s", e.msg);
}

static void test_partition(void **state)
{
    (void)state;
    tetmesh m;
    load("tests/data/tet/bunny.vtk", &m);
    for (int P = 1; P <= 8; P++) {
        part_tree t;
        double box[8][6];
        mural_error e = { 0 };
        assert_int_equal(tr_partition(&m, P, &t, box, &e), 0);
        assert_int_equal(t.nleaves, P);
        size_t nv[8] = { 0 }, nc[8] = { 0 };
        for (size_t v = 0; v < m.nverts; v++) {
            int l = tr_leaf_of(&t, m.pos + 3 * v);
            assert_true(l >= 0 && l < P);
            for (int a = 0; a < 3; a++)   /* the leaf's region holds it */
                assert_true(m.pos[3 * v + a] >= box[l][a] && m.pos[3 * v + a] < box[l][3 + a]);
            nv[l]++;
        }
        for (size_t c = 0; c < m.ncells; c++) nc[tr_owner(&t, &m, c)]++;
        size_t total = 0;
        for (int l = 0; l < P; l++) {
            /* vertex counts balanced to within a few (ties on a cut plane) */
            double want = (double)m.nverts / P;
            if (fabs(nv[l] - want) > 0.02 * want + 4) fail_msg("P %d leaf %d: %zu vertices, want %g", P, l, nv[l], want);
            assert_true(nc[l] > 0);
            total += nc[l];
        }
        assert_int_equal(total, m.ncells);
        part_tree_fini(&t);
    }
    /* ties: a cell with two vertices in each of two leaves goes to the lower leaf */
    tetmesh q;
    fx_alloc(&q, 8, 2);
    float p[8][3] = { { 0, 0, 0 }, { 0, 1, 0 }, { 3, 0, 0 }, { 3, 1, 0 }, { 0, 0, 1 }, { 0.1f, 0, 1 }, { 3, 0, 1 }, { 3.1f, 0, 1 } };
    memcpy(q.pos, p, sizeof p);
    uint32_t cells[2][4] = { { 0, 2, 4, 6 }, { 6, 2, 4, 0 } };
    memcpy(q.cell, cells, sizeof cells);
    q.nverts = 8;
    q.ncells = 2;
    part_tree t;
    double box[2][6];
    mural_error e = { 0 };
    assert_int_equal(tr_partition(&q, 2, &t, box, &e), 0);
    assert_int_equal(tr_owner(&t, &q, 0), 0);
    assert_int_equal(tr_owner(&t, &q, 1), 0);
    part_tree_fini(&t);
    tetmesh_fini(&q);
    tetmesh_fini(&m);
}

/* Front-to-back over of premultiplied images of the same frame rectangle. */
static void over(image *acc, const image *in)
{
    for (size_t i = 0; i < (size_t)acc->width * (size_t)acc->height; i++) {
        float *a = acc->rgbaf + 4 * i;
        const float *b = in->rgbaf + 4 * i;
        float w = 1.0f - a[3];
        for (int c = 0; c < 4; c++) a[c] += w * b[c];
    }
}

static double sort_last(const tetmesh *m, const tf1d *tf, const vr_view *v, int P, int integ,
                        double step, double *ghosts)
{
    part_tree t;
    double box[8][6];
    mural_error e = { 0 };
    assert_int_equal(tr_partition(m, P, &t, box, &e), 0);
    int order[8];
    double eye[3] = { v->cam.eye.x, v->cam.eye.y, v->cam.eye.z };
    part_order(&t, eye, order);
    tr_options o;
    tr_options_default(&o);
    o.integ = integ;
    o.step = step;
    /* every box must sample the same lattice: the whole mesh's automatic step */
    if (step <= 0 && integ == TR_SAMPLE) o.step = 0.5 * tetmesh_mean_edge(m);
    image one, acc;
    tr_mesh *pm;
    assert_int_equal(tr_mesh_create(m, &pm, &e), 0);
    assert_int_equal(tr_render(pm, tf, v, &o, &one, &e), 0);
    tr_mesh_destroy(pm);
    assert_int_equal(image_init(&acc, v->width, v->height, IMG_RGBAF), 0);
    size_t held = 0;
    for (int i = 0; i < P; i++) {
        int l = order[i];
        tetmesh share;
        size_t own;
        assert_int_equal(tr_share(m, &t, box[l], l, &share, &own, &e), 0);
        held += share.ncells;
        o.has_clip = 1;
        memcpy(o.clip_lo, box[l], sizeof o.clip_lo);
        memcpy(o.clip_hi, box[l] + 3, sizeof o.clip_hi);
        assert_int_equal(tr_mesh_create(&share, &pm, &e), 0);
        image part;
        assert_int_equal(tr_render(pm, tf, v, &o, &part, &e), 0);
        over(&acc, &part);
        image_fini(&part);
        tr_mesh_destroy(pm);
        tetmesh_fini(&share);
    }
    double d = fx_maxdiff(&one, &acc);
    assert_true(fx_sum_alpha(&one) > 20);
    *ghosts = (double)held / m->ncells - 1.0;
    image_fini(&one);
    image_fini(&acc);
    part_tree_fini(&t);
    return d;
}

static void test_sort_last(void **state)
{
    (void)state;
    tetmesh m;
    load("tests/data/tet/bunny.vtk", &m);
    float lo, hi;
    tetmesh_range(&m, &lo, &hi);
    tf_point p[3] = { { lo, 1, 1, 1, 0.05f }, { 0.5f * (lo + hi), 1, 0.5f, 0.1f, 0.4f }, { hi, 0.2f, 0.3f, 1, 0.9f } };
    tf1d tf;
    assert_int_equal(tf_from_points(&tf, p, 3, TF_MAX, (float)tetmesh_mean_edge(&m)), 0);
    box3 b = tetmesh_bounds(&m);
    vec3 c = box3_center(b);
    vr_view out, in;
    fx_view(&out, 40, 40, v3_add(c, v3(0.5f, 0.4f, 1.6f)), c, v3(0, 1, 0), 0, 40.0f);
    fx_view(&in, 40, 40, c, v3_add(c, v3(-0.2f, 0.1f, 1)), v3(0, 1, 0), 0, 90.0f);
    const int Ps[4] = { 2, 3, 4, 8 };
    for (int k = 0; k < 4; k++)
        for (int view = 0; view < 2; view++)
            for (int integ = 0; integ < 2; integ++) {
                double g, d = sort_last(&m, &tf, view ? &in : &out, Ps[k], integ, 0, &g);
                print_message("P %d, eye %s, %s: max difference %.3g (x255 %.3f), ghost cells %.1f%%\n",
                              Ps[k], view ? "inside" : "outside", integ ? "preint" : "sampled", d,
                              d * 255, 100 * g);
                if (d > 1.0 / 255) fail_msg("P %d view %d integ %d: %g > 1/255", Ps[k], view, integ, d);
            }
    tetmesh_fini(&m);
}

int main(int argc, char **argv)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_partition),
        cmocka_unit_test(test_sort_last),
    };
    if (argc > 1) cmocka_set_test_filter(argv[1]);
    return cmocka_run_group_tests_name("tet_sl", tests, NULL, NULL);
}
