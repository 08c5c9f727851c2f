/* The kd builder over a grid of weights, shared by volumes (bricks, kdvol.c) and meshes
 * (cells, kdcells.c).  For volumes (PVR's content-based load balancing) bricks are marked
 * non-empty when the transfer function gives their value range some opacity, and every cut
 * balances the non-empty counts (or the cells' weights) of the two sides in proportion to
 * the number of parts each side gets (floor(k/2) low, the rest high).
 *
 * Choices: cuts lie on brick boundaries (the counts are only known per brick).  All three
 * axes are tried and the one whose best cut balances best wins; on a tie the longest axis
 * in samples wins, which keeps pieces compact and so their screen rectangles small.  Among
 * cut positions with the same balance the one closest to the spatially proportional
 * position wins, so empty regions are split evenly rather than all given to one side. */
#include "render/partition/partition_int.h"

#include "core/mem.h"

#include <math.h>
#include <string.h>

static double box_weight(const part_grid *c, const int lo[3], const int hi[3], int count_all)
{
    double w = 0;
    const int *n = c->b->n;
    for (int k = lo[2]; k < hi[2]; k++)
        for (int j = lo[1]; j < hi[1]; j++)
            for (int i = lo[0]; i < hi[0]; i++)
            {
                size_t x = ((size_t)k * (size_t)n[1] + (size_t)j) * (size_t)n[0] + (size_t)i;
                w += count_all ? 1 : c->w ? c->w[x] : c->full[x];
            }
    return w;
}

static int sample_lo(const part_bricks *b, int blo) { return blo * b->brick; }
static int sample_hi(const part_bricks *b, int a, int bhi)
{
    return bhi >= b->n[a] ? b->dim[a] : bhi * b->brick;
}

/* Samples a brick box's bricks touch, [lo*B, hi*B] inclusive, clipped to the grid: what a
 * node loads for them (part_tight_box's rule), so budgets count what is really held. */
static double box_samples(const part_bricks *b, const int lo[3], const int hi[3])
{
    double n = 1;
    for (int d = 0; d < 3; d++) {
        int h = hi[d] * b->brick + 1;
        n *= (h > b->dim[d] ? b->dim[d] : h) - lo[d] * b->brick;
    }
    return n;
}

/* 1 if brick box [lo,hi) can be cut into k parts each holding at most `budget` samples
 * (box_samples) by spatial cuts alone: the box fits and, for k > 1, the cut nearest the
 * proportional position (floor or ceiling, on any axis; the one leaving the fuller side the
 * most room) leaves both sides feasible.  Greedy, one candidate followed per level, so it
 * costs O(k); it can say no where another cut sequence would succeed, never yes where none
 * does. */
static int spatially_feasible(const part_bricks *b, const int lo[3], const int hi[3], int k,
                              double budget)
{
    if (box_samples(b, lo, hi) <= budget) return 1;
    if (k == 1 || box_samples(b, lo, hi) > k * budget) return 0;
    int pl = k / 2, best_a = -1, best_s = -1;
    double best = INFINITY;
    for (int a = 0; a < 3; a++) {
        int ext = hi[a] - lo[a];
        int s0 = (int)floor((double)ext * pl / k);
        for (int s = s0; s <= s0 + 1; s++) {
            if (s < 1 || s >= ext) continue;
            int h2[3] = { hi[0], hi[1], hi[2] }, l2[3] = { lo[0], lo[1], lo[2] };
            h2[a] = lo[a] + s;
            l2[a] = lo[a] + s;
            double low = box_samples(b, lo, h2) / pl, high = box_samples(b, l2, hi) / (k - pl);
            double worst = low > high ? low : high;
            if (worst < best) {
                best = worst;
                best_a = a;
                best_s = s;
            }
        }
    }
    if (best_a < 0 || best > budget) return 0;
    int h2[3] = { hi[0], hi[1], hi[2] }, l2[3] = { lo[0], lo[1], lo[2] };
    h2[best_a] = lo[best_a] + best_s;
    l2[best_a] = lo[best_a] + best_s;
    return spatially_feasible(b, lo, h2, pl, budget) &&
           spatially_feasible(b, l2, hi, k - pl, budget);
}

/* Bounds of the non-empty bricks of a set of slabs: lo[3], hi[3] (half-open), n = 0 none. */
typedef struct bounds {
    int lo[3], hi[3];
    long n;
} bounds;

static void bounds_add(bounds *u, const bounds *v)
{
    if (!v->n) return;
    for (int d = 0; d < 3; d++) {
        if (!u->n || v->lo[d] < u->lo[d]) u->lo[d] = v->lo[d];
        if (!u->n || v->hi[d] > u->hi[d]) u->hi[d] = v->hi[d];
    }
    u->n += v->n;
}

/* Weight and non-empty bounds of slab [l2, h2) (one brick thick on some axis). */
static double slab_scan(const part_grid *c, const int l2[3], const int h2[3], int count_all,
                        bounds *bd)
{
    double w = 0;
    const int *n = c->b->n;
    memset(bd, 0, sizeof *bd);
    for (int k = l2[2]; k < h2[2]; k++)
        for (int j = l2[1]; j < h2[1]; j++)
            for (int i = l2[0]; i < h2[0]; i++) {
                size_t x = ((size_t)k * (size_t)n[1] + (size_t)j) * (size_t)n[0] + (size_t)i;
                double f = c->w ? c->w[x] : c->full[x];
                w += count_all ? 1 : f;
                if (!(f > 0)) continue;
                bounds one = { { i, j, k }, { i + 1, j + 1, k + 1 }, 1 };
                bounds_add(bd, &one);
            }
    return w;
}

/* 1 if the non-empty part of one side (bounds u, what its nodes will load) can still be
 * held by its `parts` nodes within the budget (always 1 without a budget or content).
 * Checking only that the side fits parts budgets is not enough: a side filled to the brim
 * must later be cut exactly in proportion, which brick granularity rarely allows. */
static int side_ok(const part_grid *c, const bounds *u, int parts)
{
    if (!(c->budget > 0) || !u->n) return 1;
    return spatially_feasible(c->b, u->lo, u->hi, parts, c->budget);
}

/* Picks the cut (number of low-side slabs, 1..ext-1) for axis a that brings the low side's
 * weight closest to its share, among the cuts whose sides stay within budget (side_ok); -1
 * if no cut leaves each side enough bricks for its parts.  OUT: *score = |low weight -
 * share| of the pick. */
static int best_cut(part_grid *c, const int lo[3], const int hi[3], int a, int pl, int parts,
                    int count_all, double *score)
{
    int ext = hi[a] - lo[a];
    long cross = 1;
    for (int d = 0; d < 3; d++)
        if (d != a) cross *= hi[d] - lo[d];
    double total = 0;
    for (int s = 0; s < ext; s++) {
        int l2[3] = { lo[0], lo[1], lo[2] }, h2[3] = { hi[0], hi[1], hi[2] };
        l2[a] = lo[a] + s;
        h2[a] = lo[a] + s + 1;
        c->slab[s] = slab_scan(c, l2, h2, count_all, &c->suf[s]);
        total += c->slab[s];
    }
    /* pre[s]: bounds of slabs 0..s, suf[s]: of slabs s..ext-1 */
    for (int s = 0; s < ext; s++) c->pre[s] = c->suf[s];
    for (int s = 1; s < ext; s++) bounds_add(&c->pre[s], &c->pre[s - 1]);
    for (int s = ext - 2; s >= 0; s--) bounds_add(&c->suf[s], &c->suf[s + 1]);
    double target = total * pl / parts, spatial = (double)ext * pl / parts;
    double left = 0, best = INFINITY, best_d = INFINITY;
    int pick = -1;
    for (int s = 1; s < ext; s++) {
        left += c->slab[s - 1];
        if ((long)s * cross < pl || (long)(ext - s) * cross < parts - pl) continue;
        if (!side_ok(c, &c->pre[s - 1], pl) || !side_ok(c, &c->suf[s], parts - pl)) continue;
        double sc = fabs(left - target), d = fabs(s - spatial);
        if (sc < best || (sc == best && d < best_d)) {
            best = sc;
            best_d = d;
            pick = s;
        }
    }
    *score = best;
    return pick;
}

/* The axis (tried in the order `axes`) whose best cut balances best, ties to the earlier:
 * OUT *axis and *cut (brick index), *axis -1 when no axis can be cut. */
static void best_axis(part_grid *c, const int lo[3], const int hi[3], const int axes[3], int pl,
                      int parts, int count_all, int *axis, int *cut)
{
    double best = INFINITY;
    *axis = -1;
    for (int i = 0; i < 3; i++) {
        if (hi[axes[i]] - lo[axes[i]] < 2) continue;
        double score;
        int s = best_cut(c, lo, hi, axes[i], pl, parts, count_all, &score);
        if (s > 0 && score < best) {
            best = score;
            *axis = axes[i];
            *cut = lo[*axis] + s;
        }
    }
}

int part_grid_node(part_grid *c, const int lo[3], const int hi[3], int parts, int *out)
{
    part_tree *t = c->t;
    const part_bricks *b = c->b;
    int me = part_tree_new_node(t);
    part_node *n = &t->nodes[me];
    n->parts = parts;
    n->weight = box_weight(c, lo, hi, 0);
    if (parts == 1) {
        int leaf = c->next_leaf++;
        n->leaf = leaf;
        t->leaf_node[leaf] = me;
        for (int a = 0; a < 3; a++) {
            t->box[leaf][a] = sample_lo(b, lo[a]);
            t->box[leaf][3 + a] = sample_hi(b, a, hi[a]);
        }
        *out = me;
        return 0;
    }
    int count_all = n->weight == 0;
    int pl = parts / 2;
    /* axes by extent in samples, longest first, ties to the lower axis */
    int axes[3] = { 0, 1, 2 };
    for (int i = 0; i < 3; i++)
        for (int j = i + 1; j < 3; j++) {
            int ei = sample_hi(b, axes[i], hi[axes[i]]) - sample_lo(b, lo[axes[i]]);
            int ej = sample_hi(b, axes[j], hi[axes[j]]) - sample_lo(b, lo[axes[j]]);
            if (ej > ei || (ej == ei && axes[j] < axes[i])) {
                int tmp = axes[i];
                axes[i] = axes[j];
                axes[j] = tmp;
            }
        }
    /* the axis whose best cut balances best; ties to the longer axis */
    int axis = -1, cut = -1;
    best_axis(c, lo, hi, axes, pl, parts, count_all, &axis, &cut);
    if (axis < 0 && c->budget > 0) {
        /* no cut keeps both sides within budget: cut this node without it */
        double saved = c->budget;
        c->budget = 0;
        best_axis(c, lo, hi, axes, pl, parts, count_all, &axis, &cut);
        c->budget = saved;
    }
    if (axis < 0)
        return err_set(c->e, MURAL_ERANGE,
                       "kd volume: %d parts cannot be cut from %dx%dx%d bricks of %d cells",
                       parts, hi[0] - lo[0], hi[1] - lo[1], hi[2] - lo[2], b->brick);
    n->axis = axis;
    /* the plane half way between sample layers cut-1 and cut, where the volume renderer
     * puts the boundary between boxes (render/volume/volume.h, face()) */
    n->cut = (double)cut * b->brick - 0.5;
    int lo2[3] = { lo[0], lo[1], lo[2] }, hi2[3] = { hi[0], hi[1], hi[2] };
    hi2[axis] = cut;
    lo2[axis] = cut;
    int c0, c1, rc = part_grid_node(c, lo, hi2, pl, &c0);
    if (rc) return rc;
    rc = part_grid_node(c, lo2, hi, parts - pl, &c1);
    if (rc) return rc;
    t->nodes[me].child[0] = c0;
    t->nodes[me].child[1] = c1;
    *out = me;
    return 0;
}

/* The builder's scratch (per-slab weights and bounds, maxn slabs) and the tree of `parts`
 * leaves with their boxes.  0 or MURAL_ENOMEM (then free what there is with
 * build_scratch_free and part_tree_fini). */
int part_grid_scratch(part_grid *c, int maxn, int parts, part_tree *out)
{
    c->slab = mem_alloc_array((size_t)maxn, sizeof *c->slab);
    c->pre = mem_alloc_array((size_t)maxn, sizeof *c->pre);
    c->suf = mem_alloc_array((size_t)maxn, sizeof *c->suf);
    int rc = part_tree_alloc(out, parts);
    if (!rc && !(out->box = mem_calloc((size_t)parts, sizeof *out->box))) rc = MURAL_ENOMEM;
    return !c->slab || !c->pre || !c->suf || rc ? MURAL_ENOMEM : 0;
}

void part_grid_scratch_free(part_grid *c)
{
    mem_free(c->slab);
    mem_free(c->pre);
    mem_free(c->suf);
}

