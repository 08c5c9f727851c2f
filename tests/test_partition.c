/* Unit tests for render/partition/: the published slab example, the optimal 1D split
 * against brute force, brick counting, the content-balanced kd trees for volumes and
 * meshes, ghost boxes and the front-to-back visibility order. */
#include "render/partition/partition.h"

#include "core/err.h"
#include "core/mem.h"
#include "core/mesh.h"
#include "core/tf.h"
#include "core/nrrd.h"
#include "core/volume.h"

#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "tests/test_main.h"

static const double slabs16[16] = { 12, 28, 61, 138, 149, 154, 139, 104,
                                    106, 139, 156, 151, 129, 62, 29, 13 };

static void test_slab_example(void **state)
{
    (void)state;
    int cuts[5];
    double sums[4];
    assert_int_equal(part_split_1d_equal(16, 4, cuts), 0);
    part_run_sums(slabs16, cuts, 4, sums);
    assert_true(sums[0] == 239 && sums[1] == 546 && sums[2] == 552 && sums[3] == 233);
    assert_int_equal(part_split_1d_optimal(slabs16, 16, 4, cuts), 0);
    part_run_sums(slabs16, cuts, 4, sums);
    assert_true(sums[0] == 388 && sums[1] == 397 && sums[2] == 401 && sums[3] == 384);
    assert_int_equal(cuts[0], 0);
    assert_int_equal(cuts[1], 5);
    assert_int_equal(cuts[2], 8);
    assert_int_equal(cuts[3], 11);
    assert_int_equal(cuts[4], 16);
}

static double sq_dev(const double *w, const int *cuts, int parts)
{
    double tot = 0, s = 0, sums[16];
    part_run_sums(w, cuts, parts, sums);
    for (int i = 0; i < parts; i++) tot += sums[i];
    for (int i = 0; i < parts; i++) s += (sums[i] - tot / parts) * (sums[i] - tot / parts);
    return s;
}

/* Enumerates every contiguous split (cuts strictly increasing) and returns the least cost. */
static double brute_best(const double *w, int n, int parts, int *cuts, int k)
{
    if (k == parts) {
        cuts[parts] = n;
        return cuts[parts - 1] < n ? sq_dev(w, cuts, parts) : INFINITY;
    }
    double best = INFINITY;
    for (int c = cuts[k - 1] + 1; c <= n - (parts - k); c++) {
        cuts[k] = c;
        double v = brute_best(w, n, parts, cuts, k + 1);
        if (v < best) best = v;
    }
    return best;
}

static void test_split_vs_brute_force(void **state)
{
    (void)state;
    srand(7);
    int cuts[17], bcuts[17];
    for (int trial = 0; trial < 60; trial++) {
        int n = 1 + rand() % 11, parts = 1 + rand() % n;
        double w[16];
        for (int i = 0; i < n; i++) w[i] = rand() % 50;
        assert_int_equal(part_split_1d_optimal(w, n, parts, cuts), 0);
        for (int i = 0; i < parts; i++) assert_true(cuts[i] < cuts[i + 1]);
        bcuts[0] = 0;
        double best = brute_best(w, n, parts, bcuts, 1);
        assert_true(fabs(sq_dev(w, cuts, parts) - best) < 1e-9);
    }
    /* the full example too: 455 candidate splits */
    bcuts[0] = 0;
    double best = brute_best(slabs16, 16, 4, bcuts, 1);
    assert_int_equal(part_split_1d_optimal(slabs16, 16, 4, cuts), 0);
    assert_true(fabs(sq_dev(slabs16, cuts, 4) - best) < 1e-9);
    double bad[3] = { 1, -2, 3 };
    assert_int_equal(part_split_1d_optimal(bad, 3, 2, cuts), MURAL_EINVAL);
    assert_int_equal(part_split_1d_optimal(slabs16, 16, 17, cuts), MURAL_EINVAL);
    assert_int_equal(part_split_1d_optimal(slabs16, 16, 0, cuts), MURAL_EINVAL);
}

/* ---- volumes ---- */

#define VX 40
#define VY 33
#define VZ 29
#define BR 4

/* A ball of value 200 around (8, 9, 6), radius 9, in a field of 10; the TF is transparent
 * below 100.  With g_dust, single samples of 200 also sit at the grid's 8 corners and the
 * middles of its 12 edges: few non-empty bricks, far apart, so a content-balanced leaf
 * that gets several of them needs a large tight box. */
static int g_dust;
static int g_dim[3] = { VX, VY, VZ };     /* the grid field() describes */

static float field(int i, int j, int k)
{
    double dx = i - 8, dy = j - 9, dz = k - 6;
    if (g_dust) {
        int at[3] = { i, j, k }, edge = 0, corner = 1;
        for (int a = 0; a < 3; a++) {
            int end = at[a] == 0 || at[a] == g_dim[a] - 1, mid = at[a] == g_dim[a] / 2;
            corner &= end;
            edge += end ? 1 : mid ? 0 : -9;
        }
        if (corner || edge == 2) return 200.0f;
    }
    return dx * dx + dy * dy + dz * dz <= 81 ? 200.0f : 10.0f;
}

static void make_tf(tf1d *tf)
{
    tf_point pts[4] = { { 0, 0, 0, 0, 0 }, { 99, 0, 0, 0, 0 }, { 100, 1, 1, 1, 0.5f },
                        { 255, 1, 1, 1, 0.5f } };
    assert_int_equal(tf_from_points(tf, pts, 4, 256, 1.0f), 0);
}

static void fill(volume *v)
{
    for (int k = v->lo[2]; k < v->hi[2]; k++)
        for (int j = v->lo[1]; j < v->hi[1]; j++)
            for (int i = v->lo[0]; i < v->hi[0]; i++) volume_set(v, i, j, k, field(i, j, k));
}

/* Reference: brick (bi,bj,bk) is non-empty iff one of its samples (inclusive range) is in
 * the ball. */
static int ref_nonempty(int bi, int bj, int bk)
{
    int dim[3] = { VX, VY, VZ }, b[3] = { bi, bj, bk }, lo[3], hi[3];
    for (int a = 0; a < 3; a++) {
        lo[a] = b[a] * BR;
        hi[a] = (b[a] + 1) * BR;
        if (hi[a] > dim[a] - 1) hi[a] = dim[a] - 1;
    }
    for (int k = lo[2]; k <= hi[2]; k++)
        for (int j = lo[1]; j <= hi[1]; j++)
            for (int i = lo[0]; i <= hi[0]; i++)
                if (field(i, j, k) > 100) return 1;
    return 0;
}

static void make_bricks(part_bricks *b, int split_in_two)
{
    int dim[3] = { VX, VY, VZ };
    assert_int_equal(part_bricks_init(b, dim, BR), 0);
    if (!split_in_two) {
        int lo[3] = { 0, 0, 0 };
        volume v;
        assert_int_equal(volume_init(&v, dim, lo, dim, VOL_U8), 0);
        fill(&v);
        assert_int_equal(part_bricks_add_volume(b, &v), 0);
        volume_fini(&v);
        return;
    }
    /* streamed as two slabs of z, the way a reader that never holds it all would */
    for (int half = 0; half < 2; half++) {
        int lo[3] = { 0, 0, half ? 13 : 0 }, hi[3] = { VX, VY, half ? VZ : 13 };
        volume v;
        assert_int_equal(volume_init(&v, dim, lo, hi, VOL_U8), 0);
        fill(&v);
        assert_int_equal(part_bricks_add_volume(b, &v), 0);
        volume_fini(&v);
    }
}

static void test_brick_counts(void **state)
{
    (void)state;
    tf1d tf;
    make_tf(&tf);
    part_bricks b1, b2;
    make_bricks(&b1, 0);
    make_bricks(&b2, 1);
    /* 39 cells / 4 -> 10 bricks, 32 -> 8, 28 -> 7 */
    assert_int_equal(b1.n[0], 10);
    assert_int_equal(b1.n[1], 8);
    assert_int_equal(b1.n[2], 7);
    int full = 0;
    for (int k = 0; k < b1.n[2]; k++)
        for (int j = 0; j < b1.n[1]; j++)
            for (int i = 0; i < b1.n[0]; i++) {
                int r = ref_nonempty(i, j, k);
                assert_int_equal(part_brick_nonempty(&b1, &tf, i, j, k), r);
                assert_int_equal(part_brick_nonempty(&b2, &tf, i, j, k), r);
                full += r;
            }
    assert_true(full > 20 && full < 10 * 8 * 7 / 2);
    part_bricks_fini(&b1);
    part_bricks_fini(&b2);
    int bad[3] = { 0, 4, 4 };
    assert_int_equal(part_bricks_init(&b1, bad, 4), MURAL_EINVAL);
}

/* Non-empty bricks whose cells lie inside the sample box (cells [lo, hi)). */
static int count_in_box(const part_bricks *b, const tf1d *tf, const int box[6])
{
    int n = 0;
    for (int k = 0; k < b->n[2]; k++)
        for (int j = 0; j < b->n[1]; j++)
            for (int i = 0; i < b->n[0]; i++) {
                int idx[3] = { i, j, k }, inside = 1;
                for (int a = 0; a < 3; a++)
                    if (idx[a] * BR < box[a] || idx[a] * BR >= box[3 + a]) inside = 0;
                if (inside) n += part_brick_nonempty(b, tf, i, j, k);
            }
    return n;
}

static void test_kd_volume_tiles_and_balances(void **state)
{
    (void)state;
    tf1d tf;
    make_tf(&tf);
    part_bricks b;
    make_bricks(&b, 0);
    int total = 0;
    for (int k = 0; k < b.n[2]; k++)
        for (int j = 0; j < b.n[1]; j++)
            for (int i = 0; i < b.n[0]; i++) total += part_brick_nonempty(&b, &tf, i, j, k);
    static unsigned char owner[VX * VY * VZ];
    const int ps[] = { 1, 2, 3, 4, 5, 8 };
    for (size_t pi = 0; pi < sizeof ps / sizeof *ps; pi++) {
        int P = ps[pi];
        part_tree t;
        mural_error e = { 0 };
        assert_int_equal(part_kd_volume(&b, &tf, P, &t, &e), 0);
        assert_int_equal(t.nleaves, P);
        assert_int_equal(t.nnodes, 2 * P - 1);
        memset(owner, 0, sizeof owner);
        int sum = 0, maxw = 0;
        for (int l = 0; l < P; l++) {
            const int *bx = t.box[l];
            for (int k = bx[2]; k < bx[5]; k++)
                for (int j = bx[1]; j < bx[4]; j++)
                    for (int i = bx[0]; i < bx[3]; i++) owner[(k * VY + j) * VX + i]++;
            int w = count_in_box(&b, &tf, bx);
            assert_int_equal(w, (int)t.nodes[t.leaf_node[l]].weight);
            sum += w;
            if (w > maxw) maxw = w;
        }
        for (int i = 0; i < VX * VY * VZ; i++) assert_int_equal(owner[i], 1);   /* exact tiling */
        assert_int_equal(sum, total);
        /* content balance: the ball fills one corner, yet no part gets much more than its
         * share (cuts are whole brick slabs, so allow 40% over) */
        assert_true(maxw <= 1.4 * total / P + 1);
        part_tree_fini(&t);
    }
    /* more parts than bricks */
    part_tree t;
    mural_error e = { 0 };
    assert_int_equal(part_kd_volume(&b, &tf, 10 * 8 * 7 + 1, &t, &e), MURAL_ERANGE);
    part_bricks_fini(&b);
}

/* Mixed scenes: extra weight per brick (triangles) joins the non-empty counts.  Zero extra
 * gives part_kd_volume's tree; a heavy extra weight in the far corner from the ball pulls
 * the cuts there (the leaf holding it gets less volume content), each leaf's node weight is
 * its non-empty count plus its extra, and a negative weight is refused. */
static void test_kd_volume_weighted(void **state)
{
    (void)state;
    tf1d tf;
    make_tf(&tf);
    part_bricks b;
    make_bricks(&b, 0);
    size_t nb = (size_t)b.n[0] * b.n[1] * b.n[2];
    double *w = calloc(nb, sizeof *w);
    assert_non_null(w);
    mural_error e = { 0 };
    part_tree t0, t1;
    assert_int_equal(part_kd_volume(&b, &tf, 4, &t0, &e), 0);
    assert_int_equal(part_kd_volume_weighted(&b, &tf, w, 4, &t1, &e), 0);
    for (int l = 0; l < 4; l++) {
        assert_memory_equal(t0.box[l], t1.box[l], sizeof t0.box[l]);
        assert_memory_equal(t0.need[l], t1.need[l], sizeof t0.need[l]);
    }
    part_tree_fini(&t1);
    int total = 0;
    for (int k = 0; k < b.n[2]; k++)
        for (int j = 0; j < b.n[1]; j++)
            for (int i = 0; i < b.n[0]; i++) total += part_brick_nonempty(&b, &tf, i, j, k);
    /* the brick farthest from the origin corner carries as much as all the volume */
    size_t far = nb - 1;
    w[far] = total;
    assert_int_equal(part_kd_volume_weighted(&b, &tf, w, 4, &t1, &e), 0);
    double sum = 0, heavy = -1;
    for (int l = 0; l < 4; l++) {
        const int *bx = t1.box[l];
        double nw = t1.nodes[t1.leaf_node[l]].weight;
        int in = bx[3] == b.dim[0] && bx[4] == b.dim[1] && bx[5] == b.dim[2];
        assert_true(fabs(nw - (count_in_box(&b, &tf, bx) + (in ? total : 0))) < 1e-9);
        if (in) heavy = count_in_box(&b, &tf, bx);
        sum += nw;
    }
    assert_true(fabs(sum - 2.0 * total) < 1e-9);
    /* the leaf with the heavy brick holds less of the volume than a quarter */
    assert_true(heavy >= 0 && heavy < total / 4.0);
    part_tree_fini(&t1);
    w[far] = -1;
    assert_int_equal(part_kd_volume_weighted(&b, &tf, w, 4, &t1, &e), MURAL_EINVAL);
    part_tree_fini(&t0);
    free(w);
    part_bricks_fini(&b);
}

/* The published 16-slab example as a volume: a 16-brick-long grid whose slabs hold the
 * given numbers of non-empty bricks.  The binary kd split over 4 parts must find the
 * optimal contiguous split, not the equal-volume one (max 552). */
/* The memory budget: with the ball in one corner and dust far apart the content-balanced
 * tree gives some leaf several specks of dust, so the tight box it must load spans much
 * more than 1/P of the grid; under a 10% budget every leaf needs at most 1.1/P of the
 * samples (need = part_tight_box of its box), the boxes still tile the grid, slack 0 is the
 * plain tree, and a negative slack is refused. */
static void test_kd_volume_budget(void **state)
{
    (void)state;
    tf1d tf;
    make_tf(&tf);
    /* a larger grid than the other tests': the budget counts the half-voxel fringe a
     * tight box carries (one sample layer per axis), which a 40-sample grid cannot fit */
    enum { BX = 128, BY = 96, BZ = 96 };
    int dim[3] = { BX, BY, BZ }, lo0[3] = { 0, 0, 0 };
    part_bricks b;
    volume v;
    assert_int_equal(part_bricks_init(&b, dim, BR), 0);
    assert_int_equal(volume_init(&v, dim, lo0, dim, VOL_U8), 0);
    g_dust = 1;
    memcpy(g_dim, dim, sizeof dim);
    fill(&v);
    g_dust = 0;
    g_dim[0] = VX; g_dim[1] = VY; g_dim[2] = VZ;
    assert_int_equal(part_bricks_add_volume(&b, &v), 0);
    volume_fini(&v);
    static unsigned char owner[BX * BY * BZ];
    const int ps[] = { 2, 3, 4, 8 };
    double total = (double)BX * BY * BZ, worst_plain = 0, worst_need = 0;
    for (size_t pi = 0; pi < sizeof ps / sizeof *ps; pi++) {
        int P = ps[pi];
        part_tree t, plain, zero;
        mural_error e = { 0 };
        assert_int_equal(part_kd_volume_budget(&b, &tf, P, 0.10, &t, &e), 0);
        assert_int_equal(part_kd_volume(&b, &tf, P, &plain, &e), 0);
        assert_int_equal(part_kd_volume_budget(&b, &tf, P, 0.0, &zero, &e), 0);
        memset(owner, 0, sizeof owner);
        for (int l = 0; l < P; l++) {
            const int *bx = t.box[l];
            double n = 1, np = 1;
            for (int a = 0; a < 3; a++) {
                n *= bx[3 + a] - bx[a];
            }
            /* what the leaf loads (its tight box) is within the budget, and it is exactly
             * part_tight_box of the box */
            int tight[6];
            part_tight_box(&b, &tf, bx, tight);
            assert_memory_equal(tight, t.need[l], sizeof tight);
            double need = 1;
            for (int a = 0; a < 3; a++) need *= t.need[l][3 + a] - t.need[l][a];
            if (!(need <= 1.10 * total / P)) print_message("P=%d leaf %d needs %.3f of 1/P\n", P, l, need / (total / P));
            assert_true(need <= 1.10 * total / P);
            if (need / (total / P) > worst_need) worst_need = need / (total / P);
            int ptight[6];
            part_tight_box(&b, &tf, plain.box[l], ptight);
            for (int a = 0; a < 3; a++) np *= ptight[3 + a] - ptight[a];
            if (np / (total / P) > worst_plain) worst_plain = np / (total / P);
            for (int k = bx[2]; k < bx[5]; k++)
                for (int j = bx[1]; j < bx[4]; j++)
                    for (int i = bx[0]; i < bx[3]; i++) owner[(k * BY + j) * BX + i]++;
            assert_memory_equal(zero.box[l], plain.box[l], sizeof zero.box[l]);
        }
        for (int i = 0; i < BX * BY * BZ; i++) assert_int_equal(owner[i], 1);
        part_tree_fini(&t);
        part_tree_fini(&plain);
        part_tree_fini(&zero);
    }
    print_message("budget test: largest need %.3f of 1/P with the budget, %.3f without\n",
                  worst_need, worst_plain);
    assert_true(worst_plain > 1.10);        /* without the budget some leaf is over it */
    part_tree t;
    assert_int_equal(part_kd_volume_budget(&b, &tf, 4, -0.5, &t, NULL), MURAL_EINVAL);
    part_bricks_fini(&b);
}

static void test_kd_volume_slab_example(void **state)
{
    (void)state;
    /* grid 16 bricks in x, 160 bricks in the y-z cross-section (16 x 10); slab s has its
     * first slabs16[s] bricks of the cross-section at value 200 */
    int dim[3] = { 16 * 2 + 1, 16 * 2 + 1, 10 * 2 + 1 };
    part_bricks b;
    assert_int_equal(part_bricks_init(&b, dim, 2), 0);
    for (int k = 0; k < b.n[2]; k++)
        for (int j = 0; j < b.n[1]; j++)
            for (int i = 0; i < b.n[0]; i++) {
                size_t x = ((size_t)k * b.n[1] + j) * b.n[0] + i;
                b.vmin[x] = b.vmax[x] = (k * 16 + j) < slabs16[i] ? 200.0f : 10.0f;
            }
    tf1d tf;
    make_tf(&tf);
    part_tree t;
    mural_error e = { 0 };
    assert_int_equal(part_kd_volume(&b, &tf, 4, &t, &e), 0);
    double maxw = 0, sum = 0;
    for (int l = 0; l < 4; l++) {
        double w = t.nodes[t.leaf_node[l]].weight;
        sum += w;
        if (w > maxw) maxw = w;
    }
    assert_true(sum == 1570);
    assert_true(maxw < 552);
    /* By hand: the root's share is 1570 * 2/4 = 785, and the prefix sums of the slabs reach
     * exactly 785 after 8 slabs; the left half's share 392.5 is nearest at 388 (5 slabs), the
     * right half's at 106+139+156 = 401.  So the binary kd split lands on the published
     * optimum 388/397/401/384, with cuts after slabs 5, 8 and 11 (samples 10, 16, 22). */
    const double want[4] = { 388, 397, 401, 384 };
    const int cut_at[5] = { 0, 10, 16, 22, 33 };
    for (int l = 0; l < 4; l++) {
        assert_true(t.nodes[t.leaf_node[l]].weight == want[l]);
        assert_int_equal(t.box[l][0], cut_at[l]);
        assert_int_equal(t.box[l][3], cut_at[l + 1]);
        assert_true(t.box[l][1] == 0 && t.box[l][4] == dim[1] && t.box[l][2] == 0 && t.box[l][5] == dim[2]);
    }
    part_tree_fini(&t);
    part_bricks_fini(&b);
}

static void test_ghost_box(void **state)
{
    (void)state;
    int dim[3] = { 17, 20, 17 }, box[6] = { 0, 5, 3, 10, 20, 17 }, out[6];
    part_ghost_box(box, dim, out);
    int want[6] = { 0, 4, 2, 11, 20, 17 };
    assert_memory_equal(out, want, sizeof want);
    part_ghost_box(box, dim, box);    /* aliasing */
    assert_memory_equal(box, want, sizeof want);
}

/* ---- visibility order ---- */

/* Independent check by ray sampling: along each of many rays from the eye, the leaves
 * the ray passes through (with a segment of positive length inside the leaf's region
 * [lo - 1/2, hi - 1/2]) must appear in `order` in the order the ray meets them.  On a cut plane the
 * rays that run inside the plane meet both sides only in zero-length segments, so they
 * do not constrain the order. */
static int order_ok(const part_tree *t, const double eye[3], const int *order)
{
    int seen[64] = { 0 }, pos[64];
    for (int i = 0; i < t->nleaves; i++) {
        if (order[i] < 0 || order[i] >= t->nleaves || seen[order[i]]) return 0;
        seen[order[i]] = 1;
        pos[order[i]] = i;
    }
    unsigned seed = 12345;
    for (int r = 0; r < 3000; r++) {
        double d[3];
        for (int a = 0; a < 3; a++) {
            seed = seed * 1103515245u + 12345u;
            d[a] = ((seed >> 8) & 0xffff) / 32768.0 - 1.0;
        }
        /* some rays exactly along the axes' planes, to include grazing cases */
        if (r < 6) {
            d[0] = d[1] = d[2] = 0;
            d[r / 2] = r % 2 ? -1 : 1;
        }
        double mid[64];
        int hit[64], nh = 0;
        for (int l = 0; l < t->nleaves; l++) {
            double t0 = 0, t1 = INFINITY;
            for (int a = 0; a < 3; a++) {
                /* the region a leaf owns: half way between sample layers */
                double lo = t->box[l][a] - 0.5, hi = t->box[l][3 + a] - 0.5;
                if (d[a] == 0) {
                    if (eye[a] <= lo || eye[a] >= hi) t1 = -1;   /* on a face: grazing */
                    continue;
                }
                double ta = (lo - eye[a]) / d[a], tb = (hi - eye[a]) / d[a];
                if (ta > tb) { double x = ta; ta = tb; tb = x; }
                if (ta > t0) t0 = ta;
                if (tb < t1) t1 = tb;
            }
            if (t1 - t0 > 1e-9 && t1 < INFINITY) {
                hit[nh] = l;
                mid[nh++] = 0.5 * (t0 + t1);
            }
        }
        for (int i = 0; i < nh; i++)
            for (int j = 0; j < nh; j++)
                if (mid[i] < mid[j] && pos[hit[i]] > pos[hit[j]]) return 0;
    }
    return 1;
}

/* Reverse an order: must fail the checker for an eye outside a 2-part split, proving the
 * checker can fail. */
static void reverse(int *o, int n)
{
    for (int i = 0; i < n / 2; i++) {
        int x = o[i];
        o[i] = o[n - 1 - i];
        o[n - 1 - i] = x;
    }
}

static void test_visibility_order(void **state)
{
    (void)state;
    tf1d tf;
    make_tf(&tf);
    part_bricks b;
    make_bricks(&b, 0);
    const int ps[] = { 1, 2, 3, 5, 8 };
    for (size_t pi = 0; pi < sizeof ps / sizeof *ps; pi++) {
        part_tree t;
        assert_int_equal(part_kd_volume(&b, &tf, ps[pi], &t, NULL), 0);
        int order[8];
        for (int oct = 0; oct < 8; oct++) {
            double eye[3] = { oct & 1 ? VX + 30 : -30, oct & 2 ? VY + 5 : -50,
                              oct & 4 ? VZ + 70 : -2 };
            part_order(&t, eye, order);
            assert_true(order_ok(&t, eye, order));
        }
        /* inside the data, at several points */
        for (int s = 0; s < 20; s++) {
            double eye[3] = { (s * 7) % VX + 0.3, (s * 11) % VY + 0.6, (s * 5) % VZ + 0.1 };
            part_order(&t, eye, order);
            assert_true(order_ok(&t, eye, order));
        }
        /* exactly on every cut plane, inside the data */
        for (int n = 0; n < t.nnodes; n++) {
            if (t.nodes[n].axis < 0) continue;
            double eye[3] = { VX / 2.0 + 0.25, VY / 3.0, VZ / 2.0 - 0.5 };
            eye[t.nodes[n].axis] = t.nodes[n].cut;
            part_order(&t, eye, order);
            assert_true(order_ok(&t, eye, order));
        }
        if (ps[pi] == 2) {
            /* two leaves: the near one first, whichever side the eye is on */
            const part_node *r = &t.nodes[0];
            double eye[3] = { VX / 2.0, VY / 2.0, VZ / 2.0 };
            eye[r->axis] = r->cut - 0.5;
            part_order(&t, eye, order);
            assert_true(order[0] == 0 && order[1] == 1);
            eye[r->axis] = r->cut + 0.5;
            part_order(&t, eye, order);
            assert_true(order[0] == 1 && order[1] == 0);
            reverse(order, 2);
            assert_false(order_ok(&t, eye, order));
        }
        part_tree_fini(&t);
    }
    part_bricks_fini(&b);
    double o[3] = { 1, 2, 3 }, sp[3] = { 0.5, 2, 1 }, idx[3];
    part_world_to_index(o, sp, v3(2, 6, 3), idx);
    assert_true(idx[0] == 2 && idx[1] == 2 && idx[2] == 0);
}

/* The real liver labels (438 x 353 x 165, labels 0, 84, 85, 127, 255) with a transfer
 * function that hides label 0: content-balanced leaves hold close to 1/P of the non-empty
 * bricks each, tile the grid, and their tight boxes (what a node loads) hold every
 * non-empty brick of the leaf. */
static void test_liver_partition(void **state)
{
    (void)state;
    volume v;
    mural_error e = { 0 };
    int rc = nrrd_load("tests/data/liver.nhdr", &v, &e);
    if (rc) MURAL_SKIP("test_liver_partition: cannot load the liver data set: %s",
                       err_text(&e, rc));
    tf_point pts[4] = { { 0, 0, 0, 0, 0 }, { 42, 0, 0, 0, 0 }, { 43, 1, 0.5f, 0.5f, 0.2f },
                        { 255, 1, 1, 1, 0.8f } };
    tf1d tf;
    assert_int_equal(tf_from_points(&tf, pts, 4, 256, 1.0f), 0);
    part_bricks b;
    assert_int_equal(part_bricks_init(&b, v.dim, 8), 0);
    assert_int_equal(part_bricks_add_volume(&b, &v), 0);
    long total = 0, all = (long)b.n[0] * b.n[1] * b.n[2];
    for (int k = 0; k < b.n[2]; k++)
        for (int j = 0; j < b.n[1]; j++)
            for (int i = 0; i < b.n[0]; i++) total += part_brick_nonempty(&b, &tf, i, j, k);
    assert_true(total > all / 20 && total < all);
    double vox = (double)v.dim[0] * v.dim[1] * v.dim[2];
    for (int P = 4; P <= 8; P += 4) {
        part_tree t;
        assert_int_equal(part_kd_volume(&b, &tf, P, &t, &e), 0);
        long sum = 0;
        double maxw = 0, maxbox = 0, maxtight = 0;
        for (int l = 0; l < P; l++) {
            int tight[6], g[6];
            long n = part_tight_box(&b, &tf, t.box[l], tight);
            assert_true(n == (long)t.nodes[t.leaf_node[l]].weight);
            sum += n;
            if (n > maxw) maxw = (double)n;
            for (int a = 0; a < 3; a++)
                assert_true(tight[a] >= t.box[l][a] && tight[3 + a] <= t.box[l][3 + a]);
            part_ghost_box(tight, v.dim, g);
            double tb = (double)(g[3] - g[0]) * (g[4] - g[1]) * (g[5] - g[2]);
            double bb = (double)(t.box[l][3] - t.box[l][0]) * (t.box[l][4] - t.box[l][1]) *
                        (t.box[l][5] - t.box[l][2]);
            if (tb > maxtight) maxtight = tb;
            if (bb > maxbox) maxbox = bb;
        }
        assert_int_equal(sum, total);
        assert_true(maxw <= 1.15 * total / P);
        /* issue 6: a node's data (its tight box and ghost layer) within 1/P of the volume
         * plus 10%; the whole kd boxes are not (content balance makes empty boxes large) */
        assert_true(maxtight <= 1.1 * vox / P);
        print_message("liver P=%d: %ld non-empty bricks of %ld; largest leaf %.0f (%.3f of 1/P); "
                      "largest box %.3f of 1/P of the voxels, largest tight box + ghost %.3f\n",
                      P, total, all, maxw, maxw * P / total, maxbox * P / vox, maxtight * P / vox);
        part_tree_fini(&t);
        /* under the 10% budget (what sort-last runs use) every leaf's need (tight box) is
         * within 1.1/P of the voxels */
        assert_int_equal(part_kd_volume_budget(&b, &tf, P, 0.10, &t, &e), 0);
        double bmax = 0, bw = 0;
        for (int l = 0; l < P; l++) {
            const int *x = t.need[l];
            double bb = (double)(x[3] - x[0]) * (x[4] - x[1]) * (x[5] - x[2]);
            assert_true(bb <= 1.10 * vox / P);
            if (bb > bmax) bmax = bb;
            if (t.nodes[t.leaf_node[l]].weight > bw) bw = t.nodes[t.leaf_node[l]].weight;
        }
        print_message("liver P=%d, budget 10%%: largest need %.3f of 1/P, largest leaf %.3f of "
                      "1/P of the non-empty bricks\n", P, bmax * P / vox, bw * P / total);
        part_tree_fini(&t);
    }
    part_bricks_fini(&b);
    volume_fini(&v);
}

/* ---- meshes ---- */

/* n small triangles: 80% packed near the origin, the rest spread over [0,10]^3. */
static void make_mesh(mesh *m, size_t n)
{
    assert_int_equal(mesh_init(m, 3 * n, n, 0, 0), 0);
    srand(11);
    for (size_t t = 0; t < n; t++) {
        double scale = t % 5 ? 1.0 : 10.0;
        double cx = scale * rand() / RAND_MAX, cy = scale * rand() / RAND_MAX,
               cz = scale * rand() / RAND_MAX;
        for (int v = 0; v < 3; v++) {
            float *p = m->pos + 9 * t + 3 * v;
            p[0] = (float)(cx + (v == 1) * 0.01);
            p[1] = (float)(cy + (v == 2) * 0.01);
            p[2] = (float)cz;
            m->tri[3 * t + v] = (uint32_t)(3 * t + v);
        }
    }
}

static void test_kd_mesh(void **state)
{
    (void)state;
    mesh m;
    const size_t n = 1000;
    make_mesh(&m, n);
    int *owner = mem_alloc(n * sizeof *owner);
    float *cost = mem_alloc(n * sizeof *cost);
    for (size_t t = 0; t < n; t++) cost[t] = t < 300 ? 5.0f : 1.0f;   /* total 2200 */
    const int ps[] = { 1, 2, 3, 4, 5, 8 };
    for (size_t pi = 0; pi < sizeof ps / sizeof *ps; pi++) {
        int P = ps[pi];
        for (int use_cost = 0; use_cost < 2; use_cost++) {
            part_tree t;
            for (size_t i = 0; i < n; i++) owner[i] = -1;
            assert_int_equal(part_kd_mesh(&m, use_cost ? cost : NULL, P, &t, owner, NULL), 0);
            double w[8] = { 0 };
            for (size_t i = 0; i < n; i++) {
                assert_true(owner[i] >= 0 && owner[i] < P);
                w[owner[i]] += use_cost ? cost[i] : 1.0;
                const box3 *bx = &t.bounds[owner[i]];
                for (int v = 0; v < 3; v++) {
                    const float *p = m.pos + 9 * i + 3 * v;
                    assert_true(p[0] >= bx->lo.x && p[0] <= bx->hi.x && p[1] >= bx->lo.y &&
                                p[1] <= bx->hi.y && p[2] >= bx->lo.z && p[2] <= bx->hi.z);
                }
            }
            double total = use_cost ? 2200 : 1000, tol = use_cost ? 5 * 3 : 3;
            for (int l = 0; l < P; l++) {
                assert_true(fabs(w[l] - total / P) <= tol);
                assert_true(w[l] == t.nodes[t.leaf_node[l]].weight);
            }
            /* every triangle's centroid lies on its leaf's side of each cut above it */
            for (size_t i = 0; i < n; i++) {
                int node = 0;
                double c[3] = { 0, 0, 0 };
                for (int v = 0; v < 3; v++)
                    for (int a = 0; a < 3; a++) c[a] += m.pos[9 * i + 3 * v + a] / 3.0;
                while (t.nodes[node].axis >= 0) {
                    const part_node *nd = &t.nodes[node];
                    node = nd->child[c[nd->axis] > nd->cut ? 1 : 0];
                }
                assert_int_equal(t.nodes[node].leaf, owner[i]);
            }
            part_tree_fini(&t);
        }
    }
    part_tree t;
    assert_int_equal(part_kd_mesh(&m, NULL, 1001, &t, owner, NULL), MURAL_ERANGE);
    mem_free(owner);
    mem_free(cost);
    mesh_fini(&m);
}

/* Every allocation of the builders failing in turn: MURAL_ENOMEM, a zeroed tree, no leak
 * (ASan), and success once enough allocations are allowed. */
static void test_out_of_memory(void **state)
{
    (void)state;
    tf1d tf;
    make_tf(&tf);
    part_bricks b;
    make_bricks(&b, 0);
    mesh m;
    make_mesh(&m, 100);
    int owner[100], cuts[5];
    for (int which = 0; which < 3; which++) {
        int ok = 0;
        for (long k = 0; k < 20 && !ok; k++) {
            part_tree t;
            mem_fail_after(k);
            int rc = which == 0 ? part_kd_volume(&b, &tf, 5, &t, NULL)
                   : which == 1 ? part_kd_mesh(&m, NULL, 5, &t, owner, NULL)
                                : part_split_1d_optimal(slabs16, 16, 4, cuts);
            mem_fail_after(-1);
            if (rc == 0) ok = 1;
            else {
                assert_int_equal(rc, MURAL_ENOMEM);
                if (which < 2) assert_null(t.nodes);
            }
            if (which < 2) part_tree_fini(&t);
        }
        assert_true(ok);
    }
    mesh_fini(&m);
    part_bricks_fini(&b);
    int dim[3] = { 10, 10, 10 };
    mem_fail_after(0);
    int rc = part_bricks_init(&b, dim, 4);
    mem_fail_after(-1);
    assert_int_equal(rc, MURAL_ENOMEM);
}

static const struct CMUnitTest tests[] = {
    cmocka_unit_test(test_slab_example),
    cmocka_unit_test(test_split_vs_brute_force),
    cmocka_unit_test(test_brick_counts),
    cmocka_unit_test(test_kd_volume_tiles_and_balances),
    cmocka_unit_test(test_kd_volume_budget),
    cmocka_unit_test(test_kd_volume_weighted),
    cmocka_unit_test(test_kd_volume_slab_example),
    cmocka_unit_test(test_liver_partition),
    cmocka_unit_test(test_ghost_box),
    cmocka_unit_test(test_visibility_order),
    cmocka_unit_test(test_kd_mesh),
    cmocka_unit_test(test_out_of_memory),
};
MURAL_TEST_MAIN("partition", tests)
